//! Build the paper's Table 1 preset, put a wall near the robot's right side, and check that
//! the assist steers left and brakes. Run: `cargo run -p veer-assist --example wall_on_the_right`.
use veer_assist::{OperatorCommand, Reading, preset};

fn main() {
    let mut assist = preset::PAPER_TABLE1
        .build::<4>()
        .expect("Table 1 is a valid preset");
    // Operator drives straight at 0.4 N; the robot moves at 0.3 m/s.
    let operator = OperatorCommand {
        steer_rad: 0.0,
        force_n: 0.4,
        stamp_s: 0.0,
    };
    // Sensor order: left front, left rear, right front, right rear.
    // A wall 0.15 m from the right sensors, nothing within 0.8 m on the left.
    let readings = [
        Reading::NoReturn,
        Reading::NoReturn,
        Reading::Distance(0.15),
        Reading::Distance(0.15),
    ];
    // The assist starts held until it sees a centred stick: one cycle with it first.
    assist.step(-0.01, &OperatorCommand::idle(-0.01), &readings, 0.3);
    let out = assist.step(0.0, &operator, &readings, 0.3);

    for (i, c) in out.contributions().iter().enumerate() {
        println!(
            "sensor {i}: steer {:+.5} rad, brake {:.3} N ({:?})",
            c.steer_rad, c.brake_n, c.status
        );
    }
    println!(
        "command: steer {:+.5} rad, force {:+.3} N",
        out.steer_rad, out.force_n
    );
    assert!(out.steer_rad > 0.0, "a wall on the right must steer left");
    assert!(out.force_n < operator.force_n, "a near wall must brake");
    assert!(out.brake_n > 0.0);
}
