//! The assists people use today, on veer's sensors and actuators, for comparison with the
//! paper's law and veer's own (`veer benchmark`). Each is named after its family and keeps
//! the parameter names its users know; DESIGN.md gives each one's source and how it was
//! mapped onto a few IR ranges, a steering angle and a drive force.
//!
//! - [`Zones`]: stop and slowdown zones around the footprint and the approach mode, after
//!   Nav2's `collision_monitor`; scales the drive force, never steers.
//! - [`TtcBrake`]: per-beam time to collision, full braking below a threshold, after the
//!   F1TENTH automatic emergency brake.
//! - [`Barrier`]: a control-barrier-function safety filter, the least change of (speed,
//!   yaw rate) that keeps one barrier per reading.
//! - [`Window`]: a shared-control dynamic window: commands near the operator's, forward
//!   simulated, the best by clearance and closeness to the operator's.
//!
//! All of them see the same guarded readings as the other laws, turned into points in the
//! body frame, and sit behind the same fail-safe layer and limits.
//!
//! How a speed becomes a force ([`SpeedMapping`]): these families command a velocity; veer's
//! robot takes a drive force. The operator's push stands for the speed it leads to
//! (`top_speed_mps` at the full push); a law that allows only a lower speed takes off the
//! push in proportion, and brakes in proportion to how much faster than that the robot goes.

mod barrier;
mod common;
mod ttc;
mod window;
mod zones;

pub use barrier::Barrier;
pub use common::SpeedMapping;
pub use ttc::TtcBrake;
pub use window::Window;
pub use zones::Zones;
