//! A steering servo: wheel angle to pulse width and back.
//!
//! `pulse = centre_us + s * us_per_rad * angle`, with `s` the [`Direction`] (`+1` or
//! `-1`), the angle first limited to `±angle_max_rad` and the pulse then to
//! `pulse_min_us..=pulse_max_us`. `centre_us` is the trim: the pulse that sets the wheels
//! straight, which is rarely exactly 1500 µs on a built robot.

use crate::clamp;
use crate::error::{ConfigError, check};

/// Which way a longer pulse turns the wheels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// A longer pulse steers left (positive angle).
    Normal,
    /// A longer pulse steers right (the servo is mounted the other way round).
    Reversed,
}

impl Direction {
    /// `+1.0` or `-1.0`.
    pub const fn sign(self) -> f64 {
        match self {
            Direction::Normal => 1.0,
            Direction::Reversed => -1.0,
        }
    }
}

/// A steering servo's calibration.
///
/// # Example
/// ```
/// use veer_io::actuator::Servo;
/// const STEERING: Servo = Servo { centre_us: 1520.0, ..Servo::HOBBY };
/// assert_eq!(STEERING.pulse_us(0.0), 1520.0);
/// assert_eq!(STEERING.pulse_us(f64::NAN), 1520.0); // non-finite: straight ahead
/// assert_eq!(STEERING.pulse_us(1.0), 2000.0); // limited
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Servo {
    /// Pulse that sets the wheels straight (the trim), µs.
    pub centre_us: f64,
    /// Pulse change per radian of wheel angle, µs/rad (`> 0`), through the linkage.
    pub us_per_rad: f64,
    /// Which way a longer pulse steers.
    pub direction: Direction,
    /// Shortest pulse the servo may be sent, µs.
    pub pulse_min_us: f64,
    /// Longest pulse the servo may be sent, µs.
    pub pulse_max_us: f64,
    /// Largest wheel angle either way, rad (the steering lock).
    pub angle_max_rad: f64,
}

impl Servo {
    /// A typical hobby servo on veer's robot, as an example, not a measurement: 1500 µs
    /// centre, 1000-2000 µs, the robot's ±0.61 rad lock (the assist's steering limit) over
    /// the full pulse range, so 500 µs / 0.61 rad = 819.7 µs/rad. Measure your linkage's
    /// µs per radian and trim.
    pub const HOBBY: Servo = Servo {
        centre_us: 1500.0,
        us_per_rad: 500.0 / 0.61,
        direction: Direction::Normal,
        pulse_min_us: 1000.0,
        pulse_max_us: 2000.0,
        angle_max_rad: 0.61,
    };

    /// Checks the values: all finite, `us_per_rad > 0`, `angle_max_rad > 0`,
    /// `pulse_min_us > 0`, `pulse_min_us <= centre_us <= pulse_max_us`.
    ///
    /// # Errors
    /// The first field at fault, with what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "us_per_rad",
            self.us_per_rad,
            self.us_per_rad > 0.0,
            "be > 0",
        )?;
        check(
            "angle_max_rad",
            self.angle_max_rad,
            self.angle_max_rad > 0.0,
            "be > 0",
        )?;
        check(
            "pulse_min_us",
            self.pulse_min_us,
            self.pulse_min_us > 0.0,
            "be > 0",
        )?;
        check(
            "pulse_max_us",
            self.pulse_max_us,
            self.pulse_max_us >= self.pulse_min_us,
            "be >= pulse_min_us",
        )?;
        check(
            "centre_us",
            self.centre_us,
            (self.pulse_min_us..=self.pulse_max_us).contains(&self.centre_us),
            "be within pulse_min_us..=pulse_max_us",
        )
    }

    /// The pulse for wheel angle `angle_rad` (positive left), µs, within the angle and
    /// pulse limits. A non-finite angle gives the centre pulse: wheels straight, the safe
    /// output (an infinite angle is a fault, not a request for full lock).
    pub fn pulse_us(&self, angle_rad: f64) -> f64 {
        let angle = if angle_rad.is_finite() {
            clamp(angle_rad, -self.angle_max_rad, self.angle_max_rad)
        } else {
            0.0
        };
        let pulse = self.centre_us + self.direction.sign() * self.us_per_rad * angle;
        clamp(pulse, self.pulse_min_us, self.pulse_max_us)
    }

    /// The wheel angle a pulse of `pulse_us` sets, rad, within the limits (the inverse of
    /// [`Servo::pulse_us`] inside them); NaN for a non-finite pulse.
    pub fn angle_rad(&self, pulse_us: f64) -> f64 {
        if !pulse_us.is_finite() {
            return f64::NAN;
        }
        let pulse = clamp(pulse_us, self.pulse_min_us, self.pulse_max_us);
        let angle = self.direction.sign() * (pulse - self.centre_us) / self.us_per_rad;
        clamp(angle, -self.angle_max_rad, self.angle_max_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Servo = Servo::HOBBY;

    #[test]
    fn angle_and_pulse_round_trip_within_the_limits() {
        for i in -61..=61 {
            let a = i as f64 * 0.01;
            let p = S.pulse_us(a);
            assert!((1000.0..=2000.0).contains(&p));
            assert!((S.angle_rad(p) - a).abs() < 1e-12, "{a} rad");
        }
        assert_eq!(S.pulse_us(0.0), 1500.0);
        assert!((S.pulse_us(0.61) - 2000.0).abs() < 1e-9);
        assert!((S.pulse_us(-0.61) - 1000.0).abs() < 1e-9);
        assert!((S.pulse_us(0.1) - 1581.967).abs() < 1e-3);
    }

    #[test]
    fn limits_hold_both_ways() {
        assert!((S.pulse_us(0.9) - 2000.0).abs() < 1e-9);
        assert!((S.pulse_us(-5.0) - 1000.0).abs() < 1e-9);
        assert!((S.angle_rad(2500.0) - 0.61).abs() < 1e-12);
        assert!((S.angle_rad(500.0) + 0.61).abs() < 1e-12);
        // Trimmed off centre, the pulse limit cuts one side's lock short.
        let trimmed = Servo {
            centre_us: 1600.0,
            ..S
        };
        assert_eq!(trimmed.pulse_us(0.61), 2000.0);
        assert!((trimmed.angle_rad(2000.0) - 400.0 / S.us_per_rad).abs() < 1e-12);
        assert!((trimmed.pulse_us(-0.61) - 1100.0).abs() < 1e-9);
        // A narrower lock than the pulses allow.
        let tight = Servo {
            angle_max_rad: 0.3,
            ..S
        };
        assert!((tight.pulse_us(0.61) - (1500.0 + 0.3 * S.us_per_rad)).abs() < 1e-9);
    }

    #[test]
    fn reversed_servos_mirror_the_pulse() {
        let r = Servo {
            direction: Direction::Reversed,
            ..S
        };
        assert!((r.pulse_us(0.2) - (3000.0 - S.pulse_us(0.2))).abs() < 1e-9);
        assert!((r.angle_rad(r.pulse_us(0.2)) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn non_finite_inputs_give_the_centre_or_nan() {
        for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(S.pulse_us(a), 1500.0);
        }
        assert!(S.angle_rad(f64::NAN).is_nan());
        assert!(S.angle_rad(f64::INFINITY).is_nan());
        // A broken configuration does not panic.
        let broken = Servo {
            pulse_min_us: 2000.0,
            pulse_max_us: 1000.0,
            angle_max_rad: -1.0,
            ..S
        };
        let _ = (broken.pulse_us(0.3), broken.angle_rad(1500.0));
    }

    #[test]
    fn validate_names_the_bad_field() {
        assert_eq!(S.validate(), Ok(()));
        let bad = |s: Servo| s.validate().unwrap_err().field;
        assert_eq!(
            bad(Servo {
                us_per_rad: 0.0,
                ..S
            }),
            "us_per_rad"
        );
        assert_eq!(
            bad(Servo {
                centre_us: 2100.0,
                ..S
            }),
            "centre_us"
        );
        assert_eq!(
            bad(Servo {
                pulse_max_us: 900.0,
                ..S
            }),
            "pulse_max_us"
        );
        assert_eq!(
            bad(Servo {
                angle_max_rad: f64::NAN,
                ..S
            }),
            "angle_max_rad"
        );
    }
}
