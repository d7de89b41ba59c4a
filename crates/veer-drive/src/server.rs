//! The server: plain HTTP and WebSocket on one loopback port, with threads and no async
//! runtime.
//!
//! - The accepting thread (the caller of [`Server::run`]) polls the listener so it notices
//!   the shutdown flag, and gives each connection a thread.
//! - A connection reads one HTTP request head itself: `GET /` gets the page, `GET /ws` is
//!   upgraded to a WebSocket (the accept key from `tungstenite`'s handshake helper, the
//!   framing from `tungstenite`). The `Host` header must name the loopback address and port
//!   and a WebSocket's `Origin`, if sent, must be the page's own, so another web site open
//!   in the same browser cannot drive the robot. A head with more than one `Host`,
//!   `Origin` or other header a check reads once ([`SINGLE_HEADERS`]) is refused (400), as
//!   is a header name that is not an HTTP token or a value with control characters, so no
//!   check can read one copy while a proxy or browser acts on another.
//! - The simulation thread owns the [`Session`] and the recorder, steps the simulation in
//!   real time and publishes a state frame every [`FRAME_PERIOD`]; the connections send the
//!   newest frame and pass the driver's checked messages back over a channel.
//!
//! The first WebSocket connection drives; others while it is open are view-only, and the
//! first of them takes over when it closes.
//!
//! Limits, against a page or a program that misbehaves (docs/drive.md lists them):
//! - the whole request head must arrive within [`HEAD_DEADLINE`], fit [`MAX_HEAD_BYTES`] and
//!   have at most [`MAX_HEADERS`] header lines;
//! - at most [`MAX_CONNECTIONS`] connections at once, of which at most [`MAX_WEBSOCKETS`]
//!   WebSockets; a refused request or handshake ends its connection at once, freeing the
//!   slot;
//! - the WebSocket needs the token printed in the page's address (`?token=...`), drawn at
//!   start from the operating system's randomness, so a page from anywhere else cannot
//!   drive even if it reaches the port; the page refuses to be framed;
//! - at most [`MAX_QUEUED`] messages wait for the simulation; more are rejected;
//! - restarts at most one per [`RESTART_MIN_INTERVAL`]; at most [`MAX_RECORDINGS`]
//!   recordings per server run and [`MAX_RECORDING_ROWS`] rows in one (an hour at 100 Hz).

use crate::protocol::{self, Hello, Rejected, Rejection, Role};
use crate::recorder::{Recorder, drive_path};
use crate::session::{Applied, Session};
use std::io::{self, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};
use tungstenite::protocol::{
    CloseFrame, Role as WsRole, WebSocketConfig, frame::coding::CloseCode,
};
use tungstenite::{Message, WebSocket};

/// Time between state frames (50 Hz).
pub const FRAME_PERIOD: Duration = Duration::from_millis(20);

/// Longest HTTP request head accepted, bytes.
const MAX_HEAD_BYTES: usize = 8 * 1024;

/// Most header lines in a request head (a browser's WebSocket handshake sends about 15).
pub const MAX_HEADERS: usize = 64;

/// Headers a request may carry at most once: the ones a check or the handshake reads, and
/// the two that frame a body. A second copy is a bad request, never a second opinion.
pub const SINGLE_HEADERS: [&str; 6] = [
    "host",
    "origin",
    "sec-websocket-key",
    "sec-websocket-version",
    "content-length",
    "transfer-encoding",
];

/// Largest WebSocket message read at all, bytes. Messages over
/// [`protocol::MAX_MESSAGE_BYTES`] but under this are rejected and the connection goes on;
/// beyond this the connection is closed, since the frame cannot be skipped cheaply.
const MAX_WS_BYTES: usize = 64 * 1024;

/// Most connections open at once (page requests, handshakes and WebSockets); more get
/// `503`.
pub const MAX_CONNECTIONS: usize = 32;

/// Most WebSockets open at once; more get `503` and their slot back at once.
pub const MAX_WEBSOCKETS: usize = 8;

/// The whole request head must arrive within this.
pub const HEAD_DEADLINE: Duration = Duration::from_secs(2);

/// Most messages from the driver waiting for the simulation thread.
pub const MAX_QUEUED: usize = 64;

/// Shortest time between two restarts.
pub const RESTART_MIN_INTERVAL: Duration = Duration::from_secs(1);

/// Most recordings one server run writes; later drives are not recorded.
pub const MAX_RECORDINGS: u32 = 100;

/// Most rows in one recording (one hour at 100 Hz); the recording ends there.
pub const MAX_RECORDING_ROWS: u64 = 360_000;

/// The page, embedded in the binary.
pub const PAGE: &str = include_str!("../web/index.html");

/// What a finished run left behind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Drives started (1 plus restarts).
    pub drives: u32,
    /// Recordings written, in order.
    pub recordings: Vec<PathBuf>,
}

enum Event {
    Msg(protocol::ClientMsg),
    DriverLeft,
}

struct Shared {
    /// Newest state frame and its number.
    frame: Mutex<(u64, Arc<str>)>,
    world: Arc<str>,
    driver: Mutex<Option<u64>>,
    stop: AtomicBool,
    port: u16,
    token: String,
    websockets: std::sync::atomic::AtomicUsize,
}

/// A fresh token of 128 random bits as 32 hex digits. The randomness is the operating
/// system's, through the standard library's per-process hash keys.
fn new_token() -> String {
    use std::hash::{BuildHasher, Hasher};
    let mut out = String::new();
    for i in 0..2u64 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u64(i);
        h.write_u128(
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos()),
        );
        out.push_str(&format!("{:016x}", h.finish()));
    }
    out
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panicked connection thread must not take the others down with it.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Whether `e` is the peer going away (reset, aborted, a closed pipe).
fn is_hang_up(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::BrokenPipe
            | io::ErrorKind::UnexpectedEof
    )
}

fn log(msg: impl std::fmt::Display) {
    eprintln!("veer drive: {msg}");
}

/// A bound server, not yet running.
#[derive(Debug)]
pub struct Server {
    listener: TcpListener,
    addr: SocketAddr,
    session: Session,
    record: Option<PathBuf>,
    token: String,
}

impl Server {
    /// Binds `127.0.0.1:port` (port 0 picks a free one). Drives are recorded to `record`
    /// (the first drive) and numbered files beside it (later drives), if given.
    ///
    /// # Errors
    /// The port cannot be bound.
    pub fn bind(port: u16, session: Session, record: Option<PathBuf>) -> io::Result<Server> {
        let listener = TcpListener::bind(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port))?;
        let addr = listener.local_addr()?;
        Ok(Server {
            listener,
            addr,
            session,
            record,
            token: new_token(),
        })
    }

    /// The token the WebSocket must present (`/ws?token=...`); the page passes on the one
    /// in its own address.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address, with the token.
    pub fn url(&self) -> String {
        format!("http://{}/?token={}", self.addr, self.token)
    }

    /// Serves until `shutdown` is set, then stops the simulation, writes the last recording
    /// and closes the connections.
    ///
    /// # Errors
    /// The listener fails in a way that is not one connection's problem.
    pub fn run(self, shutdown: Arc<AtomicBool>) -> io::Result<Summary> {
        let Server {
            listener,
            addr,
            session,
            record,
            token,
        } = self;
        listener.set_nonblocking(true)?;
        let shared = Arc::new(Shared {
            frame: Mutex::new((0, Arc::from(state_json(&session)))),
            world: Arc::from(serde_json::to_string(&session.world_msg()).unwrap_or_default()),
            driver: Mutex::new(None),
            stop: AtomicBool::new(false),
            port: addr.port(),
            token,
            websockets: std::sync::atomic::AtomicUsize::new(0),
        });
        let (tx, rx) = sync_channel(MAX_QUEUED);
        let sim = {
            let shared = Arc::clone(&shared);
            thread::Builder::new()
                .name("veer-drive-sim".into())
                .spawn(move || simulate(session, record, rx, &shared))?
        };
        let next_id = AtomicU64::new(1);
        let mut conns: Vec<JoinHandle<()>> = Vec::new();
        while !shutdown.load(Ordering::Relaxed) {
            match listener.accept() {
                Ok((stream, peer)) => {
                    conns.retain(|h| !h.is_finished());
                    if conns.len() >= MAX_CONNECTIONS {
                        log(format!("{peer}: too many connections, refused"));
                        let mut s = stream;
                        let _ = s.set_nonblocking(false);
                        let _ = respond(&mut s, "503 Service Unavailable", "text/plain", b"busy");
                        continue;
                    }
                    let id = next_id.fetch_add(1, Ordering::Relaxed);
                    let shared = Arc::clone(&shared);
                    let tx = tx.clone();
                    let h = thread::Builder::new()
                        .name(format!("veer-drive-conn-{id}"))
                        .spawn(move || {
                            match connection(stream, id, &shared, &tx) {
                                // A browser tab closed or reloaded: an ordinary end of a
                                // connection, not something to report.
                                Err(e) if is_hang_up(&e) => {}
                                Err(e) => log(format!("{peer}: {e}")),
                                Ok(()) => {}
                            }
                        })?;
                    conns.push(h);
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    thread::sleep(Duration::from_millis(20));
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    // E.g. out of file descriptors: wait rather than spin or give up.
                    log(format!("accept: {e}"));
                    thread::sleep(Duration::from_millis(200));
                }
            }
        }
        shared.stop.store(true, Ordering::Relaxed);
        for h in conns {
            let _ = h.join();
        }
        drop(tx);
        sim.join()
            .map_err(|_| io::Error::other("the simulation thread panicked"))
    }
}

fn state_json(session: &Session) -> String {
    serde_json::to_string(&session.state_msg()).unwrap_or_default()
}

/// The simulation thread: real-time stepping, events, frames, recording.
fn simulate(
    mut session: Session,
    record: Option<PathBuf>,
    rx: Receiver<Event>,
    shared: &Shared,
) -> Summary {
    let mut summary = Summary {
        drives: 1,
        recordings: Vec::new(),
    };
    let open = |n: u32, session: &Session| -> Option<Recorder> {
        let base = record.as_ref()?;
        if n > MAX_RECORDINGS {
            if n == MAX_RECORDINGS + 1 {
                log(format!(
                    "{MAX_RECORDINGS} drives recorded: later drives are not"
                ));
            }
            return None;
        }
        let path = drive_path(base, n);
        Recorder::open(&path, session)
            .map_err(|e| log(format!("cannot record to {}: {e}", path.display())))
            .ok()
    };
    let close = |r: Option<Recorder>, summary: &mut Summary| {
        if let Some(r) = r {
            let rows = r.rows();
            match r.finish() {
                Ok(p) => {
                    log(format!("drive recorded to {} ({rows} steps)", p.display()));
                    summary.recordings.push(p);
                }
                Err(e) => log(format!("cannot finish the recording: {e}")),
            }
        }
    };
    let mut recorder = open(1, &session);
    let step = Duration::from_secs_f64(session.control_dt_s());
    let mut next_step = Instant::now();
    let mut next_frame = Instant::now();
    let mut seq = 0u64;
    let mut last_restart: Option<Instant> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        while let Ok(ev) = rx.try_recv() {
            match ev {
                Event::Msg(protocol::ClientMsg::Restart { .. })
                    if last_restart.is_some_and(|t| t.elapsed() < RESTART_MIN_INTERVAL) =>
                {
                    log("a restart came too soon after the last one: ignored");
                }
                Event::Msg(m) => {
                    let restart = matches!(m, protocol::ClientMsg::Restart { .. });
                    if restart {
                        last_restart = Some(Instant::now());
                    }
                    if session.apply(m) == Applied::Restarted {
                        close(recorder.take(), &mut summary);
                        summary.drives = session.drive();
                        recorder = open(session.drive(), &session);
                        next_frame = Instant::now();
                    }
                }
                Event::DriverLeft => session.release_input(),
            }
        }
        let now = Instant::now();
        // Nobody driving and the robot at rest: time stands still, so a recording holds no
        // idle rows before the first page connects or after the last one has gone.
        let idle = lock(&shared.driver).is_none() && session.at_rest();
        if idle {
            next_step = now + step;
        }
        let mut n = 0;
        while !idle && next_step <= now && n < 20 {
            if let Some(row) = session.step()
                && let Some(r) = recorder.as_mut()
            {
                if let Err(e) = r.row(&row) {
                    log(format!("recording stopped: {e}"));
                    recorder = None;
                } else if r.rows() >= MAX_RECORDING_ROWS {
                    log(format!(
                        "the recording reached {MAX_RECORDING_ROWS} steps: it ends here"
                    ));
                    close(recorder.take(), &mut summary);
                }
            }
            next_step += step;
            n += 1;
        }
        if n == 20 {
            // Far behind (the machine was busy): drop the backlog rather than race to
            // catch up, so the robot never jumps.
            next_step = now + step;
        }
        if next_frame <= now {
            seq += 1;
            *lock(&shared.frame) = (seq, Arc::from(state_json(&session)));
            next_frame += FRAME_PERIOD;
            if next_frame < now {
                next_frame = now + FRAME_PERIOD;
            }
        }
        let wake = next_step.min(next_frame);
        thread::sleep(wake.saturating_duration_since(Instant::now()));
    }
    close(recorder.take(), &mut summary);
    summary
}

fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8]) -> io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
         Content-Security-Policy: default-src 'none'; script-src 'unsafe-inline'; \
         style-src 'unsafe-inline'; connect-src 'self'; img-src data:; \
         frame-ancestors 'none'\r\nX-Frame-Options: DENY\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    stream.write_all(body)?;
    stream.flush()
}

/// A parsed request head.
struct Head {
    method: String,
    path: String,
    headers: Vec<(String, String)>,
}

impl Head {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
    fn header_has(&self, name: &str, token: &str) -> bool {
        self.header(name)
            .is_some_and(|v| v.split(',').any(|t| t.trim().eq_ignore_ascii_case(token)))
    }
}

/// Reads a request head; returns it and any bytes read past it.
fn read_head(stream: &mut TcpStream) -> io::Result<Result<(Head, Vec<u8>), &'static str>> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    let deadline = Instant::now() + HEAD_DEADLINE;
    let end = loop {
        // The deadline is for the whole head: a client sending a byte at a time cannot
        // hold its slot longer.
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(Err("408 Request Timeout"));
        }
        stream.set_read_timeout(Some(left))?;
        let n = match stream.read(&mut chunk) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                return Ok(Err("408 Request Timeout"));
            }
            Err(e) => return Err(e),
        };
        if n == 0 {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "closed before the request head ended",
            ));
        }
        buf.extend_from_slice(&chunk[..n]);
        let found = buf.windows(4).position(|w| w == b"\r\n\r\n");
        if found.map_or(buf.len(), |i| i + 4) > MAX_HEAD_BYTES {
            return Ok(Err("431 Request Header Fields Too Large"));
        }
        if let Some(i) = found {
            break i;
        }
    };
    let rest = buf[end + 4..].to_vec();
    let Ok(text) = std::str::from_utf8(&buf[..end]) else {
        return Ok(Err("400 Bad Request"));
    };
    let mut lines = text.split("\r\n");
    let mut first = lines.next().unwrap_or("").split(' ');
    let (Some(method), Some(path), Some(version)) = (first.next(), first.next(), first.next())
    else {
        return Ok(Err("400 Bad Request"));
    };
    if !version.starts_with("HTTP/1.") {
        return Ok(Err("505 HTTP Version Not Supported"));
    }
    let mut headers: Vec<(String, String)> = Vec::new();
    for line in lines {
        let Some((k, v)) = line.split_once(':') else {
            return Ok(Err("400 Bad Request"));
        };
        // A name is a token: no space before the colon, no folded continuation line.
        if k.is_empty() || !k.bytes().all(is_token_byte) {
            return Ok(Err("400 Bad Request"));
        }
        if v.bytes().any(|b| (b < 0x20 && b != b'\t') || b == 0x7f) {
            return Ok(Err("400 Bad Request"));
        }
        if headers.len() >= MAX_HEADERS {
            return Ok(Err("431 Request Header Fields Too Large"));
        }
        let single = SINGLE_HEADERS.iter().any(|h| k.eq_ignore_ascii_case(h));
        if single && headers.iter().any(|(n, _)| n.eq_ignore_ascii_case(k)) {
            return Ok(Err("400 Bad Request"));
        }
        headers.push((k.to_string(), v.trim().to_string()));
    }
    Ok(Ok((
        Head {
            method: method.to_string(),
            path: path.to_string(),
            headers,
        },
        rest,
    )))
}

/// Whether `b` may be part of a header name (RFC 9110's `tchar`).
fn is_token_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"!#$%&'*+-.^_`|~".contains(&b)
}

/// One connection: a page request or a WebSocket.
fn connection(
    mut stream: TcpStream,
    id: u64,
    shared: &Shared,
    tx: &SyncSender<Event>,
) -> io::Result<()> {
    stream.set_nonblocking(false)?;
    stream.set_write_timeout(Some(Duration::from_secs(2)))?;
    let (head, rest) = match read_head(&mut stream)? {
        Ok(h) => h,
        Err(status) => return respond(&mut stream, status, "text/plain", status.as_bytes()),
    };
    let host_ok = head
        .header("host")
        .is_some_and(|h| is_loopback_authority(h, shared.port));
    if !host_ok {
        log(format!(
            "refused a request for host {:?}",
            head.header("host")
        ));
        return respond(&mut stream, "403 Forbidden", "text/plain", b"wrong host");
    }
    if head.method != "GET" {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"GET only",
        );
    }
    let path = head.path.split('?').next().unwrap_or("");
    match path {
        "/" | "/index.html" => respond(
            &mut stream,
            "200 OK",
            "text/html; charset=utf-8",
            PAGE.as_bytes(),
        ),
        "/ws" => websocket(stream, &head, rest, id, shared, tx),
        "/favicon.ico" => respond(&mut stream, "204 No Content", "text/plain", b""),
        _ => respond(&mut stream, "404 Not Found", "text/plain", b"not found"),
    }
}

/// Whether `authority` (a `Host` header, or an `Origin` without its scheme) names this
/// server: `127.0.0.1` or `localhost` with its port, or without one when the port is 80,
/// which browsers leave out.
fn is_loopback_authority(authority: &str, port: u16) -> bool {
    let (host, p) = match authority.rsplit_once(':') {
        Some((h, p)) => (h, p.parse::<u16>().ok()),
        None => (authority, Some(80)),
    };
    (host == "127.0.0.1" || host.eq_ignore_ascii_case("localhost")) && p == Some(port)
}

/// Gives a WebSocket slot back when dropped.
struct Slot<'a>(&'a std::sync::atomic::AtomicUsize);

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

fn websocket(
    mut stream: TcpStream,
    head: &Head,
    rest: Vec<u8>,
    id: u64,
    shared: &Shared,
    tx: &SyncSender<Event>,
) -> io::Result<()> {
    let key = head.header("sec-websocket-key");
    let upgrade = head.header_has("upgrade", "websocket")
        && head.header_has("connection", "upgrade")
        && head.header("sec-websocket-version") == Some("13");
    let Some(key) = key.filter(|_| upgrade) else {
        return respond(
            &mut stream,
            "426 Upgrade Required",
            "text/plain",
            b"WebSocket upgrade expected",
        );
    };
    if let Some(origin) = head.header("origin") {
        let own = origin
            .strip_prefix("http://")
            .is_some_and(|a| is_loopback_authority(a, shared.port));
        if !own {
            log(format!("refused a WebSocket from origin {origin:?}"));
            return respond(&mut stream, "403 Forbidden", "text/plain", b"wrong origin");
        }
    }
    let token = head
        .path
        .split_once('?')
        .and_then(|(_, q)| q.split('&').find_map(|kv| kv.strip_prefix("token=")));
    if token != Some(shared.token.as_str()) {
        log("refused a WebSocket without the right token");
        return respond(&mut stream, "403 Forbidden", "text/plain", b"wrong token");
    }
    // The slot is taken before the handshake is answered and given back when it ends.
    let open = shared.websockets.fetch_add(1, Ordering::SeqCst);
    let _slot = Slot(&shared.websockets);
    if open >= MAX_WEBSOCKETS {
        return respond(
            &mut stream,
            "503 Service Unavailable",
            "text/plain",
            b"too many pages",
        );
    }
    let accept = tungstenite::handshake::derive_accept_key(key.as_bytes());
    write!(
        stream,
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Accept: {accept}\r\n\r\n"
    )?;
    stream.flush()?;
    let peer = stream.peer_addr()?;
    stream.set_nodelay(true)?;
    // One thread reads the page's messages and sends the frames: a read blocks until a
    // message arrives or the next frame is due, so the thread wakes at the frame rate.
    stream.set_read_timeout(Some(FRAME_PERIOD))?;
    let config = WebSocketConfig::default()
        .max_message_size(Some(MAX_WS_BYTES))
        .max_frame_size(Some(MAX_WS_BYTES));
    let mut ws = WebSocket::from_partially_read(stream, rest, WsRole::Server, Some(config));

    let role = {
        let mut d = lock(&shared.driver);
        if d.is_none() {
            *d = Some(id);
            Role::Driver
        } else {
            Role::Viewer
        }
    };
    log(format!(
        "{peer} connected ({})",
        if role == Role::Driver {
            "driving"
        } else {
            "view-only: another page is driving"
        }
    ));
    let mut role = role;
    let result = serve_ws(&mut ws, &mut role, id, peer, shared, tx);
    if role == Role::Driver {
        *lock(&shared.driver) = None;
        let _ = tx.send(Event::DriverLeft);
    }
    log(format!("{peer} disconnected"));
    result
}

/// Serves one WebSocket until it closes. A viewer is promoted to driver (and told so with
/// a new `hello`) when the driving page goes, e.g. when a tab is reloaded and the new page
/// connected before the old one had closed.
fn serve_ws(
    ws: &mut WebSocket<TcpStream>,
    role: &mut Role,
    id: u64,
    peer: SocketAddr,
    shared: &Shared,
    tx: &SyncSender<Event>,
) -> io::Result<()> {
    // The socket's own errors keep their kind (a reset is a hang-up, not a failure).
    let to_io = |e: tungstenite::Error| match e {
        tungstenite::Error::Io(e) => e,
        e => io::Error::other(e.to_string()),
    };
    let hello = serde_json::to_string(&Hello::new(*role)).unwrap_or_default();
    ws.send(Message::text(hello)).map_err(to_io)?;
    ws.send(Message::text(shared.world.to_string()))
        .map_err(to_io)?;
    let mut sent_seq = 0;
    let mut rejected = 0u64;
    let mut reject = |ws: &mut WebSocket<TcpStream>, r: Rejection| -> io::Result<()> {
        rejected += 1;
        // Log the first few and then every hundredth, so a misbehaving page cannot flood
        // the terminal.
        if rejected <= 5 || rejected.is_multiple_of(100) {
            log(format!("{peer}: rejected message #{rejected}: {r}"));
        }
        let msg = serde_json::to_string(&Rejected::new(&r)).unwrap_or_default();
        ws.send(Message::text(msg)).map_err(to_io)
    };
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            let _ = ws.close(Some(CloseFrame {
                code: CloseCode::Away,
                reason: "veer drive stopped".into(),
            }));
            let _ = ws.flush();
            return Ok(());
        }
        if *role == Role::Viewer {
            let mut d = lock(&shared.driver);
            if d.is_none() {
                *d = Some(id);
                *role = Role::Driver;
                drop(d);
                log(format!("{peer} now drives"));
                let hello = serde_json::to_string(&Hello::new(*role)).unwrap_or_default();
                ws.send(Message::text(hello)).map_err(to_io)?;
            }
        }
        match ws.read() {
            Ok(Message::Text(text)) => match protocol::parse_client(text.as_str()) {
                Ok(_) if *role == Role::Viewer => reject(ws, Rejection::ViewOnly)?,
                Ok(m) => match tx.try_send(Event::Msg(m)) {
                    Ok(()) => {}
                    Err(TrySendError::Full(_)) => reject(ws, Rejection::Busy)?,
                    Err(TrySendError::Disconnected(_)) => return Ok(()),
                },
                Err(r) => reject(ws, r)?,
            },
            Ok(Message::Binary(_)) => reject(ws, Rejection::Binary)?,
            Ok(_) => {} // ping, pong, close (answered by tungstenite), raw frames
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) => {}
            Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed) => {
                return Ok(());
            }
            Err(e) => return Err(to_io(e)),
        }
        let (seq, frame) = {
            let f = lock(&shared.frame);
            (f.0, Arc::clone(&f.1))
        };
        if seq != sent_seq {
            sent_seq = seq;
            ws.send(Message::text(frame.to_string())).map_err(to_io)?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_port_may_be_left_out_of_host_and_origin() {
        assert!(is_loopback_authority("127.0.0.1:8080", 8080));
        assert!(is_loopback_authority("localhost:8080", 8080));
        assert!(!is_loopback_authority("127.0.0.1", 8080));
        assert!(is_loopback_authority("127.0.0.1", 80));
        assert!(is_loopback_authority("LOCALHOST", 80));
        assert!(is_loopback_authority("127.0.0.1:80", 80));
        assert!(!is_loopback_authority("evil.example:80", 80));
        assert!(!is_loopback_authority("127.0.0.1:8081", 8080));
        assert!(!is_loopback_authority("127.0.0.1:x", 80));
    }

    #[test]
    fn tokens_are_long_and_fresh() {
        let (a, b) = (new_token(), new_token());
        assert_eq!(a.len(), 32);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }

    #[test]
    fn a_closed_tab_is_a_hang_up_and_a_real_failure_is_not() {
        for kind in [
            io::ErrorKind::ConnectionReset,
            io::ErrorKind::BrokenPipe,
            io::ErrorKind::ConnectionAborted,
        ] {
            assert!(is_hang_up(&io::Error::from(kind)), "{kind:?}");
        }
        assert!(!is_hang_up(&io::Error::other("bad frame")));
        assert!(!is_hang_up(&io::Error::from(
            io::ErrorKind::PermissionDenied
        )));
    }
}
