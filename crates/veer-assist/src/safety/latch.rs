//! The latched stop and the odometry check.
//!
//! A stop fault (a faulted reading under [`FaultPolicy::Stop`](crate::FaultPolicy::Stop), or
//! invalid odometry) latches: the stop lasts at least `fault_hold_s` after the last fault
//! and releases only after `fault_clear_cycles` consecutive clean cycles, so an intermittent
//! fault cannot toggle full braking at the control rate.
//!
//! Odometry is invalid when it is not finite or beyond `speed_max_mps`. The assist never
//! assumes standstill then: it brakes against the sign of the last valid speed, and
//! estimates the speed from `brake_decel_mps2` so that the brake fades out when the robot
//! should be at rest instead of driving it backward.
use crate::real::Real;

use crate::settings::Settings;

/// The stop latch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StopLatch {
    latched: bool,
    last_fault_s: Real,
    clean_cycles: u32,
}

impl StopLatch {
    pub(crate) const fn new() -> StopLatch {
        StopLatch {
            latched: false,
            last_fault_s: Real::NEG_INFINITY,
            clean_cycles: 0,
        }
    }

    /// One cycle at `now_s`; `fault` says whether a stop fault was seen in it. Returns
    /// whether the stop is in force.
    pub(crate) fn update(&mut self, settings: &Settings, now_s: Real, fault: bool) -> bool {
        if fault {
            self.latched = true;
            self.last_fault_s = now_s;
            self.clean_cycles = 0;
        } else if self.latched {
            self.clean_cycles = self.clean_cycles.saturating_add(1);
            // A NaN clock never satisfies the hold: the stop stays on.
            let held = now_s - self.last_fault_s >= settings.fault_hold_s;
            if held && self.clean_cycles >= settings.fault_clear_cycles {
                self.latched = false;
            }
        }
        self.latched
    }
}

/// The odometry check and the speed estimate used while odometry is invalid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OdometryCheck {
    /// The speed the assist works with, m/s: the measured one while valid, else the estimate.
    speed_mps: Real,
    last_s: Real,
}

impl OdometryCheck {
    pub(crate) const fn new() -> OdometryCheck {
        OdometryCheck {
            speed_mps: 0.0,
            last_s: Real::NAN,
        }
    }

    /// One cycle at `now_s` with the measured `speed_mps`. Returns the speed to use and
    /// whether the measurement was invalid.
    pub(crate) fn update(
        &mut self,
        settings: &Settings,
        now_s: Real,
        speed_mps: Real,
    ) -> (Real, bool) {
        let dt = now_s - self.last_s;
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
        if now_s.is_finite() {
            self.last_s = now_s;
        }
        let valid = speed_mps.is_finite() && speed_mps.abs() <= settings.speed_max_mps;
        if valid {
            self.speed_mps = speed_mps;
        } else {
            // Braking with the full limit against the last valid speed: the speed falls at
            // least as fast as this (drag and rolling resistance only help).
            let slower = (self.speed_mps.abs() - settings.brake_decel_mps2 * dt).max(0.0);
            self.speed_mps = slower.copysign(self.speed_mps);
        }
        (self.speed_mps, !valid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latch_holds_and_needs_clean_cycles() {
        let s = Settings::DEFAULT; // hold 0.5 s, 10 clean cycles
        let mut l = StopLatch::new();
        assert!(!l.update(&s, 0.0, false));
        assert!(l.update(&s, 1.0, true));
        // Clean cycles alone do not release it before the hold time...
        let mut t = 1.0;
        for _ in 0..20 {
            t += 0.01;
            assert!(l.update(&s, t, false));
        }
        // ...and an intermittent fault restarts both the hold and the count.
        assert!(l.update(&s, 1.3, true));
        t = 1.3;
        while l.update(&s, t, false) {
            t += 0.01;
            assert!(t < 2.0);
        }
        assert!(t >= 1.8 - 1e-9, "{t}");
        assert!(l.update(&s, Real::NAN, true));
        assert!(l.update(&s, 10.0, false), "a NaN clock keeps the stop on");
    }

    #[test]
    fn invalid_odometry_is_never_standstill() {
        let s = Settings::DEFAULT;
        let mut o = OdometryCheck::new();
        assert_eq!(o.update(&s, 0.0, 0.4), (0.4, false));
        // Lost: the estimate starts at the last valid speed and falls at brake_decel (2.25).
        let (v, bad) = o.update(&s, 0.1, Real::NAN);
        assert!(bad && (v - (0.4 - 2.25 * 0.1)).abs() < 1e-12, "{v}");
        let (v, _) = o.update(&s, 0.15, 99.0); // beyond speed_max_mps: also invalid
        assert!((v - (0.175 - 2.25 * 0.05)).abs() < 1e-12, "{v}");
        assert_eq!(o.update(&s, 1.0, Real::INFINITY), (0.0, true));
        // Reversing: the estimate keeps the sign.
        let mut o = OdometryCheck::new();
        o.update(&s, 0.0, -0.3);
        let (v, _) = o.update(&s, 0.1, Real::NAN);
        assert!((v + 0.075).abs() < 1e-12, "{v}");
    }
}
