//! `veer`: the command line of the veer toolkit. Each subcommand lives in `cmd/`.

mod cmd;
mod error;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Collision-avoidance assist for human-driven car-like robots (Uchiyama, Dewi, Sano):
/// controller, simulator, stability analysis and the paper's experiment.
#[derive(Parser, Debug)]
#[command(name = "veer", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Write the shaping laws over distance (the paper's Fig. 5) as CSV and SVG.
    Profile(cmd::profile::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Profile(args) => cmd::profile::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
