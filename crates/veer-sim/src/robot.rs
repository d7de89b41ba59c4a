//! The simulated robot: vehicle parameters, steering servo, footprint and sensors.
//!
//! Defaults are the paper's robot (Table 1) with veer's documented assumptions for what
//! the paper does not give: a 0.26 m by 0.16 m body and the assist crate's default sensor
//! layout (two IR sensors per side).

use crate::lidar::Lidar;
use crate::odometry::Encoder;
use crate::sensor::{IrModel, SensorSpec};
use crate::vehicle::{RobotKind, SteeringActuator, VehicleParams};
use serde::{Deserialize, Serialize};
use veer_assist::{Lookahead, SensorMount, preset};

pub mod differential;

/// The robot's rectangular outline, used for collisions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Footprint {
    /// Length along the body `x` axis, m. Default 0.26: the axles (0.09 m ahead of and
    /// 0.07 m behind the centre of gravity, Table 1) plus 0.05 m front and 0.04 m rear
    /// overhang for bumpers and wheels.
    pub length_m: f64,
    /// Width, m. Default 0.16 = `2 B` with the sensors on the body's edge.
    pub width_m: f64,
    /// Offset of the rectangle's centre ahead of the centre of gravity, m. Default 0.02
    /// (front edge at +0.15 m, rear edge at -0.11 m).
    pub centre_offset_m: f64,
}

impl Default for Footprint {
    fn default() -> Self {
        Footprint {
            length_m: 0.26,
            width_m: 0.16,
            centre_offset_m: 0.02,
        }
    }
}

/// Everything about the robot the simulator needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// How it drives: the car of `vehicle` and `steering`, or a differential robot.
    pub kind: RobotKind,
    /// Dynamics (eq. 3-10) and drive resistance.
    pub vehicle: VehicleParams,
    /// Steering servo limits and lag.
    pub steering: SteeringActuator,
    /// Collision outline.
    pub footprint: Footprint,
    /// Range sensors, in the assist's order.
    pub sensors: Vec<SensorSpec>,
    /// Wheel encoders, the assist's speed.
    pub odometry: Encoder,
    /// A planar laser scanner, if the robot has one: its sectors
    /// ([`Lidar::sector_sensors`]) are the last sensors of `sensors`.
    pub lidar: Option<Lidar>,
}

/// Names of the default sensors: left front, left rear, right front, right rear.
pub const DEFAULT_SENSOR_NAMES: [&str; 4] = ["lf", "lr", "rf", "rr"];

/// Names of the two forward-looking sensors of the `paper-forward` layout: forward left,
/// forward right.
pub const FORWARD_SENSOR_NAMES: [&str; 2] = ["fl", "fr"];

/// The forward-looking sensors of the `paper-forward` layout: on the front edge (0.15 m
/// ahead of the centre of gravity), 0.05 m either side of the centre line, each beam 15
/// degrees out from straight ahead (so together they cover the body's width from about
/// 0.1 m out), with the paper's 0.10-0.80 m range.
pub fn forward_mounts() -> [SensorMount; 2] {
    let out = 15f64.to_radians();
    let left = SensorMount::left(0.15, 0.05).with_beam_angle_rad(out);
    [left, left.mirrored()]
}

/// Beam angles of the `paper-fan` layout's front sensors, degrees from straight ahead
/// (left positive): every 15 degrees across the front.
pub const FAN_ANGLES_DEG: [i32; 11] = [-75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75];

/// The front sensors of the `paper-fan` layout, named: on the front edge (0.15 m ahead of
/// the centre of gravity), one beam every 15 degrees from 75 degrees right to 75 degrees
/// left ([`FAN_ANGLES_DEG`]), each at `0.08 sin(angle)` m across (so the outer ones sit at
/// the front corners), with the paper's 0.10-0.80 m range. Names: `f0` straight ahead,
/// `fl15` .. `fl75` to the left, `fr15` .. `fr75` to the right.
pub fn fan_mounts() -> Vec<(String, SensorMount)> {
    FAN_ANGLES_DEG
        .iter()
        .map(|&deg| {
            let a = (deg as f64).to_radians();
            let left = SensorMount::left(0.15, 0.08 * a.abs().sin()).with_beam_angle_rad(a.abs());
            let (name, mount) = match deg {
                0 => ("f0".to_string(), left),
                d if d > 0 => (format!("fl{d}"), left),
                d => (format!("fr{}", -d), left.mirrored()),
            };
            (name, mount)
        })
        .collect()
}

/// The sensor layouts a scenario can name in `robot.layout`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// The paper's four side sensors (veer's default positions).
    #[default]
    Paper,
    /// The paper's four and two forward-looking ones ([`forward_mounts`]).
    PaperForward,
    /// The paper's four and eleven across the front ([`fan_mounts`]): what the side
    /// sensors cannot see, a fan of the same sensors does (docs/suite.md).
    PaperFan,
    /// No IR sensor: a planar laser scanner ([`Lidar`], `[robot.lidar]`, its defaults
    /// without the table) whose sectors are the sensors.
    Lidar,
}

impl Layout {
    /// The layout's sensors, named, with the sensor model `model`.
    pub fn sensors(self, model: IrModel) -> Vec<SensorSpec> {
        if self == Layout::Lidar {
            return Vec::new();
        }
        let side = preset::PAPER_TABLE1.sensors.map(|s| s.mount);
        let mut out: Vec<SensorSpec> = side
            .iter()
            .zip(DEFAULT_SENSOR_NAMES)
            .map(|(&mount, name)| SensorSpec {
                name: name.to_string(),
                mount,
                model,
            })
            .collect();
        if self == Layout::PaperFan {
            out.extend(fan_mounts().into_iter().map(|(name, mount)| SensorSpec {
                name,
                mount,
                model,
            }));
        }
        if self == Layout::PaperForward {
            out.extend(
                forward_mounts()
                    .iter()
                    .zip(FORWARD_SENSOR_NAMES)
                    .map(|(&mount, name)| SensorSpec {
                        name: name.to_string(),
                        mount,
                        model,
                    }),
            );
        }
        out
    }
}

impl Robot {
    /// The `lookahead` law's parameters with this robot's body, wheelbase and rear axle
    /// (the rest at their defaults).
    pub fn lookahead(&self) -> Lookahead {
        Lookahead::default().with_footprint(self.body())
    }

    /// The sensors whose beam, within its range, enters the strip ahead of the body's front
    /// edge that the body would sweep driving straight on (as wide as the body): the ones
    /// that can see a wall across the path before the body meets it. The paper's side
    /// sensors (`layout = "paper"`) have none.
    pub fn sensors_seeing_ahead(&self) -> impl Iterator<Item = &SensorSpec> {
        let body = self.body();
        self.sensors
            .iter()
            .filter(move |s| beam_enters_strip_ahead(&s.mount, body.front_m, body.half_width_m))
    }

    /// This robot's body as the assist's point-based laws describe it.
    pub fn body(&self) -> veer_assist::Footprint {
        let fp = &self.footprint;
        veer_assist::Footprint {
            front_m: fp.centre_offset_m + 0.5 * fp.length_m,
            rear_m: 0.5 * fp.length_m - fp.centre_offset_m,
            half_width_m: 0.5 * fp.width_m,
            wheelbase_m: self.vehicle.wheelbase_m(),
            rear_axle_m: self.vehicle.b_m,
        }
    }
}

/// Whether the beam of `m`, from its mount out to its range, passes through the half-strip
/// `x > front_m`, `|y| < half_width_m` of the body frame (m; `x` forward, `y` left).
fn beam_enters_strip_ahead(m: &veer_assist::SensorMount, front_m: f64, half_width_m: f64) -> bool {
    let (dx, dy) = (m.beam_angle_rad.cos(), m.beam_angle_rad.sin());
    // The beam's points are mount + t (dx, dy), 0 <= t <= range_max_m; narrow that interval
    // to where each of the strip's three bounds holds.
    let (mut lo, mut hi) = (0.0_f64, m.range_max_m);
    let mut within = |p0: f64, d: f64, min: f64, max: f64| {
        if d.abs() < 1e-12 {
            if p0 <= min || p0 >= max {
                hi = -1.0;
            }
        } else {
            let (a, b) = ((min - p0) / d, (max - p0) / d);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
    };
    within(m.offset_m, dx, front_m, f64::INFINITY);
    within(m.lateral_m, dy, -half_width_m, half_width_m);
    lo < hi
}

impl Default for Robot {
    fn default() -> Self {
        Robot {
            kind: RobotKind::Car,
            vehicle: VehicleParams::default(),
            steering: SteeringActuator::default(),
            footprint: Footprint::default(),
            sensors: Layout::Paper.sensors(IrModel::default()),
            odometry: Encoder::default(),
            lidar: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lookahead_body_is_the_footprint_and_the_default_robot_matches_the_defaults() {
        let r = Robot::default();
        assert_eq!(r.lookahead(), Lookahead::default());
        let mut wide = Robot::default();
        wide.footprint.width_m = 0.5;
        wide.footprint.centre_offset_m = 0.0;
        let l = wide.lookahead();
        assert_eq!((l.half_width_m, l.front_m, l.rear_m), (0.25, 0.13, 0.13));
    }

    #[test]
    fn side_sensors_see_nothing_ahead_and_forward_or_fan_sensors_do() {
        let mut r = Robot::default();
        assert_eq!(r.sensors_seeing_ahead().count(), 0);
        r.sensors = Layout::PaperForward.sensors(IrModel::default());
        let names: Vec<&str> = r.sensors_seeing_ahead().map(|s| s.name.as_str()).collect();
        assert_eq!(names, FORWARD_SENSOR_NAMES);
        r.sensors = Layout::PaperFan.sensors(IrModel::default());
        // The fan's 15 degree beams cross the strip; its outermost (75 degrees) from the
        // front corners leave it at once, and the side sensors never enter it.
        let n = r.sensors_seeing_ahead().count();
        assert!((7..=11).contains(&n), "{n}");
        // A side beam turned 30 degrees forward from the body's edge still never enters the
        // strip in front: it starts outside it and points away.
        let mut m = veer_assist::SensorMount::left(0.1, 0.08);
        m.beam_angle_rad = 60_f64.to_radians();
        assert!(!beam_enters_strip_ahead(&m, 0.15, 0.08));
        // Turned to point across the front, from just behind the front edge, it does.
        m.beam_angle_rad = -60_f64.to_radians();
        assert!(beam_enters_strip_ahead(&m, 0.15, 0.08));
        // The same beam too short to get past the front edge does not.
        m.range_max_m = 0.05;
        assert!(!beam_enters_strip_ahead(&m, 0.15, 0.08));
    }

    #[test]
    fn the_forward_layout_adds_two_valid_forward_sensors() {
        let s = Layout::PaperForward.sensors(IrModel::default());
        assert_eq!(s.len(), 6);
        for (i, spec) in s.iter().enumerate() {
            assert_eq!(spec.mount.validate(i), Ok(()));
        }
        assert!(s[4].mount.beam_angle_rad.cos() > 0.9);
    }

    #[test]
    fn the_fan_layout_covers_the_front_every_15_degrees_with_valid_sensors() {
        let s = Layout::PaperFan.sensors(IrModel::default());
        assert_eq!(s.len(), 15);
        assert!(s.len() <= crate::sim::MAX_SENSORS);
        for (i, spec) in s.iter().enumerate() {
            assert_eq!(spec.mount.validate(i), Ok(()), "{}", spec.name);
        }
        let mut names: Vec<&str> = s.iter().map(|x| x.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 15, "names must differ");
        // The front ones: from 75 degrees right to 75 left, on the front edge, each on the
        // side it looks to.
        for (spec, deg) in s[4..].iter().zip(FAN_ANGLES_DEG) {
            let m = spec.mount;
            assert!(
                (m.beam_angle_rad - (deg as f64).to_radians()).abs() < 1e-12,
                "{}",
                spec.name
            );
            assert_eq!(m.offset_m, 0.15);
            assert!(m.lateral_m * deg as f64 >= 0.0 && m.lateral_m.abs() <= 0.08);
        }
    }
}
