//! What the end-to-end tests of the command line share: running the binary, scratch
//! directories, and the check of an input error.

use std::path::PathBuf;
use std::process::{Command, Output};

pub fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ecm-remodel"))
        .args(args)
        .output()
        .expect("the cli binary runs")
}

/// A fresh path under the temporary directory, unique to this test process; nothing exists
/// there yet.
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs the command and checks it fails as bad input: exit code 2 and `needle` on stderr.
#[allow(dead_code)] // Not every test crate that shares this module checks input errors.
pub fn expect_input_error(args: &[&str], needle: &str) -> Output {
    let out = cli(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(
        stderr.contains(needle),
        "{args:?}: `{needle}` not in {stderr}"
    );
    out
}
