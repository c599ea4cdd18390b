//! The particle system: the stacked 6N state, the mass, the forces, and only the
//! columns (ids, ages, lifetimes, colours, sizes, pins) a scene asked for.

use crate::emit::Birth;
use crate::forces::{self, Force};

/// Particle masses: one value for all, or a column.
#[derive(Debug, Clone, PartialEq)]
pub enum Mass {
    /// Every particle has this mass (no column is stored).
    Uniform(f64),
    /// One mass a particle.
    PerParticle(Vec<f64>),
}

impl Mass {
    /// Mass of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> f64 {
        match self {
            Mass::Uniform(m) => *m,
            Mass::PerParticle(v) => v[i],
        }
    }
}

/// The particles' state, the forces on them, and the columns a scene asked for.
pub struct ParticleSystem {
    pub(crate) state: Vec<f64>,
    pub(crate) mass: Mass,
    pub(crate) forces: Vec<Box<dyn Force>>,
    /// The forces' closed forms, when every force has one (the one-pass derivative).
    pub(crate) closed: Option<Vec<forces::Closed>>,
    pub(crate) acc: Vec<f64>,
    /// Stable ids, only once particles are born or die (else the index is the id).
    pub(crate) ids: Option<Vec<u64>>,
    pub(crate) next_id: u64,
    /// Age and lifetime columns, only with emitters.
    pub(crate) age: Option<Vec<f64>>,
    pub(crate) lifetime: Option<Vec<f64>>,
    /// Colour column (current RGB, start RGB, end RGB), only when an emitter has colour.
    pub(crate) colour: Option<Vec<[f64; 9]>>,
    /// Size column (current, start, end), only when an emitter has a size.
    pub(crate) size: Option<Vec<[f64; 3]>>,
    /// Pinned particles (they do not move), only when a scene pins one.
    pub(crate) pinned: Option<Vec<bool>>,
    /// The Jacobian's pattern the forces' analytic Jacobians are written over, kept
    /// between frames (built at its first use; dropped when particles or forces
    /// change).
    pub(crate) jac_pattern: Option<ode::Sparsity>,
}

impl ParticleSystem {
    /// Particles from their stacked state (6 numbers each), unit mass, no forces.
    pub fn new(state: Vec<f64>) -> Self {
        let n = state.len() / 6;
        Self {
            state,
            mass: Mass::Uniform(1.0),
            forces: Vec::new(),
            closed: Some(Vec::new()),
            acc: vec![0.0; 3 * n],
            ids: None,
            next_id: n as u64,
            age: None,
            lifetime: None,
            colour: None,
            size: None,
            pinned: None,
            jac_pattern: None,
        }
    }

    /// Stable id of particle i (its index until births or deaths happen).
    pub fn id(&self, i: usize) -> u64 {
        self.ids.as_ref().map_or(i as u64, |v| v[i])
    }
    /// Ages, if the system has lifetimes.
    pub fn ages(&self) -> Option<&[f64]> {
        self.age.as_deref()
    }
    /// Lifetimes, if the system has them.
    pub fn lifetimes(&self) -> Option<&[f64]> {
        self.lifetime.as_deref()
    }
    /// Names of the per-particle columns beyond the 6N state (for output and for the
    /// "only what it needs" check).
    pub fn columns(&self) -> Vec<&'static str> {
        let mut c = Vec::new();
        if matches!(self.mass, Mass::PerParticle(_)) {
            c.push("mass");
        }
        if self.ids.is_some() {
            c.push("id");
        }
        if self.age.is_some() {
            c.push("age");
        }
        if self.lifetime.is_some() {
            c.push("lifetime");
        }
        if self.colour.is_some() {
            c.extend(["r", "g", "b"]);
        }
        if self.size.is_some() {
            c.push("size");
        }
        if self.pinned.is_some() {
            c.push("pinned");
        }
        c
    }

    /// Size of particle i, if the system has a size column.
    pub fn size(&self, i: usize) -> Option<f64> {
        self.size.as_ref().map(|s| s[i][0])
    }
    /// Colour of particle i, if the system has a colour column.
    pub fn colour(&self, i: usize) -> Option<[f64; 3]> {
        self.colour.as_ref().map(|c| [c[i][0], c[i][1], c[i][2]])
    }

    pub(crate) fn ensure_life_columns(&mut self) {
        let n = self.len();
        if self.ids.is_none() {
            self.ids = Some((0..n as u64).collect());
        }
        if self.age.is_none() {
            self.age = Some(vec![0.0; n]);
            self.lifetime = Some(vec![f64::INFINITY; n]);
        }
    }

    /// Adds a newborn particle (creates the id, age and lifetime columns on first use).
    pub fn spawn(&mut self, b: &Birth) {
        self.jac_pattern = None;
        self.ensure_life_columns();
        self.state.extend_from_slice(&b.state);
        if let Mass::PerParticle(v) = &mut self.mass {
            v.push(v.last().copied().unwrap_or(1.0));
        }
        if let Some(ids) = &mut self.ids {
            ids.push(self.next_id);
        }
        self.next_id += 1;
        if let (Some(a), Some(l)) = (&mut self.age, &mut self.lifetime) {
            a.push(0.0);
            l.push(b.lifetime);
        }
        if b.colour.is_some() && self.colour.is_none() {
            let n = self.len() - 1;
            self.colour = Some(vec![[1.0; 9]; n]);
        }
        if let Some(c) = &mut self.colour {
            let (s0, s1) = b.colour.unwrap_or(([1.0; 3], [1.0; 3]));
            c.push([
                s0[0], s0[1], s0[2], s0[0], s0[1], s0[2], s1[0], s1[1], s1[2],
            ]);
        }
        if b.size.is_some() && self.size.is_none() {
            let n = self.len() - 1;
            self.size = Some(vec![[1.0; 3]; n]);
        }
        if let Some(s) = &mut self.size {
            let (a, e) = b.size.unwrap_or((1.0, 1.0));
            s.push([a, a, e]);
        }
        if let Some(p) = &mut self.pinned {
            p.push(false);
        }
    }

    /// Keeps the particles for which `keep(i)` holds, compacting every column in order
    /// (ids stay with their particles). Returns how many were removed.
    pub fn retain(&mut self, keep: impl Fn(&Self, usize) -> bool) -> usize {
        let n = self.len();
        let flags: Vec<bool> = (0..n).map(|i| keep(self, i)).collect();
        let removed = flags.iter().filter(|k| !**k).count();
        if removed == 0 {
            return 0;
        }
        self.jac_pattern = None;
        if self.ids.is_none() {
            self.ids = Some((0..n as u64).collect());
        }
        let mut w = 0;
        for i in 0..n {
            if flags[i] {
                if w != i {
                    self.state.copy_within(6 * i..6 * i + 6, 6 * w);
                    if let Mass::PerParticle(v) = &mut self.mass {
                        v[w] = v[i];
                    }
                    for col in [&mut self.age, &mut self.lifetime].into_iter().flatten() {
                        col[w] = col[i];
                    }
                    if let Some(ids) = &mut self.ids {
                        ids[w] = ids[i];
                    }
                    if let Some(c) = &mut self.colour {
                        c[w] = c[i];
                    }
                    if let Some(s) = &mut self.size {
                        s[w] = s[i];
                    }
                    if let Some(p) = &mut self.pinned {
                        p[w] = p[i];
                    }
                }
                w += 1;
            }
        }
        self.state.truncate(6 * w);
        if let Mass::PerParticle(v) = &mut self.mass {
            v.truncate(w);
        }
        for col in [&mut self.age, &mut self.lifetime].into_iter().flatten() {
            col.truncate(w);
        }
        if let Some(ids) = &mut self.ids {
            ids.truncate(w);
        }
        if let Some(c) = &mut self.colour {
            c.truncate(w);
        }
        if let Some(s) = &mut self.size {
            s.truncate(w);
        }
        if let Some(p) = &mut self.pinned {
            p.truncate(w);
        }
        // Forces that name particles by index follow them, and springs that lost an end
        // break. Without forces that do, nothing is built.
        if self.forces.iter().any(|f| f.closed_form().is_none()) {
            let mut next = 0;
            let map: Vec<usize> = flags
                .iter()
                .map(|&k| {
                    if k {
                        next += 1;
                        next - 1
                    } else {
                        usize::MAX
                    }
                })
                .collect();
            let before = self.forces.len();
            self.forces.retain_mut(|f| f.reindex(&map));
            if self.forces.len() != before {
                self.closed = self.forces.iter().map(|f| f.closed_form()).collect();
            }
        }
        removed
    }
    /// Pins particle i: it keeps its position and does not move (a rope's anchor). Adds
    /// the `pinned` column on first use. Its velocity is set to zero.
    pub fn pin(&mut self, i: usize) {
        let n = self.len();
        if i < n {
            self.pinned.get_or_insert_with(|| vec![false; n])[i] = true;
            self.state[6 * i + 3..6 * i + 6].fill(0.0);
        }
    }
    /// Whether particle i is pinned.
    pub fn is_pinned(&self, i: usize) -> bool {
        self.pinned.as_ref().is_some_and(|p| p[i])
    }
    /// Reserves `k` ids (for particles kept outside the state, such as procedural
    /// ones), so that particles born later do not reuse them.
    pub fn reserve_ids(&mut self, k: usize) {
        self.next_id += k as u64;
    }
    /// Sets the masses.
    pub fn with_mass(mut self, mass: Mass) -> Self {
        self.mass = mass;
        self
    }
    /// Adds a force object.
    pub fn add_force(&mut self, f: impl Force + 'static) {
        self.jac_pattern = None;
        match (&mut self.closed, f.closed_form()) {
            (Some(c), Some(cf)) => c.push(cf),
            (c, _) => *c = None,
        }
        self.forces.push(Box::new(f));
    }
    /// The pairs of particles the forces join (springs, cloth edges), for drawing.
    pub fn links(&self) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        self.forces.iter().for_each(|f| f.couplings(&mut pairs));
        pairs
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.state.len() / 6
    }
    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }
    /// The stacked state.
    pub fn state(&self) -> &[f64] {
        &self.state
    }
    /// The stacked state, mutably (e.g. to set initial conditions).
    pub fn state_mut(&mut self) -> &mut [f64] {
        &mut self.state
    }
    /// The masses.
    pub fn mass(&self) -> &Mass {
        &self.mass
    }
    /// Names of the forces, in order.
    pub fn force_names(&self) -> Vec<&'static str> {
        self.forces.iter().map(|f| f.name()).collect()
    }
    /// Kinetic energy Σ ½ m |v|².
    pub fn kinetic(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let v = &self.state[6 * i + 3..6 * i + 6];
                0.5 * self.mass.of(i) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            })
            .sum()
    }
    /// Potential energy of the conservative forces present.
    pub fn potential(&self) -> f64 {
        self.forces
            .iter()
            .filter_map(|f| f.potential(&self.state, &self.mass))
            .sum()
    }
    /// Total momentum Σ m v.
    pub fn momentum(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        for i in 0..self.len() {
            for (k, pk) in p.iter_mut().enumerate() {
                *pk += self.mass.of(i) * self.state[6 * i + 3 + k];
            }
        }
        p
    }
}
