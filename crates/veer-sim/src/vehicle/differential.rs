//! A differential-drive robot: two driven wheels on one axle and free casters.
//!
//! Frames and signs (REP 103): the state's position is the midpoint of the driven axle,
//! the centre the robot turns about; `v` forward along the body `x` axis, `w`
//! counter-clockwise. The wheels roll without slipping sideways, so the body has no lateral
//! velocity.
//!
//! Model, per unit of time (set-points `v*`, `w*` already limited, see
//! [`DiffDriveParams::limit_set_point`]):
//! ```text
//! v' = clamp((v* - v) / tau, -a_max, a_max)
//! w' = clamp((w* - w) / tau, -alpha_max, alpha_max)
//! x' = v cos(psi),  y' = v sin(psi),  psi' = w
//! wheels: v_r = v + w b / 2,  v_l = v - w b / 2
//! ```
//! The wheel speeds are a linear map of `(v, w)`, so each wheel follows its own set-point
//! `v* +- w* b / 2` with the same first-order lag `tau`; the acceleration limits act on the
//! body's linear and angular accelerations, as a motor controller's ramps do. Integrated
//! with classic RK4, the inputs held over a step, like the car ([`super::rk4_step`]).
//!
//! Consequences a test checks: with wheel set-points `v_l`, `v_r` the robot settles on a
//! circle of radius `R = b/2 (v_r + v_l) / (v_r - v_l)`; from speed `v0` with a zero
//! set-point it stops in `v0^2 / (2 a_max) + a_max tau^2 / 2` (at the deceleration limit down
//! to `a_max tau`, then the exponential tail), which tends to `v0^2 / (2 a_max)` as `tau`
//! goes to 0; without the limits a step of the set-point reaches `1 - 1/e` of itself at
//! `t = tau`.
//!
//! What it does not model: wheel slip, motor torque limits beyond the acceleration limits,
//! the casters' drag, or a load that changes with the driver.

use super::{ParamError, VehicleState};
use serde::{Deserialize, Serialize};
use veer_assist::Joystick;

/// How the robot drives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RobotKind {
    /// Front-steered, rear-driven car (eq. 3-10): [`super::VehicleParams`] and the steering
    /// servo.
    #[default]
    Car,
    /// Two driven wheels and casters (this module), commanded by a linear and an angular
    /// velocity set-point.
    Differential(DiffDriveParams),
}

/// Physical parameters of a differential-drive robot. `Default` is the power chair
/// ([`DiffDriveParams::POWER_CHAIR`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiffDriveParams {
    /// Track width `b`, m: the distance between the two driven wheels' contact points.
    pub track_width_m: f64,
    /// Mass with the load (for a wheelchair, with its driver), kg. The model's motion does
    /// not depend on it (the acceleration limits are the controller's); it says how hard
    /// the robot is to stop, and a braking force becomes a deceleration through it.
    pub mass_kg: f64,
    /// Time constant `tau`, s, of the wheels' first-order response to their set-points.
    pub time_constant_s: f64,
    /// Largest linear acceleration or deceleration `a_max`, m/s^2.
    pub linear_accel_max_mps2: f64,
    /// Largest angular acceleration `alpha_max`, rad/s^2.
    pub angular_accel_max_radps2: f64,
    /// Largest linear speed set-point either way, m/s.
    pub linear_speed_max_mps: f64,
    /// Largest angular speed set-point either way, rad/s.
    pub angular_speed_max_radps: f64,
    /// Largest wheel speed, m/s: a set-point whose faster wheel would exceed it is scaled
    /// down, linear and angular together, so the path's curvature is kept.
    pub wheel_speed_max_mps: f64,
}

impl Default for DiffDriveParams {
    fn default() -> Self {
        Self::POWER_CHAIR
    }
}

impl DiffDriveParams {
    /// A mid-wheel-drive powered wheelchair with its driver, from the figures powered
    /// chairs of this class are sold with; docs/scenarios.md gives each figure's source.
    ///
    /// - track 0.55 m: estimated, a 0.65 m wide chair less its drive tyres (about 0.10 m);
    /// - 120 kg with the driver: estimated, a light chair of about 50 kg with batteries and
    ///   a 70 kg driver;
    /// - top speed 1.8 m/s: the 4 mph (1.79 m/s) listed for indoor and outdoor mid-wheel
    ///   chairs of this class, the upper end of the 1.5-2 m/s range;
    /// - time constant 0.25 s, acceleration 1.0 m/s^2, angular acceleration 3.0 rad/s^2,
    ///   turn rate 1.5 rad/s: estimated, a chair controller's joystick smoothing and ramps
    ///   tuned for a seated person's comfort (about 0.1 g);
    /// - wheel speed 2.0 m/s: estimated, a little above the top speed so that a gentle
    ///   turn at full speed keeps its speed.
    pub const POWER_CHAIR: DiffDriveParams = DiffDriveParams {
        track_width_m: 0.55,
        mass_kg: 120.0,
        time_constant_s: 0.25,
        linear_accel_max_mps2: 1.0,
        angular_accel_max_radps2: 3.0,
        linear_speed_max_mps: 1.8,
        angular_speed_max_radps: 1.5,
        wheel_speed_max_mps: 2.0,
    };

    /// The TurtleBot3 Burger (ROBOTIS e-Manual, specifications): wheel separation 0.160 m,
    /// 1 kg, maximum translational velocity 0.22 m/s and rotational velocity 2.84 rad/s;
    /// acceleration limits 2.5 m/s^2 and 3.2 rad/s^2 as in the Nav2 parameter files shipped
    /// for the robot. Estimated: the wheel speed limit 0.2272 m/s, the wheel speed of the
    /// published turn rate in place (`2.84 x 0.08`), so each published maximum is reachable
    /// on its own; the time constant 0.05 s (its servos' velocity loop).
    pub const TURTLEBOT3_BURGER: DiffDriveParams = DiffDriveParams {
        track_width_m: 0.160,
        mass_kg: 1.0,
        time_constant_s: 0.05,
        linear_accel_max_mps2: 2.5,
        angular_accel_max_radps2: 3.2,
        linear_speed_max_mps: 0.22,
        angular_speed_max_radps: 2.84,
        wheel_speed_max_mps: 0.2272,
    };

    /// Body speeds `(v, w)` (m/s, rad/s) of wheel speeds `v_l`, `v_r` (m/s):
    /// `v = (v_r + v_l) / 2`, `w = (v_r - v_l) / b`.
    #[inline]
    pub fn body_speeds(&self, left_mps: f64, right_mps: f64) -> (f64, f64) {
        (
            0.5 * (right_mps + left_mps),
            (right_mps - left_mps) / self.track_width_m,
        )
    }

    /// Wheel speeds `(v_l, v_r)`, m/s, of body speeds `v` (m/s) and `w` (rad/s).
    #[inline]
    pub fn wheel_speeds(&self, v_mps: f64, w_radps: f64) -> (f64, f64) {
        let half = 0.5 * w_radps * self.track_width_m;
        (v_mps - half, v_mps + half)
    }

    /// The set-point the controller follows for a requested `(v, w)`: each within its
    /// speed limit, then both scaled down together while the faster wheel would exceed
    /// [`DiffDriveParams::wheel_speed_max_mps`]. A non-finite request is a stop.
    pub fn limit_set_point(&self, v_mps: f64, w_radps: f64) -> (f64, f64) {
        if !v_mps.is_finite() || !w_radps.is_finite() {
            return (0.0, 0.0);
        }
        let v = v_mps.clamp(-self.linear_speed_max_mps, self.linear_speed_max_mps);
        let w = w_radps.clamp(-self.angular_speed_max_radps, self.angular_speed_max_radps);
        let fastest = v.abs() + 0.5 * w.abs() * self.track_width_m;
        if fastest > self.wheel_speed_max_mps {
            let k = self.wheel_speed_max_mps / fastest;
            (v * k, w * k)
        } else {
            (v, w)
        }
    }

    /// The fastest rate of the model, 1/s: `1 / tau`. RK4 is stable for steps up to about
    /// `2.78 tau`; [`DiffDriveParams::stable_step_s`] keeps to `2 tau`, as the car does.
    pub fn fastest_rate_per_s(&self) -> f64 {
        1.0 / self.time_constant_s
    }

    /// The longest RK4 step that is stable, s: `2 tau`.
    pub fn stable_step_s(&self) -> f64 {
        2.0 / self.fastest_rate_per_s()
    }

    /// The highest speed the robot can reach, m/s: the smaller of the linear and wheel
    /// speed limits.
    pub fn top_speed_mps(&self) -> f64 {
        self.linear_speed_max_mps.min(self.wheel_speed_max_mps)
    }

    /// Checks that every field is finite and `> 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in [
            ("track_width_m", self.track_width_m),
            ("mass_kg", self.mass_kg),
            ("time_constant_s", self.time_constant_s),
            ("linear_accel_max_mps2", self.linear_accel_max_mps2),
            ("angular_accel_max_radps2", self.angular_accel_max_radps2),
            ("linear_speed_max_mps", self.linear_speed_max_mps),
            ("angular_speed_max_radps", self.angular_speed_max_radps),
            ("wheel_speed_max_mps", self.wheel_speed_max_mps),
        ] {
            if !value.is_finite() || value <= 0.0 {
                return Err(ParamError::new(field, value, "finite and > 0"));
            }
        }
        Ok(())
    }
}

/// The joystick's full forward deflection as the operator's command gives it: the drive
/// force of eq. 31 at the stick's top voltage, N (0.5405 N).
pub fn full_stick_force_n() -> f64 {
    Joystick::PAPER.full_forward_n()
}

/// The joystick's full left deflection as the operator's command gives it: the wheel angle
/// of eq. 30 at the stick's top voltage, rad (0.664 rad).
pub fn full_stick_steer_rad() -> f64 {
    let j = Joystick::PAPER;
    j.steer_gain_rad_per_v() * (j.v_max_v() - j.v0_v())
}

impl DiffDriveParams {
    /// The set-point of an operator's stick, as a wheelchair joystick maps it: the stick's
    /// deflection, proportionally. Operators speak the car's units (a wheel angle and a
    /// drive force, eq. 30-31), so each axis is read as the fraction of its full
    /// deflection ([`full_stick_steer_rad`], [`full_stick_force_n`]), clamped to `[-1, 1]`:
    /// `v* = v_max f / f_full`, `w* = w_max delta / delta_full` (left positive, whichever
    /// way the robot moves); then [`DiffDriveParams::limit_set_point`].
    pub fn stick_set_point(&self, steer_rad: f64, force_n: f64) -> (f64, f64) {
        let fraction = |x: f64, full: f64| {
            if x.is_finite() {
                (x / full).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        self.limit_set_point(
            self.linear_speed_max_mps * fraction(force_n, full_stick_force_n()),
            self.angular_speed_max_radps * fraction(steer_rad, full_stick_steer_rad()),
        )
    }
}

/// The time derivative of `s` (packed in the same struct, as [`super::derivatives`] does)
/// for set-points `v_set_mps`, `w_set_radps` (already limited). `uy_mps` stays 0: the
/// wheels do not slide sideways.
#[inline]
pub fn derivatives(
    p: &DiffDriveParams,
    s: &VehicleState,
    v_set_mps: f64,
    w_set_radps: f64,
) -> VehicleState {
    let inv_tau = 1.0 / p.time_constant_s;
    let (a, alpha) = (p.linear_accel_max_mps2, p.angular_accel_max_radps2);
    let (sin, cos) = s.heading_rad.sin_cos();
    VehicleState {
        x_m: s.ux_mps * cos,
        y_m: s.ux_mps * sin,
        heading_rad: s.yaw_rate_radps,
        ux_mps: ((v_set_mps - s.ux_mps) * inv_tau).clamp(-a, a),
        uy_mps: 0.0,
        yaw_rate_radps: ((w_set_radps - s.yaw_rate_radps) * inv_tau).clamp(-alpha, alpha),
    }
}

/// One classic RK4 step of `dt_s`, set-points held.
pub fn rk4_step(
    p: &DiffDriveParams,
    s: &VehicleState,
    v_set_mps: f64,
    w_set_radps: f64,
    dt_s: f64,
) -> VehicleState {
    let at = |k: &VehicleState, h: f64| VehicleState {
        x_m: s.x_m + h * k.x_m,
        y_m: s.y_m + h * k.y_m,
        heading_rad: s.heading_rad + h * k.heading_rad,
        ux_mps: s.ux_mps + h * k.ux_mps,
        uy_mps: 0.0,
        yaw_rate_radps: s.yaw_rate_radps + h * k.yaw_rate_radps,
    };
    let f = |x: &VehicleState| derivatives(p, x, v_set_mps, w_set_radps);
    let k1 = f(s);
    let k2 = f(&at(&k1, 0.5 * dt_s));
    let k3 = f(&at(&k2, 0.5 * dt_s));
    let k4 = f(&at(&k3, dt_s));
    let w = dt_s / 6.0;
    VehicleState {
        x_m: s.x_m + w * (k1.x_m + 2.0 * k2.x_m + 2.0 * k3.x_m + k4.x_m),
        y_m: s.y_m + w * (k1.y_m + 2.0 * k2.y_m + 2.0 * k3.y_m + k4.y_m),
        heading_rad: s.heading_rad
            + w * (k1.heading_rad + 2.0 * k2.heading_rad + 2.0 * k3.heading_rad + k4.heading_rad),
        ux_mps: s.ux_mps + w * (k1.ux_mps + 2.0 * k2.ux_mps + 2.0 * k3.ux_mps + k4.ux_mps),
        uy_mps: 0.0,
        yaw_rate_radps: s.yaw_rate_radps
            + w * (k1.yaw_rate_radps
                + 2.0 * k2.yaw_rate_radps
                + 2.0 * k3.yaw_rate_radps
                + k4.yaw_rate_radps),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT_S: f64 = 0.001;

    fn run(
        p: &DiffDriveParams,
        mut s: VehicleState,
        set: (f64, f64),
        t_s: f64,
        mut each: impl FnMut(&VehicleState),
    ) -> VehicleState {
        let n = (t_s / DT_S).round() as usize;
        for _ in 0..n {
            s = rk4_step(p, &s, set.0, set.1, DT_S);
            each(&s);
        }
        s
    }

    /// The radius of the circle through three points (the circumradius, `abc / 4 area`).
    fn circumradius(p: [(f64, f64); 3]) -> f64 {
        let d = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
        let (a, b, c) = (d(p[0], p[1]), d(p[1], p[2]), d(p[2], p[0]));
        let area2 =
            ((p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1)).abs();
        a * b * c / (2.0 * area2)
    }

    #[test]
    fn steady_wheel_speeds_drive_the_circle_of_the_textbook_radius() {
        for p in [
            DiffDriveParams::POWER_CHAIR,
            DiffDriveParams::TURTLEBOT3_BURGER,
        ] {
            // Wheel speeds inside every limit.
            let (vl, vr) = (0.3 * p.wheel_speed_max_mps, 0.6 * p.wheel_speed_max_mps);
            let (v, w) = p.body_speeds(vl, vr);
            assert_eq!(p.limit_set_point(v, w), (v, w), "inside the limits");
            // Settle for 20 time constants, then sample three points on the circle.
            let s = run(
                &p,
                VehicleState::default(),
                (v, w),
                20.0 * p.time_constant_s,
                |_| {},
            );
            let quarter = std::f64::consts::FRAC_PI_2 / w;
            let mut pts = [(s.x_m, s.y_m); 3];
            let s = run(&p, s, (v, w), quarter, |_| {});
            pts[1] = (s.x_m, s.y_m);
            let s = run(&p, s, (v, w), quarter, |_| {});
            pts[2] = (s.x_m, s.y_m);
            let textbook = 0.5 * p.track_width_m * (vr + vl) / (vr - vl);
            let r = circumradius(pts);
            assert!(
                (r - textbook).abs() < 1e-3 * textbook,
                "R = {r}, expected {textbook}"
            );
            // Counter-clockwise: the right wheel is the faster one.
            assert!(s.heading_rad > 0.0 && s.uy_mps == 0.0);
        }
    }

    #[test]
    fn a_stop_at_the_deceleration_limit_takes_v_squared_over_2a_and_the_lags_tail() {
        for (p, tau) in [
            (DiffDriveParams::POWER_CHAIR, 0.25),
            (DiffDriveParams::POWER_CHAIR, 0.01),
            (DiffDriveParams::TURTLEBOT3_BURGER, 0.05),
        ] {
            let p = DiffDriveParams {
                time_constant_s: tau,
                ..p
            };
            let v0 = p.top_speed_mps();
            let a = p.linear_accel_max_mps2;
            assert!(v0 > a * tau, "the stop must reach the limit");
            let start = VehicleState {
                ux_mps: v0,
                ..VehicleState::default()
            };
            let mut slowest = 0.0f64;
            let mut prev = v0;
            let end = run(&p, start, (0.0, 0.0), 40.0 * tau + v0 / a, |s| {
                slowest = slowest.max((prev - s.ux_mps) / DT_S);
                prev = s.ux_mps;
            });
            let expected = v0 * v0 / (2.0 * a) + 0.5 * a * tau * tau;
            assert!(
                (end.x_m - expected).abs() < 1e-4 * expected,
                "stopped in {} m, expected {expected} m",
                end.x_m
            );
            assert!(
                slowest <= a * (1.0 + 1e-9),
                "deceleration {slowest} beyond {a}"
            );
            // With a short lag the tail is small: v^2 / (2a) alone is within 0.1 %.
            if tau == 0.01 {
                let bare = v0 * v0 / (2.0 * a);
                assert!((end.x_m - bare).abs() < 1e-3 * bare);
            }
        }
    }

    #[test]
    fn without_the_limits_a_step_reaches_one_minus_one_over_e_at_the_time_constant() {
        let p = DiffDriveParams::POWER_CHAIR;
        // A step small enough that neither acceleration limit acts: |dv| / tau < a_max.
        let (dv, dw) = (0.1, 0.2);
        assert!(dv / p.time_constant_s < p.linear_accel_max_mps2);
        assert!(dw / p.time_constant_s < p.angular_accel_max_radps2);
        let s = run(
            &p,
            VehicleState::default(),
            (dv, dw),
            p.time_constant_s,
            |_| {},
        );
        let expected = 1.0 - (-1.0f64).exp();
        assert!((s.ux_mps / dv - expected).abs() < 1e-9, "{}", s.ux_mps / dv);
        assert!((s.yaw_rate_radps / dw - expected).abs() < 1e-9);
        // Each wheel follows its own set-point with the same lag.
        let (l, r) = p.wheel_speeds(s.ux_mps, s.yaw_rate_radps);
        let (l_set, r_set) = p.wheel_speeds(dv, dw);
        assert!((l / l_set - expected).abs() < 1e-9 && (r / r_set - expected).abs() < 1e-9);
    }

    #[test]
    fn set_points_keep_their_curvature_within_the_wheel_speed_limit() {
        let p = DiffDriveParams::TURTLEBOT3_BURGER;
        let (v, w) = p.limit_set_point(1.0, 1.0);
        let (l, r) = p.wheel_speeds(v, w);
        assert!((r - p.wheel_speed_max_mps).abs() < 1e-12 && l < r);
        // Curvature w / v of the clamped request (0.22 m/s, 1 rad/s) is kept.
        assert!((w / v - 1.0 / 0.22).abs() < 1e-9);
        // Each published maximum is reachable on its own.
        assert_eq!(p.limit_set_point(0.22, 0.0), (0.22, 0.0));
        assert_eq!(p.limit_set_point(0.0, 2.84), (0.0, 2.84));
        assert_eq!(p.limit_set_point(f64::NAN, 0.0), (0.0, 0.0));
        // The stick: full forward is the top speed, half left half the turn rate.
        let chair = DiffDriveParams::POWER_CHAIR;
        let (v, w) = chair.stick_set_point(0.0, full_stick_force_n());
        assert_eq!((v, w), (chair.linear_speed_max_mps, 0.0));
        let (v, w) = chair.stick_set_point(0.5 * full_stick_steer_rad(), -9.0);
        assert_eq!(
            v,
            -chair.linear_speed_max_mps * (chair.wheel_speed_max_mps / (1.8 + 0.375 * 0.55))
        );
        assert!((w / v + 0.75 / 1.8).abs() < 1e-12, "the curvature is kept");
        assert_eq!(chair.stick_set_point(f64::NAN, 0.1).1, 0.0);
        assert_eq!(p.limit_set_point(0.1, f64::INFINITY), (0.0, 0.0));
    }
}
