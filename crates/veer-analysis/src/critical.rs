//! The critical speed: the lowest speed above which the linear closed loop has a growing
//! mode.
//!
//! Method: the steering gains do not depend on speed (the operating distances are
//! `L - B`), so `A(u)` is rebuilt cheaply; the largest real part is scanned on a coarse
//! grid and the first stable-to-growing change is bisected to 1e-9 m/s. "Growing" is
//! [`crate::modes::is_growing`] (real part above `+1e-9` 1/s), so the two marginal zero
//! eigenvalues of the loop without assist do not count. Only the first crossing is found:
//! a loop that is stable again in a window above it is not reported.

use crate::linear::{closed_loop_matrix, steering_gains};
use crate::modes::{eigenvalues, is_growing, max_real};
use crate::setup::Setup;
use serde::Serialize;

/// Lowest speed scanned, m/s.
pub const SCAN_FROM_MPS: f64 = 0.05;
/// Highest speed scanned, m/s.
pub const SCAN_TO_MPS: f64 = 6.0;
/// Coarse scan step, m/s.
pub const SCAN_STEP_MPS: f64 = 0.01;

/// The outcome of a critical-speed search over `[from, to]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CriticalSpeed {
    /// No growing mode anywhere in the range.
    NoneUpTo {
        /// Top of the range, m/s.
        to_mps: f64,
    },
    /// The loop grows already at the bottom of the range.
    GrowingFrom {
        /// Bottom of the range, m/s.
        from_mps: f64,
    },
    /// No growing mode below `speed_mps`, a growing one just above.
    Crossing {
        /// The critical speed, m/s.
        speed_mps: f64,
    },
}

impl CriticalSpeed {
    /// The critical speed, m/s, if a crossing was found.
    pub fn speed_mps(&self) -> Option<f64> {
        match *self {
            CriticalSpeed::Crossing { speed_mps } => Some(speed_mps),
            _ => None,
        }
    }
}

/// Largest real part, 1/s, of the linear loop of `setup` at speed `u_mps` (the setup's own
/// speed is ignored).
pub fn max_real_at(setup: &Setup, u_mps: f64) -> f64 {
    let g = steering_gains(setup);
    max_real(&eigenvalues(&closed_loop_matrix(
        &setup.vehicle,
        u_mps,
        g.k_x_rad_per_m,
        g.k_phi,
    )))
}

/// The first speed magnitude in `[from_mps, to_mps]`, in the direction of the setup's own
/// speed, where the loop of `setup` starts to grow, by a scan with step `step_mps` and
/// bisection.
pub fn critical_speed_in(
    setup: &Setup,
    from_mps: f64,
    to_mps: f64,
    step_mps: f64,
) -> CriticalSpeed {
    let g = steering_gains(setup);
    // Speeds are magnitudes, in the direction of the setup's own speed (reverse if < 0).
    let direction = if setup.speed_mps < 0.0 { -1.0 } else { 1.0 };
    let growing = |u: f64| {
        is_growing(&eigenvalues(&closed_loop_matrix(
            &setup.vehicle,
            direction * u,
            g.k_x_rad_per_m,
            g.k_phi,
        )))
    };
    if growing(from_mps) {
        return CriticalSpeed::GrowingFrom { from_mps };
    }
    let n = ((to_mps - from_mps) / step_mps).ceil().max(1.0) as usize;
    let mut lo = from_mps;
    for k in 1..=n {
        let hi = (from_mps + k as f64 * step_mps).min(to_mps);
        if growing(hi) {
            let mut hi = hi;
            while hi - lo > 1e-9 {
                let mid = 0.5 * (lo + hi);
                if growing(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return CriticalSpeed::Crossing {
                speed_mps: 0.5 * (lo + hi),
            };
        }
        lo = hi;
    }
    CriticalSpeed::NoneUpTo { to_mps }
}

/// [`critical_speed_in`] over the default range 0.05-6 m/s, step 0.01 m/s, in the
/// direction of the setup's speed: for a reverse setup the speeds are negative (0.05 to 6
/// m/s backward) and a crossing is reported as a negative speed.
pub fn critical_speed(setup: &Setup) -> CriticalSpeed {
    if setup.speed_mps >= 0.0 {
        return critical_speed_in(setup, SCAN_FROM_MPS, SCAN_TO_MPS, SCAN_STEP_MPS);
    }
    // critical_speed_in scans speed magnitudes in the setup's direction.
    match critical_speed_in(setup, SCAN_FROM_MPS, SCAN_TO_MPS, SCAN_STEP_MPS) {
        CriticalSpeed::Crossing { speed_mps } => CriticalSpeed::Crossing {
            speed_mps: -speed_mps,
        },
        CriticalSpeed::NoneUpTo { to_mps } => CriticalSpeed::NoneUpTo { to_mps: -to_mps },
        CriticalSpeed::GrowingFrom { from_mps } => CriticalSpeed::GrowingFrom {
            from_mps: -from_mps,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use veer_assist::preset;

    #[test]
    fn open_loop_matches_veer_sim_critical_speed() {
        let setup = Setup::from_preset(&preset::PAPER_TABLE1, 0.3, 0.35).with_steer_scale(0.0);
        let found = critical_speed(&setup).speed_mps().unwrap();
        let expected = setup.vehicle.critical_speed_mps().unwrap();
        // At the crossing the open loop has a triple zero eigenvalue (two structural zeros
        // and the one that changes sign), which the eigen solver resolves to about eps^(1/3)
        // of |A|: so the crossing is found to ~1e-5 relative, not to the bisection's 1e-9.
        assert!(
            (found - expected).abs() < 1e-5 * expected,
            "{found} vs {expected}"
        );
    }

    #[test]
    fn understeering_open_loop_has_none() {
        let mut setup = Setup::from_preset(&preset::PAPER_TABLE1, 0.3, 0.35).with_steer_scale(0.0);
        setup.vehicle.cr_n_per_rad = 30.0;
        assert_eq!(
            critical_speed(&setup),
            CriticalSpeed::NoneUpTo { to_mps: 6.0 }
        );
    }
}
