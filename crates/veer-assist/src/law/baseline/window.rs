//! `window`: a shared-control dynamic window, after the dynamic window approach (Fox,
//! Burgard and Thrun 1997) as wheelchair shared control uses it: sample commands near the
//! operator's, drive each forward, keep the best safe one.
//!
//! Candidates are `steer_samples` steering angles across `steer_window_rad` either side of
//! the operator's and `speed_samples` speeds the robot can reach within `window_s` (its
//! acceleration and braking limits), plus the operator's own. Each is driven forward as an
//! arc of the kinematic bicycle; its free path is the arc length before the body, grown by
//! `margin_m`, touches a seen point. A candidate is admissible if the robot can stop within
//! that free path. The admissible one with the best score is sent: clearance (the free path,
//! counted up to `clearance_cap_m`) weighed against the change of steering and of speed
//! from the operator's. The operator's command scores best whenever its free path reaches
//! the cap. No admissible candidate: stop.
use crate::real::Real;

use crate::body::{Body, Footprint, check_fields};
use crate::error::{ConfigError, Problem};
use crate::law::baseline::common::{Inputs, SpeedMapping, decide_on, perception_on};
use crate::law::decide::{Decide, Decision, Request, Verdict};
use crate::perception::Perception;
use crate::perception::scene::Scene;
use crate::status::Contribution;

/// Parameters of the `window` assist (see the [`baseline`](crate::baseline) module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// The robot's body.
    pub body: Footprint,
    /// The body is grown by this for the free path, m (default 0.02).
    pub margin_m: Real,
    /// The window's time: speeds reachable within it are tried, s (default 0.25).
    pub window_s: Real,
    /// Acceleration the drive can give, m/s^2 (default 1.0).
    pub accel_mps2: Real,
    /// Deceleration the brake can give, m/s^2 (default 2.25: 3 N on 1.33 kg).
    pub decel_mps2: Real,
    /// Steering tried either side of the operator's, rad (default 0.3).
    pub steer_window_rad: Real,
    /// Steering angles tried (default 9; odd, so the operator's is one).
    pub steer_samples: u32,
    /// Speeds tried (default 5).
    pub speed_samples: u32,
    /// Free path beyond which more clearance scores no better, m (default 0.5).
    pub clearance_cap_m: Real,
    /// Weight of clearance in the score (default 1.0).
    pub clearance_weight: Real,
    /// Weight of the steering change, per `steer_window_rad` (default 1.0).
    pub heading_weight: Real,
    /// Weight of the speed change, per `top_speed_mps` (default 0.5).
    pub speed_weight: Real,
    /// How the chosen speed becomes braking.
    pub speed: SpeedMapping,
}

impl Window {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Window = Window {
        body: Footprint::DEFAULT,
        margin_m: 0.02,
        window_s: 0.25,
        accel_mps2: 1.0,
        decel_mps2: 2.25,
        steer_window_rad: 0.3,
        steer_samples: 9,
        speed_samples: 5,
        clearance_cap_m: 0.5,
        clearance_weight: 1.0,
        heading_weight: 1.0,
        speed_weight: 0.5,
        speed: SpeedMapping::DEFAULT,
    };
}

impl Default for Window {
    fn default() -> Self {
        Window::DEFAULT
    }
}

/// Most samples per axis: the step's cost grows with their product.
pub const WINDOW_SAMPLES_MAX: u32 = 31;

impl Window {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field as `window.FIELD`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.body.validate([
            "window.front_m",
            "window.rear_m",
            "window.half_width_m",
            "window.wheelbase_m",
            "window.rear_axle_m",
        ])?;
        check_fields(
            &[
                ("window.window_s", self.window_s),
                ("window.accel_mps2", self.accel_mps2),
                ("window.decel_mps2", self.decel_mps2),
                ("window.steer_window_rad", self.steer_window_rad),
                ("window.clearance_cap_m", self.clearance_cap_m),
            ],
            &[
                ("window.margin_m", self.margin_m),
                ("window.clearance_weight", self.clearance_weight),
                ("window.heading_weight", self.heading_weight),
                ("window.speed_weight", self.speed_weight),
            ],
        )?;
        self.speed
            .validate(["window.top_speed_mps", "window.gain_n_per_mps"])?;
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        for (field, v) in [
            ("window.margin_m", self.margin_m),
            ("window.window_s", self.window_s),
            ("window.steer_window_rad", self.steer_window_rad),
            ("window.clearance_cap_m", self.clearance_cap_m),
        ] {
            if v > 10.0 {
                return err(field, Problem::TooLarge);
            }
        }
        for (field, n) in [
            ("window.steer_samples", self.steer_samples),
            ("window.speed_samples", self.speed_samples),
        ] {
            if n == 0 {
                return err(field, Problem::NotPositive);
            }
            if n > WINDOW_SAMPLES_MAX {
                return err(field, Problem::TooLarge);
            }
        }
        Ok(())
    }

    /// Free path along steering `steer_rad`, m, and the sensor whose point limits it.
    fn free_m(&self, body: &Body, inputs: &Inputs, steer_rad: Real) -> (Real, Option<usize>) {
        let kappa = self.body.curvature(steer_rad);
        let mut best = (Real::INFINITY, None);
        for &(x, y, i) in inputs.points {
            let s = body.contact(x, y, kappa, self.margin_m);
            if s < best.0 {
                best = (s, Some(i));
            }
        }
        best
    }

    /// The chosen `(steer_rad, speed_mps)` and the limiting sensor, or `None` if no
    /// candidate is admissible.
    pub(crate) fn choose(
        &self,
        inputs: &Inputs,
        reference_mps: Real,
    ) -> Option<((Real, Real), Option<usize>)> {
        let body = Body::of(&self.body);
        let u = inputs.speed_mps.max(0.0);
        let lo = (u - self.decel_mps2 * self.window_s).max(0.0);
        let hi = (u + self.accel_mps2 * self.window_s)
            .min(reference_mps)
            .max(lo);
        let smax = inputs.steer_max_rad;
        let half = (self.steer_samples / 2) as i32;
        let mut best: Option<((Real, Real), Option<usize>, Real)> = None;
        // The operator's steering first (j = 0), so that it wins ties.
        for jj in 0..self.steer_samples as i32 {
            let j = if jj == 0 {
                0
            } else if jj % 2 == 1 {
                (jj + 1) / 2
            } else {
                -(jj / 2)
            };
            if j.abs() > half {
                continue;
            }
            let offset = if half > 0 {
                self.steer_window_rad * j as Real / half as Real
            } else {
                0.0
            };
            let steer = (inputs.steer_op_rad + offset).clamp(-smax, smax);
            let (free, who) = self.free_m(&body, inputs, steer);
            let clear = free.min(self.clearance_cap_m) / self.clearance_cap_m;
            let n = self.speed_samples;
            for k in 0..=n {
                // k = 0: the operator's speed within the window; then hi down to lo.
                let speed = if k == 0 {
                    reference_mps.clamp(lo, hi)
                } else if n == 1 {
                    hi
                } else {
                    hi - (hi - lo) * (k - 1) as Real / (n - 1) as Real
                };
                if speed * speed > 2.0 * self.decel_mps2 * free {
                    continue;
                }
                let score = self.clearance_weight * clear
                    - self.heading_weight * (steer - inputs.steer_op_rad).abs()
                        / self.steer_window_rad
                    - self.speed_weight * (speed - reference_mps).abs() / self.speed.top_speed_mps;
                if best.is_none_or(|(_, _, b)| score > b) {
                    best = Some(((steer, speed), who, score));
                }
            }
        }
        best.map(|(c, who, _)| (c, who))
    }

    pub(crate) fn decide(&self, inputs: &Inputs) -> Verdict {
        let reference =
            self.speed
                .reference_mps(inputs.force_op_n, inputs.drive_max_n, inputs.speed_mps);
        let Some(((steer_rad, speed), who)) = self.choose(inputs, reference) else {
            return Verdict {
                steer_rad: inputs.steer_op_rad,
                brake_n: inputs.brake_max_n,
                responsible: None,
            };
        };
        let commanded = self
            .speed
            .commanded_mps(inputs.force_op_n, inputs.drive_max_n);
        let brake_n = if speed < reference - 1e-9 {
            self.speed.brake_n(
                inputs.speed_mps,
                speed,
                commanded,
                inputs.force_op_n,
                inputs.brake_max_n,
            )
        } else {
            0.0
        };
        let changed = brake_n > 0.0 || steer_rad != inputs.steer_op_rad;
        Verdict {
            steer_rad,
            brake_n,
            responsible: who.filter(|_| changed),
        }
    }
}

impl Decide for Window {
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
            Window::decide(self, inputs)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::baseline::common::tests_support::inputs;

    #[test]
    fn the_operators_command_is_kept_when_it_is_safe() {
        let w = Window::DEFAULT;
        // A corridor 0.46 m wide and a left curve asked for: nothing within the arc.
        let hits = [(0.1, 0.23, 0), (0.1, -0.23, 1)];
        for steer in [0.0, 0.05, -0.05] {
            let v = w.decide(&inputs(&hits, steer, 0.6, 0.4));
            assert_eq!((v.steer_rad, v.brake_n), (steer, 0.0));
        }
    }

    #[test]
    fn a_wall_ahead_on_the_operators_arc_is_avoided_or_braked_for() {
        let w = Window::DEFAULT;
        // A wall point 0.06 m ahead of the front, straight on: too near to stop from the
        // asked-for 0.49 m/s (0.04 m free with the margin, 0.053 m needed).
        let hits = [(0.28, 0.0, 0)];
        let v = w.decide(&inputs(&hits, 0.0, 0.6, 0.4));
        assert!(v.steer_rad != 0.0 || v.brake_n > 0.0, "{v:?}");
        // Whatever it chose can stop within its free path.
        let reference = 0.49;
        let ((steer, speed), _) = w.choose(&inputs(&hits, 0.0, 0.6, 0.4), reference).unwrap();
        let (free, _) = w.free_m(&Body::of(&w.body), &inputs(&hits, 0.0, 0.6, 0.4), steer);
        assert!(speed * speed <= 2.0 * w.decel_mps2 * free);
        // Nowhere to go and too fast to stop: the full brake.
        let boxed = [(0.23, 0.0, 0), (0.23, 0.09, 1), (0.23, -0.09, 2)];
        assert_eq!(w.decide(&inputs(&boxed, 0.0, 0.6, 0.6)).brake_n, 3.0);
    }
}
