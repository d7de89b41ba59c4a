//! `veer bag`: a rosbag2 MCAP replayed through the assist offline, and scored.
//!
//! The bag's ranges, odometry and operator commands (topics from the parameters; the
//! Range layout and the command type read from the bag's schemas) go into the same
//! [`Filter`] as the live node uses, at the control rate, in log-time order, with the
//! messages' stamps as the assist's clock. So the replay commands what `veer ros` would have.
//!
//! The recorded robot does not react to the replayed commands, so the score puts an ideal
//! speed-controlled base under them: while the assist brakes or stops, the speed it sees is
//! the set-point it commanded the period before (the base follows its set-point); when it
//! lets go, the recorded speed again. Scored, as Nav2's collision-monitor bag tests score
//! a safety node:
//! - `stops`: braking episodes that bring the virtual base to rest (below 0.01 m/s) while
//!   the operator asks for motion, and `time_to_stop_s` (mean, max) from the first braking
//!   cycle of each to rest;
//! - `false_stops`: those of them with no sensor nearer than `clear_m` and no fault,
//!   watchdog or odometry stop during the episode; `false_stop_share` of `stops`;
//! - `min_range_m`: the nearest valid range of any sensor in the bag;
//! - `intervention_share`: the share of cycles whose command differs from the operator's.
//!
//! Bounded by the window, not by the log:
//! - the file is read in pieces through [`veer_input::BoundedFile`] (at most
//!   [`veer_input::limit::BAG_BYTES`]; devices and FIFOs refused), its chunks decompressed
//!   a record at a time by the `mcap` crate's streaming reader, no record over
//!   [`veer_input::limit::BAG_RECORD_BYTES`]; at most [`MAX_MESSAGES`] messages and
//!   [`MAX_DATA_BYTES`] of message data, so a small chunk that decompresses to millions of
//!   messages is streamed and then refused, never held;
//! - of the messages, only the decoded inputs wait, at most [`REORDER_MESSAGES`] of them,
//!   to be put in log-time order; a message older than one already replayed (more out of
//!   order than that) is refused by its place in the file and its log time;
//! - the control cycles run at the node's rate while messages arrive: a gap between
//!   consecutive inputs longer than [`segment_gap_s`] ends a segment, and the next one
//!   starts afresh (a new filter, at rest) at its first message, so a gap costs no cycles.
//!   All time arithmetic on the log's nanoseconds is checked; at most [`MAX_CYCLES`] cycles.
//!
//! A bag is scored only if it has one usable input of each kind: an operator command with
//! finite values, an odometry message with a finite speed, and a range that reads as a
//! distance or as free space (not NaN or a fault). Otherwise it is refused as unscorable.

use crate::filter::{Filter, Operator, RangeSample, reading_of_range};
use crate::mapping::Base;
use crate::msg::{
    AckermannDriveStamped, Odometry, RangeHumble, RangeJazzy, RangeMessage, Twist, from_cdr,
};
use crate::params::{CommandType, Params};
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::Serialize;
use std::cmp::{Ordering, Reverse};
use std::collections::{BTreeMap, BinaryHeap, HashMap};
use std::path::Path;
use veer_assist::{Active, Reading};
use veer_input::limit::{BAG_BYTES, BAG_RECORD_BYTES};

/// Speed below which the base counts as at rest, m/s.
pub const REST_MPS: f64 = 0.01;

/// Decoded inputs held at most to put them in log-time order (about 3.5 MB). rosbag2
/// writes in arrival order, a few messages out of log-time order at most; this is over
/// ten seconds of every input at 1 kHz.
pub const REORDER_MESSAGES: usize = 1 << 16;

/// Messages read at most (of any topic): 2^26, about 67 million, more than a 1 GiB bag
/// of 16-byte messages holds uncompressed. Decoding an input costs about 1.7 us, so this
/// bounds a small zip-bomb file to a couple of minutes.
pub const MAX_MESSAGES: u64 = 1 << 26;

/// Message data read at most, bytes, after decompression: 16 GiB, sixteen times the
/// largest bag.
pub const MAX_DATA_BYTES: u64 = 16 << 30;

/// Control cycles replayed at most: 2^26, over a week of log at 100 Hz.
pub const MAX_CYCLES: u64 = 1 << 26;

/// The shortest gap that ends a segment, s.
pub const SEGMENT_GAP_MIN_S: f64 = 1.0;

/// A gap of this many times the longest input timeout ends a segment too, if longer than
/// [`SEGMENT_GAP_MIN_S`].
pub const SEGMENT_GAP_TIMEOUTS: f64 = 4.0;

/// The gap between consecutive inputs that ends a segment, s: [`SEGMENT_GAP_MIN_S`], or
/// [`SEGMENT_GAP_TIMEOUTS`] times the longest of the range, odometry and watchdog timeouts
/// if longer. Past it every input is stale and the assist has long stopped the robot.
pub fn segment_gap_s(params: &Params, watchdog_s: f64) -> f64 {
    let longest = params
        .range_timeout_s
        .max(params.odom_timeout_s)
        .max(watchdog_s);
    SEGMENT_GAP_MIN_S.max(SEGMENT_GAP_TIMEOUTS * longest)
}

/// The score of one bag.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BagScore {
    /// The bag.
    pub file: String,
    /// `humble` or `jazzy`, from the Range schema.
    pub distro: String,
    /// `ackermann` or `twist`, from the command's schema.
    pub command_type: String,
    /// Messages read per topic.
    pub messages: BTreeMap<String, u64>,
    /// Control cycles replayed.
    pub cycles: u64,
    /// Log time from the first to the last message, s.
    pub duration_s: f64,
    /// Stretches of the log replayed on their own: a gap over `segment_gap_s` between
    /// consecutive inputs starts a new one.
    pub segments: u64,
    /// The longest gap between consecutive inputs, s.
    pub longest_gap_s: f64,
    /// The gap that ends a segment, s.
    pub segment_gap_s: f64,
    /// Nearest valid range of any sensor, m (null: none).
    pub min_range_m: Option<f64>,
    /// Braking episodes that reached rest while the operator asked for motion.
    pub stops: u64,
    /// Of them, with nothing within `clear_m` and no fault.
    pub false_stops: u64,
    /// `false_stops / stops` (null with no stop).
    pub false_stop_share: Option<f64>,
    /// Mean time from the first braking cycle to rest, s (null with no stop).
    pub time_to_stop_mean_s: Option<f64>,
    /// Longest such time, s.
    pub time_to_stop_max_s: Option<f64>,
    /// The clearance that makes a stop false, m.
    pub clear_m: f64,
    /// Share of cycles whose command differs from the operator's.
    pub intervention_share: f64,
    /// The most decoded inputs held at once waiting for their turn (at most
    /// [`REORDER_MESSAGES`]).
    #[serde(skip)]
    pub messages_held_max: usize,
}

#[derive(Clone, Copy, Debug)]
enum Decoded {
    Range(usize, RangeSample),
    /// Stamp, s; forward speed, m/s.
    Odom(f64, f64),
    Cmd(Operator),
    /// Speed, m/s; yaw rate, rad/s (no stamp: the log time stands in).
    Twist(f64, f64),
}

/// A decoded input waiting for its turn: log time, then place in the file.
struct Held {
    log_time: u64,
    index: u64,
    input: Decoded,
}

impl PartialEq for Held {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Held {}
impl PartialOrd for Held {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Held {
    fn cmp(&self, other: &Self) -> Ordering {
        (self.log_time, self.index).cmp(&(other.log_time, other.index))
    }
}

/// What a topic carries for the replay.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// Range sensor `index`; the Jazzy layout (with `variance`) or Humble's.
    Range {
        index: usize,
        jazzy: bool,
    },
    Odom,
    Cmd(CommandType),
    /// Not an input of the assist: counted, not decoded.
    Other,
}

/// A schema as far as the replay needs it.
#[derive(Clone, Debug, PartialEq)]
struct SchemaInfo {
    name: String,
    /// Its text declares `float32 variance` (the Jazzy Range).
    variance: bool,
}

/// A channel as far as the replay needs it.
#[derive(Clone, Debug, PartialEq)]
struct ChannelInfo {
    kind: Kind,
    /// The topic (kept for inputs only).
    topic: String,
}

/// The longest schema name kept, bytes (ROS 2 type names are a few dozen).
const MAX_SCHEMA_NAME_BYTES: usize = 256;

const RANGE_TYPE: &str = "sensor_msgs/msg/Range";
const ODOM_TYPE: &str = "nav_msgs/msg/Odometry";
const ACKERMANN_TYPE: &str = "ackermann_msgs/msg/AckermannDriveStamped";
const TWIST_TYPE: &str = "geometry_msgs/msg/Twist";

/// Replays the bag at `path` through the filter the parameters describe.
///
/// # Errors
/// The file is not a regular file, too large, not MCAP or damaged; an input topic's schema
/// is not the type the node reads there (naming the topic, the schema found and the one
/// expected); a message does not decode (naming the topic and its sequence); a log time
/// out of order beyond the reorder window (naming the message's place and log time); a
/// limit passed; or the bag is unscorable: no usable operator command, odometry or range.
pub fn score(path: &Path, params: &Params, clear_m: f64) -> Result<BagScore, String> {
    let label = path.display().to_string();
    if !(clear_m.is_finite() && clear_m > 0.0) {
        return Err(format!(
            "--clear-m: must be a positive distance in metres (got {clear_m})"
        ));
    }
    let mut replay = Replay::new(params, clear_m, &label)?;
    let mut file = veer_input::BoundedFile::open(path, BAG_BYTES).map_err(|e| e.to_string())?;
    let record_limit = usize::try_from(BAG_RECORD_BYTES).unwrap_or(usize::MAX);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(record_limit)
            .with_validate_chunk_crcs(true),
    );
    let damaged = |e: mcap::McapError| match e {
        mcap::McapError::RecordTooLarge { len, .. } | mcap::McapError::ChunkTooLarge(len) => {
            format!(
                "{label}: a record of {len} bytes, more than veer bag reads ({})",
                veer_input::human_bytes(BAG_RECORD_BYTES)
            )
        }
        e => format!("{label}: not MCAP, or damaged: {e}"),
    };
    let mut schemas: HashMap<u16, SchemaInfo> = HashMap::new();
    let mut channels: HashMap<u16, ChannelInfo> = HashMap::new();
    let mut past_data_end = false;
    let (mut index, mut data_bytes) = (0u64, 0u64);
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event.map_err(damaged)? {
            LinearReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need.clamp(1 << 12, 1 << 20));
                let n = file.read_piece(buf).map_err(|e| e.to_string())?;
                reader.notify_read(n);
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        if opcode == op::DATA_END {
            past_data_end = true;
            continue;
        }
        let record = mcap::parse_record(opcode, data).map_err(damaged)?;
        // The summary after the data section repeats the schemas and channels.
        if past_data_end {
            if matches!(record, Record::Message { .. }) {
                return Err(format!(
                    "{label}: not MCAP, or damaged: a message after the data section"
                ));
            }
            continue;
        }
        match record {
            Record::Schema { header, data } => {
                let info = SchemaInfo {
                    variance: header.name == RANGE_TYPE
                        && String::from_utf8_lossy(&data).contains("float32 variance"),
                    // Up to 65,535 schemas are kept: a long name only as its length.
                    name: if header.name.len() <= MAX_SCHEMA_NAME_BYTES {
                        header.name
                    } else {
                        format!("(a name of {} bytes)", header.name.len())
                    },
                };
                if schemas.get(&header.id).is_some_and(|s| *s != info) {
                    return Err(format!(
                        "{label}: not MCAP, or damaged: schema {} defined twice, differently",
                        header.id
                    ));
                }
                schemas.insert(header.id, info);
            }
            Record::Channel(c) => {
                let info = channel_info(params, &c, &schemas, &label)?;
                if channels.get(&c.id).is_some_and(|i| *i != info) {
                    return Err(format!(
                        "{label}: not MCAP, or damaged: channel {} defined twice, differently",
                        c.id
                    ));
                }
                channels.insert(c.id, info);
            }
            Record::Message { header, data } => {
                index += 1;
                data_bytes = data_bytes.saturating_add(data.len() as u64);
                if index > MAX_MESSAGES || data_bytes > MAX_DATA_BYTES {
                    return Err(format!(
                        "{label}: more than {MAX_MESSAGES} messages or {} of message data, \
                         more than veer bag reads",
                        veer_input::human_bytes(MAX_DATA_BYTES)
                    ));
                }
                let Some(ch) = channels.get(&header.channel_id) else {
                    return Err(format!(
                        "{label}: not MCAP, or damaged: message {index} is on channel {}, \
                         which is not defined before it",
                        header.channel_id
                    ));
                };
                if ch.kind == Kind::Other {
                    continue;
                }
                let input = decode(ch, &data).map_err(|e| {
                    format!("{label}: {} message {}: {e}", ch.topic, header.sequence)
                })?;
                *replay.messages.entry(ch.topic.clone()).or_insert(0) += 1;
                if let Kind::Cmd(ty) = ch.kind {
                    replay.command_type.get_or_insert(ty);
                }
                if let Kind::Range { jazzy, .. } = ch.kind {
                    replay
                        .distro
                        .get_or_insert(if jazzy { "jazzy" } else { "humble" });
                }
                replay.hold(
                    Held {
                        log_time: header.log_time,
                        index,
                        input,
                    },
                    &ch.topic,
                )?;
            }
            _ => {}
        }
    }
    replay.finish()
}

/// What the channel `c` carries, checking an input topic's schema and encoding.
fn channel_info(
    params: &Params,
    c: &mcap::records::Channel,
    schemas: &HashMap<u16, SchemaInfo>,
    label: &str,
) -> Result<ChannelInfo, String> {
    let topic = c.topic.as_str();
    let range = params.range_topics.iter().position(|t| t == topic);
    let (expected, param): (&[&str], &str) = if range.is_some() {
        (&[RANGE_TYPE], "range_topics")
    } else if topic == params.odom_topic {
        (&[ODOM_TYPE], "odom_topic")
    } else if topic == params.cmd_in_topic {
        (&[ACKERMANN_TYPE, TWIST_TYPE], "cmd_in_topic")
    } else {
        return Ok(ChannelInfo {
            kind: Kind::Other,
            topic: String::new(),
        });
    };
    let schema = schemas.get(&c.schema_id);
    let found = schema.map(|s| s.name.as_str());
    if found.is_none_or(|f| !expected.contains(&f)) {
        let found = match (c.schema_id, found) {
            (0, _) => "no schema".to_string(),
            (_, Some(f)) => format!("schema `{}`", f.escape_debug()),
            (id, None) => format!("schema {id}, which is not defined before it"),
        };
        return Err(format!(
            "{label}: topic `{topic}` (parameter {param}) has {found}; expected `{}`",
            expected.join("` or `")
        ));
    }
    if c.message_encoding != "cdr" {
        return Err(format!(
            "{label}: topic `{topic}`: message encoding `{}`; expected `cdr`",
            c.message_encoding.escape_debug()
        ));
    }
    let kind = match (range, found) {
        (Some(index), _) => Kind::Range {
            index,
            jazzy: schema.is_some_and(|s| s.variance),
        },
        (None, Some(ODOM_TYPE)) => Kind::Odom,
        (None, Some(TWIST_TYPE)) => Kind::Cmd(CommandType::Twist),
        _ => Kind::Cmd(CommandType::Ackermann),
    };
    Ok(ChannelInfo {
        kind,
        topic: topic.to_string(),
    })
}

/// Decodes one input message of channel `ch`.
fn decode(ch: &ChannelInfo, data: &[u8]) -> Result<Decoded, String> {
    Ok(match ch.kind {
        Kind::Range { index, jazzy } => {
            let (min_m, max_m, range_m, stamp_s) = if jazzy {
                let r: RangeJazzy = from_cdr(data)?;
                let (a, b, c) = r.ranges();
                (a, b, c, r.header().stamp.as_s())
            } else {
                let r: RangeHumble = from_cdr(data)?;
                let (a, b, c) = r.ranges();
                (a, b, c, r.header().stamp.as_s())
            };
            Decoded::Range(
                index,
                RangeSample {
                    min_m,
                    max_m,
                    range_m,
                    stamp_s,
                },
            )
        }
        Kind::Odom => {
            let o: Odometry = from_cdr(data)?;
            Decoded::Odom(o.header.stamp.as_s(), o.twist.twist.linear.x)
        }
        Kind::Cmd(CommandType::Ackermann) => {
            let c: AckermannDriveStamped = from_cdr(data)?;
            Decoded::Cmd(Operator {
                steer_rad: c.drive.steering_angle as f64,
                speed_mps: c.drive.speed as f64,
                stamp_s: c.header.stamp.as_s(),
            })
        }
        Kind::Cmd(CommandType::Twist) => {
            let t: Twist = from_cdr(data)?;
            Decoded::Twist(t.linear.x, t.angular.z)
        }
        Kind::Other => return Err("not an input of the assist".into()),
    })
}

/// The replay: the inputs waiting for their turn, the segment being replayed, the score.
struct Replay<'a> {
    params: &'a Params,
    label: &'a str,
    clear_m: f64,
    period_ns: u64,
    gap_ns: u64,
    gap_s: f64,
    base: Base,
    waiting: BinaryHeap<Reverse<Held>>,
    held_max: usize,
    messages: BTreeMap<String, u64>,
    distro: Option<&'static str>,
    command_type: Option<CommandType>,
    /// The segment being replayed (None before the first input).
    segment: Option<Segment>,
    /// Log time of the first input replayed, ns.
    first_ns: Option<u64>,
    segments: u64,
    longest_gap_ns: u64,
    usable_range: bool,
    usable_odom: bool,
    usable_cmd: bool,
    cycles: u64,
    intervened: u64,
    min_range: Option<f64>,
    stops: u64,
    false_stops: u64,
    times: Vec<f64>,
}

/// One stretch of the log without a long gap, replayed by a filter of its own.
struct Segment {
    filter: Filter,
    /// The next cycle's log time, ns (None: past the end of u64's time).
    tick: Option<u64>,
    /// Log time of the latest input replayed, ns.
    last_ns: u64,
    /// Some while the assist brakes: the virtual base's speed, m/s.
    virtual_speed: Option<f64>,
    episode: Option<Episode>,
}

struct Episode {
    start_s: f64,
    near: bool,
    faulted: bool,
    stopped: bool,
}

impl<'a> Replay<'a> {
    fn new(params: &'a Params, clear_m: f64, label: &'a str) -> Result<Replay<'a>, String> {
        // The filter checks the parameters; the replay makes a new one for each segment.
        let filter = Filter::new(params)?;
        let gap_s = segment_gap_s(params, filter.watchdog_s());
        Ok(Replay {
            params,
            label,
            clear_m,
            period_ns: (1e9 / params.control_rate_hz).round().max(1.0) as u64,
            gap_ns: (gap_s * 1e9).round() as u64,
            gap_s,
            base: *filter.base(),
            waiting: BinaryHeap::new(),
            held_max: 0,
            messages: BTreeMap::new(),
            distro: None,
            command_type: None,
            segment: None,
            first_ns: None,
            segments: 0,
            longest_gap_ns: 0,
            usable_range: false,
            usable_odom: false,
            usable_cmd: false,
            cycles: 0,
            intervened: 0,
            min_range: None,
            stops: 0,
            false_stops: 0,
            times: Vec::new(),
        })
    }

    /// Takes an input in file order; replays the oldest waiting one when the window is full.
    fn hold(&mut self, held: Held, topic: &str) -> Result<(), String> {
        if let Some(s) = &self.segment
            && held.log_time < s.last_ns
        {
            return Err(format!(
                "{}: message {} of the file ({topic}, log time {} ns) is older than one \
                     already replayed (log time {} ns): more out of order than veer bag \
                     reorders ({REORDER_MESSAGES} inputs)",
                self.label, held.index, held.log_time, s.last_ns
            ));
        }
        self.waiting.push(Reverse(held));
        self.held_max = self.held_max.max(self.waiting.len());
        if self.waiting.len() >= REORDER_MESSAGES
            && let Some(Reverse(h)) = self.waiting.pop()
        {
            self.replay(h.log_time, h.input)?;
        }
        Ok(())
    }

    /// Replays one input at its log time: the cycles before it, then the input.
    fn replay(&mut self, t_ns: u64, input: Decoded) -> Result<(), String> {
        let last = self.segment.as_ref().map(|s| s.last_ns);
        match last {
            None => self.start(t_ns)?,
            Some(last) => {
                // The heap gives inputs in order, and `hold` refused older ones.
                let gap = t_ns.saturating_sub(last);
                self.longest_gap_ns = self.longest_gap_ns.max(gap);
                if gap > self.gap_ns {
                    self.end_segment()?;
                    self.start(t_ns)?;
                }
            }
        }
        while let Some(k) = self
            .segment
            .as_ref()
            .and_then(|s| s.tick)
            .filter(|k| *k < t_ns)
        {
            self.cycle(k)?;
        }
        self.apply(t_ns, input);
        Ok(())
    }

    fn start(&mut self, t_ns: u64) -> Result<(), String> {
        self.first_ns.get_or_insert(t_ns);
        self.segments += 1;
        self.segment = Some(Segment {
            filter: Filter::new(self.params)?,
            tick: Some(t_ns),
            last_ns: t_ns,
            virtual_speed: None,
            episode: None,
        });
        Ok(())
    }

    /// The cycles up to one period after the segment's last input.
    fn end_segment(&mut self) -> Result<(), String> {
        let Some(s) = &self.segment else {
            return Ok(());
        };
        let end = s.last_ns.saturating_add(self.period_ns);
        while let Some(k) = self
            .segment
            .as_ref()
            .and_then(|s| s.tick)
            .filter(|k| *k <= end)
        {
            self.cycle(k)?;
        }
        Ok(())
    }

    fn apply(&mut self, t_ns: u64, input: Decoded) {
        let base = self.base;
        let Some(s) = self.segment.as_mut() else {
            return;
        };
        s.last_ns = t_ns;
        let filter = &mut s.filter;
        match input {
            Decoded::Range(i, r) => {
                if r.range_m.is_finite() && r.range_m >= 0.0 && r.range_m <= r.max_m {
                    let d = r.range_m as f64;
                    self.min_range = Some(self.min_range.map_or(d, |m| m.min(d)));
                }
                self.usable_range |= !matches!(
                    reading_of_range(r.min_m, r.max_m, r.range_m),
                    Reading::Fault(_)
                );
                filter.range(i, r);
            }
            // While the virtual base brakes, its speed stands in for the recorded one.
            Decoded::Odom(stamp, v) => {
                self.usable_odom |= v.is_finite();
                match s.virtual_speed {
                    Some(vv) => filter.odometry(stamp, vv),
                    None => filter.odometry(stamp, v),
                }
            }
            Decoded::Cmd(op) => {
                self.usable_cmd |= op.speed_mps.is_finite() && op.steer_rad.is_finite();
                filter.operator(op);
            }
            Decoded::Twist(v, w) => {
                self.usable_cmd |= v.is_finite() && w.is_finite();
                filter.operator(Operator {
                    steer_rad: base.steer_of_twist_rad(v, w),
                    speed_mps: v,
                    stamp_s: t_ns as f64 * 1e-9,
                });
            }
        }
    }

    /// One control cycle at log time `tick` ns, scored.
    fn cycle(&mut self, tick: u64) -> Result<(), String> {
        let clear_m = self.clear_m;
        let period_ns = self.period_ns;
        let Some(s) = self.segment.as_mut() else {
            return Ok(());
        };
        s.tick = tick.checked_add(period_ns);
        self.cycles += 1;
        if self.cycles > MAX_CYCLES {
            return Err(format!(
                "{}: more than {MAX_CYCLES} control cycles at {} Hz, more than veer bag replays",
                self.label, self.params.control_rate_hz
            ));
        }
        let filter = &mut s.filter;
        let now_s = tick as f64 * 1e-9;
        let c = filter.step(now_s, true);
        let (brake_n, active) = (filter.output().brake_n, filter.output().active);
        let braking = brake_n > 0.0
            || active.contains(Active::WATCHDOG)
            || active.contains(Active::FAULT_STOP);
        if (c.steer_rad - c.operator.steer_rad).abs() > 1e-3
            || c.speed_mps < c.operator.speed_mps - 1e-3
        {
            self.intervened += 1;
        }
        // The ideal base: while braking, the speed is last period's set-point.
        s.virtual_speed = if braking { Some(c.speed_mps) } else { None };
        if let Some(v) = s.virtual_speed {
            // The next odometry the filter sees is the base's.
            filter.odometry(now_s, v);
        }
        let near = filter
            .readings()
            .iter()
            .filter_map(|r| r.distance_m())
            .any(|d| d < clear_m);
        let faulted = active.contains(Active::WATCHDOG)
            || active.contains(Active::FAULT_STOP)
            || active.contains(Active::SPEED_INVALID);
        let asking = c.operator.speed_mps.abs() > REST_MPS;
        match (&mut s.episode, braking && asking) {
            (None, true) => {
                s.episode = Some(Episode {
                    start_s: now_s,
                    near,
                    faulted,
                    stopped: false,
                });
            }
            (Some(e), true) => {
                e.near |= near;
                e.faulted |= faulted;
                if !e.stopped && c.speed_mps.abs() < REST_MPS {
                    e.stopped = true;
                    self.stops += 1;
                    self.times.push(now_s - e.start_s);
                    if !e.near && !e.faulted {
                        self.false_stops += 1;
                    }
                }
            }
            (Some(_), false) => s.episode = None,
            (None, false) => {}
        }
        Ok(())
    }

    /// Replays what still waits, ends the last segment, and scores the bag.
    fn finish(mut self) -> Result<BagScore, String> {
        while let Some(Reverse(h)) = self.waiting.pop() {
            self.replay(h.log_time, h.input)?;
        }
        self.end_segment()?;
        let label = self.label;
        let command_type = self.command_type.ok_or_else(|| {
            format!(
                "{label}: no operator command on `{}` (parameter cmd_in_topic)",
                self.params.cmd_in_topic
            )
        })?;
        let unscorable = |what: String| format!("{label}: unscorable, {what}: nothing to score");
        if !self.usable_cmd {
            return Err(unscorable(format!(
                "every operator command on `{}` is NaN or infinite",
                self.params.cmd_in_topic
            )));
        }
        if !self.messages.contains_key(&self.params.odom_topic) {
            return Err(unscorable(format!(
                "no odometry on `{}` (parameter odom_topic)",
                self.params.odom_topic
            )));
        }
        if !self.usable_odom {
            return Err(unscorable(format!(
                "every odometry speed on `{}` is NaN or infinite",
                self.params.odom_topic
            )));
        }
        if !self.usable_range {
            let topics = self.params.range_topics.join("`, `");
            return Err(unscorable(
                if self
                    .params
                    .range_topics
                    .iter()
                    .any(|t| self.messages.contains_key(t))
                {
                    format!("every range on `{topics}` is NaN or a fault")
                } else {
                    format!("no range on `{topics}` (parameter range_topics)")
                },
            ));
        }
        let last_ns = self.segment.as_ref().map_or(0, |s| s.last_ns);
        let first_ns = self.first_ns.unwrap_or(last_ns);
        let times = &self.times;
        let n = times.len() as f64;
        let (stops, false_stops, cycles) = (self.stops, self.false_stops, self.cycles);
        Ok(BagScore {
            file: label.to_string(),
            distro: self.distro.unwrap_or("jazzy").to_string(),
            command_type: match command_type {
                CommandType::Ackermann => "ackermann".into(),
                CommandType::Twist => "twist".into(),
            },
            messages: self.messages,
            cycles,
            duration_s: last_ns.saturating_sub(first_ns) as f64 * 1e-9,
            segments: self.segments,
            longest_gap_s: self.longest_gap_ns as f64 * 1e-9,
            segment_gap_s: self.gap_s,
            min_range_m: self.min_range,
            stops,
            false_stops,
            false_stop_share: (stops > 0).then(|| false_stops as f64 / stops as f64),
            time_to_stop_mean_s: (n > 0.0).then(|| times.iter().sum::<f64>() / n),
            time_to_stop_max_s: times.iter().copied().reduce(f64::max),
            clear_m: self.clear_m,
            intervention_share: if cycles == 0 {
                0.0
            } else {
                self.intervened as f64 / cycles as f64
            },
            messages_held_max: self.held_max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{AckermannDrive, Header};
    use crate::node::types;
    use crate::record::Recorder;

    /// A bag at 100 Hz: four ranges (`range_at(t)`), odometry at 0.4 m/s, and the operator
    /// pushing 0.5 m/s after 0.3 s of neutral stick, its commands ending at `cmd_until_s`.
    fn bag(path: &Path, range_at: impl Fn(f64) -> f32, cmd_until_s: f64) {
        let mut r = Recorder::create(path, crate::msg::Distro::Jazzy).unwrap();
        let t0 = 1000.0;
        for k in 0..300 {
            let t = t0 + k as f64 * 0.01;
            for (i, name) in ["lf", "lr", "rf", "rr"].iter().enumerate() {
                let m = RangeJazzy::infrared(Header::at(t, name), 0.05, 0.1, 0.8, range_at(t - t0));
                r.write(&Params::default().range_topics[i], types::RANGE, t, &m)
                    .unwrap();
            }
            let mut o = Odometry {
                header: Header::at(t, "odom"),
                ..Odometry::default()
            };
            o.twist.twist.linear.x = if t - t0 < 0.3 { 0.0 } else { 0.4 };
            r.write("/odom", types::ODOMETRY, t, &o).unwrap();
            if t - t0 <= cmd_until_s {
                let c = AckermannDriveStamped {
                    header: Header::at(t, "base_link"),
                    drive: AckermannDrive {
                        speed: if t - t0 < 0.3 { 0.0 } else { 0.5 },
                        ..AckermannDrive::default()
                    },
                };
                r.write("/cmd_in", types::ACKERMANN, t, &c).unwrap();
            }
        }
        r.finish().unwrap();
    }

    fn params(preset: &str) -> Params {
        Params {
            assist_preset: preset.into(),
            ..Params::default()
        }
    }

    #[test]
    fn walls_closing_in_bring_the_base_to_rest_and_are_not_false_stops() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("walls.mcap");
        // Free space for 1 s, then walls 0.11 m from every sensor.
        bag(&path, |t| if t < 1.0 { f32::INFINITY } else { 0.11 }, 10.0);
        // Table 1 as printed brakes at least the full push at the minimum range.
        let s = score(&path, &params("paper-table1"), 0.3).unwrap();
        assert_eq!(s.distro, "jazzy");
        assert_eq!(s.command_type, "ackermann");
        assert_eq!(s.messages["/cmd_in"], 300);
        assert!((s.min_range_m.unwrap() - 0.11).abs() < 1e-6);
        assert_eq!(s.stops, 1, "{s:?}");
        assert_eq!(s.false_stops, 0);
        // 0.4 m/s at no more than the 3 N brake limit on 1.33 kg: at least 0.17 s.
        let t = s.time_to_stop_max_s.unwrap();
        assert!((0.4 / (3.0 / 1.33) - 0.011..2.0).contains(&t), "{t}");
        assert!(s.intervention_share > 0.0);
        // The same stop with a 5 cm clearance asked for: nothing was that near, so false.
        let s = score(&path, &params("paper-table1"), 0.05).unwrap();
        assert_eq!(
            (s.stops, s.false_stops, s.false_stop_share),
            (1, 1, Some(1.0))
        );
    }

    #[test]
    fn free_space_is_left_alone_and_a_lost_command_stops_with_a_reason() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("free.mcap");
        bag(&path, |_| f32::INFINITY, 10.0);
        let s = score(&path, &Params::default(), 0.3).unwrap();
        assert_eq!(s.stops, 0, "{s:?}");
        assert_eq!(s.min_range_m, None);
        assert_eq!(s.time_to_stop_mean_s, None);
        // Commands end at 1.5 s: the watchdog brakes to rest, a stop that is not false.
        let path = dir.path().join("lost.mcap");
        bag(&path, |_| f32::INFINITY, 1.5);
        let s = score(&path, &Params::default(), 0.3).unwrap();
        assert_eq!((s.stops, s.false_stops), (1, 0), "{s:?}");
    }

    /// A bag written straight through the `mcap` writer, each message at a log time of its
    /// own (ns), in the order written; zstd chunks of up to `chunk_bytes`.
    struct RawBag {
        w: mcap::Writer<std::io::BufWriter<std::fs::File>>,
        channels: BTreeMap<String, u16>,
        sequence: u32,
    }

    impl RawBag {
        fn create(path: &Path, chunk_bytes: u64) -> RawBag {
            let options = mcap::WriteOptions::new()
                .profile("ros2")
                .compression(Some(mcap::Compression::Zstd))
                .chunk_size(Some(chunk_bytes))
                // Indexes are for seeking readers; veer bag reads straight through.
                .emit_message_indexes(false);
            let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
            RawBag {
                w: mcap::Writer::with_options(file, options).unwrap(),
                channels: BTreeMap::new(),
                sequence: 0,
            }
        }

        fn put<M: Serialize>(&mut self, topic: &str, ty: (&str, &str), log_ns: u64, msg: &M) {
            let key = format!("{topic} {}/{}", ty.0, ty.1);
            let id = match self.channels.get(&key) {
                Some(id) => *id,
                None => {
                    let text = crate::record::schema(ty, crate::msg::Distro::Jazzy).unwrap();
                    let name = format!("{}/msg/{}", ty.0, ty.1);
                    let schema = self
                        .w
                        .add_schema(&name, "ros2msg", text.as_bytes())
                        .unwrap();
                    let id = self
                        .w
                        .add_channel(schema, topic, "cdr", &BTreeMap::new())
                        .unwrap();
                    self.channels.insert(key, id);
                    id
                }
            };
            self.sequence += 1;
            let header = mcap::records::MessageHeader {
                channel_id: id,
                sequence: self.sequence,
                log_time: log_ns,
                publish_time: log_ns,
            };
            let data = crate::msg::cdr_bytes(msg).unwrap();
            self.w.write_to_known_channel(&header, &data).unwrap();
        }

        fn finish(mut self) {
            self.w.finish().unwrap();
        }
    }

    /// One input of [`scene`].
    enum Input {
        Range(usize, RangeJazzy),
        Odom(Box<Odometry>),
        Cmd(AckermannDriveStamped),
    }

    /// The inputs of `bag` as a list: 3 s at 100 Hz from stamp `t0_s`, four ranges, the
    /// odometry at `odom_mps` after 0.3 s (none if None), the operator asking `cmd_mps`
    /// after 0.3 s of neutral stick.
    fn scene(
        t0_s: f64,
        range_at: impl Fn(f64) -> f32,
        odom_mps: Option<f64>,
        cmd_mps: f32,
    ) -> Vec<Timed> {
        let mut out = Vec::new();
        for k in 0..300 {
            let dt = k as f64 * 0.01;
            let t = t0_s + dt;
            for (i, name) in ["lf", "lr", "rf", "rr"].iter().enumerate() {
                let m = RangeJazzy::infrared(Header::at(t, name), 0.05, 0.1, 0.8, range_at(dt));
                out.push(Timed {
                    dt,
                    t,
                    input: Input::Range(i, m),
                });
            }
            if let Some(v) = odom_mps {
                let mut o = Odometry {
                    header: Header::at(t, "odom"),
                    ..Odometry::default()
                };
                // Neutral (0, or NaN in an all-NaN bag) for 0.3 s first.
                o.twist.twist.linear.x = if dt < 0.3 { 0.0 * v } else { v };
                out.push(Timed {
                    dt,
                    t,
                    input: Input::Odom(Box::new(o)),
                });
            }
            let c = AckermannDriveStamped {
                header: Header::at(t, "base_link"),
                drive: AckermannDrive {
                    speed: if dt < 0.3 { 0.0 * cmd_mps } else { cmd_mps },
                    ..AckermannDrive::default()
                },
            };
            out.push(Timed {
                dt,
                t,
                input: Input::Cmd(c),
            });
        }
        out
    }

    /// An input of [`scene`]: its offset from the scene's start and its stamp, s.
    struct Timed {
        dt: f64,
        t: f64,
        input: Input,
    }

    /// Writes `input` at log time `at` ns.
    fn put_one(b: &mut RawBag, at: u64, input: &Input) {
        let p = Params::default();
        match input {
            Input::Range(i, m) => b.put(&p.range_topics[*i], types::RANGE, at, m),
            Input::Odom(o) => b.put(&p.odom_topic, types::ODOMETRY, at, o.as_ref()),
            Input::Cmd(c) => b.put(&p.cmd_in_topic, types::ACKERMANN, at, c),
        }
    }

    /// Writes `inputs` at log time `log0_ns` plus each one's offset.
    fn put_all(b: &mut RawBag, log0_ns: u64, inputs: &[Timed]) {
        for i in inputs {
            put_one(b, log0_ns + (i.dt * 1e9).round() as u64, &i.input);
        }
    }

    fn walls(t: f64) -> f32 {
        if t < 1.0 { f32::INFINITY } else { 0.11 }
    }

    #[test]
    fn a_raw_bag_in_order_or_reversed_scores_as_the_recorded_one() {
        let dir = tempfile::tempdir().unwrap();
        let recorded = dir.path().join("walls.mcap");
        bag(&recorded, walls, 10.0);
        let want = score(&recorded, &params("paper-table1"), 0.3).unwrap();
        assert_eq!((want.segments, want.cycles), (1, 301), "{want:?}");
        assert!((want.longest_gap_s - 0.01).abs() < 1e-9);
        // The same inputs straight through the writer, in order, then last first: the
        // window puts them back in log-time order, as a sort of the whole bag did.
        let inputs = scene(1000.0, walls, Some(0.4), 0.5);
        for (name, reversed) in [("forward.mcap", false), ("reversed.mcap", true)] {
            let path = dir.path().join(name);
            let mut b = RawBag::create(&path, 1 << 20);
            let mut order: Vec<_> = inputs.iter().collect();
            if reversed {
                order.reverse();
            }
            for i in order {
                // The log time as the recorder writes it.
                put_one(&mut b, (i.t * 1e9) as u64, &i.input);
            }
            b.finish();
            let got = score(&path, &params("paper-table1"), 0.3).unwrap();
            assert_eq!(
                BagScore {
                    file: want.file.clone(),
                    messages_held_max: want.messages_held_max,
                    ..got
                },
                want,
                "{name}"
            );
        }
    }

    #[test]
    fn a_gap_of_2_pow_62_ns_ends_a_segment_and_costs_no_cycles() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gap.mcap");
        let mut b = RawBag::create(&path, 1 << 20);
        let log0 = 1_000_000_000_000u64;
        put_all(
            &mut b,
            log0,
            &scene(1000.0, |_| f32::INFINITY, Some(0.4), 0.5),
        );
        put_all(
            &mut b,
            log0 + (1 << 62),
            &scene(1000.0, |_| f32::INFINITY, Some(0.4), 0.5),
        );
        b.finish();
        let s = score(&path, &Params::default(), 0.3).unwrap();
        // Two segments of 3 s, each replayed to one period after its last input.
        assert_eq!((s.segments, s.cycles), (2, 2 * 301), "{s:?}");
        assert_eq!(s.messages["/cmd_in"], 600);
        let gap_s = ((1u64 << 62) - 2_990_000_000) as f64 * 1e-9;
        assert!(
            (s.longest_gap_s - gap_s).abs() < 1e-3,
            "{}",
            s.longest_gap_s
        );
        assert!(s.segment_gap_s >= SEGMENT_GAP_MIN_S);
        // The first segment alone is the free-space bag: no stop. The second one's stamps
        // (2038 at most) are stale against its log time: braking with a reason, not false.
        assert_eq!(s.false_stops, 0, "{s:?}");
    }

    #[test]
    fn log_times_up_to_the_last_nanosecond_of_u64_replay_without_overflow() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("late.mcap");
        let mut b = RawBag::create(&path, 1 << 20);
        // The last input at u64::MAX itself.
        put_all(
            &mut b,
            u64::MAX - 2_990_000_000,
            &scene(1000.0, walls, Some(0.4), 0.5),
        );
        b.finish();
        let s = score(&path, &Params::default(), 0.3).unwrap();
        // A cycle at each input's time; the one a period after the last is past u64.
        assert_eq!((s.segments, s.cycles), (1, 300), "{s:?}");
        assert!((s.duration_s - 2.99).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn an_input_older_than_the_window_is_refused_by_its_place_and_log_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("late.mcap");
        let mut b = RawBag::create(&path, 1 << 24);
        let m = RangeJazzy::infrared(Header::at(10.0, "lf"), 0.05, 0.1, 0.8, 0.3);
        for _ in 0..REORDER_MESSAGES {
            b.put("/range/lf", types::RANGE, 10_000_000_000, &m);
        }
        b.put("/range/lf", types::RANGE, 1_000_000_000, &m);
        b.finish();
        let e = score(&path, &Params::default(), 0.3).unwrap_err();
        let place = format!("message {} of the file", REORDER_MESSAGES + 1);
        assert!(e.contains(&place), "{e}");
        assert!(e.contains("log time 1000000000 ns"), "{e}");
    }

    #[test]
    fn a_zstd_chunk_of_many_tiny_messages_is_streamed_through_a_bounded_window() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("many.mcap");
        // One chunk: every message below in a single zstd chunk of a few hundred KB.
        let mut b = RawBag::create(&path, 1 << 30);
        let log0 = 1_000_000_000_000u64;
        put_all(&mut b, log0, &scene(1000.0, walls, Some(0.4), 0.5));
        let n = 8 * REORDER_MESSAGES;
        let m = RangeJazzy::infrared(Header::at(1003.0, "lf"), 0.05, 0.1, 0.8, 0.5);
        for _ in 0..n {
            b.put("/range/lf", types::RANGE, log0 + 2_995_000_000, &m);
        }
        b.finish();
        let bytes = std::fs::metadata(&path).unwrap().len();
        assert!(bytes < 1 << 20, "{bytes} bytes");
        let s = score(&path, &params("paper-table1"), 0.3).unwrap();
        assert_eq!(s.messages["/range/lf"], 300 + n as u64);
        assert!(
            s.messages_held_max <= REORDER_MESSAGES,
            "{} held",
            s.messages_held_max
        );
        assert_eq!((s.stops, s.segments), (1, 1), "{s:?}");
    }

    #[test]
    fn an_input_topic_with_another_type_is_refused_naming_both() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("odom-on-range.mcap");
        let mut b = RawBag::create(&path, 1 << 20);
        put_all(
            &mut b,
            1_000_000_000_000,
            &scene(1000.0, walls, Some(0.4), 0.5),
        );
        b.put(
            "/range/rr",
            types::ODOMETRY,
            1_000_000_000_000,
            &Odometry::default(),
        );
        b.finish();
        let e = score(&path, &Params::default(), 0.3).unwrap_err();
        assert!(
            e.contains("topic `/range/rr` (parameter range_topics) has schema `nav_msgs/msg/Odometry`; expected `sensor_msgs/msg/Range`"),
            "{e}"
        );
        // A Range where the commands are expected.
        let path = dir.path().join("range-on-cmd.mcap");
        let mut b = RawBag::create(&path, 1 << 20);
        let m = RangeJazzy::infrared(Header::at(1.0, "lf"), 0.05, 0.1, 0.8, 0.3);
        b.put("/cmd_in", types::RANGE, 1_000_000_000, &m);
        b.finish();
        let e = score(&path, &Params::default(), 0.3).unwrap_err();
        assert!(e.contains("topic `/cmd_in` (parameter cmd_in_topic) has schema `sensor_msgs/msg/Range`; expected `ackermann_msgs/msg/AckermannDriveStamped` or `geometry_msgs/msg/Twist`"), "{e}");
    }

    #[test]
    fn a_bag_without_one_usable_input_of_each_kind_is_unscorable() {
        let dir = tempfile::tempdir().unwrap();
        let cases: [(&str, Vec<Timed>, &str); 5] = [
            (
                "all-nan",
                scene(1000.0, |_| f32::NAN, Some(f64::NAN), f32::NAN),
                "every operator command on `/cmd_in` is NaN or infinite",
            ),
            (
                "nan-ranges",
                scene(1000.0, |_| f32::NAN, Some(0.4), 0.5),
                "every range on `/range/lf`, `/range/lr`, `/range/rf`, `/range/rr` is NaN or a fault",
            ),
            (
                "nan-odom",
                scene(1000.0, walls, Some(f64::NAN), 0.5),
                "every odometry speed on `/odom` is NaN or infinite",
            ),
            (
                "no-odom",
                scene(1000.0, walls, None, 0.5),
                "no odometry on `/odom` (parameter odom_topic)",
            ),
            (
                "no-ranges",
                scene(1000.0, walls, Some(0.4), 0.5)
                    .into_iter()
                    .filter(|i| !matches!(i.input, Input::Range(..)))
                    .collect(),
                "no range on `/range/lf`",
            ),
        ];
        for (name, inputs, why) in cases {
            let path = dir.path().join(format!("{name}.mcap"));
            let mut b = RawBag::create(&path, 1 << 20);
            put_all(&mut b, 1_000_000_000_000, &inputs);
            b.finish();
            let e = score(&path, &Params::default(), 0.3).unwrap_err();
            assert!(e.contains("unscorable") && e.contains(why), "{name}: {e}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_refused_before_it_is_read_and_a_huge_record_is_refused_unread() {
        let e = score(Path::new("/dev/zero"), &Params::default(), 0.3).unwrap_err();
        assert!(e.contains("/dev/zero: is a device"), "{e}");
        // The magic, then a header record claiming 1 TiB.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.mcap");
        let mut bytes = b"\x89MCAP0\r\n".to_vec();
        bytes.push(op::HEADER);
        bytes.extend_from_slice(&(1u64 << 40).to_le_bytes());
        bytes.extend_from_slice(&[0; 64]);
        std::fs::write(&path, bytes).unwrap();
        let e = score(&path, &Params::default(), 0.3).unwrap_err();
        assert!(
            e.contains("a record of 1099511627776 bytes, more than veer bag reads (64 MiB)"),
            "{e}"
        );
    }

    #[test]
    fn a_bag_without_commands_or_not_mcap_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.mcap");
        std::fs::write(&path, b"not a bag").unwrap();
        let e = score(&path, &Params::default(), 0.3).unwrap_err();
        assert!(e.contains("x.mcap: not MCAP"), "{e}");
        let mut r = Recorder::create(&path, crate::msg::Distro::Jazzy).unwrap();
        let m = RangeJazzy::infrared(Header::at(1.0, "lf"), 0.05, 0.1, 0.8, 0.3);
        r.write("/range/lf", types::RANGE, 1.0, &m).unwrap();
        r.finish().unwrap();
        let e = score(&path, &Params::default(), 0.3).unwrap_err();
        assert!(e.contains("no operator command on `/cmd_in`"), "{e}");
        assert!(
            score(&path, &Params::default(), 0.0)
                .unwrap_err()
                .starts_with("--clear-m")
        );
    }
}
