//! The scene file's sections as serde reads them: one type a TOML table, spans kept
//! where an error must name a line. Checking and building are `build`'s.

use crate::forces::{Attractor, Drag, Gravity, QuadraticDrag, Wind};
use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct File {
    pub(super) simulation: Sim,
    #[serde(default)]
    pub(super) particle: Vec<ParticleSec>,
    #[serde(default)]
    pub(super) emitter: Vec<EmitterSec>,
    #[serde(default)]
    pub(super) force: Vec<Spanned<ForceSec>>,
    #[serde(default)]
    pub(super) collider: Vec<ColliderSec>,
    #[serde(default)]
    pub(super) procedural: Vec<ProceduralSec>,
    #[serde(default)]
    pub(super) lattice: Vec<LatticeSec>,
    #[serde(default)]
    pub(super) cluster: Vec<ClusterSec>,
    #[serde(default)]
    pub(super) cloth: Vec<Spanned<ClothSec>>,
    #[serde(default)]
    pub(super) render: Option<RenderSec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LatticeSec {
    #[serde(default = "fcc")]
    pub(super) kind: Spanned<String>,
    pub(super) cells: Spanned<[usize; 3]>,
    pub(super) density: Spanned<f64>,
    #[serde(default)]
    pub(super) origin: [f64; 3],
    #[serde(default)]
    pub(super) temperature: f64,
    #[serde(default = "one")]
    pub(super) mass: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ClusterSec {
    pub(super) n: Spanned<usize>,
    #[serde(default)]
    pub(super) center: [f64; 3],
    #[serde(default)]
    pub(super) velocity: [f64; 3],
    pub(super) radius: Spanned<f64>,
    pub(super) mass: Spanned<f64>,
    #[serde(default = "one", rename = "G")]
    pub(super) g: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ClothSec {
    pub(super) rows: i64,
    pub(super) cols: i64,
    pub(super) spacing: f64,
    #[serde(default)]
    pub(super) origin: [f64; 3],
    #[serde(default)]
    pub(super) plane: Option<String>,
    #[serde(default)]
    pub(super) mass: Option<f64>,
    pub(super) stiffness: f64,
    #[serde(default)]
    pub(super) shear_stiffness: Option<f64>,
    #[serde(default)]
    pub(super) bend_stiffness: Option<f64>,
    #[serde(default)]
    pub(super) damping: f64,
    #[serde(default)]
    pub(super) pin: Option<String>,
}

pub(super) fn fcc() -> Spanned<String> {
    Spanned::new(0..0, "fcc".to_string())
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ProceduralSec {
    pub(super) position: Spanned<[String; 3]>,
    #[serde(default)]
    pub(super) colour: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RenderSec {
    #[serde(default)]
    pub(super) view: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) eye: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) target: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) fov_degrees: Option<f64>,
    #[serde(default)]
    pub(super) point_size: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) resolution: Option<Spanned<[i64; 2]>>,
    #[serde(default)]
    pub(super) trail: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) heading: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Sim {
    pub(super) duration: Spanned<f64>,
    pub(super) fps: Spanned<f64>,
    #[serde(default)]
    pub(super) substeps: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) integrator: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) rtol: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) seed: Option<u64>,
    #[serde(default)]
    pub(super) bounds: Option<Spanned<[[f64; 3]; 2]>>,
    #[serde(default)]
    pub(super) exact_contacts: Option<bool>,
    #[serde(default)]
    pub(super) max_particles: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) max_steps: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) adaptive: Option<Spanned<bool>>,
    #[serde(default)]
    pub(super) newton: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ParticleSec {
    pub(super) position: [f64; 3],
    #[serde(default)]
    pub(super) velocity: [f64; 3],
    #[serde(default)]
    pub(super) mass: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) pinned: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EmitterSec {
    #[serde(default = "point")]
    pub(super) shape: Spanned<String>,
    #[serde(default)]
    pub(super) center: [f64; 3],
    #[serde(default)]
    pub(super) radius: Option<f64>,
    #[serde(default)]
    pub(super) extent: Option<[f64; 3]>,
    pub(super) rate: Spanned<f64>,
    #[serde(default)]
    pub(super) rate_variance: f64,
    pub(super) bursts: Option<Spanned<Vec<(f64, usize)>>>,
    #[serde(default)]
    pub(super) speed: f64,
    #[serde(default)]
    pub(super) speed_variance: f64,
    #[serde(default = "up_spanned")]
    pub(super) direction: Spanned<[f64; 3]>,
    #[serde(default)]
    pub(super) spread_degrees: f64,
    #[serde(default = "forever")]
    pub(super) lifetime: Spanned<f64>,
    #[serde(default)]
    pub(super) lifetime_variance: f64,
    #[serde(default)]
    pub(super) colour: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) colour_end: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) colour_variance: f64,
    #[serde(default)]
    pub(super) size: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) size_variance: f64,
    #[serde(default)]
    pub(super) size_end: Option<f64>,
}

pub(super) fn point() -> Spanned<String> {
    Spanned::new(0..0, "point".to_string())
}
pub(super) fn up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}
/// A default has no place in the file: its span is empty (and it is valid, so no
/// error points at it).
pub(super) fn zero_spanned() -> Spanned<f64> {
    Spanned::new(0..0, 0.0)
}
pub(super) fn up_spanned() -> Spanned<[f64; 3]> {
    Spanned::new(0..0, up())
}
pub(super) fn one() -> f64 {
    1.0
}
pub(super) fn lj_cutoff() -> f64 {
    2.5
}
pub(super) fn lj_skin() -> f64 {
    0.3
}
pub(super) fn view() -> f64 {
    135.0
}
pub(super) fn zero() -> String {
    "0".into()
}
pub(super) fn forever() -> Spanned<f64> {
    Spanned::new(0..0, f64::INFINITY)
}

#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(super) enum ForceSec {
    // The local forces read straight into their objects.
    Gravity(Gravity),
    Drag(Drag),
    QuadraticDrag(QuadraticDrag),
    Wind(Wind),
    Attractor(Attractor),
    Vortex {
        #[serde(default = "up")]
        axis: [f64; 3],
        strength: f64,
    },
    Spring {
        a: usize,
        b: usize,
        k: f64,
        rest: f64,
        #[serde(default)]
        damping: f64,
    },
    Field {
        #[serde(default = "zero")]
        fx: String,
        #[serde(default = "zero")]
        fy: String,
        #[serde(default = "zero")]
        fz: String,
        #[serde(default)]
        acceleration: bool,
    },
    LennardJones {
        #[serde(default = "one")]
        epsilon: f64,
        #[serde(default = "one")]
        sigma: f64,
        #[serde(default = "lj_cutoff")]
        cutoff: f64,
        #[serde(default = "lj_skin")]
        skin: f64,
        #[serde(default, rename = "box")]
        period: Option<[f64; 3]>,
        /// Rebuild the neighbour list every n evaluations unchecked (LAMMPS's
        /// `neigh_modify every n check no`); absent: whenever anybody moved skin/2.
        #[serde(default)]
        rebuild_every: Option<u32>,
    },
    Flock {
        radius: f64,
        #[serde(default = "view")]
        view_degrees: f64,
        #[serde(default)]
        separation: f64,
        #[serde(default)]
        alignment: f64,
        #[serde(default)]
        cohesion: f64,
        #[serde(default)]
        speed: f64,
    },
    Nbody {
        #[serde(rename = "G")]
        g: f64,
        #[serde(default)]
        softening: f64,
        #[serde(default)]
        method: Option<String>,
        #[serde(default)]
        theta: Option<f64>,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ColliderSec {
    pub(super) kind: Spanned<String>,
    #[serde(default)]
    pub(super) point: [f64; 3],
    #[serde(default = "up_spanned")]
    pub(super) normal: Spanned<[f64; 3]>,
    #[serde(default)]
    pub(super) center: [f64; 3],
    #[serde(default)]
    pub(super) radius: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) inside: bool,
    #[serde(default)]
    pub(super) size: Option<Spanned<[f64; 3]>>,
    #[serde(default = "zero_spanned")]
    pub(super) restitution: Spanned<f64>,
    #[serde(default = "zero_spanned")]
    pub(super) friction: Spanned<f64>,
    #[serde(default)]
    pub(super) on_hit: Option<Spanned<String>>,
}
