//! The paper's law (eq. 11-12): each sensor's steering `g` and braking `h`, shaped by its
//! distance ([`Shaping`], eq. 13-14 or 28-29), signed by its side and summed.
use crate::real::Real;

use crate::law::decide::{Decide, Decision, Request};
use crate::law::shaping::{RootPlan, Shaping, inv_root};
use crate::mount::SensorMount;
use crate::perception::scene::Scene;
use crate::status::{Active, Contribution};

/// One sensor as the assist sees it: where it is and how its distance is shaped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// Pose and valid range.
    pub mount: SensorMount,
    /// `g` of eq. 11: steering away from this sensor's side, radians.
    pub steer: Shaping,
    /// `h` of eq. 12: braking force, newtons.
    pub brake: Shaping,
}

/// One sensor ready for the paper's law: its configuration and the roots worked out once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Prepared {
    pub config: SensorConfig,
    /// `d_max^(-1/n)` of the steering and braking laws, for the continuous root law.
    steer_inv_root_max: Real,
    brake_inv_root_max: Real,
    /// The root both laws share (same degree), so one root serves both.
    shared_root: Option<RootPlan>,
    /// Sine and cosine of the beam angle (the mount is fixed): the beam's direction in the
    /// body frame, for perception.
    pub sin_beam: Real,
    pub cos_beam: Real,
}

impl Prepared {
    /// `s` (already validated) with its roots worked out.
    pub(crate) fn new(s: &SensorConfig) -> Prepared {
        let max_root = |law: &Shaping| {
            law.root_degree()
                .map_or(0.0, |n| inv_root(s.mount.range_max_m, n))
        };
        let shared_root = match (s.steer.root_degree(), s.brake.root_degree()) {
            (Some(a), Some(b)) if a == b => Some(RootPlan::new(a)),
            _ => None,
        };
        Prepared {
            config: *s,
            steer_inv_root_max: max_root(&s.steer),
            brake_inv_root_max: max_root(&s.brake),
            shared_root,
            sin_beam: crate::real::sin(s.mount.beam_angle_rad),
            cos_beam: crate::real::cos(s.mount.beam_angle_rad),
        }
    }
}

/// The paper's law over the assist's sensors.
pub(crate) struct Paper<'a> {
    /// The sensors, in configuration order (`None` past the last one).
    pub sensors: &'a [Option<Prepared>],
}

impl Decide for Paper<'_> {
    fn reads_points(&self) -> bool {
        false
    }

    /// Each sensor with a distance to shape contributes `(signed g, h)` at it; the sums, in
    /// sensor order, are the correction and the braking of eq. 11-12.
    fn decide(
        &self,
        _scene: &Scene<'_>,
        _request: &Request,
        shares: &mut [Contribution],
    ) -> Decision {
        let mut correction = 0.0;
        let mut brake = 0.0;
        // Eight sensors at a time, the shared roots first in a loop of their own: each root
        // is a long chain of dependent multiplications, and side by side the sensors'
        // chains overlap (the same operations, the same bits).
        for (sensors, shares) in self
            .sensors
            .chunks(ROOT_BATCH)
            .zip(shares.chunks_mut(ROOT_BATCH))
        {
            let mut roots = [0.0; ROOT_BATCH];
            for ((slot, c), root) in sensors.iter().zip(shares.iter()).zip(roots.iter_mut()) {
                let Some(p) = slot else { break };
                if let (Some(plan), Some(d)) = (p.shared_root, c.distance_m) {
                    *root = plan.eval(d);
                }
            }
            for ((slot, c), &root) in sensors.iter().zip(shares.iter_mut()).zip(roots.iter()) {
                let Some(p) = slot else { break };
                let (steer, brake_n) = match c.distance_m {
                    Some(d) => law(p, d, root),
                    None => (0.0, 0.0),
                };
                correction += steer;
                brake += brake_n;
                c.steer_rad = steer;
                c.brake_n = brake_n;
            }
        }
        Decision {
            correction_rad: correction,
            brake_n: brake,
            path: None,
            active: Active::empty(),
        }
    }
}

/// Sensors whose shared roots [`Paper`] works out side by side.
const ROOT_BATCH: usize = 8;

/// The shaping laws at distance `d` (within the sensor's window): `(signed g, h)`. `root`
/// is the shared root `RootPlan::eval(d)` when the sensor has one (unused without).
#[inline]
fn law(p: &Prepared, d: Real, root: Real) -> (Real, Real) {
    let mount = &p.config.mount;
    let (g, h) = match p.shared_root {
        Some(_) => (
            p.config
                .steer
                .value_with_root(d, root, p.steer_inv_root_max),
            p.config
                .brake
                .value_with_root(d, root, p.brake_inv_root_max),
        ),
        None => (
            p.config.steer.value(d, mount.range_max_m),
            p.config.brake.value(d, mount.range_max_m),
        ),
    };
    (mount.side.steer_sign() * g, h)
}
