//! The sweep's directory: its lock, the copies a resume must match, and `sweep.csv`.

use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use scenarios::sweep::{Point, SweepSpec};

use crate::files;
use crate::input::input_error;
use crate::output::write_atomically;

use super::context::Context;
use super::row::{Row, header};

/// The sweep's directory and its `sweep.csv`, rows appended as points finish.
pub struct Store {
    csv: PathBuf,
    file: std::fs::File,
    pub rows: HashMap<Vec<String>, Row>,
    /// The points in the order the sweep made them (grid, then each refinement round): the
    /// order of the rows at the end.
    pub order: Vec<Point>,
    _lock: Lock,
}

/// `sweep.lock` with this process's id while the sweep writes its directory: a second sweep
/// on the same directory is refused rather than mixing its rows in; a dead one's lock is taken
/// over.
struct Lock(PathBuf);

impl Lock {
    fn take(out: &Path) -> anyhow::Result<Self> {
        let path = out.join(files::SWEEP_LOCK);
        if let Ok(text) = std::fs::read_to_string(&path) {
            let pid: u32 = text.trim().parse().unwrap_or(0);
            if pid != 0 && pid != std::process::id() && Path::new(&format!("/proc/{pid}")).exists()
            {
                return Err(input_error(format!(
                    "--out {}: another sweep (process {pid}) is writing there; wait for it or choose another --out",
                    out.display()
                )));
            }
        }
        std::fs::write(&path, format!("{}\n", std::process::id())).map_err(|e| {
            input_error(format!("--out {}: cannot write there: {e}", out.display()))
        })?;
        Ok(Lock(path))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

pub const SPEC_COPY: &str = files::SWEEP_TOML;
/// The base scenario as resolved when the rows were solved: a sweep goes on only on the same.
pub const BASE_COPY: &str = files::SWEEP_BASE_TOML;

impl Store {
    /// Opens `ctx.out`: a new directory, or one holding the same spec's sweep, whose finished
    /// rows are read back (a line cut off by a kill is dropped).
    pub fn open(ctx: &Context, spec_text: &str, quiet: bool) -> anyhow::Result<Self> {
        let out = &ctx.out;
        let copy = out.join(SPEC_COPY);
        let csv = out.join(files::SWEEP_CSV);
        let header = header(&ctx.spec);
        let base_text = ctx.base.to_toml();
        let mut rows = HashMap::new();
        if out.exists() {
            if !out.is_dir() {
                return Err(input_error(format!(
                    "--out {}: not a directory",
                    out.display()
                )));
            }
            let empty = std::fs::read_dir(out)
                .map_err(|e| input_error(format!("--out {}: {e}", out.display())))?
                .next()
                .is_none();
            if !empty {
                let started = std::fs::read_to_string(&copy).map_err(|_| {
                    input_error(format!(
                        "--out {}: the directory is not empty and holds no {SPEC_COPY}: not a sweep to resume; choose another --out",
                        out.display()
                    ))
                })?;
                let base_then = std::fs::read_to_string(out.join(BASE_COPY)).map_err(|_| {
                    input_error(format!(
                        "--out {}: it holds no {BASE_COPY} (the base scenario its rows were solved with), so it cannot be checked against this one: choose another --out",
                        out.display()
                    ))
                })?;
                if base_then != base_text {
                    return Err(input_error(format!(
                        "--out {}: the base scenario differs from {}, the one its rows were solved with (an edited base file, or a build whose preset changed); its rows would mix two studies: choose another --out",
                        out.display(),
                        out.join(BASE_COPY).display()
                    )));
                }
                if started != spec_text {
                    let same_study = SweepSpec::from_toml(&started).is_ok_and(|then| {
                        then.base == ctx.spec.base
                            && then.set == ctx.spec.set
                            && then.fields == ctx.spec.fields
                            && then.keep_fields == ctx.spec.keep_fields
                    });
                    if !same_study {
                        return Err(input_error(format!(
                            "--out {}: it holds a sweep of a different study ({}: its base, set, keep_fields or swept fields differ); its rows would mix two studies: choose another --out, or restore that spec to resume it",
                            out.display(),
                            copy.display()
                        )));
                    }
                    if !quiet {
                        eprintln!(
                            "note: the spec differs from {} in its axis values, points or refinement only: the rows of the points both have are kept",
                            copy.display()
                        );
                    }
                }
                if let Ok(text) = std::fs::read_to_string(&csv) {
                    let mut lines = text.lines();
                    if lines.next() != Some(header.as_str()) {
                        return Err(input_error(format!(
                            "{}: its header is not this spec's; move it away to start again",
                            csv.display()
                        )));
                    }
                    let whole = if text.ends_with('\n') {
                        text.lines().count()
                    } else {
                        text.lines().count() - 1
                    };
                    for line in text.lines().take(whole).skip(1) {
                        if let Some(r) = Row::parse(line, ctx.spec.fields.len()) {
                            rows.insert(r.key.clone(), r);
                        }
                    }
                }
            }
        } else {
            std::fs::create_dir_all(out).map_err(|e| {
                input_error(format!("--out {}: cannot create it: {e}", out.display()))
            })?;
        }
        let lock = Lock::take(out)?;
        write_atomically(&copy, |p| std::fs::write(p, spec_text).map_err(Into::into))?;
        write_atomically(&out.join(BASE_COPY), |p| {
            std::fs::write(p, &base_text).map_err(Into::into)
        })?;
        // Rewritten with the whole rows only, so that appending continues a clean file.
        let mut kept: Vec<&Row> = rows.values().collect();
        kept.sort_by(|a, b| a.key.cmp(&b.key));
        write_csv(&csv, &header, &kept)?;
        if !rows.is_empty() && !quiet {
            eprintln!(
                "resuming the sweep in {}: {} points already done",
                out.display(),
                rows.len()
            );
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&csv)
            .map_err(|e| anyhow::anyhow!("cannot open {}: {e}", csv.display()))?;
        Ok(Self {
            csv,
            file,
            rows,
            order: Vec::new(),
            _lock: lock,
        })
    }

    /// Appends a finished row and flushes it to disk: a sweep killed after this keeps it.
    pub fn add(&mut self, row: Row) -> anyhow::Result<()> {
        writeln!(self.file, "{}", row.line())?;
        self.file.sync_data()?;
        self.rows.insert(row.key.clone(), row);
        Ok(())
    }

    /// The keys of the points made so far.
    pub fn made(&self) -> HashSet<Vec<String>> {
        self.order.iter().map(Point::key).collect()
    }

    /// The points made so far that have a tether flag (those that did not fail), in order.
    pub fn solved(&self) -> Vec<(Point, bool)> {
        self.order
            .iter()
            .filter_map(|p| {
                let flag = self.rows.get(&p.key()).and_then(Row::tether);
                flag.map(|t| (p.clone(), t))
            })
            .collect()
    }

    /// Rewrites `sweep.csv` in the order the points were made (grid, then each refinement
    /// round), so that sweeps run in any order or split write the same file. Rows of points
    /// the spec no longer makes (it was edited between runs) stay, after the others.
    pub fn finish(&self, spec: &SweepSpec) -> anyhow::Result<Vec<&Row>> {
        let made = self.made();
        let mut others: Vec<&Row> = self
            .rows
            .values()
            .filter(|r| !made.contains(&r.key))
            .collect();
        others.sort_by(|a, b| a.key.cmp(&b.key));
        let rows: Vec<&Row> = self
            .order
            .iter()
            .filter_map(|p| self.rows.get(&p.key()))
            .collect();
        write_csv(
            &self.csv,
            &header(spec),
            &[rows.as_slice(), &others].concat(),
        )?;
        Ok(rows)
    }
}

/// Writes `sweep.csv` whole: the header and the rows.
fn write_csv(path: &Path, header: &str, rows: &[&Row]) -> anyhow::Result<()> {
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(&r.line());
        text.push('\n');
    }
    write_atomically(path, |p| std::fs::write(p, &text).map_err(Into::into))
}
