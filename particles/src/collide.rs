//! Collisions with implicit surfaces H(x) = 0, inside where H < 0 (plane, sphere, box and
//! their unions and intersections), with the lecture's response v ← v_t − ε v_n and
//! Coulomb friction on v_t.

use crate::error::{self, ParticleError};

/// An implicit surface.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// H = (x − p)·n̂.
    Plane {
        /// A point on the plane.
        point: [f64; 3],
        /// Unit normal, pointing outside.
        normal: [f64; 3],
    },
    /// H = |x − c| − r (solid ball: particles stay outside); with `inside` true,
    /// H = r − |x − c| (a spherical container).
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
        /// Keep particles inside instead of outside.
        inside: bool,
    },
    /// Axis-aligned box: H is the signed distance to its surface (solid: particles stay
    /// outside); with `inside` true, its negative (a container: particles stay inside).
    Box {
        /// Centre.
        center: [f64; 3],
        /// Half the edge lengths.
        half: [f64; 3],
        /// Keep particles inside instead of outside.
        inside: bool,
    },
    /// Union (min of H) and intersection (max of H) of shapes.
    Union(Vec<Shape>),
    /// Intersection.
    Intersection(Vec<Shape>),
}

impl Shape {
    /// H(x).
    #[inline]
    pub fn h(&self, x: [f64; 3]) -> f64 {
        match self {
            Shape::Plane { point, normal } => {
                (x[0] - point[0]) * normal[0]
                    + (x[1] - point[1]) * normal[1]
                    + (x[2] - point[2]) * normal[2]
            }
            Shape::Sphere {
                center,
                radius,
                inside,
            } => {
                let d = ((0..3).map(|k| (x[k] - center[k]).powi(2)).sum::<f64>()).sqrt();
                if *inside {
                    radius - d
                } else {
                    d - radius
                }
            }
            Shape::Box {
                center,
                half,
                inside,
            } => {
                let q = [0, 1, 2].map(|k| (x[k] - center[k]).abs() - half[k]);
                let outside = q.map(|v| v.max(0.0));
                let d =
                    (outside[0] * outside[0] + outside[1] * outside[1] + outside[2] * outside[2])
                        .sqrt()
                        + q[0].max(q[1]).max(q[2]).min(0.0);
                if *inside {
                    -d
                } else {
                    d
                }
            }
            Shape::Union(v) => v.iter().map(|s| s.h(x)).fold(f64::INFINITY, f64::min),
            Shape::Intersection(v) => v.iter().map(|s| s.h(x)).fold(f64::NEG_INFINITY, f64::max),
        }
    }
    /// ∇H(x) (by central differences for compound shapes).
    #[inline]
    pub fn grad(&self, x: [f64; 3]) -> [f64; 3] {
        match self {
            Shape::Plane { normal, .. } => *normal,
            Shape::Sphere { center, inside, .. } => {
                let d = [x[0] - center[0], x[1] - center[1], x[2] - center[2]];
                let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-300);
                let s = if *inside { -1.0 } else { 1.0 };
                [s * d[0] / r, s * d[1] / r, s * d[2] / r]
            }
            Shape::Box {
                center,
                half,
                inside,
            } => {
                // Nearest face (inside the box) or the direction to the nearest surface
                // point (outside): the gradient of the signed distance.
                let d = [0, 1, 2].map(|k| x[k] - center[k]);
                let q = [0, 1, 2].map(|k| d[k].abs() - half[k]);
                let s = if *inside { -1.0 } else { 1.0 };
                let g = if q.iter().all(|v| *v <= 0.0) {
                    let k = (0..3).fold(0, |b, k| if q[k] > q[b] { k } else { b });
                    let mut g = [0.0; 3];
                    g[k] = d[k].signum();
                    g
                } else {
                    let o = [0, 1, 2].map(|k| q[k].max(0.0) * d[k].signum());
                    let l = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt().max(1e-300);
                    o.map(|v| v / l)
                };
                g.map(|v| s * v)
            }
            _ => {
                let e = 1e-7;
                let mut g = [0.0; 3];
                for k in 0..3 {
                    let (mut a, mut b) = (x, x);
                    a[k] += e;
                    b[k] -= e;
                    g[k] = (self.h(a) - self.h(b)) / (2.0 * e);
                }
                g
            }
        }
    }
}

/// g / |g| (with |g| at least 1e-300), the normal the response uses.
#[inline]
pub(crate) fn unit(g: [f64; 3]) -> [f64; 3] {
    let gl = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-300);
    [g[0] / gl, g[1] / gl, g[2] / gl]
}

/// Moves a particle (its position, the first three numbers of `p`) where H = h and
/// ∇H = g onto the surface H = 0 along g: exact for planes and spheres, first order
/// otherwise.
#[inline]
pub(crate) fn onto_surface(p: &mut [f64], h: f64, g: [f64; 3]) {
    let g2 = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).max(1e-300);
    for k in 0..3 {
        p[k] -= h * g[k] / g2;
    }
}

/// What a hit does to the particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnHit {
    /// Reflect the normal velocity with the restitution.
    Bounce,
    /// Stop dead on the surface.
    Stick,
    /// Mark for removal (the frame loop removes it).
    Kill,
}

/// A collider: a shape and its response.
#[derive(Debug, Clone, PartialEq)]
pub struct Collider {
    /// The surface.
    pub shape: Shape,
    /// ε in v ← v_t − ε v_n.
    pub restitution: f64,
    /// Coulomb friction coefficient μ: |Δv_t| ≤ μ |Δv_n|.
    pub friction: f64,
    /// Response.
    pub on_hit: OnHit,
    /// Normal speeds below this after a bounce are zeroed (resting contact): the particle
    /// then neither jitters nor sinks.
    pub rest_speed: f64,
}

impl Collider {
    /// A plane collider through `point` with outward `normal` (normalised here; a zero
    /// normal is refused), bouncing with restitution ε ∈ [0, 1] and friction μ ≥ 0.
    pub fn plane(
        point: [f64; 3], normal: [f64; 3], restitution: f64, friction: f64,
    ) -> Result<Self, ParticleError> {
        let normal = error::direction(normal, "collider normal")?;
        Self::with_shape(Shape::Plane { point, normal }, restitution, friction)
    }

    /// A sphere of `radius` (> 0) about `center`; `inside`: particles are kept inside it.
    pub fn sphere(
        center: [f64; 3], radius: f64, inside: bool, restitution: f64, friction: f64,
    ) -> Result<Self, ParticleError> {
        let radius = error::positive(radius, "collider radius")?;
        Self::with_shape(
            Shape::Sphere {
                center,
                radius,
                inside,
            },
            restitution,
            friction,
        )
    }

    /// An axis-aligned box of edge lengths `size` (each > 0) about `center`; `inside`:
    /// particles are kept inside it.
    pub fn cuboid(
        center: [f64; 3], size: [f64; 3], inside: bool, restitution: f64, friction: f64,
    ) -> Result<Self, ParticleError> {
        if size.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(ParticleError::invalid(
                "collider size",
                format!("box edge lengths must be > 0 (got {size:?})"),
            ));
        }
        Self::with_shape(
            Shape::Box {
                center,
                half: size.map(|v| v / 2.0),
                inside,
            },
            restitution,
            friction,
        )
    }

    /// What happens to a particle that hits it (default: it bounces).
    pub fn on_hit(mut self, on_hit: OnHit) -> Self {
        self.on_hit = on_hit;
        self
    }

    /// Refuses a response no surface has: a restitution outside [0, 1] (above 1 a bounce
    /// would add energy) or a negative or non-finite friction coefficient.
    fn check_response(restitution: f64, friction: f64) -> Result<(), ParticleError> {
        let e_ok = (0.0..=1.0).contains(&restitution);
        error::check(restitution, e_ok, "collider restitution", "in [0, 1]")?;
        let mu_ok = friction.is_finite() && friction >= 0.0;
        error::check(friction, mu_ok, "collider friction", "finite and >= 0")?;
        Ok(())
    }

    fn with_shape(shape: Shape, restitution: f64, friction: f64) -> Result<Self, ParticleError> {
        Self::check_response(restitution, friction)?;
        Ok(Self {
            shape,
            restitution,
            friction,
            on_hit: OnHit::Bounce,
            rest_speed: 1e-3,
        })
    }

    /// H at a position.
    pub fn h(&self, x: [f64; 3]) -> f64 {
        self.shape.h(x)
    }

    /// The velocity response at a contact, on one particle's 6 numbers.
    pub fn respond(&self, p: &mut [f64]) {
        self.respond_with(p, self.rest_speed)
    }

    /// [`Collider::respond`] with a given resting-contact speed threshold.
    pub fn respond_with(&self, p: &mut [f64], rest_speed: f64) {
        let g = self.shape.grad([p[0], p[1], p[2]]);
        self.respond_along(p, g, rest_speed);
    }

    /// The response with ∇H at the particle already known.
    #[inline]
    fn respond_along(&self, p: &mut [f64], g: [f64; 3], rest_speed: f64) {
        self.respond_unit(p, unit(g), rest_speed);
    }

    /// The response along the unit normal n (from [`unit`]).
    #[inline]
    pub(crate) fn respond_unit(&self, p: &mut [f64], n: [f64; 3], rest_speed: f64) {
        let v = [p[3], p[4], p[5]];
        let vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        if vn >= 0.0 {
            return; // already leaving
        }
        let vt = [v[0] - vn * n[0], v[1] - vn * n[1], v[2] - vn * n[2]];
        let new_vn = match self.on_hit {
            OnHit::Bounce => {
                let w = -self.restitution * vn;
                if w < rest_speed {
                    0.0
                } else {
                    w
                }
            }
            _ => 0.0,
        };
        // Coulomb friction: the tangential speed drops by at most μ times the normal
        // impulse per unit mass, never below zero.
        let st2 = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
        let scale = if self.on_hit == OnHit::Stick || st2 == 0.0 {
            0.0
        } else if self.friction == 0.0 {
            // What the formula below gives without friction (1 − 0/st), without its
            // square root and division.
            1.0
        } else {
            (1.0 - self.friction * (new_vn - vn) / st2.sqrt()).max(0.0)
        };
        for k in 0..3 {
            p[3 + k] = scale * vt[k] + new_vn * n[k];
        }
    }

    /// Projection response: if the particle is inside, move it back to the surface along
    /// ∇H and apply [`Collider::respond`]. Returns whether it was a hit.
    pub fn resolve(&self, p: &mut [f64]) -> bool {
        self.resolve_with(p, self.rest_speed)
    }

    /// [`Collider::resolve`] with a given resting-contact speed threshold.
    #[inline]
    pub fn resolve_with(&self, p: &mut [f64], rest_speed: f64) -> bool {
        let x = [p[0], p[1], p[2]];
        let h = self.shape.h(x);
        if h >= 0.0 {
            return false;
        }
        self.project_and_respond(p, h, self.shape.grad(x), rest_speed);
        true
    }

    /// Moves a particle with H = h < 0 and gradient g there back to the surface, then
    /// responds (with the gradient at the new position).
    #[inline]
    fn project_and_respond(&self, p: &mut [f64], h: f64, g: [f64; 3], rest_speed: f64) {
        onto_surface(p, h, g);
        match self.shape {
            // A plane's gradient is the same everywhere.
            Shape::Plane { normal, .. } => self.respond_along(p, normal, rest_speed),
            _ => self.respond_with(p, rest_speed),
        }
    }
}
