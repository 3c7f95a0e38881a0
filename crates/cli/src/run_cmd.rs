//! `run`, `tether-pair`, `scenarios`, `scenario show`: solve a scenario and write its outputs.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context;
use fem::Parallelism;
use scenarios::{Checkpointing, Run, Scenario, ScenarioError};
use serde::Serialize;

use crate::files;
use crate::input::{Interrupted, input_error};
use crate::output::write_atomically;
use crate::provenance::Provenance;
use crate::run_dir::RunDir;
use crate::run_setup::{Budget, RunArgs, check_budget, gib, progress_printer, scenario_error};

#[derive(Serialize)]
struct Summary<'a> {
    scenario: &'a str,
    /// `program`, `scenario_sha256`, `created`: as in every HDF5 file's root.
    #[serde(flatten)]
    provenance: &'a Provenance,
    energy: f64,
    energy_parts: fem::EnergyParts,
    /// Iterations of the load steps (each adaptive cycle records its evaluations only).
    iterations: usize,
    /// Evaluations of the whole run: initial guess, load steps and adaptive cycles.
    evaluations: usize,
    /// Hessian–vector products of the load steps (0 for the first-order methods).
    hessian_products: usize,
    wall_time_s: f64,
    /// Where this process's wall time went: mesh, functional, initial guess, preconditioner,
    /// load steps.
    phases: scenarios::Phases,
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
    /// Every pair of particles: present, narrowest width and where, length.
    tether_table: &'a [scenarios::PairTether],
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
    /// Each radial band followed: particle, angle, start, length, the particle it joins.
    radial_band_table: &'a [scenarios::RadialBand],
    ring_coverage: &'a [f64],
    tether_contact: &'a [scenarios::Contact],
    shapes: &'a [scenarios::ParticleShape],
    /// Every load step's leg and contractions, the way the state was reached.
    loading_path: Vec<scenarios::LoadPoint>,
    /// The load steps, on the scenario's own mesh.
    steps: &'a [scenarios::StepRecord],
    /// The adaptive cycles after them (`discretisation.adaptive_cycles`); the fields above
    /// are those of the last.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    adaptive_cycles: &'a [scenarios::adaptive::Cycle],
    /// Why the cycles ended: "cycles" (as many as asked), "cell budget", "nothing to mark" or
    /// "error estimate".
    #[serde(skip_serializing_if = "Option::is_none")]
    adaptive_stopped_by: Option<scenarios::adaptive::AdaptiveStop>,
    /// The error estimated from the cycles (the last cycle's `estimate`).
    #[serde(skip_serializing_if = "Option::is_none")]
    adaptive_estimate: Option<scenarios::cycle_estimate::CycleEstimate>,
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
        ("--adaptive-cycles", a.adaptive_cycles.is_some()),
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
                write_stopped_summary(&dir, &s, &e);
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
                    "the last checkpoint is in {}; continue with `ecm-remodel run --resume {}`",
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
    let mut save = |c: &scenarios::Checkpoint| dir.save_checkpoint(c).map_err(Into::into);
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
    // The solve runs on a thread of the pool, not beside it: a parallel loop started there is
    // shared out directly rather than sent to the pool and waited for, which took a quarter
    // of a P2 run's time (docs/perf/README.md).
    let run: Run = match a.threads {
        Some(1) => solve(Parallelism::Serial),
        threads => rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .context("cannot start the thread pool")?
            .install(|| solve(Parallelism::Rayon)),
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
    let provenance = Provenance::of(s.to_toml());
    let summary = summary(s, run, &provenance);
    fem::io::write_fields_h5(
        &dir.staging,
        files::FIELDS,
        &sol.mesh,
        &sol.space,
        &sol.u,
        fields,
        &provenance.attributes(),
    )?;
    write_atomically(&dir.file(files::DENSITY_PNG), |p| {
        crate::density_plot::write_density_png(
            p,
            sol,
            &fields.density_ratio,
            !run.cycles.is_empty(),
            a.colour_range,
        )
    })?;
    write_atomically(&dir.file(files::HISTORY_CSV), |p| {
        std::fs::write(p, history_csv(&sol.history)).map_err(Into::into)
    })?;
    crate::steps_out::write_step_outputs(dir, sol, run.cycles.len(), &provenance)?;
    let probes_outside = crate::probe_cmd::write_scenario_probes(dir, sol)?;
    write_atomically(&dir.file(files::SUMMARY_JSON), |p| {
        std::fs::write(p, serde_json::to_string_pretty(&summary)? + "\n").map_err(Into::into)
    })?;
    warn_of_shortfalls(s, run, &probes_outside);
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
        if let Some(e) = summary.adaptive_estimate {
            let show = |q: &scenarios::cycle_estimate::QuantityEstimate, percent: bool| {
                let v = if percent {
                    100.0 * q.relative
                } else {
                    q.relative
                };
                let text = if percent {
                    format!("{v:.1} %")
                } else {
                    format!("{v:.1e}")
                };
                if q.bound {
                    format!("at least {text}")
                } else {
                    text
                }
            };
            eprintln!(
                "error estimated from the adaptive cycles ({}): energy {} relative, densified area {}{}",
                if e.converged {
                    "converged"
                } else {
                    "not converged"
                },
                show(&e.energy, false),
                show(&e.densified_area, true),
                e.tether_width
                    .map(|w| format!(", tether width {}", show(&w, true)))
                    .unwrap_or_default()
            );
        }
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

/// `summary.json`'s content for a finished run of `s`.
fn summary<'a>(s: &'a Scenario, run: &'a Run, provenance: &'a Provenance) -> Summary<'a> {
    let (sol, analysis) = (&run.solution, &run.analysis);
    let last = sol.steps.last().expect("at least one step");
    let degree = sol.space.degree.name();
    Summary {
        scenario: &s.name,
        provenance,
        energy: analysis.energy.total,
        energy_parts: analysis.energy,
        iterations: sol.iterations(),
        evaluations: run.evaluations(),
        hessian_products: sol.steps.iter().map(|s| s.hessian_products).sum(),
        wall_time_s: sol.wall_time_s,
        phases: sol.phases,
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
        tether_table: &analysis.tether_table,
        error_estimate: scenarios::error_estimate(s),
        cells: analysis.cells,
        dofs: analysis.dofs,
        degree,
        contraction_percent: last.contraction_percent,
        centres: &analysis.centres,
        centre_displacements: &analysis.centre_displacements,
        centre_distance_change: analysis.centre_distance_change,
        radial_bands: &analysis.radial_bands,
        radial_band_table: &analysis.radial_band_table,
        ring_coverage: &analysis.ring_coverage,
        tether_contact: &analysis.tether_contact,
        shapes: &analysis.shapes,
        loading_path: scenarios::loading_path(s),
        steps: &sol.steps,
        adaptive_cycles: &run.cycles,
        adaptive_stopped_by: run.adaptive_stopped_by,
        adaptive_estimate: run.cycles.last().and_then(|c| c.estimate),
    }
}

/// `summary.json` of a finished run of `s`, as a JSON value (the Python package's summary).
pub(crate) fn summary_value(s: &Scenario, run: &Run) -> serde_json::Value {
    let provenance = Provenance::of(s.to_toml());
    serde_json::to_value(summary(s, run, &provenance)).unwrap_or_default()
}

/// Beside the last good state of a run that stopped, why it stopped and how to continue it.
pub(crate) fn write_stopped_summary(dir: &RunDir, s: &Scenario, e: &anyhow::Error) {
    let stopped = serde_json::json!({
        "scenario": s.name,
        "stopped": format!("{e:#}"),
        "converged": false,
        "checkpoint": crate::run_dir::CHECKPOINT,
        "resume": format!("ecm-remodel run --resume {}", dir.target.display()),
    });
    let _ = write_atomically(&dir.file(files::SUMMARY_JSON), |p| {
        std::fs::write(p, serde_json::to_string_pretty(&stopped)? + "\n").map_err(Into::into)
    });
}

/// `history.csv`: the energy and gradient every 10 iterations of each load step.
fn history_csv(history: &[scenarios::HistoryRow]) -> String {
    let mut text = String::from("step,iteration,evaluations,energy,grad_inf_norm,grad_dual_norm\n");
    for h in history {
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
    text
}

/// The warnings of a written run that is not the whole answer, shown even with `--quiet`: steps
/// or cycles that did not converge, probes outside the matrix, fewer adaptive cycles than
/// asked.
fn warn_of_shortfalls(s: &Scenario, run: &Run, probes_outside: &crate::probe_cmd::ProbesOutside) {
    let sol = &run.solution;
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
    // Ending on the error estimate is the band-following run's aim, not a shortfall.
    let estimated = run.adaptive_stopped_by == Some(scenarios::adaptive::AdaptiveStop::Estimate);
    if asked > 0 && run.cycles.len() < asked && !estimated {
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
}
