//! What every worker needs to turn a point into a row, and the run of one point.

use std::path::{Path, PathBuf};
use std::time::Instant;

use fem::Parallelism;
use scenarios::Scenario;
use scenarios::sweep::{Point, PointMeasures, SweepSpec};

use crate::files;
use crate::input::input_error;
use crate::run_cmd;
use crate::run_setup::{self, RunArgs, scenario_error};

use super::row::Row;
use super::{SweepArgs, spec_text};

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
            run_setup::load(&file.to_string_lossy())
        } else {
            run_setup::load(&spec.base)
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
        run_setup::check_budget(&s, &args).map_err(|e| {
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
