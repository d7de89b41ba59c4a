#![no_std]
#![forbid(unsafe_code)]
//! # veer-wire
//!
//! The wire protocol between a board running the assist and the simulator playing its
//! robot (`veer hil`, `veer-board`). `no_std`, no allocation: the same code runs on the board.
//!
//! A frame on the wire is COBS-encoded and ends with a `0x00` byte, so a receiver finds
//! frame boundaries in a byte stream (a serial line) and resynchronises after garbage. Inside:
//!
//! ```text
//! [version: u8 = 1] [postcard-encoded Message] [CRC-32/ISCSI of the bytes before, u32 LE]
//! ```
//!
//! A frame with another version, a bad checksum or a payload that does not decode is
//! refused ([`FrameError`]) and counted by the receiver; nothing in a bad frame is used.
//! Messages carry a sequence number so that lost, late and duplicated frames can be told
//! apart. Units: SI, `f32` on the wire; ranges `+inf` for no return and NaN for a fault,
//! as in `veer-assist`.

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
pub mod link;

use serde::{Deserialize, Serialize};

/// The protocol version this crate speaks.
pub const VERSION: u8 = 1;

/// The most range sensors a frame carries.
pub const MAX_SENSORS: usize = 8;

/// The longest frame on the wire, bytes, delimiter included.
pub const MAX_FRAME: usize = 128;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// What the robot (the simulator) sends each control period: what the board would read
/// from its own sensors, encoder and joystick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sense {
    /// Which run of the robot this is (new at each start): a board that sees it change
    /// starts its sequence tracking afresh instead of taking the new run's frames as late.
    pub session: u32,
    /// Sequence number, +1 per period.
    pub seq: u32,
    /// Ranges, m, in the assist's sensor order (`+inf` no return, NaN a fault); the first
    /// `n_sensors` are used.
    pub ranges_m: [f32; MAX_SENSORS],
    /// Number of sensors.
    pub n_sensors: u8,
    /// Forward speed from odometry, m/s (NaN: invalid).
    pub speed_mps: f32,
    /// The operator's steering, rad, positive left.
    pub operator_steer_rad: f32,
    /// The operator's drive force, N, forward positive.
    pub operator_force_n: f32,
}

/// What the board answers: the command for its actuators, and why.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// The `seq` of the newest [`Sense`] the command was computed from.
    pub seq: u32,
    /// Steering command, rad.
    pub steer_rad: f32,
    /// Drive force, N.
    pub force_n: f32,
    /// `veer_assist::Active` bits of the step.
    pub active: u16,
}

/// A message either way.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// Robot to board.
    Sense(Sense),
    /// Board to robot.
    Command(Command),
}

/// Why a frame was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than [`MAX_FRAME`] before its delimiter.
    TooLong,
    /// Not valid COBS.
    Cobs,
    /// Shorter than a version byte and a checksum.
    Short,
    /// The checksum does not match: corrupted on the way.
    Checksum,
    /// Another protocol version.
    Version(u8),
    /// The payload is not a [`Message`].
    Payload,
}

/// Encodes `msg` as one frame into `out`; returns the frame's length (delimiter included).
///
/// # Errors
/// `out` is too small ([`FrameError::TooLong`]); never for a buffer of [`MAX_FRAME`].
pub fn encode(msg: &Message, out: &mut [u8]) -> Result<usize, FrameError> {
    let mut raw = [0u8; MAX_FRAME];
    raw[0] = VERSION;
    let n = postcard::to_slice(msg, &mut raw[1..MAX_FRAME - 4])
        .map_err(|_| FrameError::TooLong)?
        .len()
        + 1;
    let crc = CRC.checksum(&raw[..n]);
    raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
    let len = n + 4;
    if out.len() < cobs::max_encoding_length(len) + 1 {
        return Err(FrameError::TooLong);
    }
    let m = cobs::encode(&raw[..len], out);
    out[m] = 0;
    Ok(m + 1)
}

/// Decodes one frame's bytes (without its `0x00` delimiter).
///
/// # Errors
/// Any [`FrameError`]: the frame is not used.
pub fn decode(frame: &[u8]) -> Result<Message, FrameError> {
    if frame.len() > MAX_FRAME {
        return Err(FrameError::TooLong);
    }
    let mut raw = [0u8; MAX_FRAME];
    let n = cobs::decode(frame, &mut raw).map_err(|_| FrameError::Cobs)?;
    if n < 5 {
        return Err(FrameError::Short);
    }
    let (body, crc) = raw[..n].split_at(n - 4);
    let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if CRC.checksum(body) != crc {
        return Err(FrameError::Checksum);
    }
    if body[0] != VERSION {
        return Err(FrameError::Version(body[0]));
    }
    match postcard::take_from_bytes::<Message>(&body[1..]) {
        Ok((m, [])) => Ok(m),
        _ => Err(FrameError::Payload),
    }
}

/// Splits a byte stream into frames: feed it bytes, it hands back each complete frame's
/// message or error. Garbage before a delimiter is one refused frame; a frame longer than
/// [`MAX_FRAME`] is refused whole and the decoder resynchronises at the next delimiter.
#[derive(Clone, Debug)]
pub struct Decoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflow: bool,
}

impl Default for Decoder {
    fn default() -> Self {
        Decoder::new()
    }
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Decoder {
        Decoder {
            buf: [0; MAX_FRAME],
            len: 0,
            overflow: false,
        }
    }

    /// Feeds one byte; at a delimiter returns the frame's result.
    pub fn push(&mut self, byte: u8) -> Option<Result<Message, FrameError>> {
        if byte != 0 {
            if self.len < MAX_FRAME {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let result = if self.overflow {
            Some(Err(FrameError::TooLong))
        } else if self.len == 0 {
            None // an empty frame: a delimiter sent to resynchronise
        } else {
            Some(decode(&self.buf[..self.len]))
        };
        self.len = 0;
        self.overflow = false;
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sense(seq: u32) -> Message {
        let mut ranges_m = [f32::INFINITY; MAX_SENSORS];
        ranges_m[0] = 0.25;
        ranges_m[1] = f32::NAN;
        Message::Sense(Sense {
            session: 1,
            seq,
            ranges_m,
            n_sensors: 4,
            speed_mps: 0.4,
            operator_steer_rad: -0.1,
            operator_force_n: 0.6,
        })
    }

    fn same(a: &Message, b: &Message) -> bool {
        // NaN != NaN: compare the encodings.
        let (mut x, mut y) = ([0u8; MAX_FRAME], [0u8; MAX_FRAME]);
        let n = encode(a, &mut x).unwrap();
        let m = encode(b, &mut y).unwrap();
        x[..n] == y[..m]
    }

    #[test]
    fn frames_round_trip_through_a_byte_stream() {
        let msgs = [
            sense(7),
            Message::Command(Command {
                seq: 7,
                steer_rad: 0.2,
                force_n: -1.5,
                active: 0x0208,
            }),
        ];
        let mut wire = [0u8; 2 * MAX_FRAME];
        let mut len = 0;
        for m in &msgs {
            len += encode(m, &mut wire[len..]).unwrap();
        }
        // Exactly two delimiters: COBS leaves no zero inside a frame.
        assert_eq!(wire[..len].iter().filter(|b| **b == 0).count(), 2);
        let mut d = Decoder::new();
        let got: [Option<Message>; 2] = {
            let mut got = [None, None];
            let mut k = 0;
            for b in &wire[..len] {
                if let Some(r) = d.push(*b) {
                    got[k] = Some(r.unwrap());
                    k += 1;
                }
            }
            got
        };
        assert!(same(got[0].as_ref().unwrap(), &msgs[0]));
        assert_eq!(got[1], Some(msgs[1]));
        assert!(len <= 2 * MAX_FRAME);
    }

    #[test]
    fn a_flipped_bit_anywhere_is_refused() {
        let mut buf = [0u8; MAX_FRAME];
        let n = encode(&sense(1), &mut buf).unwrap();
        for i in 0..n - 1 {
            for bit in 0..8 {
                let mut f = buf;
                f[i] ^= 1 << bit;
                if f[i] == 0 {
                    continue; // a new delimiter: the frame splits, both halves refused below
                }
                assert!(decode(&f[..n - 1]).is_err(), "byte {i} bit {bit}");
            }
        }
    }

    #[test]
    fn other_versions_garbage_and_overlong_frames_are_refused_and_the_stream_recovers() {
        // Version 2 with a valid checksum.
        let mut raw = [0u8; 64];
        raw[0] = 2;
        let n = postcard::to_slice(&sense(3), &mut raw[1..60])
            .unwrap()
            .len()
            + 1;
        let crc = CRC.checksum(&raw[..n]);
        raw[n..n + 4].copy_from_slice(&crc.to_le_bytes());
        let mut f = [0u8; MAX_FRAME];
        let m = cobs::encode(&raw[..n + 4], &mut f);
        assert_eq!(decode(&f[..m]), Err(FrameError::Version(2)));

        let mut d = Decoder::new();
        // Garbage, an overlong run, then a good frame.
        for b in [1u8, 2, 3] {
            assert!(d.push(b).is_none());
        }
        assert!(d.push(0).unwrap().is_err());
        for _ in 0..MAX_FRAME + 10 {
            assert!(d.push(0x55).is_none());
        }
        assert_eq!(d.push(0), Some(Err(FrameError::TooLong)));
        let mut buf = [0u8; MAX_FRAME];
        let n = encode(&sense(9), &mut buf).unwrap();
        let mut last = None;
        for b in &buf[..n] {
            last = d.push(*b).or(last);
        }
        assert!(same(&last.unwrap().unwrap(), &sense(9)));
        assert!(decode(&[]).is_err());
        assert_eq!(decode(&[0x02, 0x01]), Err(FrameError::Short));
    }
}
