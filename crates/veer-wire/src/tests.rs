//! The protocol's unit tests: framing, the tag, the replay window and the handshake.

use super::session::{Initiator, NonceSource, PENDING_CHALLENGES, Responder, ToBoard, ToRobot};
use super::*;
use crate::frame::CRC;
use std::format;

fn sense(session: u32, seq: u32) -> Message {
    let mut ranges_m = [f32::INFINITY; MAX_SENSORS];
    ranges_m[0] = 0.25;
    ranges_m[1] = f32::NAN;
    Message::Sense(Sense {
        session,
        seq,
        ranges_m,
        n_sensors: 4,
        speed_mps: 0.4,
        operator_steer_rad: -0.1,
        operator_force_n: 0.6,
    })
}

fn command(seq: u32) -> Message {
    Message::Command(Command {
        seq,
        steer_rad: 0.2,
        force_n: -1.5,
        active: 0x0208,
    })
}

fn key(byte: u8) -> Key {
    let mut k = [byte; KEY_BYTES];
    k[0] ^= 0x5a;
    Key::from_bytes(k).unwrap()
}

fn same(a: &Message, b: &Message) -> bool {
    // NaN != NaN: compare the encodings.
    let (mut x, mut y) = ([0u8; MAX_FRAME], [0u8; MAX_FRAME]);
    let n = encode(a, &mut x).unwrap();
    let m = encode(b, &mut y).unwrap();
    x[..n] == y[..m]
}

/// Frame bytes without the delimiter.
fn frame(sealer: &Sealer, msg: &Message) -> ([u8; MAX_FRAME], usize) {
    let mut buf = [0u8; MAX_FRAME];
    let n = sealer.encode(msg, &mut buf).unwrap();
    (buf, n - 1)
}

/// A frame of any bytes after the version, with a valid checksum: what a stranger who knows
/// the format (but not the key) can make.
fn forged(auth: u8, payload_and_tag: &[u8]) -> ([u8; MAX_FRAME], usize) {
    let mut raw = [0u8; MAX_FRAME];
    raw[0] = VERSION;
    raw[1] = auth;
    raw[2..2 + payload_and_tag.len()].copy_from_slice(payload_and_tag);
    let n = 2 + payload_and_tag.len();
    let crc = CRC.checksum(&raw[..n]);
    raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
    let mut f = [0u8; MAX_FRAME];
    let m = cobs::encode(&raw[..n + 4], &mut f);
    (f, m)
}

fn postcard_of(msg: &Message) -> ([u8; MAX_FRAME], usize) {
    let mut p = [0u8; MAX_FRAME];
    let n = postcard::to_slice(msg, &mut p).unwrap().len();
    (p, n)
}

#[test]
fn frames_round_trip_through_a_byte_stream() {
    let msgs = [sense(1, 7), command(7)];
    let mut wire = [0u8; 2 * MAX_FRAME];
    let mut len = 0;
    for m in &msgs {
        len += encode(m, &mut wire[len..]).unwrap();
    }
    // Exactly two delimiters: COBS leaves no zero inside a frame.
    assert_eq!(wire[..len].iter().filter(|b| **b == 0).count(), 2);
    let mut d = Decoder::new();
    let mut got = [None, None];
    let mut k = 0;
    for b in &wire[..len] {
        if let Some(r) = d.push(*b) {
            got[k] = Some(decode(r.unwrap()).unwrap());
            k += 1;
        }
    }
    assert!(same(got[0].as_ref().unwrap(), &msgs[0]));
    assert_eq!(got[1], Some(msgs[1]));
}

#[test]
fn a_flipped_bit_anywhere_is_refused_open_or_keyed() {
    let mut keyed = Sealer::keyed(&key(1));
    keyed.set_session(&[1; NONCE_BYTES], &[2; NONCE_BYTES]);
    for sealer in [Sealer::open(), keyed] {
        let (buf, n) = frame(&sealer, &sense(1, 1));
        assert!(sealer.decode(&buf[..n]).is_ok());
        for i in 0..n {
            for bit in 0..8 {
                let mut f = buf;
                f[i] ^= 1 << bit;
                if f[i] == 0 {
                    continue; // a new delimiter: the frame splits, both halves refused
                }
                assert!(sealer.decode(&f[..n]).is_err(), "byte {i} bit {bit}");
            }
        }
    }
}

#[test]
fn other_versions_garbage_and_overlong_frames_are_refused_and_the_stream_recovers() {
    // Version 1 (no auth byte) with a valid checksum.
    let mut raw = [0u8; 64];
    raw[0] = 1;
    let n = postcard::to_slice(&sense(1, 3), &mut raw[1..60])
        .unwrap()
        .len()
        + 1;
    let crc = CRC.checksum(&raw[..n]);
    raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
    let mut f = [0u8; MAX_FRAME];
    let m = cobs::encode(&raw[..n + 4], &mut f);
    assert_eq!(decode(&f[..m]), Err(FrameError::Version(1)));

    let mut d = Decoder::new();
    // Garbage, an overlong run, then a good frame.
    for b in [1u8, 2, 3] {
        assert!(d.push(b).is_none());
    }
    assert!(decode(d.push(0).unwrap().unwrap()).is_err());
    for _ in 0..MAX_FRAME + 10 {
        assert!(d.push(0x55).is_none());
    }
    assert_eq!(d.push(0), Some(Err(FrameError::TooLong)));
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(&sense(1, 9), &mut buf).unwrap();
    let mut last = None;
    for b in &buf[..n] {
        if let Some(r) = d.push(*b) {
            last = Some(decode(r.unwrap()));
        }
    }
    assert!(same(&last.unwrap().unwrap(), &sense(1, 9)));
    assert!(decode(&[]).is_err());
    assert_eq!(decode(&[0x02, 0x01]), Err(FrameError::Short));
}

#[test]
fn a_datagram_is_one_frame_on_its_own() {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(&sense(1, 2), &mut buf).unwrap();
    // With or without its delimiter.
    assert!(same(
        &decode(datagram(&buf[..n]).unwrap()).unwrap(),
        &sense(1, 2)
    ));
    assert!(same(
        &decode(datagram(&buf[..n - 1]).unwrap()).unwrap(),
        &sense(1, 2)
    ));
    // One junk byte is one refused datagram; the frame after it is whole.
    assert!(decode(datagram(&[0x07]).unwrap()).is_err());
    assert_eq!(datagram(&[]), Err(FrameError::Short));
    assert_eq!(datagram(&[0]), Err(FrameError::Short));
    let mut two = [0u8; 2 * MAX_FRAME];
    let a = encode(&sense(1, 3), &mut two).unwrap();
    let b = encode(&sense(1, 4), &mut two[a..]).unwrap();
    assert_eq!(datagram(&two[..a + b]), Err(FrameError::Cobs));
    assert_eq!(datagram(&[1; MAX_FRAME + 1]), Err(FrameError::TooLong));
}

#[test]
fn keys_parse_from_hex_and_errors_show_no_key_material() {
    let k = Key::from_hex(&format!(
        "  {}\n",
        "000102030405060708090a0b0c0d0e0f".repeat(2)
    ))
    .unwrap();
    let mut bytes = [0u8; KEY_BYTES];
    for (i, b) in bytes.iter_mut().enumerate() {
        *b = (i % 16) as u8;
    }
    assert_eq!(k, Key::from_bytes(bytes).unwrap());
    assert!(Key::from_hex(&"0F1e".repeat(16)).is_ok());
    assert_eq!(Key::from_hex(&"ab".repeat(31)), Err(KeyError::Length(62)));
    assert_eq!(Key::from_hex(&"ab".repeat(33)), Err(KeyError::Length(66)));
    let mut bad = "ab".repeat(32);
    bad.replace_range(9..10, "g");
    assert_eq!(Key::from_hex(&bad), Err(KeyError::NotHex(10)));
    assert_eq!(Key::from_hex("é"), Err(KeyError::NotHex(1)));
    assert_eq!(Key::from_hex(&"00".repeat(32)), Err(KeyError::NotRandom));
    assert_eq!(format!("{:?}", key(3)), "Key(not shown)");
    assert_eq!(
        format!("{}", KeyError::NotHex(10)),
        "character 10 is not a hexadecimal digit"
    );
}

#[test]
fn a_tag_under_the_key_passes_and_every_stranger_is_refused() {
    let k = key(1);
    let handshake = Message::Hello(Hello {
        session: 5,
        robot_nonce: [3; NONCE_BYTES],
    });
    let board = Sealer::keyed(&k);
    let (f, n) = frame(&board, &handshake);
    assert_eq!(board.decode(&f[..n]), Ok(handshake));
    // 2 + payload + 16 + 4 bytes before COBS: the tag costs 16 bytes and the auth byte 1.
    let (_, open_n) = frame(&Sealer::open(), &sense(1, 1));
    let mut s = Sealer::keyed(&k);
    s.set_session(&[1; NONCE_BYTES], &[2; NONCE_BYTES]);
    let (_, keyed_n) = frame(&s, &sense(1, 1));
    assert_eq!(keyed_n, open_n + TAG_BYTES);
    assert!(keyed_n < MAX_FRAME);

    // Another key.
    let (f, n) = frame(&Sealer::keyed(&key(2)), &handshake);
    assert_eq!(board.decode(&f[..n]), Err(FrameError::BadMac));
    // No tag at all, valid checksum (an open frame, or auth 1 with no tag).
    let (f, n) = frame(&Sealer::open(), &sense(1, 1));
    assert_eq!(board.decode(&f[..n]), Err(FrameError::NoMac));
    let (p, pn) = postcard_of(&handshake);
    let (f, n) = forged(1, &p[..pn]);
    assert!(board.decode(&f[..n]).is_err());
    // A guessed tag (zeros), valid checksum.
    let mut bytes = [0u8; MAX_FRAME];
    bytes[..pn].copy_from_slice(&p[..pn]);
    let (f, n) = forged(1, &bytes[..pn + TAG_BYTES]);
    assert_eq!(board.decode(&f[..n]), Err(FrameError::BadMac));
    // An unknown auth byte.
    let (f, n) = forged(7, &bytes[..pn + TAG_BYTES]);
    assert_eq!(board.decode(&f[..n]), Err(FrameError::NoMac));
    // A genuine tag moved to another message: the tag covers the payload.
    let (g, gn) = frame(&board, &handshake);
    let mut raw = [0u8; MAX_FRAME];
    let rn = cobs::decode(&g[..gn], &mut raw).unwrap();
    let tag = &raw[rn - 4 - TAG_BYTES..rn - 4];
    let other = Message::Hello(Hello {
        session: 6,
        robot_nonce: [3; NONCE_BYTES],
    });
    let (q, qn) = postcard_of(&other);
    let mut moved = [0u8; MAX_FRAME];
    moved[..qn].copy_from_slice(&q[..qn]);
    moved[qn..qn + TAG_BYTES].copy_from_slice(tag);
    let (f, n) = forged(1, &moved[..qn + TAG_BYTES]);
    assert_eq!(board.decode(&f[..n]), Err(FrameError::BadMac));
    // A genuine handshake tag does not make it a data frame (the auth byte is covered).
    let mut as_data = raw;
    as_data[1] = 2;
    let crc = CRC.checksum(&as_data[..rn - 4]);
    as_data[rn - 4..rn].copy_from_slice(&crc.to_le_bytes());
    let mut f = [0u8; MAX_FRAME];
    let n = cobs::encode(&as_data[..rn], &mut f);
    let mut in_session = Sealer::keyed(&k);
    in_session.set_session(&[1; NONCE_BYTES], &[2; NONCE_BYTES]);
    assert_eq!(in_session.decode(&f[..n]), Err(FrameError::BadMac));
    // A keyed frame at an open end, and a handshake on an open link.
    let (f, n) = frame(&board, &handshake);
    assert_eq!(Sealer::open().decode(&f[..n]), Err(FrameError::NoKey));
    let mut out = [0u8; MAX_FRAME];
    assert_eq!(
        Sealer::open().encode(&handshake, &mut out),
        Err(FrameError::NoKey)
    );
    // A data frame before any session, either way.
    assert_eq!(
        board.encode(&sense(1, 1), &mut out),
        Err(FrameError::NoSession)
    );
    let (f, n) = frame(&in_session, &sense(1, 1));
    assert_eq!(board.decode(&f[..n]), Err(FrameError::NoSession));
}

#[test]
fn a_data_frame_of_one_session_fails_in_another() {
    let mut a = Sealer::keyed(&key(1));
    a.set_session(&[1; NONCE_BYTES], &[2; NONCE_BYTES]);
    let mut b = a.clone();
    b.set_session(&[1; NONCE_BYTES], &[9; NONCE_BYTES]);
    let (f, n) = frame(&a, &command(4));
    assert_eq!(a.decode(&f[..n]), Ok(command(4)));
    assert_eq!(b.decode(&f[..n]), Err(FrameError::BadMac));
}

#[test]
fn the_replay_window_takes_each_number_once_within_its_size_and_across_the_wrap() {
    let mut w = ReplayWindow::new();
    assert_eq!(w.accept(10), Ok(Seq::Newest));
    assert_eq!(w.accept(10), Err(Replayed));
    assert_eq!(w.accept(12), Ok(Seq::Newest));
    // 11 was skipped: late, taken once.
    assert_eq!(w.accept(11), Ok(Seq::Late));
    assert_eq!(w.accept(11), Err(Replayed));
    // The window's edge: 63 behind the newest is remembered, 64 behind is refused unseen.
    let mut w = ReplayWindow::new();
    assert_eq!(w.accept(1000), Ok(Seq::Newest));
    assert_eq!(w.accept(1000 - (REPLAY_WINDOW - 1)), Ok(Seq::Late));
    assert_eq!(w.accept(1000 - (REPLAY_WINDOW - 1)), Err(Replayed));
    assert_eq!(w.accept(1000 - REPLAY_WINDOW), Err(Replayed));
    // A jump of the whole window forgets what was seen below it; one short of it keeps it.
    let mut w = ReplayWindow::new();
    w.accept(5).unwrap();
    assert_eq!(w.accept(5 + REPLAY_WINDOW - 1), Ok(Seq::Newest));
    assert_eq!(w.accept(5), Err(Replayed));
    assert_eq!(w.accept(6), Ok(Seq::Late));
    let mut w = ReplayWindow::new();
    w.accept(5).unwrap();
    assert_eq!(w.accept(5 + REPLAY_WINDOW), Ok(Seq::Newest));
    assert_eq!(w.accept(5), Err(Replayed));
    // Across the wrap: u32::MAX, then 0 and 1 are newer; u32::MAX again is a replay, and
    // one skipped before the wrap is late.
    let mut w = ReplayWindow::new();
    assert_eq!(w.accept(u32::MAX - 2), Ok(Seq::Newest));
    assert_eq!(w.accept(u32::MAX), Ok(Seq::Newest));
    assert_eq!(w.accept(0), Ok(Seq::Newest));
    assert_eq!(w.accept(1), Ok(Seq::Newest));
    assert_eq!(w.accept(u32::MAX), Err(Replayed));
    assert_eq!(w.accept(u32::MAX - 1), Ok(Seq::Late));
    assert_eq!(w.accept(u32::MAX - 2), Err(Replayed));
    // More than half the number space ahead is behind: refused, and the window unmoved.
    assert_eq!(w.accept(1u32.wrapping_add(u32::MAX / 2 + 1)), Err(Replayed));
    assert_eq!(w.accept(2), Ok(Seq::Newest));
}

struct Counting(u8);
impl NonceSource for Counting {
    fn nonce(&mut self) -> Option<Nonce> {
        self.0 += 1;
        Some([self.0; NONCE_BYTES])
    }
}

/// Carries one message from one end to the other as frame bytes.
fn carry_to_board(
    robot: &Initiator,
    board: &mut Responder,
    msg: &Message,
    n: &mut Counting,
) -> ToBoard {
    let mut buf = [0u8; MAX_FRAME];
    let len = robot.encode(msg, &mut buf).unwrap();
    board.receive(&buf[..len - 1], n)
}

fn carry_to_robot(board: &Responder, robot: &mut Initiator, msg: &Message) -> ToRobot {
    let mut buf = [0u8; MAX_FRAME];
    let len = board.encode(msg, &mut buf).unwrap();
    robot.receive(&buf[..len - 1])
}

/// A full handshake; returns the frames a listener recorded (hello, proof) as bytes.
fn handshake(
    robot: &mut Initiator,
    board: &mut Responder,
    n: &mut Counting,
) -> [([u8; MAX_FRAME], usize); 2] {
    let hello = robot.hello().unwrap();
    let mut rec = [([0u8; MAX_FRAME], 0); 2];
    rec[0].1 = robot.encode(&hello, &mut rec[0].0).unwrap() - 1;
    let ToBoard::Reply(challenge) = board.receive(&rec[0].0[..rec[0].1], n) else {
        panic!("no challenge")
    };
    let ToRobot::Reply(proof) = carry_to_robot(board, robot, &challenge) else {
        panic!("no proof")
    };
    rec[1].1 = robot.encode(&proof, &mut rec[1].0).unwrap() - 1;
    assert_eq!(
        board.receive(&rec[1].0[..rec[1].1], n),
        ToBoard::Established
    );
    rec
}

#[test]
fn a_handshake_starts_a_session_and_its_frames_flow_both_ways() {
    let k = key(4);
    let mut n = Counting(0);
    let mut board = Responder::new(Sealer::keyed(&k));
    let mut robot = Initiator::new(Sealer::keyed(&k), 77, [0xaa; NONCE_BYTES]);
    // Before the handshake, the robot cannot seal data and the board takes none.
    let mut out = [0u8; MAX_FRAME];
    assert_eq!(
        robot.encode(&sense(77, 1), &mut out),
        Err(FrameError::NoSession)
    );
    handshake(&mut robot, &mut board, &mut n);
    assert_eq!(board.session(), Some(77));
    assert!(!robot.is_established() && robot.hello().is_none());
    assert!(matches!(
        carry_to_board(&robot, &mut board, &sense(77, 1), &mut n),
        ToBoard::Sense(s) if s.seq == 1
    ));
    assert_eq!(
        carry_to_robot(&board, &mut robot, &command(1)),
        ToRobot::Command(match command(1) {
            Message::Command(c) => c,
            _ => unreachable!(),
        })
    );
    assert!(robot.is_established());
    assert_eq!(
        (board.counters.handshakes, robot.counters.handshakes),
        (1, 1)
    );
    // An exact copy of a genuine frame is a replay: refused and counted.
    let mut buf = [0u8; MAX_FRAME];
    let len = robot.encode(&sense(77, 2), &mut buf).unwrap() - 1;
    assert!(matches!(
        board.receive(&buf[..len], &mut n),
        ToBoard::Sense(_)
    ));
    assert_eq!(board.receive(&buf[..len], &mut n), ToBoard::Nothing);
    assert_eq!(board.counters.replayed, 1);
    // An open end talks to neither.
    let mut open = Initiator::new(Sealer::open(), 77, [0; NONCE_BYTES]);
    assert_eq!(
        carry_to_robot(&board, &mut open, &command(2)),
        ToRobot::Nothing
    );
    assert_eq!(open.counters.unauthenticated, 1);
}

#[test]
fn a_recorded_handshake_played_back_starts_nothing() {
    let k = key(5);
    let mut n = Counting(0);
    let mut board = Responder::new(Sealer::keyed(&k));
    // Session 1, recorded by a listener.
    let mut old = Initiator::new(Sealer::keyed(&k), 1, [0x11; NONCE_BYTES]);
    let [old_hello, old_proof] = handshake(&mut old, &mut board, &mut n);
    let mut buf = [0u8; MAX_FRAME];
    let len = old.encode(&sense(1, 40), &mut buf).unwrap() - 1;
    let old_sense = (buf, len);
    // Session 2, the robot restarted.
    let mut robot = Initiator::new(Sealer::keyed(&k), 2, [0x22; NONCE_BYTES]);
    handshake(&mut robot, &mut board, &mut n);
    assert_eq!(board.session(), Some(2));
    assert!(matches!(
        carry_to_board(&robot, &mut board, &sense(2, 1), &mut n),
        ToBoard::Sense(_)
    ));
    // The old hello gets a fresh challenge (never the old one); the old proof answers a
    // challenge the board no longer has: refused, counted, the session unchanged.
    let ToBoard::Reply(Message::Challenge(c)) = board.receive(&old_hello.0[..old_hello.1], &mut n)
    else {
        panic!("no challenge")
    };
    assert_eq!(c.session, 1);
    assert_eq!(
        board.receive(&old_proof.0[..old_proof.1], &mut n),
        ToBoard::Nothing
    );
    assert_eq!(board.counters.replayed, 1);
    assert_eq!(board.session(), Some(2));
    // The old session's data fails the new session's tag.
    assert_eq!(
        board.receive(&old_sense.0[..old_sense.1], &mut n),
        ToBoard::Nothing
    );
    assert_eq!(board.counters.unauthenticated, 1);
    // The live session goes on.
    assert!(matches!(
        carry_to_board(&robot, &mut board, &sense(2, 2), &mut n),
        ToBoard::Sense(_)
    ));
    // A robot takes no challenge but one to its own hello's nonce.
    let stale = Message::Challenge(Challenge {
        session: 2,
        robot_nonce: [0x11; NONCE_BYTES],
        board_nonce: [9; NONCE_BYTES],
    });
    let mut fresh = Initiator::new(Sealer::keyed(&k), 2, [0x33; NONCE_BYTES]);
    assert_eq!(carry_to_robot(&board, &mut fresh, &stale), ToRobot::Nothing);
    assert_eq!(fresh.counters.replayed, 1);
    assert!(fresh.hello().is_some());
}

#[test]
fn a_recorded_hello_played_back_mid_handshake_does_not_cancel_it() {
    let k = key(8);
    let mut n = Counting(0);
    let mut board = Responder::new(Sealer::keyed(&k));
    let mut old = Initiator::new(Sealer::keyed(&k), 1, [0x11; NONCE_BYTES]);
    let [old_hello, _] = handshake(&mut old, &mut board, &mut n);
    let mut robot = Initiator::new(Sealer::keyed(&k), 2, [0x22; NONCE_BYTES]);
    let ToBoard::Reply(challenge) =
        carry_to_board(&robot, &mut board, &robot.hello().unwrap(), &mut n)
    else {
        panic!("no challenge")
    };
    for _ in 0..PENDING_CHALLENGES {
        // The same old hello, again and again: one slot.
        assert!(matches!(
            board.receive(&old_hello.0[..old_hello.1], &mut n),
            ToBoard::Reply(_)
        ));
    }
    let ToRobot::Reply(proof) = carry_to_robot(&board, &mut robot, &challenge) else {
        panic!("no proof")
    };
    assert_eq!(
        carry_to_board(&robot, &mut board, &proof, &mut n),
        ToBoard::Established
    );
    assert_eq!(board.session(), Some(2));
    // And the old hello's own challenge died with the new session.
    assert_eq!(board.counters.replayed, 0);
}

#[test]
fn a_repeated_hello_gets_the_same_challenge_and_a_new_one_a_new_nonce() {
    let k = key(6);
    let mut n = Counting(0);
    let mut board = Responder::new(Sealer::keyed(&k));
    let robot = Initiator::new(Sealer::keyed(&k), 3, [0x44; NONCE_BYTES]);
    let hello = robot.hello().unwrap();
    let a = carry_to_board(&robot, &mut board, &hello, &mut n);
    let b = carry_to_board(&robot, &mut board, &hello, &mut n);
    assert_eq!(a, b);
    let other = Initiator::new(Sealer::keyed(&k), 4, [0x55; NONCE_BYTES]);
    let c = carry_to_board(&other, &mut board, &other.hello().unwrap(), &mut n);
    let (ToBoard::Reply(Message::Challenge(a)), ToBoard::Reply(Message::Challenge(c))) = (a, c)
    else {
        panic!("no challenge")
    };
    assert_ne!(a.board_nonce, c.board_nonce);
    // No entropy, no challenge.
    struct Dry;
    impl NonceSource for Dry {
        fn nonce(&mut self) -> Option<Nonce> {
            None
        }
    }
    let mut buf = [0u8; MAX_FRAME];
    let third = Initiator::new(Sealer::keyed(&k), 5, [0x66; NONCE_BYTES]);
    let len = third.encode(&third.hello().unwrap(), &mut buf).unwrap() - 1;
    assert_eq!(board.receive(&buf[..len], &mut Dry), ToBoard::Nothing);
}

#[test]
fn an_open_board_takes_any_sense_and_refuses_keyed_frames() {
    let mut n = Counting(0);
    let mut board = Responder::new(Sealer::open());
    let robot = Initiator::new(Sealer::open(), 1, [0; NONCE_BYTES]);
    assert!(robot.is_established() && robot.hello().is_none());
    assert!(matches!(
        carry_to_board(&robot, &mut board, &sense(1, 1), &mut n),
        ToBoard::Sense(_)
    ));
    // A new session number at once: an open link cannot tell a restart from a stranger.
    assert!(matches!(
        carry_to_board(&robot, &mut board, &sense(2, 1), &mut n),
        ToBoard::Sense(_)
    ));
    let keyed = Initiator::new(Sealer::keyed(&key(7)), 1, [1; NONCE_BYTES]);
    assert_eq!(
        carry_to_board(&keyed, &mut board, &keyed.hello().unwrap(), &mut n),
        ToBoard::Nothing
    );
    assert_eq!(board.counters.unauthenticated, 1);
}
