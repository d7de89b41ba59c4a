//! veer-drive end to end: the session in simulation time (watchdog, modes, recording) and
//! the server over a real loopback socket with WebSocket clients.
//!
//! No timing assertions: waits are generous timeouts, and what is checked is what the
//! frames say, not how fast they came.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tungstenite::{Message, WebSocket};
use veer_assist::Joystick;
use veer_drive::protocol::{ClientMsg, Mode, StateMsg};
use veer_drive::recorder::{HEADER, Recorder};
use veer_drive::{Server, Session};
use veer_sim::scenario::Scenario;

/// `course-fig4` with Table 1's steering laws and a twentieth of their braking: read in SI
/// units, Table 1's braking holds the robot at the start of this corridor (both walls at
/// 0.27 m), and these tests are about the drive, not the tuning.
fn scenario() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/course-fig4.toml");
    let mut s = Scenario::load(&p).expect("shipped scenario loads");
    s.use_preset("paper-table1", 1.0, 0.05).unwrap();
    s
}

fn full_throttle() -> ClientMsg {
    ClientMsg::Input {
        steer: 0.0,
        throttle: 1.0,
    }
}

/// Steps for `seconds` of simulation time, sending `msg` before every step if given.
fn drive_for(s: &mut Session, seconds: f64, msg: Option<ClientMsg>) {
    let n = (seconds / s.control_dt_s()).round() as usize;
    for _ in 0..n {
        if let Some(m) = msg {
            s.apply(m);
        }
        s.step();
    }
}

/// `scenario()` on a robot with no rolling resistance and no viscous drag: nothing but the
/// controller can stop it.
fn frictionless() -> Scenario {
    let mut s = scenario();
    s.setup.robot.vehicle.rolling_resistance_n = 0.0;
    s.setup.robot.vehicle.viscous_drag_n_per_mps = 0.0;
    s
}

#[test]
fn watchdog_brakes_a_silent_driver_to_rest_with_the_assist_off_and_on() {
    for assist_on in [false, true] {
        let mut s = Session::new(&frictionless(), assist_on, 1);
        // A neutral stick first: after power-up (no command yet) the watchdog holds the
        // robot until the stick has been centred.
        drive_for(
            &mut s,
            0.1,
            Some(ClientMsg::Input {
                steer: 0.0,
                throttle: 0.0,
            }),
        );
        drive_for(&mut s, 1.5, Some(full_throttle()));
        let moving = s.observation().state.ux_mps;
        assert!(moving > 0.3, "assist {assist_on}: only {moving} m/s");
        assert!(s.observation().force_n > 0.0 && s.state_msg().op_force_n > 0.5);
        // Silence: still pushing within the 0.25 s timeout...
        drive_for(&mut s, 0.2, None);
        let st = s.state_msg();
        assert!(
            st.force_n > 0.0 && !st.stale,
            "assist {assist_on}: stopped early"
        );
        // ...then the watchdog stop brakes against the motion with the 3.0 N limit.
        drive_for(&mut s, 0.1, None);
        let st = s.state_msg();
        assert!(st.force_n < -2.9, "assist {assist_on}: {} N", st.force_n);
        assert_eq!(st.op_force_n, 0.0);
        assert!(st.stale && st.active.iter().any(|a| a == "watchdog"));
        // At rest within a second with no drag at all, and held there: never reversed.
        let mut v_min = f64::INFINITY;
        for _ in 0..100 {
            drive_for(&mut s, 0.01, None);
            v_min = v_min.min(s.observation().state.ux_mps);
        }
        let v = s.observation().state.ux_mps;
        // (At rest: below 0.01 m/s, about one encoder count per control period; with no
        // friction at all the encoder's noise keeps it trembling around zero.)
        assert!(v.abs() < 0.01, "assist {assist_on}: still at {v} m/s");
        assert!(v_min > -0.01, "assist {assist_on}: reversed to {v_min} m/s");
        let x = s.observation().state.x_m;
        drive_for(&mut s, 5.0, None);
        assert!(
            (s.observation().state.x_m - x).abs() < 0.01,
            "assist {assist_on}: crept"
        );
        // A stick still pushing does not release the stop; a centred one does.
        drive_for(&mut s, 0.3, Some(full_throttle()));
        assert!(
            (s.observation().state.x_m - x).abs() < 0.01,
            "assist {assist_on}: released"
        );
        drive_for(
            &mut s,
            0.05,
            Some(ClientMsg::Input {
                steer: 0.0,
                throttle: 0.0,
            }),
        );
        drive_for(&mut s, 0.3, Some(full_throttle()));
        assert!(
            s.state_msg().force_n > 0.0,
            "assist {assist_on}: not released"
        );
    }
}

#[test]
fn a_new_drive_or_a_restart_with_the_stick_held_waits_for_a_centred_stick() {
    let centred = ClientMsg::Input {
        steer: 0.0,
        throttle: 0.0,
    };
    for assist_on in [false, true] {
        let mut s = Session::new(&frictionless(), assist_on, 1);
        for restart in [false, true] {
            if restart {
                // Driving along, then the page restarts (`R`) with the key still held.
                drive_for(&mut s, 1.0, Some(full_throttle()));
                let v = s.observation().state.ux_mps;
                assert!(v > 0.2, "assist {assist_on}: {v} m/s before the restart");
                s.apply(ClientMsg::Restart {});
            }
            // Full throttle before every step from the drive's first one: held at the start.
            let x0 = s.observation().state.x_m;
            drive_for(&mut s, 2.0, Some(full_throttle()));
            let st = s.state_msg();
            assert_eq!(
                st.x_m, x0,
                "assist {assist_on}, restart {restart}: it moved"
            );
            assert_eq!((st.force_n, st.ux_mps), (0.0, 0.0), "assist {assist_on}");
            assert!(
                st.op_force_n > 0.5 && !st.stale,
                "the stick is fresh and held"
            );
            assert!(
                st.active.iter().any(|a| a == "watchdog"),
                "assist {assist_on}: the hold is explained: {:?}",
                st.active
            );
            // Centred once, then the same key drives.
            drive_for(&mut s, 0.05, Some(centred));
            drive_for(&mut s, 0.5, Some(full_throttle()));
            let v = s.observation().state.ux_mps;
            assert!(v > 0.1, "assist {assist_on}, restart {restart}: {v} m/s");
        }
        // Switching the assist in or out mid-drive does not stop the robot.
        s.apply(ClientMsg::Assist { on: !assist_on });
        drive_for(&mut s, 0.3, Some(full_throttle()));
        assert!(s.state_msg().force_n > 0.0, "assist {assist_on}: switched");
    }
}

#[test]
fn a_driver_who_leaves_stops_the_robot_at_once() {
    let mut s = Session::new(&frictionless(), false, 1);
    drive_for(
        &mut s,
        0.1,
        Some(ClientMsg::Input {
            steer: 0.0,
            throttle: 0.0,
        }),
    );
    drive_for(&mut s, 1.0, Some(full_throttle()));
    assert!(s.observation().state.ux_mps > 0.2);
    s.release_input();
    s.step();
    // No wait for the watchdog: the next step already brakes.
    assert!(s.observation().force_n < 0.0);
    drive_for(&mut s, 1.0, None);
    assert!(s.observation().state.ux_mps.abs() < 0.01);
}

#[test]
fn on_off_mode_never_steers_and_pushes_full_forward() {
    let mut s = Session::new(&scenario(), false, 1);
    s.apply(ClientMsg::Mode { mode: Mode::OnOff });
    let left = ClientMsg::Input {
        steer: 1.0,
        throttle: 0.7,
    };
    drive_for(&mut s, 0.5, Some(left));
    let st = s.state_msg();
    assert_eq!(st.mode, Mode::OnOff);
    assert_eq!((st.op_steer_rad, st.steer_rad), (0.0, 0.0));
    assert!((st.op_force_n - Joystick::default().full_forward_n()).abs() < 1e-12);
    // Below half throttle the switch is off.
    let soft = ClientMsg::Input {
        steer: 0.0,
        throttle: 0.3,
    };
    drive_for(&mut s, 0.1, Some(soft));
    assert_eq!(s.state_msg().op_force_n, 0.0);
}

#[test]
fn the_assist_corrects_near_a_wall_and_restart_resets() {
    // Steer left into the left wall with the assist on: the applied steering differs from
    // the operator's (the correction pushes right) once the left sensors see the wall.
    let mut s = Session::new(&scenario(), true, 1);
    let into_wall = ClientMsg::Input {
        steer: 0.6,
        throttle: 1.0,
    };
    // A centred stick first: a drive holds the robot until it has seen one.
    let centred = ClientMsg::Input {
        steer: 0.0,
        throttle: 0.0,
    };
    drive_for(&mut s, 0.05, Some(centred));
    let mut corrected = false;
    for _ in 0..300 {
        s.apply(into_wall);
        s.step();
        let st = s.state_msg();
        // Table 1's steering is weak (a few mrad here), but it is there and it is to the right.
        corrected |= st.steer_rad < st.op_steer_rad - 0.004;
    }
    assert!(corrected);
    // With the assist off the operator's steering goes through untouched.
    s.apply(ClientMsg::Assist { on: false });
    s.apply(into_wall);
    s.step();
    let st = s.state_msg();
    assert_eq!((st.steer_rad, st.correction_rad), (st.op_steer_rad, 0.0));
    assert_eq!(s.drive(), 1);
    s.apply(ClientMsg::Restart {});
    let st = s.state_msg();
    assert_eq!((st.drive, st.collisions, st.t_s, st.x_m), (2, 0, 0.0, 0.0));
    assert!(!st.assist, "restart keeps the assist switch (off here)");
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("veer-drive-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_recording_has_the_replay_columns_and_is_renamed_into_place() {
    let dir = temp_dir("rec");
    let target = dir.join("drive.csv");
    let mut s = Session::new(&scenario(), false, 1);
    let mut rec = Recorder::create(&target).unwrap();
    let cmd = ClientMsg::Input {
        steer: -0.5,
        throttle: 0.8,
    };
    for _ in 0..50 {
        s.apply(cmd);
        rec.row(&s.step().unwrap()).unwrap();
    }
    assert!(
        !target.exists(),
        "only the temporary file exists while recording"
    );
    assert_eq!(rec.finish().unwrap(), target);
    let text = std::fs::read_to_string(&target).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 50);
    let j = Joystick::default();
    for (i, r) in rows.iter().enumerate() {
        let f = |k: usize| r[k].parse::<f64>().unwrap();
        assert!((f(0) - i as f64 * 0.01).abs() < 1e-9);
        // eq. 30-31 of the recorded voltages give back the recorded command.
        let c = j.command(f(3), f(4), 0.0);
        assert!((c.steer_rad - f(1)).abs() < 1e-12 && (c.force_n - f(2)).abs() < 1e-12);
        assert_eq!(r[6], "full");
    }
    assert!(rows[0][1].parse::<f64>().unwrap() < 0.0, "steering right");
    let leftovers = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(leftovers, 1, "no temporary file left");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A drive recorded to `NAME.mcap` is an MCAP log with `veer run --mcap`'s topics: one
/// message per step on each per-row topic, the scene once, the steps' values, renamed into
/// place at the end.
#[test]
fn a_recording_to_an_mcap_file_is_a_foxglove_log_of_the_drive() {
    let dir = temp_dir("rec-mcap");
    let target = dir.join("drive.MCAP");
    assert!(veer_drive::recorder::is_mcap(&target));
    assert!(!veer_drive::recorder::is_mcap(&dir.join("drive.csv")));
    let scenario = scenario();
    let mut s = Session::new(&scenario, true, 1);
    let mut rec = Recorder::open(&target, &s).unwrap();
    let cmd = ClientMsg::Input {
        steer: 0.3,
        throttle: 1.0,
    };
    let mut steps = Vec::new();
    for _ in 0..60 {
        s.apply(cmd);
        let r = s.step().unwrap();
        rec.row(&r).unwrap();
        steps.push(r);
    }
    assert!(
        !target.exists(),
        "only the temporary file exists while recording"
    );
    assert_eq!(rec.finish().unwrap(), target);
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no temporary file left"
    );
    let bytes = std::fs::read(&target).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let counts = &summary.stats.as_ref().unwrap().channel_message_counts;
    let mut topics: Vec<(String, u64)> = summary
        .channels
        .values()
        .map(|c| {
            assert!(
                c.schema.as_ref().is_some_and(|s| !s.data.is_empty()),
                "{}",
                c.topic
            );
            (c.topic.clone(), counts[&c.id])
        })
        .collect();
    topics.sort();
    let n = steps.len() as u64;
    assert_eq!(
        topics,
        [
            ("/scene".to_string(), 1),
            ("/tf".to_string(), n),
            ("/veer/beams".to_string(), n),
            ("/veer/command".to_string(), n),
            ("/veer/flags".to_string(), n),
            ("/veer/sensors".to_string(), n),
        ]
    );
    let mut i = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/tf" => {
                let r = &steps[i];
                assert_eq!(m.log_time, (r.t_s * 1e9).round() as u64);
                assert_eq!(v["translation"]["x"].as_f64().unwrap(), r.pose[0]);
                if i == 0 {
                    let start = scenario.setup.start;
                    assert_eq!(v["translation"]["y"].as_f64().unwrap(), start.y_m);
                }
            }
            "/veer/command" => {
                let r = &steps[i];
                assert_eq!(
                    v["operator"]["steer_rad"].as_f64().unwrap(),
                    r.operator.steer_rad
                );
                assert_eq!(v["assisted"]["force_n"].as_f64().unwrap(), r.force_n);
            }
            "/veer/flags" => {
                assert_eq!(v["assisted"], true, "the assist is on");
                i += 1;
            }
            _ => {}
        }
    }
    assert_eq!(i, steps.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

// ------------------------------------------------------------------ the server

struct Running {
    addr: SocketAddr,
    token: String,
    stop: Arc<AtomicBool>,
    handle: std::thread::JoinHandle<std::io::Result<veer_drive::Summary>>,
}

fn start(record: Option<PathBuf>) -> Running {
    let server = Server::bind(0, Session::new(&scenario(), true, 1), record).unwrap();
    let addr = server.local_addr();
    assert!(addr.ip().is_loopback() && addr.port() != 0);
    let token = server.token().to_string();
    assert_eq!(token.len(), 32);
    assert!(server.url().ends_with(&format!("/?token={token}")));
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let handle = std::thread::spawn(move || server.run(flag));
    Running {
        addr,
        token,
        stop,
        handle,
    }
}

type Client = WebSocket<TcpStream>;

fn connect(srv: &Running) -> Client {
    try_connect(srv, &srv.token).expect("the handshake succeeds")
}

fn try_connect(srv: &Running, token: &str) -> Result<Client, String> {
    let tcp = TcpStream::connect(srv.addr).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    tungstenite::client(format!("ws://{}/ws?token={token}", srv.addr), tcp)
        .map(|(ws, _)| ws)
        .map_err(|e| e.to_string())
}

fn next_json(ws: &mut Client) -> serde_json::Value {
    loop {
        match ws.read().expect("a message within the timeout") {
            Message::Text(t) => return serde_json::from_str(t.as_str()).unwrap(),
            _ => continue,
        }
    }
}

/// Reads until a message of `kind` satisfying `pred` arrives (30 s at most).
fn wait_for(
    ws: &mut Client,
    kind: &str,
    mut pred: impl FnMut(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let until = Instant::now() + Duration::from_secs(30);
    while Instant::now() < until {
        let m = next_json(ws);
        if m["type"] == kind && pred(&m) {
            return m;
        }
    }
    panic!("no {kind} message as expected");
}

fn send(ws: &mut Client, text: &str) {
    ws.send(Message::text(text.to_string())).unwrap();
}

fn http_get(addr: SocketAddr, host: &str, path: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: {host}\r\n\r\n").unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

#[test]
fn server_streams_state_takes_input_rejects_junk_and_has_one_driver() {
    let dir = temp_dir("server");
    let rec = dir.join("drive.csv");
    let srv = start(Some(rec.clone()));
    let host = srv.addr.to_string();

    // The page, and what is refused over plain HTTP.
    let page = http_get(srv.addr, &host, "/");
    assert!(page.starts_with("HTTP/1.1 200 OK") && page.contains("<canvas"));
    assert!(http_get(srv.addr, &host, "/nope").starts_with("HTTP/1.1 404"));
    let rebinding = http_get(srv.addr, &format!("evil.example:{}", srv.addr.port()), "/");
    assert!(rebinding.starts_with("HTTP/1.1 403"));

    // The first WebSocket drives.
    let mut a = connect(&srv);
    let hello = next_json(&mut a);
    assert_eq!(
        (hello["type"].as_str(), hello["role"].as_str()),
        (Some("hello"), Some("driver"))
    );
    let world = next_json(&mut a);
    assert_eq!(world["type"], "world");
    assert_eq!(world["name"], "course-fig4");
    assert_eq!(world["sensors"].as_array().unwrap().len(), 4);
    // Each sensor is the assist's own mount type, flattened beside its name.
    let lf = &world["sensors"][0];
    assert_eq!(
        (lf["name"].as_str(), lf["side"].as_str()),
        (Some("lf"), Some("left"))
    );
    assert_eq!(world["sensors"][2]["side"], "right");
    assert!(lf["lateral_m"].as_f64().unwrap() > 0.0 && lf["range_max_m"].as_f64() == Some(0.8));
    let first: StateMsg = serde_json::from_value(wait_for(&mut a, "state", |_| true)).unwrap();
    assert!(first.assist);

    // Its input moves the robot (after a centred stick, as the page sends first: the
    // watchdog holds the robot until then).
    send(&mut a, r#"{"type":"input","steer":0,"throttle":0}"#);
    for _ in 0..3 {
        wait_for(&mut a, "state", |_| true);
    }
    send(&mut a, r#"{"type":"input","steer":0,"throttle":1}"#);
    let st = wait_for(&mut a, "state", |m| m["op_force_n"].as_f64() > Some(0.5));
    assert!(st["force_n"].as_f64() > Some(0.0));
    let x0 = st["x_m"].as_f64().unwrap();
    let mut moved = false;
    for _ in 0..1000 {
        // Keep the stick fresh, as the page does, so the watchdog does not step in.
        send(&mut a, r#"{"type":"input","steer":0,"throttle":1}"#);
        let m = wait_for(&mut a, "state", |_| true);
        if m["x_m"].as_f64() > Some(x0 + 0.02) && m["ux_mps"].as_f64() > Some(0.0) {
            moved = true;
            break;
        }
    }
    assert!(moved, "the robot did not move");

    // Junk is rejected, logged and survived.
    for junk in [
        "not json",
        r#"{"type":"input","steer":3,"throttle":0}"#,
        r#"{"type":"warp"}"#,
        &format!(r#"{{"type":"restart","x":"{}"}}"#, "y".repeat(5000)),
    ] {
        send(&mut a, junk);
        let r = wait_for(&mut a, "rejected", |_| true);
        assert!(r["reason"].as_str().is_some_and(|s| !s.is_empty()));
    }
    a.send(Message::binary(vec![1u8, 2, 3])).unwrap();
    let r = wait_for(&mut a, "rejected", |_| true);
    assert!(r["reason"].as_str().unwrap().contains("binary"));

    // A second connection only watches.
    let mut b = connect(&srv);
    let hello = next_json(&mut b);
    assert_eq!(hello["role"], "viewer");
    wait_for(&mut b, "state", |_| true);
    send(&mut b, r#"{"type":"assist","on":false}"#);
    let r = wait_for(&mut b, "rejected", |_| true);
    assert!(r["reason"].as_str().unwrap().contains("view-only"));

    // The driver's switches work; silence stops the robot.
    send(&mut a, r#"{"type":"assist","on":false}"#);
    send(&mut a, r#"{"type":"mode","mode":"on-off"}"#);
    let st = wait_for(&mut a, "state", |m| {
        m["assist"] == false && m["mode"] == "on-off"
    });
    assert_eq!(st["correction_rad"], 0.0);
    let st = wait_for(&mut a, "state", |m| m["stale"] == true);
    assert_eq!(st["op_force_n"], 0.0);

    // When the driver leaves, the viewer takes over.
    a.close(None).unwrap();
    while a.read().is_ok() {}
    let hello = wait_for(&mut b, "hello", |_| true);
    assert_eq!(hello["role"], "driver");
    let mut c = b;
    send(&mut c, r#"{"type":"restart"}"#);
    wait_for(&mut c, "state", |m| m["drive"] == 2);

    srv.stop.store(true, Ordering::Relaxed);
    let summary = srv.handle.join().unwrap().unwrap();
    assert_eq!(summary.drives, 2);
    assert_eq!(
        summary.recordings,
        vec![rec.clone(), dir.join("drive-2.csv")]
    );
    let text = std::fs::read_to_string(&rec).unwrap();
    assert!(text.starts_with(HEADER) && text.lines().count() > 10);
    // The server closed the last connection on the way out.
    let mut closed = false;
    for _ in 0..1000 {
        match c.read() {
            Ok(Message::Close(_)) | Err(_) => {
                closed = true;
                break;
            }
            Ok(_) => {}
        }
    }
    assert!(closed);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Raw bytes to the server (`pause` after each), then, if `end`, the end of the sending
/// side; what it answers before closing (empty if nothing).
fn raw(addr: SocketAddr, bytes: &[u8], pause: Duration, end: bool) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    for b in bytes {
        if s.write_all(std::slice::from_ref(b)).is_err() {
            break;
        }
        if !pause.is_zero() {
            std::thread::sleep(pause);
        }
    }
    // Done sending: the server sees the end at once rather than waiting out its deadline.
    if end {
        let _ = s.shutdown(std::net::Shutdown::Write);
    }
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    out
}

#[test]
fn the_server_refuses_slow_heads_big_heads_framing_strangers_and_floods() {
    let srv = start(None);
    let host = srv.addr.to_string();
    // The page may not be framed.
    let page = http_get(srv.addr, &host, "/");
    assert!(page.contains("X-Frame-Options: DENY"), "{page}");
    assert!(page.contains("frame-ancestors 'none'"), "{page}");
    // A WebSocket without the token, or with another, is refused.
    for bad in ["", "0123", &"f".repeat(32)] {
        let e = try_connect(&srv, bad).unwrap_err();
        assert!(e.contains("403"), "{bad:?}: {e}");
    }
    // A head over 8 KB is refused even when it ends.
    let big = format!(
        "GET / HTTP/1.1\r\nHost: {host}\r\nX: {}\r\n\r\n",
        "a".repeat(9000)
    );
    assert!(raw(srv.addr, big.as_bytes(), Duration::ZERO, true).starts_with("HTTP/1.1 431"));
    // A head dribbled a byte every 150 ms for 1.8 s, then left hanging, gets its 408 when
    // the whole head's 2 s are up: a per-read timeout (5 s before) would have restarted
    // with every byte and answered nothing for 6.8 s.
    let t0 = Instant::now();
    let slow = raw(srv.addr, b"GET / HTTP/", Duration::from_millis(150), false);
    let waited = t0.elapsed();
    assert!(slow.starts_with("HTTP/1.1 408"), "{slow:?}");
    assert!(
        waited >= Duration::from_millis(1900) && waited < Duration::from_secs(4),
        "{waited:?}"
    );
    // At most 8 WebSockets; the ninth is refused and its slot is free at once.
    let mut open: Vec<Client> = (0..veer_drive::server::MAX_WEBSOCKETS)
        .map(|_| connect(&srv))
        .collect();
    for ws in &mut open {
        next_json(ws);
    }
    let e = try_connect(&srv, &srv.token).unwrap_err();
    assert!(e.contains("503"), "{e}");
    // Pages are still served while the WebSockets are full.
    assert!(http_get(srv.addr, &host, "/").starts_with("HTTP/1.1 200"));
    let mut gone = open.pop().unwrap();
    gone.close(None).unwrap();
    while gone.read().is_ok() {}
    let mut again = None;
    for _ in 0..100 {
        if let Ok(ws) = try_connect(&srv, &srv.token) {
            again = Some(ws);
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(again.is_some(), "a closed WebSocket's slot was not freed");
    // Random bytes on 200 connections (as a page request, or after a WebSocket
    // handshake) leave the server serving.
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for i in 0..200 {
        let mut bytes = Vec::new();
        for _ in 0..(i % 97) {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            bytes.push(x as u8);
        }
        if i % 2 == 0 {
            let _ = raw(srv.addr, &bytes, Duration::ZERO, true);
        } else if let Ok(mut ws) = try_connect(&srv, &srv.token) {
            let _ = ws.get_mut().write_all(&bytes);
        }
    }
    assert!(http_get(srv.addr, &host, "/").starts_with("HTTP/1.1 200"));
    // A burst of restarts from the driver makes one new drive, not twenty.
    let driver = &mut open[0];
    for _ in 0..20 {
        send(driver, r#"{"type":"restart"}"#);
    }
    wait_for(driver, "state", |m| m["drive"] == 2);
    for _ in 0..20 {
        let m = wait_for(driver, "state", |_| true);
        assert_eq!(m["drive"], 2);
    }
    srv.stop.store(true, Ordering::Relaxed);
    let summary = srv.handle.join().unwrap().unwrap();
    assert_eq!(summary.drives, 2);
}

/// A head whose checked headers come twice, badly named or too many is refused whole,
/// whichever copy is right: a check must not read one copy while something else acts on
/// the other.
#[test]
fn repeated_checked_headers_bad_names_and_too_many_headers_are_refused() {
    let srv = start(None);
    let host = srv.addr.to_string();
    // The status line of the answer to `head`.
    let ask = |head: String| {
        let mut s = TcpStream::connect(srv.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        s.write_all(head.as_bytes()).unwrap();
        let mut line = Vec::new();
        let mut b = [0u8; 1];
        while !line.ends_with(b"\r\n") && s.read(&mut b).is_ok_and(|n| n == 1) {
            line.push(b[0]);
        }
        String::from_utf8_lossy(&line).into_owned()
    };
    let ws = |extra: &str| {
        format!(
            "GET /ws?token={} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\n\
             Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\n{extra}\r\n",
            srv.token
        )
    };
    let key = "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
    let origin = format!("Origin: http://{host}\r\n");
    // The well-formed requests pass, so a refusal below is the repetition's.
    assert!(ask(format!("GET / HTTP/1.1\r\nHost: {host}\r\n\r\n")).starts_with("HTTP/1.1 200"));
    assert!(ask(ws(&format!("{origin}{key}"))).starts_with("HTTP/1.1 101"));
    let refused = [
        // The right host first, a stranger second.
        format!("GET / HTTP/1.1\r\nHost: {host}\r\nHost: evil.example\r\n\r\n"),
        format!("GET / HTTP/1.1\r\nHost: {host}\r\nhost: {host}\r\n\r\n"),
        ws(&format!("{origin}Origin: http://evil.example\r\n{key}")),
        ws(&format!("{key}{key}")),
        ws(&format!("{key}Sec-WebSocket-Version: 8\r\n")),
        format!("GET / HTTP/1.1\r\nHost: {host}\r\nContent-Length: 0\r\nContent-Length: 5\r\n\r\n"),
        // A space before the colon, and a folded line, are not header names.
        format!("GET / HTTP/1.1\r\nHost : evil.example\r\nHost: {host}\r\n\r\n"),
        format!("GET / HTTP/1.1\r\nHost: {host}\r\n Host: evil.example\r\n\r\n"),
    ];
    for head in refused {
        let answer = ask(head.clone());
        assert!(answer.starts_with("HTTP/1.1 400"), "{head:?}: {answer:?}");
    }
    // 64 header lines are read; a 65th is too many, though the head is under 8 KB.
    let lines = |n: usize| (1..n).map(|i| format!("X-{i}: y\r\n")).collect::<String>();
    let head = |n: usize| format!("GET / HTTP/1.1\r\nHost: {host}\r\n{}\r\n", lines(n));
    assert!(ask(head(veer_drive::server::MAX_HEADERS)).starts_with("HTTP/1.1 200"));
    assert!(ask(head(veer_drive::server::MAX_HEADERS + 1)).starts_with("HTTP/1.1 431"));
    srv.stop.store(true, Ordering::Relaxed);
    srv.handle.join().unwrap().unwrap();
}

/// Before any page drives, the robot at rest, simulated time stands still: a recording
/// starts when someone drives, not when the server did.
#[test]
fn time_stands_still_while_nobody_drives() {
    let srv = start(None);
    std::thread::sleep(Duration::from_millis(1500));
    let mut a = connect(&srv);
    let st = wait_for(&mut a, "state", |_| true);
    let t = st["t_s"].as_f64().unwrap();
    assert!(t < 0.5, "{t} s simulated before anyone drove");
    // Driving, it runs.
    let later = wait_for(&mut a, "state", |m| m["t_s"].as_f64() > Some(t + 0.3));
    assert!(later["t_s"].as_f64().unwrap() > t);
    srv.stop.store(true, Ordering::Relaxed);
    srv.handle.join().unwrap().unwrap();
}
