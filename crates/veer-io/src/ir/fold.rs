//! Fold-back flagging: an outward jump from near the minimum range is possibly an object
//! nearer than the sensor resolves, not one far away.
//!
//! A Sharp sensor's voltage peaks near 7-10 cm and falls again for nearer objects, so an
//! object at 4 cm gives the voltage of one at 25 cm or beyond (no return). One sample
//! cannot tell them apart; the history can: an object does not get from the edge of the
//! fold to far away faster than the robot moves.
//!
//! The rule, per sample (distances as [`Curve::distance_m`](super::Curve::distance_m)
//! gives them, at time `now_s`):
//!
//! - The last *trusted* distance `last` was taken at `last_s`. A new distance `d` is an
//!   implausible outward jump if `d > last + max_outward_rate_mps (now_s - last_s) +
//!   noise_margin_m`.
//! - An implausible jump when `last <= range_min_m + band_m` starts a fold: the sample is
//!   *possibly folded* and reads as `range_min_m`.
//! - While folded, every sample is possibly folded, until one comes back within
//!   `range_min_m + band_m` (the object left the fold the way it came) or `hold_s` has
//!   passed since the fold began (the object really went away). That sample is trusted.
//! - Anything else is trusted. An implausible jump from farther away is not a fold (a
//!   lost sample, a wall that ended); the assist's range guard judges those.
//! - NaN (a fault) and a non-finite time pass through and leave the history alone.
//!
//! What it cannot catch: a slow approach into the fold. Deep in the fold the reading rises
//! smoothly as the object comes nearer, at about the rate the robot closes on it, which
//! looks like an object moving away. Only the robot's own motion tells those apart; the
//! assist's `fold` module carries the wall by odometry for that.

use crate::error::{ConfigError, check};

/// The fold detector's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FoldConfig {
    /// The sensor's minimum range, m.
    pub range_min_m: f64,
    /// A trusted distance within this of the minimum range is at the edge of the fold, m.
    pub band_m: f64,
    /// The fastest an object can plausibly move away from the sensor, m/s.
    pub max_outward_rate_mps: f64,
    /// Allowance for the sensor's noise on top of the rate, m.
    pub noise_margin_m: f64,
    /// Longest a fold lasts without the reading coming back to the band, s.
    pub hold_s: f64,
}

impl FoldConfig {
    /// For a GP2Y0A21 on veer's robot, the assist's range-guard values: minimum range
    /// 0.10 m (datasheet); band 0.03 m (at the robot's 0.5 m/s top speed it closes 2 cm in
    /// one 38 ms measuring period, so from within 3 cm of the minimum the next sample can
    /// be in the fold); rate 1.5 m/s (three times the top speed); noise margin 0.03 m
    /// (twice the sensor's noise at 0.8 m); hold 0.3 s (eight measuring periods).
    pub const GP2Y0A21: FoldConfig = FoldConfig {
        range_min_m: 0.10,
        band_m: 0.03,
        max_outward_rate_mps: 1.5,
        noise_margin_m: 0.03,
        hold_s: 0.3,
    };

    /// Checks the values: all finite, `range_min_m > 0`, the others `>= 0`.
    ///
    /// # Errors
    /// The first field at fault, with what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "range_min_m",
            self.range_min_m,
            self.range_min_m > 0.0,
            "be > 0",
        )?;
        check("band_m", self.band_m, self.band_m >= 0.0, "be >= 0")?;
        check(
            "max_outward_rate_mps",
            self.max_outward_rate_mps,
            self.max_outward_rate_mps >= 0.0,
            "be >= 0",
        )?;
        check(
            "noise_margin_m",
            self.noise_margin_m,
            self.noise_margin_m >= 0.0,
            "be >= 0",
        )?;
        check("hold_s", self.hold_s, self.hold_s >= 0.0, "be >= 0")
    }
}

/// What the detector made of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FoldCheck {
    /// The distance to use, m: the sample's, or the minimum range when possibly folded.
    pub distance_m: f64,
    /// The sample may be an object nearer than the minimum range.
    pub possibly_folded: bool,
}

/// One sensor's fold-back state; the rule is in the [module docs](self).
///
/// # Example
/// ```
/// use veer_io::ir::{FoldConfig, FoldDetector};
/// let mut fold = FoldDetector::new(FoldConfig::GP2Y0A21);
/// assert!(!fold.check(0.000, 0.11).possibly_folded);
/// // 38 ms later the object reads as gone: from 11 cm, that is the fold.
/// let c = fold.check(0.038, f64::INFINITY);
/// assert!(c.possibly_folded);
/// assert_eq!(c.distance_m, 0.10);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FoldDetector {
    config: FoldConfig,
    /// Last trusted distance, m (NaN: none yet).
    last_m: f64,
    last_s: f64,
    /// When the current fold began, s (NaN: not folded).
    folded_since_s: f64,
}

impl FoldDetector {
    /// A detector with no history: its first sample is trusted.
    pub const fn new(config: FoldConfig) -> FoldDetector {
        FoldDetector {
            config,
            last_m: f64::NAN,
            last_s: f64::NAN,
            folded_since_s: f64::NAN,
        }
    }

    /// Forgets the history (the next sample is trusted).
    pub fn reset(&mut self) {
        *self = FoldDetector::new(self.config);
    }

    /// Whether the detector is in a fold now.
    pub fn is_folded(&self) -> bool {
        !self.folded_since_s.is_nan()
    }

    /// Judges the sample `distance_m` (`+inf`: no return) taken at `now_s`.
    pub fn check(&mut self, now_s: f64, distance_m: f64) -> FoldCheck {
        let c = &self.config;
        if distance_m.is_nan() || distance_m == f64::NEG_INFINITY || !now_s.is_finite() {
            return FoldCheck {
                distance_m,
                possibly_folded: false,
            };
        }
        if self.last_m.is_nan() {
            return self.trust(now_s, distance_m);
        }
        let edge_m = c.range_min_m + c.band_m;
        if self.is_folded() {
            if distance_m <= edge_m || now_s - self.folded_since_s > c.hold_s {
                return self.trust(now_s, distance_m);
            }
            return self.folded();
        }
        let dt_s = (now_s - self.last_s).max(0.0);
        let plausible_m = self.last_m + c.max_outward_rate_mps * dt_s + c.noise_margin_m;
        if distance_m > plausible_m && self.last_m <= edge_m {
            self.folded_since_s = now_s;
            return self.folded();
        }
        self.trust(now_s, distance_m)
    }

    fn trust(&mut self, now_s: f64, distance_m: f64) -> FoldCheck {
        self.last_m = distance_m;
        self.last_s = now_s;
        self.folded_since_s = f64::NAN;
        FoldCheck {
            distance_m,
            possibly_folded: false,
        }
    }

    fn folded(&self) -> FoldCheck {
        FoldCheck {
            distance_m: self.config.range_min_m,
            possibly_folded: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.038; // one measuring period

    fn folded(f: &mut FoldDetector, t: f64, d: f64) -> bool {
        f.check(t, d).possibly_folded
    }

    #[test]
    fn a_jump_out_of_the_fold_is_flagged_until_the_reading_comes_back() {
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        assert!(!folded(&mut f, 0.0, 0.12));
        // 0.12 + 1.5 * 0.038 + 0.03 = 0.207 m is the most plausible: 0.25 m is a fold.
        let c = f.check(T, 0.25);
        assert_eq!(
            c,
            FoldCheck {
                distance_m: 0.10,
                possibly_folded: true
            }
        );
        assert!(f.is_folded());
        // Still far, still folded, even once the rate would allow it.
        assert!(folded(&mut f, 2.0 * T, f64::INFINITY));
        assert!(folded(&mut f, 5.0 * T, 0.5));
        // Backing out, the reading passes the fold again: trusted from there.
        assert!(!folded(&mut f, 6.0 * T, 0.11));
        assert!(!f.is_folded());
        assert!(!folded(&mut f, 7.0 * T, 0.14));
    }

    #[test]
    fn a_fold_that_never_comes_back_is_believed_after_the_hold() {
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        f.check(0.0, 0.10);
        assert!(folded(&mut f, 0.04, 0.6));
        assert!(folded(&mut f, 0.33, 0.6)); // 0.29 s into the fold: still held
        let c = f.check(0.35, 0.6);
        assert_eq!((c.distance_m, c.possibly_folded), (0.6, false));
    }

    #[test]
    fn plausible_moves_and_jumps_from_afar_are_not_folds() {
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        f.check(0.0, 0.12);
        // Within the rate: the object moved away.
        assert!(!folded(&mut f, T, 0.20));
        // From 0.20 m (outside the band) even a jump to no return is not a fold.
        assert!(!folded(&mut f, 2.0 * T, f64::INFINITY));
        // From no return every reading is inward and trusted.
        assert!(!folded(&mut f, 3.0 * T, 0.10));
        // Just outside the band: 0.131 m, then a jump.
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        f.check(0.0, 0.131);
        assert!(!folded(&mut f, T, 0.5));
        // Just inside it.
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        f.check(0.0, 0.129);
        assert!(folded(&mut f, T, 0.5));
    }

    #[test]
    fn faults_pass_through_and_keep_the_history() {
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        f.check(0.0, 0.11);
        let c = f.check(T, f64::NAN);
        assert!(c.distance_m.is_nan() && !c.possibly_folded);
        assert_eq!(f.check(T, f64::NEG_INFINITY).distance_m, f64::NEG_INFINITY);
        assert!(!f.check(f64::NAN, 0.5).possibly_folded);
        // The history from before the faults still flags the jump.
        assert!(folded(&mut f, 2.0 * T, f64::INFINITY));
        f.reset();
        assert!(!f.is_folded());
        assert!(!folded(&mut f, 3.0 * T, f64::INFINITY));
    }

    #[test]
    fn time_going_backwards_counts_as_no_time() {
        let mut f = FoldDetector::new(FoldConfig::GP2Y0A21);
        f.check(1.0, 0.11);
        // dt clamps to zero: 0.11 + 0.03 = 0.14 is the most plausible.
        assert!(folded(&mut f, 0.5, 0.2));
    }

    #[test]
    fn validate_names_the_bad_field() {
        let c = FoldConfig::GP2Y0A21;
        assert_eq!(c.validate(), Ok(()));
        let e = FoldConfig { hold_s: -1.0, ..c }.validate().unwrap_err();
        assert_eq!(e.field, "hold_s");
        let e = FoldConfig {
            range_min_m: f64::NAN,
            ..c
        }
        .validate()
        .unwrap_err();
        assert_eq!((e.field, e.requirement), ("range_min_m", "be finite"));
    }
}
