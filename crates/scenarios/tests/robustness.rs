//! Hostile input as properties: no text makes the scenario reader panic, no value in any
//! numeric field gets past validation into a panic, and every random geometry that passes
//! validation and the preflight meshes and evaluates to a finite energy.
//!
//! Bounded for CI (`PROPTEST_CASES` raises the counts for a longer fuzzing run).

use fem::{Circle, Cut, Geometry, Outer, Parallelism};
use proptest::prelude::*;
use scenarios::{Scenario, estimate, functional, initial_guess, load_at, mesh, reference_pair};

/// `default` cases, or `PROPTEST_CASES` when set (a longer fuzzing run outside CI).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn base_toml() -> String {
    reference_pair().to_toml()
}

/// Parses, validates and estimates `text` as a run would, without meshing.
fn check(text: &str) -> Option<Scenario> {
    let s = Scenario::parse_toml(text).ok()?;
    s.validate().ok()?;
    estimate(&s).ok()?;
    Some(s)
}

/// Every numeric literal of `text`, as byte ranges.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric());
        if starts {
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_digit() || b"._eE+-".contains(&b[j])) {
                j += 1;
            }
            spans.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

fn hostile_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("5e-324".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("18446744073709551616".to_string()),
        Just("-1".to_string()),
        Just("\"1\"".to_string()),
        Just("[1.0]".to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<i64>().prop_map(|x| x.to_string()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(256)))]

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,400}") {
        let _ = check(&text);
    }

    #[test]
    fn edited_scenarios_never_panic(at in any::<prop::sample::Index>(), cut in 0usize..20, insert in "[\\[\\]={}\",.a-z0-9\\n -]{0,12}") {
        let base = base_toml();
        let i = at.index(base.len());
        let j = (i + cut).min(base.len());
        if base.is_char_boundary(i) && base.is_char_boundary(j) {
            let text = format!("{}{}{}", &base[..i], insert, &base[j..]);
            let _ = check(&text);
        }
    }

    #[test]
    fn no_value_in_a_numeric_field_panics(field in any::<prop::sample::Index>(), value in hostile_number()) {
        let base = base_toml();
        let spans = number_spans(&base);
        let (a, b) = spans[field.index(spans.len())];
        let text = format!("{}{}{}", &base[..a], value, &base[b..]);
        if let Some(s) = check(&text) {
            // What passes validation holds finite numbers where the kernels need them.
            prop_assert!(s.mesh.h.is_finite() && s.mesh.h > 0.0);
            prop_assert!(s.particles.contraction.iter().all(|u| u.is_finite()));
            prop_assert!(s.solver.gradient_tolerance.is_finite());
        }
    }
}

/// A random geometry: a disk or a rectangle with one to three holes and at most one cut,
/// placed anywhere (many are invalid; those must be refused, not crash).
fn geometry() -> impl Strategy<Value = Geometry> {
    let hole = (-9.0..9.0f64, -7.0..7.0f64, 0.3..3.0f64).prop_map(|(x, y, r)| Circle {
        centre: [x, y],
        radius: r,
    });
    let cut = (
        -9.0..9.0f64,
        -7.0..7.0f64,
        0.5..4.0f64,
        0.0..std::f64::consts::PI,
    )
        .prop_map(|(x, y, l, t)| Cut {
            a: [x, y],
            b: [x + l * t.cos(), y + l * t.sin()],
        });
    (
        prop::bool::ANY,
        prop::collection::vec(hole, 1..=3),
        prop::option::weighted(0.3, cut),
    )
        .prop_map(|(disk, holes, cut)| Geometry {
            outer: if disk {
                Outer::Disk {
                    centre: [0.0, 0.0],
                    radius: 10.0,
                }
            } else {
                Outer::Rectangle {
                    min: [-10.0, -8.0],
                    max: [10.0, 8.0],
                }
            },
            holes,
            cuts: cut.into_iter().collect(),
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(32),
        max_global_rejects: 100_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_geometry_that_passes_the_checks_meshes_and_evaluates(
        g in geometry(),
        h in 0.35..1.0f64,
        contraction in -40.0..60.0f64,
    ) {
        let mut s = reference_pair();
        s.geometry = g;
        s.mesh = fem::MeshSizing::uniform(h);
        s.particles.contraction = vec![0.0; s.geometry.holes.len()];
        s.set_contraction_percent(contraction);
        // Only geometries the checks accept count as cases; the rest must merely be refused.
        prop_assume!(s.validate().is_ok() && estimate(&s).is_ok());
        let m = mesh(&s).map_err(|e| TestCaseError::fail(format!("{e}: {:?}", s.geometry)))?;
        let space = scenarios::space(&s, &m);
        let f = functional(&s, &m, &space, load_at(&s, 1.0))
            .map_err(|e| TestCaseError::fail(format!("{e}: {:?}", s.geometry)))?;
        let guess = initial_guess(&s, &m, &space, &f, Parallelism::Serial, &mut |_| {})
            .map_err(|e| TestCaseError::fail(format!("{e}: {:?}", s.geometry)))?;
        let mut g = vec![0.0; f.dim()];
        let mut ws = f.workspace(Parallelism::Serial);
        let e = f.value_and_gradient(&guess.x, &mut g, &mut ws);
        prop_assert!(e.is_finite(), "energy {e} for {:?}", s.geometry);
        prop_assert!(g.iter().all(|v| v.is_finite()));
    }
}
