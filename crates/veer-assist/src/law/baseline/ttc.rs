//! `ttc-brake`: per-beam time to collision, full braking below a threshold, after the
//! F1TENTH automatic emergency brake.
//!
//! Each beam's closing rate is the larger of two estimates: the robot's forward speed
//! projected on the beam, `speed * cos(beam angle)`, as the F1TENTH safety node computes it
//! from odometry, and the measured range rate, differenced and low-passed over
//! `rate_filter_s` (a side-looking IR beam, square to the motion, sees a wall close in only
//! that way). Time to collision is the range over the closing rate, for beams that close.
//! Below `ttc_threshold_s` on any beam: the operator's push is dropped and the full brake
//! applied. Never steers.
use crate::real::Real;

use crate::body::check_fields;
use crate::error::{ConfigError, Problem};
use crate::law::baseline::common::{Inputs, decide_on};
use crate::law::decide::{Decide, Decision, Request, Verdict};
use crate::perception::scene::Scene;
use crate::status::Contribution;

/// Parameters of the `ttc-brake` assist (see the [`baseline`](crate::baseline) module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TtcBrake {
    /// Brake when a beam's time to collision falls below this, s (default 0.4).
    pub ttc_threshold_s: Real,
    /// Time constant of the low pass on the differenced range rate, s (default 0.1: a few
    /// GP2Y0A21 samples).
    pub rate_filter_s: Real,
}

impl TtcBrake {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: TtcBrake = TtcBrake {
        ttc_threshold_s: 0.4,
        rate_filter_s: 0.1,
    };
}

impl Default for TtcBrake {
    fn default() -> Self {
        TtcBrake::DEFAULT
    }
}

impl TtcBrake {
    /// Checks the field.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming `ttc_brake.ttc_threshold_s`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fields = [
            ("ttc_brake.ttc_threshold_s", self.ttc_threshold_s),
            ("ttc_brake.rate_filter_s", self.rate_filter_s),
        ];
        check_fields(&fields, &[])?;
        for (field, v) in fields {
            if v > 10.0 {
                return Err(ConfigError::Setting {
                    field,
                    problem: Problem::TooLarge,
                });
            }
        }
        Ok(())
    }

    /// The smallest time to collision over the beams, s, and its sensor (infinite if no
    /// beam closes).
    pub(crate) fn ttc_s(&self, inputs: &Inputs) -> (Real, Option<usize>) {
        let mut best = (Real::INFINITY, None);
        for (i, beam) in inputs.beams.iter().enumerate() {
            let Some(b) = *beam else { continue };
            let closing = (inputs.speed_mps * b.cos_beam).max(-b.range_rate_mps);
            if closing > 0.0 {
                let t = b.distance_m / closing;
                if t < best.0 {
                    best = (t, Some(i));
                }
            }
        }
        best
    }

    pub(crate) fn decide(&self, inputs: &Inputs) -> Verdict {
        let (t, responsible) = self.ttc_s(inputs);
        let brake_n = if t < self.ttc_threshold_s {
            inputs.brake_max_n
        } else {
            0.0
        };
        Verdict {
            steer_rad: inputs.steer_op_rad,
            brake_n,
            responsible: responsible.filter(|_| brake_n > 0.0),
        }
    }
}

impl Decide for TtcBrake {
    fn range_rate_filter_s(&self) -> Option<Real> {
        Some(self.rate_filter_s)
    }

    fn decide(
        &self,
        scene: &Scene<'_>,
        request: &Request,
        shares: &mut [Contribution],
    ) -> Decision {
        decide_on(scene, request, shares, |inputs| {
            TtcBrake::decide(self, inputs)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::baseline::common::tests_support::inputs;
    use crate::perception::beam::Beam;

    #[test]
    fn brakes_fully_just_below_its_threshold_and_not_above() {
        let b = TtcBrake::DEFAULT;
        let cos45 = crate::real::consts::FRAC_1_SQRT_2;
        // A beam at 45 degrees reading 0.2 m; at 0.5 m/s it closes at 0.354 m/s: 0.566 s.
        let beam = |distance_m, cos_beam| {
            Some(Beam {
                distance_m,
                cos_beam,
                range_rate_mps: 0.0,
            })
        };
        let beams = [beam(0.2, cos45), beam(0.05, 0.0)];
        let mut i = inputs(&[], 0.0, 0.6, 0.5);
        i.beams = &beams;
        let (t, who) = b.ttc_s(&i);
        assert!((t - 0.2 / (0.5 * cos45)).abs() < 1e-12);
        assert_eq!(who, Some(0), "a beam square to the motion never closes");
        let at = TtcBrake {
            ttc_threshold_s: t,
            ..b
        };
        assert_eq!(at.decide(&i).brake_n, 0.0, "at the threshold: no brake");
        let above = TtcBrake {
            ttc_threshold_s: t + 1e-9,
            ..b
        };
        let v = above.decide(&i);
        assert_eq!((v.brake_n, v.steer_rad, v.responsible), (3.0, 0.0, Some(0)));
        // Reversing, nothing ahead closes.
        i.speed_mps = -0.5;
        assert_eq!(above.decide(&i).brake_n, 0.0);
        // A side beam whose range falls at 0.5 m/s: 0.1 s to go.
        let side = [Some(Beam {
            distance_m: 0.05,
            cos_beam: 0.0,
            range_rate_mps: -0.5,
        })];
        i.beams = &side;
        assert!((b.ttc_s(&i).0 - 0.1).abs() < 1e-12);
    }
}
