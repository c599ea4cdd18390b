//! Scaling: dopri5 on x' = −x for n = 10^4 … 10^7, time per step per element against a
//! hand-fused loop doing the same arithmetic (the DOPRI5 stages with the derivative
//! folded into each stage pass and the error norm into the last, i.e. the
//! memory-bound limit of this arithmetic). Printed as a table with ratios and written
//! to `target/scaling.json`; criterion then times both at n = 10^6.
//!
//! `cargo bench --bench scaling`

use criterion::Criterion;
use ode::erk::DOPRI5;
use ode::{Integrator, Options};
use std::time::Instant;

const H: f64 = 1e-3;
const RTOL: f64 = 1e-6;
const ATOL: f64 = 1e-9;

fn rhs(_t: f64, x: &Vec<f64>, d: &mut Vec<f64>) {
    for (d, x) in d.iter_mut().zip(x) {
        *d = -x;
    }
}

/// Tangent: `steps` fixed dopri5 steps (the error estimate is still computed).
fn tangent(n: usize, steps: usize) -> (f64, f64) {
    let mut it = Integrator::new(
        &DOPRI5,
        ode::Problem::from_system(rhs, 0.0, H * steps as f64, vec![1.0; n]),
        &Options::fixed(H),
    )
    .unwrap();
    let t = Instant::now();
    let mut err = 0.0;
    while !it.finished() {
        it.step().unwrap();
        err += it.error_estimate();
    }
    let dt = t.elapsed().as_secs_f64();
    std::hint::black_box(err);
    (dt, it.y()[0])
}

/// The hand-fused DOPRI5 step for x' = −x.
struct Fused {
    y: Vec<f64>,
    ynew: Vec<f64>,
    k: [Vec<f64>; 7],
}

impl Fused {
    fn new(n: usize) -> Self {
        let y = vec![1.0; n];
        let mut k: [Vec<f64>; 7] = std::array::from_fn(|_| vec![0.0; n]);
        k[0].iter_mut().zip(&y).for_each(|(k, y)| *k = -y);
        Self {
            ynew: vec![0.0; n],
            y,
            k,
        }
    }

    fn step(&mut self, h: f64) -> f64 {
        let a = DOPRI5.rk.a;
        let e = DOPRI5.rk.btilde.unwrap();
        let n = self.y.len();
        for i in 1..6 {
            let (done, rest) = self.k.split_at_mut(i);
            let ki = &mut rest[0];
            let row = a[i];
            for j in 0..n {
                let mut acc = 0.0;
                for (l, &c) in row.iter().enumerate() {
                    acc += c * done[l][j];
                }
                ki[j] = -(self.y[j] + h * acc);
            }
        }
        // Last stage: y_new, f(y_new) (FSAL) and the error norm in one pass.
        let b = a[6];
        let (done, rest) = self.k.split_at_mut(6);
        let k7 = &mut rest[0];
        let mut err = 0.0;
        for j in 0..n {
            let mut acc = 0.0;
            for (l, &c) in b.iter().enumerate() {
                acc += c * done[l][j];
            }
            let yn = self.y[j] + h * acc;
            self.ynew[j] = yn;
            k7[j] = -yn;
            let mut est = e[6] * k7[j];
            for l in 0..6 {
                est += e[l] * done[l][j];
            }
            let sc = ATOL + RTOL * self.y[j].abs().max(yn.abs());
            let r = h * est / sc;
            err += r * r;
        }
        std::mem::swap(&mut self.y, &mut self.ynew);
        self.k.swap(0, 6);
        (err / n as f64).sqrt()
    }
}

fn fused(n: usize, steps: usize) -> (f64, f64) {
    let mut f = Fused::new(n);
    let t = Instant::now();
    let mut err = 0.0;
    for _ in 0..steps {
        err += f.step(H);
    }
    let dt = t.elapsed().as_secs_f64();
    std::hint::black_box(err);
    (dt, f.y[0])
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut rows = Vec::new();
    println!(
        "{:>10} {:>7} {:>16} {:>16} {:>7}",
        "n", "steps", "tangent ns/el/st", "fused ns/el/st", "ratio"
    );
    for n in [10_000usize, 100_000, 1_000_000, 10_000_000] {
        let steps = (200_000_000 / n).clamp(5, 2000);
        let reps = if n >= 10_000_000 { 3 } else { 5 };
        // Warm-up, then the median of `reps` runs of each, interleaved.
        let (_, y_t) = tangent(n, steps);
        let (_, y_f) = fused(n, steps);
        assert!(
            (y_t - y_f).abs() < 1e-12,
            "both compute the same solution: {y_t} vs {y_f}"
        );
        let mut tt = Vec::new();
        let mut tf = Vec::new();
        for _ in 0..reps {
            tt.push(tangent(n, steps).0);
            tf.push(fused(n, steps).0);
        }
        let per = |t: f64| t / (n * steps) as f64 * 1e9;
        let (a, b) = (per(median(tt)), per(median(tf)));
        println!("{n:>10} {steps:>7} {a:>16.3} {b:>16.3} {:>7.2}", a / b);
        rows.push(serde_json::json!({"n": n, "steps": steps, "tangent_ns_per_element_step": a, "fused_ns_per_element_step": b, "ratio": a / b}));
    }
    let _ = std::fs::create_dir_all("target");
    let _ = std::fs::write(
        "target/scaling.json",
        serde_json::to_string_pretty(&rows).unwrap_or_default(),
    );
    println!("wrote target/scaling.json");

    let mut c = Criterion::default().sample_size(10).configure_from_args();
    let mut g = c.benchmark_group("dopri5-decay-n1e6-10steps");
    g.bench_function("tangent", |b| b.iter(|| tangent(1_000_000, 10)));
    g.bench_function("hand-fused", |b| b.iter(|| fused(1_000_000, 10)));
    g.finish();
    c.final_summary();
}
