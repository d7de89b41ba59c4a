//! The node's parameters: defaults, the ROS 2 params-file format, and checks.
//!
//! A params file is YAML with the node's name (`veer`, `/veer` or `/**`) over
//! `ros__parameters`, as `ros2 run ... --ros-args --params-file` takes it:
//!
//! ```yaml
//! veer:
//!   ros__parameters:
//!     command_type: twist
//!     range_topics: [/ir/lf, /ir/lr, /ir/rf, /ir/rr]
//! ```
//!
//! Nested maps name parameters with dots, as ROS 2 does. Unknown names, wrong types and
//! values out of range are refused with the file, line and parameter.

use ros2_client::ParameterValue;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The node's name.
pub const NODE_NAME: &str = "veer";

/// The operator's and the filtered command's message type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CommandType {
    /// `ackermann_msgs/AckermannDriveStamped` (default): a stamped wheel angle and speed.
    Ackermann,
    /// `geometry_msgs/Twist`: speed and yaw rate, no stamp (the receive time stands in).
    Twist,
}

/// Every parameter of `veer ros`, with its default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// The assist preset (`recommended`, `veer-calibrated`, `paper-table1`, a baseline).
    pub assist_preset: String,
    /// Whether the assist filters the command; off, the operator's command passes through
    /// while fresh. Settable at run time (also by the `~/toggle` service).
    pub enabled: bool,
    /// `ackermann` or `twist`.
    pub command_type: CommandType,
    /// The sensors' names, in the preset's order: left front, left rear, right front,
    /// right rear.
    pub sensor_names: Vec<String>,
    /// One `sensor_msgs/Range` topic per sensor, same order.
    pub range_topics: Vec<String>,
    /// `nav_msgs/Odometry`.
    pub odom_topic: String,
    /// The operator's command in.
    pub cmd_in_topic: String,
    /// The filtered command out.
    pub cmd_out_topic: String,
    /// `veer_msgs/AssistState`, every cycle.
    pub state_topic: String,
    /// `diagnostic_msgs/DiagnosticArray`, at `diagnostics_rate_hz`.
    pub diagnostics_topic: String,
    /// The control loop's rate, Hz.
    pub control_rate_hz: f64,
    /// Rate of `/diagnostics`, Hz.
    pub diagnostics_rate_hz: f64,
    /// A range older than this is a stale-reading fault, s.
    pub range_timeout_s: f64,
    /// Odometry older than this is invalid odometry (a latched stop), s.
    pub odom_timeout_s: f64,
    /// Wheelbase, m (Twist steering, [`crate::mapping`]).
    pub wheelbase_m: f64,
    /// Mass, kg (braking force to deceleration).
    pub mass_kg: f64,
    /// The speed of a full push, m/s.
    pub speed_max_mps: f64,
    /// Frame of the filtered command and the state.
    pub frame_id: String,
}

impl Default for Params {
    fn default() -> Self {
        let names = ["lf", "lr", "rf", "rr"];
        Params {
            assist_preset: "recommended".into(),
            enabled: true,
            command_type: CommandType::Ackermann,
            sensor_names: names.iter().map(|n| n.to_string()).collect(),
            range_topics: names.iter().map(|n| format!("/range/{n}")).collect(),
            odom_topic: "/odom".into(),
            cmd_in_topic: "/cmd_in".into(),
            cmd_out_topic: "/cmd".into(),
            state_topic: "/veer/state".into(),
            diagnostics_topic: "/diagnostics".into(),
            control_rate_hz: 100.0,
            diagnostics_rate_hz: 2.0,
            range_timeout_s: 0.2,
            odom_timeout_s: 0.2,
            wheelbase_m: 0.16,
            mass_kg: 1.33,
            speed_max_mps: 0.5,
            frame_id: "base_link".into(),
        }
    }
}

/// The parameters settable while the node runs; the rest are read at start.
pub const RUNTIME_SETTABLE: &[&str] = &["enabled"];

/// The number of sensors of the presets.
pub const SENSORS: usize = 4;

impl Params {
    /// Reads a params file, at most [`veer_input::limit::PARAMS_BYTES`] of it.
    ///
    /// # Errors
    /// The file cannot be read (not a regular file, longer than the limit, not UTF-8), or
    /// as [`Params::parse`].
    pub fn load(path: &Path) -> Result<Params, String> {
        let label = path.display().to_string();
        let text = veer_input::read_text(path, veer_input::limit::PARAMS_BYTES)
            .map_err(|e| e.to_string())?;
        Params::parse(&text, &label)
    }

    /// Parses params-file text; `label` names it in errors.
    ///
    /// The node's parameters may come in more than one section (`veer` and `/**`, as ROS 2
    /// merges them); a parameter set in two of them is refused, naming both lines.
    ///
    /// # Errors
    /// `FILE:LINE: parameter NAME: ...` for a bad value, an unknown name (refused as soon as
    /// it is met), a wrong type, a NaN or infinite number, or a parameter given twice; the
    /// YAML parser's line for a syntax error. No error quotes more of the file than a few
    /// dozen characters of a name or value.
    pub fn parse(text: &str, label: &str) -> Result<Params, String> {
        let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(text)
            .map_err(|e| format!("{label}: {}", veer_input::scrub(&e.to_string())))?;
        let root = doc
            .as_mapping()
            .ok_or_else(|| format!("{label}: expected a map of node names"))?;
        let sections = Sections::of(text);
        let known = known_names();
        let mut flat: BTreeMap<String, (serde_json::Value, usize)> = BTreeMap::new();
        let mut found = false;
        for (node, body) in root {
            let name = node.as_str().unwrap_or("");
            if !matches!(name, "veer" | "/veer" | "/**") {
                continue; // another node's parameters
            }
            found = true;
            let lines = sections.of_node(name);
            let params = body
                .as_mapping()
                .and_then(|m| m.get("ros__parameters"))
                .ok_or_else(|| {
                    format!("{label}:{}: `{name}` has no `ros__parameters`", lines.start)
                })?;
            let mut section = Vec::new();
            flatten("", params, &known, &mut section).map_err(|(key, why)| {
                format!(
                    "{label}:{}: parameter {}: {why}",
                    line_in(text, &lines, &key),
                    veer_input::excerpt(&key)
                )
            })?;
            for (key, value) in section {
                let line = line_in(text, &lines, &key);
                if let Some((_, first)) = flat.get(&key) {
                    return Err(format!(
                        "{label}:{line}: parameter {key}: set again (first at line {first}); \
                         give each parameter once"
                    ));
                }
                flat.insert(key, (value, line));
            }
        }
        if !found {
            return Err(format!(
                "{label}: no parameters for node `veer` (keys `veer`, `/veer` or `/**`)"
            ));
        }
        let line_of = |key: &str| flat.get(key).map_or(0, |(_, line)| *line);
        let value = serde_json::Value::Object(
            flat.iter()
                .map(|(k, (v, _))| (k.clone(), v.clone()))
                .collect(),
        );
        let p: Params = serde_path_to_error::deserialize(value).map_err(|e| {
            let key = e.path().to_string();
            let key = key.split('[').next().unwrap_or("").to_string();
            let msg = veer_input::scrub(&e.into_inner().to_string());
            format!("{label}:{}: parameter {key}: {msg}", line_of(&key))
        })?;
        p.check()
            .map_err(|(key, msg)| format!("{label}:{}: parameter {key}: {msg}", line_of(key)))?;
        Ok(p)
    }

    /// Checks ranges and names.
    ///
    /// # Errors
    /// `(parameter, problem)`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if veer_presets::by_name(&self.assist_preset).is_none() {
            return Err((
                "assist_preset",
                format!(
                    "unknown preset `{}`; known: {}",
                    veer_input::excerpt(&self.assist_preset),
                    veer_presets::NAMES.join(", ")
                ),
            ));
        }
        let ranges: [(&'static str, f64, f64, f64); 7] = [
            ("control_rate_hz", self.control_rate_hz, 1.0, 1000.0),
            ("diagnostics_rate_hz", self.diagnostics_rate_hz, 0.1, 100.0),
            ("range_timeout_s", self.range_timeout_s, 0.001, 10.0),
            ("odom_timeout_s", self.odom_timeout_s, 0.001, 10.0),
            ("wheelbase_m", self.wheelbase_m, 0.01, 10.0),
            ("mass_kg", self.mass_kg, 0.01, 2000.0),
            ("speed_max_mps", self.speed_max_mps, 0.01, 20.0),
        ];
        for (key, v, lo, hi) in ranges {
            if !(v >= lo && v <= hi) {
                return Err((key, format!("must be in [{lo}, {hi}] (got {v})")));
            }
        }
        for (key, n) in [
            ("sensor_names", self.sensor_names.len()),
            ("range_topics", self.range_topics.len()),
        ] {
            if n != SENSORS {
                return Err((
                    key,
                    format!("the presets have {SENSORS} sensors (lf, lr, rf, rr); got {n}"),
                ));
            }
        }
        for (i, t) in self.range_topics.iter().enumerate() {
            check_topic(t).map_err(|e| {
                (
                    "range_topics",
                    format!("[{i}] `{}`: {e}", veer_input::excerpt(t)),
                )
            })?;
        }
        for (key, t) in [
            ("odom_topic", &self.odom_topic),
            ("cmd_in_topic", &self.cmd_in_topic),
            ("cmd_out_topic", &self.cmd_out_topic),
            ("state_topic", &self.state_topic),
            ("diagnostics_topic", &self.diagnostics_topic),
        ] {
            check_topic(t).map_err(|e| (key, format!("`{}`: {e}", veer_input::excerpt(t))))?;
        }
        if self.cmd_in_topic == self.cmd_out_topic {
            return Err((
                "cmd_out_topic",
                "must differ from cmd_in_topic (the node would filter its own output)".into(),
            ));
        }
        Ok(())
    }

    /// Every parameter as the ROS 2 parameter services show it.
    pub fn to_ros(&self) -> Vec<(&'static str, ParameterValue)> {
        use ParameterValue::{Boolean, Double, String as S, StringArray};
        vec![
            ("assist_preset", S(self.assist_preset.clone())),
            ("enabled", Boolean(self.enabled)),
            (
                "command_type",
                S(match self.command_type {
                    CommandType::Ackermann => "ackermann".into(),
                    CommandType::Twist => "twist".into(),
                }),
            ),
            ("sensor_names", StringArray(self.sensor_names.clone())),
            ("range_topics", StringArray(self.range_topics.clone())),
            ("odom_topic", S(self.odom_topic.clone())),
            ("cmd_in_topic", S(self.cmd_in_topic.clone())),
            ("cmd_out_topic", S(self.cmd_out_topic.clone())),
            ("state_topic", S(self.state_topic.clone())),
            ("diagnostics_topic", S(self.diagnostics_topic.clone())),
            ("control_rate_hz", Double(self.control_rate_hz)),
            ("diagnostics_rate_hz", Double(self.diagnostics_rate_hz)),
            ("range_timeout_s", Double(self.range_timeout_s)),
            ("odom_timeout_s", Double(self.odom_timeout_s)),
            ("wheelbase_m", Double(self.wheelbase_m)),
            ("mass_kg", Double(self.mass_kg)),
            ("speed_max_mps", Double(self.speed_max_mps)),
            ("frame_id", S(self.frame_id.clone())),
        ]
    }
}

/// A topic name as ROS 2 accepts it, absolute: `/` then `[A-Za-z0-9_/]`, no `//`, no
/// trailing `/`, no part starting with a digit.
///
/// # Errors
/// What is wrong.
pub fn check_topic(t: &str) -> Result<(), String> {
    if !t.starts_with('/') {
        return Err("must be absolute (start with `/`)".into());
    }
    if t.len() < 2 || t.ends_with('/') || t.contains("//") {
        return Err("empty part".into());
    }
    if let Some(c) = t
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '/'))
    {
        return Err(format!("`{c}` is not allowed (letters, digits, `_`, `/`)"));
    }
    if t.split('/')
        .skip(1)
        .any(|p| p.starts_with(|c: char| c.is_ascii_digit()))
    {
        return Err("a part may not start with a digit".into());
    }
    Ok(())
}

/// The names of every parameter.
fn known_names() -> Vec<String> {
    match serde_json::to_value(Params::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Appends the parameters under `v` to `out` as `(dotted name, value)`, in the file's order.
///
/// # Errors
/// `(name, problem)`: a name not in `known` (at the first one met), a NaN or infinite
/// number, or a value no parameter can hold.
fn flatten(
    prefix: &str,
    v: &serde_yaml_ng::Value,
    known: &[String],
    out: &mut Vec<(String, serde_json::Value)>,
) -> Result<(), (String, String)> {
    if let Some(m) = v.as_mapping() {
        for (k, v) in m {
            let k = match k {
                serde_yaml_ng::Value::String(s) => s.clone(),
                other => serde_yaml_ng::to_string(other)
                    .unwrap_or_default()
                    .trim()
                    .to_string(),
            };
            let name = if prefix.is_empty() {
                k
            } else {
                format!("{prefix}.{k}")
            };
            flatten(&name, v, known, out)?;
        }
        Ok(())
    } else {
        if !known.iter().any(|k| k == prefix) {
            return Err((
                prefix.to_string(),
                format!("unknown parameter; known: {}", known.join(", ")),
            ));
        }
        let json = to_json(v).map_err(|why| (prefix.to_string(), why))?;
        out.push((prefix.to_string(), json));
        Ok(())
    }
}

/// A parameter's value as JSON, for the typed read.
///
/// # Errors
/// A NaN or infinite number (`.nan`, `.inf`: JSON has no such number, and no parameter
/// takes one), a map inside a list, or a tagged value.
fn to_json(v: &serde_yaml_ng::Value) -> Result<serde_json::Value, String> {
    use serde_yaml_ng::Value as Y;
    Ok(match v {
        Y::Null => serde_json::Value::Null,
        Y::Bool(b) => serde_json::Value::Bool(*b),
        Y::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into()
            } else if let Some(u) = n.as_u64() {
                u.into()
            } else {
                let f = n.as_f64().unwrap_or(f64::NAN);
                let spelled = if f.is_nan() {
                    ".nan"
                } else if f > 0.0 {
                    ".inf"
                } else {
                    "-.inf"
                };
                serde_json::Number::from_f64(f)
                    .map(serde_json::Value::Number)
                    .ok_or_else(|| format!("`{spelled}` is not a finite number"))?
            }
        }
        Y::String(s) => serde_json::Value::String(s.clone()),
        Y::Sequence(items) => serde_json::Value::Array(
            items
                .iter()
                .map(|item| match item {
                    Y::Mapping(_) | Y::Sequence(_) => {
                        Err("a list holds numbers, strings or booleans, not lists or maps".into())
                    }
                    other => to_json(other),
                })
                .collect::<Result<_, _>>()?,
        ),
        // Maps are flattened before a value gets here; one inside a list is refused above.
        Y::Mapping(_) => return Err("a map is no parameter value".into()),
        Y::Tagged(_) => return Err("a tagged value (`!tag`) is no parameter value".into()),
    })
}

/// Where the node sections of a params file are: the lines of its top-level keys.
struct Sections {
    /// `(key, 1-based line)` of every top-level key written in block style, in order.
    keys: Vec<(String, usize)>,
    /// Lines in the text.
    lines: usize,
}

impl Sections {
    fn of(text: &str) -> Sections {
        let mut keys = Vec::new();
        let mut lines = 0;
        for (i, l) in text.lines().enumerate() {
            lines = i + 1;
            if l.starts_with([' ', '\t', '#', '-']) || l.is_empty() {
                continue;
            }
            if let Some((k, _)) = l.split_once(':') {
                let k = k.trim().trim_matches(['"', '\'']);
                keys.push((k.to_string(), i + 1));
            }
        }
        Sections { keys, lines }
    }

    /// The lines of node `name`'s section, from its key to the line before the next
    /// top-level key (the whole text if the key is not found at the left margin).
    fn of_node(&self, name: &str) -> std::ops::Range<usize> {
        let Some(k) = self.keys.iter().position(|(k, _)| k == name) else {
            return 1..self.lines + 1;
        };
        let start = self.keys[k].1;
        let end = self.keys.get(k + 1).map_or(self.lines + 1, |(_, l)| *l);
        start..end
    }
}

/// The 1-based line of the dotted parameter `key` within the lines `section` (each part
/// searched after the line of the one before); the section's first line if not found.
fn line_in(text: &str, section: &std::ops::Range<usize>, key: &str) -> usize {
    let mut from = section.start;
    for part in key.split('.') {
        let found = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .skip(from)
            .take_while(|(n, _)| *n < section.end)
            .find(|(_, l)| {
                let l = l.trim_start().trim_start_matches(['"', '\'']);
                l.strip_prefix(part).is_some_and(|r| {
                    r.trim_start_matches(['"', '\''])
                        .trim_start()
                        .starts_with(':')
                })
            });
        match found {
            Some((n, _)) => from = n,
            None => break,
        }
    }
    from
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_params_file_sets_what_it_names_and_keeps_the_rest() {
        let p = Params::parse(
            "other_node:\n  ros__parameters:\n    x: 1\n/veer:\n  ros__parameters:\n    command_type: twist\n    control_rate_hz: 50.0\n    range_topics: [/ir/a, /ir/b, /ir/c, /ir/d]\n",
            "p.yaml",
        )
        .unwrap();
        assert_eq!(p.command_type, CommandType::Twist);
        assert_eq!(p.control_rate_hz, 50.0);
        assert_eq!(p.range_topics[3], "/ir/d");
        assert_eq!(p.odom_topic, "/odom");
    }

    #[test]
    fn bad_params_name_the_file_line_and_parameter() {
        let cases = [
            (
                "veer:\n  ros__parameters:\n    control_rate_hz: 0.0\n",
                "p.yaml:3: parameter control_rate_hz: must be in [1, 1000]",
            ),
            (
                "veer:\n  ros__parameters:\n    gain: 2.0\n",
                "p.yaml:3: parameter gain: unknown parameter; known: assist_preset, ",
            ),
            (
                "veer:\n  ros__parameters:\n    mass_kg: .nan\n",
                "p.yaml:3: parameter mass_kg: `.nan` is not a finite number",
            ),
            (
                "veer:\n  ros__parameters:\n    mass_kg: -.inf\n",
                "p.yaml:3: parameter mass_kg: `-.inf` is not a finite number",
            ),
            (
                "veer:\n  ros__parameters:\n    range_topics: [/a, .inf, /c, /d]\n",
                "p.yaml:3: parameter range_topics: `.inf` is not a finite number",
            ),
            (
                "veer:\n  ros__parameters:\n    enabled: maybe\n",
                "p.yaml:3: parameter enabled: invalid type",
            ),
            (
                "veer:\n  ros__parameters:\n    odom_topic: odom\n",
                "p.yaml:3: parameter odom_topic: `odom`: must be absolute",
            ),
            (
                "veer:\n  ros__parameters:\n    range_topics: [/a, /b]\n",
                "p.yaml:3: parameter range_topics: the presets have 4 sensors",
            ),
            (
                "veer:\n  ros__parameters:\n    assist_preset: fast\n",
                "p.yaml:3: parameter assist_preset: unknown preset `fast`",
            ),
            (
                "veer:\n  ros__parameters:\n    cmd_out_topic: /cmd_in\n",
                "p.yaml:3: parameter cmd_out_topic: must differ",
            ),
            (
                "talker:\n  ros__parameters: {}\n",
                "p.yaml: no parameters for node `veer`",
            ),
            ("veer: [1\n", "p.yaml: "),
        ];
        for (text, want) in cases {
            let e = Params::parse(text, "p.yaml").unwrap_err();
            assert!(e.starts_with(want), "{text:?}: got {e}");
        }
    }

    #[test]
    fn a_second_node_section_gives_its_own_lines() {
        let text = "/**:\n  ros__parameters:\n    enabled: true\n    mass_kg: 2.0\n\
                    veer:\n  ros__parameters:\n    control_rate_hz: 50.0\n    mass_kg: 0.0\n";
        // mass_kg is given in both sections: refused at the second, naming the first.
        let e = Params::parse(text, "p.yaml").unwrap_err();
        assert_eq!(
            e,
            "p.yaml:8: parameter mass_kg: set again (first at line 4); give each parameter once"
        );
        let text = "/**:\n  ros__parameters:\n    enabled: true\n    wheelbase_m: 0.2\n\
                    veer:\n  ros__parameters:\n    control_rate_hz: 50.0\n    mass_kg: 0.0\n";
        let e = Params::parse(text, "p.yaml").unwrap_err();
        assert!(
            e.starts_with("p.yaml:8: parameter mass_kg: must be in"),
            "{e}"
        );
        let text = "/**:\n  ros__parameters:\n    enabled: true\n\
                    veer:\n  ros__parameters:\n    control_rate_hz: 50.0\n    gain: 1\n";
        let e = Params::parse(text, "p.yaml").unwrap_err();
        assert!(e.starts_with("p.yaml:7: parameter gain: unknown"), "{e}");
        let text = "/**:\n  ros__parameters:\n    enabled: false\n\
                    veer:\n  ros__parameters:\n    control_rate_hz: 50.0\n";
        let p = Params::parse(text, "p.yaml").unwrap();
        assert!(!p.enabled && p.control_rate_hz == 50.0);
    }

    #[test]
    fn errors_quote_at_most_a_few_dozen_characters_of_the_file() {
        let long = "k".repeat(1 << 20);
        for text in [
            format!("veer:\n  ros__parameters:\n    odom_topic: /{long}x-\n"),
            // YAML takes keys up to 1024 characters (a longer one is a syntax error).
            format!("veer:\n  ros__parameters:\n    {}: 1\n", &long[..1000]),
            format!("veer:\n  ros__parameters:\n    enabled: \"{long}\"\n"),
            format!("veer:\n  ros__parameters:\n    assist_preset: {long}\n"),
        ] {
            let e = Params::parse(&text, "p.yaml").unwrap_err();
            assert!(
                e.starts_with("p.yaml:3: parameter "),
                "{}",
                &e[..200.min(e.len())]
            );
            assert!(e.len() < 500, "{}", &e[..500]);
        }
        let secret = "-----BEGIN OPENSSH PRIVATE KEY-----\nb3BlbnNzaC1rZXktdjEAAAAABG5vbmU\n\
                      -----END OPENSSH PRIVATE KEY-----\nAWS_SECRET=wJalrXUtnFEMIK7MDENG\n";
        let e = Params::parse(secret, "p.yaml").unwrap_err();
        assert!(e.starts_with("p.yaml: "), "{e}");
        for part in ["BEGIN", "b3Blbn", "AWS_SECRET", "wJalr"] {
            assert!(!e.contains(part), "{e}");
        }
    }

    #[test]
    fn topics_follow_ros_naming() {
        assert!(check_topic("/range/lf").is_ok());
        for bad in ["range", "/", "/a//b", "/a/", "/a b", "/1a", "/a-b"] {
            assert!(check_topic(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_defaults_pass_their_own_checks_and_show_every_parameter() {
        let p = Params::default();
        p.check().unwrap();
        let json = serde_json::to_value(&p).unwrap();
        assert_eq!(p.to_ros().len(), json.as_object().unwrap().len());
    }
}
