//! The two ends of a link and their handshake: the board's [`Responder`] and the robot's
//! [`Initiator`]. Each owns a [`Sealer`], checks every frame it is given and counts what
//! it refused ([`Counters`]); only what passes is handed on.
//!
//! With a key, a session begins with a challenge-response:
//!
//! ```text
//! robot -> board  Hello     { session, robot_nonce }                tag: key
//! board -> robot  Challenge { session, robot_nonce, board_nonce }   tag: key
//! robot -> board  Proof     { session, board_nonce }                tag: key
//! then  Sense / Command, tag: key, robot_nonce, board_nonce
//! ```
//!
//! The board changes session only on a `Proof` of a challenge it sent and still holds, so
//! a recorded `Hello` or `Proof` of an earlier session starts nothing; the robot takes only a
//! `Challenge` that repeats its own fresh nonce. Data frames are tagged under both nonces,
//! so a frame of one session fails the tag in every other, and the board's
//! [`ReplayWindow`] refuses a copy of one of this session's frames. Without a key there is
//! no handshake: the board takes any `Sense` (a new `session` number at once), as an open
//! link must.

use crate::{
    Challenge, Command, FrameError, Hello, Message, Nonce, Proof, ReplayWindow, Sealer, Sense,
};
use serde::Serialize;

/// Frames received and refused at one end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Frames sent (counted by the transport, which knows what left: `link::Link::sent`).
    pub sent: u64,
    /// Frames received that passed every check and were handed on.
    pub received: u64,
    /// Frames refused as damaged: length, COBS, checksum, version or payload.
    pub corrupted: u64,
    /// Frames refused for their authentication: no tag, a tag that does not verify (a
    /// forgery, another key, another session), a tag with no key here, or a data frame
    /// before any session.
    pub unauthenticated: u64,
    /// Authenticated frames refused as not fresh: a `seq` seen before in this session or
    /// older than the replay window, a handshake step answering no challenge or hello of
    /// this end (a recorded one played back).
    pub replayed: u64,
    /// Frames from an address other than the peer's (UDP), refused before any check.
    pub foreign: u64,
    /// Sessions established by a handshake.
    pub handshakes: u64,
}

impl Counters {
    /// Counts a refused frame under its reason.
    pub fn refuse(&mut self, e: FrameError) {
        if e.is_authentication() {
            self.unauthenticated += 1;
        } else {
            self.corrupted += 1;
        }
    }
}

/// Where fresh nonces come from: the operating system on a host (`veer_wire::link`), the
/// hardware random generator on a board.
pub trait NonceSource {
    /// A nonce that never repeats, or `None` if the source failed (the board then does not
    /// answer the hello).
    fn nonce(&mut self) -> Option<Nonce>;
}

/// What a frame at the board's end came to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ToBoard {
    /// A `Sense` for the control core (its `seq` fresh in this session).
    Sense(Sense),
    /// Send this back to the frame's sender (not the session's peer): a challenge.
    Reply(Message),
    /// A handshake completed: a new session, whose peer is the frame's sender.
    Established,
    /// Refused and counted, or not for a board: nothing to do.
    Nothing,
}

/// How many challenges the board keeps waiting for their proof: the last ones it sent, so
/// that a recorded hello played back between a robot's hello and its proof does not cancel
/// the robot's challenge (it takes more than this many different recorded hellos, faster
/// than a handshake, to delay one).
pub const PENDING_CHALLENGES: usize = 4;

/// The board's end.
#[derive(Clone, Debug)]
pub struct Responder {
    sealer: Sealer,
    /// The challenges sent last, waiting for their proof; `next` is the oldest slot.
    pending: [Option<Challenge>; PENDING_CHALLENGES],
    next: usize,
    session: Option<u32>,
    window: ReplayWindow,
    /// What this end saw.
    pub counters: Counters,
}

impl Responder {
    /// A board's end of a link sealed by `sealer` (open or keyed).
    pub fn new(sealer: Sealer) -> Responder {
        Responder {
            sealer,
            pending: [None; PENDING_CHALLENGES],
            next: 0,
            session: None,
            window: ReplayWindow::new(),
            counters: Counters::default(),
        }
    }

    /// Whether frames are authenticated.
    pub fn is_keyed(&self) -> bool {
        self.sealer.is_keyed()
    }

    /// The session established by the last handshake (keyed only).
    pub fn session(&self) -> Option<u32> {
        self.session
    }

    /// Checks one frame (without its delimiter); `nonces` gives the challenge's nonce.
    pub fn receive(&mut self, frame: &[u8], nonces: &mut impl NonceSource) -> ToBoard {
        let msg = match self.sealer.decode(frame) {
            Ok(m) => m,
            Err(e) => {
                self.counters.refuse(e);
                return ToBoard::Nothing;
            }
        };
        let keyed = self.is_keyed();
        let to = match msg {
            Message::Sense(s) if !keyed => ToBoard::Sense(s),
            Message::Sense(s) => {
                // The tag is this session's, so the number is too; the check costs nothing.
                if self.session != Some(s.session) || self.window.accept(s.seq).is_err() {
                    self.counters.replayed += 1;
                    return ToBoard::Nothing;
                }
                ToBoard::Sense(s)
            }
            Message::Hello(h) => {
                let again = self
                    .pending
                    .iter()
                    .flatten()
                    .find(|c| c.session == h.session && c.robot_nonce == h.robot_nonce);
                // The same hello again (a retry) gets the same challenge, so that two in
                // flight do not cancel each other; any other gets a fresh nonce.
                let challenge = match again {
                    Some(c) => *c,
                    None => {
                        let Some(board_nonce) = nonces.nonce() else {
                            return ToBoard::Nothing;
                        };
                        let c = Challenge {
                            session: h.session,
                            robot_nonce: h.robot_nonce,
                            board_nonce,
                        };
                        self.pending[self.next] = Some(c);
                        self.next = (self.next + 1) % PENDING_CHALLENGES;
                        c
                    }
                };
                ToBoard::Reply(Message::Challenge(challenge))
            }
            Message::Proof(p) => {
                let Some(slot) = self.pending.iter_mut().find(|c| {
                    c.is_some_and(|c| c.session == p.session && c.board_nonce == p.board_nonce)
                }) else {
                    self.counters.replayed += 1;
                    return ToBoard::Nothing;
                };
                let Some(c) = slot.take() else {
                    return ToBoard::Nothing;
                };
                // Every other challenge is void once a session begins.
                self.pending = [None; PENDING_CHALLENGES];
                self.sealer.set_session(&c.robot_nonce, &c.board_nonce);
                self.session = Some(c.session);
                self.window = ReplayWindow::new();
                self.counters.handshakes += 1;
                ToBoard::Established
            }
            Message::Command(_) | Message::Challenge(_) => ToBoard::Nothing, // not for a board
        };
        self.counters.received += 1;
        to
    }

    /// Seals `msg` into `out` (a [`crate::MAX_FRAME`] buffer); returns its length.
    ///
    /// # Errors
    /// As [`Sealer::encode`]: a keyed `Command` before any session is
    /// [`FrameError::NoSession`].
    pub fn encode(&self, msg: &Message, out: &mut [u8]) -> Result<usize, FrameError> {
        self.sealer.encode(msg, out)
    }
}

/// What a frame at the robot's end came to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ToRobot {
    /// A `Command` of this session.
    Command(Command),
    /// Send this to the board: the proof of a challenge.
    Reply(Message),
    /// Refused and counted, or not for a robot: nothing to do.
    Nothing,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    /// Saying hello (keyed, no challenge yet).
    Hello,
    /// The proof is sent; the first command will confirm it.
    Proved,
    /// Commands are flowing (or an open link, which needs no handshake).
    Established,
}

/// The robot's end.
#[derive(Clone, Debug)]
pub struct Initiator {
    sealer: Sealer,
    session: u32,
    robot_nonce: Nonce,
    stage: Stage,
    /// What this end saw.
    pub counters: Counters,
}

impl Initiator {
    /// A robot's end of a link sealed by `sealer`, for `session`; keyed, it begins a
    /// handshake with `robot_nonce` (fresh), open it is established at once.
    pub fn new(sealer: Sealer, session: u32, robot_nonce: Nonce) -> Initiator {
        let stage = if sealer.is_keyed() {
            Stage::Hello
        } else {
            Stage::Established
        };
        Initiator {
            sealer,
            session,
            robot_nonce,
            stage,
            counters: Counters::default(),
        }
    }

    /// Whether frames are authenticated.
    pub fn is_keyed(&self) -> bool {
        self.sealer.is_keyed()
    }

    /// The session (`Sense::session`).
    pub fn session(&self) -> u32 {
        self.session
    }

    /// Whether the board's commands for this session have begun to arrive.
    pub fn is_established(&self) -> bool {
        self.stage == Stage::Established
    }

    /// The hello to send while no challenge came (`None` once answered, or open).
    pub fn hello(&self) -> Option<Message> {
        (self.stage == Stage::Hello).then_some(Message::Hello(Hello {
            session: self.session,
            robot_nonce: self.robot_nonce,
        }))
    }

    /// Begins a new handshake (the proof went unanswered).
    pub fn restart(&mut self, session: u32, robot_nonce: Nonce) {
        if self.is_keyed() {
            self.session = session;
            self.robot_nonce = robot_nonce;
            self.stage = Stage::Hello;
        }
    }

    /// Checks one frame (without its delimiter).
    pub fn receive(&mut self, frame: &[u8]) -> ToRobot {
        let msg = match self.sealer.decode(frame) {
            Ok(m) => m,
            Err(e) => {
                self.counters.refuse(e);
                return ToRobot::Nothing;
            }
        };
        let to = match msg {
            Message::Command(c) => {
                // Keyed, its tag is under this handshake's nonces: the board is our peer.
                if self.stage == Stage::Proved {
                    self.stage = Stage::Established;
                    self.counters.handshakes += 1;
                }
                ToRobot::Command(c)
            }
            Message::Challenge(c) => {
                let ours = c.session == self.session && c.robot_nonce == self.robot_nonce;
                if !ours || self.stage == Stage::Established {
                    self.counters.replayed += 1;
                    return ToRobot::Nothing;
                }
                self.sealer.set_session(&c.robot_nonce, &c.board_nonce);
                self.stage = Stage::Proved;
                ToRobot::Reply(Message::Proof(Proof {
                    session: c.session,
                    board_nonce: c.board_nonce,
                }))
            }
            Message::Sense(_) | Message::Hello(_) | Message::Proof(_) => ToRobot::Nothing,
        };
        self.counters.received += 1;
        to
    }

    /// Seals `msg` into `out` (a [`crate::MAX_FRAME`] buffer); returns its length.
    ///
    /// # Errors
    /// As [`Sealer::encode`]: a keyed `Sense` before the challenge is
    /// [`FrameError::NoSession`].
    pub fn encode(&self, msg: &Message, out: &mut [u8]) -> Result<usize, FrameError> {
        self.sealer.encode(msg, out)
    }
}
