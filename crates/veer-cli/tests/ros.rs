//! `veer ros` and `veer sim-ros` as two processes over real DDS, on the loopback only and a
//! domain of this test's own: the closed loop reaches the goal, diagnostics arrive, a
//! parameter reads back through the parameter services and the toggle switches the assist
//! off.

use ros2_client::{
    MessageTypeName, Name, NodeName, NodeOptions, ParameterValue, ServiceMapping, ServiceTypeName,
    rcl_interfaces::{GetParametersRequest, GetParametersResponse},
};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use veer_ros::msg::{AssistState, DiagnosticArray, SetBoolRequest, SetBoolResponse, level};
use veer_ros::net::Network;
use veer_ros::node::{reliable_qos, types};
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
