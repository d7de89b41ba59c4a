//! The closed loop as a whole: determinism, collisions, goals, mirror symmetry, steady
//! cornering through the full simulator, and the shipped scenarios.

use rayon::prelude::*;
use veer_assist::{Active, OperatorCommand, SensorMount};
use veer_sim::episode;
use veer_sim::geometry::{Shape, Vec2, World};
use veer_sim::operator::{Constant, OnOff, Operator};
use veer_sim::robot::Robot;
use veer_sim::scenario::Scenario;
use veer_sim::sim::{ContactMode, Goal, Pose, Setup, Simulator, Timing};

fn shipped(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(std::path::Path::new(&path)).unwrap()
}

fn open_ground(shapes: &[Shape], start: Pose) -> Setup {
    Setup {
        robot: Robot::default(),
        world: World::new(shapes),
        assist: None,
        start,
        goal: None,
        timing: Timing {
            duration_s: 10.0,
            ..Timing::default()
        },
        contact: ContactMode::End,
        track_clearance: true,
    }
}

fn wall(x0: f64, y0: f64, x1: f64, y1: f64) -> Shape {
    Shape::Segment {
        a: Vec2::new(x0, y0),
        b: Vec2::new(x1, y1),
    }
}

#[test]
fn shipped_scenarios_load() {
    for name in ["corridor-straight", "course-fig4", "open-loop-turn"] {
        let s = shipped(name);
        assert_eq!(s.name, name);
        assert_eq!(s.setup.robot.sensors.len(), 4);
    }
    assert!(shipped("course-fig4").setup.goal.is_some());
    assert!(shipped("open-loop-turn").setup.assist.is_none());
}

#[test]
fn same_seed_same_bytes_whatever_the_thread_count() {
    let sc = shipped("course-fig4");
    let run_all = |threads: usize| -> Vec<String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            (0..4u64)
                .into_par_iter()
                .map(|seed| {
                    let mut sim = Simulator::new(sc.setup.clone());
                    let mut op = OnOff::default();
                    let (_, t) =
                        episode::run(&mut sim, &mut op, seed, true).expect("the run is computed");
                    t.unwrap().to_csv()
                })
                .collect()
        })
    };
    let one = run_all(1);
    let two = run_all(2);
    assert_eq!(one, two);
    assert_eq!(one, run_all(2));
    // and the seed matters: sensor noise differs between seeds
    assert_ne!(one[0], one[1]);
}

#[test]
fn driving_into_a_wall_ends_the_run_at_the_contact() {
    // Wall across the path at x = 1.0; the front edge of the footprint is 0.15 m ahead
    // of the centre of gravity, so contact comes when the CG reaches x = 0.85.
    let setup = open_ground(&[wall(1.0, -1.0, 1.0, 1.0)], Pose::default());
    let mut sim = Simulator::new(setup);
    let mut op = Constant {
        steer_rad: 0.0,
        force_n: 0.5,
    };
    let (s, t) = episode::run(&mut sim, &mut op, 1, true).expect("the run is computed");
    assert!(s.collided && !s.reached_goal);
    let p = s.collision_point_m.unwrap();
    assert!((p[0] - 1.0).abs() < 1e-9, "{p:?}");
    let t = t.unwrap();
    let x = t.column("x_m").unwrap();
    let last = *x.last().unwrap();
    // The CG is at most one physics step of travel past 0.85 m.
    assert!((0.85..0.85 + 0.0006).contains(&last), "{last}");
    assert_eq!(t.column("contact").unwrap().last(), Some(&1.0));
}

#[test]
fn corner_hit_and_grazing() {
    // A post whose corner the robot's front-left corner clips.
    let post = Shape::Rect {
        centre: Vec2::new(1.0, 0.13),
        half_extents: Vec2::new(0.05, 0.05),
        angle_rad: 0.0,
    };
    let mut sim = Simulator::new(open_ground(&[post], Pose::default()));
    let (s, _) = episode::run(
        &mut sim,
        &mut Constant {
            steer_rad: 0.0,
            force_n: 0.5,
        },
        1,
        false,
    )
    .expect("the run is computed");
    assert!(s.collided);
    // A wall parallel to the path 1 mm beside the footprint's side: no contact.
    let side = 0.08 + 0.001;
    let mut sim = Simulator::new(open_ground(&[wall(-1.0, side, 5.0, side)], Pose::default()));
    let (s, _) = episode::run(
        &mut sim,
        &mut Constant {
            steer_rad: 0.0,
            force_n: 0.5,
        },
        1,
        false,
    )
    .expect("the run is computed");
    assert!(!s.collided, "{s:?}");
    assert!(
        (s.min_clearance_m.unwrap() - 0.001).abs() < 1e-9,
        "{:?}",
        s.min_clearance_m
    );
}

#[test]
fn contact_mode_stop_holds_the_robot_at_the_wall() {
    let mut setup = open_ground(&[wall(1.0, -1.0, 1.0, 1.0)], Pose::default());
    setup.contact = ContactMode::Stop;
    setup.timing.duration_s = 5.0;
    let mut sim = Simulator::new(setup);
    let (s, t) = episode::run(
        &mut sim,
        &mut Constant {
            steer_rad: 0.0,
            force_n: 0.5,
        },
        1,
        true,
    )
    .expect("the run is computed");
    assert!(s.collided);
    assert!(
        (s.sim_time_s - 5.0).abs() < 1e-9,
        "the run goes on: {}",
        s.sim_time_s
    );
    let x = t.unwrap().column("x_m").unwrap();
    let last = *x.last().unwrap();
    assert!(
        last < 0.85 && last > 0.84,
        "stopped short of the wall: {last}"
    );
}

#[test]
fn reaching_the_goal_ends_the_run() {
    let mut setup = open_ground(&[], Pose::default());
    setup.goal = Some(Goal {
        min_m: [1.0, -0.5],
        max_m: [1.5, 0.5],
    });
    let mut sim = Simulator::new(setup);
    let (s, _) =
        episode::run(&mut sim, &mut OnOff::default(), 1, false).expect("the run is computed");
    assert!(s.reached_goal && !s.collided);
    let t = s.time_to_goal_s.unwrap();
    assert!(t > 2.0 && t < 4.0, "{t}"); // about 1 m at up to 0.49 m/s from rest
    assert_eq!(s.sim_time_s, t);
}

#[test]
fn mirrored_world_and_inputs_give_the_mirrored_trajectory() {
    let sc = shipped("course-fig4");
    let mut setup = sc.setup.clone();
    // strong enough laws that the assist steers: table 1 steering x 200, brakes off
    let mut strong = sc.clone();
    strong.use_preset("paper-table1", 200.0, 0.0).unwrap();
    setup.assist = Some(strong.assist);
    let mut mirrored = setup.clone();
    mirrored.world = setup.world.mirrored_y();
    mirrored.goal = setup.goal.map(|g| Goal {
        min_m: [g.min_m[0], -g.max_m[1]],
        max_m: [g.max_m[0], -g.min_m[1]],
    });
    mirrored.start = Pose {
        x_m: setup.start.x_m,
        y_m: -setup.start.y_m,
        heading_rad: -setup.start.heading_rad,
    };
    for s in &mut mirrored.robot.sensors {
        s.mount = s.mount.mirrored();
    }
    let mirrored_mounts: Vec<SensorMount> =
        mirrored.robot.sensors.iter().map(|s| s.mount).collect();
    let configs: Vec<veer_assist::SensorConfig> = (0..4)
        .map(|i| {
            let c = *setup.assist.as_ref().unwrap().sensor(i).unwrap();
            veer_assist::SensorConfig {
                mount: mirrored_mounts[i],
                ..c
            }
        })
        .collect();
    mirrored.assist = Some(
        veer_sim::sim::SimAssist::new(&configs, *setup.assist.as_ref().unwrap().settings())
            .unwrap(),
    );

    struct Weave;
    impl Operator for Weave {
        fn command(&mut self, o: &veer_sim::sim::Observation) -> OperatorCommand {
            OperatorCommand {
                steer_rad: 0.1 * (2.0 * o.t_s).sin(),
                force_n: 0.45,
                stamp_s: o.t_s,
            }
        }
    }
    struct MirrorWeave;
    impl Operator for MirrorWeave {
        fn command(&mut self, o: &veer_sim::sim::Observation) -> OperatorCommand {
            OperatorCommand {
                steer_rad: -0.1 * (2.0 * o.t_s).sin(),
                force_n: 0.45,
                stamp_s: o.t_s,
            }
        }
    }
    let (_, a) =
        episode::run(&mut Simulator::new(setup), &mut Weave, 3, true).expect("the run is computed");
    let (_, b) = episode::run(&mut Simulator::new(mirrored), &mut MirrorWeave, 3, true)
        .expect("the run is computed");
    let (a, b) = (a.unwrap(), b.unwrap());
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 100);
    let (ya, yb) = (a.column("y_m").unwrap(), b.column("y_m").unwrap());
    let (xa, xb) = (a.column("x_m").unwrap(), b.column("x_m").unwrap());
    let (sa, sb) = (
        a.column("steer_rad").unwrap(),
        b.column("steer_rad").unwrap(),
    );
    for i in 0..a.len() {
        assert!((xa[i] - xb[i]).abs() < 1e-9, "row {i}");
        assert!(
            (ya[i] + yb[i]).abs() < 1e-9,
            "row {i}: {} vs {}",
            ya[i],
            yb[i]
        );
        if i == a.len() - 1 {
            // The final row commands nothing: its steering is empty in both.
            assert!(sa[i].is_nan() && sb[i].is_nan());
        } else {
            assert!((sa[i] + sb[i]).abs() < 1e-9, "row {i}");
        }
    }
    // the assist did steer on its own in this run
    let corr = a.column("steer_lf_rad").unwrap();
    assert!(corr.iter().any(|c| c.abs() > 1e-3));
}

#[test]
fn the_shipped_courses_are_driven_to_the_goal_by_the_assist_alone() {
    // The paper's worst case with the calibrated preset the scenarios ship with.
    for name in ["corridor-straight", "course-fig4"] {
        let sc = shipped(name);
        for seed in 0..3 {
            let mut sim = Simulator::new(sc.setup.clone());
            let (s, _) = episode::run(&mut sim, &mut OnOff::default(), seed, false)
                .expect("the run is computed");
            assert!(s.reached_goal && !s.collided, "{name} seed {seed}: {s:?}");
        }
    }
}

#[test]
fn open_loop_turn_settles_on_the_single_track_circle() {
    let sc = shipped("open-loop-turn");
    let mut sim = Simulator::new(sc.setup.clone());
    let mut op = sc.operator.build(&sc.path_m).unwrap();
    let (s, t) = episode::run(&mut sim, op.as_mut(), 1, true).expect("the run is computed");
    assert!(!s.collided && (s.sim_time_s - 20.0).abs() < 1e-9);
    let t = t.unwrap();
    let (u, r) = (
        t.column("ux_mps").unwrap(),
        t.column("yaw_rate_radps").unwrap(),
    );
    let (u_end, r_end) = (*u.last().unwrap(), *r.last().unwrap());
    // top speed (0.30 - 0.05) / 1.0 = 0.25 m/s; yaw rate u delta / (l + K u^2)
    let p = sc.setup.robot.vehicle;
    assert!((u_end - 0.25).abs() < 0.01 * 0.25, "{u_end}");
    let expected = p.steady_state_yaw_rate_radps(u_end, 0.10);
    assert!(
        (r_end / expected - 1.0).abs() < 0.01,
        "{r_end} vs {expected}"
    );
}

#[test]
fn table1_gains_in_si_units_brake_the_robot_to_a_standstill_in_the_corridor() {
    // Four sensors see walls 0.17-0.37 m away; the braking sum of eq. 29 with Table 1's
    // beta (0.4, 0.5 N m^(1/3)) is above the 0.54 N full-forward force: the robot never moves.
    let mut sc = shipped("corridor-straight");
    sc.use_preset("paper-table1", 1.0, 1.0).unwrap();
    let mut sim = Simulator::new(sc.setup.clone());
    let (s, t) =
        episode::run(&mut sim, &mut OnOff::default(), 1, true).expect("the run is computed");
    assert!(!s.reached_goal && !s.collided);
    let x = t.unwrap().column("x_m").unwrap();
    assert!((x.last().unwrap() - sc.setup.start.x_m).abs() < 1e-3);
}

/// A stiff vehicle (cornering stiffness 3000 N/rad, 200 times the paper's) runs correctly at
/// the default 1 ms step: the simulator sub-steps the integration (here 46 RK4 steps per
/// physics step), and the run agrees with one at a 0.1 ms step. Without sub-stepping the
/// 1 ms run went unstable (it once reached the goal at 2.3 times the top speed).
#[test]
fn a_stiff_vehicle_is_integrated_stably_at_the_default_step() {
    let run = |dt_s: f64| {
        let mut sc = shipped("corridor-straight");
        sc.setup.robot.vehicle.cf_n_per_rad = 3000.0;
        sc.setup.robot.vehicle.cr_n_per_rad = 3000.0;
        sc.setup.timing.physics_dt_s = dt_s;
        let mut sim = Simulator::new(sc.setup.clone());
        let k = sim.integration_steps();
        let (s, t) =
            episode::run(&mut sim, &mut OnOff::default(), 1, true).expect("the run is computed");
        let t = t.unwrap();
        let top = t
            .column("ux_mps")
            .unwrap()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        (s.time_to_goal_s.expect("reaches the goal"), top, k)
    };
    let (coarse, top, k) = run(0.001);
    let (fine, _, _) = run(0.0001);
    assert!(k > 1, "{k} sub-steps");
    assert!(
        (coarse - fine).abs() <= 0.02 * fine,
        "{coarse} s vs {fine} s"
    );
    let top_speed = shipped("corridor-straight")
        .setup
        .robot
        .vehicle
        .top_speed_mps(0.5405)
        .unwrap();
    assert!(
        top <= top_speed + 1e-3,
        "{top} m/s beyond the top speed {top_speed}"
    );
}

/// A run the simulator cannot compute has no summary: a start pose that is not finite
/// (possible only for a setup built in code; scenario files refuse it) ends the run with
/// a failure that names the likely parameters.
#[test]
fn a_state_that_is_not_finite_is_an_error_not_a_result() {
    let mut setup = open_ground(&[], Pose::default());
    setup.start.x_m = f64::NAN;
    let mut sim = Simulator::new(setup);
    let err = episode::run(&mut sim, &mut OnOff::default(), 1, false).unwrap_err();
    assert!(err.message.contains("not finite"), "{err}");
    assert!(err.to_string().contains("robot.vehicle"), "{err}");
    assert!(sim.observation().done);
}

/// A trajectory row holds what the assist read and what it made of it in the same cycle:
/// on every row of a run on Fig. 4 with the calibrated preset (ideal sensors, no range
/// guard, so the law sees the reading itself), each sensor's steering contribution is eq.
/// 28 of that row's reading, signed by eq. 11 (left sensors steer right), and its braking
/// contribution is eq. 29 of it; the applied steering is the operator's plus the capped sum
/// (eq. 11). Rows that paired a reading with the previous cycle's corrections failed this.
#[test]
fn each_trajectory_row_obeys_the_law_on_its_own_readings() {
    let path = format!(
        "{}/../../scenarios/course-fig4.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[robot.sensor_model]\nbase = \"idealised\"\n[assist.range_guard]\nenabled = false\n";
    let sc = Scenario::parse(&text, "fig4", "fig4").unwrap();
    let preset = veer_presets::by_name("veer-calibrated").unwrap();
    let mut sim = Simulator::new(sc.setup.clone());
    let (_, t) =
        episode::run(&mut sim, &mut OnOff::default(), 5, true).expect("the run is computed");
    let t = t.unwrap();
    let col = |name: &str| t.columns.iter().position(|c| c == name).unwrap();
    let (steer_op, steer) = (col("steer_operator_rad"), col("steer_rad"));
    let mut checked = 0;
    for i in 0..t.len() - 1 {
        let row = t.row(i);
        let mut sum = 0.0;
        for (k, s) in sc.setup.robot.sensors.iter().enumerate() {
            let d = row[col(&format!("range_{}_m", s.name))];
            let g = row[col(&format!("steer_{}_rad", s.name))];
            let h = row[col(&format!("brake_{}_n", s.name))];
            sum += g;
            let law = preset.sensors[k];
            if d.is_finite() && d >= s.mount.range_min_m && d <= s.mount.range_max_m {
                let sign = if s.mount.side == veer_assist::Side::Left {
                    -1.0
                } else {
                    1.0
                };
                let want_g = sign * law.steer.value(d, s.mount.range_max_m);
                let want_h = law.brake.value(d, s.mount.range_max_m);
                assert!(
                    (g - want_g).abs() <= 1e-12,
                    "row {i} {}: {g} vs eq. 28 {want_g}",
                    s.name
                );
                assert!(
                    (h - want_h).abs() <= 1e-12,
                    "row {i} {}: {h} vs eq. 29 {want_h}",
                    s.name
                );
                checked += 1;
            }
        }
        let cap = preset.settings.limits.correction_max_rad;
        let want = row[steer_op] + sum.clamp(-cap, cap);
        let lim = preset.settings.limits.steer_max_rad;
        assert!(
            (row[steer] - want.clamp(-lim, lim)).abs() <= 1e-12,
            "row {i}: steering"
        );
    }
    assert!(checked > 1000, "only {checked} readings in range");
    // The last row is the final state: nothing is commanded after it.
    assert!(t.row(t.len() - 1)[steer].is_nan());
}

/// The motor saturates whether or not the assist is on: an operator pushing 1e6 N with the
/// assist off gets the motor's largest force, and the robot no more than its top speed.
#[test]
fn the_motor_saturates_with_the_assist_off() {
    let mut setup = open_ground(&[], Pose::default());
    setup.timing.duration_s = 20.0;
    let v = setup.robot.vehicle;
    let mut sim = Simulator::new(setup);
    let mut op = Constant {
        steer_rad: 0.0,
        force_n: 1e6,
    };
    let (_, t) = episode::run(&mut sim, &mut op, 1, true).expect("the run is computed");
    let t = t.unwrap();
    let force = t.column("force_n").unwrap();
    assert!(
        force
            .iter()
            .filter(|f| f.is_finite())
            .all(|&f| f == v.force_max_n)
    );
    let top = v.top_speed_mps(v.force_max_n).unwrap();
    let fastest = t.column("ux_mps").unwrap().into_iter().fold(0.0, f64::max);
    assert!(
        fastest <= top + 1e-9 && fastest > 0.9 * top,
        "{fastest} vs {top}"
    );
}

#[test]
fn a_faulted_run_shares_every_other_random_draw_with_the_run_without_the_fault() {
    // Assist off and a constant command: the path does not depend on the readings, so a
    // reading that differs between the two runs can only come from a shifted random stream.
    let corridor = [wall(-1.0, 0.25, 10.0, 0.25), wall(-1.0, -0.3, 10.0, -0.3)];
    let base = open_ground(&corridor, Pose::default());
    let mut faulted = base.clone();
    faulted.robot.sensors[0].model.faults.dropout_probability = 0.2;
    faulted.robot.sensors[1].model.faults.stuck_rate_per_s = 0.5;
    faulted.robot.sensors[1].model.faults.stuck_duration_s = 1.0;
    faulted.robot.sensors[2].model.faults.dead = true;
    faulted.robot.odometry.invalid_from_s = Some(1.0);
    faulted.robot.odometry.invalid_for_s = 1.0;
    let run = |setup: Setup| {
        let mut sim = Simulator::new(setup);
        sim.reset(7);
        let mut rows = Vec::new();
        for _ in 0..400 {
            let t = sim.observation().t_s;
            let o = sim.step(OperatorCommand {
                steer_rad: 0.0,
                force_n: 0.3,
                stamp_s: t,
            });
            rows.push((t, o.readings, o.odometry_mps));
        }
        rows
    };
    let (a, b) = (run(base), run(faulted));
    let (mut dropped, mut stuck, mut hidden) = (0, 0, 0);
    for ((t, ra, va), (_, rb, vb)) in a.iter().zip(&b) {
        // The fault-free sensor reads the very same bits.
        assert_eq!(ra[3], rb[3], "t = {t}");
        // The dropping sensor: the same reading or a lost one.
        if ra[0] != rb[0] {
            assert_eq!(rb[0], veer_assist::Reading::NoReturn, "t = {t}");
            dropped += 1;
        }
        stuck += usize::from(ra[1] != rb[1]);
        assert_eq!(rb[2], veer_assist::Reading::NoReturn, "t = {t}");
        // Odometry (read at the step's start): hidden in its window, the same outside it.
        if (1.0..2.0).contains(t) {
            assert!(vb.is_nan(), "t = {t}");
            hidden += 1;
        } else {
            assert_eq!(va.to_bits(), vb.to_bits(), "t = {t}");
        }
    }
    // Each fault acted (the test is not vacuous).
    assert!(
        dropped > 10 && stuck > 10 && hidden > 90,
        "{dropped} {stuck} {hidden}"
    );
}

#[test]
fn a_power_up_with_the_stick_held_does_not_move_until_it_is_neutral() {
    // Every preset, on the course the experiment starts: switched on with the stick held
    // forward, the robot stays where it is; once the stick has been neutral, the same push
    // drives it. A reset (a trial, armed before its clock starts) drives from the first
    // step.
    let push = |t_s: f64| OperatorCommand {
        steer_rad: 0.1,
        force_n: 0.5,
        stamp_s: t_s,
    };
    for name in veer_presets::NAMES {
        let mut sc = shipped("course-fig4");
        // Table 1 read in SI units brakes harder than any push between these walls (both
        // at 0.27 m): a twentieth of its braking lets the robot move.
        let brake_scale = if *name == "paper-table1" { 0.05 } else { 1.0 };
        sc.use_preset(name, 1.0, brake_scale).unwrap();
        let mut sim = Simulator::new(sc.setup.clone());
        let start = sim.reset_unarmed(3).state;
        for _ in 0..200 {
            let t = sim.observation().t_s;
            let o = sim.step(push(t));
            let out = o.assist.expect("the assist is on");
            assert!(out.active.contains(Active::WATCHDOG), "{name} at {t}");
            assert_eq!((o.force_n, o.state.ux_mps), (0.0, 0.0), "{name} at {t}");
            assert_eq!((o.state.x_m, o.state.y_m), (start.x_m, start.y_m), "{name}");
        }
        let t = sim.observation().t_s;
        let o = sim.step(OperatorCommand::idle(t));
        assert!(
            !o.assist.unwrap().active.contains(Active::WATCHDOG),
            "{name}"
        );
        for _ in 0..100 {
            let t = sim.observation().t_s;
            sim.step(push(t));
        }
        let moved_m = sim.observation().state.x_m - start.x_m;
        assert!(
            moved_m > 0.05,
            "{name}: {moved_m} m after the neutral stick"
        );

        let o = sim.reset(3);
        assert_eq!(o.state.x_m, start.x_m);
        let o = sim.step(push(0.0));
        assert!(
            o.force_n > 0.0,
            "{name}: a trial drives at once: {}",
            o.force_n
        );
    }
}
