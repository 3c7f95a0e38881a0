//! Parameter sweeps (Fig. 3g): a base scenario, settings applied to it, and axes over its
//! fields whose grid (or list) of points each become a full scenario; refinement by bisection
//! along one axis where a measured flag changes; the separatrix those brackets give.
//!
//! This module is data and rules only: it parses and checks a spec, turns a point into a
//! validated [`Scenario`], measures a solved point ([`PointMeasures`]) and decides which
//! points a refinement round adds. Running the points (in parallel, resumably, over MPI) is
//! the front end's job.
//!
//! A field is one of the derived knobs [`DERIVED_FIELDS`] (`contraction` in percent of each
//! radius, `centre_distance` between particles 0 and 1, `mesh_scale`) or a dotted path into
//! the scenario's TOML (`epsilon`, `particles.k`, `material.preset`, `loading.steps`, ...).

#[cfg(test)]
mod tests;

mod checks;
mod measures;

use checks::{axis_values, check_field_name, check_name, check_refine, grid, listed_points};
pub use measures::{PointMeasures, pairs_cell};

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::scenario::Scenario;

/// Fields that are not TOML paths: what a user sweeps over, in the paper's terms.
pub const DERIVED_FIELDS: [(&str, &str); 3] = [
    (
        "contraction",
        "every particle's contraction in percent of its radius, -99 to 99",
    ),
    (
        "centre_distance",
        "the reference distance between the centres of particles 0 and 1 (they move apart symmetrically along the line joining them), > 0",
    ),
    (
        "mesh_scale",
        "a factor on every mesh size (< 1 is finer), 0.05 to 20",
    ),
];

/// Most points a sweep may hold (grid or list).
pub const MAX_POINTS: usize = 100_000;
/// Most refinement rounds.
pub const MAX_ROUNDS: usize = 20;
const MAX_AXES: usize = 8;

/// One axis: a field and the values it takes, written as `values = [...]` or as
/// `from`, `to`, `count` (evenly spaced, ends included).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    field: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values: Option<Vec<toml::Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    count: Option<usize>,
}

/// Bisection along `axis` between neighbouring points of a line (all other axes equal) whose
/// tether flags differ, `rounds` times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refine {
    pub axis: String,
    pub rounds: usize,
}

/// What the map plot puts on its axes: an axis's field or a measured column
/// (`deformed_distance_radii`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    pub x: String,
    pub y: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    base: String,
    #[serde(default)]
    keep_fields: bool,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
    #[serde(default)]
    axis: Vec<AxisSpec>,
    #[serde(default)]
    points: Vec<BTreeMap<String, toml::Value>>,
    #[serde(default)]
    refine: Option<Refine>,
    #[serde(default)]
    plot: Option<PlotSpec>,
}

/// A checked sweep: the points are `axes` crossed (grid) or listed.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    pub name: String,
    pub description: String,
    /// A preset name or a scenario file (relative to the spec's folder: the caller resolves it).
    pub base: String,
    /// Keep each point's run directory (fields.h5, density.png, ...), not only its row.
    pub keep_fields: bool,
    /// Fields set on the base before any axis, in alphabetical order of their names (so
    /// `mesh.h` is set before `mesh_scale` scales it).
    pub set: Vec<(String, toml::Value)>,
    /// The axes' fields in the order written, or a list's in alphabetical order (the key
    /// columns of a row, and the order a point's values are applied in).
    pub fields: Vec<String>,
    /// The initial points, each with one value per field.
    pub points: Vec<Point>,
    pub refine: Option<Refine>,
    pub plot: Option<PlotSpec>,
}

/// One value per field of the sweep, in the order of [`SweepSpec::fields`].
#[derive(Debug, Clone, PartialEq)]
pub struct Point(pub Vec<toml::Value>);

impl Point {
    /// The values as a row writes them (numbers in their shortest round-trip form), the
    /// identity of the point when a sweep is resumed.
    pub fn key(&self) -> Vec<String> {
        self.0.iter().map(value_text).collect()
    }

    /// `field=value` pairs, for messages and directory names.
    pub fn label(&self, fields: &[String]) -> String {
        label(fields, &self.key())
    }
}

/// `field=value` pairs of a point's key (its values as text), separated by spaces.
pub fn label(fields: &[String], key: &[String]) -> String {
    fields
        .iter()
        .zip(key)
        .map(|(f, v)| format!("{f}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A value as a cell of `sweep.csv`.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => energy::number(*f),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

fn invalid(msg: String) -> ScenarioError {
    ScenarioError::Invalid(msg)
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl SweepSpec {
    /// Parses and checks a sweep spec (not the scenarios of its points: see
    /// [`SweepSpec::scenario_at`]).
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let raw: RawSpec = toml::from_str(text).map_err(ScenarioError::Parse)?;
        if raw.base.trim().is_empty() {
            return Err(invalid(
                "base is empty: name a preset (see `ecm-remodel scenarios`) or a scenario file"
                    .into(),
            ));
        }
        let mut fields = Vec::new();
        let mut axes_values = Vec::new();
        if raw.axis.len() > MAX_AXES {
            return Err(invalid(format!(
                "{} axes: allowed at most {MAX_AXES}",
                raw.axis.len()
            )));
        }
        for (i, a) in raw.axis.iter().enumerate() {
            let at = format!("axis[{i}] ({})", a.field);
            check_field_name(&a.field).map_err(|e| invalid(format!("{at}: {e}")))?;
            if fields.contains(&a.field) {
                return Err(invalid(format!("{at}: the field is on two axes")));
            }
            let values = axis_values(a).map_err(|e| invalid(format!("{at}: {e}")))?;
            fields.push(a.field.clone());
            axes_values.push(values);
        }
        let points = match (axes_values.is_empty(), raw.points.is_empty()) {
            (false, false) => {
                return Err(invalid(
                    "both [[axis]] and points are given: a sweep is a grid of axes or a list of points, not both".into(),
                ));
            }
            (true, true) => {
                return Err(invalid(
                    "no points: give [[axis]] tables (a grid) or points = [{ field = value, ... }] (a list)".into(),
                ));
            }
            (false, true) => {
                let total = axes_values
                    .iter()
                    .try_fold(1usize, |n, v| n.checked_mul(v.len()));
                if total.is_none_or(|n| n > MAX_POINTS) {
                    return Err(invalid(format!(
                        "the grid has more than {MAX_POINTS} points: use fewer values"
                    )));
                }
                grid(&axes_values)
            }
            (true, false) => {
                let (listed, points) = listed_points(&raw.points)?;
                fields = listed;
                points
            }
        };
        for f in raw.set.keys() {
            check_field_name(f).map_err(|e| invalid(format!("set.{f}: {e}")))?;
            if fields.contains(f) {
                return Err(invalid(format!(
                    "set.{f}: the field is also swept; set it in one place"
                )));
            }
        }
        if let Some(r) = &raw.refine {
            check_refine(r, &raw.axis, &fields, &axes_values)?;
        }
        if let Some(p) = &raw.plot {
            for (which, f) in [("plot.x", &p.x), ("plot.y", &p.y)] {
                if !fields.contains(f) && !PointMeasures::PLOTTED.iter().any(|m| m.name() == f) {
                    return Err(invalid(format!(
                        "{which} = \"{f}\" is neither an axis ({}) nor a measured column ({})",
                        fields.join(", "),
                        PointMeasures::PLOTTED.map(|m| m.name()).join(", ")
                    )));
                }
            }
        }
        let name = raw.name.unwrap_or_else(|| "sweep".into());
        check_name(&name)?;
        Ok(Self {
            name,
            description: raw.description,
            base: raw.base,
            keep_fields: raw.keep_fields,
            set: raw.set.into_iter().collect(),
            fields,
            points,
            refine: raw.refine,
            plot: raw.plot,
        })
    }

    /// The scenario of `point`: `base` with the settings, then the point's values, applied;
    /// validated. An error names the field.
    pub fn scenario_at(&self, base: &Scenario, point: &Point) -> Result<Scenario, ScenarioError> {
        let mut s = base.clone();
        for (f, v) in &self.set {
            s = set_field(s, f, v).map_err(|e| invalid(format!("set.{f}: {}", e.chain())))?;
        }
        for (f, v) in self.fields.iter().zip(&point.0) {
            s = set_field(s, f, v).map_err(|e| {
                invalid(format!(
                    "{f} = {} (point {}): {}",
                    value_text(v),
                    point.label(&self.fields),
                    e.chain()
                ))
            })?;
        }
        s.validate().map_err(|e| {
            invalid(format!(
                "the scenario of point {}: {}",
                point.label(&self.fields),
                e.chain()
            ))
        })?;
        Ok(s)
    }

    /// The index of the refinement axis among the fields.
    pub fn refine_index(&self) -> Option<usize> {
        self.refine
            .as_ref()
            .and_then(|r| self.fields.iter().position(|f| *f == r.axis))
    }

    /// The points a refinement round adds to `done` (the points solved so far with their
    /// tether flags): along every line (the points equal in all fields but the refinement
    /// axis), the midpoint of each pair of neighbours whose flags differ ([`transitions`]).
    /// Points not in `done` (failed ones) break no bracket. Empty without `[refine]`.
    pub fn bisect(&self, done: &[(Point, bool)]) -> Vec<Point> {
        let Some(k) = self.refine_index() else {
            return Vec::new();
        };
        let mut new: Vec<Point> = Vec::new();
        for t in transitions(self, done) {
            let mut mid = done[t.points[0]].0.clone();
            mid.0[k] = toml::Value::Float(0.5 * (t.below + t.above));
            let key = mid.key();
            let known = |q: &Point| q.key() == key;
            if !new.iter().any(known) && !done.iter().any(|(q, _)| known(q)) {
                new.push(mid);
            }
        }
        new
    }

    /// The midpoint of the refinement axis's whole range on the first point: a value a
    /// bisection may make, to be checked before any run (`None` without `[refine]` or with a
    /// single value).
    pub fn first_midpoint(&self) -> Option<Point> {
        let k = self.refine_index()?;
        let values: Vec<f64> = self.points.iter().filter_map(|p| number(&p.0[k])).collect();
        let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (hi > lo).then(|| {
            let mut mid = self.points[0].clone();
            mid.0[k] = toml::Value::Float(0.5 * (lo + hi));
            mid
        })
    }
}

/// The indices of the points of `done` grouped by all fields but `k`, each group sorted
/// along `k`.
fn lines(done: &[(Point, bool)], k: usize) -> Vec<Vec<usize>> {
    let mut groups: Vec<(Vec<String>, Vec<usize>)> = Vec::new();
    for (i, d) in done.iter().enumerate() {
        let mut key = d.0.key();
        key.remove(k);
        match groups.iter_mut().find(|(g, _)| *g == key) {
            Some((_, members)) => members.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    let along = |i: usize| number(&done[i].0.0[k]).expect("a numeric refinement axis");
    groups
        .into_iter()
        .map(|(_, mut m)| {
            m.sort_by(|&a, &b| along(a).total_cmp(&along(b)));
            m
        })
        .collect()
}

/// Where a line of a refined sweep changes from one flag to the other: the bracket along the
/// refinement axis and its midpoint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transition {
    /// The values of the other fields (the line), as text.
    pub line: Vec<String>,
    /// The refinement axis's values either side, and the flag at `below`.
    pub below: f64,
    pub above: f64,
    pub flag_below: bool,
    /// The two points themselves.
    pub points: [usize; 2],
}

/// Every flag change along every line of `done` (see [`SweepSpec::bisect`]); index pairs
/// point into `done`.
pub fn transitions(spec: &SweepSpec, done: &[(Point, bool)]) -> Vec<Transition> {
    let Some(k) = spec.refine_index() else {
        return Vec::new();
    };
    let along = |i: usize| number(&done[i].0.0[k]).expect("a numeric refinement axis");
    let mut out = Vec::new();
    for line in lines(done, k) {
        for pair in line.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if done[a].1 != done[b].1 {
                let mut key = done[a].0.key();
                key.remove(k);
                out.push(Transition {
                    line: key,
                    below: along(a),
                    above: along(b),
                    flag_below: done[a].1,
                    points: [a, b],
                });
            }
        }
    }
    out
}

/// `s` with `field` set to `value`.
pub fn set_field(
    mut s: Scenario,
    field: &str,
    value: &toml::Value,
) -> Result<Scenario, ScenarioError> {
    let num = |range: std::ops::RangeInclusive<f64>, allowed: &'static str| {
        number(value)
            .filter(|x| x.is_finite() && range.contains(x))
            .ok_or_else(|| match number(value) {
                Some(x) => ScenarioError::OutOfRange {
                    field: field.into(),
                    value: x,
                    allowed,
                },
                None => invalid(format!("{field} needs a number, not {value}")),
            })
    };
    match field {
        "contraction" => {
            let p = num(-99.0..=99.0, "-99 to 99 (percent)")?;
            s.set_contraction_percent(p);
            Ok(s)
        }
        "centre_distance" => {
            let d = num(f64::MIN_POSITIVE..=f64::MAX, "> 0")?;
            if s.geometry.holes.len() < 2 {
                return Err(invalid(
                    "centre_distance needs at least two particles in the geometry".into(),
                ));
            }
            let (a, b) = (s.geometry.holes[0].centre, s.geometry.holes[1].centre);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let now = dx.hypot(dy);
            let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            let e = [dx / now, dy / now];
            s.geometry.holes[0].centre = [mid[0] - 0.5 * d * e[0], mid[1] - 0.5 * d * e[1]];
            s.geometry.holes[1].centre = [mid[0] + 0.5 * d * e[0], mid[1] + 0.5 * d * e[1]];
            Ok(s)
        }
        "mesh_scale" => {
            let f = num(0.05..=20.0, "0.05 to 20")?;
            s.mesh.scale(f);
            Ok(s)
        }
        path => {
            let mut tree = toml::Value::try_from(&s)
                .map_err(|e| invalid(format!("cannot write the scenario as TOML: {e}")))?;
            let parts: Vec<&str> = path.split('.').collect();
            let mut table = &mut tree;
            for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
                table = table
                    .as_table_mut()
                    .and_then(|t| t.get_mut(*part))
                    .filter(|v| v.is_table())
                    .ok_or_else(|| {
                        invalid(format!(
                            "the scenario has no table `{}`",
                            parts[..=i].join(".")
                        ))
                    })?;
            }
            let table = table.as_table_mut().expect("a table");
            table.insert(parts[parts.len() - 1].to_string(), value.clone());
            if path == "particles.contraction_percent" {
                // The percent replaces the absolute contraction, as in a file.
                table.remove("contraction");
            }
            let mut s: Scenario = tree
                .try_into()
                .map_err(|e: toml::de::Error| invalid(e.message().to_string()))?;
            s.resolve_contraction_percent()?;
            Ok(s)
        }
    }
}
