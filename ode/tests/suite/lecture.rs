//! The lecture's analytic cases as tests (MIT 6.837 particle-systems lecture).

use ode::{erk, solve, Integrator, Method, Options, Output};

fn euler_run(k: f64, h: f64, steps: usize) -> Vec<f64> {
    let f = move |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -k * x[0];
    let mut it = Integrator::new(
        &erk::EULER,
        ode::Problem::from_system(f, 0.0, h * steps as f64, vec![1.0]),
        &Options::fixed(h),
    )
    .unwrap();
    let mut xs = vec![1.0];
    while !it.finished() {
        it.step().unwrap();
        xs.push(it.y()[0]);
    }
    xs
}

#[test]
fn decay_matches_its_exponential() {
    let k = 3.0;
    let f = move |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -k * x[0];
    let ts: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
    for name in ["dopri5", "tsit5", "vern7", "dop853", "bs3"] {
        let sol = solve(
            &mut ode::Problem::from_system(f, 0.0, 2.0, vec![1.0]),
            Method::by_name(name).unwrap(),
            &Options::tol(1e-10, 1e-12).with_output(Output::At(ts.clone())),
        )
        .unwrap();
        for (t, y) in sol.t.iter().zip(&sol.y) {
            assert!((y[0] - (-k * t).exp()).abs() < 1e-8, "{name} at t = {t}");
        }
    }
}

#[test]
fn euler_on_decay_behaves_as_the_lecture_says() {
    let k = 10.0;
    // h < 1/k: monotone decay towards 0.
    let xs = euler_run(k, 0.5 / k, 40);
    assert!(xs.windows(2).all(|w| w[1] > 0.0 && w[1] < w[0]));
    // 1/k < h < 2/k: oscillates in sign while decaying.
    let xs = euler_run(k, 1.5 / k, 40);
    assert!(xs
        .windows(2)
        .all(|w| w[0] * w[1] < 0.0 && w[1].abs() < w[0].abs()));
    assert!(xs.last().unwrap().abs() < 1e-10);
    // h > 2/k: grows without bound (|1 − hk| = 1.5 per step).
    let xs = euler_run(k, 2.5 / k, 40);
    assert!(xs.windows(2).all(|w| (w[1] / w[0] + 1.5).abs() < 1e-12));
    assert!(xs.last().unwrap().abs() > 1e6);
}

#[test]
fn euler_spirals_out_on_the_rotation_field() {
    let f = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| {
        dx[0] = -x[1];
        dx[1] = x[0];
    };
    for h in [0.01, 0.1, 0.5, 1.0] {
        let mut it = Integrator::new(
            &erk::EULER,
            ode::Problem::from_system(f, 0.0, 50.0 * h, vec![1.0, 0.0]),
            &Options::fixed(h),
        )
        .unwrap();
        let mut r = 1.0f64;
        while !it.finished() {
            it.step().unwrap();
            let rn = it.y()[0].hypot(it.y()[1]);
            assert!((rn / r - (1.0 + h * h).sqrt()).abs() < 1e-12, "h = {h}");
            r = rn;
        }
    }
}

#[test]
fn damped_oscillator_regimes_match_closed_forms() {
    // a x'' + b x' + c x = 0, x(0) = 1, x'(0) = 0.
    let cases: [(f64, f64, f64); 3] = [(1.0, 5.0, 4.0), (1.0, 4.0, 4.0), (1.0, 0.4, 4.0)];
    for (a, b, c) in cases {
        let exact = move |t: f64| -> f64 {
            let disc = b * b - 4.0 * a * c;
            if disc > 0.0 {
                let (r1, r2) = (
                    (-b + disc.sqrt()) / (2.0 * a),
                    (-b - disc.sqrt()) / (2.0 * a),
                );
                // c1 + c2 = 1, r1 c1 + r2 c2 = 0.
                let c1 = -r2 / (r1 - r2);
                let c2 = r1 / (r1 - r2);
                c1 * (r1 * t).exp() + c2 * (r2 * t).exp()
            } else if disc == 0.0 {
                let r = -b / (2.0 * a);
                // (c1 + c2 t) e^{rt}: c1 = 1, c2 = −r.
                (1.0 - r * t) * (r * t).exp()
            } else {
                let (al, be) = (-b / (2.0 * a), (-disc).sqrt() / (2.0 * a));
                (al * t).exp() * ((be * t).cos() - al / be * (be * t).sin())
            }
        };
        let f = move |_t: f64, x: &[f64; 2], dx: &mut [f64; 2]| {
            dx[0] = x[1];
            dx[1] = -(b * x[1] + c * x[0]) / a;
        };
        let ts: Vec<f64> = (0..=50).map(|i| i as f64 * 0.2).collect();
        let sol = solve(
            &mut ode::Problem::from_system(f, 0.0, 10.0, [1.0, 0.0]),
            Method::by_name("dop853").unwrap(),
            &Options::tol(1e-12, 1e-14).with_output(Output::At(ts)),
        )
        .unwrap();
        for (t, y) in sol.t.iter().zip(&sol.y) {
            assert!(
                (y[0] - exact(*t)).abs() < 1e-9,
                "b² − 4ac = {} at t = {t}: {} vs {}",
                b * b - 4.0 * a * c,
                y[0],
                exact(*t)
            );
        }
    }
}

#[test]
fn backward_integration_retraces_forward() {
    let p = ode::problems::oscillator_problem();
    let m = Method::by_name("vern9").unwrap();
    let fwd = solve(
        &mut ode::Problem::from_system(p.system(), 0.0, 10.0, p.y0.clone()),
        m,
        &Options::tol(1e-12, 1e-14),
    )
    .unwrap();
    let back = solve(
        &mut ode::Problem::from_system(p.system(), 10.0, 0.0, fwd.y[0].clone()),
        m,
        &Options::tol(1e-12, 1e-14),
    )
    .unwrap();
    assert_eq!(back.t[0], 0.0);
    assert!((back.y[0][0] - 1.0).abs() < 1e-9 && back.y[0][1].abs() < 1e-9);
}

#[test]
fn substeps_land_on_the_output_grid() {
    // The lecture's many small steps per frame: 10 frames, 4 rk4 steps each.
    let f = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -x[0];
    let frames: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
    let sol = solve(
        &mut ode::Problem::from_system(f, 0.0, 1.0, vec![1.0]),
        Method::by_name("rk4").unwrap(),
        &Options::substeps(4)
            .clone()
            .with_output(Output::At(frames.clone())),
    )
    .unwrap();
    assert_eq!(sol.t, frames);
    assert_eq!(sol.stats.accepted, 40);
    // rk4 with h = 0.025: error ~1e-9.
    assert!((sol.y[10][0] - (-1.0f64).exp()).abs() < 1e-8);
}
