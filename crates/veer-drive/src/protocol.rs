//! The messages between the page and the binary, as JSON text frames over the WebSocket,
//! and the checks every incoming message passes before it reaches the session.
//!
//! Page to binary (one object per text frame, at most [`MAX_MESSAGE_BYTES`]):
//!
//! | message | meaning |
//! | --- | --- |
//! | `{"type":"input","steer":s,"throttle":t}` | stick position, both in `[-1, 1]`: `steer` positive to the left, `throttle` forward positive |
//! | `{"type":"assist","on":true}` | switch the assist on or off |
//! | `{"type":"mode","mode":"full"}` | `"full"` control, or the paper's `"on-off"` operator |
//! | `{"type":"restart"}` | back to the start; the drive so far is written out |
//!
//! Binary to page: `hello` (the connection's role), `world` (the course, once), `state`
//! (about 50 per second) and `rejected` (a message that failed the checks). Their fields are
//! the public fields of [`Hello`], [`WorldMsg`], [`StateMsg`] and [`Rejected`].
//!
//! This module does not know about sockets or threads; it only parses, checks and formats.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Largest message the page may send, bytes. Real messages are under 100 bytes.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// What the driver controls: all of it, or forward on/off only (the paper's worst case,
/// Experiments, case 2: no steering, steering and braking are the assist's alone).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Steering and force from the stick.
    #[default]
    Full,
    /// Forward force on while the throttle is at least half forward, otherwise off; no
    /// steering.
    OnOff,
}

impl Mode {
    /// The name used in messages and recordings: `full` or `on-off`.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Full => "full",
            Mode::OnOff => "on-off",
        }
    }
}

/// A message from the page.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ClientMsg {
    /// The stick: both axes in `[-1, 1]`.
    Input {
        /// Steering axis, positive to the left.
        steer: f64,
        /// Throttle axis, forward positive.
        throttle: f64,
    },
    /// Switch the assist.
    Assist {
        /// On or off.
        on: bool,
    },
    /// Choose full control or on/off.
    Mode {
        /// The mode.
        mode: Mode,
    },
    /// Back to the start.
    Restart {},
}

/// Why a message was not accepted.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// Longer than [`MAX_MESSAGE_BYTES`].
    TooLarge {
        /// Its length, bytes.
        bytes: usize,
    },
    /// A binary frame (only text frames are spoken).
    Binary,
    /// Not JSON, an unknown type, a missing, extra or mistyped field.
    Malformed(String),
    /// A number outside its range.
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value sent.
        value: f64,
    },
    /// Control from a view-only connection.
    ViewOnly,
    /// The simulation has more messages waiting than it takes.
    Busy,
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::TooLarge { bytes } => write!(
                f,
                "message of {bytes} bytes is over the {MAX_MESSAGE_BYTES}-byte limit"
            ),
            Rejection::Binary => f.write_str("binary frames are not accepted; send JSON text"),
            Rejection::Malformed(e) => write!(f, "malformed message: {e}"),
            Rejection::OutOfRange { field, value } => {
                write!(f, "`{field}` = {value} is outside [-1, 1]")
            }
            Rejection::ViewOnly => {
                f.write_str("this connection is view-only: another page is driving")
            }
            Rejection::Busy => f.write_str("too many messages waiting; this one was dropped"),
        }
    }
}

impl std::error::Error for Rejection {}

/// Parses and checks one text frame from the page.
///
/// # Errors
/// A [`Rejection`] saying what is wrong; the caller logs it, tells the page and goes on.
///
/// # Example
/// ```
/// use veer_drive::protocol::{parse_client, ClientMsg};
/// let m = parse_client(r#"{"type":"input","steer":0.5,"throttle":1}"#).unwrap();
/// assert_eq!(m, ClientMsg::Input { steer: 0.5, throttle: 1.0 });
/// assert!(parse_client(r#"{"type":"input","steer":2,"throttle":0}"#).is_err());
/// ```
pub fn parse_client(text: &str) -> Result<ClientMsg, Rejection> {
    if text.len() > MAX_MESSAGE_BYTES {
        return Err(Rejection::TooLarge { bytes: text.len() });
    }
    let msg: ClientMsg = serde_json::from_str(text).map_err(|e| {
        let mut s = e.to_string();
        // serde_json quotes the input in some errors; keep the log line short.
        s.truncate(160);
        Rejection::Malformed(s)
    })?;
    if let ClientMsg::Input { steer, throttle } = msg {
        for (field, value) in [("steer", steer), ("throttle", throttle)] {
            // JSON has no NaN or infinity (serde_json rejects 1e999 too); kept as a guard.
            if !(value.is_finite() && (-1.0..=1.0).contains(&value)) {
                return Err(Rejection::OutOfRange { field, value });
            }
        }
    }
    Ok(msg)
}

/// Whether this connection drives or only watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// Its input drives the robot.
    Driver,
    /// It receives the state; its control messages are rejected.
    Viewer,
}

/// First message on every connection.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Hello {
    /// Always `"hello"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// The connection's role.
    pub role: Role,
    /// One line for the person, e.g. why the connection is view-only.
    pub message: String,
}

impl Hello {
    /// A hello for `role`.
    pub fn new(role: Role) -> Hello {
        let message = match role {
            Role::Driver => "you are driving".to_string(),
            Role::Viewer => {
                "another page is driving: this one is view-only (close the other to drive)"
                    .to_string()
            }
        };
        Hello {
            kind: "hello".into(),
            role,
            message,
        }
    }
}

/// A message that failed the checks.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Rejected {
    /// Always `"rejected"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Why.
    pub reason: String,
}

impl Rejected {
    /// The message for `r`.
    pub fn new(r: &Rejection) -> Rejected {
        Rejected {
            kind: "rejected".into(),
            reason: r.to_string(),
        }
    }
}

/// An obstacle for drawing, world frame, metres and radians.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ShapeMsg {
    /// A wall segment.
    Segment {
        /// One end `[x, y]`.
        a: [f64; 2],
        /// The other end.
        b: [f64; 2],
    },
    /// An open chain of wall segments.
    Polyline {
        /// Vertices.
        points: Vec<[f64; 2]>,
    },
    /// A solid polygon (closing edge implicit).
    Polygon {
        /// Vertices.
        points: Vec<[f64; 2]>,
    },
    /// A solid box.
    Rect {
        /// Centre.
        centre: [f64; 2],
        /// Half length and half width along the box's axes.
        half_extents: [f64; 2],
        /// Rotation, counter-clockwise from world `+x`.
        angle_rad: f64,
    },
    /// A solid disc.
    Circle {
        /// Centre.
        centre: [f64; 2],
        /// Radius.
        radius_m: f64,
    },
}

/// One range sensor: its name and the assist's own mount type, flattened (`side`,
/// `offset_m` ahead of the centre of gravity, `lateral_m` left of the centre line,
/// `beam_angle_rad` counter-clockwise from forward, `range_min_m`, `range_max_m`; body frame,
/// `x` forward, `y` left).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorMsg {
    /// Name (`lf`, `lr`, `rf`, `rr` by default).
    pub name: String,
    /// Where it sits, where it looks and what it resolves.
    #[serde(flatten)]
    pub mount: veer_assist::SensorMount,
}

/// The course and the robot, sent once per connection.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorldMsg {
    /// Always `"world"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// The scenario's name.
    pub name: String,
    /// Obstacles.
    pub shapes: Vec<ShapeMsg>,
    /// Goal region `[min_x, min_y, max_x, max_y]`, m, if any.
    pub goal_m: Option<[f64; 4]>,
    /// Centre line of the course, m (may be empty).
    pub path_m: Vec<[f64; 2]>,
    /// Start pose `[x_m, y_m, heading_rad]`.
    pub start: [f64; 3],
    /// Footprint length, m.
    pub footprint_length_m: f64,
    /// Footprint width, m.
    pub footprint_width_m: f64,
    /// Footprint centre ahead of the centre of gravity, m.
    pub footprint_offset_m: f64,
    /// Sensors, in reading order.
    pub sensors: Vec<SensorMsg>,
    /// Steering at full stick, rad.
    pub steer_max_rad: f64,
    /// Force at full stick, N.
    pub force_max_n: f64,
    /// Operator watchdog, s.
    pub watchdog_timeout_s: f64,
}

/// The state, about 50 times a second.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StateMsg {
    /// Always `"state"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Drive number, from 1; changes on restart (the page clears its trail).
    pub drive: u32,
    /// Simulation time since the start of the drive, s.
    pub t_s: f64,
    /// Centre of gravity, m.
    pub x_m: f64,
    /// Centre of gravity, m.
    pub y_m: f64,
    /// Heading, rad.
    pub heading_rad: f64,
    /// Forward speed, m/s.
    pub ux_mps: f64,
    /// Front wheel angle after the servo, rad.
    pub wheel_rad: f64,
    /// The stick as last received: `[steer, throttle]`.
    pub input: [f64; 2],
    /// The operator's command after the mode and the watchdog, rad.
    pub op_steer_rad: f64,
    /// The operator's force, N.
    pub op_force_n: f64,
    /// Steering applied to the robot, rad.
    pub steer_rad: f64,
    /// Force applied to the robot, N.
    pub force_n: f64,
    /// Assist on, in the step this state follows (a switch shows from the next step on).
    pub assist: bool,
    /// Mode, in the step this state follows.
    pub mode: Mode,
    /// The assist's steering correction, rad (0 when off).
    pub correction_rad: f64,
    /// The assist's braking, N (0 when off).
    pub brake_n: f64,
    /// Active limits and guards, by name (`steer-limit`, `watchdog`, ...).
    pub active: Vec<String>,
    /// The operator's input is older than the watchdog allows.
    pub stale: bool,
    /// Each sensor's reading: a distance in m, `null` for no return, `-1` for a fault.
    pub readings: Vec<Option<f64>>,
    /// Touching the world now.
    pub touching: bool,
    /// Contacts so far in this drive (each new touch counts once).
    pub collisions: u32,
    /// Timer from the first command of the drive to the goal (or to now), s.
    pub timer_s: f64,
    /// Time the goal was reached on the timer, s.
    pub goal_s: Option<f64>,
    /// The drive is over (goal reached).
    pub done: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_message_parses() {
        assert_eq!(
            parse_client(r#"{"type":"input","steer":-1,"throttle":0.25}"#),
            Ok(ClientMsg::Input {
                steer: -1.0,
                throttle: 0.25
            })
        );
        assert_eq!(
            parse_client(r#"{"type":"assist","on":false}"#),
            Ok(ClientMsg::Assist { on: false })
        );
        assert_eq!(
            parse_client(r#"{"type":"mode","mode":"on-off"}"#),
            Ok(ClientMsg::Mode { mode: Mode::OnOff })
        );
        assert_eq!(
            parse_client(r#" {"type":"restart"} "#),
            Ok(ClientMsg::Restart {})
        );
    }

    #[test]
    fn junk_is_rejected() {
        let malformed = [
            "",
            "null",
            "[]",
            "{",
            "not json",
            r#"{"type":"fly"}"#,
            r#"{"steer":0,"throttle":0}"#,
            r#"{"type":"input","steer":0}"#,
            r#"{"type":"input","steer":"0","throttle":0}"#,
            r#"{"type":"input","steer":0,"throttle":0,"extra":1}"#,
            r#"{"type":"assist","on":1}"#,
            r#"{"type":"mode","mode":"turbo"}"#,
            r#"{"type":"restart","now":true}"#,
            r#"{"type":"input","steer":NaN,"throttle":0}"#,
            r#"{"type":"input","steer":1e999,"throttle":0}"#,
        ];
        for m in malformed {
            assert!(
                matches!(parse_client(m), Err(Rejection::Malformed(_))),
                "{m:?} gave {:?}",
                parse_client(m)
            );
        }
        for (m, field) in [
            (r#"{"type":"input","steer":1.5,"throttle":0}"#, "steer"),
            (
                r#"{"type":"input","steer":0,"throttle":-1.0001}"#,
                "throttle",
            ),
        ] {
            match parse_client(m) {
                Err(Rejection::OutOfRange { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{m}: {other:?}"),
            }
        }
        let big = format!(
            r#"{{"type":"restart","pad":"{}"}}"#,
            "x".repeat(MAX_MESSAGE_BYTES)
        );
        assert!(matches!(
            parse_client(&big),
            Err(Rejection::TooLarge { .. })
        ));
    }

    #[test]
    fn server_messages_have_their_type() {
        let h = serde_json::to_string(&Hello::new(Role::Viewer)).unwrap();
        assert!(h.contains(r#""type":"hello""#) && h.contains(r#""role":"viewer""#));
        let r = serde_json::to_string(&Rejected::new(&Rejection::Binary)).unwrap();
        assert!(r.contains(r#""type":"rejected""#));
        let s = serde_json::to_string(&ShapeMsg::Circle {
            centre: [1.0, 2.0],
            radius_m: 0.5,
        })
        .unwrap();
        assert_eq!(s, r#"{"kind":"circle","centre":[1.0,2.0],"radius_m":0.5}"#);
    }
}
