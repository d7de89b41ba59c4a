//! `veer-board`: the board's control core on a host, over UDP or a serial line. It answers
//! every `Sense` frame at once with a `Command`, and runs a cycle on its own clock when a
//! control period passes with none (so a robot that lost the link is still commanded to
//! stop). Run it against `veer hil`; docs/firmware.md has the protocol.

use clap::Parser;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use veer_board::Board;
use veer_wire::Message;
use veer_wire::link::Link;

/// The board for hardware in the loop.
#[derive(Parser, Debug)]
#[command(name = "veer-board", version, about)]
struct Args {
    /// Listen for the robot on this UDP address (`127.0.0.1:7700`).
    #[arg(long, conflicts_with = "serial", required_unless_present = "serial")]
    udp: Option<String>,
    /// Talk to the robot over this serial device (`/dev/ttyUSB0`, a pseudo-terminal).
    #[arg(long)]
    serial: Option<String>,
    /// Baud rate of the serial line.
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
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
    let mut board = Board::new(&preset).map_err(|e| format!("--preset {}: {e:?}", args.preset))?;
    let mut link = match (&args.udp, &args.serial) {
        (Some(a), _) => Link::udp_listen(a).map_err(|e| format!("--udp {a}: {e}"))?,
        (_, Some(p)) => Link::serial(p, args.baud).map_err(|e| format!("--serial {p}: {e}"))?,
        _ => return Err("give --udp ADDR or --serial PATH".into()),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s = Arc::clone(&stop);
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed))
        .map_err(|e| format!("cannot install the Ctrl-C handler: {e}"))?;
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let start = Instant::now();
    let clock = || start.elapsed().as_secs_f64();
    let mut next = Instant::now() + period;
    eprintln!("veer-board: preset {}, waiting for frames", args.preset);
    while !stop.load(Ordering::Relaxed) {
        if args.duration_s.is_some_and(|d| clock() >= d) {
            break;
        }
        match link.recv(next).map_err(|e| format!("link: {e}"))? {
            Some(Message::Sense(s)) => {
                board.on_sense(s, clock());
                let c = board.cycle(clock());
                link.send(&Message::Command(c))
                    .map_err(|e| format!("link: {e}"))?;
                next = Instant::now() + period;
            }
            Some(Message::Command(_)) => {} // not for a board
            None => {
                let c = board.cycle(clock());
                link.send(&Message::Command(c))
                    .map_err(|e| format!("link: {e}"))?;
                next += period;
                if next < Instant::now() {
                    next = Instant::now() + period;
                }
            }
        }
    }
    let c = board.counters;
    eprintln!(
        "veer-board: {}; sense frames used {}, late {}, duplicated {}; cycles without a fresh frame {}",
        link.describe(),
        c.used,
        c.late,
        c.duplicated,
        c.starved_cycles
    );
    Ok(())
}
