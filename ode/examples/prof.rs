use ode::{problems, solve, Method, Options};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let p = problems::by_name(&a[1]).unwrap();
    let m = Method::by_name(&a[2]).unwrap();
    let rtol: f64 = a[3].parse().unwrap();
    let reps: usize = a[4].parse().unwrap();
    let t = std::time::Instant::now();
    let mut e = 0.0;
    for _ in 0..reps {
        let s = solve(
            &mut ode::Problem::from_system(p.full_system(), 0.0, p.t1, p.y0.clone()),
            m,
            &Options::tol(rtol, rtol * p.eta),
        )
        .unwrap();
        e = p.error(&s.y[0]).unwrap();
    }
    println!(
        "{:.4} ms/solve, err {e:e}",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
}
