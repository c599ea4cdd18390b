//! `tangent study stability`: regions, axis intervals, A-/L-stability, BDF's A(α).

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study stability`.
#[derive(Args, Debug)]
pub struct StabilityArgs {
    /// Methods, comma-separated: any Runge–Kutta method of `tangent methods`, or bdf1..bdf6.
    #[arg(long, value_delimiter = ',', default_values_t = ["euler".to_string(), "heun".to_string(), "rk3".to_string(), "rk4".to_string(), "dopri5".to_string()])]
    pub method: Vec<String>,
    /// Output format (`none`: only the plot).
    #[arg(long, default_value = "json", value_parser = ["json", "csv", "none"])]
    pub format: String,
    /// Plot the stability regions into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

enum Subject {
    /// A Runge–Kutta method, explicit or implicit: (A, b, order).
    Rk(Vec<Vec<f64>>, Vec<f64>, u32),
    Bdf(usize),
}

/// One method's stability facts, as the spec's JSON row.
struct Row {
    name: String,
    order: u32,
    stages: usize,
    real: Option<f64>,
    imag: Option<f64>,
    a_stable: bool,
    l_stable: bool,
    alpha: Option<f64>,
}

fn subject(name: &str) -> Result<Subject, Outcome> {
    if let Some(k) = name
        .strip_prefix("bdf")
        .and_then(|k| k.parse::<usize>().ok())
    {
        if (1..=6).contains(&k) {
            return Ok(Subject::Bdf(k));
        }
        return Err(Outcome::BadInput(format!(
            "--method {name}: BDF is zero-stable only for orders 1..6"
        )));
    }
    let m = ode::Method::by_name(name).map_err(|e| Outcome::BadInput(e.to_string()))?;
    match m {
        ode::Method::Explicit(t) => Ok(Subject::Rk(t.rk.a_matrix(), t.rk.b.to_vec(), t.rk.order)),
        ode::Method::Implicit(s) => s
            .runge_kutta()
            .map(|(a, b)| Subject::Rk(a, b, s.order))
            .ok_or_else(|| {
                Outcome::BadInput(format!(
                    "--method {name}: not a Runge-Kutta method (for the BDF family ask for bdf1..bdf6; `bdf` expands to bdf1..bdf5)"
                ))
            }),
        _ => Err(Outcome::BadInput(format!("--method {name}: not a Runge-Kutta method"))),
    }
}

fn analyse(name: &str, s: &Subject) -> Row {
    match s {
        Subject::Rk(a, b, order) => {
            let st = stiffness(a, b);
            Row {
                name: name.to_string(),
                order: *order,
                stages: b.len(),
                real: if st.a_stable {
                    None
                } else {
                    real_interval_ab(a, b)
                },
                imag: if st.a_stable {
                    None
                } else {
                    imag_interval_ab(a, b)
                },
                a_stable: st.a_stable,
                l_stable: st.l_stable,
                alpha: None,
            }
        }
        Subject::Bdf(k) => {
            let alpha = bdf_alpha_degrees(*k);
            let a_stable = alpha.is_some_and(|a| (a - 90.0).abs() < 1e-6);
            Row {
                name: name.to_string(),
                order: *k as u32,
                stages: 1,
                real: None,
                imag: None,
                a_stable,
                // BDF's R(∞) is 0 (the locus never reaches ∞): L-stable where A-stable.
                l_stable: a_stable,
                alpha,
            }
        }
    }
}

pub(super) fn stability(a: StabilityArgs) -> Result<(), Outcome> {
    // `bdf` (the variable-order method) stands for the formulas it uses, BDF1..BDF5.
    let names: Vec<String> = a
        .method
        .iter()
        .flat_map(|n| match n.trim() {
            "bdf" => (1..=5).map(|k| format!("bdf{k}")).collect::<Vec<_>>(),
            other => vec![other.to_string()],
        })
        .collect();
    let subjects: Vec<(String, Subject)> = names
        .iter()
        .map(|n| subject(n).map(|s| (n.clone(), s)))
        .collect::<Result<_, _>>()?;
    let rows: Vec<Row> = subjects.iter().map(|(n, s)| analyse(n, s)).collect();
    if a.format == "none" {
        // Plot only (tangent demo).
    } else if a.format == "json" {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                let mut o = serde_json::json!({
                    "name": r.name, "order": r.order, "stages": r.stages,
                    "real_interval": r.real, "imag_interval": r.imag,
                    "a_stable": r.a_stable, "l_stable": r.l_stable,
                });
                if let Some(al) = r.alpha {
                    o["alpha_degrees"] = al.into();
                }
                o
            })
            .collect();
        say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
    } else {
        say!("name,order,stages,real_interval,imag_interval,a_stable,l_stable,alpha_degrees")?;
        for r in &rows {
            let (real, imag, alpha) = (cell(r.real), cell(r.imag), cell(r.alpha));
            let (name, order, stages) = (&r.name, r.order, r.stages);
            let (a, l) = (r.a_stable, r.l_stable);
            say!("{name},{order},{stages},{real},{imag},{a},{l},{alpha}")?;
        }
    }
    if let Some(p) = &a.plot {
        plot_regions(p, &subjects, &rows).map_err(Outcome::BadInput)?;
    }
    Ok(())
}

fn plot_regions(
    path: &std::path::Path, subjects: &[(String, Subject)], rows: &[Row],
) -> Result<(), String> {
    use crate::plot::{Region, RegionShape};
    let regions: Vec<Region> = subjects
        .iter()
        .zip(rows)
        .map(|((name, s), row)| Region {
            label: label(name, row),
            shape: match s {
                Subject::Rk(a, b, _) => RegionShape::RungeKutta { a, b },
                Subject::Bdf(k) => RegionShape::Locus(
                    (0..=2000)
                        .map(|i| bdf_boundary(*k, std::f64::consts::TAU * i as f64 / 2000.0))
                        .map(|z| (z.re, z.im))
                        .collect(),
                ),
            },
            real: row.real,
            imag: row.imag,
            a_stable: row.a_stable && row.alpha.is_none(),
        })
        .collect();
    // The BDF remark only where a BDF locus is drawn.
    let title = if subjects.iter().any(|(_, s)| matches!(s, Subject::Bdf(_))) {
        "Stability regions |R(z)| ≤ 1 (BDF: outside its boundary locus)"
    } else {
        "Stability regions |R(z)| ≤ 1"
    };
    crate::plot::regions(path, title, &regions)
}

fn label(name: &str, r: &Row) -> String {
    match (r.alpha, r.real, r.imag) {
        (Some(a), _, _) => format!("{name}: A({a:.2}°)"),
        (None, Some(x), Some(y)) => format!("{name}: real {x:.4}, imag ±{y:.4}"),
        (None, Some(x), None) => format!("{name}: real {x:.4}"),
        _ if r.l_stable => format!("{name}: A- and L-stable"),
        _ if r.a_stable => format!("{name}: A-stable, not L-stable"),
        _ => name.to_string(),
    }
}
