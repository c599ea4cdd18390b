//! `[[particle]]`, `[[lattice]]`, `[[cluster]]` and `[[cloth]]`: the initial state.

use super::at;
use crate::cloth::{Cloth, Pin, Plane};
use crate::scene::{err, key_span, unknown, File, SceneError};
use crate::{Mass, ParticleError, ParticleSystem};

/// `[[particle]]`, `[[lattice]]` and `[[cluster]]`: the initial state and masses.
pub(in crate::scene) fn particles(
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
fn cloth(
    text: &str, sec: &toml::Spanned<super::super::file::ClothSec>,
) -> Result<Cloth, SceneError> {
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
