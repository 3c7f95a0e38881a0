//! End-to-end checks of `ecm-remodel energy`: the JSON contract, the plots and every input-error path.

mod common;

use std::path::PathBuf;

use common::cli;

fn json(args: &[&str]) -> serde_json::Value {
    let out = cli(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn scratch(name: &str) -> PathBuf {
    let dir = common::scratch("cli-energy", name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn expect_input_error(args: &[&str], needle: &str) {
    let out = common::expect_input_error(args, needle);
    assert!(out.stdout.is_empty(), "{args:?}: no output on error");
}

#[test]
fn bistable_json_lists_three_wells_and_the_densified_one_is_compatible() {
    let v = json(&["energy", "--json"]);
    let wells = v["wells"].as_array().unwrap();
    assert_eq!(wells.len(), 3);
    for w in wells {
        for key in ["l1", "l2", "energy", "density_ratio", "compatible"] {
            assert!(w.get(key).is_some(), "{key} missing in {w}");
        }
        assert!(w["l1"].as_f64().unwrap() <= w["l2"].as_f64().unwrap());
    }
    let densified = wells
        .iter()
        .find(|w| w["l1"].as_f64().unwrap() < 0.3)
        .unwrap();
    assert_eq!(densified["compatible"], true);
    let third = wells
        .iter()
        .find(|w| (0.4..0.5).contains(&w["l1"].as_f64().unwrap()))
        .unwrap();
    assert_eq!(third["compatible"], false);
    assert_eq!(v["uniaxial"]["zero_stress"].as_array().unwrap().len(), 3);
    assert_eq!(v["uniaxial"]["unstable"].as_array().unwrap().len(), 1);
    assert!(v.get("ellipticity").is_none(), "only with --stretches");
}

#[test]
fn cubic_law_without_penalty_is_unstable_below_about_0_45() {
    let v = json(&["energy", "--fiber-law", "cubic", "--no-penalty", "--json"]);
    let u = v["uniaxial"]["unstable"].as_array().unwrap();
    assert_eq!(u.len(), 1);
    let hi = u[0][1].as_f64().unwrap();
    assert!((hi - 0.45).abs() < 0.01, "{hi}");
    assert_eq!(v["parameters"]["penalty_a"], serde_json::Value::Null);
}

#[test]
fn stretches_file_gives_ellipticity_in_input_order() {
    let dir = scratch("stretches");
    let csv = dir.join("s.csv");
    std::fs::write(&csv, "l1,l2\n1.5,1.8\n0.6,0.6\n1,1\n").unwrap();
    let v = json(&[
        "energy",
        "--preset",
        "monostable",
        "--stretches",
        csv.to_str().unwrap(),
        "--json",
    ]);
    let e = v["ellipticity"].as_array().unwrap();
    let got: Vec<(f64, f64, bool)> = e
        .iter()
        .map(|p| {
            (
                p["l1"].as_f64().unwrap(),
                p["l2"].as_f64().unwrap(),
                p["elliptic"].as_bool().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![(1.5, 1.8, true), (0.6, 0.6, false), (1.0, 1.0, true)]
    );
    // The direct acoustic-tensor check agrees in sign.
    for p in e {
        let acoustic = p["acoustic_min"].as_f64().unwrap();
        assert_eq!(p["elliptic"].as_bool().unwrap(), acoustic > 0.0);
    }
}

#[test]
fn plot_writes_five_pngs_and_no_temporary_files() {
    let dir = scratch("plots");
    let out = cli(&["energy", "--plot", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "ellipticity.png",
            "gibbs_level_sets.png",
            "level_sets.png",
            "uniaxial_energy.png",
            "uniaxial_stress.png"
        ]
    );
    for n in names {
        let bytes = std::fs::read(dir.join(&n)).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000,
            "{n}"
        );
    }
    // The report still goes to stdout.
    assert!(String::from_utf8_lossy(&out.stdout).contains("Wells"));
}

#[test]
fn bad_input_names_the_field_and_exits_with_code_2() {
    expect_input_error(
        &["energy", "--penalty-A", "0"],
        "penalty A = 0 is out of range: allowed 0 < A <= 1000",
    );
    expect_input_error(&["energy", "--penalty-b", "1.5"], "penalty b = 1.5");
    expect_input_error(&["energy", "--a", "1.2"], "a = 1.2 is out of range");
    expect_input_error(
        &["energy", "--a", "0.3", "--fiber-law", "cubic"],
        "--a applies to --fiber-law paper only",
    );
    expect_input_error(&["energy", "--preset", "trimodal"], "trimodal");
    expect_input_error(
        &["energy", "--fiber-law", "cubic", "--average-points", "7"],
        "averaging points = 7",
    );
    expect_input_error(
        &["energy", "--no-penalty", "--penalty-A", "3"],
        "cannot be used with",
    );
    expect_input_error(
        &["energy", "--stretches", "/nonexistent/s.csv"],
        "cannot read stretches file",
    );
    let dir = scratch("bad-csv");
    let csv = dir.join("bad.csv");
    std::fs::write(&csv, "l1,l2\n0.5,0.9\n0.5;0.9\n").unwrap();
    expect_input_error(&["energy", "--stretches", csv.to_str().unwrap()], "line 3");
    std::fs::write(&csv, "lambda1,lambda2\n0.5,0.9\n").unwrap();
    expect_input_error(
        &["energy", "--stretches", csv.to_str().unwrap()],
        "header must be `l1,l2`",
    );
    // Stretches outside the accepted range, and stretches inside it where the steepest
    // penalty overflows, are input errors, not panics.
    for tiny in ["1e-20", "1e-300"] {
        std::fs::write(&csv, format!("l1,l2\n{tiny},1\n")).unwrap();
        expect_input_error(
            &["energy", "--stretches", csv.to_str().unwrap(), "--json"],
            &format!("l1 = {tiny} is out of range: allowed a stretch from 0.001 to 1000"),
        );
    }
    std::fs::write(&csv, "l1,l2\n0.001,0.001\n").unwrap();
    expect_input_error(
        &[
            "energy",
            "--stretches",
            csv.to_str().unwrap(),
            "--penalty-A",
            "1000",
            "--penalty-b",
            "0.99",
        ],
        "stretches (0.001, 0.001): the energy is infinite there",
    );
}
