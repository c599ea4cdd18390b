//! `[[emitter]]`.

use super::at;
use crate::emit::{EmitShape, Emitter, Spread};
use crate::scene::{err, unknown, File, SceneError};
use crate::Simulation;

/// `[[emitter]]`.
pub(in crate::scene) fn emitters(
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
