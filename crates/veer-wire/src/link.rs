//! Host links for the protocol (feature `std`): UDP datagrams and serial ports (a USB
//! adapter, a board's virtual COM port, or a pseudo-terminal in tests), behind one
//! [`Link`] with frame counters.

use crate::{Decoder, FrameError, MAX_FRAME, Message, encode};
use std::format;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::string::{String, ToString};
use std::time::{Duration, Instant};

/// Where the bytes go.
pub enum Transport {
    /// UDP: each frame one datagram. `peer` is where frames go; a side that only binds
    /// (the board) answers whoever sent the last frame.
    Udp {
        /// The socket.
        socket: UdpSocket,
        /// The other side, once known.
        peer: Option<SocketAddr>,
    },
    /// A serial line (raw, 8N1).
    Serial(serialport::TTYPort),
}

/// Frames received, sent and refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    /// Frames sent.
    pub sent: u64,
    /// Good frames received.
    pub received: u64,
    /// Frames refused: bad checksum, COBS, version, payload or length.
    pub corrupted: u64,
}

/// A framed link.
pub struct Link {
    transport: Transport,
    decoder: Decoder,
    pending: [u8; 512],
    pending_len: usize,
    pending_at: usize,
    /// What has crossed it so far.
    pub counters: Counters,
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
            counters: Counters::default(),
        }
    }

    /// Binds a UDP socket at `addr` that answers whoever writes to it (the board).
    ///
    /// # Errors
    /// The address cannot be bound.
    pub fn udp_listen(addr: &str) -> io::Result<Link> {
        let socket = UdpSocket::bind(addr)?;
        Ok(Link::new(Transport::Udp { socket, peer: None }))
    }

    /// A UDP socket on an ephemeral port of the same family that sends to `addr` (the
    /// robot's side).
    ///
    /// # Errors
    /// `addr` does not resolve, or no socket can be bound.
    pub fn udp_connect(addr: &str) -> io::Result<Link> {
        let peer: SocketAddr = addr
            .parse()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, format!("{addr}: {e}")))?;
        let local = if peer.is_ipv4() {
            "0.0.0.0:0"
        } else {
            "[::]:0"
        };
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

    /// Sends `msg` as one frame. A UDP side with no peer yet drops it (not counted).
    ///
    /// # Errors
    /// The transport's.
    pub fn send(&mut self, msg: &Message) -> io::Result<()> {
        let mut buf = [0u8; MAX_FRAME + 8];
        let n = encode(msg, &mut buf).map_err(|e| io::Error::other(format!("{e:?}")))?;
        self.send_raw(&buf[..n])
    }

    /// Sends bytes as they are (a frame, or deliberately damaged bytes in tests).
    ///
    /// # Errors
    /// The transport's.
    pub fn send_raw(&mut self, bytes: &[u8]) -> io::Result<()> {
        match &mut self.transport {
            Transport::Udp { socket, peer } => {
                let Some(p) = *peer else { return Ok(()) };
                socket.send_to(bytes, p)?;
            }
            Transport::Serial(port) => {
                port.write_all(bytes)?;
                port.flush()?;
            }
        }
        self.counters.sent += 1;
        Ok(())
    }

    /// The next good message, waiting until `deadline` at most (`None`: none came). Refused
    /// frames are counted and skipped.
    ///
    /// # Errors
    /// The transport's.
    pub fn recv(&mut self, deadline: Instant) -> io::Result<Option<Message>> {
        loop {
            while self.pending_at < self.pending_len {
                let b = self.pending[self.pending_at];
                self.pending_at += 1;
                match self.decoder.push(b) {
                    Some(Ok(m)) => {
                        self.counters.received += 1;
                        return Ok(Some(m));
                    }
                    Some(Err(_)) => self.counters.corrupted += 1,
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
            let n = match &mut self.transport {
                Transport::Udp { socket, peer } => {
                    socket.set_read_timeout(Some(wait))?;
                    match socket.recv_from(&mut self.pending) {
                        Ok((n, from)) => {
                            if peer.is_none() || n > 0 {
                                *peer = Some(from);
                            }
                            n
                        }
                        Err(e) if is_timeout(&e) => 0,
                        Err(e) => return Err(e),
                    }
                }
                Transport::Serial(port) => {
                    use serialport::SerialPort;
                    port.set_timeout(wait.min(Duration::from_millis(20)))
                        .map_err(|e| io::Error::other(e.to_string()))?;
                    match port.read(&mut self.pending) {
                        Ok(n) => n,
                        Err(e) if is_timeout(&e) => 0,
                        Err(e) => return Err(e),
                    }
                }
            };
            self.pending_len = n;
        }
    }

    /// The frame error counts so far, in words.
    pub fn describe(&self) -> String {
        format!(
            "{} frames sent, {} received, {} refused",
            self.counters.sent, self.counters.received, self.counters.corrupted
        )
    }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// `FrameError` in words.
pub fn frame_error(e: FrameError) -> &'static str {
    match e {
        FrameError::TooLong => "too long",
        FrameError::Cobs => "not COBS",
        FrameError::Short => "too short",
        FrameError::Checksum => "bad checksum",
        FrameError::Version(_) => "another protocol version",
        FrameError::Payload => "not a message",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Command, MAX_SENSORS, Sense};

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

    fn exchange(mut a: Link, mut b: Link) {
        a.send(&sense(1)).unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        assert_eq!(b.recv(deadline).unwrap(), Some(sense(1)));
        // Garbage on the line is refused and counted; the next frame still arrives.
        a.send_raw(&[7, 7, 7, 0]).unwrap();
        let reply = Message::Command(Command {
            seq: 1,
            steer_rad: 0.1,
            force_n: 0.4,
            active: 0,
        });
        a.send(&reply).unwrap();
        assert_eq!(b.recv(deadline).unwrap(), Some(reply));
        assert_eq!(b.counters.corrupted, 1);
        // Nothing more: a timeout, not an error.
        let soon = Instant::now() + Duration::from_millis(30);
        assert_eq!(b.recv(soon).unwrap(), None);
        // And back the other way (the UDP listener answers its sender).
        b.send(&sense(2)).unwrap();
        assert_eq!(a.recv(deadline).unwrap(), Some(sense(2)));
    }

    #[test]
    fn frames_cross_udp_on_loopback() {
        let board = Link::udp_listen("127.0.0.1:0").unwrap();
        let Transport::Udp { socket, .. } = &board.transport else {
            unreachable!()
        };
        let addr = socket.local_addr().unwrap().to_string();
        let robot = Link::udp_connect(&addr).unwrap();
        exchange(robot, board);
    }

    #[test]
    fn frames_cross_a_pseudo_terminal() {
        let (master, slave) = serialport::TTYPort::pair().unwrap();
        exchange(Link::from_port(master), Link::from_port(slave));
    }
}
