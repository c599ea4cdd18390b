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
/// stage updates then skip the heap's indirections), `Vec` beyond ([`ode::by_size!`]).
trait Typed: ode::FromSlice<f64> + Send + Sync + 'static {}

impl<S: ode::FromSlice<f64> + Send + Sync + 'static> Typed for S {}

// After the macros: the modules use them.
mod callbacks;
mod studies;
mod typed;
use callbacks::*;
use studies::*;
use typed::*;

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
    /// Correct an inconsistent start of a differential-algebraic system.
    consistent_init: bool,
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
            consistent_init: false,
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
        o.consistent_initialisation = self.consistent_init;
        o
    }
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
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
