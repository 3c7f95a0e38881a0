//! A finished point as a row of `sweep.csv`: written, and read back when a sweep resumes.

use scenarios::sweep::{PointMeasures, SweepSpec};
use serde::{Deserialize, Serialize};

/// One finished point: its values as text (its identity) and what the run measured, or why
/// it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub key: Vec<String>,
    pub measures: Option<PointMeasures>,
    pub wall_time_s: f64,
    /// Empty when the run finished.
    pub error: String,
}

const MEASURE_COLUMNS: [&str; 9] = [
    "deformed_distance_radii",
    "tether",
    "tether_width",
    "densified_area_fraction",
    "max_density_ratio",
    "energy",
    "converged",
    "evaluations",
    "cells",
];

pub fn header(spec: &SweepSpec) -> String {
    let mut cols: Vec<String> = spec.fields.clone();
    cols.extend(MEASURE_COLUMNS.iter().map(|c| c.to_string()));
    cols.push("wall_time_s".into());
    cols.push("error".into());
    cols.iter()
        .map(|c| csv_cell(c))
        .collect::<Vec<_>>()
        .join(",")
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
    } else {
        s.to_string()
    }
}

/// Splits a CSV line written by [`Row::line`] (quotes doubled inside quoted cells).
fn split_csv(line: &str) -> Option<Vec<String>> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, '"') if cur.is_empty() => quoted = true,
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (false, ',') => cells.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    if quoted {
        return None;
    }
    cells.push(cur);
    Some(cells)
}

fn opt(x: Option<f64>) -> String {
    x.map(energy::number).unwrap_or_default()
}

impl Row {
    /// The row as a line of `sweep.csv` (numbers in their shortest round-trip form).
    pub fn line(&self) -> String {
        let mut cells: Vec<String> = self.key.clone();
        match &self.measures {
            Some(m) => cells.extend([
                opt(m.deformed_distance_radii),
                m.tether.to_string(),
                opt(m.tether_width),
                energy::number(m.densified_area_fraction),
                energy::number(m.max_density_ratio),
                energy::number(m.energy),
                m.converged.to_string(),
                m.evaluations.to_string(),
                m.cells.to_string(),
            ]),
            None => cells.extend(std::iter::repeat_n(String::new(), MEASURE_COLUMNS.len())),
        }
        cells.push(format!("{:.3}", self.wall_time_s));
        cells.push(self.error.clone());
        cells
            .iter()
            .map(|c| csv_cell(c))
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Reads a line of `sweep.csv` with `fields` key columns; `None` for a line that is not a
    /// whole row (the one a killed sweep was writing).
    pub(super) fn parse(line: &str, fields: usize) -> Option<Row> {
        let c = split_csv(line)?;
        if c.len() != fields + MEASURE_COLUMNS.len() + 2 {
            return None;
        }
        let key = c[..fields].to_vec();
        let m = &c[fields..fields + MEASURE_COLUMNS.len()];
        let f = |s: &str| s.parse::<f64>().ok();
        let of = |s: &str| {
            if s.is_empty() {
                Some(None)
            } else {
                f(s).map(Some)
            }
        };
        let error = c[c.len() - 1].clone();
        let measures = if m[1].is_empty() {
            None
        } else {
            Some(PointMeasures {
                deformed_distance_radii: of(&m[0])?,
                tether: m[1].parse().ok()?,
                tether_width: of(&m[2])?,
                densified_area_fraction: f(&m[3])?,
                max_density_ratio: f(&m[4])?,
                energy: f(&m[5])?,
                converged: m[6].parse().ok()?,
                evaluations: m[7].parse().ok()?,
                cells: m[8].parse().ok()?,
            })
        };
        if measures.is_none() && error.is_empty() {
            return None;
        }
        Some(Row {
            key,
            measures,
            wall_time_s: f(&c[c.len() - 2])?,
            error,
        })
    }

    pub fn tether(&self) -> Option<bool> {
        self.measures.as_ref().map(|m| m.tether)
    }
}
