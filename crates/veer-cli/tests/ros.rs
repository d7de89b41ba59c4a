//! `veer ros` and `veer sim-ros` as two processes over real DDS, on the loopback only and a
//! domain of this test's own: the closed loop reaches the goal, diagnostics arrive, a
//! parameter reads back through the parameter services and the toggle switches the assist
//! off. And `veer ros` against a peer of this test's that plays the robot and the operator:
//! started with the stick held forward, the node does not drive until a neutral command.

use ros2_client::{
    MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher, ServiceMapping,
    ServiceTypeName, Subscription,
    rcl_interfaces::{GetParametersRequest, GetParametersResponse},
};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use veer_ros::msg::{
    AckermannDrive, AckermannDriveStamped, AssistState, DiagnosticArray, Header, Odometry,
    RangeJazzy, RangeMessage, SetBoolRequest, SetBoolResponse, Twist, TwistWithCovariance, Vector3,
    level,
};
use veer_ros::net::Network;
use veer_ros::node::{publisher, reliable_qos, sensor_qos, subscription, types, wall_s};
use veer_ros::service::call;

/// Kills the node when the test ends, pass or fail.
struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn veer(domain: u16) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_veer"));
    c.env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE");
    c
}

#[test]
fn the_node_and_the_simulated_robot_close_the_loop_over_dds() {
    // A domain of its own, so that parallel runs on one machine do not meet.
    let domain = 100 + (std::process::id() % 100) as u16;
    let node = veer(domain)
        .args(["ros", "--duration-s", "120"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start veer ros");
    let _node = Killed(node);

    // A peer of our own on the same network: diagnostics and state.
    let net = Network {
        domain_id: domain,
        localhost_only: true,
    };
    let ctx = net.context().unwrap();
    let mut peer = ctx
        .new_node(
            NodeName::new("/", "veer_test").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let qos = reliable_qos();
    let diag_topic = peer
        .create_topic(
            &Name::parse("/diagnostics").unwrap(),
            MessageTypeName::new(types::DIAGNOSTICS.0, types::DIAGNOSTICS.1),
            &qos,
        )
        .unwrap();
    let diag = peer
        .create_subscription::<DiagnosticArray>(&diag_topic, None)
        .unwrap();
    let state_topic = peer
        .create_topic(
            &Name::parse("/veer/state").unwrap(),
            MessageTypeName::new(types::STATE.0, types::STATE.1),
            &qos,
        )
        .unwrap();
    let state = peer
        .create_subscription::<AssistState>(&state_topic, None)
        .unwrap();
    let get = peer
        .create_client::<GetParametersRequest, GetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/veer", "get_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
            qos.clone(),
            qos.clone(),
        )
        .unwrap();
    let toggle = peer
        .create_client::<SetBoolRequest, SetBoolResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/veer", "toggle").unwrap(),
            &ServiceTypeName::new("std_srvs", "SetBool"),
            qos.clone(),
            qos.clone(),
        )
        .unwrap();
    let spinner = peer.spinner().unwrap();
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));

    // The closed loop.
    let sim = veer(domain)
        .args(["sim-ros", "course-fig4", "--json"])
        .output()
        .expect("run veer sim-ros");
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
    assert_eq!(summary["reached_goal"], true, "{summary}");
    assert_eq!(summary["collided"], false, "{summary}");

    // Diagnostics came, with a status for the assist and one per sensor.
    let mut got = None;
    let until = Instant::now() + Duration::from_secs(10);
    while got.is_none() && Instant::now() < until {
        if let Ok(Some((d, _))) = diag.take() {
            got = Some(d);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let d = got.expect("a /diagnostics message");
    assert_eq!(d.status.len(), 5);
    assert_eq!(d.status[0].name, "veer: assist");
    assert!(d.status[0].level <= level::STALE);

    // A parameter reads back through the parameter services.
    let r = call(
        &peer,
        &get,
        GetParametersRequest {
            names: vec!["assist_preset".into(), "control_rate_hz".into()],
        },
        Duration::from_secs(20),
    )
    .unwrap();
    let values: Vec<ParameterValue> = r.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(
        values,
        vec![
            ParameterValue::String("recommended".into()),
            ParameterValue::Double(100.0)
        ]
    );

    // The toggle switches the assist off, and the state says so.
    let r = call(
        &peer,
        &toggle,
        SetBoolRequest { data: false },
        Duration::from_secs(20),
    )
    .unwrap();
    assert!(r.success, "{}", r.message);
    let until = Instant::now() + Duration::from_secs(10);
    let mut off = false;
    while !off && Instant::now() < until {
        while let Ok(Some((s, _))) = state.take() {
            off |= !s.enabled;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(off, "the state never showed the assist switched off");
}

/// The speed the operator holds, m/s.
const STICK_MPS: f64 = 0.3;

/// A message's speed read back as f64 may differ from the f64 it was by the f32 rounding.
const F32_TOLERANCE_MPS: f64 = 1e-6;

/// The control cycles the held set-point must stay at zero before the test lets go.
const CYCLES_AT_REST: usize = 100;

/// The robot and the operator, as a peer on the network of `veer ros` sees them.
struct Robot {
    ranges: Vec<Publisher<RangeJazzy>>,
    odom: Publisher<Odometry>,
    cmd_in: Publisher<AckermannDriveStamped>,
    cmd: Subscription<AckermannDriveStamped>,
    state: Subscription<AssistState>,
    _node: Node,
}

impl Robot {
    fn new(domain: u16) -> Robot {
        let net = Network {
            domain_id: domain,
            localhost_only: true,
        };
        let ctx = net.context().unwrap();
        let mut node = ctx
            .new_node(
                NodeName::new("/", "veer_test_robot").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        let (sqos, rqos) = (sensor_qos(), reliable_qos());
        let ranges = ["lf", "lr", "rf", "rr"]
            .iter()
            .map(|n| publisher(&mut node, &format!("/range/{n}"), types::RANGE, &sqos).unwrap())
            .collect();
        let odom = publisher(&mut node, "/odom", types::ODOMETRY, &sqos).unwrap();
        let cmd_in = publisher(&mut node, "/cmd_in", types::ACKERMANN, &rqos).unwrap();
        let cmd = subscription(&mut node, "/cmd", types::ACKERMANN, &rqos).unwrap();
        let state = subscription(&mut node, "/veer/state", types::STATE, &rqos).unwrap();
        let spinner = node.spinner().unwrap();
        std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
        Robot {
            ranges,
            odom,
            cmd_in,
            cmd,
            state,
            _node: node,
        }
    }

    /// One period of about 10 ms: free space on every sensor, odometry at `odom_mps` and
    /// the stick at `stick_mps`, all stamped now; then what the node published since the
    /// last period, as (stamp, speed) of `/cmd` and the states.
    fn tick(&self, odom_mps: f64, stick_mps: f64) -> (Vec<(f64, f64)>, Vec<AssistState>) {
        let now_s = wall_s();
        for r in &self.ranges {
            let m = RangeJazzy::infrared(Header::at(now_s, "ir"), 0.1, 0.1, 0.8, f32::INFINITY);
            let _ = r.publish(m);
        }
        let _ = self.odom.publish(Odometry {
            header: Header::at(now_s, "odom"),
            child_frame_id: "base_link".into(),
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: Vector3 {
                        x: odom_mps,
                        ..Vector3::default()
                    },
                    ..Twist::default()
                },
                ..TwistWithCovariance::default()
            },
            ..Odometry::default()
        });
        let _ = self.cmd_in.publish(AckermannDriveStamped {
            header: Header::at(now_s, "base_link"),
            drive: AckermannDrive {
                speed: stick_mps as f32,
                ..AckermannDrive::default()
            },
        });
        std::thread::sleep(Duration::from_millis(10));
        let mut cmds = Vec::new();
        while let Ok(Some((m, _))) = self.cmd.take() {
            cmds.push((m.header.stamp.as_s(), m.drive.speed as f64));
        }
        let mut states = Vec::new();
        while let Ok(Some((s, _))) = self.state.take() {
            states.push(s);
        }
        (cmds, states)
    }
}

fn held(s: &AssistState) -> bool {
    s.active_names.iter().any(|n| n == "watchdog")
}

/// `veer ros` starts while odometry reads `odom_mps` and the operator holds the stick at
/// [`STICK_MPS`]: the set-point never exceeds the measured speed, never rises, reaches
/// zero and stays there while the stick is held; after a neutral command the same stick
/// drives.
fn started_with_the_stick_held(domain: u16, odom_mps: f64) {
    let node = veer(domain)
        .args(["ros", "--distro", "jazzy", "--duration-s", "120"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start veer ros");
    let _node = Killed(node);
    let robot = Robot::new(domain);

    // Discovery: judge only the cycles that had all of the peer's inputs, fresh.
    let until = Instant::now() + Duration::from_secs(60);
    let mut since_s = None;
    while since_s.is_none() {
        assert!(
            Instant::now() < until,
            "the node never saw the peer's inputs"
        );
        let (_, states) = robot.tick(odom_mps, STICK_MPS);
        since_s = states
            .iter()
            .find(|s| {
                (s.operator_speed_mps - STICK_MPS).abs() < F32_TOLERANCE_MPS
                    && s.sensor_status.iter().all(|st| !st.starts_with("fault"))
                    && !s.active_names.iter().any(|n| n == "speed-invalid")
            })
            .map(|s| s.header.stamp.as_s());
    }
    let since_s = since_s.unwrap_or_default();

    // The stick held: braking only, to rest, and held there.
    let until = Instant::now() + Duration::from_secs(30);
    let (mut last_mps, mut judged, mut at_rest) = (odom_mps, 0usize, 0usize);
    while at_rest < CYCLES_AT_REST {
        assert!(
            Instant::now() < until,
            "{odom_mps} m/s: the held set-point did not stay at rest: {judged} commands judged, \
             the last {last_mps} m/s"
        );
        let (cmds, states) = robot.tick(odom_mps, STICK_MPS);
        for (_, v) in cmds.into_iter().filter(|(t, _)| *t >= since_s) {
            assert!(v.is_finite() && v >= 0.0, "{odom_mps} m/s: /cmd {v} m/s");
            assert!(
                v <= last_mps + F32_TOLERANCE_MPS,
                "{odom_mps} m/s: /cmd rose to {v} m/s from {last_mps} m/s with the stick held"
            );
            judged += 1;
            at_rest = if v == 0.0 { at_rest + 1 } else { 0 };
            last_mps = v;
        }
        for s in states.iter().filter(|s| s.header.stamp.as_s() >= since_s) {
            assert!(held(s), "{odom_mps} m/s: not held: {:?}", s.active_names);
        }
    }

    // A neutral command lets go of the hold.
    let until = Instant::now() + Duration::from_secs(10);
    let mut released = false;
    while !released {
        assert!(Instant::now() < until, "a neutral command did not release");
        let (_, states) = robot.tick(odom_mps, 0.0);
        released = states
            .iter()
            .any(|s| s.operator_speed_mps == 0.0 && !held(s));
    }

    // The stick forward again: the node drives.
    let until = Instant::now() + Duration::from_secs(10);
    let mut drives = None;
    while drives.is_none() {
        assert!(Instant::now() < until, "released, the node never drove");
        let (cmds, _) = robot.tick(odom_mps, STICK_MPS);
        drives = cmds.into_iter().map(|(_, v)| v).find(|v| *v > 0.0);
    }
    let v = drives.unwrap_or_default();
    assert!(v <= STICK_MPS + F32_TOLERANCE_MPS, "{v} m/s");
}

#[test]
fn started_rolling_with_the_stick_held_the_node_brakes_to_rest_until_a_neutral_command() {
    // A domain of its own (the other tests use 100..=199 and 215..=229).
    let domain = 200 + (std::process::id() % 15) as u16;
    started_with_the_stick_held(domain, STICK_MPS);
}

#[test]
fn started_at_rest_with_the_stick_held_the_node_holds_until_a_neutral_command() {
    // A domain of its own (the other tests use 100..=199 and 200..=214).
    let domain = 215 + (std::process::id() % 15) as u16;
    started_with_the_stick_held(domain, 0.0);
}
