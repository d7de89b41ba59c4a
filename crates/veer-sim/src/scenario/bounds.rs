//! The plausible range of every number a scenario file can hold, and the length of every
//! fixed-size array, checked on the document as written, before anything is built.
//!
//! The ranges are for robots from a toy car to a powered wheelchair (tens of grams to a few
//! hundred kilograms, a few metres long, a few metres per second). They are wider than any
//! robot veer was tuned for and far narrower than what makes the arithmetic meaningless; a
//! value outside is refused with its key, line and range. Relations between keys (a jitter
//! at most its period, the footprint containing the centre of gravity, a stable physics
//! step) are checked where the scenario is built. The table is printed in
//! `docs/scenarios.md` ("Bounds"), and a test keeps the two the same.

use std::f64::consts::{PI, TAU};
use toml::{Table, Value};

/// The plausible range of one key, both ends included. `key` is the dotted path with `[]`
/// for any array index (`robot.sensors[].offset_m`); a sensor's own `model` table has the
/// bounds of `robot.sensor_model`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// Dotted key.
    pub key: &'static str,
    /// Smallest plausible value.
    pub min: f64,
    /// Largest plausible value.
    pub max: f64,
}

const fn b(key: &'static str, min: f64, max: f64) -> Bound {
    Bound { key, min, max }
}

/// World coordinates, m: a building of 20 km across is the largest world.
const WORLD_M: f64 = 1.0e4;

/// The longest run a scenario may ask for, s (an hour).
pub const DURATION_MAX_S: f64 = 3600.0;

/// Every numeric key and its range.
pub const BOUNDS: &[Bound] = &[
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
    b("assist.limits.steer_max_rad", 0.0, 1.2),
    b("assist.limits.correction_max_rad", 0.0, 2.5),
    b("assist.limits.drive_force_max_n", 0.0, 5000.0),
    b("assist.limits.brake_force_max_n", 0.0, 5000.0),
    b("assist.watchdog_timeout_s", 0.001, 2.0),
    b("assist.clock_skew_s", 0.0, 1.0),
    b("assist.neutral_force_n", 0.0, 100.0),
    b("assist.brake_fade_speed_mps", 0.0, 2.0),
    b("assist.fault_hold_s", 0.0, 10.0),
    b("assist.fault_clear_cycles", 1.0, 10_000.0),
    b("assist.speed_max_mps", 0.01, 20.0),
    b("assist.brake_decel_mps2", 0.01, 50.0),
    b("assist.reverse_gate_mps", 0.0, 2.0),
    b("assist.range_guard.max_range_rate_mps", 0.01, 50.0),
    b("assist.range_guard.noise_margin_m", 0.0, 0.5),
    b("assist.range_guard.hold_s", 0.0, 5.0),
    b("assist.range_guard.fold_band_m", 0.0, 0.5),
    b("assist.range_guard.fold_hold_s", 0.0, 5.0),
    b("assist.range_guard.fold_hold_m", 0.0, 10.0),
    b("assist.range_guard.pair_fold_band_m", 0.0, 0.5),
    b("assist.range_guard.pair_fold_match_m", 0.0, 0.5),
    b("assist.range_guard.silent_after_s", 0.0, 10.0),
    b("assist.range_guard.silent_partner_m", 0.0, 10.0),
    b("assist.degraded.force_share", 0.0, 1.0),
    b("assist.degraded.hold_s", 0.0, 10.0),
    b("assist.degraded.frozen_after_s", 0.001, 10.0),
    b("assist.degraded.flaky_holds", 1.0, 8.0),
    b("assist.lookahead.front_m", 0.0, 3.0),
    b("assist.lookahead.rear_m", 0.0, 3.0),
    b("assist.lookahead.half_width_m", 0.01, 1.5),
    b("assist.lookahead.wheelbase_m", 0.01, 4.0),
    b("assist.lookahead.rear_axle_m", 0.0, 4.0),
    b("assist.lookahead.comfort_m", 0.0, 2.0),
    b("assist.lookahead.margin_m", 0.0, 1.0),
    b("assist.lookahead.headway_s", 0.0, 10.0),
    b("assist.lookahead.stop_margin_m", 0.0, 1.0),
    b("assist.lookahead.memory_m", 0.0, 10.0),
    b("assist.lookahead.spacing_m", 0.001, 1.0),
    b("assist.lookahead.fit_m", 0.001, 5.0),
    b("assist.lookahead.extrapolate_m", 0.0, 10.0),
    b("assist.lookahead.lane_preview_m", 0.01, 10.0),
    b("assist.lookahead.lane_max_rad", 0.0, 1.2),
    b("assist.lookahead.lane_hold_m", 0.0, 100.0),
    b("assist.lookahead.intent_rad", 0.001, 1.2),
    b("assist.lookahead.conflict_rad", 0.001, 1.0e6),
    b("assist.lookahead.conflict_speed_mps", 0.001, 10.0),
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
    for b in BOUNDS {
        s.push_str(&format!(
            "| `{}` | {} | {} |\n",
            b.key,
            show(b.min),
            show(b.max)
        ));
    }
    s
}
