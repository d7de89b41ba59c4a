//! The robot's vehicle model and its fixed-step integrator.
//!
//! What this module does:
//! - the nonlinear single-track dynamics of paper eq. 3-10 for a front-steered, rear-driven
//!   car-like robot (`f_xf = 0`, equal rear wheel forces, so the `d/2` term of eq. 5
//!   vanishes), with linear lateral tyre forces from cornering stiffness (eq. 6-7, eq. 6 with
//!   the bracket corrected);
//! - longitudinal drive resistance the paper does not have (Coulomb rolling resistance with
//!   stiction at rest, and viscous motor drag), both settable to zero;
//! - a blend to the kinematic single-track (bicycle) model at low speed, where the slip
//!   angles of eq. 6-7 (which divide by `u_x`) are undefined;
//! - slip angles that stay correct when reversing;
//! - classic fixed-step RK4 over the full state, inputs held over a step ([`rk4_step`]);
//! - the steering servo ([`SteeringActuator`], in `vehicle/actuator.rs`);
//! - beside the car, a differential-drive robot ([`differential`], [`RobotKind`]).
//!
//! What it does not do: tyre saturation (forces stay linear in slip, as in eq. 6-7, but slip
//! angles are bounded by `atan`), load transfer, wheel spin or lock, drive motor dynamics,
//! collisions, or heading wrapping (the heading is continuous, not reduced to `(-pi, pi]`).
//!
//! Frames and signs (paper eq. 3-10; README, Conventions):
//! - world: `x_m`, `y_m` in m; `heading_rad` counter-clockwise from world `+x`;
//! - body: `u_x` forward, `u_y` to the left (both at the centre of gravity), yaw rate
//!   `omega` counter-clockwise;
//! - wheel angle `delta` positive to the left; `a` = CG to front axle, `b` = CG to rear axle.
//!
//! Model, per unit of time (rear drive force `f_xr`, front wheel angle `delta`):
//! ```text
//! front slip  gamma_f = atan((u_y + omega a) / u_x) - delta        (eq. 6, corrected)
//! rear slip   gamma_r = atan((u_y - omega b) / u_x)                (eq. 7)
//! forces      f_yf = -c_f gamma_f,   f_yr = -c_r gamma_r
//! m u_x'  = f_xr - f_yf sin(delta) + m omega u_y                   (eq. 3 / 8)
//! m u_y'  = f_yr + f_yf cos(delta) - m omega u_x                   (eq. 4 / 9)
//! I omega' = a f_yf cos(delta) - b f_yr                            (eq. 5 / 10)
//! x' = u_x cos(psi) - u_y sin(psi),  y' = u_x sin(psi) + u_y cos(psi),  psi' = omega
//! f_xr = f_drive - f_roll(u_x, f_drive) - c_v u_x                  (not in the paper)
//! ```
//! Reverse: for `u_x < 0` the slip angles are measured against the wheel's rearward
//! direction, `gamma_f = atan((u_y + omega a)/|u_x|) + delta`,
//! `gamma_r = atan((u_y - omega b)/|u_x|)` (this is `sign(u_x)` times the forward formula,
//! so the lateral force always opposes the wheel's sideways sliding).
//!
//! Low speed: below `kinematic_below_mps` the kinematic bicycle model acts: the rear axle
//! does not slide, so `omega_kin = u_x tan(delta) / l` and `u_y_kin = b omega_kin`;
//! `omega` and `u_y` follow these values with their exact rates of change (feed-forward) and
//! any deviation (initial state, a wheel angle change between steps) decays with time
//! constant [`KINEMATIC_RELAXATION_TIME_S`]; `m u_x' = f_xr`. Above `dynamic_above_mps` the
//! dynamic model alone acts; in between the two sets of accelerations are mixed with a C1
//! smoothstep weight in `|u_x|`. Both models are mirror-symmetric and symmetric in the sign
//! of `u_x`.
//!
//! Numerical guards: wheel angle and drive force are clamped to
//! [`MODEL_WHEEL_ANGLE_LIMIT_RAD`] and [`MODEL_DRIVE_FORCE_LIMIT_N`] inside the model, far
//! beyond anything the actuator and the operator mapping (eq. 30-31) produce.

use serde::{Deserialize, Serialize};

mod actuator;
pub use actuator::SteeringActuator;
pub mod differential;
pub use differential::{DiffDriveParams, RobotKind};

/// Default integration step, s (1 ms).
pub const DEFAULT_DT_S: f64 = 0.001;

/// The model treats wheel angles beyond `±1.2` rad (about 69 deg) as this value: a
/// mechanical stop that keeps `tan(delta)` of the kinematic model finite. The steering
/// actuator's own limit (default 0.61 rad) is far inside it.
pub const MODEL_WHEEL_ANGLE_LIMIT_RAD: f64 = 1.2;

/// The model treats drive forces beyond `±100` N as this value: a numerical guard (75x the
/// paper's full-forward command of 0.54 N, several times what the tyres could transmit) that
/// keeps the accelerations, and with them the RK4 stage states, bounded at the default step.
pub const MODEL_DRIVE_FORCE_LIMIT_N: f64 = 100.0;

/// Time constant, s, with which `u_y` and `omega` follow the kinematic bicycle values at low
/// speed (5 ms: much faster than the robot's yaw response, slow enough that RK4 at the
/// default 1 ms step is far inside its stability limit of about 14 ms).
pub const KINEMATIC_RELAXATION_TIME_S: f64 = 0.005;

/// Time constant, s, with which the stiction part of the rolling resistance brings a slowly
/// creeping robot to rest (20 ms). The stiction band is `|u_x| < 2 F_roll tau / m`
/// (1.5 mm/s with the defaults); outside it the rolling resistance is plain Coulomb.
pub const STICTION_TIME_S: f64 = 0.02;

/// A parameter that failed validation.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Name of the offending field.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What the value must satisfy.
    pub requirement: &'static str,
}

impl ParamError {
    pub(crate) fn new(field: &'static str, value: f64, requirement: &'static str) -> Self {
        Self {
            field,
            value,
            requirement,
        }
    }
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "parameter `{}` = {} must be {}",
            self.field, self.value, self.requirement
        )
    }
}

impl std::error::Error for ParamError {}

/// Physical parameters of the robot. `Default` is the paper's robot (Table 1) plus the
/// project's drive resistance and low-speed blend choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Mass `m`, kg. Default 1.33 (Table 1; the unit printed there is wrong).
    pub mass_kg: f64,
    /// Yaw moment of inertia `I` about the CG, kg m^2. Default 0.02 (Table 1, the row
    /// printed as `l`).
    pub yaw_inertia_kgm2: f64,
    /// Distance `a` from CG to front axle, m. Default 0.09 (Table 1).
    pub a_m: f64,
    /// Distance `b` from CG to rear axle, m. Default 0.07 (Table 1).
    pub b_m: f64,
    /// Front axle cornering stiffness `c_f`, N/rad (both wheels together). Default 15
    /// (Table 1).
    pub cf_n_per_rad: f64,
    /// Rear axle cornering stiffness `c_r`, N/rad (both wheels together). Default 15
    /// (Table 1).
    pub cr_n_per_rad: f64,
    /// Coulomb rolling resistance `F_roll`, N (`>= 0`), opposing motion, holding the robot
    /// at rest while `|f_drive| <= F_roll`. Default 0.05: not in the paper; about 0.4 % of
    /// the robot's 13 N weight (hard wheels on a smooth floor; the speed-dependent motor and
    /// gearbox losses are in the viscous term). Through eq. 31 it makes a dead band of
    /// 0.05/0.23 = 0.22 V around the joystick's neutral voltage. Zero gives the paper's model.
    pub rolling_resistance_n: f64,
    /// Viscous drag `c_v`, N per m/s (`>= 0`): the DC motors' back-EMF. Default 1.0: not in
    /// the paper; chosen so the full-forward command of eq. 31 (0.23 (5.0 - 2.65) = 0.54 N)
    /// gives a top speed of (0.54 - 0.05)/1.0 = 0.49 m/s, which fits the few-metre course
    /// driven in about 10 s (Fig. 6). Zero gives the paper's model.
    pub viscous_drag_n_per_mps: f64,
    /// Below this `|u_x|`, m/s, only the kinematic bicycle model acts. Default 0.05.
    pub kinematic_below_mps: f64,
    /// Above this `|u_x|`, m/s, only the dynamic model (eq. 3-10) acts. Default 0.10.
    pub dynamic_above_mps: f64,
    /// Largest drive force the motor can give either way, N (`> 0`): the simulator
    /// saturates every command to it, whether the assist is on or off. Default 3.0: the
    /// assist's braking limit (`limits.brake_force_max_n`), which the motor must be able to
    /// give; 5.6 times the operator's full push of eq. 31.
    pub force_max_n: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            mass_kg: 1.33,
            yaw_inertia_kgm2: 0.02,
            a_m: 0.09,
            b_m: 0.07,
            cf_n_per_rad: 15.0,
            cr_n_per_rad: 15.0,
            rolling_resistance_n: 0.05,
            viscous_drag_n_per_mps: 1.0,
            kinematic_below_mps: 0.05,
            dynamic_above_mps: 0.10,
            force_max_n: 3.0,
        }
    }
}

impl VehicleParams {
    /// Wheelbase `l = a + b`, m.
    #[inline]
    pub fn wheelbase_m(&self) -> f64 {
        self.a_m + self.b_m
    }

    /// Understeer gradient `K`, s^2/m, of the linearised model: steady yaw rate
    /// `omega = u delta / (l + K u^2)` for forward speed `u`.
    ///
    /// Derivation (small angles, steady state `u_y' = omega' = 0`): eq. 10 gives
    /// `a f_yf = b f_yr`, eq. 9 gives `f_yf + f_yr = m u omega`, so `f_yf = m u omega b/l`,
    /// `f_yr = m u omega a/l`. Eliminating `u_y` between the two slip angles,
    /// `delta = l omega/u + f_yf/c_f - f_yr/c_r`, hence
    /// `K = m (b c_r - a c_f) / (c_f c_r l)`. `K > 0` understeer, `K < 0` oversteer.
    /// The Table 1 robot has `a > b` and `c_f = c_r`, so `K = -0.0111 s^2/m` (mild oversteer,
    /// critical speed about 3.8 m/s, far above its top speed).
    #[inline]
    pub fn understeer_gradient_s2_per_m(&self) -> f64 {
        let (cf, cr) = (self.cf_n_per_rad, self.cr_n_per_rad);
        self.mass_kg * (self.b_m * cr - self.a_m * cf) / (cf * cr * self.wheelbase_m())
    }

    /// Steady-state yaw rate of the linearised model, rad/s, for longitudinal speed `ux_mps`
    /// (either sign) and wheel angle `wheel_angle_rad`: `u delta / (l + K u |u|)`.
    ///
    /// In reverse the slip handling of this model turns `K` into `-K` (an oversteering robot
    /// understeers backwards), hence `u |u|`. Infinite or negative beyond the critical
    /// speed, where no stable steady turn exists.
    #[inline]
    pub fn steady_state_yaw_rate_radps(&self, ux_mps: f64, wheel_angle_rad: f64) -> f64 {
        let k = self.understeer_gradient_s2_per_m();
        ux_mps * wheel_angle_rad / (self.wheelbase_m() + k * ux_mps * ux_mps.abs())
    }

    /// Critical speed `sqrt(l / -K)`, m/s, above which straight forward driving is unstable;
    /// `None` if the robot understeers or is neutral (`K >= 0`).
    pub fn critical_speed_mps(&self) -> Option<f64> {
        let k = self.understeer_gradient_s2_per_m();
        (k < 0.0).then(|| (self.wheelbase_m() / -k).sqrt())
    }

    /// Steady straight-line speed, m/s, reached with constant drive force `drive_force_n`
    /// (either sign): `sign(f) (|f| - F_roll) / c_v`, 0 if `|f| <= F_roll`; `None` if it
    /// grows without bound (`c_v = 0` and `|f| > F_roll`).
    pub fn top_speed_mps(&self, drive_force_n: f64) -> Option<f64> {
        let excess = drive_force_n.abs() - self.rolling_resistance_n;
        if excess <= 0.0 {
            Some(0.0)
        } else if self.viscous_drag_n_per_mps > 0.0 {
            Some(drive_force_n.signum() * excess / self.viscous_drag_n_per_mps)
        } else {
            None
        }
    }

    /// The fastest rate of the model's own dynamics, 1/s: the largest eigenvalue magnitude
    /// among the lateral modes of eq. 3-10 linearised at `kinematic_below_mps` (the lowest
    /// speed at which the dynamic model acts; its rates grow as `1 / u`), the drag mode
    /// `c_v / m`, the kinematic relaxation and the stiction decay. An explicit integrator
    /// needs `dt * rate` within its stability region; [`VehicleParams::stable_step_s`] keeps
    /// it at 2 (RK4's region reaches 2.78 on the real axis and 2.83 on the imaginary one).
    ///
    /// With `(u_y, omega)` as state, `A = [[-(c_f + c_r) / (m u), -(a c_f - b c_r) / (m u) - u],
    /// [-(a c_f - b c_r) / (I u), -(a^2 c_f + b^2 c_r) / (I u)]]`; its eigenvalues follow from
    /// the trace and determinant. Default robot: 451 1/s (the first entry), so RK4 is stable
    /// up to about 6 ms.
    pub fn fastest_rate_per_s(&self) -> f64 {
        let (m, i, a, b) = (self.mass_kg, self.yaw_inertia_kgm2, self.a_m, self.b_m);
        let (cf, cr) = (self.cf_n_per_rad, self.cr_n_per_rad);
        let u = self.kinematic_below_mps;
        let a11 = -(cf + cr) / (m * u);
        let a12 = -(a * cf - b * cr) / (m * u) - u;
        let a21 = -(a * cf - b * cr) / (i * u);
        let a22 = -(a * a * cf + b * b * cr) / (i * u);
        let (tr, det) = (a11 + a22, a11 * a22 - a12 * a21);
        let disc = 0.25 * tr * tr - det;
        let lateral = if disc >= 0.0 {
            (0.5 * tr).abs() + disc.sqrt()
        } else {
            det.abs().sqrt()
        };
        lateral
            .max(self.viscous_drag_n_per_mps / m)
            .max(1.0 / KINEMATIC_RELAXATION_TIME_S)
            .max(1.0 / STICTION_TIME_S)
    }

    /// The longest RK4 step that is stable for this vehicle, s: `2 / fastest_rate_per_s`.
    pub fn stable_step_s(&self) -> f64 {
        2.0 / self.fastest_rate_per_s()
    }

    /// Checks that every field is finite and physical: mass, inertia, `a`, `b`, `c_f`, `c_r`
    /// `> 0`; resistances `>= 0`; `0 < kinematic_below_mps < dynamic_above_mps`.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("mass_kg", self.mass_kg),
            ("yaw_inertia_kgm2", self.yaw_inertia_kgm2),
            ("a_m", self.a_m),
            ("b_m", self.b_m),
            ("cf_n_per_rad", self.cf_n_per_rad),
            ("cr_n_per_rad", self.cr_n_per_rad),
            ("kinematic_below_mps", self.kinematic_below_mps),
            ("force_max_n", self.force_max_n),
        ];
        for (field, value) in positive {
            if !value.is_finite() || value <= 0.0 {
                return Err(ParamError::new(field, value, "finite and > 0"));
            }
        }
        let non_negative = [
            ("rolling_resistance_n", self.rolling_resistance_n),
            ("viscous_drag_n_per_mps", self.viscous_drag_n_per_mps),
        ];
        for (field, value) in non_negative {
            if !value.is_finite() || value < 0.0 {
                return Err(ParamError::new(field, value, "finite and >= 0"));
            }
        }
        if !self.dynamic_above_mps.is_finite() || self.dynamic_above_mps <= self.kinematic_below_mps
        {
            return Err(ParamError::new(
                "dynamic_above_mps",
                self.dynamic_above_mps,
                "finite and > kinematic_below_mps",
            ));
        }
        Ok(())
    }
}

/// State of the robot. `Default` is at rest at the world origin facing `+x`.
///
/// [`derivatives`] returns the time derivative packed in this same struct (see there).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleState {
    /// World position of the CG, x, m.
    pub x_m: f64,
    /// World position of the CG, y, m.
    pub y_m: f64,
    /// Heading `psi`, rad, counter-clockwise from world `+x`; continuous (not wrapped).
    pub heading_rad: f64,
    /// Body longitudinal velocity `u_x` of the CG, m/s, positive forward.
    pub ux_mps: f64,
    /// Body lateral velocity `u_y` of the CG, m/s, positive to the left.
    pub uy_mps: f64,
    /// Yaw rate `omega`, rad/s, positive counter-clockwise.
    pub yaw_rate_radps: f64,
}

impl VehicleState {
    /// True if every field is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.x_m.is_finite()
            && self.y_m.is_finite()
            && self.heading_rad.is_finite()
            && self.ux_mps.is_finite()
            && self.uy_mps.is_finite()
            && self.yaw_rate_radps.is_finite()
    }

    /// Speed of the CG over ground, m/s (`>= 0`).
    #[inline]
    pub fn speed_mps(&self) -> f64 {
        self.ux_mps.hypot(self.uy_mps)
    }
}

/// Inputs, held constant over one integration step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleInput {
    /// Actual front wheel angle `delta`, rad, positive to the left (the steering actuator's
    /// output). Magnitudes beyond [`MODEL_WHEEL_ANGLE_LIMIT_RAD`] are treated as that limit.
    pub wheel_angle_rad: f64,
    /// Total rear-axle drive force `f_drive`, N, positive forward (eq. 3 `f_xr` before the
    /// resistances are subtracted; both rear wheels push equally). Negative values brake or
    /// drive backward. Magnitudes beyond [`MODEL_DRIVE_FORCE_LIMIT_N`] are treated as that
    /// limit.
    pub drive_force_n: f64,
}

/// Mirror image of a state in the world `x` axis (`y -> -y`): negates `y_m`,
/// `heading_rad`, `uy_mps` and `yaw_rate_radps`. With the wheel angle negated too, the
/// model maps mirrored trajectories to mirrored trajectories.
#[inline]
pub fn mirrored(s: &VehicleState) -> VehicleState {
    VehicleState {
        x_m: s.x_m,
        y_m: -s.y_m,
        heading_rad: -s.heading_rad,
        ux_mps: s.ux_mps,
        uy_mps: -s.uy_mps,
        yaw_rate_radps: -s.yaw_rate_radps,
    }
}

/// Constants derived from the parameters alone (no input): built once per
/// [`VehicleModel`], or once per step by the free functions.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ParamConsts {
    inv_m: f64,
    inv_i: f64,
    inv_l: f64,
    a: f64,
    b: f64,
    cf: f64,
    cr: f64,
    c_v: f64,
    f_roll: f64,
    /// Stiction stiffness `m / STICTION_TIME_S`, N s/m.
    k_stick: f64,
    /// `1 / (2 F_roll tau / m)`, 1/(m/s): inverse width of the stiction band (0 if
    /// `F_roll = 0`).
    inv_stick_band: f64,
    v_lo: f64,
    inv_blend_width: f64,
    inv_tau_kin: f64,
}

impl ParamConsts {
    #[inline]
    fn new(p: &VehicleParams) -> Self {
        let f_roll = p.rolling_resistance_n;
        let inv_stick_band = if f_roll > 0.0 {
            p.mass_kg / (2.0 * f_roll * STICTION_TIME_S)
        } else {
            0.0
        };
        Self {
            inv_m: 1.0 / p.mass_kg,
            inv_i: 1.0 / p.yaw_inertia_kgm2,
            inv_l: 1.0 / p.wheelbase_m(),
            a: p.a_m,
            b: p.b_m,
            cf: p.cf_n_per_rad,
            cr: p.cr_n_per_rad,
            c_v: p.viscous_drag_n_per_mps,
            f_roll,
            k_stick: p.mass_kg * (1.0 / STICTION_TIME_S),
            inv_stick_band,
            v_lo: p.kinematic_below_mps,
            inv_blend_width: 1.0 / (p.dynamic_above_mps - p.kinematic_below_mps),
            inv_tau_kin: 1.0 / KINEMATIC_RELAXATION_TIME_S,
        }
    }
}

/// Everything that is constant over one step: parameter constants and the inputs with their
/// trigonometry. Built once per step, used by the four RK4 stages.
#[derive(Debug, Clone, Copy)]
struct Prepared {
    c: ParamConsts,
    /// Clamped wheel angle, rad.
    delta: f64,
    sin_d: f64,
    cos_d: f64,
    /// `tan(delta) / l`, 1/m.
    tan_d_over_l: f64,
    /// Clamped drive force, N.
    f_drive: f64,
}

impl Prepared {
    #[inline]
    fn new(c: ParamConsts, u: &VehicleInput) -> Self {
        let delta = u
            .wheel_angle_rad
            .clamp(-MODEL_WHEEL_ANGLE_LIMIT_RAD, MODEL_WHEEL_ANGLE_LIMIT_RAD);
        let (sin_d, cos_d) = delta.sin_cos();
        Self {
            c,
            delta,
            sin_d,
            cos_d,
            tan_d_over_l: sin_d * c.inv_l / cos_d,
            f_drive: u
                .drive_force_n
                .clamp(-MODEL_DRIVE_FORCE_LIMIT_N, MODEL_DRIVE_FORCE_LIMIT_N),
        }
    }

    /// Rolling resistance, N, positive opposing forward motion; magnitude `<= F_roll`.
    ///
    /// `clamp(k_s u_x + f_drive g(u_x), -F_roll, F_roll)` with
    /// `g = max(0, 1 - |u_x| / v_band)`: at rest it cancels any drive force up to `F_roll`
    /// (stiction, the robot stays exactly at rest); inside the band a creeping robot decays
    /// to rest with time constant about [`STICTION_TIME_S`]; outside the band it is
    /// `F_roll sign(u_x)` (Coulomb). Continuous in `u_x` and `f_drive`, so RK4 does not
    /// chatter at standstill.
    #[inline]
    fn rolling_resistance(&self, ux: f64) -> f64 {
        if self.c.inv_stick_band == 0.0 {
            return 0.0;
        }
        let g = (1.0 - ux.abs() * self.c.inv_stick_band).max(0.0);
        (self.c.k_stick * ux + self.f_drive * g)
            .max(-self.c.f_roll)
            .min(self.c.f_roll)
    }

    /// Weight of the dynamic model, 0 (kinematic) to 1 (dynamic), C1 smoothstep in `|u_x|`.
    #[inline]
    fn dynamic_weight(&self, abs_ux: f64) -> f64 {
        let t = (abs_ux - self.c.v_lo) * self.c.inv_blend_width;
        if t <= 0.0 {
            0.0
        } else if t >= 1.0 {
            1.0
        } else {
            t * t * (3.0 - 2.0 * t)
        }
    }

    /// Body-frame accelerations `(u_x', u_y', omega')` of the dynamic model (eq. 8-10 with
    /// corrected eq. 6 and reverse-safe slip). Needs `|u_x| > 0`.
    #[inline]
    fn dynamic_accel(&self, ux: f64, uy: f64, om: f64, fx: f64) -> (f64, f64, f64) {
        let inv_u = 1.0 / ux.abs();
        // sign(u_x) times the forward slip formula: atan(v/|u_x|) - sign(u_x) delta.
        let signed_delta = if ux >= 0.0 { self.delta } else { -self.delta };
        let gamma_f = ((uy + self.c.a * om) * inv_u).atan() - signed_delta; // eq. 6 (corrected)
        let gamma_r = ((uy - self.c.b * om) * inv_u).atan(); // eq. 7
        let fyf = -self.c.cf * gamma_f;
        let fyr = -self.c.cr * gamma_r;
        let fyf_cos = fyf * self.cos_d;
        (
            (fx - fyf * self.sin_d) * self.c.inv_m + om * uy, // eq. 3 / 8, f_xf = 0
            (fyr + fyf_cos) * self.c.inv_m - om * ux,         // eq. 4 / 9
            (self.c.a * fyf_cos - self.c.b * fyr) * self.c.inv_i, // eq. 5 / 10, d/2 term = 0
        )
    }

    /// Body-frame accelerations of the kinematic bicycle model: `m u_x' = f_xr`; `omega`
    /// and `u_y` follow `omega_kin = u_x tan(delta)/l` and `u_y_kin = b omega_kin` exactly
    /// (the feed-forward term `omega_kin' = u_x' tan(delta)/l`), and any deviation from them
    /// (initial state, a wheel angle change between steps) decays with time constant
    /// [`KINEMATIC_RELAXATION_TIME_S`].
    #[inline]
    fn kinematic_accel(&self, ux: f64, uy: f64, om: f64, fx: f64) -> (f64, f64, f64) {
        let dux = fx * self.c.inv_m;
        let om_kin = ux * self.tan_d_over_l;
        let dom_kin = dux * self.tan_d_over_l;
        (
            dux,
            self.c.b * dom_kin + (self.c.b * om_kin - uy) * self.c.inv_tau_kin,
            dom_kin + (om_kin - om) * self.c.inv_tau_kin,
        )
    }

    /// Body-frame accelerations `(u_x', u_y', omega')`, blended by speed.
    #[inline]
    fn accel(&self, ux: f64, uy: f64, om: f64) -> (f64, f64, f64) {
        let fx = self.f_drive - self.c.c_v * ux - self.rolling_resistance(ux);
        let w = self.dynamic_weight(ux.abs());
        if w >= 1.0 {
            self.dynamic_accel(ux, uy, om, fx)
        } else if w <= 0.0 {
            self.kinematic_accel(ux, uy, om, fx)
        } else {
            let d = self.dynamic_accel(ux, uy, om, fx);
            let k = self.kinematic_accel(ux, uy, om, fx);
            (
                k.0 + w * (d.0 - k.0),
                k.1 + w * (d.1 - k.1),
                k.2 + w * (d.2 - k.2),
            )
        }
    }

    /// Full state derivative given `(sin psi, cos psi)` of the state's heading.
    #[inline]
    fn deriv(&self, s: &VehicleState, sin_psi: f64, cos_psi: f64) -> VehicleState {
        let (ux, uy, om) = (s.ux_mps, s.uy_mps, s.yaw_rate_radps);
        let (dux, duy, dom) = self.accel(ux, uy, om);
        VehicleState {
            x_m: ux * cos_psi - uy * sin_psi,
            y_m: ux * sin_psi + uy * cos_psi,
            heading_rad: om,
            ux_mps: dux,
            uy_mps: duy,
            yaw_rate_radps: dom,
        }
    }
}

/// `(sin, cos)` of `psi0 + d` from `(sin psi0, cos psi0)`: angle addition with Taylor
/// series of `sin d`, `cos d` for the small heading increments of an RK4 stage (truncation
/// below 1e-18 for `|d| <= 1/16`), `sin_cos` otherwise. Odd/even exactly, so mirror
/// symmetry is kept bit for bit.
#[inline]
fn sin_cos_offset(psi0: f64, s0: f64, c0: f64, d: f64) -> (f64, f64) {
    if d.abs() <= 0.0625 {
        let d2 = d * d;
        let sd = d
            * (1.0
                - d2 * (1.0 / 6.0)
                    * (1.0
                        - d2 * (1.0 / 20.0)
                            * (1.0 - d2 * (1.0 / 42.0) * (1.0 - d2 * (1.0 / 72.0)))));
        let cd = 1.0
            - d2 * 0.5
                * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
        (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
    } else {
        (psi0 + d).sin_cos()
    }
}

/// `s + h k`, field by field.
#[inline]
fn add_scaled(s: &VehicleState, k: &VehicleState, h: f64) -> VehicleState {
    VehicleState {
        x_m: s.x_m + h * k.x_m,
        y_m: s.y_m + h * k.y_m,
        heading_rad: s.heading_rad + h * k.heading_rad,
        ux_mps: s.ux_mps + h * k.ux_mps,
        uy_mps: s.uy_mps + h * k.uy_mps,
        yaw_rate_radps: s.yaw_rate_radps + h * k.yaw_rate_radps,
    }
}

/// Time derivative of the state, packed in a [`VehicleState`]:
/// `x_m` = x' (m/s), `y_m` = y' (m/s), `heading_rad` = psi' (rad/s),
/// `ux_mps` = u_x' (m/s^2), `uy_mps` = u_y' (m/s^2), `yaw_rate_radps` = omega' (rad/s^2).
///
/// Finite for every finite state and input (the wheel angle and drive force are clamped to
/// [`MODEL_WHEEL_ANGLE_LIMIT_RAD`] and [`MODEL_DRIVE_FORCE_LIMIT_N`], slip angles are
/// bounded by `atan`, and the dynamic model, which divides by `u_x`, is only used for
/// `|u_x| > kinematic_below_mps > 0`). `p` should pass [`VehicleParams::validate`].
#[inline]
pub fn derivatives(p: &VehicleParams, s: &VehicleState, u: &VehicleInput) -> VehicleState {
    let pr = Prepared::new(ParamConsts::new(p), u);
    let (sp, cp) = s.heading_rad.sin_cos();
    pr.deriv(s, sp, cp)
}

/// One classic fourth-order Runge-Kutta step of `dt_s` seconds (default
/// [`DEFAULT_DT_S`]) on the full state, with the input held constant over the step.
///
/// No allocation; the input trigonometry and parameter constants are computed once per step
/// (use [`VehicleModel::rk4_step`] to compute the parameter constants only once).
/// Stable for the default robot up to about 6 ms steps (the stiffest mode is the lateral
/// tyre mode at `kinematic_below_mps`, rate `(c_f + c_r) / (m v)` = 450 1/s).
#[inline]
pub fn rk4_step(p: &VehicleParams, s: &VehicleState, u: &VehicleInput, dt_s: f64) -> VehicleState {
    rk4_prepared(&Prepared::new(ParamConsts::new(p), u), s, dt_s)
}

/// The vehicle model with its parameter-derived constants (reciprocals, stiction band)
/// computed once. Same results as the free functions [`derivatives`] and [`rk4_step`], bit
/// for bit (the saving per step is small: about 145 ns per RK4 step either way, measured
/// at opt-level 2 on the project's machine, dominated by the eight `atan` calls).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleModel {
    params: VehicleParams,
    consts: ParamConsts,
}

impl VehicleModel {
    /// Builds the model; `params` should pass [`VehicleParams::validate`].
    pub fn new(params: VehicleParams) -> Self {
        Self {
            params,
            consts: ParamConsts::new(&params),
        }
    }

    /// The parameters the model was built from.
    #[inline]
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// As [`derivatives`].
    #[inline]
    pub fn derivatives(&self, s: &VehicleState, u: &VehicleInput) -> VehicleState {
        let pr = Prepared::new(self.consts, u);
        let (sp, cp) = s.heading_rad.sin_cos();
        pr.deriv(s, sp, cp)
    }

    /// As [`rk4_step`].
    #[inline]
    pub fn rk4_step(&self, s: &VehicleState, u: &VehicleInput, dt_s: f64) -> VehicleState {
        rk4_prepared(&Prepared::new(self.consts, u), s, dt_s)
    }
}

impl Default for VehicleModel {
    /// The model of the default (Table 1) robot.
    fn default() -> Self {
        Self::new(VehicleParams::default())
    }
}

/// Classic RK4 with the per-step constants already prepared.
#[inline]
fn rk4_prepared(pr: &Prepared, s: &VehicleState, dt_s: f64) -> VehicleState {
    let h = dt_s;
    let half = 0.5 * h;
    let psi0 = s.heading_rad;
    let (s0, c0) = psi0.sin_cos();

    let k1 = pr.deriv(s, s0, c0);
    let st = add_scaled(s, &k1, half);
    let (sp, cp) = sin_cos_offset(psi0, s0, c0, half * k1.heading_rad);
    let k2 = pr.deriv(&st, sp, cp);
    let st = add_scaled(s, &k2, half);
    let (sp, cp) = sin_cos_offset(psi0, s0, c0, half * k2.heading_rad);
    let k3 = pr.deriv(&st, sp, cp);
    let st = add_scaled(s, &k3, h);
    let (sp, cp) = sin_cos_offset(psi0, s0, c0, h * k3.heading_rad);
    let k4 = pr.deriv(&st, sp, cp);

    let h6 = h * (1.0 / 6.0);
    let comb = |s: f64, a: f64, b: f64, c: f64, d: f64| s + h6 * (a + 2.0 * (b + c) + d);
    VehicleState {
        x_m: comb(s.x_m, k1.x_m, k2.x_m, k3.x_m, k4.x_m),
        y_m: comb(s.y_m, k1.y_m, k2.y_m, k3.y_m, k4.y_m),
        heading_rad: comb(
            s.heading_rad,
            k1.heading_rad,
            k2.heading_rad,
            k3.heading_rad,
            k4.heading_rad,
        ),
        ux_mps: comb(s.ux_mps, k1.ux_mps, k2.ux_mps, k3.ux_mps, k4.ux_mps),
        uy_mps: comb(s.uy_mps, k1.uy_mps, k2.uy_mps, k3.uy_mps, k4.uy_mps),
        yaw_rate_radps: comb(
            s.yaw_rate_radps,
            k1.yaw_rate_radps,
            k2.yaw_rate_radps,
            k3.yaw_rate_radps,
            k4.yaw_rate_radps,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn run(
        p: &VehicleParams,
        mut s: VehicleState,
        u: VehicleInput,
        dt: f64,
        steps: usize,
    ) -> VehicleState {
        for _ in 0..steps {
            s = rk4_step(p, &s, &u, dt);
        }
        s
    }

    fn max_abs_diff(a: &VehicleState, b: &VehicleState) -> f64 {
        [
            a.x_m - b.x_m,
            a.y_m - b.y_m,
            a.heading_rad - b.heading_rad,
            a.ux_mps - b.ux_mps,
            a.uy_mps - b.uy_mps,
            a.yaw_rate_radps - b.yaw_rate_radps,
        ]
        .iter()
        .fold(0.0f64, |m, d| m.max(d.abs()))
    }

    #[test]
    fn defaults_and_derived_quantities() {
        let p = VehicleParams::default();
        assert!(p.validate().is_ok());
        assert!((p.wheelbase_m() - 0.16).abs() < 1e-15);
        // K = m (b c_r - a c_f) / (c_f c_r l) = 1.33 * (1.05 - 1.35) / (225 * 0.16).
        let k = p.understeer_gradient_s2_per_m();
        assert!((k - (-0.399 / 36.0)).abs() < 1e-15, "{k}");
        let vc = p.critical_speed_mps().unwrap();
        assert!((vc - 3.8).abs() < 0.01, "{vc}");
        assert_eq!(p.top_speed_mps(0.54), Some(0.54 - 0.05));
        assert_eq!(p.top_speed_mps(0.04), Some(0.0));
        let bad = VehicleParams {
            dynamic_above_mps: 0.05,
            ..p
        };
        assert_eq!(bad.validate().unwrap_err().field, "dynamic_above_mps");
        let bad = VehicleParams {
            mass_kg: f64::NAN,
            ..p
        };
        assert_eq!(bad.validate().unwrap_err().field, "mass_kg");
        let bad = VehicleParams {
            rolling_resistance_n: -1.0,
            ..p
        };
        assert!(bad.validate().is_err());
        let paper = VehicleParams {
            rolling_resistance_n: 0.0,
            viscous_drag_n_per_mps: 0.0,
            ..p
        };
        assert!(paper.validate().is_ok());
    }

    /// Test 1. Steady-state cornering of the nonlinear model against the linear single-track
    /// formula `omega = u delta / (l + K u |u|)`, `K = m (b c_r - a c_f) / (c_f c_r l)`,
    /// within 1 %, forward and in reverse. A speed controller holds `u_x` (resistances are
    /// zero); the formula is evaluated at the measured steady `u_x`. At 1.0 m/s the `K` term
    /// is 7 % of `l`, so a wrong sign or a missing term fails.
    #[test]
    fn steady_state_cornering_matches_linear_single_track() {
        let p = VehicleParams {
            rolling_resistance_n: 0.0,
            viscous_drag_n_per_mps: 0.0,
            ..VehicleParams::default()
        };
        let delta = 0.02;
        let dt = 0.001;
        for &target in &[0.2, 0.5, 1.0, -0.5, -1.0] {
            let mut s = VehicleState {
                ux_mps: target,
                ..Default::default()
            };
            for _ in 0..10_000 {
                let f = 20.0 * p.mass_kg * (target - s.ux_mps);
                let u = VehicleInput {
                    wheel_angle_rad: delta,
                    drive_force_n: f,
                };
                s = rk4_step(&p, &s, &u, dt);
            }
            let expected = p.steady_state_yaw_rate_radps(s.ux_mps, delta);
            let rel = (s.yaw_rate_radps - expected) / expected;
            // Kinematic value, for the record: differs by K u^2 / l.
            let kin = s.ux_mps * delta.tan() / p.wheelbase_m();
            println!(
                "u = {:+.4} m/s: omega = {:+.6}, linear = {:+.6}, rel err = {:+.2e}, kinematic = {:+.6}",
                s.ux_mps, s.yaw_rate_radps, expected, rel, kin
            );
            assert!(rel.abs() < 0.01, "u = {target}: rel err {rel}");
            assert!((s.ux_mps - target).abs() < 0.01 * target.abs());
        }
    }

    /// Test 2. RK4 is fourth order: halving dt cuts the error about 16x.
    #[test]
    fn rk4_error_falls_16x_when_dt_halves() {
        let p = VehicleParams::default();
        // Transient at dynamic speed: steering step while yawing the wrong way.
        let s0 = VehicleState {
            heading_rad: 0.3,
            ux_mps: 0.4,
            uy_mps: 0.02,
            yaw_rate_radps: -0.5,
            ..Default::default()
        };
        let u = VehicleInput {
            wheel_angle_rad: 0.3,
            drive_force_n: 0.54,
        };
        let t = 1.0;
        let at = |dt: f64| run(&p, s0, u, dt, (t / dt).round() as usize);
        let reference = at(t / 32_768.0);
        assert!(reference.ux_mps > 0.2, "must stay dynamic: {reference:?}");
        let e1 = max_abs_diff(&at(0.004), &reference);
        let e2 = max_abs_diff(&at(0.002), &reference);
        let e3 = max_abs_diff(&at(0.001), &reference);
        let r12 = e1 / e2;
        let r23 = e2 / e3;
        println!("errors {e1:.3e} {e2:.3e} {e3:.3e}; ratios {r12:.2} {r23:.2}");
        assert!((12.0..20.0).contains(&r12), "4ms/2ms ratio {r12}");
        assert!((12.0..20.0).contains(&r23), "2ms/1ms ratio {r23}");
    }

    #[test]
    fn model_struct_matches_free_functions() {
        let p = VehicleParams::default();
        let m = VehicleModel::new(p);
        assert_eq!(m.params(), &p);
        let s = VehicleState {
            ux_mps: 0.08,
            uy_mps: 0.01,
            yaw_rate_radps: 0.3,
            heading_rad: 1.0,
            ..Default::default()
        };
        let u = VehicleInput {
            wheel_angle_rad: 0.2,
            drive_force_n: 0.3,
        };
        assert_eq!(m.derivatives(&s, &u), derivatives(&p, &s, &u));
        assert_eq!(m.rk4_step(&s, &u, 0.001), rk4_step(&p, &s, &u, 0.001));
    }

    /// Test 3. Zero wheel angle from a straight state: exactly straight.
    #[test]
    fn straight_stays_straight() {
        let p = VehicleParams::default();
        let mut s = VehicleState {
            heading_rad: 0.7,
            ..Default::default()
        };
        let u = VehicleInput {
            wheel_angle_rad: 0.0,
            drive_force_n: 0.54,
        };
        for i in 0..5000 {
            s = rk4_step(&p, &s, &u, 0.001);
            assert_eq!(s.uy_mps, 0.0, "step {i}");
            assert_eq!(s.yaw_rate_radps, 0.0, "step {i}");
            assert_eq!(s.heading_rad, 0.7, "step {i}");
        }
        assert!(s.ux_mps > 0.45);
        // Position along the heading line only.
        let cross = s.y_m * 0.7f64.cos() - s.x_m * 0.7f64.sin();
        assert!(cross.abs() < 1e-12, "{cross}");
    }

    /// Test 4. Mirror symmetry: mirrored start and negated wheel angle give the mirrored
    /// trajectory, through the kinematic, blend and dynamic regimes.
    #[test]
    fn mirror_symmetry() {
        let p = VehicleParams::default();
        let mut a = VehicleState {
            x_m: 0.3,
            y_m: 0.1,
            heading_rad: 0.2,
            ux_mps: 0.01,
            uy_mps: 0.003,
            yaw_rate_radps: 0.4,
        };
        let mut b = mirrored(&a);
        for i in 0..4000 {
            let t = i as f64 * 0.001;
            let delta = 0.5 * (3.0 * t).sin() + 0.1;
            let f = if i < 3000 { 0.54 } else { -0.8 };
            let ua = VehicleInput {
                wheel_angle_rad: delta,
                drive_force_n: f,
            };
            let ub = VehicleInput {
                wheel_angle_rad: -delta,
                drive_force_n: f,
            };
            a = rk4_step(&p, &a, &ua, 0.001);
            b = rk4_step(&p, &b, &ub, 0.001);
            let d = max_abs_diff(&mirrored(&a), &b);
            assert!(d <= 1e-12, "step {i}: {d}");
        }
        assert!(a.yaw_rate_radps.abs() > 0.1 && a.y_m.abs() > 0.1);
    }

    /// Test 6. Top speed with the full-forward command of eq. 31.
    #[test]
    fn top_speed_full_forward() {
        let p = VehicleParams::default();
        let f = 0.23 * (5.0 - 2.65);
        let s = run(
            &p,
            VehicleState::default(),
            VehicleInput {
                wheel_angle_rad: 0.0,
                drive_force_n: f,
            },
            0.001,
            15_000,
        );
        let expected = (f - 0.05) / 1.0;
        assert!((expected - 0.49).abs() < 0.001);
        let rel = (s.ux_mps - expected) / expected;
        println!("top speed {:.6} m/s, expected {expected:.6}", s.ux_mps);
        assert!(rel.abs() < 0.01, "{rel}");
        // And backward.
        let s = run(
            &p,
            VehicleState::default(),
            VehicleInput {
                wheel_angle_rad: 0.0,
                drive_force_n: -f,
            },
            0.001,
            15_000,
        );
        assert!((s.ux_mps + expected).abs() < 0.01 * expected);
    }

    #[test]
    fn start_from_rest_and_stiction() {
        let p = VehicleParams::default();
        // Below the rolling resistance, at full lock: exactly at rest, no chatter.
        for &(delta, f) in &[(0.61, 0.049), (-0.61, -0.049), (0.0, 0.0), (1.5, 0.03)] {
            let u = VehicleInput {
                wheel_angle_rad: delta,
                drive_force_n: f,
            };
            let s = run(&p, VehicleState::default(), u, 0.001, 3000);
            assert_eq!(s, VehicleState::default(), "delta {delta}, f {f}");
        }
        // Above it: moves forward (backward for a negative force).
        let u = VehicleInput {
            wheel_angle_rad: 0.0,
            drive_force_n: 0.06,
        };
        let s = run(&p, VehicleState::default(), u, 0.001, 1000);
        assert!(s.ux_mps > 0.005 && s.x_m > 0.0, "{s:?}");
        let u = VehicleInput {
            wheel_angle_rad: 0.0,
            drive_force_n: -0.06,
        };
        let s = run(&p, VehicleState::default(), u, 0.001, 1000);
        assert!(s.ux_mps < -0.005 && s.x_m < 0.0, "{s:?}");
        // Coasting robot comes to rest and stays there (no creep, no sign flipping).
        let coast = VehicleInput {
            wheel_angle_rad: 0.2,
            drive_force_n: 0.0,
        };
        let mut s = VehicleState {
            ux_mps: 0.3,
            ..Default::default()
        };
        for _ in 0..5000 {
            s = rk4_step(&p, &s, &coast, 0.001);
            assert!(s.ux_mps >= -1e-12, "coasting reversed: {s:?}");
        }
        assert!(s.ux_mps.abs() < 1e-9, "{s:?}");
        assert!(s.yaw_rate_radps.abs() < 1e-6, "{s:?}");
        // Paper model exactly (no resistance): a tiny force accelerates forever.
        let paper = VehicleParams {
            rolling_resistance_n: 0.0,
            viscous_drag_n_per_mps: 0.0,
            ..p
        };
        let s = run(
            &paper,
            VehicleState::default(),
            VehicleInput {
                wheel_angle_rad: 0.0,
                drive_force_n: 0.0133,
            },
            0.001,
            1000,
        );
        assert!((s.ux_mps - 0.01).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn full_lock_from_rest_turns_left_on_kinematic_circle() {
        let p = VehicleParams::default();
        let delta = 0.61;
        let u = VehicleInput {
            wheel_angle_rad: delta,
            drive_force_n: 0.1,
        };
        let s = run(&p, VehicleState::default(), u, 0.001, 400);
        // Still slow (kinematic regime): yaw rate follows the bicycle constraint.
        assert!(s.ux_mps > 0.0 && s.ux_mps < 0.05, "{s:?}");
        let om_kin = s.ux_mps * delta.tan() / p.wheelbase_m();
        assert!(s.yaw_rate_radps > 0.0);
        assert!(
            (s.yaw_rate_radps - om_kin).abs() < 0.02 * om_kin,
            "{} vs {om_kin}",
            s.yaw_rate_radps
        );
        assert!((s.uy_mps - p.b_m * om_kin).abs() < 0.02 * p.b_m * om_kin);
    }

    /// Reverse: negative force drives backward; positive wheel angle then gives a negative
    /// yaw rate (`omega = u_x tan(delta)/l`), at kinematic and at dynamic speed, and the
    /// reversing robot is stable.
    #[test]
    fn reverse_turns_the_correct_way() {
        let p = VehicleParams::default();
        let delta = 0.3;
        let u = VehicleInput {
            wheel_angle_rad: delta,
            drive_force_n: -0.54,
        };
        let mut s = VehicleState::default();
        let mut saw_kinematic = false;
        for _ in 0..6000 {
            s = rk4_step(&p, &s, &u, 0.001);
            if s.ux_mps < -0.01 && s.ux_mps > -0.04 {
                saw_kinematic = true;
                let om_kin = s.ux_mps * delta.tan() / p.wheelbase_m();
                assert!(s.yaw_rate_radps < 0.0);
                assert!((s.yaw_rate_radps - om_kin).abs() < 0.1 * om_kin.abs());
            }
        }
        assert!(saw_kinematic);
        assert!(s.ux_mps < -0.4, "{s:?}");
        assert!(s.yaw_rate_radps < 0.0, "{s:?}");
        let om_kin = s.ux_mps * delta.tan() / p.wheelbase_m();
        // Dynamic speed: near the kinematic value (lateral acceleration is small).
        assert!(
            (s.yaw_rate_radps - om_kin).abs() < 0.1 * om_kin.abs(),
            "{s:?}"
        );
        // Straight reverse at dynamic speed is stable: a yaw disturbance dies out.
        let mut s = VehicleState {
            ux_mps: -0.49,
            yaw_rate_radps: 0.5,
            uy_mps: 0.02,
            ..Default::default()
        };
        let straight = VehicleInput {
            wheel_angle_rad: 0.0,
            drive_force_n: -0.54,
        };
        for _ in 0..3000 {
            s = rk4_step(&p, &s, &straight, 0.001);
        }
        assert!(
            s.yaw_rate_radps.abs() < 1e-6 && s.uy_mps.abs() < 1e-6,
            "{s:?}"
        );
        // With the paper's forward-only slip formula the same run would diverge or flip
        // the turn; check the derivative sign directly: reversing with a left wheel angle
        // and no yaw yet, the yaw acceleration is negative.
        let s = VehicleState {
            ux_mps: -0.4,
            ..Default::default()
        };
        let d = derivatives(&p, &s, &u);
        assert!(d.yaw_rate_radps < 0.0, "{d:?}");
    }

    /// Continuity across the kinematic/dynamic blend: sampled on a grid of `u_x` across
    /// `[0.03, 0.12]` m/s, the largest jump between neighbours halves when the grid is
    /// refined (Lipschitz); a discontinuity would keep it constant.
    #[test]
    fn blend_is_continuous() {
        let p = VehicleParams::default();
        let u = VehicleInput {
            wheel_angle_rad: 0.4,
            drive_force_n: 0.3,
        };
        for &(uy, om) in &[(0.0, 0.0), (0.01, 0.2), (-0.02, -0.5), (0.03, 1.0)] {
            for sign in [1.0, -1.0] {
                let max_jump = |n: usize| {
                    let mut prev: Option<VehicleState> = None;
                    let mut worst = 0.0f64;
                    for i in 0..=n {
                        let ux = sign * (0.03 + 0.09 * i as f64 / n as f64);
                        let s = VehicleState {
                            ux_mps: ux,
                            uy_mps: uy,
                            yaw_rate_radps: om,
                            ..Default::default()
                        };
                        let d = derivatives(&p, &s, &u);
                        assert!(d.is_finite());
                        if let Some(q) = prev {
                            worst = worst.max(max_abs_diff(&d, &q));
                        }
                        prev = Some(d);
                    }
                    worst
                };
                let j1 = max_jump(10_000);
                let j2 = max_jump(20_000);
                assert!(j2 < 0.6 * j1, "uy {uy} om {om} sign {sign}: {j1} -> {j2}");
                assert!(j1 < 1.0, "{j1}");
            }
        }
        // Along a trajectory accelerating through the blend: no step-to-step jumps.
        let mut s = VehicleState::default();
        let mut prev = s;
        let mut crossed = false;
        for _ in 0..3000 {
            s = rk4_step(&p, &s, &u, 0.001);
            let jump = (s.yaw_rate_radps - prev.yaw_rate_radps).abs()
                + (s.uy_mps - prev.uy_mps).abs() * 10.0;
            assert!(jump < 0.02, "{prev:?} -> {s:?}");
            if s.ux_mps > 0.1 {
                crossed = true;
            }
            prev = s;
        }
        assert!(crossed);
    }

    #[test]
    fn extreme_inputs_stay_finite() {
        let p = VehicleParams::default();
        let paper = VehicleParams {
            rolling_resistance_n: 0.0,
            viscous_drag_n_per_mps: 0.0,
            ..p
        };
        for params in [p, paper] {
            for &delta in &[
                0.0,
                0.61,
                -0.61,
                std::f64::consts::FRAC_PI_2,
                -2.0,
                100.0,
                1e300,
            ] {
                for &f in &[0.0, 0.54, -0.54, 50.0, -1e6] {
                    for &ux in &[0.0, 0.05, 0.075, 0.1, -0.075, 3.0, -3.0, 1e-300] {
                        let s0 = VehicleState {
                            ux_mps: ux,
                            uy_mps: 0.1,
                            yaw_rate_radps: -3.0,
                            ..Default::default()
                        };
                        let u = VehicleInput {
                            wheel_angle_rad: delta,
                            drive_force_n: f,
                        };
                        assert!(derivatives(&params, &s0, &u).is_finite());
                        let s = run(&params, s0, u, 0.001, 500);
                        assert!(s.is_finite(), "{delta} {f} {ux}: {s:?}");
                    }
                }
            }
        }
    }

    /// Long horizons at the force and wheel angle guards: the robot spins far above its
    /// critical speed, and the state must still stay finite.
    #[test]
    fn long_runs_at_the_guards_stay_finite() {
        let p = VehicleParams::default();
        let paper = VehicleParams {
            rolling_resistance_n: 0.0,
            viscous_drag_n_per_mps: 0.0,
            ..p
        };
        for params in [p, paper] {
            for &(delta, f) in &[(1.2, 100.0), (-2.0, -1e9), (0.61, 50.0), (0.61, -50.0)] {
                for &dt in &[0.001, 0.002] {
                    let u = VehicleInput {
                        wheel_angle_rad: delta,
                        drive_force_n: f,
                    };
                    let mut s = VehicleState::default();
                    let mut max_om = 0.0f64;
                    for _ in 0..(60.0 / dt) as usize {
                        s = rk4_step(&params, &s, &u, dt);
                        max_om = max_om.max(s.yaw_rate_radps.abs());
                    }
                    println!("delta {delta} f {f} dt {dt}: max |omega| {max_om:.1}, {s:?}");
                    assert!(s.is_finite(), "{delta} {f} {dt}: {s:?}");
                }
            }
        }
    }

    fn state_strategy() -> impl Strategy<Value = VehicleState> {
        let ux = prop_oneof![
            Just(0.0),
            -0.12..0.12f64,
            -2.0..2.0f64,
            Just(-0.05),
            Just(0.1)
        ];
        (
            -5.0..5.0f64,
            -5.0..5.0f64,
            -10.0..10.0f64,
            ux,
            prop_oneof![Just(0.0), -0.5..0.5f64],
            prop_oneof![Just(0.0), -6.0..6.0f64],
        )
            .prop_map(|(x, y, h, ux, uy, om)| VehicleState {
                x_m: x,
                y_m: y,
                heading_rad: h,
                ux_mps: ux,
                uy_mps: uy,
                yaw_rate_radps: om,
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// Test 5. Random input sequences from random states (standstill and reverse
        /// included) keep every state finite.
        #[test]
        fn random_sequences_stay_finite(
            s0 in state_strategy(),
            segments in prop::collection::vec(
                (-2.0..2.0f64, -50.0..50.0f64, 1e-4..2e-3f64, 1usize..60),
                1..20,
            ),
            paper_model in any::<bool>(),
        ) {
            let mut p = VehicleParams::default();
            if paper_model {
                p.rolling_resistance_n = 0.0;
                p.viscous_drag_n_per_mps = 0.0;
            }
            let mut s = s0;
            for (delta, f, dt, n) in segments {
                let u = VehicleInput { wheel_angle_rad: delta, drive_force_n: f };
                for _ in 0..n {
                    s = rk4_step(&p, &s, &u, dt);
                    prop_assert!(s.is_finite(), "{:?}", s);
                }
            }
        }

        /// Mirror symmetry from random states and wheel angles.
        #[test]
        fn random_mirror(
            s0 in state_strategy(),
            delta in -0.61..0.61f64,
            f in -2.0..2.0f64,
        ) {
            let p = VehicleParams::default();
            let (mut a, mut b) = (s0, mirrored(&s0));
            let ua = VehicleInput { wheel_angle_rad: delta, drive_force_n: f };
            let ub = VehicleInput { wheel_angle_rad: -delta, drive_force_n: f };
            for _ in 0..300 {
                a = rk4_step(&p, &a, &ua, 0.001);
                b = rk4_step(&p, &b, &ub, 0.001);
            }
            let scale = 1.0 + a.x_m.abs().max(a.y_m.abs()).max(a.heading_rad.abs());
            prop_assert!(max_abs_diff(&mirrored(&a), &b) <= 1e-12 * scale);
        }
    }
}
