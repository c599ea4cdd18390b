//! `[[force]]` and `[[procedural]]`.

use super::at;
use crate::flock::Flock;
use crate::forces::{Field, NBody, Spring, Vortex};
use crate::pair::{LennardJones, Rebuild};
use crate::scene::{err, expr, key_span, unknown, File, ForceSec, Procedural, SceneError};
use crate::{ParticleError, ParticleSystem, Simulation};
use tangent_expr::Expr;

/// `[[force]]`.
pub(in crate::scene) fn forces(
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
                rebuild_every,
            } => {
                let rebuild = rebuild_every.map_or(Rebuild::Checked, Rebuild::Every);
                let lj = LennardJones::new(*epsilon, *sigma, *cutoff, *skin, *period)
                    .map_err(|m| err(text, fs.span(), "force (lennard-jones)", m))?
                    .with_rebuild(rebuild)
                    .map_err(on_force)?;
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

/// `[[procedural]]`: particles moved by expressions of t, not integrated.
pub(in crate::scene) fn procedural(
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
