//! End-to-end runs of the scenario commands: outputs, their contents, and input errors.

mod common;

use std::path::{Path, PathBuf};

use common::{cli, expect_input_error};

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli-run", name)
}

#[test]
fn coarse_tether_pair_writes_every_output_and_they_hold_what_they_claim() {
    let dir = scratch("pair");
    let d = dir.to_str().unwrap();
    let out = cli(&[
        "run",
        "tether-pair-fixed",
        "--mesh-scale",
        "2.5",
        "--steps",
        "2",
        "--out",
        d,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("load step 2/2") && stderr.contains("tether yes"),
        "progress: {stderr}"
    );
    for f in [
        "fields.h5",
        "fields.xdmf",
        "density.png",
        "history.csv",
        "summary.json",
        "scenario.toml",
        "steps.csv",
        "centres.csv",
        "centres.png",
        "tethers.csv",
        "radial_bands.csv",
        "profile_0.csv",
        "profile_0.png",
        "points.csv",
        "orientation.png",
    ] {
        assert!(Path::new(d).join(f).exists(), "{f} missing");
    }
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with(".tmp")), "{names:?}");
    assert!(
        !dir.join("steps").exists(),
        "only loading.save_steps writes each step's fields"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "energy",
        "iterations",
        "evaluations",
        "wall_time_s",
        "grad_inf_norm",
        "min_J",
        "max_density_ratio",
        "densified_area_fraction",
        "tether",
        "tether_width",
        "cells",
        "dofs",
        "termination",
        "centres",
    ] {
        let key = if key == "min_J" { "min_j" } else { key };
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["tether"], true);
    // The phases account for the run's time: none negative, none missing, together no more
    // than the wall time, and the load steps and the preconditioner's set-up take some.
    let phases = summary["phases"].as_object().unwrap();
    let mut sum = 0.0;
    for key in [
        "mesh_s",
        "functional_s",
        "initial_guess_s",
        "preconditioner_s",
        "load_steps_s",
    ] {
        let t = phases[key]
            .as_f64()
            .unwrap_or_else(|| panic!("phases lacks {key}"));
        assert!(t >= 0.0, "{key} = {t}");
        sum += t;
    }
    assert_eq!(phases.len(), 5, "{phases:?}");
    let wall = summary["wall_time_s"].as_f64().unwrap();
    assert!(
        sum <= wall + 1e-6,
        "phases {sum} s against the wall time {wall} s"
    );
    assert!(phases["load_steps_s"].as_f64().unwrap() > 0.0);
    assert!(phases["preconditioner_s"].as_f64().unwrap() > 0.0);
    // Every pair's tether, in summary.json and per step in tethers.csv and steps.csv; the
    // one pair's width is tether_width, a length.
    let table = summary["tether_table"].as_array().unwrap();
    assert_eq!(table.len(), 1);
    assert_eq!(table[0]["pair"], serde_json::json!([0, 1]));
    assert_eq!(table[0]["present"], true);
    assert_eq!(table[0]["width"], summary["tether_width"]);
    let width = summary["tether_width"].as_f64().unwrap();
    let tethers_csv = std::fs::read_to_string(dir.join("tethers.csv")).unwrap();
    let rows: Vec<&str> = tethers_csv.lines().collect();
    assert_eq!(
        rows[0],
        "step,contraction_percent,i,j,present,width,narrowest_x,narrowest_y,length"
    );
    assert_eq!(rows.len(), 3, "{tethers_csv}");
    let last: Vec<&str> = rows[2].split(',').collect();
    assert_eq!(
        [last[0], last[2], last[3], last[4]],
        ["2", "0", "1", "true"],
        "{tethers_csv}"
    );
    assert!((last[5].parse::<f64>().unwrap() - width).abs() < 1e-6 * width);
    let steps_csv = std::fs::read_to_string(dir.join("steps.csv")).unwrap();
    let header: Vec<&str> = steps_csv.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "tethers").unwrap();
    let last_step: Vec<&str> = steps_csv.lines().last().unwrap().split(',').collect();
    assert_eq!(last_step[column], "0-1");
    // Every band the count finds is followed: a row each in summary.json and, per step, in
    // radial_bands.csv, with a length.
    let counted: u64 = summary["radial_bands"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .sum();
    let bands = summary["radial_band_table"].as_array().unwrap();
    assert_eq!(bands.len() as u64, counted, "{bands:?}");
    let bands_csv = std::fs::read_to_string(dir.join("radial_bands.csv")).unwrap();
    let last_rows: Vec<Vec<&str>> = bands_csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[0] == "2")
        .collect();
    assert_eq!(last_rows.len() as u64, counted, "{bands_csv}");
    assert!(
        last_rows
            .iter()
            .all(|r| r[5].parse::<f64>().is_ok_and(|l| l > 0.0)),
        "{bands_csv}"
    );
    // A mesh scale edits the preset: the ladder's error estimate does not apply to it.
    assert!(
        summary["error_estimate"].is_null(),
        "{}",
        summary["error_estimate"]
    );
    assert!(summary["grad_inf_norm"].as_f64().unwrap() < 1e-5);
    assert_eq!(summary["termination"], "gradient tolerance");
    // The HDF5 file holds the mesh the summary counts and a displacement per node.
    let stored = fem::io::read_fields(&dir.join("fields.h5")).unwrap();
    assert_eq!(
        stored.triangles.len() as u64,
        summary["cells"].as_u64().unwrap()
    );
    assert_eq!(stored.displacement.len(), stored.nodes.len());
    let min_j = stored.det_f.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((min_j - summary["min_j"].as_f64().unwrap()).abs() < 1e-12);
    // The history has a header and rows with decreasing energy within a step.
    let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert!(
        history.starts_with("step,iteration,evaluations,energy,grad_inf_norm,grad_dual_norm\n")
    );
    assert!(history.lines().count() > 3);
    // The default method, preconditioned CG, reports the gradient's dual norm (empty only
    // for a step that ends at its start, where the method never ran).
    let duals: Vec<&str> = history
        .lines()
        .skip(1)
        .map(|row| row.rsplit(',').next().unwrap())
        .collect();
    assert!(
        duals.iter().filter(|d| !d.is_empty()).count() > 3,
        "{history}"
    );
    for d in duals.iter().filter(|d| !d.is_empty()) {
        let dual: f64 = d.parse().unwrap();
        assert!(dual > 0.0 && dual.is_finite(), "{d}");
    }
    // The scenario written beside the results runs again as a file.
    let again = cli(&[
        "run",
        dir.join("scenario.toml").to_str().unwrap(),
        "--out",
        scratch("again").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let png = std::fs::read(dir.join("density.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    the_probes_show_fig_6_and_cli_probe_samples_the_same(&dir);
}

/// Fig. 6a,b on the preset's profile across the tether: λ1 falls into the densified phase
/// and back at each strand (steeply: the edges are ε wide), λ2 varies little and smoothly.
/// `ecm-remodel probe` along the same line, from the written fields.h5, gives the same rows.
fn the_probes_show_fig_6_and_cli_probe_samples_the_same(dir: &Path) {
    let profile = std::fs::read_to_string(dir.join("profile_0.csv")).unwrap();
    let mut lines = profile.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (l1, l2, inside) = (col("lambda1"), col("lambda2"), col("inside"));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 241);
    assert!(
        rows.iter().all(|r| r[inside] == "1"),
        "the line lies in the matrix"
    );
    let value = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
    let lambda1: Vec<f64> = rows.iter().map(|r| value(r, l1)).collect();
    let lambda2: Vec<f64> = rows.iter().map(|r| value(r, l2)).collect();
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let max_step = |v: &[f64]| {
        v.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max)
    };
    let (lo1, hi1) = range(&lambda1);
    assert!(
        lo1 < 0.35 && hi1 > 0.8,
        "λ1 from {lo1} to {hi1}: both phases on the line"
    );
    assert!(
        max_step(&lambda1) > 5.0 * max_step(&lambda2),
        "λ1 steps by up to {}, λ2 by {}",
        max_step(&lambda1),
        max_step(&lambda2)
    );
    let scenario = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    let s = scenarios::Scenario::from_toml(&scenario).unwrap();
    let line = &s.probes.lines[0];
    let spec = format!(
        "{:e},{:e},{:e},{:e}",
        line.from[0], line.from[1], line.to[0], line.to[1]
    );
    let out = cli(&[
        "probe",
        dir.to_str().unwrap(),
        "--line",
        &spec,
        "--samples",
        &line.samples.to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8(out.stdout).unwrap(), profile);
    // A point inside a particle is reported as outside the matrix, not extrapolated.
    let centre = s.geometry.holes[0].centre;
    let out = cli(&[
        "probe",
        dir.to_str().unwrap(),
        "--at",
        &format!("{},{}", centre[0], centre[1]),
        "--at",
        &format!("{:e},{:e}", line.from[0], 0.0),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 3, "{text}");
    assert!(
        rows[1].starts_with("0,") && rows[1].split(',').nth(3) == Some("0"),
        "{text}"
    );
    assert_eq!(rows[2].split(',').nth(3), Some("1"), "{text}");
}

/// Runs `preset` as a scenario file with the text replacements `edits` and the extra `args`
/// into the scratch directory `name`: (the run's output, its summary.json when it wrote one).
fn run_edited_preset(
    preset: &str,
    name: &str,
    edits: &[(&str, &str)],
    args: &[&str],
) -> (std::process::Output, Option<serde_json::Value>) {
    let dir = scratch(name);
    let file = std::env::temp_dir().join(format!("cli-run-{}-{name}.toml", std::process::id()));
    let mut toml = String::from_utf8(cli(&["scenario", "show", preset]).stdout).unwrap();
    for (from, to) in edits {
        toml = toml.replace(from, to);
    }
    std::fs::write(&file, toml).unwrap();
    let mut all = vec![
        "run",
        file.to_str().unwrap(),
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let out = cli(&all);
    let _ = std::fs::remove_file(&file);
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .map(|t| serde_json::from_str(&t).unwrap());
    (out, summary)
}

#[test]
fn a_run_that_stops_early_says_so() {
    let (out, summary) = run_edited_preset(
        "tether-pair-fixed",
        "early",
        &[("max_iterations = 200000", "max_iterations = 3")],
        &["--mesh-scale", "2.5", "--steps", "1"],
    );
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warning: load step 1 stopped by 'max iterations'"),
        "{stderr}"
    );
    assert_eq!(summary.unwrap()["converged"], false);
}

/// `max_iterations = 0` writes the state the load step starts from (where the peer benchmark
/// starts every minimiser): no iteration, and an energy above that of a run allowed three.
/// With the polyconvex guess on, the start is the guess: lower still.
#[test]
fn zero_iterations_write_the_start_state() {
    let run = |name: &str, max_iterations: usize, guess: bool| -> serde_json::Value {
        let (iterations, polyconvex) = (
            format!("max_iterations = {max_iterations}"),
            format!("polyconvex_initial_guess = {guess}"),
        );
        let (out, summary) = run_edited_preset(
            "reference-pair",
            name,
            &[
                ("max_iterations = 200000", &iterations),
                ("polyconvex_initial_guess = true", &polyconvex),
            ],
            &["--mesh-scale", "3"],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        summary.unwrap()
    };
    let start = run("start", 0, false);
    let three = run("three", 3, false);
    let guessed = run("start-guess", 0, true);
    assert_eq!(start["iterations"], 0);
    assert_eq!(start["converged"], false);
    let e = |v: &serde_json::Value| v["energy"].as_f64().unwrap();
    assert!(e(&start) > e(&three), "{} vs {}", e(&start), e(&three));
    // The polyconvex guess minimises another energy from the same field: a different start,
    // lower in this one.
    assert!(e(&guessed) < e(&start), "{} vs {}", e(&guessed), e(&start));
}

#[test]
fn listing_and_showing_presets() {
    let out = cli(&["scenarios"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("tether-pair") && text.contains("reference-pair"));
    let out = cli(&["scenario", "show", "reference-pair"]);
    assert!(out.status.success());
    let toml = String::from_utf8_lossy(&out.stdout);
    assert!(toml.contains("name = \"reference-pair\"") && toml.contains("[solver]"));
}

/// `check` validates and estimates without solving or writing, and prints the scenario as it
/// would run; a typo of a preset gets the name it meant.
#[test]
fn check_validates_estimates_and_prints_the_resolved_scenario() {
    let out = cli(&["check", "tether-pair", "--mesh-scale", "2", "--steps", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("tether-pair: valid; about") && stderr.contains("GiB"),
        "{stderr}"
    );
    let resolved: toml::Value = toml::from_str(&String::from_utf8_lossy(&out.stdout)).unwrap();
    assert_eq!(resolved["loading"]["steps"].as_integer(), Some(2));
    let e = expect_input_error(&["check", "tether-pairs"], "did you mean 'tether-pair'?");
    assert!(e.stdout.is_empty());
    expect_input_error(
        &["check", "tether-pair", "--contraction", "150"],
        "--contraction = 150 is out of range",
    );
}

#[test]
fn bad_input_exits_with_code_2_and_writes_nothing() {
    let dir = scratch("bad");
    let d = dir.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &["run", "no-such-scenario"],
            "unknown scenario 'no-such-scenario'",
        ),
        (&["run", "/nonexistent/x.toml"], "cannot read scenario file"),
        (
            &["tether-pair", "--contraction", "150"],
            "--contraction = 150 is out of range",
        ),
        (
            &["tether-pair", "--mesh-scale", "0"],
            "--mesh-scale = 0 is out of range",
        ),
        (
            &["tether-pair", "--threads", "0"],
            "--threads = 0 is out of range",
        ),
        (
            &["tether-pair", "--tolerance=-1"],
            "solver.gradient_tolerance = -1",
        ),
        (&["tether-pair", "--steps", "0"], "loading.steps = 0"),
        (
            &["tether-pair", "--adaptive-cycles", "31"],
            "discretisation.adaptive_cycles = 31 is out of range: allowed 0 to 30",
        ),
    ];
    for (args, needle) in cases {
        let mut args = args.to_vec();
        args.extend(["--out", d]);
        expect_input_error(&args, needle);
    }
    // An error with a source is printed with it: the field, then what is wrong with it.
    let toml = String::from_utf8(cli(&["scenario", "show", "reference-pair"]).stdout).unwrap();
    let bad_material = toml.replace(
        "preset = \"monostable\"",
        "preset = \"monostable\"\npenalty_b = 2.0",
    );
    assert_ne!(bad_material, toml);
    let file = dir.with_extension("material.toml");
    std::fs::write(&file, bad_material).unwrap();
    expect_input_error(
        &["run", file.to_str().unwrap(), "--out", d],
        "material: penalty b = 2 is out of range: allowed 0 < b < 1",
    );
    let _ = std::fs::remove_file(&file);
    expect_input_error(&["scenario", "show", "nope"], "unknown scenario 'nope'");
    let file = std::env::temp_dir().join(format!("cli-run-{}-broken.toml", std::process::id()));
    std::fs::write(&file, "name = \"broken\"\n[geometry]\nouter = { kind = \"disk\", centre = [0, 0], radius = 15.0 }\n").unwrap();
    expect_input_error(&["run", file.to_str().unwrap(), "--out", d], "broken.toml");
    assert!(!dir.exists(), "no output directory on bad input");
}

#[test]
fn a_convergence_ladder_writes_its_table_and_plots() {
    let dir = scratch("ladder");
    let d = dir.to_str().unwrap();
    let out = cli(&[
        "convergence",
        "smooth-pair",
        "--levels",
        "3",
        "--mesh-scale",
        "3",
        "--degrees",
        "p1,p2",
        "--start",
        "both",
        "--out",
        d,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("p2 pr-cg prolonged level 2 done"),
        "{stderr}"
    );
    assert!(stdout.contains("observed orders"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Two degrees × two starts × three levels, every row as wide as the header.
    assert_eq!(rows.len(), 12);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cells, err, diff) = (col("cells"), col("energy_error"), col("energy_difference"));
    for ladder in rows.chunks(3) {
        let c: Vec<usize> = ladder.iter().map(|r| r[cells].parse().unwrap()).collect();
        assert_eq!([c[1], c[2]], [4 * c[0], 16 * c[0]], "nested refinement");
        // The finest level has no error and no next level; the others do.
        assert_eq!(ladder[2][err].parse::<f64>().unwrap(), 0.0);
        assert!(ladder[2][diff].is_empty());
        let e: Vec<f64> = ladder[..2]
            .iter()
            .map(|r| r[err].parse().unwrap())
            .collect();
        assert!(e[0] > e[1] && e[1] > 0.0, "errors shrink: {e:?}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("convergence.json")).unwrap())
            .unwrap();
    assert_eq!(json.as_array().unwrap().len(), 4);
    for png in ["error_vs_h.png", "work_precision.png"] {
        let bytes = std::fs::read(dir.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
}

#[test]
fn an_adaptive_run_writes_its_cycles_against_the_uniform_ladder() {
    let dir = scratch("adaptive");
    let d = dir.to_str().unwrap();
    let out = cli(&[
        "convergence",
        "smooth-pair",
        "--levels",
        "3",
        "--mesh-scale",
        "3",
        "--degrees",
        "p2",
        "--adaptive",
        "4",
        "--out",
        d,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("adaptive (gradient_jump) cycle 3 done"),
        "{stderr}"
    );
    assert!(
        stdout.contains("p2 pr-cg adaptive (gradient_jump): 4 cycles"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.join("adaptive.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let num = |r: &Vec<&str>, name: &str| r[col(name)].parse::<f64>().unwrap();
    // The reference is the uniform ladder's finest energy (three levels: no stable Richardson
    // value); the adaptive meshes stay below its cells, grow every cycle, and their energy
    // error shrinks every cycle.
    let uniform = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let finest: Vec<&str> = uniform.lines().last().unwrap().split(',').collect();
    let uh: Vec<&str> = uniform.lines().next().unwrap().split(',').collect();
    let ucol = |name: &str| uh.iter().position(|h| *h == name).unwrap();
    let finest_energy: f64 = finest[ucol("energy")].parse().unwrap();
    let finest_cells: f64 = finest[ucol("cells")].parse().unwrap();
    for w in rows.windows(2) {
        assert!(num(&w[1], "cells") > num(&w[0], "cells"));
        assert!(num(&w[1], "cells") <= finest_cells);
        assert!(num(&w[1], "energy_error") < num(&w[0], "energy_error"));
    }
    for r in &rows {
        assert_eq!(num(r, "energy_reference"), finest_energy);
        let e = (num(r, "energy") - finest_energy).abs();
        // The CSV keeps 13 significant digits of each value.
        assert!((num(r, "energy_error") - e).abs() <= 1e-13);
    }
    let bytes = std::fs::read(dir.join("adaptive.png")).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("adaptive.json")).unwrap()).unwrap();
    assert_eq!(json[0]["reference_basis"][0], "finest uniform level");
}

#[test]
fn a_scenario_with_adaptive_cycles_reports_each_cycle_and_ends_on_the_refined_mesh() {
    let dir = scratch("adaptive-scenario");
    let file = std::env::temp_dir().join(format!("cli-run-{}-adaptive.toml", std::process::id()));
    let toml = String::from_utf8(cli(&["scenario", "show", "smooth-pair"]).stdout)
        .unwrap()
        .replace(
            "quadrature_degree = 2\n",
            "quadrature_degree = 2\nadaptive_cycles = 2\n",
        )
        .replace("steps = 1\n", "steps = 2\nsave_steps = true\n");
    assert!(toml.contains("adaptive_cycles = 2"), "{toml}");
    assert!(toml.contains("save_steps = true"), "{toml}");
    std::fs::write(&file, toml).unwrap();
    // The default cell limit is what 80 % of the available memory holds, and the scenario's
    // adaptive_max_cells (200 000) is checked against it: beside a 14 GB run the limit fell to
    // 169 615 cells and the run was refused. The limit is given so the test does not depend on
    // what else the machine holds.
    let out = cli(&[
        "run",
        file.to_str().unwrap(),
        "--mesh-scale",
        "2",
        "--max-cells",
        "300000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("adaptive refinement 1/2") && stderr.contains("adaptive refinement 2/2"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let cycles = summary["adaptive_cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2);
    assert_eq!(summary["adaptive_stopped_by"], "cycles");
    assert_eq!(summary["cells"], cycles[1]["cells"]);
    assert!(cycles[1]["cells"].as_u64() > cycles[0]["cells"].as_u64());
    let step_energy = summary["steps"].as_array().unwrap().last().unwrap()["energy"]
        .as_f64()
        .unwrap();
    let energy = summary["energy"].as_f64().unwrap();
    assert!(energy < step_energy, "{energy} against {step_energy}");
    assert_eq!(summary["converged"], true);
    let written = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    assert!(written.contains("adaptive_cycles = 2"));
    // The saved load steps are on the first mesh, cycle 1 on its own, the final state on the
    // last cycle's. The time series goes on counting past the last load step (2): steps 1
    // and 2 on the first mesh, then cycle 1 (time 3) and the final state, cycle 2 (time 4),
    // each with its own mesh.
    let cell_count = |path: &str| {
        fem::io::read_fields(&dir.join(path))
            .unwrap()
            .triangles
            .len()
    };
    for k in 1..=2 {
        assert!(
            cell_count(&format!("steps/{k:03}/fields.h5"))
                < cycles[0]["cells"].as_u64().unwrap() as usize
        );
    }
    assert_eq!(
        cell_count("cycles/001/fields.h5"),
        cycles[0]["cells"].as_u64().unwrap() as usize
    );
    assert!(
        !dir.join("cycles/002").exists(),
        "the last cycle's state is fields.h5"
    );
    let series = std::fs::read_to_string(dir.join("fields.xdmf")).unwrap();
    let doc = roxmltree::Document::parse(&series).unwrap();
    let grids: Vec<(String, String, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Grid") && n.attribute("GridType") == Some("Uniform"))
        .map(|g| {
            let child = |tag: &str| g.children().find(|c| c.has_tag_name(tag)).unwrap();
            let time = child("Time").attribute("Value").unwrap().to_string();
            let topology = child("Topology");
            let cells = topology.attribute("NumberOfElements").unwrap().to_string();
            let item = topology
                .children()
                .find(|c| c.has_tag_name("DataItem"))
                .unwrap();
            (time, cells, item.text().unwrap().trim().to_string())
        })
        .collect();
    let expected = [
        (
            "1",
            cell_count("steps/001/fields.h5"),
            "steps/001/fields.h5:/mesh/cells",
        ),
        (
            "2",
            cell_count("steps/002/fields.h5"),
            "steps/002/fields.h5:/mesh/cells",
        ),
        (
            "3",
            cell_count("cycles/001/fields.h5"),
            "cycles/001/fields.h5:/mesh/cells",
        ),
        (
            "4",
            summary["cells"].as_u64().unwrap() as usize,
            "fields.h5:/mesh/cells",
        ),
    ];
    let expected: Vec<(String, String, String)> = expected
        .iter()
        .map(|(t, n, f)| (t.to_string(), n.to_string(), f.to_string()))
        .collect();
    // Two temporal collections, the reference grid's and the deformed grid's.
    assert_eq!(grids, [expected.clone(), expected].concat(), "{series}");
    // The directory with its cycles/ is a run's: a rerun replaces it.
    let again = cli(&[
        "run",
        file.to_str().unwrap(),
        "--mesh-scale",
        "2",
        "--max-cells",
        "300000",
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
}

/// A loading cycle writes every step: the measures in steps.csv, the centres' path in
/// centres.csv and centres.png (Fig. 5g), and with `loading.save_steps` each step's fields in
/// steps/NNN/, the last of which are the final fields.
#[test]
fn a_cycle_writes_every_load_step_and_the_centres_path() {
    let dir = scratch("cycle");
    let d = dir.to_str().unwrap();
    let out = cli(&[
        "run",
        "cycle-pair",
        "--mesh-scale",
        "3",
        "--steps",
        "2",
        "--out",
        d,
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let steps = std::fs::read_to_string(dir.join("steps.csv")).unwrap();
    let rows: Vec<&str> = steps.lines().collect();
    assert!(rows[0].starts_with("step,contraction_percent,energy"));
    assert_eq!(rows.len(), 5, "{steps}");
    let contraction: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(
        contraction[1] > contraction[0]
            && contraction[2] < contraction[1]
            && contraction[3] < contraction[2]
            && contraction[3] > 0.0,
        "a partial re-expansion: {contraction:?}"
    );
    let centres = std::fs::read_to_string(dir.join("centres.csv")).unwrap();
    assert_eq!(centres.lines().count(), 1 + 2 + 4 * 2, "{centres}");
    assert!(
        std::fs::read(dir.join("centres.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
    for k in 1..=4 {
        assert!(
            dir.join(format!("steps/{k:03}/fields.xdmf")).exists(),
            "step {k}"
        );
    }
    let last = fem::io::read_fields(&dir.join("steps/004/fields.h5")).unwrap();
    let fin = fem::io::read_fields(&dir.join("fields.h5")).unwrap();
    assert_eq!(last.det_f, fin.det_f);
    assert_eq!(last.displacement, fin.displacement);
    let first = fem::io::read_fields(&dir.join("steps/001/fields.h5")).unwrap();
    assert_ne!(first.displacement, fin.displacement);
    // fields.xdmf: a time series over the steps, the last one the final fields.h5, each state's
    // file there (the XDMF's own shapes are checked in crates/fem/tests/io.rs).
    let series = std::fs::read_to_string(dir.join("fields.xdmf")).unwrap();
    for k in 1..=3 {
        assert!(
            series.contains(&format!("steps/{k:03}/fields.h5:/mesh/cells")),
            "{k}"
        );
    }
    assert!(series.contains(">fields.h5:/mesh/cells") && !series.contains("steps/004"));
    let times: Vec<&str> = series
        .match_indices("<Time Value=\"")
        .map(|(i, m)| &series[i + m.len()..][..1])
        .collect();
    assert_eq!(times, ["1", "2", "3", "4", "1", "2", "3", "4"]);
    // The provenance: summary.json's hash is scenario.toml's, as in fields.h5's root.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let toml_text = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
    let file = hdf5::File::open(dir.join("fields.h5")).unwrap();
    let root = |name: &str| {
        file.attr(name)
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .to_string()
    };
    assert_eq!(root("scenario"), toml_text);
    assert_eq!(
        summary["scenario_sha256"].as_str(),
        Some(root("scenario_sha256").as_str())
    );
    // The way there: two steps up, two back, each with its leg and steps.csv's contraction.
    let path = summary["loading_path"].as_array().unwrap();
    let legs: Vec<&str> = path.iter().map(|p| p["leg"].as_str().unwrap()).collect();
    assert_eq!(
        legs,
        ["contraction", "contraction", "re-expansion", "re-expansion"]
    );
    for (p, c) in path.iter().zip(&contraction) {
        assert!(
            (p["contraction_percent"].as_f64().unwrap() - c).abs() < 1e-5,
            "{p}"
        );
        assert_eq!(p["contraction"].as_array().unwrap().len(), 2);
    }
    use sha2::Digest;
    let hash: String = sha2::Sha256::digest(toml_text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(summary["scenario_sha256"].as_str(), Some(hash.as_str()));
    assert!(
        summary["program"]
            .as_str()
            .unwrap()
            .starts_with("ecm-remodel ")
    );
    // A run's steps/ belongs to it: a rerun into the same directory replaces it as a whole.
    let again = cli(&[
        "run",
        "cycle-pair",
        "--mesh-scale",
        "3",
        "--steps",
        "1",
        "--out",
        d,
        "--quiet",
    ]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(dir.join("steps/002/fields.h5").exists());
    assert!(!dir.join("steps/003").exists());
}

/// `sheet` puts pictures on one PNG in rows of `--columns`, and refuses what it cannot do.
#[test]
fn a_sheet_places_pictures_in_rows() {
    let dir = scratch("sheet");
    let plots = dir.join("plots");
    let out = cli(&["energy", "--plot", plots.to_str().unwrap()]);
    assert!(out.status.success());
    let a = plots.join("level_sets.png");
    let b = plots.join("ellipticity.png");
    let sheet = dir.join("sheet.png");
    let args = |columns: &str| {
        vec![
            "sheet".to_string(),
            "--out".into(),
            sheet.to_str().unwrap().into(),
            "--columns".into(),
            columns.into(),
            a.to_str().unwrap().into(),
            b.to_str().unwrap().into(),
        ]
    };
    let run = |v: Vec<String>| cli(&v.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(run(args("1")).status.success());
    let (pa, pb) = (
        image::open(&a).unwrap().to_rgb8(),
        image::open(&b).unwrap().to_rgb8(),
    );
    let s = image::open(&sheet).unwrap().to_rgb8();
    assert_eq!(s.width(), pa.width().max(pb.width()) + 20);
    assert_eq!(s.height(), 2 * pa.height().max(pb.height()) + 30);
    let bad = run(args("0"));
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--columns = 0 is out of range"));
    let missing = cli(&[
        "sheet",
        "--out",
        sheet.to_str().unwrap(),
        dir.join("none.png").to_str().unwrap(),
    ]);
    assert_eq!(missing.status.code(), Some(2));
}
