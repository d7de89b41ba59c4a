//! `veer sim-ros`: the simulator as a ROS 2 robot.
//!
//! Each control period, in real time, the simulated robot publishes what its sensors and
//! encoder read (`sensor_msgs/Range` per sensor when a new sample arrives, `nav_msgs/
//! Odometry` every period), the scenario's operator publishes its command on the node's
//! input topic, and the robot's base drives with the newest filtered command it received.
//! The simulator's own assist is off: the assist is whatever node answers on the output
//! topic, normally `veer ros`.
//!
//! The base is a speed-controlled drive, as ROS bases are: the force that holds the
//! set-point against the model's drag, plus a proportional term with time constant
//! [`BASE_TIME_CONSTANT_S`], within the motor's force limit. The operator's push becomes
//! a speed request through the same [`Base`](crate::mapping::Base) as the node uses.

use crate::mapping::Base;
use crate::msg::{
    AckermannDrive, AckermannDriveStamped, Header, Odometry, Quaternion, RangeMessage, Twist,
    Vector3,
};
use crate::net::Network;
use crate::node::{publisher, reliable_qos, sensor_qos, subscription, types, wall_s};
use crate::params::{CommandType, Params};
use ros2_client::{NodeName, NodeOptions, Publisher, Subscription};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use veer_assist::{OperatorCommand, Reading};
use veer_sim::episode::{self, Summary};
use veer_sim::operator::Operator;
use veer_sim::scenario::Scenario;
use veer_sim::sim::{Observation, Simulator};

/// Time constant of the simulated base's speed loop, s.
pub const BASE_TIME_CONSTANT_S: f64 = 0.1;

/// How long the robot stays at rest with a neutral stick after the node first answers, s.
pub const SETTLE_S: f64 = 0.5;

/// How long the base keeps driving on the newest filtered command by default, s: after
/// that without a new one it brakes to a stop, as a real base's command timeout does
/// ([`SimRosConfig::cmd_timeout_s`]).
pub const CMD_TIMEOUT_S: f64 = 0.5;

/// The base's command timeout: the newest filtered command holds for `timeout_s` after it
/// arrived; then the set-point is a stop (zero speed, straight wheels) until a new one
/// arrives. Times are seconds on one clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandTimeout {
    /// How long a command holds, s (> 0).
    pub timeout_s: f64,
    /// When the newest command arrived, s.
    last_s: f64,
    /// Whether the set-point is a stop for lack of commands.
    lapsed: bool,
}

/// What [`CommandTimeout::set_point`] says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hold {
    /// The command is fresh: drive on it.
    Fresh,
    /// No command for longer than the timeout, and this is the first cycle of it: stop
    /// (and say so).
    Lapsed,
    /// Still no command: stop.
    Stopped,
}

impl CommandTimeout {
    /// A timeout of `timeout_s`, with a command taken as arrived at `now_s`.
    pub fn new(timeout_s: f64, now_s: f64) -> CommandTimeout {
        CommandTimeout {
            timeout_s,
            last_s: now_s,
            lapsed: false,
        }
    }

    /// A command arrived at `now_s`.
    pub fn arrived(&mut self, now_s: f64) {
        self.last_s = now_s;
        self.lapsed = false;
    }

    /// The set-point `(steer rad, speed m/s)` at `now_s` for the newest command `filtered`,
    /// and whether it holds.
    pub fn set_point(&mut self, now_s: f64, filtered: (f64, f64)) -> ((f64, f64), Hold) {
        if now_s - self.last_s <= self.timeout_s {
            return (filtered, Hold::Fresh);
        }
        let first = !self.lapsed;
        self.lapsed = true;
        ((0.0, 0.0), if first { Hold::Lapsed } else { Hold::Stopped })
    }
}

/// How `veer sim-ros` is started.
#[derive(Clone, Debug)]
pub struct SimRosConfig {
    /// The course; its assist is switched off (the node is the assist).
    pub scenario: Scenario,
    /// Seed for noise and the operator.
    pub seed: u64,
    /// Topics, command type and the base's speed mapping (the node's parameters).
    pub params: Params,
    /// The network.
    pub network: Network,
    /// How long to wait for the node's first command before giving up, s.
    pub wait_s: f64,
    /// How long the base drives on a filtered command without a newer one before it brakes
    /// to a stop, s (> 0; [`CMD_TIMEOUT_S`] by default).
    pub cmd_timeout_s: f64,
}

enum CmdIn {
    Ackermann(Publisher<AckermannDriveStamped>),
    Twist(Publisher<Twist>),
}
enum CmdOut {
    Ackermann(Subscription<AckermannDriveStamped>),
    Twist(Subscription<Twist>),
}

/// The simulated robot's ROS side, as the episode's operator: it publishes the robot's
/// readings and the scenario operator's command, waits out the control period in real
/// time, and returns the base's drive from the newest filtered command.
struct Bridge<R: RangeMessage> {
    operator: Box<dyn Operator>,
    base: Base,
    mass_kg: f64,
    viscous_n_per_mps: f64,
    rolling_n: f64,
    force_max_n: f64,
    range_pubs: Vec<Publisher<R>>,
    sensors: Vec<(f32, f32, f32)>, // (fov, min, max)
    odom_pub: Publisher<Odometry>,
    cmd_in: CmdIn,
    cmd_out: CmdOut,
    frame_ids: Vec<String>,
    /// Newest filtered command: (steer rad, speed m/s).
    filtered: (f64, f64),
    /// The base's command timeout, on [`wall_s`].
    timeout: CommandTimeout,
    /// The output topic, for the warning.
    cmd_out_topic: String,
    period: Duration,
    next: Instant,
    stop: Arc<AtomicBool>,
}

impl<R: RangeMessage> Bridge<R> {
    fn publish_inputs(&mut self, obs: &Observation) {
        // Stamped when sent, by the wall clock, as a robot's drivers stamp: if the machine
        // falls behind real time the node sees fresh messages, not a sim clock lagging.
        let stamp = wall_s();
        for (i, publ) in self.range_pubs.iter().enumerate() {
            // The reading the robot holds now, every period, stamped now: the IR itself
            // updates every ~38 ms, as the simulator models.
            let r = obs.readings()[i];
            let (fov, min, max) = self.sensors[i];
            let range = match r {
                Reading::Distance(d) => d as f32,
                Reading::NoReturn => f32::INFINITY,
                Reading::Fault(_) => f32::NAN,
            };
            let m = R::infrared(Header::at(stamp, &self.frame_ids[i]), fov, min, max, range);
            let _ = publ.publish(m);
        }
        let s = &obs.state;
        let mut odom = Odometry {
            header: Header::at(stamp, "odom"),
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        odom.pose.pose.position = Vector3 {
            x: s.x_m,
            y: s.y_m,
            z: 0.0,
        };
        odom.pose.pose.orientation = Quaternion::yaw(s.heading_rad);
        odom.twist.twist.linear.x = obs.odometry_mps;
        odom.twist.twist.angular.z = s.yaw_rate_radps;
        let _ = self.odom_pub.publish(odom);
    }

    fn publish_operator(&self, cmd: &OperatorCommand, stamp_s: f64) {
        let v = self.base.speed_of_push_mps(cmd.force_n);
        match &self.cmd_in {
            CmdIn::Ackermann(p) => {
                let _ = p.publish(AckermannDriveStamped {
                    header: Header::at(stamp_s, "base_link"),
                    drive: AckermannDrive {
                        steering_angle: cmd.steer_rad as f32,
                        speed: v as f32,
                        ..AckermannDrive::default()
                    },
                });
            }
            CmdIn::Twist(p) => {
                let _ = p.publish(Twist {
                    linear: Vector3 {
                        x: v,
                        ..Vector3::default()
                    },
                    angular: Vector3 {
                        z: self.base.yaw_rate_radps(v, cmd.steer_rad),
                        ..Vector3::default()
                    },
                });
            }
        }
    }

    /// Takes every filtered command that arrived; true if any did.
    fn take_filtered(&mut self) -> bool {
        let mut got = false;
        match &self.cmd_out {
            CmdOut::Ackermann(s) => {
                while let Ok(Some((m, _))) = s.take() {
                    self.filtered = (m.drive.steering_angle as f64, m.drive.speed as f64);
                    got = true;
                }
            }
            CmdOut::Twist(s) => {
                while let Ok(Some((m, _))) = s.take() {
                    let steer = self.base.steer_of_twist_rad(m.linear.x, m.angular.z);
                    self.filtered = (steer, m.linear.x);
                    got = true;
                }
            }
        }
        got
    }

    /// The base's drive force for set-point `v_set` at speed `u`, N.
    fn base_force_n(&self, v_set: f64, u: f64) -> f64 {
        if !v_set.is_finite() {
            return 0.0;
        }
        let hold = self.viscous_n_per_mps * v_set
            + if v_set.abs() > 1e-3 {
                self.rolling_n.copysign(v_set)
            } else {
                0.0
            };
        (hold + self.mass_kg * (v_set - u) / BASE_TIME_CONSTANT_S)
            .clamp(-self.force_max_n, self.force_max_n)
    }
}

impl<R: RangeMessage> Operator for Bridge<R> {
    fn reset(&mut self, seed: u64) {
        self.operator.reset(seed);
    }

    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        self.publish_inputs(obs);
        let cmd = self.operator.command(obs);
        self.publish_operator(&cmd, wall_s());
        // Real time: the node answers within the period.
        self.next += self.period;
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        } else {
            self.next = now;
        }
        let now_s = wall_s();
        if self.take_filtered() {
            self.timeout.arrived(now_s);
        }
        let (set_point, hold) = self.timeout.set_point(now_s, self.filtered);
        if hold == Hold::Lapsed {
            eprintln!(
                "warning: no filtered command on `{}` for {} s (has the node stopped?): the \
                 base brakes to a stop until one arrives",
                self.cmd_out_topic, self.timeout.timeout_s
            );
        }
        let (steer, v_set) = if self.stop.load(Ordering::Relaxed) {
            (0.0, 0.0)
        } else {
            set_point
        };
        OperatorCommand {
            steer_rad: steer,
            force_n: self.base_force_n(v_set, obs.state.ux_mps),
            stamp_s: obs.t_s,
        }
    }
}

/// Runs the scenario once against the node; the summary is `veer run`'s.
///
/// # Errors
/// No node answered within `wait_s`, the run was interrupted, the simulator failed, or
/// the middleware did.
pub fn run<R: RangeMessage>(cfg: &SimRosConfig, stop: Arc<AtomicBool>) -> Result<Summary, String> {
    let p = &cfg.params;
    p.check().map_err(|(k, e)| format!("parameter {k}: {e}"))?;
    let mut scenario = cfg.scenario.clone();
    scenario.set_assist(false);
    let n = scenario.setup.robot.sensors.len();
    if n != p.range_topics.len() {
        return Err(format!(
            "{}: the robot has {n} sensors, the parameters name {} range topics",
            scenario.name,
            p.range_topics.len()
        ));
    }
    let operator = scenario
        .operator
        .build(&scenario.path_m)
        .map_err(|e| format!("{}: operator: {e}", scenario.name))?;
    let vehicle = scenario.setup.robot.vehicle;
    let limits = scenario.assist.settings().limits;
    let base = Base {
        wheelbase_m: p.wheelbase_m,
        mass_kg: p.mass_kg,
        speed_max_mps: p.speed_max_mps,
        drive_force_max_n: limits.drive_force_max_n,
        steer_max_rad: limits.steer_max_rad,
    };

    let context = cfg.network.context()?;
    let mut node = context
        .new_node(
            NodeName::new("/", "veer_sim").map_err(|e| format!("node name: {e:?}"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| format!("ROS 2 node: {e:?}"))?;
    let (sqos, rqos) = (sensor_qos(), reliable_qos());
    let mut range_pubs = Vec::new();
    for t in &p.range_topics {
        range_pubs.push(publisher::<R>(&mut node, t, types::RANGE, &sqos)?);
    }
    let odom_pub = publisher(&mut node, &p.odom_topic, types::ODOMETRY, &sqos)?;
    let (cmd_in, cmd_out) = match p.command_type {
        CommandType::Ackermann => (
            CmdIn::Ackermann(publisher(
                &mut node,
                &p.cmd_in_topic,
                types::ACKERMANN,
                &rqos,
            )?),
            CmdOut::Ackermann(subscription(
                &mut node,
                &p.cmd_out_topic,
                types::ACKERMANN,
                &rqos,
            )?),
        ),
        CommandType::Twist => (
            CmdIn::Twist(publisher(&mut node, &p.cmd_in_topic, types::TWIST, &rqos)?),
            CmdOut::Twist(subscription(
                &mut node,
                &p.cmd_out_topic,
                types::TWIST,
                &rqos,
            )?),
        ),
    };
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));

    let sensors = scenario
        .setup
        .robot
        .sensors
        .iter()
        .map(|s| {
            (
                s.model.beam_width_rad as f32,
                s.mount.range_min_m as f32,
                s.mount.range_max_m as f32,
            )
        })
        .collect();
    let mut bridge = Bridge::<R> {
        operator,
        base,
        mass_kg: vehicle.mass_kg,
        viscous_n_per_mps: vehicle.viscous_drag_n_per_mps,
        rolling_n: vehicle.rolling_resistance_n,
        force_max_n: vehicle.force_max_n,
        range_pubs,
        sensors,
        odom_pub,
        cmd_in,
        cmd_out,
        frame_ids: p.sensor_names.clone(),
        filtered: (0.0, 0.0),
        timeout: CommandTimeout::new(cfg.cmd_timeout_s, wall_s()),
        cmd_out_topic: p.cmd_out_topic.clone(),
        period: Duration::from_secs_f64(scenario.setup.timing.control_dt_s),
        next: Instant::now(),
        stop: stop.clone(),
    };

    // Wait for the node: publish the robot at rest, with the operator's stick at neutral,
    // until filtered commands come back, and for `SETTLE_S` after the first (a fail-safe
    // node that saw no command holds the robot until a fresh neutral one arrives).
    let mut sim = Simulator::new(scenario.setup.clone());
    sim.reset(cfg.seed);
    let waited = Instant::now();
    let mut answered: Option<Instant> = None;
    loop {
        if stop.load(Ordering::Relaxed) {
            return Err("interrupted before the node answered".into());
        }
        if waited.elapsed().as_secs_f64() > cfg.wait_s {
            return Err(format!(
                "no filtered command on `{}` within {} s: is `veer ros` running on the same ROS_DOMAIN_ID and localhost setting?",
                p.cmd_out_topic, cfg.wait_s
            ));
        }
        let obs = sim.observation().clone();
        bridge.publish_inputs(&obs);
        bridge.publish_operator(&OperatorCommand::idle(0.0), wall_s());
        std::thread::sleep(Duration::from_millis(20));
        if bridge.take_filtered() && answered.is_none() {
            answered = Some(Instant::now());
        }
        if answered.is_some_and(|t| t.elapsed().as_secs_f64() >= SETTLE_S) {
            break;
        }
    }
    bridge.next = Instant::now();
    bridge.timeout.arrived(wall_s());
    let summary = episode::run(&mut sim, &mut bridge, cfg.seed, false)
        .map(|(s, _)| s)
        .map_err(|f| format!("{}: {f}", scenario.name))?;
    if stop.load(Ordering::Relaxed) {
        return Err("interrupted".into());
    }
    // Leave the robot commanded to rest.
    bridge.publish_operator(&OperatorCommand::idle(0.0), wall_s());
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::{CommandTimeout, Hold};

    /// The base drives on the newest command for the timeout, then stops (saying so once)
    /// until a new command arrives: a node that quits leaves the robot at rest, not driving
    /// on its last command.
    #[test]
    fn a_command_holds_for_the_timeout_then_the_base_stops_until_a_new_one() {
        let mut t = CommandTimeout::new(0.5, 10.0);
        let drive = (0.1, 0.3);
        assert_eq!(t.set_point(10.4, drive), (drive, Hold::Fresh));
        assert_eq!(t.set_point(10.5, drive), (drive, Hold::Fresh));
        assert_eq!(t.set_point(10.51, drive), ((0.0, 0.0), Hold::Lapsed));
        assert_eq!(t.set_point(30.0, drive), ((0.0, 0.0), Hold::Stopped));
        t.arrived(30.0);
        assert_eq!(t.set_point(30.2, drive), (drive, Hold::Fresh));
        assert_eq!(t.set_point(31.0, drive), ((0.0, 0.0), Hold::Lapsed));
    }
}
