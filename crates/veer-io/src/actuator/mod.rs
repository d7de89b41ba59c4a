//! Actuator adapters: the assist's wheel angle (rad, positive left) and rear drive force
//! (N, forward positive) as the commands hardware takes, and back.
//!
//! - [`Servo`]: a steering servo's pulse width, µs.
//! - [`DcMotor`]: a brushed DC drive motor's PWM duty in `[-1, 1]`, through the motor's
//!   electrical model at the measured wheel speed.
//! - [`VelocityBase`]: a base with its own speed controller, which takes a speed
//!   set-point, m/s.
//!
//! Each has a `const` configuration with a documented example value, a `validate`, a
//! forward mapping that never panics and gives a documented safe output for a non-finite
//! input, and the mapping back (the force or angle a command gives), which returns NaN
//! for a non-finite input (nothing is known then).
//!
//! What it leaves out: the PWM and pulse timers, and the motor's inductance and friction
//! (a DC motor's electrical time constant is about a millisecond, well inside a 10 ms
//! control period; friction is the vehicle model's).

pub mod dc_motor;
pub mod servo;
pub mod velocity_base;

pub use dc_motor::{DcMotor, Duty};
pub use servo::{Direction, Servo};
pub use velocity_base::VelocityBase;
