//! The stiff peers in this bench: diffsol (BDF, ESDIRK34, TR-BDF2, dense or sparse)
//! in process, and SUNDIALS CVODE (BDF with dense LU or KLU) built from the peer
//! harness and run as a subprocess per solve.

use crate::common::{Out, Row, Run, Solver};
use diffsol::{
    FaerSparseLU, FaerSparseMat, NalgebraLU, NalgebraMat, OdeBuilder, OdeEquations,
    OdeSolverMethod, OdeSolverStopReason, Op, Vector,
};
use ode::problems::Reference;
use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::process::Command;

/// J·v from the problem's analytic Jacobian (dense, or sparse over its pattern).
struct Jvp {
    dense: RefCell<Vec<f64>>,
    sparse: Option<(ode::Sparsity, RefCell<Vec<f64>>)>,
}

impl Jvp {
    fn new(p: &Reference) -> Self {
        let n = p.dim();
        Jvp {
            dense: RefCell::new(if p.jac.is_some() {
                vec![0.0; n * n]
            } else {
                Vec::new()
            }),
            sparse: p.sparsity.map(|f| {
                let s = f();
                let nnz = s.nnz();
                (s, RefCell::new(vec![0.0; nnz]))
            }),
        }
    }
    fn apply(&self, p: &Reference, t: f64, x: &[f64], v: &[f64], y: &mut [f64]) {
        let n = x.len();
        y.iter_mut().for_each(|e| *e = 0.0);
        if let Some(j) = p.jac {
            let mut a = self.dense.borrow_mut();
            j(t, x, &mut a);
            for c in 0..n {
                for r in 0..n {
                    y[r] += a[c * n + r] * v[c];
                }
            }
        } else if let (Some(j), Some((pat, vals))) = (p.sparse_jac, &self.sparse) {
            let mut vals = vals.borrow_mut();
            j(t, x, &mut vals);
            for c in 0..n {
                for k in pat.col_ptr()[c]..pat.col_ptr()[c + 1] {
                    y[pat.row_idx()[k]] += vals[k] * v[c];
                }
            }
        }
    }
}

fn step_to_end<'a, Eqn, S>(s: &mut S, t1: f64) -> Result<Vec<f64>, String>
where
    Eqn: OdeEquations<T = f64> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    s.set_stop_time(t1).map_err(|e| e.to_string())?;
    loop {
        match s.step().map_err(|e| e.to_string())? {
            OdeSolverStopReason::TstopReached => break,
            OdeSolverStopReason::InternalTimestep => {}
            OdeSolverStopReason::RootFound(..) => return Err("unexpected root".into()),
        }
    }
    Ok(s.state().y.clone_as_vec())
}

pub struct Diffsol {
    pub method: &'static str,
    pub sparse: bool,
}

/// Runs one diffsol method on a built problem (`$problem` from an `OdeBuilder`).
macro_rules! diffsol_finish {
    ($problem:expr, $LS:ty, $p:expr, $method:expr, $nf:expr) => {{
        let mut problem = $problem;
        problem.ode_options.max_number_timesteps = 100_000_000;
        let y = match $method {
            "bdf" => step_to_end(&mut problem.bdf::<$LS>().map_err(|e| e.to_string())?, $p.t1)?,
            "esdirk34" => step_to_end(
                &mut problem.esdirk34::<$LS>().map_err(|e| e.to_string())?,
                $p.t1,
            )?,
            "tr_bdf2" => step_to_end(
                &mut problem.tr_bdf2::<$LS>().map_err(|e| e.to_string())?,
                $p.t1,
            )?,
            m => return Err(format!("unknown diffsol method {m}")),
        };
        let jac = problem.eqn.rhs().statistics().number_of_matrix_evals;
        Ok(Out {
            y,
            rhs: $nf.get(),
            jac,
            ..Out::default()
        })
    }};
}

macro_rules! diffsol_run {
    ($M:ty, $LS:ty, $p:expr, $method:expr, $rtol:expr, $atol:expr) => {{
        let p: &Reference = $p;
        let nf = Cell::new(0usize);
        let jvp = Jvp::new(p);
        let (y0, n) = (p.y0.clone(), p.dim());
        let init = move |_q: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y0);
        let builder = OdeBuilder::<$M>::new()
            .rtol($rtol)
            .atol([$atol])
            .rhs_implicit(
                |x: &[f64], _q: &[f64], t: f64, y: &mut [f64]| {
                    nf.set(nf.get() + 1);
                    p.f(t, x, y)
                },
                |x: &[f64], _q: &[f64], t: f64, v: &[f64], y: &mut [f64]| jvp.apply(p, t, x, v, y),
            )
            .init(init, n);
        match p.mass.map(|m| m()) {
            // A mass matrix only where the problem has one: diffsol takes M·v products
            // (y = M·v + β·y) and treats M = I specially otherwise.
            Some(m) => {
                let entries: Vec<(usize, usize, f64)> = m.entries().collect();
                let mass = move |v: &[f64], _q: &[f64], _t: f64, beta: f64, y: &mut [f64]| {
                    y.iter_mut().for_each(|e| *e *= beta);
                    for &(r, c, a) in &entries {
                        y[r] += a * v[c];
                    }
                };
                let problem = builder.mass(mass).build().map_err(|e| e.to_string())?;
                diffsol_finish!(problem, $LS, p, $method, nf)
            }
            None => {
                let problem = builder.build().map_err(|e| e.to_string())?;
                diffsol_finish!(problem, $LS, p, $method, nf)
            }
        }
    }};
}

impl Solver for Diffsol {
    fn name(&self) -> String {
        format!(
            "diffsol-{}{}",
            self.method,
            if self.sparse { "-sparse" } else { "" }
        )
    }
    fn run(&self, p: &Reference, rtol: f64, atol: f64) -> Run {
        if self.sparse {
            diffsol_run!(
                FaerSparseMat<f64>,
                FaerSparseLU<f64>,
                p,
                self.method,
                rtol,
                atol
            )
        } else {
            diffsol_run!(
                NalgebraMat<f64>,
                NalgebraLU<f64>,
                p,
                self.method,
                rtol,
                atol
            )
        }
    }
}

// ------------------------------------------------------------------ CVODE (C harness)

/// Where SUNDIALS' headers and static libraries are: the system's, or Debian's
/// packages fetched into `dir/root` when the system has none.
fn sundials(dir: &Path) -> Result<(PathBuf, PathBuf), String> {
    let sysroot = dir.join("root");
    let lib = sysroot.join("usr/lib/x86_64-linux-gnu");
    Ok(if Path::new("/usr/include/cvode/cvode.h").exists() {
        (
            PathBuf::from("/usr/include"),
            PathBuf::from("/usr/lib/x86_64-linux-gnu"),
        )
    } else {
        if !lib.join("libsundials_cvode.a").exists() {
            // Debian's libsundials-dev does not install here (its MPI/HDF5 dependencies
            // clash with the machine's libcurl), but its static libraries are all the
            // harness needs: fetch the packages and unpack them.
            let pkgs = [
                "libsundials-dev",
                "libsundials-cvode6",
                "libsundials-nvecserial6",
                "libsundials-sunlinsol3",
                "libsundials-sunmatrix4",
            ];
            let st = Command::new("apt-get")
                .arg("download")
                .args(pkgs)
                .current_dir(dir)
                .status()
                .map_err(|e| format!("apt-get: {e}"))?;
            if !st.success() {
                return Err("apt-get download of Debian's SUNDIALS packages failed".into());
            }
            for e in std::fs::read_dir(dir).map_err(|e| e.to_string())?.flatten() {
                if e.path().extension().is_some_and(|x| x == "deb") {
                    Command::new("dpkg")
                        .arg("-x")
                        .arg(e.path())
                        .arg(&sysroot)
                        .status()
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        (sysroot.join("usr/include"), lib.clone())
    })
}

/// Builds `shared/peers/cvode` against Debian's SUNDIALS static libraries; the path of
/// the binary, or why it could not be built.
pub fn build_cvode() -> Result<PathBuf, String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/peers/cvode");
    if !src.join("bench_cvode.c").exists() {
        return Err(format!("no harness source at {}", src.display()));
    }
    if !Path::new("/usr/include/suitesparse/klu.h").exists() {
        return Err("KLU headers missing: apt-get install libsuitesparse-dev".into());
    }
    let libs = [
        "cvode",
        "sunlinsolklu",
        "sunlinsoldense",
        "sunmatrixsparse",
        "sunmatrixdense",
        "sunnonlinsolnewton",
        "sunnonlinsolfixedpoint",
        "nvecserial",
    ];
    let sources = [src.join("bench_cvode.c"), src.join("problems.c")];
    build_harness(
        "bench_cvode",
        &sources,
        &libs,
        &["-I/usr/include/suitesparse", "-lklu"],
    )
}

/// Builds this bench's SUNDIALS IDA harness (`benches/stiff/ida_dae.c`) against the
/// same SUNDIALS as the CVODE harness; the path of the binary, or why not.
pub fn build_ida() -> Result<PathBuf, String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/stiff/ida_dae.c");
    let libs = [
        "ida",
        "sunlinsoldense",
        "sunmatrixdense",
        "sunnonlinsolnewton",
        "nvecserial",
    ];
    build_harness("ida_dae", &[src], &libs, &[])
}

/// Compiles a C harness into `target/cvode/NAME` (once: an existing binary is reused)
/// against the SUNDIALS libraries `libs` (static, `libsundials_LIB.a`).
fn build_harness(
    name: &str, sources: &[PathBuf], libs: &[&str], extra: &[&str],
) -> Result<PathBuf, String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/cvode");
    let bin = dir.join(name);
    if bin.exists() {
        return Ok(bin);
    }
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let (inc, libdir) = sundials(&dir)?;
    let st = Command::new("gcc")
        .args(["-O2", "-march=native", "-o"])
        .arg(&bin)
        .args(sources)
        .arg(format!("-I{}", inc.display()))
        .args(
            libs.iter()
                .map(|n| libdir.join(format!("libsundials_{n}.a"))),
        )
        .args(extra)
        .arg("-lm")
        .status()
        .map_err(|e| format!("gcc: {e}"))?;
    if st.success() {
        Ok(bin)
    } else {
        Err(format!("gcc failed to build the {name} harness"))
    }
}

/// Rows of a C harness speaking shared/peers' protocol (`BIN SOLVER PROBLEM ETA RTOLS`,
/// one JSON object a tolerance), named `PREFIX-SOLVER`.
pub fn harness_rows(
    bin: &Path, prefix: &str, solver: &str, p: &Reference, rtols: &[f64],
) -> Vec<Row> {
    let pname = p.name.to_uppercase();
    let list: Vec<String> = rtols.iter().map(|r| format!("{r:e}")).collect();
    let out = Command::new(bin)
        .args([solver, &pname, &format!("{}", p.eta), &list.join(",")])
        .output();
    let mut rows = Vec::new();
    let Ok(out) = out else {
        return rows;
    };
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        let y: Vec<f64> = v["y"]
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default();
        let ok = v["status"] == "ok";
        let num = |k: &str| v[k].as_u64().unwrap_or(0) as usize;
        rows.push(Row {
            solver: format!("{prefix}-{solver}"),
            problem: p.name.to_string(),
            rtol: v["rtol"].as_f64().unwrap_or(f64::NAN),
            error: if ok {
                p.error(&y).unwrap_or(f64::NAN)
            } else {
                f64::NAN
            },
            seconds: v["t_median_s"].as_f64().unwrap_or(f64::NAN),
            out: Out {
                y,
                rhs: num("nfev"),
                jac: num("njev"),
                lu: num("nlu"),
                steps: num("steps"),
            },
            status: if ok {
                "ok".into()
            } else {
                v["status"].as_str().unwrap_or("failed").to_string()
            },
        });
    }
    rows
}
