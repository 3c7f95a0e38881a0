//! Input errors (exit code 2) and reading the stretches CSV.

use std::path::Path;

/// Bad input from the user: a parameter out of range, a malformed file. Exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// The run was stopped by SIGINT or SIGTERM. Exit code 130 (the shell's for SIGINT).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Interrupted(pub String);

pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    InputError(msg.into()).into()
}

/// `count` comma-separated finite numbers (a flag's value); the message says what was
/// expected, `what`.
pub(crate) fn numbers(text: &str, count: usize, what: &str) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{text}` is not {what}"))?;
    if v.len() != count || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("`{text}` is not {what}"));
    }
    Ok(v)
}

/// The principal stretches the energy report accepts. Beyond them the densities overflow or
/// the volume penalty is +∞ at every J of interest: nothing there is a material state.
pub const STRETCH_RANGE: (f64, f64) = (1e-3, 1e3);

/// The largest scenario file read (the presets are about 1.5 kB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;
/// The largest stretches file read (a million pairs).
pub const MAX_STRETCHES_BYTES: u64 = 32 << 20;
/// The largest checkpoint read (10⁷ unknowns as JSON).
pub const MAX_CHECKPOINT_BYTES: u64 = 1 << 30;

/// Reads a regular text file of at most `limit` bytes; a larger file is refused after reading
/// `limit + 1` bytes, not read to the end.
pub fn read_limited(path: &Path, limit: u64) -> Result<String, String> {
    use std::io::Read;
    // A named pipe or a device would block or never end: only regular files (or links to
    // them) are read.
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(format!(
            "larger than {} MiB, which no such file is",
            limit >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// `text` cut to `max` characters, for quoting user input in a message.
pub fn excerpt(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let cut: String = text.chars().take(max).collect();
        format!("{cut}…")
    }
}

/// Reads a CSV with header `l1,l2` and one pair of positive principal stretches per line.
pub fn read_stretches(path: &Path) -> anyhow::Result<Vec<(f64, f64)>> {
    let text = read_limited(path, MAX_STRETCHES_BYTES).map_err(|e| {
        input_error(format!(
            "cannot read stretches file {}: {e}",
            path.display()
        ))
    })?;
    parse_stretches(&text).map_err(|msg| input_error(format!("{}: {msg}", path.display())))
}

fn parse_stretches(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    // Each record with its line (from 1); lines of blanks only are skipped.
    let mut records = reader
        .records()
        .map(|r| {
            let line = |e: &csv::Error| e.position().map_or(0, |p| p.line());
            r.map(|record| (record.position().map_or(0, |p| p.line()), record))
                .map_err(|e| format!("line {}: {e}", line(&e)))
        })
        .filter(|r| !matches!(r, Ok((_, record)) if record.iter().all(str::is_empty)));
    let (line, header) = records
        .next()
        .ok_or("empty file: expected a header line `l1,l2`")??;
    if header.iter().collect::<Vec<_>>() != ["l1", "l2"] {
        let found = header.iter().collect::<Vec<_>>().join(",");
        return Err(format!(
            "line {line}: header must be `l1,l2`, found `{}`",
            excerpt(&found, 40)
        ));
    }
    let mut out = Vec::new();
    for record in records {
        let (line, fields) = record?;
        if fields.len() != 2 {
            return Err(format!(
                "line {line}: expected 2 comma-separated values, found {}",
                fields.len()
            ));
        }
        let mut v = [0.0; 2];
        for (slot, (name, field)) in v.iter_mut().zip(["l1", "l2"].iter().zip(fields.iter())) {
            let x: f64 = field.parse().map_err(|_| {
                format!(
                    "line {line}: {name} = `{}` is not a number",
                    excerpt(field, 40)
                )
            })?;
            if !(STRETCH_RANGE.0..=STRETCH_RANGE.1).contains(&x) {
                return Err(format!(
                    "line {line}: {name} = {} is out of range: allowed a stretch from {} to {}",
                    excerpt(field, 40),
                    STRETCH_RANGE.0,
                    STRETCH_RANGE.1
                ));
            }
            *slot = x;
        }
        out.push((v[0], v[1]));
    }
    if out.is_empty() {
        return Err("no data lines after the header".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::{STRETCH_RANGE, excerpt, parse_stretches};
    use proptest::prelude::*;

    /// `default` cases, or `PROPTEST_CASES` when set (a longer fuzzing run outside CI).
    fn cases(default: u32) -> u32 {
        std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(cases(512)))]

        /// No text makes the reader panic, and what it accepts is in range.
        #[test]
        fn arbitrary_text_never_panics(text in "(l1,l2\n)?[-+0-9.,eEnaif \n\t;]{0,200}") {
            if let Ok(pairs) = parse_stretches(&text) {
                prop_assert!(!pairs.is_empty());
                for (a, b) in pairs {
                    for v in [a, b] {
                        prop_assert!((STRETCH_RANGE.0..=STRETCH_RANGE.1).contains(&v));
                    }
                }
            }
        }

        #[test]
        fn any_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
            let _ = parse_stretches(&String::from_utf8_lossy(&bytes));
        }

        /// Stretches written with full precision are read back exactly.
        #[test]
        fn written_stretches_read_back_exactly(pairs in prop::collection::vec((1e-3..1e3f64, 1e-3..1e3f64), 1..20)) {
            let mut text = String::from("l1,l2\n");
            for (a, b) in &pairs {
                text.push_str(&format!("{a:e},{b}\n"));
            }
            prop_assert_eq!(parse_stretches(&text).unwrap(), pairs);
        }
    }

    #[test]
    fn quoted_input_is_cut() {
        assert_eq!(excerpt("abc", 5), "abc");
        assert_eq!(excerpt(&"x".repeat(1000), 4), "xxxx…");
    }

    #[test]
    fn parses_pairs_and_names_bad_fields() {
        assert_eq!(
            parse_stretches("l1,l2\n0.2,1.06\n 1 , 1 \n").unwrap(),
            vec![(0.2, 1.06), (1.0, 1.0)]
        );
        assert!(parse_stretches("a,b\n1,1").unwrap_err().contains("header"));
        assert!(parse_stretches("l1,l2\n1").unwrap_err().contains("line 2"));
        // Lines are counted in the file, blank ones included; quoted cells are read as CSV.
        assert!(
            parse_stretches("l1,l2\n\n  \n1")
                .unwrap_err()
                .contains("line 4")
        );
        assert_eq!(
            parse_stretches("\"l1\",l2\n\"1.5\",1").unwrap(),
            vec![(1.5, 1.0)]
        );
        assert!(
            parse_stretches("l1,l2\n1,x")
                .unwrap_err()
                .contains("l2 = `x`")
        );
        assert!(
            parse_stretches("l1,l2\n-1,1")
                .unwrap_err()
                .contains("l1 = -1")
        );
        assert!(
            parse_stretches("l1,l2\n1e-20,1")
                .unwrap_err()
                .contains("l1 = 1e-20 is out of range")
        );
        assert!(
            parse_stretches("l1,l2\n1,NaN")
                .unwrap_err()
                .contains("l2 = NaN is out of range")
        );
        assert!(parse_stretches("l1,l2\n").unwrap_err().contains("no data"));
        assert!(parse_stretches("").unwrap_err().contains("empty"));
    }
}
