//! The derivative adapter lent to `ode`: the lecture's clear / accumulate / divide by
//! mass, as a [`System`] with the [`SecondOrder`] block structure of particles.

use crate::forces::{self, Force};
use crate::{par, Mass};
use ode::{SecondOrder, System};

/// The derivative of a particle system, lent to `ode` for one integration interval.
pub(crate) struct Deriv<'a> {
    pub(crate) forces: &'a mut [Box<dyn Force>],
    pub(crate) pinned: &'a Option<Vec<bool>>,
    pub(crate) closed: &'a Option<Vec<forces::Closed>>,
    pub(crate) mass: &'a Mass,
    pub(crate) acc: &'a mut Vec<f64>,
}

impl Deriv<'_> {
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

impl System<f64, Vec<f64>> for Deriv<'_> {
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        self.eval(t, 0, x, dx);
    }
}

impl SecondOrder<f64, Vec<f64>> for Deriv<'_> {
    fn second_order_block(&self) -> Option<usize> {
        Some(6)
    }
    fn is_blockwise(&self) -> bool {
        self.closed.is_some() || self.forces.iter().all(|f| f.is_local())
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
