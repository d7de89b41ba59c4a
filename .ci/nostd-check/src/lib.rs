//! A `no_std` static library that runs one assist step: what firmware would link.
#![no_std]

use core::panic::PanicInfo;
use veer_assist::{OperatorCommand, Reading, preset};

/// One step of the Table 1 assist with a wall at `right_m` on the right front sensor;
/// returns the steering command in radians.
#[unsafe(no_mangle)]
pub extern "C" fn veer_step_demo(right_m: f64) -> f64 {
    let Ok(mut assist) = preset::PAPER_TABLE1.build::<4>() else {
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

/// The same step in single precision (`veer-assist-f32`), from the `const` preset.
#[unsafe(no_mangle)]
pub extern "C" fn veer_step_demo_f32(right_m: f32) -> f32 {
    use veer_assist_f32 as a;
    static PRESET: a::preset::Preset = a::preset::PAPER_TABLE1;
    let Ok(mut assist) = PRESET.build::<4>() else {
        return 0.0;
    };
    let op = a::OperatorCommand {
        steer_rad: 0.0,
        force_n: 0.3,
        stamp_s: 0.0,
    };
    let r = [
        a::Reading::NoReturn,
        a::Reading::NoReturn,
        a::Reading::from_distance_m(right_m),
        a::Reading::NoReturn,
    ];
    assist.step(0.0, &op, &r, 0.3).steer_rad
}

/// The board's core on one frame: decodes `frame` (COBS, delimiter excluded), runs a
/// cycle at `now_s` and encodes the answer into `out`; returns its length (0 on a bad frame).
#[unsafe(no_mangle)]
pub extern "C" fn veer_board_demo(frame: &[u8; 64], len: usize, now_s: f64, out: &mut [u8; 64]) -> usize {
    let Ok(mut board) = veer_board::Board::new(&veer_presets::LOOKAHEAD) else {
        return 0;
    };
    let Ok(veer_wire::Message::Sense(s)) = veer_wire::decode(&frame[..len.min(64)]) else {
        return 0;
    };
    board.on_sense(s, now_s);
    let c = board.cycle(now_s);
    veer_wire::encode(&veer_wire::Message::Command(c), out).unwrap_or(0)
}

/// The keyed board's core on one frame: checks `frame` (COBS, delimiter excluded) under
/// `key`, and encodes what the board answers (a challenge to a hello, a command to a
/// sense) into `out`; returns its length (0: nothing to send). Links HMAC-SHA256 without std.
#[unsafe(no_mangle)]
pub extern "C" fn veer_board_keyed_demo(
    key: &[u8; 32],
    frame: &[u8; 128],
    len: usize,
    now_s: f64,
    out: &mut [u8; 128],
) -> usize {
    // A stand-in: a board's nonces come from its hardware random generator.
    struct StandIn(u8);
    impl veer_wire::session::NonceSource for StandIn {
        fn nonce(&mut self) -> Option<veer_wire::Nonce> {
            self.0 = self.0.wrapping_add(1);
            Some([self.0; 16])
        }
    }
    let Ok(key) = veer_wire::Key::from_bytes(*key) else {
        return 0;
    };
    let Ok(mut board) = veer_board::Board::with_key(&veer_presets::LOOKAHEAD, &key) else {
        return 0;
    };
    let reply = match board.on_frame(&frame[..len.min(128)], now_s, &mut StandIn(0)) {
        veer_board::Reply::ToSender(m) => m,
        veer_board::Reply::Command(c) => veer_wire::Message::Command(c),
        _ => return 0,
    };
    board.encode(&reply, out).unwrap_or(0)
}

/// An IR sensor's voltage through the datasheet-typical curve, in metres (`+inf`: no return).
#[unsafe(no_mangle)]
pub extern "C" fn veer_ir_demo(voltage_v: f64) -> f64 {
    use veer_io::ir::Curve;
    veer_io::ir::InverseModel::GP2Y0A21_TYPICAL.distance_m(voltage_v)
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
