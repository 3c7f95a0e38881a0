//! `ecm-remodel` (the `cli` crate): the command-line front end of the ECM remodelling simulator.
//! The program is [`main`] (src/main.rs only calls it); [`embed`] gives other programs (the
//! Python package) a run directory exactly as `ecm-remodel run` writes it.
//!
//! Parses arguments, turns bad input into a message and exit code 2, runtime failures into exit
//! code 1 and SIGINT/SIGTERM into a checkpoint and exit code 130, prints reports and writes
//! files (each atomically, and a run's directory as a whole: see `run_dir`), and runs the
//! points of a sweep on threads or, with the `mpi` feature, on MPI ranks (`sweep`). It holds no physics: every number comes from the library crates.

mod convergence;
mod density_plot;
pub mod embed;
mod energy_cmd;
mod files;
mod input;
mod named;
mod output;
mod plot;
mod probe_cmd;
mod provenance;
mod run_cmd;
mod run_dir;
mod run_setup;
mod sheet;
mod steps_out;
mod sweep;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Simulator of cell-driven remodelling of the fibrous extracellular matrix
/// (Grekas et al., J. R. Soc. Interface 18: 20200823).
#[derive(Debug, Parser)]
#[command(name = "ecm-remodel", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Energy landscape of the matrix density: wells, uniaxial stability, ellipticity, plots
    /// (paper Fig. 2, Supplementary Figs S2, S3).
    Energy(energy_cmd::EnergyArgs),
    /// Two contracting particles and the tether between them (Fig. 3a,b): `run tether-pair`.
    TetherPair(run_setup::RunArgs),
    /// Run a preset by name or a scenario file (TOML), or continue an unfinished run.
    Run {
        /// Preset name (see `scenarios`) or path to a .toml scenario.
        #[arg(required_unless_present = "resume", conflicts_with = "resume")]
        scenario: Option<String>,
        /// Continue the unfinished run whose output directory is DIR from its last checkpoint.
        #[arg(long, value_name = "DIR")]
        resume: Option<std::path::PathBuf>,
        #[command(flatten)]
        args: run_setup::RunArgs,
    },
    /// Check a preset or scenario file without solving it: validation (with the same messages
    /// and exit code 2 as `run`), the mesh and memory estimate against the limits, and the
    /// scenario as it would run (overrides applied) as TOML on stdout.
    Check {
        /// Preset name (see `scenarios`) or path to a .toml scenario.
        scenario: String,
        #[command(flatten)]
        args: run_setup::RunArgs,
    },
    /// Refinement ladder: the scenario on nested uniform refinements, with errors against the
    /// finest level, observed orders, Richardson estimates, a CSV and error plots.
    Convergence(convergence::ConvergenceArgs),
    /// Sample a finished run at points or along a line: displacement, J, ρ/ρ0, principal
    /// stretches and their direction as CSV, and a plot (the profile, or the fibre
    /// orientation density g(φ) at each point; Fig. 6).
    Probe(probe_cmd::ProbeArgs),
    /// A parameter study: a base scenario and axes over its fields (a grid or a list), each
    /// point a full run whose row goes to sweep.csv; parallel, resumable, refined by bisection
    /// where the tether flag changes, with the map and separatrix (Fig. 3g). Built with the
    /// `mpi` feature and started under `mpirun`, the points are spread over the ranks.
    Sweep(sweep::SweepArgs),
    /// List the preset scenarios.
    Scenarios,
    /// Place PNG pictures side by side on one sheet (for example the density.png of each run
    /// of a parameter study, Fig. 1d).
    Sheet(sheet::SheetArgs),
    /// Print a preset as TOML, to copy and edit.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
}

#[derive(Debug, Subcommand)]
enum ScenarioAction {
    /// Print the preset NAME as a TOML scenario file.
    Show { name: String },
}

fn run_named(name: &str, args: &run_setup::RunArgs) -> anyhow::Result<()> {
    let mut s = run_setup::load(name)?;
    run_setup::apply_overrides(&mut s, args)?;
    run_cmd::run_scenario(s, args).map(|_| ())
}

/// `check`: everything `run` does before meshing, then the estimate and the resolved scenario.
fn check(name: &str, args: &run_setup::RunArgs) -> anyhow::Result<()> {
    let mut s = run_setup::load(name)?;
    run_setup::apply_overrides(&mut s, args)?;
    let budget = run_setup::check_budget(&s, args)?;
    let e = budget.estimate;
    eprintln!(
        "{}: valid; about {} cells, {} unknowns, {:.2} GiB at its peak{}",
        s.name,
        e.cells,
        e.unknowns,
        run_setup::gib(e.memory_bytes),
        if budget.large { " (a large run)" } else { "" }
    );
    print!("{}", s.to_toml());
    Ok(())
}

/// The program: parses the arguments, runs the command, and maps its error to the exit code
/// (2 bad input, 130 interrupted, 1 any other failure).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Energy(args) => energy_cmd::run(&args),
        Command::TetherPair(args) => run_named("tether-pair", &args),
        Command::Run {
            resume: Some(dir),
            args,
            ..
        } => run_cmd::resume_run(&dir, &args).map(|_| ()),
        Command::Run {
            scenario: Some(scenario),
            args,
            ..
        } => run_named(&scenario, &args),
        Command::Run { .. } => unreachable!("clap requires a scenario or --resume"),
        Command::Check { scenario, args } => check(&scenario, &args),
        Command::Convergence(args) => convergence::run(&args),
        Command::Scenarios => {
            for (name, description) in scenarios::PRESETS {
                println!("{name:22} {description}");
            }
            Ok(())
        }
        Command::Sheet(args) => sheet::run(&args),
        Command::Probe(args) => probe_cmd::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Scenario {
            action: ScenarioAction::Show { name },
        } => scenarios::preset(&name)
            .map_err(run_setup::scenario_error)
            .map(|s| print!("{}", s.to_toml())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A message quotes input (a TOML error its line): never a megabyte of it.
            let message: Vec<String> = format!("{e:#}")
                .lines()
                .map(|l| input::excerpt(l, 300))
                .collect();
            eprintln!("error: {}", message.join("\n"));
            if e.downcast_ref::<input::InputError>().is_some() {
                ExitCode::from(2)
            } else if e.downcast_ref::<input::Interrupted>().is_some() {
                ExitCode::from(130)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
