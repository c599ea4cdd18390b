//! The layers under the `tangent` commands: the one output layer every file goes
//! through ([`output`]), the figures ([`plot`]), the signals a long run watches
//! ([`interrupt`]) and how a command ends ([`Outcome`]).
//!
//! The commands themselves are the binary's (`src/main.rs`, `src/cmd/`), tested
//! through it by `tests/cli`; these layers carry unit tests of their own, and keeping
//! them in this library spares the test build a second compilation of every command.

pub mod interrupt;
pub mod output;
pub mod plot;

/// How a command ended: the exit codes of the spec.
pub enum Outcome {
    /// Bad input (usage, unparsable equation, invalid option): exit 2.
    BadInput(String),
    /// The solver failed after writing what it had: exit 3.
    SolverFailed(String),
    /// Standard output was closed by its reader: the command stops, quietly, exit 0.
    ReaderGone,
    /// A signal ended the run after it closed its files: exit 128 + the signal.
    Interrupted(String, u8),
}

impl Outcome {
    /// An `ode` error with the message `text`, sorted by `ode`'s own classification.
    pub fn of(e: &ode::SolveError, text: String) -> Self {
        match e.kind() {
            ode::ErrorKind::BadInput => Outcome::BadInput(text),
            _ => Outcome::SolverFailed(text),
        }
    }
}
