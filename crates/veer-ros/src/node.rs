//! `veer ros`: the assist as a ROS 2 node, last before the base.
//!
//! Every control period the node takes the newest range of each sensor, the newest
//! odometry and the newest operator command, runs the assist once, and publishes the
//! filtered command, the assist's state and (at a lower rate) `/diagnostics`. It is the
//! same `Assist::step` that the simulator and firmware call; the message stamps are the
//! assist's clock, so a stale source is what the assist's fail-safe layer says it is
//! ([`crate::params`] for the timeouts, [`crate::mapping`] for the command mapping).

use crate::filter::{Filter, Operator, RangeSample};
use crate::msg::{
    AckermannDrive, AckermannDriveStamped, AssistState, DiagnosticArray, Header, Odometry,
    RangeMessage, SetBoolRequest, SetBoolResponse, Twist, Vector3,
};
use crate::net::Network;
use crate::params::{CommandType, NODE_NAME, Params, RUNTIME_SETTABLE};
use crate::record::Recorder;
use ros2_client::{
    MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher, QosProfile,
    ServiceMapping, ServiceTypeName, Subscription,
    qos::{History, WhenFull},
};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Seconds since the Unix epoch on the system clock (the clock ROS stamps with).
pub fn wall_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Sensor data: best effort, the newest few (ROS 2's `SensorDataQoS`).
pub fn sensor_qos() -> QosProfile {
    QosProfile::subscription_default().history(History::KeepLast { depth: 5 })
}

/// Commands, state and diagnostics: reliable, keep the last ten.
pub fn reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .history(History::KeepLast { depth: 10 })
}

/// A topic name as the middleware wants it.
///
/// # Errors
/// A name ROS 2 refuses.
pub fn topic_name(t: &str) -> Result<Name, String> {
    Name::parse(t).map_err(|e| format!("topic `{t}`: {e:?}"))
}

/// The type names of the messages, as ROS 2 writes them (`pkg/msg/Type`).
pub mod types {
    /// `sensor_msgs/msg/Range`.
    pub const RANGE: (&str, &str) = ("sensor_msgs", "Range");
    /// `nav_msgs/msg/Odometry`.
    pub const ODOMETRY: (&str, &str) = ("nav_msgs", "Odometry");
    /// `geometry_msgs/msg/Twist`.
    pub const TWIST: (&str, &str) = ("geometry_msgs", "Twist");
    /// `ackermann_msgs/msg/AckermannDriveStamped`.
    pub const ACKERMANN: (&str, &str) = ("ackermann_msgs", "AckermannDriveStamped");
    /// `diagnostic_msgs/msg/DiagnosticArray`.
    pub const DIAGNOSTICS: (&str, &str) = ("diagnostic_msgs", "DiagnosticArray");
    /// `veer_msgs/msg/AssistState`.
    pub const STATE: (&str, &str) = ("veer_msgs", "AssistState");
}

fn mtype((pkg, name): (&str, &str)) -> MessageTypeName {
    MessageTypeName::new(pkg, name)
}

/// A publisher of `ty` on topic `t`.
///
/// # Errors
/// A name ROS 2 refuses, or the middleware's.
pub fn publisher<M: serde::Serialize>(
    node: &mut Node,
    t: &str,
    ty: (&str, &str),
    qos: &QosProfile,
) -> Result<Publisher<M>, String> {
    let topic = node
        .create_topic(&topic_name(t)?, mtype(ty), qos)
        .map_err(|e| format!("topic `{t}`: {e:?}"))?;
    node.create_publisher(&topic, None)
        .map_err(|e| format!("publish `{t}`: {e:?}"))
}

/// A subscription to `ty` on topic `t`.
///
/// # Errors
/// As [`publisher`].
pub fn subscription<M: 'static>(
    node: &mut Node,
    t: &str,
    ty: (&str, &str),
    qos: &QosProfile,
) -> Result<Subscription<M>, String> {
    let topic = node
        .create_topic(&topic_name(t)?, mtype(ty), qos)
        .map_err(|e| format!("topic `{t}`: {e:?}"))?;
    node.create_subscription(&topic, None)
        .map_err(|e| format!("subscribe `{t}`: {e:?}"))
}

/// The operator's command, either type.
pub enum CmdIn {
    /// Stamped Ackermann.
    Ackermann(Subscription<AckermannDriveStamped>),
    /// Twist, stamped by its arrival.
    Twist(Subscription<Twist>),
}

/// The filtered command, either type.
pub enum CmdOut {
    /// Stamped Ackermann.
    Ackermann(Publisher<AckermannDriveStamped>),
    /// Twist.
    Twist(Publisher<Twist>),
}

/// How `veer ros` is started.
#[derive(Clone, Debug)]
pub struct NodeConfig {
    /// The parameters (from `--params`, or the defaults).
    pub params: Params,
    /// The network.
    pub network: Network,
    /// `--record FILE.mcap`.
    pub record: Option<PathBuf>,
    /// Stop after this long, s (`--duration-s`; `None`: until Ctrl-C).
    pub duration_s: Option<f64>,
}

/// Runs the node until `stop` is set (Ctrl-C) or the duration is over.
///
/// # Errors
/// Bad parameters, a middleware failure, or a recording that could not be written.
pub fn run<R: RangeMessage>(cfg: &NodeConfig, stop: Arc<AtomicBool>) -> Result<(), String> {
    let p = &cfg.params;
    let mut filter = Filter::new(p)?;
    let base = *filter.base();
    let context = cfg.network.context()?;
    let mut options = NodeOptions::new()
        .enable_rosout(false)
        .start_parameter_services(true);
    for (name, value) in p.to_ros() {
        options = options.declare_parameter(name, value);
    }
    // The validator also sees the declarations above: it refuses only once running.
    let running = Arc::new(AtomicBool::new(false));
    let running_v = Arc::clone(&running);
    options = options.parameter_validator(Box::new(move |name, value| {
        if !running_v.load(Ordering::Relaxed) {
            return Ok(());
        }
        if !RUNTIME_SETTABLE.contains(&name) {
            return Err(format!(
                "`{name}` is read at start; restart the node with --params to change it"
            ));
        }
        match value {
            ParameterValue::Boolean(_) => Ok(()),
            other => Err(format!("`{name}` is a bool (got {other:?})")),
        }
    }));
    let mut node = context
        .new_node(
            NodeName::new("/", NODE_NAME).map_err(|e| format!("node name: {e:?}"))?,
            options,
        )
        .map_err(|e| format!("ROS 2 node: {e:?}"))?;
    running.store(true, Ordering::Relaxed);

    // Topics.
    let (sqos, rqos) = (sensor_qos(), reliable_qos());
    let ranges: Vec<Subscription<R>> = p
        .range_topics
        .iter()
        .map(|t| subscription(&mut node, t, types::RANGE, &sqos))
        .collect::<Result<_, _>>()?;
    let odom: Subscription<Odometry> =
        subscription(&mut node, &p.odom_topic, types::ODOMETRY, &sqos)?;
    let (cmd_in, cmd_out) = match p.command_type {
        CommandType::Ackermann => (
            CmdIn::Ackermann(subscription(
                &mut node,
                &p.cmd_in_topic,
                types::ACKERMANN,
                &rqos,
            )?),
            CmdOut::Ackermann(publisher(
                &mut node,
                &p.cmd_out_topic,
                types::ACKERMANN,
                &rqos,
            )?),
        ),
        CommandType::Twist => (
            CmdIn::Twist(subscription(
                &mut node,
                &p.cmd_in_topic,
                types::TWIST,
                &rqos,
            )?),
            CmdOut::Twist(publisher(&mut node, &p.cmd_out_topic, types::TWIST, &rqos)?),
        ),
    };
    let state_pub: Publisher<AssistState> =
        publisher(&mut node, &p.state_topic, types::STATE, &rqos)?;
    let diag_pub: Publisher<DiagnosticArray> =
        publisher(&mut node, &p.diagnostics_topic, types::DIAGNOSTICS, &rqos)?;
    let toggle = node
        .create_server::<SetBoolRequest, SetBoolResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/veer", "toggle").map_err(|e| format!("{e:?}"))?,
            &ServiceTypeName::new("std_srvs", "SetBool"),
            rqos.clone(),
            rqos.clone(),
        )
        .map_err(|e| format!("service /veer/toggle: {e:?}"))?;

    // The spinner answers the parameter services and keeps discovery going.
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));

    let mut recorder = match &cfg.record {
        Some(path) => Some(Recorder::create(path, R::DISTRO)?),
        None => None,
    };

    let period_s = 1.0 / p.control_rate_hz;
    let diag_every_s = 1.0 / p.diagnostics_rate_hz;
    let mut next_diag_s = 0.0;
    let started = Instant::now();
    let mut next = Instant::now();
    eprintln!(
        "veer ros: node /{NODE_NAME} on {}, {} layouts, preset {}, {} in `{}` -> out `{}`",
        cfg.network.describe(),
        R::DISTRO.name(),
        p.assist_preset,
        match p.command_type {
            CommandType::Ackermann => "ackermann_msgs/AckermannDriveStamped",
            CommandType::Twist => "geometry_msgs/Twist",
        },
        p.cmd_in_topic,
        p.cmd_out_topic
    );
    while !stop.load(Ordering::Relaxed) {
        if cfg
            .duration_s
            .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
        {
            break;
        }
        let now_s = wall_s();
        // Inputs: the newest of each.
        for (i, sub) in ranges.iter().enumerate() {
            while let Ok(Some((m, _))) = sub.take() {
                if let Some(r) = recorder.as_mut() {
                    r.write(&p.range_topics[i], types::RANGE, now_s, &m)?;
                }
                let (min_m, max_m, range_m) = m.ranges();
                filter.range(
                    i,
                    RangeSample {
                        min_m,
                        max_m,
                        range_m,
                        stamp_s: m.header().stamp.as_s(),
                    },
                );
            }
        }
        while let Ok(Some((m, _))) = odom.take() {
            if let Some(r) = recorder.as_mut() {
                r.write(&p.odom_topic, types::ODOMETRY, now_s, &m)?;
            }
            filter.odometry(m.header.stamp.as_s(), m.twist.twist.linear.x);
        }
        match &cmd_in {
            CmdIn::Ackermann(sub) => {
                while let Ok(Some((m, _))) = sub.take() {
                    if let Some(r) = recorder.as_mut() {
                        r.write(&p.cmd_in_topic, types::ACKERMANN, now_s, &m)?;
                    }
                    filter.operator(Operator {
                        steer_rad: m.drive.steering_angle as f64,
                        speed_mps: m.drive.speed as f64,
                        stamp_s: m.header.stamp.as_s(),
                    });
                }
            }
            CmdIn::Twist(sub) => {
                while let Ok(Some((m, _))) = sub.take() {
                    if let Some(r) = recorder.as_mut() {
                        r.write(&p.cmd_in_topic, types::TWIST, now_s, &m)?;
                    }
                    filter.operator(Operator {
                        steer_rad: base.steer_of_twist_rad(m.linear.x, m.angular.z),
                        speed_mps: m.linear.x,
                        stamp_s: now_s,
                    });
                }
            }
        }
        while let Ok(Some((id, req))) = toggle.receive_request() {
            let r = node.set_parameter("enabled", ParameterValue::Boolean(req.data));
            let resp = SetBoolResponse {
                success: r.is_ok(),
                message: match r {
                    Ok(()) => format!("assist {}", if req.data { "on" } else { "off" }),
                    Err(e) => e,
                },
            };
            let _ = toggle.send_response(id, resp);
        }
        let enabled = !matches!(
            node.get_parameter("enabled"),
            Some(ParameterValue::Boolean(false))
        );

        let cycle = filter.step(now_s, enabled);
        let (steer_rad, speed_out) = (cycle.steer_rad, cycle.speed_mps);
        let header = Header::at(now_s, &p.frame_id);
        match &cmd_out {
            CmdOut::Ackermann(publ) => {
                let m = AckermannDriveStamped {
                    header: header.clone(),
                    drive: AckermannDrive {
                        steering_angle: steer_rad as f32,
                        speed: speed_out as f32,
                        ..AckermannDrive::default()
                    },
                };
                if let Some(r) = recorder.as_mut() {
                    r.write(&p.cmd_out_topic, types::ACKERMANN, now_s, &m)?;
                }
                let _ = publ.publish(m);
            }
            CmdOut::Twist(publ) => {
                let m = Twist {
                    linear: Vector3 {
                        x: speed_out,
                        ..Vector3::default()
                    },
                    angular: Vector3 {
                        z: base.yaw_rate_radps(speed_out, steer_rad),
                        ..Vector3::default()
                    },
                };
                if let Some(r) = recorder.as_mut() {
                    r.write(&p.cmd_out_topic, types::TWIST, now_s, &m)?;
                }
                let _ = publ.publish(m);
            }
        }
        let state = filter.state(header.clone(), enabled, &cycle);
        if let Some(r) = recorder.as_mut() {
            r.write(&p.state_topic, types::STATE, now_s, &state)?;
        }
        let _ = state_pub.publish(state);
        if now_s >= next_diag_s {
            next_diag_s = now_s + diag_every_s;
            let d = filter.diagnostics(header.clone(), now_s, enabled);
            if let Some(r) = recorder.as_mut() {
                r.write(&p.diagnostics_topic, types::DIAGNOSTICS, now_s, &d)?;
            }
            let _ = diag_pub.publish(d);
        }
        next += Duration::from_secs_f64(period_s);
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now; // late: do not try to catch up with a burst
        }
    }
    if let Some(r) = recorder.take() {
        r.finish()?;
    }
    Ok(())
}
