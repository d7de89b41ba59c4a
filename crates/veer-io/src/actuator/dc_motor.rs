//! A brushed DC drive motor: drive force to PWM duty and back, through the motor's
//! steady-state electrical model at the measured wheel speed.
//!
//! With wheel radius `r`, gear ratio `G` (motor turns per wheel turn), torque constant
//! `k_t` (equal to the back-EMF constant `k_e` in SI units: N m/A = V s/rad), winding
//! resistance `R` and supply voltage `V`:
//!
//! - motor torque `tau = F r / G`, current `I = tau / k_t`, motor speed `w = G w_wheel`;
//! - duty `= (R I + k_e w) / V`, limited to `[-1, 1]` (saturated beyond).
//!
//! and back: `I = (duty V - k_e w) / R`, `F = k_t I G / r`. The same duty gives less
//! force the faster the wheel turns (the back-EMF eats the supply), which is why the
//! mapping needs the speed; braking a moving robot needs a duty below the back-EMF's,
//! not a negative one. Gearbox losses and the motor's inductance are left out (its
//! electrical time constant, about 1 ms, is well inside a 10 ms control period).

use crate::clamp;
use crate::error::{ConfigError, check};

/// A PWM duty and whether it was limited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Duty {
    /// The duty, `[-1, 1]`, positive driving forward.
    pub duty: f64,
    /// The force asked for needs more than the supply: the duty is at a limit and the
    /// robot gets less force than asked.
    pub saturated: bool,
}

/// One drive motor and its wheel.
///
/// # Example
/// ```
/// use veer_io::actuator::DcMotor;
/// let m = DcMotor::SMALL_ROBOT_EXAMPLE;
/// let wheel_radps = 0.3 / m.wheel_radius_m; // 0.3 m/s
/// let d = m.duty(1.0, wheel_radps);
/// assert!(!d.saturated);
/// assert!((m.force_n(d.duty, wheel_radps) - 1.0).abs() < 1e-12);
/// assert_eq!(m.duty(f64::NAN, wheel_radps).duty, 0.0); // non-finite: no drive
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcMotor {
    /// Wheel radius `r`, m.
    pub wheel_radius_m: f64,
    /// Gear ratio `G`: motor turns per wheel turn.
    pub gear_ratio: f64,
    /// Torque constant `k_t`, N m/A, equal to the back-EMF constant `k_e`, V s/rad.
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance `R` (with the driver's), ohm.
    pub resistance_ohm: f64,
    /// Supply voltage at full duty `V`, V.
    pub supply_v: f64,
}

impl DcMotor {
    /// An example for a robot of veer's size, not a measurement: a small brushed motor
    /// (`k_t` 0.005 N m/A, 2.5 ohm) through a 50:1 gearbox to a 30 mm wheel on a 7.4 V
    /// two-cell battery. It runs at 0.89 m/s unloaded at full duty, and the assist's 3 N
    /// brake limit takes 0.36 A (0.9 V of `R I`). Measure `R` with a meter and `k_e` from
    /// the unloaded speed at a known voltage.
    pub const SMALL_ROBOT_EXAMPLE: DcMotor = DcMotor {
        wheel_radius_m: 0.03,
        gear_ratio: 50.0,
        torque_constant_nm_per_a: 0.005,
        resistance_ohm: 2.5,
        supply_v: 7.4,
    };

    /// Checks the values: all finite and `> 0`.
    ///
    /// # Errors
    /// The first field at fault, with what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, v) in [
            ("wheel_radius_m", self.wheel_radius_m),
            ("gear_ratio", self.gear_ratio),
            ("torque_constant_nm_per_a", self.torque_constant_nm_per_a),
            ("resistance_ohm", self.resistance_ohm),
            ("supply_v", self.supply_v),
        ] {
            check(field, v, v > 0.0, "be > 0")?;
        }
        Ok(())
    }

    /// The duty that gives drive force `force_n` (N, forward positive) at wheel speed
    /// `wheel_speed_radps` (rad/s, forward positive; `u / wheel_radius_m` from odometry's
    /// speed `u`), limited to `[-1, 1]`. A non-finite force or speed gives duty 0, no
    /// drive: the safe output (without the speed the back-EMF is unknown, and a duty
    /// computed without it could drive where braking was meant).
    pub fn duty(&self, force_n: f64, wheel_speed_radps: f64) -> Duty {
        const NONE: Duty = Duty {
            duty: 0.0,
            saturated: false,
        };
        if !(force_n.is_finite() && wheel_speed_radps.is_finite()) {
            return NONE;
        }
        let k = self.torque_constant_nm_per_a;
        let current_a = force_n * self.wheel_radius_m / self.gear_ratio / k;
        let motor_radps = self.gear_ratio * wheel_speed_radps;
        let raw = (self.resistance_ohm * current_a + k * motor_radps) / self.supply_v;
        if raw.is_nan() {
            return NONE; // a broken configuration (0 / 0)
        }
        Duty {
            duty: clamp(raw, -1.0, 1.0),
            saturated: !(-1.0..=1.0).contains(&raw),
        }
    }

    /// The drive force, N, that duty `duty` (limited to `[-1, 1]`) gives at wheel speed
    /// `wheel_speed_radps`: the inverse of [`DcMotor::duty`] when it is not saturated.
    /// NaN for a non-finite input.
    pub fn force_n(&self, duty: f64, wheel_speed_radps: f64) -> f64 {
        if !(duty.is_finite() && wheel_speed_radps.is_finite()) {
            return f64::NAN;
        }
        let k = self.torque_constant_nm_per_a;
        let volts = clamp(duty, -1.0, 1.0) * self.supply_v;
        let current_a = (volts - k * self.gear_ratio * wheel_speed_radps) / self.resistance_ohm;
        k * current_a * self.gear_ratio / self.wheel_radius_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const M: DcMotor = DcMotor::SMALL_ROBOT_EXAMPLE;

    fn wheel(speed_mps: f64) -> f64 {
        speed_mps / M.wheel_radius_m
    }

    #[test]
    fn force_and_duty_round_trip_when_not_saturated() {
        for v in [-0.5, -0.1, 0.0, 0.2, 0.5] {
            for f in [-3.0, -1.0, 0.0, 0.5, 3.0] {
                let d = M.duty(f, wheel(v));
                assert!(!d.saturated, "{f} N at {v} m/s: {d:?}");
                assert!((M.force_n(d.duty, wheel(v)) - f).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_duty_follows_the_model() {
        // At rest 3 N is 3 * 0.03 / 50 / 0.005 = 0.36 A, 0.9 V of 7.4.
        assert!((M.duty(3.0, 0.0).duty - 0.9 / 7.4).abs() < 1e-12);
        // No force at speed: just the back-EMF, 0.005 * 50 * (0.5 / 0.03) = 4.1667 V.
        assert!((M.duty(0.0, wheel(0.5)).duty - 0.005 * 50.0 * (0.5 / 0.03) / 7.4).abs() < 1e-12);
        // Braking at speed is a duty below the back-EMF's, still positive.
        let brake = M.duty(-3.0, wheel(0.5)).duty;
        assert!(brake > 0.0 && brake < M.duty(0.0, wheel(0.5)).duty);
        // Unloaded top speed at full duty: 7.4 / (0.005 * 50) * 0.03 = 0.888 m/s.
        assert!(M.force_n(1.0, wheel(0.888)).abs() < 1e-12);
    }

    #[test]
    fn beyond_the_supply_the_duty_saturates_and_says_so() {
        let d = M.duty(30.0, 0.0); // 3.6 A, 9 V
        assert_eq!(
            d,
            Duty {
                duty: 1.0,
                saturated: true
            }
        );
        let d = M.duty(-3.0, wheel(-0.8)); // reversing fast and pushing further back
        assert_eq!((d.duty, d.saturated), (-1.0, true));
        // The force a saturated duty gives is less than asked.
        assert!(M.force_n(1.0, 0.0) < 30.0);
        // Duty in is limited too.
        assert_eq!(M.force_n(2.0, 0.0), M.force_n(1.0, 0.0));
    }

    #[test]
    fn non_finite_inputs_give_no_drive_or_nan() {
        for (f, w) in [
            (f64::NAN, 0.0),
            (f64::INFINITY, 0.0),
            (1.0, f64::NAN),
            (1.0, f64::NEG_INFINITY),
        ] {
            assert_eq!(
                M.duty(f, w),
                Duty {
                    duty: 0.0,
                    saturated: false
                }
            );
        }
        assert!(M.force_n(f64::NAN, 0.0).is_nan());
        assert!(M.force_n(0.5, f64::INFINITY).is_nan());
        // A broken configuration does not panic.
        let broken = DcMotor {
            supply_v: 0.0,
            torque_constant_nm_per_a: 0.0,
            ..M
        };
        assert_eq!(broken.duty(0.0, 0.0).duty, 0.0);
        let _ = broken.duty(1.0, 1.0);
    }

    #[test]
    fn validate_names_the_bad_field() {
        assert_eq!(M.validate(), Ok(()));
        let e = DcMotor {
            resistance_ohm: 0.0,
            ..M
        }
        .validate()
        .unwrap_err();
        assert_eq!((e.field, e.requirement), ("resistance_ohm", "be > 0"));
    }
}
