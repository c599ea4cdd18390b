//! The command line, end to end: output formats, exit codes and error messages.

mod browser;
#[path = "../common/mod.rs"]
mod common;
mod frames;
mod hostile;
mod scene;
mod solve;
mod study;

use common::{scratch, words, write_file};
use std::process::Command;

/// Runs a command that must succeed with JSON output, and parses it.
fn json_ok<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> serde_json::Value {
    let (code, out, err) = tangent(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// Every command exits 2, without a panic, with a message that contains its needle.
fn refused(cases: &[(Vec<String>, &str)]) {
    for (args, needle) in cases {
        let (code, _, err) = tangent(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

fn tangent<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tangent"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}
