//! What the robot provides, as traits: the assist's view of the hardware.
//!
//! A board support crate implements these for its ADC, servo and motor driver; veer's
//! simulator implements them for the simulated robot. [`Assist::run_cycle`] is the same
//! call on both, so the controller cannot tell simulation from hardware.

use crate::assist::{Assist, AssistOutput};
use crate::operator::OperatorCommand;
use crate::reading::Reading;

/// Side range sensors, read in the assist's configuration order.
pub trait RangeSensors {
    /// Reads sensor `index` (0-based). Called once per sensor and cycle.
    fn read_range(&mut self, index: usize) -> Reading;
}

/// The operator's input device.
pub trait OperatorInput {
    /// The latest command, stamped with the time it was read.
    fn operator_command(&mut self) -> OperatorCommand;
}

/// Forward speed from odometry (the paper's 500 PPR wheel encoders).
pub trait Odometry {
    /// Forward speed `u_x`, m/s.
    fn forward_speed_mps(&mut self) -> f64;
}

/// Steering servo and drive motor.
pub trait Actuators {
    /// Applies a steering angle (radians, positive left) and a rear drive force (newtons,
    /// forward positive).
    fn apply(&mut self, steer_rad: f64, force_n: f64);
}

impl<const N: usize> Assist<N> {
    /// One control cycle on a robot: read the sensors, the operator and the speed, step the
    /// law, apply the command, and leave the explanation in `out` (overwritten whole; keep
    /// one buffer for the robot's lifetime). No allocation.
    pub fn run_cycle(
        &mut self,
        now_s: f64,
        sensors: &mut impl RangeSensors,
        operator: &mut impl OperatorInput,
        odometry: &mut impl Odometry,
        actuators: &mut impl Actuators,
        out: &mut AssistOutput<N>,
    ) {
        let mut readings = [Reading::NoReturn; N];
        for (i, r) in readings.iter_mut().enumerate().take(self.len()) {
            *r = sensors.read_range(i);
        }
        let command = operator.operator_command();
        let speed = odometry.forward_speed_mps();
        self.step_into(now_s, &command, &readings[..self.len()], speed, out);
        actuators.apply(out.steer_rad, out.force_n);
    }
}
