//! `barrier`: a control-barrier-function safety filter (Ames et al. 2017 and the
//! safety-filter literature since), one barrier per reading.
//!
//! Each reading is a point `p` of the wall in the body frame; its barrier is
//! `h = distance(p, body) - safe_distance_m`. In the body frame a fixed point moves with
//! `p' = (-u + omega * y, -omega * x)` (rear axle origin, speed `u`, yaw rate `omega`), so
//! `dh/dt = n . p'` is linear in `(u, omega)`, with `n` the unit vector from the body's
//! nearest point to `p`. The filter takes the speed and yaw rate the operator asks for and
//! returns the nearest pair (in a weighted norm) with `dh/dt >= -alpha * h` for every
//! barrier, within the car-like limits `|omega| <= u * tan(steer_max) / wheelbase`, and no
//! faster than asked. With two unknowns the quadratic programme is solved exactly: the
//! optimum is the unconstrained one, a projection on one constraint, or the meeting point of
//! two, whichever is feasible and nearest. If none is feasible (a point inside the body's
//! barrier with no way out), the robot stops.
//!
//! Speed is treated as an input (a kinematic barrier): the drive force reaches it through
//! [`SpeedMapping`], and `alpha_per_s` sets how early the filter acts.
use crate::real::Real;

use crate::body::{Body, Footprint, check_fields};
use crate::error::{ConfigError, Problem};
use crate::law::baseline::common::{Inputs, SpeedMapping, decide_on, perception_on};
use crate::law::decide::{Decide, Decision, Request, Verdict};
use crate::perception::Perception;
use crate::perception::scene::SEEN_POINTS;
use crate::perception::scene::Scene;
use crate::status::Contribution;

/// Parameters of the `barrier` assist (see the [`baseline`](crate::baseline) module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barrier {
    /// The robot's body.
    pub body: Footprint,
    /// Distance from the body the barrier keeps, m (default 0.03).
    pub safe_distance_m: Real,
    /// The class-K gain: how fast a barrier may shrink, per second of its value, 1/s
    /// (default 2.0).
    pub alpha_per_s: Real,
    /// Weight of a yaw-rate change against a speed change, both as shares of their full
    /// range (default 1.0; below 1 the filter prefers steering).
    pub steer_weight: Real,
    /// How the allowed speed becomes braking.
    pub speed: SpeedMapping,
}

impl Barrier {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Barrier = Barrier {
        body: Footprint::DEFAULT,
        safe_distance_m: 0.03,
        alpha_per_s: 2.0,
        steer_weight: 1.0,
        speed: SpeedMapping::DEFAULT,
    };
}

impl Default for Barrier {
    fn default() -> Self {
        Barrier::DEFAULT
    }
}

/// A linear constraint `g . z >= b` on the scaled `(speed, yaw rate)`.
type Constraint = ([Real; 2], Real);

/// How far a point may miss a constraint and count as keeping it (rounding of the 2-D
/// solve: the unknowns are of order 1).
const FEASIBLE_TOL: Real = crate::real::tol(1e-12, 1e-5);
/// Below this determinant two constraints count as parallel.
const PARALLEL_TOL: Real = crate::real::tol(1e-12, 1e-6);
/// A working barrier within this of the answer is the one it sits on.
const SITS_ON_TOL: Real = crate::real::tol(1e-9, 1e-4);

/// Most barriers in the working set of [`Barrier::filter`].
pub const WORKING_SET: usize = 12;

/// The point nearest `z_ref` with `g . z >= b` for every constraint, exactly: the
/// unconstrained optimum, a projection on one constraint or the meeting point of two,
/// whichever is feasible and nearest. `None` if none is feasible.
fn solve(z_ref: [Real; 2], set: &[Constraint]) -> Option<[Real; 2]> {
    let feasible = |z: [Real; 2]| {
        set.iter()
            .all(|(g, b)| g[0] * z[0] + g[1] * z[1] >= b - FEASIBLE_TOL)
    };
    let mut best: Option<([Real; 2], Real)> = None;
    let mut consider = |z: [Real; 2]| {
        if z[0].is_finite() && z[1].is_finite() && feasible(z) {
            let (a, b) = (z[0] - z_ref[0], z[1] - z_ref[1]);
            let c = a * a + b * b;
            if best.is_none_or(|(_, bc)| c < bc) {
                best = Some((z, c));
            }
        }
    };
    consider(z_ref);
    for (j, &(g, b)) in set.iter().enumerate() {
        let gg = g[0] * g[0] + g[1] * g[1];
        let slack = b - (g[0] * z_ref[0] + g[1] * z_ref[1]);
        if gg > 0.0 && slack > 0.0 {
            consider([z_ref[0] + slack / gg * g[0], z_ref[1] + slack / gg * g[1]]);
        }
        for &(q, c) in &set[j + 1..] {
            let det = g[0] * q[1] - g[1] * q[0];
            if det.abs() > PARALLEL_TOL {
                consider([(b * q[1] - g[1] * c) / det, (g[0] * c - b * q[0]) / det]);
            }
        }
    }
    best.map(|(z, _)| z)
}

impl Barrier {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field as `barrier.FIELD`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.body.validate([
            "barrier.front_m",
            "barrier.rear_m",
            "barrier.half_width_m",
            "barrier.wheelbase_m",
            "barrier.rear_axle_m",
        ])?;
        check_fields(
            &[
                ("barrier.alpha_per_s", self.alpha_per_s),
                ("barrier.steer_weight", self.steer_weight),
            ],
            &[("barrier.safe_distance_m", self.safe_distance_m)],
        )?;
        self.speed
            .validate(["barrier.top_speed_mps", "barrier.gain_n_per_mps"])?;
        for (field, v, max) in [
            ("barrier.safe_distance_m", self.safe_distance_m, 10.0),
            ("barrier.alpha_per_s", self.alpha_per_s, 1e3),
            ("barrier.steer_weight", self.steer_weight, 1e3),
        ] {
            if v > max {
                return Err(ConfigError::Setting {
                    field,
                    problem: Problem::TooLarge,
                });
            }
        }
        Ok(())
    }

    /// The filtered `(speed m/s, yaw rate rad/s)` for the asked-for pair, or `None` if no
    /// pair keeps every barrier; with the sensor of the most binding barrier.
    ///
    /// The programme is solved on a working set: the limits, then the most violated
    /// barrier added one at a time until the answer keeps them all (at most
    /// [`WORKING_SET`] barriers; beyond that, no answer: stop).
    pub(crate) fn filter(
        &self,
        inputs: &Inputs,
        speed_ref_mps: Real,
        omega_ref: Real,
    ) -> Option<((Real, Real), Option<usize>)> {
        let body = Body::of(&self.body);
        let s = self.speed.top_speed_mps;
        let k_max = self.body.curvature(inputs.steer_max_rad).abs();
        // Scaled unknowns: U = u / s, W = omega / (s * k_max); W is stretched by the
        // square root of the weight so that the cost is a plain distance.
        let root_w = crate::real::sqrt(self.steer_weight);
        let z_ref = [speed_ref_mps / s, omega_ref / (s * k_max) * root_w];
        // |W| <= U (the car-like turning limit) and U <= U_ref (never faster).
        let mut set: [Constraint; WORKING_SET + 3] = [([0.0; 2], 0.0); WORKING_SET + 3];
        set[0] = ([1.0, -1.0 / root_w], 0.0);
        set[1] = ([1.0, 1.0 / root_w], 0.0);
        set[2] = ([-1.0, 0.0], -z_ref[0]);
        let mut sensor = [0usize; WORKING_SET + 3];
        let mut n = 3;
        let barrier = |x: Real, y: Real| -> Option<Constraint> {
            let (d, normal) = body.distance(x, y);
            // A point inside the body: no direction to keep it off by.
            let (nx, ny) = normal?;
            let (cx, cy) = (x - d * nx, y - d * ny);
            let c = nx * cy - ny * cx;
            let g = [-nx * s, c * s * k_max / root_w];
            let b = -self.alpha_per_s * (d - self.safe_distance_m);
            (g[0].is_finite() && g[1].is_finite() && b.is_finite()).then_some((g, b))
        };
        // Every point's barrier, once (the working-set loop reads them again each round).
        let mut all = [(([0.0; 2], 0.0), 0usize); SEEN_POINTS];
        let count = inputs.points.len().min(SEEN_POINTS);
        for (slot, &(x, y, i)) in all.iter_mut().zip(inputs.points) {
            *slot = (barrier(x, y)?, i);
        }
        loop {
            let z = solve(z_ref, &set[..n])?;
            let mut worst: Option<(Real, Constraint, usize)> = None;
            for &((g, b), i) in &all[..count] {
                let violation = b - (g[0] * z[0] + g[1] * z[1]);
                if violation > FEASIBLE_TOL && worst.is_none_or(|(v, _, _)| violation > v) {
                    worst = Some((violation, (g, b), i));
                }
            }
            let Some((_, c, i)) = worst else {
                // The sensor of the working barrier the answer sits on (or nearest to it).
                let who = (3..n)
                    .map(|j| {
                        let (g, b) = set[j];
                        (g[0] * z[0] + g[1] * z[1] - b, sensor[j])
                    })
                    .filter(|(gap, _)| *gap < SITS_ON_TOL)
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, i)| i);
                return Some(((z[0] * s, z[1] / root_w * s * k_max), who));
            };
            if n == set.len() {
                return None;
            }
            set[n] = c;
            sensor[n] = i;
            n += 1;
        }
    }

    pub(crate) fn decide(&self, inputs: &Inputs) -> Verdict {
        let reference =
            self.speed
                .reference_mps(inputs.force_op_n, inputs.drive_max_n, inputs.speed_mps);
        let commanded = self
            .speed
            .commanded_mps(inputs.force_op_n, inputs.drive_max_n);
        let omega_ref = reference * self.body.curvature(inputs.steer_op_rad);
        let Some(((u, omega), responsible)) = self.filter(inputs, reference, omega_ref) else {
            return Verdict {
                steer_rad: inputs.steer_op_rad,
                brake_n: inputs.brake_max_n,
                responsible: None,
            };
        };
        // Back to a steering angle: at (near) rest any angle gives no yaw rate, so the
        // operator's stays.
        let steer_rad = if u > 1e-3 {
            crate::real::atan(omega / u * self.body.wheelbase_m)
                .clamp(-inputs.steer_max_rad, inputs.steer_max_rad)
        } else {
            inputs.steer_op_rad
        };
        let brake_n = if u < reference - 1e-9 {
            self.speed.brake_n(
                inputs.speed_mps,
                u,
                commanded,
                inputs.force_op_n,
                inputs.brake_max_n,
            )
        } else {
            0.0
        };
        Verdict {
            steer_rad,
            brake_n,
            responsible,
        }
    }
}

impl Decide for Barrier {
    fn perception(&self) -> Option<Perception> {
        Some(perception_on(self.body))
    }

    fn decide(
        &self,
        scene: &Scene<'_>,
        request: &Request,
        shares: &mut [Contribution],
    ) -> Decision {
        decide_on(scene, request, shares, |inputs| {
            Barrier::decide(self, inputs)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::baseline::common::tests_support::inputs;

    /// `dh/dt + alpha * h` of every barrier at (u, omega): all >= 0 when the barriers hold.
    fn margins(b: &Barrier, hits: &[(Real, Real, usize)], u: Real, om: Real) -> Real {
        let body = Body::of(&b.body);
        hits.iter()
            .map(|&(x, y, _)| {
                let (d, n) = body.distance(x, y);
                let (nx, ny) = n.unwrap();
                let dh = nx * (-u + om * y) + ny * (-om * x);
                dh + b.alpha_per_s * (d - b.safe_distance_m)
            })
            .fold(Real::INFINITY, Real::min)
    }

    #[test]
    fn a_safe_command_passes_unchanged() {
        let b = Barrier::DEFAULT;
        // Walls 0.15 m either side, straight on at full push: nothing closes.
        let hits = [(0.1, 0.23, 0), (0.1, -0.23, 1)];
        let v = b.decide(&inputs(&hits, 0.0, 0.6, 0.4));
        assert_eq!((v.steer_rad, v.brake_n), (0.0, 0.0));
        // A gentle turn away from a far wall, likewise.
        let v = b.decide(&inputs(&hits, 0.1, 0.3, 0.2));
        assert!((v.steer_rad - 0.1).abs() < 1e-9, "{v:?}");
        assert_eq!(v.brake_n, 0.0);
    }

    #[test]
    fn a_closing_command_is_changed_just_enough_to_keep_every_barrier() {
        let b = Barrier::DEFAULT;
        // A wall point 0.06 m off the left edge and the operator steering hard left.
        let hits = [(0.2, 0.14, 0), (0.1, -0.3, 1)];
        let i = inputs(&hits, 0.5, 0.6, 0.4);
        let reference = 0.49;
        let om_ref = reference * b.body.curvature(0.5);
        assert!(
            margins(&b, &hits, reference, om_ref) < 0.0,
            "the ask breaks it"
        );
        let ((u, om), who) = b.filter(&i, reference, om_ref).unwrap();
        assert!(margins(&b, &hits, u, om) >= -1e-9, "the answer keeps it");
        assert_eq!(who, Some(0));
        // The least change: any pair nearer the ask breaks a barrier (a ring of probes).
        let k = b.body.curvature(0.61) * 0.49;
        let d0 = ((u - reference) / 0.49).hypot((om - om_ref) / k);
        for step in 0..360 {
            let a = (step as Real).to_radians();
            let r = 0.999 * d0;
            let (pu, po) = (reference + r * a.cos() * 0.49, om_ref + r * a.sin() * k);
            let limits = pu <= reference + 1e-12 && po.abs() <= pu * b.body.curvature(0.61);
            assert!(!limits || margins(&b, &hits, pu, po) < 1e-9, "probe {step}");
        }
        let v = b.decide(&i);
        assert!(v.steer_rad < 0.5, "steered less to the left: {v:?}");
    }

    #[test]
    fn a_point_inside_the_body_stops_the_robot() {
        let b = Barrier::DEFAULT;
        let hits = [(0.1, 0.0, 0)];
        let v = b.decide(&inputs(&hits, 0.0, 0.6, 0.4));
        assert_eq!(v.brake_n, 3.0);
    }
}
