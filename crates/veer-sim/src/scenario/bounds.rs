//! The plausible range of every number a scenario file can hold, and the length of every
//! fixed-size array, checked on the document as written, before anything is built.
//!
//! The ranges are for robots from a toy car to a powered wheelchair (tens of grams to a few
//! hundred kilograms, a few metres long, a few metres per second). They are wider than any
//! robot veer was tuned for and far narrower than what makes the arithmetic meaningless; a
//! value outside is refused with its key, line and range. Relations between keys (a jitter
//! at most its period, the footprint containing the centre of gravity, a stable physics
//! step) are checked where the scenario is built. The assist's declared parameters
//! (`assist.limits`, the `[assist]` scalars, `assist.range_guard`, `assist.degraded`,
//! `assist.lookahead`) take their
//! ranges from their declarations ([`veer_assist::param`]), the same the assist validates
//! against. The table is printed in `docs/scenarios.md` ("Bounds"), and a test keeps the
//! two the same.

use std::f64::consts::{PI, TAU};
use std::sync::LazyLock;
use toml::{Table, Value};
use veer_assist::param::{Kind, Param};
use veer_assist::{DegradedMode, Limits, Lookahead, RangeGuard, Settings};

/// The plausible range of one key, both ends included. `key` is the dotted path with `[]`
/// for any array index (`robot.sensors[].offset_m`); a sensor's own `model` table has the
/// bounds of `robot.sensor_model`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// Dotted key.
    pub key: String,
    /// Smallest plausible value.
    pub min: f64,
    /// Largest plausible value.
    pub max: f64,
}

/// A bound written here.
type Row = (&'static str, f64, f64);

const fn b(key: &'static str, min: f64, max: f64) -> Row {
    (key, min, max)
}

/// World coordinates, m: a building of 20 km across is the largest world.
const WORLD_M: f64 = 1.0e4;

/// The longest run a scenario may ask for, s (an hour).
pub const DURATION_MAX_S: f64 = 3600.0;

/// The keys before the assist's declared tables.
const BEFORE: &[Row] = &[
    b("timing.physics_dt_s", 1.0e-5, 0.01),
    b("timing.control_dt_s", 1.0e-4, 0.5),
    b("timing.duration_s", 0.01, DURATION_MAX_S),
    b("timing.control_late_max_s", 0.0, 0.5),
    b("robot.vehicle.mass_kg", 0.05, 500.0),
    b("robot.vehicle.yaw_inertia_kgm2", 1.0e-5, 500.0),
    b("robot.vehicle.a_m", 0.005, 2.0),
    b("robot.vehicle.b_m", 0.005, 2.0),
    b("robot.vehicle.cf_n_per_rad", 0.1, 1.0e5),
    b("robot.vehicle.cr_n_per_rad", 0.1, 1.0e5),
    b("robot.vehicle.rolling_resistance_n", 0.0, 1000.0),
    b("robot.vehicle.viscous_drag_n_per_mps", 0.0, 1000.0),
    b("robot.vehicle.kinematic_below_mps", 0.0, 1.0),
    b("robot.vehicle.dynamic_above_mps", 0.001, 2.0),
    b("robot.vehicle.force_max_n", 0.001, 5000.0),
    b("robot.steering.max_angle_rad", 0.01, 1.2),
    b("robot.steering.max_rate_radps", 0.01, 50.0),
    b("robot.steering.time_constant_s", 0.0, 2.0),
    // A time constant of at least 5 ms keeps RK4's stable step (twice it) at or above the
    // longest physics step.
    b("robot.differential.track_width_m", 0.05, 3.0),
    b("robot.differential.mass_kg", 0.05, 500.0),
    b("robot.differential.time_constant_s", 0.005, 2.0),
    b("robot.differential.linear_accel_max_mps2", 0.01, 20.0),
    b("robot.differential.angular_accel_max_radps2", 0.01, 50.0),
    b("robot.differential.linear_speed_max_mps", 0.01, 10.0),
    b("robot.differential.angular_speed_max_radps", 0.01, 20.0),
    b("robot.differential.wheel_speed_max_mps", 0.01, 10.0),
    b("robot.footprint.length_m", 0.02, 4.0),
    b("robot.footprint.width_m", 0.02, 3.0),
    b("robot.footprint.centre_offset_m", -2.0, 2.0),
    b("robot.sensor_model.noise_sd_m", 0.0, 0.1),
    b("robot.sensor_model.noise_sd_per_m2", 0.0, 1.0),
    b("robot.sensor_model.update_period_s", 0.0001, 0.5),
    b("robot.sensor_model.update_jitter_s", 0.0, 0.5),
    b("robot.sensor_model.latency_s", 0.0, 0.5),
    b("robot.sensor_model.beam_rays", 1.0, 8.0),
    b("robot.sensor_model.beam_width_rad", 0.0, 1.0),
    b("robot.sensor_model.faults.dropout_probability", 0.0, 1.0),
    b("robot.sensor_model.faults.stuck_rate_per_s", 0.0, 100.0),
    b("robot.sensor_model.faults.stuck_duration_s", 0.0, 60.0),
    b("robot.sensor_model.faults.bias_m", -0.5, 0.5),
    b("robot.odometry.counts_per_rev", 1.0, 1.0e6),
    b("robot.odometry.wheel_radius_m", 0.005, 1.0),
    b("robot.odometry.slip_noise_fraction", 0.0, 0.5),
    b("robot.odometry.invalid_from_s", 0.0, DURATION_MAX_S),
    b("robot.odometry.invalid_for_s", 0.0, DURATION_MAX_S),
    b("robot.lidar.beams", 1.0, 720.0),
    b("robot.lidar.fov_rad", 0.001, TAU),
    b("robot.lidar.range_min_m", 0.005, 5.0),
    b("robot.lidar.range_max_m", 0.01, 100.0),
    b("robot.lidar.noise_sd_m", 0.0, 0.5),
    b("robot.lidar.invalid_probability", 0.0, 1.0),
    b("robot.lidar.scan_rate_hz", 0.1, 100.0),
    b("robot.lidar.x_m", -3.0, 3.0),
    b("robot.lidar.y_m", -2.0, 2.0),
    b("robot.lidar.yaw_rad", -PI, PI),
    b("robot.lidar.sectors", 1.0, 16.0),
    b("robot.lidar.sectors_span_rad", 0.001, TAU),
    b("robot.sensors[].offset_m", -3.0, 3.0),
    b("robot.sensors[].lateral_m", -2.0, 2.0),
    b("robot.sensors[].angle_rad", -PI, PI),
    b("robot.sensors[].range_min_m", 0.005, 5.0),
    b("robot.sensors[].range_max_m", 0.01, 10.0),
    b("assist.steer_scale", 0.0, 100.0),
    b("assist.brake_scale", 0.0, 100.0),
    b("assist.laws[].steer.gain", 0.0, 1000.0),
    b("assist.laws[].steer.n", 1.0, 8.0),
    b("assist.laws[].steer.p", 0.0, 1.0e4),
    b("assist.laws[].steer.q", 0.0, 1.0e4),
    b("assist.laws[].brake.gain", 0.0, 1000.0),
    b("assist.laws[].brake.n", 1.0, 8.0),
    b("assist.laws[].brake.p", 0.0, 1.0e4),
    b("assist.laws[].brake.q", 0.0, 1.0e4),
];

/// The keys after them.
const AFTER: &[Row] = &[
    b("world.walls[].points[][]", -WORLD_M, WORLD_M),
    b("world.polygons[].points[][]", -WORLD_M, WORLD_M),
    b("world.rects[].centre[]", -WORLD_M, WORLD_M),
    b("world.rects[].size[]", 1.0e-3, 2.0 * WORLD_M),
    b("world.rects[].angle_rad", -TAU, TAU),
    b("world.circles[].centre[]", -WORLD_M, WORLD_M),
    b("world.circles[].radius_m", 1.0e-3, WORLD_M),
    b("start.x_m", -WORLD_M, WORLD_M),
    b("start.y_m", -WORLD_M, WORLD_M),
    b("start.heading_rad", -TAU, TAU),
    b("goal.min_m[]", -WORLD_M, WORLD_M),
    b("goal.max_m[]", -WORLD_M, WORLD_M),
    b("course.path[][]", -WORLD_M, WORLD_M),
    b("operator.force_on_n", -5000.0, 5000.0),
    b("operator.steer_rad", -1.2, 1.2),
    b("operator.force_n", -5000.0, 5000.0),
    b("operator.human.delay_s", 0.0, 2.0),
    b("operator.human.near_lookahead_m", 0.01, 10.0),
    b("operator.human.far_lookahead_m", 0.01, 20.0),
    b("operator.human.k_far", 0.0, 100.0),
    b("operator.human.k_near", 0.0, 100.0),
    b("operator.human.k_i_per_s", 0.0, 100.0),
    b("operator.human.gain_scale", 0.0, 10.0),
    b("operator.human.steer_noise_std_v", 0.0, 5.0),
    b("operator.human.steer_noise_corner_hz", 0.001, 100.0),
    b("operator.human.force_noise_std_v", 0.0, 5.0),
    b("operator.human.force_noise_corner_hz", 0.001, 100.0),
    b("operator.human.lapse_rate_per_s", 0.0, 10.0),
    b("operator.human.lapse_mean_s", 0.0, 10.0),
    b("operator.human.speed_mps", 0.01, 10.0),
    b("operator.human.speed_kp_n_per_mps", 0.0, 1000.0),
    b("operator.human.speed_ki_n_per_m", 0.0, 1000.0),
    b("operator.human.adc_bits", 1.0, 24.0),
    b("operator.human.adc_full_scale_v", 0.1, 100.0),
];

/// The assist's declared tables: each table's key and its parameters (`assist`: the
/// scalars of the `[assist]` table itself).
const DECLARED: [(&str, &[Param]); 5] = [
    ("assist.limits", Limits::PARAMS),
    ("assist", Settings::PARAMS),
    ("assist.range_guard", RangeGuard::PARAMS),
    ("assist.degraded", DegradedMode::PARAMS),
    ("assist.lookahead", Lookahead::PARAMS),
];

/// Every numeric key and its range, in the order of `docs/scenarios.md`.
pub static BOUNDS: LazyLock<Vec<Bound>> = LazyLock::new(|| {
    let row = |&(key, min, max): &Row| Bound {
        key: key.to_string(),
        min,
        max,
    };
    let declared = |(table, params): (&'static str, &'static [Param])| {
        // A switch is no number: it has no bound.
        params
            .iter()
            .filter(|p| p.kind != Kind::Bool)
            .map(move |p| Bound {
                key: format!("{table}.{}", p.name),
                min: p.min,
                max: p.max,
            })
    };
    BEFORE
        .iter()
        .map(row)
        .chain(DECLARED.into_iter().flat_map(declared))
        .chain(AFTER.iter().map(row))
        .collect()
});

/// Arrays of a fixed length: every `[x, y]` point, corner, centre and size.
pub const FIXED_LENGTH: &[(&str, usize)] = &[
    ("world.walls[].points[]", 2),
    ("world.polygons[].points[]", 2),
    ("world.rects[].centre", 2),
    ("world.rects[].size", 2),
    ("world.circles[].centre", 2),
    ("goal.min_m", 2),
    ("goal.max_m", 2),
    ("course.path[]", 2),
];

/// The bound of `key` (a dotted path with `[]` for indices), if it has one.
pub fn bound_of(key: &str) -> Option<&'static Bound> {
    let key = key
        .strip_prefix("robot.sensors[].model.")
        .map_or_else(|| key.to_string(), |k| format!("robot.sensor_model.{k}"));
    BOUNDS.iter().find(|b| b.key == key)
}

/// Checks every number and fixed-size array of a parsed scenario document.
///
/// # Errors
/// `(path, message)` for the first value out of its range, the path with real indices
/// (`world.walls[3].points[1][0]`).
pub fn check(doc: &Table) -> Result<(), (String, String)> {
    for (k, v) in doc {
        walk(v, k, k)?;
    }
    Ok(())
}

fn walk(v: &Value, path: &str, key: &str) -> Result<(), (String, String)> {
    if let Some(&(_, n)) = FIXED_LENGTH.iter().find(|(k, _)| *k == key) {
        let len = v.as_array().map_or(0, Vec::len);
        if len != n {
            return Err((
                path.to_string(),
                format!("must be an array of exactly {n} numbers (got {len} items)"),
            ));
        }
    }
    let number = match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match v {
        Value::Table(t) => {
            for (k, item) in t {
                walk(item, &format!("{path}.{k}"), &format!("{key}.{k}"))?;
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                walk(item, &format!("{path}[{i}]"), &format!("{key}[]"))?;
            }
        }
        _ => {}
    }
    if let Some(x) = number {
        // `operator.human` overrides and the fixed-length arrays hold only numbers; a key
        // without a bound is a key the format does not have, which the parser refuses by
        // name.
        if let Some(b) = bound_of(key)
            && !(x >= b.min && x <= b.max)
        {
            return Err((
                path.to_string(),
                format!("must be in [{}, {}] (got {x})", show(b.min), show(b.max)),
            ));
        }
    }
    Ok(())
}

/// A bound as written in messages and the docs: `3.1416` for pi, `1e4` for 10^4.
pub fn show(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1.0e4 || x.abs() < 1.0e-3) {
        format!("{x:e}")
    } else {
        let s = format!("{:.4}", x);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s.is_empty() || s == "-" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

/// The table of [`BOUNDS`] as the Markdown rows of `docs/scenarios.md`.
pub fn markdown_table() -> String {
    let mut s = String::from("| key | min | max |\n| --- | --- | --- |\n");
    for b in BOUNDS.iter() {
        s.push_str(&format!(
            "| `{}` | {} | {} |\n",
            b.key,
            show(b.min),
            show(b.max)
        ));
    }
    s
}

/// The assist's declared tables, each with its dotted key (`assist.lookahead`).
pub fn declared_tables() -> [(&'static str, &'static [Param]); 5] {
    DECLARED
}

/// The Markdown table of one declared table's parameters, as `docs/scenarios.md` prints
/// it: each key, its default, its range (`(0, 3]`: 0 excluded) and its doc comment.
pub fn params_markdown(params: &[Param]) -> String {
    let mut s = String::from("| key | default | range | meaning |\n| --- | --- | --- | --- |\n");
    for p in params {
        let (default, range) = match p.kind {
            Kind::Bool => (
                (if p.default == 0.0 { "false" } else { "true" }).to_string(),
                "true, false".to_string(),
            ),
            Kind::Real | Kind::Count => (
                show(p.default),
                format!(
                    "{}{}, {}]",
                    if p.above_min { "(" } else { "[" },
                    show(p.min),
                    show(p.max)
                ),
            ),
        };
        let meaning = p
            .doc
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
            .replace('|', "\\|");
        s.push_str(&format!(
            "| `{}` | {default} | {range} | {meaning} |\n",
            p.name
        ));
    }
    s
}
