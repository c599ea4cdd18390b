//! Studies and scenes: stability facts, work against precision, the method list, and
//! a particle scene's table.

use super::*;
/// Runs a scene file's text to its end: the particle table (the command line's
/// `particles.csv`) as one (rows, columns) array per frame, with the columns' names and
/// the frames' times. The simulation runs without the GIL. A scene that fails to parse
/// raises `ValueError` naming the key and line; a run that fails mid-way returns the
/// frames computed before, with `status = -1` and the message.
#[pyfunction]
#[pyo3(signature = (text, seed, integrator))]
pub(crate) fn run_scene<'py>(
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
/// on an `nx` × `ny` grid over `re` × `im` (rows along Im z) for a contour plot (for
/// `adams1` … `adams12` the spectral radius of the step); for BDF-k its boundary locus
/// (2,001 points) instead.
#[pyfunction]
#[pyo3(signature = (method, re, im, nx, ny))]
pub(crate) fn stability<'py>(
    py: Python<'py>, method: &str, re: (f64, f64), im: (f64, f64), nx: usize, ny: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use num_complex::Complex64;
    use ode::analysis::stability::{adams_spectral_radius, bdf_boundary, Subject};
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
        Subject::RungeKutta { .. } | Subject::Adams(_) => {
            // |R(z)|, or for Adams the spectral radius of its step (|R| at order 1).
            let grid: Vec<f64> = py.detach(|| {
                ys.iter()
                    .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
                    .map(|(x, y)| {
                        let z = Complex64::new(x, y);
                        match &subject {
                            Subject::Adams(k) => adams_spectral_radius(*k, z),
                            _ => subject.r(z).map_or(f64::NAN, |r| r.norm()),
                        }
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
pub(crate) fn work_precision<'py>(
    py: Python<'py>, equations: Vec<String>, params: Vec<(String, f64)>, t0: f64, t1: f64,
    y0: Bound<'py, PyAny>, methods: Vec<String>, rtols: Vec<f64>, steps: Vec<usize>, eta: f64,
    reference: Option<Vec<f64>>, stiff: bool, budget: f64,
) -> PyResult<Bound<'py, PyList>> {
    use ode::analysis::work_precision::{reference as make_reference, ReferenceMethod};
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
    // The Python side has mapped SciPy's names already.
    let ms = methods
        .iter()
        .map(|m| ode::Method::by_name(m))
        .collect::<Result<Vec<_>, _>>()
        .map_err(value_error)?;
    // Checked once here, so that each run's system is built infallibly.
    c.system_with(&values).map_err(|e| value_error(e.0))?;
    let make = || {
        c.system_with(&values)
            .expect("the parameter count was checked above")
    };
    let how = if stiff {
        ReferenceMethod::stiff(eta)
    } else {
        ReferenceMethod::nonstiff()
    };
    let runs = py
        .detach(|| {
            let r = make_reference(make, t0, &y0, t1, reference.as_deref(), how)?;
            let sweep = Sweep {
                methods: &ms,
                make: &make,
                t0,
                y0: &y0,
                t1,
                eta,
                rtols: &rtols,
                steps: &steps,
                reference: &r,
                budget,
            };
            // Timed on the state type `solve_ivp` runs the same equations on.
            Ok::<_, ode::SolveError>(ode::by_size!(y0.len(), sweep_on(&sweep)))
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

/// A work-precision sweep over typed equations, as every state type's run takes it.
struct Sweep<'a, 'c> {
    methods: &'a [ode::Method],
    make: &'a dyn Fn() -> tangent_expr::TypedSystem<'c>,
    t0: f64,
    y0: &'a [f64],
    t1: f64,
    eta: f64,
    rtols: &'a [f64],
    steps: &'a [usize],
    reference: &'a ode::analysis::work_precision::Reference,
    budget: f64,
}

/// The sweep on the state type S (a static array up to 8 unknowns).
fn sweep_on<S: ode::FromSlice<f64>>(s: &Sweep<'_, '_>) -> Vec<ode::analysis::work_precision::Run> {
    ode::analysis::work_precision::study(
        s.methods,
        s.make,
        s.t0,
        &S::from_slice(s.y0),
        s.t1,
        s.eta,
        s.rtols,
        s.steps,
        s.reference,
        s.budget,
        |_, _| {},
    )
}

/// SciPy's method names and the Tangent methods they run: the one table, which the
/// Python side reads as `SCIPY_METHODS`.
pub(crate) const SCIPY_NAMES: [(&str, &str); 6] = [
    ("RK45", "dopri5"),
    ("RK23", "bs3"),
    ("DOP853", "dop853"),
    ("Radau", "radau5"),
    ("BDF", "bdf"),
    ("LSODA", "auto"),
];

/// Every method: name, family, order, stages, implicit, adaptive, dense-output order.
#[pyfunction]
pub(crate) fn methods(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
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
