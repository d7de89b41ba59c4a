//! What every law is: a [`Decide`] that turns the step's [`Scene`] and the operator's
//! [`Request`] into a [`Decision`], the correction and braking before the authority cap
//! and the limits.
use crate::real::Real;

use crate::law::path::PathCheck;
use crate::perception::Perception;
use crate::perception::scene::Scene;
use crate::status::{Active, Contribution};

/// What a law is asked to correct this step: the operator's command within the limits,
/// the speed, and the limits in force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Request {
    /// The operator's steering through the watchdog, within the servo's travel, rad.
    pub steer_op_rad: Real,
    /// The operator's force through the watchdog, within the drive limit (and the degraded
    /// mode's), N.
    pub force_op_n: Real,
    /// Forward speed (the odometry check's estimate), finite, m/s.
    pub speed_mps: Real,
    /// The servo's travel either way, rad.
    pub steer_max_rad: Real,
    /// The operator's largest force, N.
    pub drive_max_n: Real,
    /// The brake limit, N.
    pub brake_max_n: Real,
    /// Deceleration the brake limit gives, m/s^2.
    pub decel_mps2: Real,
}

/// A law's outcome, before the authority cap, the reverse gate and the limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Decision {
    /// Correction added to the operator's steering, rad, left positive.
    pub correction_rad: Real,
    /// Braking, N, `>= 0` (its first part cancels the operator's push).
    pub brake_n: Real,
    /// veer's law's view of the path (`None` for the other laws).
    pub path: Option<PathCheck>,
    /// The flags the law explains itself with ([`Active::PATH_STEER`],
    /// [`Active::PATH_BRAKE`]).
    pub active: Active,
}

/// A point-based law's outcome: the steering to command, the braking, and the sensor both
/// are put down to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Verdict {
    /// Steering to command, rad.
    pub steer_rad: Real,
    /// Braking, N (the first part cancels the operator's push).
    pub brake_n: Real,
    /// The sensor whose reading decided it, if one did.
    pub responsible: Option<usize>,
}

impl Verdict {
    /// The decision: the correction is the steering less the operator's; the correction
    /// and the braking are put down to the responsible sensor in `shares` (the others'
    /// shares are zero).
    pub(crate) fn decision(
        self,
        request: &Request,
        path: Option<PathCheck>,
        shares: &mut [Contribution],
    ) -> Decision {
        let correction = self.steer_rad - request.steer_op_rad;
        let brake = self.brake_n;
        for c in shares.iter_mut() {
            c.steer_rad = 0.0;
            c.brake_n = 0.0;
        }
        if let Some(c) = self.responsible.and_then(|i| shares.get_mut(i)) {
            c.steer_rad = correction;
            c.brake_n = brake;
        }
        let mut active = Active::empty();
        active.set(Active::PATH_STEER, correction.abs() > 1e-12);
        active.set(Active::PATH_BRAKE, brake > 0.0);
        Decision {
            correction_rad: correction,
            brake_n: brake,
            path,
            active,
        }
    }
}

/// A law: the paper's, veer's own, or a baseline.
pub(crate) trait Decide {
    /// Whether the law reads the beams and points (all but the paper's law, which shapes
    /// each sensor's distance on its own).
    fn reads_points(&self) -> bool {
        true
    }
    /// What the law needs perceived: `None` for no points (the scene then holds only the
    /// beams).
    fn perception(&self) -> Option<Perception> {
        None
    }
    /// The time constant of the low pass on each beam's range rate, s, for a law that reads
    /// it (`None`: the rates are not updated and read 0).
    fn range_rate_filter_s(&self) -> Option<Real> {
        None
    }
    /// The law's decision on `scene` for `request`. `shares` holds each sensor's
    /// contribution with its distance and status filled in; the law fills in its steering
    /// and braking share.
    fn decide(&self, scene: &Scene<'_>, request: &Request, shares: &mut [Contribution])
    -> Decision;
}
