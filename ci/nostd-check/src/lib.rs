//! A `no_std` static library that runs one assist step: what firmware would link.
#![no_std]

use core::panic::PanicInfo;
use veer_assist::{OperatorCommand, Reading, preset};

/// One step of the Table 1 assist with a wall at `right_m` on the right front sensor;
/// returns the steering command in radians.
#[unsafe(no_mangle)]
pub extern "C" fn veer_step_demo(right_m: f64) -> f64 {
    let Ok(mut assist) = preset::paper_table1().build::<4>() else {
        return 0.0;
    };
    let op = OperatorCommand {
        steer_rad: 0.0,
        force_n: 0.3,
        stamp_s: 0.0,
    };
    let r = [
        Reading::NoReturn,
        Reading::NoReturn,
        Reading::from_distance_m(right_m),
        Reading::NoReturn,
    ];
    assist.step(0.0, &op, &r, 0.3).steer_rad
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
