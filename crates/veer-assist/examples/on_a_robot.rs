//! The assist on a (pretend) robot: the four `hal` traits implemented the way a board
//! support crate would (range sensors, the operator's radio, the wheel encoder, servo and
//! motor), and a control loop that calls `Assist::run_cycle` at 50 Hz, as firmware would.
//! The "board" is a stand-in: a wall on the right comes 1 cm nearer every cycle, and the
//! radio stops delivering the operator's commands after one second.
//!
//! Run: `cargo run -p veer-assist --example on_a_robot`. It asserts what it shows: the
//! assist steers away from the wall, and once the commands go stale it brakes the robot to
//! rest and holds it there.
use veer_assist::hal::{Actuators, Odometry, OperatorInput, RangeSensors};
use veer_assist::{Active, AssistOutput, OperatorCommand, Reading, preset};

/// The IR sensors. A real board reads an ADC and turns the voltage into a distance with
/// the sensor's curve; a failed conversion is `Reading::Fault`, no echo `Reading::NoReturn`.
struct IrSensors {
    wall_right_m: f64,
}

impl RangeSensors for IrSensors {
    fn read_range(&mut self, index: usize) -> Reading {
        // The preset's order: left front, left rear, right front, right rear.
        match index {
            2 | 3 => Reading::Distance(self.wall_right_m),
            _ => Reading::NoReturn,
        }
    }
}

/// The operator's radio: the last command received, stamped on arrival.
struct Radio {
    last: OperatorCommand,
}

impl OperatorInput for Radio {
    fn operator_command(&mut self) -> OperatorCommand {
        self.last
    }
}

/// The wheel encoder.
struct Encoder {
    speed_mps: f64,
}

impl Odometry for Encoder {
    fn forward_speed_mps(&mut self) -> f64 {
        self.speed_mps
    }
}

/// Servo and motor driver: what was last sent.
struct Drive {
    steer_rad: f64,
    force_n: f64,
}

impl Actuators for Drive {
    fn apply(&mut self, steer_rad: f64, force_n: f64) {
        self.steer_rad = steer_rad;
        self.force_n = force_n;
    }
}

fn main() {
    let mut assist = preset::veer_calibrated()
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
    let mut steered_left = false;
    for cycle in 0..150 {
        let now_s = cycle as f64 * dt;
        if now_s < 1.0 {
            // Straight on at 0.4 N, until the radio goes quiet.
            radio.last = OperatorCommand {
                steer_rad: 0.0,
                force_n: 0.4,
                stamp_s: now_s,
            };
        }
        sensors.wall_right_m = (0.6 - 0.01 * cycle as f64).max(0.12);
        // The firmware's whole control step.
        assist.run_cycle(
            now_s,
            &mut sensors,
            &mut radio,
            &mut encoder,
            &mut drive,
            &mut out,
        );
        steered_left |= drive.steer_rad > 0.0;
        // A crude stand-in for the robot: 1.33 kg with 1 N/(m/s) of drag.
        encoder.speed_mps += dt * (drive.force_n - encoder.speed_mps) / 1.33;
        if cycle % 25 == 0 {
            println!(
                "t = {now_s:.2} s  wall {:.2} m  speed {:.3} m/s  steer {:+.3} rad  force {:+.3} N",
                sensors.wall_right_m, encoder.speed_mps, drive.steer_rad, drive.force_n
            );
        }
    }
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
