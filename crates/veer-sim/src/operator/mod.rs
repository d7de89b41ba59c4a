//! Operators: who drives the simulated robot. An operator sees each observation and
//! returns a command, as a person with a joystick would.
//!
//! This module has the simple ones: a constant command and the paper's worst-case on/off
//! operator. [`human`] has a human-like driver (two-point visual steering, delay, noise,
//! lapses, a joystick read by an ADC) and [`replay`] plays a recorded drive back from CSV.

use crate::sim::Observation;
use veer_assist::OperatorCommand;

pub mod human;
pub mod replay;

pub use human::{Human, HumanParams};
pub use replay::{Replay, ReplayError};

/// Something that drives: one command per control step.
pub trait Operator: Send {
    /// Prepares for a new run; `seed` drives any randomness the operator has.
    fn reset(&mut self, seed: u64) {
        let _ = seed;
    }

    /// The command for the coming control step, given what can be observed now. The
    /// command's `stamp_s` should be `obs.t_s`.
    fn command(&mut self, obs: &Observation) -> OperatorCommand;
}

/// The same steering and force at every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constant {
    /// Steering, rad, positive to the left.
    pub steer_rad: f64,
    /// Force, N, forward positive.
    pub force_n: f64,
}

impl Operator for Constant {
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        OperatorCommand {
            steer_rad: self.steer_rad,
            force_n: self.force_n,
            stamp_s: obs.t_s,
        }
    }
}

/// The paper's worst case (Experiments, case 2), from the assist crate: forward force on,
/// no steering; as an [`Operator`] it switches off once the robot is in the goal region.
pub use veer_assist::OnOff;

impl Operator for OnOff {
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        OnOff::command(self, !obs.in_goal, obs.t_s)
    }
}
