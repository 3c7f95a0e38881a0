//! `sweep SPEC.toml`: every point of a parameter study as a full run, one row each in
//! `sweep.csv`; points in parallel (one single-threaded run per worker), resumable (a row is
//! appended and flushed as each point finishes, and a restarted sweep reruns only the points
//! without one), refined by bisection where the tether flag changes, and, built with the `mpi`
//! feature and started under `mpirun`, spread over the ranks (`mpi`). Ends with the map
//! plot and the separatrix (`plot`).

mod context;
#[cfg(feature = "mpi")]
mod mpi;
mod plot;
mod row;
mod runner;
mod store;

use std::path::PathBuf;

use clap::Args;

use crate::input::input_error;

use context::Context;
use runner::{LocalRunner, default_jobs, drive};
use store::Store;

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

/// Runs the sweep: on MPI ranks when started under mpirun (with the `mpi` feature), else on
/// local threads.
pub fn run(a: &SweepArgs) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(result) = mpi::run_if_launched(a) {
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
