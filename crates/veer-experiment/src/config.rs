//! What an experiment runs: courses, operators, seeds, the trial cap and the assist
//! presets, read from a TOML file (`experiments/paper.toml`) or taken from the defaults.
//!
//! Every key is optional; an unknown key is an error naming the key and its line.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The experiment's configuration. Keys and defaults are listed in `docs/experiment.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Scenario names (shipped scenarios) or paths of the courses, in report order.
    /// Default: `course-fig4`, `corridor-straight`, `course-fig4-mirrored`.
    pub courses: Vec<String>,
    /// Human-like operators by name (`veer_sim::operator::human::known_names`). Default:
    /// the set calibrated to the paper's Table 2, `person-1` .. `person-6`
    /// (`veer_sim::operator::human::PERSONS`).
    pub operators: Vec<String>,
    /// Repetitions per course and operator (operator and sensor noise differ). Default 20.
    pub seeds: u32,
    /// Most manual trials per series: after a collision the operator starts again, at most
    /// this many times in all (default 10).
    pub max_trials: u32,
    /// Root of every trial's seed (see [`crate::protocol::trial_seed`]). Default 2015.
    pub master_seed: u64,
    /// The assist preset of the main comparison. Default `veer-calibrated`.
    pub preset: String,
    /// Presets run in the assisted worst case only, for comparison. Default
    /// `["paper-table1"]`.
    pub compare_presets: Vec<String>,
    /// Also let each human-like operator drive with the assist on (not in the paper).
    /// Default true.
    pub human_assisted: bool,
    /// Force of the on/off operator while on, N. Default: eq. 31 at a 5 V stick, 0.5405 N.
    pub on_off_force_n: f64,
    /// Bootstrap resamples for the time ratio's interval. Default 2000.
    pub bootstrap_resamples: u32,
    /// Seed of the bootstrap. Default 7.
    pub bootstrap_seed: u64,
    /// Presets run on the same plan beside the main one (every mode), reported after it.
    /// Default `["recommended"]`: the paper's law and, beside it, the recommended assist.
    pub beside: Vec<String>,
    /// Every course's robot with this sensor layout instead of its own (the sensors'
    /// behaviour, `robot.sensor_model`, stays the course's). Default: none, each course's
    /// robot as it is.
    pub robot_layout: Option<veer_sim::robot::Layout>,
    /// Thresholds the run must meet (`[target]`, [`crate::target`]): with them the report
    /// has a target section and the command's exit follows its checks alone. Default: none.
    pub target: Option<Target>,
    /// The paper's law over a grid of steering and braking scales (`[frontier]`,
    /// [`crate::frontier`]): `frontier.csv`, a `frontier` key in `results.json`, a report
    /// section and `frontier.png`. Default: none.
    pub frontier: Option<FrontierConfig>,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            courses: DEFAULT_COURSES.iter().map(|s| s.to_string()).collect(),
            operators: veer_sim::operator::human::PERSONS
                .iter()
                .map(|s| s.to_string())
                .collect(),
            seeds: 20,
            max_trials: 10,
            master_seed: 2015,
            preset: "veer-calibrated".into(),
            compare_presets: vec!["paper-table1".into()],
            human_assisted: true,
            on_off_force_n: veer_assist::OnOff::default().force_on_n,
            bootstrap_resamples: 2000,
            bootstrap_seed: 7,
            beside: vec![veer_presets::RECOMMENDED.into()],
            robot_layout: None,
            target: None,
            frontier: None,
        }
    }
}

/// Most bootstrap resamples a configuration may ask for: 10^5 gives the interval's ends to
/// well under the sampling error of any plan veer runs, in a few MB.
pub const BOOTSTRAP_RESAMPLES_MAX: u32 = 100_000;

/// The most seeds per course and operator (`seeds`, `--seeds`): 10,000 seeds of the
/// paper's experiment take about a day on two cores.
pub const SEEDS_MAX: u32 = 10_000;

/// The most manual trials per series (`max_trials`).
pub const MAX_TRIALS_MAX: u32 = 1000;

/// The default courses: the Fig. 4-like course, the straight corridor of Fig. 2, and the
/// Fig. 4 course mirrored (jog to the right, obstacle on the left), so that parameters
/// are not fitted to one layout or one side.
pub const DEFAULT_COURSES: [&str; 3] = ["course-fig4", "corridor-straight", "course-fig4-mirrored"];

impl ExperimentConfig {
    /// Parses TOML text; `label` names it in errors.
    ///
    /// # Errors
    /// A one-line message with the label, line and key, or a value out of range.
    pub fn parse(text: &str, label: &str) -> Result<ExperimentConfig, String> {
        let cfg: ExperimentConfig = parse_toml(text, label)?;
        cfg.validate().map_err(|e| format!("{label}: {e}"))?;
        Ok(cfg)
    }

    /// Reads and parses a file, at most [`veer_input::limit::CONFIG_BYTES`] of it.
    ///
    /// # Errors
    /// As [`ExperimentConfig::parse`], or the file cannot be read (not a regular file,
    /// longer than the limit, not UTF-8).
    pub fn load(path: &Path) -> Result<ExperimentConfig, String> {
        let label = path.display().to_string();
        let text = veer_input::read_text(path, veer_input::limit::CONFIG_BYTES)
            .map_err(|e| e.to_string())?;
        ExperimentConfig::parse(&text, &label)
    }

    /// Checks the values serde cannot.
    ///
    /// # Errors
    /// The first bad field, as text.
    pub fn validate(&self) -> Result<(), String> {
        if self.courses.is_empty() {
            return Err("field `courses`: needs at least one course".into());
        }
        if self.operators.is_empty() {
            return Err("field `operators`: needs at least one operator".into());
        }
        for o in &self.operators {
            if veer_sim::operator::human::named(o).is_none() {
                return Err(format!(
                    "field `operators`: unknown operator `{}`; known: {}",
                    veer_input::excerpt(o),
                    veer_sim::operator::human::known_names()
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        for p in std::iter::once(&self.preset)
            .chain(&self.compare_presets)
            .chain(&self.beside)
        {
            if veer_presets::by_name(p).is_none() {
                return Err(format!(
                    "unknown preset `{}`; known: {}",
                    veer_input::excerpt(p),
                    veer_presets::NAMES.join(", ")
                ));
            }
        }
        if !(1..=SEEDS_MAX).contains(&self.seeds) {
            return Err(format!("field `seeds`: must be 1 to {SEEDS_MAX}"));
        }
        if !(1..=MAX_TRIALS_MAX).contains(&self.max_trials) {
            return Err(format!("field `max_trials`: must be 1 to {MAX_TRIALS_MAX}"));
        }
        if !(1..=BOOTSTRAP_RESAMPLES_MAX).contains(&self.bootstrap_resamples) {
            return Err(format!(
                "field `bootstrap_resamples`: must be 1 to {BOOTSTRAP_RESAMPLES_MAX} (0 gives \
                 no interval; each resample is kept in memory)"
            ));
        }
        if !(self.on_off_force_n.is_finite() && self.on_off_force_n > 0.0) {
            return Err("field `on_off_force_n`: must be a finite number > 0".into());
        }
        if let Some(f) = &self.frontier {
            f.validate(self.seeds)?;
        }
        if let Some(t) = &self.target {
            t.validate()?;
            if !self.human_assisted {
                return Err(
                    "field `target`: needs `human_assisted = true` (the target compares the \
                     operators with the assist against themselves manually)"
                        .into(),
                );
            }
        }
        Ok(())
    }
}

/// Parses TOML text into `T`; `label` names it in errors, which give the line and the key.
///
/// # Errors
/// A one-line message: `LABEL:LINE: field `KEY`: MESSAGE`, or `LABEL:LINE:COLUMN: MESSAGE`
/// for a syntax error. The message is the parser's, scrubbed ([`veer_input::scrub`]): the
/// TOML parser's own text shows the offending line of the file, which an error never does.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, label: &str) -> Result<T, String> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        let msg = veer_input::scrub(e.message());
        match e.span() {
            Some(s) => {
                let (l, c) = veer_input::line_col(text, s.start);
                format!("{label}:{l}:{c}: {msg}")
            }
            None => format!("{label}: {msg}"),
        }
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e
            .path()
            .to_string()
            .split('.')
            .map(veer_input::excerpt)
            .collect::<Vec<_>>()
            .join(".");
        let inner = e.into_inner();
        let line = inner.span().map(|s| veer_input::line_col(text, s.start).0);
        let msg = veer_input::scrub(inner.message());
        match line {
            Some(l) => format!("{label}:{l}: field `{path}`: {msg}"),
            None => format!("{label}: field `{path}`: {msg}"),
        }
    })
}

/// The thresholds of a target (`[target]`, [`crate::target`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Collisions with the assist may be at most this share of the manual ones (first
    /// trials, same seeds), 0 to 1.
    pub collision_share_max: f64,
    /// Mean time with the assist over mean manual time, over runs where both reached the
    /// goal, may be at most this.
    pub time_ratio_max: f64,
}

impl Target {
    /// Checks the values.
    ///
    /// # Errors
    /// The first bad field, as text.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.collision_share_max) {
            return Err("field `target.collision_share_max`: must be 0 to 1".into());
        }
        if !(self.time_ratio_max.is_finite() && self.time_ratio_max > 0.0) {
            return Err("field `target.time_ratio_max`: must be a finite number > 0".into());
        }
        Ok(())
    }
}

/// The grid of a frontier (`[frontier]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontierConfig {
    /// The preset whose gains are scaled (default `veer-calibrated`).
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Steering scales.
    pub steer_scales: Vec<f64>,
    /// Braking scales.
    pub brake_scales: Vec<f64>,
    /// Seed indices per course and operator (at most the experiment's `seeds`).
    pub seeds: u32,
}

fn default_preset() -> String {
    "veer-calibrated".into()
}

/// Most grid points a frontier may have.
pub const POINTS_MAX: usize = 400;

impl FrontierConfig {
    /// Checks the values against the experiment's `seeds`.
    ///
    /// # Errors
    /// The first bad field, as text.
    pub fn validate(&self, seeds: u32) -> Result<(), String> {
        if veer_presets::by_name(&self.preset).is_none() {
            return Err(format!(
                "field `frontier.preset`: unknown preset `{}`; known: {}",
                veer_input::excerpt(&self.preset),
                veer_presets::NAMES.join(", ")
            ));
        }
        let n = self.steer_scales.len() * self.brake_scales.len();
        if n == 0 || n > POINTS_MAX {
            return Err(format!(
                "field `frontier`: the grid needs 1 to {POINTS_MAX} points (steer_scales x \
                 brake_scales)"
            ));
        }
        if self
            .steer_scales
            .iter()
            .chain(&self.brake_scales)
            .any(|v| !(v.is_finite() && (0.0..=100.0).contains(v)))
        {
            return Err("field `frontier`: scales must be finite, 0 to 100".into());
        }
        if !(1..=seeds).contains(&self.seeds) {
            return Err(format!(
                "field `frontier.seeds`: must be 1 to the experiment's seeds ({seeds})"
            ));
        }
        Ok(())
    }

    /// The grid points, steering scale outer, braking inner.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.steer_scales
            .iter()
            .flat_map(|&s| self.brake_scales.iter().map(move |&b| (s, b)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_default_and_unknown_keys_fail() {
        assert_eq!(
            ExperimentConfig::parse("", "x").unwrap(),
            ExperimentConfig::default()
        );
        let e = ExperimentConfig::parse("seeds = 3\nsedes = 4\n", "f.toml").unwrap_err();
        assert!(e.contains("f.toml") && e.contains("sedes"), "{e}");
        let e = ExperimentConfig::parse("seeds = 0\n", "f.toml").unwrap_err();
        assert!(e.contains("seeds"), "{e}");
        for n in ["0", "4000000000"] {
            let e = ExperimentConfig::parse(&format!("bootstrap_resamples = {n}\n"), "f.toml")
                .unwrap_err();
            assert!(e.contains("bootstrap_resamples"), "{e}");
        }
    }

    #[test]
    fn errors_quote_no_line_of_the_file() {
        let secret = "-----BEGIN OPENSSH PRIVATE KEY-----\nb3BlbnNzaC1rZXktdjEAAAAABG5vbmU\n\
                      AWS_SECRET=wJalrXUtnFEMIK7MDENGbPxRfiCY\n";
        let e = ExperimentConfig::parse(secret, "f.toml").unwrap_err();
        assert!(e.starts_with("f.toml:1:"), "{e}");
        for part in ["BEGIN", "OPENSSH", "b3Blbn", "AWS_SECRET", "wJalr"] {
            assert!(!e.contains(part), "{e}");
        }
        let e =
            ExperimentConfig::parse("seeds = \"wJalrXUtnFEMIK7MDENG\"\n", "f.toml").unwrap_err();
        assert!(
            e.starts_with("f.toml:1: field `seeds`: invalid type"),
            "{e}"
        );
        assert!(!e.contains("wJalr"), "{e}");
    }

    #[test]
    fn a_robot_layout_is_read_by_name_and_an_unknown_one_names_its_line() {
        let cfg =
            ExperimentConfig::parse("seeds = 2\nrobot_layout = \"paper-fan\"\n", "f.toml").unwrap();
        assert_eq!(cfg.robot_layout, Some(veer_sim::robot::Layout::PaperFan));
        let e =
            ExperimentConfig::parse("seeds = 2\nrobot_layout = \"fan\"\n", "f.toml").unwrap_err();
        assert!(
            e.contains("f.toml") && e.contains(":2:") && e.contains("robot_layout"),
            "{e}"
        );
    }
}
