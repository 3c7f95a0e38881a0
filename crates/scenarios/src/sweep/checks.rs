//! The checks of a sweep spec's parts: axes and their values, a list of points, `[refine]`,
//! the name.

use std::collections::BTreeMap;

use super::*;

/// The fields and points of a `points = [...]` list: every point sets the fields of the first,
/// and no point repeats.
pub(super) fn listed_points(
    points: &[BTreeMap<String, toml::Value>],
) -> Result<(Vec<String>, Vec<Point>), ScenarioError> {
    if points.len() > MAX_POINTS {
        return Err(invalid(format!(
            "points holds {} points: allowed at most {MAX_POINTS}",
            points.len()
        )));
    }
    let fields: Vec<String> = points[0].keys().cloned().collect();
    for f in &fields {
        check_field_name(f).map_err(|e| invalid(format!("points[0].{f}: {e}")))?;
    }
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let keys: Vec<&String> = p.keys().collect();
        if keys != fields.iter().collect::<Vec<_>>() {
            return Err(invalid(format!(
                "points[{i}] sets {:?}: every point must set the same fields as points[0] ({:?})",
                keys, fields
            )));
        }
        let point = Point(p.values().cloned().collect());
        if out.iter().any(|q: &Point| q.key() == point.key()) {
            return Err(invalid(format!(
                "points[{i}] repeats an earlier point ({})",
                point.label(&fields)
            )));
        }
        out.push(point);
    }
    Ok((fields, out))
}

/// `[refine]` against the grid: its axis is one of the axes, with numbers, and its rounds in
/// range.
pub(super) fn check_refine(
    r: &Refine,
    axes: &[AxisSpec],
    fields: &[String],
    axes_values: &[Vec<toml::Value>],
) -> Result<(), ScenarioError> {
    if axes.is_empty() {
        return Err(invalid(
            "[refine] needs a grid ([[axis]] tables): the lines it bisects along are the grid's"
                .into(),
        ));
    }
    if !axes.iter().any(|a| a.field == r.axis) {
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
    Ok(())
}

/// A sweep's name, which names its directory.
pub(super) fn check_name(name: &str) -> Result<(), ScenarioError> {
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
    Ok(())
}

pub(super) fn check_field_name(f: &str) -> Result<(), String> {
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

pub(super) fn axis_values(a: &AxisSpec) -> Result<Vec<toml::Value>, String> {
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

pub(super) fn grid(axes: &[Vec<toml::Value>]) -> Vec<Point> {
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
