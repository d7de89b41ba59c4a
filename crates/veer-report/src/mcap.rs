//! A run as an MCAP log that Foxglove opens and shows without setup (docs/mcap.md).
//!
//! Messages are JSON (`message_encoding = "json"`) with JSON schemas (`jsonschema`). The
//! 3D topics use Foxglove's well-known schema names, by which Foxglove recognises them:
//!
//! | topic | schema | what | when |
//! | --- | --- | --- | --- |
//! | `/tf` | `foxglove.FrameTransform` | `world` -> `base_link`: the robot's pose | every row |
//! | `/scene` | `foxglove.SceneUpdate` | the world (walls, boxes, discs, polygons, goal, course line) in `world`; the footprint and sensor mounts in `base_link` | once, at log time 0 |
//! | `/veer/beams` | `foxglove.SceneUpdate` | each IR beam from its mount along its direction to the reading (or, with no return, to the maximum range, grey), in `base_link` | every row |
//! | `/veer/command` | `veer.Command` | the operator's command and the assisted one, speed | every row |
//! | `/veer/sensors` | `veer.Sensors` | per sensor: range, steering and braking contribution, status | every row |
//! | `/veer/flags` | `veer.Flags` | the assist's explanation flags | every row |
//!
//! Frames: `world` is the scenario's world frame (`x`, `y` in metres, `z` up);
//! `base_link` is the body frame at the robot's centre of gravity, `x` forward, `y` left,
//! as the trajectory's `x_m`, `y_m`, `heading_rad` give it (the sensor mounts' offsets are
//! from the centre of gravity too). Log time is simulation time in nanoseconds from the
//! run's start at 0 (so a clock shows 1970-01-01 plus the run time); every message's
//! `timestamp` is its log time. Units are in the field names (`steer_rad`, `force_n`,
//! `range_m`, `speed_mps`); a missing value (no return, or no command in the last row) is
//! left out of its message: Foxglove's JSON-schema reader takes one type per field, so a
//! schema cannot say "number or null", and an absent value is a gap in a plot.
//!
//! The file is written as the run goes ([`RunLog`]), in zstd-compressed chunks (level 1,
//! on the calling thread): JSON compresses about sixteenfold: the 18 s run of `course-fig4`
//! is 0.6 MB rather than 10 MB (DESIGN.md, "Output").

use mcap::McapError;
use mcap::records::{MessageHeader, Metadata};
use mcap::write::{WriteOptions, Writer};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{self, Seek, Write};
use veer_assist::{Active, AssistOutput};
use veer_sim::geometry::{Shape, Vec2};
use veer_sim::scenario::Scenario;
use veer_sim::sim::{MAX_SENSORS, Setup};

/// The robot's pose in the world, `foxglove.FrameTransform`.
pub const TOPIC_TF: &str = "/tf";
/// The static scene, `foxglove.SceneUpdate`.
pub const TOPIC_SCENE: &str = "/scene";
/// The IR beams and their readings, `foxglove.SceneUpdate`.
pub const TOPIC_BEAMS: &str = "/veer/beams";
/// Operator and assisted commands, `veer.Command`.
pub const TOPIC_COMMAND: &str = "/veer/command";
/// Per-sensor ranges and contributions, `veer.Sensors`.
pub const TOPIC_SENSORS: &str = "/veer/sensors";
/// The assist's explanation flags, `veer.Flags`.
pub const TOPIC_FLAGS: &str = "/veer/flags";
/// The fixed frame.
pub const WORLD_FRAME: &str = "world";
/// The body frame, at the centre of gravity.
pub const BODY_FRAME: &str = "base_link";

/// Height of the boxes and discs of the world in the 3D view, m (the simulation is 2D).
const OBSTACLE_HEIGHT_M: f64 = 0.10;
/// Height of the robot's box in the 3D view, m.
const BODY_HEIGHT_M: f64 = 0.05;
/// Height of the IR beams above the floor, m (just above the body, so they show from above).
const BEAM_Z_M: f64 = 0.06;
/// Wall line thickness, m.
const WALL_THICKNESS_M: f64 = 0.02;

/// What the log needs to know about the run besides its rows: the world and the robot.
#[derive(Clone, Copy, Debug)]
pub struct RunInfo<'a> {
    /// Scenario name.
    pub name: &'a str,
    /// The simulator's setup: robot (footprint, sensors), goal, start.
    pub setup: &'a Setup,
    /// The world as shapes, world frame, m.
    pub shapes: &'a [Shape],
    /// The course's centre line, world frame, m (may be empty).
    pub path_m: &'a [[f64; 2]],
}

impl<'a> RunInfo<'a> {
    /// The run of `scenario`.
    pub fn of(scenario: &'a Scenario) -> RunInfo<'a> {
        RunInfo {
            name: &scenario.name,
            setup: &scenario.setup,
            shapes: &scenario.shapes,
            path_m: &scenario.path_m,
        }
    }
}

/// Where each value of a trajectory row is (`veer_sim::episode::columns`).
#[derive(Clone, Debug)]
struct Columns {
    width: usize,
    t: usize,
    x: usize,
    y: usize,
    heading: usize,
    ux: usize,
    uy: usize,
    yaw_rate: usize,
    op_steer: usize,
    op_force: usize,
    steer: usize,
    force: usize,
    wheel: usize,
    contact: usize,
    /// Per sensor: range, steering contribution, braking contribution.
    sensors: Vec<[usize; 3]>,
}

impl Columns {
    fn find(columns: &[String], sensor_names: &[String]) -> io::Result<Columns> {
        let at = |name: &str| {
            columns.iter().position(|c| c == name).ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("the trajectory has no column `{name}`"),
                )
            })
        };
        let sensors = sensor_names
            .iter()
            .map(|n| {
                Ok([
                    at(&format!("range_{n}_m"))?,
                    at(&format!("steer_{n}_rad"))?,
                    at(&format!("brake_{n}_n"))?,
                ])
            })
            .collect::<io::Result<Vec<_>>>()?;
        Ok(Columns {
            width: columns.len(),
            t: at("t_s")?,
            x: at("x_m")?,
            y: at("y_m")?,
            heading: at("heading_rad")?,
            ux: at("ux_mps")?,
            uy: at("uy_mps")?,
            yaw_rate: at("yaw_rate_radps")?,
            op_steer: at("steer_operator_rad")?,
            op_force: at("force_operator_n")?,
            steer: at("steer_rad")?,
            force: at("force_n")?,
            wheel: at("wheel_angle_rad")?,
            contact: at("contact")?,
            sensors,
        })
    }
}

/// A sensor as the beams show it, body frame.
#[derive(Clone, Debug)]
struct Beam {
    name: String,
    side: &'static str,
    x_m: f64,
    y_m: f64,
    angle_rad: f64,
    range_max_m: f64,
}

/// Channel ids.
#[derive(Clone, Copy, Debug)]
struct Channels {
    tf: u16,
    scene: u16,
    beams: u16,
    command: u16,
    sensors: u16,
    flags: u16,
}

/// An MCAP log of one run being written, a row at a time. Call [`RunLog::finish`] at the
/// end: a log dropped unfinished is closed by the `mcap` crate, errors unseen.
pub struct RunLog<W: Write + Seek> {
    writer: Writer<W>,
    channels: Channels,
    columns: Columns,
    beams: Vec<Beam>,
    rows: u32,
    last_ns: u64,
    buf: Vec<u8>,
}

impl<W: Write + Seek> std::fmt::Debug for RunLog<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLog")
            .field("rows", &self.rows)
            .field("last_ns", &self.last_ns)
            .finish_non_exhaustive()
    }
}

/// Leaves out the object members that are `null` (a value that is missing, or not a
/// number), at any depth.
fn drop_nulls(v: &mut Value) {
    match v {
        Value::Object(map) => {
            map.retain(|_, m| !m.is_null());
            map.values_mut().for_each(drop_nulls);
        }
        Value::Array(items) => items.iter_mut().for_each(drop_nulls),
        _ => {}
    }
}

fn mcap_error(e: McapError) -> io::Error {
    match e {
        McapError::Io(e) => e,
        e => io::Error::other(format!("MCAP: {e}")),
    }
}

/// Log time of `t_s` seconds, ns.
fn nanos(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

fn stamp(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

impl<W: Write + Seek> RunLog<W> {
    /// Starts the log of a run of `info` whose rows have `columns`
    /// (`veer_sim::episode::columns` of the setup's sensors), writing the schemas, the
    /// channels, a `veer.run` metadata record and the scene at log time 0.
    ///
    /// # Errors
    /// A column of a sensor or of the state is missing (`InvalidInput`), or writing fails.
    pub fn new(out: W, info: &RunInfo<'_>, columns: &[String]) -> io::Result<RunLog<W>> {
        let robot = &info.setup.robot;
        let names: Vec<String> = robot.sensors.iter().map(|s| s.name.clone()).collect();
        let columns = Columns::find(columns, &names)?;
        let beams = robot
            .sensors
            .iter()
            .map(|s| Beam {
                name: s.name.clone(),
                side: s.mount.side.name(),
                x_m: s.mount.offset_m,
                y_m: s.mount.lateral_m,
                angle_rad: s.mount.beam_angle_rad,
                range_max_m: s.mount.range_max_m,
            })
            .collect();
        let options = WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .profile("")
            .library(concat!("veer ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(out).map_err(mcap_error)?;
        let mut channel = |topic: &str, schema_name: &str, schema: Value| -> io::Result<u16> {
            let data = serde_json::to_vec(&schema).map_err(io::Error::other)?;
            let id = writer
                .add_schema(schema_name, "jsonschema", &data)
                .map_err(mcap_error)?;
            writer
                .add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(mcap_error)
        };
        let channels = Channels {
            tf: channel(
                TOPIC_TF,
                "foxglove.FrameTransform",
                schema::frame_transform(),
            )?,
            scene: channel(TOPIC_SCENE, "foxglove.SceneUpdate", schema::scene_update())?,
            beams: channel(TOPIC_BEAMS, "foxglove.SceneUpdate", schema::scene_update())?,
            command: channel(TOPIC_COMMAND, "veer.Command", schema::command())?,
            sensors: channel(TOPIC_SENSORS, "veer.Sensors", schema::sensors())?,
            flags: channel(TOPIC_FLAGS, "veer.Flags", schema::flags())?,
        };
        let metadata = BTreeMap::from([
            ("scenario".to_string(), info.name.to_string()),
            ("sensors".to_string(), names.join(",")),
            (
                "log_time".to_string(),
                "simulation time, ns, from the run's start at 0".to_string(),
            ),
            (
                "frames".to_string(),
                "world -> base_link (centre of gravity, x forward, y left)".to_string(),
            ),
        ]);
        writer
            .write_metadata(&Metadata {
                name: "veer.run".to_string(),
                metadata,
            })
            .map_err(mcap_error)?;
        let mut log = RunLog {
            writer,
            channels,
            columns,
            beams,
            rows: 0,
            last_ns: 0,
            buf: Vec::new(),
        };
        let scene = scene::world(info);
        log.write(log.channels.scene, 0, 0, scene)?;
        Ok(log)
    }

    /// Rows logged so far.
    pub fn rows(&self) -> u32 {
        self.rows
    }

    fn write(
        &mut self,
        channel_id: u16,
        sequence: u32,
        ns: u64,
        mut message: Value,
    ) -> io::Result<()> {
        drop_nulls(&mut message);
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &message).map_err(io::Error::other)?;
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(mcap_error)
    }

    /// Logs one trajectory row (in the columns given to [`RunLog::new`]) with the
    /// assist's explanation of its cycle, if the assist made its command: one message on
    /// each of `/tf`, `/veer/beams`, `/veer/command`, `/veer/sensors` and `/veer/flags`, at
    /// the row's `t_s`.
    ///
    /// # Errors
    /// A row of the wrong width, a time that is not finite, negative or before the last
    /// row's (`InvalidInput`), or writing fails.
    pub fn row(
        &mut self,
        row: &[f64],
        explained: Option<&AssistOutput<MAX_SENSORS>>,
    ) -> io::Result<()> {
        let c = &self.columns;
        if row.len() != c.width {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("a row of {} values, not {}", row.len(), c.width),
            ));
        }
        let t_s = row[c.t];
        if !(t_s.is_finite() && t_s >= 0.0) || nanos(t_s) < self.last_ns {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("row time {t_s} s is not finite, negative or goes back"),
            ));
        }
        let ns = nanos(t_s);
        let at = stamp(ns);
        let tf = json!({
            "timestamp": at,
            "parent_frame_id": WORLD_FRAME,
            "child_frame_id": BODY_FRAME,
            "translation": { "x": row[c.x], "y": row[c.y], "z": 0.0 },
            "rotation": scene::yaw(row[c.heading]),
        });
        let beams = scene::beams(&at, &self.beams, c, row);
        let command = json!({
            "timestamp": at,
            "t_s": t_s,
            "operator": { "steer_rad": row[c.op_steer], "force_n": row[c.op_force] },
            "assisted": {
                "steer_rad": row[c.steer],
                "force_n": row[c.force],
                "correction_rad": explained.map(|a| a.correction_rad),
                "brake_n": explained.map(|a| a.brake_n),
            },
            "speed_mps": row[c.ux],
            "lateral_speed_mps": row[c.uy],
            "yaw_rate_radps": row[c.yaw_rate],
            "wheel_angle_rad": row[c.wheel],
            "contact": row[c.contact] != 0.0,
        });
        let sensors: Vec<Value> = self
            .beams
            .iter()
            .zip(&c.sensors)
            .enumerate()
            .map(|(i, (b, cols))| {
                let used = explained.and_then(|a| a.contributions().get(i));
                json!({
                    "name": b.name,
                    "side": b.side,
                    "range_m": row[cols[0]],
                    "steer_rad": row[cols[1]],
                    "brake_n": row[cols[2]],
                    "used_m": used.and_then(|u| u.distance_m),
                    "status": used.map(|u| u.status.name()),
                })
            })
            .collect();
        let sensors = json!({ "timestamp": at, "t_s": t_s, "sensors": sensors });
        let active = explained.map_or(Active::empty(), |a| a.active);
        let names: Vec<&str> = Active::NAMES
            .iter()
            .filter(|(f, _)| active.contains(*f))
            .map(|(_, n)| *n)
            .collect();
        let flags: serde_json::Map<String, Value> = Active::NAMES
            .iter()
            .map(|(f, n)| (n.replace('-', "_"), Value::Bool(active.contains(*f))))
            .collect();
        let flags = json!({
            "timestamp": at,
            "t_s": t_s,
            "assisted": explained.is_some(),
            "bits": active.bits(),
            "active": names,
            "summary": if names.is_empty() { "none".to_string() } else { names.join("+") },
            "flags": flags,
        });
        let seq = self.rows;
        let ch = self.channels;
        self.write(ch.tf, seq, ns, tf)?;
        self.write(ch.beams, seq, ns, beams)?;
        self.write(ch.command, seq, ns, command)?;
        self.write(ch.sensors, seq, ns, sensors)?;
        self.write(ch.flags, seq, ns, flags)?;
        self.rows = self.rows.saturating_add(1);
        self.last_ns = ns;
        Ok(())
    }

    /// Writes the summary and footer and returns the writer (flushed by the `mcap`
    /// crate; sync a file yourself).
    ///
    /// # Errors
    /// Writing fails.
    pub fn finish(mut self) -> io::Result<W> {
        self.writer.finish().map_err(mcap_error)?;
        let mut out = self.writer.into_inner();
        out.flush()?;
        Ok(out)
    }
}

/// The scene's messages: `foxglove.SceneUpdate` entities and their primitives.
mod scene {
    use super::*;

    fn rgba(r: f64, g: f64, b: f64, a: f64) -> Value {
        json!({ "r": r, "g": g, "b": b, "a": a })
    }

    /// A rotation of `yaw` radians about `z`, as a quaternion.
    pub(super) fn yaw(yaw_rad: f64) -> Value {
        let (s, c) = (0.5 * yaw_rad).sin_cos();
        json!({ "x": 0.0, "y": 0.0, "z": s, "w": c })
    }

    fn pose(x: f64, y: f64, z: f64, yaw_rad: f64) -> Value {
        json!({ "position": { "x": x, "y": y, "z": z }, "orientation": yaw(yaw_rad) })
    }

    fn point(x: f64, y: f64, z: f64) -> Value {
        json!({ "x": x, "y": y, "z": z })
    }

    /// Kinds of line of `foxglove.LinePrimitive`.
    const LINE_STRIP: u8 = 0;
    const LINE_LOOP: u8 = 1;

    fn line(kind: u8, points: &[Vec2], z: f64, thickness_m: f64, color: Value) -> Value {
        json!({
            "type": kind,
            "pose": pose(0.0, 0.0, 0.0, 0.0),
            "thickness": thickness_m,
            "scale_invariant": false,
            "points": points.iter().map(|p| point(p.x, p.y, z)).collect::<Vec<_>>(),
            "color": color,
            "colors": [],
            "indices": [],
        })
    }

    fn cube(x: f64, y: f64, z: f64, yaw_rad: f64, size: [f64; 3], color: Value) -> Value {
        json!({
            "pose": pose(x, y, z, yaw_rad),
            "size": { "x": size[0], "y": size[1], "z": size[2] },
            "color": color,
        })
    }

    /// The primitives of one entity.
    #[derive(Default)]
    struct Primitives {
        cubes: Vec<Value>,
        spheres: Vec<Value>,
        cylinders: Vec<Value>,
        lines: Vec<Value>,
        texts: Vec<Value>,
    }

    fn entity(at: &Value, frame: &str, id: &str, frame_locked: bool, p: Primitives) -> Value {
        json!({
            "timestamp": at,
            "frame_id": frame,
            "id": id,
            "lifetime": { "sec": 0, "nsec": 0 },
            "frame_locked": frame_locked,
            "metadata": [],
            "arrows": [],
            "cubes": p.cubes,
            "spheres": p.spheres,
            "cylinders": p.cylinders,
            "lines": p.lines,
            "triangles": [],
            "texts": p.texts,
            "models": [],
        })
    }

    /// The world in `world` and the robot's body in `base_link`, at log time 0.
    pub(super) fn world(info: &RunInfo<'_>) -> Value {
        let at = stamp(0);
        let wall = rgba(0.85, 0.85, 0.9, 1.0);
        let solid = rgba(0.55, 0.6, 0.7, 0.9);
        let mut w = Primitives::default();
        for shape in info.shapes {
            match shape {
                Shape::Segment { a, b } => {
                    w.lines.push(line(
                        LINE_STRIP,
                        &[*a, *b],
                        0.0,
                        WALL_THICKNESS_M,
                        wall.clone(),
                    ));
                }
                Shape::Polyline { points } => {
                    w.lines.push(line(
                        LINE_STRIP,
                        points,
                        0.0,
                        WALL_THICKNESS_M,
                        wall.clone(),
                    ));
                }
                Shape::Polygon { points } => {
                    w.lines.push(line(
                        LINE_LOOP,
                        points,
                        0.0,
                        WALL_THICKNESS_M,
                        solid.clone(),
                    ));
                }
                Shape::Rect {
                    centre,
                    half_extents,
                    angle_rad,
                } => w.cubes.push(cube(
                    centre.x,
                    centre.y,
                    0.5 * OBSTACLE_HEIGHT_M,
                    *angle_rad,
                    [
                        2.0 * half_extents.x,
                        2.0 * half_extents.y,
                        OBSTACLE_HEIGHT_M,
                    ],
                    solid.clone(),
                )),
                Shape::Circle { centre, radius_m } => w.cylinders.push(json!({
                    "pose": pose(centre.x, centre.y, 0.5 * OBSTACLE_HEIGHT_M, 0.0),
                    "size": { "x": 2.0 * radius_m, "y": 2.0 * radius_m, "z": OBSTACLE_HEIGHT_M },
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": solid.clone(),
                })),
            }
        }
        if let Some(g) = info.setup.goal {
            let (cx, cy) = (
                0.5 * (g.min_m[0] + g.max_m[0]),
                0.5 * (g.min_m[1] + g.max_m[1]),
            );
            let size = [g.max_m[0] - g.min_m[0], g.max_m[1] - g.min_m[1], 0.002];
            w.cubes
                .push(cube(cx, cy, 0.001, 0.0, size, rgba(0.2, 0.8, 0.3, 0.35)));
        }
        if info.path_m.len() >= 2 {
            let points: Vec<Vec2> = info.path_m.iter().map(|p| Vec2::new(p[0], p[1])).collect();
            w.lines.push(line(
                LINE_STRIP,
                &points,
                0.0,
                0.005,
                rgba(0.4, 0.6, 1.0, 0.6),
            ));
        }
        let robot = &info.setup.robot;
        let f = robot.footprint;
        let mut body = Primitives::default();
        body.cubes.push(cube(
            f.centre_offset_m,
            0.0,
            0.5 * BODY_HEIGHT_M,
            0.0,
            [f.length_m, f.width_m, BODY_HEIGHT_M],
            rgba(0.2, 0.5, 1.0, 0.8),
        ));
        for s in &robot.sensors {
            body.spheres.push(json!({
                "pose": pose(s.mount.offset_m, s.mount.lateral_m, BEAM_Z_M, 0.0),
                "size": { "x": 0.02, "y": 0.02, "z": 0.02 },
                "color": rgba(1.0, 0.85, 0.2, 1.0),
            }));
        }
        json!({
            "deletions": [],
            "entities": [
                entity(&at, WORLD_FRAME, "world", false, w),
                entity(&at, BODY_FRAME, "footprint", true, body),
            ],
        })
    }

    /// The IR beams of one row in `base_link`: a line from each mount along its beam to the
    /// reading, orange with a dot and a label where it sees a wall, grey to the maximum
    /// range where it sees nothing.
    pub(super) fn beams(at: &Value, beams: &[Beam], c: &Columns, row: &[f64]) -> Value {
        let mut p = Primitives::default();
        for (b, cols) in beams.iter().zip(&c.sensors) {
            let d = row[cols[0]];
            let hit = d.is_finite();
            let reach = if hit { d } else { b.range_max_m };
            let (s, co) = b.angle_rad.sin_cos();
            // To 0.1 mm: the picture needs no more, and shorter numbers compress better.
            let r4 = |v: f64| (v * 1e4).round() / 1e4;
            let start = Vec2::new(r4(b.x_m), r4(b.y_m));
            let end = Vec2::new(r4(b.x_m + reach * co), r4(b.y_m + reach * s));
            let color = if hit {
                rgba(1.0, 0.4, 0.1, 1.0)
            } else {
                rgba(0.6, 0.6, 0.65, 0.4)
            };
            p.lines
                .push(line(LINE_STRIP, &[start, end], BEAM_Z_M, 0.006, color));
            if hit {
                p.spheres.push(json!({
                    "pose": pose(end.x, end.y, BEAM_Z_M, 0.0),
                    "size": { "x": 0.025, "y": 0.025, "z": 0.025 },
                    "color": rgba(1.0, 0.2, 0.1, 1.0),
                }));
                p.texts.push(json!({
                    "pose": pose(end.x, end.y, BEAM_Z_M + 0.03, 0.0),
                    "billboard": true,
                    "font_size": 12.0,
                    "scale_invariant": true,
                    "color": rgba(1.0, 1.0, 1.0, 1.0),
                    "text": format!("{} {:.3} m", b.name, d),
                }));
            }
        }
        json!({
            "deletions": [],
            "entities": [entity(at, BODY_FRAME, "ir-beams", true, p)],
        })
    }
}

/// The JSON schemas, written from Foxglove's published message schemas (field names and
/// meanings as there) for the messages this module writes, and veer's own for the series.
mod schema {
    use super::*;

    fn obj(title: &str, description: &str, properties: Value) -> Value {
        json!({
            "title": title,
            "description": description,
            "type": "object",
            "properties": properties,
        })
    }

    fn typed(kind: &str, description: &str) -> Value {
        json!({ "type": kind, "description": description })
    }

    fn num(description: &str) -> Value {
        typed("number", description)
    }

    /// A number that is left out of a message where there is none.
    fn optional(description: &str) -> Value {
        num(&format!("{description}; absent where there is none"))
    }

    fn array(items: Value, description: &str) -> Value {
        json!({ "type": "array", "items": items, "description": description })
    }

    fn time(description: &str) -> Value {
        json!({
            "type": "object",
            "title": "time",
            "description": description,
            "properties": {
                "sec": { "type": "integer", "minimum": 0 },
                "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
            },
        })
    }

    fn vector3(description: &str) -> Value {
        obj(
            "foxglove.Vector3",
            description,
            json!({ "x": num("x, m"), "y": num("y, m"), "z": num("z, m") }),
        )
    }

    fn quaternion(description: &str) -> Value {
        obj(
            "foxglove.Quaternion",
            description,
            json!({ "x": num("x"), "y": num("y"), "z": num("z"), "w": num("w") }),
        )
    }

    fn pose(description: &str) -> Value {
        obj(
            "foxglove.Pose",
            description,
            json!({
                "position": vector3("Position, m"),
                "orientation": quaternion("Orientation"),
            }),
        )
    }

    fn color(description: &str) -> Value {
        obj(
            "foxglove.Color",
            description,
            json!({
                "r": num("Red, 0-1"),
                "g": num("Green, 0-1"),
                "b": num("Blue, 0-1"),
                "a": num("Alpha, 0-1"),
            }),
        )
    }

    /// A primitive kind this module never writes (always an empty array).
    fn unused(title: &str) -> Value {
        array(
            obj(title, "Not written by veer", json!({})),
            "Always empty in veer's logs",
        )
    }

    pub(super) fn frame_transform() -> Value {
        obj(
            "foxglove.FrameTransform",
            "A transform between two reference frames in 3D space",
            json!({
                "timestamp": time("Timestamp of transform"),
                "parent_frame_id": typed("string", "Name of the parent frame"),
                "child_frame_id": typed("string", "Name of the child frame"),
                "translation": vector3("Translation component of the transform"),
                "rotation": quaternion("Rotation component of the transform"),
            }),
        )
    }

    pub(super) fn scene_update() -> Value {
        let deletion = obj(
            "foxglove.SceneEntityDeletion",
            "Command to remove previously published entities",
            json!({
                "timestamp": time("Only matching entities earlier than this are deleted"),
                "type": {
                    "title": "foxglove.SceneEntityDeletionType",
                    "description": "Type of deletion action to perform",
                    "oneOf": [
                        { "title": "MATCHING_ID", "const": 0, "description": "The entity with `id`" },
                        { "title": "ALL", "const": 1, "description": "All entities of the topic" },
                    ],
                },
                "id": typed("string", "Identifier which must match if `type` is MATCHING_ID"),
            }),
        );
        let cube = obj(
            "foxglove.CubePrimitive",
            "A primitive representing a cube or rectangular prism",
            json!({
                "pose": pose("Position of the centre of the cube and its orientation"),
                "size": vector3("Size of the cube along each axis, m"),
                "color": color("Color of the cube"),
            }),
        );
        let sphere = obj(
            "foxglove.SpherePrimitive",
            "A primitive representing a sphere or ellipsoid",
            json!({
                "pose": pose("Position of the centre of the sphere and its orientation"),
                "size": vector3("Size (diameter) of the sphere along each axis, m"),
                "color": color("Color of the sphere"),
            }),
        );
        let cylinder = obj(
            "foxglove.CylinderPrimitive",
            "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
            json!({
                "pose": pose("Position of the centre of the cylinder; flat faces perpendicular to z"),
                "size": vector3("Size of the cylinder's bounding box, m"),
                "bottom_scale": num("0-1, diameter of the bottom face relative to the box"),
                "top_scale": num("0-1, diameter of the top face relative to the box"),
                "color": color("Color of the cylinder"),
            }),
        );
        let line = obj(
            "foxglove.LinePrimitive",
            "A primitive representing a series of points connected by lines",
            json!({
                "type": {
                    "title": "foxglove.LineType",
                    "description": "Drawing primitive to use for lines",
                    "oneOf": [
                        { "title": "LINE_STRIP", "const": 0, "description": "0-1, 1-2, ..., (n-1)-n" },
                        { "title": "LINE_LOOP", "const": 1, "description": "0-1, 1-2, ..., (n-1)-n, n-0" },
                        { "title": "LINE_LIST", "const": 2, "description": "0-1, 2-3, 4-5, ..." },
                    ],
                },
                "pose": pose("Origin of lines relative to reference frame"),
                "thickness": num("Line thickness, m (or pixels if scale_invariant)"),
                "scale_invariant": typed("boolean", "Whether thickness is in screen pixels"),
                "points": array(vector3("A point, m"), "Points along the line"),
                "color": color("Solid color for the whole line"),
                "colors": array(color("A color"), "Per-point colors (empty: use color)"),
                "indices": array(
                    json!({ "type": "integer", "minimum": 0 }),
                    "Indices into points and colors (empty: no indexing)"
                ),
            }),
        );
        let text = obj(
            "foxglove.TextPrimitive",
            "A primitive representing a text label",
            json!({
                "pose": pose("Position of the centre of the text box and its orientation"),
                "billboard": typed("boolean", "Whether the text always faces the camera"),
                "font_size": num("Font size (pixels if scale_invariant)"),
                "scale_invariant": typed("boolean", "Whether font_size is in screen pixels"),
                "color": color("Color of the text"),
                "text": typed("string", "Text"),
            }),
        );
        let key_value = obj(
            "foxglove.KeyValuePair",
            "A key with its associated value",
            json!({ "key": typed("string", "Key"), "value": typed("string", "Value") }),
        );
        let entity = obj(
            "foxglove.SceneEntity",
            "A visual element in a 3D scene, its primitives sharing one frame of reference",
            json!({
                "timestamp": time("Timestamp of the entity"),
                "frame_id": typed("string", "Frame of reference"),
                "id": typed("string", "Identifier; replaces any prior entity of the topic with the same id"),
                "lifetime": {
                    "type": "object",
                    "title": "duration",
                    "description": "Time after timestamp when the entity is removed; zero: until replaced",
                    "properties": {
                        "sec": { "type": "integer" },
                        "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
                    },
                },
                "frame_locked": typed("boolean", "Whether the entity follows frame_id as it moves"),
                "metadata": array(key_value, "Additional metadata"),
                "arrows": unused("foxglove.ArrowPrimitive"),
                "cubes": array(cube, "Cube primitives"),
                "spheres": array(sphere, "Sphere primitives"),
                "cylinders": array(cylinder, "Cylinder primitives"),
                "lines": array(line, "Line primitives"),
                "triangles": unused("foxglove.TriangleListPrimitive"),
                "texts": array(text, "Text primitives"),
                "models": unused("foxglove.ModelPrimitive"),
            }),
        );
        obj(
            "foxglove.SceneUpdate",
            "An update to the entities displayed in a 3D scene",
            json!({
                "deletions": array(deletion, "Scene entities to delete"),
                "entities": array(entity, "Scene entities to add or replace"),
            }),
        )
    }

    pub(super) fn command() -> Value {
        obj(
            "veer.Command",
            "One control cycle's commands: the operator's, and the one sent (assisted)",
            json!({
                "timestamp": time("Start of the control cycle (the log time)"),
                "t_s": num("Simulation time, s"),
                "operator": obj("veer.OperatorCommand", "The operator's command", json!({
                    "steer_rad": optional("Steering, rad, positive left"),
                    "force_n": optional("Drive force, N, forward positive"),
                })),
                "assisted": obj("veer.AssistedCommand", "The command sent to the robot", json!({
                    "steer_rad": optional("Steering sent, rad, positive left"),
                    "force_n": optional("Drive force sent, N, forward positive"),
                    "correction_rad": optional("The assist's steering correction, rad (assist on only)"),
                    "brake_n": optional("The assist's braking force, N, >= 0 (assist on only)"),
                })),
                "speed_mps": num("Forward speed, m/s"),
                "lateral_speed_mps": num("Lateral speed, m/s, positive left"),
                "yaw_rate_radps": num("Yaw rate, rad/s, counter-clockwise"),
                "wheel_angle_rad": num("Front wheel angle after the servo, rad"),
                "contact": typed("boolean", "Whether the robot touched the world"),
            }),
        )
    }

    pub(super) fn sensors() -> Value {
        let sensor = obj(
            "veer.Sensor",
            "One range sensor in this cycle",
            json!({
                "name": typed("string", "Sensor name"),
                "side": typed("string", "left or right"),
                "range_m": optional("Reading, m, along the beam (not on no return or a fault)"),
                "steer_rad": optional("Steering contribution, rad, positive left"),
                "brake_n": optional("Braking contribution, N, >= 0"),
                "used_m": optional("Distance the assist used, m (assist on only)"),
                "status": typed(
                    "string",
                    "How the assist classed the reading: measured, clamped-to-min, held, \
                     fold-back, substituted, no-return, fault (assist on only)",
                ),
            }),
        );
        obj(
            "veer.Sensors",
            "The range sensors in one control cycle, in the assist's order",
            json!({
                "timestamp": time("Start of the control cycle (the log time)"),
                "t_s": num("Simulation time, s"),
                "sensors": array(sensor, "The sensors"),
            }),
        )
    }

    pub(super) fn flags() -> Value {
        let each: serde_json::Map<String, Value> = Active::NAMES
            .iter()
            .map(|(_, n)| (n.replace('-', "_"), typed("boolean", n)))
            .collect();
        obj(
            "veer.Flags",
            "Which limits and safety functions of the assist shaped this cycle's command",
            json!({
                "timestamp": time("Start of the control cycle (the log time)"),
                "t_s": num("Simulation time, s"),
                "assisted": typed("boolean", "Whether the assist made this cycle's command (false: assist off, or the last row)"),
                "bits": json!({ "type": "integer", "minimum": 0, "maximum": 65535, "description": "The flags as bits (veer_assist::Active)" }),
                "active": array(typed("string", "A flag's name"), "Names of the flags set"),
                "summary": typed("string", "The flags set joined by +, or none"),
                "flags": obj("veer.FlagSet", "Each flag by name", Value::Object(each)),
            }),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;
    use veer_sim::episode;
    use veer_sim::sim::Simulator;

    fn course() -> Scenario {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/course-fig4.toml");
        Scenario::load(&p).expect("shipped scenario loads")
    }

    /// Runs `scenario` and logs it; returns the file and the rows.
    fn logged(scenario: &Scenario) -> (Vec<u8>, Vec<Vec<f64>>, Vec<bool>) {
        let mut sim = Simulator::new(scenario.setup.clone());
        let mut op = scenario.operator.build(&scenario.path_m).unwrap();
        let columns = episode::columns(&episode::sensor_names(&sim));
        let mut log =
            RunLog::new(Cursor::new(Vec::new()), &RunInfo::of(scenario), &columns).unwrap();
        let (mut rows, mut explained) = (Vec::new(), Vec::new());
        episode::run_explained(&mut sim, op.as_mut(), 1, &mut |row, a| {
            log.row(row, a).unwrap();
            rows.push(row.to_vec());
            explained.push(a.is_some());
        })
        .unwrap();
        assert_eq!(log.rows() as usize, rows.len());
        (log.finish().unwrap().into_inner(), rows, explained)
    }

    fn decode(m: &mcap::Message<'_>) -> Value {
        serde_json::from_slice(&m.data).expect("JSON message")
    }

    #[test]
    fn a_logged_run_reads_back_with_its_schemas_counts_values_and_times() {
        let scenario = course();
        let (bytes, rows, explained) = logged(&scenario);
        assert!(rows.len() > 100, "{} rows", rows.len());
        let summary = mcap::read::Summary::read(&bytes)
            .unwrap()
            .expect("a summary");
        assert!(
            summary.channels.len() >= 4,
            "{} channels",
            summary.channels.len()
        );
        let stats = summary.stats.as_ref().expect("statistics");
        let mut topics = BTreeMap::new();
        for (id, ch) in &summary.channels {
            let schema = ch.schema.as_ref().expect("every channel has a schema");
            assert_eq!(schema.encoding, "jsonschema", "{}", ch.topic);
            assert_eq!(ch.message_encoding, "json", "{}", ch.topic);
            let s: Value = serde_json::from_slice(&schema.data).unwrap();
            assert_eq!(s["title"], schema.name.as_str(), "{}", ch.topic);
            assert!(s["properties"].as_object().is_some_and(|p| !p.is_empty()));
            topics.insert(
                ch.topic.clone(),
                (schema.name.clone(), stats.channel_message_counts[id]),
            );
        }
        let n = rows.len() as u64;
        let want = [
            (TOPIC_TF, "foxglove.FrameTransform", n),
            (TOPIC_SCENE, "foxglove.SceneUpdate", 1),
            (TOPIC_BEAMS, "foxglove.SceneUpdate", n),
            (TOPIC_COMMAND, "veer.Command", n),
            (TOPIC_SENSORS, "veer.Sensors", n),
            (TOPIC_FLAGS, "veer.Flags", n),
        ];
        for (topic, schema, count) in want {
            assert_eq!(topics[topic], (schema.to_string(), count), "{topic}");
        }

        // Every message in log-time order; the values are the trajectory's.
        let mut last = 0u64;
        let mut per_topic: BTreeMap<String, usize> = BTreeMap::new();
        let mut some_flag = false;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert!(m.log_time >= last, "log time goes back at {}", m.log_time);
            last = m.log_time;
            let topic = m.channel.topic.clone();
            let i = *per_topic.entry(topic.clone()).or_default();
            per_topic.insert(topic.clone(), i + 1);
            let v = decode(&m);
            if topic == TOPIC_SCENE {
                assert_eq!(m.log_time, 0);
                let ids: Vec<&str> = v["entities"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| e["id"].as_str().unwrap())
                    .collect();
                assert_eq!(ids, ["world", "footprint"]);
                // course-fig4's four walls and its centre line; its box and the goal.
                assert_eq!(v["entities"][0]["lines"].as_array().unwrap().len(), 4 + 1);
                assert_eq!(v["entities"][0]["cubes"].as_array().unwrap().len(), 1 + 1);
                assert_eq!(v["entities"][0]["frame_id"], WORLD_FRAME);
                continue;
            }
            let row = &rows[i];
            assert_eq!(m.log_time, nanos(row[0]), "{topic} {i}");
            let ts = if topic == TOPIC_BEAMS {
                &v["entities"][0]["timestamp"]
            } else {
                &v["timestamp"]
            };
            assert_eq!(
                ts["sec"].as_u64().unwrap() * 1_000_000_000 + ts["nsec"].as_u64().unwrap(),
                m.log_time
            );
            match topic.as_str() {
                TOPIC_TF => {
                    assert_eq!(v["translation"]["x"].as_f64().unwrap(), row[1]);
                    assert_eq!(v["translation"]["y"].as_f64().unwrap(), row[2]);
                    let q = &v["rotation"];
                    let yaw = 2.0 * q["z"].as_f64().unwrap().atan2(q["w"].as_f64().unwrap());
                    assert!((yaw - row[3]).abs() < 1e-12, "{yaw} {}", row[3]);
                    assert_eq!(v["child_frame_id"], BODY_FRAME);
                }
                TOPIC_COMMAND => {
                    let cmd = [
                        &v["operator"]["steer_rad"],
                        &v["operator"]["force_n"],
                        &v["assisted"]["steer_rad"],
                        &v["assisted"]["force_n"],
                    ];
                    for (k, c) in cmd.iter().enumerate() {
                        match c.as_f64() {
                            Some(x) => assert_eq!(x, row[7 + k], "{i}"),
                            None => assert!(row[7 + k].is_nan() && c.is_null(), "{i}"),
                        }
                    }
                    assert_eq!(v["speed_mps"].as_f64().unwrap(), row[4]);
                }
                TOPIC_SENSORS => {
                    let s = v["sensors"].as_array().unwrap();
                    assert_eq!(s.len(), 4);
                    assert_eq!(s[0]["name"], "lf");
                    for (k, s) in s.iter().enumerate() {
                        let range = row[13 + 3 * k];
                        match s["range_m"].as_f64() {
                            Some(r) => assert_eq!(r, range),
                            None => assert!(range.is_nan()),
                        }
                        let steer = row[14 + 3 * k];
                        if steer.is_finite() {
                            assert_eq!(s["steer_rad"].as_f64().unwrap(), steer);
                        }
                        assert_eq!(s["status"].is_string(), explained[i]);
                    }
                }
                TOPIC_FLAGS => {
                    assert_eq!(v["assisted"], explained[i]);
                    let bits = v["bits"].as_u64().unwrap();
                    let active = v["active"].as_array().unwrap();
                    assert_eq!(active.len() as u32, bits.count_ones());
                    some_flag |= bits != 0;
                }
                TOPIC_BEAMS => {
                    let e = &v["entities"][0];
                    assert_eq!(e["frame_id"], BODY_FRAME);
                    assert_eq!(e["lines"].as_array().unwrap().len(), 4);
                    // A beam that sees a wall ends at its reading.
                    let range = row[13];
                    let end = &e["lines"][0]["points"][1];
                    let start = &e["lines"][0]["points"][0];
                    let len = (end["x"].as_f64().unwrap() - start["x"].as_f64().unwrap())
                        .hypot(end["y"].as_f64().unwrap() - start["y"].as_f64().unwrap());
                    let want = if range.is_finite() { range } else { 0.80 };
                    assert!((len - want).abs() < 2e-4, "{len} {want}");
                }
                other => panic!("unexpected topic {other}"),
            }
        }
        for topic in [
            TOPIC_TF,
            TOPIC_BEAMS,
            TOPIC_COMMAND,
            TOPIC_SENSORS,
            TOPIC_FLAGS,
        ] {
            assert_eq!(per_topic[topic], rows.len(), "{topic}");
        }
        assert!(some_flag, "the assist never set a flag on course-fig4");
        // The first transform is the scenario's start pose.
        let start = scenario.setup.start;
        assert_eq!((rows[0][1], rows[0][2]), (start.x_m, start.y_m));
        assert!(explained[0] && !explained[rows.len() - 1]);
    }

    /// Follows a Foxglove message path (`/topic.field[:]{key=="v"}.field`) through the
    /// schema of its topic; panics naming what it cannot find.
    fn resolve(path: &str) {
        let schemas = [
            (TOPIC_TF, schema::frame_transform()),
            (TOPIC_SCENE, schema::scene_update()),
            (TOPIC_BEAMS, schema::scene_update()),
            (TOPIC_COMMAND, schema::command()),
            (TOPIC_SENSORS, schema::sensors()),
            (TOPIC_FLAGS, schema::flags()),
        ];
        let (topic, fields) = path.split_once('.').unwrap_or((path, ""));
        let (_, schema) = schemas
            .iter()
            .find(|(t, _)| *t == topic)
            .unwrap_or_else(|| panic!("{path}: no topic {topic}"));
        let mut node = schema;
        for seg in fields.split('.').filter(|s| !s.is_empty()) {
            let (name, index) = seg.split_once('[').unwrap_or((seg, ""));
            node = &node["properties"][name];
            assert!(node.is_object(), "{path}: no field {name}");
            if !index.is_empty() {
                node = &node["items"];
                assert!(node.is_object(), "{path}: {name} is not an array");
                if let Some((_, filter)) = index.split_once('{') {
                    let key = filter.split("==").next().unwrap();
                    assert!(
                        node["properties"][key].is_object(),
                        "{path}: no field {key}"
                    );
                }
            }
        }
    }

    /// Checks a schema against what Foxglove's JSON-schema reader accepts: an object with
    /// `properties`, each either a `oneOf` of numeric constants or one `type` of boolean,
    /// string, number, integer, object (checked in turn) or array of one of those.
    fn foxglove_readable(schema: &Value, at: &str) {
        assert_eq!(schema["type"], "object", "{at}: not an object");
        let props = schema["properties"].as_object();
        let props = props.unwrap_or_else(|| panic!("{at}: no properties"));
        for (name, field) in props {
            let at = format!("{at}.{name}");
            if let Some(alternatives) = field["oneOf"].as_array() {
                assert!(alternatives.iter().all(|a| a["const"].is_number()), "{at}");
                continue;
            }
            match field["type"].as_str() {
                Some("boolean" | "string" | "number" | "integer") => {}
                Some("object") => foxglove_readable(field, &at),
                Some("array") => match field["items"]["type"].as_str() {
                    Some("boolean" | "string" | "number" | "integer") => {}
                    Some("object") => foxglove_readable(&field["items"], &at),
                    other => panic!("{at}: array of {other:?}"),
                },
                other => panic!("{at}: type {other:?}"),
            }
        }
    }

    #[test]
    fn every_schema_is_one_foxglove_reads() {
        for (name, s) in [
            ("FrameTransform", schema::frame_transform()),
            ("SceneUpdate", schema::scene_update()),
            ("Command", schema::command()),
            ("Sensors", schema::sensors()),
            ("Flags", schema::flags()),
        ] {
            foxglove_readable(&s, name);
        }
        // And a message never holds a null (left out instead).
        let mut v = json!({ "a": null, "b": [{ "c": null, "d": 1.0 }], "e": f64::NAN });
        drop_nulls(&mut v);
        assert_eq!(v, json!({ "b": [{ "d": 1.0 }] }));
    }

    fn panel_ids(tree: &Value, out: &mut Vec<String>) {
        match tree {
            Value::String(id) => out.push(id.clone()),
            Value::Object(split) => {
                panel_ids(&split["first"], out);
                panel_ids(&split["second"], out);
            }
            other => panic!("not a layout tree: {other}"),
        }
    }

    #[test]
    fn the_shipped_foxglove_layout_names_only_what_the_log_writes() {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../docs/foxglove-layout.json"
        );
        let layout: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let config = layout["configById"].as_object().unwrap();
        let mut ids = Vec::new();
        panel_ids(&layout["layout"], &mut ids);
        ids.sort();
        let mut configured: Vec<String> = config.keys().cloned().collect();
        configured.sort();
        assert_eq!(
            ids, configured,
            "every panel laid out is configured, and only those"
        );
        let mut paths = 0;
        for (id, panel) in config {
            for p in panel["paths"].as_array().into_iter().flatten() {
                resolve(p["value"].as_str().unwrap());
                paths += 1;
            }
            if let Some(t) = panel["topicPath"].as_str() {
                resolve(t);
            }
            for topic in panel["topics"]
                .as_object()
                .into_iter()
                .flatten()
                .map(|(t, _)| t)
            {
                assert!(
                    [TOPIC_SCENE, TOPIC_BEAMS].contains(&topic.as_str()),
                    "{id}: {topic}"
                );
            }
        }
        assert!(paths > 20, "{paths} plotted paths");
        assert_eq!(config["3D!veer"]["followTf"], BODY_FRAME);
    }

    #[test]
    fn rows_that_do_not_fit_are_refused() {
        let scenario = course();
        let sim = Simulator::new(scenario.setup.clone());
        let columns = episode::columns(&episode::sensor_names(&sim));
        let mut log =
            RunLog::new(Cursor::new(Vec::new()), &RunInfo::of(&scenario), &columns).unwrap();
        let mut row = vec![0.0; columns.len()];
        row[0] = 1.0;
        log.row(&row, None).unwrap();
        row[0] = 0.5;
        let e = log.row(&row, None).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(log.row(&row[1..], None).is_err());
        row[0] = f64::NAN;
        assert!(log.row(&row, None).is_err());
        assert_eq!(log.rows(), 1);
        // A column of a sensor missing: refused at the start.
        let short: Vec<String> = columns[..columns.len() - 1].to_vec();
        let e = RunLog::new(Cursor::new(Vec::new()), &RunInfo::of(&scenario), &short).unwrap_err();
        assert!(e.to_string().contains("brake_rr_n"), "{e}");
    }
}
