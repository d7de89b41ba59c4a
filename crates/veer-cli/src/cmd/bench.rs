//! `veer bench`: closed-loop throughput on `course-fig4`: 4 IR sensors, assist on, the
//! on/off operator, no logging; the assist and the operator run at the physics rate
//! (1 ms), and every sensor's mean period is that step, so each step is one RK4 step, one
//! assist step and one footprint collision test. The sensors keep their datasheet jitter
//! (+-9.6 ms, beyond the period), so a sensor samples (casts its rays) about one step in
//! three. `--bare` turns the jitter and the latency off instead ([`like_for_like`]): every
//! sensor casts every step, in the closed loop as in the bare loop.

use super::common::load_scenario;
use crate::error::{CliError, CliResult};
use rayon::prelude::*;
use std::time::Instant;
use veer_sim::episode;
use veer_sim::operator::OnOff;
use veer_sim::scenario::Scenario;
use veer_sim::sensor::CAST_REACH_PER_RANGE;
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
    /// The closed loop against a bare loop written by hand with the same vehicle model,
    /// ray casts, contact test and the paper's law (eq. 11-12 summed directly, no fail-safe
    /// layer, no sensor noise, timing or odometry model): three rounds, in each the two
    /// loops taking turns for `--seconds` each, one core, and the ratio of steps per second
    /// (shaped laws only). Like for like: every sensor casts its rays every step in both
    /// loops, and each reading is used in the step it is cast (the closed loop's sensors
    /// without update jitter or latency, their noise kept).
    #[arg(long)]
    pub bare: bool,
}

/// Rounds of `--bare`.
const BARE_ROUNDS: usize = 3;

/// `sc` with the sensors sampling on the bare loop's schedule: no update jitter and no
/// latency, so with `prepare`'s period of one step every sensor casts its rays every step
/// and the assist reads the result in that step, as the bare loop does. (With the datasheet's
/// 5 ms latency over 1 ms periods a sample would wait behind more samples than the sensor
/// model keeps in flight, and none would ever be read.) The noise, the fold-back and the
/// fault checks stay.
pub fn like_for_like(sc: &Scenario) -> Scenario {
    let mut sc = sc.clone();
    for s in &mut sc.setup.robot.sensors {
        s.model.update_jitter_s = 0.0;
        s.model.latency_s = 0.0;
    }
    sc
}

/// Steps per second of the bare loop on `sc` over at least `seconds`: from the start pose,
/// the on/off operator's push, each 1 ms step every sensor's rays cast as far as the sensor
/// model casts them ([`CAST_REACH_PER_RANGE`] times the maximum range; a hit beyond the
/// maximum range reads as no return), the shaped laws summed, the servo, RK4 and the
/// footprint's contact test, an episode ending at the goal, a contact or the duration.
/// Returns (steps, episodes, elapsed s).
fn bare_rate(sc: &Scenario, seconds: f64) -> CliResult<(u64, u64, f64)> {
    use veer_sim::geometry::{PreparedRect, Vec2};
    use veer_sim::vehicle::{VehicleInput, VehicleModel, VehicleState};
    let setup = &sc.setup;
    let Some(assist) = &setup.assist else {
        return Err(CliError::input("--bare: the scenario has no assist"));
    };
    if !assist.settings().law.is_shaped() {
        return Err(CliError::input(
            "--bare: the bare loop is the paper's law; use a shaped preset (veer-calibrated, paper-table1)",
        ));
    }
    let dt = setup.timing.physics_dt_s;
    let model = VehicleModel::new(setup.robot.vehicle);
    let k = veer_sim::sim::integration_steps(&setup.robot.vehicle, dt);
    let h = dt / k as f64;
    let fp = &setup.robot.footprint;
    // Each sensor: its shaping laws and mount, and its rays in the body frame.
    struct Beam {
        config: veer_assist::SensorConfig,
        rays: Vec<(f64, f64)>,
        /// Braking over steering when both are the same root law but for the gain (as in
        /// the shipped presets): one root serves both, as in the assist.
        brake_per_steer: Option<f64>,
    }
    let beams: Vec<Beam> = setup
        .robot
        .sensors
        .iter()
        .enumerate()
        .filter_map(|(i, spec)| {
            let config = *assist.sensor(i)?;
            let n = (spec.model.beam_rays as usize).clamp(1, 8);
            let rays = (0..n)
                .map(|k| {
                    let frac = if n == 1 {
                        0.0
                    } else {
                        k as f64 / (n - 1) as f64 - 0.5
                    };
                    let a = spec.mount.beam_angle_rad + frac * spec.model.beam_width_rad;
                    (a.cos(), a.sin())
                })
                .collect();
            use veer_assist::Shaping::{Root, RootContinuous};
            let brake_per_steer = match (config.steer, config.brake) {
                (Root { gain: a, n }, Root { gain: b, n: m })
                | (RootContinuous { gain: a, n }, RootContinuous { gain: b, n: m })
                    if n == m && a != 0.0 =>
                {
                    Some(b / a)
                }
                _ => None,
            };
            Some(Beam {
                config,
                rays,
                brake_per_steer,
            })
        })
        .collect();
    let limits = assist.settings().limits;
    let op = OnOff::default();
    let start = Instant::now();
    let (mut steps, mut episodes) = (0u64, 0u64);
    while start.elapsed().as_secs_f64() < seconds {
        let mut state = VehicleState {
            x_m: setup.start.x_m,
            y_m: setup.start.y_m,
            heading_rad: setup.start.heading_rad,
            ux_mps: 0.0,
            uy_mps: 0.0,
            yaw_rate_radps: 0.0,
        };
        let mut servo = setup.robot.steering;
        servo.reset(0.0);
        let mut t = 0.0;
        let (mut sin, mut cos) = state.heading_rad.sin_cos();
        let mut n = 0u64;
        while t < setup.timing.duration_s {
            let cmd = op.command(true, t);
            // The paper's law: the operator's command, plus each sensor's correction, less
            // its braking, limited; braking never drives the robot backward.
            let (mut steer, mut brake) = (cmd.steer_rad, 0.0);
            for b in &beams {
                let m = &b.config.mount;
                let ox = state.x_m + cos * m.offset_m - sin * m.lateral_m;
                let oy = state.y_m + sin * m.offset_m + cos * m.lateral_m;
                let reach = m.range_max_m * CAST_REACH_PER_RANGE;
                let mut nearest = f64::INFINITY;
                for &(c, s) in &b.rays {
                    let dir = Vec2::new(cos * c - sin * s, sin * c + cos * s);
                    if let Some(d) =
                        setup
                            .world
                            .cast_ray(Vec2::new(ox, oy), dir, reach.min(nearest))
                    {
                        nearest = nearest.min(d);
                    }
                }
                if nearest <= m.range_max_m {
                    let d = nearest.max(m.range_min_m);
                    let g = b.config.steer.value(d, m.range_max_m);
                    steer += m.side.steer_sign() * g;
                    brake += match b.brake_per_steer {
                        Some(k) => k * g,
                        None => b.config.brake.value(d, m.range_max_m),
                    };
                }
            }
            let smax = limits.steer_max_rad;
            let steer = steer.clamp(-smax, smax);
            let brake = brake.min(limits.brake_force_max_n);
            let force = if state.ux_mps > 0.0 {
                cmd.force_n - brake
            } else {
                (cmd.force_n - brake).max(0.0)
            };
            let wheel = servo.step(steer, dt);
            let input = VehicleInput {
                wheel_angle_rad: wheel,
                drive_force_n: force,
            };
            let mut next = model.rk4_step(&state, &input, h);
            for _ in 1..k {
                next = model.rk4_step(&next, &input, h);
            }
            n += 1;
            t = n as f64 * dt;
            (sin, cos) = next.heading_rad.sin_cos();
            state = next;
            let centre = Vec2::new(
                state.x_m + cos * fp.centre_offset_m,
                state.y_m + sin * fp.centre_offset_m,
            );
            let rect = PreparedRect::from_axes(
                centre,
                Vec2::new(cos, sin),
                fp.length_m / 2.0,
                fp.width_m / 2.0,
            );
            if setup.world.prepared_rect_contact(&rect).is_some()
                || setup.goal.is_some_and(|g| g.contains(state.x_m, state.y_m))
                || !state.x_m.is_finite()
            {
                break;
            }
        }
        steps += n;
        episodes += 1;
    }
    Ok((steps, episodes, start.elapsed().as_secs_f64()))
}

/// Slices of a `--bare` round: the two loops take turns this often, so a machine whose load
/// changes slows both alike.
const BARE_SLICES: usize = 10;

/// `--bare`: rounds of the closed loop and the bare loop, taking turns, and their ratios,
/// both on the [`like_for_like`] schedule.
fn bare(args: &Args, sc: &Scenario) -> CliResult {
    let sc = &like_for_like(sc);
    let mut sim = Simulator::new(sc.setup.clone());
    measure(&mut sim, 0.2, 0);
    bare_rate(sc, 0.2)?;
    let slice = args.seconds / BARE_SLICES as f64;
    let mut rows = Vec::new();
    for round in 0..BARE_ROUNDS {
        let (mut closed_steps, mut closed_episodes, mut closed_s) = (0, 0, 0.0);
        let (mut bare_steps, mut bare_episodes, mut bare_s) = (0, 0, 0.0);
        for k in 0..BARE_SLICES {
            let (steps, elapsed, episodes) = measure(&mut sim, slice, 1 + k as u64);
            closed_steps += steps;
            closed_episodes += episodes;
            closed_s += elapsed;
            let (steps, episodes, elapsed) = bare_rate(sc, slice)?;
            bare_steps += steps;
            bare_episodes += episodes;
            bare_s += elapsed;
        }
        let closed = closed_steps as f64 / closed_s;
        let bare = bare_steps as f64 / bare_s;
        let row = BareRound {
            closed_steps,
            closed_episodes,
            closed_steps_per_s: closed,
            bare_steps,
            bare_episodes,
            bare_steps_per_s: bare,
            ratio: closed / bare,
        };
        if !args.json {
            outln!(
                "round {}: closed loop {closed:>10.0} steps/s ({:.0} steps an episode), bare loop {bare:>10.0} steps/s ({:.0} steps an episode): {:.2} of the bare loop",
                round + 1,
                closed_steps as f64 / closed_episodes.max(1) as f64,
                bare_steps as f64 / bare_episodes.max(1) as f64,
                row.ratio
            );
        }
        rows.push(row);
    }
    let mut ratios: Vec<f64> = rows.iter().map(|r| r.ratio).collect();
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "scenario": sc.name,
                "schedule": BARE_SCHEDULE,
                "rounds": rows.iter().map(|r| serde_json::json!({
                    "steps_per_s": r.closed_steps_per_s,
                    "steps": r.closed_steps,
                    "episodes": r.closed_episodes,
                    "bare_steps_per_s": r.bare_steps_per_s,
                    "bare_steps": r.bare_steps,
                    "bare_episodes": r.bare_episodes,
                    "ratio": r.ratio,
                })).collect::<Vec<_>>(),
                "median_ratio": median,
            })
        );
    } else {
        outln!("median: {median:.2} of the bare loop");
    }
    Ok(())
}

/// How `--bare` makes its two loops cast alike, as its output says.
const BARE_SCHEDULE: &str = "every sensor casts its rays every step in both loops, each reading used in the step it is cast (the closed loop's sensors without update jitter or latency, noise kept)";

/// One round of `--bare`.
struct BareRound {
    closed_steps: u64,
    closed_episodes: u64,
    closed_steps_per_s: f64,
    bare_steps: u64,
    bare_episodes: u64,
    bare_steps_per_s: f64,
    ratio: f64,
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
    if args.bare {
        if !args.json {
            outln!(
                "{}: the closed loop against a bare loop of the same model, casts and law, one core",
                sc.name
            );
            outln!("like for like: {BARE_SCHEDULE}");
        }
        return bare(args, &sc);
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use veer_assist::Reading;
    use veer_sim::operator::Operator;

    fn args() -> Args {
        Args {
            scenario: "course-fig4".into(),
            preset: None,
            seconds: 1.0,
            json: false,
            sweep: false,
            bare: true,
        }
    }

    #[test]
    fn like_for_like_every_sensor_is_read_every_step_as_the_bare_loop_casts() {
        let sc = like_for_like(&prepare(&args()).unwrap());
        let mut sim = Simulator::new(sc.setup.clone());
        let mut op = OnOff::default();
        sim.reset(1);
        let mut last: Vec<Reading> = sim.observation().readings().to_vec();
        let n = last.len();
        assert_eq!(n, 4);
        for step in 0..200 {
            let cmd = Operator::command(&mut op, sim.observation());
            let obs = sim.step(cmd);
            assert!(!obs.done, "step {step}");
            // In the corridor every sensor sees a wall; its noise makes each new sample
            // differ, so a reading that changes every step was cast that step and read at once.
            for (i, (r, was)) in obs.readings().iter().zip(&last).enumerate() {
                assert!(r.distance_m().is_some(), "step {step}, sensor {i}: {r:?}");
                assert_ne!(r, was, "step {step}, sensor {i}: not sampled");
            }
            last = obs.readings().to_vec();
        }
        // Without the jitter but with the datasheet's latency (5 ms over 1 ms periods),
        // every sample waits behind more than the sensor model keeps in flight: the assist
        // would never read one, and its law and guard would idle.
        let mut sc = prepare(&args()).unwrap();
        for s in &mut sc.setup.robot.sensors {
            s.model.update_jitter_s = 0.0;
        }
        let mut sim = Simulator::new(sc.setup);
        sim.reset(1);
        for _ in 0..200 {
            let cmd = Operator::command(&mut op, sim.observation());
            let obs = sim.step(cmd);
            assert!(obs.readings().iter().all(|r| *r == Reading::NoReturn));
        }
    }
}
