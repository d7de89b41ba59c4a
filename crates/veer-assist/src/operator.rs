//! The operator's command, and the input devices of the paper: a joystick read as voltages
//! (eq. 30-31), a normalised stick, and the paper's worst-case on/off operator.
use crate::real::Real;

use crate::error::{ConfigError, Problem};

/// What the operator asks for: `delta_d` and `f_d` of eq. 11-12.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorCommand {
    /// Desired steering angle `delta_d`, radians, positive to the left.
    pub steer_rad: Real,
    /// Desired drive force `f_d`, newtons, forward positive (negative brakes or reverses).
    pub force_n: Real,
    /// When the command was read, seconds on the controller's clock (for the watchdog).
    pub stamp_s: Real,
}

impl OperatorCommand {
    /// No steering, no force, read at `stamp_s`.
    pub const fn idle(stamp_s: Real) -> OperatorCommand {
        OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.0,
            stamp_s,
        }
    }
}

/// The paper's joystick: two voltages mapped to `delta_d` and `f_d` (eq. 30-31).
///
/// Built by [`Joystick::new`], which validates; the default is the paper's stick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joystick {
    v0_v: Real,
    steer_gain_rad_per_v: Real,
    force_gain_n_per_v: Real,
    v_min_v: Real,
    v_max_v: Real,
}

impl Joystick {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Joystick = Joystick::PAPER;
}

impl Default for Joystick {
    fn default() -> Self {
        Joystick::DEFAULT
    }
}

/// `x` limited to `[lo, hi]` for `lo <= hi`; never panics (unlike `Real::clamp`).
fn limit(x: Real, lo: Real, hi: Real) -> Real {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

impl Joystick {
    /// Eq. 30-31 as printed: `V_0` = 2.65 V, 16.2 deg/V, 0.23 N/V, on a 0-5 V stick (the
    /// range is assumed: a 5 V ADC; the paper is silent).
    pub const PAPER: Joystick = Joystick {
        v0_v: 2.65,
        steer_gain_rad_per_v: crate::real::consts::PI / 180.0 * 16.2,
        force_gain_n_per_v: 0.23,
        v_min_v: 0.0,
        v_max_v: 5.0,
    };

    /// A joystick with centre voltage `v0_v`, steering gain `steer_gain_rad_per_v` (rad
    /// per volt), force gain `force_gain_n_per_v` (N per volt) and voltage range
    /// `[v_min_v, v_max_v]`.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field: every value must be finite, the gains
    /// positive, the range non-empty and `v0_v` inside it.
    pub fn new(
        v0_v: Real,
        steer_gain_rad_per_v: Real,
        force_gain_n_per_v: Real,
        v_min_v: Real,
        v_max_v: Real,
    ) -> Result<Joystick, ConfigError> {
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        for (field, v) in [
            ("v0_v", v0_v),
            ("steer_gain_rad_per_v", steer_gain_rad_per_v),
            ("force_gain_n_per_v", force_gain_n_per_v),
            ("v_min_v", v_min_v),
            ("v_max_v", v_max_v),
        ] {
            if !v.is_finite() {
                return err(field, Problem::NonFinite);
            }
        }
        if steer_gain_rad_per_v <= 0.0 {
            return err("steer_gain_rad_per_v", Problem::NotPositive);
        }
        if force_gain_n_per_v <= 0.0 {
            return err("force_gain_n_per_v", Problem::NotPositive);
        }
        if v_min_v >= v_max_v {
            return err("v_min_v", Problem::EmptyRange);
        }
        if !(v_min_v..=v_max_v).contains(&v0_v) {
            return err("v0_v", Problem::EmptyRange);
        }
        // The largest command must be a number too.
        let span = v_max_v - v_min_v;
        if !(steer_gain_rad_per_v * span).is_finite() || !span.is_finite() {
            return err("steer_gain_rad_per_v", Problem::TooLarge);
        }
        if !(force_gain_n_per_v * span).is_finite() {
            return err("force_gain_n_per_v", Problem::TooLarge);
        }
        Ok(Joystick {
            v0_v,
            steer_gain_rad_per_v,
            force_gain_n_per_v,
            v_min_v,
            v_max_v,
        })
    }

    /// Centre voltage `V_0`, volts.
    pub const fn v0_v(&self) -> Real {
        self.v0_v
    }
    /// Steering gain, rad per volt.
    pub const fn steer_gain_rad_per_v(&self) -> Real {
        self.steer_gain_rad_per_v
    }
    /// Force gain, N per volt.
    pub const fn force_gain_n_per_v(&self) -> Real {
        self.force_gain_n_per_v
    }
    /// Lowest voltage the stick gives, volts.
    pub const fn v_min_v(&self) -> Real {
        self.v_min_v
    }
    /// Highest voltage the stick gives, volts.
    pub const fn v_max_v(&self) -> Real {
        self.v_max_v
    }

    /// Eq. 30-31: steering voltage `v_s` and force voltage `v_f` (volts) to a command.
    /// Voltages are clamped to `[v_min_v, v_max_v]`; a non-finite voltage reads as `V_0`.
    ///
    /// # Example
    /// ```
    /// use veer_assist::Joystick;
    /// let cmd = Joystick::DEFAULT.command(3.65, 4.65, 0.0);
    /// // eq. 30: pi/180 * 16.2 * (3.65 - 2.65) = 0.2827 rad; eq. 31: 0.23 * 2.0 = 0.46 N
    /// assert!((cmd.steer_rad - 0.282743).abs() < 1e-6);
    /// assert!((cmd.force_n - 0.46).abs() < 1e-12);
    /// ```
    pub fn command(&self, v_s: Real, v_f: Real, stamp_s: Real) -> OperatorCommand {
        let clamp = |v: Real| {
            if v.is_finite() {
                limit(v, self.v_min_v, self.v_max_v)
            } else {
                self.v0_v
            }
        };
        OperatorCommand {
            steer_rad: self.steer_gain_rad_per_v * (clamp(v_s) - self.v0_v),
            force_n: self.force_gain_n_per_v * (clamp(v_f) - self.v0_v),
            stamp_s,
        }
    }

    /// The inverse of eq. 30-31: the voltages `(v_s, v_f)` that give `cmd`, clamped to the
    /// stick's range (a non-finite value reads as `V_0`).
    pub fn voltages(&self, cmd: &OperatorCommand) -> (Real, Real) {
        let v = |x: Real, gain: Real| {
            let v = self.v0_v + x / gain;
            if v.is_nan() {
                self.v0_v
            } else {
                limit(v, self.v_min_v, self.v_max_v)
            }
        };
        (
            v(cmd.steer_rad, self.steer_gain_rad_per_v),
            v(cmd.force_n, self.force_gain_n_per_v),
        )
    }

    /// The force at full forward stick, newtons (eq. 31 at `v_max_v`: 0.5405 N by default).
    pub const fn full_forward_n(&self) -> Real {
        self.force_gain_n_per_v * (self.v_max_v - self.v0_v)
    }
}

/// A normalised stick: axes in `[-1, 1]` scaled to configured maxima.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stick {
    steer_max_rad: Real,
    force_max_n: Real,
}

impl Stick {
    /// A stick giving `steer_max_rad` at full left deflection (`+1`) and `force_max_n` at
    /// full forward deflection (`+1`); `-1` gives the negatives.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming a value that is not finite and positive.
    pub fn new(steer_max_rad: Real, force_max_n: Real) -> Result<Stick, ConfigError> {
        for (field, v) in [
            ("steer_max_rad", steer_max_rad),
            ("force_max_n", force_max_n),
        ] {
            let problem = if !v.is_finite() {
                Problem::NonFinite
            } else if v <= 0.0 {
                Problem::NotPositive
            } else {
                continue;
            };
            return Err(ConfigError::Setting { field, problem });
        }
        Ok(Stick {
            steer_max_rad,
            force_max_n,
        })
    }

    /// Steering at full left deflection, radians.
    pub const fn steer_max_rad(&self) -> Real {
        self.steer_max_rad
    }
    /// Force at full forward deflection, newtons.
    pub const fn force_max_n(&self) -> Real {
        self.force_max_n
    }

    /// Axis values (clamped to `[-1, 1]`, non-finite read as 0) to a command.
    pub fn command(&self, steer_axis: Real, throttle_axis: Real, stamp_s: Real) -> OperatorCommand {
        let axis = |v: Real| {
            if v.is_finite() {
                limit(v, -1.0, 1.0)
            } else {
                0.0
            }
        };
        OperatorCommand {
            steer_rad: axis(steer_axis) * self.steer_max_rad,
            force_n: axis(throttle_axis) * self.force_max_n,
            stamp_s,
        }
    }
}

/// The paper's worst-case operator (Experiments, case 2): forward force on or off, never any
/// steering. Steering and braking are left to the assist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnOff {
    /// Force while on, newtons (default: full forward stick of eq. 31, 0.5405 N).
    pub force_on_n: Real,
}

impl OnOff {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: OnOff = OnOff {
        force_on_n: Joystick::DEFAULT.full_forward_n(),
    };
}

impl Default for OnOff {
    fn default() -> Self {
        OnOff::DEFAULT
    }
}

impl OnOff {
    /// The command for switch state `on`.
    pub fn command(&self, on: bool, stamp_s: Real) -> OperatorCommand {
        OperatorCommand {
            steer_rad: 0.0,
            force_n: if on { self.force_on_n } else { 0.0 },
            stamp_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joystick_by_hand() {
        let j = Joystick::DEFAULT;
        // Centred stick: V_0 on both axes gives nothing.
        let c = j.command(2.65, 2.65, 0.0);
        assert_eq!((c.steer_rad, c.force_n), (0.0, 0.0));
        // eq. 30 at 1.65 V: pi/180 * 16.2 * (-1.0) = -0.28274 rad (to the right).
        assert!((j.command(1.65, 2.65, 0.0).steer_rad + 0.2827433).abs() < 1e-6);
        // eq. 31 at 5 V: 0.23 * 2.35 = 0.5405 N; beyond 5 V is clamped.
        assert!((j.command(2.65, 9.0, 0.0).force_n - 0.5405).abs() < 1e-12);
        assert_eq!(j.command(Real::NAN, Real::INFINITY, 0.0).steer_rad, 0.0);
    }

    #[test]
    fn joystick_and_stick_validate_and_never_panic() {
        assert_eq!(
            Joystick::new(2.65, 0.28, 0.23, 0.0, 5.0).map(|j| j.v0_v()),
            Ok(2.65)
        );
        // A reversed or NaN range is refused instead of panicking in `clamp` later.
        assert!(Joystick::new(2.65, 0.28, 0.23, 5.0, 0.0).is_err());
        assert!(Joystick::new(2.65, 0.28, 0.23, Real::NAN, 5.0).is_err());
        assert!(Joystick::new(9.0, 0.28, 0.23, 0.0, 5.0).is_err());
        assert!(Joystick::new(2.65, -0.28, 0.23, 0.0, 5.0).is_err());
        assert!(Stick::new(0.5, Real::INFINITY).is_err() && Stick::new(0.0, 1.0).is_err());
        let j = Joystick::DEFAULT;
        let (vs, vf) = j.voltages(&OperatorCommand {
            steer_rad: Real::NAN,
            force_n: Real::INFINITY,
            stamp_s: 0.0,
        });
        assert_eq!((vs, vf), (2.65, 5.0));
    }

    #[test]
    fn joystick_inverse_round_trips() {
        let j = Joystick::DEFAULT;
        let c = j.command(3.1, 1.2, 0.0);
        let (vs, vf) = j.voltages(&c);
        assert!((vs - 3.1).abs() < 1e-12 && (vf - 1.2).abs() < 1e-12);
    }

    #[test]
    fn on_off_never_steers() {
        let o = OnOff::DEFAULT;
        assert_eq!(o.command(true, 1.0).steer_rad, 0.0);
        assert!((o.command(true, 1.0).force_n - 0.5405).abs() < 1e-12);
        assert_eq!(o.command(false, 1.0).force_n, 0.0);
        let s = Stick::new(0.5, 0.6).unwrap();
        assert_eq!(s.command(2.0, -0.5, 0.0).steer_rad, 0.5);
        assert_eq!(s.command(2.0, -0.5, 0.0).force_n, -0.3);
    }
}
