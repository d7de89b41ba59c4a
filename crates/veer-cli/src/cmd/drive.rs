//! `veer drive`: drive the robot yourself in a browser, assist on or off.
//!
//! Serves the page on `127.0.0.1` only and prints its address; the simulation runs here in
//! real time (see `veer_drive`). Ctrl-C (or SIGTERM) stops it cleanly, with the last
//! recording written.

use super::common::{AssistArgs, load_scenario};
use crate::error::{CliError, CliResult};
use std::path::PathBuf;
use veer_drive::{Server, Session};

/// Arguments of `veer drive`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file, or the name of a shipped scenario.
    #[arg(default_value = "course-fig4")]
    pub scenario: String,
    /// Port on 127.0.0.1 (0 picks a free one).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Record each drive: the first to FILE, later ones (after a restart) to FILE-2,
    /// FILE-3, ... beside it. As CSV (replay with `veer run SCENARIO --replay FILE`), or,
    /// for a FILE ending in `.mcap`, as an MCAP log that Foxglove opens, with the topics of
    /// `veer run --mcap` (docs/mcap.md).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// The assist at the start (the page switches it at any time).
    #[command(flatten)]
    pub assist: AssistArgs,
    /// Seed for sensor noise (default: the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<u64>,
}

/// Runs `veer drive`.
pub fn run(args: &Args) -> CliResult {
    let mut scenario = load_scenario(&args.scenario)?;
    if let Some(file) = &args.record {
        super::common::check_out_file("--record", file)?;
    }
    let assist_on = args.assist.apply(&mut scenario)?;
    let seed = args.seed.unwrap_or(scenario.seed);
    let session = Session::new(&scenario, assist_on, seed);
    let server = Server::bind(args.port, session, args.record.clone())
        .map_err(|e| CliError::run(format!("cannot listen on 127.0.0.1:{}: {e}", args.port)))?;
    let stop = super::common::ctrl_c()?;
    outln!(
        "veer drive: {} with the assist {}; open {} (Ctrl-C to stop)",
        scenario.name,
        if assist_on { "on" } else { "off" },
        server.url()
    );
    let summary = server.run(stop)?;
    let files: Vec<String> = summary
        .recordings
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    if files.is_empty() {
        outln!("veer drive: stopped after {} drive(s)", summary.drives);
    } else {
        outln!(
            "veer drive: stopped after {} drive(s); recorded {}",
            summary.drives,
            files.join(", ")
        );
    }
    Ok(())
}
