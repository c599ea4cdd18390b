//! One builder a section of the scene file: each reads its section, checks what the
//! constructors cannot know (which key and line a value came from), and builds through
//! the validating constructors of the particle API.

use super::{err, expr, key_span, unknown, File, ForceSec, Procedural, SceneError};
use crate::cloth::{Cloth, Pin, Plane};
use crate::collide::{Collider, OnHit};
use crate::emit::{EmitShape, Emitter, Spread};
use crate::flock::Flock;
use crate::forces::{Field, NBody, Spring, Vortex};
use crate::pair::LennardJones;
use crate::view::{RenderSettings, View};
use crate::{Mass, ParticleError, ParticleSystem, Simulation};
use tangent_expr::Expr;

/// A constructor's refusal at the key it came from.
fn at(text: &str, span: std::ops::Range<usize>, key: &str, e: ParticleError) -> SceneError {
    match e {
        ParticleError::Invalid { reason, .. } => err(text, span, key, reason),
        e => err(text, span, key, e.to_string()),
    }
}

/// `[[particle]]`, `[[lattice]]` and `[[cluster]]`: the initial state and masses.
pub(super) fn particles(
    text: &str, f: &File, seed: Option<u64>,
) -> Result<(ParticleSystem, usize), SceneError> {
    let s = &f.simulation;
    let mut state = Vec::with_capacity(6 * f.particle.len());
    let mut masses = Vec::new();
    let mut any_mass = false;
    for p in &f.particle {
        state.extend_from_slice(&p.position);
        state.extend_from_slice(&p.velocity);
        let m = match &p.mass {
            Some(m) => {
                if !(m.get_ref().is_finite() && *m.get_ref() > 0.0) {
                    return Err(err(
                        text,
                        m.span(),
                        "particle.mass",
                        format!("must be > 0 (got {})", m.get_ref()),
                    ));
                }
                any_mass = true;
                *m.get_ref()
            }
            None => 1.0,
        };
        masses.push(m);
    }
    // Lattices and clusters: many particles at once, drawn from the scene's seed.
    let mut rng = crate::emit::Rng::new(seed.or(s.seed).unwrap_or(1) ^ 0x9e37_79b9_7f4a_7c15);
    for l in &f.lattice {
        if l.kind.get_ref() != "fcc" {
            return Err(unknown(
                text,
                l.kind.span(),
                "lattice.kind",
                "lattice",
                l.kind.get_ref(),
                "fcc",
            ));
        }
        let rho = *l.density.get_ref();
        let valid = rho.is_finite()
            && rho > 0.0
            && l.mass.is_finite()
            && l.mass > 0.0
            && l.temperature.is_finite()
            && l.temperature >= 0.0;
        if !valid {
            return Err(err(
                text,
                l.density.span(),
                "lattice.density",
                "density and mass must be > 0, temperature >= 0".into(),
            ));
        }
        if let Some(&c) = l.cells.get_ref().iter().find(|&&c| c < 1) {
            return Err(err(
                text,
                l.cells.span(),
                "lattice.cells",
                format!("each count must be at least 1 (got {c})"),
            ));
        }
        let a = (4.0 / rho).cbrt();
        let sites = crate::init::fcc(*l.cells.get_ref(), a, l.origin);
        let vel = crate::init::maxwell(sites.len(), l.temperature, l.mass, &mut rng);
        for (p, v) in sites.iter().zip(&vel) {
            state.extend_from_slice(p);
            state.extend_from_slice(v);
            masses.push(l.mass);
        }
        any_mass |= l.mass != 1.0;
    }
    for c in &f.cluster {
        let (a, m, cn) = (*c.radius.get_ref(), *c.mass.get_ref(), *c.n.get_ref());
        if cn == 0 {
            return Err(err(
                text,
                c.n.span(),
                "cluster.n",
                "must be at least 1 (got 0)".into(),
            ));
        }
        for (v, sp, key) in [
            (a, c.radius.span(), "cluster.radius"),
            (m, c.mass.span(), "cluster.mass"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(text, sp, key, format!("must be > 0 (got {v})")));
            }
        }
        if !(c.g.is_finite() && c.g > 0.0) {
            return Err(err(
                text,
                c.n.span(),
                "cluster.G",
                format!("must be finite and > 0 (got {})", ode::shortest(c.g)),
            ));
        }
        for (p, v) in crate::init::plummer(cn, a, m, c.g, &mut rng) {
            state.extend_from_slice(&[0, 1, 2].map(|k| c.center[k] + p[k]));
            state.extend_from_slice(&[0, 1, 2].map(|k| c.velocity[k] + v[k]));
            masses.push(m / cn as f64);
        }
        any_mass = true;
    }
    // Cloths: their particles here, their springs and pins once the system exists.
    let mut cloths = Vec::with_capacity(f.cloth.len());
    for sec in &f.cloth {
        let c = cloth(text, sec)?;
        if !f.emitter.is_empty() {
            return Err(err(
                text,
                sec.span(),
                "cloth",
                "a cloth's springs join particles by id and cannot be combined with emitters (births and deaths renumber the state)".into(),
            ));
        }
        let (first, m) = (masses.len(), c.mass / c.len() as f64);
        for p in c.positions() {
            state.extend_from_slice(&p);
            state.extend_from_slice(&[0.0; 3]);
            masses.push(m);
        }
        any_mass |= m != 1.0;
        cloths.push((first, c));
    }
    let n = masses.len();
    let mut sys = ParticleSystem::new(state);
    // Only a column when masses differ: one value otherwise.
    if any_mass {
        if masses.iter().all(|&m| m == masses[0]) {
            sys = sys.with_mass(Mass::Uniform(masses[0]));
        } else {
            sys = sys.with_mass(Mass::PerParticle(masses));
        }
    }
    for (i, p) in f.particle.iter().enumerate() {
        if p.pinned {
            sys.pin(i);
        }
    }
    for (first, c) in &cloths {
        let springs = c.springs(*first).map_err(|e| at(text, 0..0, "cloth", e))?;
        springs.into_iter().for_each(|s| sys.add_force(s));
        c.pinned().into_iter().for_each(|i| sys.pin(first + i));
    }
    Ok((sys, n))
}

/// One `[[cloth]]` table, checked by [`Cloth::check`] with its errors at their keys.
fn cloth(text: &str, sec: &toml::Spanned<super::file::ClothSec>) -> Result<Cloth, SceneError> {
    let c = sec.get_ref();
    let span = sec.span();
    let key = |k: &str| key_span(text, span.clone(), k);
    let size = |v: i64, k: &str| {
        usize::try_from(v).map_err(|_| {
            err(
                text,
                key(k),
                &format!("cloth.{k}"),
                format!("must be at least 2 (got {v})"),
            )
        })
    };
    let plane = match c.plane.as_deref().unwrap_or("xz") {
        "xz" => Plane::Xz,
        "xy" => Plane::Xy,
        other => {
            return Err(unknown(
                text,
                key("plane"),
                "cloth.plane",
                "plane",
                other,
                "xz, xy",
            ))
        }
    };
    let pin = match c.pin.as_deref() {
        None => Pin::None,
        Some(name) => Pin::from_name(name).ok_or_else(|| {
            unknown(
                text,
                key("pin"),
                "cloth.pin",
                "pin",
                name,
                &Pin::NAMES.join(", "),
            )
        })?,
    };
    let cloth = Cloth {
        rows: size(c.rows, "rows")?,
        cols: size(c.cols, "cols")?,
        spacing: c.spacing,
        origin: c.origin,
        plane,
        mass: c.mass.unwrap_or(1.0),
        stiffness: c.stiffness,
        shear: c.shear_stiffness.unwrap_or(c.stiffness),
        bend: c.bend_stiffness.unwrap_or(0.1 * c.stiffness),
        damping: c.damping,
        pin,
    };
    cloth.check().map_err(|e| {
        let name = match &e {
            ParticleError::Invalid { what, .. } => what.to_string(),
            _ => "cloth".into(),
        };
        let k = name.strip_prefix("cloth.").unwrap_or(&name).to_string();
        at(text, key(&k), &name, e)
    })?;
    Ok(cloth)
}

/// `[[force]]`.
pub(super) fn forces(
    text: &str, f: &File, sys: &mut ParticleSystem, n: usize,
) -> Result<(), SceneError> {
    for fs in &f.force {
        // A constructor's error names its parameter `object.key`: found as `key` in
        // the section, reported as `force.key`.
        let on_force = |x: ParticleError| match &x {
            ParticleError::Invalid { what, .. } => {
                let key = what.rsplit('.').next().unwrap_or(what);
                at(
                    text,
                    key_span(text, fs.span(), key),
                    &format!("force.{key}"),
                    x,
                )
            }
            _ => at(text, fs.span(), "force", x),
        };
        let what = fs.get_ref();
        match what {
            ForceSec::Gravity(x) => sys.add_force(x.clone()),
            ForceSec::Drag(x) => sys.add_force(x.clone()),
            ForceSec::QuadraticDrag(x) => sys.add_force(x.clone()),
            ForceSec::Wind(x) => sys.add_force(x.clone()),
            ForceSec::Attractor(x) => sys.add_force(x.clone()),
            ForceSec::Vortex { axis, strength } => {
                sys.add_force(Vortex::new(*axis, *strength).map_err(on_force)?)
            }
            ForceSec::Spring {
                a,
                b,
                k,
                rest,
                damping,
            } => {
                for (v, key) in [(*a, "a"), (*b, "b")] {
                    if v >= n {
                        return Err(err(
                            text,
                            key_span(text, fs.span(), key),
                            &format!("force.{key}"),
                            format!("a spring end must be a particle id below {n} (got {v})"),
                        ));
                    }
                }
                let spring = Spring::new(*a, *b, *k, *rest, *damping).map_err(on_force)?;
                if !f.emitter.is_empty() {
                    return Err(err(text, key_span(text, fs.span(), "kind"), "force.kind", "springs join particles by id and cannot be combined with emitters (births and deaths renumber the state)".into()));
                }
                sys.add_force(spring)
            }
            ForceSec::LennardJones {
                epsilon,
                sigma,
                cutoff,
                skin,
                period,
            } => {
                let lj = LennardJones::new(*epsilon, *sigma, *cutoff, *skin, *period)
                    .map_err(|m| err(text, fs.span(), "force (lennard-jones)", m))?;
                sys.add_force(lj)
            }
            ForceSec::Flock {
                radius,
                view_degrees,
                separation,
                alignment,
                cohesion,
                speed,
            } => {
                let flock = Flock::new(*radius).map_err(on_force)?;
                sys.add_force(
                    flock
                        .view_degrees(*view_degrees)
                        .weights(*separation, *alignment, *cohesion)
                        .speed(*speed),
                )
            }
            ForceSec::Field {
                fx,
                fy,
                fz,
                acceleration,
            } => {
                let vars = ["x", "y", "z", "t"];
                let e = [
                    ("fx", "force.fx", fx),
                    ("fy", "force.fy", fy),
                    ("fz", "force.fz", fz),
                ]
                .map(|(name, k, src)| expr(text, key_span(text, fs.span(), name), k, src, &vars));
                let [ex, ey, ez] = e;
                let (ex, ey, ez) = (ex?, ey?, ez?);
                sys.add_force(Field {
                    f: Box::new(move |t, p| {
                        let v = [p[0], p[1], p[2], t];
                        [ex.eval(&v), ey.eval(&v), ez.eval(&v)]
                    }),
                    acceleration: *acceleration,
                })
            }
            ForceSec::Nbody {
                g,
                softening,
                method,
                theta,
            } => match method.as_deref() {
                None | Some("direct") => {
                    sys.add_force(NBody::new(*g, *softening).map_err(on_force)?)
                }
                Some("barnes-hut") => {
                    let th = theta.unwrap_or(0.5);
                    sys.add_force(NBody::barnes_hut(*g, *softening, th).map_err(on_force)?)
                }
                Some(m) => {
                    return Err(unknown(
                        text,
                        key_span(text, fs.span(), "method"),
                        "force.method",
                        "method",
                        m,
                        "direct, barnes-hut",
                    ))
                }
            },
        }
    }
    Ok(())
}

/// `[[emitter]]`.
pub(super) fn emitters(
    text: &str, f: &File, sim: &mut Simulation, summary: &mut Vec<String>,
) -> Result<(), SceneError> {
    for e in &f.emitter {
        if crate::unit(*e.direction.get_ref()).is_none() {
            return Err(err(
                text,
                e.direction.span(),
                "emitter.direction",
                "must not be zero".into(),
            ));
        }
        let sizes_ok = e.radius.is_none_or(|r| r >= 0.0)
            && e.extent.is_none_or(|x| x.iter().all(|v| *v >= 0.0));
        if !sizes_ok {
            return Err(err(
                text,
                e.rate.span(),
                "emitter.radius / extent",
                format!(
                    "radius and extent must be >= 0 (got {:?}, {:?})",
                    e.radius, e.extent
                ),
            ));
        }
        let lifetime = *e.lifetime.get_ref();
        if lifetime.is_nan() || lifetime <= 0.0 {
            return Err(err(
                text,
                e.lifetime.span(),
                "emitter.lifetime",
                format!("must be > 0 (got {lifetime})"),
            ));
        }
        let shape = match e.shape.get_ref().as_str() {
            "point" => EmitShape::Point,
            "sphere" => EmitShape::Sphere {
                radius: e.radius.unwrap_or(1.0),
            },
            "disc" => EmitShape::Disc {
                radius: e.radius.unwrap_or(1.0),
            },
            "box" => {
                let s = e.extent.unwrap_or([1.0; 3]);
                EmitShape::Box {
                    half: [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0],
                }
            }
            other => {
                return Err(unknown(
                    text,
                    e.shape.span(),
                    "emitter.shape",
                    "shape",
                    other,
                    "point, sphere, box, disc",
                ))
            }
        };
        if !(e.rate.get_ref().is_finite() && *e.rate.get_ref() >= 0.0) {
            return Err(err(
                text,
                e.rate.span(),
                "emitter.rate",
                "must be >= 0".into(),
            ));
        }
        let mut em = Emitter::point(
            e.center,
            *e.rate.get_ref(),
            e.speed,
            *e.direction.get_ref(),
            lifetime,
        );
        em.shape = shape;
        em.rate = Spread {
            mean: *e.rate.get_ref(),
            variance: e.rate_variance,
        };
        em.speed = Spread {
            mean: e.speed,
            variance: e.speed_variance,
        };
        em.lifetime = Spread {
            mean: lifetime,
            variance: e.lifetime_variance,
        };
        em.spread_degrees = e.spread_degrees;
        let bursts = e.bursts.as_ref().map_or(&[][..], |b| b.get_ref());
        if let Some(&(t, _)) = bursts.iter().find(|b| !(b.0.is_finite() && b.0 >= 0.0)) {
            return Err(err(
                text,
                e.bursts.as_ref().map_or(e.rate.span(), |b| b.span()),
                "emitter.bursts",
                format!(
                    "a burst at t = {} is before the scene starts (t = 0)",
                    ode::shortest(t)
                ),
            ));
        }
        em.bursts = bursts.to_vec();
        em.colour = e.colour.map(|c0| (c0, e.colour_end.unwrap_or(c0)));
        em.colour_variance = e.colour_variance;
        if let Some(sz) = &e.size {
            if !(sz.get_ref().is_finite() && *sz.get_ref() > 0.0) {
                return Err(err(text, sz.span(), "emitter.size", "must be > 0".into()));
            }
            em.size = Some((
                Spread {
                    mean: *sz.get_ref(),
                    variance: e.size_variance,
                },
                e.size_end,
            ));
        }
        summary.push(format!(
            "emitter: {} at {}, {} ± {} per second",
            e.shape.get_ref(),
            crate::view::point(e.center),
            ode::shortest(*e.rate.get_ref()),
            ode::shortest(e.rate_variance)
        ));
        sim.add_emitter(em)
            .map_err(|x| at(text, e.rate.span(), "emitter", x))?;
    }
    Ok(())
}

/// `[[collider]]`.
pub(super) fn colliders(
    text: &str, f: &File, sim: &mut Simulation, summary: &mut Vec<String>,
) -> Result<(), SceneError> {
    for c in &f.collider {
        let (e, mu) = (*c.restitution.get_ref(), *c.friction.get_ref());
        // A refusal of the response names its own key; of the shape, the shape's.
        let refused = |x: ParticleError, span: std::ops::Range<usize>, key: &str| match &x {
            ParticleError::Invalid {
                what: "collider restitution",
                ..
            } => at(text, c.restitution.span(), "collider.restitution", x),
            ParticleError::Invalid {
                what: "collider friction",
                ..
            } => at(text, c.friction.span(), "collider.friction", x),
            _ => at(text, span, key, x),
        };
        let collider = match c.kind.get_ref().as_str() {
            "plane" => Collider::plane(c.point, *c.normal.get_ref(), e, mu)
                .map_err(|x| refused(x, c.normal.span(), "collider.normal"))?,
            "sphere" => {
                // A missing radius is named at the collider's kind.
                let (radius, span) = c
                    .radius
                    .as_ref()
                    .map_or((0.0, c.kind.span()), |r| (*r.get_ref(), r.span()));
                Collider::sphere(c.center, radius, c.inside, e, mu)
                    .map_err(|x| refused(x, span, "collider.radius"))?
            }
            "box" => {
                let (sz, span) = c
                    .size
                    .as_ref()
                    .map_or(([1.0; 3], c.kind.span()), |s| (*s.get_ref(), s.span()));
                Collider::cuboid(c.center, sz, c.inside, e, mu)
                    .map_err(|x| refused(x, span, "collider.size"))?
            }
            other => {
                return Err(unknown(
                    text,
                    c.kind.span(),
                    "collider.kind",
                    "collider",
                    other,
                    "plane, sphere, box",
                ))
            }
        };
        let on_hit = match c.on_hit.as_ref().map(|o| o.get_ref().as_str()) {
            None | Some("bounce") => OnHit::Bounce,
            Some("stick") => OnHit::Stick,
            Some("kill") => OnHit::Kill,
            Some(o) => {
                let sp = c.on_hit.as_ref().map(|x| x.span()).unwrap_or(0..0);
                return Err(err(
                    text,
                    sp,
                    "collider.on_hit",
                    format!("'{o}' is not bounce, stick or kill"),
                ));
            }
        };
        summary.push(format!("collider: {}", c.kind.get_ref()));
        sim.add_collider(collider.on_hit(on_hit));
    }
    Ok(())
}

/// `[[procedural]]`: particles moved by expressions of t, not integrated.
pub(super) fn procedural(
    text: &str, f: &File, n: usize, sim: &mut Simulation, summary: &mut Vec<String>,
) -> Result<Vec<Procedural>, SceneError> {
    let mut procedural = Vec::new();
    for (k, p) in f.procedural.iter().enumerate() {
        let mut pos = Vec::new();
        for (j, src) in p.position.get_ref().iter().enumerate() {
            let key = [
                "procedural.position[0]",
                "procedural.position[1]",
                "procedural.position[2]",
            ][j];
            pos.push(expr(text, p.position.span(), key, src, &["t"])?);
        }
        let pos: [Expr; 3] = pos.try_into().map_err(|_| SceneError {
            message: "procedural.position: three expressions".into(),
        })?;
        let vel = [0, 1, 2].map(|j| pos[j].derivative(0).simplify());
        procedural.push(Procedural {
            id: (n + k) as u64,
            pos,
            vel,
            colour: p.colour,
        });
    }
    if !procedural.is_empty() {
        sim.system_mut().reserve_ids(procedural.len());
        summary.push(format!("{} procedural particles", procedural.len()));
    }
    Ok(procedural)
}

/// `[render]`.
pub(super) fn render(
    text: &str, f: &File, summary: &mut Vec<String>,
) -> Result<RenderSettings, SceneError> {
    let mut render = RenderSettings::default();
    if let Some(r) = &f.render {
        if let Some(v) = &r.view {
            render.view = match v.get_ref().as_str() {
                "front" => View::Front,
                "top" => View::Top,
                "side" => View::Side,
                "perspective" => View::Perspective {
                    eye: r.eye,
                    target: r.target,
                    fov_degrees: r.fov_degrees.unwrap_or(45.0),
                },
                o => {
                    return Err(unknown(
                        text,
                        v.span(),
                        "render.view",
                        "view",
                        o,
                        "front, top, side, perspective",
                    ))
                }
            };
        }
        if let Some(p) = &r.point_size {
            if !(p.get_ref().is_finite() && *p.get_ref() > 0.0) {
                return Err(err(
                    text,
                    p.span(),
                    "render.point_size",
                    "must be > 0".into(),
                ));
            }
            render.point_size = *p.get_ref();
        }
        summary.push(format!("render: {}", render.view));
    }
    Ok(render)
}
