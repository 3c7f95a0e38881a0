//! `sweep SPEC.toml`: every point of a parameter study as a full run, one row each in
//! `sweep.csv`; points in parallel (one single-threaded run per worker), resumable (a row is
//! appended and flushed as each point finishes, and a restarted sweep reruns only the points
//! without one), refined by bisection where the tether flag changes, and, built with the `mpi`
//! feature and started under `mpirun`, spread over the ranks (`sweep_mpi`). Ends with the map
//! plot and the separatrix (`sweep_plot`).

use std::collections::{HashMap, HashSet, VecDeque};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;
use fem::Parallelism;
use scenarios::Scenario;
use scenarios::sweep::{Point, PointMeasures, SweepSpec};
use serde::{Deserialize, Serialize};

use crate::files;
use crate::input::input_error;
use crate::output::write_atomically;
use crate::run_cmd::{self, RunArgs, scenario_error};

#[derive(Debug, Args, Clone)]
pub struct SweepArgs {
    /// The sweep spec (TOML): a base scenario, settings, axes or points, refinement.
    pub spec: PathBuf,
    /// Output directory (default: out/sweeps/<name>); a directory holding the same spec's
    /// sweep is resumed.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Points solved at once on this machine (per MPI rank), 1 to 256; default: one per core,
    /// each run single-threaded (with 1, the run uses every core). Under MPI default 1.
    #[arg(long, allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Refuse a point whose mesh is estimated above this many cells.
    #[arg(long, value_name = "CELLS", allow_negative_numbers = true)]
    pub max_cells: Option<usize>,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
}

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
    fn parse(line: &str, fields: usize) -> Option<Row> {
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

/// What every worker needs to turn a point into a row.
pub struct Context {
    pub spec: SweepSpec,
    pub base: Scenario,
    pub out: PathBuf,
    pub max_cells: Option<usize>,
}

impl Context {
    /// Reads and checks the spec and its base, and every initial point's scenario.
    pub fn load(a: &SweepArgs) -> anyhow::Result<Self> {
        let text = spec_text(a)?;
        let spec = SweepSpec::from_toml(&text)
            .map_err(|e| input_error(format!("{}: {}", a.spec.display(), e.chain())))?;
        let dir = a.spec.parent().unwrap_or(Path::new(""));
        let file = dir.join(&spec.base);
        let base = if spec.base.ends_with(".toml") || file.exists() {
            run_cmd::load(&file.to_string_lossy())
        } else {
            run_cmd::load(&spec.base)
        }
        .map_err(|e| {
            input_error(format!(
                "{}: base = {:?}: {e:#}",
                a.spec.display(),
                spec.base
            ))
        })?;
        if let Some(j) = a.jobs.filter(|j| !(1..=256).contains(j)) {
            return Err(input_error(format!(
                "--jobs = {j} is out of range: allowed 1 to 256"
            )));
        }
        let out = a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join("sweeps").join(&spec.name));
        let ctx = Context {
            spec,
            base,
            out,
            max_cells: a.max_cells,
        };
        for p in &ctx.spec.points {
            ctx.check(p)?;
        }
        // A refinement axis must take the values between its grid's (not `loading.steps`):
        // tried on the first midpoint, so that it fails here and not as a row per round.
        if let Some(mid) = ctx.spec.first_midpoint() {
            ctx.check(&mid).map_err(|e| {
                input_error(format!(
                    "refine.axis = \"{}\": its midpoints must be valid values too: {e:#}",
                    ctx.spec.refine.as_ref().map_or("", |r| r.axis.as_str())
                ))
            })?;
        }
        Ok(ctx)
    }

    /// The point's scenario, refused before any work if it is invalid or too large.
    fn check(&self, p: &Point) -> anyhow::Result<Scenario> {
        let s = self
            .spec
            .scenario_at(&self.base, p)
            .map_err(|e| input_error(format!("sweep '{}': {}", self.spec.name, e.chain())))?;
        let args = RunArgs {
            max_cells: self.max_cells,
            ..RunArgs::default()
        };
        run_cmd::check_budget(&s, &args).map_err(|e| {
            input_error(format!(
                "sweep '{}': point {}: {e:#}",
                self.spec.name,
                p.label(&self.spec.fields)
            ))
        })?;
        Ok(s)
    }

    /// Solves one point: single-threaded when others run beside it. A failed solve is a row
    /// with its error, not the end of the sweep.
    pub fn run_point(&self, p: &Point, parallelism: Parallelism) -> Row {
        let start = Instant::now();
        let solve = || -> anyhow::Result<PointMeasures> {
            let s = self.check(p)?;
            let run =
                scenarios::run(&s, parallelism, &mut |_| {}, None, None).map_err(scenario_error)?;
            if self.spec.keep_fields {
                let target = self
                    .out
                    .join("points")
                    .join(dir_name(&p.label(&self.spec.fields)));
                if target.exists() {
                    // Written by a sweep killed before its row: the row decides, so redo it.
                    std::fs::remove_dir_all(&target)?;
                }
                let dir = crate::run_dir::RunDir::create(&target)?;
                let args = RunArgs {
                    quiet: true,
                    ..RunArgs::default()
                };
                std::fs::write(dir.file(files::SCENARIO_TOML), s.to_toml())?;
                run_cmd::write_outputs(&dir, &s, &args, &run)?;
                dir.commit()?;
            }
            Ok(PointMeasures::of(&run))
        };
        // A panic is a bug, but it ends one point, not the sweep: the row says what happened.
        let outcome =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(solve)).unwrap_or_else(|panic| {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                Err(anyhow::anyhow!(
                    "the run panicked (a bug to report): {what}"
                ))
            });
        let wall_time_s = start.elapsed().as_secs_f64();
        match outcome {
            Ok(m) => Row {
                key: p.key(),
                measures: Some(m),
                wall_time_s,
                error: String::new(),
            },
            Err(e) => Row {
                key: p.key(),
                measures: None,
                wall_time_s,
                error: format!("{e:#}"),
            },
        }
    }
}

/// A point's label as a directory name.
fn dir_name(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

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

/// Progress of a batch on stderr: each finished point, with an estimate of the time left.
pub struct Progress {
    start: Instant,
    total: usize,
    done: usize,
    busy_s: f64,
    workers: usize,
    quiet: bool,
    pub what: String,
}

impl Progress {
    pub fn new(total: usize, workers: usize, quiet: bool, what: String) -> Self {
        Self {
            start: Instant::now(),
            total,
            done: 0,
            busy_s: 0.0,
            workers,
            quiet,
            what,
        }
    }

    pub fn finished(&mut self, row: &Row, fields: &[String]) {
        self.done += 1;
        self.busy_s += row.wall_time_s;
        if self.quiet {
            return;
        }
        let result = match &row.measures {
            Some(m) => format!(
                "{}{}, d/r {}",
                if m.tether { "tether" } else { "no tether" },
                m.tether_width
                    .filter(|_| m.tether)
                    .map_or(String::new(), |w| format!(" (width {w:.3})")),
                m.deformed_distance_radii
                    .map_or("-".into(), |d| format!("{d:.2}"))
            ),
            None => format!("FAILED: {}", crate::input::excerpt(&row.error, 200)),
        };
        let left = self.total - self.done;
        let eta =
            self.busy_s / self.done as f64 * left as f64 / self.workers.min(left.max(1)) as f64;
        eprintln!(
            "[{:7.1}s] {} {:>4}/{}: {} -> {result} in {:.1} s; about {} left in this batch",
            self.start.elapsed().as_secs_f64(),
            self.what,
            self.done,
            self.total,
            scenarios::sweep::label(fields, &row.key),
            row.wall_time_s,
            duration(eta)
        );
    }
}

fn duration(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// How the points of a batch get run: by threads here, or over MPI ranks too.
pub trait Runner {
    /// Runs `points`, giving each finished row to `done` as it comes.
    fn run(
        &mut self,
        ctx: &Context,
        points: Vec<Point>,
        done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
    ) -> anyhow::Result<()>;
    /// Workers solving at once, for the estimate of the time left.
    fn workers(&self) -> usize;
    /// After the last batch: tells whoever waits for work that there is none.
    fn close(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// `jobs` threads of this process taking points from one queue.
pub struct LocalRunner {
    pub jobs: usize,
}

pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Runner for LocalRunner {
    fn run(
        &mut self,
        ctx: &Context,
        points: Vec<Point>,
        done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let queue = Mutex::new(points.into_iter().collect::<VecDeque<_>>());
        let parallelism = if self.jobs == 1 {
            Parallelism::Rayon
        } else {
            Parallelism::Serial
        };
        local_workers(ctx, &queue, self.jobs, parallelism, &mut || None, done)
    }

    fn workers(&self) -> usize {
        self.jobs
    }
}

/// Runs `jobs` worker threads on `queue` until it is empty and they are done, handing rows to
/// `done` on this thread; `poll` is called about every 10 ms meanwhile, for work that comes from
/// elsewhere (MPI requests), and returns rows finished there.
pub fn local_workers(
    ctx: &Context,
    queue: &Mutex<VecDeque<Point>>,
    jobs: usize,
    parallelism: Parallelism,
    poll: &mut dyn FnMut() -> Option<anyhow::Result<Vec<Row>>>,
    done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let (tx, rx) = std::sync::mpsc::channel::<Row>();
    std::thread::scope(|scope| -> anyhow::Result<()> {
        for _ in 0..jobs {
            let tx = tx.clone();
            scope.spawn(move || {
                loop {
                    let next = queue.lock().expect("queue").pop_front();
                    let Some(p) = next else { break };
                    if tx.send(ctx.run_point(&p, parallelism)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // On an error (sweep.csv cannot be written, say) no new point starts: the workers
        // finish the ones they hold and the error is returned.
        let stop = |e: anyhow::Error| {
            queue.lock().expect("queue").clear();
            Err(e)
        };
        let result = (|| -> anyhow::Result<()> {
            loop {
                let local_over = match rx.recv_timeout(std::time::Duration::from_millis(10)) {
                    Ok(row) => {
                        done(row)?;
                        false
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => false,
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => true,
                };
                match poll() {
                    Some(rows) => {
                        for r in rows? {
                            done(r)?;
                        }
                    }
                    // Local work is over and none is out elsewhere.
                    None if local_over => return Ok(()),
                    None => {}
                }
                if local_over {
                    // Remote work in flight: wait for it without spinning.
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
            }
        })();
        result.or_else(stop)
    })
}

pub fn run(a: &SweepArgs) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(result) = crate::sweep_mpi::run_if_launched(a) {
        return result;
    }
    #[cfg(not(feature = "mpi"))]
    if launched_ranks() > 1 {
        // Each rank would run the whole sweep into the same directory.
        return Err(input_error(format!(
            "started under mpirun with {} ranks, but this cli was built without MPI: build it with `cargo build --release -p cli --features mpi` (after `bash scripts/install-deps.sh --mpi`), or run without mpirun",
            launched_ranks()
        )));
    }
    let ctx = Context::load(a)?;
    let store = Store::open(&ctx, &spec_text(a)?, a.quiet)?;
    let jobs = a.jobs.unwrap_or_else(default_jobs);
    let mut runner = LocalRunner { jobs };
    drive(a, &ctx, store, &mut runner)
}

/// The number of ranks an MPI launcher (Open MPI's or a PMI one) says it started; 1 without
/// one.
pub(crate) fn launched_ranks() -> usize {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
        .unwrap_or(1)
}

/// The spec as read (the copy in the sweep's directory must match it to resume).
pub fn spec_text(a: &SweepArgs) -> anyhow::Result<String> {
    crate::input::read_limited(&a.spec, crate::input::MAX_SCENARIO_BYTES)
        .map_err(|e| input_error(format!("cannot read sweep spec {}: {e}", a.spec.display())))
}

/// The batches of a sweep: its points, then each refinement round's midpoints; rows to the
/// store as they finish; the map, separatrix and summary at the end.
pub fn drive(
    a: &SweepArgs,
    ctx: &Context,
    mut store: Store,
    runner: &mut dyn Runner,
) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut batch = ctx.spec.points.clone();
    let rounds = ctx.spec.refine.as_ref().map_or(0, |r| r.rounds);
    let mut ran = 0usize;
    let mut busy = 0.0f64;
    for round in 0..=rounds {
        if round > 0 {
            // A midpoint made before that failed stays failed: not made again.
            let made = store.made();
            batch = ctx.spec.bisect(&store.solved());
            batch.retain(|p| !made.contains(&p.key()));
            if batch.is_empty() {
                break;
            }
        }
        store.order.extend(batch.iter().cloned());
        let todo: Vec<Point> = batch
            .iter()
            .filter(|p| !store.rows.contains_key(&p.key()))
            .cloned()
            .collect();
        let what = if round == 0 {
            "point".to_string()
        } else {
            format!("refinement {round}/{rounds}, point")
        };
        if !a.quiet && todo.len() < batch.len() {
            eprintln!(
                "{}: {} of {} points already in sweep.csv",
                if round == 0 {
                    "grid".into()
                } else {
                    format!("refinement round {round}")
                },
                batch.len() - todo.len(),
                batch.len()
            );
        }
        let mut progress = Progress::new(todo.len(), runner.workers(), a.quiet, what);
        runner.run(ctx, todo, &mut |row| {
            progress.finished(&row, &ctx.spec.fields);
            ran += 1;
            busy += row.wall_time_s;
            store.add(row)
        })?;
    }
    runner.close()?;
    let rows = store.finish(&ctx.spec)?;
    let elapsed = start.elapsed().as_secs_f64();
    crate::sweep_plot::finish(ctx, &rows, &store, a.quiet)?;
    let failed = rows.iter().filter(|r| r.measures.is_none()).count();
    if !a.quiet {
        let rate = if ran > 0 {
            format!(
                "; {ran} points run in {}: {:.2} points per minute, {:.1} s per point",
                duration(elapsed),
                60.0 * ran as f64 / elapsed,
                busy / ran as f64
            )
        } else {
            String::new()
        };
        eprintln!(
            "sweep {}: {} points, {failed} failed{rate}",
            ctx.spec.name,
            rows.len()
        );
    }
    println!("{}", ctx.out.join(files::SWEEP_CSV).display());
    if failed > 0 {
        eprintln!(
            "warning: {failed} points failed; their rows in sweep.csv say why (they are rerun when the sweep is started again only if their rows are deleted)"
        );
    }
    Ok(())
}
