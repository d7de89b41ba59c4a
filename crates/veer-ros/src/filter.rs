//! One control cycle of `veer ros`, without the middleware: the newest input of each
//! source goes in, the assist steps once, the filtered command and the state come out. The
//! live node ([`crate::node`]) and the offline bag replay ([`crate::bag`]) both drive it, so
//! a bag scores exactly what the node would have commanded.

use crate::mapping::Base;
use crate::msg::{AssistState, DiagnosticArray, DiagnosticStatus, Header, KeyValue, level};
use crate::params::Params;
use veer_assist::{
    Active, Assist, AssistOutput, FaultKind, OperatorCommand, Reading, SensorConfig, SensorStatus,
};

/// The newest operator command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Operator {
    /// Wheel angle, rad, positive left.
    pub steer_rad: f64,
    /// Speed request, m/s.
    pub speed_mps: f64,
    /// Stamp, s (the clock of the other stamps).
    pub stamp_s: f64,
}

/// One sensor's newest range message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeSample {
    /// `min_range`, `max_range`, `range`, m.
    pub min_m: f32,
    /// See `min_m`.
    pub max_m: f32,
    /// See `min_m`.
    pub range_m: f32,
    /// Stamp, s.
    pub stamp_s: f64,
}

/// What one cycle commands.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    /// Wheel angle, rad.
    pub steer_rad: f64,
    /// Speed set-point, m/s.
    pub speed_mps: f64,
    /// The operator's command that went in (zero speed and `-inf` stamp before the first).
    pub operator: Operator,
    /// The measured speed used, m/s (NaN: none fresh).
    pub odometry_mps: f64,
}

/// Classifies a `sensor_msgs/Range` value as veer reads it (REP 117): `+inf` nothing in
/// range, `-inf` nearer than the minimum (read as the minimum range), beyond `max_range`
/// nothing, NaN and other negatives faults.
pub fn reading_of_range(min_m: f32, max_m: f32, range_m: f32) -> Reading {
    let r = range_m as f64;
    if r == f64::NEG_INFINITY {
        return Reading::Distance((min_m as f64).max(0.0));
    }
    if r.is_finite() && max_m.is_finite() && r > max_m as f64 {
        return Reading::NoReturn;
    }
    Reading::from_distance_m(r)
}

/// The names of the flags set in `a`.
pub fn active_names(a: Active) -> Vec<String> {
    a.names().map(str::to_string).collect()
}

fn status_name(s: SensorStatus) -> String {
    match s {
        SensorStatus::Fault(k) => format!("fault: {}", fault_name(k)),
        other => other.name().to_string(),
    }
}

fn fault_name(k: FaultKind) -> &'static str {
    match k {
        FaultKind::Stale => "stale",
        FaultKind::NonFinite => "non-finite",
        FaultKind::Negative => "negative",
        FaultKind::Hardware => "hardware",
        FaultKind::Missing => "missing",
        _ => "other",
    }
}

/// The assist between ROS messages.
pub struct Filter {
    params: Params,
    assist: Assist<4>,
    base: Base,
    sensors: Vec<SensorConfig>,
    ranges: [Option<RangeSample>; 4],
    odometry: Option<(f64, f64)>,
    operator: Option<Operator>,
    readings: [Reading; 4],
    out: AssistOutput<4>,
}

impl Filter {
    /// The filter the parameters describe.
    ///
    /// # Errors
    /// Parameters that fail their checks, or a preset the assist refuses.
    pub fn new(params: &Params) -> Result<Filter, String> {
        params
            .check()
            .map_err(|(k, e)| format!("parameter {k}: {e}"))?;
        let preset = veer_presets::by_name(&params.assist_preset).ok_or_else(|| {
            format!(
                "parameter assist_preset: unknown `{}`",
                params.assist_preset
            )
        })?;
        let assist: Assist<4> = preset
            .build()
            .map_err(|e| format!("assist preset `{}`: {e:?}", params.assist_preset))?;
        let limits = assist.settings().limits;
        let base = Base {
            wheelbase_m: params.wheelbase_m,
            mass_kg: params.mass_kg,
            speed_max_mps: params.speed_max_mps,
            drive_force_max_n: limits.drive_force_max_n,
            steer_max_rad: limits.steer_max_rad,
        };
        let sensors = (0..4).filter_map(|i| assist.sensor(i).copied()).collect();
        Ok(Filter {
            params: params.clone(),
            assist,
            base,
            sensors,
            ranges: [None; 4],
            odometry: None,
            operator: None,
            readings: [Reading::Fault(FaultKind::Missing); 4],
            out: AssistOutput::empty(),
        })
    }

    /// The command mapping in use.
    pub fn base(&self) -> &Base {
        &self.base
    }

    /// The assist's watchdog timeout, s.
    pub fn watchdog_s(&self) -> f64 {
        self.assist.settings().watchdog_timeout_s
    }

    /// A range message of sensor `index` (out-of-range indices are ignored).
    pub fn range(&mut self, index: usize, sample: RangeSample) {
        if let Some(slot) = self.ranges.get_mut(index) {
            *slot = Some(sample);
        }
    }

    /// An odometry message: forward speed, m/s, stamped `stamp_s`.
    pub fn odometry(&mut self, stamp_s: f64, speed_mps: f64) {
        self.odometry = Some((stamp_s, speed_mps));
    }

    /// An operator command.
    pub fn operator(&mut self, op: Operator) {
        self.operator = Some(op);
    }

    /// One cycle at `now_s`. Switched off (`enabled` false), the operator's command passes
    /// through while it is fresh (watchdog timeout) and the speed is 0 after.
    pub fn step(&mut self, now_s: f64, enabled: bool) -> Cycle {
        let p = &self.params;
        for (r, s) in self.readings.iter_mut().zip(&self.ranges) {
            *r = match s {
                Some(s) if now_s - s.stamp_s <= p.range_timeout_s => {
                    reading_of_range(s.min_m, s.max_m, s.range_m)
                }
                _ => Reading::Fault(FaultKind::Stale),
            };
        }
        let odometry_mps = match self.odometry {
            Some((stamp, v)) if now_s - stamp <= p.odom_timeout_s => v,
            _ => f64::NAN, // invalid odometry: the assist latches a stop
        };
        let op = self.operator.unwrap_or(Operator {
            steer_rad: 0.0,
            speed_mps: 0.0,
            stamp_s: f64::NEG_INFINITY, // nothing yet: the watchdog holds the robot
        });
        let command = OperatorCommand {
            steer_rad: op.steer_rad,
            force_n: self.base.push_n(op.speed_mps),
            stamp_s: op.stamp_s,
        };
        self.assist
            .step_into(now_s, &command, &self.readings, odometry_mps, &mut self.out);
        let out = &self.out;
        let period_s = 1.0 / p.control_rate_hz;
        let (steer_rad, speed_mps) = if enabled {
            let asked = if out.brake_n > 0.0 {
                op.speed_mps
            } else {
                self.base.speed_of_push_mps(out.force_n)
            };
            (
                out.steer_rad,
                self.base
                    .speed_setpoint_mps(asked, odometry_mps, out.brake_n, period_s),
            )
        } else if now_s - op.stamp_s <= self.watchdog_s() {
            (op.steer_rad, op.speed_mps)
        } else {
            (0.0, 0.0)
        };
        Cycle {
            steer_rad,
            speed_mps,
            operator: op,
            odometry_mps,
        }
    }

    /// The assist's output of the last step.
    pub fn output(&self) -> &AssistOutput<4> {
        &self.out
    }

    /// The readings the last step used.
    pub fn readings(&self) -> &[Reading; 4] {
        &self.readings
    }

    /// `veer_msgs/AssistState` of the last step.
    pub fn state(&self, header: Header, enabled: bool, c: &Cycle) -> AssistState {
        let out = &self.out;
        let contributions = out.contributions();
        AssistState {
            header,
            enabled,
            active: out.active.bits(),
            active_names: active_names(out.active),
            operator_steer_rad: c.operator.steer_rad,
            operator_speed_mps: c.operator.speed_mps,
            steer_rad: c.steer_rad,
            speed_mps: c.speed_mps,
            correction_rad: out.correction_rad,
            brake_n: out.brake_n,
            sensor_names: self.params.sensor_names.clone(),
            range_m: contributions
                .iter()
                .map(|c| c.distance_m.unwrap_or(f64::NAN))
                .collect(),
            steer_correction_rad: contributions.iter().map(|c| c.steer_rad).collect(),
            brake_force_n: contributions.iter().map(|c| c.brake_n).collect(),
            sensor_status: contributions
                .iter()
                .map(|c| status_name(c.status))
                .collect(),
        }
    }

    /// `/diagnostics` of the last step at `now_s`: one status for the assist, one per
    /// sensor.
    pub fn diagnostics(&self, header: Header, now_s: f64, enabled: bool) -> DiagnosticArray {
        let p = &self.params;
        let out = &self.out;
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        let a = out.active;
        let cmd_age_s = self.operator.map(|c| now_s - c.stamp_s);
        let odom_age_s = self.odometry.map(|(stamp, _)| now_s - stamp);
        let stale_cmd = cmd_age_s.is_none_or(|age| age > self.watchdog_s());
        let stale_odom = odom_age_s.is_none_or(|age| age > p.odom_timeout_s);
        let (lvl, msg) = if !enabled {
            (
                level::WARN,
                "assist switched off: commands pass through".to_string(),
            )
        } else if stale_cmd {
            (
                level::STALE,
                "stale input: no fresh operator command, braking to rest".into(),
            )
        } else if stale_odom {
            (
                level::STALE,
                "stale input: no fresh odometry, stopping".into(),
            )
        } else if a.contains(Active::FAULT_STOP) || a.contains(Active::WATCHDOG) {
            (level::ERROR, "fault: stopping".into())
        } else if out.brake_n > 0.0 || out.correction_rad != 0.0 {
            (level::WARN, "active: correcting the command".into())
        } else {
            (level::OK, "ok".into())
        };
        let age = |a: Option<f64>| a.map_or("never".into(), |x| format!("{x:.3}"));
        let mut status = vec![DiagnosticStatus {
            level: lvl,
            name: "veer: assist".into(),
            message: msg,
            hardware_id: crate::node::NODE_NAME.into(),
            values: vec![
                kv("preset", p.assist_preset.clone()),
                kv("enabled", enabled.to_string()),
                kv("active", active_names(a).join(" ")),
                kv("correction_rad", format!("{:.4}", out.correction_rad)),
                kv("brake_n", format!("{:.4}", out.brake_n)),
                kv("command_age_s", age(cmd_age_s)),
                kv("odometry_age_s", age(odom_age_s)),
            ],
        }];
        for (i, c) in out.contributions().iter().enumerate() {
            let (lvl, msg) = match (self.readings[i], c.status) {
                (Reading::Fault(FaultKind::Stale), _) => (level::STALE, "stale input".to_string()),
                (_, SensorStatus::Fault(k)) => (level::ERROR, format!("fault: {}", fault_name(k))),
                (_, SensorStatus::Held | SensorStatus::FoldBack | SensorStatus::Substituted) => {
                    (level::WARN, status_name(c.status))
                }
                (_, s) => (level::OK, status_name(s)),
            };
            let name = p.sensor_names.get(i).cloned().unwrap_or_default();
            status.push(DiagnosticStatus {
                level: lvl,
                name: format!("veer: sensor {name}"),
                message: msg,
                hardware_id: p.range_topics.get(i).cloned().unwrap_or_default(),
                values: vec![
                    kv(
                        "range_m",
                        c.distance_m.map_or("none".into(), |d| format!("{d:.4}")),
                    ),
                    kv("steer_rad", format!("{:.4}", c.steer_rad)),
                    kv("brake_n", format!("{:.4}", c.brake_n)),
                    kv(
                        "side",
                        self.sensors
                            .get(i)
                            .map_or("?".into(), |s| s.mount.side.name().to_string()),
                    ),
                ],
            });
        }
        DiagnosticArray { header, status }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_read_as_rep_117_says() {
        assert_eq!(
            reading_of_range(0.1, 0.8, 0.3),
            Reading::Distance(0.3f32 as f64)
        );
        assert_eq!(reading_of_range(0.1, 0.8, f32::INFINITY), Reading::NoReturn);
        assert_eq!(reading_of_range(0.1, 0.8, 0.9), Reading::NoReturn);
        assert_eq!(
            reading_of_range(0.1, 0.8, f32::NEG_INFINITY),
            Reading::Distance(0.1f32 as f64)
        );
        assert_eq!(
            reading_of_range(0.1, 0.8, f32::NAN),
            Reading::Fault(FaultKind::NonFinite)
        );
        assert_eq!(
            reading_of_range(0.1, 0.8, -0.2),
            Reading::Fault(FaultKind::Negative)
        );
    }

    #[test]
    fn flags_and_statuses_read_as_words() {
        assert!(active_names(Active::empty()).is_empty());
        assert_eq!(active_names(Active::WATCHDOG), vec!["watchdog".to_string()]);
        assert_eq!(
            status_name(SensorStatus::Fault(FaultKind::Stale)),
            "fault: stale"
        );
        assert_eq!(status_name(SensorStatus::NoReturn), "no-return");
    }

    fn sample(range_m: f32, stamp_s: f64) -> RangeSample {
        RangeSample {
            min_m: 0.1,
            max_m: 0.8,
            range_m,
            stamp_s,
        }
    }

    #[test]
    fn without_a_command_the_robot_is_held_and_a_neutral_one_releases_it() {
        let mut f = Filter::new(&Params::default()).unwrap();
        for i in 0..4 {
            f.range(i, sample(f32::INFINITY, 10.0));
        }
        f.odometry(10.0, 0.0);
        let c = f.step(10.0, true);
        assert_eq!(c.speed_mps, 0.0);
        assert!(f.output().active.contains(Active::WATCHDOG));
        let d = f.diagnostics(Header::default(), 10.0, true);
        assert_eq!(d.status[0].level, level::STALE);
        // A neutral stick, then a push: the robot may go.
        f.operator(Operator {
            steer_rad: 0.0,
            speed_mps: 0.0,
            stamp_s: 10.01,
        });
        f.step(10.01, true);
        f.operator(Operator {
            steer_rad: 0.0,
            speed_mps: 0.3,
            stamp_s: 10.02,
        });
        let c = f.step(10.02, true);
        assert!((c.speed_mps - 0.3).abs() < 1e-9, "{c:?}");
        // The command goes stale: braking, and after it a stop.
        f.odometry(10.3, 0.3);
        for i in 0..4 {
            f.range(i, sample(f32::INFINITY, 10.3));
        }
        let c = f.step(10.3, true);
        assert!(
            c.speed_mps < 0.3 && f.output().active.contains(Active::WATCHDOG),
            "{c:?}"
        );
    }

    #[test]
    fn stale_ranges_and_odometry_are_faults_not_free_space() {
        let mut f = Filter::new(&Params::default()).unwrap();
        for i in 0..4 {
            f.range(i, sample(0.3, 0.0));
        }
        f.odometry(0.0, 0.2);
        f.operator(Operator {
            steer_rad: 0.0,
            speed_mps: 0.0,
            stamp_s: 1.0,
        });
        f.step(1.0, true);
        assert!(
            f.readings()
                .iter()
                .all(|r| *r == Reading::Fault(FaultKind::Stale))
        );
        assert!(f.output().active.contains(Active::SPEED_INVALID));
        let d = f.diagnostics(Header::default(), 1.0, true);
        assert!(d.status[1..].iter().all(|s| s.level == level::STALE));
    }

    #[test]
    fn switched_off_the_command_passes_through_while_fresh() {
        let mut f = Filter::new(&Params::default()).unwrap();
        f.operator(Operator {
            steer_rad: 0.2,
            speed_mps: 0.4,
            stamp_s: 5.0,
        });
        let c = f.step(5.0, false);
        assert_eq!((c.steer_rad, c.speed_mps), (0.2, 0.4));
        let c = f.step(6.0, false);
        assert_eq!((c.steer_rad, c.speed_mps), (0.0, 0.0));
    }
}
