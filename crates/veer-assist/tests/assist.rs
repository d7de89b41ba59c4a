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

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

// ---------------------------------------------------------------- by hand
#[test]
fn table1_root_law_by_hand() {
    let assist = preset::paper_table1().build::<4>().unwrap();
    // Right front sensor at 0.125 m: cbrt(0.125) = 0.5, so
    //   g = alpha_1 / 0.5 = 2.0e-3 / 0.5 = 4.0e-3 rad   (eq. 28, steers left: +)
    //   h = beta_1 / 0.5  = 0.4 / 0.5    = 0.8 N        (eq. 29)
    // eq. 11: delta = 0 + 4.0e-3 = 4.0e-3 rad; eq. 12: f = 0.5 - 0.8 = -0.3 N.
    let mut r = free();
    r[RF] = Reading::Distance(0.125);
    let out = assist.step(0.0, &op(0.0, 0.5), &r, 0.3);
    assert!(close(out.steer_rad, 4.0e-3));
    assert!(close(out.force_n, -0.3));
    assert!(close(out.contributions[RF].brake_n, 0.8));
    assert_eq!(out.contributions[RF].status, SensorStatus::Measured);

    // Add the right rear sensor at 0.216 m: cbrt(0.216) = 0.6,
    //   g = 4.6e-3 / 0.6 = 7.6667e-3 rad, h = 0.5 / 0.6 = 0.8333 N.
    // Steering 4.0e-3 + 7.6667e-3 = 1.16667e-2 rad. Braking 0.8 + 0.8333 = 1.6333 N is over
    // the 1.0 N brake limit, so f = 0.5 - 1.0 = -0.5 N.
    r[RR] = Reading::Distance(0.216);
    let out = assist.step(0.0, &op(0.0, 0.5), &r, 0.3);
    assert!(close(out.steer_rad, 4.0e-3 + 4.6e-3 / 0.6));
    assert!(close(out.force_n, -0.5));
    assert!(out.active.contains(Active::BRAKE_LIMIT));

    // The same wall on the left front steers right by the same amount (eq. 11, minus sign).
    let mut l = free();
    l[LF] = Reading::Distance(0.125);
    let out = assist.step(0.0, &op(0.1, 0.5), &l, 0.3);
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
    let out = assist.step(0.0, &op(0.05, 0.3), &r, 0.5);
    assert!(close(out.steer_rad, -0.25), "{}", out.steer_rad);
    assert!(close(out.force_n, -0.35), "{}", out.force_n);
    // Far away the linear law is zero, never negative: at 0.5 m, 0.6 - 1.0 < 0 -> 0.
    r[LF] = Reading::Distance(0.5);
    r[RF] = Reading::NoReturn;
    let out = assist.step(0.0, &op(0.05, 0.3), &r, 0.5);
    assert!(close(out.steer_rad, 0.05) && close(out.force_n, 0.3));
}

#[test]
fn range_window_is_applied() {
    let assist = preset::paper_table1().build::<4>().unwrap();
    // 0.05 m is below the 0.10 m minimum: used as 0.10 m.
    let mut r = free();
    r[RF] = Reading::Distance(0.05);
    let out = assist.step(0.0, &op(0.0, 0.0), &r, 0.3);
    assert_eq!(out.contributions[RF].status, SensorStatus::ClampedToMin);
    assert!(close(out.steer_rad, 2.0e-3 / libm::cbrt(0.10)));
    // 0.9 m is beyond the 0.80 m maximum: no return.
    r[RF] = Reading::Distance(0.9);
    let out = assist.step(0.0, &op(0.0, 0.0), &r, 0.3);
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
        let assist = Assist::<4>::new(&preset::paper_table1().sensors, settings).unwrap();
        let out = assist.step(0.0, &op(0.0, 0.5), &r, 0.3);
        assert_eq!(
            out.contributions[RF].status,
            SensorStatus::Fault(FaultKind::NonFinite)
        );
        assert!(out.any_fault());
        assert_eq!(out.steer_rad > 0.0, steers, "{policy:?}");
        assert_eq!(out.active.contains(Active::FAULT_STOP), stops, "{policy:?}");
        if stops {
            // operator force dropped, full brake: 0 - 1.0 N
            assert!(close(out.force_n, -1.0));
        }
    }
    // Fewer readings than sensors: the missing ones are faults.
    let assist = preset::paper_table1().build::<4>().unwrap();
    let out = assist.step(0.0, &op(0.0, 0.5), &[Reading::NoReturn; 2], 0.3);
    assert_eq!(
        out.contributions[RF].status,
        SensorStatus::Fault(FaultKind::Missing)
    );
}

#[test]
fn watchdog_drops_a_stale_command() {
    let assist = preset::paper_table1().build::<4>().unwrap();
    let cmd = OperatorCommand {
        steer_rad: 0.2,
        force_n: 0.5,
        stamp_s: 1.0,
    };
    let fresh = assist.step(1.5, &cmd, &free(), 0.3);
    assert_eq!((fresh.steer_rad, fresh.force_n), (0.2, 0.5));
    let stale = assist.step(1.5001, &cmd, &free(), 0.3);
    assert_eq!((stale.steer_rad, stale.force_n), (0.0, 0.0));
    assert!(stale.active.contains(Active::WATCHDOG));
    let nan = assist.step(f64::NAN, &cmd, &free(), 0.3);
    assert!(nan.active.contains(Active::WATCHDOG));
}

#[test]
fn braking_holds_at_standstill_but_never_reverses() {
    let assist = preset::paper_table1().build::<4>().unwrap();
    let mut r = free();
    r[RF] = Reading::Distance(0.125); // h = 0.8 N
    // At rest with 0.3 N forward: the brake cancels the push, nothing more: f = 0.
    let out = assist.step(0.0, &op(0.0, 0.3), &r, 0.0);
    assert_eq!(out.force_n, 0.0);
    assert!(out.active.contains(Active::BRAKE_HOLD));
    // At half the 0.02 m/s fade speed: 0.3 cancelled plus half the remaining 0.5 N.
    let out = assist.step(0.0, &op(0.0, 0.3), &r, 0.01);
    assert!(close(out.force_n, -0.25));
    // Reversing, the operator's own reverse force is left alone.
    let out = assist.step(0.0, &op(0.0, -0.3), &r, -0.1);
    assert!(close(out.force_n, -0.3));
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
    let out = assist.step(0.0, &op(0.0, 0.0), &r, 0.3);
    assert!(close(out.steer_rad, 0.1));
    assert!(out.active.contains(Active::CORRECTION_LIMIT));
    let out = assist.step(0.0, &op(0.6, 0.0), &r, 0.3);
    assert!(close(out.steer_rad, 0.61));
    assert!(out.active.contains(Active::STEER_LIMIT));
}

#[test]
fn invalid_parameters_are_refused_with_the_field() {
    let table1 = preset::paper_table1();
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
    let assist = preset::paper_table1().build::<8>().unwrap();
    let r = [
        Reading::Distance(0.2),
        Reading::NoReturn,
        Reading::Distance(0.05),
        Reading::Fault(FaultKind::Stale),
    ];
    let mut sink = 0.0;
    let n = count_allocations(|| {
        for i in 0..1000 {
            let out = assist.step(i as f64 * 1e-3, &op(0.1, 0.4), &r, 0.3);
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
        let table1 = preset::paper_table1().scaled(scale, scale);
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

/// Swap each left sensor's reading with its right twin (presets: 0 <-> 2, 1 <-> 3).
fn mirrored(r: &[Reading; 4]) -> [Reading; 4] {
    [r[2], r[3], r[0], r[1]]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn output_is_finite_and_within_limits(
        assist in any_assist(),
        readings in prop::array::uniform4(any_reading()),
        steer in any_f64(), force in any_f64(), stamp in any_f64(), now in any_f64(), speed in any_f64(),
    ) {
        let out = assist.step(now, &OperatorCommand { steer_rad: steer, force_n: force, stamp_s: stamp }, &readings, speed);
        let l = assist.settings().limits;
        prop_assert!(out.steer_rad.is_finite() && out.force_n.is_finite());
        prop_assert!(out.steer_rad.abs() <= l.steer_max_rad);
        prop_assert!(out.correction_rad.abs() <= l.correction_max_rad);
        prop_assert!(out.force_n <= l.drive_force_max_n);
        prop_assert!(out.force_n >= -(l.drive_force_max_n + l.brake_force_max_n));
        prop_assert!(out.brake_n >= 0.0 && out.brake_n <= l.brake_force_max_n);
    }

    #[test]
    fn mirrored_readings_mirror_steering_and_keep_braking(
        assist in any_assist(),
        readings in prop::array::uniform4(any_reading()),
        steer in -1.0..1.0f64, force in -1.0..1.0f64, speed in -1.0..1.0f64,
    ) {
        let a = assist.step(0.0, &op(steer, force), &readings, speed);
        let b = assist.step(0.0, &op(-steer, force), &mirrored(&readings), speed);
        prop_assert!(close(a.steer_rad, -b.steer_rad), "{} vs {}", a.steer_rad, b.steer_rad);
        prop_assert!(close(a.force_n, b.force_n), "{} vs {}", a.force_n, b.force_n);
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
        let far = assist.step(0.0, &op(steer, force), &r_far, speed);
        let nearer = assist.step(0.0, &op(steer, force), &r_near, speed);
        // steering away: a right sensor (2, 3) steers left (+), a left one (0, 1) right (-)
        let away = if sensor >= 2 { 1.0 } else { -1.0 };
        prop_assert!(away * nearer.steer_rad >= away * far.steer_rad);
        prop_assert!(nearer.brake_n >= far.brake_n);
        // and nearer than "nothing there" too
        let mut r_free = readings;
        r_free[sensor] = Reading::NoReturn;
        let none = assist.step(0.0, &op(steer, force), &r_free, speed);
        prop_assert!(away * far.steer_rad >= away * none.steer_rad);
        prop_assert!(far.brake_n >= none.brake_n);
    }

    #[test]
    fn free_space_passes_the_operator_through_clamped(
        assist in any_assist(), steer in finite_f64(), force in finite_f64(), speed in any_f64(),
    ) {
        let out = assist.step(0.0, &op(steer, force), &free(), speed);
        let l = assist.settings().limits;
        prop_assert_eq!(out.steer_rad, steer.clamp(-l.steer_max_rad, l.steer_max_rad));
        prop_assert_eq!(out.force_n, force.clamp(-l.drive_force_max_n, l.drive_force_max_n));
    }
}
