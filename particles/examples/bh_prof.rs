//! One Barnes–Hut force evaluation on a Plummer sphere (a tuning aid):
//! `cargo run --release -p tangent-particles --example bh_prof -- 200000`.
use particles::forces::Force;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200_000);
    let mut rng = particles::emit::Rng::new(42);
    let x: Vec<f64> = particles::init::plummer(n, 1.0, 1.0, 1.0, &mut rng)
        .into_iter()
        .flat_map(|(p, v)| [p[0], p[1], p[2], v[0], v[1], v[2]])
        .collect();
    let m = particles::Mass::Uniform(1.0 / n as f64);
    let mut f = vec![0.0; 3 * n];
    let mut bh = particles::forces::NBody::barnes_hut(1.0, 1e-3, 0.5).unwrap();
    let t = std::time::Instant::now();
    bh.add(0.0, 0, &x, &m, &mut f);
    println!("N = {n}: {:.3} s", t.elapsed().as_secs_f64());
}
