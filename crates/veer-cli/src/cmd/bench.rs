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
    /// Steps per second against world size: the scenario with clutter added away from the
    /// course up to 100, 1,000, 10,000 and 100,000 segments, one core, with the broadphase
    /// and with a linear scan (up to 10,000), in one run.
    #[arg(long)]
    pub sweep: bool,
}

/// The world sizes of `--sweep`, segments (the first is the scenario as it is).
pub const SWEEP_SEGMENTS: [usize; 5] = [0, 100, 1_000, 10_000, 100_000];

/// The largest world the linear scan is timed on in `--sweep`.
const SWEEP_LINEAR_MAX: usize = 10_000;

/// The scenario's world with short wall pieces added on a lattice beside the course (from
/// 8 m past the course's far end), until it has `segments` segments.
fn cluttered(sc: &Scenario, segments: usize) -> veer_sim::geometry::World {
    use veer_sim::geometry::{Shape, Vec2, World};
    let base = World::new(&sc.shapes);
    let have = base.segment_count();
    if segments <= have {
        return base;
    }
    let (_, hi) = base
        .bounds()
        .unwrap_or((Vec2::new(0.0, 0.0), Vec2::new(0.0, 0.0)));
    let n = segments - have;
    let side = (n as f64).sqrt().ceil() as usize;
    let mut shapes = sc.shapes.clone();
    for k in 0..n {
        let (i, j) = ((k % side) as f64, (k / side) as f64);
        let a = Vec2::new(hi.x + 8.0 + 0.5 * i, -0.25 * side as f64 + 0.5 * j);
        shapes.push(Shape::Segment {
            a,
            b: a.add(Vec2::new(0.2, 0.1)),
        });
    }
    World::new(&shapes)
}

fn sweep(args: &Args, sc: &Scenario) -> CliResult {
    let mut rows = Vec::new();
    let mut base_rate = f64::NAN;
    for &target in &SWEEP_SEGMENTS {
        let world = cluttered(sc, target);
        let segments = world.segment_count();
        let rate = |w: veer_sim::geometry::World| {
            let mut setup = sc.setup.clone();
            setup.world = w;
            let mut sim = Simulator::new(setup);
            measure(&mut sim, 0.1, 0);
            let (steps, elapsed, _) = measure(&mut sim, args.seconds, 1);
            steps as f64 / elapsed
        };
        let linear = (segments <= SWEEP_LINEAR_MAX).then(|| rate(world.without_broadphase()));
        let grid = world.has_broadphase().then(|| rate(world.clone()));
        let best = grid.or(linear).unwrap_or(f64::NAN);
        if base_rate.is_nan() {
            base_rate = best;
        }
        rows.push(serde_json::json!({
            "segments": segments,
            "broadphase": world.has_broadphase(),
            "steps_per_s": best,
            "linear_steps_per_s": linear,
            "ratio_to_course": best / base_rate,
        }));
        if !args.json {
            outln!(
                "{segments:>7} segments: {best:>10.0} steps/s ({:.2} of the course's){}",
                best / base_rate,
                match (grid, linear) {
                    (Some(_), Some(l)) => format!("; linear scan {l:.0} steps/s"),
                    (None, _) => " (below the grid's threshold: linear scan)".to_string(),
                    _ => String::new(),
                }
            );
        }
    }
    if args.json {
        outln!(
            "{}",
            serde_json::json!({"scenario": sc.name, "dt_s": sc.setup.timing.physics_dt_s, "sweep": rows})
        );
    }
    Ok(())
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
    if args.sweep {
        if !args.json {
            outln!(
                "{}: steps/s against world size, one core, clutter beside the course",
                sc.name
            );
        }
        return sweep(args, &sc);
    }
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
