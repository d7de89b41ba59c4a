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

/// The speed a stop brakes from, m/s: the measured `measured_mps`, or the last set-point
/// if that is nearer rest in the same direction (a base follows its set-point, so the
/// measured speed lags it; a stop must not wait for it). A non-finite measurement stays
/// as it is (the mapping then asks for rest at once).
fn toward_rest_mps(measured_mps: f64, last_setpoint_mps: Option<f64>) -> f64 {
    match last_setpoint_mps {
        Some(last)
            if measured_mps.is_finite()
                && last.is_finite()
                && last * measured_mps >= 0.0
                && last.abs() < measured_mps.abs() =>
        {
            last
        }
        _ => measured_mps,
    }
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
    /// The speed set-point of the last cycle, m/s (`None` before the first).
    last_speed_mps: Option<f64>,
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
            last_speed_mps: None,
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
    /// through while the assist's watchdog lets it (fresh, and neutral once since the filter
    /// was built or the command last went stale) and the speed is 0 otherwise.
    ///
    /// The filter starts as the assist does, held: until a fresh neutral command has come,
    /// the set-point is zero at rest, and brakes a robot that odometry reads rolling to rest,
    /// never the operator's speed. In any stop (that hold, a stale command, a latched fault)
    /// the set-point falls at the brake limit's deceleration from the lower of the measured
    /// speed and the last set-point, so it reaches zero even while odometry lags.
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
        let held = out.active.contains(Active::WATCHDOG);
        let stop = held || out.active.contains(Active::FAULT_STOP);
        let (steer_rad, speed_mps) = if enabled && stop {
            // A stop ignores the operator and brakes with the full limit: a base that follows
            // its set-point cannot be driven backward by it, so the assist's fade near rest
            // (for a force-driven robot) is not needed and the set-point reaches zero.
            let brake_n = self.assist.settings().limits.brake_force_max_n;
            let from_mps = toward_rest_mps(odometry_mps, self.last_speed_mps);
            (
                out.steer_rad,
                self.base
                    .speed_setpoint_mps(0.0, from_mps, brake_n, period_s),
            )
        } else if enabled {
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
        } else if !held && now_s - op.stamp_s <= self.watchdog_s() {
            (op.steer_rad, op.speed_mps)
        } else {
            (0.0, 0.0)
        };
        self.last_speed_mps = Some(speed_mps);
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
        } else if a.contains(Active::FAULT_STOP) {
            (level::ERROR, "fault: stopping".into())
        } else if a.contains(Active::WATCHDOG) {
            (
                level::WARN,
                "held: braking to rest until a neutral command (at start, or after a stale one)"
                    .into(),
            )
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
            hardware_id: crate::params::NODE_NAME.into(),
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

    /// One cycle at `t` with free ranges, odometry `odom_mps` and the stick at `stick_mps`,
    /// all stamped `t`.
    fn cycle(f: &mut Filter, t: f64, odom_mps: f64, stick_mps: f64, enabled: bool) -> Cycle {
        for i in 0..4 {
            f.range(i, sample(f32::INFINITY, t));
        }
        f.odometry(t, odom_mps);
        f.operator(Operator {
            steer_rad: 0.0,
            speed_mps: stick_mps,
            stamp_s: t,
        });
        f.step(t, enabled)
    }

    #[test]
    fn started_with_the_stick_held_it_holds_at_rest_until_a_neutral_command() {
        for preset in veer_presets::NAMES {
            let params = Params {
                assist_preset: preset.to_string(),
                ..Params::default()
            };
            for enabled in [true, false] {
                let mut f = Filter::new(&params).unwrap();
                let mut t = 100.0;
                for _ in 0..200 {
                    let c = cycle(&mut f, t, 0.0, 0.3, enabled);
                    assert_eq!(c.speed_mps, 0.0, "{preset} {enabled} at {t}");
                    assert!(f.output().active.contains(Active::WATCHDOG));
                    t += 0.01;
                }
                let d = f.diagnostics(Header::default(), t - 0.01, true);
                assert_eq!(d.status[0].level, level::WARN, "{preset}");
                assert!(d.status[0].message.starts_with("held"), "{preset}");
                // A neutral stick, then the same request goes through: as on a filter that
                // saw the stick neutral from its start (a law may still limit it at rest:
                // `window` admits only what it can reach within its window).
                let mut armed = Filter::new(&params).unwrap();
                for f in [&mut f, &mut armed] {
                    cycle(f, t, 0.0, 0.0, enabled);
                }
                let c = cycle(&mut f, t + 0.01, 0.0, 0.3, enabled);
                assert!(!f.output().active.contains(Active::WATCHDOG), "{preset}");
                let reference = cycle(&mut armed, t + 0.01, 0.0, 0.3, enabled);
                assert_eq!(c.speed_mps, reference.speed_mps, "{preset} {enabled}");
                if *preset == Params::default().assist_preset || !enabled {
                    assert!(
                        (c.speed_mps - 0.3).abs() < 1e-9,
                        "{preset} {enabled}: {c:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn started_while_rolling_with_the_stick_held_it_brakes_to_rest_and_holds() {
        // The node starts (or restarts) while odometry reads the robot rolling at 0.3 m/s and
        // the operator holds 0.3 m/s. Braking at the 3.0 N limit on 1.33 kg is 0.0226 m/s
        // per 10 ms cycle: the set-point falls by that every cycle from the first, whether
        // the odometry follows it (an ideal base) or lags at 0.3 m/s, reaches zero and stays
        // there until a neutral command.
        let step_mps = 3.0 / 1.33 * 0.01;
        for follows in [true, false] {
            let mut f = Filter::new(&Params::default()).unwrap();
            let (mut t, mut odom, mut last): (f64, f64, f64) = (100.0, 0.3, 0.3);
            let mut at_rest = None;
            for k in 0..100 {
                let c = cycle(&mut f, t, odom, 0.3, true);
                assert!(f.output().active.contains(Active::WATCHDOG));
                assert!(c.speed_mps >= 0.0, "{follows} {k}: reversed");
                assert!(
                    c.speed_mps <= (last - step_mps + 1e-9).max(0.0),
                    "{follows} {k}: {} after {last}",
                    c.speed_mps
                );
                if c.speed_mps == 0.0 && at_rest.is_none() {
                    at_rest = Some(k);
                }
                last = c.speed_mps;
                if follows {
                    odom = c.speed_mps;
                }
                t += 0.01;
            }
            let k = at_rest.expect("the set-point reaches rest");
            assert!(k <= 14, "{follows}: at rest after {k} cycles");
            // Neutral, then the operator's request again.
            cycle(&mut f, t, 0.0, 0.0, true);
            let c = cycle(&mut f, t + 0.01, 0.0, 0.3, true);
            assert!((c.speed_mps - 0.3).abs() < 1e-9, "{c:?}");
        }
    }

    #[test]
    fn switched_off_the_command_passes_through_while_fresh() {
        let mut f = Filter::new(&Params::default()).unwrap();
        // Held until a neutral command, as with the assist on.
        f.operator(Operator {
            steer_rad: 0.2,
            speed_mps: 0.4,
            stamp_s: 4.9,
        });
        assert_eq!(f.step(4.9, false).speed_mps, 0.0);
        f.operator(Operator {
            steer_rad: 0.0,
            speed_mps: 0.0,
            stamp_s: 4.95,
        });
        f.step(4.95, false);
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
