//! `veer ros` (the assist as a ROS 2 node) and `veer sim-ros` (the simulator as a ROS 2
//! robot). docs/ros.md has the topics, types, parameters and the command mapping.

use super::common::load_scenario;
use crate::error::{CliError, CliResult};
use std::path::PathBuf;
use veer_ros::msg::{Distro, RangeHumble, RangeJazzy};
use veer_ros::net::Network;
use veer_ros::node::NodeConfig;
use veer_ros::params::Params;
use veer_ros::simros::SimRosConfig;

/// Arguments of `veer ros`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Parameters in the ROS 2 params-file format (`veer: ros__parameters: ...`);
    /// default: the documented defaults.
    #[arg(long, value_name = "FILE.yaml")]
    pub params: Option<PathBuf>,
    /// Record the node's topics as a rosbag2-compatible MCAP file (written when the node
    /// stops).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Message layouts of this ROS 2 distribution: `humble` or `jazzy` (default:
    /// `ROS_DISTRO` if it is one of them, else `jazzy`).
    #[arg(long)]
    pub distro: Option<String>,
    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long, value_name = "S")]
    pub duration_s: Option<f64>,
}

/// Arguments of `veer sim-ros`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Scenario file, or the name of a shipped scenario (`course-fig4`).
    pub scenario: String,
    /// The node's parameters (for the topic names, command type and speed mapping).
    #[arg(long, value_name = "FILE.yaml")]
    pub params: Option<PathBuf>,
    /// Message layouts: `humble` or `jazzy` (as for `veer ros`).
    #[arg(long)]
    pub distro: Option<String>,
    /// Seed for sensor noise and the operator (default: the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// How long to wait for the node's first filtered command, s.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub wait_s: f64,
    /// The base's command timeout: with no new filtered command for this long it brakes to
    /// a stop (and says so on standard error) until one arrives, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = veer_ros::simros::CMD_TIMEOUT_S,
        allow_negative_numbers = true
    )]
    pub cmd_timeout_s: f64,
    /// Print the summary as JSON on standard output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `veer bag`.
#[derive(clap::Args, Debug)]
pub struct BagArgs {
    /// A rosbag2 MCAP file (as `veer ros --record` writes, or `ros2 bag record -s mcap`).
    pub file: PathBuf,
    /// The node's parameters: topics, preset, rates and the speed mapping.
    #[arg(long, value_name = "FILE.yaml")]
    pub params: Option<PathBuf>,
    /// A stop with no sensor nearer than this, and no fault, is a false stop, m.
    #[arg(long, value_name = "M", default_value_t = 0.3)]
    pub clear_m: f64,
    /// Print the score as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `veer bag`.
pub fn run_bag(args: &BagArgs) -> CliResult {
    let p = params(&args.params)?;
    let s = veer_ros::bag::score(&args.file, &p, args.clear_m).map_err(CliError::input)?;
    if args.json {
        let json = serde_json::to_string_pretty(&s).map_err(|e| CliError::run(e.to_string()))?;
        outln!("{json}");
        return Ok(());
    }
    let opt = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |x| format!("{x:.3} {unit}"));
    outln!(
        "{}: {:.1} s, {} cycles ({} layouts, {} commands), preset {}",
        s.file,
        s.duration_s,
        s.cycles,
        s.distro,
        s.command_type,
        p.assist_preset
    );
    outln!(
        "  segments             {} (longest gap {:.3} s; a gap over {:.1} s starts a new one)",
        s.segments,
        s.longest_gap_s,
        s.segment_gap_s
    );
    outln!("  nearest range        {}", opt(s.min_range_m, "m"));
    outln!("  stops                {}", s.stops);
    outln!(
        "  false stops          {} ({})",
        s.false_stops,
        s.false_stop_share
            .map_or("-".to_string(), |x| format!("{:.1} %", 100.0 * x))
    );
    outln!(
        "  time to stop         mean {}, max {}",
        opt(s.time_to_stop_mean_s, "s"),
        opt(s.time_to_stop_max_s, "s")
    );
    outln!(
        "  commands changed     {:.1} % of cycles",
        100.0 * s.intervention_share
    );
    Ok(())
}

fn distro(arg: &Option<String>) -> CliResult<Distro> {
    match arg {
        Some(d) => Distro::parse(d).map_err(|e| CliError::input(format!("--distro: {e}"))),
        None => Ok(std::env::var("ROS_DISTRO")
            .ok()
            .and_then(|d| Distro::parse(&d).ok())
            .unwrap_or(Distro::Jazzy)),
    }
}

fn params(arg: &Option<PathBuf>) -> CliResult<Params> {
    match arg {
        Some(f) => Params::load(f).map_err(|e| CliError::input(format!("--params: {e}"))),
        None => Ok(Params::default()),
    }
}

/// Runs `veer ros`.
pub fn run(args: &Args) -> CliResult {
    if let Some(d) = args.duration_s
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CliError::input(format!(
            "--duration-s: must be a positive number of seconds (got {d})"
        )));
    }
    let cfg = NodeConfig {
        params: params(&args.params)?,
        network: Network::from_env().map_err(CliError::input)?,
        record: args.record.clone(),
        duration_s: args.duration_s,
    };
    let d = distro(&args.distro)?;
    let stop = super::common::ctrl_c()?;
    let r = match d {
        Distro::Humble => veer_ros::node::run::<RangeHumble>(&cfg, stop),
        Distro::Jazzy => veer_ros::node::run::<RangeJazzy>(&cfg, stop),
    };
    r.map_err(CliError::run)?;
    if let Some(f) = &args.record {
        outln!("wrote {}", f.display());
    }
    Ok(())
}

/// Runs `veer sim-ros`.
pub fn run_sim(args: &SimArgs) -> CliResult {
    let scenario = load_scenario(&args.scenario)?;
    if !(args.wait_s.is_finite() && args.wait_s > 0.0) {
        return Err(CliError::input(format!(
            "--wait-s: must be a positive number of seconds (got {})",
            args.wait_s
        )));
    }
    if !(args.cmd_timeout_s.is_finite() && args.cmd_timeout_s > 0.0) {
        return Err(CliError::input(format!(
            "--cmd-timeout-s: must be a positive number of seconds (got {})",
            args.cmd_timeout_s
        )));
    }
    let seed = args.seed.unwrap_or(scenario.seed);
    let cfg = SimRosConfig {
        scenario,
        seed,
        params: params(&args.params)?,
        network: Network::from_env().map_err(CliError::input)?,
        wait_s: args.wait_s,
        cmd_timeout_s: args.cmd_timeout_s,
    };
    let d = distro(&args.distro)?;
    let stop = super::common::ctrl_c()?;
    let summary = match d {
        Distro::Humble => veer_ros::simros::run::<RangeHumble>(&cfg, stop),
        Distro::Jazzy => veer_ros::simros::run::<RangeJazzy>(&cfg, stop),
    }
    .map_err(CliError::run)?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| CliError::run(e.to_string()))?;
    if args.json {
        outln!("{json}");
    } else {
        let outcome = super::common::outcome(&summary);
        outln!("{} over ROS 2 (seed {seed}): {outcome}", cfg.scenario.name);
    }
    Ok(())
}
