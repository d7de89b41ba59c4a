//! The assist on a (pretend) robot: the four `hal` traits implemented the way a board
//! support crate would (range sensors, the operator's radio, the wheel encoder, servo and
//! motor, a wrapping 1 MHz timer), and a control loop that calls `Assist::run_cycle` at
//! 50 Hz, as firmware would.
//! The "board" is a stand-in: a wall on the right comes 1 cm nearer every cycle, and the
//! radio stops delivering the operator's commands after one second.
//!
//! Run: `cargo run -p veer-assist --example on_a_robot`. It asserts what it shows: the
//! assist steers away from the wall, and once the commands go stale it brakes the robot to
//! rest and holds it there.
use core::convert::Infallible;
use veer_assist::hal::{
    Actuators, Clock, ErrorType, Odometry, OperatorInput, RangeSensors, Uptime,
};
use veer_assist::{Active, AssistOutput, OperatorCommand, Reading};

/// The IR sensors on one ADC scan. A real board converts each channel's voltage to metres
/// with the sensor's curve (the `veer-io` crate does); a failed scan is an error.
struct IrSensors {
    wall_right_m: f64,
}

/// What the pretend ADC driver reports when a scan fails.
#[derive(Debug)]
struct AdcTimeout;

impl ErrorType for IrSensors {
    type Error = AdcTimeout;
}

impl RangeSensors for IrSensors {
    fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), AdcTimeout> {
        // The preset's order: left front, left rear, right front, right rear.
        for (i, r) in out.iter_mut().enumerate() {
            *r = match i {
                2 | 3 => Reading::from_distance_m(self.wall_right_m),
                _ => Reading::NoReturn,
            };
        }
        Ok(())
    }
}

/// The operator's radio: the last command received, stamped on arrival.
struct Radio {
    last: OperatorCommand,
}

impl ErrorType for Radio {
    type Error = Infallible;
}

impl OperatorInput for Radio {
    fn operator_command(&mut self) -> Result<OperatorCommand, Infallible> {
        Ok(self.last)
    }
}

/// The wheel encoder.
struct Encoder {
    speed_mps: f64,
}

impl ErrorType for Encoder {
    type Error = Infallible;
}

impl Odometry for Encoder {
    fn forward_speed_mps(&mut self) -> Result<Option<f64>, Infallible> {
        Ok(Some(self.speed_mps))
    }
}

/// Servo and motor driver: what was last sent.
struct Drive {
    steer_rad: f64,
    force_n: f64,
}

impl ErrorType for Drive {
    type Error = Infallible;
}

impl Actuators for Drive {
    fn apply(&mut self, steer_rad: f64, force_n: f64) -> Result<(), Infallible> {
        self.steer_rad = steer_rad;
        self.force_n = force_n;
        Ok(())
    }
}

/// A 1 MHz timer that wraps at 2^32; started 0.5 s before its wrap, so the loop crosses it.
struct Timer(u32);

impl Clock for Timer {
    const TICKS_PER_S: u32 = 1_000_000;
    fn now_ticks(&mut self) -> u32 {
        self.0
    }
}

fn main() {
    let mut assist = veer_presets::VEER_CALIBRATED
        .build::<4>()
        .expect("a shipped preset is valid");
    let mut sensors = IrSensors { wall_right_m: 0.6 };
    let mut radio = Radio {
        last: OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.0,
            stamp_s: 0.0,
        },
    };
    let mut encoder = Encoder { speed_mps: 0.0 };
    let mut drive = Drive {
        steer_rad: 0.0,
        force_n: 0.0,
    };
    // One output buffer for the robot's lifetime: the loop allocates nothing.
    let mut out = AssistOutput::<4>::empty();
    let dt = 0.02;
    let mut timer = Timer(u32::MAX - 499_999);
    let mut uptime = Uptime::start(&mut timer);
    let mut steered_left = false;
    let mut top_speed_mps: f64 = 0.0;
    for cycle in 0..150 {
        // The timer advanced 20 ms since the last cycle (an interrupt would do this).
        if cycle > 0 {
            timer.0 = timer.0.wrapping_add(20_000);
        }
        let now_s = uptime.update(timer.now_ticks());
        assert!(
            (now_s - cycle as f64 * dt).abs() < 1e-9,
            "monotonic across the wrap"
        );
        if now_s < 1.0 {
            // The stick is centred at power-up (the assist holds the robot until it has
            // seen it so), then straight on at 0.4 N, until the radio goes quiet.
            radio.last = OperatorCommand {
                steer_rad: 0.0,
                force_n: if cycle == 0 { 0.0 } else { 0.4 },
                stamp_s: now_s,
            };
        }
        sensors.wall_right_m = (0.6 - 0.01 * cycle as f64).max(0.12);
        // The firmware's whole control step. Every read here succeeds; a failed one would
        // be replaced by its fail-safe stand-in and reported in `failed`.
        let Ok(failed) = assist.run_cycle(
            now_s,
            &mut sensors,
            &mut radio,
            &mut encoder,
            &mut drive,
            &mut out,
        );
        assert!(failed.none());
        steered_left |= drive.steer_rad > 0.0;
        top_speed_mps = top_speed_mps.max(encoder.speed_mps);
        // A crude stand-in for the robot: 1.33 kg with 1 N/(m/s) of drag.
        encoder.speed_mps += dt * (drive.force_n - encoder.speed_mps) / 1.33;
        if cycle % 25 == 0 {
            println!(
                "t = {now_s:.2} s  wall {:.2} m  speed {:.3} m/s  steer {:+.3} rad  force {:+.3} N",
                sensors.wall_right_m, encoder.speed_mps, drive.steer_rad, drive.force_n
            );
        }
    }
    assert!(top_speed_mps > 0.1, "it drove: {top_speed_mps} m/s");
    assert!(
        steered_left,
        "a near wall on the right steers the robot left"
    );
    assert!(
        out.active.contains(Active::WATCHDOG),
        "the lost radio is in the explanation: {:?}",
        out.active
    );
    assert!(
        encoder.speed_mps.abs() < 1e-3,
        "at rest after the loss: {} m/s",
        encoder.speed_mps
    );
    println!(
        "radio lost at 1.0 s: at rest ({:.4} m/s) and held; flags {:?}",
        encoder.speed_mps, out.active
    );
}
