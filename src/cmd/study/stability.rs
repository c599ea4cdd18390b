//! `tangent study stability`: regions, axis intervals, A-/L-stability, BDF's A(α), and
//! the regions of the Adams method at each order.

#[allow(unused_imports)]
use super::*;
use ode::analysis::stability::{stability_function_ab, Facts, Subject};

/// Arguments of `tangent study stability`.
#[derive(Args, Debug)]
pub struct StabilityArgs {
    /// Methods, comma-separated: any Runge–Kutta method of `tangent methods`, bdf1..bdf6,
    /// or adams1..adams12 (`bdf` stands for bdf1..bdf5, `adams` for adams1..adams6).
    #[arg(long, value_delimiter = ',', default_values_t = ["euler".to_string(), "heun".to_string(), "rk3".to_string(), "rk4".to_string(), "dopri5".to_string()])]
    pub method: Vec<String>,
    /// Output format (`none`: only the plot).
    #[arg(long, default_value = "json", value_parser = ["json", "csv", "none"])]
    pub format: String,
    /// Plot the stability regions into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

fn subject(name: &str) -> Result<Subject, Outcome> {
    Subject::by_name(name).map_err(|e| Outcome::BadInput(format!("--method {e}")))
}

pub(super) fn stability(a: StabilityArgs) -> Result<(), Outcome> {
    // `bdf` (the variable-order method) stands for the formulas it uses, BDF1..BDF5;
    // `adams` for its first six orders (a legend of twelve would reuse colours).
    let names: Vec<String> = a
        .method
        .iter()
        .flat_map(|n| match n.trim() {
            "bdf" => (1..=5).map(|k| format!("bdf{k}")).collect::<Vec<_>>(),
            "adams" => (1..=6).map(|k| format!("adams{k}")).collect::<Vec<_>>(),
            other => vec![other.to_string()],
        })
        .collect();
    let subjects: Vec<(String, Subject)> = names
        .iter()
        .map(|n| subject(n).map(|s| (n.clone(), s)))
        .collect::<Result<_, _>>()?;
    let rows: Vec<Facts> = subjects.iter().map(|(n, s)| s.facts(n)).collect();
    if a.format == "none" {
        // Plot only (tangent demo).
    } else if a.format == "json" {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                let mut o = serde_json::json!({
                    "name": r.name, "order": r.order, "stages": r.stages,
                    "real_interval": r.real_interval, "imag_interval": r.imag_interval,
                    "a_stable": r.a_stable, "l_stable": r.l_stable,
                });
                if let Some(al) = r.alpha_degrees {
                    o["alpha_degrees"] = al.into();
                }
                o
            })
            .collect();
        say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
    } else {
        say!("name,order,stages,real_interval,imag_interval,a_stable,l_stable,alpha_degrees")?;
        for r in &rows {
            let (real, imag, alpha) = (
                cell(r.real_interval),
                cell(r.imag_interval),
                cell(r.alpha_degrees),
            );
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
    path: &std::path::Path, subjects: &[(String, Subject)], rows: &[Facts],
) -> Result<(), String> {
    use crate::plot::{Region, RegionShape};
    // Runge–Kutta methods with one stability function (midpoint and heun: both
    // 1 + z + z²/2) have one region: drawn once, named for all of them, so that no
    // boundary hides another unnamed. R is compared at points spread over the plane.
    let probe = [
        (-1.0, 1.0),
        (-2.5, 0.5),
        (0.3, 2.0),
        (-0.7, -1.3),
        (1.5, 0.2),
    ];
    let r_at = |s: &Subject| -> Option<Vec<ode::analysis::Complex64>> {
        match s {
            Subject::RungeKutta { a, b, .. } => Some(
                probe
                    .iter()
                    .map(|&(x, y)| stability_function_ab(a, b, ode::analysis::Complex64::new(x, y)))
                    .collect(),
            ),
            Subject::Bdf(_) | Subject::Adams(_) => None,
        }
    };
    let same = |p: &[ode::analysis::Complex64], q: &[ode::analysis::Complex64]| {
        p.iter()
            .zip(q)
            .all(|(u, v)| (u - v).norm() <= 1e-12 * u.norm().max(1.0))
    };
    // Each kept region with its R at the probe points (None for BDF).
    type Kept<'a> = (
        String,
        &'a Subject,
        &'a Facts,
        Option<Vec<ode::analysis::Complex64>>,
    );
    let mut kept: Vec<Kept> = Vec::new();
    for ((name, s), row) in subjects.iter().zip(rows) {
        let r = r_at(s);
        let twin = r.as_ref().and_then(|r| {
            kept.iter_mut()
                .find(|k| k.3.as_ref().is_some_and(|v| same(v, r)))
        });
        match twin {
            Some(k) => k.0 = format!("{} = {name}", k.0),
            None => kept.push((name.clone(), s, row, r)),
        }
    }
    let regions: Vec<Region> = kept
        .into_iter()
        .map(|(name, s, row, _)| Region {
            label: label(&name, row),
            shape: match s {
                Subject::RungeKutta { a, b, .. } => RegionShape::RungeKutta { a, b },
                Subject::Bdf(k) => RegionShape::Locus(
                    (0..=2000)
                        .map(|i| bdf_boundary(*k, std::f64::consts::TAU * i as f64 / 2000.0))
                        .map(|z| (z.re, z.im))
                        .collect(),
                ),
                Subject::Adams(k) => RegionShape::Adams(*k),
            },
            real: row.real_interval,
            imag: row.imag_interval,
            a_stable: row.a_stable && row.alpha_degrees.is_none(),
        })
        .collect();
    // The multistep remarks only where such a region is drawn.
    let mut remarks = Vec::new();
    if subjects.iter().any(|(_, s)| matches!(s, Subject::Bdf(_))) {
        remarks.push("BDF: outside its boundary locus");
    }
    if subjects.iter().any(|(_, s)| matches!(s, Subject::Adams(_))) {
        remarks.push("Adams: every root of its step inside the unit circle");
    }
    let mut title = "Stability regions, shaded where |R(z)| ≤ 1".to_string();
    if !remarks.is_empty() {
        title = format!("{title} ({})", remarks.join("; "));
    }
    crate::plot::regions(path, &title, &regions)
}

fn label(name: &str, r: &Facts) -> String {
    match (r.alpha_degrees, r.real_interval, r.imag_interval) {
        (Some(a), _, _) => format!("{name}: A({a:.2}°)"),
        (None, Some(x), Some(y)) => format!("{name}: real {x:.4}, imag ±{y:.4}"),
        (None, Some(x), None) => format!("{name}: real {x:.4}"),
        _ if r.l_stable => format!("{name}: A- and L-stable"),
        _ if r.a_stable => format!("{name}: A-stable, not L-stable"),
        _ => name.to_string(),
    }
}
