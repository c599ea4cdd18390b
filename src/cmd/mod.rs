//! One module a command.

pub mod problem;
pub mod scene;
pub mod solve;
pub mod study;

use crate::Outcome;
use std::io::Read;
use std::path::Path;

/// The largest scene or problem file read: a TOML document takes some 60 times its
/// size in memory while it is parsed, and a real one is far smaller (200 000 typed
/// equations take 9.4 MB).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The text of an input file, refused before it is parsed when it is over
/// [`MAX_INPUT_BYTES`] (also when it is a pipe, which is read only that far).
pub fn read_input(path: &Path) -> Result<String, Outcome> {
    let bad = |m: String| Outcome::BadInput(format!("{}: {m}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let too_big = |n: u64| {
        bad(format!(
            "{} MB is more than the {} MB an input file may hold",
            n.div_ceil(1 << 20),
            MAX_INPUT_BYTES >> 20
        ))
    };
    if let Ok(m) = file.metadata() {
        if m.is_file() && m.len() > MAX_INPUT_BYTES {
            return Err(too_big(m.len()));
        }
    }
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| bad(e.to_string()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| bad(format!("not UTF-8 text ({e})")))
}

/// A TOML error as `line N: message`, without the echo of the offending line that
/// the parser's own display gives (a line may be 200 KB long).
pub fn toml_error(text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {}", e.message())
        }
        None => e.message().to_string(),
    }
}
