//! What the assist emits each step, and why ([`AssistOutput`]).
use crate::real::Real;

use crate::law::path::PathCheck;
use crate::status::{Active, Contribution, SensorStatus};

/// The command the assist emits, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssistOutput<const N: usize> {
    /// Steering command `delta` of eq. 11, radians, positive to the left, within
    /// `±steer_max_rad`.
    pub steer_rad: Real,
    /// Rear drive force `f_xr` of eq. 12, newtons, forward positive, within
    /// `±(drive_force_max_n + brake_force_max_n)`. The braking part acts against the
    /// motion (at rest, against the operator's push) and never drives the robot the other
    /// way; so the force exceeds `drive_force_max_n` only when it slows a reversing robot.
    pub force_n: Real,
    /// The correction added to the operator's steering after the authority cap, radians.
    pub correction_rad: Real,
    /// The braking force applied after the brake limit and standstill hold, newtons, `>= 0`,
    /// acting against the motion.
    pub brake_n: Real,
    /// Each sensor's contribution; entries at and beyond `len` are unused (whatever an
    /// earlier step left there).
    pub contributions: [Contribution; N],
    /// Number of sensors.
    pub len: usize,
    /// Limits and safety functions that were active.
    pub active: Active,
    /// The `lookahead` law's view of the path (`None` under the paper's law).
    pub path: Option<PathCheck>,
}

impl<const N: usize> AssistOutput<N> {
    /// An output with no sensor and a zero command, to be filled by [`Assist::step_into`](crate::Assist::step_into).
    pub const fn empty() -> AssistOutput<N> {
        AssistOutput {
            steer_rad: 0.0,
            force_n: 0.0,
            correction_rad: 0.0,
            brake_n: 0.0,
            contributions: [Contribution::NONE; N],
            len: 0,
            active: Active::empty(),
            path: None,
        }
    }

    /// The used part of `contributions` (never more than `N`, whatever `len` says).
    pub fn contributions(&self) -> &[Contribution] {
        &self.contributions[..self.len.min(N)]
    }
    /// Whether any sensor reading was faulted.
    pub fn any_fault(&self) -> bool {
        self.contributions()
            .iter()
            .any(|c| matches!(c.status, SensorStatus::Fault(_)))
    }
}
