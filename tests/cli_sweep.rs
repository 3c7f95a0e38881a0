//! `ecm-remodel sweep` end to end: a 2 × 2 grid gives complete rows, the same on one and on two workers
//! (and, built with the `mpi` feature, on two MPI ranks); a killed sweep resumes with only its
//! unfinished points; bisection halves the bracket where the tether flag changes; malformed
//! specs are refused with exit code 2, naming the field, before anything is written.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{cli, expect_input_error, scratch};

/// The reference pair on its mesh at three times the sizes (about 2 700 cells, P1): four
/// points in well under a second each.
const SMALL: &str = r#"
name = "small"
base = "reference-pair"
set = { mesh_scale = 3.0 }
[[axis]]
field = "centre_distance"
values = [6.0, 8.0]
[[axis]]
field = "contraction"
values = [20, 40]
"#;

fn write_spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The rows of a sweep.csv as cells, header first.
fn table(csv: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

/// The rows without the wall time (the one column that differs between runs).
fn without_time(t: &[Vec<String>]) -> Vec<Vec<String>> {
    let col = t[0].iter().position(|c| c == "wall_time_s").unwrap();
    t.iter()
        .map(|r| {
            let mut r = r.clone();
            r.remove(col);
            r
        })
        .collect()
}

fn column(t: &[Vec<String>], name: &str) -> usize {
    t[0].iter().position(|c| c == name).unwrap()
}

fn run_ok(args: &[&str]) -> String {
    let out = cli(args);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{args:?}: {stderr}");
    stderr
}

#[test]
fn a_two_by_two_sweep_has_the_same_rows_on_one_and_on_two_workers() {
    let dir = scratch("sweep", "grid");
    let spec = write_spec(&dir, "small.toml", SMALL);
    let (one, two) = (dir.join("one"), dir.join("two"));
    run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&one),
        "--jobs",
        "1",
        "--quiet",
    ]);
    run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&two),
        "--jobs",
        "2",
        "--quiet",
    ]);
    let (a, b) = (table(&one.join("sweep.csv")), table(&two.join("sweep.csv")));
    assert_eq!(a.len(), 5, "a header and four rows: {a:?}");
    assert_eq!(without_time(&a), without_time(&b));
    // Every point finished and converged, in the grid's order (the last axis fastest).
    let (err, conv) = (column(&a, "error"), column(&a, "converged"));
    let keys: Vec<(&str, &str)> = a[1..]
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str()))
        .collect();
    assert_eq!(keys, [("6", "20"), ("6", "40"), ("8", "20"), ("8", "40")]);
    for r in &a[1..] {
        assert_eq!(r[err], "", "{r:?}");
        assert_eq!(r[conv], "true", "{r:?}");
    }
    // Deformed distance in deformed radii: farther for the farther pair, and larger at the
    // larger contraction (the radii shrink more than the centres approach).
    let d = column(&a, "deformed_distance_radii");
    let dr = |i: usize| a[i][d].parse::<f64>().unwrap();
    assert!(dr(3) > dr(1) && dr(4) > dr(2), "{a:?}");
    assert!(dr(2) > dr(1) && dr(4) > dr(3), "{a:?}");
    // At 20 % the reference distance 6 between radius-2 particles is 3 radii; the deformed
    // radius is 1.6, the centres come at most a little closer: about 3.75 radii.
    assert!((3.3..3.76).contains(&dr(1)), "{}", dr(1));
    for f in ["map.png", "summary.json", "sweep.toml"] {
        assert!(one.join(f).is_file(), "{f}");
    }
    let png = std::fs::read(one.join("map.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // A finished sweep started again runs nothing and leaves its rows as they were.
    let again = run_ok(&["sweep", s(&spec), "--out", s(&one), "--jobs", "1"]);
    assert!(
        again.contains("4 of 4 points already in sweep.csv"),
        "{again}"
    );
    assert_eq!(table(&one.join("sweep.csv")), a);
}

#[test]
fn keep_fields_writes_each_points_run_directory() {
    let dir = scratch("sweep", "keep");
    let spec = write_spec(
        &dir,
        "keep.toml",
        &SMALL.replace("name = \"small\"", "name = \"keep\"\nkeep_fields = true"),
    );
    let out = dir.join("out");
    run_ok(&["sweep", s(&spec), "--out", s(&out), "--quiet"]);
    for (d, c) in [("6", "20"), ("6", "40"), ("8", "20"), ("8", "40")] {
        let run = out
            .join("points")
            .join(format!("centre_distance={d}_contraction={c}"));
        for f in [
            "fields.h5",
            "fields.xdmf",
            "summary.json",
            "scenario.toml",
            "density.png",
        ] {
            assert!(run.join(f).is_file(), "{}", run.join(f).display());
        }
        // The point's own scenario: its centres 2 d apart, its contraction.
        let sc: toml::Value =
            toml::from_str(&std::fs::read_to_string(run.join("scenario.toml")).unwrap()).unwrap();
        let x0 = sc["geometry"]["holes"][0]["centre"][0].as_float().unwrap();
        assert_eq!(-2.0 * x0, d.parse::<f64>().unwrap());
    }
}

#[test]
fn a_killed_sweep_resumes_with_only_its_unfinished_points() {
    let dir = scratch("sweep", "resume");
    // The reference pair on its own mesh (24 k cells): about a second per point.
    let spec = write_spec(
        &dir,
        "resume.toml",
        r#"
        name = "resume"
        base = "reference-pair"
        [[axis]]
        field = "contraction"
        values = [10, 20, 30, 40, 50, 60]
        "#,
    );
    let out = dir.join("out");
    let csv = out.join("sweep.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ecm-remodel"))
        .args([
            "sweep",
            s(&spec),
            "--out",
            s(&out),
            "--jobs",
            "1",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let rows = |p: &Path| {
        std::fs::read_to_string(p)
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0)
    };
    while rows(&csv) < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no rows after 300 s"
        );
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = std::fs::read_to_string(&csv).unwrap();
    let done: Vec<&str> = before.lines().skip(1).collect();
    assert!(
        done.len() < 6,
        "the sweep finished before it was killed: make its points slower"
    );
    // A row cut off mid-write by the kill: dropped, and its point run again.
    std::fs::write(&csv, format!("{before}70,fal")).unwrap();
    let stderr = run_ok(&["sweep", s(&spec), "--out", s(&out), "--jobs", "1"]);
    let n = done.len();
    assert!(
        stderr.contains(&format!("{n} of 6 points already in sweep.csv")),
        "{stderr}"
    );
    assert_eq!(
        stderr.matches("] point").count(),
        6 - n,
        "only the unfinished points run: {stderr}"
    );
    let after = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(after.lines().count(), 7, "{after}");
    // The rows from before the kill, wall times included: read back, not rerun.
    for line in &done {
        assert!(after.lines().any(|l| l == *line), "{line} lost: {after}");
    }
    let t = table(&csv);
    let err = column(&t, "error");
    assert!(t[1..].iter().all(|r| r[err].is_empty()), "{after}");
}

#[test]
fn bisection_halves_the_bracket_where_the_tether_appears() {
    let dir = scratch("sweep", "refine");
    // The tether pair on its own mesh (P2, ε = 0.01 R) at three times its sizes and centres 5 apart: no
    // tether at 20 % contraction, one at 45 % (a 4-point study of about 20 s).
    let spec = write_spec(
        &dir,
        "refine.toml",
        r#"
        name = "refine"
        base = "tether-pair-fixed"
        set = { mesh_scale = 3.0 }
        [[axis]]
        field = "centre_distance"
        values = [5.0]
        [[axis]]
        field = "contraction"
        values = [20.0, 45.0]
        [refine]
        axis = "contraction"
        rounds = 2
        "#,
    );
    let out = dir.join("out");
    run_ok(&["sweep", s(&spec), "--out", s(&out), "--quiet"]);
    let t = table(&out.join("sweep.csv"));
    let tether = column(&t, "tether");
    let rows: Vec<(f64, bool)> = t[1..]
        .iter()
        .map(|r| (r[1].parse().unwrap(), r[tether] == "true"))
        .collect();
    assert_eq!(rows.len(), 4, "{t:?}");
    assert_eq!((rows[0], rows[1]), ((20.0, false), (45.0, true)), "{t:?}");
    // Round 1 halves [20, 45]; round 2 halves the half where the flag changed.
    assert_eq!(rows[2].0, 32.5);
    let (lo, hi) = if rows[2].1 {
        (20.0, 32.5)
    } else {
        (32.5, 45.0)
    };
    assert_eq!(rows[3].0, 0.5 * (lo + hi));
    // The separatrix is the bracket the two rounds left, and a tether lies above it.
    let sep = std::fs::read_to_string(out.join("separatrix.csv")).unwrap();
    let line: Vec<&str> = sep.lines().nth(1).unwrap().split(',').collect();
    let (below, above): (f64, f64) = (line[1].parse().unwrap(), line[2].parse().unwrap());
    assert_eq!(above - below, 6.25, "{sep}");
    assert_eq!(line[4], "true", "{sep}");
    let flag_at = |c: f64| rows.iter().find(|r| r.0 == c).unwrap().1;
    assert!(!flag_at(below) && flag_at(above), "{sep} {rows:?}");
}

#[test]
fn malformed_specs_are_refused_naming_the_field_and_write_nothing() {
    let dir = scratch("sweep", "bad");
    let grid = |axis: &str| format!("base = \"reference-pair\"\n[[axis]]\n{axis}\n");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown_top.toml",
            format!(
                "bogus = 1\n{}",
                grid("field = \"contraction\"\nvalues = [1]")
            ),
            "unknown field `bogus`",
        ),
        (
            "unknown_field.toml",
            grid("field = \"particles.kk\"\nvalues = [1.0]"),
            "unknown field `kk`",
        ),
        (
            "no_table.toml",
            grid("field = \"solver2.k\"\nvalues = [1.0]"),
            "the scenario has no table `solver2`",
        ),
        (
            "empty_axis.toml",
            grid("field = \"contraction\"\nvalues = []"),
            "axis[0] (contraction): values is empty",
        ),
        (
            "out_of_range.toml",
            grid("field = \"contraction\"\nvalues = [10, 120]"),
            "contraction = 120 is out of range: allowed -99 to 99",
        ),
        (
            "epsilon_negative.toml",
            grid("field = \"epsilon\"\nvalues = [-0.1]"),
            "epsilon",
        ),
        (
            "refine_axis.toml",
            format!(
                "{}[refine]\naxis = \"k\"\nrounds = 1\n",
                grid("field = \"contraction\"\nvalues = [1]")
            ),
            "refine.axis = \"k\" is not one of the axes",
        ),
        (
            "no_base.toml",
            "base = \"no-such-preset\"\n[[axis]]\nfield = \"contraction\"\nvalues = [1]\n".into(),
            "unknown scenario 'no-such-preset'",
        ),
        (
            "no_points.toml",
            "base = \"reference-pair\"\n".into(),
            "no points",
        ),
        (
            "count.toml",
            grid("field = \"contraction\"\nfrom = 1.0\nto = 2.0\ncount = 0"),
            "count = 0 is out of range",
        ),
        (
            "repeated_point.toml",
            "base = \"reference-pair\"\npoints = [{ contraction = 10 }, { contraction = 10.0 }]\n"
                .into(),
            "points[1] repeats an earlier point",
        ),
        (
            "refine_integer.toml",
            format!(
                "{}[refine]\naxis = \"loading.steps\"\nrounds = 1\n",
                grid("field = \"loading.steps\"\nvalues = [1, 4]")
            ),
            "refine.axis = \"loading.steps\": its midpoints must be valid values too",
        ),
    ];
    for (name, text, needle) in &cases {
        let spec = write_spec(&dir, name, text);
        let out = dir.join(format!("out-{name}"));
        expect_input_error(&["sweep", s(&spec), "--out", s(&out)], needle);
        assert!(!out.exists(), "{name}: {} was written", out.display());
    }
    let spec = write_spec(&dir, "small.toml", SMALL);
    let out = dir.join("out-jobs");
    expect_input_error(
        &["sweep", s(&spec), "--out", s(&out), "--jobs", "0"],
        "--jobs = 0 is out of range: allowed 1 to 256",
    );
    expect_input_error(
        &["sweep", s(&dir.join("missing.toml"))],
        "cannot read sweep spec",
    );
    // A directory that holds another study's sweep is not mixed with this one.
    let taken = dir.join("taken");
    run_ok(&["sweep", s(&spec), "--out", s(&taken), "--quiet"]);
    let other = write_spec(
        &dir,
        "other.toml",
        &SMALL.replace("mesh_scale = 3.0", "mesh_scale = 2.5"),
    );
    expect_input_error(
        &["sweep", s(&other), "--out", s(&taken)],
        "it holds a sweep of a different study",
    );
    // Nor one another live sweep is writing (this test's own process holds the lock here).
    let lock = taken.join("sweep.lock");
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    expect_input_error(
        &["sweep", s(&spec), "--out", s(&taken)],
        "another sweep (process",
    );
    std::fs::remove_file(&lock).unwrap();
    // Nor one whose base scenario changed since its rows were solved.
    let base = taken.join("base.toml");
    let edited = std::fs::read_to_string(&base)
        .unwrap()
        .replace("k = 10.0", "k = 11.0");
    std::fs::write(&base, edited).unwrap();
    expect_input_error(
        &["sweep", s(&spec), "--out", s(&taken)],
        "the base scenario differs",
    );
}

#[test]
fn a_sweep_extended_by_new_axis_values_runs_only_the_new_points() {
    let dir = scratch("sweep", "extend");
    let spec = write_spec(&dir, "small.toml", SMALL);
    let out = dir.join("out");
    run_ok(&["sweep", s(&spec), "--out", s(&out), "--quiet"]);
    let first = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let wider = write_spec(
        &dir,
        "wider.toml",
        &SMALL.replace("[20, 40]", "[20, 30, 40]"),
    );
    let stderr = run_ok(&["sweep", s(&wider), "--out", s(&out)]);
    assert!(
        stderr.contains("the rows of the points both have are kept"),
        "{stderr}"
    );
    assert!(
        stderr.contains("4 of 6 points already in sweep.csv"),
        "{stderr}"
    );
    assert_eq!(stderr.matches("] point").count(), 2, "{stderr}");
    let after = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    for line in first.lines().skip(1) {
        assert!(after.lines().any(|l| l == line), "{line} lost: {after}");
    }
    let t = table(&out.join("sweep.csv"));
    let keys: Vec<&str> = t[1..].iter().map(|r| r[1].as_str()).collect();
    assert_eq!(keys, ["20", "30", "40", "20", "30", "40"]);
}

/// Built with `--features mpi`: two ranks under `mpirun` write the rows of one process.
#[cfg(feature = "mpi")]
#[test]
fn two_mpi_ranks_write_the_rows_of_one_process() {
    let dir = scratch("sweep", "mpi");
    let spec = write_spec(&dir, "small.toml", SMALL);
    let (one, ranks) = (dir.join("one"), dir.join("ranks"));
    run_ok(&[
        "sweep",
        s(&spec),
        "--out",
        s(&one),
        "--jobs",
        "1",
        "--quiet",
    ]);
    let out = Command::new("mpirun")
        .args([
            "--oversubscribe",
            "-n",
            "2",
            env!("CARGO_BIN_EXE_ecm-remodel"),
        ])
        .args(["sweep", s(&spec), "--out", s(&ranks)])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .output()
        .expect("mpirun runs (Debian's openmpi-bin)");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("MPI: 2 ranks"), "{stderr}");
    let (a, b) = (
        table(&one.join("sweep.csv")),
        table(&ranks.join("sweep.csv")),
    );
    assert_eq!(a.len(), 5);
    assert_eq!(without_time(&a), without_time(&b));
}
