//! The ROS 2 messages veer exchanges, as plain serde structs in `.msg` field order.
//!
//! ROS 2 sends a message as CDR (XCDR1, little-endian here): the fields in declaration
//! order, each aligned to its own size from the start of the payload, strings as a `u32`
//! length that counts the trailing NUL, sequences as a `u32` count, fixed arrays with no
//! count. Serde's derive gives that order; [`cdr_bytes`] prepends the 4-byte encapsulation
//! header that rosbag2 stores with each message. The byte layouts are pinned by the tests
//! at the bottom against hand-computed bytes.
//!
//! Only `sensor_msgs/Range` differs between the distributions veer supports: Jazzy added a
//! `float32 variance` after `range` ([`Distro`]).

use ros2_client::Message;
use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The ROS 2 distribution whose message layouts to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distro {
    /// Humble Hawksbill (2022): `sensor_msgs/Range` without `variance`.
    Humble,
    /// Jazzy Jalisco (2024): `sensor_msgs/Range` with `variance`.
    Jazzy,
}

impl Distro {
    /// Parses `humble` or `jazzy`.
    ///
    /// # Errors
    /// The name is neither.
    pub fn parse(name: &str) -> Result<Distro, String> {
        match name {
            "humble" => Ok(Distro::Humble),
            "jazzy" => Ok(Distro::Jazzy),
            other => Err(format!(
                "unknown distribution `{other}`; known: humble, jazzy"
            )),
        }
    }
    /// The distribution's name.
    pub fn name(self) -> &'static str {
        match self {
            Distro::Humble => "humble",
            Distro::Jazzy => "jazzy",
        }
    }
}

/// `builtin_interfaces/Time`: seconds and nanoseconds since the epoch of the clock.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second, `< 1e9`.
    pub nanosec: u32,
}

impl Time {
    /// The time `t_s` seconds after the epoch (negative and non-finite values give 0,
    /// values past 2038 saturate).
    pub fn from_s(t_s: f64) -> Time {
        if !(t_s.is_finite() && t_s > 0.0) {
            return Time::default();
        }
        let t = t_s.min(i32::MAX as f64);
        let sec = t.floor();
        let nanosec = (((t - sec) * 1e9).round() as u32).min(999_999_999);
        Time {
            sec: sec as i32,
            nanosec,
        }
    }
    /// Seconds since the epoch.
    pub fn as_s(self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// `std_msgs/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame the data is in.
    pub frame_id: String,
}

impl Header {
    /// A header at `t_s` in `frame`.
    pub fn at(t_s: f64, frame: &str) -> Header {
        Header {
            stamp: Time::from_s(t_s),
            frame_id: frame.to_string(),
        }
    }
}

/// `sensor_msgs/Range` as a distribution lays it out.
pub trait RangeMessage: Message + Clone + Send + 'static {
    /// The distribution with this layout.
    const DISTRO: Distro;
    /// A reading of an infrared sensor.
    fn infrared(header: Header, fov_rad: f32, min_m: f32, max_m: f32, range_m: f32) -> Self;
    /// The header.
    fn header(&self) -> &Header;
    /// `(min_range, max_range, range)`, m.
    fn ranges(&self) -> (f32, f32, f32);
}

/// `sensor_msgs/Range.radiation_type` of an infrared sensor.
pub const INFRARED: u8 = 1;

/// `sensor_msgs/Range` of Humble.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RangeHumble {
    /// Stamp of the reading, frame of the sensor.
    pub header: Header,
    /// 0 ultrasound, 1 infrared.
    pub radiation_type: u8,
    /// Beam width, rad.
    pub field_of_view: f32,
    /// Shortest distance the sensor measures, m.
    pub min_range: f32,
    /// Longest, m.
    pub max_range: f32,
    /// The distance, m; `+inf` nothing within range, `-inf` nearer than `min_range`
    /// (REP 117).
    pub range: f32,
}

/// `sensor_msgs/Range` of Jazzy: Humble's and a `variance`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RangeJazzy {
    /// Stamp of the reading, frame of the sensor.
    pub header: Header,
    /// 0 ultrasound, 1 infrared.
    pub radiation_type: u8,
    /// Beam width, rad.
    pub field_of_view: f32,
    /// Shortest distance the sensor measures, m.
    pub min_range: f32,
    /// Longest, m.
    pub max_range: f32,
    /// The distance, m (as [`RangeHumble::range`]).
    pub range: f32,
    /// Variance of `range`, m^2; 0 unknown.
    pub variance: f32,
}

impl Message for RangeHumble {}
impl Message for RangeJazzy {}

impl RangeMessage for RangeHumble {
    const DISTRO: Distro = Distro::Humble;
    fn infrared(header: Header, fov_rad: f32, min_m: f32, max_m: f32, range_m: f32) -> Self {
        RangeHumble {
            header,
            radiation_type: INFRARED,
            field_of_view: fov_rad,
            min_range: min_m,
            max_range: max_m,
            range: range_m,
        }
    }
    fn header(&self) -> &Header {
        &self.header
    }
    fn ranges(&self) -> (f32, f32, f32) {
        (self.min_range, self.max_range, self.range)
    }
}

impl RangeMessage for RangeJazzy {
    const DISTRO: Distro = Distro::Jazzy;
    fn infrared(header: Header, fov_rad: f32, min_m: f32, max_m: f32, range_m: f32) -> Self {
        RangeJazzy {
            header,
            radiation_type: INFRARED,
            field_of_view: fov_rad,
            min_range: min_m,
            max_range: max_m,
            range: range_m,
            variance: 0.0,
        }
    }
    fn header(&self) -> &Header {
        &self.header
    }
    fn ranges(&self) -> (f32, f32, f32) {
        (self.min_range, self.max_range, self.range)
    }
}

/// `geometry_msgs/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// A rotation by `yaw_rad` about z.
    pub fn yaw(yaw_rad: f64) -> Quaternion {
        let (s, c) = (0.5 * yaw_rad).sin_cos();
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion::yaw(0.0)
    }
}

/// `geometry_msgs/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/Twist`: velocities in the body frame (x forward, y left, z up).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// m/s; `linear.x` is the forward speed.
    pub linear: Vector3,
    /// rad/s; `angular.z` is the yaw rate, positive to the left.
    pub angular: Vector3,
}

impl Message for Twist {}

/// A row-major 6x6 covariance (`float64[36]`: no length on the wire).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Covariance([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Cov;
        impl<'de> Visitor<'de> for Cov {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut c = [0.0; 36];
                for (i, v) in c.iter_mut().enumerate() {
                    *v = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(c))
            }
        }
        d.deserialize_tuple(36, Cov)
    }
}

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `nav_msgs/Odometry`: the pose in `header.frame_id`, the twist in `child_frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame (`odom`).
    pub header: Header,
    /// The twist's frame (`base_link`).
    pub child_frame_id: String,
    /// Pose.
    pub pose: PoseWithCovariance,
    /// Body velocities: `twist.twist.linear.x` is the forward speed veer brakes against.
    pub twist: TwistWithCovariance,
}

impl Message for Odometry {}

/// `ackermann_msgs/AckermannDrive`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AckermannDrive {
    /// Front wheel angle, rad, positive to the left.
    pub steering_angle: f32,
    /// Steering rate, rad/s (0: as fast as possible).
    pub steering_angle_velocity: f32,
    /// Forward speed set-point, m/s.
    pub speed: f32,
    /// Acceleration, m/s^2 (0: as the base likes).
    pub acceleration: f32,
    /// Jerk, m/s^3.
    pub jerk: f32,
}

/// `ackermann_msgs/AckermannDriveStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AckermannDriveStamped {
    /// Stamp of the command.
    pub header: Header,
    /// The command.
    pub drive: AckermannDrive,
}

impl Message for AckermannDriveStamped {}

/// `diagnostic_msgs/KeyValue`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    /// Name.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus` levels.
pub mod level {
    /// Everything works.
    pub const OK: u8 = 0;
    /// Working, but look.
    pub const WARN: u8 = 1;
    /// Not working.
    pub const ERROR: u8 = 2;
    /// No recent data.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/DiagnosticStatus`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of [`level`].
    pub level: u8,
    /// What is reported on (`veer: sensor lf`).
    pub name: String,
    /// Its state in words.
    pub message: String,
    /// The hardware.
    pub hardware_id: String,
    /// Details.
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/DiagnosticArray`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// One status per thing reported on.
    pub status: Vec<DiagnosticStatus>,
}

impl Message for DiagnosticArray {}

/// `std_srvs/SetBool` request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetBoolRequest {
    /// The new value.
    pub data: bool,
}

/// `std_srvs/SetBool` response.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetBoolResponse {
    /// Whether it was done.
    pub success: bool,
    /// Why not, or what was done.
    pub message: String,
}

impl Message for SetBoolRequest {}
impl Message for SetBoolResponse {}

/// `veer_msgs/AssistState`: what the assist did in one control cycle (definition:
/// [`ASSIST_STATE_MSG`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AssistState {
    /// Stamp of the cycle.
    pub header: Header,
    /// Whether the assist is switched on (`~/toggle`, parameter `enabled`).
    pub enabled: bool,
    /// `veer_assist::Active` bits.
    pub active: u16,
    /// The names of the set bits.
    pub active_names: Vec<String>,
    /// The operator's steering, rad, positive left.
    pub operator_steer_rad: f64,
    /// The operator's speed, m/s.
    pub operator_speed_mps: f64,
    /// The command sent: steering, rad.
    pub steer_rad: f64,
    /// The command sent: speed, m/s.
    pub speed_mps: f64,
    /// The steering correction, rad.
    pub correction_rad: f64,
    /// The braking force, N, `>= 0`.
    pub brake_n: f64,
    /// Per sensor, in parameter order: the sensor's name.
    pub sensor_names: Vec<String>,
    /// The distance the law used, m (NaN: none).
    pub range_m: Vec<f64>,
    /// The steering contribution, rad.
    pub steer_correction_rad: Vec<f64>,
    /// The braking contribution, N.
    pub brake_force_n: Vec<f64>,
    /// How the reading was classified (`measured`, `no-return`, `fault: stale`, ...).
    pub sensor_status: Vec<String>,
}

impl Message for AssistState {}

/// The `.msg` definition of [`AssistState`] (shipped as `docs/veer_msgs/AssistState.msg`).
pub const ASSIST_STATE_MSG: &str = "std_msgs/Header header
bool enabled
uint16 active
string[] active_names
float64 operator_steer_rad
float64 operator_speed_mps
float64 steer_rad
float64 speed_mps
float64 correction_rad
float64 brake_n
string[] sensor_names
float64[] range_m
float64[] steer_correction_rad
float64[] brake_force_n
string[] sensor_status
";

/// `msg` serialised as rosbag2 stores it: the CDR little-endian encapsulation header
/// (`00 01 00 00`) and the payload.
///
/// # Errors
/// The serialiser's, which for these types means none in practice.
pub fn cdr_bytes<M: Serialize>(msg: &M) -> Result<Vec<u8>, String> {
    let mut out = vec![0, 1, 0, 0];
    let body =
        cdr_encoding::to_vec::<M, byteorder::LittleEndian>(msg).map_err(|e| e.to_string())?;
    out.extend_from_slice(&body);
    Ok(out)
}

/// Decodes what [`cdr_bytes`] (or any ROS 2 writer) made: little- or big-endian CDR.
///
/// # Errors
/// A short or malformed payload, or an encapsulation other than plain CDR.
pub fn from_cdr<M: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<M, String> {
    if bytes.len() < 4 {
        return Err(format!(
            "{} bytes: shorter than the CDR header",
            bytes.len()
        ));
    }
    let body = &bytes[4..];
    let r = match (bytes[0], bytes[1]) {
        (0, 1) => cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body),
        (0, 0) => cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body),
        (a, b) => return Err(format!("encapsulation {a:02x} {b:02x} is not plain CDR")),
    };
    r.map(|(m, _)| m).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Little-endian helpers to write the expected bytes by hand.
    fn u32le(v: u32) -> [u8; 4] {
        v.to_le_bytes()
    }
    fn f32le(v: f32) -> [u8; 4] {
        v.to_le_bytes()
    }
    fn f64le(v: f64) -> [u8; 8] {
        v.to_le_bytes()
    }
    /// A CDR string: length with the NUL, bytes, NUL.
    fn string(s: &str) -> Vec<u8> {
        let mut v = u32le(s.len() as u32 + 1).to_vec();
        v.extend_from_slice(s.as_bytes());
        v.push(0);
        v
    }
    /// Pads `v` (payload offset = its length) to `align`.
    fn pad(v: &mut Vec<u8>, align: usize) {
        while !v.len().is_multiple_of(align) {
            v.push(0);
        }
    }
    fn header(v: &mut Vec<u8>, sec: i32, nanosec: u32, frame: &str) {
        v.extend_from_slice(&sec.to_le_bytes());
        v.extend_from_slice(&u32le(nanosec));
        v.extend_from_slice(&string(frame));
    }
    fn body<M: Serialize>(m: &M) -> Vec<u8> {
        let b = cdr_bytes(m).unwrap();
        assert_eq!(&b[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
        b[4..].to_vec()
    }

    fn stamp() -> Header {
        Header {
            stamp: Time {
                sec: 7,
                nanosec: 500_000_000,
            },
            frame_id: "lf".into(),
        }
    }

    #[test]
    fn range_layouts_of_humble_and_jazzy() {
        let h = RangeHumble::infrared(stamp(), 0.05, 0.1, 0.8, 0.25);
        let mut want = Vec::new();
        header(&mut want, 7, 500_000_000, "lf"); // 8 + 4 + 3 = 15 bytes
        want.push(INFRARED); // offset 15: u8 needs no padding
        for f in [0.05f32, 0.1, 0.8, 0.25] {
            pad(&mut want, 4);
            want.extend_from_slice(&f32le(f));
        }
        assert_eq!(want.len(), 32);
        assert_eq!(body(&h), want);
        let j = RangeJazzy::infrared(stamp(), 0.05, 0.1, 0.8, 0.25);
        want.extend_from_slice(&f32le(0.0));
        assert_eq!(body(&j), want);
        assert_eq!(from_cdr::<RangeJazzy>(&cdr_bytes(&j).unwrap()).unwrap(), j);
        // A Humble reader cannot be fed Jazzy bytes unnoticed the other way round.
        assert!(from_cdr::<RangeJazzy>(&cdr_bytes(&h).unwrap()).is_err());
    }

    #[test]
    fn odometry_layout_has_fixed_covariances() {
        let mut o = Odometry {
            header: stamp(),
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        o.pose.pose.position.x = 1.5;
        o.pose.covariance.0[35] = 0.25;
        o.twist.twist.linear.x = 0.4;
        o.twist.twist.angular.z = -0.1;
        let mut want = Vec::new();
        header(&mut want, 7, 500_000_000, "lf");
        pad(&mut want, 4);
        want.extend_from_slice(&string("base_link"));
        pad(&mut want, 8);
        let mut f64s = vec![1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        f64s.extend_from_slice(&o.pose.covariance.0);
        f64s.extend_from_slice(&[0.4, 0.0, 0.0, 0.0, 0.0, -0.1]);
        f64s.extend_from_slice(&[0.0; 36]);
        for f in f64s {
            want.extend_from_slice(&f64le(f));
        }
        assert_eq!(body(&o), want);
        // 15 + 1 pad + 14 ("base_link") = 30, padded to 32, then 85 float64.
        assert_eq!(want.len(), 32 + 85 * 8);
        assert_eq!(from_cdr::<Odometry>(&cdr_bytes(&o).unwrap()).unwrap(), o);
    }

    #[test]
    fn twist_and_ackermann_layouts() {
        let t = Twist {
            linear: Vector3 {
                x: 0.3,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: 0.2,
                ..Vector3::default()
            },
        };
        let want: Vec<u8> = [0.3, 0.0, 0.0, 0.0, 0.0, 0.2]
            .iter()
            .flat_map(|f| f64le(*f))
            .collect();
        assert_eq!(body(&t), want);

        let a = AckermannDriveStamped {
            header: stamp(),
            drive: AckermannDrive {
                steering_angle: 0.1,
                speed: 0.5,
                ..AckermannDrive::default()
            },
        };
        let mut want = Vec::new();
        header(&mut want, 7, 500_000_000, "lf");
        pad(&mut want, 4);
        for f in [0.1f32, 0.0, 0.5, 0.0, 0.0] {
            want.extend_from_slice(&f32le(f));
        }
        assert_eq!(body(&a), want);
        assert_eq!(
            from_cdr::<AckermannDriveStamped>(&cdr_bytes(&a).unwrap()).unwrap(),
            a
        );
    }

    #[test]
    fn diagnostics_and_set_bool_layouts() {
        let d = DiagnosticArray {
            header: stamp(),
            status: vec![DiagnosticStatus {
                level: level::WARN,
                name: "veer".into(),
                message: "active".into(),
                hardware_id: String::new(),
                values: vec![KeyValue {
                    key: "k".into(),
                    value: "v".into(),
                }],
            }],
        };
        let mut want = Vec::new();
        header(&mut want, 7, 500_000_000, "lf");
        pad(&mut want, 4);
        want.extend_from_slice(&u32le(1)); // one status
        want.push(level::WARN);
        for s in ["veer", "active", ""] {
            pad(&mut want, 4);
            want.extend_from_slice(&string(s));
        }
        pad(&mut want, 4);
        want.extend_from_slice(&u32le(1)); // one key-value
        want.extend_from_slice(&string("k"));
        pad(&mut want, 4);
        want.extend_from_slice(&string("v"));
        assert_eq!(body(&d), want);

        assert_eq!(body(&SetBoolRequest { data: true }), vec![1]);
        let r = SetBoolResponse {
            success: false,
            message: "no".into(),
        };
        let mut want = vec![0, 0, 0, 0];
        want.extend_from_slice(&string("no"));
        assert_eq!(body(&r), want);
    }

    #[test]
    fn assist_state_round_trips_and_matches_its_definition() {
        let s = AssistState {
            header: stamp(),
            enabled: true,
            active: 0x0208,
            active_names: vec!["brake-limit".into(), "range-held".into()],
            range_m: vec![0.2, f64::NAN],
            sensor_names: vec!["lf".into(), "rf".into()],
            ..AssistState::default()
        };
        let back: AssistState = from_cdr(&cdr_bytes(&s).unwrap()).unwrap();
        assert_eq!(back.active, 0x0208);
        assert_eq!(back.active_names, s.active_names);
        assert!(back.range_m[1].is_nan());
        // One line of the definition per field, in order.
        let fields: Vec<&str> = ASSIST_STATE_MSG
            .lines()
            .map(|l| l.split_whitespace().nth(1).unwrap())
            .collect();
        let json = serde_json::to_value(AssistState::default()).unwrap();
        let names: Vec<&String> = json.as_object().unwrap().keys().collect();
        assert_eq!(fields.len(), names.len());
        assert_eq!(fields[0], "header");
        assert_eq!(
            include_str!("../../../docs/veer_msgs/AssistState.msg"),
            ASSIST_STATE_MSG,
            "the shipped definition"
        );
        assert_eq!(fields.last(), Some(&"sensor_status"));
    }

    #[test]
    fn time_converts_both_ways() {
        let t = Time::from_s(12.25);
        assert_eq!(
            t,
            Time {
                sec: 12,
                nanosec: 250_000_000
            }
        );
        assert_eq!(t.as_s(), 12.25);
        assert_eq!(Time::from_s(f64::NAN), Time::default());
        assert_eq!(Time::from_s(-3.0), Time::default());
        assert_eq!(Time::from_s(1e12).sec, i32::MAX);
    }
}
