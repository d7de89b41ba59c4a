//! Fresh-sample detection: which ADC readings of a slow sensor carry a new measurement.
//!
//! The GP2Y0A21 measures every 38.3 ms ± 9.6 ms and holds its output in between; a
//! control loop that reads it every 10 ms sees each measurement three or four times, and
//! nothing on the pin says when a new one arrived. The rule, for a reading `v` at `now_s`:
//!
//! - The current measurement has the value `v_ref` and was first seen at `fresh_s`; the
//!   last measurement found by a change (below) was first seen at `changed_s`.
//! - `v` is *fresh* if it differs from `v_ref` by more than `noise_v` (the output moved:
//!   a new measurement) and at least `period_min_s` has passed since `changed_s`. Two
//!   measurements are never closer than that, so a change sooner is the same measurement
//!   still settling (the output takes up to 5 ms to settle, and the loop may catch it
//!   halfway): `v_ref` follows it, and nothing else changes.
//! - `v` is also fresh if `period_max_s` has passed since `fresh_s` without a change: the
//!   sensor must have measured again, and found the same distance within the noise. When
//!   it did is not known, so this does not move `changed_s`: a real change just after it
//!   is still found at once.
//! - A fresh `v` becomes `v_ref`, and `now_s` becomes `fresh_s` (and `changed_s` for a
//!   change).
//! - The first reading, and the first after time went backwards, is fresh (as a change).
//! - A NaN or infinite reading or time is never fresh and leaves the state alone.
//!
//! The age reported is `now_s - fresh_s`: from when the measurement was first *seen*. The
//! measurement itself is older by up to one loop period (it arrived between two reads),
//! the sensor's output delay (5 ms), and, for a measurement found by the period rule, up
//! to `period_max_s - period_min_s`. Use it as a lower bound.

use crate::error::{ConfigError, check};

/// The fresh detector's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreshConfig {
    /// Largest change of a held output that is still noise (ADC and sensor ripple), V.
    pub noise_v: f64,
    /// The sensor's shortest measuring period, s: changes sooner are settling.
    pub period_min_s: f64,
    /// The sensor's longest measuring period, s: by then it has measured again.
    pub period_max_s: f64,
}

impl FreshConfig {
    /// The GP2Y0A21's measuring period, 38.3 ms ± 9.6 ms (datasheet), so 28.7 ms and
    /// 47.9 ms; noise 0.02 V, four steps of a 10-bit ADC on 5 V (an example: measure
    /// the spread of a held output on your board). At 80 cm 0.02 V is about 5 cm, so a
    /// small change far away is found by the period rule instead, at most 47.9 ms late.
    pub const GP2Y0A21: FreshConfig = FreshConfig {
        noise_v: 0.02,
        period_min_s: 0.0287,
        period_max_s: 0.0479,
    };

    /// Checks the values: all finite, `noise_v >= 0`, `period_min_s >= 0`,
    /// `period_max_s >= period_min_s` and `> 0`.
    ///
    /// # Errors
    /// The first field at fault, with what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("noise_v", self.noise_v, self.noise_v >= 0.0, "be >= 0")?;
        check(
            "period_min_s",
            self.period_min_s,
            self.period_min_s >= 0.0,
            "be >= 0",
        )?;
        check(
            "period_max_s",
            self.period_max_s,
            self.period_max_s >= self.period_min_s && self.period_max_s > 0.0,
            "be > 0 and >= period_min_s",
        )
    }
}

/// What the detector made of one reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Freshness {
    /// The reading carries a new measurement.
    pub fresh: bool,
    /// Time since the current measurement was first seen, s (a lower bound of its age;
    /// NaN before the first measurement or for a non-finite time).
    pub age_s: f64,
}

/// One sensor's fresh-sample state; the rule is in the [module docs](self).
///
/// # Example
/// ```
/// use veer_io::ir::{FreshConfig, FreshDetector};
/// let mut fresh = FreshDetector::new(FreshConfig::GP2Y0A21);
/// assert!(fresh.update(0.00, 1.20).fresh);
/// assert!(!fresh.update(0.01, 1.21).fresh); // the held output, with noise
/// assert!(!fresh.update(0.02, 1.20).fresh);
/// let f = fresh.update(0.03, 1.35); // moved, 30 ms after the last: a new measurement
/// assert!(f.fresh && f.age_s == 0.0);
/// assert!((fresh.update(0.04, 1.35).age_s - 0.01).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreshDetector {
    config: FreshConfig,
    /// The current measurement's value, V.
    ref_v: f64,
    /// When it was first seen, s (NaN: none yet).
    fresh_s: f64,
    /// When the last measurement found by a change was first seen, s.
    changed_s: f64,
    /// The last reading's time, s.
    last_s: f64,
}

impl FreshDetector {
    /// A detector with no measurement yet: its first reading is fresh.
    pub const fn new(config: FreshConfig) -> FreshDetector {
        FreshDetector {
            config,
            ref_v: f64::NAN,
            fresh_s: f64::NAN,
            changed_s: f64::NAN,
            last_s: f64::NAN,
        }
    }

    /// Forgets the current measurement (the next reading is fresh).
    pub fn reset(&mut self) {
        *self = FreshDetector::new(self.config);
    }

    /// The current measurement's value, V (NaN before the first).
    pub fn voltage_v(&self) -> f64 {
        self.ref_v
    }

    /// Judges the ADC reading `voltage_v` taken at `now_s`.
    pub fn update(&mut self, now_s: f64, voltage_v: f64) -> Freshness {
        if !now_s.is_finite() {
            return Freshness {
                fresh: false,
                age_s: f64::NAN,
            };
        }
        if !voltage_v.is_finite() {
            return Freshness {
                fresh: false,
                age_s: now_s - self.fresh_s,
            };
        }
        let first = self.fresh_s.is_nan() || now_s < self.last_s;
        self.last_s = now_s;
        let moved = (voltage_v - self.ref_v).abs() > self.config.noise_v;
        let changed = first || (moved && now_s - self.changed_s >= self.config.period_min_s);
        let repeated = !moved && now_s - self.fresh_s >= self.config.period_max_s;
        let fresh = changed || repeated;
        if changed {
            self.changed_s = now_s;
        }
        if fresh {
            self.fresh_s = now_s;
        }
        if fresh || moved {
            self.ref_v = voltage_v;
        }
        Freshness {
            fresh,
            age_s: now_s - self.fresh_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOOP_S: f64 = 0.01;

    fn detector() -> FreshDetector {
        FreshDetector::new(FreshConfig::GP2Y0A21)
    }

    #[test]
    fn a_held_output_is_one_measurement_and_its_age_grows() {
        let mut f = detector();
        assert_eq!(
            f.update(0.0, 1.0),
            Freshness {
                fresh: true,
                age_s: 0.0
            }
        );
        for k in 1..=4 {
            let r = f.update(k as f64 * LOOP_S, 1.0 + 0.015 * (k % 2) as f64);
            assert!(!r.fresh, "read {k}");
            assert!((r.age_s - k as f64 * LOOP_S).abs() < 1e-12);
        }
        // 50 ms >= 47.9 ms: the sensor has measured again, the same within the noise.
        let r = f.update(0.05, 1.0);
        assert!(r.fresh && r.age_s == 0.0);
    }

    #[test]
    fn a_change_after_the_shortest_period_is_a_new_measurement() {
        let mut f = detector();
        f.update(0.0, 1.0);
        assert!(!f.update(0.01, 1.0).fresh);
        assert!(!f.update(0.02, 1.0).fresh);
        assert!(f.update(0.03, 1.1).fresh);
        assert_eq!(f.voltage_v(), 1.1);
    }

    #[test]
    fn a_change_just_after_a_repeat_is_found_at_once() {
        let mut f = detector();
        f.update(0.0, 1.0); // a change (the first reading)
        // Held for 50 ms: the sensor must have measured again, the same.
        assert!(f.update(0.05, 1.0).fresh);
        // 10 ms later a new value: 60 ms after the last change, a new measurement.
        let r = f.update(0.06, 1.3);
        assert!(r.fresh && r.age_s == 0.0);
    }

    #[test]
    fn a_change_too_soon_is_the_same_measurement_settling() {
        let mut f = detector();
        f.update(0.0, 1.0);
        assert!(f.update(0.03, 1.05).fresh); // caught halfway through settling
        let r = f.update(0.04, 1.10); // settled, 10 ms later: the same measurement
        assert!(!r.fresh);
        assert!((r.age_s - 0.01).abs() < 1e-12);
        assert_eq!(f.voltage_v(), 1.10);
        // The next measurement is judged against the settled value.
        assert!(!f.update(0.06, 1.11).fresh);
        assert!(f.update(0.07, 1.30).fresh);
    }

    #[test]
    fn a_sensor_read_every_10_ms_gives_one_fresh_sample_per_measurement() {
        // Measurements every 38 ms, each visible from then on, the value stepping 0.1 V:
        // 1 s of reads finds each of the 27 measurements once.
        let mut f = detector();
        let mut found = 0;
        for i in 0..100 {
            let t = i as f64 * LOOP_S;
            let measurement = libm::floor(t / 0.038);
            let v = 1.0 + 0.1 * (measurement % 5.0);
            if f.update(t, v).fresh {
                found += 1;
            }
        }
        assert_eq!(found, 27);
    }

    #[test]
    fn faults_and_time_going_back() {
        let mut f = detector();
        let r = f.update(0.0, f64::NAN);
        assert!(!r.fresh && r.age_s.is_nan());
        f.update(0.0, 1.0);
        let r = f.update(0.02, f64::INFINITY);
        assert!(!r.fresh && (r.age_s - 0.02).abs() < 1e-12);
        assert!(!f.update(f64::NAN, 1.0).fresh);
        assert_eq!(f.voltage_v(), 1.0);
        // A clock that jumps back restarts the detector.
        f.update(0.03, 1.0);
        assert!(f.update(0.01, 1.0).fresh);
        f.reset();
        assert!(f.voltage_v().is_nan());
    }

    #[test]
    fn validate_names_the_bad_field() {
        assert_eq!(FreshConfig::GP2Y0A21.validate(), Ok(()));
        let e = FreshConfig {
            period_max_s: 0.01,
            ..FreshConfig::GP2Y0A21
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "period_max_s");
    }
}
