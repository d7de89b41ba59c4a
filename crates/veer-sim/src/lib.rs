//! veer-sim: the paper's robot in simulation.
//!
//! World frame: `x`, `y` in metres, heading counter-clockwise from the world `x` axis.
//! Body frame: `u_x` forward, `u_y` to the left, yaw rate counter-clockwise, wheel angle
//! positive to the left (paper eq. 3-10, frames as in the paper's notes).

pub mod episode;
pub mod geometry;
pub mod lidar;
pub mod map;
pub mod odometry;
pub mod operator;
pub mod robot;
pub mod scenario;
pub mod sensor;
pub mod sim;
pub mod vehicle;
