//! A board that powers up, or is restarted, while the robot's frames already carry a stick
//! held forward: it must not drive until a neutral stick has arrived, whether the robot is
//! at rest or still rolling (then it brakes it to rest), and drive as usual after it.

use veer_assist::Active;
use veer_board::Board;
use veer_wire::{Command, MAX_SENSORS, Sense};

/// The push of the stick held forward, N (within the 0.6 N drive limit).
const HELD_N: f32 = 0.54;

fn sense(seq: u32, speed_mps: f32, force_n: f32) -> Sense {
    Sense {
        session: 1,
        seq,
        ranges_m: [f32::INFINITY; MAX_SENSORS],
        n_sensors: 4,
        speed_mps,
        operator_steer_rad: 0.0,
        operator_force_n: force_n,
    }
}

fn watchdog(c: &Command) -> bool {
    c.active & Active::WATCHDOG.bits() != 0
}

/// A robot of the paper's 1.33 kg with no drag: only the board's force changes its speed.
fn roll(speed_mps: f32, c: &Command) -> f32 {
    speed_mps + c.force_n / 1.33 * 0.01
}

#[test]
fn a_board_started_with_the_stick_held_does_not_drive_until_a_neutral_frame() {
    for name in veer_presets::NAMES {
        let preset = veer_presets::by_name(name).unwrap();
        for v0 in [0.0f32, 0.3] {
            let mut b = Board::new(&preset).unwrap();
            // Frames already flowing before the board's first cycle (it was started, or
            // restarted, mid-drive): the stick held forward, the robot at `v0`.
            let (mut t, mut seq, mut v) = (0.0, 1u32, v0);
            for _ in 0..3 {
                b.on_sense(sense(seq, v, HELD_N), t);
                seq += 1;
                t += 0.003;
            }
            for k in 0..175 {
                b.on_sense(sense(seq, v, HELD_N), t);
                let c = b.cycle(t);
                assert!(watchdog(&c), "{name} v0 {v0}, cycle {k}: no watchdog flag");
                assert!(
                    c.force_n <= 0.0,
                    "{name} v0 {v0}, cycle {k}: {} N",
                    c.force_n
                );
                if v == 0.0 {
                    assert_eq!(c.force_n, 0.0, "{name}, cycle {k}: at rest");
                }
                v = roll(v, &c).max(0.0);
                seq += 1;
                t += 0.01;
            }
            assert!(v < 0.01, "{name} v0 {v0}: still rolling at {v} m/s");
            // The stick comes back to neutral: released; the push drives again.
            b.on_sense(sense(seq, v, 0.0), t);
            assert!(!watchdog(&b.cycle(t)), "{name} v0 {v0}: still held");
            seq += 1;
            t += 0.01;
            let mut pushed = 0.0f32;
            for _ in 0..50 {
                b.on_sense(sense(seq, v, HELD_N), t);
                let c = b.cycle(t);
                pushed = pushed.max(c.force_n);
                v = roll(v, &c);
                seq += 1;
                t += 0.01;
            }
            assert!(
                pushed > 0.0 && v > 0.05,
                "{name} v0 {v0}: {pushed} N, {v} m/s"
            );
        }
    }
}

#[test]
fn a_robot_that_restarts_with_the_stick_held_is_held_until_a_neutral_frame() {
    let mut b = Board::new(&veer_presets::by_name("recommended").unwrap()).unwrap();
    // A drive in session 1: neutral, then a push that drives.
    let mut t = 0.0;
    for seq in 1..=60u32 {
        t = f64::from(seq) * 0.01;
        let force_n = if seq < 30 { 0.0 } else { HELD_N };
        b.on_sense(sense(seq, 0.0, force_n), t);
        b.cycle(t);
    }
    let c = b.cycle(t);
    assert!(c.force_n > 0.0 && !watchdog(&c), "{c:?}");
    // The robot restarts at once (session 2, its sequence from 1) with the stick still held:
    // a new run, latched at rest like a power-up, although no frame was missed.
    for seq in 1..=50u32 {
        t += 0.01;
        let mut s = sense(seq, 0.0, HELD_N);
        s.session = 2;
        b.on_sense(s, t);
        let c = b.cycle(t);
        assert!(c.force_n <= 0.0 && watchdog(&c), "seq {seq}: {c:?}");
    }
    // A neutral frame releases it, and the push drives again.
    t += 0.01;
    let mut s = sense(51, 0.0, 0.0);
    s.session = 2;
    b.on_sense(s, t);
    b.cycle(t);
    t += 0.01;
    let mut s = sense(52, 0.0, HELD_N);
    s.session = 2;
    b.on_sense(s, t);
    let c = b.cycle(t);
    assert!(c.force_n > 0.0 && !watchdog(&c), "{c:?}");
}
