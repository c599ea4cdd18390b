//! One module a command.

pub mod scene;
pub mod solve;
pub mod study;
