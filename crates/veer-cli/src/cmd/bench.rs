//! `veer bench`: closed-loop throughput on `course-fig4`: 4 IR sensors, assist on, the
//! on/off operator, no logging; the assist, the operator and every sensor run at the
//! physics rate (1 ms), so each step is one RK4 step, four ray casts, one assist step and
//! one footprint collision test.

use super::common::load_scenario;
use crate::error::{CliError, CliResult};
use rayon::prelude::*;
use std::time::Instant;
use veer_sim::episode;
use veer_sim::operator::OnOff;
use veer_sim::scenario::Scenario;
use veer_sim::sim::Simulator;

/// Arguments of `veer bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario to run (default the shipped `course-fig4`).
    #[arg(long, default_value = "course-fig4")]
    pub scenario: String,
    /// Assist preset (default: the scenario's).
    #[arg(long)]
    pub preset: Option<String>,
    /// Minimum wall-clock time of each measurement, s.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs episodes on one simulator until `seconds` have passed; returns (physics steps,
/// elapsed s, episodes).
fn measure(sim: &mut Simulator, seconds: f64, first_seed: u64) -> (u64, f64, u64) {
    let start = Instant::now();
    let (mut steps, mut episodes) = (0u64, 0u64);
    let mut op = OnOff::default();
    while start.elapsed().as_secs_f64() < seconds {
        // A failed run still cost its steps; bench measures speed, not results.
        let _ = episode::run(sim, &mut op, first_seed + episodes, false);
        steps += sim.physics_steps();
        episodes += 1;
    }
    (steps, start.elapsed().as_secs_f64(), episodes)
}

fn prepare(args: &Args) -> CliResult<Scenario> {
    let mut sc = load_scenario(&args.scenario)?;
    if let Some(p) = &args.preset {
        sc.use_preset(p, 1.0, 1.0)
            .map_err(|e| CliError::input(format!("--preset: {e}")))?;
    }
    sc.set_assist(true);
    let dt = sc.setup.timing.physics_dt_s;
    sc.setup.timing.control_dt_s = dt;
    sc.setup.track_clearance = false;
    for s in &mut sc.setup.robot.sensors {
        s.model.update_period_s = dt;
    }
    Ok(sc)
}

/// Runs `veer bench`.
pub fn run(args: &Args) -> CliResult {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(CliError::input("--seconds: must be a positive number"));
    }
    let sc = prepare(args)?;
    let mut sim = Simulator::new(sc.setup.clone());
    measure(&mut sim, 0.2, 0); // warm up caches and the clock
    let (steps, elapsed, episodes) = measure(&mut sim, args.seconds, 1);
    let single = steps as f64 / elapsed;

    let threads = rayon::current_num_threads();
    let start = Instant::now();
    let per_thread: Vec<(u64, f64, u64)> = (0..threads)
        .into_par_iter()
        .map(|k| {
            let mut sim = Simulator::new(sc.setup.clone());
            measure(&mut sim, args.seconds, 1000 * (k as u64 + 1))
        })
        .collect();
    let wall = start.elapsed().as_secs_f64();
    let batch_steps: u64 = per_thread.iter().map(|r| r.0).sum();
    let batch = batch_steps as f64 / wall;
    let summary = serde_json::json!({
        "steps_per_s": single,
        "batch_steps_per_s": batch,
        "threads": threads,
        "sensors": sc.setup.robot.sensors.len(),
        "segments": sc.setup.world.segment_count(),
        "dt_s": sc.setup.timing.physics_dt_s,
        "episodes": episodes,
        "mean_episode_steps": steps as f64 / episodes.max(1) as f64,
        "scenario": sc.name,
    });
    if args.json {
        outln!("{summary}");
    } else {
        outln!(
            "{}: {} sensors, {} wall segments, dt {} s, assist, on/off operator, no logging",
            sc.name,
            sc.setup.robot.sensors.len(),
            sc.setup.world.segment_count(),
            sc.setup.timing.physics_dt_s
        );
        outln!(
            "one core:      {:>12.0} steps/s ({episodes} episodes, {:.0} steps each)",
            single,
            steps as f64 / episodes.max(1) as f64
        );
        outln!(
            "{threads} threads:     {batch:>12.0} steps/s ({:.2}x one core)",
            batch / single
        );
    }
    Ok(())
}
