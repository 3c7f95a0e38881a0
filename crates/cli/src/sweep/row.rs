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
    csv_line(&cols)
}

/// One CSV line of `cells`, without its line end: quoted where needed, and every line break
/// inside a cell (a multi-line error) made a space, so a row stays one line.
fn csv_line(cells: &[String]) -> String {
    let mut writer = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    writer
        .write_record(cells.iter().map(|c| c.replace(['\n', '\r'], " ")))
        .expect("a record written to memory");
    let mut bytes = writer.into_inner().expect("a writer to memory flushes");
    bytes.pop();
    String::from_utf8(bytes).expect("cells of UTF-8")
}

/// The cells of a line written by [`csv_line`]; `None` if it is not one CSV record.
fn split_csv(line: &str) -> Option<Vec<String>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(line.as_bytes());
    let mut records = reader.records();
    let record = records.next()?.ok()?;
    if records.next().is_some() {
        return None;
    }
    Some(record.iter().map(String::from).collect())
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
        csv_line(&cells)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_reads_back_as_written_quotes_commas_and_line_breaks_included() {
        let row = Row {
            key: vec!["0.5".into(), "a,b".into(), "say \"x\"".into()],
            measures: None,
            wall_time_s: 1.25,
            error: "line one\nline two, with \"quotes\"".into(),
        };
        let line = row.line();
        assert!(!line.contains('\n'), "{line}");
        let columns = PointMeasures::COLUMNS.len();
        let back = Row::parse(&line, 3).expect("a whole row");
        assert_eq!(back.key, row.key);
        assert_eq!(back.error, "line one line two, with \"quotes\"");
        assert_eq!(back.wall_time_s, 1.25);
        assert!(back.measures.is_none());
        // A row cut short, or with a column too many, is not a row.
        assert!(Row::parse(&line[..line.len() / 2], 3).is_none());
        assert!(Row::parse(&format!("x,{line}"), 3).is_none());
        assert_eq!(split_csv(&line).map(|c| c.len()), Some(3 + columns + 2));
    }
}
