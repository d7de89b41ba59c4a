//! What the robot provides, as traits: the assist's view of the hardware, in the style of
//! `embedded-hal` 1.0 (an associated error type per driver, fallible calls, no allocation).
//!
//! A board support crate implements these for its ADC scan, radio, encoder timer, servo
//! and motor driver; veer's simulator implements them for the simulated robot.
//! [`Assist::run_cycle`] is the same call on both, so the controller cannot tell simulation
//! from hardware. What a failed read does is decided here, once, fail-safe:
//!
//! - ranges: a failed scan makes every sensor a [`FaultKind::Hardware`] fault this cycle
//!   (the fault policy decides; see [`FaultPolicy`](crate::FaultPolicy));
//! - operator: a failed read is a command that never arrived: the watchdog sees a stale
//!   command, brakes the robot to rest and holds it until a fresh neutral one;
//! - odometry: a failed or missing measurement is invalid odometry: a latched stop that
//!   brakes against the last valid speed;
//! - actuators: the one error the assist cannot act on; [`Assist::run_cycle`] returns it,
//!   and the board must then cut the drive (its last line of defence).
//!
//! Time on a board is a free-running tick counter: [`Clock`] reads it and [`Uptime`]
//! turns its wrapping 32-bit count into the seconds [`Assist::run_cycle`] takes.

use crate::assist::Assist;
use crate::assist::output::AssistOutput;
use crate::operator::OperatorCommand;
use crate::reading::{FaultKind, Reading};
use crate::real::Real;

/// The error type of a driver (as `embedded_hal::digital::ErrorType`). Use
/// [`core::convert::Infallible`] for a driver that cannot fail.
pub trait ErrorType {
    /// What a failed call reports.
    type Error: core::fmt::Debug;
}

/// Side range sensors, read all at once (one ADC scan of every channel).
pub trait RangeSensors: ErrorType {
    /// Fills `out` with one reading per sensor, in the assist's configuration order
    /// (`out.len()` is the assist's sensor count). Convert volts to metres before (the
    /// `veer-io` crate does for the Sharp GP2Y0A21); report a sensor you know is bad as
    /// [`Reading::Fault`].
    ///
    /// # Errors
    /// The scan failed as a whole (bus error, conversion timeout).
    fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), Self::Error>;
}

/// The operator's input device.
pub trait OperatorInput: ErrorType {
    /// The latest command, stamped (in the seconds of [`Assist::run_cycle`]) with the time
    /// it was received, not the time it is read: the watchdog judges its age.
    ///
    /// # Errors
    /// The device could not be read.
    fn operator_command(&mut self) -> Result<OperatorCommand, Self::Error>;
}

/// Forward speed from odometry (the paper's 500 PPR wheel encoders).
pub trait Odometry: ErrorType {
    /// Forward speed `u_x`, m/s, forward positive; `Ok(None)` if there is no measurement
    /// this cycle (an encoder window not yet complete, a sample lost).
    ///
    /// # Errors
    /// The encoder could not be read.
    fn forward_speed_mps(&mut self) -> Result<Option<Real>, Self::Error>;
}

/// Steering servo and drive motor.
pub trait Actuators: ErrorType {
    /// Applies a steering angle (radians, positive left) and a rear drive force (newtons,
    /// forward positive; braking is a force against the motion).
    ///
    /// # Errors
    /// The command did not reach the servo or the motor driver.
    fn apply(&mut self, steer_rad: Real, force_n: Real) -> Result<(), Self::Error>;
}

/// Which inputs of a cycle failed (and were replaced by their fail-safe stand-ins).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InputFailures {
    /// The range scan failed: every sensor was a fault.
    pub ranges: bool,
    /// The operator's device failed: the command counted as never received.
    pub operator: bool,
    /// Odometry failed or had no measurement: invalid odometry.
    pub odometry: bool,
}

impl InputFailures {
    /// Whether every input was read.
    pub const fn none(&self) -> bool {
        !(self.ranges || self.operator || self.odometry)
    }
}

impl<const N: usize> Assist<N> {
    /// One control cycle on a robot at `now_s` (seconds on the board's clock, as
    /// [`Uptime`] gives them): read the sensors, the operator and the speed, step the law,
    /// apply the command, and leave the explanation in `out` (overwritten whole; keep one
    /// buffer for the robot's lifetime). No allocation. Failed reads are replaced by their
    /// fail-safe stand-ins (module docs) and reported.
    ///
    /// # Errors
    /// The actuators' error: the command was computed (it is in `out`) but not applied.
    // Out of line, so that instruction counts per cycle (scripts/cycle-instructions.sh)
    // find it whatever its caller.
    #[inline(never)]
    pub fn run_cycle<A: Actuators>(
        &mut self,
        now_s: Real,
        sensors: &mut impl RangeSensors,
        operator: &mut impl OperatorInput,
        odometry: &mut impl Odometry,
        actuators: &mut A,
        out: &mut AssistOutput<N>,
    ) -> Result<InputFailures, A::Error> {
        let mut failed = InputFailures::default();
        let n = self.len();
        let mut readings = [Reading::NoReturn; N];
        if sensors.read_ranges(&mut readings[..n]).is_err() {
            failed.ranges = true;
            readings = [Reading::Fault(FaultKind::Hardware); N];
        }
        let command = operator.operator_command().unwrap_or_else(|_| {
            failed.operator = true;
            OperatorCommand::idle(Real::NEG_INFINITY)
        });
        let speed = match odometry.forward_speed_mps() {
            Ok(Some(v)) => v,
            _ => {
                failed.odometry = true;
                Real::NAN
            }
        };
        self.step_into(now_s, &command, &readings[..n], speed, out);
        actuators.apply(out.steer_rad, out.force_n)?;
        Ok(failed)
    }
}

/// A free-running hardware counter (a timer peripheral), counting up and wrapping at
/// 2^32.
pub trait Clock {
    /// Counts per second (for example 1_000_000 for a 1 MHz timer: it wraps every 71.6
    /// min, which [`Uptime`] follows).
    const TICKS_PER_S: u32;
    /// The counter now.
    fn now_ticks(&mut self) -> u32;
}

/// Seconds since start from a wrapping 32-bit tick counter, read at least once per wrap
/// (every control cycle does). Differences are taken modulo 2^32 and summed in 64 bits, so
/// the time is monotonic however often the counter wraps.
///
/// In the f32 build the seconds' resolution coarsens with uptime `T` as about
/// `T * 2^-24`: 0.2 ms after an hour, 2 ms after ten; against a 10 ms cycle and the
/// watchdog's 0.25 s that is plenty for a day's run. Build a new [`Uptime`] (and
/// [`Assist::reset`]) at a standstill to start over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Uptime {
    last: u32,
    total: u64,
    ticks_per_s: u32,
}

impl Uptime {
    /// Starts counting at the counter value `ticks`, `ticks_per_s` counts per second (at
    /// least 1).
    pub const fn new(ticks: u32, ticks_per_s: u32) -> Uptime {
        Uptime {
            last: ticks,
            total: 0,
            ticks_per_s: if ticks_per_s == 0 { 1 } else { ticks_per_s },
        }
    }

    /// Starts counting on `clock` now.
    pub fn start<C: Clock>(clock: &mut C) -> Uptime {
        Uptime::new(clock.now_ticks(), C::TICKS_PER_S)
    }

    /// Advances to the counter value `ticks` (less than one wrap after the last) and
    /// returns the seconds since start.
    pub fn update(&mut self, ticks: u32) -> Real {
        self.total += ticks.wrapping_sub(self.last) as u64;
        self.last = ticks;
        self.seconds(self.total)
    }

    /// The seconds since start of an earlier counter value `ticks` (at most one wrap
    /// before the last [`Uptime::update`]), for stamping a command on arrival.
    pub fn at(&self, ticks: u32) -> Real {
        let back = self.last.wrapping_sub(ticks) as u64;
        self.seconds(self.total.saturating_sub(back))
    }

    fn seconds(&self, total: u64) -> Real {
        let rate = self.ticks_per_s as u64;
        (total / rate) as Real + (total % rate) as Real / rate as Real
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;

    #[test]
    fn uptime_follows_the_counter_across_wraps() {
        let mut u = Uptime::new(u32::MAX - 499, 1000);
        assert_eq!(u.update(u32::MAX - 499), 0.0);
        assert_eq!(u.update(500), 1.0); // across the wrap: 1000 ticks
        assert_eq!(u.at(0), 0.5);
        // three whole wraps, read once per cycle of 2^30 ticks
        for k in 1..=12u64 {
            let t = u.update((500 + k * (1 << 30)) as u32);
            assert_eq!(t, 1.0 + (k * (1 << 30)) as Real / 1000.0);
        }
        assert_eq!(
            Uptime::new(7, 0).update(9),
            2.0,
            "a zero rate counts as one per second"
        );
    }

    struct Scan(Result<[Reading; 4], ()>);
    impl ErrorType for Scan {
        type Error = ();
    }
    impl RangeSensors for Scan {
        fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), ()> {
            let r = self.0?;
            out.copy_from_slice(&r[..out.len()]);
            Ok(())
        }
    }
    struct Radio(Result<OperatorCommand, ()>);
    impl ErrorType for Radio {
        type Error = ();
    }
    impl OperatorInput for Radio {
        fn operator_command(&mut self) -> Result<OperatorCommand, ()> {
            self.0
        }
    }
    struct Encoder(Result<Option<Real>, ()>);
    impl ErrorType for Encoder {
        type Error = ();
    }
    impl Odometry for Encoder {
        fn forward_speed_mps(&mut self) -> Result<Option<Real>, ()> {
            self.0
        }
    }
    struct Motor(Option<(Real, Real)>);
    impl ErrorType for Motor {
        type Error = Infallible;
    }
    impl Actuators for Motor {
        fn apply(&mut self, steer_rad: Real, force_n: Real) -> Result<(), Infallible> {
            self.0 = Some((steer_rad, force_n));
            Ok(())
        }
    }

    fn cycle(scan: Scan, radio: Radio, enc: Encoder) -> (InputFailures, AssistOutput<4>, Motor) {
        let mut a = crate::preset::PAPER_TABLE1.build::<4>().unwrap();
        let mut out = AssistOutput::empty();
        let mut motor = Motor(None);
        // armed by a neutral stick at rest, as after power-up
        let idle = OperatorCommand::idle(0.98);
        let free = [Reading::NoReturn; 4];
        let (mut s0, mut r0, mut e0) = (Scan(Ok(free)), Radio(Ok(idle)), Encoder(Ok(Some(0.0))));
        a.run_cycle(0.98, &mut s0, &mut r0, &mut e0, &mut motor, &mut out)
            .unwrap();
        // one healthy cycle first: the robot moves forward at 0.3 m/s (the stop brakes
        // against the last valid speed)
        let op = OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.5,
            stamp_s: 0.99,
        };
        let free = [Reading::NoReturn; 4];
        let (mut s0, mut r0, mut e0) = (Scan(Ok(free)), Radio(Ok(op)), Encoder(Ok(Some(0.3))));
        a.run_cycle(0.99, &mut s0, &mut r0, &mut e0, &mut motor, &mut out)
            .unwrap();
        let (mut scan, mut radio, mut enc) = (scan, radio, enc);
        let f = a
            .run_cycle(1.0, &mut scan, &mut radio, &mut enc, &mut motor, &mut out)
            .unwrap();
        (f, out, motor)
    }

    #[test]
    fn every_failed_read_ends_in_braking_and_is_reported() {
        let op = OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.5,
            stamp_s: 1.0,
        };
        let free = [Reading::NoReturn; 4];
        let (f, out, motor) = cycle(Scan(Ok(free)), Radio(Ok(op)), Encoder(Ok(Some(0.3))));
        assert!(f.none());
        assert_eq!(motor.0, Some((0.0, 0.5)), "healthy: the operator's command");
        assert_eq!((out.steer_rad, out.force_n), (0.0, 0.5));
        for (scan, radio, enc, which) in [
            (
                Scan(Ok(free)),
                Radio(Err(())),
                Encoder(Ok(Some(0.3))),
                "operator",
            ),
            (Scan(Ok(free)), Radio(Ok(op)), Encoder(Ok(None)), "odometry"),
            (Scan(Ok(free)), Radio(Ok(op)), Encoder(Err(())), "odometry"),
        ] {
            let (f, out, motor) = cycle(scan, radio, enc);
            assert!(!f.none(), "{which}");
            assert_eq!(f.operator, which == "operator");
            assert_eq!(f.odometry, which == "odometry");
            let (_, force) = motor.0.unwrap();
            assert!(force < 0.0 && out.brake_n > 0.0, "{which}: {force}");
        }
        // a failed scan: every sensor a fault, the fault policy (an obstacle at minimum
        // range on every side) brakes
        let (f, out, _) = cycle(Scan(Err(())), Radio(Ok(op)), Encoder(Ok(Some(0.3))));
        assert!(f.ranges && !f.operator && !f.odometry);
        assert!(out.force_n < 0.5 && out.brake_n > 0.0, "{out:?}");
    }
}
