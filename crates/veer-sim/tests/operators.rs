//! The human-like operator and the replay operator, tested through the public API:
//! delay, noise, lapses, the joystick's voltages, replays, determinism, and the ordering of
//! the built-in operators on course-fig4 with the assist off.

use std::path::Path;
use veer_assist::{Joystick, OperatorCommand};
use veer_sim::episode;
use veer_sim::operator::human::{self, Human, HumanParams};
use veer_sim::operator::{Operator, Replay};
use veer_sim::scenario::Scenario;
use veer_sim::sim::{Observation, Simulator};

const COURSE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/course-fig4.toml"
);
const STRAIGHT: [[f64; 2]; 2] = [[-1.0, 0.0], [100.0, 0.0]];
const DT_S: f64 = 0.01;

fn course() -> Scenario {
    let mut s = Scenario::load(Path::new(COURSE)).expect("course-fig4 loads");
    s.set_assist(false);
    s
}

/// An observation to edit by hand: the simulator's first one.
fn blank_obs() -> Observation {
    Simulator::new(course().setup).observation().clone()
}

/// A driver without noise, lapses or speed control: only the steering model.
fn quiet() -> HumanParams {
    HumanParams {
        steer_noise_std_v: 0.0,
        force_noise_std_v: 0.0,
        lapse_rate_per_s: 0.0,
        speed_kp_n_per_mps: 0.0,
        speed_ki_n_per_m: 0.0,
        ..HumanParams::default()
    }
}

#[test]
fn delay_shows_as_a_lag_of_the_steering() {
    // The robot stands on a straight path; at t = 1 s it appears 0.1 m to the left. The
    // steering must not move before 1 s + delay and must move at the first step after it.
    for delay_s in [0.0, 0.13, 0.3, 0.45] {
        let mut h = Human::new(HumanParams { delay_s, ..quiet() }, &STRAIGHT).unwrap();
        h.reset(1);
        let mut obs = blank_obs();
        let mut first_move = None;
        let mut base = None;
        for k in 0..300 {
            obs.t_s = k as f64 * DT_S;
            obs.state.y_m = if obs.t_s >= 1.0 - 1e-9 { 0.1 } else { 0.0 };
            let c = h.command(&obs);
            if obs.t_s > delay_s + 0.05 && base.is_none() {
                base = Some(c.steer_rad);
            }
            if let Some(b) = base
                && first_move.is_none()
                && (c.steer_rad - b).abs() > 1e-6
            {
                first_move = Some(obs.t_s);
            }
        }
        let t = first_move.expect("the steering responds");
        let lag = t - 1.0;
        assert!(
            lag >= delay_s - 1e-9 && lag <= delay_s + DT_S + 1e-9,
            "delay {delay_s}: lag {lag}"
        );
        // And it steers back toward the path (to the right, negative).
        assert!(h.command(&obs).steer_rad < 0.0);
    }
}

/// Runs a driver with zero gains against a still robot and returns `V_s - V_0`.
fn steer_noise(std_v: f64, corner_hz: f64, seconds: f64, seed: u64) -> Vec<f64> {
    let mut h = Human::new(
        HumanParams {
            k_far: 0.0,
            k_near: 0.0,
            k_i_per_s: 0.0,
            delay_s: 0.0,
            steer_noise_std_v: std_v,
            steer_noise_corner_hz: corner_hz,
            ..quiet()
        },
        &STRAIGHT,
    )
    .unwrap();
    h.reset(seed);
    let mut obs = blank_obs();
    let v0 = Joystick::default().v0_v();
    (0..(seconds / DT_S) as usize)
        .map(|k| {
            obs.t_s = k as f64 * DT_S;
            h.command(&obs);
            h.voltages_v().0 - v0
        })
        .collect()
}

#[test]
fn noise_has_the_set_spread_and_corner_frequency() {
    for (std_v, fc) in [(0.3, 0.5), (0.5, 2.0)] {
        let x = steer_noise(std_v, fc, 1500.0, 11);
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let std = var.sqrt();
        assert!((std / std_v - 1.0).abs() < 0.1, "std {std} for {std_v}");
        // First-order low pass: autocorrelation exp(-2 pi f_c tau), e^-1 at 1/(2 pi f_c).
        let lag = (1.0 / (2.0 * std::f64::consts::PI * fc) / DT_S).round() as usize;
        let r = x
            .iter()
            .zip(&x[lag..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / (x.len() - lag) as f64
            / var;
        let expect = (-(lag as f64) * DT_S * 2.0 * std::f64::consts::PI * fc).exp();
        assert!(
            (r - expect).abs() < 0.06,
            "fc {fc}: r({lag}) = {r}, expected {expect}"
        );
        // Not white: neighbouring samples are strongly correlated.
        let r1 = x
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / n
            / var;
        assert!(r1 > 0.85, "r1 {r1}");
    }
}

#[test]
fn lapses_hold_the_stick() {
    let mut h = Human::new(
        HumanParams {
            lapse_rate_per_s: 1.0,
            lapse_mean_s: 0.5,
            steer_noise_std_v: 0.3,
            force_noise_std_v: 0.3,
            delay_s: 0.1,
            ..HumanParams::default()
        },
        &STRAIGHT,
    )
    .unwrap();
    h.reset(5);
    let mut obs = blank_obs();
    let (mut prev, mut lapse_steps, mut lapses, mut was) = (h.voltages_v(), 0, 0, false);
    let mut moved_outside = 0;
    for k in 0..20_000 {
        obs.t_s = k as f64 * DT_S;
        obs.state.y_m = 0.05 * (obs.t_s * 0.7).sin();
        let c = h.command(&obs);
        let v = h.voltages_v();
        assert_eq!(c, Joystick::default().command(v.0, v.1, obs.t_s));
        if h.in_lapse() {
            assert_eq!(v, prev, "t {}: the stick moved during a lapse", obs.t_s);
            lapse_steps += 1;
            if !was {
                lapses += 1;
            }
        } else if v != prev {
            moved_outside += 1;
        }
        was = h.in_lapse();
        prev = v;
    }
    // 200 s at 1 lapse/s of 0.5 s: about a third of the time lapsing (rate per attentive s).
    let frac = lapse_steps as f64 / 20_000.0;
    assert!(
        lapses > 100 && (0.25..0.42).contains(&frac),
        "{lapses} lapses, {frac}"
    );
    assert!(moved_outside > 5_000);
}

#[test]
fn voltages_stay_in_range_and_on_the_adc_grid() {
    let mut sc = course();
    let p = HumanParams {
        steer_noise_std_v: 2.0, // drives the stick into both stops
        force_noise_std_v: 2.0,
        adc_bits: 8,
        ..human::named("operator-6").unwrap()
    };
    let q = p.adc_step_v();
    let mut h = Human::new(p, &sc.path_m).unwrap();
    sc.setup.timing.duration_s = 20.0;
    sc.setup.contact = veer_sim::sim::ContactMode::Stop;
    let mut sim = Simulator::new(sc.setup.clone());
    h.reset(2);
    sim.reset(2);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    while !sim.observation().done {
        let c = h.command(sim.observation());
        let (vs, vf) = h.voltages_v();
        for v in [vs, vf] {
            assert!((0.0..=5.0).contains(&v), "{v}");
            assert!(((v / q) - (v / q).round()).abs() < 1e-9, "{v} off the grid");
            lo = lo.min(v);
            hi = hi.max(v);
        }
        assert_eq!(c, Joystick::default().command(vs, vf, c.stamp_s));
        sim.step(c);
    }
    assert!(lo == 0.0 && hi == 5.0, "{lo} {hi}");
}

/// An operator that remembers what another one commanded.
struct Recorder<'a> {
    inner: &'a mut Human,
    rows: Vec<(OperatorCommand, (f64, f64))>,
}

impl Operator for Recorder<'_> {
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
    }
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        let c = self.inner.command(obs);
        self.rows.push((c, self.inner.voltages_v()));
        c
    }
}

struct Logger<O: Operator>(O, Vec<OperatorCommand>);
impl<O: Operator> Operator for Logger<O> {
    fn reset(&mut self, seed: u64) {
        self.0.reset(seed);
    }
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        let c = self.0.command(obs);
        self.1.push(c);
        c
    }
}

#[test]
fn replay_reproduces_a_recorded_drive() {
    let sc = course();
    let mut h = Human::new(human::named("operator-3").unwrap(), &sc.path_m).unwrap();
    let mut rec = Recorder {
        inner: &mut h,
        rows: Vec::new(),
    };
    let mut sim = Simulator::new(sc.setup.clone());
    let (summary, _) = episode::run(&mut sim, &mut rec, 4, false).expect("the run is computed");
    let rows = rec.rows;
    assert!(rows.len() > 100);

    let mut by_cmd = String::from("t_s,note,steer_rad,force_n\n");
    let mut by_volt = String::from("t_s,v_s_v,v_f_v,extra\n");
    for (c, (vs, vf)) in &rows {
        by_cmd.push_str(&format!("{},x,{},{}\n", c.stamp_s, c.steer_rad, c.force_n));
        by_volt.push_str(&format!("{},{vs},{vf},\n", c.stamp_s));
    }
    for text in [&by_cmd, &by_volt] {
        let replay = Replay::from_csv_text(text).unwrap();
        let mut log = Logger(replay, Vec::new());
        let mut sim = Simulator::new(sc.setup.clone());
        let (again, _) = episode::run(&mut sim, &mut log, 4, false).expect("the run is computed");
        assert_eq!(log.1.len(), rows.len());
        for (a, (b, _)) in log.1.iter().zip(&rows) {
            assert_eq!(a, b, "replayed command differs");
        }
        assert_eq!(again, summary);
    }
    // After the last row the last command is held.
    let r = Replay::from_csv_text(&by_cmd).unwrap();
    let last = rows.last().unwrap().0;
    let held = r.command_at(last.stamp_s + 100.0);
    assert_eq!(
        (held.steer_rad, held.force_n),
        (last.steer_rad, last.force_n)
    );
}

#[test]
fn replay_rejects_malformed_csv_with_the_line() {
    let e = Replay::from_csv_text_named(
        "t_s,steer_rad,force_n\n0,0,0.1\n0.01,0,0.1\n0.02,0.1,fast\n",
        "drive.csv",
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "drive.csv:4: column `force_n`: not a number (`fast`)"
    );
    let e = Replay::from_csv_text("time,steer_rad,force_n\n0,0,0\n").unwrap_err();
    assert_eq!(e.line, Some(1));
    assert!(e.message.contains("t_s"), "{e}");
    let dir = std::env::temp_dir().join(format!("veer-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.csv");
    std::fs::write(&f, "t_s,v_s_v,v_f_v\n0,2.65,2.65\n0.1,,2.65\n").unwrap();
    let e = Replay::from_file(&f).unwrap_err();
    assert_eq!(e.to_string(), "bad.csv:3: column `v_s_v`: empty");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn same_seed_same_commands() {
    let sc = course();
    let run = |seed| {
        let h = Human::new(human::named("operator-5").unwrap(), &sc.path_m).unwrap();
        let mut log = Logger(h, Vec::new());
        let mut sim = Simulator::new(sc.setup.clone());
        episode::run(&mut sim, &mut log, seed, false).expect("the run is computed");
        // And again with the same operator object: reset must restore everything.
        let first = std::mem::take(&mut log.1);
        episode::run(&mut sim, &mut log, seed, false).expect("the run is computed");
        assert_eq!(first, log.1, "a reset operator repeats itself");
        first
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn scenario_builds_human_and_replay_operators() {
    let text = std::fs::read_to_string(COURSE).unwrap();
    let human_text = text.replace(
        "kind = \"on-off\"",
        "kind = \"human\"\nname = \"operator-2\"\nhuman = { delay_s = 0.31, adc_bits = 12 }",
    );
    let sc = Scenario::parse(&human_text, "c.toml", "c").unwrap();
    let p = sc.operator.human_params().unwrap();
    assert_eq!(p.delay_s, 0.31);
    assert_eq!(p.adc_bits, 12);
    assert_eq!(p.k_far, human::named("operator-2").unwrap().k_far);
    assert!(sc.operator.build(&sc.path_m).is_ok());
    assert!(sc.operator.build(&[]).is_err());

    let bad = human_text.replace("delay_s = 0.31", "delay_ms = 310");
    let e = Scenario::parse(&bad, "c.toml", "c").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("operator.human.delay_ms"), "{e}");
    assert!(e.message.contains("delay_ms"), "{e}");
    let bad = human_text.replace("delay_s = 0.31", "delay_s = -1.0");
    let e = Scenario::parse(&bad, "c.toml", "c").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("operator.human.delay_s"), "{e}");
    assert!(e.line.is_some(), "{e}");
    let bad = human_text.replace("operator-2", "operator-9");
    let e = Scenario::parse(&bad, "c.toml", "c").unwrap_err();
    assert_eq!(e.field.as_deref(), Some("operator.name"), "{e}");

    // A replay file is found beside the scenario file.
    let dir = std::env::temp_dir().join(format!("veer-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("drive.csv"), "t_s,steer_rad,force_n\n0,0.05,0.4\n").unwrap();
    let replay_text = text.replace(
        "kind = \"on-off\"",
        "kind = \"replay\"\nfile = \"drive.csv\"",
    );
    std::fs::write(dir.join("s.toml"), &replay_text).unwrap();
    let sc = Scenario::load(&dir.join("s.toml")).unwrap();
    let mut op = sc.operator.build(&sc.path_m).unwrap();
    let c = op.command(&blank_obs());
    assert_eq!((c.steer_rad, c.force_n), (0.05, 0.4));
    let e = Scenario::parse(
        &text.replace("kind = \"on-off\"", "kind = \"replay\""),
        "c",
        "c",
    )
    .unwrap_err();
    assert_eq!(e.field.as_deref(), Some("operator.file"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Manual protocol on course-fig4: `(collisions, trials, mean time to goal of the
/// successful trials)` over `seeds` independent trials.
fn manual_outcomes(p: HumanParams, seeds: std::ops::Range<u64>) -> (usize, usize, f64) {
    let sc = course();
    let mut h = Human::new(p, &sc.path_m).unwrap();
    let mut sim = Simulator::new(sc.setup.clone());
    let (mut coll, mut n, mut times) = (0, 0, Vec::new());
    for seed in seeds {
        let (s, _) = episode::run(&mut sim, &mut h, seed, false).expect("the run is computed");
        n += 1;
        if s.collided {
            coll += 1;
        } else if let Some(t) = s.time_to_goal_s {
            times.push(t);
        }
    }
    let mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
    (coll, n, mean)
}

#[test]
fn unskilled_operators_collide_more_than_skilled_ones() {
    let skilled = manual_outcomes(human::named("operator-1").unwrap(), 0..10);
    let unskilled = manual_outcomes(human::named("operator-6").unwrap(), 0..10);
    assert!(
        unskilled.0 >= skilled.0 + 3,
        "skilled {skilled:?}, unskilled {unskilled:?}"
    );
    assert!(
        skilled.0 <= 4,
        "the skilled operator usually reaches the goal: {skilled:?}"
    );
    assert!((8.5..11.5).contains(&skilled.2), "time to goal {skilled:?}");
}

/// Prints the manual outcomes of every built-in operator (`cargo test -p veer-sim --test
/// operators -- --ignored --nocapture`).
#[test]
#[ignore]
fn print_manual_outcomes() {
    for name in human::NAMES {
        let (c, n, t) = manual_outcomes(human::named(name).unwrap(), 0..20);
        println!("{name}: {c}/{n} collided, mean time to goal {t:.2} s");
    }
}
