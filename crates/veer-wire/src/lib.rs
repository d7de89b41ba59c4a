#![no_std]
#![forbid(unsafe_code)]
//! # veer-wire
//!
//! The wire protocol between a board running the assist and the simulator playing its
//! robot (`veer hil`, `veer-board`). `no_std`, no allocation: the same code runs on the board.
//!
//! A frame is COBS-encoded and ends with a `0x00` byte, so a receiver finds frame
//! boundaries in a byte stream (a serial line) and resynchronises after garbage; over UDP
//! each datagram is one frame, decoded on its own ([`datagram`]). Inside:
//!
//! ```text
//! [version: u8 = 2] [auth: u8] [postcard-encoded Message] [tag: 16 bytes, if auth != 0]
//! [CRC-32/ISCSI of the bytes before, u32 LE]
//! ```
//!
//! `auth` is 0 for an open link (no key: anyone who can reach the socket can drive the
//! robot), 1 for a handshake frame whose tag is HMAC-SHA256 under the pre-shared key of
//! the bytes before the tag, truncated to 16 bytes, and 2 for a data frame ([`Sense`],
//! [`Command`]) whose tag also covers the two nonces of its session's handshake (which are
//! not sent again), so that a frame recorded in one session is refused in any other
//! ([`Sealer`]). The CRC tells damage from forgery in the counts; it authenticates nothing.
//!
//! A frame with another version, a bad checksum, a payload that does not decode, or a tag
//! that does not verify is refused ([`FrameError`]) and counted by the receiver; nothing in
//! a refused frame is used. Sessions begin with a challenge-response handshake
//! ([`session`]): the robot's [`Hello`], the board's [`Challenge`] with a fresh nonce, the
//! robot's [`Proof`]; a [`ReplayWindow`] on `seq` refuses copies. Messages carry a sequence
//! number so that lost, late and duplicated frames can be told apart. Units: SI, `f32` on
//! the wire; ranges `+inf` for no return and NaN for a fault, as in `veer-assist`.

#[cfg(any(feature = "std", test))]
extern crate std;

#[cfg(feature = "std")]
pub mod link;

mod auth;
mod frame;
mod replay;
pub mod session;

pub use auth::{KEY_BYTES, Key, KeyError, Sealer, TAG_BYTES};
pub use frame::{
    Challenge, Command, FrameError, Hello, MAX_FRAME, MAX_SENSORS, Message, NONCE_BYTES, Nonce,
    Proof, Sense, VERSION,
};
pub use replay::{REPLAY_WINDOW, ReplayWindow, Replayed, Seq};

/// Encodes `msg` as one frame of an open link (no key) into `out`; returns the frame's
/// length (delimiter included). [`Sealer::encode`] with [`Sealer::open`].
///
/// # Errors
/// `out` is too small ([`FrameError::TooLong`]); never for a buffer of [`MAX_FRAME`].
pub fn encode(msg: &Message, out: &mut [u8]) -> Result<usize, FrameError> {
    Sealer::open().encode(msg, out)
}

/// Decodes one frame's bytes (without its `0x00` delimiter) of an open link.
/// [`Sealer::decode`] with [`Sealer::open`].
///
/// # Errors
/// Any [`FrameError`]: the frame is not used.
pub fn decode(frame: &[u8]) -> Result<Message, FrameError> {
    Sealer::open().decode(frame)
}

/// The frame in one UDP datagram: its bytes without the trailing delimiter. Each datagram
/// is decoded on its own, so junk in one cannot spoil the next.
///
/// # Errors
/// Empty ([`FrameError::Short`]), longer than [`MAX_FRAME`] ([`FrameError::TooLong`]), or a
/// zero byte before the end: more than one frame ([`FrameError::Cobs`]).
pub fn datagram(bytes: &[u8]) -> Result<&[u8], FrameError> {
    if bytes.len() > MAX_FRAME {
        return Err(FrameError::TooLong);
    }
    let frame = bytes.strip_suffix(&[0]).unwrap_or(bytes);
    if frame.is_empty() {
        return Err(FrameError::Short);
    }
    if frame.contains(&0) {
        return Err(FrameError::Cobs);
    }
    Ok(frame)
}

/// Splits a byte stream into frames: feed it bytes, it hands back each complete frame's
/// bytes (for [`Sealer::decode`]) or an error. Garbage before a delimiter is one frame that
/// will not decode; a frame longer than [`MAX_FRAME`] is refused whole and the decoder
/// resynchronises at the next delimiter.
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

    /// Feeds one byte; at a delimiter returns the frame's bytes (delimiter excluded).
    pub fn push(&mut self, byte: u8) -> Option<Result<&[u8], FrameError>> {
        if byte != 0 {
            if self.len < MAX_FRAME {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.overflow) {
            Some(Err(FrameError::TooLong))
        } else if len == 0 {
            None // an empty frame: a delimiter sent to resynchronise
        } else {
            Some(Ok(&self.buf[..len]))
        }
    }
}

#[cfg(test)]
mod tests;
