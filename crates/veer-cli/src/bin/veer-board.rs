//! `veer-board`: the board's control core on a host, over UDP or a serial line. It answers
//! every `Sense` frame at once with a `Command`, and runs a cycle on its own clock when a
//! control period passes with none (so a robot that lost the link is still commanded to
//! stop). With a key (`--key-file`) every frame is authenticated and a session begins only
//! with a handshake; without one the link is open and it says so. Run it against
//! `veer hil`; docs/firmware.md has the protocol and the threat model.

use clap::Parser;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use veer_board::{Board, Reply};
use veer_wire::link::{Link, OsNonces};
use veer_wire::{MAX_FRAME, Message};

/// The board for hardware in the loop.
#[derive(Parser, Debug)]
#[command(name = "veer-board", version, about)]
struct Args {
    /// Listen for the robot on this UDP address, bound exactly as given (`--udp` alone:
    /// 127.0.0.1:7700, the loopback only; 0.0.0.0:PORT listens on every interface).
    #[arg(
        long,
        conflicts_with = "serial",
        required_unless_present = "serial",
        num_args = 0..=1,
        default_missing_value = veer_wire::link::DEFAULT_BOARD_ADDR,
        value_name = "ADDR"
    )]
    udp: Option<String>,
    /// Talk to the robot over this serial device (`/dev/ttyUSB0`, a pseudo-terminal).
    #[arg(long)]
    serial: Option<String>,
    /// Baud rate of the serial line.
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
    /// The pre-shared key: a file of 64 hexadecimal digits (default: the file named by
    /// VEER_HIL_KEY_FILE; with neither, the link is open and unauthenticated).
    #[arg(long, value_name = "PATH")]
    key_file: Option<PathBuf>,
    /// The assist preset.
    #[arg(long, default_value = "recommended")]
    preset: String,
    /// Control rate when no frame comes, Hz.
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// Stop after this many seconds (default: Ctrl-C).
    #[arg(long)]
    duration_s: Option<f64>,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e}\n"));
            ExitCode::from(2)
        }
    }
}

fn run(args: Args) -> Result<(), String> {
    if !(args.rate_hz.is_finite() && (1.0..=1000.0).contains(&args.rate_hz)) {
        return Err(format!(
            "--rate-hz: must be in [1, 1000] (got {})",
            args.rate_hz
        ));
    }
    let preset = veer_presets::by_name(&args.preset).ok_or_else(|| {
        format!(
            "--preset: unknown `{}`; known: {}",
            args.preset,
            veer_presets::NAMES.join(", ")
        )
    })?;
    let key = veer_wire::link::key_from(args.key_file.as_deref())?;
    let board = match &key {
        Some((k, _)) => Board::with_key(&preset, k),
        None => Board::new(&preset),
    };
    let mut board = board.map_err(|e| format!("--preset {}: {e:?}", args.preset))?;
    let mut link = match (&args.udp, &args.serial) {
        (Some(a), _) => Link::udp_bind(a).map_err(|e| format!("--udp {a}: {e}"))?,
        (_, Some(p)) => Link::serial(p, args.baud).map_err(|e| format!("--serial {p}: {e}"))?,
        _ => return Err("give --udp ADDR or --serial PATH".into()),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s = Arc::clone(&stop);
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed))
        .map_err(|e| format!("cannot install the Ctrl-C handler: {e}"))?;
    match &key {
        Some((_, path)) => {
            if veer_wire::link::key_file_is_shared(path) {
                eprintln!(
                    "veer-board: warning: {}: readable by others; chmod 600 it",
                    path.display()
                );
            }
            eprintln!(
                "veer-board: frames authenticated under the key in {}",
                path.display()
            );
        }
        None => eprintln!("veer-board: {}", veer_wire::link::OPEN_LINK_WARNING),
    }
    if link.local_addr().is_some_and(|a| a.ip().is_unspecified()) {
        eprintln!("veer-board: listening on every interface (as asked)");
    }
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let start = Instant::now();
    let clock = || start.elapsed().as_secs_f64();
    let mut next = Instant::now() + period;
    eprintln!("veer-board: preset {}, waiting for frames", args.preset);
    while !stop.load(Ordering::Relaxed) {
        if args.duration_s.is_some_and(|d| clock() >= d) {
            break;
        }
        let frame = match link.recv(next).map_err(|e| format!("link: {e}"))? {
            Some(Ok(f)) => f,
            Some(Err(e)) => {
                board.on_bad_frame(e);
                continue;
            }
            None => {
                let c = board.cycle(clock());
                send(&mut board, &mut link, &Message::Command(c), None)?;
                next += period;
                if next < Instant::now() {
                    next = Instant::now() + period;
                }
                continue;
            }
        };
        match board.on_frame(frame.bytes(), clock(), &mut OsNonces) {
            Reply::Command(c) => {
                // An open link answers whoever sent the last good frame; a keyed one only
                // the peer of its handshake.
                if let (false, Some(from)) = (board.is_keyed(), frame.from) {
                    link.set_peer(from);
                }
                send(&mut board, &mut link, &Message::Command(c), None)?;
                next = Instant::now() + period;
            }
            Reply::ToSender(m) => send(&mut board, &mut link, &m, frame.from)?,
            Reply::NewSession => {
                if let Some(from) = frame.from {
                    link.set_peer(from);
                }
            }
            Reply::Nothing => {}
        }
    }
    let c = board.counters;
    let l = board.link_counters();
    eprintln!(
        "veer-board: {} frames sent, {} received; refused: {} damaged, {} unauthenticated, {} replayed; {} sessions by handshake; sense frames used {}, late {}, duplicated {}; cycles without a fresh frame {}",
        link.sent,
        l.received,
        l.corrupted,
        l.unauthenticated,
        l.replayed,
        l.handshakes,
        c.used,
        c.late,
        c.duplicated,
        c.starved_cycles
    );
    Ok(())
}

/// Seals and sends `msg` to `to` (UDP; the peer if `None`). A keyed board with no session
/// has no one to command: nothing is sent.
fn send(
    board: &mut Board,
    link: &mut Link,
    msg: &Message,
    to: Option<SocketAddr>,
) -> Result<(), String> {
    let mut buf = [0u8; MAX_FRAME];
    match board.encode(msg, &mut buf) {
        Ok(n) => link
            .send_to(&buf[..n], to)
            .map_err(|e| format!("link: {e}")),
        Err(veer_wire::FrameError::NoSession) => Ok(()),
        Err(e) => Err(format!("link: cannot encode a frame: {}", e.describe())),
    }
}
