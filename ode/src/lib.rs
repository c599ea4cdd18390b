//! # ode — numerical integration of dx/dt = f(t, x)
//!
//! A generic toolkit: any state type implementing [`State`] (`Vec`, arrays, nalgebra
//! and faer vectors; `f64`, `f32` or double-double), any right-hand side (closures, or
//! types implementing [`System`]), and every method as data in a registry ([`Method`]).
//!
//! - [`Problem`]: f, the span, the initial state, and what is known about f (a
//!   Jacobian closure, a sparsity pattern, autonomy), with its events;
//! - [`solve`]: output at requested times from dense output, event location with
//!   state changes, statistics, typed errors with the partial solution;
//! - [`Integrator`] / [`Stepper`]: one accepted step at a time, with dense output;
//! - [`erk`], [`implicit`], [`symplectic`]: the methods (explicit Runge–Kutta from
//!   Euler to Verner 9(8); SDIRK, Radau IIA, BDF/NDF, Rosenbrock; symplectic Euler,
//!   velocity Verlet, Yoshida 4), and `auto`, which switches between stiff and
//!   non-stiff;
//! - [`analysis`]: stability, convergence, work-precision, stiffness and drift studies;
//! - [`problems`]: reference problems with published end values;
//! - [`tableau`]: Butcher tableaux and the rooted-tree order conditions.
//!
//! A stiff problem with its Jacobian as a second closure (ROBER, `examples/rober.rs`):
//!
//! ```
//! use ode::{solve, Method, Options, Problem};
//! let mut p = Problem::new(
//!     |_t, y: &Vec<f64>, dy: &mut Vec<f64>| {
//!         dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
//!         dy[2] = 3e7 * y[1] * y[1];
//!         dy[1] = -dy[0] - dy[2];
//!     },
//!     0.0, 1e11, vec![1.0, 0.0, 0.0],
//! )
//! .jacobian(|_t, y: &Vec<f64>, j: &mut [f64]| {
//!     // Column-major: j[col * 3 + row] = ∂f_row/∂y_col (zeroed before the call).
//!     (j[0], j[1]) = (-0.04, 0.04);
//!     (j[3], j[4], j[5]) = (1e4 * y[2], -1e4 * y[2] - 6e7 * y[1], 6e7 * y[1]);
//!     (j[6], j[7]) = (1e4 * y[1], -1e4 * y[1]);
//! })
//! .autonomous();
//! let sol = solve(&mut p, Method::by_name("radau5")?, &Options::tol(1e-10, 1e-14))
//!     .map_err(|f| f.error)?;
//! let err = ode::problems::rober_problem().error(&sol.y[0]).unwrap();
//! assert!(err < 1e-6);
//! # Ok::<(), ode::SolveError>(())
//! ```
//!
//! The Lorenz system with output at 1,000 times (`examples/lorenz.rs`):
//!
//! ```
//! use ode::{solve, Options, Output, Problem, erk::DOP853};
//! let (s, r, b) = (10.0, 28.0, 8.0 / 3.0);
//! let mut p = Problem::new(
//!     move |_t, u: &[f64; 3], du: &mut [f64; 3]| {
//!         *du = [s * (u[1] - u[0]), u[0] * (r - u[2]) - u[1], u[0] * u[1] - b * u[2]];
//!     },
//!     0.0, 10.0, [1.0, 1.0, 1.0],
//! );
//! let o = Options::tol(1e-10, 1e-10).with_output(Output::Every(0.01));
//! let sol = solve(&mut p, &DOP853, &o).map_err(|f| f.error)?;
//! assert_eq!(sol.t.len(), 1001);
//! # Ok::<(), ode::SolveError>(())
//! ```
#![deny(missing_docs)]

pub mod analysis;
mod control;
mod driver;
mod error;
mod linalg;
mod methods;
mod power;
pub mod problem;
pub mod problems;
mod scalar;
mod state;
mod stats;
pub mod tableau;

pub use control::{
    Atol, Controller, EventSettings, Newton, Options, StepControl, StepLimits, Tolerances,
};
pub use driver::dense::{DenseOutput, DenseParts};
pub use driver::solve::{
    solve, ActionFn, Direction, Event, EventAction, EventFn, EventHit, Failure, Output, Solution,
};
pub use driver::stepper::{Integrator, Stepper};
pub use error::{shortest, ErrorKind, SolveError};
pub use linalg::{LinearSolver, Sparsity};
pub use methods::{erk, implicit, symplectic};
pub use methods::{Method, MethodInfo};
pub use problem::{BlockSink, Problem, SecondOrder, Span, StepMap, System};
pub use scalar::Real;
pub use state::{FromSlice, State};
pub use stats::Stats;
