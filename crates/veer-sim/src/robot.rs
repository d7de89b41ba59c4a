//! The simulated robot: vehicle parameters, steering servo, footprint and sensors.
//!
//! Defaults are the paper's robot (Table 1) with veer's documented assumptions for what
//! the paper does not give: a 0.26 m by 0.16 m body and the assist crate's default sensor
//! layout (two IR sensors per side).

use crate::odometry::Encoder;
use crate::sensor::{IrModel, SensorSpec};
use crate::vehicle::{SteeringActuator, VehicleParams};
use serde::{Deserialize, Serialize};
use veer_assist::preset;

/// The robot's rectangular outline, used for collisions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Footprint {
    /// Length along the body `x` axis, m. Default 0.26: the axles (0.09 m ahead of and
    /// 0.07 m behind the centre of gravity, Table 1) plus 0.05 m front and 0.04 m rear
    /// overhang for bumpers and wheels.
    pub length_m: f64,
    /// Width, m. Default 0.16 = `2 B` with the sensors on the body's edge.
    pub width_m: f64,
    /// Offset of the rectangle's centre ahead of the centre of gravity, m. Default 0.02
    /// (front edge at +0.15 m, rear edge at -0.11 m).
    pub centre_offset_m: f64,
}

impl Default for Footprint {
    fn default() -> Self {
        Footprint {
            length_m: 0.26,
            width_m: 0.16,
            centre_offset_m: 0.02,
        }
    }
}

/// Everything about the robot the simulator needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Dynamics (eq. 3-10) and drive resistance.
    pub vehicle: VehicleParams,
    /// Steering servo limits and lag.
    pub steering: SteeringActuator,
    /// Collision outline.
    pub footprint: Footprint,
    /// Range sensors, in the assist's order.
    pub sensors: Vec<SensorSpec>,
    /// Wheel encoders, the assist's speed.
    pub odometry: Encoder,
}

/// Names of the default sensors: left front, left rear, right front, right rear.
pub const DEFAULT_SENSOR_NAMES: [&str; 4] = ["lf", "lr", "rf", "rr"];

impl Default for Robot {
    fn default() -> Self {
        let mounts = preset::paper_table1().sensors.map(|s| s.mount);
        Robot {
            vehicle: VehicleParams::default(),
            steering: SteeringActuator::default(),
            footprint: Footprint::default(),
            sensors: mounts
                .iter()
                .zip(DEFAULT_SENSOR_NAMES)
                .map(|(&mount, name)| SensorSpec {
                    name: name.to_string(),
                    mount,
                    model: IrModel::default(),
                })
                .collect(),
            odometry: Encoder::default(),
        }
    }
}
