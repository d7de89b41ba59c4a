//! `veer check`: load scenario files and report the first problem in each.

use super::common::find_scenario;
use crate::error::{CliError, CliResult};
use veer_sim::scenario::Scenario;

/// Arguments of `veer check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario files (or names of shipped scenarios).
    #[arg(required = true)]
    pub files: Vec<String>,
}

/// Runs `veer check`.
pub fn run(args: &Args) -> CliResult {
    let mut failed = 0;
    for f in &args.files {
        let result = find_scenario(f)
            .and_then(|p| Scenario::load(&p).map_err(|e| CliError::input(e.to_string())));
        match result {
            Ok(s) => {
                outln!(
                    "{f}: ok ({}, {} sensors, {} wall segments, {} circles, assist {} ({}))",
                    s.name,
                    s.setup.robot.sensors.len(),
                    s.setup.world.segment_count(),
                    s.setup.world.circle_count(),
                    if s.setup.assist.is_some() {
                        "on"
                    } else {
                        "off"
                    },
                    s.assist_preset
                );
                // Accepted, but worth a warning: the robot could never move between close
                // walls (Table 1 read in SI units is such a configuration).
                if let Some(d) = s.assist.deadlock() {
                    eprintln!("warning: {f}: assist: {d}");
                }
                // Accepted, but worth a warning: side sensors cannot see a wall across the
                // path (the end of a corridor, a closed door) before the body meets it.
                if s.setup.robot.sensors_seeing_ahead().next().is_none() {
                    eprintln!(
                        "warning: {f}: no sensor sees ahead of the body: a wall across the \
                         path is unseen until the robot meets it (robot.layout \
                         \"paper-forward\", \"paper-fan\" or \"lidar\" see ahead)"
                    );
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                failed += 1;
            }
        }
    }
    if failed > 0 {
        return Err(CliError::input(format!(
            "{failed} of {} scenario files failed the check",
            args.files.len()
        )));
    }
    Ok(())
}
