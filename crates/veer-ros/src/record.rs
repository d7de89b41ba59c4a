//! rosbag2-compatible MCAP: the node's topics as ROS 2 records them (profile `ros2`,
//! `ros2msg` schemas with their dependencies, CDR messages), so `ros2 bag play`, Foxglove
//! and the `mcap` tools read them. The file is written beside its target and moved into
//! place when the node stops: an interrupted node leaves no half-written bag.

use crate::msg::{ASSIST_STATE_MSG, Distro, cdr_bytes};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

const SEPARATOR: &str =
    "================================================================================\n";

const TIME: (&str, &str) = ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n");
const HEADER: (&str, &str) = (
    "std_msgs/Header",
    "builtin_interfaces/Time stamp\nstring frame_id\n",
);
const VECTOR3: (&str, &str) = ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n");
const POINT: (&str, &str) = ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n");
const QUATERNION: (&str, &str) = (
    "geometry_msgs/Quaternion",
    "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
);
const POSE: (&str, &str) = (
    "geometry_msgs/Pose",
    "Point position\nQuaternion orientation\n",
);
const TWIST: (&str, &str) = ("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n");
const POSE_COV: (&str, &str) = (
    "geometry_msgs/PoseWithCovariance",
    "Pose pose\nfloat64[36] covariance\n",
);
const TWIST_COV: (&str, &str) = (
    "geometry_msgs/TwistWithCovariance",
    "Twist twist\nfloat64[36] covariance\n",
);
const ACKERMANN: (&str, &str) = (
    "ackermann_msgs/AckermannDrive",
    "float32 steering_angle\nfloat32 steering_angle_velocity\nfloat32 speed\nfloat32 acceleration\nfloat32 jerk\n",
);
const KEY_VALUE: (&str, &str) = ("diagnostic_msgs/KeyValue", "string key\nstring value\n");
const DIAG_STATUS: (&str, &str) = (
    "diagnostic_msgs/DiagnosticStatus",
    "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\nstring hardware_id\nKeyValue[] values\n",
);

/// The `ros2msg` schema of a message type: its definition, then each type it uses.
pub fn schema((pkg, name): (&str, &str), distro: Distro) -> Option<String> {
    let range = if distro == Distro::Jazzy {
        "uint8 ULTRASOUND=0\nuint8 INFRARED=1\nstd_msgs/Header header\nuint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range\nfloat32 variance\n"
    } else {
        "uint8 ULTRASOUND=0\nuint8 INFRARED=1\nstd_msgs/Header header\nuint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range\n"
    };
    let (main, deps): (&str, Vec<(&str, &str)>) = match (pkg, name) {
        ("sensor_msgs", "Range") => (range, vec![HEADER, TIME]),
        ("nav_msgs", "Odometry") => (
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
            vec![
                HEADER, TIME, POSE_COV, POSE, POINT, QUATERNION, TWIST_COV, TWIST, VECTOR3,
            ],
        ),
        ("geometry_msgs", "Twist") => (TWIST.1, vec![VECTOR3]),
        ("ackermann_msgs", "AckermannDriveStamped") => (
            "std_msgs/Header header\nAckermannDrive drive\n",
            vec![HEADER, TIME, ACKERMANN],
        ),
        ("diagnostic_msgs", "DiagnosticArray") => (
            "std_msgs/Header header\nDiagnosticStatus[] status\n",
            vec![HEADER, TIME, DIAG_STATUS, KEY_VALUE],
        ),
        ("veer_msgs", "AssistState") => (ASSIST_STATE_MSG, vec![HEADER, TIME]),
        _ => return None,
    };
    let mut s = main.to_string();
    for (dep, text) in deps {
        s.push_str(SEPARATOR);
        s.push_str(&format!("MSG: {dep}\n"));
        s.push_str(text);
    }
    Some(s)
}

/// QoS offered, in rosbag2's YAML: reliable or best effort, volatile, keep last.
fn qos_yaml(best_effort: bool) -> String {
    let forever = "{sec: 9223372036, nsec: 854775807}";
    format!(
        "- history: 1\n  depth: {}\n  reliability: {}\n  durability: 2\n  deadline: {forever}\n  lifespan: {forever}\n  liveliness: 1\n  liveliness_lease_duration: {forever}\n  avoid_ros_namespace_conventions: false\n",
        if best_effort { 5 } else { 10 },
        if best_effort { 2 } else { 1 }
    )
}

/// A bag being written.
pub struct Recorder {
    writer: mcap::Writer<BufWriter<tempfile::NamedTempFile>>,
    target: PathBuf,
    distro: Distro,
    schemas: BTreeMap<String, u16>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
}

impl Recorder {
    /// Starts a bag that will be `path` when finished.
    ///
    /// # Errors
    /// The folder does not exist or cannot be written.
    pub fn create(path: &Path, distro: Distro) -> Result<Recorder, String> {
        let label = path.display().to_string();
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(format!(
                "--record {label}: folder `{}` does not exist",
                dir.display()
            ));
        }
        let tmp = tempfile::Builder::new()
            .prefix(".veer-bag-")
            .suffix(".part")
            .tempfile_in(&dir)
            .map_err(|e| format!("--record {label}: {e}"))?;
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library("veer")
            .compression(None);
        let writer = mcap::Writer::with_options(BufWriter::new(tmp), options)
            .map_err(|e| format!("--record {label}: {e}"))?;
        Ok(Recorder {
            writer,
            target: path.to_path_buf(),
            distro,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            sequence: 0,
        })
    }

    /// Records `msg` of type `ty` on `topic` at `t_s` (s since the epoch).
    ///
    /// # Errors
    /// A type veer has no schema for, or a write error.
    pub fn write<M: Serialize>(
        &mut self,
        topic: &str,
        ty: (&str, &str),
        t_s: f64,
        msg: &M,
    ) -> Result<(), String> {
        let label = self.target.display().to_string();
        let channel = match self.channels.get(topic) {
            Some(c) => *c,
            None => {
                let type_name = format!("{}/msg/{}", ty.0, ty.1);
                let schema_id = match self.schemas.get(&type_name) {
                    Some(s) => *s,
                    None => {
                        let text = schema(ty, self.distro).ok_or_else(|| {
                            format!("--record {label}: no schema for {type_name}")
                        })?;
                        let id = self
                            .writer
                            .add_schema(&type_name, "ros2msg", text.as_bytes())
                            .map_err(|e| format!("--record {label}: {e}"))?;
                        self.schemas.insert(type_name.clone(), id);
                        id
                    }
                };
                let best_effort = ty.0 == "sensor_msgs" || ty.0 == "nav_msgs";
                let metadata =
                    BTreeMap::from([("offered_qos_profiles".to_string(), qos_yaml(best_effort))]);
                let id = self
                    .writer
                    .add_channel(schema_id, topic, "cdr", &metadata)
                    .map_err(|e| format!("--record {label}: {e}"))?;
                self.channels.insert(topic.to_string(), id);
                id
            }
        };
        let data = cdr_bytes(msg)?;
        let ns = (t_s.max(0.0) * 1e9) as u64;
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: self.sequence,
                    log_time: ns,
                    publish_time: ns,
                },
                &data,
            )
            .map_err(|e| format!("--record {label}: {e}"))
    }

    /// Finishes the bag and moves it into place.
    ///
    /// # Errors
    /// A write or rename error.
    pub fn finish(mut self) -> Result<PathBuf, String> {
        let label = self.target.display().to_string();
        self.writer
            .finish()
            .map_err(|e| format!("--record {label}: {e}"))?;
        let buf = self.writer.into_inner();
        let tmp = buf
            .into_inner()
            .map_err(|e| format!("--record {label}: {}", e.error()))?;
        // A bag is an ordinary file (the temporary one is private to its owner).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644));
        }
        tmp.persist(&self.target)
            .map_err(|e| format!("--record {label}: {}", e.error))?;
        Ok(self.target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{Header, RangeJazzy, RangeMessage, from_cdr};

    #[test]
    fn a_bag_reads_back_with_its_schemas_and_messages() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.mcap");
        let mut r = Recorder::create(&path, Distro::Jazzy).unwrap();
        for i in 0..3 {
            let m = RangeJazzy::infrared(Header::at(10.0 + i as f64, "lf"), 0.05, 0.1, 0.8, 0.3);
            r.write("/range/lf", ("sensor_msgs", "Range"), 10.0 + i as f64, &m)
                .unwrap();
        }
        r.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let mut n = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert_eq!(m.channel.topic, "/range/lf");
            assert_eq!(m.channel.message_encoding, "cdr");
            let s = m.channel.schema.as_ref().unwrap();
            assert_eq!(s.name, "sensor_msgs/msg/Range");
            assert_eq!(s.encoding, "ros2msg");
            assert!(
                std::str::from_utf8(&s.data)
                    .unwrap()
                    .contains("MSG: std_msgs/Header")
            );
            let back: RangeJazzy = from_cdr(&m.data).unwrap();
            assert_eq!(back.header.stamp.sec, 10 + n);
            assert_eq!(m.log_time, (10 + n as u64) * 1_000_000_000);
            n += 1;
        }
        assert_eq!(n, 3);
        // Nothing else was left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn every_type_the_node_uses_has_a_schema() {
        use crate::node::types;
        for ty in [
            types::RANGE,
            types::ODOMETRY,
            types::TWIST,
            types::ACKERMANN,
            types::DIAGNOSTICS,
            types::STATE,
        ] {
            for d in [Distro::Humble, Distro::Jazzy] {
                assert!(schema(ty, d).is_some(), "{ty:?}");
            }
        }
        assert!(
            schema(types::RANGE, Distro::Jazzy)
                .unwrap()
                .contains("variance")
        );
        assert!(
            !schema(types::RANGE, Distro::Humble)
                .unwrap()
                .contains("variance")
        );
    }

    #[test]
    fn a_missing_folder_is_refused_by_the_flag() {
        let e = Recorder::create(Path::new("/nonexistent-veer/b.mcap"), Distro::Jazzy)
            .err()
            .unwrap();
        assert!(
            e.starts_with("--record /nonexistent-veer/b.mcap: folder"),
            "{e}"
        );
    }
}
