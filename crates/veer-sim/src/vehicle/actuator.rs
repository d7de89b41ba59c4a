//! Steering actuator: turns a commanded wheel angle into the actual wheel angle.
//!
//! Models a hobby steering servo as, in order: a hard angle limit applied to the command,
//! an optional first-order lag, and a slew-rate limit. The result is clamped to the angle
//! limit again. It is stepped once per physics step, before the vehicle, and its output is
//! held constant over that vehicle step.
//!
//! Not modelled: backlash, dead band, servo quantisation, load-dependent rate, or any
//! self-aligning torque from the tyres (the paper gives none of these).
//!
//! Sign: angles are positive to the left, as the vehicle's `delta` (paper eq. 3-10).

use super::ParamError;

/// Servo-like steering actuator with angle limit, rate limit and optional first-order lag.
///
/// The three limits are public and may be changed between steps; the current wheel angle is
/// private state, read with [`SteeringActuator::angle_rad`] and set with
/// [`SteeringActuator::reset`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringActuator {
    /// Largest wheel angle magnitude, rad (symmetric, `>= 0`; `f64::INFINITY` = no limit).
    /// Default 0.61 rad (35 deg): the paper gives no steering limit; 35 deg is a typical
    /// mechanical lock for a small car-like robot.
    pub max_angle_rad: f64,
    /// Largest wheel angle rate magnitude, rad/s (`> 0`; `f64::INFINITY` = no limit).
    /// Default 3.0 rad/s: a hobby servo's ~60 deg per 0.35 s (not given by the paper).
    pub max_rate_radps: f64,
    /// Time constant of the first-order lag, s (`>= 0`; 0 = no lag, the default).
    pub time_constant_s: f64,
    /// Current actual wheel angle, rad, positive left.
    angle_rad: f64,
}

impl SteeringActuator {
    /// Default angle limit, rad (35 deg).
    pub const DEFAULT_MAX_ANGLE_RAD: f64 = 0.61;
    /// Default rate limit, rad/s (about 60 deg per 0.35 s).
    pub const DEFAULT_MAX_RATE_RADPS: f64 = 3.0;
    /// Default lag time constant, s (none).
    pub const DEFAULT_TIME_CONSTANT_S: f64 = 0.0;

    /// Creates an actuator with the given limits (rad, rad/s, s) and the wheel straight
    /// ahead (angle 0).
    pub fn new(max_angle_rad: f64, max_rate_radps: f64, time_constant_s: f64) -> Self {
        Self {
            max_angle_rad,
            max_rate_radps,
            time_constant_s,
            angle_rad: 0.0,
        }
    }

    /// Checks the limits: `max_angle_rad >= 0`, `max_rate_radps > 0` (either may be
    /// `+inf`), `time_constant_s` finite and `>= 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.max_angle_rad.is_nan() || self.max_angle_rad < 0.0 {
            return Err(ParamError::new(
                "max_angle_rad",
                self.max_angle_rad,
                ">= 0 (may be +inf)",
            ));
        }
        if self.max_rate_radps.is_nan() || self.max_rate_radps <= 0.0 {
            return Err(ParamError::new(
                "max_rate_radps",
                self.max_rate_radps,
                "> 0 (may be +inf)",
            ));
        }
        if !self.time_constant_s.is_finite() || self.time_constant_s < 0.0 {
            return Err(ParamError::new(
                "time_constant_s",
                self.time_constant_s,
                "finite and >= 0",
            ));
        }
        Ok(())
    }

    /// Sets the actual wheel angle, rad (clamped to the angle limit; NaN is taken as 0).
    #[inline]
    pub fn reset(&mut self, angle_rad: f64) {
        let a = if angle_rad.is_nan() { 0.0 } else { angle_rad };
        let lim = self.max_angle_rad;
        self.angle_rad = a.max(-lim).min(lim);
    }

    /// Current actual wheel angle, rad, positive left.
    #[inline]
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// Advances the actuator by `dt_s` seconds toward `commanded_rad` and returns the new
    /// actual wheel angle, rad.
    ///
    /// The command is clamped to `±max_angle_rad`; with a lag the angle moves toward it by
    /// the exact first-order factor `1 - exp(-dt/tau)`; the change per step is then limited
    /// to `max_rate_radps * dt_s`. A NaN command holds the current angle; `dt_s <= 0`
    /// (or NaN) changes nothing.
    #[inline]
    pub fn step(&mut self, commanded_rad: f64, dt_s: f64) -> f64 {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return self.angle_rad;
        }
        let lim = self.max_angle_rad;
        let target = if commanded_rad.is_nan() {
            self.angle_rad
        } else {
            commanded_rad.max(-lim).min(lim)
        };
        let mut change = target - self.angle_rad;
        if self.time_constant_s > 0.0 {
            change *= -(-dt_s / self.time_constant_s).exp_m1();
        }
        let max_change = self.max_rate_radps * dt_s;
        change = change.max(-max_change).min(max_change);
        self.angle_rad = (self.angle_rad + change).max(-lim).min(lim);
        self.angle_rad
    }
}

impl Default for SteeringActuator {
    /// 0.61 rad angle limit, 3.0 rad/s rate limit, no lag, wheel straight.
    fn default() -> Self {
        Self::new(
            Self::DEFAULT_MAX_ANGLE_RAD,
            Self::DEFAULT_MAX_RATE_RADPS,
            Self::DEFAULT_TIME_CONSTANT_S,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate() {
        let a = SteeringActuator::default();
        assert!(a.validate().is_ok());
        assert_eq!(a.angle_rad(), 0.0);
        assert!(SteeringActuator::new(-1.0, 1.0, 0.0).validate().is_err());
        assert!(SteeringActuator::new(1.0, 0.0, 0.0).validate().is_err());
        assert!(SteeringActuator::new(1.0, 1.0, -0.1).validate().is_err());
        assert!(
            SteeringActuator::new(f64::INFINITY, f64::INFINITY, 0.0)
                .validate()
                .is_ok()
        );
    }

    #[test]
    fn rate_limit() {
        let mut a = SteeringActuator::default();
        let dt = 0.001;
        // 100 steps at 3 rad/s reach 0.3 rad, not the commanded 0.5.
        let mut prev = 0.0;
        for _ in 0..100 {
            let now = a.step(0.5, dt);
            assert!(now - prev <= 3.0 * dt + 1e-15, "rate exceeded");
            assert!(now > prev, "must move toward the command");
            prev = now;
        }
        assert!((a.angle_rad() - 0.3).abs() < 1e-12, "{}", a.angle_rad());
        // And back the other way at the same rate.
        for _ in 0..50 {
            a.step(-0.5, dt);
        }
        assert!((a.angle_rad() - 0.15).abs() < 1e-12, "{}", a.angle_rad());
    }

    #[test]
    fn angle_limit() {
        let mut a = SteeringActuator::default();
        for _ in 0..2000 {
            a.step(2.0, 0.001);
        }
        assert_eq!(a.angle_rad(), 0.61);
        for _ in 0..2000 {
            a.step(f64::NEG_INFINITY, 0.001);
        }
        assert_eq!(a.angle_rad(), -0.61);
        a.reset(5.0);
        assert_eq!(a.angle_rad(), 0.61);
        // Lowering the limit at run time pulls the wheel in at once.
        a.max_angle_rad = 0.2;
        assert_eq!(a.step(1.0, 0.001), 0.2);
        // NaN command holds; non-positive dt does nothing.
        assert_eq!(a.step(f64::NAN, 0.001), 0.2);
        assert_eq!(a.step(-1.0, 0.0), 0.2);
    }

    #[test]
    fn lag_reaches_63_percent_after_one_time_constant() {
        let tau = 0.1;
        let mut a = SteeringActuator::new(0.61, f64::INFINITY, tau);
        let dt = 0.001;
        let n = (tau / dt).round() as usize;
        for _ in 0..n {
            a.step(0.3, dt);
        }
        let frac = a.angle_rad() / 0.3;
        assert!(
            (frac - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
            "fraction after one tau: {frac}"
        );
        assert!((frac - 0.632).abs() < 0.001);
        // Lag and rate limit together: never faster than the rate limit.
        let mut b = SteeringActuator::new(0.61, 1.0, 0.01);
        let mut prev = 0.0;
        for _ in 0..100 {
            let now = b.step(0.6, dt);
            assert!(now - prev <= 1.0 * dt + 1e-15);
            prev = now;
        }
    }
}
