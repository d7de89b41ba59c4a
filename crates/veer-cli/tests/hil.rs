//! Hardware in the loop: `veer-board` and `veer hil` as two processes, closed loop to the
//! goal of `course-fig4`, over UDP on the loopback and over a pseudo-terminal pair, and
//! with lost, corrupted and duplicated frames on the way.

use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};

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
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start veer-board"),
    )
}

fn hil(args: &[&str]) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_veer"))
        .args(["hil", "course-fig4", "--json"])
        .args(args)
        .output()
        .expect("run veer hil");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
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
    let _b = board(&["--serial", &board_path]);
    let s = hil(&["--serial", &robot_path]);
    assert_goal(&s);
    drop((robot_slave, board_slave));
}
