//! A base with its own speed controller: drive force to a speed set-point and back.
//!
//! The base holds whatever speed it is given, so a force becomes the speed it would
//! reach over one control period `T`: `v_set = v + (F / m) T` from the measured speed
//! `v`. A force against the motion (braking) slows the set-point toward zero and stops
//! there, never past it: braking must not reverse the robot. From rest a force drives.
//! The set-point is then limited to `±speed_max_mps`. Back: `F = m (v_set - v) / T`.

use crate::clamp;
use crate::error::{ConfigError, check};

/// A speed-controlled base.
///
/// # Example
/// ```
/// use veer_io::actuator::VelocityBase;
/// let b = VelocityBase::EXAMPLE;
/// // 1.33 N on 1.33 kg for 10 ms: 0.01 m/s faster.
/// assert!((b.setpoint_mps(1.33, 0.30) - 0.31).abs() < 1e-12);
/// // The full 3 N brake at 0.01 m/s: stops at zero, does not reverse.
/// assert_eq!(b.setpoint_mps(-3.0, 0.01), 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityBase {
    /// Mass `m`, kg: turns a force into an acceleration.
    pub mass_kg: f64,
    /// Control period `T`, s: how far ahead each set-point is.
    pub period_s: f64,
    /// Largest set-point either way, m/s.
    pub speed_max_mps: f64,
}

impl VelocityBase {
    /// veer's robot as an example: the paper's 1.33 kg (Table 1), a 10 ms control
    /// period, and 0.5 m/s, about the simulated robot's top speed (0.49 m/s).
    pub const EXAMPLE: VelocityBase = VelocityBase {
        mass_kg: 1.33,
        period_s: 0.01,
        speed_max_mps: 0.5,
    };

    /// Checks the values: all finite and `> 0`.
    ///
    /// # Errors
    /// The first field at fault, with what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("mass_kg", self.mass_kg, self.mass_kg > 0.0, "be > 0")?;
        check("period_s", self.period_s, self.period_s > 0.0, "be > 0")?;
        check(
            "speed_max_mps",
            self.speed_max_mps,
            self.speed_max_mps > 0.0,
            "be > 0",
        )
    }

    /// The speed set-point for drive force `force_n` (N, forward positive) at the measured
    /// speed `speed_mps` (m/s, forward positive), m/s: see the [module docs](self). A
    /// non-finite force or speed gives 0, stop: the safe output (the base's own ramp
    /// limits the deceleration).
    pub fn setpoint_mps(&self, force_n: f64, speed_mps: f64) -> f64 {
        if !(force_n.is_finite() && speed_mps.is_finite()) {
            return 0.0;
        }
        let mut v = speed_mps + force_n / self.mass_kg * self.period_s;
        let braking = force_n * speed_mps < 0.0;
        if braking && v * speed_mps < 0.0 {
            v = 0.0; // braking stops at rest, never reverses
        }
        let v = clamp(v, -self.speed_max_mps, self.speed_max_mps);
        if v.is_nan() { 0.0 } else { v }
    }

    /// The drive force, N, that asks for the set-point `setpoint_mps` at the measured
    /// `speed_mps`: the inverse of [`VelocityBase::setpoint_mps`] when it is not limited.
    /// NaN for a non-finite input.
    pub fn force_n(&self, setpoint_mps: f64, speed_mps: f64) -> f64 {
        if !(setpoint_mps.is_finite() && speed_mps.is_finite()) {
            return f64::NAN;
        }
        self.mass_kg * (setpoint_mps - speed_mps) / self.period_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: VelocityBase = VelocityBase::EXAMPLE;

    #[test]
    fn force_and_set_point_round_trip_when_not_limited() {
        for v in [-0.4, -0.1, 0.0, 0.1, 0.4] {
            for f in [-3.0, -0.5, 0.0, 0.5, 3.0] {
                let s = B.setpoint_mps(f, v);
                let limited = (s == 0.0 && f * v < 0.0) || s.abs() == 0.5;
                if !limited {
                    assert!((B.force_n(s, v) - f).abs() < 1e-9, "{f} N at {v} m/s");
                }
            }
        }
        // 3 N for 10 ms on 1.33 kg is 0.0226 m/s.
        assert!((B.setpoint_mps(3.0, 0.2) - (0.2 + 3.0 / 1.33 * 0.01)).abs() < 1e-12);
    }

    #[test]
    fn braking_stops_at_rest_either_way() {
        assert_eq!(B.setpoint_mps(-3.0, 0.01), 0.0);
        assert_eq!(B.setpoint_mps(3.0, -0.01), 0.0);
        // Not yet at rest: slower, same sign.
        let v = B.setpoint_mps(-1.33, 0.3);
        assert!((v - 0.29).abs() < 1e-12);
        // From rest a force drives, either way.
        assert!(B.setpoint_mps(-1.0, 0.0) < 0.0);
        assert!(B.setpoint_mps(1.0, 0.0) > 0.0);
    }

    #[test]
    fn the_set_point_is_limited() {
        assert_eq!(B.setpoint_mps(3.0, 0.499), 0.5);
        assert_eq!(B.setpoint_mps(-3.0, -0.499), -0.5);
        // A robot pushed beyond the limit gets the limit, not more.
        assert_eq!(B.setpoint_mps(0.0, 0.8), 0.5);
    }

    #[test]
    fn non_finite_inputs_stop_or_give_nan() {
        for (f, v) in [(f64::NAN, 0.3), (f64::INFINITY, 0.3), (1.0, f64::NAN)] {
            assert_eq!(B.setpoint_mps(f, v), 0.0);
        }
        assert!(B.force_n(f64::NAN, 0.0).is_nan());
        assert!(B.force_n(0.1, f64::NEG_INFINITY).is_nan());
        let broken = VelocityBase {
            mass_kg: 0.0,
            speed_max_mps: -1.0,
            ..B
        };
        // 0 N on 0 kg is 0 / 0: guarded to a stop, not passed on as NaN.
        assert_eq!(broken.setpoint_mps(0.0, 0.2), 0.0);
    }

    #[test]
    fn validate_names_the_bad_field() {
        assert_eq!(B.validate(), Ok(()));
        let e = VelocityBase { period_s: 0.0, ..B }.validate().unwrap_err();
        assert_eq!(e.field, "period_s");
    }
}
