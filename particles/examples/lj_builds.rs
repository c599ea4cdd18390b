//! How often the in.lj neighbour list is rebuilt over 100 steps (a tuning aid).
use particles::forces::Force;
use particles::pair::LennardJones;
fn main() {
    let (mut x, l) = particles::init::lj_fluid(20, 0.8442, 1.44, 87287);
    let mut lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, Some([l; 3])).unwrap();
    let m = particles::Mass::Uniform(1.0);
    let mut f = vec![0.0; x.len() / 2];
    let h = 0.005;
    let t = std::time::Instant::now();
    for _ in 0..100 {
        f.iter_mut().for_each(|v| *v = 0.0);
        lj.add(0.0, 0, &x, &m, &mut f);
        for (b, a) in x.chunks_mut(6).zip(f.chunks(3)) {
            for k in 0..3 {
                b[3 + k] += h * a[k];
                b[k] += h * b[3 + k];
            }
        }
    }
    println!(
        "{} builds in 100 steps, {:.3} s",
        lj.builds(),
        t.elapsed().as_secs_f64()
    );
}
