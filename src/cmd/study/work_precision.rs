//! `tangent study work-precision`: achieved error against time and f evaluations.

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study work-precision`.
#[derive(Args, Debug)]
pub struct WorkPrecisionArgs {
    /// The problem: built-in or typed equations.
    #[command(flatten)]
    pub input: ProblemArgs,
    /// Methods, comma-separated; fixed-step ones sweep their step instead of rtol.
    #[arg(long, value_delimiter = ',', default_values_t = ["dopri5".to_string(), "tsit5".to_string(), "vern7".to_string(), "dop853".to_string()])]
    pub methods: Vec<String>,
    /// Relative tolerances (atol = eta·rtol, eta the problem's error floor; 1 for --eq).
    #[arg(long, value_delimiter = ',', default_values_t = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12])]
    pub rtols: Vec<f64>,
    /// Step counts for fixed-step methods.
    #[arg(long, value_delimiter = ',', default_values_t = [100usize, 300, 1000, 3000, 10000, 30000])]
    pub steps: Vec<usize>,
    /// Seconds of repeated solves per configuration (the median is reported).
    #[arg(long, default_value_t = 0.05)]
    pub budget: f64,
    /// Output format (`none`: only the plot).
    #[arg(long, default_value = "json", value_parser = ["json", "csv", "none"])]
    pub format: String,
    /// Plot error against time and against rhs evaluations into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub(super) fn work_precision(a: WorkPrecisionArgs) -> Result<(), Outcome> {
    use crate::cmd::problem::bad;

    if a.rtols.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(bad("--rtols: every tolerance must be finite and > 0"));
    }
    if a.steps.contains(&0) {
        return Err(bad("--steps: step counts must be at least 1"));
    }
    if !(a.budget.is_finite() && a.budget >= 0.0) {
        return Err(bad("--budget must be finite and >= 0"));
    }
    let methods: Vec<ode::Method> = a
        .methods
        .iter()
        .map(|n| ode::Method::by_name(n.trim()).map_err(|e| bad(e.to_string())))
        .collect::<Result<_, _>>()?;
    let total: usize = methods
        .iter()
        .map(|m| {
            if m.is_adaptive() {
                a.rtols.len()
            } else {
                a.steps.len()
            }
        })
        .sum();
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut tick = |d: usize, _t: usize| bar.set_position(d as u64);
    let no_ref = |e: ode::SolveError| Outcome::of(&e, format!("reference solution: {e}"));
    let r = a.input.resolve("study")?;
    let refr = r.reference().map_err(no_ref)?;
    // Small problems run on static arrays, as the library's own benches do: on a Vec,
    // and through the dispatch over typed equations, an f evaluation of AREN cost 75 ns
    // against 45, and typed Lorenz solves took 2-2.6 times as long. PLEI's 28 unknowns
    // too, as the nonstiff bench has them.
    let sweep = Sweep {
        a: &a,
        methods: &methods,
        r: &r,
        refr: &refr,
    };
    let runs = match (&r.kind, r.y0.len()) {
        (Kind::Builtin(_), 28) => sweep.run::<[f64; 28]>(&mut tick),
        (_, n) => ode::by_size!(n, run_on(&sweep, &mut tick)),
    };
    let (name, source, shown) = (r.name.clone(), refr.source, r.shown.clone());
    bar.finish_and_clear();
    if a.format == "none" {
        // Plot only (tangent demo).
    } else if a.format == "json" {
        let rows: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                let num = |x: f64| if x.is_finite() { Some(x) } else { None };
                serde_json::json!({
                    "method": r.method, "rtol": r.rtol, "atol": r.atol, "h": r.h,
                    "error": num(r.error), "error_l2": num(r.error_l2),
                    "wall_seconds": num(r.wall_seconds), "rhs_evals": r.rhs_evals, "status": r.status,
                })
            })
            .collect();
        let doc = serde_json::json!({"problem": name, "reference": source, "runs": rows});
        say!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default())?;
    } else {
        say!("method,rtol,atol,h,error,error_l2,wall_seconds,rhs_evals,status")?;
        for r in &runs {
            let (rtol, atol, h) = (cell(r.rtol), cell(r.atol), cell(r.h));
            let (err, l2, secs) = (r.error, r.error_l2, r.wall_seconds);
            let m = r.method;
            say!(
                "{m},{rtol},{atol},{h},{err},{l2},{secs},{},{}",
                r.rhs_evals,
                r.status
            )?;
        }
    }
    if let Some(path) = &a.plot {
        let mut names: Vec<&str> = runs.iter().map(|r| r.method).collect();
        names.dedup();
        // One series a method over its successful runs, x chosen by `x`.
        let series =
            |x: fn(&ode::analysis::work_precision::Run) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
                names
                    .iter()
                    .map(|n| {
                        (
                            n.to_string(),
                            runs.iter()
                                .filter(|r| r.method == *n && r.status == "ok")
                                .map(|r| (x(r), r.error))
                                .collect(),
                        )
                    })
                    .collect()
            };
        let by_time = series(|r| r.wall_seconds);
        let by_evals = series(|r| r.rhs_evals as f64);
        use crate::plot::{layers, Axis, Panel};
        let panel = |x: &str, s: &[(String, Vec<(f64, f64)>)]| {
            Panel::new(Axis::log(x), Axis::log("end-point error"), layers(s))
        };
        crate::plot::figure(
            path,
            &format!(
                "{shown}: end-point error against run time and against f evaluations\nreference: {source}"
            ),
            (1500, 640),
            &[
                panel("wall time per solve [s]", &by_time),
                panel("f evaluations", &by_evals),
            ],
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}

/// What every run of a work-precision sweep shares, whatever the state type.
struct Sweep<'a> {
    a: &'a WorkPrecisionArgs,
    methods: &'a [ode::Method],
    r: &'a Resolved,
    refr: &'a ode::analysis::work_precision::Reference,
}

impl Sweep<'_> {
    /// The sweep on the state type S.
    fn run<S: ode::FromSlice<f64>>(
        &self, tick: &mut dyn FnMut(usize, usize),
    ) -> Vec<ode::analysis::work_precision::Run> {
        let (a, r) = (self.a, self.r);
        ode::analysis::work_precision::study(
            self.methods,
            || r.system(),
            r.t0,
            &S::from_slice(&r.y0),
            r.t1,
            r.eta,
            &a.rtols,
            &a.steps,
            self.refr,
            a.budget,
            tick,
        )
    }
}

/// [`Sweep::run`] as a function, for [`ode::by_size!`].
fn run_on<S: ode::FromSlice<f64>>(
    sweep: &Sweep<'_>, tick: &mut dyn FnMut(usize, usize),
) -> Vec<ode::analysis::work_precision::Run> {
    sweep.run::<S>(tick)
}
