//! Integration tests of the assist: values by hand from eq. 11-14 and 28-31, the laws the
//! controller must obey for any input (proptest), and a control step that allocates nothing.
#![allow(unsafe_code)] // the counting allocator below

use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use veer_assist::*;

// ---------------------------------------------------------------- counting allocator
struct Counting;
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn count_allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|a| a.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get)
}

// ---------------------------------------------------------------- helpers
const LF: usize = 0; // sensor order of the presets: left front, left rear, right front, right rear
const RF: usize = 2;
const RR: usize = 3;

fn op(steer_rad: f64, force_n: f64) -> OperatorCommand {
    OperatorCommand {
        steer_rad,
        force_n,
        stamp_s: 0.0,
    }
}

fn free() -> [Reading; 4] {
    [Reading::NoReturn; 4]
}

/// One step on a copy of `assist` with its safety memory as built (clean) and armed: the law
/// alone. Arming is a neutral stick at the same instant on the same readings and speed (the
/// assist starts held until it has seen one).
fn once<const N: usize>(
    assist: &Assist<N>,
    now_s: f64,
    op: &OperatorCommand,
    r: &[Reading],
    speed_mps: f64,
) -> AssistOutput<N> {
    let mut a = *assist;
    a.step(now_s, &OperatorCommand::idle(now_s), r, speed_mps);
    a.step(now_s, op, r, speed_mps)
}

/// `assist` armed by a neutral stick at `now_s`, on `r`, at rest.
fn arm<const N: usize>(assist: &mut Assist<N>, now_s: f64, r: &[Reading]) {
    let out = assist.step(now_s, &OperatorCommand::idle(now_s), r, 0.0);
    assert!(!out.active.contains(Active::WATCHDOG));
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

// ---------------------------------------------------------------- by hand
#[test]
fn table1_root_law_by_hand() {
    let assist = preset::PAPER_TABLE1.build::<4>().unwrap();
    // Right front sensor at 0.125 m: cbrt(0.125) = 0.5, so
    //   g = alpha_1 / 0.5 = 2.0e-3 / 0.5 = 4.0e-3 rad   (eq. 28, steers left: +)
    //   h = beta_1 / 0.5  = 0.4 / 0.5    = 0.8 N        (eq. 29)
    // eq. 11: delta = 0 + 4.0e-3 = 4.0e-3 rad; eq. 12: f = 0.5 - 0.8 = -0.3 N.
    let mut r = free();
    r[RF] = Reading::Distance(0.125);
    let out = once(&assist, 0.0, &op(0.0, 0.5), &r, 0.3);
    assert!(close(out.steer_rad, 4.0e-3));
    assert!(close(out.force_n, -0.3));
    assert!(close(out.contributions[RF].brake_n, 0.8));
    assert_eq!(out.contributions[RF].status, SensorStatus::Measured);

    // Add the right rear sensor at 0.216 m: cbrt(0.216) = 0.6,
    //   g = 4.6e-3 / 0.6 = 7.6667e-3 rad, h = 0.5 / 0.6 = 0.8333 N.
    // Steering 4.0e-3 + 7.6667e-3 = 1.16667e-2 rad; braking 0.8 + 0.8333 = 1.6333 N, within
    // the 3.0 N brake limit: f = 0.5 - 1.6333 = -1.1333 N.
    r[RR] = Reading::Distance(0.216);
    let out = once(&assist, 0.0, &op(0.0, 0.5), &r, 0.3);
    assert!(close(out.steer_rad, 4.0e-3 + 4.6e-3 / 0.6));
    assert!(close(out.force_n, 0.5 - 0.8 - 0.5 / 0.6));
    assert!(!out.active.contains(Active::BRAKE_LIMIT));
    // And both left sensors at 0.125 m as well: 0.8 + 1.0 N more, 3.4333 N in all, over the
    // limit: f = 0.5 - 3.0 = -2.5 N; the left front's steering (-4.0e-3) cancels the right
    // front's, the left rear's (-4.6e-3 / 0.5) is more than the right rear's.
    r[LF] = Reading::Distance(0.125);
    r[1] = Reading::Distance(0.125);
    let out = once(&assist, 0.0, &op(0.0, 0.5), &r, 0.3);
    assert!(close(out.steer_rad, 4.6e-3 / 0.6 - 4.6e-3 / 0.5));
    assert!(close(out.force_n, -2.5));
    assert!(out.active.contains(Active::BRAKE_LIMIT));

    // The same wall on the left front steers right by the same amount (eq. 11, minus sign).
    let mut l = free();
    l[LF] = Reading::Distance(0.125);
    let out = once(&assist, 0.0, &op(0.1, 0.5), &l, 0.3);
    assert!(close(out.steer_rad, 0.1 - 4.0e-3));
}

fn linear_assist(settings: Settings) -> Assist<4> {
    // eq. 13 with p = 2 rad/m, q = 0.6 rad; eq. 14 with p-hat = 1 N/m, q-hat = 0.5 N.
    let law = (
        Shaping::Linear { p: 2.0, q: 0.6 },
        Shaping::Linear { p: 1.0, q: 0.5 },
    );
    Assist::new(&preset::default_layout(law, law), settings).unwrap()
}

#[test]
fn linear_law_by_hand() {
    let assist = linear_assist(Settings::default());
    // Left front at 0.1 m: g = 0.6 - 2 * 0.1 = 0.4 rad (steers right: -0.4),
    //                      h = 0.5 - 1 * 0.1 = 0.4 N.
    // Right front at 0.25 m: g = 0.6 - 0.5 = 0.1 rad, h = 0.5 - 0.25 = 0.25 N.
    // eq. 11: delta = 0.05 + 0.1 - 0.4 = -0.25 rad; eq. 12: f = 0.3 - 0.4 - 0.25 = -0.35 N.
    let mut r = free();
    r[LF] = Reading::Distance(0.1);
    r[RF] = Reading::Distance(0.25);
    let out = once(&assist, 0.0, &op(0.05, 0.3), &r, 0.5);
    assert!(close(out.steer_rad, -0.25), "{}", out.steer_rad);
    assert!(close(out.force_n, -0.35), "{}", out.force_n);
    // Far away the linear law is zero, never negative: at 0.5 m, 0.6 - 1.0 < 0 -> 0.
    r[LF] = Reading::Distance(0.5);
    r[RF] = Reading::NoReturn;
    let out = once(&assist, 0.0, &op(0.05, 0.3), &r, 0.5);
    assert!(close(out.steer_rad, 0.05) && close(out.force_n, 0.3));
}

#[test]
fn range_window_is_applied() {
    let assist = preset::PAPER_TABLE1.build::<4>().unwrap();
    // 0.05 m is below the 0.10 m minimum: used as 0.10 m.
    let mut r = free();
    r[RF] = Reading::Distance(0.05);
    let out = once(&assist, 0.0, &op(0.0, 0.0), &r, 0.3);
    assert_eq!(out.contributions[RF].status, SensorStatus::ClampedToMin);
    assert!(close(out.steer_rad, 2.0e-3 / libm::cbrt(0.10)));
    // 0.9 m is beyond the 0.80 m maximum: no return.
    r[RF] = Reading::Distance(0.9);
    let out = once(&assist, 0.0, &op(0.0, 0.0), &r, 0.3);
    assert_eq!(out.steer_rad, 0.0);
    assert_eq!(out.contributions[RF].status, SensorStatus::NoReturn);
}

#[test]
fn fault_policies() {
    let mut r = free();
    r[RF] = Reading::from_distance_m(f64::NAN);
    for (policy, steers, stops) in [
        (FaultPolicy::Ignore, false, false),
        (FaultPolicy::ObstacleAtMinRange, true, false),
        (FaultPolicy::Stop, false, true),
    ] {
        let settings = Settings {
            fault_policy: policy,
            ..Settings::default()
        };
        let assist = Assist::<4>::new(&preset::PAPER_TABLE1.sensors, settings).unwrap();
        let out = once(&assist, 0.0, &op(0.0, 0.5), &r, 0.3);
        assert_eq!(
            out.contributions[RF].status,
            SensorStatus::Fault(FaultKind::NonFinite)
        );
        assert!(out.any_fault());
        assert_eq!(out.steer_rad > 0.0, steers, "{policy:?}");
        assert_eq!(out.active.contains(Active::FAULT_STOP), stops, "{policy:?}");
        if stops {
            // operator force dropped, full brake: 0 - 3.0 N
            assert!(close(out.force_n, -3.0));
        }
    }
    // Fewer readings than sensors: the missing ones are faults.
    let assist = preset::PAPER_TABLE1.build::<4>().unwrap();
    let out = once(&assist, 0.0, &op(0.0, 0.5), &[Reading::NoReturn; 2], 0.3);
    assert_eq!(
        out.contributions[RF].status,
        SensorStatus::Fault(FaultKind::Missing)
    );
}

#[test]
fn watchdog_drops_a_stale_command() {
    let assist = preset::PAPER_TABLE1.build::<4>().unwrap();
    let cmd = OperatorCommand {
        steer_rad: 0.2,
        force_n: 0.5,
        stamp_s: 1.0,
    };
    // 0.25 s old is the last moment it counts.
    let fresh = once(&assist, 1.25, &cmd, &free(), 0.3);
    assert_eq!((fresh.steer_rad, fresh.force_n), (0.2, 0.5));
    // Older: the watchdog stop brakes against the motion with the full 3.0 N limit.
    let stale = once(&assist, 1.2501, &cmd, &free(), 0.3);
    assert_eq!((stale.steer_rad, stale.force_n), (0.0, -3.0));
    assert!(stale.active.contains(Active::WATCHDOG));
    let nan = once(&assist, f64::NAN, &cmd, &free(), 0.3);
    assert!(nan.active.contains(Active::WATCHDOG));
}

#[test]
fn braking_holds_at_standstill_but_never_reverses() {
    let assist = preset::PAPER_TABLE1.build::<4>().unwrap();
    let mut r = free();
    r[RF] = Reading::Distance(0.125); // h = 0.8 N
    // At rest with 0.3 N forward: the brake cancels the push, nothing more: f = 0.
    let out = once(&assist, 0.0, &op(0.0, 0.3), &r, 0.0);
    assert_eq!(out.force_n, 0.0);
    assert!(out.active.contains(Active::BRAKE_HOLD));
    // At half the 0.1 m/s fade speed: 0.3 cancelled plus half the remaining 0.5 N.
    let out = once(&assist, 0.0, &op(0.0, 0.3), &r, 0.05);
    assert!(close(out.force_n, -0.25));
    // Reversing at 0.1 m/s, braking acts against the motion: the 0.3 N reverse push is
    // cancelled and the rest (0.5 N) pushes forward: f = -0.3 + 0.8 = +0.5 N.
    let out = once(&assist, 0.0, &op(0.0, -0.3), &r, -0.1);
    assert!(close(out.force_n, 0.5), "{}", out.force_n);
    // At rest with a reverse push, the brake cancels the push and no more.
    let out = once(&assist, 0.0, &op(0.0, -0.3), &r, 0.0);
    assert_eq!(out.force_n, 0.0);
}

#[test]
fn authority_and_steering_limits() {
    let settings = Settings {
        limits: Limits {
            correction_max_rad: 0.1,
            ..Limits::default()
        },
        ..Settings::default()
    };
    let assist = linear_assist(settings);
    let mut r = free();
    r[RF] = Reading::Distance(0.1); // g = 0.4 rad, capped to 0.1
    let out = once(&assist, 0.0, &op(0.0, 0.0), &r, 0.3);
    assert!(close(out.steer_rad, 0.1));
    assert!(out.active.contains(Active::CORRECTION_LIMIT));
    let out = once(&assist, 0.0, &op(0.6, 0.0), &r, 0.3);
    assert!(close(out.steer_rad, 0.61));
    assert!(out.active.contains(Active::STEER_LIMIT));
}

#[test]
fn a_stick_past_the_servo_limit_does_not_use_up_the_assists_authority() {
    let assist = linear_assist(Settings::default());
    let mut r = free();
    r[RF] = Reading::Distance(0.1); // g = 0.6 - 2 * 0.1 = 0.4 rad, steering left
    // The operator asks 0.8 rad to the right, beyond the 0.61 rad servo: it counts as
    // -0.61, so the correction gives -0.61 + 0.4 = -0.21 rad (not -0.8 + 0.4 = -0.4).
    let out = once(&assist, 0.0, &op(-0.8, 0.0), &r, 0.3);
    assert!(close(out.steer_rad, -0.21), "{}", out.steer_rad);
    assert!(out.active.contains(Active::STEER_LIMIT));
}

#[test]
fn the_default_authority_turns_the_robot_away_against_a_full_stick() {
    let assist = linear_assist(Settings::default());
    let mut r = free();
    // Both right sensors at 0.1 m: g = 0.4 rad each, 0.8 rad to the left in all.
    r[RF] = Reading::Distance(0.1);
    r[RR] = Reading::Distance(0.1);
    // The operator holds the stick fully right (-0.61 rad, into the wall). A cap at the
    // steering limit would leave -0.61 + 0.61 = 0 (straight on, into the wall); the default
    // cap, twice the limit, passes the whole correction: -0.61 + 0.8 = +0.19 rad, away.
    let out = once(&assist, 0.0, &op(-0.61, 0.0), &r, 0.3);
    assert!(close(out.steer_rad, 0.19), "{}", out.steer_rad);
    assert!(!out.active.contains(Active::CORRECTION_LIMIT));
}

#[test]
fn invalid_parameters_are_refused_with_the_field() {
    let table1 = preset::PAPER_TABLE1;
    let mut bad = table1.sensors;
    bad[1].steer = Shaping::Root { gain: 1.0, n: 0 };
    let e = Assist::<4>::new(&bad, table1.settings).unwrap_err();
    assert_eq!(
        e.to_string(),
        "sensor 1: `steer` root degree n must be a positive integer"
    );

    let mut bad = table1.sensors;
    bad[2].mount.range_min_m = 0.8;
    let e = Assist::<4>::new(&bad, table1.settings).unwrap_err();
    assert_eq!(
        e.to_string(),
        "sensor 2: `range_min_m` must be below range_max_m"
    );

    let mut bad = table1.sensors;
    bad[0].brake = Shaping::Linear { p: -1.0, q: 0.2 };
    assert!(Assist::<4>::new(&bad, table1.settings).is_err());

    let mut s = table1.settings;
    s.limits.brake_force_max_n = 0.0;
    let e = Assist::<4>::new(&table1.sensors, s).unwrap_err();
    assert_eq!(
        e.to_string(),
        "`brake_force_max_n` must be greater than zero"
    );

    let mut s = table1.settings;
    s.watchdog_timeout_s = f64::INFINITY;
    assert!(Assist::<4>::new(&table1.sensors, s).is_err());

    let e = Assist::<2>::new(&table1.sensors, table1.settings).unwrap_err();
    assert!(matches!(
        e,
        ConfigError::TooManySensors {
            given: 4,
            capacity: 2
        }
    ));
}

#[test]
fn the_control_step_allocates_nothing() {
    let assist = preset::PAPER_TABLE1.build::<8>().unwrap();
    let r = [
        Reading::Distance(0.2),
        Reading::NoReturn,
        Reading::Distance(0.05),
        Reading::Fault(FaultKind::Stale),
    ];
    let mut sink = 0.0;
    let n = count_allocations(|| {
        for i in 0..1000 {
            let out = once(&assist, i as f64 * 1e-3, &op(0.1, 0.4), &r, 0.3);
            sink += out.steer_rad + out.force_n;
        }
    });
    assert_eq!(n, 0);
    assert!(sink.is_finite());
    // The counter does count: a Box inside the region is seen.
    assert_eq!(
        count_allocations(|| drop(std::hint::black_box(Box::new(1u8)))),
        1
    );
}

// ---------------------------------------------------------------- fail-safe behaviour

/// A point mass of the paper's 1.33 kg with no drag and no rolling resistance, stepped at
/// 100 Hz: nothing but the assist can stop it.
fn coast(
    assist: &mut Assist<4>,
    mut speed: f64,
    mut cmd: impl FnMut(f64) -> OperatorCommand,
    t_end: f64,
) -> Vec<(f64, f64, AssistOutput<4>)> {
    let mut log = Vec::new();
    let mut t = 0.0;
    while t < t_end {
        let out = assist.step(t, &cmd(t), &free(), speed);
        speed += out.force_n / 1.33 * 0.01;
        t += 0.01;
        log.push((t, speed, out));
    }
    log
}

#[test]
fn a_lost_link_brakes_to_rest_and_holds_until_a_fresh_neutral_command() {
    let mut assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    arm(&mut assist, -0.01, &free());
    // The operator pushes at 0.5 N; the link dies at t = 1 s (the last command keeps its
    // stamp); it comes back at t = 3 s still pushing, and goes neutral at t = 4 s.
    let log = coast(
        &mut assist,
        0.5,
        |t| {
            if t < 1.0 {
                op_at(0.0, 0.5, t)
            } else if t < 3.0 {
                op_at(0.0, 0.5, 0.99)
            } else if t < 4.0 {
                op_at(0.0, 0.5, t)
            } else {
                op_at(0.0, 0.0, t)
            }
        },
        5.0,
    );
    let at = |t: f64| log.iter().find(|(tt, ..)| *tt >= t).unwrap();
    // The link died at 0.99 s: at rest (below 0.01 m/s) within 1.0 s of that, with nothing
    // but the assist braking (watchdog at 0.99 + 0.25 s; 3.0 N on 1.33 kg is 2.26 m/s^2).
    let rest = log
        .iter()
        .find(|(t, v, _)| *t > 1.0 && v.abs() < 0.01)
        .unwrap();
    assert!(rest.0 < 1.99, "at rest at {} s", rest.0);
    assert!(at(1.3).2.active.contains(Active::WATCHDOG));
    // Held at rest, never driven backward, while the stale and then pushing commands come.
    assert!(log.iter().all(|(_, v, _)| *v > -0.005));
    assert!(at(3.5).1.abs() < 0.005 && at(3.5).2.active.contains(Active::WATCHDOG));
    // The neutral command releases the stop; the flag goes.
    assert!(!at(4.1).2.active.contains(Active::WATCHDOG));
}

#[test]
fn every_law_starts_held_and_brakes_a_rolling_robot_to_rest_until_a_neutral_stick() {
    // A controller that powers up, or is reset, while the stick is held forward at 0.54 N,
    // every cycle fresh: with the robot at rest it gives no drive force; with the robot
    // rolling at 0.3 m/s it brakes against the motion to rest and holds. A neutral stick
    // then arms it, and the same push drives.
    let mut wall = free();
    wall[RF] = Reading::Distance(0.5);
    for name in veer_presets::NAMES {
        for readings in [free(), wall] {
            for v0 in [0.0, 0.3] {
                let mut built = veer_presets::by_name(name).unwrap().build::<4>().unwrap();
                let mut reset = built;
                arm(&mut reset, 0.0, &readings);
                reset.step(0.01, &op_at(0.0, 0.54, 0.01), &readings, 0.0);
                reset.reset();
                for assist in [&mut built, &mut reset] {
                    let (mut t, mut v) = (0.0, v0);
                    while t < 2.0 {
                        let out = assist.step(t, &op_at(0.0, 0.54, t), &readings, v);
                        assert!(out.active.contains(Active::WATCHDOG), "{name} {t}");
                        assert!(out.force_n <= 0.0, "{name} v0 {v0} at {t}: {}", out.force_n);
                        if v == 0.0 {
                            assert_eq!(out.force_n, 0.0, "{name}");
                        }
                        v = (v + out.force_n / 1.33 * 0.01).max(0.0);
                        t += 0.01;
                    }
                    assert!(v < 0.01, "{name}: still rolling at {v} m/s");
                    // Neutral, then the push drives.
                    let n = assist.step(t, &OperatorCommand::idle(t), &readings, v);
                    assert!(!n.active.contains(Active::WATCHDOG), "{name}");
                    let out = assist.step(t + 0.01, &op_at(0.0, 0.54, t + 0.01), &readings, v);
                    assert!(out.force_n > 0.0, "{name}: {}", out.force_n);
                }
            }
        }
    }
}

fn op_at(steer_rad: f64, force_n: f64, stamp_s: f64) -> OperatorCommand {
    OperatorCommand {
        steer_rad,
        force_n,
        stamp_s,
    }
}

#[test]
fn invalid_odometry_brakes_against_the_last_valid_motion() {
    for v0 in [0.4, -0.3] {
        let mut assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
        let first = assist.step(0.0, &op(0.0, 0.0), &free(), v0);
        assert!(!first.active.contains(Active::SPEED_INVALID));
        let out = assist.step(0.01, &op(0.0, 0.0), &free(), f64::NAN);
        assert!(
            out.active.contains(Active::SPEED_INVALID) && out.active.contains(Active::FAULT_STOP)
        );
        // Full brake against the sign of the last valid speed: forward motion gets -3 N,
        // reversing +3 N (the old code assumed standstill and braked not at all).
        assert!(
            close(out.force_n, -3.0 * v0.signum()),
            "{v0}: {}",
            out.force_n
        );
        // Once the estimate says the robot has stopped, the brake fades: no reversal.
        let mut t = 0.01;
        let mut last = out;
        while t < 1.0 {
            t += 0.01;
            last = assist.step(t, &op(0.0, 0.0), &free(), f64::INFINITY);
        }
        assert_eq!(last.force_n, 0.0);
    }
    // A speed beyond speed_max_mps is as invalid as NaN.
    let mut assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    assert!(
        assist
            .step(0.0, &op(0.0, 0.3), &free(), 50.0)
            .active
            .contains(Active::SPEED_INVALID)
    );
}

#[test]
fn a_stop_fault_latches_and_needs_clean_cycles() {
    let settings = Settings {
        fault_policy: FaultPolicy::Stop,
        ..Settings::default()
    };
    let mut assist = Assist::<4>::new(&veer_presets::VEER_CALIBRATED.sensors, settings).unwrap();
    let mut faulty = free();
    faulty[RF] = Reading::from_distance_m(f64::NAN);
    // An intermittent NaN every 0.2 s: the stop never releases between them (no toggling
    // of full braking at the control rate).
    let mut t = 0.0;
    for k in 0..100 {
        let r = if k % 20 == 0 { faulty } else { free() };
        let out = assist.step(t, &op_at(0.0, 0.5, t), &r, 0.3);
        assert!(out.active.contains(Active::FAULT_STOP), "cycle {k}");
        t += 0.01;
    }
    // Clean from now on: released after the 0.5 s hold (and 10 clean cycles).
    let mut released = None;
    for _ in 0..100 {
        let out = assist.step(t, &op_at(0.0, 0.5, t), &free(), 0.3);
        if !out.active.contains(Active::FAULT_STOP) {
            released = Some(t);
            break;
        }
        t += 0.01;
    }
    let released = released.expect("the latch releases");
    assert!((1.3..1.6).contains(&released), "{released}");
}

#[test]
fn plus_infinity_is_no_return_and_nan_a_fault() {
    assert_eq!(Reading::from_distance_m(f64::INFINITY), Reading::NoReturn);
    assert_eq!(
        Reading::from_distance_m(f64::NAN),
        Reading::Fault(FaultKind::NonFinite)
    );
    assert_eq!(
        Reading::from_distance_m(-0.1),
        Reading::Fault(FaultKind::Negative)
    );
    let assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    let out = once(
        &assist,
        0.0,
        &op(0.0, 0.5),
        &[Reading::Distance(f64::INFINITY); 4],
        0.3,
    );
    // No echo on every sensor is free space, not four faults braking hard.
    assert_eq!((out.steer_rad, out.force_n), (0.0, 0.5));
    assert!(!out.any_fault());
}

#[test]
fn a_dropout_next_to_a_wall_keeps_the_correction() {
    let mut assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    let mut r = free();
    r[RF] = Reading::Distance(0.2);
    let before = assist.step(0.0, &op(0.0, 0.5), &r, 0.3);
    r[RF] = Reading::NoReturn; // one lost sample
    let during = assist.step(0.04, &op_at(0.0, 0.5, 0.04), &r, 0.3);
    assert_eq!(during.contributions[RF].status, SensorStatus::Held);
    assert!(close(during.steer_rad, before.steer_rad));
    assert!(during.active.contains(Active::RANGE_HELD));
    // Each flag says what some sensor's reading was this cycle, and only that.
    let quiet = [Active::RANGE_HELD, Active::FOLD_BACK, Active::SENSOR_SILENT];
    assert!(quiet.iter().all(|f| !before.active.contains(*f)));
    assert!(!during.active.contains(Active::FOLD_BACK));
    assert!(!during.active.contains(Active::SENSOR_SILENT));
    // Fold-back: from 0.11 m the reading jumps to 0.4 m; it is read as 0.10 m, near.
    let mut assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    r[RF] = Reading::Distance(0.11);
    assist.step(0.0, &op(0.0, 0.5), &r, 0.3);
    r[RF] = Reading::Distance(0.4);
    let out = assist.step(0.04, &op_at(0.0, 0.5, 0.04), &r, 0.3);
    assert_eq!(out.contributions[RF].status, SensorStatus::FoldBack);
    assert_eq!(out.contributions[RF].distance_m, Some(0.10));
    assert!(out.active.contains(Active::FOLD_BACK));
    assert!(!out.active.contains(Active::RANGE_HELD));
}

#[test]
fn reversing_gates_the_corrections_and_brakes_against_the_motion() {
    let assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    let mut r = free();
    r[RF] = Reading::Distance(0.3); // a correction below the authority cap
    let fwd = once(&assist, 0.0, &op(0.0, -0.3), &r, 0.2);
    assert!(fwd.steer_rad > 0.0 && !fwd.active.contains(Active::REVERSE_GATE));
    // Halfway to the 0.05 m/s gate: half the correction.
    let half = once(&assist, 0.0, &op(0.0, -0.3), &r, -0.025);
    assert!(close(half.correction_rad, 0.5 * fwd.correction_rad));
    assert!(half.active.contains(Active::REVERSE_GATE));
    // Beyond it: none; the operator's reverse steering passes, braking pushes forward.
    let back = once(&assist, 0.0, &op(0.1, -0.3), &r, -0.3);
    assert_eq!((back.correction_rad, back.steer_rad), (0.0, 0.1));
    assert!(back.brake_n > 0.0 && back.force_n > -0.3);
}

#[test]
fn a_dead_sensor_slows_the_robot_until_it_recovers() {
    // The left front sensor never returns while the left rear sees a wall at 0.25 m: after
    // 0.5 s it reads its partner's distance, and the degraded mode limits the operator's
    // force to 0.75 of the 0.6 N limit (0.45 N) until 1 s after it last signalled.
    let mut assist = veer_presets::VEER_CALIBRATED.build::<4>().unwrap();
    let mut t = 0.0;
    let mut r = free();
    r[1] = Reading::Distance(0.25);
    arm(&mut assist, -0.01, &r);
    let mut last = assist.step(t, &op_at(0.0, 0.55, t), &r, 0.3);
    assert!(!last.active.contains(Active::DEGRADED));
    while t < 0.6 {
        t += 0.01;
        // A live partner: its noise changes every sample, so it is not frozen.
        r[1] = Reading::Distance(0.25 + 1e-4 * (t * 100.0).sin());
        last = assist.step(t, &op_at(0.0, 0.55, t), &r, 0.3);
    }
    assert_eq!(last.contributions[LF].status, SensorStatus::Substituted);
    assert!(last.active.contains(Active::DEGRADED) && last.active.contains(Active::SENSOR_SILENT));
    // 0.45 N less the braking of both left sensors at 0.25 m.
    let brake: f64 = last.contributions().iter().map(|c| c.brake_n).sum();
    assert!(
        close(last.force_n, 0.45 - brake),
        "{} vs {}",
        last.force_n,
        0.45 - brake
    );
    // The sensor comes back: still degraded for 1 s, then the full push again.
    r[LF] = Reading::Distance(0.25);
    let back = assist.step(t + 0.5, &op_at(0.0, 0.55, t + 0.5), &r, 0.3);
    assert!(back.active.contains(Active::DEGRADED));
    r[LF] = Reading::Distance(0.2501);
    r[1] = Reading::Distance(0.2502); // still live, or it would count as frozen
    let later = assist.step(t + 1.6, &op_at(0.0, 0.55, t + 1.6), &r, 0.3);
    assert!(!later.active.contains(Active::DEGRADED));
}

#[test]
fn a_silent_sensor_takes_only_a_partner_looking_the_same_way() {
    // Three left sensors on the front edge: straight ahead, 15 degrees out, and a second
    // one straight ahead 2 cm to its left. Down an open corridor the straight-ahead ones
    // see nothing while the 15 degree one sees the side wall at 0.3 m: that wall is not
    // ahead, so it never stands in for them; a silent sensor beside a live parallel one
    // does take its distance.
    let off = (Shaping::Off, Shaping::Off);
    let ahead = SensorMount::left(0.15, 0.0).with_beam_angle_rad(0.0);
    let out = SensorMount::left(0.15, 0.02).with_beam_angle_rad(15f64.to_radians());
    let parallel = SensorMount::left(0.15, 0.02).with_beam_angle_rad(0.0);
    let cfg = |m: SensorMount| SensorConfig {
        mount: m,
        steer: off.0,
        brake: off.1,
    };
    let mut fan = Assist::<2>::new(&[cfg(ahead), cfg(out)], Settings::default()).unwrap();
    let mut pair = Assist::<2>::new(&[cfg(ahead), cfg(parallel)], Settings::default()).unwrap();
    let mut t: f64 = 0.0;
    let (mut a, mut b) = (None, None);
    while t < 1.0 {
        let live = Reading::Distance(0.3 + 1e-4 * (t * 100.0).sin());
        a = Some(fan.step(t, &op_at(0.0, 0.3, t), &[Reading::NoReturn, live], 0.3));
        b = Some(pair.step(t, &op_at(0.0, 0.3, t), &[Reading::NoReturn, live], 0.3));
        t += 0.01;
    }
    let (a, b) = (a.unwrap(), b.unwrap());
    assert_eq!(a.contributions[0].status, SensorStatus::NoReturn, "{a:?}");
    assert!(!a.active.contains(Active::SENSOR_SILENT));
    assert_eq!(
        b.contributions[0].status,
        SensorStatus::Substituted,
        "{b:?}"
    );
}

#[test]
fn a_configuration_that_can_deadlock_is_reported() {
    let table1 = preset::PAPER_TABLE1.build::<4>().unwrap();
    let d = table1.deadlock().expect("Table 1 brakes 3.9 N at 0.10 m");
    // 4 sensors at 0.10 m: 2 (0.4 + 0.5) / cbrt(0.1) = 3.878 N, capped at the 3.0 N limit.
    assert_eq!((d.brake_at_min_range_n, d.drive_force_max_n), (3.0, 0.6));
    assert!(d.to_string().contains("deadlock"));
    // Light braking does not: 0.05 N per sensor at 0.10 m (eq. 14: 0.1 - 0.5 * 0.1), 0.2 N
    // in all against 0.6 N.
    let light = (Shaping::Off, Shaping::Linear { p: 0.5, q: 0.1 });
    let a = Assist::<4>::new(&preset::default_layout(light, light), Settings::default()).unwrap();
    assert_eq!(a.deadlock(), None);
    // veer-calibrated (n = 5) brakes 2 (0.372384 + 0.072777) (0.1^-0.2 - 0.8^-0.2) = 0.480 N
    // at 0.10 m on both sides, under the operator's 0.6 N: it does not deadlock.
    assert_eq!(
        veer_presets::VEER_CALIBRATED
            .build::<4>()
            .unwrap()
            .deadlock(),
        None
    );
    let (b1, b2) = (
        veer_presets::CALIBRATED_BETA_1,
        veer_presets::CALIBRATED_BETA_2,
    );
    let at_min = 2.0 * (b1 + b2) * (0.1f64.powf(-0.2) - 0.8f64.powf(-0.2));
    assert!((at_min - 0.4801).abs() < 1e-3 && at_min < 0.6, "{at_min}");
}

// ---------------------------------------------------------------- properties
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0..2.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
    ]
}

fn finite_f64() -> impl Strategy<Value = f64> {
    prop_oneof![3 => -2.0..2.0f64, 1 => -1e300..1e300f64, 1 => Just(0.0)]
}

fn any_reading() -> impl Strategy<Value = Reading> {
    prop_oneof![
        6 => (0.0..1.0f64).prop_map(Reading::Distance),
        1 => any_f64().prop_map(Reading::Distance),
        1 => Just(Reading::NoReturn),
        1 => Just(Reading::Fault(FaultKind::Stale)),
    ]
}

fn valid_reading() -> impl Strategy<Value = Reading> {
    prop_oneof![
        6 => (0.0..1.0f64).prop_map(Reading::Distance),
        1 => Just(Reading::NoReturn),
    ]
}

fn any_assist() -> impl Strategy<Value = Assist<4>> {
    let policy = prop_oneof![
        Just(FaultPolicy::Ignore),
        Just(FaultPolicy::ObstacleAtMinRange),
        Just(FaultPolicy::Stop)
    ];
    (0usize..4, policy, 0.01..1e3f64).prop_map(|(law, fault_policy, scale)| {
        let settings = Settings {
            fault_policy,
            ..Settings::default()
        };
        let table1 = preset::PAPER_TABLE1.scaled(scale, scale);
        let sensors = match law {
            0 => table1.sensors,
            1 => preset::default_layout(
                (
                    Shaping::Linear {
                        p: 2.0 * scale,
                        q: scale,
                    },
                    Shaping::Linear { p: scale, q: scale },
                ),
                (Shaping::Root { gain: scale, n: 1 }, Shaping::Off),
            ),
            2 => preset::default_layout(
                (
                    Shaping::RootContinuous { gain: scale, n: 2 },
                    Shaping::Root { gain: scale, n: 5 },
                ),
                (
                    Shaping::RootContinuous { gain: scale, n: 7 },
                    Shaping::RootContinuous { gain: scale, n: 7 },
                ),
            ),
            _ => preset::default_layout(
                (
                    Shaping::Root {
                        gain: f64::MAX,
                        n: 1,
                    },
                    Shaping::Root {
                        gain: f64::MAX,
                        n: 3,
                    },
                ),
                (Shaping::Root { gain: 1e-300, n: 2 }, Shaping::Off),
            ),
        };
        Assist::new(&sensors, settings).unwrap()
    })
}

/// Every public entry point, at 10^5 cases: arbitrary f64 (NaN and infinities included) in
/// every configuration field and every input. Construction either refuses the value or
/// gives an assist whose step is finite and within its limits; nothing panics.
mod totality {
    use super::*;

    fn raw() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -3.0..3.0f64,
            2 => proptest::num::f64::ANY,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(0.0),
        ]
    }

    fn law() -> impl Strategy<Value = Shaping> {
        prop_oneof![
            Just(Shaping::Off),
            (raw(), raw()).prop_map(|(p, q)| Shaping::Linear { p, q }),
            (raw(), any::<u32>()).prop_map(|(gain, n)| Shaping::Root { gain, n }),
            (raw(), 0u32..12).prop_map(|(gain, n)| Shaping::RootContinuous { gain, n }),
        ]
    }

    fn sensor() -> impl Strategy<Value = SensorConfig> {
        (any::<bool>(), prop::array::uniform5(raw()), law(), law()).prop_map(
            |(
                left,
                [
                    offset_m,
                    lateral_m,
                    beam_angle_rad,
                    range_min_m,
                    range_max_m,
                ],
                steer,
                brake,
            )| {
                SensorConfig {
                    mount: SensorMount {
                        side: if left { Side::Left } else { Side::Right },
                        offset_m,
                        lateral_m,
                        beam_angle_rad,
                        range_min_m,
                        range_max_m,
                    },
                    steer,
                    brake,
                }
            },
        )
    }

    fn settings() -> impl Strategy<Value = Settings> {
        (
            prop::array::uniform16(raw()),
            any::<u32>(),
            any::<bool>(),
            0u8..3,
            (0u8..7, prop::array::uniform8(raw())),
        )
            .prop_map(|(v, clear, guard_on, policy, (law, w))| Settings {
                law: match law {
                    0 => Law::Shaped,
                    1 => Law::Lookahead(Lookahead::default()),
                    3 => Law::Zones(Zones {
                        stop_margin_m: w[0],
                        slowdown_margin_m: w[1],
                        slowdown_ratio: w[2],
                        time_before_collision_s: w[3],
                        speed: SpeedMapping {
                            top_speed_mps: w[4],
                            gain_n_per_mps: w[5],
                        },
                        ..Zones::default()
                    }),
                    4 => Law::TtcBrake(TtcBrake {
                        ttc_threshold_s: w[0],
                        rate_filter_s: w[1],
                    }),
                    5 => Law::Barrier(Barrier {
                        safe_distance_m: w[0],
                        alpha_per_s: w[1],
                        steer_weight: w[2],
                        body: Footprint {
                            half_width_m: w[3],
                            ..Footprint::default()
                        },
                        speed: SpeedMapping {
                            top_speed_mps: w[4],
                            gain_n_per_mps: w[5],
                        },
                    }),
                    6 => Law::Window(Window {
                        margin_m: w[0],
                        window_s: w[1],
                        accel_mps2: w[2],
                        decel_mps2: w[3],
                        clearance_cap_m: w[4],
                        speed_weight: w[5],
                        ..Window::default()
                    }),
                    _ => Law::Lookahead(Lookahead {
                        margin_m: w[0],
                        headway_s: w[1],
                        memory_m: w[2],
                        spacing_m: w[3],
                        extrapolate_m: w[4],
                        fit_m: w[5],
                        conflict_rad: w[6],
                        conflict_speed_mps: w[7],
                        ..Lookahead::default()
                    }),
                },
                limits: Limits {
                    steer_max_rad: v[0],
                    correction_max_rad: v[1],
                    drive_force_max_n: v[2],
                    brake_force_max_n: v[3],
                },
                fault_policy: [
                    FaultPolicy::Ignore,
                    FaultPolicy::ObstacleAtMinRange,
                    FaultPolicy::Stop,
                ][policy as usize],
                watchdog_timeout_s: v[4],
                clock_skew_s: v[5],
                neutral_force_n: v[6],
                brake_fade_speed_mps: v[7],
                fault_hold_s: v[8],
                fault_clear_cycles: clear,
                speed_max_mps: v[9],
                brake_decel_mps2: v[10],
                reverse_gate_mps: v[0].abs(),
                range_guard: RangeGuard {
                    enabled: guard_on,
                    max_range_rate_mps: v[11],
                    noise_margin_m: v[12],
                    hold_s: v[13],
                    fold_band_m: v[14],
                    fold_hold_s: v[15],
                    fold_hold_m: v[15] * 0.5,
                    pair_fold_band_m: v[14] * 2.0,
                    pair_fold_match_m: v[13],
                    silent_after_s: v[4].abs(),
                    silent_partner_m: v[5].abs(),
                },
                degraded: DegradedMode {
                    enabled: guard_on,
                    force_share: v[6],
                    hold_s: v[7],
                    frozen_after_s: v[8],
                    flaky_holds: clear % 10,
                },
            })
    }

    fn reading() -> impl Strategy<Value = Reading> {
        prop_oneof![
            4 => raw().prop_map(Reading::Distance),
            1 => raw().prop_map(Reading::from_distance_m),
            1 => Just(Reading::NoReturn),
            1 => Just(Reading::Fault(FaultKind::Hardware)),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100_000))]

        #[test]
        fn no_input_panics_or_escapes_the_limits(
            sensors in prop::collection::vec(sensor(), 0..5),
            settings in settings(),
            inputs in prop::collection::vec((prop::collection::vec(reading(), 0..5), prop::array::uniform4(raw())), 1..4),
            joystick in prop::array::uniform5(raw()),
            stick in prop::array::uniform4(raw()),
        ) {
            if let Ok(j) = Joystick::new(joystick[0], joystick[1], joystick[2], joystick[3], joystick[4]) {
                let c = j.command(stick[0], stick[1], stick[2]);
                prop_assert!(c.steer_rad.is_finite() && c.force_n.is_finite());
                let _ = j.voltages(&c);
            }
            if let Ok(s) = Stick::new(stick[0], stick[1]) {
                let c = s.command(stick[2], stick[3], 0.0);
                prop_assert!(c.steer_rad.is_finite() && c.force_n.is_finite());
            }
            let Ok(mut assist) = Assist::<4>::new(&sensors, settings) else { return Ok(()) };
            let _ = assist.deadlock();
            let l = settings.limits;
            for (readings, [steer, force, now, speed]) in inputs {
                let cmd = OperatorCommand { steer_rad: steer, force_n: force, stamp_s: now };
                let out = assist.step(now, &cmd, &readings, speed);
                prop_assert!(out.steer_rad.is_finite() && out.force_n.is_finite());
                prop_assert!(out.steer_rad.abs() <= l.steer_max_rad);
                prop_assert!(out.force_n.abs() <= l.drive_force_max_n + l.brake_force_max_n);
                prop_assert!(out.brake_n >= 0.0 && out.brake_n <= l.brake_force_max_n);
                prop_assert!(out.contributions().len() <= 4);
            }
        }
    }
}

/// Swap each left sensor's reading with its right twin (presets: 0 <-> 2, 1 <-> 3).
fn mirrored(r: &[Reading; 4]) -> [Reading; 4] {
    [r[2], r[3], r[0], r[1]]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn a_stateful_run_stays_finite_and_within_limits(
        assist in any_assist(),
        cycles in prop::collection::vec(
            (prop::array::uniform4(any_reading()), any_f64(), any_f64(), any_f64(), any_f64(), any_f64()),
            1..40,
        ),
    ) {
        // Arbitrary sequences exercise the watchdog, the latch and the range guard.
        let mut assist = assist;
        let l = assist.settings().limits;
        for (readings, steer, force, stamp, now, speed) in cycles {
            let cmd = OperatorCommand { steer_rad: steer, force_n: force, stamp_s: stamp };
            let out = assist.step(now, &cmd, &readings, speed);
            prop_assert!(out.steer_rad.is_finite() && out.force_n.is_finite());
            prop_assert!(out.steer_rad.abs() <= l.steer_max_rad);
            prop_assert!(out.force_n.abs() <= l.drive_force_max_n + l.brake_force_max_n);
            prop_assert!(out.brake_n >= 0.0 && out.brake_n <= l.brake_force_max_n);
        }
    }

    #[test]
    fn output_is_finite_and_within_limits(
        assist in any_assist(),
        readings in prop::array::uniform4(any_reading()),
        steer in any_f64(), force in any_f64(), stamp in any_f64(), now in any_f64(), speed in any_f64(),
    ) {
        let out = once(&assist, now, &OperatorCommand { steer_rad: steer, force_n: force, stamp_s: stamp }, &readings, speed);
        let l = assist.settings().limits;
        prop_assert!(out.steer_rad.is_finite() && out.force_n.is_finite());
        prop_assert!(out.steer_rad.abs() <= l.steer_max_rad);
        prop_assert!(out.correction_rad.abs() <= l.correction_max_rad);
        prop_assert!(out.force_n.abs() <= l.drive_force_max_n + l.brake_force_max_n);
        prop_assert!(out.brake_n >= 0.0 && out.brake_n <= l.brake_force_max_n);
    }

    #[test]
    fn mirrored_readings_mirror_steering_and_keep_braking(
        assist in any_assist(),
        readings in prop::array::uniform4(any_reading()),
        steer in -1.0..1.0f64, force in -1.0..1.0f64, speed in -1.0..1.0f64,
    ) {
        let a = once(&assist, 0.0, &op(steer, force), &readings, speed);
        let b = once(&assist, 0.0, &op(-steer, force), &mirrored(&readings), speed);
        // The sums run in another order when mirrored, so they agree to rounding of the
        // largest term, not of the (possibly cancelled) result.
        let scale = |o: &AssistOutput<4>, f: fn(&Contribution) -> f64| {
            o.contributions().iter().map(|c| f(c).abs()).fold(1.0, f64::max)
        };
        let tol_s = 1e-12 * scale(&a, |c| c.steer_rad);
        let tol_f = 1e-12 * scale(&a, |c| c.brake_n);
        prop_assert!((a.steer_rad + b.steer_rad).abs() <= tol_s, "{} vs {}", a.steer_rad, b.steer_rad);
        prop_assert!((a.force_n - b.force_n).abs() <= tol_f, "{} vs {}", a.force_n, b.force_n);
    }

    #[test]
    fn a_nearer_obstacle_never_gives_less_avoidance(
        assist in any_assist(),
        readings in prop::array::uniform4(valid_reading()),
        sensor in 0usize..4, near in 0.0..1.0f64, farther in 0.0..1.0f64,
        steer in -1.0..1.0f64, force in -1.0..1.0f64, speed in -1.0..1.0f64,
    ) {
        let mut r_far = readings;
        let mut r_near = readings;
        r_far[sensor] = Reading::Distance(near + farther);
        r_near[sensor] = Reading::Distance(near);
        let far = once(&assist, 0.0, &op(steer, force), &r_far, speed);
        let nearer = once(&assist, 0.0, &op(steer, force), &r_near, speed);
        // steering away: a right sensor (2, 3) steers left (+), a left one (0, 1) right (-)
        let away = if sensor >= 2 { 1.0 } else { -1.0 };
        prop_assert!(away * nearer.steer_rad >= away * far.steer_rad);
        prop_assert!(nearer.brake_n >= far.brake_n);
        // and nearer than "nothing there" too
        let mut r_free = readings;
        r_free[sensor] = Reading::NoReturn;
        let none = once(&assist, 0.0, &op(steer, force), &r_free, speed);
        prop_assert!(away * far.steer_rad >= away * none.steer_rad);
        prop_assert!(far.brake_n >= none.brake_n);
    }

    #[test]
    fn a_power_up_never_drives_before_a_fresh_neutral_command(
        preset in prop::sample::select(veer_presets::NAMES),
        cycles in prop::collection::vec(
            (prop::array::uniform4(any_reading()), any_f64(), any_f64(), any_f64(), any_f64(), any_f64()),
            1..40,
        ),
    ) {
        // Until a command that could release the watchdog arrives (finite, fresh, its force
        // within the neutral band), the force only ever brakes the last valid motion: zero
        // with no valid motion yet.
        let mut assist = veer_presets::by_name(preset).unwrap().build::<4>().unwrap();
        let s = *assist.settings();
        let mut motion = 0.0;
        for (readings, steer, force, stamp, now, speed) in cycles {
            let cmd = OperatorCommand { steer_rad: steer, force_n: force, stamp_s: stamp };
            let eligible = steer.is_finite()
                && force.is_finite()
                && force.abs() <= s.neutral_force_n
                && s.command_is_fresh(now, stamp);
            if eligible {
                break;
            }
            let out = assist.step(now, &cmd, &readings, speed);
            if speed.is_finite() && speed.abs() <= s.speed_max_mps {
                motion = speed;
            }
            prop_assert!(out.active.contains(Active::WATCHDOG));
            prop_assert!(out.force_n * motion <= 0.0, "{} at {}", out.force_n, motion);
            if motion == 0.0 {
                prop_assert_eq!(out.force_n, 0.0);
            }
        }
    }

    #[test]
    fn free_space_passes_the_operator_through_clamped(
        assist in any_assist(), steer in finite_f64(), force in finite_f64(), speed in -3.0..3.0f64,
    ) {
        let out = once(&assist, 0.0, &op(steer, force), &free(), speed);
        let l = assist.settings().limits;
        prop_assert_eq!(out.steer_rad, steer.clamp(-l.steer_max_rad, l.steer_max_rad));
        prop_assert_eq!(out.force_n, force.clamp(-l.drive_force_max_n, l.drive_force_max_n));
    }
}
