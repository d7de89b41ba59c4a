//! `veer stability` (placeholder until the analysis lands).

use crate::error::{CliError, CliResult};

/// Arguments of `veer stability`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `veer stability`.
pub fn run(_args: &Args) -> CliResult {
    Err(CliError::run("veer stability is not built yet"))
}
