//! The run directory for programs that embed the library (the Python package): the files
//! `ecm-remodel run` writes, written the same way (staged beside the target, each file atomic,
//! checkpoints while solving, renamed into place when whole), with the caller solving and
//! watching for interrupts instead of the command line's signal handlers.
//!
//! ```text
//! let dir = RunDirectory::create(target, &scenario)?;  // checks the target, writes scenario.toml
//! // solve, saving checkpoints with dir.save_checkpoint(..)
//! let path = dir.finish(&scenario, &run)?;               // every output, then into place
//! // or, when the solve failed: dir.abandon(&scenario, &error) keeps the last checkpoint
//! ```

use std::path::{Path, PathBuf};

use scenarios::{Checkpoint, Run, Scenario};

use crate::files;
use crate::output::write_atomically;
use crate::run_dir::RunDir;

/// A run's staging directory, owned by this process until it is finished or abandoned.
pub struct RunDirectory {
    dir: RunDir,
}

impl RunDirectory {
    /// Claims `target` as `ecm-remodel run --out TARGET` does (refusing a directory that holds
    /// anything but an earlier run, or one another process is writing) and writes
    /// `scenario.toml` into its staging directory.
    pub fn create(target: &Path, s: &Scenario) -> anyhow::Result<Self> {
        let dir = RunDir::create(target)?;
        write_atomically(&dir.file(files::SCENARIO_TOML), |p| {
            std::fs::write(p, s.to_toml()).map_err(Into::into)
        })?;
        Ok(Self { dir })
    }

    /// Saves the solve's checkpoint, from which `ecm-remodel run --resume TARGET` continues.
    pub fn save_checkpoint(&self, c: &Checkpoint) -> anyhow::Result<()> {
        self.dir.save_checkpoint(c)
    }

    /// Writes every output of the finished run (fields, pictures, tables, summary.json) and
    /// moves the directory into place; returns its path.
    pub fn finish(self, s: &Scenario, run: &Run) -> anyhow::Result<PathBuf> {
        let quiet = crate::run_setup::RunArgs {
            quiet: true,
            ..Default::default()
        };
        if let Err(e) = crate::run_cmd::write_outputs(&self.dir, s, &quiet, run) {
            self.abandon(s, &e);
            return Err(e);
        }
        self.dir.commit()
    }

    /// Ends a run that failed with `error`. With a checkpoint the staging directory stays,
    /// with a summary.json saying why it stopped, and this returns its path; without one
    /// nothing is left and this returns `None`.
    pub fn abandon(self, s: &Scenario, error: &anyhow::Error) -> Option<PathBuf> {
        if self.dir.has_checkpoint() {
            crate::run_cmd::write_stopped_summary(&self.dir, s, error);
        }
        let staging = self.dir.staging.clone();
        self.dir.abandon().then_some(staging)
    }
}

/// `summary.json` of a finished run of `s`, as JSON text: what a run directory would hold.
pub fn summary_json(s: &Scenario, run: &Run) -> String {
    crate::run_cmd::summary_value(s, run).to_string()
}

/// Whether `e` is bad input (exit code 2 on the command line): a target that cannot be used.
pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.downcast_ref::<crate::input::InputError>().is_some()
}
