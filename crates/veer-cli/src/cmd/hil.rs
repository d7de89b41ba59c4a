//! `veer hil`: hardware in the loop. The simulator plays the robot: each control period, in
//! real time, it sends a board the readings, the encoder speed and the operator's stick
//! (`veer_wire::Sense`) and drives with the board's answer (`veer_wire::Command`). The
//! simulator's own assist is off: the board is the assist. docs/firmware.md has the
//! protocol.
//!
//! The robot side of the link: a command that does not come within the period is lost,
//! and the robot keeps the last one it had for up to [`HOLD_S`], then brakes to rest (a
//! motor driver's own watchdog). Late and duplicated answers are counted; a late one is
//! used only if it is newer than the one in force. It takes frames only from the board's
//! address, and with a key (`--key-file`) only those of the session its handshake opened:
//! the rest are refused and counted, never obeyed. Without a key the link is open, and it
//! says so on stderr.

use super::common::load_scenario;
use crate::error::{CliError, CliResult};
use rand::RngExt as _;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use veer_assist::OperatorCommand;
use veer_sim::episode::{self, Summary};
use veer_sim::operator::Operator;
use veer_sim::sim::{Observation, Simulator};
use veer_wire::link::Link;
use veer_wire::session::{Counters, Initiator, ToRobot};
use veer_wire::{Command, MAX_FRAME, MAX_SENSORS, Message, Nonce, Sealer, Sense};

/// How long the robot keeps a command when the board's answers stop, s.
pub const HOLD_S: f64 = 0.1;

/// Arguments of `veer hil`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file, or the name of a shipped scenario (`course-fig4`).
    pub scenario: String,
    /// The board's UDP address (`--udp` alone: 127.0.0.1:7700).
    #[arg(
        long,
        conflicts_with = "serial",
        required_unless_present = "serial",
        num_args = 0..=1,
        default_missing_value = veer_wire::link::DEFAULT_BOARD_ADDR,
        value_name = "ADDR"
    )]
    pub udp: Option<String>,
    /// The robot's own UDP address, bound exactly as given (default: the loopback, any free
    /// port; a board on another machine needs this machine's address on that network).
    #[arg(long, value_name = "ADDR", requires = "udp")]
    pub bind: Option<String>,
    /// The pre-shared key: a file of 64 hexadecimal digits (default: the file named by
    /// VEER_HIL_KEY_FILE; with neither, the link is open and unauthenticated).
    #[arg(long, value_name = "PATH")]
    pub key_file: Option<std::path::PathBuf>,
    /// The board's serial device.
    #[arg(long)]
    pub serial: Option<String>,
    /// Baud rate of the serial line.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Seed for sensor noise, the operator and the injected link faults (default: the
    /// scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// Drop this share of the frames sent to the board (0 to 0.5), to test the fail-safe.
    #[arg(long, default_value_t = 0.0)]
    pub drop: f64,
    /// Corrupt one byte of this share of the frames sent (0 to 0.5).
    #[arg(long, default_value_t = 0.0)]
    pub corrupt: f64,
    /// Send this share of the frames twice (0 to 0.5).
    #[arg(long, default_value_t = 0.0)]
    pub duplicate: f64,
    /// How long to wait for the board's first answer, s.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub wait_s: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What crossed the link, for the summary.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct LinkReport {
    /// Whether frames were authenticated under a key.
    pub authenticated: bool,
    /// Frames and refused frames, as the robot's side saw them.
    pub frames: Counters,
    /// Periods whose command did not come in time.
    pub lost: u64,
    /// Answers that came after a newer one, or after their period.
    pub late: u64,
    /// Answers repeating one already in force.
    pub duplicated: u64,
    /// Periods spent braking because the board went quiet beyond the hold.
    pub braked_for_silence: u64,
    /// Frames dropped, corrupted and duplicated on purpose (`--drop` etc.).
    pub injected_dropped: u64,
    /// See `injected_dropped`.
    pub injected_corrupted: u64,
    /// See `injected_dropped`.
    pub injected_duplicated: u64,
}

#[derive(Serialize)]
struct HilSummary<'a> {
    #[serde(flatten)]
    run: &'a Summary,
    link: LinkReport,
}

struct Faults {
    drop: f64,
    corrupt: f64,
    duplicate: f64,
    rng: Pcg64Mcg,
}

/// The robot's end of the link, as the episode's operator.
struct Robot {
    operator: Box<dyn Operator>,
    link: Link,
    /// The robot's end of the link: the key, the handshake, the session.
    end: Initiator,
    faults: Faults,
    report: LinkReport,
    seq: u32,
    /// The command in force, and when it came.
    command: Option<(Command, Instant)>,
    period: Duration,
    next: Instant,
    stop: Arc<AtomicBool>,
    error: Option<String>,
}

impl Robot {
    fn send(&mut self, msg: &Message) -> std::io::Result<()> {
        let f = &mut self.faults;
        if f.drop > 0.0 && f.rng.random::<f64>() < f.drop {
            self.report.injected_dropped += 1;
            return Ok(());
        }
        let mut buf = [0u8; MAX_FRAME];
        let n = self
            .end
            .encode(msg, &mut buf)
            .map_err(|e| std::io::Error::other(e.describe()))?;
        if f.corrupt > 0.0 && f.rng.random::<f64>() < f.corrupt {
            // One byte before the delimiter, never turned into a delimiter itself.
            let i = (f.rng.random::<f64>() * (n - 1) as f64) as usize;
            let flip = if buf[i] == 0x01 { 0x02 } else { 0x01 };
            buf[i] ^= flip;
            self.report.injected_corrupted += 1;
        }
        self.link.send(&buf[..n])?;
        if f.duplicate > 0.0 && f.rng.random::<f64>() < f.duplicate {
            self.report.injected_duplicated += 1;
            self.link.send(&buf[..n])?;
        }
        Ok(())
    }

    /// The next frame from the board that passes its checks, until `deadline`: a command,
    /// or (in a handshake) a proof to send. Frames from other addresses and frames that
    /// fail are counted and skipped.
    fn next_from_board(&mut self, deadline: Instant) -> std::io::Result<Option<ToRobot>> {
        while let Some(frame) = self.link.recv(deadline)? {
            let frame = match frame {
                Ok(f) => f,
                Err(e) => {
                    self.end.counters.refuse(e);
                    continue;
                }
            };
            if frame.from.is_some() && frame.from != self.link.peer() {
                self.end.counters.foreign += 1;
                continue;
            }
            match self.end.receive(frame.bytes()) {
                ToRobot::Nothing => {}
                to => return Ok(Some(to)),
            }
        }
        Ok(None)
    }

    /// Seals and sends `msg` as it is (no injected faults: the handshake and the wait).
    fn send_clean(&mut self, msg: &Message) -> std::io::Result<()> {
        let mut buf = [0u8; MAX_FRAME];
        let n = self
            .end
            .encode(msg, &mut buf)
            .map_err(|e| std::io::Error::other(e.describe()))?;
        self.link.send(&buf[..n])
    }

    /// Takes the board's answers until `deadline` or the answer to `seq`.
    fn receive(&mut self, seq: u32, deadline: Instant) -> std::io::Result<()> {
        while let Some(to) = self.next_from_board(deadline)? {
            let c = match to {
                ToRobot::Command(c) => c,
                ToRobot::Reply(m) => {
                    self.send_clean(&m)?;
                    continue;
                }
                ToRobot::Nothing => continue,
            };
            match self.command {
                Some((held, _)) if c.seq == held.seq => self.report.duplicated += 1,
                Some((held, _)) if c.seq.wrapping_sub(held.seq) > u32::MAX / 2 => {
                    self.report.late += 1
                }
                _ => {
                    if c.seq != seq {
                        self.report.late += 1; // an answer to an earlier period
                    }
                    self.command = Some((c, Instant::now()));
                }
            }
            if c.seq == seq {
                return Ok(());
            }
        }
        self.report.lost += 1;
        Ok(())
    }
}

fn sense_of(obs: &Observation, session: u32, seq: u32, cmd: &OperatorCommand) -> Sense {
    let mut ranges_m = [f32::INFINITY; MAX_SENSORS];
    for (r, reading) in ranges_m.iter_mut().zip(obs.readings()) {
        *r = match reading {
            veer_assist::Reading::Distance(d) => *d as f32,
            veer_assist::Reading::NoReturn => f32::INFINITY,
            veer_assist::Reading::Fault(_) => f32::NAN,
        };
    }
    Sense {
        session,
        seq,
        ranges_m,
        n_sensors: obs.n_sensors.min(MAX_SENSORS) as u8,
        speed_mps: obs.odometry_mps as f32,
        operator_steer_rad: cmd.steer_rad as f32,
        operator_force_n: cmd.force_n as f32,
    }
}

impl Operator for Robot {
    fn reset(&mut self, seed: u64) {
        self.operator.reset(seed);
    }

    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        let op = self.operator.command(obs);
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        self.next += self.period;
        let session = self.end.session();
        let result = self
            .send(&Message::Sense(sense_of(obs, session, seq, &op)))
            .and_then(|()| self.receive(seq, self.next));
        if let Err(e) = result {
            self.error.get_or_insert(format!("link: {e}"));
            self.stop.store(true, Ordering::Relaxed);
        }
        // Real time: wait out the period.
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        } else {
            self.next = now;
        }
        let fresh = self.command.filter(|(_, at)| {
            at.elapsed().as_secs_f64() <= HOLD_S && !self.stop.load(Ordering::Relaxed)
        });
        match fresh {
            Some((c, _)) => OperatorCommand {
                steer_rad: c.steer_rad as f64,
                force_n: c.force_n as f64,
                stamp_s: obs.t_s,
            },
            None => {
                // The board is quiet: the motor driver brakes against the motion.
                self.report.braked_for_silence += 1;
                let u = obs.state.ux_mps;
                let force = if u.abs() < 0.01 {
                    0.0
                } else {
                    -3.0 * u.signum()
                };
                OperatorCommand {
                    steer_rad: 0.0,
                    force_n: force,
                    stamp_s: obs.t_s,
                }
            }
        }
    }
}

/// A fresh session number and handshake nonce from the operating system.
fn fresh() -> CliResult<(u32, Nonce)> {
    use veer_wire::session::NonceSource as _;
    let mut os = veer_wire::link::OsNonces;
    match (os.nonce(), os.nonce()) {
        (Some(s), Some(nonce)) => Ok((u32::from_le_bytes([s[0], s[1], s[2], s[3]]), nonce)),
        _ => Err(CliError::run("no random numbers from the operating system")),
    }
}

/// The robot's own UDP address: `--bind` as given, else the loopback of the board's
/// family on a free port. A board elsewhere needs `--bind`: veer never listens on every
/// interface unless asked.
fn robot_address(board: &str, bind: Option<&str>) -> CliResult<String> {
    if let Some(b) = bind {
        return Ok(b.to_string());
    }
    let peer: std::net::SocketAddr = board
        .parse()
        .map_err(|e| CliError::input(format!("--udp {board}: {e}")))?;
    if !peer.ip().is_loopback() {
        return Err(CliError::input(format!(
            "--udp {board}: not a loopback address; give --bind with this machine's address on that network (for example --bind 0.0.0.0:0 for every interface)"
        )));
    }
    Ok(if peer.is_ipv4() {
        "127.0.0.1:0".into()
    } else {
        "[::1]:0".into()
    })
}

fn share(name: &str, v: f64) -> CliResult<f64> {
    if (0.0..=0.5).contains(&v) {
        Ok(v)
    } else {
        Err(CliError::input(format!(
            "--{name}: must be in [0, 0.5] (got {v})"
        )))
    }
}

/// Runs `veer hil`.
pub fn run(args: &Args) -> CliResult {
    let mut scenario = load_scenario(&args.scenario)?;
    scenario.set_assist(false); // the board is the assist
    let seed = args.seed.unwrap_or(scenario.seed);
    let faults = Faults {
        drop: share("drop", args.drop)?,
        corrupt: share("corrupt", args.corrupt)?,
        duplicate: share("duplicate", args.duplicate)?,
        rng: Pcg64Mcg::new(seed as u128 ^ 0x6869_6c00),
    };
    if !(args.wait_s.is_finite() && args.wait_s > 0.0) {
        return Err(CliError::input(format!(
            "--wait-s: must be a positive number of seconds (got {})",
            args.wait_s
        )));
    }
    if scenario.setup.robot.sensors.len() > MAX_SENSORS {
        return Err(CliError::input(format!(
            "{}: {} sensors; the wire protocol carries at most {MAX_SENSORS}",
            scenario.name,
            scenario.setup.robot.sensors.len()
        )));
    }
    let key = veer_wire::link::key_from(args.key_file.as_deref()).map_err(CliError::input)?;
    let link = match (&args.udp, &args.serial) {
        (Some(a), _) => {
            let local = robot_address(a, args.bind.as_deref())?;
            Link::udp_connect(&local, a)
                .map_err(|e| CliError::input(format!("--udp {a} (from --bind {local}): {e}")))?
        }
        (_, Some(p)) => {
            Link::serial(p, args.baud).map_err(|e| CliError::input(format!("--serial {p}: {e}")))?
        }
        _ => return Err(CliError::input("give --udp ADDR or --serial PATH")),
    };
    let sealer = match &key {
        Some((k, path)) => {
            if veer_wire::link::key_file_is_shared(path) {
                eprintln!(
                    "veer hil: warning: {}: readable by others; chmod 600 it",
                    path.display()
                );
            }
            Sealer::keyed(k)
        }
        None => {
            eprintln!("veer hil: {}", veer_wire::link::OPEN_LINK_WARNING);
            Sealer::open()
        }
    };
    let operator = scenario
        .operator
        .build(&scenario.path_m)
        .map_err(|e| CliError::input(format!("{}: operator: {e}", scenario.name)))?;
    let stop = super::common::ctrl_c()?;
    let period = Duration::from_secs_f64(scenario.setup.timing.control_dt_s);
    let (session, nonce) = fresh()?;
    let mut robot = Robot {
        operator,
        link,
        // New at each start, whatever the seed.
        end: Initiator::new(sealer, session, nonce),
        faults,
        report: LinkReport::default(),
        seq: 0,
        command: None,
        period,
        next: Instant::now(),
        stop: Arc::clone(&stop),
        error: None,
    };

    // Wait for the board: the robot at rest, the stick neutral, until it answers (and for
    // half a second more, so that its watchdog sees a fresh neutral command). With a key,
    // the hello, challenge and proof come first; a proof that no command follows within
    // RETRY_PERIODS is begun again with fresh nonces.
    const RETRY_PERIODS: u32 = 50;
    let mut sim = Simulator::new(scenario.setup.clone());
    sim.reset(seed);
    let waited = Instant::now();
    let mut answered: Option<Instant> = None;
    let mut unanswered = 0u32;
    let link_error = |e: std::io::Error| CliError::run(format!("link: {e}"));
    while answered.is_none_or(|t| t.elapsed().as_secs_f64() < 0.5) {
        if stop.load(Ordering::Relaxed) {
            return Err(CliError::run("interrupted before the board answered"));
        }
        if waited.elapsed().as_secs_f64() > args.wait_s {
            let why = if robot.end.is_keyed() {
                " (is veer-board running on the same address, with the same key?)"
            } else {
                " (is veer-board running on the same address, without a key?)"
            };
            return Err(CliError::run(format!(
                "no answer from the board within {} s{why}; {} frames refused as unauthenticated",
                args.wait_s, robot.end.counters.unauthenticated
            )));
        }
        let msg = match robot.end.hello() {
            Some(hello) => hello,
            None => {
                robot.seq = robot.seq.wrapping_add(1);
                let idle = OperatorCommand::idle(0.0);
                let session = robot.end.session();
                Message::Sense(sense_of(sim.observation(), session, robot.seq, &idle))
            }
        };
        robot.send_clean(&msg).map_err(link_error)?;
        let deadline = Instant::now() + period;
        while let Some(to) = robot.next_from_board(deadline).map_err(link_error)? {
            match to {
                ToRobot::Command(_) => {
                    answered.get_or_insert_with(Instant::now);
                }
                ToRobot::Reply(proof) => {
                    unanswered = 0;
                    robot.send_clean(&proof).map_err(link_error)?;
                }
                ToRobot::Nothing => {}
            }
        }
        if robot.end.hello().is_none() && !robot.end.is_established() {
            unanswered += 1;
            if unanswered >= RETRY_PERIODS {
                let (session, nonce) = fresh()?;
                robot.end.restart(session, nonce);
                unanswered = 0;
            }
        }
    }
    robot.command = None;
    robot.report = LinkReport::default();
    robot.end.counters = Counters {
        handshakes: robot.end.counters.handshakes,
        ..Counters::default()
    };
    robot.link.sent = 0;
    robot.next = Instant::now();
    let summary = episode::run(&mut sim, &mut robot, seed, false)
        .map(|(s, _)| s)
        .map_err(|f| CliError::run(format!("{}: {f}", scenario.name)))?;
    if let Some(e) = robot.error {
        return Err(CliError::run(e));
    }
    if stop.load(Ordering::Relaxed) {
        return Err(CliError::run("interrupted"));
    }
    robot.report.authenticated = robot.end.is_keyed();
    robot.report.frames = Counters {
        sent: robot.link.sent,
        ..robot.end.counters
    };
    let report = robot.report;
    if args.json {
        let json = serde_json::to_string_pretty(&HilSummary {
            run: &summary,
            link: report,
        })
        .map_err(|e| CliError::run(e.to_string()))?;
        outln!("{json}");
    } else {
        let outcome = super::common::outcome(&summary);
        outln!(
            "{} with the board in the loop (seed {seed}): {outcome}",
            scenario.name
        );
        let f = &report.frames;
        outln!(
            "  link ({}): {} sent, {} received; refused: {} damaged, {} unauthenticated, {} replayed, {} from other addresses; {} lost, {} late, {} duplicated; {} periods braking for silence",
            if report.authenticated {
                "authenticated"
            } else {
                "OPEN, unauthenticated"
            },
            f.sent,
            f.received,
            f.corrupted,
            f.unauthenticated,
            f.replayed,
            f.foreign,
            report.lost,
            report.late,
            report.duplicated,
            report.braked_for_silence
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::robot_address;

    #[test]
    fn the_robot_binds_the_loopback_unless_told_otherwise() {
        assert_eq!(
            robot_address("127.0.0.1:7700", None).unwrap(),
            "127.0.0.1:0"
        );
        assert_eq!(robot_address("[::1]:7700", None).unwrap(), "[::1]:0");
        // A board elsewhere: never every interface by default, only when asked.
        let e = robot_address("192.0.2.7:7700", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--udp 192.0.2.7:7700") && e.contains("--bind"),
            "{e}"
        );
        assert_eq!(
            robot_address("192.0.2.7:7700", Some("0.0.0.0:0")).unwrap(),
            "0.0.0.0:0"
        );
        assert!(robot_address("board:7700", None).is_err());
    }
}
