//! Equations typed as text: compiled once (and kept), solved on a static array when
//! small, the GIL released; ensembles of them on a rayon pool.

use super::*;
/// Equations compiled before, by their text and parameter names (the values are
/// slots, set per solve): a sweep of many `solve_ivp` calls over the same equations
/// parses and compiles them once. Least recently used first; a few dozen kept.
pub(crate) static COMPILED: Mutex<Vec<CompiledEntry>> = Mutex::new(Vec::new());
/// The equations, the parameter names, and what they compiled to.
pub(crate) type CompiledEntry = (Vec<String>, Vec<String>, Arc<tangent_expr::Compiled>);
pub(crate) const COMPILED_KEPT: usize = 32;

/// Parses and compiles typed equations (or finds them compiled), naming the bad one.
pub(crate) fn compile(
    equations: &[String], names: &[String],
) -> PyResult<Arc<tangent_expr::Compiled>> {
    // A poisoned lock only means another thread panicked mid-update of a cache of
    // immutable entries: the entries are still whole.
    let mut cache = COMPILED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(k) = cache
        .iter()
        .position(|(e, n, _)| e.as_slice() == equations && n.as_slice() == names)
    {
        let hit = cache.remove(k);
        let c = Arc::clone(&hit.2);
        cache.push(hit);
        return Ok(c);
    }
    let params: Vec<(String, f64)> = names.iter().map(|n| (n.clone(), 0.0)).collect();
    let eq = tangent_expr::Equations::parse(equations, &params).map_err(|e| value_error(e.0))?;
    let c = Arc::new(tangent_expr::Compiled::new(eq));
    if cache.len() == COMPILED_KEPT {
        cache.remove(0);
    }
    cache.push((equations.to_vec(), names.to_vec(), Arc::clone(&c)));
    Ok(c)
}

/// The initial state of typed equations: values in equation order, or a dict by name.
pub(crate) fn typed_initial(
    c: &tangent_expr::Compiled, y0: &Bound<'_, PyAny>,
) -> PyResult<Vec<f64>> {
    let names = &c.equations().names;
    let y = if let Ok(d) = y0.cast::<PyDict>() {
        let pairs = d
            .iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, v.extract::<f64>()?)))
            .collect::<PyResult<Vec<(String, f64)>>>()?;
        tangent_expr::initial_state(names, &pairs).map_err(|e| value_error(e.0))?
    } else {
        y0.extract::<Vec<f64>>()?
    };
    if y.len() != names.len() {
        return Err(PyValueError::new_err(format!(
            "y0 has {} values for {} equations ({})",
            y.len(),
            names.len(),
            names.join(", ")
        )));
    }
    Ok(y)
}

/// solve_ivp over equations typed as text (`"x' = v"`), compiled once; the GIL is
/// released while it integrates unless an event is a Python callable.
#[pyfunction]
#[pyo3(signature = (equations, params, t0, t1, y0, method, t_eval, dense, events, rtol, atol, first_step, max_step, min_step, consistent_init=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_text<'py>(
    py: Python<'py>, equations: Vec<String>, params: Vec<(String, f64)>, t0: f64, t1: f64,
    y0: Bound<'py, PyAny>, method: &str, t_eval: Option<Vec<f64>>, dense: bool,
    events: Bound<'py, PyList>, rtol: f64, atol: Vec<f64>, first_step: Option<f64>,
    max_step: Option<f64>, min_step: Option<f64>, consistent_init: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut s = Settings::new(
        method, t_eval, dense, rtol, atol, first_step, max_step, min_step,
    )?;
    s.consistent_init = consistent_init;
    let (names, values): (Vec<String>, Vec<f64>) = params.into_iter().unzip();
    let c = compile(&equations, &names)?;
    let y0 = typed_initial(&c, &y0)?;
    let n = y0.len();
    let evs = py_events(&events)?;
    let terminal: Vec<usize> = evs.iter().map(|e| e.terminal).collect();
    let o = s.options();
    let sys = c.system_with(&values).map_err(|e| value_error(e.0))?;
    let run = TypedRun {
        t0,
        t1,
        settings: &s,
        options: &o,
    };
    ode::by_size!(n, solve_typed(py, &run, sys, &y0, &evs, &terminal))
}

/// A typed solve's span and settings, as every state type's solve takes them.
pub(crate) struct TypedRun<'a> {
    t0: f64,
    t1: f64,
    settings: &'a Settings,
    options: &'a ode::Options<f64>,
}

/// One typed solve on the state type S; the GIL released unless an event is Python.
pub(crate) fn solve_typed<'py, S: Typed>(
    py: Python<'py>, run: &TypedRun<'_>, sys: tangent_expr::TypedSystem<'_>, y0: &[f64],
    evs: &[PyEvent], terminal: &[usize],
) -> PyResult<Bound<'py, PyDict>> {
    let (t0, t1, method, o) = (run.t0, run.t1, run.settings.method, run.options);
    let y0 = S::from_slice(y0);
    let n = y0.dim();
    let solved: Solved<S> = if evs.is_empty() {
        py.detach(|| {
            let mut p = ode::Problem::from_system(sys, t0, t1, y0);
            ode::solve(&mut p, method, o)
        })
    } else {
        let raised = Raised::new();
        let mut p =
            ode::Problem::from_system(sys, t0, t1, y0).events(library_events(py, evs, &raised));
        let solved = ode::solve(&mut p, method, o);
        if let Some(e) = raised.take() {
            return Err(e);
        }
        solved
    };
    result(py, solved, n, terminal)
}

/// Many solves of one set of typed equations: row k of `y0s` (k × n) with row k of
/// `params` (k × p, the columns in `param_names` order), on `threads` threads (all
/// cores when None). Each solve is the one `solve_text` would make, so the results are
/// the same bits in any thread count. Returns the end states (k × n), or the states at
/// `t_eval` (k × n × m), with each solve's status, message and f count.
#[pyfunction]
#[pyo3(signature = (equations, param_names, y0s, params, t0, t1, method, t_eval, rtol, atol, first_step, max_step, min_step, threads))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_ensemble<'py>(
    py: Python<'py>, equations: Vec<String>, param_names: Vec<String>,
    y0s: PyReadonlyArray2<'py, f64>, params: PyReadonlyArray2<'py, f64>, t0: f64, t1: f64,
    method: &str, t_eval: Option<Vec<f64>>, rtol: f64, atol: Vec<f64>, first_step: Option<f64>,
    max_step: Option<f64>, min_step: Option<f64>, threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = Settings::new(
        method, t_eval, false, rtol, atol, first_step, max_step, min_step,
    )?;
    let (y0s, params) = (y0s.as_array(), params.as_array());
    let k = y0s.shape()[0];
    if params.shape()[0] != k || params.shape()[1] != param_names.len() {
        return Err(PyValueError::new_err(format!(
            "params is {}×{}; expected {k}×{} (one row per solve, one column per parameter)",
            params.shape()[0],
            params.shape()[1],
            param_names.len()
        )));
    }
    let c = compile(&equations, &param_names)?;
    let n = c.equations().names.len();
    if y0s.shape()[1] != n {
        return Err(PyValueError::new_err(format!(
            "y0s has {} columns for {n} equations",
            y0s.shape()[1]
        )));
    }
    let rows: Vec<(Vec<f64>, Vec<f64>)> = (0..k)
        .map(|i| (y0s.row(i).to_vec(), params.row(i).to_vec()))
        .collect();
    let o = s.options();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(value_error)?;
    let run = TypedRun {
        t0,
        t1,
        settings: &s,
        options: &o,
    };
    let rows = py.detach(|| pool.install(|| ode::by_size!(n, ensemble_rows(&c, &run, &rows))));
    let m = s.t_eval.as_ref().map(Vec::len);
    let mut ys = Vec::with_capacity(k * n * m.unwrap_or(1));
    let (mut status, mut nfev, mut t_end) = (Vec::new(), Vec::new(), Vec::new());
    let messages = PyList::empty(py);
    for (i, r) in rows.into_iter().enumerate() {
        let r = r.map_err(|e| PyValueError::new_err(format!("solve {i}: {e}")))?;
        ys.extend_from_slice(&r.y);
        t_end.push(r.t_end);
        status.push(if r.failed { -1i64 } else { 0 });
        nfev.push(r.nfev as i64);
        messages.append(r.message)?;
    }
    let d = PyDict::new(py);
    let y = PyArray1::from_vec(py, ys);
    match m {
        Some(m) => d.set_item("y", y.reshape([k, n, m])?)?,
        None => d.set_item("y", y.reshape([k, n])?)?,
    }
    d.set_item("t", s.t_eval.as_ref().map(|t| PyArray1::from_slice(py, t)))?;
    d.set_item("t_end", PyArray1::from_vec(py, t_end))?;
    d.set_item("status", PyArray1::from_vec(py, status))?;
    d.set_item("nfev", PyArray1::from_vec(py, nfev))?;
    d.set_item("message", messages)?;
    d.set_item("names", c.equations().names.clone())?;
    Ok(d)
}

/// One solve of an ensemble, reduced to what the result keeps.
pub(crate) struct EnsembleRow {
    /// The end state (n), or the states at t_eval component-major (n × m); NaN past a
    /// failure.
    y: Vec<f64>,
    t_end: f64,
    failed: bool,
    nfev: usize,
    message: String,
}

/// The ensemble's solves on the state type S, in parallel on the current pool; bad
/// input (the same for every row, or a row's parameters) is the row's `Err`.
pub(crate) fn ensemble_rows<S: Typed>(
    c: &tangent_expr::Compiled, run: &TypedRun<'_>, rows: &[(Vec<f64>, Vec<f64>)],
) -> Vec<Result<EnsembleRow, String>> {
    let m = run.settings.t_eval.as_ref().map(Vec::len);
    rows.par_iter()
        .map(|(y0, p)| {
            let sys = c.system_with(p).map_err(|e| e.0)?;
            let y0 = S::from_slice(y0);
            let n = y0.dim();
            let mut prob = ode::Problem::from_system(sys, run.t0, run.t1, y0);
            let (sol, err) = match ode::solve(&mut prob, run.settings.method, run.options) {
                Ok(sol) => (sol, None),
                Err(f) if f.error.kind() == ode::ErrorKind::BadInput => {
                    return Err(f.error.to_string())
                }
                Err(f) => (f.partial, Some(f.error)),
            };
            let y = match m {
                Some(m) => (0..n)
                    .flat_map(|c| (0..m).map(move |j| (c, j)))
                    .map(|(c, j)| sol.y.get(j).map_or(f64::NAN, |y| y.as_slice()[c]))
                    .collect(),
                None => match sol.y.last() {
                    Some(y) if err.is_none() => y.as_slice().to_vec(),
                    _ => vec![f64::NAN; n],
                },
            };
            Ok(EnsembleRow {
                y,
                t_end: sol.t.last().copied().unwrap_or(run.t0),
                failed: err.is_some(),
                nfev: sol.stats.rhs_evals,
                message: err.map_or_else(|| REACHED_END.to_string(), |e| e.to_string()),
            })
        })
        .collect()
}
