//! # ode — numerical integration of dx/dt = f(t, x)
//!
//! A generic toolkit: any state type implementing [`State`] (`Vec`, arrays, nalgebra
//! and faer vectors; `f64` or `f32`), any right-hand side implementing [`System`]
//! (closures do), and every method as data in a registry ([`Method`]).
//!
//! - [`erk`]: explicit Runge–Kutta tableaux from Euler to Verner 9(8) and DOP853;
//! - [`Integrator`]: one accepted step at a time, adaptive or fixed, with dense output;
//! - [`solve`] / [`solve_with_events`]: output at requested times from dense output,
//!   event location with state changes, statistics, typed errors;
//! - [`problems`]: reference problems with published end values;
//! - [`tableau`]: Butcher tableaux and the rooted-tree order conditions;
//! - [`analysis`]: stability, convergence, work-precision, stiffness and drift studies;
//! - [`symplectic`]: symplectic Euler, velocity Verlet and Yoshida 4 for x'' = a.
//!
//! ```
//! use ode::{solve, Method, Options, Output};
//! // The lecture's exponential decay, x' = -k x.
//! let k = 2.0;
//! let f = move |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -k * x[0];
//! let sol = solve(Method::by_name("tsit5")?, f, 0.0, vec![1.0], 1.0,
//!                 &Options::tol(1e-10, 1e-12), Output::End).map_err(|f| f.error)?;
//! assert!((sol.y[0][0] - (-2.0f64).exp()).abs() < 1e-9);
//! println!("{} rhs evaluations", sol.stats.rhs_evals);
//! # Ok::<(), ode::SolveError>(())
//! ```
#![deny(missing_docs)]

pub mod analysis;
mod auto;
mod control;
mod driver;
pub mod erk;
mod error;
pub mod implicit;
mod integrator;
mod linalg;
mod methods;
mod power;
pub mod problems;
mod scalar;
mod solve;
mod state;
mod stats;
pub mod symplectic;
mod system;
pub mod tableau;

pub use control::{Atol, Controller, Options};
pub use error::{shortest, ErrorKind, SolveError};
pub use integrator::{Integrator, Stepper};
pub use linalg::{LinearSolver, Sparsity};
pub use methods::{Method, MethodInfo};
pub use scalar::Real;
pub use solve::{
    solve, solve_with_events, ActionFn, Direction, Event, EventAction, EventFn, EventHit, Failure,
    Output, Solution,
};
pub use state::State;
pub use stats::Stats;
pub use system::{BlockMap, BlockSink, System};
