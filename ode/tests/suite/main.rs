//! The `ode` integration tests as one binary: each file under `tests/` would be its own
//! executable, linked with the release profile's fat LTO (about a minute each on two
//! cores). `tests/alloc.rs` stays apart: its counting global allocator must not see the
//! other tests' threads.

mod adams;
mod blockwise;
mod convergence;
mod dae;
mod dense;
mod errors;
mod events;
mod implicit_machinery;
mod implicit_order;
mod lecture;
mod reference;
mod state_types;
mod step_counts;
mod stiff;
mod symplectic;
mod test_sets;
