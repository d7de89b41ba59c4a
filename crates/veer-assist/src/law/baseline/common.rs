//! What the baselines share: how a speed becomes braking ([`SpeedMapping`]), their inputs
//! ([`Inputs`], from the step's [`Scene`]) and the way a baseline becomes a [`Decide`](crate::law::decide::Decide).
use crate::real::Real;

use crate::body::{Footprint, check_fields};
use crate::error::ConfigError;
use crate::law::decide::{Decision, Request, Verdict};
use crate::law::lookahead::Lookahead;
use crate::perception::Perception;
use crate::perception::beam::Beam;
use crate::perception::scene::{SEEN_POINTS, Scene};
use crate::status::Contribution;

/// How a baseline's allowed speed becomes braking (see the [module docs](crate::baseline)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedMapping {
    /// The robot's steady speed at the operator's full push, m/s (default 0.49: veer's
    /// robot at 0.6 N).
    pub top_speed_mps: Real,
    /// Braking per m/s the robot goes faster than allowed, N/(m/s) (default 30: the full
    /// 3 N brake at 0.1 m/s too fast).
    pub gain_n_per_mps: Real,
}

impl SpeedMapping {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: SpeedMapping = SpeedMapping {
        top_speed_mps: 0.49,
        gain_n_per_mps: 30.0,
    };
}

impl Default for SpeedMapping {
    fn default() -> Self {
        SpeedMapping::DEFAULT
    }
}

impl SpeedMapping {
    /// Checks both fields, naming them `fields` in errors.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field.
    pub fn validate(&self, fields: [&'static str; 2]) -> Result<(), ConfigError> {
        check_fields(
            &[
                (fields[0], self.top_speed_mps),
                (fields[1], self.gain_n_per_mps),
            ],
            &[],
        )
    }

    /// The speed the operator's force asks for, m/s: `top_speed_mps` at the full push
    /// `drive_max_n`, in proportion below it, 0 for no push or a pull.
    pub(crate) fn commanded_mps(&self, force_op_n: Real, drive_max_n: Real) -> Real {
        self.top_speed_mps * (force_op_n / drive_max_n).clamp(0.0, 1.0)
    }

    /// The speed a law filters, m/s: the commanded one, or the present forward speed if
    /// higher (a robot the operator lets coast keeps its speed for the moment).
    pub(crate) fn reference_mps(
        &self,
        force_op_n: Real,
        drive_max_n: Real,
        speed_mps: Real,
    ) -> Real {
        self.commanded_mps(force_op_n, drive_max_n)
            .max(speed_mps.max(0.0))
    }

    /// Braking, N (at most `brake_max_n`), that holds the robot at `speed_mps` to
    /// `allowed_mps` when the operator asks for `commanded_mps` with force `force_op_n`:
    /// the push in the share the allowed speed falls short of the commanded one, plus
    /// `gain_n_per_mps` per m/s of excess speed. Nothing when nothing is taken off; the full
    /// brake for a NaN.
    pub(crate) fn brake_n(
        &self,
        speed_mps: Real,
        allowed_mps: Real,
        commanded_mps: Real,
        force_op_n: Real,
        brake_max_n: Real,
    ) -> Real {
        if allowed_mps.is_nan() {
            return brake_max_n;
        }
        let allowed_mps = allowed_mps.max(0.0);
        let push = force_op_n.max(0.0);
        let share = if commanded_mps > allowed_mps {
            1.0 - allowed_mps / commanded_mps
        } else {
            0.0
        };
        let excess = (speed_mps - allowed_mps).max(0.0);
        (push * share + self.gain_n_per_mps * excess).min(brake_max_n)
    }
}

/// One step's inputs common to the baselines.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Inputs<'a> {
    /// The points seen, `(x, y, sensor)` in the rear-axle frame: the same perception as
    /// `lookahead`'s (kept points and walls assumed ahead).
    pub points: &'a [(Real, Real, usize)],
    /// Each sensor's guarded distance and its rate (`None`: no return).
    pub beams: &'a [Option<Beam>],
    /// The operator's steering (within the servo's travel), rad.
    pub steer_op_rad: Real,
    /// The operator's force (within the drive limit), N.
    pub force_op_n: Real,
    /// Forward speed, m/s.
    pub speed_mps: Real,
    /// Limits in force.
    pub steer_max_rad: Real,
    pub drive_max_n: Real,
    pub brake_max_n: Real,
}

/// The perception a baseline on body `body` sees: `lookahead`'s defaults on that body,
/// without lane keeping.
pub(crate) fn perception_on(body: Footprint) -> Perception {
    Perception {
        lane_keeping: false,
        ..Lookahead::DEFAULT.with_footprint(body).perception_params()
    }
}

/// A baseline's decision: `verdict` on the inputs from `scene` and `request` (the points
/// seen and the beams), with the correction and braking put down to the responsible sensor.
pub(crate) fn decide_on(
    scene: &Scene<'_>,
    request: &Request,
    shares: &mut [Contribution],
    verdict: impl FnOnce(&Inputs) -> Verdict,
) -> Decision {
    let mut points = [(0.0, 0.0, 0usize); SEEN_POINTS];
    let seen_len = scene.seen_points(&mut points);
    let inputs = Inputs {
        points: &points[..seen_len],
        beams: scene.beams,
        steer_op_rad: request.steer_op_rad,
        force_op_n: request.force_op_n,
        speed_mps: request.speed_mps,
        steer_max_rad: request.steer_max_rad,
        drive_max_n: request.drive_max_n,
        brake_max_n: request.brake_max_n,
    };
    verdict(&inputs).decision(request, None, shares)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Problem;
    use crate::law::Law;
    use crate::law::baseline::{Barrier, TtcBrake, Window, Zones};

    #[test]
    fn each_baseline_refuses_a_bad_field_by_name() {
        let refused = |law: Law| match law.validate() {
            Err(ConfigError::Setting { field, problem }) => (field, problem),
            other => panic!("{other:?}"),
        };
        for law in [
            Law::Zones(Zones::DEFAULT),
            Law::TtcBrake(TtcBrake::DEFAULT),
            Law::Barrier(Barrier::DEFAULT),
            Law::Window(Window::DEFAULT),
        ] {
            assert_eq!(law.validate(), Ok(()));
        }
        let zones = Zones {
            slowdown_margin_m: 0.01,
            ..Zones::DEFAULT
        };
        assert_eq!(
            refused(Law::Zones(zones)),
            ("zones.slowdown_margin_m", Problem::BelowStopMargin)
        );
        let ttc = TtcBrake {
            ttc_threshold_s: Real::NAN,
            ..TtcBrake::DEFAULT
        };
        assert_eq!(
            refused(Law::TtcBrake(ttc)),
            ("ttc_brake.ttc_threshold_s", Problem::NonFinite)
        );
        let mut barrier = Barrier::DEFAULT;
        barrier.speed.gain_n_per_mps = 0.0;
        assert_eq!(
            refused(Law::Barrier(barrier)),
            ("barrier.gain_n_per_mps", Problem::NotPositive)
        );
        let window = Window {
            steer_samples: 0,
            ..Window::DEFAULT
        };
        assert_eq!(
            refused(Law::Window(window)),
            ("window.steer_samples", Problem::NotPositive)
        );
        let mut window = Window::DEFAULT;
        window.body.rear_axle_m = 0.5;
        assert_eq!(
            refused(Law::Window(window)),
            ("window.rear_axle_m", Problem::TooLarge)
        );
    }

    #[test]
    fn the_speed_mapping_takes_off_the_push_first_then_brakes_the_excess() {
        let m = SpeedMapping::DEFAULT;
        // Allowed at or above the command: nothing.
        assert_eq!(m.brake_n(0.3, 0.5, 0.49, 0.6, 3.0), 0.0);
        // Half the commanded speed allowed, robot slower than that: half the push.
        assert!((m.brake_n(0.2, 0.245, 0.49, 0.6, 3.0) - 0.3).abs() < 1e-12);
        // And 0.05 m/s too fast: 1.5 N more.
        assert!((m.brake_n(0.295, 0.245, 0.49, 0.6, 3.0) - 1.8).abs() < 1e-9);
        // Nothing allowed: the push off and 9 N of braking, capped; at rest, no braking.
        assert_eq!(m.brake_n(0.3, 0.0, 0.49, 0.6, 3.0), 3.0);
        assert_eq!(m.brake_n(0.0, 0.0, 0.0, 0.0, 3.0), 0.0);
        assert_eq!(
            m.reference_mps(0.0, 0.6, 0.3),
            0.3,
            "coasting keeps its speed"
        );
        assert_eq!(m.brake_n(0.3, Real::NAN, 0.49, 0.6, 3.0), 3.0);
        assert_eq!(m.commanded_mps(0.3, 0.6), 0.245);
        assert_eq!(m.commanded_mps(-0.3, 0.6), 0.0);
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    use super::Inputs;
    use crate::Real;

    /// Inputs with the default limits (0.61 rad, 0.6 N, 3 N) and no beams.
    pub fn inputs(
        points: &[(Real, Real, usize)],
        steer: Real,
        force: Real,
        speed: Real,
    ) -> Inputs<'_> {
        Inputs {
            points,
            beams: &[],
            steer_op_rad: steer,
            force_op_n: force,
            speed_mps: speed,
            steer_max_rad: 0.61,
            drive_max_n: 0.6,
            brake_max_n: 3.0,
        }
    }
}
