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

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::run::Run;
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
        let raw: RawSpec = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        if raw.base.trim().is_empty() {
            return Err(invalid(
                "base is empty: name a preset (see `cli scenarios`) or a scenario file".into(),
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
                if raw.points.len() > MAX_POINTS {
                    return Err(invalid(format!(
                        "points holds {} points: allowed at most {MAX_POINTS}",
                        raw.points.len()
                    )));
                }
                fields = raw.points[0].keys().cloned().collect();
                for f in &fields {
                    check_field_name(f).map_err(|e| invalid(format!("points[0].{f}: {e}")))?;
                }
                let mut points = Vec::new();
                for (i, p) in raw.points.iter().enumerate() {
                    let keys: Vec<&String> = p.keys().collect();
                    if keys != fields.iter().collect::<Vec<_>>() {
                        return Err(invalid(format!(
                            "points[{i}] sets {:?}: every point must set the same fields as points[0] ({:?})",
                            keys, fields
                        )));
                    }
                    let point = Point(p.values().cloned().collect());
                    if points.iter().any(|q: &Point| q.key() == point.key()) {
                        return Err(invalid(format!(
                            "points[{i}] repeats an earlier point ({})",
                            point.label(&fields)
                        )));
                    }
                    points.push(point);
                }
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
            if raw.axis.is_empty() {
                return Err(invalid(
                    "[refine] needs a grid ([[axis]] tables): the lines it bisects along are the grid's".into(),
                ));
            }
            if !raw.axis.iter().any(|a| a.field == r.axis) {
                return Err(invalid(format!(
                    "refine.axis = \"{}\" is not one of the axes ({})",
                    r.axis,
                    fields.join(", ")
                )));
            }
            if r.rounds > MAX_ROUNDS {
                return Err(ScenarioError::OutOfRange {
                    field: "refine.rounds".into(),
                    value: r.rounds as f64,
                    allowed: "0 to 20",
                });
            }
            let k = fields.iter().position(|f| *f == r.axis).expect("checked");
            if axes_values[k].iter().any(|v| number(v).is_none()) {
                return Err(invalid(format!(
                    "refine.axis = \"{}\": bisection needs numbers on that axis",
                    r.axis
                )));
            }
        }
        if let Some(p) = &raw.plot {
            for (which, f) in [("plot.x", &p.x), ("plot.y", &p.y)] {
                if !fields.contains(f) && !MEASURED_PLOT_FIELDS.contains(&f.as_str()) {
                    return Err(invalid(format!(
                        "{which} = \"{f}\" is neither an axis ({}) nor a measured column ({})",
                        fields.join(", "),
                        MEASURED_PLOT_FIELDS.join(", ")
                    )));
                }
            }
        }
        let name = raw.name.unwrap_or_else(|| "sweep".into());
        if name.is_empty()
            || name.len() > 100
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(invalid(format!(
                "name = {name:?}: allowed 1 to 100 letters, digits, '-', '_' or '.'"
            )));
        }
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

/// The measured columns a plot may use besides the axes.
pub const MEASURED_PLOT_FIELDS: [&str; 5] = [
    "deformed_distance_radii",
    "tether_width",
    "densified_area_fraction",
    "max_density_ratio",
    "energy",
];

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

fn check_field_name(f: &str) -> Result<(), String> {
    if DERIVED_FIELDS.iter().any(|(d, _)| *d == f) {
        return Ok(());
    }
    let ok = !f.is_empty()
        && f.len() <= 100
        && f.split('.').all(|part| {
            !part.is_empty() && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if !ok {
        return Err(format!(
            "not a field name: use one of {} or a dotted path into the scenario (epsilon, particles.k, material.preset, loading.steps, ...)",
            DERIVED_FIELDS.map(|(d, _)| d).join(", ")
        ));
    }
    if f == "name" || f.starts_with("probes") {
        return Err("this field cannot be swept".into());
    }
    Ok(())
}

fn axis_values(a: &AxisSpec) -> Result<Vec<toml::Value>, String> {
    let values = match (&a.values, a.from, a.to, a.count) {
        (Some(v), None, None, None) => v.clone(),
        (None, Some(from), Some(to), Some(count)) => {
            if !(1..=10_000).contains(&count) {
                return Err(format!(
                    "count = {count} is out of range: allowed 1 to 10000"
                ));
            }
            if !(from.is_finite() && to.is_finite()) {
                return Err("from and to must be finite numbers".into());
            }
            if count == 1 && from != to {
                return Err("count = 1 needs from = to".into());
            }
            (0..count)
                .map(|i| {
                    let t = if count == 1 {
                        0.0
                    } else {
                        i as f64 / (count - 1) as f64
                    };
                    toml::Value::Float(from + t * (to - from))
                })
                .collect()
        }
        (Some(_), ..) => {
            return Err("give either values or from, to and count, not both".into());
        }
        _ => return Err("give values = [...] or all of from, to and count".into()),
    };
    if values.is_empty() {
        return Err("values is empty: an axis needs at least one value".into());
    }
    for (i, v) in values.iter().enumerate() {
        if values[..i].iter().any(|w| value_text(w) == value_text(v)) {
            return Err(format!("the value {} appears twice", value_text(v)));
        }
        if number(v).is_some_and(|x| !x.is_finite()) {
            return Err(format!("values[{i}] = {} is not finite", value_text(v)));
        }
    }
    Ok(values)
}

fn grid(axes: &[Vec<toml::Value>]) -> Vec<Point> {
    // The last axis varies fastest, as nested loops written in the order of the axes.
    let mut points = vec![Point(Vec::new())];
    for values in axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.0.push(v.clone());
                    q
                })
            })
            .collect();
    }
    points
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
            table
                .as_table_mut()
                .expect("a table")
                .insert(parts[parts.len() - 1].to_string(), value.clone());
            tree.try_into()
                .map_err(|e: toml::de::Error| invalid(e.message().to_string()))
        }
    }
}

/// What a sweep records of a solved point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointMeasures {
    /// Deformed distance between centres 0 and 1 over their mean deformed radius (R − u0);
    /// `None` with fewer than two particles.
    pub deformed_distance_radii: Option<f64>,
    pub tether: bool,
    pub tether_width: Option<f64>,
    pub densified_area_fraction: f64,
    pub max_density_ratio: f64,
    pub energy: f64,
    pub converged: bool,
    pub evaluations: usize,
    pub cells: usize,
}

impl PointMeasures {
    pub fn of(run: &Run) -> Self {
        let (sol, a) = (&run.solution, &run.analysis);
        let holes = &sol.scenario.geometry.holes;
        // Each particle's contraction at the last load step (a reverse leg ends below the
        // full one): its deformed radius is R_i − u_i.
        let path = crate::solve::load_path(&sol.scenario);
        let last = path.last().cloned().unwrap_or_default();
        let deformed_distance_radii = (holes.len() >= 2 && a.centres.len() >= 2 && last.len() >= 2)
            .then(|| {
                let (z0, z1) = (a.centres[0], a.centres[1]);
                let radius = |i: usize| holes[i].radius - last[i];
                (z1[0] - z0[0]).hypot(z1[1] - z0[1]) / (0.5 * (radius(0) + radius(1)))
            });
        Self {
            deformed_distance_radii,
            tether: a.tether,
            tether_width: a.tether_width,
            densified_area_fraction: a.densified_area_fraction,
            max_density_ratio: a.max_density_ratio,
            energy: a.energy.total,
            converged: run.converged(),
            evaluations: run.evaluations(),
            cells: a.cells,
        }
    }
}

#[cfg(test)]
mod tests {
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
}
