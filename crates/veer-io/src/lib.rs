#![no_std]
#![forbid(unsafe_code)]
//! # veer-io
//!
//! Hardware adapters between a robot's electronics and the assist: what a board support
//! crate needs to implement [`veer_assist::hal`](https://docs.rs/veer-assist) on a real
//! robot with Sharp GP2Y0A21 infrared range sensors, a steering servo and a DC drive motor
//! (or a base that takes speed set-points).
//!
//! - [`ir`]: ADC volts to metres ([`ir::InverseModel`], the datasheet-typical curve as
//!   [`ir::InverseModel::GP2Y0A21_TYPICAL`], or a measured [`ir::Table`]), fold-back
//!   flagging ([`ir::FoldDetector`]), a median-of-three filter ([`ir::Median3`]), fresh
//!   sample detection for a sensor slower than the control loop ([`ir::FreshDetector`]),
//!   and the calibration fit ([`ir::fit`]).
//! - [`actuator`]: the assist's wheel angle and drive force as a servo pulse
//!   ([`actuator::Servo`]), a PWM duty through a DC motor model ([`actuator::DcMotor`]),
//!   or a speed set-point ([`actuator::VelocityBase`]), and back.
//!
//! `no_std`, no allocation, no `unsafe`, `libm` only. No public function panics, whatever
//! it is given; a non-finite input gives the output each item documents as safe.
//!
//! Distances follow the assist's convention: metres along the beam, `+inf` for no return,
//! NaN for a fault (`veer_assist::Reading::from_distance_m` classifies them).
//!
//! What it leaves out: the ADC, PWM and timer drivers themselves (the numbers in and out
//! are volts, microseconds, duty and seconds), and any knowledge of the assist (this crate
//! does not depend on `veer-assist`).
//!
//! # Example
//! ```
//! use veer_io::ir::{Curve, InverseModel};
//! let ir = InverseModel::GP2Y0A21_TYPICAL;
//! assert!((ir.distance_m(1.277) - 0.20).abs() < 0.001);
//! assert_eq!(ir.distance_m(0.2), f64::INFINITY); // below the 80 cm voltage: no return
//! ```

// Tests may use std (formatting, float helpers); the library itself never does.
#[cfg(test)]
extern crate std;

pub mod actuator;
pub mod error;
pub mod ir;

pub use error::ConfigError;

/// `x` limited to `[lo, hi]`. Unlike `f64::clamp` it never panics (a configuration with
/// `lo > hi` gives `hi`); a NaN `x` gives NaN.
pub(crate) fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() { x } else { x.max(lo).min(hi) }
}
