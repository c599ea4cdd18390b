//! Cameras for drawing particles: three orthographic views and a perspective one.
//! Plain geometry, compiled without the `render` feature so that scene files can carry
//! their view settings either way.

use crate::vec3::{cross, dot, sub};

/// Which way the camera looks.
#[derive(Debug, Clone, PartialEq)]
pub enum View {
    /// Orthographic, x right and y up (looking along −z).
    Front,
    /// Orthographic from above, x right and −z up (looking along −y).
    Top,
    /// Orthographic from the side, z right and y up (looking along +x).
    Side,
    /// Perspective from `eye` towards `target` (both fitted to the particles when not
    /// given), y up, with a vertical field of view in degrees.
    Perspective {
        /// Camera position.
        eye: Option<[f64; 3]>,
        /// Point looked at.
        target: Option<[f64; 3]>,
        /// Full vertical field of view, degrees.
        fov_degrees: f64,
    },
}

/// A point as a scene file writes it: `[x, y, z]`, each number shortest.
pub fn point(p: [f64; 3]) -> String {
    format!(
        "[{}, {}, {}]",
        ode::shortest(p[0]),
        ode::shortest(p[1]),
        ode::shortest(p[2])
    )
}

impl std::fmt::Display for View {
    /// As the scene file's `[render]` table writes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            View::Front => write!(f, "front"),
            View::Top => write!(f, "top"),
            View::Side => write!(f, "side"),
            View::Perspective {
                eye,
                target,
                fov_degrees,
            } => {
                write!(f, "perspective, fov {}°", ode::shortest(*fov_degrees))?;
                match eye {
                    Some(e) => write!(f, ", eye {}", point(*e))?,
                    None => write!(f, ", eye fitted")?,
                }
                match target {
                    Some(t) => write!(f, ", target {}", point(*t)),
                    None => write!(f, ", target fitted"),
                }
            }
        }
    }
}

/// How frames are drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    /// The view.
    pub view: View,
    /// Radius in pixels of a particle of size 1 (at the target distance in perspective).
    pub point_size: f64,
    /// Pairs of particles (by index) drawn joined by a line: springs and cloth edges
    /// ([`crate::ParticleSystem::links`]).
    pub links: Vec<(usize, usize)>,
    /// Picture width and height in pixels. Sizes (point size, fonts, margins) are given
    /// for 480 pixels and scale with the smaller side, so a 1080² frame looks like a
    /// 480² one, only sharper.
    pub size: (u32, u32),
    /// How many frames of each particle's past positions are drawn behind it (0: none).
    pub trail: usize,
    /// Whether each particle carries a tick along its velocity (boids' heading).
    pub heading: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            view: View::Front,
            point_size: 3.0,
            links: Vec::new(),
            size: (480, 480),
            trail: 0,
            heading: false,
        }
    }
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt().max(1e-300);
    [a[0] / l, a[1] / l, a[2] / l]
}

/// A fitted camera: projects world points to the square [−1, 1]² (x right, y up).
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    kind: Kind,
    /// World bounding box of what it was fitted to (for a ground grid).
    pub bounds: ([f64; 3], [f64; 3]),
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Ortho {
        /// Screen axes as world directions, the window centre and half-width.
        right: [f64; 3],
        up: [f64; 3],
        centre: [f64; 2],
        half: f64,
    },
    Perspective {
        eye: [f64; 3],
        right: [f64; 3],
        up: [f64; 3],
        forward: [f64; 3],
        /// 1 / tan(fov / 2).
        focal: f64,
        /// Distance eye–target: depth at which sizes are drawn as given.
        depth: f64,
    },
}

/// The largest coordinate magnitude a camera is fitted to: a point farther out (or not
/// finite) is left out of the view, since a window around it would be narrower than
/// the spacing of floating-point numbers there, and plotting it would never finish.
pub const DRAWABLE: f64 = 1e15;

impl Camera {
    /// Fits `view` to the points (a fixed camera over a whole animation: pass every
    /// frame's positions, or the corners of their bounding box). Points beyond
    /// [`DRAWABLE`] are left out; no points: the unit cube.
    pub fn fit<'a>(view: &View, points: impl IntoIterator<Item = &'a [f64; 3]>) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in points {
            if p.iter().all(|v| v.abs() <= DRAWABLE) {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        if !lo[0].is_finite() {
            (lo, hi) = ([-1.0; 3], [1.0; 3]);
        }
        let c = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let ortho = |right: [f64; 3], up: [f64; 3]| {
            let ext = |d: [f64; 3]| (0..3).map(|k| d[k].abs() * (hi[k] - lo[k])).sum::<f64>();
            Kind::Ortho {
                right,
                up,
                centre: [dot(c, right), dot(c, up)],
                // Square, with a margin, so that circles look round.
                half: 0.55 * ext(right).max(ext(up)).max(1e-9),
            }
        };
        let kind = match view {
            View::Front => ortho([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            View::Top => ortho([1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
            View::Side => ortho([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
            View::Perspective {
                eye,
                target,
                fov_degrees,
            } => {
                let target = target.unwrap_or(c);
                let radius = 0.5 * dot(sub(hi, lo), sub(hi, lo)).sqrt().max(1e-9);
                let half_fov = (fov_degrees.clamp(1.0, 170.0) / 2.0).to_radians();
                // From the front, a little right and above, far enough to see it all.
                let eye = eye.unwrap_or_else(|| {
                    let d = unit([0.45, 0.35, 1.0]);
                    let dist = 1.15 * radius / half_fov.sin();
                    [0, 1, 2].map(|k| target[k] + dist * d[k])
                });
                let forward = unit(sub(target, eye));
                let mut right = cross(forward, [0.0, 1.0, 0.0]);
                if dot(right, right) < 1e-12 {
                    right = [1.0, 0.0, 0.0];
                }
                let right = unit(right);
                let up = cross(right, forward);
                Kind::Perspective {
                    eye,
                    right,
                    up,
                    forward,
                    focal: 1.0 / half_fov.tan(),
                    depth: dot(sub(target, eye), forward).max(1e-9),
                }
            }
        };
        Self {
            kind,
            bounds: (lo, hi),
        }
    }

    /// Screen position in [−1, 1]² and a size scale (1 at the target distance), or
    /// None behind the camera.
    pub fn project(&self, p: [f64; 3]) -> Option<([f64; 2], f64)> {
        match &self.kind {
            Kind::Ortho {
                right,
                up,
                centre,
                half,
            } => Some((
                [
                    (dot(p, *right) - centre[0]) / half,
                    (dot(p, *up) - centre[1]) / half,
                ],
                1.0,
            )),
            Kind::Perspective {
                eye,
                right,
                up,
                forward,
                focal,
                depth,
            } => {
                let d = sub(p, *eye);
                let z = dot(d, *forward);
                if z <= 1e-9 * depth {
                    return None;
                }
                Some((
                    [focal * dot(d, *right) / z, focal * dot(d, *up) / z],
                    depth / z,
                ))
            }
        }
    }

    /// Distance along the view direction (larger is farther), to draw far points first.
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        match &self.kind {
            Kind::Ortho { right, up, .. } => -dot(p, cross(*right, *up)),
            Kind::Perspective { eye, forward, .. } => dot(sub(p, *eye), *forward),
        }
    }

    /// Whether this is a perspective camera.
    pub fn is_perspective(&self) -> bool {
        matches!(self.kind, Kind::Perspective { .. })
    }

    /// The world window of an orthographic camera along its screen axes:
    /// ((x0, x1), (y0, y1)) in world units, for axis labels.
    pub fn ortho_window(&self) -> Option<((f64, f64), (f64, f64))> {
        match &self.kind {
            Kind::Ortho { centre, half, .. } => Some((
                (centre[0] - half, centre[0] + half),
                (centre[1] - half, centre[1] + half),
            )),
            Kind::Perspective { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_view_maps_the_box_into_the_square() {
        let pts = [[0.0, 0.0, 0.0], [2.0, 1.0, 5.0]];
        let c = Camera::fit(&View::Front, pts.iter());
        let (a, s) = c.project([1.0, 0.5, 3.0]).unwrap();
        assert_eq!((a, s), ([0.0, 0.0], 1.0));
        let (b, _) = c.project([2.0, 0.5, 0.0]).unwrap();
        assert!((b[0] - 1.0 / 1.1).abs() < 1e-12 && b[1] == 0.0);
    }

    #[test]
    fn perspective_puts_the_target_in_the_centre_and_shrinks_far_points() {
        let v = View::Perspective {
            eye: Some([0.0, 0.0, 10.0]),
            target: Some([0.0, 0.0, 0.0]),
            fov_degrees: 90.0,
        };
        let c = Camera::fit(&v, [[0.0; 3]].iter());
        let (p, s) = c.project([0.0, 0.0, 0.0]).unwrap();
        assert!(p[0].abs() < 1e-15 && p[1].abs() < 1e-15 && (s - 1.0).abs() < 1e-15);
        // tan(45°) = 1: a point at 45° off the axis lands on the edge of the square.
        let (q, s2) = c.project([5.0, 0.0, 5.0]).unwrap();
        assert!((q[0] - 1.0).abs() < 1e-12 && (s2 - 2.0).abs() < 1e-12);
        let (r, _) = c.project([0.0, 5.0, 5.0]).unwrap();
        assert!((r[1] - 1.0).abs() < 1e-12);
        assert!(c.project([0.0, 0.0, 11.0]).is_none());
        assert!(c.depth([0.0, 0.0, -5.0]) > c.depth([0.0, 0.0, 5.0]));
    }
}
