//! The operator's command, and the input devices of the paper: a joystick read as voltages
//! (eq. 30-31), a normalised stick, and the paper's worst-case on/off operator.

use core::f64::consts::PI;

/// What the operator asks for: `delta_d` and `f_d` of eq. 11-12.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorCommand {
    /// Desired steering angle `delta_d`, radians, positive to the left.
    pub steer_rad: f64,
    /// Desired drive force `f_d`, newtons, forward positive (negative brakes or reverses).
    pub force_n: f64,
    /// When the command was read, seconds on the controller's clock (for the watchdog).
    pub stamp_s: f64,
}

impl OperatorCommand {
    /// No steering, no force, read at `stamp_s`.
    pub const fn idle(stamp_s: f64) -> OperatorCommand {
        OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.0,
            stamp_s,
        }
    }
}

/// The paper's joystick: two voltages mapped to `delta_d` and `f_d` (eq. 30-31).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joystick {
    /// Centre voltage `V_0`, volts (eq. 30-31: 2.65 V).
    pub v0_v: f64,
    /// Steering gain, rad per volt (eq. 30: `16.2 pi / 180`, i.e. 16.2 deg/V).
    pub steer_gain_rad_per_v: f64,
    /// Force gain, newtons per volt (eq. 31: 0.23 N/V).
    pub force_gain_n_per_v: f64,
    /// Lowest voltage the stick can give, volts (assumed 0 V: a 5 V ADC; the paper is silent).
    pub v_min_v: f64,
    /// Highest voltage the stick can give, volts (assumed 5 V).
    pub v_max_v: f64,
}

impl Default for Joystick {
    fn default() -> Self {
        Joystick {
            v0_v: 2.65,
            steer_gain_rad_per_v: PI / 180.0 * 16.2,
            force_gain_n_per_v: 0.23,
            v_min_v: 0.0,
            v_max_v: 5.0,
        }
    }
}

impl Joystick {
    /// Eq. 30-31: steering voltage `v_s` and force voltage `v_f` (volts) to a command.
    /// Voltages are clamped to `[v_min_v, v_max_v]`; a non-finite voltage reads as `V_0`.
    ///
    /// # Example
    /// ```
    /// use veer_assist::Joystick;
    /// let cmd = Joystick::default().command(3.65, 4.65, 0.0);
    /// // eq. 30: pi/180 * 16.2 * (3.65 - 2.65) = 0.2827 rad; eq. 31: 0.23 * 2.0 = 0.46 N
    /// assert!((cmd.steer_rad - 0.282743).abs() < 1e-6);
    /// assert!((cmd.force_n - 0.46).abs() < 1e-12);
    /// ```
    pub fn command(&self, v_s: f64, v_f: f64, stamp_s: f64) -> OperatorCommand {
        let clamp = |v: f64| {
            if v.is_finite() {
                v.clamp(self.v_min_v, self.v_max_v)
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
    /// stick's range.
    pub fn voltages(&self, cmd: &OperatorCommand) -> (f64, f64) {
        let v = |x: f64, gain: f64| (self.v0_v + x / gain).clamp(self.v_min_v, self.v_max_v);
        (
            v(cmd.steer_rad, self.steer_gain_rad_per_v),
            v(cmd.force_n, self.force_gain_n_per_v),
        )
    }

    /// The force at full forward stick, newtons (eq. 31 at `v_max_v`: 0.5405 N by default).
    pub fn full_forward_n(&self) -> f64 {
        self.force_gain_n_per_v * (self.v_max_v - self.v0_v)
    }
}

/// A normalised stick: axes in `[-1, 1]` scaled to configured maxima.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stick {
    /// Steering at full left deflection (`+1`), radians.
    pub steer_max_rad: f64,
    /// Force at full forward deflection (`+1`), newtons; `-1` gives the negative.
    pub force_max_n: f64,
}

impl Stick {
    /// Axis values (clamped to `[-1, 1]`, non-finite read as 0) to a command.
    pub fn command(&self, steer_axis: f64, throttle_axis: f64, stamp_s: f64) -> OperatorCommand {
        let axis = |v: f64| {
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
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
    pub force_on_n: f64,
}

impl Default for OnOff {
    fn default() -> Self {
        OnOff {
            force_on_n: Joystick::default().full_forward_n(),
        }
    }
}

impl OnOff {
    /// The command for switch state `on`.
    pub fn command(&self, on: bool, stamp_s: f64) -> OperatorCommand {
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
        let j = Joystick::default();
        // Centred stick: V_0 on both axes gives nothing.
        let c = j.command(2.65, 2.65, 0.0);
        assert_eq!((c.steer_rad, c.force_n), (0.0, 0.0));
        // eq. 30 at 1.65 V: pi/180 * 16.2 * (-1.0) = -0.28274 rad (to the right).
        assert!((j.command(1.65, 2.65, 0.0).steer_rad + 0.2827433).abs() < 1e-6);
        // eq. 31 at 5 V: 0.23 * 2.35 = 0.5405 N; beyond 5 V is clamped.
        assert!((j.command(2.65, 9.0, 0.0).force_n - 0.5405).abs() < 1e-12);
        assert_eq!(j.command(f64::NAN, f64::INFINITY, 0.0).steer_rad, 0.0);
    }

    #[test]
    fn joystick_inverse_round_trips() {
        let j = Joystick::default();
        let c = j.command(3.1, 1.2, 0.0);
        let (vs, vf) = j.voltages(&c);
        assert!((vs - 3.1).abs() < 1e-12 && (vf - 1.2).abs() < 1e-12);
    }

    #[test]
    fn on_off_never_steers() {
        let o = OnOff::default();
        assert_eq!(o.command(true, 1.0).steer_rad, 0.0);
        assert!((o.command(true, 1.0).force_n - 0.5405).abs() < 1e-12);
        assert_eq!(o.command(false, 1.0).force_n, 0.0);
        let s = Stick {
            steer_max_rad: 0.5,
            force_max_n: 0.6,
        };
        assert_eq!(s.command(2.0, -0.5, 0.0).steer_rad, 0.5);
        assert_eq!(s.command(2.0, -0.5, 0.0).force_n, -0.3);
    }
}
