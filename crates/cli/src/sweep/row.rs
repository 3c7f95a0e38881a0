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

pub fn header(spec: &SweepSpec) -> String {
    let mut cols: Vec<String> = spec.fields.clone();
    cols.extend(PointMeasures::COLUMNS.iter().map(|m| m.name().to_string()));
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

impl Row {
    /// The row as a line of `sweep.csv` (numbers in their shortest round-trip form).
    pub fn line(&self) -> String {
        let mut cells: Vec<String> = self.key.clone();
        match &self.measures {
            Some(m) => cells.extend(PointMeasures::COLUMNS.map(|c| m.cell(c))),
            None => cells.extend(std::iter::repeat_n(
                String::new(),
                PointMeasures::COLUMNS.len(),
            )),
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
        let columns = PointMeasures::COLUMNS.len();
        if c.len() != fields + columns + 2 {
            return None;
        }
        let key = c[..fields].to_vec();
        let m = &c[fields..fields + columns];
        let error = c[c.len() - 1].clone();
        // A failed point's measure cells are all empty.
        let measures = if m.iter().all(String::is_empty) {
            None
        } else {
            let cell = |measure| {
                let k = PointMeasures::COLUMNS.iter().position(|&c| c == measure);
                k.map_or("", |k| m[k].as_str())
            };
            Some(PointMeasures::from_cells(cell)?)
        };
        if measures.is_none() && error.is_empty() {
            return None;
        }
        Some(Row {
            key,
            measures,
            wall_time_s: c[c.len() - 2].parse().ok()?,
            error,
        })
    }

    pub fn tether(&self) -> Option<bool> {
        self.measures.as_ref().map(|m| m.tether)
    }
}
