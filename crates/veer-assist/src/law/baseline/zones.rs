//! `zones`: stop and slowdown zones and the approach mode, after Nav2's `collision_monitor`.
//!
//! The readings become points in the body frame. Points inside the stop zone (the footprint
//! grown by `stop_margin_m`) stop the robot; inside the slowdown zone (grown by
//! `slowdown_margin_m`) the speed the operator asks for is scaled by `slowdown_ratio`. The
//! approach mode drives the operator's current command forward on the kinematic bicycle and,
//! if the body would touch a point sooner than `time_before_collision_s`, scales the speed so
//! that it would not. A zone counts once `min_points` points are in it. The smallest scale
//! wins. Never steers.
use crate::real::Real;

use crate::body::{Body, Footprint, check_fields};
use crate::error::{ConfigError, Problem};
use crate::law::baseline::common::{Inputs, SpeedMapping, decide_on, perception_on};
use crate::law::decide::{Decide, Decision, Request, Verdict};
use crate::perception::Perception;
use crate::perception::scene::Scene;
use crate::status::Contribution;

/// Parameters of the `zones` assist (see the [`baseline`](crate::baseline) module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zones {
    /// The robot's body.
    pub body: Footprint,
    /// How far the stop zone reaches beyond the footprint, m (default 0.03).
    pub stop_margin_m: Real,
    /// How far the slowdown zone reaches beyond the footprint, m (default 0.10).
    pub slowdown_margin_m: Real,
    /// Share of the asked-for speed allowed in the slowdown zone (default 0.5).
    pub slowdown_ratio: Real,
    /// The approach mode keeps at least this much time before a collision on the current
    /// command, s (default 1.0; 0 turns the mode off).
    pub time_before_collision_s: Real,
    /// Points a zone needs before it acts (default 1: four IR sensors give few).
    pub min_points: u32,
    /// How the allowed speed becomes braking.
    pub speed: SpeedMapping,
}

impl Zones {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Zones = Zones {
        body: Footprint::DEFAULT,
        stop_margin_m: 0.03,
        slowdown_margin_m: 0.10,
        slowdown_ratio: 0.5,
        time_before_collision_s: 1.0,
        min_points: 1,
        speed: SpeedMapping::DEFAULT,
    };
}

impl Default for Zones {
    fn default() -> Self {
        Zones::DEFAULT
    }
}

impl Zones {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field as `zones.FIELD`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.body.validate([
            "zones.front_m",
            "zones.rear_m",
            "zones.half_width_m",
            "zones.wheelbase_m",
            "zones.rear_axle_m",
        ])?;
        check_fields(
            &[],
            &[
                ("zones.stop_margin_m", self.stop_margin_m),
                ("zones.slowdown_margin_m", self.slowdown_margin_m),
                (
                    "zones.time_before_collision_s",
                    self.time_before_collision_s,
                ),
            ],
        )?;
        self.speed
            .validate(["zones.top_speed_mps", "zones.gain_n_per_mps"])?;
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        if !(self.slowdown_ratio > 0.0 && self.slowdown_ratio <= 1.0) {
            return err("zones.slowdown_ratio", Problem::NotAShare);
        }
        if self.slowdown_margin_m < self.stop_margin_m {
            return err("zones.slowdown_margin_m", Problem::BelowStopMargin);
        }
        for (field, v) in [
            ("zones.slowdown_margin_m", self.slowdown_margin_m),
            (
                "zones.time_before_collision_s",
                self.time_before_collision_s,
            ),
        ] {
            if v > 10.0 {
                return err(field, Problem::TooLarge);
            }
        }
        if self.min_points == 0 {
            return err("zones.min_points", Problem::NotPositive);
        }
        Ok(())
    }

    /// The share of the asked-for speed allowed (0 = stop), and the sensor that set it.
    pub(crate) fn scale(&self, inputs: &Inputs) -> (Real, Option<usize>) {
        let body = Body::of(&self.body);
        let kappa = self.body.curvature(inputs.steer_op_rad);
        let (mut stop, mut slow) = (0u32, 0u32);
        let mut scale: Real = 1.0;
        let mut who = None;
        let mut first_stop = None;
        let mut first_slow = None;
        let travel = inputs.speed_mps.max(0.0) * self.time_before_collision_s;
        for &(x, y, i) in inputs.points {
            if body.holds(x, y, self.stop_margin_m) {
                stop += 1;
                first_stop.get_or_insert(i);
            } else if body.holds(x, y, self.slowdown_margin_m) {
                slow += 1;
                first_slow.get_or_insert(i);
            }
            // Approach: the arc the current command drives in the time before collision.
            if travel > 0.0 {
                let s = body.contact(x, y, kappa, 0.0);
                if s < travel {
                    let share = s / travel;
                    if share < scale {
                        scale = share;
                        who = Some(i);
                    }
                }
            }
        }
        if stop >= self.min_points {
            return (0.0, first_stop);
        }
        if slow >= self.min_points && self.slowdown_ratio < scale {
            scale = self.slowdown_ratio;
            who = first_slow;
        }
        (scale, who)
    }

    pub(crate) fn decide(&self, inputs: &Inputs) -> Verdict {
        let (scale, responsible) = self.scale(inputs);
        let commanded = self
            .speed
            .commanded_mps(inputs.force_op_n, inputs.drive_max_n);
        let reference =
            self.speed
                .reference_mps(inputs.force_op_n, inputs.drive_max_n, inputs.speed_mps);
        // A stop stops even a robot the operator no longer pushes.
        let brake_n = if scale <= 0.0 {
            inputs.brake_max_n
        } else if scale < 1.0 {
            self.speed.brake_n(
                inputs.speed_mps,
                scale * reference,
                commanded,
                inputs.force_op_n,
                inputs.brake_max_n,
            )
        } else {
            0.0
        };
        Verdict {
            steer_rad: inputs.steer_op_rad,
            brake_n,
            responsible,
        }
    }
}

impl Decide for Zones {
    fn perception(&self) -> Option<Perception> {
        Some(perception_on(self.body))
    }

    fn decide(
        &self,
        scene: &Scene<'_>,
        request: &Request,
        shares: &mut [Contribution],
    ) -> Decision {
        decide_on(scene, request, shares, |inputs| Zones::decide(self, inputs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::baseline::common::tests_support::inputs;

    #[test]
    fn a_point_in_the_stop_zone_stops_and_one_in_the_slowdown_zone_halves_the_speed() {
        let z = Zones {
            time_before_collision_s: 0.0,
            ..Zones::DEFAULT
        };
        // Rear-axle frame: the body's left edge is at y = 0.08.
        let stop = [(0.1, 0.08 + 0.02, 0)];
        let v = z.decide(&inputs(&stop, 0.0, 0.6, 0.3));
        assert_eq!(v.brake_n, 3.0);
        assert_eq!(v.steer_rad, 0.0);
        let slow = [(0.1, 0.08 + 0.07, 0)];
        let v = z.decide(&inputs(&slow, 0.1, 0.6, 0.2));
        // The full push asks for 0.49 m/s; 0.245 allowed, the robot is slower: half the push.
        assert!((v.brake_n - 0.3).abs() < 1e-12, "{v:?}");
        assert_eq!(v.steer_rad, 0.1, "zones never steer");
        let clear = [(0.1, 0.08 + 0.2, 0)];
        assert_eq!(z.decide(&inputs(&clear, 0.0, 0.6, 0.3)).brake_n, 0.0);
        // Two points needed: one is not enough.
        let two = Zones { min_points: 2, ..z };
        assert_eq!(two.decide(&inputs(&stop, 0.0, 0.6, 0.3)).brake_n, 0.0);
    }

    #[test]
    fn the_approach_mode_slows_for_a_point_ahead_on_the_current_command() {
        let z = Zones::DEFAULT;
        // 0.3 m ahead of the front (x_front = 0.22 in the rear-axle frame), at 0.4 m/s: 0.75 s.
        let ahead = [(0.52, 0.0, 0)];
        let (scale, who) = z.scale(&inputs(&ahead, 0.0, 0.6, 0.4));
        assert!((scale - 0.75).abs() < 1e-9, "{scale}");
        assert_eq!(who, Some(0));
        // Steering hard away from it: the arc misses the point, nothing to do.
        let (scale, _) = z.scale(&inputs(&ahead, 0.6, 0.6, 0.4));
        assert_eq!(scale, 1.0);
    }
}
