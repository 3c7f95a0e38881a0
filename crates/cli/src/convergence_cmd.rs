//! `convergence`: a scenario on a ladder of nested uniform refinements, per degree, method and
//! start; writes `convergence.csv`, `convergence.json` and the error plots.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use fem::{Degree, Parallelism};
use scenarios::convergence::{
    Ladder, LadderEvent, LadderSpec, Level, LevelStart, QUANTITY_NAMES, run_ladder,
};
use scenarios::{MethodName, Scenario};

use crate::input::input_error;
use crate::output::{probe_writable, write_atomically};
use crate::run_cmd::{DegreeArg, MethodArg, RunArgs, check_budget, scenario_error};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// Each level from the scenario's own initial guess and load steps.
    Cold,
    /// Each level from the coarser level's solution, under the final load.
    Prolonged,
    /// Both, as separate ladders.
    Both,
}

#[derive(Debug, Args)]
pub struct ConvergenceArgs {
    /// Preset name (see `scenarios`) or path to a .toml scenario.
    pub scenario: String,
    /// Levels of the ladder, 2 to 8: level 0 is the scenario's mesh, each next one its
    /// uniform refinement (4 times the cells).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    pub levels: usize,
    /// Degrees to run, comma-separated (default: the scenario's).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub degrees: Vec<DegreeArg>,
    /// Minimisers to run, comma-separated (default: the scenario's).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub methods: Vec<MethodArg>,
    /// Where each level starts.
    #[arg(long, value_enum, default_value = "cold")]
    pub start: StartArg,
    #[command(flatten)]
    pub run: RunArgs,
}

fn degree_name(d: Degree) -> &'static str {
    match d {
        Degree::P1 => "p1",
        Degree::P2 => "p2",
    }
}

fn method_name(m: MethodName) -> &'static str {
    match m {
        MethodName::PrCg => "pr-cg",
        MethodName::HzCg => "hz-cg",
        MethodName::Lbfgs => "lbfgs",
        MethodName::TrustRegion => "trust-region",
    }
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
        a.degrees.iter().map(|d| d.degree()).collect()
    };
    if s.epsilon > 0.0 && degrees.contains(&Degree::P1) {
        return Err(input_error(
            "--degrees p1 with epsilon > 0: the higher-gradient term needs P2",
        ));
    }
    let methods: Vec<MethodName> = if a.methods.is_empty() {
        vec![s.solver.method]
    } else {
        a.methods.iter().map(|m| m.method()).collect()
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
    Ok(out)
}

pub fn run(a: &ConvergenceArgs) -> anyhow::Result<()> {
    let mut s = crate::run_cmd::load(&a.scenario)?;
    crate::run_cmd::apply_overrides(&mut s, &a.run)?;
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
    // One clock for the ladder's lines and the solves' own.
    let mut solve_progress = crate::run_cmd::progress_printer(a.run.quiet);
    let mut ladders = Vec::new();
    let partial = out.join(PARTIAL_CSV);
    let mut finished: Vec<Level> = Vec::new();
    for spec in &specs {
        let label = label(spec.degree, spec.method, spec.start);
        let quiet = a.run.quiet;
        let ladder = pool
            .install(|| {
                run_ladder(&s, spec, Parallelism::Rayon, &mut |e| {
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
    let csv = out.join("convergence.csv");
    write_atomically(&csv, |tmp| {
        std::fs::write(tmp, csv_text(&ladders)).map_err(anyhow::Error::from)
    })?;
    let _ = std::fs::remove_file(&partial);
    let json = out.join("convergence.json");
    write_atomically(&json, |tmp| {
        let text = serde_json::to_string_pretty(&ladders)?;
        std::fs::write(tmp, text).map_err(anyhow::Error::from)
    })?;
    let plots = crate::convergence_plot::write_plots(&out, &ladders)?;
    for l in &ladders {
        println!("{}", orders_report(l));
    }
    println!(
        "done in {:.1} s: {}, {}{}",
        started.elapsed().as_secs_f64(),
        csv.display(),
        json.display(),
        plots
            .iter()
            .map(|p| format!(", {}", p.display()))
            .collect::<String>()
    );
    Ok(())
}

pub fn label(degree: Degree, method: MethodName, start: LevelStart) -> String {
    format!(
        "{} {} {}",
        degree_name(degree),
        method_name(method),
        start.name()
    )
}

/// The table of the levels finished so far, rewritten after each level and removed once
/// `convergence.csv` is written.
const PARTIAL_CSV: &str = "levels_so_far.csv";

/// The leading columns of [`csv_text`] and each quantity's value, without errors.
fn partial_text(levels: &[Level]) -> String {
    let mut text = csv_header()[..15].join(",");
    for q in QUANTITY_NAMES {
        text += &format!(",{q}");
    }
    text += "\n";
    for l in levels {
        let mut r = row(l)[..15].to_vec();
        r.extend(l.quantities.values().iter().map(|&v| fmt(v)));
        text += &r.join(",");
        text += "\n";
    }
    text
}

fn fmt(v: f64) -> String {
    format!("{v:.12e}")
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), fmt)
}

/// One row per level of every ladder; empty cells where a value does not exist (differences
/// on the finest level, extrapolated errors where the extrapolation is not stable).
fn csv_text(ladders: &[Ladder]) -> String {
    let mut text = csv_header().join(",") + "\n";
    for ladder in ladders {
        for l in &ladder.levels {
            text += &row(l).join(",");
            text += "\n";
        }
    }
    text
}

fn csv_header() -> Vec<String> {
    let mut header = vec![
        "level",
        "h",
        "h_finest",
        "cells",
        "curved_cells",
        "dofs",
        "degree",
        "quadrature_degree",
        "geometry_order",
        "method",
        "start",
        "tolerance",
        "wall_time_s",
        "evaluations",
        "converged",
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    for q in QUANTITY_NAMES {
        header.push(q.to_string());
        header.push(format!("{q}_error"));
        header.push(format!("{q}_difference"));
        header.push(format!("{q}_error_extrapolated"));
    }
    for n in ["l2", "h1"] {
        header.push(format!("{n}_error"));
        header.push(format!("{n}_difference"));
    }
    header
}

fn row(l: &Level) -> Vec<String> {
    let mut r = vec![
        l.level.to_string(),
        fmt(l.h),
        fmt(l.h_finest),
        l.cells.to_string(),
        l.curved_cells.to_string(),
        l.dofs.to_string(),
        degree_name(l.degree).into(),
        l.quadrature_degree.to_string(),
        l.geometry_order.to_string(),
        method_name(l.method).into(),
        l.start.name().into(),
        fmt(l.tolerance),
        format!("{:.3}", l.wall_time_s),
        l.evaluations.to_string(),
        l.converged.to_string(),
    ];
    let values = l.quantities.values();
    for k in 0..QUANTITY_NAMES.len() {
        r.push(fmt(values[k]));
        r.push(fmt(l.error_to_finest[k]));
        r.push(opt(l.difference_to_next.map(|d| d[k])));
        r.push(opt(l.error_to_extrapolation[k]));
    }
    r.push(fmt(l.l2_to_finest));
    r.push(opt(l.l2_to_next));
    r.push(fmt(l.h1_to_finest));
    r.push(opt(l.h1_to_next));
    r
}

/// The observed orders of one ladder, as printed at the end.
fn orders_report(l: &Ladder) -> String {
    let mut text = format!(
        "{}: observed orders between consecutive levels (log2 of successive differences)",
        label(l.spec_degree, l.spec_method, l.spec_start)
    );
    for o in &l.orders {
        let list: Vec<String> = o
            .orders
            .iter()
            .map(|v| v.map_or("-".into(), |v| format!("{v:.2}")))
            .collect();
        text += &format!("\n  {:20} {}", o.quantity, list.join(" "));
    }
    for e in &l.extrapolations {
        text += &format!(
            "\n  Richardson {:20} order {:.2}{}: {:.10e}, finest level off by {:.2e}",
            e.quantity,
            e.order,
            if e.stable {
                ""
            } else {
                " (not stable: unused)"
            },
            e.value,
            e.finest_error
        );
    }
    text
}
