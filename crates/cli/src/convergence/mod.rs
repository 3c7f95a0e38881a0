//! `convergence`: a scenario on a ladder of nested uniform refinements, per degree, method and
//! start; writes `convergence.csv`, `convergence.json` and the error plots. With `--adaptive N`
//! also N cycles of adaptive refinement per degree and method, measured against the uniform
//! ladder's best value (`adaptive.csv`, `adaptive.png`).

mod plot;
mod report;

use report::{
    PARTIAL_CSV, Reference, adaptive_csv, adaptive_json, adaptive_report, csv_text, label,
    orders_report, partial_text,
};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use fem::{Degree, Parallelism};
use scenarios::adaptive::{AdaptiveEvent, AdaptiveRun, AdaptiveSpec, Marker, run_adaptive};
use scenarios::convergence::{Ladder, LadderEvent, LadderSpec, Level, LevelStart, run_ladder};
use scenarios::{MethodName, Scenario};

use crate::files;
use crate::input::input_error;
use crate::named::named;
use crate::output::{probe_writable, write_atomically};
use crate::run_setup::{RunArgs, check_budget, scenario_error};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// Each level from the scenario's own initial guess and load steps.
    Cold,
    /// Each level from the coarser level's solution, under the final load.
    Prolonged,
    /// Both, as separate ladders.
    Both,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MarkerArg {
    /// Dörfler marking on the jumps of the displacement gradient across edges.
    GradientJump,
    /// Cells at a phase interface (J across the densified threshold) and one ring around them.
    PhaseInterface,
}

/// The most adaptive cycles one run may ask for.
pub const MAX_ADAPTIVE_CYCLES: usize = 30;

#[derive(Debug, Args)]
pub struct ConvergenceArgs {
    /// Preset name (see `scenarios`) or path to a .toml scenario.
    pub scenario: String,
    /// Levels of the ladder, 2 to 8: level 0 is the scenario's mesh, each next one its
    /// uniform refinement (4 times the cells).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    pub levels: usize,
    /// Degrees to run, comma-separated (default: the scenario's).
    #[arg(long, value_parser = named::<Degree>(), value_delimiter = ',')]
    pub degrees: Vec<Degree>,
    /// Minimisers to run, comma-separated (default: the scenario's).
    #[arg(long, value_parser = named::<MethodName>(), value_delimiter = ',')]
    pub methods: Vec<MethodName>,
    /// Where each level starts.
    #[arg(long, value_enum, default_value = "cold")]
    pub start: StartArg,
    /// Cycles of adaptive refinement to run after the uniform ladders, per degree and method,
    /// up to the cells of the finest uniform level (0: none; at most 30).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub adaptive: usize,
    /// Which cells an adaptive cycle refines.
    #[arg(long, value_enum, default_value = "gradient-jump")]
    pub marker: MarkerArg,
    /// Dörfler's bulk fraction for `--marker gradient-jump`: the marked cells carry this share
    /// of the squared indicator, in (0, 1].
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub marking_fraction: f64,
    /// The most cells an adaptive mesh may have (default: the finest uniform level's).
    #[arg(long, allow_negative_numbers = true)]
    pub adaptive_cells: Option<usize>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The ladders the arguments ask for, checked before any work.
fn specs(s: &Scenario, a: &ConvergenceArgs) -> anyhow::Result<Vec<LadderSpec>> {
    if !(2..=8).contains(&a.levels) {
        return Err(input_error(format!(
            "--levels = {} is out of range: allowed 2 to 8",
            a.levels
        )));
    }
    let ignored = [
        ("--degree", a.run.degree.is_some(), "--degrees"),
        ("--method", a.run.method.is_some(), "--methods"),
        ("--checkpoint-every", a.run.checkpoint_every.is_some(), ""),
        (
            "--checkpoint-seconds",
            a.run.checkpoint_seconds.is_some(),
            "",
        ),
    ];
    if a.adaptive > MAX_ADAPTIVE_CYCLES {
        return Err(input_error(format!(
            "--adaptive = {} is out of range: allowed 0 to {MAX_ADAPTIVE_CYCLES}",
            a.adaptive
        )));
    }
    if !(a.marking_fraction > 0.0 && a.marking_fraction <= 1.0) {
        return Err(input_error(format!(
            "--marking-fraction = {} is out of range: allowed (0, 1]",
            a.marking_fraction
        )));
    }
    if let Some(cells) = a.adaptive_cells {
        if a.adaptive == 0 {
            return Err(input_error(
                "--adaptive-cells needs --adaptive N with N >= 1",
            ));
        }
        if !(100..=50_000_000).contains(&cells) {
            return Err(input_error(format!(
                "--adaptive-cells = {cells} is out of range: allowed 100 to 50000000"
            )));
        }
    }
    if a.adaptive > 0 && s.loading.reverse {
        return Err(input_error(
            "--adaptive needs a loading without reverse: later cycles restart from the final state",
        ));
    }
    if let Some((flag, _, instead)) = ignored.iter().find(|(_, given, _)| *given) {
        return Err(input_error(if instead.is_empty() {
            format!("{flag} does not apply to a convergence ladder")
        } else {
            format!("{flag} does not apply to a convergence ladder: use {instead}")
        }));
    }
    let degrees: Vec<Degree> = if a.degrees.is_empty() {
        vec![s.discretisation.degree]
    } else {
        a.degrees.clone()
    };
    if s.epsilon > 0.0 && degrees.contains(&Degree::P1) {
        return Err(input_error(
            "--degrees p1 with epsilon > 0: the higher-gradient term needs P2",
        ));
    }
    let methods: Vec<MethodName> = if a.methods.is_empty() {
        vec![s.solver.method]
    } else {
        a.methods.clone()
    };
    let starts = match a.start {
        StartArg::Cold => vec![LevelStart::Cold],
        StartArg::Prolonged => vec![LevelStart::Prolonged],
        StartArg::Both => vec![LevelStart::Cold, LevelStart::Prolonged],
    };
    if s.loading.reverse && starts.contains(&LevelStart::Prolonged) {
        return Err(input_error(
            "--start prolonged needs a loading without reverse: the prolonged state is the final one",
        ));
    }
    let mut out = Vec::new();
    for &degree in &degrees {
        for &method in &methods {
            for &start in &starts {
                out.push(LadderSpec {
                    levels: a.levels,
                    degree,
                    method,
                    start,
                });
            }
        }
    }
    // The finest level must fit: its estimate is the scenario's at 2^-(levels-1) the sizes.
    let mut finest = s.clone();
    finest.mesh.scale(0.5f64.powi(a.levels as i32 - 1));
    finest.discretisation.degree = *degrees.iter().max_by_key(|d| d.nodes_per_cell()).unwrap();
    check_budget(&finest, &a.run).map_err(|e| e.context("the finest level of the ladder"))?;
    if let Some(cells) = a.adaptive_cells {
        // The largest adaptive mesh must fit like any run's mesh (at the memory per cell of
        // the highest degree asked for).
        let mut largest = s.clone();
        largest.discretisation.degree = finest.discretisation.degree;
        let (limit, from) = crate::run_setup::cell_limit_for(&largest, &a.run)?;
        if cells > limit {
            return Err(input_error(format!(
                "--adaptive-cells = {cells} is more than {limit} ({from}); lower it or raise --max-cells"
            )));
        }
    }
    Ok(out)
}

pub fn run(a: &ConvergenceArgs) -> anyhow::Result<()> {
    let mut s = crate::run_setup::load(&a.scenario)?;
    crate::run_setup::apply_overrides(&mut s, &a.run)?;
    let specs = specs(&s, a)?;
    let out = a
        .run
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-convergence", s.name)));
    std::fs::create_dir_all(&out)
        .map_err(|e| input_error(format!("cannot create {}: {e}", out.display())))?;
    probe_writable(&out)
        .map_err(|e| input_error(format!("cannot write into {}: {e}", out.display())))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.run.threads.unwrap_or(0))
        .build()?;
    let started = Instant::now();
    let ladders = run_ladders(&s, &specs, &pool, &out, a.run.quiet, started)?;
    let csv = out.join(files::CONVERGENCE_CSV);
    write_atomically(&csv, |tmp| {
        std::fs::write(tmp, csv_text(&ladders)).map_err(anyhow::Error::from)
    })?;
    let _ = std::fs::remove_file(out.join(PARTIAL_CSV));
    let json = out.join(files::CONVERGENCE_JSON);
    write_atomically(&json, |tmp| {
        let text = serde_json::to_string_pretty(&ladders)?;
        std::fs::write(tmp, text).map_err(anyhow::Error::from)
    })?;
    let mut plots = plot::write_plots(&out, &ladders)?;
    for l in &ladders {
        println!("{}", orders_report(l));
    }
    let mut written = vec![csv, json];
    if a.adaptive > 0 {
        let (csv, json, adaptive_plots) =
            run_adaptive_runs(&s, a, &specs, &ladders, &pool, &out, started)?;
        plots.extend(adaptive_plots);
        written.push(csv);
        written.push(json);
    }
    println!(
        "done in {:.1} s: {}{}",
        started.elapsed().as_secs_f64(),
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        plots
            .iter()
            .map(|p| format!(", {}", p.display()))
            .collect::<String>()
    );
    Ok(())
}

/// Runs every ladder of `specs`, writing the levels finished so far as they come
/// ([`PARTIAL_CSV`], so an interrupted ladder keeps them).
fn run_ladders(
    s: &Scenario,
    specs: &[LadderSpec],
    pool: &rayon::ThreadPool,
    out: &Path,
    quiet: bool,
    started: Instant,
) -> anyhow::Result<Vec<Ladder>> {
    // One clock for the ladder's lines and the solves' own.
    let mut solve_progress = crate::run_setup::progress_printer(quiet);
    let mut ladders = Vec::new();
    let partial = out.join(PARTIAL_CSV);
    let mut finished: Vec<Level> = Vec::new();
    for spec in specs {
        let label = label(spec.degree, spec.method, spec.start);
        let ladder = pool
            .install(|| {
                run_ladder(s, spec, Parallelism::Rayon, &mut |e| {
                    if let LadderEvent::LevelFinished(l) = &e {
                        // Levels finished so far survive an interrupted ladder; the errors
                        // come only with the finest level.
                        finished.push((*l).clone());
                        let _ = write_atomically(&partial, |tmp| {
                            std::fs::write(tmp, partial_text(&finished))
                                .map_err(anyhow::Error::from)
                        });
                    }
                    if quiet {
                        return;
                    }
                    let t = started.elapsed().as_secs_f64();
                    let mut err = std::io::stderr().lock();
                    match e {
                        LadderEvent::LevelStarted {
                            level,
                            levels,
                            cells,
                        } => {
                            let _ = writeln!(
                                err,
                                "[{t:7.1}s] {label} level {level}/{}: {cells} cells",
                                levels - 1
                            );
                        }
                        LadderEvent::Solve(e) => solve_progress(e),
                        LadderEvent::LevelFinished(l) => {
                            let _ = writeln!(
                                err,
                                "[{t:7.1}s] {label} level {} done: {} unknowns, {:.2} s, {} evaluations, energy {:.12e}{}",
                                l.level,
                                l.dofs,
                                l.wall_time_s,
                                l.evaluations,
                                l.quantities.energy,
                                if l.converged { "" } else { " (not converged)" }
                            );
                        }
                    }
                })
            })
            .map_err(scenario_error)?;
        ladders.push(ladder);
    }
    Ok(ladders)
}

/// After the uniform ladders: `a.adaptive` cycles of adaptive refinement per degree and
/// method, each measured against its ladder's [`Reference`]; returns the CSV and the JSON it
/// wrote, and its plots (each run's last mesh, then the errors against cost).
fn run_adaptive_runs(
    s: &Scenario,
    a: &ConvergenceArgs,
    specs: &[LadderSpec],
    ladders: &[Ladder],
    pool: &rayon::ThreadPool,
    out: &Path,
    started: Instant,
) -> anyhow::Result<(PathBuf, PathBuf, Vec<PathBuf>)> {
    let mut solve_progress = crate::run_setup::progress_printer(a.run.quiet);
    let colour_range = a.run.colour_range;
    let mut plots = Vec::new();
    let marker = match a.marker {
        MarkerArg::GradientJump => Marker::GradientJump {
            fraction: a.marking_fraction,
        },
        MarkerArg::PhaseInterface => Marker::PhaseInterface,
    };
    let mut runs: Vec<(AdaptiveRun, Reference)> = Vec::new();
    let mut pairs: Vec<(Degree, MethodName)> = Vec::new();
    for spec in specs {
        if !pairs.contains(&(spec.degree, spec.method)) {
            pairs.push((spec.degree, spec.method));
        }
    }
    for (degree, method) in pairs {
        let reference = Reference::of(ladders, degree, method)
            .expect("every degree and method has a uniform ladder");
        let spec = AdaptiveSpec {
            cycles: a.adaptive,
            max_cells: a.adaptive_cells.unwrap_or(reference.max_cells),
            degree,
            method,
            marker,
        };
        let label = format!(
            "{} {} adaptive ({})",
            Degree::name(degree),
            MethodName::name(method),
            marker.name()
        );
        let quiet = a.run.quiet;
        let picture = out.join(format!(
            "adaptive_mesh_{}_{}.png",
            Degree::name(degree),
            MethodName::name(method)
        ));
        let mut run = pool
            .install(|| {
                run_adaptive(s, &spec, Parallelism::Rayon, &mut |e| {
                    if let AdaptiveEvent::CycleSolved(sol) = &e {
                        // Redrawn every cycle: the file shows the last one solved.
                        let (fields, _) = scenarios::cell_fields(sol);
                        let _ = write_atomically(&picture, |tmp| {
                            crate::density_plot::write_density_png(
                                tmp,
                                sol,
                                &fields.density_ratio,
                                true,
                                colour_range,
                            )
                        });
                        return;
                    }
                    if quiet {
                        return;
                    }
                    let t = started.elapsed().as_secs_f64();
                    let mut err = std::io::stderr().lock();
                    match e {
                        AdaptiveEvent::CycleStarted { cycle, cells, .. } => {
                            let _ = writeln!(
                                err,
                                "[{t:7.1}s] {label} cycle {cycle}: {cells} cells"
                            );
                        }
                        AdaptiveEvent::Solve(e) => solve_progress(e),
                        AdaptiveEvent::CycleFinished(c) => {
                            let _ = writeln!(
                                err,
                                "[{t:7.1}s] {label} cycle {} done: {} unknowns, {:.2} s, {} evaluations, energy {:.12e}, {} cells marked{}",
                                c.cycle,
                                c.dofs,
                                c.wall_time_s,
                                c.evaluations,
                                c.quantities.energy,
                                c.marked,
                                if c.converged { "" } else { " (not converged)" }
                            );
                        }
                        AdaptiveEvent::CycleSolved(_) => {}
                    }
                })
            })
            .map_err(scenario_error)?;
        run.measure_against(reference.values);
        print!("{}", adaptive_report(&label, &run, &reference));
        if picture.exists() {
            plots.push(picture);
        }
        runs.push((run, reference));
    }
    let csv = out.join(files::ADAPTIVE_CSV);
    write_atomically(&csv, |tmp| {
        std::fs::write(
            tmp,
            adaptive_csv(&runs, a.marking_fraction, s.solver.gradient_tolerance),
        )
        .map_err(anyhow::Error::from)
    })?;
    let json = out.join(files::ADAPTIVE_JSON);
    write_atomically(&json, |tmp| {
        let text = serde_json::to_string_pretty(&adaptive_json(&runs))?;
        std::fs::write(tmp, text).map_err(anyhow::Error::from)
    })?;
    plots.push(plot::write_adaptive_plot(out, ladders, &runs)?);
    Ok((csv, json, plots))
}
