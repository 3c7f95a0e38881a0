//! The bad-input corpus of `tests/bad_inputs/cases.toml`: every case is refused as bad input
//! (exit code 2) within 5 s, with its message fragment on stderr, and writes nothing: the
//! fresh working directory it runs in stays empty (default outputs go under `out/` there).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::Deserialize;

#[derive(Deserialize)]
struct Corpus {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    args: Vec<String>,
    expect: String,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs")
}

/// Runs `args` in `cwd`, killing it after `limit`. Returns (exit code, stderr, elapsed).
fn run_bounded(args: &[String], cwd: &Path, limit: Duration) -> (Option<i32>, String, Duration) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ecm-remodel"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the cli binary starts");
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            return (status.code(), stderr, start.elapsed());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return (
                None,
                "(killed: over the time limit)".into(),
                start.elapsed(),
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn every_bad_input_is_refused_fast_with_its_message_and_writes_nothing() {
    let dir = corpus_dir();
    let text = std::fs::read_to_string(dir.join("cases.toml")).unwrap();
    let corpus: Corpus = toml::from_str(&text).unwrap();
    assert!(corpus.case.len() >= 40, "{} cases", corpus.case.len());
    let mut failures = Vec::new();
    for (k, case) in corpus.case.iter().enumerate() {
        let cwd = std::env::temp_dir().join(format!("cli-bad-{}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&cwd);
        std::fs::create_dir_all(&cwd).unwrap();
        let args: Vec<String> = case
            .args
            .iter()
            .map(|a| match a.strip_prefix('@') {
                Some(file) => dir.join(file).to_string_lossy().into_owned(),
                None => a.clone(),
            })
            .collect();
        // Every case is refused well within 5 s; the limit kills a hang so the report names it.
        let (code, stderr, elapsed) = run_bounded(&args, &cwd, Duration::from_secs(20));
        let left: Vec<_> = std::fs::read_dir(&cwd)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        let mut wrong = Vec::new();
        if code != Some(2) {
            wrong.push(format!("exit code {code:?}"));
        }
        if !stderr.contains(&case.expect) {
            wrong.push(format!("no `{}`", case.expect));
        }
        if elapsed > Duration::from_secs(5) {
            wrong.push(format!("took {elapsed:?}"));
        }
        if !left.is_empty() {
            wrong.push(format!("left {left:?}"));
        }
        if !wrong.is_empty() {
            failures.push(format!(
                "{}: {}\n  stderr: {}",
                case.name,
                wrong.join(", "),
                stderr.trim()
            ));
        }
        let _ = std::fs::remove_dir_all(&cwd);
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        corpus.case.len(),
        failures.join("\n")
    );
}
