//! Scenario files: a TOML description of robot, sensors, assist, world, start, goal,
//! operator, timing and seed, checked strictly. Every key, unit and default is documented in
//! `docs/scenarios.md`.
//!
//! Errors name the file, line, column and field: syntax, unknown keys and wrong types come
//! from the TOML parser and serde (with the field path); values out of range are checked
//! after parsing and located in the document by their path.

use crate::geometry::{Shape, Vec2, World};
use crate::lidar::Lidar;
use crate::odometry::Encoder;
use crate::operator::human::{self, Human, HumanParams};
use crate::operator::{Constant, OnOff, Operator, Replay};
use crate::robot::differential::DiffBase;
use crate::robot::{Footprint, Layout, Robot};
use crate::sensor::{Faults, IrModel, NearBehaviour, SensorSpec};
use crate::sim::{ContactMode, Goal, MAX_SENSORS, Pose, Setup, SimAssist, Timing};
use crate::vehicle::{DiffDriveParams, RobotKind, SteeringActuator, VehicleParams};
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};
use veer_assist::param::{Kind, Params, SetError};
pub mod bounds;

use veer_assist::{
    DegradedMode, FaultPolicy, Law, Limits, Lookahead, RangeGuard, SensorConfig, SensorMount,
    Settings, Shaping, Side, preset,
};

/// A scenario that failed to load: where, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The file (or a label for text that came from elsewhere).
    pub file: String,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// 1-based column, if known.
    pub column: Option<usize>,
    /// Dotted path of the field, if known (`robot.vehicle.mass_kg`, `world.walls[2].points`).
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        if let Some(field) = &self.field {
            write!(f, ": field `{field}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

// ------------------------------------------------------------------ file format

/// The file as written. Every table is optional and has documented defaults.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    description: Option<String>,
    seed: Option<u64>,
    #[serde(default)]
    timing: Timing,
    #[serde(default)]
    robot: RobotFile,
    #[serde(default)]
    assist: AssistFile,
    #[serde(default)]
    world: WorldFile,
    #[serde(default)]
    start: Pose,
    goal: Option<Goal>,
    #[serde(default)]
    contact: ContactMode,
    #[serde(default)]
    operator: OperatorSpec,
    #[serde(default)]
    course: CourseFile,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    #[serde(default)]
    kind: KindFile,
    vehicle: Option<VehicleParams>,
    steering: Option<SteeringFile>,
    differential: Option<DiffFile>,
    #[serde(default)]
    footprint: FootprintFile,
    #[serde(default)]
    sensor_model: IrModelFile,
    sensors: Option<Vec<SensorFile>>,
    layout: Option<Layout>,
    #[serde(default)]
    odometry: Encoder,
    lidar: Option<Lidar>,
}

/// `robot.kind`.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
enum KindFile {
    /// The front-steered car of eq. 3-10.
    #[default]
    Car,
    /// Two driven wheels and casters.
    Differential,
}

/// `[robot.differential]`: every key optional, laid over `base`'s.
#[derive(Debug, Deserialize, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct DiffFile {
    base: Option<DiffBase>,
    track_width_m: Option<f64>,
    mass_kg: Option<f64>,
    time_constant_s: Option<f64>,
    linear_accel_max_mps2: Option<f64>,
    angular_accel_max_radps2: Option<f64>,
    linear_speed_max_mps: Option<f64>,
    angular_speed_max_radps: Option<f64>,
    wheel_speed_max_mps: Option<f64>,
}

impl DiffFile {
    fn over(&self, b: DiffDriveParams) -> DiffDriveParams {
        DiffDriveParams {
            track_width_m: self.track_width_m.unwrap_or(b.track_width_m),
            mass_kg: self.mass_kg.unwrap_or(b.mass_kg),
            time_constant_s: self.time_constant_s.unwrap_or(b.time_constant_s),
            linear_accel_max_mps2: self
                .linear_accel_max_mps2
                .unwrap_or(b.linear_accel_max_mps2),
            angular_accel_max_radps2: self
                .angular_accel_max_radps2
                .unwrap_or(b.angular_accel_max_radps2),
            linear_speed_max_mps: self.linear_speed_max_mps.unwrap_or(b.linear_speed_max_mps),
            angular_speed_max_radps: self
                .angular_speed_max_radps
                .unwrap_or(b.angular_speed_max_radps),
            wheel_speed_max_mps: self.wheel_speed_max_mps.unwrap_or(b.wheel_speed_max_mps),
        }
    }
}

/// `[robot.footprint]`: every key optional, laid over the robot's own outline (the car's,
/// or the named differential robot's).
#[derive(Debug, Deserialize, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct FootprintFile {
    length_m: Option<f64>,
    width_m: Option<f64>,
    centre_offset_m: Option<f64>,
}

impl FootprintFile {
    fn over(&self, b: Footprint) -> Footprint {
        Footprint {
            length_m: self.length_m.unwrap_or(b.length_m),
            width_m: self.width_m.unwrap_or(b.width_m),
            centre_offset_m: self.centre_offset_m.unwrap_or(b.centre_offset_m),
        }
    }
}

/// Which sensor model the keys of a `sensor_model` table start from.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
enum SensorBase {
    /// The GP2Y0A21 datasheet defaults ([`IrModel::default`]).
    #[default]
    Gp2y0a21,
    /// The model veer used before ([`IrModel::idealised`]).
    Idealised,
}

/// A sensor model as written: every key optional, laid over `base` (robot level) or over
/// the robot's model (per sensor).
#[derive(Debug, Deserialize, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct IrModelFile {
    base: Option<SensorBase>,
    near: Option<NearBehaviour>,
    noise_sd_m: Option<f64>,
    noise_sd_per_m2: Option<f64>,
    update_period_s: Option<f64>,
    update_jitter_s: Option<f64>,
    latency_s: Option<f64>,
    beam_rays: Option<u32>,
    beam_width_rad: Option<f64>,
    faults: Option<Faults>,
}

impl IrModelFile {
    /// The model these keys describe, starting from `base` unless the file names one.
    fn over(&self, base: IrModel) -> IrModel {
        let mut m = match self.base {
            None => base,
            Some(SensorBase::Gp2y0a21) => IrModel::default(),
            Some(SensorBase::Idealised) => IrModel::idealised(),
        };
        m.near = self.near.unwrap_or(m.near);
        m.noise_sd_m = self.noise_sd_m.unwrap_or(m.noise_sd_m);
        m.noise_sd_per_m2 = self.noise_sd_per_m2.unwrap_or(m.noise_sd_per_m2);
        m.update_period_s = self.update_period_s.unwrap_or(m.update_period_s);
        m.update_jitter_s = self.update_jitter_s.unwrap_or(m.update_jitter_s);
        m.latency_s = self.latency_s.unwrap_or(m.latency_s);
        m.beam_rays = self.beam_rays.unwrap_or(m.beam_rays);
        m.beam_width_rad = self.beam_width_rad.unwrap_or(m.beam_width_rad);
        m.faults = self.faults.unwrap_or(m.faults);
        m
    }
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(default, deny_unknown_fields)]
struct SteeringFile {
    max_angle_rad: f64,
    max_rate_radps: f64,
    time_constant_s: f64,
}

impl Default for SteeringFile {
    fn default() -> Self {
        let s = SteeringActuator::default();
        SteeringFile {
            max_angle_rad: s.max_angle_rad,
            max_rate_radps: s.max_rate_radps,
            time_constant_s: s.time_constant_s,
        }
    }
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum SideFile {
    Left,
    Right,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    name: String,
    side: SideFile,
    offset_m: f64,
    lateral_m: Option<f64>,
    angle_rad: Option<f64>,
    range_min_m: Option<f64>,
    range_max_m: Option<f64>,
    model: Option<IrModelFile>,
}

/// A shaping law as written: `{ law = "root", gain = 0.002, n = 3 }`.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct LawFile {
    law: LawKind,
    gain: Option<f64>,
    n: Option<u32>,
    p: Option<f64>,
    q: Option<f64>,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum LawKind {
    Off,
    Linear,
    Root,
    RootContinuous,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LawPairFile {
    steer: LawFile,
    brake: LawFile,
}

#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct AssistFile {
    enabled: bool,
    preset: String,
    steer_scale: f64,
    brake_scale: f64,
    laws: Option<Vec<LawPairFile>>,
    limits: Limits,
    fault_policy: FaultPolicy,
    watchdog_timeout_s: f64,
    clock_skew_s: f64,
    neutral_force_n: f64,
    brake_fade_speed_mps: f64,
    fault_hold_s: f64,
    fault_clear_cycles: u32,
    speed_max_mps: f64,
    brake_decel_mps2: f64,
    reverse_gate_mps: f64,
    range_guard: OverlayFile,
    degraded: DegradedMode,
    lookahead: Option<OverlayFile>,
}

/// A table of declared parameters as the file gives it (`[assist.range_guard]`,
/// `[assist.lookahead]`): any subset of the struct's fields ([`Params::PARAMS`]), set over a
/// base through the struct's `set` ([`Overlay::read`]). Unknown keys and values of the wrong
/// kind are refused by name there; ranges are checked on the document first
/// ([`bounds::check`], from the same declarations).
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(transparent)]
struct OverlayFile(toml::Table);

/// The keys of an [`OverlayFile`], checked: each a parameter of `T` with a value it holds.
#[derive(Debug, Clone, PartialEq)]
struct Overlay<T> {
    keys: Vec<(&'static str, f64)>,
    of: std::marker::PhantomData<T>,
}

impl<T: Params> Overlay<T> {
    /// The keys of `file`, the table at `path` (`assist.lookahead`), checked against `T`.
    fn read(file: &OverlayFile, path: &str) -> Result<Overlay<T>, Invalid> {
        let mut keys = Vec::new();
        for (k, v) in &file.0 {
            let at = format!("{path}.{}", veer_input::excerpt(k));
            let Some(p) = T::PARAMS.iter().find(|p| p.name == k) else {
                let near = nearest(k, T::PARAMS.iter().map(|p| p.name))
                    .map_or_else(String::new, |n| format!(" (did you mean `{n}`?)"));
                let all: Vec<String> = T::PARAMS.iter().map(|p| format!("`{}`", p.name)).collect();
                return Err((
                    at,
                    format!(
                        "unknown field `{}`{near}, expected one of {}",
                        veer_input::excerpt(k),
                        all.join(", ")
                    ),
                ));
            };
            let x = match (p.kind, v) {
                (Kind::Bool, toml::Value::Boolean(b)) => f64::from(u8::from(*b)),
                (Kind::Real, toml::Value::Float(x)) => *x,
                (Kind::Real | Kind::Count, toml::Value::Integer(i)) => *i as f64,
                (kind, _) => return Err((at, SetError::WrongKind(kind).to_string())),
            };
            let mut probe = T::default();
            probe
                .set(p.name, x)
                .map_err(|e| (at.clone(), e.to_string()))?;
            keys.push((p.name, x));
        }
        Ok(Overlay {
            keys,
            of: std::marker::PhantomData,
        })
    }

    /// `base` under these keys.
    fn over(&self, mut base: T) -> T {
        for &(k, x) in &self.keys {
            // Each key and value was checked against `T` when read.
            if base.set(k, x).is_err() {
                debug_assert!(false, "overlay key `{k}` was checked when read");
            }
        }
        base
    }
}

/// The name in `names` nearest `key` by edit distance, if it is near enough to be a typo
/// (at most a third of its length away).
fn nearest<'a>(key: &str, names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    names
        .map(|n| (strsim::levenshtein(key, n), n))
        .filter(|&(d, n)| d * 3 <= n.len().max(3))
        .min_by_key(|&(d, _)| d)
        .map(|(_, n)| n)
}

impl Default for AssistFile {
    fn default() -> Self {
        let s = Settings::default();
        AssistFile {
            enabled: true,
            preset: veer_presets::RECOMMENDED.into(),
            steer_scale: 1.0,
            brake_scale: 1.0,
            laws: None,
            limits: Limits::DEFAULT,
            fault_policy: FaultPolicy::ObstacleAtMinRange,
            watchdog_timeout_s: s.watchdog_timeout_s,
            clock_skew_s: s.clock_skew_s,
            neutral_force_n: s.neutral_force_n,
            brake_fade_speed_mps: s.brake_fade_speed_mps,
            fault_hold_s: s.fault_hold_s,
            fault_clear_cycles: s.fault_clear_cycles,
            speed_max_mps: s.speed_max_mps,
            brake_decel_mps2: s.brake_decel_mps2,
            reverse_gate_mps: s.reverse_gate_mps,
            range_guard: OverlayFile::default(),
            degraded: DegradedMode::DEFAULT,
            lookahead: None,
        }
    }
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    /// An occupancy-grid map (map_server YAML), relative to the scenario file.
    #[serde(default)]
    map: Option<String>,
    #[serde(default)]
    walls: Vec<PointsFile>,
    #[serde(default)]
    polygons: Vec<PointsFile>,
    #[serde(default)]
    rects: Vec<RectFile>,
    #[serde(default)]
    circles: Vec<CircleFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointsFile {
    points: Vec<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RectFile {
    centre: [f64; 2],
    size: [f64; 2],
    #[serde(default)]
    angle_rad: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CircleFile {
    centre: [f64; 2],
    radius_m: f64,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct CourseFile {
    #[serde(default)]
    path: Vec<[f64; 2]>,
}

/// Who drives, as written in the `[operator]` table.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorSpec {
    /// `"on-off"` (the paper's worst case), `"constant"`, `"human"` or `"replay"`.
    pub kind: OperatorKind,
    /// Force while on (`on-off`), N. Default: eq. 31 at 5 V, 0.5405 N.
    pub force_on_n: f64,
    /// Constant steering (`constant`), rad, positive left. Default 0.
    pub steer_rad: f64,
    /// Constant force (`constant`), N. Default 0.3.
    pub force_n: f64,
    /// Built-in human operator (`human`): `"operator-1"` (skilled) .. `"operator-6"`
    /// (unskilled), or the Table 2 set `"person-1"` .. `"person-6"`. Default:
    /// `operator-1`'s parameters.
    pub name: Option<String>,
    /// Human parameter overrides (`human`), applied over `name`'s: any field of
    /// [`HumanParams`], e.g. `human = { delay_s = 0.3 }`.
    pub human: Option<toml::Table>,
    /// Recorded drive (`replay`): a CSV file, relative to the scenario file's folder.
    pub file: Option<String>,
    /// Folder that a relative `file` is resolved against; set by [`Scenario::load`] (not a
    /// key of the file). `None` means the working directory.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// The kinds of operator a scenario can name.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum OperatorKind {
    /// Forward force on until the goal, no steering.
    #[default]
    OnOff,
    /// The same command throughout.
    Constant,
    /// A human-like driver following `course.path` ([`Human`]).
    Human,
    /// A recorded drive played back from CSV ([`Replay`]).
    Replay,
}

impl Default for OperatorSpec {
    fn default() -> Self {
        OperatorSpec {
            kind: OperatorKind::OnOff,
            force_on_n: OnOff::default().force_on_n,
            steer_rad: 0.0,
            force_n: 0.3,
            name: None,
            human: None,
            file: None,
            base_dir: None,
        }
    }
}

impl OperatorSpec {
    /// The human parameters this spec describes: `name`'s (or the defaults), with the
    /// `human` overrides applied, checked.
    ///
    /// # Errors
    /// `(field path, message)`, e.g. `("operator.human.delay_s", "must be ...")`.
    pub fn human_params(&self) -> Result<HumanParams, (String, String)> {
        let base = match &self.name {
            None => HumanParams::default(),
            Some(n) => human::named(n).ok_or_else(|| {
                (
                    "operator.name".to_string(),
                    format!(
                        "unknown operator `{}`; known: {}",
                        veer_input::excerpt(n),
                        human::known_names().collect::<Vec<_>>().join(", ")
                    ),
                )
            })?,
        };
        let params = match &self.human {
            None => base,
            Some(over) => {
                let mut table = toml::Table::try_from(base)
                    .map_err(|e| ("operator.human".to_string(), e.to_string()))?;
                for (k, v) in over {
                    table.insert(k.clone(), v.clone());
                }
                serde_path_to_error::deserialize::<_, HumanParams>(toml::Value::Table(table))
                    .map_err(|e| {
                        let path = e.path().to_string();
                        let msg = veer_input::scrub(&e.into_inner().to_string());
                        let field = if path.is_empty() || path == "." {
                            // An unknown key: serde names it in the message.
                            "operator.human".to_string()
                        } else {
                            format!("operator.human.{}", bounded_path(&path))
                        };
                        (field, msg)
                    })?
            }
        };
        params.validate().map_err(|(f, why)| {
            let field = if self.human.as_ref().is_some_and(|h| h.contains_key(f)) {
                format!("operator.human.{f}")
            } else {
                "operator.name".to_string()
            };
            (field, why)
        })?;
        Ok(params)
    }

    /// A fresh operator of this kind. `path_m` is the course's centre line (world frame,
    /// m), which a human operator follows.
    ///
    /// # Errors
    /// A message naming the field: bad human parameters, a course path too short for a
    /// human, a replay without `file` or with a file that cannot be read.
    pub fn build(&self, path_m: &[[f64; 2]]) -> Result<Box<dyn Operator>, String> {
        Ok(match self.kind {
            OperatorKind::OnOff => Box::new(OnOff {
                force_on_n: self.force_on_n,
            }),
            OperatorKind::Constant => Box::new(Constant {
                steer_rad: self.steer_rad,
                force_n: self.force_n,
            }),
            OperatorKind::Human => {
                let p = self
                    .human_params()
                    .map_err(|(f, why)| format!("field `{f}`: {why}"))?;
                Box::new(Human::new(p, path_m).map_err(|e| format!("operator: {e}"))?)
            }
            OperatorKind::Replay => {
                let file = self.file.as_deref().ok_or_else(|| {
                    "field `operator.file`: is required for kind `replay`".to_string()
                })?;
                let path = match &self.base_dir {
                    Some(d) => d.join(file),
                    None => PathBuf::from(file),
                };
                Box::new(
                    Replay::from_file(&path).map_err(|e| format!("field `operator.file`: {e}"))?,
                )
            }
        })
    }
}

// ------------------------------------------------------------------ the loaded scenario

/// A checked scenario, ready to simulate.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name (the file's `name`, or its stem).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Seed for noise and operators. Default 1.
    pub seed: u64,
    /// The simulator's setup.
    pub setup: Setup,
    /// The assist configuration (kept even when the assist is disabled, so `--assist on`
    /// can switch it on).
    pub assist: SimAssist,
    /// Who drives.
    pub operator: OperatorSpec,
    /// The assist preset the assist was made from, as a run names it: the file's
    /// `[assist] preset` (`recommended` without one) or the last [`Scenario::use_preset`]'s
    /// name; with `, laws from the file` when the file gives `[[assist.laws]]`, and `custom`
    /// after [`Scenario::use_laws`] or [`Scenario::use_point_law`].
    pub assist_preset: String,
    /// The course's centre line, m (for human-like operators and maps); may be empty.
    pub path_m: Vec<[f64; 2]>,
    /// The world as shapes (for drawing).
    pub shapes: Vec<Shape>,
    /// The `[assist.range_guard]` keys the file gave: they stay over the guard of whichever
    /// law [`Scenario::use_preset`] and its kin put in.
    range_guard_keys: Overlay<RangeGuard>,
    /// The `[assist.lookahead]` keys the file gave, if any: they stay over the law a
    /// lookahead preset puts in ([`Scenario::use_preset`]), so a course set run with a
    /// preset (an experiment, a sweep of one parameter) keeps them.
    lookahead_keys: Option<Overlay<Lookahead>>,
}

impl Scenario {
    /// Loads and checks a scenario file.
    ///
    /// # Errors
    /// A [`ScenarioError`] naming the file, line, column and field.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let label = path.display().to_string();
        let text = veer_input::read_text(path, veer_input::limit::SCENARIO_BYTES).map_err(|e| {
            ScenarioError {
                file: label.clone(),
                line: e.line(),
                column: None,
                field: None,
                message: e.reason(),
            }
        })?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scenario");
        let mut scenario = Scenario::parse_in(&text, &label, stem, path.parent())?;
        scenario.operator.base_dir = path.parent().map(Path::to_path_buf);
        // What `veer run` would refuse is refused here, so `veer check` says it first.
        if scenario.operator.kind == OperatorKind::Replay
            && let Err(message) = scenario.operator.build(&scenario.path_m)
        {
            let (line, column) = span_of(&text, "operator.file").map_or((None, None), |s| {
                let (l, c) = line_col(&text, s.start);
                (Some(l), Some(c))
            });
            return Err(ScenarioError {
                file: label,
                line,
                column,
                field: Some("operator.file".into()),
                message: message.replace("field `operator.file`: ", ""),
            });
        }
        Ok(scenario)
    }

    /// Parses and checks scenario text; `label` names it in errors, `default_name` is used
    /// when the text has no `name`.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn parse(text: &str, label: &str, default_name: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse_in(text, label, default_name, None)
    }

    /// As [`Scenario::parse`], with files the scenario names (`world.map`) relative to
    /// `base_dir` (`None`: the working directory).
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn parse_in(
        text: &str,
        label: &str,
        default_name: &str,
        base_dir: Option<&Path>,
    ) -> Result<Scenario, ScenarioError> {
        let at = |span: Option<std::ops::Range<usize>>, field: Option<String>, message: String| {
            let (line, column) = span.map_or((None, None), |s| {
                let (l, c) = line_col(text, s.start);
                (Some(l), Some(c))
            });
            ScenarioError {
                file: label.to_string(),
                line,
                column,
                field,
                message,
            }
        };
        // A parser's message quotes the file (a TOML error shows the offending line): only
        // its scrubbed first line is kept, beside the line, column and key.
        let de = toml::Deserializer::parse(text)
            .map_err(|e| at(e.span(), None, veer_input::scrub(e.message())))?;
        let file: File = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let field = (path != "." && !path.is_empty()).then(|| bounded_path(&path));
            let inner = e.into_inner();
            at(inner.span(), field, veer_input::scrub(inner.message()))
        })?;
        let doc: toml::Table =
            toml::from_str(text).map_err(|e| at(e.span(), None, veer_input::scrub(e.message())))?;
        bounds::check(&doc)
            .and_then(|()| build(file, default_name, base_dir))
            .map_err(|(path, message)| {
                let span = span_of(text, &path);
                at(span, Some(path), message)
            })
    }
}

/// [`Scenario::assist_preset`] once a program has set the laws itself.
pub const CUSTOM_PRESET: &str = "custom";

impl Scenario {
    /// Replaces the assist's law with preset `name`'s (scaled), keeping the scenario's
    /// sensor mounts and settings. A shaped preset's four laws go to the first four sensors,
    /// and any further sensors get none; the robot needs at least four. The lookahead law
    /// takes its body from the robot.
    ///
    /// # Errors
    /// An unknown preset or a sensor count that does not match, as text.
    pub fn use_preset(
        &mut self,
        name: &str,
        steer_scale: f64,
        brake_scale: f64,
    ) -> Result<(), String> {
        if matches!(self.setup.robot.kind, RobotKind::Differential(_)) {
            return Err(format!(
                "preset `{}`: {}",
                veer_input::excerpt(name),
                crate::sim::DIFFERENTIAL_ASSIST_REFUSED
            ));
        }
        let p = veer_presets::by_name(name)
            .ok_or_else(|| {
                format!(
                    "unknown preset `{}`; known: {}",
                    veer_input::excerpt(name),
                    veer_presets::NAMES.join(", ")
                )
            })?
            .scaled(steer_scale, brake_scale);
        let mut settings = *self.assist.settings();
        let laws: Vec<(Shaping, Shaping)> = match p.settings.law {
            Law::Shaped => {
                settings.law = Law::Shaped;
                // The preset's laws are for the paper's four sensors; sensors beyond them
                // (the forward ones of `paper-forward`) get none.
                let extra = self
                    .setup
                    .robot
                    .sensors
                    .len()
                    .saturating_sub(p.sensors.len());
                p.sensors
                    .iter()
                    .map(|s| (s.steer, s.brake))
                    .chain(std::iter::repeat_n((Shaping::Off, Shaping::Off), extra))
                    .collect()
            }
            law => {
                settings.law = law;
                self.use_point_law_keeping_keys(settings)
                    .map_err(|e| format!("preset `{name}`: {e}"))?;
                self.assist_preset = name.to_string();
                return Ok(());
            }
        };
        self.use_laws_with(&laws, settings)
            .map_err(|e| format!("preset `{name}`: {e}"))?;
        self.assist_preset = name.to_string();
        Ok(())
    }

    /// Replaces the assist's law with the point-based law `law` (`lookahead` or a
    /// baseline) on this robot's body, keeping the scenario's sensor mounts and settings;
    /// the sensors' shaping laws are switched off.
    ///
    /// # Errors
    /// The shaped law (use [`Scenario::use_laws`]) or an invalid parameter, as text.
    pub fn use_point_law(&mut self, law: Law) -> Result<(), String> {
        if law.is_shaped() {
            return Err("the shaped law is set per sensor: use `use_laws`".into());
        }
        let settings = Settings {
            law,
            ..*self.assist.settings()
        };
        self.use_point_law_with(settings)?;
        self.assist_preset = CUSTOM_PRESET.into();
        Ok(())
    }

    /// As [`Scenario::use_point_law_with`], with the file's `[assist.lookahead]` keys over
    /// a lookahead law.
    fn use_point_law_keeping_keys(&mut self, settings: Settings) -> Result<(), String> {
        let law = match (
            settings.law.with_footprint(self.setup.robot.body()),
            &self.lookahead_keys,
        ) {
            (Law::Lookahead(l), Some(keys)) => Law::Lookahead(keys.over(l)),
            (law, _) => law,
        };
        let laws = vec![(Shaping::Off, Shaping::Off); self.setup.robot.sensors.len()];
        self.use_laws_with(&laws, Settings { law, ..settings })
    }

    fn use_point_law_with(&mut self, settings: Settings) -> Result<(), String> {
        let settings = Settings {
            law: settings.law.with_footprint(self.setup.robot.body()),
            ..settings
        };
        let laws = vec![(Shaping::Off, Shaping::Off); self.setup.robot.sensors.len()];
        self.use_laws_with(&laws, settings)
    }

    /// Replaces the assist's laws, `(steer, brake)` per sensor in order, keeping the
    /// scenario's sensor mounts and settings (and whether the assist is on).
    ///
    /// # Errors
    /// A count that does not match the robot's sensors, or an invalid law, as text.
    pub fn use_laws(&mut self, laws: &[(Shaping, Shaping)]) -> Result<(), String> {
        let settings = Settings {
            law: Law::Shaped,
            ..*self.assist.settings()
        };
        self.use_laws_with(laws, settings)?;
        self.assist_preset = CUSTOM_PRESET.into();
        Ok(())
    }

    /// The assist with `laws` and `settings`, whose range guard is the law's
    /// ([`RangeGuard::for_law`]) under the file's `[assist.range_guard]` keys.
    fn use_laws_with(
        &mut self,
        laws: &[(Shaping, Shaping)],
        settings: Settings,
    ) -> Result<(), String> {
        let settings = Settings {
            range_guard: self
                .range_guard_keys
                .over(RangeGuard::for_law(&settings.law)),
            ..settings
        };
        let sensors = &self.setup.robot.sensors;
        if sensors.len() != laws.len() {
            return Err(format!(
                "laws for {} sensors, but the robot has {}",
                laws.len(),
                sensors.len()
            ));
        }
        let configs: Vec<SensorConfig> = sensors
            .iter()
            .zip(laws)
            .map(|(s, &(steer, brake))| SensorConfig {
                mount: s.mount,
                steer,
                brake,
            })
            .collect();
        let assist = SimAssist::new(&configs, settings).map_err(|e| e.to_string())?;
        if self.setup.assist.is_some() {
            self.setup.assist = Some(assist);
        }
        self.assist = assist;
        Ok(())
    }

    /// Switches the assist on or off.
    pub fn set_assist(&mut self, on: bool) {
        self.setup.assist = on.then_some(self.assist);
    }
}

/// A field's dotted path as an error shows it: each key the file wrote cut to an excerpt
/// (an unknown key can be any text).
fn bounded_path(path: &str) -> String {
    path.split('.')
        .map(veer_input::excerpt)
        .collect::<Vec<_>>()
        .join(".")
}

/// 1-based line and column of byte `offset`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    veer_input::line_col(text, offset)
}

/// The span of the value at a dotted path such as `robot.sensors[1].offset_m`, if the
/// document has it; else the nearest enclosing value that it has.
fn span_of(text: &str, path: &str) -> Option<std::ops::Range<usize>> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut span = None;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut value: Option<&DeValue<'_>> = None;
    'parts: for part in path.split('.') {
        let (key, indices) = match part.split_once('[') {
            Some((k, rest)) => (k, rest),
            None => (part, ""),
        };
        let t = match (table, value) {
            (Some(t), _) => t,
            (None, Some(DeValue::Table(t))) => t,
            _ => break,
        };
        let Some(v) = t.get(key) else { break };
        span = Some(v.span());
        let mut v = v.get_ref();
        // `points[1][0]`: one index per bracket.
        for index in indices.split('[') {
            let Ok(i) = index.trim_end_matches(']').parse::<usize>() else {
                continue;
            };
            let DeValue::Array(a) = v else { break 'parts };
            let Some(item) = a.get(i) else { break 'parts };
            span = Some(item.span());
            v = item.get_ref();
        }
        table = None;
        value = Some(v);
    }
    span
}

type Invalid = (String, String);

/// The most control cycles in one run (and so trajectory rows): an hour at 100 Hz is
/// 360,000.
pub const MAX_CONTROL_CYCLES: f64 = 1.0e6;

/// The most RK4 steps in one run: at about 2 M steps/s, some 20 minutes of one core.
pub const MAX_INTEGRATION_STEPS_PER_RUN: f64 = 2.0e9;

/// The shortest wall piece or polygon edge, m.
pub const MIN_EDGE_M: f64 = 1.0e-4;

/// The longest scenario name, in characters.
pub const NAME_MAX_CHARS: usize = 64;

/// Checks that `name` can name a scenario and the folder its output goes to: 1 to
/// [`NAME_MAX_CHARS`] ASCII letters, digits, `-`, `_` and `.`, not starting with `.`. A name is
/// never a path.
///
/// # Errors
/// What is wrong with `name`.
pub fn check_name(name: &str) -> Result<(), String> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if name.is_empty() || name.chars().count() > NAME_MAX_CHARS {
        Err(format!(
            "a name has 1 to {NAME_MAX_CHARS} characters (got {})",
            name.chars().count()
        ))
    } else if name.starts_with('.') || !name.chars().all(allowed) {
        Err(format!(
            "`{name}` is not a name: use letters, digits, `-`, `_` and `.` (not first)"
        ))
    } else {
        Ok(())
    }
}

fn check(ok: bool, path: impl Into<String>, message: impl Into<String>) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err((path.into(), message.into()))
    }
}

/// The first point of `points` (at `path`) that repeats the one before it, closer than
/// [`MIN_EDGE_M`]; with `closed`, the first point also follows the last.
fn short_edge(points: &[Vec2], closed: bool, path: &str) -> Result<(), Invalid> {
    let n = points.len();
    let edges = if closed { n } else { n.saturating_sub(1) };
    match (0..edges).find(|&k| points[k].distance(points[(k + 1) % n]) < MIN_EDGE_M) {
        Some(k) => Err((
            format!("{path}[{}]", (k + 1) % n),
            format!(
                "repeats the point before it: a wall piece or edge needs a length of at least \
                 {MIN_EDGE_M} m"
            ),
        )),
        None => Ok(()),
    }
}

fn finite_pos(v: f64, path: &str) -> Result<(), Invalid> {
    check(
        v.is_finite() && v > 0.0,
        path,
        format!("must be a finite number > 0 (got {v})"),
    )
}

fn law(l: &LawFile, path: &str) -> Result<Shaping, Invalid> {
    let need = |v: Option<f64>, k: &str| {
        v.ok_or_else(|| {
            (
                format!("{path}.{k}"),
                format!("is required for law `{:?}`", l.law).to_lowercase(),
            )
        })
    };
    let n = || {
        l.n.ok_or_else(|| (format!("{path}.n"), "is required for root laws".to_string()))
    };
    let given = [
        ("gain", l.gain.is_some()),
        ("n", l.n.is_some()),
        ("p", l.p.is_some()),
        ("q", l.q.is_some()),
    ];
    let takes: &[&str] = match l.law {
        LawKind::Off => &[],
        LawKind::Linear => &["p", "q"],
        LawKind::Root | LawKind::RootContinuous => &["gain", "n"],
    };
    if let Some((k, _)) = given.iter().find(|(k, g)| *g && !takes.contains(k)) {
        return Err((
            format!("{path}.{k}"),
            format!("law `{:?}` takes no `{k}`", l.law).to_lowercase(),
        ));
    }
    Ok(match l.law {
        LawKind::Off => Shaping::Off,
        LawKind::Linear => Shaping::Linear {
            p: need(l.p, "p")?,
            q: need(l.q, "q")?,
        },
        LawKind::Root => Shaping::Root {
            gain: need(l.gain, "gain")?,
            n: n()?,
        },
        LawKind::RootContinuous => Shaping::RootContinuous {
            gain: need(l.gain, "gain")?,
            n: n()?,
        },
    })
}

fn build(f: File, default_name: &str, base_dir: Option<&Path>) -> Result<Scenario, Invalid> {
    // Timing
    let t = f.timing;
    finite_pos(t.physics_dt_s, "timing.physics_dt_s")?;
    finite_pos(t.control_dt_s, "timing.control_dt_s")?;
    let ratio = t.control_dt_s / t.physics_dt_s;
    check(
        ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6,
        "timing.control_dt_s",
        "must be a whole multiple of timing.physics_dt_s",
    )?;
    finite_pos(t.duration_s, "timing.duration_s")?;
    check(
        t.control_late_max_s.is_finite() && (0.0..=t.control_dt_s).contains(&t.control_late_max_s),
        "timing.control_late_max_s",
        "must be in [0, timing.control_dt_s]",
    )?;

    // Robot
    let r = &f.robot;
    let kind = match r.kind {
        KindFile::Car => {
            check(
                r.differential.is_none(),
                "robot.differential",
                "applies only to robot.kind = \"differential\" (the robot is a car)",
            )?;
            RobotKind::Car
        }
        KindFile::Differential => {
            let only_car = "applies only to robot.kind = \"car\"; a differential robot's \
                            drive is set in [robot.differential]";
            check(r.vehicle.is_none(), "robot.vehicle", only_car)?;
            check(r.steering.is_none(), "robot.steering", only_car)?;
            let d = r.differential.unwrap_or_default();
            let p = d.over(d.base.unwrap_or_default().params());
            p.validate().map_err(|e| {
                (
                    format!("robot.differential.{}", e.field),
                    format!("must be {} (got {})", e.requirement, e.value),
                )
            })?;
            RobotKind::Differential(p)
        }
    };
    let vehicle = r.vehicle.unwrap_or_default();
    vehicle.validate().map_err(|e| {
        (
            format!("robot.vehicle.{}", e.field),
            format!("must be {} (got {})", e.requirement, e.value),
        )
    })?;
    // The simulator sub-steps the integration to the vehicle's stable step; refuse a
    // vehicle whose stable step is too short to be simulated at all. (A differential
    // robot's stable step, twice its time constant, is within its bounds' reach.)
    let stable_s = vehicle.stable_step_s();
    check(
        t.physics_dt_s / stable_s <= crate::sim::MAX_INTEGRATION_STEPS as f64,
        "timing.physics_dt_s",
        format!(
            "this vehicle's fastest mode ({:.3e} 1/s, from the cornering stiffnesses, mass, \
             inertia and kinematic_below_mps of robot.vehicle) needs integration steps of at \
             most {stable_s:.3e} s, more than {} per physics step of {} s; make \
             timing.physics_dt_s at most {:.3e} s, or the vehicle less stiff",
            vehicle.fastest_rate_per_s(),
            crate::sim::MAX_INTEGRATION_STEPS,
            t.physics_dt_s,
            stable_s * crate::sim::MAX_INTEGRATION_STEPS as f64,
        ),
    )?;
    let cycles = t.duration_s / t.control_dt_s;
    check(
        cycles <= MAX_CONTROL_CYCLES,
        "timing.duration_s",
        format!(
            "a run may have at most {MAX_CONTROL_CYCLES:e} control cycles (each is a trajectory \
             row); this one would have {cycles:.3e}: shorten timing.duration_s or lengthen \
             timing.control_dt_s"
        ),
    )?;
    let steps = match kind {
        RobotKind::Car => crate::sim::integration_steps(&vehicle, t.physics_dt_s),
        RobotKind::Differential(_) => 1,
    };
    let rk4 = t.duration_s / t.physics_dt_s * steps as f64;
    check(
        rk4 <= MAX_INTEGRATION_STEPS_PER_RUN,
        "timing.duration_s",
        format!(
            "a run may take at most {MAX_INTEGRATION_STEPS_PER_RUN:e} integration steps (some \
             20 minutes of one core); this one would take {rk4:.3e}: shorten \
             timing.duration_s or lengthen timing.physics_dt_s"
        ),
    )?;
    let sf = r.steering.unwrap_or_default();
    let steering = SteeringActuator::new(sf.max_angle_rad, sf.max_rate_radps, sf.time_constant_s);
    steering.validate().map_err(|e| {
        (
            format!("robot.steering.{}", e.field),
            format!("must be {} (got {})", e.requirement, e.value),
        )
    })?;
    let fp = r.footprint.over(match (r.kind, r.differential) {
        (KindFile::Differential, d) => d.and_then(|d| d.base).unwrap_or_default().footprint(),
        (KindFile::Car, _) => Footprint::default(),
    });
    finite_pos(fp.length_m, "robot.footprint.length_m")?;
    finite_pos(fp.width_m, "robot.footprint.width_m")?;
    check(
        fp.centre_offset_m.is_finite() && fp.centre_offset_m.abs() < 0.5 * fp.length_m,
        "robot.footprint.centre_offset_m",
        format!(
            "must put the centre of gravity inside the footprint: |offset| < length_m / 2 = {} m (got {})",
            0.5 * fp.length_m,
            fp.centre_offset_m
        ),
    )?;
    let sensor_model = r.sensor_model.over(IrModel::default());
    sensor_model
        .validate()
        .map_err(|(k, why)| (format!("robot.sensor_model.{k}"), why.to_string()))?;
    r.odometry
        .validate()
        .map_err(|(k, why)| (format!("robot.odometry.{k}"), why.to_string()))?;

    check(
        r.sensors.is_none() || r.layout.is_none(),
        "robot.layout",
        "give either robot.layout or robot.sensors, not both",
    )?;
    let sensors: Vec<SensorSpec> = match &r.sensors {
        None => r.layout.unwrap_or_default().sensors(sensor_model),
        Some(list) => {
            check(
                !list.is_empty(),
                "robot.sensors",
                "must list at least one sensor (or be left out for the default four)",
            )?;
            check(
                list.len() <= MAX_SENSORS,
                "robot.sensors",
                format!("at most {MAX_SENSORS} sensors"),
            )?;
            let mut out = Vec::new();
            for (i, s) in list.iter().enumerate() {
                let p = format!("robot.sensors[{i}]");
                let half = preset::HALF_WIDTH_M;
                let side = match s.side {
                    SideFile::Left => Side::Left,
                    SideFile::Right => Side::Right,
                };
                let base = match side {
                    Side::Left => SensorMount::left(s.offset_m, s.lateral_m.unwrap_or(half)),
                    Side::Right => {
                        SensorMount::right(s.offset_m, s.lateral_m.map_or(half, f64::abs))
                    }
                };
                let mut mount = base;
                if let Some(l) = s.lateral_m {
                    mount.lateral_m = l;
                }
                if let Some(a) = s.angle_rad {
                    mount.beam_angle_rad = a;
                }
                mount.range_min_m = s.range_min_m.unwrap_or(mount.range_min_m);
                mount.range_max_m = s.range_max_m.unwrap_or(mount.range_max_m);
                check(
                    !s.name.is_empty()
                        && s.name
                            .chars()
                            .all(|c| c.is_ascii_alphanumeric() || c == '_'),
                    format!("{p}.name"),
                    "must be letters, digits or _",
                )?;
                check(
                    !out.iter().any(|o: &SensorSpec| o.name == s.name),
                    format!("{p}.name"),
                    format!("`{}` is used twice", s.name),
                )?;
                if let Err(e) = mount.validate(i) {
                    let veer_assist::ConfigError::Sensor { field, problem, .. } = e else {
                        unreachable!("mount errors name a sensor")
                    };
                    let key = match field {
                        "beam_angle_rad" => "angle_rad",
                        other => other,
                    };
                    return Err((format!("{p}.{key}"), problem.to_string()));
                }
                let model = s.model.map_or(sensor_model, |m| m.over(sensor_model));
                model
                    .validate()
                    .map_err(|(k, why)| (format!("{p}.model.{k}"), why.to_string()))?;
                out.push(SensorSpec {
                    name: s.name.clone(),
                    mount,
                    model,
                });
            }
            out
        }
    };

    // A laser scanner: the `lidar` layout's (its defaults without a table), or one added
    // to any layout or sensor list by a `[robot.lidar]` table; its sectors follow the IR
    // sensors.
    let lidar = match r.layout {
        Some(Layout::Lidar) => Some(r.lidar.unwrap_or_default()),
        _ => r.lidar,
    };
    let mut sensors = sensors;
    if let Some(l) = &lidar {
        l.validate()
            .map_err(|(k, why)| (format!("robot.lidar.{k}"), why.to_string()))?;
        let (_, specs) = l
            .sector_sensors()
            .map_err(|(k, why)| (format!("robot.lidar.{k}"), why))?;
        check(
            sensors.len() + specs.len() <= MAX_SENSORS,
            "robot.lidar.sectors",
            format!(
                "{} IR sensors and {} sectors are more than the {MAX_SENSORS} sensors the \
                 assist holds",
                sensors.len(),
                specs.len()
            ),
        )?;
        sensors.extend(specs);
    }

    // Assist
    let a = &f.assist;
    let range_guard_keys = Overlay::<RangeGuard>::read(&a.range_guard, "assist.range_guard")?;
    let lookahead_keys = a
        .lookahead
        .as_ref()
        .map(|t| Overlay::<Lookahead>::read(t, "assist.lookahead"))
        .transpose()?;
    let base = veer_presets::by_name(&a.preset).ok_or_else(|| {
        (
            "assist.preset".to_string(),
            format!(
                "unknown preset `{}`; known: {}",
                veer_input::excerpt(&a.preset),
                veer_presets::NAMES.join(", ")
            ),
        )
    })?;
    check(
        a.steer_scale.is_finite() && a.steer_scale >= 0.0,
        "assist.steer_scale",
        "must be a finite number >= 0",
    )?;
    check(
        a.brake_scale.is_finite() && a.brake_scale >= 0.0,
        "assist.brake_scale",
        "must be a finite number >= 0",
    )?;
    let base = base.scaled(a.steer_scale, a.brake_scale);
    let own = !base.settings.law.is_shaped();
    check(
        !own || a.laws.is_none(),
        "assist.laws",
        format!(
            "preset `{}` uses a point-based law, which has no per-sensor laws (give \
             `preset = \"paper-table1\"` or `\"veer-calibrated\"` for them; without a \
             `preset` the assist is `recommended`)",
            a.preset
        ),
    )?;
    check(
        matches!(base.settings.law, Law::Lookahead(_)) || a.lookahead.is_none(),
        "assist.lookahead",
        format!(
            "applies only to a preset with the lookahead law (`lookahead`, `recommended`), not `{}`",
            a.preset
        ),
    )?;
    let law_setting = {
        let body = Robot {
            kind,
            vehicle,
            steering,
            footprint: fp,
            sensors: Vec::new(),
            odometry: r.odometry,
            lidar: None,
        }
        .body();
        match base.settings.law.with_footprint(body) {
            Law::Lookahead(l) => Law::Lookahead(lookahead_keys.as_ref().map_or(l, |k| k.over(l))),
            law => law,
        }
    };
    let laws: Vec<(Shaping, Shaping)> = match &a.laws {
        _ if own => vec![(Shaping::Off, Shaping::Off); sensors.len()],
        Some(list) => {
            check(
                list.len() == sensors.len(),
                "assist.laws",
                format!("must have one entry per sensor ({})", sensors.len()),
            )?;
            list.iter()
                .enumerate()
                .map(|(i, l)| {
                    Ok((
                        law(&l.steer, &format!("assist.laws[{i}].steer"))?,
                        law(&l.brake, &format!("assist.laws[{i}].brake"))?,
                    ))
                })
                .collect::<Result<_, Invalid>>()?
        }
        None => {
            check(
                sensors.len() == base.sensors.len(),
                "assist.laws",
                format!(
                    "the preset has laws for {} sensors but the robot has {}; give one `[[assist.laws]]` per sensor",
                    base.sensors.len(),
                    sensors.len()
                ),
            )?;
            base.sensors.iter().map(|s| (s.steer, s.brake)).collect()
        }
    };
    let configs: Vec<SensorConfig> = sensors
        .iter()
        .zip(&laws)
        .map(|(s, &(steer, brake))| SensorConfig {
            mount: s.mount,
            steer,
            brake,
        })
        .collect();
    let settings = Settings {
        limits: a.limits,
        fault_policy: a.fault_policy,
        watchdog_timeout_s: a.watchdog_timeout_s,
        clock_skew_s: a.clock_skew_s,
        neutral_force_n: a.neutral_force_n,
        brake_fade_speed_mps: a.brake_fade_speed_mps,
        fault_hold_s: a.fault_hold_s,
        fault_clear_cycles: a.fault_clear_cycles,
        speed_max_mps: a.speed_max_mps,
        brake_decel_mps2: a.brake_decel_mps2,
        reverse_gate_mps: a.reverse_gate_mps,
        range_guard: range_guard_keys.over(RangeGuard::for_law(&law_setting)),
        degraded: a.degraded,
        law: law_setting,
    };
    let assist = SimAssist::new(&configs, settings).map_err(|e| match e {
        veer_assist::ConfigError::Sensor {
            index,
            field,
            problem,
        } => {
            let p = if a.laws.is_some() {
                format!("assist.laws[{index}].{field}")
            } else {
                "assist.preset".into()
            };
            (p, problem.to_string())
        }
        veer_assist::ConfigError::Setting { field, problem } => {
            let p = if !field.contains('.') && (field.ends_with("_rad") || field.ends_with("_n")) {
                format!("assist.limits.{field}")
            } else {
                format!("assist.{field}")
            };
            (p, problem.to_string())
        }
        other => ("assist".into(), other.to_string()),
    })?;
    let assist_preset = if a.laws.is_some() {
        format!("{}, laws from the file", a.preset)
    } else {
        a.preset.clone()
    };

    // World
    let pt = |p: &[f64; 2], path: String| -> Result<Vec2, Invalid> {
        check(
            p[0].is_finite() && p[1].is_finite(),
            path,
            "coordinates must be finite",
        )?;
        Ok(Vec2::new(p[0], p[1]))
    };
    let mut shapes = Vec::new();
    if let Some(m) = &f.world.map {
        let path = base_dir.map_or_else(|| PathBuf::from(m), |d| d.join(m));
        let map = crate::map::load(&path).map_err(|e| ("world.map".to_string(), e))?;
        shapes.extend(map.walls());
    }
    for (i, w) in f.world.walls.iter().enumerate() {
        let p = format!("world.walls[{i}].points");
        check(w.points.len() >= 2, &p, "a wall needs at least two points")?;
        let points = w
            .points
            .iter()
            .map(|q| pt(q, p.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        short_edge(&points, false, &p)?;
        shapes.push(Shape::Polyline { points });
    }
    for (i, w) in f.world.polygons.iter().enumerate() {
        let p = format!("world.polygons[{i}].points");
        check(
            w.points.len() >= 3,
            &p,
            "a polygon needs at least three points",
        )?;
        let points = w
            .points
            .iter()
            .map(|q| pt(q, p.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        short_edge(&points, true, &p)?;
        check(
            crate::geometry::polygon_is_simple(&points),
            &p,
            "the polygon crosses or touches itself (a solid polygon must be simple)",
        )?;
        shapes.push(Shape::Polygon { points });
    }
    for (i, r) in f.world.rects.iter().enumerate() {
        let p = format!("world.rects[{i}]");
        let centre = pt(&r.centre, format!("{p}.centre"))?;
        finite_pos(r.size[0], &format!("{p}.size"))?;
        finite_pos(r.size[1], &format!("{p}.size"))?;
        check(
            r.angle_rad.is_finite(),
            format!("{p}.angle_rad"),
            "must be finite",
        )?;
        shapes.push(Shape::Rect {
            centre,
            half_extents: Vec2::new(r.size[0] / 2.0, r.size[1] / 2.0),
            angle_rad: r.angle_rad,
        });
    }
    for (i, c) in f.world.circles.iter().enumerate() {
        let p = format!("world.circles[{i}]");
        let centre = pt(&c.centre, format!("{p}.centre"))?;
        finite_pos(c.radius_m, &format!("{p}.radius_m"))?;
        shapes.push(Shape::Circle {
            centre,
            radius_m: c.radius_m,
        });
    }

    // Start, goal, operator, course
    let s = f.start;
    check(
        s.x_m.is_finite() && s.y_m.is_finite() && s.heading_rad.is_finite(),
        "start",
        "x_m, y_m and heading_rad must be finite",
    )?;
    if let Some(g) = f.goal {
        check(
            g.min_m.iter().chain(&g.max_m).all(|v| v.is_finite()),
            "goal",
            "corners must be finite",
        )?;
        check(
            g.min_m[0] < g.max_m[0] && g.min_m[1] < g.max_m[1],
            "goal.max_m",
            "must be above and right of goal.min_m",
        )?;
    }
    let o = &f.operator;
    check(
        o.force_on_n.is_finite(),
        "operator.force_on_n",
        "must be finite",
    )?;
    check(o.force_n.is_finite(), "operator.force_n", "must be finite")?;
    check(
        o.steer_rad.is_finite(),
        "operator.steer_rad",
        "must be finite",
    )?;
    for (i, q) in f.course.path.iter().enumerate() {
        pt(q, format!("course.path[{i}]"))?;
    }
    match o.kind {
        OperatorKind::Human => {
            Human::new(o.human_params()?, &f.course.path)
                .map_err(|why| ("course.path".to_string(), why))?;
        }
        OperatorKind::Replay => {
            check(
                o.file.is_some(),
                "operator.file",
                "is required for kind `replay`",
            )?;
        }
        _ => {}
    }

    let world = World::new(&shapes);
    let at_start = crate::geometry::OrientedRect::from_pose(
        s.x_m,
        s.y_m,
        s.heading_rad,
        fp.centre_offset_m,
        0.5 * fp.length_m,
        0.5 * fp.width_m,
    );
    if let Some(p) = world.rect_contact(&at_start) {
        return Err((
            "start".to_string(),
            format!(
                "the robot's footprint at the start pose touches or lies inside the world (at x = {:.3}, y = {:.3} m)",
                p.x, p.y
            ),
        ));
    }
    check(
        !(a.enabled && matches!(kind, RobotKind::Differential(_))),
        "assist.enabled",
        format!(
            "must be false on a differential robot: {}",
            crate::sim::DIFFERENTIAL_ASSIST_REFUSED
        ),
    )?;
    let robot = Robot {
        kind,
        vehicle,
        steering,
        footprint: fp,
        sensors,
        odometry: r.odometry,
        lidar,
    };
    let setup = Setup {
        robot,
        world,
        assist: a.enabled.then_some(assist),
        start: s,
        goal: f.goal,
        timing: t,
        contact: f.contact,
        track_clearance: true,
    };
    let name = match f.name {
        Some(n) => {
            check_name(&n).map_err(|why| ("name".to_string(), why))?;
            n
        }
        None => {
            check_name(default_name).map_err(|why| {
                (
                    "name".to_string(),
                    format!("the file's name is used, and {why}; give the scenario a `name`"),
                )
            })?;
            default_name.to_string()
        }
    };
    Ok(Scenario {
        name,
        description: f.description.unwrap_or_default(),
        seed: f.seed.unwrap_or(1),
        setup,
        assist,
        operator: f.operator,
        assist_preset,
        path_m: f.course.path,
        shapes,
        range_guard_keys,
        lookahead_keys,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> ScenarioError {
        Scenario::parse(text, "t.toml", "t").unwrap_err()
    }

    /// The error of `text`, which must name `field` on `line`.
    fn refused(text: &str, field: &str, line: usize) -> ScenarioError {
        let e = err(text);
        assert_eq!(e.field.as_deref(), Some(field), "{text:?}: {e}");
        assert_eq!(e.line, Some(line), "{text:?}: {e}");
        assert!(e.to_string().starts_with(&format!("t.toml:{line}:")), "{e}");
        e
    }

    const DIFF: &str = "[robot]\nkind = \"differential\"\n[assist]\nenabled = false\n";

    #[test]
    fn a_differential_robot_is_named_by_its_base_and_keys_lie_over_it() {
        let s = Scenario::parse(DIFF, "t.toml", "t").unwrap();
        let chair = crate::robot::differential::DiffBase::PowerChair;
        assert_eq!(s.setup.robot.kind, RobotKind::Differential(chair.params()));
        assert_eq!(s.setup.robot.footprint, chair.footprint());
        let text = format!(
            "{DIFF}[robot.differential]\nbase = \"turtlebot3-burger\"\ntime_constant_s = 0.1\n\
             [robot.footprint]\nwidth_m = 0.2\n"
        );
        let s = Scenario::parse(&text, "t.toml", "t").unwrap();
        let burger = crate::robot::differential::DiffBase::Turtlebot3Burger;
        let want = DiffDriveParams {
            time_constant_s: 0.1,
            ..burger.params()
        };
        assert_eq!(s.setup.robot.kind, RobotKind::Differential(want));
        let fp = s.setup.robot.footprint;
        assert_eq!((fp.length_m, fp.width_m), (0.138, 0.2));
        // The car is the default, and its footprint keys lie over the car's.
        let s = Scenario::parse("[robot.footprint]\nwidth_m = 0.2\n", "t.toml", "t").unwrap();
        assert_eq!(s.setup.robot.kind, RobotKind::Car);
        assert_eq!(s.setup.robot.footprint.length_m, 0.26);
    }

    #[test]
    fn a_bad_differential_key_names_itself_and_its_line() {
        let d = format!("{DIFF}[robot.differential]\n");
        let e = refused(
            &format!("{d}track_widht_m = 0.5\n"),
            "robot.differential.track_widht_m",
            6,
        );
        assert!(e.message.contains("unknown field `track_widht_m`"), "{e}");
        let e = refused(
            &format!("{d}time_constant_s = 0.001\n"),
            "robot.differential.time_constant_s",
            6,
        );
        assert!(e.message.contains("must be in [0.005, 2]"), "{e}");
        let e = refused(
            &format!("{d}base = \"segway\"\n"),
            "robot.differential.base",
            6,
        );
        assert!(e.message.contains("power-chair"), "{e}");
        let e = refused("[robot]\nkind = \"tank\"\n", "robot.kind", 2);
        assert!(e.message.contains("differential"), "{e}");
        // Tables of the other kind.
        let e = refused(
            &format!("{DIFF}[robot.vehicle]\nmass_kg = 2.0\n"),
            "robot.vehicle",
            5,
        );
        assert!(e.message.contains("robot.kind = \"car\""), "{e}");
        let e = refused(
            &format!("{DIFF}[robot.steering]\nmax_angle_rad = 0.5\n"),
            "robot.steering",
            5,
        );
        assert!(e.message.contains("[robot.differential]"), "{e}");
        let e = refused(
            "[robot.differential]\nmass_kg = 2.0\n",
            "robot.differential",
            1,
        );
        assert!(e.message.contains("\"differential\""), "{e}");
        // The assist, on by default, is refused with the reason.
        let e = err("[robot]\nkind = \"differential\"\n");
        assert_eq!(e.field.as_deref(), Some("assist.enabled"), "{e}");
        assert!(e.message.contains("eq. 11-14"), "{e}");
        let e = refused(
            "[robot]\nkind = \"differential\"\n[assist]\nenabled = true\n",
            "assist.enabled",
            4,
        );
        assert!(e.message.contains("--assist off"), "{e}");
        // So is a preset put in later.
        let mut s = Scenario::parse(DIFF, "t.toml", "t").unwrap();
        let e = s.use_preset("lookahead", 1.0, 1.0).unwrap_err();
        assert!(
            e.contains("preset `lookahead`") && e.contains("front-steered"),
            "{e}"
        );
    }

    /// `[assist.lookahead]` and `[assist.range_guard]` are read through the assist's
    /// declarations: an unknown key, a value of the wrong kind or out of its declared range
    /// is refused with the file, line and key; a near miss is named.
    #[test]
    fn a_bad_declared_key_or_value_names_file_line_and_key() {
        let la = "[assist]\npreset = \"lookahead\"\n[assist.lookahead]\n";
        let e = refused(
            &format!("{la}headway = 1.0\n"),
            "assist.lookahead.headway",
            4,
        );
        assert!(e.message.contains("unknown field `headway`"), "{e}");
        assert!(e.message.contains("did you mean `headway_s`?"), "{e}");
        let e = refused(&format!("{la}zzz = 1.0\n"), "assist.lookahead.zzz", 4);
        assert!(!e.message.contains("did you mean"), "{e}");
        let e = refused(
            &format!("{la}margin_m = 5.0\n"),
            "assist.lookahead.margin_m",
            4,
        );
        assert!(e.message.contains("must be in [0, 1]"), "{e}");
        let e = refused(
            &format!("{la}headway_s = \"x\"\n"),
            "assist.lookahead.headway_s",
            4,
        );
        assert!(e.message.contains("must be a number"), "{e}");
        // The lower end of a range that excludes it is the assist's to refuse.
        let e = refused(
            &format!("{la}front_m = 0.0\n"),
            "assist.lookahead.front_m",
            4,
        );
        assert!(e.message.contains("greater than zero"), "{e}");
        let e = refused(
            "[assist.range_guard]\nenabled = 1\n",
            "assist.range_guard.enabled",
            2,
        );
        assert!(e.message.contains("must be true or false"), "{e}");
        // Integers are numbers, and the keys given are set over the preset's values.
        let s = Scenario::parse(&format!("{la}memory_m = 1\n"), "t.toml", "t").unwrap();
        let Law::Lookahead(l) = s.assist.settings().law else {
            panic!("not the lookahead law")
        };
        assert_eq!(l.memory_m, 1.0);
        assert_eq!(l.comfort_m, Lookahead::DEFAULT.comfort_m);
    }

    /// Without `[assist] preset` the assist is the recommended one (the lookahead law), not
    /// the paper's Table 1 (which brakes the robot to a standstill on the shipped courses),
    /// and the scenario names the preset it was made from.
    #[test]
    fn without_a_preset_the_assist_is_the_recommended_one_and_named() {
        let s = Scenario::parse("", "t.toml", "t").unwrap();
        assert!(matches!(s.assist.settings().law, Law::Lookahead(_)));
        assert_eq!(s.assist_preset, "recommended");
        let mut s =
            Scenario::parse("[assist]\npreset = \"paper-table1\"\n", "t.toml", "t").unwrap();
        assert_eq!(s.assist.settings().law, Law::Shaped);
        assert_eq!(s.assist_preset, "paper-table1");
        s.use_preset("zones", 1.0, 1.0).unwrap();
        assert_eq!(s.assist_preset, "zones");
        assert!(s.use_preset("nonesuch", 1.0, 1.0).is_err());
        assert_eq!(s.assist_preset, "zones");
        s.use_laws(&[(Shaping::Off, Shaping::Off); 4]).unwrap();
        assert_eq!(s.assist_preset, CUSTOM_PRESET);
        // Per-sensor laws need a shaped preset, and the refusal says which.
        let laws = "[[assist.laws]]\nsteer = { law = \"off\" }\nbrake = { law = \"off\" }\n";
        let e = refused(&laws.repeat(4), "assist.laws", 1);
        assert!(e.message.contains("paper-table1"), "{e}");
        let text = format!("[assist]\npreset = \"veer-calibrated\"\n{}", laws.repeat(4));
        let s = Scenario::parse(&text, "t.toml", "t").unwrap();
        assert_eq!(s.assist_preset, "veer-calibrated, laws from the file");
    }

    /// A lookahead preset put in later (as an experiment does) keeps the file's
    /// `[assist.lookahead]` keys over its law, on the robot's body.
    #[test]
    fn the_files_lookahead_keys_stay_over_a_preset_put_in_later() {
        let text = "[assist]\npreset = \"recommended\"\n[assist.lookahead]\nheadway_s = 0.7\n";
        let mut s = Scenario::parse(text, "t.toml", "t").unwrap();
        let before = s.assist.settings().law;
        s.use_preset("recommended", 1.0, 1.0).unwrap();
        assert_eq!(s.assist.settings().law, before);
        let Law::Lookahead(l) = s.assist.settings().law else {
            panic!("not the lookahead law")
        };
        assert_eq!(l.headway_s, 0.7);
        // Without keys the preset's own value.
        let mut s = Scenario::parse("[assist]\npreset = \"recommended\"\n", "t.toml", "t").unwrap();
        s.use_preset("lookahead", 1.0, 1.0).unwrap();
        let Law::Lookahead(l) = s.assist.settings().law else {
            panic!("not the lookahead law")
        };
        assert_eq!(l.headway_s, Lookahead::DEFAULT.headway_s);
    }

    /// A preset put in later brings its law's range guard, under the file's own keys.
    #[test]
    fn the_range_guard_follows_the_law_under_the_files_keys() {
        let text = "[assist]\npreset = \"veer-calibrated\"\n[assist.range_guard]\nhold_s = 0.1\n";
        let mut s = Scenario::parse(text, "t.toml", "t").unwrap();
        let with_hold = |g: RangeGuard| RangeGuard { hold_s: 0.1, ..g };
        assert_eq!(
            s.assist.settings().range_guard,
            with_hold(RangeGuard::DEFAULT)
        );
        s.use_preset("recommended", 1.0, 1.0).unwrap();
        assert_eq!(
            s.assist.settings().range_guard,
            with_hold(RangeGuard::POINT_LAW)
        );
        s.use_laws(&[(Shaping::Off, Shaping::Off); 4]).unwrap();
        assert_eq!(
            s.assist.settings().range_guard,
            with_hold(RangeGuard::DEFAULT)
        );
        s.use_point_law(Law::Zones(veer_assist::Zones::DEFAULT))
            .unwrap();
        assert_eq!(
            s.assist.settings().range_guard,
            with_hold(RangeGuard::POINT_LAW)
        );
    }

    /// `[assist.limits]`, `[assist.range_guard]`, `[assist.degraded]` and `fault_policy`
    /// are the assist's own types (its `serde` feature): any subset of fields over the
    /// defaults (the range guard's over the preset's), unknown keys refused by name and
    /// line.
    #[test]
    fn the_assist_tables_read_into_the_assist_types() {
        let text = "[assist]\npreset = \"paper-table1\"\nfault_policy = \"stop\"\n\
                    [assist.limits]\nsteer_max_rad = 0.5\n\
                    [assist.range_guard]\nfold_band_m = 0.03\n[assist.degraded]\nhold_s = 0.4\n";
        let s = Scenario::parse(text, "t.toml", "t").unwrap();
        let got = *s.assist.settings();
        assert_eq!(got.fault_policy, FaultPolicy::Stop);
        assert_eq!(
            got.limits,
            Limits {
                steer_max_rad: 0.5,
                ..Limits::DEFAULT
            }
        );
        assert_eq!(
            got.range_guard,
            RangeGuard {
                fold_band_m: 0.03,
                ..RangeGuard::DEFAULT
            }
        );
        assert_eq!(
            got.degraded,
            DegradedMode {
                hold_s: 0.4,
                ..DegradedMode::DEFAULT
            }
        );
        // The range guard's fields not given are the preset's: a point-based law's.
        let text = "[assist]\npreset = \"lookahead\"\n[assist.range_guard]\nhold_s = 0.1\n";
        let got = Scenario::parse(text, "t.toml", "t").unwrap();
        assert_eq!(
            got.assist.settings().range_guard,
            RangeGuard {
                hold_s: 0.1,
                ..RangeGuard::POINT_LAW
            }
        );
        let got = Scenario::parse("[assist]\npreset = \"lookahead\"\n", "t.toml", "t").unwrap();
        assert_eq!(got.assist.settings().range_guard, RangeGuard::POINT_LAW);
        let e = refused(
            "[assist.range_guard]\nfold_hold = 0.5\n",
            "assist.range_guard.fold_hold",
            2,
        );
        assert!(e.message.contains("unknown field"), "{e}");
        let e = refused(
            "[assist.limits]\nsteer_max = 0.5\n",
            "assist.limits.steer_max",
            2,
        );
        assert!(e.message.contains("unknown field"), "{e}");
        refused(
            "[assist]\nfault_policy = \"halt\"\n",
            "assist.fault_policy",
            2,
        );
    }

    #[test]
    fn names_are_never_paths() {
        for bad in [
            "../../../../x",
            "/tmp/x",
            "x/../../y",
            "",
            ".hidden",
            "a b",
            "a\\b",
        ] {
            refused(&format!("name = {bad:?}\n"), "name", 1);
        }
        let long = "n".repeat(NAME_MAX_CHARS + 1);
        refused(&format!("name = {long:?}\n"), "name", 1);
        assert!(Scenario::parse("name = \"fig-4_v2.1\"\n", "t.toml", "t").is_ok());
        // A file whose own name cannot be a name must give one.
        let e = Scenario::parse("", "t.toml", "my course").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("name"), "{e}");
    }

    /// Each absurd value of the issue is refused with its key and line.
    #[test]
    fn every_number_has_a_plausible_range() {
        for (text, field, line) in [
            (
                "[timing]\nphysics_dt_s = 1e-300\n",
                "timing.physics_dt_s",
                2,
            ),
            ("[timing]\nduration_s = 1e12\n", "timing.duration_s", 2),
            ("[timing]\ncontrol_dt_s = 1e6\n", "timing.control_dt_s", 2),
            (
                "[robot.vehicle]\nmass_kg = 1e-12\n",
                "robot.vehicle.mass_kg",
                2,
            ),
            ("[robot.vehicle]\na_m = 1e6\n", "robot.vehicle.a_m", 2),
            (
                "[robot.vehicle]\ncf_n_per_rad = 1e12\n",
                "robot.vehicle.cf_n_per_rad",
                2,
            ),
            (
                "[robot.vehicle]\nviscous_drag_n_per_mps = 5000\n",
                "robot.vehicle.viscous_drag_n_per_mps",
                2,
            ),
            (
                "[robot.steering]\nmax_angle_rad = 10\n",
                "robot.steering.max_angle_rad",
                2,
            ),
            (
                "[robot.sensor_model]\nbeam_rays = 100\n",
                "robot.sensor_model.beam_rays",
                2,
            ),
            (
                "[robot.sensor_model]\nlatency_s = 1e12\n",
                "robot.sensor_model.latency_s",
                2,
            ),
            (
                "[robot.sensor_model.faults]\nbias_m = 1e300\n",
                "robot.sensor_model.faults.bias_m",
                2,
            ),
            (
                "[[robot.sensors]]\nname = \"a\"\nside = \"left\"\noffset_m = 0.1\nangle_rad = 1e300\n",
                "robot.sensors[0].angle_rad",
                5,
            ),
            (
                "[[robot.sensors]]\nname = \"a\"\nside = \"left\"\noffset_m = 0.1\nlateral_m = 1e9\n",
                "robot.sensors[0].lateral_m",
                5,
            ),
            (
                "[[robot.sensors]]\nname = \"a\"\nside = \"left\"\noffset_m = 0.1\nmodel = { noise_sd_m = 0.01, latency_s = 9.0 }\n",
                "robot.sensors[0].model.latency_s",
                5,
            ),
            (
                "[[robot.sensors]]\nname = \"a\"\nside = \"left\"\noffset_m = 0.1\nrange_max_m = 1e300\n",
                "robot.sensors[0].range_max_m",
                5,
            ),
            (
                "[assist]\npreset = \"lookahead\"\n[assist.lookahead]\nheadway_s = 1e300\n",
                "assist.lookahead.headway_s",
                4,
            ),
            ("[operator]\nforce_on_n = 1e300\n", "operator.force_on_n", 2),
            (
                "[operator]\nkind = \"human\"\nhuman = { delay_s = 1e9 }\n",
                "operator.human.delay_s",
                3,
            ),
            ("[start]\nheading_rad = 1e300\n", "start.heading_rad", 2),
            (
                "[[world.circles]]\ncentre = [1e300, 0]\nradius_m = 1\n",
                "world.circles[0].centre[0]",
                2,
            ),
        ] {
            let e = refused(text, field, line);
            assert!(e.message.contains("must be in ["), "{e}");
        }
        // Integers count as numbers: a root degree of 1000, a gain of 1e300.
        let laws = "[[assist.laws]]\nsteer = { law = \"root\", gain = 1e300, n = 3 }\nbrake = { law = \"off\" }\n";
        let four = laws.repeat(4);
        refused(&four, "assist.laws[0].steer.gain", 2);
        let four = four.replace("gain = 1e300, n = 3", "gain = 0.1, n = 1000");
        refused(&four, "assist.laws[0].steer.n", 2);
    }

    #[test]
    fn arrays_have_exactly_their_length_and_laws_only_their_parameters() {
        refused(
            "[goal]\nmin_m = [0, 0, 7]\nmax_m = [1, 1]\n",
            "goal.min_m",
            2,
        );
        refused("[goal]\nmin_m = [0, 0]\nmax_m = [1]\n", "goal.max_m", 3);
        refused(
            "[[world.walls]]\npoints = [[0, 1], [1, 1, 5, 5, 5]]\n",
            "world.walls[0].points[1]",
            2,
        );
        refused("[course]\npath = [[0, 0], [1]]\n", "course.path[1]", 2);
        // Per-sensor laws are a shaped preset's.
        let shaped = "[assist]\npreset = \"paper-table1\"\n";
        let laws =
            "[[assist.laws]]\nsteer = { law = \"off\", gain = 1 }\nbrake = { law = \"off\" }\n";
        let e = refused(
            &format!("{shaped}{}", laws.repeat(4)),
            "assist.laws[0].steer.gain",
            4,
        );
        assert!(e.message.contains("takes no"), "{e}");
        let laws = "[[assist.laws]]\nsteer = { law = \"linear\", p = 1, q = 1, n = 2 }\nbrake = { law = \"off\" }\n";
        refused(
            &format!("{shaped}{}", laws.repeat(4)),
            "assist.laws[0].steer.n",
            4,
        );
    }

    #[test]
    fn geometry_is_checked() {
        // A bow-tie polygon, a wall repeating a point, a start inside a box and across a
        // wall, a footprint that leaves the centre of gravity outside.
        refused(
            "[[world.polygons]]\npoints = [[1, 0], [2, 1], [2, 0], [1, 1]]\n",
            "world.polygons[0].points",
            2,
        );
        refused(
            "[[world.walls]]\npoints = [[0, 1], [1, 1], [1, 1]]\n",
            "world.walls[0].points[2]",
            2,
        );
        let e = err("[[world.rects]]\ncentre = [0, 0]\nsize = [4, 4]\n");
        assert_eq!(e.field.as_deref(), Some("start"), "{e}");
        let e = err("[[world.walls]]\npoints = [[0.05, -1], [0.05, 1]]\n");
        assert_eq!(e.field.as_deref(), Some("start"), "{e}");
        refused(
            "[robot.footprint]\ncentre_offset_m = 0.2\n",
            "robot.footprint.centre_offset_m",
            2,
        );
        // The same start, clear of the wall, is fine.
        assert!(
            Scenario::parse(
                "[[world.walls]]\npoints = [[0.5, -1], [0.5, 1]]\n",
                "t.toml",
                "t"
            )
            .is_ok()
        );
    }

    #[test]
    fn a_vehicle_too_stiff_to_integrate_is_refused_with_the_step_that_would_work() {
        // At 1e5 N/rad, 0.05 kg and 5 mm/s the lateral mode is far beyond 1000 RK4 steps per
        // physics step of 10 ms.
        let text = "[timing]\nphysics_dt_s = 0.01\ncontrol_dt_s = 0.01\n[robot.vehicle]\nmass_kg = 0.05\ncf_n_per_rad = 1e5\ncr_n_per_rad = 1e5\nkinematic_below_mps = 0.005\n";
        let e = refused(text, "timing.physics_dt_s", 2);
        assert!(
            e.message.contains("make timing.physics_dt_s at most"),
            "{e}"
        );
    }

    #[test]
    fn a_human_operator_needs_a_path_it_can_follow() {
        let e = err("[operator]\nkind = \"human\"\n[course]\npath = [[1, 1], [1, 1]]\n");
        assert_eq!(e.field.as_deref(), Some("course.path"), "{e}");
    }

    /// `docs/scenarios.md` prints the table of bounds the code checks.
    #[test]
    fn the_documented_bounds_are_the_checked_ones() {
        let doc = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../docs/scenarios.md"
        ))
        .unwrap();
        let table = bounds::markdown_table();
        assert!(
            doc.contains(&table),
            "docs/scenarios.md lacks the current bounds table:\n{table}"
        );
    }

    /// `docs/scenarios.md` prints each declared table of the assist as its declaration
    /// gives it (keys, defaults, ranges, doc comments), between `<!-- BEGIN params KEY -->`
    /// and `<!-- END params -->`. `VEER_REGENERATE=1 cargo test -p veer-sim --lib
    /// documented_params` rewrites them.
    #[test]
    fn the_documented_params_are_the_declared_ones() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenarios.md");
        let doc = std::fs::read_to_string(path).unwrap();
        let mut out = doc.clone();
        for (table, params) in bounds::declared_tables() {
            let begin = format!("<!-- BEGIN params {table} -->\n");
            let end = "<!-- END params -->";
            let i = out
                .find(&begin)
                .unwrap_or_else(|| panic!("{path} lacks `{begin}`"))
                + begin.len();
            let j = i + out[i..]
                .find(end)
                .unwrap_or_else(|| panic!("{path}: `{begin}` is not closed"));
            out.replace_range(i..j, &bounds::params_markdown(params));
        }
        if out != doc {
            if std::env::var_os("VEER_REGENERATE").is_some_and(|v| v == "1") {
                std::fs::write(path, &out).unwrap();
            } else {
                panic!(
                    "docs/scenarios.md's parameter tables differ from the declarations; \
                     rewrite them with VEER_REGENERATE=1 cargo test -p veer-sim --lib documented_params"
                );
            }
        }
    }

    #[test]
    fn empty_file_is_the_default_scenario() {
        let s = Scenario::parse("", "t.toml", "t").unwrap();
        assert_eq!(s.setup.robot.sensors.len(), 4);
        assert!(s.setup.assist.is_some());
        assert_eq!(s.name, "t");
    }

    #[test]
    fn a_lidar_layout_and_a_lidar_table_give_sector_sensors_after_the_ir_ones() {
        let only = Scenario::parse("[robot]\nlayout = \"lidar\"\n", "t.toml", "t").unwrap();
        let r = &only.setup.robot;
        assert_eq!(r.lidar, Some(Lidar::default()));
        let names: Vec<&str> = r.sensors.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names.len(), 12);
        assert_eq!((names[0], names[11]), ("lidar0", "lidar11"));
        assert_eq!(only.assist.len(), 12);
        // IR and a scanner together: the layout's IR sensors first.
        let both = Scenario::parse(
            "[robot]\nlayout = \"paper\"\n[robot.lidar]\nsectors = 8\nscan_rate_hz = 10\n",
            "t.toml",
            "t",
        )
        .unwrap();
        let r = &both.setup.robot;
        assert_eq!(r.sensors.len(), 12);
        assert_eq!(
            (r.sensors[3].name.as_str(), r.sensors[4].name.as_str()),
            ("rr", "lidar0")
        );
        assert_eq!(r.lidar.map(|l| l.scan_rate_hz), Some(10.0));
        // Without a scanner, no sector.
        let none = Scenario::parse("", "t.toml", "t").unwrap();
        assert_eq!(none.setup.robot.lidar, None);
    }

    #[test]
    fn a_bad_lidar_key_is_refused_by_name_and_line() {
        for (text, field, line, says) in [
            (
                "[robot.lidar]\nbeams = 5000\n",
                "robot.lidar.beams",
                2,
                "must be in [",
            ),
            (
                "[robot.lidar]\nbeams = 0\n",
                "robot.lidar.beams",
                2,
                "must be in [",
            ),
            (
                "[robot.lidar]\nscan_rate_hz = 1e9\n",
                "robot.lidar.scan_rate_hz",
                2,
                "must be in [",
            ),
            (
                "[robot]\nlayout = \"lidar\"\n[robot.lidar]\nrange_min_m = 4\nrange_max_m = 3\n",
                "robot.lidar.range_min_m",
                4,
                "below range_max_m",
            ),
            (
                "[robot]\nlayout = \"lidar\"\n[robot.lidar]\ny_m = 0.05\n",
                "robot.lidar.y_m",
                4,
                "other side",
            ),
            (
                "[robot]\nlayout = \"lidar\"\n[robot.lidar]\nbeams = 10\n",
                "robot.lidar.sectors",
                2,
                "without a beam",
            ),
            (
                "[robot]\nlayout = \"paper-fan\"\n[robot.lidar]\nsectors = 4\n",
                "robot.lidar.sectors",
                4,
                "more than the 16",
            ),
        ] {
            let e = err(text);
            assert_eq!(e.field.as_deref(), Some(field), "{text}: {e}");
            assert!(e.message.contains(says), "{text}: {e}");
            if field != "robot.lidar.sectors" || line != 2 {
                assert_eq!(e.line, Some(line), "{text}: {e}");
            }
        }
        let e = err("[robot.lidar]\nbeems = 360\n");
        assert!(e.message.contains("beems"), "{e}");
    }

    #[test]
    fn syntax_error_has_line_and_column() {
        let e = err("seed = 1\n[timing\nduration_s = 2\n");
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.column.is_some());
    }

    #[test]
    fn unknown_key_names_the_field_and_line() {
        let e = err("seed = 1\n\n[timing]\nduraton_s = 2.0\n");
        assert_eq!(e.line, Some(4), "{e}");
        assert!(e.message.contains("duraton_s"), "{e}");
    }

    #[test]
    fn wrong_type_names_the_field() {
        let e = err("[robot.vehicle]\nmass_kg = \"heavy\"\n");
        assert_eq!(e.field.as_deref(), Some("robot.vehicle.mass_kg"), "{e}");
        assert_eq!(e.line, Some(2), "{e}");
    }

    #[test]
    fn out_of_range_value_is_located() {
        let e = err("[timing]\nphysics_dt_s = 0.001\ncontrol_dt_s = 0.0015\n");
        assert_eq!(e.field.as_deref(), Some("timing.control_dt_s"));
        assert_eq!(e.line, Some(3), "{e}");
        let e = err("[world]\n[[world.circles]]\ncentre = [0.0, 0.0]\nradius_m = -1.0\n");
        assert_eq!(e.field.as_deref(), Some("world.circles[0].radius_m"));
        assert_eq!(e.line, Some(4), "{e}");
        let e = err("[robot.vehicle]\nmass_kg = 0.0\n");
        assert_eq!(e.field.as_deref(), Some("robot.vehicle.mass_kg"), "{e}");
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.to_string().starts_with("t.toml:2:"), "{e}");
        // Every [start] key is optional: only the heading given.
        let s = Scenario::parse("[start]\nheading_rad = 0.1\n", "t.toml", "t").unwrap();
        assert_eq!((s.setup.start.x_m, s.setup.start.heading_rad), (0.0, 0.1));
    }

    #[test]
    fn laws_and_sensors_from_the_file() {
        let s = Scenario::parse(
            r#"
[[robot.sensors]]
name = "l"
side = "left"
offset_m = 0.1
[[robot.sensors]]
name = "r"
side = "right"
offset_m = 0.1
[assist]
preset = "paper-table1"
[[assist.laws]]
steer = { law = "root-continuous", gain = 0.05, n = 2 }
brake = { law = "off" }
[[assist.laws]]
steer = { law = "linear", p = 1.0, q = 0.5 }
brake = { law = "root", gain = 0.1, n = 1 }
"#,
            "t.toml",
            "t",
        )
        .unwrap();
        assert_eq!(s.setup.robot.sensors[1].mount.lateral_m, -0.08);
        assert_eq!(
            s.assist.sensor(0).unwrap().steer,
            Shaping::RootContinuous { gain: 0.05, n: 2 }
        );
        let e = err("[assist]\npreset = \"paper-table1\"\n\
             [[robot.sensors]]\nname = \"l\"\nside = \"left\"\noffset_m = 0.1\n");
        assert_eq!(e.field.as_deref(), Some("assist.laws"), "{e}");
    }
}
