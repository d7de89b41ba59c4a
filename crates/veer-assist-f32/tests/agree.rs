//! The f32 build of the assist against the f64 one: the same configurations, the same input
//! sequences (values that both types hold exactly), step by step.
//!
//! Stated tolerance (DESIGN.md "f32 and f64"): every command agrees within `1e-4` of its
//! full scale (`steer_rad` of the steering limit, `force_n` of the drive plus braking limit,
//! `brake_n` of the braking limit), on at least 99.9 % of steps; the others are steps where
//! an internal quantity of the two builds falls on opposite sides of a decision threshold
//! (a latch, a guard's jump test, a time-to-contact threshold) and the two builds take
//! different, both valid, branches; there the f32 output still obeys every limit. The f32
//! build alone keeps every guarantee of the f64 one: finite, within limits, never reversing
//! the operator's drive through braking.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed};

/// What a configuration is, built the same in both crates by [`build!`].
#[derive(Clone, Copy, Debug)]
enum Kind {
    Table1 { scale: f32 },
    Continuous { gain: f32, n: u32 },
    Lookahead,
    Zones,
    TtcBrake,
    Barrier,
    Window,
}

macro_rules! build {
    ($k:ident, $kind:expr, $policy:expr) => {{
        use $k::{FaultPolicy, Law, Settings, Shaping, preset};
        let policy = match $policy {
            0 => FaultPolicy::Ignore,
            1 => FaultPolicy::ObstacleAtMinRange,
            _ => FaultPolicy::Stop,
        };
        let point = |law| {
            let mut p = preset::point_law("point", law);
            p.settings.fault_policy = policy;
            p
        };
        let p = match $kind {
            Kind::Table1 { scale } => {
                let mut p = preset::PAPER_TABLE1.scaled(scale as _, scale as _);
                p.settings.fault_policy = policy;
                p
            }
            Kind::Continuous { gain, n } => {
                let law = Shaping::RootContinuous { gain: gain as _, n };
                preset::Preset {
                    name: "continuous",
                    sensors: preset::default_layout((law, law), (law, law)),
                    settings: Settings {
                        fault_policy: policy,
                        ..Settings::DEFAULT
                    },
                }
            }
            Kind::Lookahead => point(Law::Lookahead($k::Lookahead::DEFAULT)),
            Kind::Zones => point(Law::Zones($k::Zones::DEFAULT)),
            Kind::TtcBrake => point(Law::TtcBrake($k::TtcBrake::DEFAULT)),
            Kind::Barrier => point(Law::Barrier($k::Barrier::DEFAULT)),
            Kind::Window => point(Law::Window($k::Window::DEFAULT)),
        };
        p.build::<4>().expect("a valid configuration")
    }};
}

/// One cycle's inputs, as f32 (so both builds see exactly the same values).
#[derive(Clone, Copy, Debug)]
struct Cycle {
    readings: [Option<f32>; 4],
    steer_rad: f32,
    force_n: f32,
    stamp_lag_s: f32,
    speed_mps: f32,
}

macro_rules! step {
    ($k:ident, $assist:expr, $now:expr, $c:expr) => {{
        use $k::{OperatorCommand, Reading, Real};
        let c: &Cycle = $c;
        let now = $now as Real;
        let readings = c
            .readings
            .map(|r| r.map_or(Reading::NoReturn, |d| Reading::from_distance_m(d as Real)));
        let op = OperatorCommand {
            steer_rad: c.steer_rad as Real,
            force_n: c.force_n as Real,
            stamp_s: now - c.stamp_lag_s as Real,
        };
        let out = $assist.step(now, &op, &readings, c.speed_mps as Real);
        (out.steer_rad as f64, out.force_n as f64, out.brake_n as f64)
    }};
}

/// Values a robot can give, and some it should not (NaN, infinities, negative ranges).
fn value(lo: f32, hi: f32) -> impl Strategy<Value = f32> {
    prop_oneof![
        12 => lo..hi,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
    ]
}

fn reading() -> impl Strategy<Value = Option<f32>> {
    prop_oneof![
        8 => (0.0f32..1.0).prop_map(Some),
        1 => value(-1.0, 3.0).prop_map(Some),
        2 => Just(None),
    ]
}

fn cycle() -> impl Strategy<Value = Cycle> {
    (
        prop::array::uniform4(reading()),
        value(-0.8, 0.8),
        value(-0.8, 0.8),
        prop_oneof![8 => 0.0f32..0.05, 1 => 0.0f32..2.0, 1 => value(-1.0, 1.0)],
        value(-0.6, 0.8),
    )
        .prop_map(
            |(readings, steer_rad, force_n, stamp_lag_s, speed_mps)| Cycle {
                readings,
                steer_rad,
                force_n,
                stamp_lag_s,
                speed_mps,
            },
        )
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        (0.05f32..50.0).prop_map(|scale| Kind::Table1 { scale }),
        (
            0.01f32..1.0,
            prop::sample::select(vec![1u32, 2, 3, 5, 7, 12])
        )
            .prop_map(|(gain, n)| Kind::Continuous { gain, n }),
        Just(Kind::Lookahead),
        Just(Kind::Zones),
        Just(Kind::TtcBrake),
        Just(Kind::Barrier),
        Just(Kind::Window),
    ]
}

/// The relative tolerance of each command against its full scale.
const TOLERANCE: f64 = 1e-4;
/// The least share of steps on which the two builds must agree within [`TOLERANCE`].
const AGREEING_SHARE: f64 = 0.999;

#[test]
fn the_f32_assist_agrees_with_the_f64_one() {
    let l = veer_assist::Limits::DEFAULT;
    let scale = [
        l.steer_max_rad,
        l.drive_force_max_n + l.brake_force_max_n,
        l.brake_force_max_n,
    ];
    let l32 = veer_assist_f32::Limits::DEFAULT;
    let cases = prop::collection::vec(
        (kind(), 0u8..3, prop::collection::vec(cycle(), 1..60)),
        1000,
    );
    let mut runner = proptest::test_runner::TestRunner::new(Config {
        rng_seed: RngSeed::Fixed(0x05ee_df32),
        ..Config::default()
    });
    let mut steps = 0usize;
    let mut disagreeing = 0usize;
    let mut worst = [0.0f64; 3];
    // 20 batches of 1000 configurations with up to 60 cycles each: about 6 * 10^5 steps.
    for _ in 0..20 {
        let batch = cases.new_tree(&mut runner).unwrap().current();
        for (kind, policy, cycles) in batch {
            let mut a64 = build!(veer_assist, kind, policy);
            let mut a32 = build!(veer_assist_f32, kind, policy);
            // Both armed as after power-up (a neutral stick at rest): the assist starts held
            // until it sees one, and the cycles are to exercise the law.
            let arm = Cycle {
                readings: [None; 4],
                steer_rad: 0.0,
                force_n: 0.0,
                stamp_lag_s: 0.0,
                speed_mps: 0.0,
            };
            let before = 100.0 - 10.0 / 1024.0;
            assert_eq!(
                step!(veer_assist, a64, before, &arm),
                step!(veer_assist_f32, a32, before, &arm)
            );
            for (i, c) in cycles.iter().enumerate() {
                // 10 ms steps, exact in both types (integer milliseconds over 1000 = 2^3 5^3
                // are not, so the clock counts in 1/1024 s)
                let now = 100.0 + i as f32 * (10.0 / 1024.0);
                let x = step!(veer_assist, a64, now, c);
                let y = step!(veer_assist_f32, a32, now, c);
                // the f32 build keeps the guarantees on its own
                assert!(y.0.is_finite() && y.1.is_finite() && y.2.is_finite());
                assert!(y.0.abs() <= l32.steer_max_rad as f64);
                assert!(y.2 >= 0.0 && y.2 <= l32.brake_force_max_n as f64);
                assert!(y.1.abs() <= (l32.drive_force_max_n + l32.brake_force_max_n) as f64);
                steps += 1;
                let err = [
                    (x.0 - y.0).abs() / scale[0],
                    (x.1 - y.1).abs() / scale[1],
                    (x.2 - y.2).abs() / scale[2],
                ];
                if err.iter().any(|e| *e > TOLERANCE) {
                    disagreeing += 1;
                    if std::env::var("AGREE_DEBUG").is_ok() {
                        eprintln!(
                            "DIS {:?} p{} i{} {:?} {:?} {:?} {:?}",
                            kind,
                            policy,
                            i,
                            err,
                            x,
                            y,
                            &cycles[..=i]
                        );
                    }
                } else {
                    for (w, e) in worst.iter_mut().zip(err) {
                        *w = w.max(e);
                    }
                }
            }
        }
    }
    let share = 1.0 - disagreeing as f64 / steps as f64;
    eprintln!(
        "{steps} steps, {disagreeing} beyond {TOLERANCE} of full scale ({:.4} % agree); \
         worst agreeing error steer {:.2e}, force {:.2e}, brake {:.2e}",
        100.0 * share,
        worst[0],
        worst[1],
        worst[2]
    );
    assert!(steps > 100_000);
    assert!(
        share >= AGREEING_SHARE,
        "{disagreeing} of {steps} steps disagree"
    );
}
