//! Bounds on the command the assist emits: the servo's travel, the assist's steering
//! authority, the operator's drive force and the brake.
use crate::real::Real;

/// Bounds on the command the assist emits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct Limits {
    /// Largest steering command either way, radians (default 0.61 rad = 35 deg, a hobby
    /// servo's usual travel; the paper gives none).
    pub steer_max_rad: Real,
    /// Largest correction the assist may add to the operator's steering either way,
    /// radians (default 1.22, twice `steer_max_rad`: full authority, as in the paper, whose
    /// eq. 11 caps only the sum; the assist can turn the robot away against a full stick,
    /// where a cap at `steer_max_rad` could at most hold it straight).
    pub correction_max_rad: Real,
    /// Largest operator drive force either way, newtons (default 0.6 N: just above the
    /// 0.54 N of eq. 31 at a 5 V stick).
    pub drive_force_max_n: Real,
    /// Largest braking force the assist applies, newtons: the cap on the summed braking of
    /// eq. 12 and the force of every fail-safe stop (default 3.0 N: 2.26 m/s^2 on the
    /// 1.33 kg robot of Table 1, so a stop from 0.5 m/s takes 0.22 s; within the rear tyres'
    /// grip, 0.6 of the 7.3 N static rear axle load. The paper's operator pushes with at most
    /// 0.54 N; the motor is assumed able to brake harder than that).
    pub brake_force_max_n: Real,
}

impl Limits {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Limits = Limits {
        steer_max_rad: 0.61,
        correction_max_rad: 1.22,
        drive_force_max_n: 0.6,
        brake_force_max_n: 3.0,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}
