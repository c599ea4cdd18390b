//! Scene files (TOML, `shared/spec/scene.md`) mapped onto the particle API. Unknown keys,
//! wrong types and bad values are errors that name the key and its line.

use crate::view::RenderSettings;
use crate::{Contacts, Simulation};
use tangent_expr::Expr;
use toml::Spanned;

mod build;
mod file;
use build::{colliders, emitters, forces, particles, procedural, render};
use file::*;

/// A scene error: what is wrong, and where (line in the file, when known).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct SceneError {
    /// The message, naming the key and line.
    pub message: String,
}

/// Where `key = …` is written inside the section at `section`, or the section itself
/// when the key is not written there. Force sections are read through serde's tagged
/// enums, which keep no spans of their own fields; this finds them in the text.
fn key_span(text: &str, section: std::ops::Range<usize>, key: &str) -> std::ops::Range<usize> {
    let body = &text[section.start.min(text.len())..section.end.min(text.len())];
    let mut at = section.start;
    for line in body.split_inclusive('\n') {
        let t = line.trim_start();
        if let Some(rest) = t.strip_prefix(key) {
            if rest.trim_start().starts_with('=') {
                let start = at + (line.len() - t.len());
                return start..start + key.len();
            }
        }
        at += line.len();
    }
    section
}

fn err(text: &str, span: std::ops::Range<usize>, key: &str, what: String) -> SceneError {
    let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
    SceneError {
        message: format!("line {line}, key '{key}': {what}"),
    }
}

/// "unknown WHAT 'NAME' (CHOICES)" at `span`, naming `key`.
fn unknown(
    text: &str, span: std::ops::Range<usize>, key: &str, what: &str, name: &str, choices: &str,
) -> SceneError {
    err(
        text,
        span,
        key,
        format!("unknown {what} '{name}' ({choices})"),
    )
}

pub use crate::DEFAULT_MAX_PARTICLES;

/// A parsed, validated scene.
pub struct Scene {
    /// Simulated seconds.
    pub duration: f64,
    /// Frames per second.
    pub fps: f64,
    /// The simulation, at t = 0.
    pub sim: Simulation,
    /// The integrator's name.
    pub integrator: String,
    /// What the scene contains, for `tangent scene check`.
    pub summary: Vec<String>,
    /// Particles moved by formulas of t instead of integrated (the lecture's
    /// procedural animation), drawn and written next to the simulated ones.
    pub procedural: Vec<Procedural>,
    /// How frames are drawn.
    pub render: RenderSettings,
}

/// A particle whose position is a formula of t (velocity: its exact derivative).
pub struct Procedural {
    /// Output id (after the file's explicit particles).
    pub id: u64,
    pos: [Expr; 3],
    vel: [Expr; 3],
    /// Colour, if given.
    pub colour: Option<[f64; 3]>,
}

/// The particle table of a scene run (`particles.csv`): `frame, t, id, x, y, z, vx, vy,
/// vz`, then the attribute columns the scene declared. The command line writes it as
/// CSV and the Python package returns it as arrays, from this one definition.
impl Scene {
    /// The table's columns.
    pub fn table_columns(&self) -> Vec<&'static str> {
        let mut c = vec!["frame", "t", "id", "x", "y", "z", "vx", "vy", "vz"];
        c.extend(self.attribute_columns());
        c
    }

    fn attribute_columns(&self) -> Vec<&'static str> {
        let mut c = self.sim.system().columns();
        c.retain(|c| *c != "id");
        c
    }

    /// The rows of the current state as frame `frame`, one per particle (the simulated
    /// ones, then the procedural), each handed to `row` in the columns' order.
    /// Attributes a particle lacks are 0 (size and mass of a procedural one: 1).
    pub fn table_rows(&self, frame: usize, mut row: impl FnMut(&[f64])) {
        let s = self.sim.system();
        let extra = self.attribute_columns();
        let t = self.sim.t();
        let st = s.state();
        let mut r = Vec::with_capacity(9 + extra.len());
        for i in 0..s.len() {
            r.clear();
            r.extend_from_slice(&[frame as f64, t, s.id(i) as f64]);
            r.extend_from_slice(&st[6 * i..6 * i + 6]);
            let col = s.colour(i).unwrap_or([0.0; 3]);
            r.extend(extra.iter().map(|c| match *c {
                "mass" => s.mass().of(i),
                "age" => s.ages().map_or(0.0, |a| a[i]),
                "lifetime" => s.lifetimes().map_or(0.0, |a| a[i]),
                "r" => col[0],
                "g" => col[1],
                "b" => col[2],
                "size" => s.size(i).unwrap_or(1.0),
                "pinned" => f64::from(u8::from(s.is_pinned(i))),
                _ => 0.0,
            }));
            row(&r);
        }
        for p in &self.procedural {
            r.clear();
            r.extend_from_slice(&[frame as f64, t, p.id as f64]);
            r.extend_from_slice(&p.state(t));
            let col = p.colour.unwrap_or([0.0; 3]);
            r.extend(extra.iter().map(|c| match *c {
                "mass" | "size" => 1.0,
                "r" => col[0],
                "g" => col[1],
                "b" => col[2],
                _ => 0.0,
            }));
            row(&r);
        }
    }
}

impl Procedural {
    /// x, y, z, vx, vy, vz at time t.
    pub fn state(&self, t: f64) -> [f64; 6] {
        let v = [t];
        [
            self.pos[0].eval(&v),
            self.pos[1].eval(&v),
            self.pos[2].eval(&v),
            self.vel[0].eval(&v),
            self.vel[1].eval(&v),
            self.vel[2].eval(&v),
        ]
    }
}

/// Parses an expression of `vars`, naming the key and line on failure.
fn expr(
    text: &str, span: std::ops::Range<usize>, key: &str, src: &str, vars: &[&str],
) -> Result<Expr, SceneError> {
    Expr::parse(src, vars).map_err(|e| {
        err(
            text,
            span,
            key,
            format!(
                "cannot parse '{}': {} (at '{}', character {})",
                tangent_expr::excerpt(src),
                e.message,
                e.token,
                e.position + 1
            ),
        )
    })
}

/// The first `nan` or `inf` written as a TOML value, as an error naming its line and
/// key. TOML accepts them as floats; in a scene they would only surface later as a
/// non-finite state at frame 1, or pass quietly where nothing reads them (a force on no
/// particles). `lifetime = inf` is allowed: it means "forever", the default. The walk
/// is over toml_edit's document, the parser `toml` itself uses, for its spans.
fn non_finite_literal(text: &str) -> Option<SceneError> {
    use toml_edit::{Item, Value};
    fn value(text: &str, key: &str, v: &Value) -> Option<SceneError> {
        match v {
            Value::Float(f) if !f.value().is_finite() => {
                let forever = key.ends_with(".lifetime") && *f.value() == f64::INFINITY;
                (!forever).then(|| {
                    err(
                        text,
                        v.span().unwrap_or(0..0),
                        key,
                        format!(
                            "{} is not a finite number (only lifetime may be inf, meaning forever)",
                            f.value()
                        ),
                    )
                })
            }
            Value::Array(a) => a.iter().find_map(|x| value(text, key, x)),
            Value::InlineTable(t) => t
                .iter()
                .find_map(|(k, x)| value(text, &format!("{key}.{k}"), x)),
            _ => None,
        }
    }
    fn item(text: &str, key: &str, it: &Item) -> Option<SceneError> {
        let sub = |k: &str| {
            if key.is_empty() {
                k.to_string()
            } else {
                format!("{key}.{k}")
            }
        };
        match it {
            Item::Value(v) => value(text, key, v),
            Item::Table(t) => t.iter().find_map(|(k, x)| item(text, &sub(k), x)),
            Item::ArrayOfTables(a) => a
                .iter()
                .find_map(|t| t.iter().find_map(|(k, x)| item(text, &sub(k), x))),
            Item::None => None,
        }
    }
    // A document that does not parse is reported by the typed parse that follows.
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    item(text, "", doc.as_item())
}

/// A count key (at least 1), or `default` when absent.
fn count_key(
    text: &str, v: &Option<Spanned<i64>>, key: &str, default: usize,
) -> Result<usize, SceneError> {
    match v {
        Some(v) if *v.get_ref() < 1 => Err(err(
            text,
            v.span(),
            key,
            format!("must be at least 1 (got {})", v.get_ref()),
        )),
        Some(v) => Ok(*v.get_ref() as usize),
        None => Ok(default),
    }
}

/// Refuses a scene that could come to hold more than `simulation.max_particles`
/// particles, before any is allocated: an emitter's rate of 1e12 per second would
/// otherwise fill the memory in its first frame. The bound counts explicit, lattice and
/// cluster particles, and for each emitter its bursts plus its highest rate times the
/// longest any of its particles can live (or the duration, if shorter) and one frame.
///
/// Returns the limit, which the simulation then enforces frame by frame as well.
fn check_particle_budget(text: &str, f: &File) -> Result<usize, SceneError> {
    let s = &f.simulation;
    let max = count_key(
        text,
        &s.max_particles,
        "simulation.max_particles",
        DEFAULT_MAX_PARTICLES,
    )?;
    if let Some(v) = s
        .max_particles
        .as_ref()
        .filter(|_| max > crate::MAX_PARTICLES_CEILING)
    {
        return Err(err(
            text,
            v.span(),
            "simulation.max_particles",
            format!(
                "{max} is more than the {} particles a simulation may hold (their state alone would take {:.1} GB)",
                crate::MAX_PARTICLES_CEILING,
                max as f64 * 48.0 / 1e9
            ),
        ));
    }
    let (duration, frame) = (*s.duration.get_ref(), 1.0 / s.fps.get_ref());
    let mut n = f.particle.len() as f64;
    // The largest single source, which the error points at.
    let mut worst: Option<(f64, std::ops::Range<usize>, &str, String)> = None;
    let mut count = |m: f64, span, key, what: String| {
        n += m;
        if worst.as_ref().is_none_or(|w| m > w.0) {
            worst = Some((m, span, key, what));
        }
    };
    for (k, l) in f.lattice.iter().enumerate() {
        let m = 4.0 * l.cells.get_ref().iter().map(|&c| c as f64).product::<f64>();
        count(
            m,
            l.cells.span(),
            "lattice.cells",
            format!("lattice {}", k + 1),
        );
    }
    for (k, c) in f.cluster.iter().enumerate() {
        count(
            *c.n.get_ref() as f64,
            c.n.span(),
            "cluster.n",
            format!("cluster {}", k + 1),
        );
    }
    for (k, e) in f.emitter.iter().enumerate() {
        let rate = e.rate.get_ref() + e.rate_variance.abs();
        let life = (*e.lifetime.get_ref() + e.lifetime_variance.abs()).min(duration);
        // A frame's births are all allocated before any of them can die.
        let m = rate * (life + frame)
            + 1.0
            + e.bursts
                .iter()
                .flat_map(|b| b.get_ref())
                .map(|b| b.1 as f64)
                .sum::<f64>();
        count(
            m,
            e.rate.span(),
            "emitter.rate",
            format!("emitter {}", k + 1),
        );
    }
    if n > max as f64 {
        let (span, key, what) = match worst {
            Some((m, sp, key, who)) => (sp, key, format!(" ({who} alone up to {m:.3e})")),
            None => (s.duration.span(), "simulation.max_particles", String::new()),
        };
        return Err(err(
            text,
            span,
            key,
            format!(
                "the scene could hold up to {n:.3e} particles{what}, more than simulation.max_particles = {max}; raise it if that is meant"
            ),
        ));
    }
    Ok(max)
}

/// Parses and validates a scene; `integrator` and `seed` override the file's.
pub fn parse(text: &str, integrator: Option<&str>, seed: Option<u64>) -> Result<Scene, SceneError> {
    let f: File = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
            .map_or(String::new(), |l| format!("line {l}: "));
        SceneError {
            message: format!("{line}{}", e.message()),
        }
    })?;
    if let Some(e) = non_finite_literal(text) {
        return Err(e);
    }
    let s = &f.simulation;
    if !(s.duration.get_ref().is_finite() && *s.duration.get_ref() > 0.0) {
        return Err(err(
            text,
            s.duration.span(),
            "simulation.duration",
            "must be a positive number of seconds".into(),
        ));
    }
    if !(s.fps.get_ref().is_finite() && *s.fps.get_ref() > 0.0) {
        return Err(err(
            text,
            s.fps.span(),
            "simulation.fps",
            format!("must be > 0 (got {})", s.fps.get_ref()),
        ));
    }
    // Before any particle is built: a lattice or emitter may ask for more than fits.
    let max_particles = check_particle_budget(text, &f)?;
    let name = integrator
        .map(str::to_string)
        .or_else(|| s.integrator.as_ref().map(|i| i.get_ref().clone()))
        .unwrap_or_else(|| "velocity-verlet".into());
    // "verlet" is the scene format's short name for velocity Verlet.
    let lookup = if name == "verlet" {
        "velocity-verlet"
    } else {
        name.as_str()
    };
    let method = ode::Method::by_name(lookup).map_err(|e| match &s.integrator {
        Some(i) if integrator.is_none() => {
            err(text, i.span(), "simulation.integrator", e.to_string())
        }
        _ => SceneError {
            message: format!("--integrator: {e}"),
        },
    })?;
    let substeps = count_key(text, &s.substeps, "simulation.substeps", 1)? as f64;
    let dt = 1.0 / s.fps.get_ref();
    let (sys, n) = particles(text, &f, seed)?;
    let mut sys = sys;
    let mut summary = vec![format!("{n} particles")];
    forces(text, &f, &mut sys, n)?;
    summary.push(format!(
        "forces: {}",
        if sys.force_names().is_empty() {
            "none".into()
        } else {
            // Runs of one kind as one entry (a cloth has thousands of springs).
            let names = sys.force_names();
            let mut runs: Vec<(&str, usize)> = Vec::new();
            for n in names {
                match runs.last_mut() {
                    Some((last, k)) if *last == n => *k += 1,
                    _ => runs.push((n, 1)),
                }
            }
            runs.iter()
                .map(|&(n, k)| {
                    if k == 1 {
                        n.to_string()
                    } else {
                        format!("{n} ×{k}")
                    }
                })
                .collect::<Vec<_>>()
                .join(", ")
        }
    ));
    let h = dt / substeps;
    let mut sim = Simulation::new(sys, method, h).map_err(|e| SceneError {
        message: e.to_string(),
    })?;
    if let Some(r) = &s.rtol {
        if !(r.get_ref().is_finite() && *r.get_ref() > 0.0) {
            return Err(err(text, r.span(), "simulation.rtol", "must be > 0".into()));
        }
        sim = sim.with_tolerances(*r.get_ref(), *r.get_ref() * 1e-3);
    }
    // Fixed steps for a method with an error estimate when the scene says so
    // (backward Euler one step a frame, as Baraff & Witkin step cloth).
    let adaptive = match &s.adaptive {
        Some(a) if *a.get_ref() && !method.is_adaptive() => {
            return Err(err(
                text,
                a.span(),
                "simulation.adaptive",
                format!("integrator {name} has no error estimate: it takes fixed steps (substeps)"),
            ))
        }
        Some(a) => *a.get_ref(),
        None => method.is_adaptive(),
    };
    if let (false, Some(r)) = (adaptive, &s.rtol) {
        return Err(err(
            text,
            r.span(),
            "simulation.rtol",
            "fixed steps (adaptive = false or a fixed-step integrator) take substeps, not rtol"
                .into(),
        ));
    }
    if method.is_adaptive() && !adaptive {
        sim = sim.with_fixed_steps();
    }
    if let Some(nw) = &s.newton {
        let newton = match nw.get_ref().as_str() {
            "converge" => ode::Newton::Converge,
            "once" if adaptive => {
                return Err(err(
                    text,
                    nw.span(),
                    "simulation.newton",
                    "one Newton iteration a stage needs fixed steps (adaptive = false)".into(),
                ))
            }
            "once" => ode::Newton::Once,
            other => {
                return Err(unknown(
                    text,
                    nw.span(),
                    "simulation.newton",
                    "Newton iteration",
                    other,
                    "converge, once",
                ))
            }
        };
        sim = sim.with_newton(newton);
    }
    sim = sim
        .seed(seed.or(s.seed).unwrap_or(1))
        .with_max_particles(max_particles);
    if s.max_steps.is_some() {
        let n = count_key(text, &s.max_steps, "simulation.max_steps", 1)?;
        sim = sim.with_max_steps(n);
    }
    if let Some(b) = &s.bounds {
        let [lo, hi] = *b.get_ref();
        sim = sim.bounds(lo, hi).map_err(|x| match x {
            crate::ParticleError::Invalid { reason, .. } => {
                err(text, b.span(), "simulation.bounds", reason)
            }
            x => err(text, b.span(), "simulation.bounds", x.to_string()),
        })?;
        summary.push(format!(
            "bounds {} .. {}",
            crate::view::point(lo),
            crate::view::point(hi)
        ));
    }
    if s.exact_contacts == Some(true) {
        sim = sim.contacts(Contacts::Exact);
    }
    emitters(text, &f, &mut sim, &mut summary)?;
    colliders(text, &f, &mut sim, &mut summary)?;
    summary.push(format!(
        "integrator {name}, {} substeps per frame, {} fps, {} s",
        substeps,
        s.fps.get_ref(),
        s.duration.get_ref()
    ));
    let procedural = procedural(text, &f, n, &mut sim, &mut summary)?;
    let mut render = render(text, &f, &mut summary)?;
    render.links = sim.system().links();
    Ok(Scene {
        duration: *s.duration.get_ref(),
        fps: *s.fps.get_ref(),
        sim,
        integrator: name,
        summary,
        procedural,
        render,
    })
}
