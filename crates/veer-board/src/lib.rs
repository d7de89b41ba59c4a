#![no_std]
#![forbid(unsafe_code)]
//! # veer-board
//!
//! The control core of a board that runs the assist, as firmware would: it implements the
//! assist's `hal` traits over what the link delivers (the robot's ranges, encoder speed and
//! joystick, in one [`Sense`] frame per period) and answers each cycle with a [`Command`].
//! `no_std`, no allocation: on a microcontroller the same [`Board`] is fed from the ADC
//! and the timers instead of a link. The host shim (`src/bin/veer-board.rs`) only moves
//! frames and keeps the clock.
//!
//! Frames enter through [`Board::on_frame`], which checks them with the link's
//! [`Responder`]: with a key ([`Board::with_key`]) only a handshake changes the session,
//! and a frame that fails its tag or repeats one already seen is refused and counted
//! ([`Board::link_counters`]), never used. Without a key the link is open: anyone who can
//! send it a frame drives the robot (docs/firmware.md, "Threat model").
//!
//! Lost frames leave the newest [`Sense`] to age: past [`Board::STALE_S`] its ranges are
//! stale faults and its speed invalid, and the operator's command ages into the assist's
//! watchdog, which brakes the robot to rest. Late frames (an older `seq` after a newer one)
//! and duplicates are counted and not used.

use core::convert::Infallible;
use veer_assist::hal::{Actuators, ErrorType, Odometry, OperatorInput, RangeSensors};
use veer_assist::{Assist, AssistOutput, ConfigError, FaultKind, OperatorCommand, Reading};
use veer_wire::session::{Counters, NonceSource, Responder, ToBoard};
use veer_wire::{Command, FrameError, Key, MAX_SENSORS, Message, Sealer, Sense};

/// What the board saw of the link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoardCounters {
    /// Sense frames used.
    pub used: u64,
    /// Sense frames older than one already used (arrived late), not used.
    pub late: u64,
    /// Sense frames repeating the newest `seq`, not used.
    pub duplicated: u64,
    /// Control cycles run with no fresh frame (inputs ageing).
    pub starved_cycles: u64,
}

/// The board's control core.
pub struct Board {
    assist: Assist<MAX_SENSORS>,
    newest: Option<(Sense, f64)>,
    out: AssistOutput<MAX_SENSORS>,
    link: Responder,
    /// What the board saw of the link.
    pub counters: BoardCounters,
}

/// What the board's link layer does with a frame's outcome ([`Board::on_frame`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reply {
    /// Send this command to the session's peer (a fresh `Sense` was taken and a cycle run).
    Command(Command),
    /// Send this back to the frame's sender, whoever it is: a handshake's challenge.
    ToSender(Message),
    /// A handshake completed: the frame's sender is the session's peer from now on.
    NewSession,
    /// Nothing: refused and counted, or not for a board.
    Nothing,
}

// The hal over the newest frame: what a board's ADC, joystick and encoder drivers would be.
struct Frame<'a> {
    sense: Option<&'a Sense>,
    fresh: bool,
    rx_s: f64,
}
impl ErrorType for Frame<'_> {
    type Error = Infallible;
}
impl RangeSensors for Frame<'_> {
    fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), Infallible> {
        for (index, r) in out.iter_mut().enumerate() {
            *r = match self.sense {
                Some(s) if self.fresh && index < s.n_sensors as usize => {
                    Reading::from_distance_m(s.ranges_m[index] as f64)
                }
                Some(_) if self.fresh => Reading::Fault(FaultKind::Missing),
                _ => Reading::Fault(FaultKind::Stale),
            };
        }
        Ok(())
    }
}
impl OperatorInput for Frame<'_> {
    fn operator_command(&mut self) -> Result<OperatorCommand, Infallible> {
        Ok(match self.sense {
            // Stamped when it arrived: the watchdog sees its age.
            Some(s) => OperatorCommand {
                steer_rad: s.operator_steer_rad as f64,
                force_n: s.operator_force_n as f64,
                stamp_s: self.rx_s,
            },
            None => OperatorCommand::idle(f64::NEG_INFINITY),
        })
    }
}
impl Odometry for Frame<'_> {
    fn forward_speed_mps(&mut self) -> Result<Option<f64>, Infallible> {
        // no fresh frame, no measurement: invalid odometry, the assist latches a stop
        Ok(self
            .sense
            .filter(|_| self.fresh)
            .map(|s| s.speed_mps as f64))
    }
}
struct Out {
    steer_rad: f64,
    force_n: f64,
}
impl ErrorType for Out {
    type Error = Infallible;
}
impl Actuators for Out {
    fn apply(&mut self, steer_rad: f64, force_n: f64) -> Result<(), Infallible> {
        self.steer_rad = steer_rad;
        self.force_n = force_n;
        Ok(())
    }
}

impl Board {
    /// Inputs older than this are stale, s (about five periods of a 100 Hz loop; the
    /// GP2Y0A21 itself updates every 38 ms).
    pub const STALE_S: f64 = 0.06;

    /// A board running `preset` on an open link (no key: unauthenticated).
    ///
    /// # Errors
    /// The preset's configuration error.
    pub fn new(preset: &veer_assist::preset::Preset) -> Result<Board, ConfigError> {
        Board::with_sealer(preset, Sealer::open())
    }

    /// A board running `preset` on a link authenticated under `key`.
    ///
    /// # Errors
    /// The preset's configuration error.
    pub fn with_key(preset: &veer_assist::preset::Preset, key: &Key) -> Result<Board, ConfigError> {
        Board::with_sealer(preset, Sealer::keyed(key))
    }

    fn with_sealer(
        preset: &veer_assist::preset::Preset,
        sealer: Sealer,
    ) -> Result<Board, ConfigError> {
        Ok(Board {
            assist: Assist::new(&preset.sensors, preset.settings)?,
            newest: None,
            out: AssistOutput::empty(),
            link: Responder::new(sealer),
            counters: BoardCounters::default(),
        })
    }

    /// Whether the link is authenticated.
    pub fn is_keyed(&self) -> bool {
        self.link.is_keyed()
    }

    /// What the link layer refused and took.
    pub fn link_counters(&self) -> Counters {
        self.link.counters
    }

    /// One frame's bytes (delimiter excluded) arrived at `now_s`: checked, and a fresh
    /// `Sense` taken and answered at once. `nonces` is the board's random source (a
    /// handshake's challenge needs one).
    pub fn on_frame(&mut self, frame: &[u8], now_s: f64, nonces: &mut impl NonceSource) -> Reply {
        match self.link.receive(frame, nonces) {
            ToBoard::Sense(s) => {
                self.on_sense(s, now_s);
                Reply::Command(self.cycle(now_s))
            }
            ToBoard::Reply(m) => Reply::ToSender(m),
            ToBoard::Established => Reply::NewSession,
            ToBoard::Nothing => Reply::Nothing,
        }
    }

    /// A frame the link layer could not even split off (too long): counted.
    pub fn on_bad_frame(&mut self, e: FrameError) {
        self.link.counters.refuse(e);
    }

    /// Seals `msg` as one frame into `out` (a `veer_wire::MAX_FRAME` buffer); returns its
    /// length.
    ///
    /// # Errors
    /// As `veer_wire::Sealer::encode`; a keyed command before any session is
    /// `FrameError::NoSession` (there is nobody to send it to).
    pub fn encode(&mut self, msg: &Message, out: &mut [u8]) -> Result<usize, FrameError> {
        self.link.encode(msg, out)
    }

    /// A `Sense` arrived at `now_s` (the board's clock), already checked: what
    /// [`Board::on_frame`] hands on. Called directly it trusts its caller, as an open link
    /// does: a new `session` number is taken at once.
    pub fn on_sense(&mut self, sense: Sense, now_s: f64) {
        match &self.newest {
            Some((s, _)) if sense.session != s.session => {
                // The robot restarted: its frames count from here, and its run starts as a
                // power-up does, latched at rest until a neutral stick (whatever the stick
                // held in the old session, and whatever the assist remembered of its walls).
                self.assist.reset();
                self.counters.used += 1;
                self.newest = Some((sense, now_s));
            }
            Some((s, _)) if sense.seq == s.seq => self.counters.duplicated += 1,
            Some((s, _)) if sense.seq.wrapping_sub(s.seq) > u32::MAX / 2 => self.counters.late += 1,
            _ => {
                self.counters.used += 1;
                self.newest = Some((sense, now_s));
            }
        }
    }

    /// One control cycle at `now_s`: the command for the actuators.
    pub fn cycle(&mut self, now_s: f64) -> Command {
        let (sense, rx_s) = match &self.newest {
            Some((s, t)) => (Some(s), *t),
            None => (None, f64::NEG_INFINITY),
        };
        let fresh = now_s - rx_s <= Board::STALE_S;
        if !fresh {
            self.counters.starved_cycles += 1;
        }
        let mut frame = Frame { sense, fresh, rx_s };
        let mut out = Out {
            steer_rad: 0.0,
            force_n: 0.0,
        };
        // The operator and odometry come from the same frame as the ranges.
        let mut op = Frame { sense, fresh, rx_s };
        let mut odo = Frame { sense, fresh, rx_s };
        let Ok(_) = self.assist.run_cycle(
            now_s,
            &mut frame,
            &mut op,
            &mut odo,
            &mut out,
            &mut self.out,
        );
        Command {
            seq: sense.map_or(0, |s| s.seq),
            steer_rad: out.steer_rad as f32,
            force_n: out.force_n as f32,
            active: self.out.active.bits(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use veer_assist::Active;

    fn sense(seq: u32, range_m: f32, force_n: f32) -> Sense {
        let mut ranges_m = [f32::INFINITY; MAX_SENSORS];
        ranges_m[..4].copy_from_slice(&[range_m; 4]);
        Sense {
            session: 7,
            seq,
            ranges_m,
            n_sensors: 4,
            speed_mps: 0.3,
            operator_steer_rad: 0.0,
            operator_force_n: force_n,
        }
    }

    #[test]
    fn frames_drive_the_assist_and_silence_stops_the_robot() {
        let mut b = Board::new(&veer_presets::by_name("recommended").unwrap()).unwrap();
        // Before any frame: held (watchdog), zero drive.
        let c = b.cycle(0.0);
        assert!(c.force_n <= 0.0 && Active::WATCHDOG.bits() & c.active != 0);
        // Neutral frames for 0.6 s release the watchdog and the odometry latch (which the
        // missing speed before the first frame set), then a push drives.
        let mut t = 0.0;
        for seq in 1..=60 {
            t = seq as f64 * 0.01;
            b.on_sense(sense(seq, f32::INFINITY, 0.0), t);
            b.cycle(t);
        }
        t += 0.01;
        b.on_sense(sense(61, f32::INFINITY, 0.5), t);
        let c = b.cycle(t);
        // Driven, though slowed by the degraded mode while the missing speed is recent.
        assert_eq!(c.seq, 61);
        assert!(c.force_n > 0.4 && c.force_n <= 0.5, "{c:?}");
        // Late and duplicated frames are counted and not used.
        b.on_sense(sense(59, 0.1, 0.0), t + 0.005);
        b.on_sense(sense(61, 0.1, 0.0), t + 0.006);
        assert_eq!((b.counters.late, b.counters.duplicated), (1, 1));
        assert_eq!(b.cycle(t + 0.01).seq, 61);
        // The link goes quiet: the inputs go stale, the speed is invalid and the board
        // brakes against the last valid motion; later the watchdog holds it at rest.
        let c = b.cycle(t + 0.1);
        assert!(
            c.force_n < 0.0 && c.active & Active::FAULT_STOP.bits() != 0,
            "{c:?}"
        );
        let c = b.cycle(t + 0.5);
        assert!(
            c.force_n <= 0.0 && c.active & Active::WATCHDOG.bits() != 0,
            "{c:?}"
        );
        assert!(b.counters.starved_cycles >= 1);
        // The robot restarts (a new session, its sequence from 1): used, not late.
        let mut s = sense(1, f32::INFINITY, 0.0);
        s.session = 8;
        b.on_sense(s, t + 0.6);
        assert_eq!(b.cycle(t + 0.6).seq, 1);
        assert_eq!(b.counters.late, 1);
    }
}

#[cfg(test)]
mod keyed {
    use super::*;
    use veer_wire::session::{Initiator, ToRobot};
    use veer_wire::{MAX_FRAME, Nonce};

    struct Counting(u8);
    impl NonceSource for Counting {
        fn nonce(&mut self) -> Option<Nonce> {
            self.0 += 1;
            Some([self.0; 16])
        }
    }

    fn key(b: u8) -> Key {
        let mut k = [b; 32];
        k[31] = !b;
        Key::from_bytes(k).unwrap()
    }

    fn sense(session: u32, seq: u32, force_n: f32) -> Message {
        let mut ranges_m = [f32::INFINITY; MAX_SENSORS];
        ranges_m[..4].copy_from_slice(&[f32::INFINITY; 4]);
        Message::Sense(Sense {
            session,
            seq,
            ranges_m,
            n_sensors: 4,
            speed_mps: 0.3,
            operator_steer_rad: 0.0,
            operator_force_n: force_n,
        })
    }

    fn sealed(sealer: &Sealer, msg: &Message) -> ([u8; MAX_FRAME], usize) {
        let mut buf = [0u8; MAX_FRAME];
        let n = sealer.encode(msg, &mut buf).unwrap();
        (buf, n - 1)
    }

    fn from_robot(robot: &Initiator, msg: &Message) -> ([u8; MAX_FRAME], usize) {
        let mut buf = [0u8; MAX_FRAME];
        let n = robot.encode(msg, &mut buf).unwrap();
        (buf, n - 1)
    }

    fn handshake(b: &mut Board, robot: &mut Initiator, n: &mut Counting, t: f64) {
        let (f, len) = from_robot(robot, &robot.hello().unwrap());
        let Reply::ToSender(c) = b.on_frame(&f[..len], t, n) else {
            panic!("no challenge")
        };
        let mut buf = [0u8; MAX_FRAME];
        let len = b.encode(&c, &mut buf).unwrap();
        let ToRobot::Reply(p) = robot.receive(&buf[..len - 1]) else {
            panic!("no proof")
        };
        let (f, len) = from_robot(robot, &p);
        assert_eq!(b.on_frame(&f[..len], t, n), Reply::NewSession);
    }

    #[test]
    fn forged_and_replayed_frames_are_counted_and_never_drive_the_robot() {
        let k = key(3);
        let mut n = Counting(0);
        let mut b = Board::with_key(&veer_presets::by_name("recommended").unwrap(), &k).unwrap();
        assert!(b.is_keyed());
        let mut robot = Initiator::new(Sealer::keyed(&k), 41, [7; 16]);
        // Before the handshake the robot's data cannot reach the board at all.
        let (f, len) = sealed(&Sealer::open(), &sense(41, 1, 0.0));
        assert_eq!(b.on_frame(&f[..len], 0.0, &mut n), Reply::Nothing);
        handshake(&mut b, &mut robot, &mut n, 0.0);
        // Neutral frames for 0.6 s release the watchdog, then a push drives.
        let mut t = 0.0;
        for seq in 1..=60 {
            t = seq as f64 * 0.01;
            let (f, len) = from_robot(&robot, &sense(41, seq, 0.0));
            assert!(matches!(
                b.on_frame(&f[..len], t, &mut n),
                Reply::Command(_)
            ));
        }
        // Strangers with valid checksums: an open frame with a high seq and a full push,
        // the same under another key, another session number. None is used.
        let mut other_key = Sealer::keyed(&key(9));
        other_key.set_session(&[7; 16], &[1; 16]);
        for (sealer, session) in [
            (Sealer::open(), 41),
            (other_key.clone(), 41),
            (Sealer::open(), 99),
            (other_key, 99),
        ] {
            let (f, len) = sealed(&sealer, &sense(session, 1_000_000, 1.0));
            assert_eq!(b.on_frame(&f[..len], t + 0.001, &mut n), Reply::Nothing);
        }
        assert_eq!(b.link_counters().unauthenticated, 5);
        // The genuine next frame is taken, not late: the forged seq moved nothing.
        t += 0.01;
        let (genuine, glen) = from_robot(&robot, &sense(41, 61, 0.5));
        let Reply::Command(c) = b.on_frame(&genuine[..glen], t, &mut n) else {
            panic!("genuine frame refused")
        };
        assert_eq!(c.seq, 61);
        assert!(c.force_n > 0.4, "{c:?}");
        assert_eq!(b.counters.late, 0);
        // An exact copy of it, and of an older one, are replays: refused and counted.
        assert_eq!(
            b.on_frame(&genuine[..glen], t + 0.002, &mut n),
            Reply::Nothing
        );
        let (old, olen) = from_robot(&robot, &sense(41, 3, 1.0));
        assert_eq!(b.on_frame(&old[..olen], t + 0.003, &mut n), Reply::Nothing);
        assert_eq!(b.link_counters().replayed, 2);
        assert_eq!(b.counters.used, 61);
        // The session changes only through a handshake; the new robot's frames count
        // from 1 and the old session's no longer verify.
        let mut next = Initiator::new(Sealer::keyed(&k), 42, [8; 16]);
        handshake(&mut b, &mut next, &mut n, t + 0.01);
        let (f, len) = from_robot(&next, &sense(42, 1, 0.0));
        assert!(matches!(b.on_frame(&f[..len], t + 0.02, &mut n), Reply::Command(c) if c.seq == 1));
        let (f, len) = from_robot(&robot, &sense(41, 62, 1.0));
        assert_eq!(b.on_frame(&f[..len], t + 0.03, &mut n), Reply::Nothing);
        assert_eq!(b.link_counters().handshakes, 2);
        assert_eq!(b.link_counters().unauthenticated, 6);
    }
}

#[cfg(test)]
mod size {
    /// The whole core is one value a firmware can keep in a `static`: state, assist and
    /// the last output. Pinned so that a change that grows it is seen (docs/firmware.md).
    #[test]
    fn the_core_fits_in_twelve_kilobytes_of_ram() {
        let n = core::mem::size_of::<super::Board>();
        // 9,464 bytes on x86-64 (f64 throughout, room for eight sensors; the link's
        // responder, with its HMAC state, replay window and pending challenges, is 440).
        assert!(n < 12 * 1024, "{n} bytes");
        assert!(core::mem::size_of::<veer_wire::Decoder>() <= veer_wire::MAX_FRAME + 16);
    }
}
