//! `cli`: the command-line front end of the ECM remodelling simulator.
//!
//! Parses arguments, turns bad input into a message and exit code 2, runtime failures into exit
//! code 1, prints reports and writes files (atomically: temporary name, then rename). It holds no
//! physics: every number comes from the library crates.

mod energy_cmd;
mod input;
mod output;
mod plot;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Simulator of cell-driven remodelling of the fibrous extracellular matrix
/// (Grekas et al., J. R. Soc. Interface 18: 20200823).
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Energy landscape of the matrix density: wells, uniaxial stability, ellipticity, plots
    /// (paper Fig. 2, Supplementary Figs S2, S3).
    Energy(energy_cmd::EnergyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Energy(args) => energy_cmd::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<input::InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
