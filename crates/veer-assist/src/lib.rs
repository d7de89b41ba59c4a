#![no_std]
#![forbid(unsafe_code)]
//! # veer-assist
//!
//! The collision-avoidance assist of Uchiyama, Dewi and Sano for a human-driven,
//! front-steered, rear-driven robot with side range sensors: the operator's steering plus a
//! correction away from near walls (eq. 11), the operator's drive force less a braking force
//! that grows as walls come nearer (eq. 12), each sensor's effect shaped by a law of
//! distance (eq. 13-14 or 28-29), behind a fail-safe layer: a watchdog that stops the robot
//! when the operator's command goes stale and holds it at start until the stick has been
//! neutral, a latched stop for faults and invalid odometry, and a guard against implausible
//! range jumps (dropouts, IR fold-back).
//!
//! `no_std`, no allocation, no `unsafe`, `libm` only: the same code runs on a
//! microcontroller and in veer's simulator. No public function panics, whatever it is given.
//!
//! Frames and signs: body `x` forward, `y` left; steering positive to the left; force
//! forward positive; distances in metres from each sensor along its beam.
//!
//! Besides the paper's law (`Law::Shaped`) and veer's own ([`Lookahead`]), the
//! `baseline` module (feature `baselines`, on by default) holds the assists people use
//! today (stop and slowdown zones, a time-to-collision brake, a control-barrier-function
//! filter, a dynamic window), behind the same fail-safe layer, for comparison
//! (`veer benchmark`). Firmware that runs one law can leave them out with
//! `default-features = false`.
//!
//! Each step is a pipeline: the operator's command through the watchdog (gate), each
//! reading through the range guard and the fault policy (guard), the guarded distances as
//! a scene of wall points (perceive, for the laws that read points), the law (decide), the
//! authority cap and the steering limit (limit), and braking against the motion (brake).
//!
//! What it leaves out: reading the hardware (implement the [`hal`] traits) and filtering
//! sensor noise.
//!
//! # Example
//! ```
//! use veer_assist::{preset, OperatorCommand, Reading};
//! let mut assist = preset::PAPER_TABLE1.build::<4>().unwrap();
//! // It starts held: a neutral stick arms it.
//! assist.step(0.99, &OperatorCommand::idle(0.99), &[Reading::NoReturn; 4], 0.0);
//! let op = OperatorCommand { steer_rad: 0.0, force_n: 0.5, stamp_s: 1.0 };
//! let out = assist.step(1.0, &op, &[Reading::NoReturn; 4], 0.3);
//! assert_eq!((out.steer_rad, out.force_n), (0.0, 0.5)); // free space: the operator's command
//! ```

// The layout, bottom up (a module imports only modules below it; DESIGN.md, "Why is
// veer-assist laid out by concern?"):
// - shared types: `real`, `error`, `param`, `reading`, `operator`, `mount`, `body`, `status`,
//   `limits`, `lookahead_params` (the law's parameters, which perception reads too);
// - `perception`: beams, hits, the dead-reckoned memory, fold-back carrying, bridging, the
//   lane; one `Scene` per step;
// - `law`: the paper's law (`shaping`, `paper`), veer's (`lookahead`), the baselines, each a
//   `Decide`; `Law` says which;
// - `settings`, then `safety`: watchdog, latch, range guard, degraded mode;
// - `assist`: the pipeline gate, guard, perceive, decide, limit, brake;
// - `hal`, `preset`, then `scan` (a laser scan read as sensors through `hal`).
mod assist;
mod body;
mod error;
pub mod hal;
mod law;
mod limits;
mod lookahead_params;
mod mount;
mod operator;
pub mod param;
mod perception;
pub mod preset;
mod reading;
mod real;
mod safety;
pub mod scan;
mod settings;
mod status;

pub use assist::Assist;
pub use assist::Deadlock;
pub use assist::output::AssistOutput;
pub use body::Footprint;
pub use error::{ConfigError, Problem};
pub use law::Law;
#[cfg(feature = "baselines")]
pub use law::baseline;
#[cfg(feature = "baselines")]
pub use law::baseline::{Barrier, SpeedMapping, TtcBrake, Window, Zones};
pub use law::lookahead::Lookahead;
pub use law::paper::SensorConfig;
pub use law::path::PathCheck;
pub use law::shaping::Shaping;
pub use limits::Limits;
pub use mount::{PAPER_RANGE_M, SensorMount, Side};
pub use operator::{Joystick, OnOff, OperatorCommand, Stick};
pub use perception::lane::SideWall;
pub use perception::scene::MEMORY_POINTS;
pub use reading::{FaultKind, Reading};
pub use real::{Real, consts};
pub use settings::{DegradedMode, FaultPolicy, RangeGuard, Settings, WATCHDOG_TIMEOUT_MAX_S};
pub use status::{Active, Contribution, SensorStatus};
