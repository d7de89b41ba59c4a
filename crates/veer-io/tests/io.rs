//! End to end: a calibration fitted from noisy samples reads distances within a centimetre;
//! the reading chain (fresh samples, curve, fold-back, median) on a simulated sensor; and
//! no public function panics or leaves its documented range, whatever it is given.

use veer_io::actuator::{DcMotor, Direction, Servo, VelocityBase};
use veer_io::ir::{
    Curve, FoldConfig, FoldDetector, FreshConfig, FreshDetector, InverseModel, Median3, Table, fit,
};

/// A small deterministic generator (SplitMix64), so the test needs no `rand`.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal, by Box-Muller.
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A unit that differs from the datasheet's typical curve by about its spread.
const UNIT: InverseModel = InverseModel {
    k_vm: 0.275,
    d0_m: 0.024,
    v0_v: 0.062,
    ..InverseModel::GP2Y0A21_TYPICAL
};

/// The ADC's step, V (10 bits on 5 V).
const ADC_STEP_V: f64 = 5.0 / 1024.0;

/// 71 samples of `UNIT`, 0.10-0.80 m every centimetre, with Gaussian voltage noise of
/// `noise_v`, V, and quantised to `step_v` (0: not quantised), as an ADC reads them.
fn samples(seed: u64, noise_v: f64, step_v: f64) -> Vec<(f64, f64)> {
    let mut rng = SplitMix(seed);
    (0..=70)
        .map(|i| {
            let d = 0.10 + 0.01 * i as f64;
            let v = UNIT.voltage_v(d) + noise_v * rng.normal();
            let v = if step_v > 0.0 {
                (v / step_v).round() * step_v
            } else {
                v
            };
            (d, v)
        })
        .collect()
}

/// RMS and largest error, m, of `model`'s curve against `UNIT`'s on a 1 mm grid over
/// 0.10-0.80 m. The curve alone: through the window a true 0.80 m that the fit puts a
/// hair beyond 0.80 m would read as no return, which is right but not an error in metres.
fn against_the_truth(model: &InverseModel) -> (f64, f64) {
    let (mut sq, mut max) = (0.0, 0.0_f64);
    for i in 0..=700 {
        let d = 0.10 + 0.001 * i as f64;
        let e = (model.curve_distance_m(UNIT.voltage_v(d)) - d).abs();
        sq += e * e;
        max = max.max(e);
    }
    ((sq / 701.0).sqrt(), max)
}

#[test]
fn a_calibration_round_trips_within_a_centimetre() {
    // 5 mV of noise, about a 10-bit ADC step on 5 V, and that step's quantisation: at
    // 80 cm that alone is 1.2 cm of distance (the curve falls 0.4 V/m there), about the
    // sensor's own noise. 20 seeds, so that no lucky draw passes it.
    let mut worst = [0.0_f64; 4]; // rms and max over the samples, rms and max vs truth
    for seed in 1..=20 {
        let f = fit(&samples(seed, 0.005, ADC_STEP_V)).unwrap();
        // The check: RMS distance error under 1 cm over 0.10-0.80 m, against the
        // samples (their noise included).
        assert!(f.rms_error_m < 0.01, "seed {seed}: {f:?}");
        // Against the true curve the fit itself adds a few millimetres at most: the
        // datasheet's typical curve is over 4 cm off this unit (the next test).
        let (rms, max) = against_the_truth(&f.model);
        assert!(rms < 0.005 && max < 0.012, "seed {seed}: {rms} {max}");
        // The parameters trade off against one another (a larger k with a larger d0
        // bends the curve alike), so at this noise they are near, not exact.
        let m = f.model;
        assert!(
            (m.k_vm / UNIT.k_vm - 1.0).abs() < 0.06,
            "seed {seed}: {m:?}"
        );
        assert!((m.d0_m - UNIT.d0_m).abs() < 0.01, "seed {seed}: {m:?}");
        assert!((m.v0_v - UNIT.v0_v).abs() < 0.02, "seed {seed}: {m:?}");
        for (w, x) in worst
            .iter_mut()
            .zip([f.rms_error_m, f.max_error_m, rms, max])
        {
            *w = w.max(x);
        }
    }
    eprintln!(
        "worst of 20 seeds: over the samples rms {:.4} m, max {:.4} m; against the true \
         curve rms {:.4} m, max {:.4} m",
        worst[0], worst[1], worst[2], worst[3]
    );
}

#[test]
fn with_little_noise_the_parameters_come_back() {
    // 0.5 mV: a 12-bit ADC averaged over a few readings per distance.
    for seed in 1..=20 {
        let f = fit(&samples(seed, 0.0005, 0.0)).unwrap();
        let m = f.model;
        assert!(
            (m.k_vm / UNIT.k_vm - 1.0).abs() < 0.01,
            "seed {seed}: {m:?}"
        );
        assert!((m.d0_m - UNIT.d0_m).abs() < 0.001, "seed {seed}: {m:?}");
        assert!((m.v0_v - UNIT.v0_v).abs() < 0.003, "seed {seed}: {m:?}");
        assert!(f.rms_error_m < 0.001, "seed {seed}: {f:?}");
    }
}

#[test]
fn a_unit_read_through_the_typical_curve_is_centimetres_off() {
    // Why calibrate: UNIT through the datasheet's typical curve.
    let max = (0..=70)
        .map(|i| {
            let d = 0.10 + 0.01 * i as f64;
            (InverseModel::GP2Y0A21_TYPICAL.distance_m(UNIT.voltage_v(d)) - d).abs()
        })
        .fold(0.0, f64::max);
    assert!(max > 0.04, "{max}");
}

/// The voltage of a GP2Y0A21 at `d`: `UNIT`'s curve, and below 10 cm the simulator's
/// fold-back (veer-sim reads `d_min^2 / d` there), as the voltage of that distance.
fn sensor_v(d: f64) -> f64 {
    let folded = if d < 0.10 { 0.10 * 0.10 / d } else { d };
    UNIT.voltage_v(folded)
}

/// One control loop at 10 ms over a sensor measuring every 38 ms, through the chain;
/// returns the distance the driver reports at each loop.
fn drive(distance_at: impl Fn(f64) -> f64, loops: usize) -> Vec<(f64, f64, bool)> {
    let mut fresh = FreshDetector::new(FreshConfig::GP2Y0A21);
    let mut fold = FoldDetector::new(FoldConfig::GP2Y0A21);
    let mut median = Median3::new();
    let (mut out_m, mut folded) = (f64::NAN, false);
    let mut rows = Vec::new();
    for i in 0..loops {
        let t = i as f64 * 0.01;
        let measured_at = (t / 0.038).floor() * 0.038; // the held measurement's time
        let v = sensor_v(distance_at(measured_at));
        if fresh.update(t, v).fresh {
            let check = fold.check(t, UNIT.distance_m(v));
            folded = check.possibly_folded;
            out_m = median.push(check.distance_m);
        }
        rows.push((t, out_m, folded));
    }
    rows
}

#[test]
fn an_object_that_jumps_into_the_fold_reads_near_not_far() {
    // 12 cm for 0.3 s, then 4 cm (a hand in front of the sensor), which folds to 25 cm.
    let rows = drive(|t| if t < 0.3 { 0.12 } else { 0.04 }, 80);
    for &(t, d, folded) in rows.iter().take(60) {
        if t > 0.1 {
            // Never farther than 12 cm (plus a few mm for the fit of the median).
            assert!(d <= 0.12 + 1e-9, "{t} s: {d} m");
        }
        // The 4 cm measurement (taken at 0.304 s) is seen at 0.31 s and flagged; the
        // median reads the minimum range from the next measurement on, within the fold's
        // 0.3 s hold.
        if t > 0.305 {
            assert!(folded, "{t} s");
        }
        if t > 0.355 {
            assert!((d - 0.10).abs() < 1e-9, "{t} s: {d} m");
        }
    }
    // Without the fold detector the chain reports 25 cm.
    assert!((UNIT.distance_m(sensor_v(0.04)) - 0.25).abs() < 1e-9);
    // After the hold an object that stays in the fold is believed far: the documented
    // limit of a rule that has only the readings (the assist carries walls by odometry).
    let (t, d, folded) = rows[79];
    assert!(!folded && (d - 0.25).abs() < 1e-9, "{t} s: {d} m");
}

#[test]
fn a_single_lost_measurement_does_not_reach_the_output() {
    // A wall at 40 cm; one measurement (at 0.38 s) is lost and reads as no return.
    let lost = |t: f64| if (t - 0.38).abs() < 1e-6 { 2.0 } else { 0.40 };
    let rows = drive(lost, 100);
    assert!(
        rows.iter()
            .skip(5)
            .all(|&(_, d, _)| (d - 0.40).abs() < 1e-9),
        "{rows:?}"
    );
}

/// Values that break careless float code.
const NASTY: [f64; 13] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    -1.0,
    1e300,
    -1e300,
    1e-300,
    f64::MIN_POSITIVE,
    0.1,
    0.4,
    2.3,
];

#[test]
fn no_public_function_panics_and_commands_stay_in_range() {
    let table = Table::new(&[(0.10, 2.30), (0.20, 1.28), (0.40, 0.70), (0.80, 0.40)]).unwrap();
    let broken_model = InverseModel {
        k_vm: f64::NAN,
        d0_m: -1.0,
        v0_v: f64::INFINITY,
        range_min_m: 1.0,
        range_max_m: -1.0,
    };
    for &x in &NASTY {
        for &y in &NASTY {
            for curve in [
                &InverseModel::GP2Y0A21_TYPICAL as &dyn Curve,
                &table,
                &broken_model,
            ] {
                let d = curve.distance_m(x);
                let _ = (curve.voltage_v(x), curve.curve_distance_m(x));
                // A valid curve reads a distance in its window, no return, or NaN for a
                // non-finite voltage, nothing else.
                if curve.window_m().0 < curve.window_m().1 {
                    let (lo, hi) = curve.window_m();
                    if x.is_finite() {
                        assert!(d == f64::INFINITY || (lo..=hi).contains(&d), "{x} V -> {d}");
                    } else {
                        assert!(d.is_nan(), "{x} V -> {d}");
                    }
                }
            }
            let mut fold = FoldDetector::new(FoldConfig::GP2Y0A21);
            let mut fresh = FreshDetector::new(FreshConfig::GP2Y0A21);
            let mut median = Median3::new();
            for (t, v) in [(0.0, 0.3), (x, y), (y, x), (1.0, x)] {
                let _ = (fold.check(t, v), fresh.update(t, v), median.push(v));
            }
            let _ = fit(&[(x, y), (y, x), (0.3, 0.9), (0.5, 0.6)]);
            let _ = fit(&[(0.1, x), (0.3, y), (0.8, 0.4)]);

            for servo in [
                Servo::HOBBY,
                Servo {
                    direction: Direction::Reversed,
                    centre_us: 1450.0,
                    ..Servo::HOBBY
                },
            ] {
                let p = servo.pulse_us(x);
                assert!((1000.0..=2000.0).contains(&p), "{x} rad -> {p} us");
                let a = servo.angle_rad(x);
                if x.is_finite() {
                    assert!(a.abs() <= 0.61, "{x} us -> {a}");
                } else {
                    assert!(a.is_nan(), "{x} us -> {a}");
                }
            }
            let duty = DcMotor::SMALL_ROBOT_EXAMPLE.duty(x, y);
            assert!(
                (-1.0..=1.0).contains(&duty.duty),
                "{x} N at {y} rad/s: {duty:?}"
            );
            let _ = DcMotor::SMALL_ROBOT_EXAMPLE.force_n(x, y);
            let v = VelocityBase::EXAMPLE.setpoint_mps(x, y);
            assert!((-0.5..=0.5).contains(&v), "{x} N at {y} m/s: {v}");
            // Braking never reverses.
            if x.is_finite() && y.is_finite() && x * y < 0.0 {
                assert!(v * y >= 0.0, "{x} N at {y} m/s: {v}");
            }
            let _ = VelocityBase::EXAMPLE.force_n(x, y);
            // Broken configurations: no panic.
            let bad_servo = Servo {
                pulse_min_us: x,
                pulse_max_us: y,
                us_per_rad: x,
                angle_max_rad: y,
                centre_us: x,
                direction: Direction::Normal,
            };
            let _ = (
                bad_servo.pulse_us(y),
                bad_servo.angle_rad(x),
                bad_servo.validate(),
            );
            let bad_motor = DcMotor {
                wheel_radius_m: x,
                gear_ratio: y,
                torque_constant_nm_per_a: x,
                resistance_ohm: y,
                supply_v: x,
            };
            let d = bad_motor.duty(y, x);
            assert!((-1.0..=1.0).contains(&d.duty), "{d:?}");
            let bad_base = VelocityBase {
                mass_kg: x,
                period_s: y,
                speed_max_mps: x,
            };
            assert!(!bad_base.setpoint_mps(y, x).is_nan());
            let _ = bad_base.validate();
            let bad_fold = FoldConfig {
                range_min_m: x,
                band_m: y,
                max_outward_rate_mps: x,
                noise_margin_m: y,
                hold_s: x,
            };
            let mut f = FoldDetector::new(bad_fold);
            let _ = (f.check(0.0, 0.1), f.check(1.0, y), bad_fold.validate());
            let bad_fresh = FreshConfig {
                noise_v: x,
                period_min_s: y,
                period_max_s: x,
            };
            let mut f = FreshDetector::new(bad_fresh);
            let _ = (f.update(0.0, 1.0), f.update(0.5, y), bad_fresh.validate());
        }
    }
}
