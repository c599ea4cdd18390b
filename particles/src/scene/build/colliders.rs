//! `[[collider]]` and `[render]`.

use super::at;
use crate::collide::{Collider, OnHit};
use crate::scene::{err, unknown, File, SceneError};
use crate::view::{RenderSettings, View};
use crate::{ParticleError, Simulation};

/// `[[collider]]`.
pub(in crate::scene) fn colliders(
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

/// `[render]`.
pub(in crate::scene) fn render(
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
        if let Some(r) = &r.resolution {
            let [w, h] = *r.get_ref();
            // Even sides: the video encoders' 4:2:0 chroma takes pixels in pairs.
            if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) || w % 2 != 0 || h % 2 != 0 {
                return Err(err(
                    text,
                    r.span(),
                    "render.resolution",
                    format!(
                        "[{w}, {h}]: width and height must be even numbers of pixels, 16 … 8192"
                    ),
                ));
            }
            render.size = (w as u32, h as u32);
        }
        if let Some(t) = &r.trail {
            let n = *t.get_ref();
            if !(0..=10_000).contains(&n) {
                return Err(err(
                    text,
                    t.span(),
                    "render.trail",
                    format!("{n}: a trail is 0 … 10000 frames long"),
                ));
            }
            render.trail = n as usize;
        }
        render.heading = r.heading.unwrap_or(false);
        let (w, h) = render.size;
        let mut extras = String::new();
        if r.resolution.is_some() {
            extras += &format!(", {w}×{h}");
        }
        if render.trail > 0 {
            extras += &format!(", trails of {} frames", render.trail);
        }
        if render.heading {
            extras += ", headings";
        }
        summary.push(format!("render: {}{extras}", render.view));
    }
    Ok(render)
}
