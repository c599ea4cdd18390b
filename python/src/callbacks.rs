//! solve_ivp over Python callables: f, the Jacobian and events called with the GIL held,
//! the first exception they raise kept and raised again.

use super::*;
/// The first Python exception raised by a callback: later calls return NaN without
/// calling Python, so that the solve ends at once, and the exception is raised again.
pub(crate) struct Raised(RefCell<Option<PyErr>>);

impl Raised {
    pub(crate) fn new() -> Self {
        Self(RefCell::new(None))
    }
    pub(crate) fn keep(&self, e: PyErr) {
        let mut slot = self.0.borrow_mut();
        if slot.is_none() {
            *slot = Some(e);
        }
    }
    pub(crate) fn any(&self) -> bool {
        self.0.borrow().is_some()
    }
    pub(crate) fn take(&self) -> Option<PyErr> {
        self.0.borrow_mut().take()
    }
}

/// Copies what `fun` returned into `out`, accepting a float array of any layout, a
/// sequence of numbers, or, from a vectorised `fun`, an (n, 1) array.
pub(crate) fn read_vector(r: &Bound<'_, PyAny>, out: &mut [f64], what: &str) -> PyResult<()> {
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
pub(crate) fn state_array<'py>(
    py: Python<'py>, y: &[f64], column: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_slice(py, y);
    if column {
        Ok(a.reshape([y.len(), 1])?.into_any())
    } else {
        Ok(a.into_any())
    }
}

/// A Python event: g(t, y), with SciPy's `terminal` (a flag, or the number of
/// crossings that end the solve) and `direction` attributes.
pub(crate) struct PyEvent {
    g: Py<PyAny>,
    direction: ode::Direction,
    /// Crossings that end the solve (0: never).
    pub(crate) terminal: usize,
}

pub(crate) fn py_events(events: &Bound<'_, PyList>) -> PyResult<Vec<PyEvent>> {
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
pub(crate) fn library_events<'a, S: ode::State<f64>>(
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

/// solve_ivp with Python callables. `jac(t, y)` returns the n×n Jacobian (rows are
/// f's components).
#[pyfunction]
#[pyo3(signature = (fun, t0, t1, y0, method, t_eval, dense, events, vectorized, rtol, atol, jac, sparsity, first_step, max_step, min_step, mass=None, consistent_init=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_callbacks<'py>(
    py: Python<'py>, fun: Bound<'py, PyAny>, t0: f64, t1: f64, y0: Vec<f64>, method: &str,
    t_eval: Option<Vec<f64>>, dense: bool, events: Bound<'py, PyList>, vectorized: bool, rtol: f64,
    atol: Vec<f64>, jac: Option<Bound<'py, PyAny>>, sparsity: Option<Vec<(usize, usize)>>,
    first_step: Option<f64>, max_step: Option<f64>, min_step: Option<f64>, mass: Option<Vec<f64>>,
    consistent_init: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut s = Settings::new(
        method, t_eval, dense, rtol, atol, first_step, max_step, min_step,
    )?;
    s.consistent_init = consistent_init;
    let n = y0.len();
    // M column-major, as numpy's order="F" gives it.
    let mass = mass
        .map(|m| ode::problem::Mass::dense(n, &m))
        .transpose()
        .map_err(|e| PyValueError::new_err(format!("mass: {e}")))?;
    // The pattern (row, column) of the differenced Jacobian: one f evaluation per
    // colour of it instead of one per column.
    let pattern = sparsity
        .map(|e| ode::Sparsity::from_entries(n, &e))
        .transpose()
        .map_err(|e| PyValueError::new_err(format!("jac_sparsity: {e}")))?;
    let raised = Raised::new();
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
            if let Some(m) = mass {
                p = p.mass(m);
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
            if let Some(m) = mass {
                p = p.mass(m);
            }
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
pub(crate) fn read_matrix(m: &Bound<'_, PyAny>, out: &mut [f64], n: usize) -> PyResult<()> {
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
