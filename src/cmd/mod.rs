//! One module a command.

pub mod problem;
pub mod scene;
pub mod solve;
pub mod study;
