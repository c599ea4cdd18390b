//! Cloth: an m×n grid of particles joined by structural springs (to the four nearest
//! neighbours), shear springs (along both diagonals of each cell) and bend springs (to
//! the neighbours two away), the mass-spring cloth of Provot (1995) that Baraff &
//! Witkin (1998) step implicitly. With stiff springs an explicit method needs many
//! steps a frame to stay stable; an implicit one (`backward-euler`) takes one, through
//! the system's sparse Jacobian ([`crate::forces::Force::jacobian`]).

use crate::forces::Spring;
use crate::{error, Mass, ParticleError, ParticleSystem};

/// Which particles of a cloth are held still.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pin {
    /// None: the cloth falls freely.
    None,
    /// The four corners.
    Corners,
    /// The two ends of the first row.
    EdgeCorners,
    /// The whole first row (a curtain).
    Edge,
}

impl Pin {
    /// The names scene files use, in the order of the variants.
    pub const NAMES: [&'static str; 4] = ["none", "corners", "edge-corners", "edge"];

    /// The pin named `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        let all = [Pin::None, Pin::Corners, Pin::EdgeCorners, Pin::Edge];
        Self::NAMES.iter().position(|&n| n == name).map(|k| all[k])
    }
}

/// The plane a cloth is laid out in, from its origin: rows advance along the second
/// axis named, columns along the first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Horizontal (y up): columns along x, rows along z.
    Xz,
    /// Vertical, facing z: columns along x, rows down along −y.
    Xy,
}

/// An m×n cloth. Build it with [`Cloth::new`], adjust the public fields, then
/// [`Cloth::system`] (a system of the cloth alone) or [`Cloth::springs`] and
/// [`Cloth::positions`] to place it in a larger one.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloth {
    /// Particles along the rows' direction (at least 2).
    pub rows: usize,
    /// Particles along each row (at least 2).
    pub cols: usize,
    /// Rest distance between neighbours (> 0).
    pub spacing: f64,
    /// Position of particle (0, 0).
    pub origin: [f64; 3],
    /// The plane it lies in.
    pub plane: Plane,
    /// Mass of the whole cloth, shared equally (> 0).
    pub mass: f64,
    /// Stiffness of the structural springs (≥ 0).
    pub stiffness: f64,
    /// Stiffness of the shear springs (≥ 0).
    pub shear: f64,
    /// Stiffness of the bend springs (≥ 0).
    pub bend: f64,
    /// Damping along every spring (≥ 0).
    pub damping: f64,
    /// Which particles are held.
    pub pin: Pin,
}

impl Cloth {
    /// A horizontal cloth of `rows` × `cols` particles `spacing` apart, mass 1, with
    /// structural and shear springs of stiffness `stiffness`, bend springs a tenth of
    /// that, no damping, nothing pinned. Checked: sizes ≥ 2, spacing > 0, stiffness ≥ 0.
    pub fn new(
        rows: usize, cols: usize, spacing: f64, stiffness: f64,
    ) -> Result<Self, ParticleError> {
        let c = Self {
            rows,
            cols,
            spacing,
            origin: [0.0; 3],
            plane: Plane::Xz,
            mass: 1.0,
            stiffness,
            shear: stiffness,
            bend: 0.1 * stiffness,
            damping: 0.0,
            pin: Pin::None,
        };
        c.check()?;
        Ok(c)
    }

    /// Checks every field (after they were changed), naming the one that is wrong.
    pub fn check(&self) -> Result<(), ParticleError> {
        for (v, what) in [(self.rows, "cloth.rows"), (self.cols, "cloth.cols")] {
            if v < 2 {
                return Err(ParticleError::invalid(
                    what,
                    format!("a cloth has at least 2 particles a side (got {v})"),
                ));
            }
        }
        if self.rows.checked_mul(self.cols).is_none_or(|n| n > 1 << 26) {
            return Err(ParticleError::invalid(
                "cloth.rows",
                format!("{} × {} particles is too many", self.rows, self.cols),
            ));
        }
        let positive =
            |v: f64, what| error::check(v, v.is_finite() && v > 0.0, what, "finite and > 0");
        let non_negative =
            |v: f64, what| error::check(v, v.is_finite() && v >= 0.0, what, "finite and >= 0");
        positive(self.spacing, "cloth.spacing")?;
        positive(self.mass, "cloth.mass")?;
        non_negative(self.stiffness, "cloth.stiffness")?;
        non_negative(self.shear, "cloth.shear_stiffness")?;
        non_negative(self.bend, "cloth.bend_stiffness")?;
        non_negative(self.damping, "cloth.damping")?;
        if let Some(k) = self.origin.iter().position(|v| !v.is_finite()) {
            return Err(ParticleError::invalid(
                "cloth.origin",
                format!("component {k} is {}", self.origin[k]),
            ));
        }
        Ok(())
    }

    /// Particles in the cloth.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Never: a cloth has at least 2 × 2 particles.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Index of particle (row r, column c) within the cloth: row by row.
    pub fn index(&self, r: usize, c: usize) -> usize {
        r * self.cols + c
    }

    /// The particles' rest positions, in [`Cloth::index`] order.
    pub fn positions(&self) -> Vec<[f64; 3]> {
        let o = self.origin;
        let s = self.spacing;
        (0..self.rows)
            .flat_map(|r| (0..self.cols).map(move |c| (r as f64 * s, c as f64 * s)))
            .map(|(dr, dc)| match self.plane {
                Plane::Xz => [o[0] + dc, o[1], o[2] + dr],
                Plane::Xy => [o[0] + dc, o[1] - dr, o[2]],
            })
            .collect()
    }

    /// The springs, between particles numbered from `first` (where the cloth starts in
    /// the system's state): structural, then shear, then bend, each at its rest length.
    pub fn springs(&self, first: usize) -> Result<Vec<Spring>, ParticleError> {
        let (m, n, s) = (self.rows, self.cols, self.spacing);
        let mut out = Vec::with_capacity(6 * m * n);
        let mut add = |a: (usize, usize), b: (usize, usize), k: f64, rest: f64| {
            let (ia, ib) = (first + self.index(a.0, a.1), first + self.index(b.0, b.1));
            Spring::new(ia, ib, k, rest, self.damping).map(|sp| out.push(sp))
        };
        let diagonal = s * std::f64::consts::SQRT_2;
        for r in 0..m {
            for c in 0..n {
                if c + 1 < n {
                    add((r, c), (r, c + 1), self.stiffness, s)?;
                }
                if r + 1 < m {
                    add((r, c), (r + 1, c), self.stiffness, s)?;
                }
            }
        }
        for r in 0..m - 1 {
            for c in 0..n - 1 {
                add((r, c), (r + 1, c + 1), self.shear, diagonal)?;
                add((r, c + 1), (r + 1, c), self.shear, diagonal)?;
            }
        }
        for r in 0..m {
            for c in 0..n {
                if c + 2 < n {
                    add((r, c), (r, c + 2), self.bend, 2.0 * s)?;
                }
                if r + 2 < m {
                    add((r, c), (r + 2, c), self.bend, 2.0 * s)?;
                }
            }
        }
        Ok(out)
    }

    /// The pinned particles, within the cloth.
    pub fn pinned(&self) -> Vec<usize> {
        let (last_r, last_c) = (self.rows - 1, self.cols - 1);
        match self.pin {
            Pin::None => Vec::new(),
            Pin::Corners => vec![
                self.index(0, 0),
                self.index(0, last_c),
                self.index(last_r, 0),
                self.index(last_r, last_c),
            ],
            Pin::EdgeCorners => vec![self.index(0, 0), self.index(0, last_c)],
            Pin::Edge => (0..self.cols).map(|c| self.index(0, c)).collect(),
        }
    }

    /// A system of this cloth alone, at rest: its particles, masses, springs and pins
    /// (add gravity and the rest).
    pub fn system(&self) -> Result<ParticleSystem, ParticleError> {
        self.check()?;
        let state = self
            .positions()
            .iter()
            .flat_map(|p| [p[0], p[1], p[2], 0.0, 0.0, 0.0])
            .collect();
        let mut sys =
            ParticleSystem::new(state).with_mass(Mass::Uniform(self.mass / self.len() as f64));
        for s in self.springs(0)? {
            sys.add_force(s);
        }
        for i in self.pinned() {
            sys.pin(i);
        }
        Ok(sys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_has_its_springs_at_rest() {
        // 4 × 5: structural 4·4 + 3·5 = 31, shear 2·3·4 = 24, bend 4·3 + 2·5 = 22; every
        // spring starts at its rest length, so the cloth starts in equilibrium.
        let mut c = Cloth::new(4, 5, 0.1, 100.0).unwrap();
        c.pin = Pin::Corners;
        let sys = c.system().unwrap();
        assert_eq!(sys.force_names().len(), 31 + 24 + 22);
        assert_eq!(sys.len(), 20);
        assert!(
            sys.potential().abs() < 1e-20,
            "potential {}",
            sys.potential()
        );
        assert_eq!(c.pinned(), vec![0, 4, 15, 19]);
        assert!(sys.is_pinned(19) && !sys.is_pinned(1));
        assert!((sys.mass().of(3) - 1.0 / 20.0).abs() < 1e-15);
    }

    #[test]
    fn bad_fields_are_refused_by_name() {
        let e = Cloth::new(1, 5, 0.1, 1.0).unwrap_err().to_string();
        assert!(e.contains("cloth.rows"), "{e}");
        let e = Cloth::new(3, 3, -0.1, 1.0).unwrap_err().to_string();
        assert!(e.contains("cloth.spacing"), "{e}");
        let mut c = Cloth::new(3, 3, 0.1, 1.0).unwrap();
        c.damping = f64::NAN;
        assert!(c.check().unwrap_err().to_string().contains("cloth.damping"));
    }
}
