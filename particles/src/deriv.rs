//! The derivative adapter lent to `ode`: the lecture's clear / accumulate / divide by
//! mass, as a [`System`] with the [`SecondOrder`] block structure of particles.

use crate::forces::{self, Force, ForceJacobian};
use crate::held::Held;
use crate::{par, Mass};
use ode::{SecondOrder, System};
use std::cell::RefCell;

/// The derivative of a particle system, lent to `ode` for one integration interval.
pub(crate) struct Deriv<'a> {
    pub(crate) forces: &'a mut [Box<dyn Force>],
    pub(crate) pinned: &'a Option<Vec<bool>>,
    pub(crate) closed: &'a Option<Vec<forces::Closed>>,
    pub(crate) mass: &'a Mass,
    pub(crate) acc: &'a mut Vec<f64>,
    /// Particles in the state (for the Jacobian's pattern).
    pub(crate) n: usize,
    /// The pattern the analytic Jacobian is written over (the system's, kept between
    /// frames), built at its first use.
    pub(crate) pattern: &'a mut Option<ode::Sparsity>,
    /// Particles held on surfaces through implicit steps (their accelerations and
    /// Jacobian rows filtered to the tangent plane); `None` when nothing is.
    pub(crate) held: Option<&'a RefCell<Held>>,
}

impl crate::ParticleSystem {
    /// The derivative lent to `ode`, and the state it is lent beside.
    pub(crate) fn deriv(&mut self) -> (Deriv<'_>, &mut Vec<f64>) {
        let n = self.state.len() / 6;
        let d = Deriv {
            forces: &mut self.forces,
            pinned: &self.pinned,
            closed: &self.closed,
            mass: &self.mass,
            acc: &mut self.acc,
            n,
            pattern: &mut self.jac_pattern,
            held: None,
        };
        (d, &mut self.state)
    }
}

impl Deriv<'_> {
    /// Builds the Jacobian's pattern the system keeps, if it has none for this
    /// particle count, before an implicit method asks for it (so that the method's
    /// copy and the system's are one).
    pub(crate) fn prime_pattern(&mut self) {
        if self.pattern.as_ref().is_none_or(|p| p.n() != 6 * self.n) {
            *self.pattern = System::sparsity(self);
        }
    }

    /// The lecture's derivative on the particles `first..` held in `x`: clear the force
    /// accumulators, let each force add its part, divide by mass.
    fn eval(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        self.eval_free(t, first, x, dx);
        if let Some(p) = self.pinned {
            for (d, _) in dx
                .chunks_exact_mut(6)
                .zip(&p[first..])
                .filter(|(_, pinned)| **pinned)
            {
                d.fill(0.0);
            }
        }
        if let Some(held) = self.held {
            held.borrow_mut().filter(first, dx);
        }
    }

    /// [`Deriv::eval`] before pinned particles are held still.
    fn eval_free(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        if let Some(closed) = self.closed {
            // Every force in closed form: summed in registers and L1, in the order of the
            // accumulator path below, so both give the same bits.
            let mut sink = |i: usize, d: &[f64]| dx[6 * i..6 * i + 6].copy_from_slice(d);
            forces::closed_each(closed, first, x, self.mass, None, &mut sink);
            return;
        }
        let n = x.len() / 6;
        if self.acc.len() < 3 * n {
            // Only after births, between integration intervals.
            self.acc.resize(3 * n, 0.0);
        }
        let acc = &mut self.acc[..3 * n];
        par::fill(acc, |_| 0.0);
        for f in self.forces.iter_mut() {
            f.add(t, first, x, self.mass, acc);
        }
        divide_by_mass(dx, x, acc, self.mass, first);
    }
}

/// dx = [v, f/m] per particle from the states `x` and the summed forces `acc` of the
/// particles `first..`.
#[inline]
fn divide_by_mass(dx: &mut [f64], x: &[f64], acc: &[f64], mass: &Mass, first: usize) {
    // Particle by particle, in parallel for large systems (one thread per particle,
    // the same arithmetic: the same bits on any thread count).
    let inv_uniform = match mass {
        Mass::Uniform(m) => 1.0 / m,
        Mass::PerParticle(_) => 0.0,
    };
    par::for_each_block(dx, 6, |i, d| {
        let inv = match mass {
            Mass::Uniform(_) => inv_uniform,
            Mass::PerParticle(v) => 1.0 / v[first + i],
        };
        for k in 0..3 {
            d[k] = x[6 * i + 3 + k];
            d[3 + k] = acc[3 * i + k] * inv;
        }
    });
}

/// Systems up to this many particles give the implicit methods no pattern: a dense
/// Jacobian of at most 192 unknowns costs little and is differenced exactly.
const DENSE_PARTICLES: usize = 32;

impl System<f64, Vec<f64>> for Deriv<'_> {
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        self.eval(t, 0, x, dx);
    }

    /// Each particle's 6×6 block (x' = v; v' of x and v), and for each pair a force
    /// couples exactly (springs) the blocks of v'_i in x_j, v_j both ways: a sparse LU
    /// and a coloured difference Jacobian (a few evaluations of f, not 6N), never a
    /// dense matrix above [`DENSE_PARTICLES`] particles.
    fn sparsity(&self) -> Option<ode::Sparsity> {
        let n = self.n;
        if n <= DENSE_PARTICLES {
            return None;
        }
        // The kept one, if it is this system's (its indices shared, not copied).
        if let Some(p) = self.pattern.as_ref().filter(|p| p.n() == 6 * n) {
            return Some(p.clone());
        }
        let mut pairs = Vec::new();
        for f in self.forces.iter() {
            f.couplings(&mut pairs);
        }
        let mut entries = Vec::with_capacity(36 * n + 36 * pairs.len());
        let block = |i: usize, j: usize, entries: &mut Vec<(usize, usize)>| {
            for r in 3..6 {
                for c in 0..6 {
                    entries.push((6 * i + r, 6 * j + c));
                }
            }
        };
        for i in 0..n {
            (0..3).for_each(|k| entries.push((6 * i + k, 6 * i + 3 + k)));
            block(i, i, &mut entries);
        }
        for &(a, b) in pairs.iter().filter(|(a, b)| a != b && *a < n && *b < n) {
            block(a, b, &mut entries);
            block(b, a, &mut entries);
        }
        ode::Sparsity::from_entries(6 * n, &entries).ok()
    }

    /// The forces' own blocks ([`Force::jacobian`]) divided by mass, with x' = v and
    /// pinned particles held: exact on the pattern for local forces and springs, each
    /// particle's own block for N-body and Lennard-Jones. False (coloured differences)
    /// when some force has no analytic Jacobian or wrote outside the pattern.
    fn sparse_jacobian(&mut self, t: f64, x: &Vec<f64>, values: &mut [f64]) -> bool {
        if self.pattern.as_ref().is_none_or(|p| p.n() != x.len()) {
            let p = self.sparsity();
            *self.pattern = p;
        }
        let Some(pattern) = self.pattern.as_ref() else {
            return false;
        };
        if values.len() != pattern.nnz() {
            return false;
        }
        let mut jac = ForceJacobian::new(pattern, values);
        for f in self.forces.iter_mut() {
            if !f.jacobian(t, x, self.mass, &mut jac) {
                return false;
            }
        }
        if jac.missed() {
            return false;
        }
        let (col_ptr, rows) = (pattern.col_ptr(), pattern.row_idx());
        for c in 0..pattern.n() {
            for k in col_ptr[c]..col_ptr[c + 1] {
                let (r, i) = (rows[k], rows[k] / 6);
                if self.pinned.as_ref().is_some_and(|p| p[i]) {
                    values[k] = 0.0;
                } else if r % 6 < 3 {
                    // x' = v: the identity in the particle's own velocity.
                    values[k] = if c == r + 3 { 1.0 } else { 0.0 };
                } else {
                    values[k] /= self.mass.of(i);
                }
            }
        }
        if let Some(held) = self.held {
            held.borrow_mut().filter_jacobian(col_ptr, rows, values);
        }
        true
    }
}

impl SecondOrder<f64, Vec<f64>> for Deriv<'_> {
    fn second_order_block(&self) -> Option<usize> {
        Some(6)
    }
    fn is_blockwise(&self) -> bool {
        // Held particles are filtered in `eval`, which the fused passes skip.
        self.held.is_none() && (self.closed.is_some() || self.forces.iter().all(|f| f.is_local()))
    }
    fn rhs_blocks(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        self.eval(t, first, x, dx);
    }
    fn rhs_blocks_each<G: ode::BlockSink<f64>>(
        &mut self, t: f64, first: usize, x: &[f64], scratch: &mut [f64], mut each: G,
    ) {
        match self.closed {
            // The last force's loop hands each particle's derivative straight to `each`,
            // which fuses its update into that loop (`forces::closed_each`).
            Some(closed) => {
                let pinned = self.pinned.as_deref();
                forces::closed_each(closed, first, x, self.mass, pinned, &mut each);
            }
            None => {
                let f = &mut scratch[..x.len()];
                self.eval(t, first, x, f);
                f.chunks_exact(6)
                    .enumerate()
                    .for_each(|(i, d)| each.put(i, d));
            }
        }
    }
    fn acceleration_ignores_velocity(&self) -> bool {
        self.forces.iter().all(|f| !f.uses_velocity())
    }
}

#[cfg(test)]
mod tests {
    use super::DENSE_PARTICLES;
    use crate::forces::{Attractor, Drag, Gravity, NBody, QuadraticDrag, Spring, Vortex};
    use crate::pair::LennardJones;
    use crate::ParticleSystem;
    use ode::System;

    /// ∂f/∂x by central differences, column by column (jac[c][r]).
    fn differenced(sys: &mut ParticleSystem) -> Vec<Vec<f64>> {
        let x = sys.state.clone();
        let (mut d, _) = sys.deriv();
        let m = x.len();
        let (mut fp, mut fm) = (vec![0.0; m], vec![0.0; m]);
        let mut jac = vec![vec![0.0; m]; m];
        for (c, col) in jac.iter_mut().enumerate() {
            let e = 1e-6 * (1.0 + x[c].abs());
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += e;
            xm[c] -= e;
            d.rhs(0.0, &xp, &mut fp);
            d.rhs(0.0, &xm, &mut fm);
            for r in 0..m {
                col[r] = (fp[r] - fm[r]) / (2.0 * e);
            }
        }
        jac
    }

    /// The analytic Jacobian over the pattern, as (pattern, values).
    fn analytic(sys: &mut ParticleSystem) -> (ode::Sparsity, Vec<f64>) {
        let x = sys.state.clone();
        let (mut d, _) = sys.deriv();
        let pattern = d.sparsity().expect("a pattern above 32 particles");
        let mut values = vec![0.0; pattern.nnz()];
        assert!(
            d.sparse_jacobian(0.0, &x, &mut values),
            "every force has one"
        );
        (pattern, values)
    }

    /// A hanging chain of `n` particles, 0.1 apart, joined by damped springs, under
    /// gravity, drag and a vortex (a velocity coupling across components).
    fn chain(n: usize) -> ParticleSystem {
        let state = (0..n)
            .flat_map(|i| {
                let s = i as f64;
                [
                    0.1 * s,
                    -0.01 * s * s,
                    0.02 * s.sin(),
                    0.3 * s.cos(),
                    0.1,
                    -0.2 * s.sin(),
                ]
            })
            .collect();
        let mut sys = ParticleSystem::new(state);
        sys.add_force(Gravity {
            g: [0.0, -9.81, 0.0],
        });
        sys.add_force(Drag { k: 0.3 });
        sys.add_force(Vortex::new([0.0, 1.0, 0.0], 2.0).unwrap());
        for i in 0..n - 1 {
            sys.add_force(Spring::new(i, i + 1, 500.0, 0.09, 0.7).unwrap());
        }
        sys.pin(0);
        sys
    }

    #[test]
    fn the_pattern_holds_every_entry_of_the_differenced_jacobian() {
        // The coloured finite differences are exact on a pattern only if the pattern
        // holds every nonzero: against central differences column by column, every
        // entry above 1e-6 (relative to the largest) must be in it, and the pattern
        // stays linear in n (36 a particle, 36 more a spring end).
        let n = DENSE_PARTICLES + 8;
        let mut sys = chain(n);
        let jac = differenced(&mut sys);
        let (d, _) = sys.deriv();
        let pattern = d.sparsity().expect("a pattern above 32 particles");
        assert_eq!(pattern.nnz(), 3 * n + 18 * n + 2 * 18 * (n - 1));
        let big = jac.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for (c, col) in jac.iter().enumerate() {
            for (r, v) in col.iter().enumerate() {
                if v.abs() > 1e-6 * big {
                    assert!(
                        pattern.position(r, c).is_some(),
                        "∂f{r}/∂x{c} = {v} outside the pattern"
                    );
                }
            }
        }
    }

    #[test]
    fn the_analytic_jacobian_agrees_with_differences_on_its_pattern() {
        // Springs (damped), drag, quadratic drag, a vortex, an attractor and gravity,
        // one end pinned: every entry of the analytic Jacobian within 1e-6 of the
        // largest of the central-difference one, and every entry off the pattern 0 there.
        let n = DENSE_PARTICLES + 8;
        let mut sys = chain(n);
        sys.add_force(QuadraticDrag { k: 0.2 });
        sys.add_force(Attractor {
            center: [1.0, 1.0, 0.5],
            strength: 2.0,
            softening: 0.1,
        });
        let jac = differenced(&mut sys);
        let (pattern, values) = analytic(&mut sys);
        let big = jac.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(big > 100.0, "stiff springs dominate (largest entry {big})");
        let mut worst = 0.0f64;
        for (c, col) in jac.iter().enumerate() {
            for (r, v) in col.iter().enumerate() {
                let a = pattern.position(r, c).map_or(0.0, |k| values[k]);
                worst = worst.max((a - v).abs() / big);
            }
        }
        assert!(
            worst < 1e-6,
            "largest difference {worst:e} of the largest entry"
        );
    }

    #[test]
    fn many_body_forces_give_each_particle_its_own_block_exactly() {
        // N-body and Lennard-Jones couple every pair; the pattern keeps each particle's
        // own 6×6 block, and the analytic values there match central differences to
        // 1e-6 relative (entries outside are left to Newton's iteration).
        let side = 4;
        let state: Vec<f64> = (0..side * side * side)
            .flat_map(|k| {
                let (i, j, l) = (k % side, (k / side) % side, k / (side * side));
                let jitter = 0.05 * ((k * 7919) % 13) as f64 / 13.0;
                [
                    1.1 * i as f64 + jitter,
                    1.1 * j as f64 - jitter,
                    1.1 * l as f64,
                    0.0,
                    0.0,
                    0.0,
                ]
            })
            .collect();
        let mut sys = ParticleSystem::new(state);
        sys.add_force(LennardJones::new(1.0, 1.0, 2.5, 0.3, None).unwrap());
        sys.add_force(NBody::new(0.5, 0.1).unwrap());
        let jac = differenced(&mut sys);
        let (pattern, values) = analytic(&mut sys);
        let big = jac.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        for c in 0..jac.len() {
            for k in pattern.col_ptr()[c]..pattern.col_ptr()[c + 1] {
                let r = pattern.row_idx()[k];
                assert_eq!(r / 6, c / 6, "only own blocks in the pattern");
                worst = worst.max((values[k] - jac[c][r]).abs() / big);
            }
        }
        assert!(
            worst < 1e-6,
            "largest difference {worst:e} of the largest entry"
        );
    }
}
