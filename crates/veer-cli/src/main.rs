//! `veer`: the command line of the veer toolkit. Each subcommand lives in `cmd/`.

/// `println!` for the command's output: quiet when the reader has gone away
/// ([`cmd::common::out_line`]).
macro_rules! outln {
    () => {
        $crate::cmd::common::out_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::cmd::common::out_line(format_args!($($arg)*))
    };
}

/// `print!` for the command's output, quiet like [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cmd::common::out_write(format_args!($($arg)*), false)
    };
}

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
    /// Simulate a scenario once: `trajectory.csv` and `summary.json`.
    Run(cmd::run::Args),
    /// Check scenario files and report the first problem in each.
    Check(cmd::check::Args),
    /// Closed-loop simulation throughput on `course-fig4`, one core and all cores.
    Bench(cmd::bench::Args),
    /// The paper's experiment: operators, manual vs assisted, report with plots.
    Experiment(cmd::experiment::Args),
    /// Fault-injection campaign: each fault against the same seeds without it.
    Faults(cmd::faults::Args),
    /// Every assist (today's baselines, the paper's law, veer's own) on one benchmark.
    Benchmark(cmd::benchmark::Args),
    /// Search the assist's parameters for the experiment's outcome.
    Tune(cmd::tune::Args),
    /// Drive the robot yourself in a browser, assist on or off.
    Drive(cmd::drive::Args),
    /// Linear stability of the assisted robot in a corridor (eq. 20-27, derived again).
    Stability(cmd::stability::Args),
    /// The assist as a ROS 2 node (no ROS install needed): ranges, odometry and the
    /// operator's command in, the filtered command, state and diagnostics out.
    Ros(cmd::ros::Args),
    /// The simulator as a ROS 2 robot, driven through `veer ros`.
    SimRos(cmd::ros::SimArgs),
    /// Replay a rosbag2 MCAP through the assist offline and score it (time to stop, false
    /// stops, nearest range).
    Bag(cmd::ros::BagArgs),
    /// Hardware in the loop: the simulator as the robot of a board (`veer-board`) over
    /// UDP or a serial line.
    Hil(cmd::hil::Args),
    /// Fit an IR sensor's curve (volts to metres) to measured `distance_m,voltage_v` samples.
    Calibrate(cmd::calibrate::Args),
    /// Combine the shards of a sharded run (`--shard I/N`) into the unsharded run's files.
    Merge(cmd::merge::Args),
    /// Occupancy-grid maps: draw a building floor and its routes from a seed.
    Map(cmd::map::Args),
    /// Families of courses drawn from a seed (the Fig. 4 family).
    Course(cmd::course::Args),
}

fn main() -> ExitCode {
    cmd::common::install_builtin();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Profile(args) => cmd::profile::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::Check(args) => cmd::check::run(&args),
        Command::Bench(args) => cmd::bench::run(&args),
        Command::Experiment(args) => cmd::experiment::run(&args),
        Command::Faults(args) => cmd::faults::run(&args),
        Command::Benchmark(args) => cmd::benchmark::run(&args),
        Command::Tune(args) => cmd::tune::run(&args),
        Command::Drive(args) => cmd::drive::run(&args),
        Command::Stability(args) => cmd::stability::run(&args),
        Command::Ros(args) => cmd::ros::run(&args),
        Command::SimRos(args) => cmd::ros::run_sim(&args),
        Command::Bag(args) => cmd::ros::run_bag(&args),
        Command::Hil(args) => cmd::hil::run(&args),
        Command::Calibrate(args) => cmd::calibrate::run(&args),
        Command::Merge(args) => cmd::merge::run(&args),
        Command::Map(args) => cmd::map::run(&args),
        Command::Course(args) => cmd::course::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not `eprintln!`: a closed standard error must not turn an error into a panic.
            let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e}\n"));
            ExitCode::from(e.exit_code())
        }
    }
}
