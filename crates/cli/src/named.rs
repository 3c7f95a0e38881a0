//! The library's enums on the command line, through their own name tables: one adapter for
//! clap in place of a mirror enum per type, so a flag, a scenario file and the outputs spell a
//! value the same way.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

/// An enum with one name table: every value, and the name each is written as.
pub trait Named: Copy + Send + Sync + 'static {
    fn all() -> &'static [Self];
    fn name(self) -> &'static str;
    /// A line for `--help`.
    fn help(self) -> Option<&'static str> {
        None
    }
}

/// The clap parser of a [`Named`] type: its names are the possible values.
pub fn named<T: Named>() -> impl TypedValueParser<Value = T> {
    let values = T::all().iter().map(|&v| {
        let value = PossibleValue::new(v.name());
        match v.help() {
            Some(h) => value.help(h),
            None => value,
        }
    });
    PossibleValuesParser::new(values).map(|s: String| {
        *T::all()
            .iter()
            .find(|v| v.name() == s)
            .expect("clap admits only the possible values")
    })
}

impl Named for fem::Degree {
    fn all() -> &'static [Self] {
        &Self::ALL
    }
    fn name(self) -> &'static str {
        fem::Degree::name(self)
    }
}

impl Named for scenarios::MethodName {
    fn all() -> &'static [Self] {
        &Self::ALL
    }
    fn name(self) -> &'static str {
        scenarios::MethodName::name(self)
    }
}

impl Named for energy::Preset {
    fn all() -> &'static [Self] {
        &Self::ALL
    }
    fn name(self) -> &'static str {
        energy::Preset::name(self)
    }
}

impl Named for energy::FibreLawKind {
    fn all() -> &'static [Self] {
        &Self::ALL
    }
    fn name(self) -> &'static str {
        energy::FibreLawKind::name(self)
    }
    fn help(self) -> Option<&'static str> {
        Some(self.formula())
    }
}

impl Named for fem::Frame {
    fn all() -> &'static [Self] {
        &Self::ALL
    }
    fn name(self) -> &'static str {
        fem::Frame::name(self)
    }
}
