//! Resting contact inside implicit steps, after Baraff & Witkin's "Large steps in cloth
//! simulation" (§5): a particle resting on a collider is constrained to the surface's
//! tangent plane *in the derivative the implicit method solves with*. Its acceleration
//! and its rows of the Jacobian are filtered by S = I − n nᵀ, so the Newton system
//! (I − h S J) Δ = h S f moves it along the surface and its springs see where it can
//! go. Projecting it back after an unconstrained step instead (what explicit methods do,
//! [`crate::contact`]) puts stiff springs out of balance at every step: a stiff cloth
//! on a sphere gains energy and stretches.
//!
//! A held particle slides or sticks. Sliding, it keeps its tangential motion, slowed
//! by Coulomb friction after the step; stopped by friction, it sticks: its whole
//! acceleration and its three velocity rows are filtered out (S = 0), so the solve
//! knows it will not move (stopping it only after the step would move it back against
//! where its springs were solved to be). It slides again when the tangential force
//! passes μ times the normal one, and is released when the normal force pulls it off.
//!
//! Between steps the set is updated: a held particle is put back on the surface (the
//! tangent plane of a curved surface leaves it to second order in the step) without
//! normal velocity. A free particle goes through the usual contacts of a step
//! (continuous detection, response) and is held once it rests.

use crate::collide::{onto_surface, unit, Collider, OnHit};
use crate::contact::{self, Outcome};
use crate::vec3::dot;

/// The particles held on surfaces, shared by the derivative (which filters with it and
/// records the accelerations it removed) and the after-step contacts (which update it).
#[derive(Debug, Clone, Default)]
pub(crate) struct Held {
    /// Per particle: the collider it rests on (its index + 1; 0: free).
    on: Vec<usize>,
    /// Per particle: held still by static friction (every component filtered), not
    /// sliding on the tangent plane.
    stuck: Vec<bool>,
    /// Per particle: the surface's unit normal where it rests (unused when free).
    normal: Vec<[f64; 3]>,
    /// Per particle: its acceleration at the last evaluation, before filtering (the
    /// surface supplies minus its filtered part).
    acc: Vec<[f64; 3]>,
    /// The held particles, in order.
    list: Vec<usize>,
    /// The velocity rows of the held particles in the Jacobian of the step's start,
    /// ∂a/∂y as (particle, column, three values), and `acc` there: the linearised
    /// acceleration at the step's end is acc₀ + J Δy (see [`Held::after_step`]).
    rows: Vec<(usize, usize, [f64; 3])>,
    acc0: Vec<[f64; 3]>,
    /// Whether `rows` and `acc0` were taken at this step's start.
    linear: bool,
}

impl Held {
    /// Whether the set was made for `n` particles (births and deaths renumber them).
    pub(crate) fn fits(&self, n: usize) -> bool {
        self.on.len() == n
    }

    /// The set of a state of `n` particles: those resting on a collider.
    pub(crate) fn of_state(cols: &[Collider], state: &[f64]) -> Self {
        let n = state.len() / 6;
        let mut held = Self {
            on: vec![0; n],
            stuck: vec![false; n],
            normal: vec![[0.0; 3]; n],
            acc: vec![[0.0; 3]; n],
            acc0: vec![[0.0; 3]; n],
            ..Self::default()
        };
        for (i, p) in state.chunks_exact(6).enumerate() {
            held.catch(cols, i, p);
        }
        held.relist();
        held
    }

    /// Holds particle i if it rests on a collider (stuck if it is still).
    fn catch(&mut self, cols: &[Collider], i: usize, p: &[f64]) -> bool {
        let Some(ci) = cols.iter().position(|c| contact::resting_on(c, p)) else {
            return false;
        };
        if cols[ci].on_hit == OnHit::Kill {
            return false;
        }
        self.hold(ci, i, unit(cols[ci].shape.grad([p[0], p[1], p[2]])));
        self.stuck[i] = dot([p[3], p[4], p[5]], [p[3], p[4], p[5]]).sqrt() < cols[ci].rest_speed;
        true
    }

    /// Holds particle i on collider ci, sliding.
    fn hold(&mut self, ci: usize, i: usize, normal: [f64; 3]) {
        self.on[i] = ci + 1;
        self.stuck[i] = false;
        self.normal[i] = normal;
        self.acc[i] = [0.0; 3];
    }

    /// A free particle that the next step would carry into a collider (flying on with
    /// its velocity and the last step's mean acceleration) and that would not bounce
    /// off it: held from the next step on, its normal velocity set to what brings it
    /// onto the surface by the step's end (a speculative contact). The next step's
    /// solve then stops it at the surface with its springs. Found only after the step
    /// instead, it would be moved out of the collider by the whole step's travel, away
    /// from where its neighbours' solve left them: stiff springs stretched by that much.
    fn speculate(&mut self, cols: &[Collider], i: usize, h: f64, b: &[f64], a: &mut [f64]) -> bool {
        let x = [a[0], a[1], a[2]];
        let v = [a[3], a[4], a[5]];
        let w = [0, 1, 2].map(|k| 2.0 * v[k] - b[3 + k]);
        let next = [0, 1, 2].map(|k| x[k] + h * w[k]);
        let enters = |c: &&Collider| c.on_hit != OnHit::Kill && c.h(x) >= 0.0 && c.h(next) < 0.0;
        let Some(ci) = cols.iter().position(|c| enters(&c)) else {
            return false;
        };
        let c = &cols[ci];
        let g = c.shape.grad(x);
        let n = unit(g);
        let arrival = dot(w, n);
        if c.on_hit == OnHit::Bounce && -c.restitution * arrival >= c.rest_speed {
            return false; // it will bounce: the step's contacts handle that
        }
        let gap = c.h(x) / dot(g, g).sqrt().max(1e-300);
        // Its normal velocity set to land on the surface at the step's end: the filter
        // then keeps it (a particle still short of the surface would be put down on it
        // by the whole gap after the step, one caught inside moved out by it).
        let land = -gap / h;
        let vn = dot(v, n);
        (0..3).for_each(|k| a[3 + k] += (land - vn) * n[k]);
        self.hold(ci, i, n);
        true
    }

    /// Holds particle i, just after a contact, on the nearest surface it does not
    /// leave faster than the rest speed, put back on it.
    fn catch_near(&mut self, cols: &[Collider], i: usize, p: &mut [f64]) {
        let x = [p[0], p[1], p[2]];
        let near = |c: &&Collider| c.on_hit != OnHit::Kill;
        let Some((ci, c)) = cols
            .iter()
            .enumerate()
            .filter(|(_, c)| near(c))
            .min_by(|(_, a), (_, b)| a.h(x).abs().total_cmp(&b.h(x).abs()))
        else {
            return;
        };
        let n = unit(c.shape.grad(x));
        if dot([p[3], p[4], p[5]], n) >= c.rest_speed {
            return;
        }
        Self::settle(c, p);
        self.hold(ci, i, unit(c.shape.grad([p[0], p[1], p[2]])));
    }

    fn relist(&mut self) {
        self.list.clear();
        self.list.extend(
            self.on
                .iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .map(|(i, _)| i),
        );
    }

    /// Filters the derivative `dx` of the particles `first..`: a sliding particle's
    /// acceleration loses its normal part, a stuck one's all of it; what it was is
    /// recorded.
    pub(crate) fn filter(&mut self, first: usize, dx: &mut [f64]) {
        let end = first + dx.len() / 6;
        for &i in self.list.iter().filter(|&&i| i >= first && i < end) {
            let a = &mut dx[6 * (i - first) + 3..6 * (i - first) + 6];
            self.acc[i] = [a[0], a[1], a[2]];
            Self::project(self.stuck[i], self.normal[i], a);
        }
    }

    /// S a for a held particle: a without its normal part (sliding) or zero (stuck).
    fn project(stuck: bool, n: [f64; 3], a: &mut [f64]) {
        if stuck {
            a.fill(0.0);
            return;
        }
        let an = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
        (0..3).for_each(|k| a[k] -= an * n[k]);
    }

    /// Filters a Jacobian's values on its pattern (rows sorted in each column, a
    /// particle's three velocity rows together): a held particle's velocity rows are
    /// multiplied by S, and recorded.
    pub(crate) fn filter_jacobian(
        &mut self, col_ptr: &[usize], rows: &[usize], values: &mut [f64],
    ) {
        self.rows.clear();
        self.linear = true;
        for &i in &self.list {
            self.acc0[i] = self.acc[i];
        }
        if self.list.is_empty() {
            return;
        }
        for c in 0..col_ptr.len() - 1 {
            let mut k = col_ptr[c];
            while k < col_ptr[c + 1] {
                let (r, i) = (rows[k], rows[k] / 6);
                let whole = r % 6 == 3 && k + 2 < col_ptr[c + 1] && rows[k + 2] == r + 2;
                if whole && self.on[i] > 0 {
                    let col = &mut values[k..k + 3];
                    self.rows.push((i, c, [col[0], col[1], col[2]]));
                    Self::project(self.stuck[i], self.normal[i], col);
                    k += 3;
                } else {
                    k += 1;
                }
            }
        }
    }

    /// The contacts after an implicit step of length h (`before`, `after`: the whole
    /// state at its ends, `after` changed in place): held particles are put back on
    /// their surface, or released; free ones go through the step's contacts and are held
    /// once they rest. Returns whether the state or the set changed (the method then
    /// restarts, with the derivative filtered anew).
    pub(crate) fn after_step(
        &mut self, cols: &[Collider], forces: contact::Forces<'_>, h: f64, before: &[f64],
        after: &mut [f64], tally: &mut contact::Tally<'_>,
    ) -> bool {
        if self.linear {
            // The acceleration the step's linear system held each particle against:
            // a(y₀) + J Δy. The one evaluated at the step's end instead carries the
            // linearisation's error, which for stiff springs over a large step is far
            // larger than the contact force itself.
            for &i in &self.list {
                self.acc[i] = self.acc0[i];
            }
            for &(i, c, w) in &self.rows {
                let dy = after[c] - before[c];
                (0..3).for_each(|k| self.acc[i][k] += w[k] * dy);
            }
            self.linear = false;
        }
        let mut changed = false;
        for i in 0..self.on.len() {
            let (b, a) = (&before[6 * i..6 * i + 6], &mut after[6 * i..6 * i + 6]);
            if let Some(ci) = self.on[i].checked_sub(1) {
                changed = true;
                let (c, n, acc) = (&cols[ci], self.normal[i], self.acc[i]);
                // The normal acceleration pressing it in (negative), with the impulse
                // that stops what normal velocity it still arrives with (a
                // speculative contact lands with it) spread over the step.
                let press = dot(acc, n) + dot([a[3], a[4], a[5]], n).min(0.0) / h;
                if press > 0.0 {
                    // Pulled off the surface: free from the next step on.
                    self.on[i] = 0;
                    continue;
                }
                let grip = match c.on_hit {
                    OnHit::Stick => f64::INFINITY,
                    _ => -c.friction * press,
                };
                if self.stuck[i] {
                    // Held still; sliding from the next step if the tangential force
                    // beats static friction.
                    let an = dot(acc, n);
                    let at = [0, 1, 2].map(|k| acc[k] - an * n[k]);
                    self.stuck[i] = dot(at, at).sqrt() <= grip;
                } else {
                    // Coulomb friction over the step; stuck once it stops.
                    let vn = dot([a[3], a[4], a[5]], n);
                    let vt = [0, 1, 2].map(|k| a[3 + k] - vn * n[k]);
                    let v = contact::slowed(vt, grip * h);
                    a[3..6].copy_from_slice(&v);
                    self.stuck[i] = v == [0.0; 3];
                }
                Self::settle(c, a);
                self.normal[i] = unit(c.shape.grad([a[0], a[1], a[2]]));
                continue;
            }
            match contact::step_particle(cols, forces, i, h, b, a) {
                Outcome::Free => {}
                Outcome::Changed { impacts } => {
                    tally.impacts += impacts;
                    changed = true;
                    // Met a surface and did not bounce off it: held from here (the
                    // contact's own hold ends on the tangent plane of a curved
                    // surface, a little off it).
                    self.catch_near(cols, i, a);
                }
                Outcome::Killed => {
                    tally.killed.push(i);
                    continue;
                }
            }
            if self.on[i] == 0 {
                changed |= self.speculate(cols, i, h, b, a);
            }
        }
        if changed {
            self.relist();
        }
        changed
    }

    /// Puts a held particle (6 numbers) back on the surface of `c` along its normal,
    /// without normal velocity there.
    fn settle(c: &Collider, p: &mut [f64]) {
        let x = [p[0], p[1], p[2]];
        onto_surface(p, c.shape.h(x), c.shape.grad(x));
        // Tangent where it now is (the next step moves it on that plane).
        let n = unit(c.shape.grad([p[0], p[1], p[2]]));
        let vn = dot([p[3], p[4], p[5]], n);
        (0..3).for_each(|k| p[3 + k] -= vn * n[k]);
    }
}
