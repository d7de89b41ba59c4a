//! What a frame carries: the protocol version and the frame's limits, the [`Message`]s,
//! the checksum, and why a frame is refused ([`FrameError`]). Sealing is in
//! [`Sealer`](crate::Sealer); splitting a stream into frames in [`Decoder`](crate::Decoder).

use serde::{Deserialize, Serialize};

/// The protocol version this crate speaks (2: an `auth` byte and a tag; handshake
/// messages).
pub const VERSION: u8 = 2;

/// The most range sensors a frame carries.
pub const MAX_SENSORS: usize = 8;

/// The longest frame on the wire, bytes, delimiter included.
pub const MAX_FRAME: usize = 128;

/// Bytes in a handshake nonce.
pub const NONCE_BYTES: usize = 16;

/// A handshake nonce: 16 bytes that must never repeat (random from the operating system on
/// a host, from the hardware generator on a board).
pub type Nonce = [u8; NONCE_BYTES];

pub(crate) const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// What the robot (the simulator) sends each control period: what the board would read
/// from its own sensors, encoder and joystick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sense {
    /// Which run of the robot this is (new at each start): a board that sees it change
    /// starts its sequence tracking afresh instead of taking the new run's frames as late.
    /// On an authenticated link it is the session of the handshake.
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

/// Robot to board: the first step of a handshake, asking for a new session.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hello {
    /// The session the robot asks for (random).
    pub session: u32,
    /// The robot's fresh nonce: the board's [`Challenge`] must repeat it.
    pub robot_nonce: Nonce,
}

/// Board to robot: the answer to a [`Hello`], with the board's fresh nonce.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Challenge {
    /// The session asked for.
    pub session: u32,
    /// The [`Hello`]'s nonce: proves to the robot that the answer is new.
    pub robot_nonce: Nonce,
    /// The board's fresh nonce: the robot's [`Proof`] must carry it, so a recorded handshake
    /// cannot be played back.
    pub board_nonce: Nonce,
}

/// Robot to board: the answer to a [`Challenge`]; its tag under the key proves the robot
/// holds it, and the board starts the session.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Proof {
    /// The session asked for.
    pub session: u32,
    /// The [`Challenge`]'s board nonce.
    pub board_nonce: Nonce,
}

/// A message either way.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// Robot to board.
    Sense(Sense),
    /// Board to robot.
    Command(Command),
    /// Robot to board: a handshake's first step.
    Hello(Hello),
    /// Board to robot: a handshake's second step.
    Challenge(Challenge),
    /// Robot to board: a handshake's last step.
    Proof(Proof),
}

impl Message {
    /// A handshake message ([`Hello`], [`Challenge`], [`Proof`]), sealed under the key
    /// alone; the others are data, sealed under the key and the session's nonces.
    pub fn is_handshake(&self) -> bool {
        matches!(
            self,
            Message::Hello(_) | Message::Challenge(_) | Message::Proof(_)
        )
    }
}

/// Why a frame was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than [`MAX_FRAME`] before its delimiter.
    TooLong,
    /// Not valid COBS (or a datagram holding more than one frame).
    Cobs,
    /// Shorter than its header, tag and checksum.
    Short,
    /// The checksum does not match: corrupted on the way.
    Checksum,
    /// Another protocol version.
    Version(u8),
    /// The payload is not a [`Message`], or not one its `auth` byte allows.
    Payload,
    /// The receiver has a key and the frame carries no tag: a stranger's frame, or a peer
    /// without the key.
    NoMac,
    /// The tag does not verify: forged, made under another key, or a data frame of
    /// another session.
    BadMac,
    /// The frame carries a tag and the receiver has no key.
    NoKey,
    /// A data frame arrived before any session was established (or a keyed sender has
    /// none to seal it under).
    NoSession,
}

impl FrameError {
    /// Whether the frame was refused for its authentication (a stranger's or another
    /// session's), not for damage.
    pub fn is_authentication(self) -> bool {
        matches!(
            self,
            FrameError::NoMac | FrameError::BadMac | FrameError::NoKey | FrameError::NoSession
        )
    }

    /// The reason, in words.
    pub fn describe(self) -> &'static str {
        match self {
            FrameError::TooLong => "too long",
            FrameError::Cobs => "not COBS",
            FrameError::Short => "too short",
            FrameError::Checksum => "bad checksum",
            FrameError::Version(_) => "another protocol version",
            FrameError::Payload => "not a message",
            FrameError::NoMac => "no authentication tag",
            FrameError::BadMac => "authentication tag does not verify",
            FrameError::NoKey => "authenticated, but no key here",
            FrameError::NoSession => "no session established",
        }
    }
}
