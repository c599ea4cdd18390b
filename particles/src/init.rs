//! Initial configurations for many-particle scenes: an fcc lattice with Maxwell
//! velocities at a temperature (as LAMMPS's `lattice fcc` + `velocity create`), and a
//! Plummer sphere in equilibrium (Aarseth, Hénon & Wielen 1974) for star clusters.

use crate::emit::Rng;

/// Positions of an fcc lattice of `cells` unit cells of side `a` from `origin` (4 sites a
/// cell, cell by cell in x, then y, then z).
pub fn fcc(cells: [usize; 3], a: f64, origin: [f64; 3]) -> Vec<[f64; 3]> {
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut v = Vec::with_capacity(4 * cells[0] * cells[1] * cells[2]);
    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                for b in basis {
                    v.push([
                        origin[0] + a * (i as f64 + b[0]),
                        origin[1] + a * (j as f64 + b[1]),
                        origin[2] + a * (k as f64 + b[2]),
                    ]);
                }
            }
        }
    }
    v
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut Rng) -> f64 {
    let u1 = rng.uniform().max(1e-300);
    let u2 = rng.uniform();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Velocities of n particles of mass m at temperature T (k_B = 1): Gaussian, zero total
/// momentum, scaled so that Σ m v² = (3n − 3) T exactly.
pub fn maxwell(n: usize, temperature: f64, m: f64, rng: &mut Rng) -> Vec<[f64; 3]> {
    let mut v: Vec<[f64; 3]> = (0..n)
        .map(|_| [normal(rng), normal(rng), normal(rng)])
        .collect();
    if n == 0 {
        return v;
    }
    let mut mean = [0.0; 3];
    for p in &v {
        for k in 0..3 {
            mean[k] += p[k] / n as f64;
        }
    }
    let mut sum = 0.0;
    for p in &mut v {
        for k in 0..3 {
            p[k] -= mean[k];
            sum += m * p[k] * p[k];
        }
    }
    let dof = (3 * n).saturating_sub(3).max(1) as f64;
    let s = if sum > 0.0 {
        (dof * temperature / sum).sqrt()
    } else {
        0.0
    };
    for p in &mut v {
        for k in 0..3 {
            p[k] *= s;
        }
    }
    v
}

/// A Plummer sphere of n equal particles, total mass `mass`, scale radius a, with
/// gravitational constant g, in virial equilibrium: (position, velocity) about the
/// origin at rest. Radii beyond 10 a are redrawn.
pub fn plummer(n: usize, a: f64, mass: f64, g: f64, rng: &mut Rng) -> Vec<([f64; 3], [f64; 3])> {
    let iso = |r: f64, rng: &mut Rng| {
        let z = 2.0 * rng.uniform() - 1.0;
        let ph = std::f64::consts::TAU * rng.uniform();
        let s = (1.0 - z * z).max(0.0).sqrt();
        [r * s * ph.cos(), r * s * ph.sin(), r * z]
    };
    (0..n)
        .map(|_| {
            let r = loop {
                let x = rng.uniform().max(1e-12);
                let r = a / (x.powf(-2.0 / 3.0) - 1.0).max(1e-300).sqrt();
                if r < 10.0 * a {
                    break r;
                }
            };
            // Speed as a fraction q of the escape speed, from g(q) = q²(1 − q²)^{7/2}.
            let q = loop {
                let (x, y) = (rng.uniform(), 0.1 * rng.uniform());
                if y < x * x * (1.0 - x * x).powf(3.5) {
                    break x;
                }
            };
            let vesc = (2.0 * g * mass / a).sqrt() * (1.0 + r * r / (a * a)).powf(-0.25);
            (iso(r, rng), iso(q * vesc, rng))
        })
        .collect()
}

/// The LAMMPS `in.lj` start: an fcc lattice of `cells`³ unit cells at reduced density
/// `density` with Maxwell velocities at `temperature` (unit masses). Returns the stacked
/// state and the periodic box side.
pub fn lj_fluid(cells: usize, density: f64, temperature: f64, seed: u64) -> (Vec<f64>, f64) {
    let a = (4.0 / density).cbrt();
    let pos = fcc([cells; 3], a, [0.0; 3]);
    let vel = maxwell(pos.len(), temperature, 1.0, &mut Rng::new(seed));
    let state = pos
        .iter()
        .zip(&vel)
        .flat_map(|(p, v)| [p[0], p[1], p[2], v[0], v[1], v[2]])
        .collect();
    (state, a * cells as f64)
}
