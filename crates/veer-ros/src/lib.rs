//! # veer-ros
//!
//! veer on ROS 2 with no ROS installation, over the pure-Rust RustDDS middleware
//! (`ros2-client`):
//!
//! - [`node`]: `veer ros`, the assist as a node between the operator's command and the base,
//!   in the manner of Nav2's `collision_monitor`: ranges and odometry in, the filtered
//!   command, its state and `/diagnostics` out, parameters through the parameter services,
//!   a `std_srvs/SetBool` toggle;
//! - [`simros`]: `veer sim-ros`, the simulator as a ROS 2 robot;
//! - [`record`]: rosbag2-compatible MCAP of the node's topics; [`bag`] replays one through
//!   the assist offline and scores it (`veer bag`);
//! - [`filter`]: one control cycle between ROS messages, shared by the node and the replay;
//! - [`service`]: a service call with a deadline (for test peers and tools);
//! - [`msg`], [`mapping`], [`params`], [`net`]: message layouts, the command mapping, the
//!   parameters and the network settings.
//!
//! Frames and signs as everywhere in veer: body `x` forward, `y` left, angles positive to
//! the left, speeds forward positive, SI units.

pub mod bag;
pub mod filter;
pub mod mapping;
pub mod msg;
pub mod net;
pub mod node;
pub mod params;
pub mod record;
pub mod service;
pub mod simros;
