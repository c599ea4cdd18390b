//! `tangent_ode._core`: the Rust side of the Python package. The Python side
//! (`tangent_ode/__init__.py`) gives SciPy's `solve_ivp` signature and result; this
//! module integrates:
//! - `solve_callbacks`: f (and the Jacobian, the events) as Python callables, the GIL
//!   held; an exception raised in one stops the solve and is raised again unchanged;
//! - `solve_text`: equations typed as text, compiled once ([`tangent_expr::Compiled`])
//!   with their symbolic Jacobian, the GIL released while it integrates;
//! - `solve_ensemble`: many text solves over initial values and parameter sets on a
//!   rayon pool, each solve the same bits in any thread count.

// A failure carries the partial solution by design (as `ode::solve` returns it).
#![allow(clippy::result_large_err)]

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use std::cell::RefCell;
use std::sync::{Arc, Mutex};

/// A dict from `key => value` pairs (each value anything PyO3 converts).
macro_rules! dict {
    ($py:expr, $($k:literal => $v:expr),* $(,)?) => {{
        let d = PyDict::new($py);
        $(d.set_item($k, $v)?;)*
        d
    }};
}

type Solved<S = Vec<f64>> = Result<ode::Solution<f64, S>, ode::Failure<f64, S>>;

/// A state type typed equations are solved on: a static array for small systems (the
/// stage updates then skip the heap's indirections), `Vec` beyond.
trait Typed: ode::State<f64> + Send + Sync + 'static {
    fn from_slice(y: &[f64]) -> Self;
}

impl Typed for Vec<f64> {
    fn from_slice(y: &[f64]) -> Self {
        y.to_vec()
    }
}

impl<const N: usize> Typed for [f64; N] {
    fn from_slice(y: &[f64]) -> Self {
        let mut a = [0.0; N];
        a.copy_from_slice(y);
        a
    }
}

/// Calls `$f::<S>(args)` with S the static array of length `$n` for n ≤ 8, `Vec`
/// beyond: the same arithmetic either way, so the results are the same bits.
macro_rules! by_size {
    ($n:expr, $f:ident($($a:expr),* $(,)?)) => {
        match $n {
            1 => $f::<[f64; 1]>($($a),*),
            2 => $f::<[f64; 2]>($($a),*),
            3 => $f::<[f64; 3]>($($a),*),
            4 => $f::<[f64; 4]>($($a),*),
            5 => $f::<[f64; 5]>($($a),*),
            6 => $f::<[f64; 6]>($($a),*),
            7 => $f::<[f64; 7]>($($a),*),
            8 => $f::<[f64; 8]>($($a),*),
            _ => $f::<Vec<f64>>($($a),*),
        }
    };
}

/// A solve's dense output over whatever state type it ran on.
trait AnyDense: Send + Sync {
    fn eval_into(&self, t: f64, out: &mut [f64]);
    fn to_parts(&self) -> ode::DenseParts<f64>;
    fn span(&self) -> Option<(f64, f64)>;
    fn steps(&self) -> usize;
}

impl<S: ode::State<f64> + Send + Sync> AnyDense for ode::DenseOutput<f64, S> {
    fn eval_into(&self, t: f64, out: &mut [f64]) {
        ode::DenseOutput::eval_into(self, t, out)
    }
    fn to_parts(&self) -> ode::DenseParts<f64> {
        ode::DenseOutput::to_parts(self)
    }
    fn span(&self) -> Option<(f64, f64)> {
        ode::DenseOutput::span(self)
    }
    fn steps(&self) -> usize {
        ode::DenseOutput::steps(self)
    }
}

/// SciPy's messages for the two good endings (some callers compare them).
const REACHED_END: &str = "The solver successfully reached the end of the integration interval.";
const TERMINATED: &str = "A termination event occurred.";

/// How a solve is asked for, as SciPy's keywords give it.
struct Settings {
    method: ode::Method,
    t_eval: Option<Vec<f64>>,
    dense: bool,
    rtol: f64,
    /// One value, or one per component.
    atol: Vec<f64>,
    first_step: Option<f64>,
    max_step: Option<f64>,
    min_step: Option<f64>,
}

impl Settings {
    #[allow(clippy::too_many_arguments)]
    fn new(
        method: &str, t_eval: Option<Vec<f64>>, dense: bool, rtol: f64, atol: Vec<f64>,
        first_step: Option<f64>, max_step: Option<f64>, min_step: Option<f64>,
    ) -> PyResult<Self> {
        let method = ode::Method::by_name(method).map_err(value_error)?;
        if atol.is_empty() {
            return Err(PyValueError::new_err("atol: no value given"));
        }
        Ok(Self {
            method,
            t_eval,
            dense,
            rtol,
            atol,
            first_step,
            max_step,
            min_step,
        })
    }

    /// The library's options: every step as output unless `t_eval` names times (as
    /// SciPy does); an infinite `max_step` (SciPy's default) is no bound.
    fn options(&self) -> ode::Options<f64> {
        let mut o = ode::Options::tol(self.rtol, self.atol[0]);
        if self.atol.len() > 1 {
            o = o.with_atol_vec(self.atol.clone());
        }
        o.steps.h0 = self.first_step;
        o.steps.h_max = self.max_step.filter(|h| !h.is_infinite());
        if let Some(h) = self.min_step {
            o.steps.h_min = h;
        }
        o.output = match &self.t_eval {
            Some(ts) => ode::Output::At(ts.clone()),
            None => ode::Output::Steps,
        };
        if self.dense {
            o = o.with_dense_output();
        }
        o
    }
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The first Python exception raised by a callback: later calls return NaN without
/// calling Python, so that the solve ends at once, and the exception is raised again.
struct Raised(RefCell<Option<PyErr>>);

impl Raised {
    fn keep(&self, e: PyErr) {
        let mut slot = self.0.borrow_mut();
        if slot.is_none() {
            *slot = Some(e);
        }
    }
    fn any(&self) -> bool {
        self.0.borrow().is_some()
    }
    fn take(&self) -> Option<PyErr> {
        self.0.borrow_mut().take()
    }
}

/// Copies what `fun` returned into `out`, accepting a float array of any layout, a
/// sequence of numbers, or, from a vectorised `fun`, an (n, 1) array.
fn read_vector(r: &Bound<'_, PyAny>, out: &mut [f64], what: &str) -> PyResult<()> {
    let n = out.len();
    let mismatch = |m: usize| {
        PyValueError::new_err(format!(
            "{what} returned {m} values for a state of {n} components"
        ))
    };
    // Lists first: what most right-hand sides return, and a failed extraction costs
    // an exception object.
    if let Ok(l) = r.cast::<PyList>() {
        if l.len() != n {
            return Err(mismatch(l.len()));
        }
        for (o, x) in out.iter_mut().zip(l.iter()) {
            *o = x.extract::<f64>()?;
        }
        return Ok(());
    }
    if let Ok(a) = r.cast::<PyArray1<f64>>() {
        let a = a.readonly();
        let v = a.as_array();
        if v.len() != n {
            return Err(mismatch(v.len()));
        }
        out.iter_mut().zip(v.iter()).for_each(|(o, &x)| *o = x);
        return Ok(());
    }
    if let Ok(a) = r.extract::<PyReadonlyArray2<'_, f64>>() {
        let v = a.as_array();
        if v.len() != n {
            return Err(mismatch(v.len()));
        }
        out.iter_mut().zip(v.iter()).for_each(|(o, &x)| *o = x);
        return Ok(());
    }
    let np = r.py().import("numpy")?;
    let flat = np
        .call_method1("asarray", (r, "float64"))?
        .call_method0("ravel")?;
    let a = flat.extract::<PyReadonlyArray1<'_, f64>>()?;
    let v = a.as_array();
    if v.len() != n {
        return Err(mismatch(v.len()));
    }
    out.iter_mut().zip(v.iter()).for_each(|(o, &x)| *o = x);
    Ok(())
}

/// The state handed to a Python callable: a new array each call (the callable may keep
/// it), shaped (n, 1) for a vectorised `fun`.
fn state_array<'py>(py: Python<'py>, y: &[f64], column: bool) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_slice(py, y);
    if column {
        Ok(a.reshape([y.len(), 1])?.into_any())
    } else {
        Ok(a.into_any())
    }
}

/// A Python event: g(t, y), with SciPy's `terminal` (a flag, or the number of
/// crossings that end the solve) and `direction` attributes.
struct PyEvent {
    g: Py<PyAny>,
    direction: ode::Direction,
    /// Crossings that end the solve (0: never).
    terminal: usize,
}

fn py_events(events: &Bound<'_, PyList>) -> PyResult<Vec<PyEvent>> {
    let mut out = Vec::with_capacity(events.len());
    for (k, e) in events.iter().enumerate() {
        if !e.is_callable() {
            return Err(PyValueError::new_err(format!(
                "events[{k}] is not callable"
            )));
        }
        // SciPy's rule: None or 0 never ends the solve; a positive whole number (True
        // is 1) ends it at that crossing.
        let terminal = match e.getattr_opt("terminal")? {
            None => 0,
            Some(t) if t.is_none() => 0,
            Some(t) => match t.extract::<f64>() {
                Ok(0.0) => 0,
                Ok(c) if c > 0.0 && c.fract() == 0.0 && c < 1e15 => c as usize,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "The `terminal` attribute of each event must be a boolean or positive integer (events[{k}].terminal = {})",
                        t.repr()?
                    )))
                }
            },
        };
        let direction = match e.getattr_opt("direction")? {
            None => 0.0,
            Some(d) if d.is_none() => 0.0,
            Some(d) => d.extract::<f64>().map_err(|_| {
                PyValueError::new_err(format!("events[{k}].direction must be a number"))
            })?,
        };
        out.push(PyEvent {
            g: e.clone().unbind(),
            direction: if direction > 0.0 {
                ode::Direction::Rising
            } else if direction < 0.0 {
                ode::Direction::Falling
            } else {
                ode::Direction::Any
            },
            terminal,
        });
    }
    Ok(out)
}

/// The events as the library takes them, calling Python with the GIL held.
fn library_events<'a, S: ode::State<f64>>(
    py: Python<'a>, events: &'a [PyEvent], raised: &'a Raised,
) -> Vec<ode::Event<'a, f64, S>> {
    events
        .iter()
        .map(|e| {
            let g = move |t: f64, y: &S| -> f64 {
                if raised.any() {
                    return f64::NAN;
                }
                let r = state_array(py, y.as_slice(), false)
                    .and_then(|a| e.g.bind(py).call1((t, a)))
                    .and_then(|v| v.extract::<f64>());
                r.unwrap_or_else(|err| {
                    raised.keep(err);
                    f64::NAN
                })
            };
            let ev = ode::Event::new(g).direction(e.direction);
            match e.terminal {
                0 => ev,
                1 => ev.terminal(),
                k => {
                    let mut seen = 0;
                    ev.action(move |_t, _y: &mut S| {
                        seen += 1;
                        if seen >= k {
                            ode::EventAction::Stop
                        } else {
                            ode::EventAction::Continue
                        }
                    })
                }
            }
        })
        .collect()
}

/// The result as a dict of SciPy's fields; bad input raises `ValueError`, a failed
/// solve is status −1 with the library's message and what was computed before.
fn result<'py, S: ode::State<f64> + Send + Sync + 'static>(
    py: Python<'py>, solved: Solved<S>, n: usize, terminal: &[usize],
) -> PyResult<Bound<'py, PyDict>> {
    let (sol, failure) = match solved {
        Ok(s) => (s, None),
        Err(f) if f.error.kind() == ode::ErrorKind::BadInput => return Err(value_error(&f.error)),
        Err(f) => (f.partial, Some(f.error)),
    };
    let d = PyDict::new(py);
    let m = sol.t.len();
    let mut flat = Vec::with_capacity(n * m);
    for i in 0..n {
        flat.extend(sol.y.iter().map(|y| y.as_slice()[i]));
    }
    d.set_item("t", PyArray1::from_slice(py, &sol.t))?;
    d.set_item("y", PyArray1::from_vec(py, flat).reshape([n, m])?)?;
    let mut counts = vec![0usize; terminal.len()];
    if !terminal.is_empty() {
        let (t_events, y_events) = (PyList::empty(py), PyList::empty(py));
        for (k, _) in terminal.iter().enumerate() {
            let hits: Vec<_> = sol.events.iter().filter(|h| h.index == k).collect();
            counts[k] = hits.len();
            let ts: Vec<f64> = hits.iter().map(|h| h.t).collect();
            let ys: Vec<f64> = hits
                .iter()
                .flat_map(|h| h.y.as_slice().iter().copied())
                .collect();
            t_events.append(PyArray1::from_vec(py, ts))?;
            // SciPy's shapes: (hits, n), or (0,) when there were none.
            if hits.is_empty() {
                y_events.append(PyArray1::<f64>::zeros(py, 0, false))?;
            } else {
                y_events.append(PyArray1::from_vec(py, ys).reshape([hits.len(), n])?)?;
            }
        }
        d.set_item("t_events", t_events)?;
        d.set_item("y_events", y_events)?;
    } else {
        d.set_item("t_events", py.None())?;
        d.set_item("y_events", py.None())?;
    }
    let stopped = terminal.iter().zip(&counts).any(|(&k, &c)| k > 0 && c >= k);
    let (status, message) = match (&failure, stopped) {
        (Some(e), _) => (-1, e.to_string()),
        (None, true) => (1, TERMINATED.to_string()),
        (None, false) => (0, REACHED_END.to_string()),
    };
    d.set_item("status", status)?;
    d.set_item("message", message)?;
    d.set_item("success", status >= 0)?;
    d.set_item("nfev", sol.stats.rhs_evals)?;
    d.set_item("njev", sol.stats.jac_evals)?;
    d.set_item("nlu", sol.stats.lu_decomps)?;
    d.set_item("method", sol.method)?;
    match sol.dense {
        Some(inner) => d.set_item(
            "sol",
            Dense {
                inner: Box::new(inner),
                n,
            },
        )?,
        None => d.set_item("sol", py.None())?,
    }
    Ok(d)
}

/// solve_ivp with Python callables. `jac(t, y)` returns the n×n Jacobian (rows are
/// f's components).
#[pyfunction]
#[pyo3(signature = (fun, t0, t1, y0, method, t_eval, dense, events, vectorized, rtol, atol, jac, sparsity, first_step, max_step, min_step))]
#[allow(clippy::too_many_arguments)]
fn solve_callbacks<'py>(
    py: Python<'py>, fun: Bound<'py, PyAny>, t0: f64, t1: f64, y0: Vec<f64>, method: &str,
    t_eval: Option<Vec<f64>>, dense: bool, events: Bound<'py, PyList>, vectorized: bool, rtol: f64,
    atol: Vec<f64>, jac: Option<Bound<'py, PyAny>>, sparsity: Option<Vec<(usize, usize)>>,
    first_step: Option<f64>, max_step: Option<f64>, min_step: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = Settings::new(
        method, t_eval, dense, rtol, atol, first_step, max_step, min_step,
    )?;
    let n = y0.len();
    // The pattern (row, column) of the differenced Jacobian: one f evaluation per
    // colour of it instead of one per column.
    let pattern = sparsity
        .map(|e| ode::Sparsity::from_entries(n, &e))
        .transpose()
        .map_err(|e| PyValueError::new_err(format!("jac_sparsity: {e}")))?;
    let raised = Raised(RefCell::new(None));
    let evs = py_events(&events)?;
    let terminal: Vec<usize> = evs.iter().map(|e| e.terminal).collect();
    let f = |t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| {
        if raised.any() {
            dy.fill(f64::NAN);
            return;
        }
        let r = state_array(py, y, vectorized)
            .and_then(|a| fun.call1((t, a)))
            .and_then(|r| read_vector(&r, dy, "fun"));
        if let Err(e) = r {
            raised.keep(e);
            dy.fill(f64::NAN);
        }
    };
    let o = s.options();
    let solved = match &jac {
        None => {
            let mut p = ode::Problem::new(f, t0, t1, y0).events(library_events(py, &evs, &raised));
            if let Some(pattern) = pattern {
                p = p.sparsity(pattern);
            }
            ode::solve(&mut p, s.method, &o)
        }
        Some(jf) => {
            let j = |t: f64, y: &Vec<f64>, out: &mut [f64]| {
                if raised.any() {
                    out.fill(f64::NAN);
                    return;
                }
                let r = state_array(py, y, false)
                    .and_then(|a| jf.call1((t, a)))
                    .and_then(|m| read_matrix(&m, out, n));
                if let Err(e) = r {
                    raised.keep(e);
                    out.fill(f64::NAN);
                }
            };
            let mut p = ode::Problem::new(f, t0, t1, y0)
                .jacobian(j)
                .events(library_events(py, &evs, &raised));
            ode::solve(&mut p, s.method, &o)
        }
    };
    if let Some(e) = raised.take() {
        return Err(e);
    }
    result(py, solved, n, &terminal)
}

/// An n×n matrix from Python (an array, nested sequences, or a scipy.sparse matrix)
/// into column-major `out`.
fn read_matrix(m: &Bound<'_, PyAny>, out: &mut [f64], n: usize) -> PyResult<()> {
    let np = m.py().import("numpy")?;
    let dense = if m.hasattr("toarray")? {
        m.call_method0("toarray")?
    } else {
        m.clone()
    };
    let a = np.call_method1("asarray", (dense, "float64"))?;
    let a = a
        .extract::<PyReadonlyArray2<'_, f64>>()
        .map_err(|_| PyValueError::new_err(format!("jac must return an {n}×{n} matrix")))?;
    let v = a.as_array();
    if v.shape() != [n, n] {
        return Err(PyValueError::new_err(format!(
            "jac returned a {}×{} matrix for a state of {n} components",
            v.shape()[0],
            v.shape()[1]
        )));
    }
    for c in 0..n {
        for r in 0..n {
            out[c * n + r] = v[[r, c]];
        }
    }
    Ok(())
}

/// Equations compiled before, by their text and parameter names (the values are
/// slots, set per solve): a sweep of many `solve_ivp` calls over the same equations
/// parses and compiles them once. Least recently used first; a few dozen kept.
static COMPILED: Mutex<Vec<CompiledEntry>> = Mutex::new(Vec::new());
/// The equations, the parameter names, and what they compiled to.
type CompiledEntry = (Vec<String>, Vec<String>, Arc<tangent_expr::Compiled>);
const COMPILED_KEPT: usize = 32;

/// Parses and compiles typed equations (or finds them compiled), naming the bad one.
fn compile(equations: &[String], names: &[String]) -> PyResult<Arc<tangent_expr::Compiled>> {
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
fn typed_initial(c: &tangent_expr::Compiled, y0: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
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
#[pyo3(signature = (equations, params, t0, t1, y0, method, t_eval, dense, events, rtol, atol, first_step, max_step, min_step))]
#[allow(clippy::too_many_arguments)]
fn solve_text<'py>(
    py: Python<'py>, equations: Vec<String>, params: Vec<(String, f64)>, t0: f64, t1: f64,
    y0: Bound<'py, PyAny>, method: &str, t_eval: Option<Vec<f64>>, dense: bool,
    events: Bound<'py, PyList>, rtol: f64, atol: Vec<f64>, first_step: Option<f64>,
    max_step: Option<f64>, min_step: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = Settings::new(
        method, t_eval, dense, rtol, atol, first_step, max_step, min_step,
    )?;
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
    by_size!(n, solve_typed(py, &run, sys, &y0, &evs, &terminal))
}

/// A typed solve's span and settings, as every state type's solve takes them.
struct TypedRun<'a> {
    t0: f64,
    t1: f64,
    settings: &'a Settings,
    options: &'a ode::Options<f64>,
}

/// One typed solve on the state type S; the GIL released unless an event is Python.
fn solve_typed<'py, S: Typed>(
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
        let raised = Raised(RefCell::new(None));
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
fn solve_ensemble<'py>(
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
    let rows = py.detach(|| pool.install(|| by_size!(n, ensemble_rows(&c, &run, &rows))));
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
struct EnsembleRow {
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
fn ensemble_rows<S: Typed>(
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

/// The dense output of a solve: `sol(t)` for a number gives the state (n,), for an
/// array of times an (n, m) array, as SciPy's `OdeSolution` does.
#[pyclass(frozen, module = "tangent_ode._core", name = "DenseOutput")]
struct Dense {
    inner: Box<dyn AnyDense>,
    n: usize,
}

#[pymethods]
impl Dense {
    fn __call__<'py>(&self, py: Python<'py>, t: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let is_array = t.hasattr("ndim")? && t.getattr("ndim")?.extract::<usize>()? > 0;
        if !is_array {
            if let Ok(x) = t.extract::<f64>() {
                let mut y = vec![0.0; self.n];
                self.inner.eval_into(x, &mut y);
                return Ok(PyArray1::from_vec(py, y).into_any());
            }
        }
        let np = py.import("numpy")?;
        let ts = np
            .call_method1("asarray", (t, "float64"))?
            .call_method0("ravel")?;
        let ts = ts.extract::<PyReadonlyArray1<'_, f64>>()?;
        let ts = ts.as_array();
        let (n, m) = (self.n, ts.len());
        let mut flat = vec![0.0; n * m];
        let mut y = vec![0.0; n];
        for (j, &tj) in ts.iter().enumerate() {
            self.inner.eval_into(tj, &mut y);
            for (i, &v) in y.iter().enumerate() {
                flat[i * m + j] = v;
            }
        }
        Ok(PyArray1::from_vec(py, flat).reshape([n, m])?.into_any())
    }

    /// The first and last time covered.
    #[getter]
    fn t_min(&self) -> Option<f64> {
        self.inner.span().map(|(a, b)| a.min(b))
    }

    #[getter]
    fn t_max(&self) -> Option<f64> {
        self.inner.span().map(|(a, b)| a.max(b))
    }

    /// The number of steps held.
    #[getter]
    fn n_segments(&self) -> usize {
        self.inner.steps()
    }

    /// Pickles as its stored numbers (read back on `Vec` states: the same values).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = self.inner.to_parts();
        let rebuild = py
            .import("tangent_ode._core")?
            .getattr("_dense_from_parts")?;
        let args = (p.start, p.starts, p.ends, p.lengths, p.values);
        Ok((rebuild, args).into_pyobject(py)?.into_any())
    }
}

/// A pickled dense output back (`DenseOutput.__reduce__`).
#[pyfunction]
fn _dense_from_parts(
    start: Vec<f64>, starts: Vec<f64>, ends: Vec<f64>, lengths: Vec<f64>, values: Vec<f64>,
) -> PyResult<Dense> {
    let n = start.len();
    let parts = ode::DenseParts {
        start,
        starts,
        ends,
        lengths,
        values,
    };
    let inner = ode::DenseOutput::from_parts(parts).map_err(value_error)?;
    Ok(Dense {
        inner: Box::new(inner),
        n,
    })
}

/// Runs a scene file's text to its end: the particle table (the command line's
/// `particles.csv`) as one (rows, columns) array per frame, with the columns' names and
/// the frames' times. The simulation runs without the GIL. A scene that fails to parse
/// raises `ValueError` naming the key and line; a run that fails mid-way returns the
/// frames computed before, with `status = -1` and the message.
#[pyfunction]
#[pyo3(signature = (text, seed, integrator))]
fn run_scene<'py>(
    py: Python<'py>, text: &str, seed: Option<u64>, integrator: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut sc = particles::scene::parse(text, integrator, seed).map_err(value_error)?;
    let columns = sc.table_columns();
    let width = columns.len();
    let nframes = (sc.duration * sc.fps).round() as usize;
    let dt = 1.0 / sc.fps;
    let (tables, times, failure) = py.detach(|| {
        let (mut tables, mut times) = (Vec::with_capacity(nframes + 1), Vec::new());
        for frame in 0..=nframes {
            if frame > 0 {
                if let Err(e) = sc.sim.frame(dt) {
                    let t = ode::shortest(sc.sim.t());
                    return (tables, times, Some(format!("frame {frame} (t = {t}): {e}")));
                }
            }
            let mut flat = Vec::new();
            sc.table_rows(frame, |row| flat.extend_from_slice(row));
            tables.push(flat);
            times.push(sc.sim.t());
        }
        (tables, times, None)
    });
    let frames = PyList::empty(py);
    for flat in tables {
        let rows = flat.len() / width;
        frames.append(PyArray1::from_vec(py, flat).reshape([rows, width])?)?;
    }
    let d = PyDict::new(py);
    d.set_item("columns", columns)?;
    d.set_item("frames", frames)?;
    d.set_item("t", PyArray1::from_vec(py, times))?;
    d.set_item("status", if failure.is_some() { -1 } else { 0 })?;
    d.set_item(
        "message",
        failure.unwrap_or_else(|| "The scene ran to its end.".into()),
    )?;
    Ok(d)
}

/// A method's linear stability: the facts of `tangent study stability` (axis
/// intervals, A- and L-stability, BDF's A(α)) and, for a Runge–Kutta method, |R(z)|
/// on an `nx` × `ny` grid over `re` × `im` (rows along Im z) for a contour plot; for
/// BDF-k its boundary locus (2,001 points) instead.
#[pyfunction]
#[pyo3(signature = (method, re, im, nx, ny))]
fn stability<'py>(
    py: Python<'py>, method: &str, re: (f64, f64), im: (f64, f64), nx: usize, ny: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use num_complex::Complex64;
    use ode::analysis::stability::{bdf_boundary, Subject};
    let subject = Subject::by_name(method).map_err(PyValueError::new_err)?;
    let f = subject.facts(method);
    let d = dict!(py,
        "name" => &f.name, "order" => f.order, "stages" => f.stages,
        "real_interval" => f.real_interval, "imag_interval" => f.imag_interval,
        "a_stable" => f.a_stable, "l_stable" => f.l_stable,
        "alpha_degrees" => f.alpha_degrees,
    );
    let increasing = |(a, b): (f64, f64)| a < b && (b - a).is_finite();
    if nx < 2 || ny < 2 || !increasing(re) || !increasing(im) {
        return Err(PyValueError::new_err(format!(
            "the grid needs re[0] < re[1], im[0] < im[1] and at least 2 points each way (got re = {re:?}, im = {im:?}, {nx} × {ny})"
        )));
    }
    let axis = |(a, b): (f64, f64), n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let (xs, ys) = (axis(re, nx), axis(im, ny));
    match &subject {
        Subject::Bdf(k) => {
            let locus: Vec<Complex64> = (0..=2000)
                .map(|i| bdf_boundary(*k, std::f64::consts::TAU * i as f64 / 2000.0))
                .collect();
            let re: Vec<f64> = locus.iter().map(|z| z.re).collect();
            let im: Vec<f64> = locus.iter().map(|z| z.im).collect();
            d.set_item("locus_re", PyArray1::from_vec(py, re))?;
            d.set_item("locus_im", PyArray1::from_vec(py, im))?;
            d.set_item("abs_r", py.None())?;
        }
        Subject::RungeKutta { .. } => {
            let grid: Vec<f64> = py.detach(|| {
                ys.iter()
                    .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
                    .map(|(x, y)| {
                        subject
                            .r(Complex64::new(x, y))
                            .map_or(f64::NAN, |r| r.norm())
                    })
                    .collect()
            });
            d.set_item("abs_r", PyArray1::from_vec(py, grid).reshape([ny, nx])?)?;
        }
    }
    d.set_item("re", PyArray1::from_vec(py, xs))?;
    d.set_item("im", PyArray1::from_vec(py, ys))?;
    Ok(d)
}

/// Work against precision of typed equations, measured in Rust: every method over
/// `rtols` (atol = eta·rtol; fixed-step methods over `steps` equal steps), each run's
/// end-point error against `reference` (or, without one, the end of a vern9 / radau5
/// run at rtol 1e-13 / 1e-12), L2 error over 100 times, median time, f evaluations.
#[pyfunction]
#[pyo3(signature = (equations, params, t0, t1, y0, methods, rtols, steps, eta, reference, stiff, budget))]
#[allow(clippy::too_many_arguments)]
fn work_precision<'py>(
    py: Python<'py>, equations: Vec<String>, params: Vec<(String, f64)>, t0: f64, t1: f64,
    y0: Bound<'py, PyAny>, methods: Vec<String>, rtols: Vec<f64>, steps: Vec<usize>, eta: f64,
    reference: Option<Vec<f64>>, stiff: bool, budget: f64,
) -> PyResult<Bound<'py, PyList>> {
    use ode::analysis::work_precision::{reference as make_reference, study, ReferenceMethod};
    let (names, values): (Vec<String>, Vec<f64>) = params.into_iter().unzip();
    let c = compile(&equations, &names)?;
    let y0 = typed_initial(&c, &y0)?;
    if let Some(r) = &reference {
        if r.len() != y0.len() {
            return Err(PyValueError::new_err(format!(
                "reference has {} values for {} equations",
                r.len(),
                y0.len()
            )));
        }
    }
    let ms = methods
        .iter()
        .map(|m| {
            ode::Method::by_name(
                SCIPY_NAMES
                    .iter()
                    .find(|(s, _)| s == m)
                    .map_or(m.as_str(), |(_, t)| t),
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(value_error)?;
    c.system_with(&values).map_err(|e| value_error(e.0))?;
    let make = || c.system_with(&values).expect("checked above");
    let how = if stiff {
        ReferenceMethod::stiff(eta)
    } else {
        ReferenceMethod::nonstiff()
    };
    let runs = py
        .detach(|| {
            let r = make_reference(make, t0, &y0, t1, reference.as_deref(), how)?;
            Ok::<_, ode::SolveError>(study(
                &ms,
                make,
                t0,
                &y0,
                t1,
                eta,
                &rtols,
                &steps,
                &r,
                budget,
                |_, _| {},
            ))
        })
        .map_err(|e| value_error(format!("the reference solve failed: {e}")))?;
    let out = PyList::empty(py);
    for r in runs {
        out.append(dict!(py,
            "method" => r.method, "rtol" => r.rtol, "atol" => r.atol, "h" => r.h,
            "error" => r.error, "error_l2" => r.error_l2, "seconds" => r.wall_seconds,
            "nfev" => r.rhs_evals, "status" => r.status,
        ))?;
    }
    Ok(out)
}

/// SciPy's method names and the Tangent methods they run: the one table, which the
/// Python side reads as `SCIPY_METHODS`.
const SCIPY_NAMES: [(&str, &str); 6] = [
    ("RK45", "dopri5"),
    ("RK23", "bs3"),
    ("DOP853", "dop853"),
    ("Radau", "radau5"),
    ("BDF", "bdf"),
    ("LSODA", "auto"),
];

/// Every method: name, family, order, stages, implicit, adaptive, dense-output order.
#[pyfunction]
fn methods(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let out = PyList::empty(py);
    for m in ode::Method::all() {
        let i = m.info();
        out.append(dict!(py,
            "name" => i.name, "family" => i.family, "order" => i.order,
            "embedded_order" => i.embedded_order, "stages" => i.stages,
            "implicit" => i.implicit, "adaptive" => i.adaptive, "system" => i.system,
            "dense_order" => i.dense_order,
        ))?;
    }
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve_callbacks, m)?)?;
    m.add_function(wrap_pyfunction!(solve_text, m)?)?;
    m.add_function(wrap_pyfunction!(solve_ensemble, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(_dense_from_parts, m)?)?;
    m.add_function(wrap_pyfunction!(run_scene, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(work_precision, m)?)?;
    m.add_class::<Dense>()?;
    let names = PyDict::new(m.py());
    for (scipy, ours) in SCIPY_NAMES {
        names.set_item(scipy, ours)?;
    }
    m.add("SCIPY_METHODS", names)?;
    Ok(())
}
