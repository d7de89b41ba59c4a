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

/// The paper's worst case (Experiments, case 2): forward force on, no steering, off once the
/// robot is in the goal region. Steering and braking are the assist's alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnOff {
    /// Force while on, N (default: eq. 31 at a 5 V stick, 0.5405 N).
    pub force_on_n: f64,
}

impl Default for OnOff {
    fn default() -> Self {
        OnOff {
            force_on_n: veer_assist::OnOff::default().force_on_n,
        }
    }
}

impl Operator for OnOff {
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        veer_assist::OnOff {
            force_on_n: self.force_on_n,
        }
        .command(!obs.in_goal, obs.t_s)
    }
}
