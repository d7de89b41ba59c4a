//! How ROS commands, which are speeds, become the assist's steering and force and back.
//!
//! The assist works on a wheel angle `delta` (rad, positive left) and a rear drive force
//! (N, forward positive), as the paper's robot is driven (eq. 11-12). ROS bases take a speed
//! set-point. The model, in both directions:
//!
//! - *Operator in*: the operator's speed `v_op` is a push of
//!   `drive_force_max_n * clamp(v_op / speed_max_mps, -1, 1)`: full speed is a full push, as
//!   a joystick at its stop is. Its steering is `steering_angle` (Ackermann) or, for
//!   Twist, the angle whose kinematic bicycle turns at `angular.z`:
//!   `delta = atan(L w / v)`, with `|v|` at least [`TWIST_SPEED_FLOOR_MPS`] (a car-like
//!   robot cannot turn on the spot, so a yaw rate at standstill asks for full lock at most).
//! - *Command out*: steering is the assist's `delta` (Ackermann) or `w = v tan(delta) / L`
//!   (Twist). The speed: with no braking, the operator's `v_op`. With a braking force `B`,
//!   the base is asked to slow by `B / m` over one control period from the speed it has:
//!   `v = sign(u) max(0, |u| - (B / m) T)`, never faster than the operator asked and never
//!   reversing the motion. A stop (the watchdog, also at start until a neutral command,
//!   or a latched fault) ignores the operator and is the full brake limit from the lower of
//!   `|u|` and the last set-point, so the set-point falls to zero at the braking limit's
//!   deceleration and stays there ([`crate::filter::Filter::step`]).

/// The smallest speed used to turn a Twist's yaw rate into a wheel angle, m/s.
pub const TWIST_SPEED_FLOOR_MPS: f64 = 0.05;

/// The robot as the mapping needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Base {
    /// Wheelbase `L`, m.
    pub wheelbase_m: f64,
    /// Mass `m`, kg: turns a braking force into a deceleration.
    pub mass_kg: f64,
    /// The speed of a full push, m/s.
    pub speed_max_mps: f64,
    /// The assist's largest drive force, N (`Limits::drive_force_max_n`).
    pub drive_force_max_n: f64,
    /// The assist's steering limit, rad.
    pub steer_max_rad: f64,
}

impl Base {
    /// The operator's push for a speed request, N.
    pub fn push_n(&self, speed_mps: f64) -> f64 {
        if !speed_mps.is_finite() {
            return f64::NAN; // the assist treats a non-finite command as idle, and flags it
        }
        self.drive_force_max_n * (speed_mps / self.speed_max_mps).clamp(-1.0, 1.0)
    }

    /// The speed request of a push, m/s (the inverse of [`Base::push_n`] within the limits).
    pub fn speed_of_push_mps(&self, force_n: f64) -> f64 {
        self.speed_max_mps * (force_n / self.drive_force_max_n).clamp(-1.0, 1.0)
    }

    /// The wheel angle that turns at `yaw_rate_radps` at `speed_mps`, rad (Twist in).
    pub fn steer_of_twist_rad(&self, speed_mps: f64, yaw_rate_radps: f64) -> f64 {
        if !(speed_mps.is_finite() && yaw_rate_radps.is_finite()) {
            return f64::NAN;
        }
        let v =
            speed_mps.abs().max(TWIST_SPEED_FLOOR_MPS) * if speed_mps < 0.0 { -1.0 } else { 1.0 };
        (self.wheelbase_m * yaw_rate_radps / v)
            .atan()
            .clamp(-self.steer_max_rad, self.steer_max_rad)
    }

    /// The yaw rate of wheel angle `steer_rad` at `speed_mps`, rad/s (Twist out).
    pub fn yaw_rate_radps(&self, speed_mps: f64, steer_rad: f64) -> f64 {
        speed_mps * steer_rad.tan() / self.wheelbase_m
    }

    /// The speed set-point, m/s: the operator's `operator_mps` unless the assist brakes
    /// with `brake_n` (N, `>= 0`), then the measured `speed_mps` less `brake_n / m` over
    /// `period_s`, toward rest and never past it, and never faster than the operator
    /// asked. A non-finite measured speed with braking gives 0.
    pub fn speed_setpoint_mps(
        &self,
        operator_mps: f64,
        speed_mps: f64,
        brake_n: f64,
        period_s: f64,
    ) -> f64 {
        let operator_mps = if operator_mps.is_finite() {
            operator_mps.clamp(-self.speed_max_mps, self.speed_max_mps)
        } else {
            0.0
        };
        if brake_n.is_nan() || brake_n <= 0.0 {
            return operator_mps;
        }
        if !speed_mps.is_finite() {
            return 0.0;
        }
        let slower = (speed_mps.abs() - brake_n / self.mass_kg * period_s).max(0.0);
        let braked = slower.copysign(speed_mps);
        // Never faster than asked, in the direction of motion; if the operator asks for the
        // other direction, braking comes first.
        if operator_mps * speed_mps > 0.0 && operator_mps.abs() < braked.abs() {
            operator_mps
        } else {
            braked
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: Base = Base {
        wheelbase_m: 0.16,
        mass_kg: 1.33,
        speed_max_mps: 0.5,
        drive_force_max_n: 0.6,
        steer_max_rad: 0.61,
    };

    #[test]
    fn a_push_and_its_speed_are_inverse_within_the_limits() {
        for v in [-0.5, -0.2, 0.0, 0.1, 0.5] {
            assert!((BASE.speed_of_push_mps(BASE.push_n(v)) - v).abs() < 1e-12);
        }
        assert_eq!(BASE.push_n(2.0), 0.6);
        assert!(BASE.push_n(f64::NAN).is_nan());
    }

    #[test]
    fn twist_steering_is_the_bicycle_s() {
        // w = v tan(delta) / L and back.
        let d = BASE.steer_of_twist_rad(0.4, BASE.yaw_rate_radps(0.4, 0.3));
        assert!((d - 0.3).abs() < 1e-12);
        // At standstill a yaw rate asks for at most full lock, never NaN.
        assert_eq!(BASE.steer_of_twist_rad(0.0, 5.0), 0.61);
        assert_eq!(BASE.steer_of_twist_rad(0.0, 0.0), 0.0);
        // Reversing, the same yaw rate needs the opposite wheel angle.
        assert!(BASE.steer_of_twist_rad(-0.3, 0.5) < 0.0);
    }

    #[test]
    fn braking_slows_the_set_point_by_the_deceleration_over_the_period() {
        // 1.33 N on 1.33 kg for 0.1 s: 0.1 m/s slower than now.
        let v = BASE.speed_setpoint_mps(0.5, 0.4, 1.33, 0.1);
        assert!((v - 0.3).abs() < 1e-12);
        // Reversing: toward rest, not past it.
        assert!((BASE.speed_setpoint_mps(-0.5, -0.4, 1.33, 0.1) + 0.3).abs() < 1e-12);
        assert_eq!(BASE.speed_setpoint_mps(0.5, 0.05, 3.0, 0.1), 0.0);
        // Never faster than the operator asked.
        assert_eq!(BASE.speed_setpoint_mps(0.1, 0.4, 0.1, 0.01), 0.1);
        // No braking: the operator's speed, clamped.
        assert_eq!(BASE.speed_setpoint_mps(0.3, 0.0, 0.0, 0.01), 0.3);
        assert_eq!(BASE.speed_setpoint_mps(9.0, 0.0, 0.0, 0.01), 0.5);
        // Unknown speed while braking: stop.
        assert_eq!(BASE.speed_setpoint_mps(0.3, f64::NAN, 1.0, 0.01), 0.0);
        // Operator reverses while the robot still rolls forward: brake first.
        assert!(BASE.speed_setpoint_mps(-0.3, 0.4, 1.33, 0.1) > 0.0);
    }
}
