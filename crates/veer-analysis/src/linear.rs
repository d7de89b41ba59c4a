//! The analytic linear model of the assisted robot in a straight corridor: the 4x4 matrix
//! `A` of `z' = A z`, `z = (x, x', phi, phi')`, derived again from eq. 15-23 (the derivation
//! is written out in `docs/stability.md`).
//!
//! What it does: linearises each sensor's distance (eq. 15-16, generalised to any mount
//! position and beam angle) and shaping law at the operating point (centred, straight,
//! `u_x = u_x0`, `u_y = omega = 0`, `delta_d = 0`), sums them into the steering gains of
//! eq. 11, and closes the loop through the linear single-track model of eq. 22-23 and the
//! corridor kinematics of eq. 17 and 19.
//!
//! What it does not do: steering actuator dynamics (the wheel angle is taken to equal the
//! command), the `u_x` equation (eq. 21/24: at first order braking changes only the speed,
//! which does not feed back into the four lateral states), or saturation beyond the operating
//! point (if the correction is saturated there, the gains are zero, as in the assist).
//!
//! Result (perpendicular beams: `k_x = sum_i p_i`, `k_phi = -sum_i p_i l_i`, sums over
//! every sensor, both sides; general beams in [`SensorLine`]):
//! ```text
//! delta = k_x x + k_phi phi
//! x''   = -(c_f k_x / m) x - (C_s / (m u0)) x' - ((C_s + c_f k_phi) / m) phi + (C_d / (m u0)) phi'
//! phi'' =  (a c_f k_x / I) x + (C_d / (I u0)) x' + ((C_d + a c_f k_phi) / I) phi - (C_q / (I u0)) phi'
//! C_s = c_f + c_r,  C_d = a c_f - b c_r,  C_q = a^2 c_f + b^2 c_r
//! ```

use crate::corridor::beam_distance_m;
use crate::setup::Setup;
use nalgebra::Matrix4;
use veer_assist::{SensorConfig, Side};

/// Names of the four states, in matrix order: lateral offset `x` (m, positive toward the
/// right wall), its rate `x'` (m/s), heading deviation `phi` (rad, positive left), its rate
/// `phi'` (rad/s).
pub const STATE_NAMES: [&str; 4] = ["x", "x_dot", "phi", "phi_dot"];

/// Where a sensor's operating distance falls relative to its valid window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OperatingRange {
    /// Inside `[range_min_m, range_max_m]`: the law's slope acts.
    InRange,
    /// Nearer than `range_min_m`: the assist clamps the distance to the minimum, so the
    /// reading does not change with small motions and `p = 0`.
    BelowMin,
    /// Beyond `range_max_m` (or the beam never meets a wall): no return, `p = 0`.
    BeyondMax,
}

impl OperatingRange {
    /// Lower-case name for reports: `in_range`, `below_min`, `beyond_max`.
    pub fn name(self) -> &'static str {
        match self {
            OperatingRange::InRange => "in_range",
            OperatingRange::BelowMin => "below_min",
            OperatingRange::BeyondMax => "beyond_max",
        }
    }
}

/// One sensor linearised at the operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorLine {
    /// The sensor's side (sign of its steering in eq. 11: right `+`, left `-`).
    pub side: Side,
    /// `l_i`, m, forward of the centre of gravity.
    pub offset_m: f64,
    /// Lateral mount position, m, left positive.
    pub lateral_m: f64,
    /// Operating distance `d0` along the beam, m (`L - B` for a perpendicular beam on the
    /// body edge); `None` if the beam is parallel to the walls.
    pub distance_m: Option<f64>,
    /// Where `d0` falls in the sensor's window.
    pub range: OperatingRange,
    /// `p_i = -dg/dd` at `d0`, rad/m (eq. 13; for eq. 28 the linearised slope), 0 outside
    /// the window.
    pub p_rad_per_m: f64,
    /// `dd/dx` at the operating point, m/m: `1/sin(theta)` (`+1` left, `-1` right for
    /// perpendicular beams).
    pub dd_dx: f64,
    /// `dd/dphi` at the operating point, m/rad: `-(l_i + d0 cos(theta))/sin(theta)`
    /// (`-l_i` left, `+l_i` right for perpendicular beams).
    pub dd_dphi: f64,
    /// This sensor's signed steering contribution at the operating point, rad.
    pub steer_rad: f64,
}

/// Linearises one sensor at the operating point of `setup`.
///
/// Beam angle `theta` (body frame, counter-clockwise from forward) with `sin(theta) > 0`
/// meets the left wall, `< 0` the right wall (see [`crate::corridor::beam_distance_m`]).
pub fn sensor_line(config: &SensorConfig, half_width_m: f64) -> SensorLine {
    let m = &config.mount;
    let d0 = beam_distance_m(m, half_width_m, 0.0, 0.0);
    let (s, c) = m.beam_angle_rad.sin_cos();
    let (range, p, dd_dx, dd_dphi, g) = match d0 {
        None => (OperatingRange::BeyondMax, 0.0, 0.0, 0.0, 0.0),
        Some(d) => {
            let dd_dx = 1.0 / s;
            let dd_dphi = -(m.offset_m + d * c) / s;
            if d > m.range_max_m {
                (OperatingRange::BeyondMax, 0.0, dd_dx, dd_dphi, 0.0)
            } else if d < m.range_min_m {
                let g = config.steer.value(m.range_min_m, m.range_max_m);
                (OperatingRange::BelowMin, 0.0, dd_dx, dd_dphi, g)
            } else {
                let p = -config.steer.slope(d, m.range_max_m);
                let g = config.steer.value(d, m.range_max_m);
                (OperatingRange::InRange, p, dd_dx, dd_dphi, g)
            }
        }
    };
    SensorLine {
        side: m.side,
        offset_m: m.offset_m,
        lateral_m: m.lateral_m,
        distance_m: d0,
        range,
        p_rad_per_m: p,
        dd_dx,
        dd_dphi,
        steer_rad: m.side.steer_sign() * g,
    }
}

/// The linearised steering law `delta = k_x x + k_phi phi` and its pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct SteeringGains {
    /// Each sensor, in configuration order.
    pub sensors: Vec<SensorLine>,
    /// `d delta / d x`, rad/m: `sum_i -s_i p_i dd_i/dx` (`s_i` = +1 right, -1 left).
    pub k_x_rad_per_m: f64,
    /// `d delta / d phi`, rad/rad: `sum_i -s_i p_i dd_i/dphi`.
    pub k_phi: f64,
    /// Steering command at the operating point, rad, after the assist's limits. Zero for a
    /// mirror-symmetric layout; otherwise the operating point is not an equilibrium and the
    /// linear model describes the start of the motion only.
    pub equilibrium_steer_rad: f64,
    /// Whether the correction or steering limit is active at the operating point (the
    /// gains are then zero, as the clamped command does not move).
    pub saturated: bool,
}

/// Linearises every sensor of `setup` and sums the steering gains.
pub fn steering_gains(setup: &Setup) -> SteeringGains {
    let sensors: Vec<SensorLine> = setup
        .sensors
        .iter()
        .map(|c| sensor_line(c, setup.half_width_m))
        .collect();
    let mut kx = 0.0;
    let mut kphi = 0.0;
    let mut steer = 0.0;
    for s in &sensors {
        let sign = s.side.steer_sign();
        kx -= sign * s.p_rad_per_m * s.dd_dx;
        kphi -= sign * s.p_rad_per_m * s.dd_dphi;
        steer += s.steer_rad;
    }
    let lim = &setup.settings.limits;
    // As in Assist::step: cap the correction, gate it in reverse, then limit the command
    // (operator steering is 0).
    let saturated = steer.abs() > lim.correction_max_rad;
    let share = setup.settings.correction_share(setup.speed_mps);
    let steer = steer.clamp(-lim.correction_max_rad, lim.correction_max_rad) * share;
    let saturated = saturated || steer.abs() > lim.steer_max_rad;
    let steer = steer.clamp(-lim.steer_max_rad, lim.steer_max_rad);
    if saturated {
        kx = 0.0;
        kphi = 0.0;
    } else {
        kx *= share;
        kphi *= share;
    }
    SteeringGains {
        sensors,
        k_x_rad_per_m: kx,
        k_phi: kphi,
        equilibrium_steer_rad: steer,
        saturated,
    }
}

/// The closed-loop matrix `A` for steering gains `k_x` (rad/m) and `k_phi` (rad/rad) at
/// speed `u0_mps`, rows and columns in the order of [`STATE_NAMES`].
///
/// Forward or reverse: the simulator measures slip angles against the wheel's direction of
/// travel (`gamma_f = atan((u_y + a omega) / |u_x|) - sign(u_x) delta`), so in reverse the
/// damping terms divide by `|u0|` and the terms in `phi` and in the steering angle change
/// sign with `s = sign(u0)`. For `u0 > 0` this is the forward model of docs/stability.md.
pub fn closed_loop_matrix(
    vehicle: &veer_sim::vehicle::VehicleParams,
    u0_mps: f64,
    k_x_rad_per_m: f64,
    k_phi: f64,
) -> Matrix4<f64> {
    let (m, i) = (vehicle.mass_kg, vehicle.yaw_inertia_kgm2);
    let (a, b) = (vehicle.a_m, vehicle.b_m);
    let (cf, cr) = (vehicle.cf_n_per_rad, vehicle.cr_n_per_rad);
    let u = u0_mps.abs();
    let sg = if u0_mps < 0.0 { -1.0 } else { 1.0 };
    let cs = cf + cr;
    let cd = a * cf - b * cr;
    let cq = a * a * cf + b * b * cr;
    let (kx, kp) = (k_x_rad_per_m, k_phi);
    #[rustfmt::skip]
    let m4 = Matrix4::new(
        0.0,                   1.0,            0.0,                         0.0,
        -sg * cf * kx / m,     -cs / (m * u),  -sg * (cs + cf * kp) / m,    cd / (m * u),
        0.0,                   0.0,            0.0,                         1.0,
        sg * a * cf * kx / i,  cd / (i * u),   sg * (cd + a * cf * kp) / i, -cq / (i * u),
    );
    m4
}

/// The analytic `A` of `setup`, with the gains it used.
pub fn analytic_matrix(setup: &Setup) -> (Matrix4<f64>, SteeringGains) {
    let g = steering_gains(setup);
    let a = closed_loop_matrix(&setup.vehicle, setup.speed_mps, g.k_x_rad_per_m, g.k_phi);
    (a, g)
}

/// The `phi` row of `A` read as the paper's reduced eq. 27, `phi'' + c1 phi' + c2 phi =
/// c3 x`, and the term that form drops.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Reduced {
    /// `c1 = (a^2 c_f + b^2 c_r) / (I u0)`, 1/s.
    pub c1_per_s: f64,
    /// `c2 = -(C_d + a c_f k_phi) / I`, 1/s^2 (`= a c_f sum p_i l_i / I - C_d / I` for
    /// perpendicular beams).
    pub c2_per_s2: f64,
    /// `c3 = a c_f k_x / I`, rad/(m s^2).
    pub c3_rad_per_m_s2: f64,
    /// The `x'` coefficient eq. 27 leaves out, `C_d / (I u0)`, rad/(m s).
    pub dropped_xdot_coeff: f64,
    /// `C_d = a c_f - b c_r`, N m/rad. Eq. 27 is the exact `phi` row only when it is 0.
    pub cd_nm_per_rad: f64,
    /// Whether eq. 27 is the exact `phi` row (`|C_d|` below 1e-12 of `a c_f + b c_r`).
    pub exact: bool,
}

impl Reduced {
    /// Reads eq. 27 off the `phi` row of `a` for `vehicle`.
    pub fn from_matrix(a: &Matrix4<f64>, vehicle: &veer_sim::vehicle::VehicleParams) -> Reduced {
        let cd = vehicle.a_m * vehicle.cf_n_per_rad - vehicle.b_m * vehicle.cr_n_per_rad;
        let scale = vehicle.a_m * vehicle.cf_n_per_rad + vehicle.b_m * vehicle.cr_n_per_rad;
        Reduced {
            c1_per_s: -a[(3, 3)],
            c2_per_s2: -a[(3, 2)],
            c3_rad_per_m_s2: a[(3, 0)],
            dropped_xdot_coeff: a[(3, 1)],
            cd_nm_per_rad: cd,
            exact: cd.abs() <= 1e-12 * scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use veer_assist::{SensorMount, Shaping, preset};

    #[test]
    fn perpendicular_gains_are_sum_p_and_minus_sum_p_l() {
        // Linear laws p = 2 rad/m (front, l = 0.1) and 1 rad/m (rear, l = 0.02), q large.
        let setup = Setup {
            sensors: preset::default_layout(
                (Shaping::Linear { p: 2.0, q: 5.0 }, Shaping::Off),
                (Shaping::Linear { p: 1.0, q: 5.0 }, Shaping::Off),
            )
            .to_vec(),
            ..Setup::from_preset(&preset::PAPER_TABLE1, 0.3, 0.35)
        };
        let g = steering_gains(&setup);
        // Both sides: 2 (2 + 1) = 6 rad/m; -2 (2 * 0.1 + 1 * 0.02) = -0.44.
        assert!((g.k_x_rad_per_m - 6.0).abs() < 1e-12, "{}", g.k_x_rad_per_m);
        assert!((g.k_phi + 0.44).abs() < 1e-12, "{}", g.k_phi);
        assert!(g.equilibrium_steer_rad.abs() < 1e-12);
        for s in &g.sensors {
            assert!((s.distance_m.unwrap() - 0.27).abs() < 1e-12);
        }
    }

    #[test]
    fn outside_the_window_p_is_zero() {
        let law = Shaping::Root { gain: 0.01, n: 3 };
        let near = SensorConfig {
            mount: SensorMount::left(0.1, 0.08),
            steer: law,
            brake: Shaping::Off,
        };
        // L = 0.15: d0 = 0.07 < 0.10, clamped.
        let s = sensor_line(&near, 0.15);
        assert_eq!(s.range, OperatingRange::BelowMin);
        assert_eq!(s.p_rad_per_m, 0.0);
        assert!(s.steer_rad < 0.0);
        // L = 1.0: d0 = 0.92 > 0.80, no return.
        let s = sensor_line(&near, 1.0);
        assert_eq!(s.range, OperatingRange::BeyondMax);
        assert_eq!((s.p_rad_per_m, s.steer_rad), (0.0, 0.0));
        // Inside: p = (gain / 3) d^(-4/3) at d = 0.27.
        let s = sensor_line(&near, 0.35);
        let expected = 0.01 / 3.0 * 0.27f64.powf(-4.0 / 3.0);
        assert!((s.p_rad_per_m - expected).abs() < 1e-12);
    }

    #[test]
    fn reduced_form_is_exact_only_for_balanced_axles() {
        let mut v = veer_sim::vehicle::VehicleParams::default();
        let a = closed_loop_matrix(&v, 0.3, 1.0, -0.1);
        let r = Reduced::from_matrix(&a, &v);
        assert!(!r.exact && r.dropped_xdot_coeff > 0.0);
        v.b_m = v.a_m;
        let a = closed_loop_matrix(&v, 0.3, 1.0, -0.1);
        let r = Reduced::from_matrix(&a, &v);
        assert!(r.exact && r.dropped_xdot_coeff == 0.0);
        // c2 = a c_f sum p l / I, c3 = a c_f sum p / I with k_phi = -0.1, k_x = 1.
        assert!((r.c2_per_s2 - 0.09 * 15.0 * 0.1 / 0.02).abs() < 1e-12);
        assert!((r.c3_rad_per_m_s2 - 0.09 * 15.0 / 0.02).abs() < 1e-12);
    }
}
