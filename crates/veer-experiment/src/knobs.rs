//! The benchmark's assists and their tunable parameters: for each assist, the parameters
//! its users tune, with the range the per-assist search draws from, and how a set of
//! values is put on a course.
//!
//! Names are those of [`veer_presets::NAMES`]. Parameters keep the names of the
//! law's fields (`stop_margin_m`, `alpha_per_s`), except for the paper's shaped law, whose
//! gains are tuned as two scales on its preset (`steer_scale`, `brake_scale`), as
//! `veer tune` does.

use std::collections::BTreeMap;
use veer_assist::Law;
use veer_sim::scenario::Scenario;

/// One tunable parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knob {
    /// The parameter's name.
    pub name: &'static str,
    /// Lowest value the search draws.
    pub min: f64,
    /// Highest value the search draws.
    pub max: f64,
    /// Drawn uniformly in the logarithm (a gain or a weight) rather than in the value.
    pub log: bool,
}

const fn knob(name: &'static str, min: f64, max: f64, log: bool) -> Knob {
    Knob {
        name,
        min,
        max,
        log,
    }
}

/// Parameter values by name.
pub type Params = BTreeMap<String, f64>;

const CALIBRATED: &[Knob] = &[
    knob("steer_scale", 0.5, 2.0, true),
    knob("brake_scale", 0.5, 2.0, true),
];
const LOOKAHEAD: &[Knob] = &[
    knob("comfort_m", 0.06, 0.16, false),
    knob("headway_s", 0.3, 1.5, false),
];
const ZONES: &[Knob] = &[
    knob("stop_margin_m", 0.0, 0.15, false),
    knob("slowdown_margin_m", 0.05, 0.30, false),
    knob("slowdown_ratio", 0.2, 1.0, false),
    knob("time_before_collision_s", 0.0, 2.0, false),
];
const TTC: &[Knob] = &[
    knob("ttc_threshold_s", 0.1, 1.5, true),
    knob("rate_filter_s", 0.03, 0.3, true),
];
const BARRIER: &[Knob] = &[
    knob("safe_distance_m", 0.0, 0.15, false),
    knob("alpha_per_s", 0.5, 10.0, true),
    knob("steer_weight", 0.1, 10.0, true),
];
const WINDOW: &[Knob] = &[
    knob("margin_m", 0.0, 0.10, false),
    knob("clearance_cap_m", 0.1, 1.0, true),
    knob("heading_weight", 0.1, 3.0, true),
    knob("speed_weight", 0.1, 3.0, true),
];

/// The tunable parameters of assist `name` (empty for `paper-table1`, which is run as
/// printed; `None` for an unknown name).
pub fn knobs(name: &str) -> Option<&'static [Knob]> {
    Some(match name {
        "paper-table1" => &[],
        "veer-calibrated" | "paper-fig4-tuned" => CALIBRATED,
        "lookahead" | veer_presets::RECOMMENDED => LOOKAHEAD,
        "zones" => ZONES,
        "ttc-brake" => TTC,
        "barrier" => BARRIER,
        "window" => WINDOW,
        _ => return None,
    })
}

/// The defaults of assist `name`'s knobs: its preset's values.
///
/// # Errors
/// An unknown assist.
pub fn defaults(name: &str) -> Result<Params, String> {
    let list = knobs(name).ok_or_else(|| unknown(name))?;
    let law = veer_presets::by_name(name)
        .ok_or_else(|| unknown(name))?
        .settings
        .law;
    list.iter()
        .map(|k| {
            let v = match k.name {
                "steer_scale" | "brake_scale" => Some(1.0),
                key => get(&law, key),
            };
            v.map(|v| (k.name.to_string(), v))
                .ok_or_else(|| format!("assist `{name}`: no parameter `{}`", k.name))
        })
        .collect()
}

fn unknown(name: &str) -> String {
    let known: Vec<&str> = veer_presets::NAMES
        .iter()
        .copied()
        .filter(|n| knobs(n).is_some())
        .collect();
    format!(
        "unknown assist `{}`; known: {}",
        veer_input::excerpt(name),
        known.join(", ")
    )
}

/// Puts assist `name` with `params` on `scenario` (its robot's body; the scenario's sensor
/// mounts and settings kept). Parameters left out keep the preset's values.
///
/// # Errors
/// An unknown assist or parameter, or a value the law refuses.
pub fn configure(scenario: &mut Scenario, name: &str, params: &Params) -> Result<(), String> {
    let list = knobs(name).ok_or_else(|| unknown(name))?;
    for key in params.keys() {
        if !list.iter().any(|k| k.name == key) {
            let names: Vec<&str> = list.iter().map(|k| k.name).collect();
            return Err(format!(
                "assist `{name}`: unknown parameter `{key}`; known: {}",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ));
        }
    }
    let scale = |k: &str| params.get(k).copied().unwrap_or(1.0);
    scenario.use_preset(name, scale("steer_scale"), scale("brake_scale"))?;
    let mut law = scenario.assist.settings().law;
    if law.is_shaped() {
        return Ok(());
    }
    for (key, &v) in params {
        set(&mut law, key, v).map_err(|e| format!("assist `{name}`: {e}"))?;
    }
    scenario
        .use_point_law(law)
        .map_err(|e| format!("assist `{name}`: {e}"))
}

/// The value of parameter `key` of a point-based law.
fn get(law: &Law, key: &str) -> Option<f64> {
    let mut copy = *law;
    field(&mut copy, key).map(|f| *f)
}

/// Sets parameter `key` of a point-based law.
fn set(law: &mut Law, key: &str, v: f64) -> Result<(), String> {
    let f = field(law, key).ok_or_else(|| format!("no parameter `{key}` in this law"))?;
    *f = v;
    Ok(())
}

/// The field behind parameter `key` of a point-based law.
fn field<'a>(law: &'a mut Law, key: &str) -> Option<&'a mut f64> {
    Some(match (law, key) {
        (Law::Lookahead(l), "comfort_m") => &mut l.comfort_m,
        (Law::Lookahead(l), "headway_s") => &mut l.headway_s,
        (Law::Zones(z), "stop_margin_m") => &mut z.stop_margin_m,
        (Law::Zones(z), "slowdown_margin_m") => &mut z.slowdown_margin_m,
        (Law::Zones(z), "slowdown_ratio") => &mut z.slowdown_ratio,
        (Law::Zones(z), "time_before_collision_s") => &mut z.time_before_collision_s,
        (Law::TtcBrake(t), "ttc_threshold_s") => &mut t.ttc_threshold_s,
        (Law::TtcBrake(t), "rate_filter_s") => &mut t.rate_filter_s,
        (Law::Barrier(b), "safe_distance_m") => &mut b.safe_distance_m,
        (Law::Barrier(b), "alpha_per_s") => &mut b.alpha_per_s,
        (Law::Barrier(b), "steer_weight") => &mut b.steer_weight,
        (Law::Window(w), "margin_m") => &mut w.margin_m,
        (Law::Window(w), "clearance_cap_m") => &mut w.clearance_cap_m,
        (Law::Window(w), "heading_weight") => &mut w.heading_weight,
        (Law::Window(w), "speed_weight") => &mut w.speed_weight,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor() -> Scenario {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/corridor-straight.toml"
        );
        Scenario::load(std::path::Path::new(path)).unwrap()
    }

    #[test]
    fn every_knob_has_a_default_within_its_range_and_configures_a_course() {
        for name in veer_presets::NAMES {
            let list = knobs(name).unwrap();
            let d = defaults(name).unwrap();
            assert_eq!(d.len(), list.len(), "{name}");
            for k in list {
                let v = d[k.name];
                assert!(
                    k.min < k.max && v >= k.min && v <= k.max,
                    "{name}.{}: {v}",
                    k.name
                );
            }
            let mut s = corridor();
            configure(&mut s, name, &d).unwrap();
        }
        assert!(knobs("nope").is_none());
        let mut s = corridor();
        let bad: Params = [("alpha_per_s".to_string(), 1.0)].into();
        let e = configure(&mut s, "zones", &bad).unwrap_err();
        assert!(
            e.contains("alpha_per_s") && e.contains("stop_margin_m"),
            "{e}"
        );
        let neg: Params = [("alpha_per_s".to_string(), -1.0)].into();
        assert!(configure(&mut s, "barrier", &neg).is_err());
    }

    #[test]
    fn a_configured_value_reaches_the_law() {
        let mut s = corridor();
        let p: Params = [("ttc_threshold_s".to_string(), 0.9)].into();
        configure(&mut s, "ttc-brake", &p).unwrap();
        assert!(matches!(s.assist.settings().law, Law::TtcBrake(t) if t.ttc_threshold_s == 0.9));
    }
}
