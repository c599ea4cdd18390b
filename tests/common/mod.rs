//! What the command-line tests share: a command written as one line, as in the README.
#![allow(dead_code)] // each test crate uses part of it

/// The words of `line` as a shell splits them: on whitespace, with '…' and "…" keeping
/// spaces (and the other quote) inside one word.
pub fn words(line: &str) -> Vec<String> {
    let (mut out, mut word, mut quote, mut started) = (Vec::new(), String::new(), None, false);
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '\'' | '"') => (quote, started) = (Some(c), true),
            (None, c) if c.is_whitespace() => {
                if started {
                    out.push(std::mem::take(&mut word));
                    started = false;
                }
            }
            (None, c) => (word, started) = (word + &c.to_string(), true),
        }
    }
    assert!(quote.is_none(), "unclosed quote in {line:?}");
    if started {
        out.push(word);
    }
    out
}

/// A fresh directory for one test's files, named after it and this process.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tangent-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to `dir/name` and returns that path.
pub fn write_file(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn words_split_as_a_shell_does() {
    assert_eq!(
        words(r#"solve --eq "x' = v" --init 'x=1' --t1 10 ''"#),
        ["solve", "--eq", "x' = v", "--init", "x=1", "--t1", "10", ""]
    );
}
