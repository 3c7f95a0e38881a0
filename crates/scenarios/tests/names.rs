//! Each enum's one name table (`name()`, `Display`) spells its values as serde does, so a
//! scenario file, the command line and the outputs agree.

use energy::FibreLawKind;
use energy::Preset;
use fem::{Degree, Frame};
use scenarios::adaptive::AdaptiveStop;
use scenarios::{Measure, MethodName, TerminationReason};

fn serde_name<T: serde::Serialize>(v: &T) -> String {
    match toml::Value::try_from(v).unwrap() {
        toml::Value::String(s) => s,
        other => panic!("not a name: {other:?}"),
    }
}

#[test]
fn every_name_table_agrees_with_serde() {
    for d in Degree::ALL {
        assert_eq!(serde_name(&d), d.name());
        assert_eq!(d.to_string(), d.name());
    }
    for m in MethodName::ALL {
        assert_eq!(serde_name(&m), m.name());
        assert_eq!(m.to_string(), m.name());
    }
    for f in Frame::ALL {
        assert_eq!(serde_name(&f), f.name());
    }
    for p in Preset::ALL {
        assert_eq!(serde_name(&p), p.name());
    }
    for k in FibreLawKind::ALL {
        assert_eq!(serde_name(&k), k.name());
    }
    for m in Measure::ALL {
        assert_eq!(serde_name(&m), m.name());
        assert_eq!(m.to_string(), m.name());
    }
    for a in AdaptiveStop::ALL {
        assert_eq!(serde_name(&a), a.name());
        assert_eq!(a.to_string(), a.name());
    }
}

#[test]
fn a_termination_reads_back_by_its_name_and_an_unknown_one_is_refused() {
    for t in TerminationReason::ALL {
        assert_eq!(t.to_string().parse::<TerminationReason>(), Ok(t));
    }
    let e = "converged-ish".parse::<TerminationReason>().unwrap_err();
    assert!(e.contains("converged-ish"), "{e}");
}

#[test]
fn the_output_reference_gives_every_sweep_column_its_measures_unit_and_frame() {
    let reference = include_str!("../../../docs/guide/outputs.md");
    let table = &reference[reference
        .find("### `sweep.csv`")
        .expect("a sweep.csv section")..];
    for m in scenarios::sweep::PointMeasures::COLUMNS {
        let frame = m
            .frame()
            .map_or(String::new(), |f| format!("{} ", f.name()));
        let row = format!("| `{}` | {} | {frame}|", m.name(), m.unit());
        assert!(
            table.contains(&row),
            "docs/guide/outputs.md's sweep.csv table has no row starting {row}"
        );
    }
}
