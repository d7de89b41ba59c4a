//! Host links for the protocol (feature `std`): UDP datagrams and serial ports (a USB
//! adapter, a board's virtual COM port, or a pseudo-terminal in tests), behind one
//! [`Link`] that moves frames and checks nothing (the ends in [`crate::session`] do); the
//! key file; nonces from the operating system.
//!
//! UDP carries one frame per datagram, each decoded on its own ([`crate::datagram`]); a
//! serial line is a byte stream split at the delimiters ([`crate::Decoder`]).

use crate::session::NonceSource;
use crate::{Decoder, FrameError, Key, MAX_FRAME, Nonce};
use std::format;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::string::{String, ToString};
use std::time::{Duration, Instant};

/// The environment variable that names a key file when `--key-file` is not given. It
/// names the file, never holds the key: a process's environment is visible to its user's
/// other processes and is inherited by its children.
pub const KEY_FILE_ENV: &str = "VEER_HIL_KEY_FILE";

/// The board's UDP address when `--udp` is given without one: the loopback only, so that
/// nothing off this machine reaches the board unless the user names an address.
pub const DEFAULT_BOARD_ADDR: &str = "127.0.0.1:7700";

/// Where the bytes go.
pub enum Transport {
    /// UDP: each frame one datagram, sent to `peer` (a side that only binds has none until
    /// it is told, [`Link::set_peer`]).
    Udp {
        /// The socket.
        socket: UdpSocket,
        /// Where frames go.
        peer: Option<SocketAddr>,
    },
    /// A serial line (raw, 8N1).
    Serial(serialport::TTYPort),
}

/// One frame as it came off the link, not yet checked.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    buf: [u8; MAX_FRAME],
    len: usize,
    /// Its sender (UDP), `None` on a serial line.
    pub from: Option<SocketAddr>,
}

impl Frame {
    /// The frame's bytes, delimiter excluded.
    pub fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

/// A framed link.
pub struct Link {
    transport: Transport,
    decoder: Decoder,
    pending: [u8; 512],
    pending_len: usize,
    pending_at: usize,
    /// Frames sent so far.
    pub sent: u64,
}

impl Link {
    /// A link over `transport`.
    pub fn new(transport: Transport) -> Link {
        Link {
            transport,
            decoder: Decoder::new(),
            pending: [0; 512],
            pending_len: 0,
            pending_at: 0,
            sent: 0,
        }
    }

    /// Binds a UDP socket at `addr` exactly as given (the board): `127.0.0.1:7700` listens
    /// on the loopback only; all interfaces (`0.0.0.0`) only if asked for.
    ///
    /// # Errors
    /// The address cannot be bound.
    pub fn udp_bind(addr: &str) -> io::Result<Link> {
        let socket = UdpSocket::bind(addr)?;
        Ok(Link::new(Transport::Udp { socket, peer: None }))
    }

    /// A UDP socket bound at `local` (the robot's side: `127.0.0.1:0` for any free port on
    /// the loopback) that sends to `peer`.
    ///
    /// # Errors
    /// An address does not parse, or `local` cannot be bound.
    pub fn udp_connect(local: &str, peer: &str) -> io::Result<Link> {
        let peer: SocketAddr = peer
            .parse()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, format!("{peer}: {e}")))?;
        let socket = UdpSocket::bind(local)?;
        Ok(Link::new(Transport::Udp {
            socket,
            peer: Some(peer),
        }))
    }

    /// Opens the serial device at `path` raw, 8N1, at `baud` (ignored by pseudo-terminals
    /// and USB CDC ports).
    ///
    /// # Errors
    /// The device cannot be opened or configured.
    pub fn serial(path: &str, baud: u32) -> io::Result<Link> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(10))
            .open_native()
            .map_err(|e| io::Error::other(format!("{path}: {e}")))?;
        Ok(Link::new(Transport::Serial(port)))
    }

    /// A link over an open serial port (one end of [`serialport::TTYPort::pair`] in tests).
    pub fn from_port(port: serialport::TTYPort) -> Link {
        Link::new(Transport::Serial(port))
    }

    /// The UDP address frames go to.
    pub fn peer(&self) -> Option<SocketAddr> {
        match &self.transport {
            Transport::Udp { peer, .. } => *peer,
            Transport::Serial(_) => None,
        }
    }

    /// Sends frames to `to` from now on (UDP; nothing on a serial line).
    pub fn set_peer(&mut self, to: SocketAddr) {
        if let Transport::Udp { peer, .. } = &mut self.transport {
            *peer = Some(to);
        }
    }

    /// The UDP socket's own address.
    pub fn local_addr(&self) -> Option<SocketAddr> {
        match &self.transport {
            Transport::Udp { socket, .. } => socket.local_addr().ok(),
            Transport::Serial(_) => None,
        }
    }

    /// Sends one frame's bytes (or deliberately damaged bytes in tests) to the peer. A UDP
    /// side with no peer yet drops them (not counted).
    ///
    /// # Errors
    /// The transport's.
    pub fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.send_to(bytes, None)
    }

    /// Sends one frame's bytes to `to` (UDP; the peer if `None`), or down the line.
    ///
    /// # Errors
    /// The transport's.
    pub fn send_to(&mut self, bytes: &[u8], to: Option<SocketAddr>) -> io::Result<()> {
        match &mut self.transport {
            Transport::Udp { socket, peer } => {
                let Some(p) = to.or(*peer) else {
                    return Ok(());
                };
                socket.send_to(bytes, p)?;
            }
            Transport::Serial(port) => {
                port.write_all(bytes)?;
                port.flush()?;
            }
        }
        self.sent += 1;
        Ok(())
    }

    /// The next frame, waiting until `deadline` at most (`None`: none came): its bytes and
    /// sender, or why it is not a frame at all (too long, an empty or split datagram).
    ///
    /// # Errors
    /// The transport's.
    pub fn recv(&mut self, deadline: Instant) -> io::Result<Option<Result<Frame, FrameError>>> {
        loop {
            while self.pending_at < self.pending_len {
                let b = self.pending[self.pending_at];
                self.pending_at += 1;
                match self.decoder.push(b) {
                    Some(Ok(bytes)) => return Ok(Some(Ok(frame(bytes, None)))),
                    Some(Err(e)) => return Ok(Some(Err(e))),
                    None => {}
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            let wait = (deadline - now).max(Duration::from_micros(100));
            self.pending_at = 0;
            self.pending_len = 0;
            match &mut self.transport {
                Transport::Udp { socket, .. } => {
                    socket.set_read_timeout(Some(wait))?;
                    match socket.recv_from(&mut self.pending) {
                        // One datagram, one frame: never joined to the next.
                        Ok((n, from)) => {
                            return Ok(Some(
                                crate::datagram(&self.pending[..n]).map(|b| frame(b, Some(from))),
                            ));
                        }
                        Err(e) if is_timeout(&e) => {}
                        Err(e) => return Err(e),
                    }
                }
                Transport::Serial(port) => {
                    use serialport::SerialPort;
                    port.set_timeout(wait.min(Duration::from_millis(20)))
                        .map_err(|e| io::Error::other(e.to_string()))?;
                    match port.read(&mut self.pending) {
                        Ok(n) => self.pending_len = n,
                        Err(e) if is_timeout(&e) => {}
                        Err(e) => return Err(e),
                    }
                }
            }
        }
    }
}

fn frame(bytes: &[u8], from: Option<SocketAddr>) -> Frame {
    let mut buf = [0u8; MAX_FRAME];
    let len = bytes.len().min(MAX_FRAME);
    buf[..len].copy_from_slice(&bytes[..len]);
    Frame { buf, len, from }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// Nonces from the operating system's generator (`getrandom`).
#[derive(Clone, Copy, Debug, Default)]
pub struct OsNonces;

impl NonceSource for OsNonces {
    fn nonce(&mut self) -> Option<Nonce> {
        let mut n = [0u8; crate::NONCE_BYTES];
        getrandom::fill(&mut n).ok()?;
        Some(n)
    }
}

/// Reads the key in the file at `path`: 64 hexadecimal digits (32 bytes), whitespace around
/// them ignored, at most [`veer_input::limit::KEY_FILE_BYTES`] bytes, through the bounded reader.
/// The error names the file and what is wrong, never the file's contents.
///
/// # Errors
/// The file cannot be read, or does not hold a key.
pub fn read_key_file(path: &Path) -> Result<Key, String> {
    let text = veer_input::read_text(path, veer_input::limit::KEY_FILE_BYTES).map_err(|e| {
        // A non-UTF-8 error names a line; a key file has one: say it plainly.
        match e {
            veer_input::InputError::NotText { .. } => {
                format!("{}: not a key (64 hexadecimal digits)", path.display())
            }
            e => e.to_string(),
        }
    })?;
    Key::from_hex(&text).map_err(|e| format!("{}: not a key: {e}", path.display()))
}

/// What an end says on stderr when it runs without a key.
pub const OPEN_LINK_WARNING: &str = "WARNING: no key (--key-file PATH or VEER_HIL_KEY_FILE): the link is OPEN, unauthenticated; anyone who can send it a frame can drive the robot (docs/firmware.md, \"Threat model\")";

/// The key for an end: the file given on the command line, else the one the environment
/// variable [`KEY_FILE_ENV`] names, else none (an open link). Returns the key and the file
/// it came from.
///
/// # Errors
/// The file cannot be read or does not hold a key (the error names the file and, for the
/// environment's, the variable).
pub fn key_from(flag: Option<&Path>) -> Result<Option<(Key, std::path::PathBuf)>, String> {
    let (path, from_env) = match flag {
        Some(p) => (p.to_path_buf(), false),
        None => match std::env::var_os(KEY_FILE_ENV) {
            Some(p) if !p.is_empty() => (std::path::PathBuf::from(p), true),
            _ => return Ok(None),
        },
    };
    let key = read_key_file(&path).map_err(|e| {
        if from_env {
            format!("{KEY_FILE_ENV}: {e}")
        } else {
            format!("--key-file: {e}")
        }
    })?;
    Ok(Some((key, path)))
}

/// Whether the file at `path` can be read by its group or by others (Unix): a key file
/// should be `chmod 600`.
pub fn key_file_is_shared(path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::metadata(path).is_ok_and(|m| m.permissions().mode() & 0o077 != 0)
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::{Initiator, Responder, ToBoard, ToRobot};
    use crate::{Command, MAX_SENSORS, Message, Sealer, Sense};

    fn sense(seq: u32) -> Message {
        Message::Sense(Sense {
            session: 1,
            seq,
            ranges_m: [0.3; MAX_SENSORS],
            n_sensors: 4,
            speed_mps: 0.2,
            operator_steer_rad: 0.0,
            operator_force_n: 0.5,
        })
    }

    fn send(link: &mut Link, msg: &Message) {
        let mut buf = [0u8; MAX_FRAME];
        let n = crate::encode(msg, &mut buf).unwrap();
        link.send(&buf[..n]).unwrap();
    }

    fn recv(link: &mut Link) -> Message {
        let deadline = Instant::now() + Duration::from_secs(5);
        let f = link.recv(deadline).unwrap().unwrap().unwrap();
        crate::decode(f.bytes()).unwrap()
    }

    fn exchange(mut a: Link, mut b: Link) {
        send(&mut a, &sense(1));
        assert_eq!(recv(&mut b), sense(1));
        // Garbage on the line is refused; the next frame still arrives.
        a.send(&[7, 7, 7, 0]).unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        let junk = b.recv(deadline).unwrap().unwrap().unwrap();
        assert!(crate::decode(junk.bytes()).is_err());
        let reply = Message::Command(Command {
            seq: 1,
            steer_rad: 0.1,
            force_n: 0.4,
            active: 0,
        });
        send(&mut a, &reply);
        assert_eq!(recv(&mut b), reply);
        // Nothing more: a timeout, not an error.
        let soon = Instant::now() + Duration::from_millis(30);
        assert!(b.recv(soon).unwrap().is_none());
    }

    #[test]
    fn frames_cross_udp_on_loopback() {
        let mut board = Link::udp_bind("127.0.0.1:0").unwrap();
        let addr = board.local_addr().unwrap().to_string();
        let mut robot = Link::udp_connect("127.0.0.1:0", &addr).unwrap();
        send(&mut robot, &sense(1));
        assert_eq!(recv(&mut board), sense(1));
        // The board answers only where it is told to.
        board.set_peer(robot.local_addr().unwrap());
        exchange(board, robot);
    }

    #[test]
    fn frames_cross_a_pseudo_terminal() {
        let (master, slave) = serialport::TTYPort::pair().unwrap();
        exchange(Link::from_port(master), Link::from_port(slave));
    }

    #[test]
    fn a_junk_datagram_before_each_frame_spoils_nothing() {
        let mut board = Link::udp_bind("127.0.0.1:0").unwrap();
        let addr = board.local_addr().unwrap().to_string();
        let mut robot = Link::udp_connect("127.0.0.1:0", &addr).unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        for seq in 1..=5 {
            robot.send(&[0x07]).unwrap();
            send(&mut robot, &sense(seq));
            let junk = board.recv(deadline).unwrap().unwrap().unwrap();
            assert!(crate::decode(junk.bytes()).is_err());
            assert_eq!(recv(&mut board), sense(seq));
        }
        // Two frames in one datagram are one refused datagram, not two frames.
        let mut two = [0u8; 2 * MAX_FRAME];
        let n = crate::encode(&sense(6), &mut two).unwrap();
        let m = crate::encode(&sense(7), &mut two[n..]).unwrap();
        robot.send(&two[..n + m]).unwrap();
        assert!(matches!(
            board.recv(deadline).unwrap(),
            Some(Err(FrameError::Cobs))
        ));
    }

    #[test]
    fn a_handshake_and_data_cross_udp_and_a_stranger_is_refused() {
        let key = Key::from_hex(&"0123456789abcdef".repeat(4)).unwrap();
        let mut board_link = Link::udp_bind("127.0.0.1:0").unwrap();
        let addr = board_link.local_addr().unwrap().to_string();
        let mut robot_link = Link::udp_connect("127.0.0.1:0", &addr).unwrap();
        let mut board = Responder::new(Sealer::keyed(&key));
        let mut robot = Initiator::new(Sealer::keyed(&key), 9, [1; 16]);
        let deadline = Instant::now() + Duration::from_secs(5);
        let mut buf = [0u8; MAX_FRAME];
        let n = robot.encode(&robot.hello().unwrap(), &mut buf).unwrap();
        robot_link.send(&buf[..n]).unwrap();
        let f = board_link.recv(deadline).unwrap().unwrap().unwrap();
        let ToBoard::Reply(c) = board.receive(f.bytes(), &mut OsNonces) else {
            panic!("no challenge")
        };
        let n = board.encode(&c, &mut buf).unwrap();
        board_link.send_to(&buf[..n], f.from).unwrap();
        let f = robot_link.recv(deadline).unwrap().unwrap().unwrap();
        let ToRobot::Reply(p) = robot.receive(f.bytes()) else {
            panic!("no proof")
        };
        let n = robot.encode(&p, &mut buf).unwrap();
        robot_link.send(&buf[..n]).unwrap();
        let f = board_link.recv(deadline).unwrap().unwrap().unwrap();
        assert_eq!(
            board.receive(f.bytes(), &mut OsNonces),
            ToBoard::Established
        );
        // A stranger's open frame with a good checksum is refused.
        let mut stranger = Link::udp_connect("127.0.0.1:0", &addr).unwrap();
        send(&mut stranger, &sense(1));
        let f = board_link.recv(deadline).unwrap().unwrap().unwrap();
        assert_eq!(board.receive(f.bytes(), &mut OsNonces), ToBoard::Nothing);
        assert_eq!(board.counters.unauthenticated, 1);
    }

    #[test]
    fn a_key_file_is_read_and_a_bad_one_is_named_not_shown() {
        let dir = std::env::temp_dir().join(format!("veer-wire-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.key");
        std::fs::write(&good, format!("{}\n", "0123456789abcdef".repeat(4))).unwrap();
        assert!(read_key_file(&good).is_ok());
        let short = dir.join("short.key");
        std::fs::write(&short, "a1b2c3d4e5f6").unwrap();
        let e = read_key_file(&short).unwrap_err();
        assert!(e.starts_with(&short.display().to_string()), "{e}");
        assert!(
            e.contains("found 12 characters") && !e.contains("a1b2"),
            "{e}"
        );
        let bad = dir.join("bad.key");
        std::fs::write(&bad, format!("{}zz", "a1b2".repeat(15) + "a1")).unwrap();
        let e = read_key_file(&bad).unwrap_err();
        assert!(e.contains("character 63") && !e.contains("a1b2"), "{e}");
        let long = dir.join("long.key");
        std::fs::write(&long, "a".repeat(10_000)).unwrap();
        assert!(read_key_file(&long).unwrap_err().contains("limit"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
