//! Interruptions end-to-end: a run killed with SIGKILL mid-solve continues with `run --resume`
//! to the energy of an uninterrupted run; SIGINT saves a checkpoint and exits with 130; a run
//! killed while rerunning into a directory leaves the previous run's files untouched there.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{cli, scratch};

fn scratch_dir(name: &str) -> PathBuf {
    scratch("cli-resume", name)
}

/// The reference pair in three load steps on a mesh fine enough to take a few seconds
/// unoptimised, checkpointing every 10 iterations.
fn run_args(out: &Path) -> Vec<String> {
    args_into(
        &[
            "run",
            "reference-pair",
            "--steps",
            "3",
            "--mesh-scale",
            "0.8",
            "--threads",
            "1",
            "--checkpoint-every",
            "10",
            "--quiet",
        ],
        out,
    )
}

/// `args` followed by `--out out`.
fn args_into(args: &[&str], out: &Path) -> Vec<String> {
    args.iter()
        .map(|s| s.to_string())
        .chain(["--out".to_string(), out.to_string_lossy().into_owned()])
        .collect()
}

fn spawn(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ecm-remodel"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the cli binary starts")
}

/// Sends SIGINT, as Ctrl-C would.
fn interrupt(child: &Child) {
    let pid = child.id().to_string();
    let sent = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(sent.success());
}

fn staging(out: &Path) -> PathBuf {
    out.with_file_name(format!(
        ".{}.partial",
        out.file_name().unwrap().to_string_lossy()
    ))
}

/// Waits until the run's checkpoint is inside load step `step` (not at its boundary).
fn wait_for_checkpoint_in_step(child: &mut Child, out: &Path, step: u64) {
    let file = staging(out).join("checkpoint.json");
    let start = Instant::now();
    loop {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the checkpoint was seen"
        );
        if let Some(c) = std::fs::read_to_string(&file)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        {
            if c["step"].as_u64() == Some(step) && c["iterations_in_step"].as_u64() > Some(0) {
                return;
            }
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits until the checkpoint is the boundary before load step `step`.
fn wait_for_boundary(child: &mut Child, out: &Path, step: u64) {
    let file = staging(out).join("checkpoint.json");
    let start = Instant::now();
    loop {
        assert!(child.try_wait().unwrap().is_none(), "the run ended first");
        if let Some(c) = std::fs::read_to_string(&file)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        {
            if c["step"].as_u64() == Some(step) {
                assert_eq!(c["iterations_in_step"].as_u64(), Some(0));
                return;
            }
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn uninterrupted_energy() -> f64 {
    let out = scratch_dir("whole");
    let r = cli(&run_args(&out)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    summary(&out)["energy"].as_f64().unwrap()
}

#[test]
fn a_run_killed_mid_solve_resumes_to_the_uninterrupted_energy() {
    let out = scratch_dir("killed");
    let mut child = spawn(&run_args(&out));
    wait_for_checkpoint_in_step(&mut child, &out, 2);
    child.kill().unwrap(); // SIGKILL: no handler runs.
    child.wait().unwrap();
    assert!(!out.exists(), "a killed run left a target directory");
    let r = cli(&["run", "--resume", out.to_str().unwrap(), "--quiet"]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(!staging(&out).exists(), "the staging directory stayed");
    let resumed = summary(&out);
    let whole = uninterrupted_energy();
    let e = resumed["energy"].as_f64().unwrap();
    // Restarting CG inside a step changes the path, not the minimum: both stop at
    // max|∇Π| < 1e-5, which bounds the energy difference far below this.
    assert!(
        (e - whole).abs() <= 1e-7 * whole.abs(),
        "resumed {e} vs uninterrupted {whole}"
    );
    assert_eq!(resumed["converged"], true);
    assert_eq!(resumed["steps"].as_array().unwrap().len(), 3);
    for name in [
        "fields.h5",
        "fields.xdmf",
        "density.png",
        "history.csv",
        "scenario.toml",
    ] {
        assert!(out.join(name).exists(), "{name} missing");
    }
}

#[test]
fn resuming_from_a_step_boundary_is_bit_identical() {
    // Checkpoints by time only (every hour): the only ones written are the step boundaries.
    let args = |out: &Path| {
        let mut a = run_args(out);
        let k = a.iter().position(|x| x == "--checkpoint-every").unwrap();
        a.splice(
            k..k + 2,
            ["--checkpoint-seconds".to_string(), "3600".to_string()],
        );
        a
    };
    let out = scratch_dir("boundary");
    let mut child = spawn(&args(&out));
    wait_for_boundary(&mut child, &out, 3);
    child.kill().unwrap();
    child.wait().unwrap();
    let r = cli(&["run", "--resume", out.to_str().unwrap(), "--quiet"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let whole = scratch_dir("boundary-whole");
    let w = cli(&args(&whole).iter().map(String::as_str).collect::<Vec<_>>());
    assert!(w.status.success());
    let (a, b) = (summary(&out), summary(&whole));
    assert_eq!(a["energy"].as_f64(), b["energy"].as_f64());
    assert_eq!(a["iterations"], b["iterations"]);
    assert_eq!(a["evaluations"], b["evaluations"]);
    assert_eq!(
        std::fs::read(out.join("history.csv")).unwrap(),
        std::fs::read(whole.join("history.csv")).unwrap()
    );
}

#[test]
fn sigint_saves_a_checkpoint_and_exits_with_130() {
    let out = scratch_dir("sigint");
    let mut child = spawn(&run_args(&out));
    wait_for_checkpoint_in_step(&mut child, &out, 2);
    interrupt(&child);
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted in load step"), "{stderr}");
    assert!(stderr.contains("ecm-remodel run --resume"), "{stderr}");
    assert!(staging(&out).join("checkpoint.json").exists());
    // Why it stopped, beside the last good state.
    let stopped = summary(&staging(&out));
    assert!(
        stopped["stopped"]
            .as_str()
            .unwrap()
            .contains("interrupted in load step 2"),
        "{stopped}"
    );
    assert_eq!(stopped["converged"], false);
    let r = cli(&["run", "--resume", out.to_str().unwrap(), "--quiet"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(summary(&out)["converged"], true);
}

#[test]
fn a_rerun_killed_midway_leaves_the_previous_run_whole_and_the_next_run_cleans_up() {
    let out = scratch_dir("rerun");
    let quick = |out: &Path| {
        let r = cli(&[
            "run",
            "reference-pair",
            "--mesh-scale",
            "2.5",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    };
    quick(&out);
    let files = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let before = files(&out);
    let mut child = spawn(&run_args(&out));
    wait_for_checkpoint_in_step(&mut child, &out, 2);
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        files(&out),
        before,
        "the killed rerun touched the previous run"
    );
    // A fresh run (not --resume) removes the dead run's staging directory and replaces the
    // previous run as a whole.
    let r = cli(&[
        "run",
        "reference-pair",
        "--mesh-scale",
        "2.5",
        "--steps",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(stderr.contains("removing the unfinished run"), "{stderr}");
    assert!(!staging(&out).exists());
    assert_eq!(summary(&out)["steps"].as_array().unwrap().len(), 2);
    let names: Vec<String> = files(&out).into_iter().map(|(n, _)| n).collect();
    assert_eq!(
        names,
        [
            ".ecm-remodel-run",
            "centres.csv",
            "centres.png",
            "density.png",
            "fields.h5",
            "fields.xdmf",
            "history.csv",
            "radial_bands.csv",
            "scenario.toml",
            "steps.csv",
            "summary.json",
            "tethers.csv"
        ]
    );
}

#[test]
fn an_interrupt_before_the_first_checkpoint_ends_the_run_and_leaves_nothing() {
    let out = scratch_dir("early-interrupt");
    // Meshing 380 000 cells takes seconds: the interrupt lands before any checkpoint.
    let mut child = spawn(&args_into(
        &["run", "reference-pair", "--mesh-scale", "0.25"],
        &out,
    ));
    std::thread::sleep(Duration::from_millis(700));
    assert!(child.try_wait().unwrap().is_none(), "finished too soon");
    interrupt(&child);
    let start = Instant::now();
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("nothing was written"), "{stderr}");
    assert!(start.elapsed() < Duration::from_secs(5));
    assert!(!out.exists() && !staging(&out).exists());
}

#[test]
fn a_tampered_checkpoint_is_refused_as_bad_input_and_left_as_it_was() {
    let out = scratch_dir("tampered");
    let mut child = spawn(&run_args(&out));
    wait_for_checkpoint_in_step(&mut child, &out, 2);
    child.kill().unwrap();
    child.wait().unwrap();
    let file = staging(&out).join("checkpoint.json");
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let scenario_file = staging(&out).join("scenario.toml");
    let scenario_before = std::fs::read(&scenario_file).unwrap();
    type Tamper = fn(&mut serde_json::Value);
    let cases: [(Tamper, &str); 5] = [
        (
            |c| {
                let text = c["scenario"]
                    .as_str()
                    .unwrap()
                    .replace("k = 10.0", "k = 20.0");
                c["scenario"] = text.into();
            },
            "the checkpoint's scenario differs from",
        ),
        (|c| c["step"] = 0.into(), "step = 0 is out of range"),
        (|c| c["step"] = 9.into(), "step = 9 is out of range"),
        (
            |c| c["x"] = serde_json::Value::Array(c["x"].as_array().unwrap()[..10].to_vec()),
            "it holds 10 unknowns",
        ),
        (|c| c["wall_time_s"] = (-1.0).into(), "values no run writes"),
    ];
    for (tamper, needle) in cases {
        let mut c = good.clone();
        tamper(&mut c);
        let text = serde_json::to_string(&c).unwrap();
        std::fs::write(&file, &text).unwrap();
        let r = cli(&["run", "--resume", out.to_str().unwrap(), "--quiet"]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{needle}: {stderr}");
        assert!(stderr.contains(needle), "{needle}: {stderr}");
        assert!(!stderr.contains("continue with"), "{stderr}");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
        assert_eq!(std::fs::read(&scenario_file).unwrap(), scenario_before);
        assert!(!out.exists());
    }
}

#[test]
fn two_runs_started_together_into_one_directory_leave_one_whole_run() {
    for attempt in 0..4 {
        let out = scratch_dir(&format!("race-{attempt}"));
        let args = args_into(
            &["run", "reference-pair", "--mesh-scale", "2.5", "--quiet"],
            &out,
        );
        let (a, b) = (spawn(&args), spawn(&args));
        let results = [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()];
        for r in &results {
            let stderr = String::from_utf8_lossy(&r.stderr);
            match r.status.code() {
                Some(0) => {}
                Some(2) => assert!(stderr.contains("another run"), "{stderr}"),
                other => panic!("exit {other:?}: {stderr}"),
            }
        }
        assert!(results.iter().any(|r| r.status.success()));
        assert_eq!(summary(&out)["converged"], true);
        let parent = out.parent().unwrap();
        let name = out.file_name().unwrap().to_string_lossy().into_owned();
        let leftovers: Vec<String> = std::fs::read_dir(parent)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(&format!(".{name}.")))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
}
