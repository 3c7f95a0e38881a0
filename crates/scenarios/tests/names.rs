//! Each enum's one name table (`name()`, `Display`) spells its values as serde does, so a
//! scenario file, the command line and the outputs agree.

use fem::Degree;
use scenarios::adaptive::AdaptiveStop;
use scenarios::{MethodName, TerminationReason};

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
