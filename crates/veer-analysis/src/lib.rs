//! veer-analysis: linear stability of the assisted robot driving down a straight corridor.
//!
//! The paper's eq. 25-26 do not follow from its eq. 15-23; this crate derives the coupled
//! four-state model again (`docs/stability.md`) and checks it, on every call, against a
//! numerical Jacobian of the nonlinear closed loop built from the real assist and the
//! simulator's vehicle model.
//!
//! - [`linear`]: the analytic matrix `A` for any sensor layout and shaping law;
//! - [`corridor`]: the nonlinear loop (exact wall distances, [`veer_assist::Assist::step`],
//!   [`veer_sim::vehicle::derivatives`]) and its central-difference Jacobian;
//! - [`modes`]: eigenvalues, damping, time constants, verdict, settling time;
//! - [`critical`]: the critical speed;
//! - [`sweep`]: grids over speed and steering gain or sensor offset, with the stability
//!   boundary found by root finding;
//! - [`analyse`]: all of it for one [`Setup`], as a serialisable [`Report`].
//!
//! Frames (paper eq. 15-19): `x` lateral offset from the centre line, positive toward the
//! right wall, m; `phi` heading deviation, positive left, rad. Body: `u_x` forward, `u_y`
//! left, yaw rate counter-clockwise, wheel angle positive left.
//!
//! What it leaves out: the steering actuator (the wheel angle equals the command), the speed
//! equation (braking only changes `u_x`, eq. 24, which does not feed back at first order),
//! curved corridors and obstacles, sensor noise and sampling. Nothing here prints.
//!
//! # Example
//! ```
//! use veer_analysis::{Setup, analyse};
//! let setup = Setup::from_preset(&veer_assist::preset::PAPER_TABLE1, 0.3, 0.35);
//! let r = analyse(&setup).unwrap();
//! assert!(r.jacobian_max_abs_diff < 1e-6);
//! assert_eq!(r.eigenvalues.len(), 4);
//! ```

pub mod corridor;
pub mod critical;
pub mod error;
pub mod linear;
pub mod modes;
pub mod setup;
pub mod sweep;

pub use critical::CriticalSpeed;
pub use error::AnalysisError;
pub use setup::Setup;

use linear::{Reduced, STATE_NAMES};
use modes::{Eigenvalue, Mode};
use nalgebra::Matrix4;
use serde::Serialize;

/// One sensor in [`Params`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorParams {
    /// `left` or `right`.
    pub side: &'static str,
    /// `l_i`, m, forward of the centre of gravity.
    pub offset_m: f64,
    /// Lateral mount position, m, left positive.
    pub lateral_m: f64,
    /// Operating distance `d0` along the beam, m (`null` if the beam misses the walls).
    pub distance_m: Option<f64>,
    /// `in_range`, `below_min` (clamped, `p = 0`) or `beyond_max` (no return, `p = 0`).
    pub range: &'static str,
    /// Linearised gain `p_i = -dg/dd` at `d0`, rad/m.
    pub p_rad_per_m: f64,
}

/// The parameters the linear model used.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[allow(non_snake_case)] // the JSON keys scripts read
pub struct Params {
    /// Mass, kg.
    pub m_kg: f64,
    /// Yaw inertia, kg m^2.
    pub I_kgm2: f64,
    /// CG to front axle, m.
    pub a_m: f64,
    /// CG to rear axle, m.
    pub b_m: f64,
    /// Front cornering stiffness, N/rad.
    pub cf_n_per_rad: f64,
    /// Rear cornering stiffness, N/rad.
    pub cr_n_per_rad: f64,
    /// Body half-width `B`, m (largest `|lateral_m|` of the sensors).
    pub B_m: f64,
    /// The sensors, in configuration order.
    pub sensors: Vec<SensorParams>,
    /// Linearised steering gain `d delta/dx`, rad/m (`sum p_i` for perpendicular beams).
    pub k_x_rad_per_m: f64,
    /// Linearised steering gain `d delta/dphi`, rad/rad (`-sum p_i l_i`).
    pub k_phi: f64,
}

/// Everything the analysis of one [`Setup`] finds. Field names are the JSON keys.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Operating speed `u_x0`, m/s.
    pub speed_mps: f64,
    /// Corridor half-width `L`, m.
    pub half_width_m: f64,
    /// State names in matrix order: `x` (m, + right), `x_dot`, `phi` (rad, + left), `phi_dot`.
    pub state: [&'static str; 4],
    /// Analytic `A`, rows in `state` order.
    #[serde(rename = "A")]
    pub a: [[f64; 4]; 4],
    /// Central-difference Jacobian of the nonlinear loop, rows in `state` order.
    #[serde(rename = "A_numeric")]
    pub a_numeric: [[f64; 4]; 4],
    /// Largest `|A - A_numeric|` entry.
    pub jacobian_max_abs_diff: f64,
    /// Eigenvalues of `A`, 1/s, largest real part first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// The same as modes.
    pub modes: Vec<Mode>,
    /// Largest real part, 1/s.
    pub max_real: f64,
    /// Every real part below `-1e-9` 1/s.
    pub stable: bool,
    /// `stable`, `marginal` (largest real part within 1e-9 1/s of zero) or `unstable`
    /// ([`modes::verdict`]).
    pub verdict: &'static str,
    /// 2 % settling time of the slowest mode, `ln(50)/|max_real|`, s; `null` unless stable.
    pub settling_time_s: Option<f64>,
    /// Critical speed, m/s, in the scan 0.05-6 m/s; `null` if none was found (see
    /// `critical_speed_kind`).
    pub critical_speed_mps: Option<f64>,
    /// `crossing`, `none_up_to` (no growing mode up to 6 m/s) or `growing_from` (already
    /// growing at 0.05 m/s).
    pub critical_speed_kind: &'static str,
    /// The paper's eq. 27 read off the `phi` row.
    pub reduced: Reduced,
    /// Steering command at the operating point, rad (0 for symmetric layouts).
    pub equilibrium_steer_rad: f64,
    /// Warnings: eq. 27 not exact, operating point not an equilibrium, saturated steering.
    pub warnings: Vec<String>,
    /// The parameters used.
    pub params: Params,
}

fn rows(m: &Matrix4<f64>) -> [[f64; 4]; 4] {
    let mut r = [[0.0; 4]; 4];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    r
}

/// The linear analysis of `setup`: analytic and numerical `A`, modes, verdict, settling
/// time, critical speed, eq. 27.
///
/// # Errors
/// [`AnalysisError::Input`] if the setup is invalid ([`Setup::validate`]).
pub fn analyse(setup: &Setup) -> Result<Report, AnalysisError> {
    let lp = corridor::ClosedLoop::new(setup)?;
    let (a, gains) = linear::analytic_matrix(setup);
    let a_num = lp.jacobian();
    let diff = (a - a_num).abs().max();
    let eigs = modes::eigenvalues(&a);
    let max_real = modes::max_real(&eigs);
    let crit = critical::critical_speed(setup);
    let reduced = Reduced::from_matrix(&a, &setup.vehicle);
    let mut warnings = Vec::new();
    if !reduced.exact {
        warnings.push(format!(
            "a c_f - b c_r = {:.4} N m/rad != 0: eq. 27 drops the x' term ({:.4} rad/(m s)) and is not the exact phi row",
            reduced.cd_nm_per_rad, reduced.dropped_xdot_coeff
        ));
    }
    if gains.equilibrium_steer_rad.abs() > 1e-12 {
        warnings.push(format!(
            "steering at the operating point is {:.3e} rad, not 0 (asymmetric layout): the centred, straight operating point is not an equilibrium",
            gains.equilibrium_steer_rad
        ));
    }
    let share = setup.settings.correction_share(setup.speed_mps);
    if share < 1.0 {
        warnings.push(format!(
            "reversing at {} m/s: the assist gates its steering corrections to {:.0} % \
             (reverse_gate_mps = {} m/s), because kept or mirrored they make this loop grow; \
             without them x and phi are not corrected (zero eigenvalues), braking still acts",
            setup.speed_mps,
            100.0 * share,
            setup.settings.reverse_gate_mps
        ));
    }
    if gains.saturated {
        warnings.push("steering correction saturated at the operating point: gains are 0".into());
    }
    let v = &setup.vehicle;
    let params = Params {
        m_kg: v.mass_kg,
        I_kgm2: v.yaw_inertia_kgm2,
        a_m: v.a_m,
        b_m: v.b_m,
        cf_n_per_rad: v.cf_n_per_rad,
        cr_n_per_rad: v.cr_n_per_rad,
        B_m: setup.body_half_width_m(),
        sensors: gains
            .sensors
            .iter()
            .map(|s| SensorParams {
                side: s.side.name(),
                offset_m: s.offset_m,
                lateral_m: s.lateral_m,
                distance_m: s.distance_m,
                range: s.range.name(),
                p_rad_per_m: s.p_rad_per_m,
            })
            .collect(),
        k_x_rad_per_m: gains.k_x_rad_per_m,
        k_phi: gains.k_phi,
    };
    Ok(Report {
        speed_mps: setup.speed_mps,
        half_width_m: setup.half_width_m,
        state: STATE_NAMES,
        a: rows(&a),
        a_numeric: rows(&a_num),
        jacobian_max_abs_diff: diff,
        modes: eigs.iter().copied().map(Mode::of).collect(),
        max_real,
        stable: modes::is_stable(&eigs),
        verdict: modes::verdict(&eigs),
        settling_time_s: modes::settling_time_2pct_s(&eigs),
        eigenvalues: eigs,
        critical_speed_mps: crit.speed_mps(),
        critical_speed_kind: match crit {
            CriticalSpeed::Crossing { .. } => "crossing",
            CriticalSpeed::NoneUpTo { .. } => "none_up_to",
            CriticalSpeed::GrowingFrom { .. } => "growing_from",
        },
        reduced,
        equilibrium_steer_rad: gains.equilibrium_steer_rad,
        warnings,
        params,
    })
}
