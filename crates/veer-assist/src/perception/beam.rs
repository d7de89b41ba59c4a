//! What perception starts from, one sensor at a time: its beam ([`Ray`]), where the beam hit
//! this step ([`Hit`]), and its guarded distance with the measured range rate ([`Beam`],
//! [`RangeRate`]).
//!
//! Frame: the rear-axle frame, `x` forward, `y` left, m.
use crate::real::Real;

/// One sensor's use this step: where its beam hit, in the rear-axle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Hit {
    pub x: Real,
    pub y: Real,
    /// Whether the distance is near enough the sensor's minimum range that it may be
    /// folded back (within 3 cm of it): too unsure to steer toward.
    pub near_fold: bool,
    pub side_looking: bool,
    pub side: i8,
}

/// One sensor's beam in the rear-axle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Ray {
    /// Where the beam starts, m.
    pub x: Real,
    pub y: Real,
    /// The beam's direction (unit).
    pub ux: Real,
    pub uy: Real,
    /// A distance at or below this is in the fold band: the minimum range plus the band, m
    /// (`-inf` while the range guard is off: no fold band, so no wall is carried).
    pub fold_m: Real,
    /// The noise allowed on a reading, m (the range guard's `noise_margin_m`).
    pub noise_m: Real,
    pub side_looking: bool,
    pub side: i8,
}

impl Ray {
    /// A placeholder for an empty sensor slot.
    pub(crate) const NONE: Ray = Ray {
        x: 0.0,
        y: 0.0,
        ux: 1.0,
        uy: 0.0,
        fold_m: 0.0,
        noise_m: 0.0,
        side_looking: false,
        side: 0,
    };
}

/// One sensor's beam this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Beam {
    /// Guarded distance, m.
    pub distance_m: Real,
    /// Cosine of the beam's angle from the heading.
    pub cos_beam: Real,
    /// Measured range rate, m/s, positive opening.
    pub range_rate_mps: Real,
}

/// One beam's measured range rate: the differenced distance, low-passed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RangeRate {
    last_m: Real,
    last_s: Real,
    rate_mps: Real,
}

impl RangeRate {
    pub(crate) const fn new() -> RangeRate {
        RangeRate {
            last_m: Real::NAN,
            last_s: Real::NAN,
            rate_mps: 0.0,
        }
    }

    /// The filtered rate after `distance_m` at `now_s` (`None`: no distance, forgotten),
    /// m/s, positive opening.
    pub(crate) fn update(&mut self, filter_s: Real, now_s: Real, distance_m: Option<Real>) -> Real {
        let Some(d) = distance_m else {
            *self = RangeRate::new();
            return 0.0;
        };
        let dt = now_s - self.last_s;
        if dt > 0.0 && dt.is_finite() && self.last_m.is_finite() {
            let raw = (d - self.last_m) / dt;
            if raw.is_finite() {
                self.rate_mps += (raw - self.rate_mps) * (dt / filter_s).min(1.0);
            }
        }
        if dt > 0.0 || dt.is_nan() {
            self.last_m = d;
            self.last_s = now_s;
        }
        self.rate_mps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_range_rate_follows_a_closing_wall_and_forgets_a_lost_one() {
        let mut r = RangeRate::new();
        let mut rate = 0.0;
        for k in 0..50 {
            let t = 0.02 * k as Real;
            rate = r.update(0.1, t, Some(0.5 - 0.3 * t));
        }
        assert!((rate + 0.3).abs() < 1e-3, "{rate}");
        assert_eq!(r.update(0.1, 1.0, None), 0.0);
        assert_eq!(
            r.update(0.1, 1.02, Some(0.2)),
            0.0,
            "a first distance has no rate"
        );
    }
}
