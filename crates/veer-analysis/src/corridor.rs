//! The nonlinear closed loop in a straight corridor, and its numerical Jacobian: the second,
//! independent path to the matrix of [`crate::linear`].
//!
//! What it does: exact beam distances to the two walls (eq. 15-16, generalised to each
//! sensor's own lateral position and beam angle), the real [`veer_assist::Assist::step`] for
//! the steering command, veer-sim's [`veer_sim::vehicle::derivatives`] for the vehicle, and
//! the exact corridor kinematics of eq. 17 and 19; then central differences of the four
//! corridor-state rates.
//!
//! Frames. Corridor (paper): `x` lateral offset, positive toward the right wall; `phi`
//! heading deviation, positive left. The walls are taken along world `+x`, the left wall at
//! world `y = +L`, the right at `y = -L`, so world `y = -x`, heading `psi = phi`.
//!
//! What it does not do:
//! - the speed equation: `u_x` is held at `u_x0` (its rate is dropped from `x''`, which is
//!   the operating-point assumption of eq. 20; braking acts only there, eq. 24), and the
//!   assist's force output is not used;
//! - the steering actuator: the wheel angle equals the assist's command;
//! - veer-sim's low-speed kinematic blend: the vehicle is evaluated with the blend moved
//!   below the operating speed, so the dynamic model of eq. 3-10 is what is differentiated.

use crate::error::AnalysisError;
use crate::setup::{MAX_SENSORS, Setup};
use nalgebra::Matrix4;
use veer_assist::{Assist, OperatorCommand, Reading, SensorMount};
use veer_sim::vehicle::{VehicleInput, VehicleParams, VehicleState, derivatives};

/// Distance, m, along the beam of sensor `mount` to the wall it faces, for a robot at
/// corridor offset `x_m` (positive right) and heading deviation `phi_rad` (positive left) in
/// a corridor of half-width `half_width_m`. `None` if the beam runs parallel to the walls.
///
/// The sensor sits at world `y_s = -x + l sin(phi) + y_b cos(phi)` (`l` = `offset_m`,
/// `y_b` = `lateral_m`); a beam at body angle `theta` points at world angle
/// `phi + theta`. With `s = sin(phi + theta)`: `d = (L - y_s)/s` for `s > 0` (left wall),
/// `(L + y_s)/(-s)` for `s < 0` (right wall). For `theta = ±pi/2` and `y_b = ±B` this is
/// eq. 16 and eq. 15. A sensor outside the corridor reads 0.
pub fn beam_distance_m(
    mount: &SensorMount,
    half_width_m: f64,
    x_m: f64,
    phi_rad: f64,
) -> Option<f64> {
    let (sp, cp) = phi_rad.sin_cos();
    let y_s = -x_m + mount.offset_m * sp + mount.lateral_m * cp;
    let s = (phi_rad + mount.beam_angle_rad).sin();
    if s.abs() < 1e-12 {
        return None;
    }
    let gap = if s > 0.0 {
        half_width_m - y_s
    } else {
        half_width_m + y_s
    };
    Some(gap.max(0.0) / s.abs())
}

/// The world-frame vehicle state for corridor state `z = (x, x', phi, phi')` at forward
/// speed `u_x0`: inverts eq. 17 exactly, `u_y = -(x' + u_x0 sin(phi)) / cos(phi)`, and
/// takes `omega = phi'` (eq. 19). World `x_m` is 0.
pub fn vehicle_state(z: &[f64; 4], speed_mps: f64) -> VehicleState {
    let (sp, cp) = z[2].sin_cos();
    VehicleState {
        x_m: 0.0,
        y_m: -z[0],
        heading_rad: z[2],
        ux_mps: speed_mps,
        uy_mps: -(z[1] + speed_mps * sp) / cp,
        yaw_rate_radps: z[3],
    }
}

/// The corridor state `(x, x', phi, phi')` of a world-frame state whose corridor runs along
/// world `+x` with its centre line on world `y = 0` (eq. 17 and 19, exact).
pub fn corridor_state(s: &VehicleState) -> [f64; 4] {
    let (sp, cp) = s.heading_rad.sin_cos();
    [
        -s.y_m,
        -(s.ux_mps * sp + s.uy_mps * cp),
        s.heading_rad,
        s.yaw_rate_radps,
    ]
}

/// The nonlinear closed loop of one [`Setup`].
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    assist: Assist<MAX_SENSORS>,
    sensors: Vec<SensorMount>,
    vehicle: VehicleParams,
    speed_mps: f64,
    half_width_m: f64,
}

impl ClosedLoop {
    /// Builds the loop.
    ///
    /// # Errors
    /// As [`Setup::validate`].
    pub fn new(setup: &Setup) -> Result<ClosedLoop, AnalysisError> {
        setup.validate()?;
        let assist = Assist::new(&setup.sensors, setup.settings)
            .map_err(|e| AnalysisError::input("sensors", format!("{e:?}")))?;
        let mut vehicle = setup.vehicle;
        let u = setup.speed_mps.abs();
        if vehicle.dynamic_above_mps >= u {
            vehicle.kinematic_below_mps = 0.25 * u;
            vehicle.dynamic_above_mps = 0.5 * u;
        }
        Ok(ClosedLoop {
            assist,
            sensors: setup.sensors.iter().map(|s| s.mount).collect(),
            vehicle,
            speed_mps: setup.speed_mps,
            half_width_m: setup.half_width_m,
        })
    }

    /// The readings each sensor gives at corridor pose `(x_m, phi_rad)`, in order.
    pub fn readings(&self, x_m: f64, phi_rad: f64) -> [Reading; MAX_SENSORS] {
        let mut r = [Reading::NoReturn; MAX_SENSORS];
        for (slot, m) in r.iter_mut().zip(&self.sensors) {
            *slot = match beam_distance_m(m, self.half_width_m, x_m, phi_rad) {
                Some(d) => Reading::Distance(d),
                None => Reading::NoReturn,
            };
        }
        r
    }

    /// The assist's steering command, rad (positive left), at corridor pose
    /// `(x_m, phi_rad)`, with zero operator steering and the operating speed.
    pub fn steer_rad(&self, x_m: f64, phi_rad: f64) -> f64 {
        let op = OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.0,
            stamp_s: 0.0,
        };
        let r = self.readings(x_m, phi_rad);
        // A copy with the safety memory as built: the law alone, one pure evaluation.
        let mut assist = self.assist;
        assist
            .step(0.0, &op, &r[..self.sensors.len()], self.speed_mps)
            .steer_rad
    }

    /// Rates `(x', x'', phi', phi'')` of corridor state `z` (units m/s, m/s^2, rad/s,
    /// rad/s^2), with `u_x` held at the operating speed.
    pub fn rates(&self, z: &[f64; 4]) -> [f64; 4] {
        let s = vehicle_state(z, self.speed_mps);
        let input = VehicleInput {
            wheel_angle_rad: self.steer_rad(z[0], z[2]),
            drive_force_n: 0.0,
        };
        let d = derivatives(&self.vehicle, &s, &input);
        let (sp, cp) = s.heading_rad.sin_cos();
        let om = s.yaw_rate_radps;
        // Time derivative of eq. 17 with u_x' = 0: the speed is held (eq. 20).
        let x_dot = -(s.ux_mps * sp + s.uy_mps * cp);
        let x_ddot = -(s.ux_mps * cp * om + d.uy_mps * cp - s.uy_mps * sp * om);
        [x_dot, x_ddot, om, d.yaw_rate_radps]
    }

    /// Central-difference Jacobian of [`ClosedLoop::rates`] at the operating point `z = 0`,
    /// steps `h_j = 1e-6` in each state's unit.
    pub fn jacobian(&self) -> Matrix4<f64> {
        const H: f64 = 1e-6;
        let mut j = Matrix4::zeros();
        for col in 0..4 {
            let mut zp = [0.0; 4];
            let mut zm = [0.0; 4];
            zp[col] = H;
            zm[col] = -H;
            let (fp, fm) = (self.rates(&zp), self.rates(&zm));
            for row in 0..4 {
                j[(row, col)] = (fp[row] - fm[row]) / (2.0 * H);
            }
        }
        j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_are_eq_15_16_for_perpendicular_beams() {
        let (l, b, big_l) = (0.1, 0.08, 0.35);
        let left = SensorMount::left(l, b);
        let right = SensorMount::right(l, b);
        for &(x, phi) in &[(0.0, 0.0), (0.03, 0.1), (-0.05, -0.2), (0.1, 0.3)] {
            let dr = (big_l - x) / f64::cos(phi) + l * f64::tan(phi) - b; // eq. 15
            let dl = (big_l + x) / f64::cos(phi) - l * f64::tan(phi) - b; // eq. 16
            let gr = beam_distance_m(&right, big_l, x, phi).unwrap();
            let gl = beam_distance_m(&left, big_l, x, phi).unwrap();
            assert!(
                (gr - dr).abs() < 1e-14 && (gl - dl).abs() < 1e-14,
                "{x} {phi}"
            );
        }
        // Forward-looking beam in a straight corridor: no wall.
        let fwd = left.with_beam_angle_rad(0.0);
        assert_eq!(beam_distance_m(&fwd, big_l, 0.0, 0.0), None);
    }

    #[test]
    fn state_maps_round_trip() {
        let z = [0.02, -0.01, 0.15, 0.3];
        let back = corridor_state(&vehicle_state(&z, 0.4));
        for k in 0..4 {
            assert!((back[k] - z[k]).abs() < 1e-15, "{k}");
        }
    }
}
