//! Analysis of methods (the studies issue builds on this): linear stability of
//! Runge–Kutta tableaux, computed from the same coefficients that step.

mod adams_region;
pub mod contour;
pub mod convergence;
pub mod drift;
pub mod stability;
pub mod stiffness;
pub mod work_precision;

/// The complex type the analysis works in.
pub use num_complex::Complex64;
