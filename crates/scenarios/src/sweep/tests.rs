//! Tests of sweep specs: parsing, points, field setting and bisection.

use super::*;

fn spec(text: &str) -> Result<SweepSpec, String> {
    SweepSpec::from_toml(text).map_err(|e| e.chain())
}

#[test]
fn grid_crosses_axes_last_fastest() {
    let s = spec(
        r#"
        base = "reference-pair"
        [[axis]]
        field = "contraction"
        values = [10, 20]
        [[axis]]
        field = "centre_distance"
        from = 6.0
        to = 8.0
        count = 3
        "#,
    )
    .unwrap();
    assert_eq!(s.fields, ["contraction", "centre_distance"]);
    let keys: Vec<Vec<String>> = s.points.iter().map(Point::key).collect();
    assert_eq!(keys.len(), 6);
    assert_eq!(keys[0], ["10", "6"]);
    assert_eq!(keys[1], ["10", "7"]);
    assert_eq!(keys[5], ["20", "8"]);
}

#[test]
fn a_point_sets_derived_and_path_fields() {
    let s = spec(
        r#"
        base = "reference-pair"
        set = { "particles.k" = 50.0, mesh_scale = 2.0 }
        [[axis]]
        field = "centre_distance"
        values = [10.0]
        [[axis]]
        field = "material.preset"
        values = ["bistable"]
        [[axis]]
        field = "contraction"
        values = [25]
        "#,
    )
    .unwrap();
    let base = crate::preset("reference-pair").unwrap();
    let sc = s.scenario_at(&base, &s.points[0]).unwrap();
    assert_eq!(sc.particles.k, 50.0);
    assert_eq!(sc.mesh.h, 2.0 * base.mesh.h);
    assert_eq!(sc.material.preset, energy::Preset::Bistable);
    assert_eq!(sc.geometry.holes[0].centre, [-5.0, 0.0]);
    assert_eq!(sc.geometry.holes[1].centre, [5.0, 0.0]);
    assert!((sc.contraction_percent() - 25.0).abs() < 1e-12);
}

#[test]
fn bad_specs_name_the_field() {
    let cases = [
        ("base = \"x\"", "no points"),
        (
            "base = \"x\"\n[[axis]]\nfield = \"contraction\"\nvalues = []",
            "axis[0] (contraction): values is empty",
        ),
        (
            "base = \"x\"\n[[axis]]\nfield = \"contraction\"\nfrom = 1.0\nto = 2.0\ncount = 0",
            "count = 0 is out of range",
        ),
        (
            "base = \"x\"\n[[axis]]\nfield = \"contraction\"\nvalues = [1]\n[refine]\naxis = \"k\"\nrounds = 2",
            "refine.axis = \"k\" is not one of the axes",
        ),
        (
            "base = \"x\"\n[[axis]]\nfield = \"contr action\"\nvalues = [1]",
            "axis[0] (contr action): not a field name",
        ),
        (
            "base = \"x\"\nbogus = 1\n[[axis]]\nfield = \"contraction\"\nvalues = [1]",
            "unknown field `bogus`",
        ),
        (
            "base = \"x\"\n[[axis]]\nfield = \"contraction\"\nvalues = [1, 1.0]",
            "appears twice",
        ),
        (
            "base = \"x\"\npoints = [{ contraction = 1 }, { contraction = 1.0 }]",
            "points[1] repeats an earlier point (contraction=1)",
        ),
        (
            "base = \"x\"\npoints = [{ contraction = 1 }]\n[refine]\naxis = \"contraction\"\nrounds = 1",
            "[refine] needs a grid",
        ),
    ];
    for (text, want) in cases {
        let e = spec(text).unwrap_err();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

#[test]
fn bad_values_are_caught_per_point() {
    let base = crate::preset("reference-pair").unwrap();
    let cases = [
        (
            "contraction",
            "values = [120]",
            "contraction = 120 is out of range: allowed -99 to 99",
        ),
        ("particles.kk", "values = [1.0]", "unknown field `kk`"),
        (
            "nosuch.k",
            "values = [1.0]",
            "the scenario has no table `nosuch`",
        ),
        ("particles.k", "values = [\"soft\"]", "particles.k = soft"),
        ("epsilon", "values = [-1.0]", "epsilon"),
        (
            "centre_distance",
            "values = [40.0]",
            "point centre_distance=40: geometry: hole 0",
        ),
    ];
    for (field, values, want) in cases {
        let s = spec(&format!(
            "base = \"reference-pair\"\n[[axis]]\nfield = \"{field}\"\n{values}"
        ))
        .unwrap();
        let e = s.scenario_at(&base, &s.points[0]).unwrap_err().chain();
        assert!(e.contains(want), "{field}: {e}");
    }
}

#[test]
fn bisection_halves_each_bracket_on_each_line() {
    let s = spec(
        r#"
        base = "x"
        [[axis]]
        field = "centre_distance"
        values = [6.0, 8.0]
        [[axis]]
        field = "contraction"
        values = [10.0, 20.0, 30.0]
        [refine]
        axis = "contraction"
        rounds = 2
        "#,
    )
    .unwrap();
    // d = 6: tether from 20 on; d = 8: no tether anywhere.
    let flags = [false, true, true, false, false, false];
    let done: Vec<(Point, bool)> = s.points.iter().cloned().zip(flags).collect();
    let new = s.bisect(&done);
    assert_eq!(new.len(), 1);
    assert_eq!(new[0].key(), ["6", "15"]);
    let t = transitions(&s, &done);
    assert_eq!(t.len(), 1);
    assert_eq!(
        (t[0].below, t[0].above, t[0].flag_below),
        (10.0, 20.0, false)
    );
    assert_eq!(t[0].line, ["6"]);
    // The next round halves the bracket the new point left.
    let mut done2 = done.clone();
    done2.push((new[0].clone(), true));
    let next = s.bisect(&done2);
    assert_eq!(next.len(), 1);
    assert_eq!(next[0].key(), ["6", "12.5"]);
}
