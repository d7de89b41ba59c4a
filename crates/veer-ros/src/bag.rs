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

use crate::filter::{Filter, Operator, RangeSample};
use crate::msg::{
    AckermannDriveStamped, Odometry, RangeHumble, RangeJazzy, RangeMessage, Twist, from_cdr,
};
use crate::params::{CommandType, Params};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use veer_assist::Active;

/// The largest bag `veer bag` reads, bytes (it is read into memory).
pub const MAX_BAG_BYTES: u64 = 4 << 30;

/// Speed below which the base counts as at rest, m/s.
pub const REST_MPS: f64 = 0.01;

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
}

enum Decoded {
    Range(usize, RangeSample),
    /// Stamp, s; forward speed, m/s.
    Odom(f64, f64),
    Cmd(Operator),
    /// Speed, m/s; yaw rate, rad/s (no stamp: the log time stands in).
    Twist(f64, f64),
}

/// Replays the bag at `path` through the filter the parameters describe.
///
/// # Errors
/// The file cannot be read or is not MCAP, a topic's schema is not what the node uses, a
/// message does not decode (naming the topic and its sequence), or the bag has none of the
/// operator's commands.
pub fn score(path: &Path, params: &Params, clear_m: f64) -> Result<BagScore, String> {
    let label = path.display().to_string();
    if !(clear_m.is_finite() && clear_m > 0.0) {
        return Err(format!(
            "--clear-m: must be a positive distance in metres (got {clear_m})"
        ));
    }
    let size = std::fs::metadata(path)
        .map_err(|e| format!("{label}: {e}"))?
        .len();
    if size > MAX_BAG_BYTES {
        return Err(format!(
            "{label}: {size} bytes, more than veer bag reads ({MAX_BAG_BYTES})"
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("{label}: {e}"))?;
    let stream = mcap::MessageStream::new(&bytes)
        .map_err(|e| format!("{label}: not MCAP, or damaged: {e}"))?;
    let mut distro = None;
    let mut command_type = None;
    let mut decoded: Vec<(u64, Decoded)> = Vec::new();
    let mut messages = BTreeMap::new();
    for m in stream {
        let m = m.map_err(|e| format!("{label}: not MCAP, or damaged: {e}"))?;
        let topic = m.channel.topic.as_str();
        let schema = m.channel.schema.as_ref();
        let schema_name = schema.map_or("", |s| s.name.as_str());
        let bad = |e: String| format!("{label}: {topic} message {}: {e}", m.sequence);
        let d = if let Some(i) = params.range_topics.iter().position(|t| t == topic) {
            let jazzy = schema
                .is_some_and(|s| String::from_utf8_lossy(&s.data).contains("float32 variance"));
            distro.get_or_insert(if jazzy { "jazzy" } else { "humble" });
            let (min_m, max_m, range_m, stamp_s) = if jazzy {
                let r: RangeJazzy = from_cdr(&m.data).map_err(bad)?;
                let (a, b, c) = r.ranges();
                (a, b, c, r.header().stamp.as_s())
            } else {
                let r: RangeHumble = from_cdr(&m.data).map_err(bad)?;
                let (a, b, c) = r.ranges();
                (a, b, c, r.header().stamp.as_s())
            };
            Decoded::Range(
                i,
                RangeSample {
                    min_m,
                    max_m,
                    range_m,
                    stamp_s,
                },
            )
        } else if topic == params.odom_topic {
            let o: Odometry = from_cdr(&m.data).map_err(bad)?;
            Decoded::Odom(o.header.stamp.as_s(), o.twist.twist.linear.x)
        } else if topic == params.cmd_in_topic {
            let ty = if schema_name.ends_with("Twist") {
                CommandType::Twist
            } else if schema_name.ends_with("AckermannDriveStamped") {
                CommandType::Ackermann
            } else {
                return Err(format!(
                    "{label}: {topic}: schema `{schema_name}` is neither AckermannDriveStamped nor Twist"
                ));
            };
            command_type.get_or_insert(ty);
            match ty {
                CommandType::Ackermann => {
                    let c: AckermannDriveStamped = from_cdr(&m.data).map_err(bad)?;
                    Decoded::Cmd(Operator {
                        steer_rad: c.drive.steering_angle as f64,
                        speed_mps: c.drive.speed as f64,
                        stamp_s: c.header.stamp.as_s(),
                    })
                }
                CommandType::Twist => {
                    let t: Twist = from_cdr(&m.data).map_err(bad)?;
                    Decoded::Twist(t.linear.x, t.angular.z)
                }
            }
        } else {
            continue;
        };
        *messages.entry(topic.to_string()).or_insert(0u64) += 1;
        decoded.push((m.log_time, d));
    }
    let command_type = command_type.ok_or_else(|| {
        format!(
            "{label}: no operator command on `{}` (parameter cmd_in_topic)",
            params.cmd_in_topic
        )
    })?;
    let mut params = params.clone();
    params.command_type = command_type;
    let mut filter = Filter::new(&params)?;
    let base = *filter.base();
    decoded.sort_by_key(|(t, _)| *t);
    let t0 = decoded.first().map_or(0, |(t, _)| *t);
    let t1 = decoded.last().map_or(0, |(t, _)| *t);
    let period_ns = (1e9 / params.control_rate_hz).round().max(1.0) as u64;

    let mut cycles = 0u64;
    let mut intervened = 0u64;
    let mut min_range: Option<f64> = None;
    let mut virtual_speed: Option<f64> = None; // Some while the assist brakes
    let mut episode: Option<Episode> = None;
    let (mut stops, mut false_stops) = (0u64, 0u64);
    let mut times = Vec::new();
    let mut next = 0usize;
    let mut tick = t0;
    while tick <= t1 + period_ns {
        while next < decoded.len() && decoded[next].0 <= tick {
            match &decoded[next].1 {
                Decoded::Range(i, s) => {
                    if s.range_m.is_finite() && s.range_m >= 0.0 && s.range_m <= s.max_m {
                        let r = s.range_m as f64;
                        min_range = Some(min_range.map_or(r, |m| m.min(r)));
                    }
                    filter.range(*i, *s);
                }
                // While the virtual base brakes, its speed stands in for the recorded one.
                Decoded::Odom(stamp, v) => match virtual_speed {
                    Some(vv) => filter.odometry(*stamp, vv),
                    None => filter.odometry(*stamp, *v),
                },
                Decoded::Cmd(op) => filter.operator(*op),
                Decoded::Twist(v, w) => filter.operator(Operator {
                    steer_rad: base.steer_of_twist_rad(*v, *w),
                    speed_mps: *v,
                    stamp_s: decoded[next].0 as f64 * 1e-9,
                }),
            }
            next += 1;
        }
        let now_s = tick as f64 * 1e-9;
        let c = filter.step(now_s, true);
        cycles += 1;
        let (brake_n, active) = (filter.output().brake_n, filter.output().active);
        let braking = brake_n > 0.0
            || active.contains(Active::WATCHDOG)
            || active.contains(Active::FAULT_STOP);
        if (c.steer_rad - c.operator.steer_rad).abs() > 1e-3
            || c.speed_mps < c.operator.speed_mps - 1e-3
        {
            intervened += 1;
        }
        // The ideal base: while braking, the speed is last period's set-point.
        virtual_speed = if braking { Some(c.speed_mps) } else { None };
        if let Some(v) = virtual_speed {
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
        match (&mut episode, braking && asking) {
            (None, true) => {
                episode = Some(Episode {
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
                    stops += 1;
                    times.push(now_s - e.start_s);
                    if !e.near && !e.faulted {
                        false_stops += 1;
                    }
                }
            }
            (Some(_), false) => episode = None,
            (None, false) => {}
        }
        tick += period_ns;
    }
    let n = times.len() as f64;
    Ok(BagScore {
        file: label,
        distro: distro.unwrap_or("jazzy").to_string(),
        command_type: match command_type {
            CommandType::Ackermann => "ackermann".into(),
            CommandType::Twist => "twist".into(),
        },
        messages,
        cycles,
        duration_s: (t1 - t0) as f64 * 1e-9,
        min_range_m: min_range,
        stops,
        false_stops,
        false_stop_share: (stops > 0).then(|| false_stops as f64 / stops as f64),
        time_to_stop_mean_s: (n > 0.0).then(|| times.iter().sum::<f64>() / n),
        time_to_stop_max_s: times.iter().copied().reduce(f64::max),
        clear_m,
        intervention_share: if cycles == 0 {
            0.0
        } else {
            intervened as f64 / cycles as f64
        },
    })
}

struct Episode {
    start_s: f64,
    near: bool,
    faulted: bool,
    stopped: bool,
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
