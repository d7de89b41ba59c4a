//! Hardware in the loop: `veer-board` and `veer hil` as two processes, closed loop to the
//! goal of `course-fig4`, over UDP on the loopback and over a pseudo-terminal pair, with
//! lost, corrupted and duplicated frames on the way, and with a key while a stranger forges
//! and replays frames.

use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use veer_wire::session::{Initiator, ToRobot};
use veer_wire::{Key, MAX_FRAME, MAX_SENSORS, Message, Sealer, Sense};

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn board(args: &[&str]) -> Killed {
    Killed(
        Command::new(env!("CARGO_BIN_EXE_veer-board"))
            .args(args)
            .args(["--duration-s", "120"])
            .env_remove(veer_wire::link::KEY_FILE_ENV)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start veer-board"),
    )
}

fn hil_output(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_veer"))
        .args(["hil", "course-fig4", "--json"])
        .args(args)
        .env_remove(veer_wire::link::KEY_FILE_ENV)
        .output()
        .expect("run veer hil")
}

fn hil(args: &[&str]) -> serde_json::Value {
    let o = hil_output(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A fresh directory for this test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("veer-hil-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const KEY_HEX: &str = "3f9a0c51e27b84d6a5c3e1f0972b6d48c0e5a1b39f7d2c64e8a0b5d3f1c7e92a";

fn key_file(dir: &Path) -> PathBuf {
    let p = dir.join("hil.key");
    std::fs::write(&p, format!("{KEY_HEX}\n")).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    p
}

fn free_udp_port() -> String {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.local_addr().unwrap().to_string()
}

fn assert_goal(s: &serde_json::Value) {
    assert_eq!(s["reached_goal"], true, "{s}");
    assert_eq!(s["collided"], false, "{s}");
}

#[test]
fn over_udp_the_board_drives_the_robot_to_the_goal_even_through_a_bad_link() {
    let addr = free_udp_port();
    let _b = board(&["--udp", &addr]);
    let s = hil(&["--udp", &addr]);
    assert_goal(&s);
    assert_eq!(s["link"]["frames"]["corrupted"], 0);

    // 10 % of frames lost, 5 % corrupted, 5 % sent twice: the board refuses the corrupted
    // ones, the robot counts what went missing, and the run still ends at the goal.
    let s = hil(&[
        "--udp",
        &addr,
        "--drop",
        "0.1",
        "--corrupt",
        "0.05",
        "--duplicate",
        "0.05",
        "--seed",
        "3",
    ]);
    assert_goal(&s);
    let l = &s["link"];
    assert!(l["injected_dropped"].as_u64().unwrap() > 0, "{l}");
    assert!(l["injected_corrupted"].as_u64().unwrap() > 0, "{l}");
    let lost = l["lost"].as_u64().unwrap();
    let missing =
        l["injected_dropped"].as_u64().unwrap() + l["injected_corrupted"].as_u64().unwrap();
    // Every dropped or corrupted frame costs its period's answer (the board never saw it),
    // and nothing else is lost on the loopback.
    assert!(lost >= missing && lost <= missing + 5, "{l}");
}

/// Copies bytes both ways between two pseudo-terminal masters: a null-modem cable.
fn cable(a: TTYPort, b: TTYPort) {
    fn pump(mut from: TTYPort, mut to: TTYPort) {
        std::thread::spawn(move || {
            let mut buf = [0u8; 256];
            loop {
                match from.read(&mut buf) {
                    Ok(0) => {}
                    Ok(n) => {
                        if to.write_all(&buf[..n]).is_err() {
                            return;
                        }
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                    Err(_) => return,
                }
            }
        });
    }
    let (a2, b2) = (a.try_clone_native().unwrap(), b.try_clone_native().unwrap());
    pump(a, b2);
    pump(b, a2);
}

#[test]
fn over_a_serial_line_the_board_drives_the_robot_to_the_goal() {
    let (robot_master, robot_slave) = TTYPort::pair().unwrap();
    let (board_master, board_slave) = TTYPort::pair().unwrap();
    let robot_path = robot_slave.name().unwrap();
    let board_path = board_slave.name().unwrap();
    cable(robot_master, board_master);
    // With a key: the handshake crosses the byte stream too.
    let dir = scratch("serial");
    let key = key_file(&dir);
    let key = key.to_str().unwrap();
    let _b = board(&["--serial", &board_path, "--key-file", key]);
    let s = hil(&["--serial", &robot_path, "--key-file", key]);
    assert_goal(&s);
    assert_eq!(s["link"]["authenticated"], true, "{s}");
    assert_eq!(s["link"]["frames"]["unauthenticated"], 0, "{s}");
    drop((robot_slave, board_slave));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn without_a_key_both_tools_say_on_stderr_that_the_link_is_open() {
    let addr = free_udp_port();
    let o = hil_output(&["--udp", &addr, "--wait-s", "0.2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("link is OPEN, unauthenticated"), "{err}");
    let o = Command::new(env!("CARGO_BIN_EXE_veer-board"))
        .args(["--udp", &addr, "--duration-s", "0.2"])
        .env_remove(veer_wire::link::KEY_FILE_ENV)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("link is OPEN, unauthenticated"), "{err}");
}

#[test]
fn a_short_or_malformed_key_file_is_refused_naming_the_file_never_showing_the_key() {
    let dir = scratch("badkey");
    let short = dir.join("short.key");
    std::fs::write(&short, &KEY_HEX[..40]).unwrap();
    let mut bad = KEY_HEX.to_string();
    bad.replace_range(20..21, "x");
    let malformed = dir.join("malformed.key");
    std::fs::write(&malformed, &bad).unwrap();
    let addr = free_udp_port();
    for (file, why) in [
        (&short, "found 40 characters"),
        (&malformed, "character 21"),
    ] {
        let f = file.to_str().unwrap();
        let o = hil_output(&["--udp", &addr, "--key-file", f]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(f) && err.contains(why), "{err}");
        assert!(!err.contains(&KEY_HEX[..16]), "{err}");
        let o = Command::new(env!("CARGO_BIN_EXE_veer-board"))
            .args(["--udp", &addr, "--duration-s", "0.2", "--key-file", f])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(f) && err.contains(why), "{err}");
        assert!(!err.contains(&KEY_HEX[..16]), "{err}");
    }
    // Through the environment: the variable names the file.
    let o = Command::new(env!("CARGO_BIN_EXE_veer"))
        .args(["hil", "course-fig4", "--udp", &addr])
        .env(veer_wire::link::KEY_FILE_ENV, &short)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(veer_wire::link::KEY_FILE_ENV), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// What went through the relay between `veer hil` and `veer-board`.
#[derive(Default)]
struct Recorded {
    to_board: Vec<Vec<u8>>,
    to_robot: Vec<Vec<u8>>,
}

/// A relay on the loopback: the robot talks to `robot_side`, the relay to the board from
/// `board_side`, and every datagram is recorded. Before each frame it passes to the board
/// it sends a 1-byte junk datagram from the same address.
fn relay(
    board: SocketAddr,
    stop: Arc<AtomicBool>,
) -> (SocketAddr, Arc<Mutex<Recorded>>, UdpSocket) {
    let robot_side = UdpSocket::bind("127.0.0.1:0").unwrap();
    let board_side = UdpSocket::bind("127.0.0.1:0").unwrap();
    for s in [&robot_side, &board_side] {
        s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    }
    let addr = robot_side.local_addr().unwrap();
    let rec = Arc::new(Mutex::new(Recorded::default()));
    let robot: Arc<Mutex<Option<SocketAddr>>> = Arc::default();
    let injector = robot_side.try_clone().unwrap();
    {
        let (rx, tx, rec, robot, stop) = (
            robot_side.try_clone().unwrap(),
            board_side.try_clone().unwrap(),
            Arc::clone(&rec),
            Arc::clone(&robot),
            Arc::clone(&stop),
        );
        std::thread::spawn(move || {
            let mut buf = [0u8; 512];
            while !stop.load(Ordering::Relaxed) {
                if let Ok((n, from)) = rx.recv_from(&mut buf) {
                    *robot.lock().unwrap() = Some(from);
                    let _ = tx.send_to(&[0x07], board);
                    let _ = tx.send_to(&buf[..n], board);
                    rec.lock().unwrap().to_board.push(buf[..n].to_vec());
                }
            }
        });
    }
    {
        let (rx, tx, rec) = (board_side, robot_side, Arc::clone(&rec));
        std::thread::spawn(move || {
            let mut buf = [0u8; 512];
            while !stop.load(Ordering::Relaxed) {
                if let Ok((n, _)) = rx.recv_from(&mut buf) {
                    if let Some(to) = *robot.lock().unwrap() {
                        let _ = tx.send_to(&buf[..n], to);
                    }
                    rec.lock().unwrap().to_robot.push(buf[..n].to_vec());
                }
            }
        });
    }
    (addr, rec, injector)
}

fn frame(sealer: &Sealer, msg: &Message) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = sealer.encode(msg, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn full_push(session: u32, seq: u32) -> Message {
    Message::Sense(Sense {
        session,
        seq,
        ranges_m: [f32::INFINITY; MAX_SENSORS],
        n_sensors: 4,
        speed_mps: 0.0,
        operator_steer_rad: 0.5,
        operator_force_n: 5.0,
    })
}

fn full_command(seq: u32) -> Message {
    Message::Command(veer_wire::Command {
        seq,
        steer_rad: 0.6,
        force_n: 5.0,
        active: 0,
    })
}

/// A genuine session opened by the test itself as a robot with the key: its hello, proof
/// and one sense frame, recorded for replay once `veer hil` has opened another.
fn old_session(board: SocketAddr, key: &Key) -> Vec<Vec<u8>> {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut robot = Initiator::new(Sealer::keyed(key), 0x5e55_1011, [0x42; 16]);
    let mut recorded = Vec::new();
    let mut buf = [0u8; MAX_FRAME];
    for _ in 0..50 {
        let n = robot.encode(&robot.hello().unwrap(), &mut buf).unwrap();
        s.send_to(&buf[..n], board).unwrap();
        let mut answer = [0u8; 512];
        let Ok((m, _)) = s.recv_from(&mut answer) else {
            continue; // the board is not up yet
        };
        recorded.push(buf[..n].to_vec());
        let f = veer_wire::datagram(&answer[..m]).unwrap();
        let ToRobot::Reply(proof) = robot.receive(f) else {
            panic!("no challenge")
        };
        let n = robot.encode(&proof, &mut buf).unwrap();
        s.send_to(&buf[..n], board).unwrap();
        recorded.push(buf[..n].to_vec());
        let n = robot.encode(&full_push(0x5e55_1011, 7), &mut buf).unwrap();
        s.send_to(&buf[..n], board).unwrap();
        recorded.push(buf[..n].to_vec());
        return recorded;
    }
    panic!("the board never answered a hello");
}

/// The counts in `veer-board`'s summary line: `N word` pairs by their word.
fn count(summary: &str, what: &str) -> u64 {
    let at = summary
        .find(what)
        .unwrap_or_else(|| panic!("{what}: {summary}"));
    let before = summary[..at].trim_end();
    let digits = before.rsplit(' ').next().unwrap();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("{what}: {summary}"))
}

#[test]
fn with_a_key_the_robot_reaches_the_goal_while_a_stranger_forges_and_replays_frames() {
    let dir = scratch("attack");
    let key_path = key_file(&dir);
    let key = Key::from_hex(KEY_HEX).unwrap();
    let board_addr: SocketAddr = free_udp_port().parse().unwrap();
    let board_log = dir.join("board.log");
    let b = Killed(
        Command::new(env!("CARGO_BIN_EXE_veer-board"))
            .args(["--udp", &board_addr.to_string(), "--duration-s", "120"])
            .arg("--key-file")
            .arg(&key_path)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&board_log).unwrap())
            .spawn()
            .unwrap(),
    );
    let old = old_session(board_addr, &key);
    let stop = Arc::new(AtomicBool::new(false));
    let (relay_addr, rec, relay_socket) = relay(board_addr, Arc::clone(&stop));
    let robot_addr = free_udp_port();
    let robot_sock: SocketAddr = robot_addr.parse().unwrap();
    // The stranger: its own socket, no key, every kind of forgery and replay, every 2 ms.
    let sent = Arc::new(Mutex::new([0u64; 2]));
    let attacker = {
        let (stop, rec, sent) = (Arc::clone(&stop), Arc::clone(&rec), Arc::clone(&sent));
        std::thread::spawn(move || {
            let s = UdpSocket::bind("127.0.0.1:0").unwrap();
            let mut wrong = Sealer::keyed(&Key::from_hex(&KEY_HEX.replace('3', "4")).unwrap());
            wrong.set_session(&[1; 16], &[2; 16]);
            let mut seq = 1_000_000u32;
            while !stop.load(Ordering::Relaxed) {
                seq = seq.wrapping_add(1);
                let (to_board, to_robot) = {
                    let r = rec.lock().unwrap();
                    let pick = |v: &Vec<Vec<u8>>, back: usize| {
                        v.len().checked_sub(back).map(|i| v[i].clone())
                    };
                    (
                        [pick(&r.to_board, 1), pick(&r.to_board, 30)],
                        [pick(&r.to_robot, 1), pick(&r.to_robot, 30)],
                    )
                };
                let mut to_b = vec![
                    frame(&Sealer::open(), &full_push(0, seq)),
                    frame(&Sealer::open(), &full_push(seq, 1)),
                    frame(&wrong, &full_push(0, seq)),
                ];
                to_b.extend(old.iter().cloned());
                to_b.extend(to_board.into_iter().flatten());
                for f in &to_b {
                    let _ = s.send_to(f, board_addr);
                }
                // Commands: forged from the stranger's own address, and forged and replayed
                // from the relay's (as if the board's address were spoofed).
                let forged = [
                    frame(&Sealer::open(), &full_command(seq)),
                    frame(&wrong, &full_command(seq)),
                ];
                for f in &forged {
                    let _ = s.send_to(f, robot_sock);
                    let _ = relay_socket.send_to(f, robot_sock);
                }
                for f in to_robot.iter().flatten() {
                    let _ = relay_socket.send_to(f, robot_sock);
                }
                let mut n = sent.lock().unwrap();
                n[0] += to_b.len() as u64;
                n[1] += 2 * forged.len() as u64 + to_robot.iter().flatten().count() as u64;
                drop(n);
                std::thread::sleep(Duration::from_millis(2));
            }
        })
    };
    let s = hil(&[
        "--udp",
        &relay_addr.to_string(),
        "--bind",
        &robot_addr,
        "--key-file",
        key_path.to_str().unwrap(),
    ]);
    stop.store(true, Ordering::Relaxed);
    attacker.join().unwrap();
    assert_goal(&s);
    let f = &s["link"]["frames"];
    assert_eq!(s["link"]["authenticated"], true, "{s}");
    let [to_board, to_robot] = *sent.lock().unwrap();
    eprintln!(
        "stranger sent {to_board} frames to the board and {to_robot} to the robot; robot: {f}"
    );
    assert!(f["unauthenticated"].as_u64().unwrap() > 100, "{f}");
    assert!(f["foreign"].as_u64().unwrap() > 100, "{f}");
    // Replayed commands carry old seqs: counted late or duplicated, never in force.
    assert!(
        s["link"]["late"].as_u64().unwrap() + s["link"]["duplicated"].as_u64().unwrap() > 100,
        "{s}"
    );
    // The board's own account, printed when it stops.
    let pid = b.0.id().to_string();
    Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    let mut b = b;
    let _ = b.0.wait();
    let log = std::fs::read_to_string(&board_log).unwrap();
    let summary = log.lines().last().unwrap_or_default();
    eprintln!("{summary}");
    // Two sessions: the test's own and veer hil's (three if a stalled machine made veer hil
    // begin its handshake again); the old one's hello and proof, played back thousands of
    // times, opened none.
    let sessions = count(summary, "sessions by handshake");
    assert!((2..=3).contains(&sessions), "{summary}");
    assert!(count(summary, "unauthenticated") > 1000, "{summary}");
    assert!(count(summary, "replayed") > 1000, "{summary}");
    // One junk datagram before each genuine frame: each refused on its own.
    assert!(count(summary, "damaged") > 500, "{summary}");
    let _ = std::fs::remove_dir_all(dir);
}
