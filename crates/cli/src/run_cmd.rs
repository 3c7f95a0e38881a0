//! `run`, `tether-pair`, `scenarios`, `scenario show`: solve a scenario and write its outputs.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, ValueEnum};
use fem::Parallelism;
use scenarios::{Checkpointing, Event, Run, RunEstimate, Scenario, ScenarioError, preset};
use serde::Serialize;

use crate::energy_cmd::PresetArg;
use crate::files;
use crate::input::{Interrupted, input_error};
use crate::output::write_atomically;
use crate::run_dir::RunDir;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DegreeArg {
    P1,
    P2,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    PrCg,
    HzCg,
    Lbfgs,
    TrustRegion,
}

impl DegreeArg {
    pub fn degree(self) -> fem::Degree {
        match self {
            DegreeArg::P1 => fem::Degree::P1,
            DegreeArg::P2 => fem::Degree::P2,
        }
    }
}

impl MethodArg {
    pub fn method(self) -> scenarios::MethodName {
        match self {
            MethodArg::PrCg => scenarios::MethodName::PrCg,
            MethodArg::HzCg => scenarios::MethodName::HzCg,
            MethodArg::Lbfgs => scenarios::MethodName::Lbfgs,
            MethodArg::TrustRegion => scenarios::MethodName::TrustRegion,
        }
    }
}

/// Overrides of the common knobs of a scenario.
#[derive(Debug, Args, Clone, Default)]
pub struct RunArgs {
    /// Output directory (default: out/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Multiply every mesh size by this factor (< 1 is finer), 0.05 to 20.
    #[arg(long, value_name = "FACTOR", allow_negative_numbers = true)]
    pub mesh_scale: Option<f64>,
    #[arg(long, value_enum)]
    pub degree: Option<DegreeArg>,
    /// Material preset (Table S1).
    #[arg(long, value_enum)]
    pub energy: Option<PresetArg>,
    /// Contraction of every particle in percent of its radius, −99 to 99 (negative expands).
    #[arg(long, value_name = "PERCENT", allow_hyphen_values = true)]
    pub contraction: Option<f64>,
    /// Quasi-static load steps, 1 to 1000.
    #[arg(long, allow_negative_numbers = true)]
    pub steps: Option<usize>,
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Stop each step when max |∂Π/∂x| is below this (> 0).
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Worker threads for assembly (default: all cores), 1 to 256.
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Refuse a run whose mesh is estimated above this many cells (default: what 80 % of the
    /// available memory holds).
    #[arg(long, value_name = "CELLS", allow_negative_numbers = true)]
    pub max_cells: Option<usize>,
    /// Save a checkpoint every this many iterations (default: by time only).
    #[arg(long, value_name = "ITERATIONS", allow_negative_numbers = true)]
    pub checkpoint_every: Option<usize>,
    /// Save a checkpoint when this many seconds have passed since the last, 1 to 86400
    /// (default 60); checkpoints are also saved at every load step and on SIGINT/SIGTERM.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub checkpoint_seconds: Option<f64>,
    /// No progress display on stderr.
    #[arg(long)]
    pub quiet: bool,
}

pub fn apply_overrides(s: &mut Scenario, a: &RunArgs) -> anyhow::Result<()> {
    // The sizes as written, before a scale factor changes the numbers the user would see.
    s.validate_mesh_sizes().map_err(scenario_error)?;
    if let Some(f) = a.mesh_scale {
        if !(f.is_finite() && (0.05..=20.0).contains(&f)) {
            return Err(input_error(format!(
                "--mesh-scale = {} is out of range: allowed 0.05 to 20",
                energy::number(f)
            )));
        }
        s.mesh.scale(f);
    }
    if let Some(d) = a.degree {
        s.discretisation.degree = d.degree();
    }
    if let Some(e) = a.energy {
        s.material = scenarios::Material::of(e.preset());
    }
    if let Some(p) = a.contraction {
        if !(p.is_finite() && (-99.0..=99.0).contains(&p)) {
            return Err(input_error(format!(
                "--contraction = {} is out of range: allowed -99 to 99 (percent)",
                energy::number(p)
            )));
        }
        s.set_contraction_percent(p);
    }
    if let Some(n) = a.steps {
        s.loading.steps = n;
    }
    if let Some(m) = a.method {
        s.solver.method = m.method();
    }
    if let Some(t) = a.tolerance {
        s.solver.gradient_tolerance = t;
    }
    if let Some(t) = a.threads {
        if t == 0 || t > 256 {
            return Err(input_error(format!(
                "--threads = {t} is out of range: allowed 1 to 256"
            )));
        }
    }
    s.validate().map_err(scenario_error)?;
    Ok(())
}

pub fn scenario_error(e: ScenarioError) -> anyhow::Error {
    if e.is_input() {
        input_error(e.chain())
    } else {
        anyhow::Error::from(e)
    }
}

/// Loads a preset name or a TOML file.
pub fn load(name_or_file: &str) -> anyhow::Result<Scenario> {
    let path = Path::new(name_or_file);
    if name_or_file.ends_with(".toml") || path.exists() {
        let text =
            crate::input::read_limited(path, crate::input::MAX_SCENARIO_BYTES).map_err(|e| {
                input_error(format!("cannot read scenario file {}: {e}", path.display()))
            })?;
        Scenario::parse_toml(&text).map_err(|e| input_error(format!("{}: {e}", path.display())))
    } else {
        preset(name_or_file).map_err(scenario_error)
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    scenario: &'a str,
    energy: f64,
    energy_parts: fem::EnergyParts,
    /// Iterations of the load steps (each adaptive cycle records its evaluations only).
    iterations: usize,
    /// Evaluations of the whole run: initial guess, load steps and adaptive cycles.
    evaluations: usize,
    wall_time_s: f64,
    grad_inf_norm: f64,
    #[serde(serialize_with = "scenarios::termination_name::serialize")]
    termination: scenarios::TerminationReason,
    converged: bool,
    min_j: f64,
    max_density_ratio: f64,
    densified_below_j: f64,
    densified_area_fraction: f64,
    tether: bool,
    tethers: &'a [[usize; 2]],
    tether_width: Option<f64>,
    /// The preset's measured discretisation error; null for an edited scenario.
    error_estimate: Option<scenarios::ErrorEstimate>,
    cells: usize,
    dofs: usize,
    degree: &'a str,
    contraction_percent: f64,
    centres: &'a [[f64; 2]],
    centre_displacements: &'a [[f64; 2]],
    centre_distance_change: Option<f64>,
    radial_bands: &'a [usize],
    ring_coverage: &'a [f64],
    tether_contact: &'a [scenarios::Contact],
    shapes: &'a [scenarios::ParticleShape],
    /// The load steps, on the scenario's own mesh.
    steps: &'a [scenarios::StepRecord],
    /// The adaptive cycles after them (`discretisation.adaptive_cycles`); the fields above
    /// are those of the last.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    adaptive_cycles: &'a [scenarios::adaptive::Cycle],
    /// Why the cycles ended: "cycles" (as many as asked), "cell budget" or "nothing to mark".
    #[serde(skip_serializing_if = "Option::is_none")]
    adaptive_stopped_by: Option<scenarios::adaptive::AdaptiveStop>,
}

pub(crate) fn progress_printer(quiet: bool) -> impl FnMut(Event) {
    let start = Instant::now();
    move |e: Event| {
        if quiet {
            return;
        }
        let t = start.elapsed().as_secs_f64();
        let mut err = std::io::stderr().lock();
        let _ = match e {
            Event::Meshed {
                cells,
                vertices,
                unknowns,
                min_angle_deg,
            } => writeln!(
                err,
                "[{t:7.1}s] mesh: {cells} triangles, {vertices} vertices, min angle {min_angle_deg:.1}°; {unknowns} unknowns"
            ),
            Event::InitialGuess {
                iterations,
                evaluations,
            } => writeln!(
                err,
                "[{t:7.1}s] initial guess (polyconvex, contraction imposed): {iterations} iterations, {evaluations} evaluations"
            ),
            Event::StepStarted {
                step,
                steps,
                contraction_percent,
            } => {
                writeln!(
                    err,
                    "[{t:7.1}s] load step {step}/{steps}: contraction {contraction_percent:.1} %"
                )
            }
            Event::Iteration { step, state } if state.iteration % 100 == 0 => writeln!(
                err,
                "[{t:7.1}s]   step {step} iteration {:6}  evaluations {:6}  energy {:.10e}  max|grad| {:.2e}",
                state.iteration, state.evaluations, state.value, state.grad_inf_norm
            ),
            Event::Iteration { .. } => Ok(()),
            Event::Refined {
                cycle,
                cycles,
                cells,
            } => writeln!(
                err,
                "[{t:7.1}s] adaptive refinement {cycle}/{cycles}: {cells} triangles (the cells carrying the largest gradient jumps bisected)"
            ),
            Event::StepFinished { step, record } => writeln!(
                err,
                "[{t:7.1}s] step {step} done: energy {:.10e}, {} iterations, {} evaluations, max|grad| {:.2e} ({})",
                record.energy,
                record.iterations,
                record.evaluations,
                record.grad_inf_norm,
                record.termination
            ),
        };
    }
}

/// Available memory in bytes (Linux `/proc/meminfo`).
fn available_memory() -> Option<f64> {
    std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map(|kb| kb * 1024.0)
    })
}

/// The most cells the machine can hold: 80 % of the available memory over the run's bytes
/// per cell (2·10⁶ cells where the memory cannot be read).
fn default_max_cells(estimate: &RunEstimate, available: Option<f64>) -> usize {
    match available {
        Some(bytes) if estimate.cells > 0 => {
            let per_cell = estimate.memory_bytes as f64 / estimate.cells as f64;
            (0.8 * bytes / per_cell) as usize
        }
        _ => 2_000_000,
    }
}

fn gib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 30) as f64
}

/// The size of a run the budget allowed.
pub(crate) struct Budget {
    estimate: RunEstimate,
    /// Over 10⁶ cells or a quarter of the available memory: worth a warning.
    large: bool,
}

/// Refuses a run above the cell limit, before meshing.
pub(crate) fn check_budget(s: &Scenario, a: &RunArgs) -> anyhow::Result<Budget> {
    let e = scenarios::estimate(s).map_err(scenario_error)?;
    let available = available_memory();
    let (limit, from) = cell_limit(&e, a, available);
    if e.cells > limit {
        return Err(input_error(format!(
            "the mesh would have about {} cells ({} unknowns, about {:.1} GiB): more than {limit} ({from}); coarsen it (--mesh-scale > 1, larger mesh sizes) or raise --max-cells",
            e.cells,
            e.unknowns,
            gib(e.memory_bytes)
        )));
    }
    let adaptive = s.discretisation.adaptive_max_cells;
    if s.discretisation.adaptive_cycles > 0 && adaptive > limit {
        return Err(input_error(format!(
            "discretisation.adaptive_max_cells = {adaptive} is more than {limit} ({from}): the adaptive meshes may grow to it; lower it or raise --max-cells"
        )));
    }
    Ok(Budget {
        estimate: e,
        large: e.cells > 1_000_000 || available.is_some_and(|m| e.memory_bytes as f64 > 0.25 * m),
    })
}

/// The most cells a run of `s` may have, and where that limit comes from: `--max-cells`, or what
/// 80 % of the available memory holds at the estimate's memory per cell.
pub(crate) fn cell_limit(
    e: &scenarios::RunEstimate,
    a: &RunArgs,
    available: Option<f64>,
) -> (usize, &'static str) {
    match a.max_cells {
        Some(n) => (n, "--max-cells"),
        None => (
            default_max_cells(e, available),
            "the default from 80 % of the available memory",
        ),
    }
}

/// The cell limit of [`cell_limit`] for a mesh of `s`'s kind (degree, ε).
pub(crate) fn cell_limit_for(s: &Scenario, a: &RunArgs) -> anyhow::Result<(usize, &'static str)> {
    let e = scenarios::estimate(s).map_err(scenario_error)?;
    Ok(cell_limit(&e, a, available_memory()))
}

/// When to checkpoint: every this many iterations (0: not by count), and by time.
type CheckpointOptions = (usize, Option<Duration>);

/// Checks the checkpoint options.
fn checkpointing_options(a: &RunArgs) -> anyhow::Result<CheckpointOptions> {
    let seconds = a.checkpoint_seconds.unwrap_or(60.0);
    if !(seconds.is_finite() && (1.0..=86_400.0).contains(&seconds)) {
        return Err(input_error(format!(
            "--checkpoint-seconds = {} is out of range: allowed 1 to 86400",
            energy::number(seconds)
        )));
    }
    Ok((
        a.checkpoint_every.unwrap_or(0),
        Some(Duration::from_secs_f64(seconds)),
    ))
}

/// The options `--resume` cannot take: the run continues its own scenario.
pub fn reject_overrides_on_resume(a: &RunArgs) -> anyhow::Result<()> {
    let given = [
        ("--out", a.out.is_some()),
        ("--mesh-scale", a.mesh_scale.is_some()),
        ("--degree", a.degree.is_some()),
        ("--energy", a.energy.is_some()),
        ("--contraction", a.contraction.is_some()),
        ("--steps", a.steps.is_some()),
        ("--method", a.method.is_some()),
        ("--tolerance", a.tolerance.is_some()),
    ];
    if let Some((name, _)) = given.iter().find(|(_, g)| *g) {
        return Err(input_error(format!(
            "{name} cannot be combined with --resume: a resumed run continues with the scenario it was started with"
        )));
    }
    Ok(())
}

/// Raised by SIGINT or SIGTERM; a second signal ends the process at once.
fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&flag))
            .context("cannot install the signal handler")?;
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .context("cannot install the signal handler")?;
    }
    Ok(flag)
}

/// Answers the first SIGINT/SIGTERM at once: with a checkpoint to save, it says the solve
/// stops at its next iteration (which saves and exits); before the first checkpoint (meshing,
/// the initial guess, factoring) there is nothing to keep, so the staging directory goes and
/// the process ends.
fn watch_for_interrupts(stop: &Arc<AtomicBool>, dir: &RunDir) {
    let stop = Arc::clone(stop);
    let run = dir.unfinished();
    std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
        if !run.has_checkpoint() {
            // A solve inside its iterations saves within one iteration: give it that long.
            std::thread::sleep(Duration::from_secs(1));
        }
        if run.has_checkpoint() {
            eprintln!(
                "interrupt: saving a checkpoint at the next iteration (interrupt again to stop at once)"
            );
        } else {
            run.remove();
            eprintln!("error: interrupted before the first checkpoint; nothing was written");
            std::process::exit(130);
        }
    });
}

/// Solves `s` into `--out` (default out/<scenario name>): checks the budget and the output
/// directory before any work, then [`run_in`].
pub fn run_scenario(s: Scenario, a: &RunArgs) -> anyhow::Result<PathBuf> {
    let options = checkpointing_options(a)?;
    let budget = check_budget(&s, a)?;
    let target = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&s.name));
    let dir = RunDir::create(&target)?;
    run_in(dir, s, a, None, options, budget)
}

/// Continues the unfinished run in `dir` from its checkpoint.
pub fn resume_run(dir: &Path, a: &RunArgs) -> anyhow::Result<PathBuf> {
    reject_overrides_on_resume(a)?;
    let options = checkpointing_options(a)?;
    let (run_dir, checkpoint) = RunDir::resume(dir)?;
    let s = Scenario::from_toml(&checkpoint.scenario).map_err(|e| {
        input_error(format!(
            "--resume {}: the checkpoint's scenario: {}",
            dir.display(),
            e.chain()
        ))
    })?;
    checkpoint
        .check(scenarios::load_path(&s).len())
        .map_err(|e| input_error(format!("--resume {}: {}", dir.display(), e.chain())))?;
    // The scenario the run was started with: an edit of either file would mix two runs.
    let started = std::fs::read_to_string(run_dir.file(files::SCENARIO_TOML))
        .ok()
        .and_then(|t| Scenario::parse_toml(&t).ok());
    if started.as_ref() != Some(&s) {
        return Err(input_error(format!(
            "--resume {}: the checkpoint's scenario differs from {}, the one the run started with: the files were edited, so they cannot be continued as one run",
            dir.display(),
            run_dir.file(files::SCENARIO_TOML).display()
        )));
    }
    let budget = check_budget(&s, a)?;
    if !a.quiet {
        eprintln!(
            "resuming {} at load step {} iteration {} (checkpoint after {:.1} s of run time)",
            s.name, checkpoint.step, checkpoint.iterations_in_step, checkpoint.wall_time_s
        );
    }
    run_in(run_dir, s, a, Some(checkpoint), options, budget)
}

/// Solves `s` in the staging directory `dir`, checkpointing there, and moves the finished
/// run into place. On failure the staging directory goes, unless it holds a checkpoint.
fn run_in(
    dir: RunDir,
    s: Scenario,
    a: &RunArgs,
    resume: Option<scenarios::Checkpoint>,
    options: CheckpointOptions,
    budget: Budget,
) -> anyhow::Result<PathBuf> {
    match solve_and_write(&dir, &s, a, resume, options, budget) {
        Ok(()) => {
            let out = dir.commit()?;
            println!("{}", out.join(files::SUMMARY_JSON).display());
            Ok(out)
        }
        Err(e) => {
            let target = dir.target.clone();
            let staging = dir.staging.clone();
            let interrupted = matches!(
                e.downcast_ref::<ScenarioError>(),
                Some(ScenarioError::Interrupted { .. } | ScenarioError::InterruptedInCycle { .. })
            );
            // Bad input (a checkpoint that does not fit): resuming again would fail the same way.
            let input = e.downcast_ref::<crate::input::InputError>().is_some();
            if dir.has_checkpoint() && !input {
                // Beside the last good state, why the run stopped.
                let stopped = serde_json::json!({
                    "scenario": s.name,
                    "stopped": format!("{e:#}"),
                    "converged": false,
                    "checkpoint": crate::run_dir::CHECKPOINT,
                    "resume": format!("cli run --resume {}", target.display()),
                });
                let _ = write_atomically(&dir.file(files::SUMMARY_JSON), |p| {
                    std::fs::write(p, serde_json::to_string_pretty(&stopped)? + "\n")
                        .map_err(Into::into)
                });
            }
            let kept = dir.abandon();
            if kept && input {
                return Err(e.context(format!(
                    "the checkpoint in {} was left as it was",
                    staging.display()
                )));
            }
            if kept {
                let how = format!(
                    "the last checkpoint is in {}; continue with `cli run --resume {}`",
                    staging.display(),
                    target.display()
                );
                if interrupted {
                    return Err(anyhow::Error::new(Interrupted(format!("{e:#}; {how}"))));
                }
                return Err(e.context(how));
            }
            if interrupted {
                return Err(anyhow::Error::new(Interrupted(format!(
                    "{e:#}; nothing was written"
                ))));
            }
            Err(e)
        }
    }
}

fn solve_and_write(
    dir: &RunDir,
    s: &Scenario,
    a: &RunArgs,
    resume: Option<scenarios::Checkpoint>,
    (every_iterations, every): CheckpointOptions,
    Budget { estimate, large }: Budget,
) -> anyhow::Result<()> {
    if large {
        // Shown even with --quiet: a run this size takes long enough to want to know.
        eprintln!(
            "warning: a large run: about {} cells, {} unknowns, {:.2} GiB; expect it to take a long time (checkpoints every {} s, Ctrl-C saves one)",
            estimate.cells,
            estimate.unknowns,
            gib(estimate.memory_bytes),
            every.map_or(0, |d| d.as_secs())
        );
    } else if !a.quiet {
        eprintln!(
            "estimate: about {} cells, {} unknowns, {:.2} GiB",
            estimate.cells,
            estimate.unknowns,
            gib(estimate.memory_bytes)
        );
    }
    if resume.is_none() {
        // A resumed run keeps the file it was started with (its checkpoint was checked
        // against it).
        write_atomically(&dir.file(files::SCENARIO_TOML), |p| {
            std::fs::write(p, s.to_toml()).map_err(Into::into)
        })?;
    }
    let stop = stop_flag()?;
    watch_for_interrupts(&stop, dir);
    let mut save = |c: &scenarios::Checkpoint| dir.save_checkpoint(c).map_err(|e| format!("{e:#}"));
    let mut checkpointing = Checkpointing {
        every_iterations,
        every,
        save: &mut save,
        stop: Some(&stop),
    };
    let mut printer = progress_printer(a.quiet);
    let mut solve = |parallelism| {
        scenarios::run(
            s,
            parallelism,
            &mut printer,
            resume.clone(),
            Some(&mut checkpointing),
        )
    };
    let run: Run = match a.threads {
        Some(1) => solve(Parallelism::Serial),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the thread pool")?
            .install(|| solve(Parallelism::Rayon)),
        None => solve(Parallelism::Rayon),
    }
    .map_err(scenario_error)?;
    write_outputs(dir, s, a, &run)?;
    if stop.load(Ordering::Relaxed) {
        // The solve was done: finishing the files took less than saving a checkpoint would.
        eprintln!("interrupt received while writing the outputs: they were finished first");
    }
    Ok(())
}

/// Writes every output of a finished run into the staging directory.
pub(crate) fn write_outputs(
    dir: &RunDir,
    s: &Scenario,
    a: &RunArgs,
    run: &Run,
) -> anyhow::Result<()> {
    let (sol, fields, analysis) = (&run.solution, &run.fields, &run.analysis);
    let last = sol.steps.last().expect("at least one step");
    let degree = sol.space.degree.name();
    let summary = Summary {
        scenario: &s.name,
        energy: analysis.energy.total,
        energy_parts: analysis.energy,
        iterations: sol.iterations(),
        evaluations: run.evaluations(),
        wall_time_s: sol.wall_time_s,
        grad_inf_norm: run
            .cycles
            .last()
            .map_or(last.grad_inf_norm, |c| c.grad_inf_norm),
        termination: run
            .cycles
            .last()
            .map_or(last.termination, |c| c.termination),
        converged: run.converged(),
        min_j: analysis.min_j,
        max_density_ratio: analysis.max_density_ratio,
        densified_below_j: analysis.densified_below_j,
        densified_area_fraction: analysis.densified_area_fraction,
        tether: analysis.tether,
        tethers: &analysis.tethers,
        tether_width: analysis.tether_width,
        error_estimate: scenarios::error_estimate(s),
        cells: analysis.cells,
        dofs: analysis.dofs,
        degree,
        contraction_percent: last.contraction_percent,
        centres: &analysis.centres,
        centre_displacements: &analysis.centre_displacements,
        centre_distance_change: analysis.centre_distance_change,
        radial_bands: &analysis.radial_bands,
        ring_coverage: &analysis.ring_coverage,
        tether_contact: &analysis.tether_contact,
        shapes: &analysis.shapes,
        steps: &sol.steps,
        adaptive_cycles: &run.cycles,
        adaptive_stopped_by: run.adaptive_stopped_by,
    };
    fem::io::write_fields(
        &dir.staging,
        files::FIELDS,
        &sol.mesh,
        &sol.space,
        &sol.u,
        fields,
    )?;
    write_atomically(&dir.file(files::DENSITY_PNG), |p| {
        crate::density_plot::write_density_png(
            p,
            sol,
            &fields.density_ratio,
            !run.cycles.is_empty(),
        )
    })?;
    write_atomically(&dir.file(files::HISTORY_CSV), |p| {
        let mut text =
            String::from("step,iteration,evaluations,energy,grad_inf_norm,grad_dual_norm\n");
        for h in &sol.history {
            // An empty field where the method has no preconditioned gradient.
            let dual = h
                .grad_dual_norm
                .map(|v| format!("{v:.6e}"))
                .unwrap_or_default();
            text.push_str(&format!(
                "{},{},{},{:.16e},{:.6e},{dual}\n",
                h.step, h.iteration, h.evaluations, h.energy, h.grad_inf_norm
            ));
        }
        std::fs::write(p, text).map_err(Into::into)
    })?;
    crate::steps_out::write_step_outputs(dir, sol)?;
    let probes_outside = crate::probe_cmd::write_scenario_probes(dir, sol)?;
    write_atomically(&dir.file(files::SUMMARY_JSON), |p| {
        std::fs::write(p, serde_json::to_string_pretty(&summary)? + "\n").map_err(Into::into)
    })?;
    for r in sol.steps.iter().filter(|r| !r.converged) {
        // Shown even with --quiet: the results are written, but they are not a minimiser.
        eprintln!(
            "warning: load step {} stopped by '{}' at max|grad| {:.2e} (tolerance {:.1e}); summary.json has converged = false",
            r.step, r.termination, r.grad_inf_norm, s.solver.gradient_tolerance
        );
    }
    if probes_outside.lines > 0 {
        eprintln!(
            "warning: {} of the scenario's probe lines lie wholly outside the matrix (in a particle or beyond the boundary): their profile_N.csv rows all have inside = 0",
            probes_outside.lines
        );
    }
    if probes_outside.points > 0 {
        eprintln!(
            "warning: {} of the scenario's probe points lie outside the matrix (in a particle or beyond the boundary): their points.csv rows have inside = 0",
            probes_outside.points
        );
    }
    let asked = s.discretisation.adaptive_cycles;
    if asked > 0 && run.cycles.len() < asked {
        eprintln!(
            "warning: adaptive refinement ran {} of {asked} cycles, stopped by '{}' (discretisation.adaptive_max_cells = {})",
            run.cycles.len(),
            run.adaptive_stopped_by.map_or("", |r| r.name()),
            s.discretisation.adaptive_max_cells
        );
    }
    for c in run.cycles.iter().filter(|c| !c.converged) {
        eprintln!(
            "warning: adaptive cycle {} stopped by '{}' at max|grad| {:.2e} (tolerance {:.1e}); summary.json has converged = false",
            c.cycle, c.termination, c.grad_inf_norm, s.solver.gradient_tolerance
        );
    }
    if !a.quiet {
        eprintln!(
            "done in {:.1} s: energy {:.8e}, tether {}, densified area {:.2} %, max ρ/ρ0 {:.2}; outputs in {}",
            sol.wall_time_s,
            analysis.energy.total,
            if analysis.tether { "yes" } else { "no" },
            100.0 * analysis.densified_area_fraction,
            analysis.max_density_ratio,
            dir.target.display()
        );
        if let Some(e) = summary.error_estimate {
            eprintln!(
                "{} (summary.json error_estimate): energy {:.1e} relative, densified area {:.1} %, tether width {:.2}",
                if e.converged {
                    "estimated discretisation error"
                } else {
                    "discretisation error at least (the refinement ladder had not converged)"
                },
                e.energy_relative,
                100.0 * e.densified_area_relative,
                e.tether_width
            );
        }
    }
    Ok(())
}
