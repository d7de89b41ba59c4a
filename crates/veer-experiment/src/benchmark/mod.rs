//! The benchmark behind `veer benchmark`: every assist on the same courses, operators and
//! seeds, each with the parameters of its own tuning.
//!
//! - Runs: for every assist, course, operator (the on/off worst case and the human-like
//!   operators) and seed, one trial with the assist on; for every course, human-like
//!   operator and seed, one trial with the assist off (the manual reference). Seeds are
//!   [`trial_seed`] of the configuration's master seed, so every assist meets the same noise
//!   (common random numbers); the manual reference shares them.
//! - Tuning ([`tune`]): per assist, `tuning_budget` parameter sets (its preset's values,
//!   then draws from [`knobs`](crate::knobs)' ranges), each run on the tuning courses with
//!   the tuning master seed; the set with the lowest [`objective`] wins. The same budget,
//!   courses, operators and seeds for every assist.
//! - Evaluation seeds never meet tuning seeds: the two master seeds must differ.
//!
//! Jobs run in parallel (rayon) and are collected in a fixed order: results do not depend on
//! the number of threads.

pub mod report;

use crate::check::Check;
use crate::knobs::{self, Params};
use crate::protocol::{Course, Drive, Driver, drive, human, trial_seed};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use veer_sim::operator::OnOff;
use veer_sim::scenario::Scenario;

/// The on/off operator's name in seeds and tables.
pub const ON_OFF: &str = "on-off";

/// The assists of the benchmark by default: the six families, the paper's law both as
/// printed and as calibrated.
pub const ASSISTS: [&str; 7] = [
    veer_presets::RECOMMENDED,
    "veer-calibrated",
    "paper-table1",
    "zones",
    "ttc-brake",
    "barrier",
    "window",
];

/// What the benchmark runs (`experiments/benchmark.toml`). Every key is optional; an
/// unknown key is an error naming the key and its line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchmarkConfig {
    /// Courses evaluated (shipped scenario names or paths, relative to the configuration
    /// file's folder). Default: the experiment's three.
    pub courses: Vec<String>,
    /// Courses the tuning runs on (default: as `courses`). Courses outside this list are
    /// reported apart as unseen by the tuning.
    pub tuning_courses: Vec<String>,
    /// Human-like operators by name (default: all six); the on/off operator always runs.
    pub operators: Vec<String>,
    /// Assists by preset name (default [`ASSISTS`]).
    pub assists: Vec<String>,
    /// Evaluation seeds per course and operator (default 5).
    pub seeds: u32,
    /// Root of the evaluation seeds (default 2027).
    pub master_seed: u64,
    /// Tuning seeds per course and operator (default 2).
    pub tuning_seeds: u32,
    /// Root of the tuning seeds; must differ from `master_seed` (default 9).
    pub tuning_master_seed: u64,
    /// Parameter sets tried per assist (default 12; the preset's values are the first).
    pub tuning_budget: u32,
    /// The committed tuning result, relative to the configuration file's folder (default
    /// `benchmark-tuning.json`).
    pub tuning: String,
    /// Force of the on/off operator while on, N (default: eq. 31 at a 5 V stick).
    pub on_off_force_n: f64,
}

impl Default for BenchmarkConfig {
    fn default() -> Self {
        let courses: Vec<String> = crate::config::DEFAULT_COURSES
            .iter()
            .map(|s| s.to_string())
            .collect();
        BenchmarkConfig {
            tuning_courses: courses.clone(),
            courses,
            operators: veer_sim::operator::human::NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            assists: ASSISTS.iter().map(|s| s.to_string()).collect(),
            seeds: 5,
            master_seed: 2027,
            tuning_seeds: 2,
            tuning_master_seed: 9,
            tuning_budget: 12,
            tuning: "benchmark-tuning.json".into(),
            on_off_force_n: veer_assist::OnOff::default().force_on_n,
        }
    }
}

impl BenchmarkConfig {
    /// Parses TOML text; `label` names it in errors.
    ///
    /// # Errors
    /// A one-line message with the label, line and key, or a value out of range.
    pub fn parse(text: &str, label: &str) -> Result<BenchmarkConfig, String> {
        let cfg: BenchmarkConfig = crate::config::parse_toml(text, label)?;
        cfg.validate().map_err(|e| format!("{label}: {e}"))?;
        Ok(cfg)
    }

    /// Checks the values serde cannot.
    ///
    /// # Errors
    /// The first bad field, as text.
    pub fn validate(&self) -> Result<(), String> {
        for (key, list) in [
            ("courses", &self.courses),
            ("tuning_courses", &self.tuning_courses),
            ("operators", &self.operators),
            ("assists", &self.assists),
        ] {
            if list.is_empty() {
                return Err(format!("field `{key}`: needs at least one entry"));
            }
            if let Some(d) = list
                .iter()
                .enumerate()
                .find(|(i, x)| list[..*i].contains(x))
            {
                return Err(format!(
                    "field `{key}`: `{}` is listed twice",
                    veer_input::excerpt(d.1)
                ));
            }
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
        for a in &self.assists {
            knobs::defaults(a).map_err(|e| format!("field `assists`: {e}"))?;
        }
        for (key, v, max) in [
            ("seeds", self.seeds, 10_000),
            ("tuning_seeds", self.tuning_seeds, 10_000),
            ("tuning_budget", self.tuning_budget, 1_000),
        ] {
            if v == 0 || v > max {
                return Err(format!("field `{key}`: must be 1 to {max}"));
            }
        }
        if self.master_seed == self.tuning_master_seed {
            return Err(
                "field `tuning_master_seed`: must differ from `master_seed`, so that no \
                 evaluation seed was seen by the tuning"
                    .into(),
            );
        }
        if !(self.on_off_force_n.is_finite() && self.on_off_force_n > 0.0) {
            return Err("field `on_off_force_n`: must be a finite number > 0".into());
        }
        Ok(())
    }
}

/// One assist with its parameters, put on every course.
#[derive(Clone, Debug)]
pub struct Contender {
    /// Preset name.
    pub name: String,
    /// Its tuned parameters.
    pub params: Params,
    /// The courses with this assist.
    pub courses: Vec<Course>,
}

impl Contender {
    /// Assist `name` with `params` on each of `scenarios`.
    ///
    /// # Errors
    /// As [`knobs::configure`], naming the course.
    pub fn new(name: &str, params: &Params, scenarios: &[Scenario]) -> Result<Contender, String> {
        let courses = scenarios
            .iter()
            .map(|s| {
                let mut s = s.clone();
                knobs::configure(&mut s, name, params)
                    .map_err(|e| format!("course `{}`: {e}", s.name))?;
                Ok(Course::new(s))
            })
            .collect::<Result<_, String>>()?;
        Ok(Contender {
            name: name.into(),
            params: params.clone(),
            courses,
        })
    }
}

/// Who drives, which seeds: shared by every assist of one benchmark or one tuning.
#[derive(Clone, Debug)]
pub struct Field<'a> {
    /// The human-like operators (the on/off operator runs besides them).
    pub drivers: &'a [Driver],
    /// Seeds per course and operator.
    pub seeds: u32,
    /// Root of the seeds.
    pub master_seed: u64,
    /// On/off operator's force while on, N.
    pub on_off_force_n: f64,
}

impl Field<'_> {
    /// Operator names: the on/off operator, then the drivers.
    pub fn operator_names(&self) -> Vec<String> {
        std::iter::once(ON_OFF.to_string())
            .chain(self.drivers.iter().map(|d| d.name.clone()))
            .collect()
    }

    fn seed(&self, course: &Course, operator: usize, s: u32) -> u64 {
        let name = match operator {
            0 => ON_OFF,
            k => &self.drivers[k - 1].name,
        };
        trial_seed(self.master_seed, &course.name, name, s, 0)
    }

    /// One trial: `operator` 0 is the on/off operator, `k` the driver `k - 1`.
    fn trial(&self, course: &Course, assist: bool, operator: usize, s: u32) -> Drive {
        let seed = self.seed(course, operator, s);
        match operator {
            0 => drive(
                course.setup(assist),
                &mut OnOff {
                    force_on_n: self.on_off_force_n,
                },
                seed,
            ),
            k => drive(
                course.setup(assist),
                &mut human(&self.drivers[k - 1].params, course),
                seed,
            ),
        }
    }
}

/// One assisted trial of the benchmark.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    /// Index into the courses.
    pub course: usize,
    /// Index into [`Field::operator_names`] (0: on/off).
    pub operator: usize,
    /// Seed index.
    pub seed_index: u32,
    /// The trial.
    pub drive: Drive,
}

/// The runs of a field.
#[derive(Clone, Debug, PartialEq)]
pub struct Runs {
    /// Per contender, its runs in (course, operator, seed) order.
    pub assisted: Vec<Vec<Run>>,
    /// The manual reference per (course, driver, seed), in that order.
    pub manual: Vec<Drive>,
    /// Each course's time limit, s.
    pub limits_s: Vec<f64>,
}

impl Runs {
    /// The manual reference for course `c`, operator index `operator` (a driver), seed `s`.
    pub fn manual(&self, field: &Field, c: usize, operator: usize, s: u32) -> Option<&Drive> {
        let d = operator.checked_sub(1)?;
        let per_course = field.drivers.len() * field.seeds as usize;
        self.manual
            .get(c * per_course + d * field.seeds as usize + s as usize)
    }
}

/// One trial of a benchmark: contender (`None`: the manual reference), course, operator
/// index, seed index.
pub type Job = (Option<usize>, usize, usize, u32);

/// The trials of a benchmark in their fixed order: every contender's (course, operator,
/// seed), then the manual reference's (course, driver, seed).
pub fn jobs(contenders: &[Contender], field: &Field) -> Vec<Job> {
    let Some(first) = contenders.first() else {
        return Vec::new();
    };
    let ops = field.drivers.len() + 1;
    let mut jobs = Vec::new();
    for k in 0..contenders.len() {
        for c in 0..first.courses.len() {
            for o in 0..ops {
                for s in 0..field.seeds {
                    jobs.push((Some(k), c, o, s));
                }
            }
        }
    }
    for c in 0..first.courses.len() {
        for o in 1..ops {
            for s in 0..field.seeds {
                jobs.push((None, c, o, s));
            }
        }
    }
    jobs
}

/// One job's trial.
pub fn trial(contenders: &[Contender], field: &Field, (k, c, o, s): Job) -> Drive {
    match k {
        Some(k) => field.trial(&contenders[k].courses[c], true, o, s),
        None => field.trial(&contenders[0].courses[c], false, o, s),
    }
}

/// Every job's trial from benchmark shard files `(label, text)` of `fingerprint`, in
/// [`jobs`] order, each checked for its job's seed and course ([`WireDrive::check`]).
///
/// # Errors
/// As [`crate::shard::read_checked`].
///
/// [`WireDrive::check`]: crate::shard::WireDrive::check
pub fn read_shards(
    contenders: &[Contender],
    field: &Field,
    fingerprint: &str,
    files: &[(String, String)],
) -> Result<Vec<Drive>, String> {
    use crate::shard::{self, Expect, WireDrive};
    let jobs = jobs(contenders, field);
    let wires: Vec<WireDrive> = shard::read_checked(
        "benchmark",
        fingerprint,
        jobs.len(),
        files,
        |u, w: &WireDrive| {
            let (k, c, o, s) = jobs[u];
            let course = &contenders[k.unwrap_or(0)].courses[c];
            let seed = field.seed(course, o, s);
            w.check(&Expect::on(course.setup(k.is_some()), seed))
        },
    )?;
    Ok(wires.into_iter().map(WireDrive::into_drive).collect())
}

/// Runs every contender on `field`, ticking `tick` once per trial. All contenders must
/// hold the same courses (the first one's give the manual reference).
pub fn run(contenders: &[Contender], field: &Field, tick: &(dyn Fn() + Sync)) -> Runs {
    let jobs = jobs(contenders, field);
    let drives: Vec<Drive> = jobs
        .par_iter()
        .map(|&j| {
            let d = trial(contenders, field, j);
            tick();
            d
        })
        .collect();
    assemble(contenders, field, drives)
}

/// The runs from every job's trial, in [`jobs`] order (from one run, or merged shards).
pub fn assemble(contenders: &[Contender], field: &Field, drives: Vec<Drive>) -> Runs {
    let Some(first) = contenders.first() else {
        return Runs {
            assisted: Vec::new(),
            manual: Vec::new(),
            limits_s: Vec::new(),
        };
    };
    let mut assisted: Vec<Vec<Run>> = vec![Vec::new(); contenders.len()];
    let mut manual = Vec::new();
    for (&(k, c, o, s), d) in jobs(contenders, field).iter().zip(drives) {
        match k {
            Some(k) => assisted[k].push(Run {
                course: c,
                operator: o,
                seed_index: s,
                drive: d,
            }),
            None => manual.push(d),
        }
    }
    Runs {
        assisted,
        manual,
        limits_s: first
            .courses
            .iter()
            .map(|c| c.setup(true).timing.duration_s)
            .collect(),
    }
}

/// The figures of one slice of runs (one assist overall, or on one course).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// Trials.
    pub runs: usize,
    /// Trials with a collision.
    pub collisions: usize,
    /// Share of trials that reached the goal.
    pub goal_rate: f64,
    /// Sum of the human-like operators' assisted times over the sum of their manual times,
    /// same seeds, over the trials whose manual run reached the goal; an assisted trial
    /// that did not reach it counts the course's time limit. `None` if no manual run
    /// reached the goal.
    pub time_ratio: Option<f64>,
    /// Trials that ended at rest short of the goal without a collision (false stops: the
    /// robot was held with clearance left).
    pub false_stops: usize,
    /// Median over trials of the trial's smallest clearance, m (0 for a collision).
    pub min_clearance_m: Option<f64>,
    /// Tenth percentile of the same, m.
    pub clearance_p10_m: Option<f64>,
    /// Mean over trials of the mean |steering correction|, rad.
    pub mean_abs_correction_rad: f64,
    /// Mean over trials of the mean braking force, N.
    pub mean_brake_n: f64,
    /// Mean share of control steps in which the assist acted.
    pub active_share: f64,
    /// Mean share of control steps in which the command sent agreed with the operator's.
    pub agreement: f64,
    /// Median time from the first braking to rest, s, over the trials that braked and
    /// came to rest.
    pub brake_to_rest_s: Option<f64>,
}

/// The `q` quantile (0..=1) of `v` by the nearest-rank rule; `None` if empty.
fn quantile(mut v: Vec<f64>, q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

/// The measures of the runs `pick` selects.
pub fn measures(runs: &Runs, field: &Field, k: usize, pick: &dyn Fn(&Run) -> bool) -> Measures {
    let chosen: Vec<&Run> = runs.assisted[k].iter().filter(|r| pick(r)).collect();
    let n = chosen.len();
    let mean = |f: &dyn Fn(&Drive) -> f64| {
        if n == 0 {
            0.0
        } else {
            chosen.iter().map(|r| f(&r.drive)).sum::<f64>() / n as f64
        }
    };
    let (mut assisted_s, mut manual_s) = (0.0, 0.0);
    for r in &chosen {
        let Some(m) = runs.manual(field, r.course, r.operator, r.seed_index) else {
            continue;
        };
        if let Some(tm) = m.time_to_goal_s {
            manual_s += tm;
            assisted_s += r.drive.time_to_goal_s.unwrap_or(runs.limits_s[r.course]);
        }
    }
    let clearances: Vec<f64> = chosen
        .iter()
        .filter_map(|r| r.drive.min_clearance_m)
        .collect();
    Measures {
        runs: n,
        collisions: chosen.iter().filter(|r| r.drive.collided).count(),
        goal_rate: if n == 0 {
            0.0
        } else {
            chosen.iter().filter(|r| r.drive.reached_goal).count() as f64 / n as f64
        },
        time_ratio: (manual_s > 0.0).then(|| assisted_s / manual_s),
        false_stops: chosen.iter().filter(|r| r.drive.stopped_short).count(),
        min_clearance_m: quantile(clearances.clone(), 0.5),
        clearance_p10_m: quantile(clearances, 0.1),
        mean_abs_correction_rad: mean(&|d| d.mean_abs_correction_rad),
        mean_brake_n: mean(&|d| d.mean_brake_n),
        active_share: mean(&|d| d.active_share),
        agreement: mean(&|d| d.agreement),
        brake_to_rest_s: quantile(
            chosen
                .iter()
                .filter_map(|r| r.drive.brake_to_rest_s)
                .collect(),
            0.5,
        ),
    }
}

/// The manual reference trials (the human-like operators without any assist), measured as
/// an assist's are (the time ratio is 1 by definition).
pub fn manual_measures(runs: &Runs) -> Measures {
    let as_runs = Runs {
        assisted: vec![
            runs.manual
                .iter()
                .map(|d| Run {
                    course: 0,
                    operator: 0,
                    seed_index: 0,
                    drive: d.clone(),
                })
                .collect(),
        ],
        manual: Vec::new(),
        limits_s: runs.limits_s.clone(),
    };
    let field = Field {
        drivers: &[],
        seeds: 0,
        master_seed: 0,
        on_off_force_n: 0.0,
    };
    Measures {
        time_ratio: Some(1.0),
        ..measures(&as_runs, &field, 0, &|_| true)
    }
}

/// The tuning's objective, lower is better: twice the collision share, plus the share of
/// trials that missed the goal without a collision, plus a quarter of the time ratio's
/// excess over 1 (a collision is worse than a stop; a slow assist is worse than a fast one,
/// by less). A missing time ratio counts as 2.
pub fn objective(m: &Measures) -> f64 {
    if m.runs == 0 {
        return f64::INFINITY;
    }
    let runs = m.runs as f64;
    let misses = runs * (1.0 - m.goal_rate) - m.collisions as f64;
    2.0 * m.collisions as f64 / runs
        + misses.max(0.0) / runs
        + 0.25 * (m.time_ratio.unwrap_or(2.0) - 1.0).max(0.0)
}

/// The objective's formula, as the tuning file states it.
pub const OBJECTIVE: &str = "2 x collision share + share missing the goal without a collision + 0.25 x max(0, time ratio - 1)";

/// One parameter set the tuning tried.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The values.
    pub params: Params,
    /// Its [`objective`]; `None` if the law refused the values.
    pub objective: Option<f64>,
    /// Its measures on the tuning courses and seeds (`None` if refused).
    pub measures: Option<Measures>,
}

/// One assist's tuning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TunedAssist {
    /// Preset name.
    pub name: String,
    /// The winning values.
    pub params: Params,
    /// The winner's objective.
    pub objective: f64,
    /// Every candidate, in the order tried (the preset's values first).
    pub candidates: Vec<Candidate>,
}

/// The tuning result file (`experiments/benchmark-tuning.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tuning {
    /// The objective's formula.
    pub objective: String,
    /// Tuning courses.
    pub courses: Vec<String>,
    /// Operators (the on/off operator first).
    pub operators: Vec<String>,
    /// Seeds per course and operator.
    pub seeds: u32,
    /// Root of the seeds.
    pub master_seed: u64,
    /// Candidates per assist.
    pub budget: u32,
    /// Per assist.
    pub assists: Vec<TunedAssist>,
}

impl Tuning {
    /// The tuned parameters of assist `name`; an assist without knobs needs no entry.
    ///
    /// # Errors
    /// No entry for a tunable assist, or an entry whose parameters are not the assist's
    /// knobs (a stale file); `label` names the file.
    pub fn params(&self, name: &str, label: &str) -> Result<Params, String> {
        let list = knobs::knobs(name).ok_or_else(|| format!("unknown assist `{name}`"))?;
        if list.is_empty() {
            return Ok(Params::new());
        }
        let t = self
            .assists
            .iter()
            .find(|a| a.name == name)
            .ok_or_else(|| {
                format!("{label}: no tuning for assist `{name}`; run `veer benchmark --tune`")
            })?;
        let want: Vec<&str> = list.iter().map(|k| k.name).collect();
        let have: Vec<&str> = t.params.keys().map(String::as_str).collect();
        let mut sorted = want.clone();
        sorted.sort_unstable();
        if sorted != have {
            return Err(format!(
                "{label}: assist `{name}` is tuned for parameters {have:?}, but has {want:?}; \
                 run `veer benchmark --tune` again"
            ));
        }
        Ok(t.params.clone())
    }
}

/// The parameter sets the tuning tries for assist `name`: its preset's values, then
/// `budget - 1` draws from its knobs' ranges (uniform, or uniform in the logarithm), from a
/// generator seeded by `seed` and the assist's name.
///
/// # Errors
/// An unknown assist.
pub fn candidates(name: &str, budget: u32, seed: u64) -> Result<Vec<Params>, String> {
    let list = knobs::knobs(name).ok_or_else(|| format!("unknown assist `{name}`"))?;
    let first = knobs::defaults(name)?;
    if list.is_empty() {
        return Ok(vec![first]);
    }
    let name_hash = trial_seed(seed, name, "tuning", 0, 0);
    let mut rng = Pcg64Mcg::seed_from_u64(name_hash);
    let mut out = vec![first];
    for _ in 1..budget {
        let p: Params = list
            .iter()
            .map(|k| {
                let u: f64 = rng.random();
                let v = if k.log {
                    (k.min.ln() + u * (k.max.ln() - k.min.ln())).exp()
                } else {
                    k.min + u * (k.max - k.min)
                };
                (k.name.to_string(), v)
            })
            .collect();
        out.push(p);
    }
    Ok(out)
}

/// Tunes each of `assists` on `scenarios` with `field` (see the [module docs](self)).
/// A candidate the law refuses (a slowdown zone inside the stop zone) is listed with no
/// objective.
///
/// # Errors
/// An unknown assist, or a course the preset's own values cannot be put on.
pub fn tune(
    assists: &[String],
    scenarios: &[Scenario],
    field: &Field,
    budget: u32,
    tick: &(dyn Fn() + Sync),
) -> Result<Tuning, String> {
    let mut contenders = Vec::new();
    let mut owners = Vec::new();
    let mut refused = Vec::new();
    for (a, name) in assists.iter().enumerate() {
        for p in candidates(name, budget, field.master_seed)? {
            match Contender::new(name, &p, scenarios) {
                Ok(c) => {
                    owners.push((a, p));
                    contenders.push(c);
                }
                Err(e) if owners.iter().any(|(o, _)| *o == a) => refused.push((a, p, e)),
                Err(e) => return Err(e),
            }
        }
    }
    let runs = run(&contenders, field, tick);
    let mut tuned: Vec<TunedAssist> = assists
        .iter()
        .map(|n| TunedAssist {
            name: n.clone(),
            params: Params::new(),
            objective: f64::INFINITY,
            candidates: Vec::new(),
        })
        .collect();
    for (k, (a, p)) in owners.into_iter().enumerate() {
        let m = measures(&runs, field, k, &|_| true);
        let objective = objective(&m);
        let t = &mut tuned[a];
        if objective < t.objective {
            t.objective = objective;
            t.params = p.clone();
        }
        t.candidates.push(Candidate {
            params: p,
            objective: Some(objective),
            measures: Some(m),
        });
    }
    for (a, p, _) in refused {
        tuned[a].candidates.push(Candidate {
            params: p,
            objective: None,
            measures: None,
        });
    }
    Ok(Tuning {
        objective: OBJECTIVE.into(),
        courses: scenarios.iter().map(|s| s.name.clone()).collect(),
        operators: field.operator_names(),
        seeds: field.seeds,
        master_seed: field.master_seed,
        budget,
        assists: tuned,
    })
}

/// One assist's line of the benchmark.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AssistSummary {
    /// Preset name.
    pub name: String,
    /// The parameters it ran with.
    pub params: Params,
    /// Over every course, operator and seed.
    #[serde(flatten)]
    pub all: Measures,
    /// The on/off operator's trials only.
    pub on_off: Measures,
    /// The human-like operators' trials only.
    pub human: Measures,
    /// On the courses the tuning never ran on (`None` if there are none).
    pub unseen: Option<Measures>,
}

/// One assist on one course.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CourseRow {
    /// Course name.
    pub course: String,
    /// Assist name.
    pub assist: String,
    /// Its measures there.
    #[serde(flatten)]
    pub measures: Measures,
}

/// Each contender's summary; `seen` says which courses the tuning ran on.
pub fn summaries(
    contenders: &[Contender],
    runs: &Runs,
    field: &Field,
    seen: &[bool],
) -> Vec<AssistSummary> {
    let any_unseen = seen.iter().any(|s| !s);
    contenders
        .iter()
        .enumerate()
        .map(|(k, c)| AssistSummary {
            name: c.name.clone(),
            params: c.params.clone(),
            all: measures(runs, field, k, &|_| true),
            on_off: measures(runs, field, k, &|r| r.operator == 0),
            human: measures(runs, field, k, &|r| r.operator > 0),
            unseen: any_unseen.then(|| measures(runs, field, k, &|r| !seen[r.course])),
        })
        .collect()
}

/// Each contender on each course, course by course.
pub fn course_rows(contenders: &[Contender], runs: &Runs, field: &Field) -> Vec<CourseRow> {
    let Some(first) = contenders.first() else {
        return Vec::new();
    };
    let mut rows = Vec::new();
    for (c, course) in first.courses.iter().enumerate() {
        for (k, a) in contenders.iter().enumerate() {
            rows.push(CourseRow {
                course: course.name.clone(),
                assist: a.name.clone(),
                measures: measures(runs, field, k, &|r| r.course == c),
            });
        }
    }
    rows
}

/// An assist at the goal in fewer than this share of its trials holds the robot still more
/// than it assists it: it is left out of the comparison of collisions (see [`checks`]).
pub const MOVING_GOAL_RATE: f64 = 0.5;

/// The benchmark's checks: the six families present; `recommended` with the fewest
/// collisions of the assists that take the robot to the goal in at least
/// [`MOVING_GOAL_RATE`] of their trials; no assist at all with both as few collisions and a
/// lower time ratio.
pub fn checks(summaries: &[AssistSummary]) -> Vec<Check> {
    let rec = veer_presets::RECOMMENDED;
    let families = [
        ("zones", &["zones"][..]),
        ("ttc-brake", &["ttc-brake"][..]),
        ("barrier", &["barrier"][..]),
        ("window", &["window"][..]),
        ("the paper's law", &["veer-calibrated", "paper-table1"][..]),
        ("recommended", &[rec][..]),
    ];
    let missing: Vec<&str> = families
        .iter()
        .filter(|(_, names)| !summaries.iter().any(|s| names.contains(&s.name.as_str())))
        .map(|(f, _)| *f)
        .collect();
    let mut out = vec![Check {
        name: "all six families present".into(),
        pass: missing.is_empty(),
        applicable: true,
        detail: if missing.is_empty() {
            format!(
                "{} assists: {}",
                summaries.len(),
                summaries
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            format!("missing: {}", missing.join(", "))
        },
    }];
    let Some(r) = summaries.iter().find(|s| s.name == rec) else {
        for name in [
            "recommended has the fewest collisions",
            "recommended on the Pareto front",
        ] {
            out.push(Check {
                name: name.into(),
                pass: false,
                applicable: true,
                detail: "`recommended` was not run".into(),
            });
        }
        return out;
    };
    let others: Vec<&AssistSummary> = summaries.iter().filter(|s| s.name != rec).collect();
    // An assist that holds the robot still never collides: it is compared on collisions
    // only if it takes the robot to the goal in at least `MOVING_GOAL_RATE` of its trials
    // (it stays in the Pareto check, where its time ratio shows the stop).
    let (moving, held): (Vec<&AssistSummary>, Vec<&AssistSummary>) = others
        .iter()
        .partition(|s| s.all.goal_rate >= MOVING_GOAL_RATE);
    let held_note = if held.is_empty() {
        String::new()
    } else {
        format!(
            "; left out, at the goal in under {:.0} % of trials: {}",
            100.0 * MOVING_GOAL_RATE,
            held.iter()
                .map(|s| format!(
                    "{} ({} collisions, goal rate {:.3})",
                    s.name, s.all.collisions, s.all.goal_rate
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let fewer: Vec<String> = moving
        .iter()
        .filter(|s| s.all.collisions < r.all.collisions)
        .map(|s| format!("{} ({})", s.name, s.all.collisions))
        .collect();
    out.push(Check {
        name: "recommended has the fewest collisions".into(),
        pass: fewer.is_empty(),
        applicable: true,
        detail: if fewer.is_empty() {
            format!(
                "{} of {} runs; the next fewest: {}{held_note}",
                r.all.collisions,
                r.all.runs,
                moving
                    .iter()
                    .min_by_key(|s| s.all.collisions)
                    .map_or("none".into(), |s| format!(
                        "{} ({})",
                        s.name, s.all.collisions
                    ))
            )
        } else {
            format!(
                "{} of {} runs; fewer: {}{held_note}",
                r.all.collisions,
                r.all.runs,
                fewer.join(", ")
            )
        },
    });
    let ratio = |s: &AssistSummary| s.all.time_ratio.unwrap_or(f64::INFINITY);
    let dominating: Vec<String> = others
        .iter()
        .filter(|s| s.all.collisions <= r.all.collisions && ratio(s) < ratio(r))
        .map(|s| {
            format!(
                "{} ({} collisions, time ratio {:.3})",
                s.name,
                s.all.collisions,
                ratio(s)
            )
        })
        .collect();
    out.push(Check {
        name: "recommended on the Pareto front".into(),
        pass: dominating.is_empty(),
        applicable: true,
        detail: if dominating.is_empty() {
            format!(
                "{} collisions at time ratio {:.3}; none has as few collisions and a lower ratio",
                r.all.collisions,
                ratio(r)
            )
        } else {
            format!("dominated by {}", dominating.join(", "))
        },
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(collisions: usize, time_ratio: f64) -> Measures {
        Measures {
            runs: 100,
            collisions,
            goal_rate: 1.0 - collisions as f64 / 100.0,
            time_ratio: Some(time_ratio),
            false_stops: 0,
            min_clearance_m: None,
            clearance_p10_m: None,
            mean_abs_correction_rad: 0.0,
            mean_brake_n: 0.0,
            active_share: 0.0,
            agreement: 1.0,
            brake_to_rest_s: None,
        }
    }

    fn summary(name: &str, collisions: usize, time_ratio: f64) -> AssistSummary {
        AssistSummary {
            name: name.into(),
            params: Params::new(),
            all: m(collisions, time_ratio),
            on_off: m(0, 1.0),
            human: m(0, 1.0),
            unseen: None,
        }
    }

    #[test]
    fn the_checks_see_a_missing_family_more_collisions_and_a_dominating_assist() {
        let all = |rec: (usize, f64), zones: (usize, f64)| {
            let mut v: Vec<AssistSummary> = ["ttc-brake", "barrier", "window", "veer-calibrated"]
                .iter()
                .map(|n| summary(n, 50, 2.0))
                .collect();
            v.push(summary("zones", zones.0, zones.1));
            v.push(summary("recommended", rec.0, rec.1));
            v
        };
        let pass = checks(&all((10, 1.1), (12, 1.0)));
        assert!(pass.iter().all(|c| c.pass), "{pass:?}");
        // Zones with fewer collisions: the first check fails, and it dominates.
        let c = checks(&all((10, 1.1), (9, 1.0)));
        assert!(c[0].pass && !c[1].pass && !c[2].pass, "{c:?}");
        // As few collisions and slower: on the front, not dominated.
        let c = checks(&all((10, 1.1), (10, 1.2)));
        assert!(c[1].pass && c[2].pass, "{c:?}");
        // As few and faster: dominated.
        let c = checks(&all((10, 1.1), (10, 1.05)));
        assert!(c[1].pass && !c[2].pass, "{c:?}");
        let mut few = all((10, 1.1), (12, 1.0));
        few.retain(|s| s.name != "window");
        assert!(!checks(&few)[0].pass);
        // An assist that holds the robot still: no collisions, left out of the count
        // (and named), but not of the Pareto check.
        let mut still = all((10, 1.1), (12, 1.0));
        still.push(AssistSummary {
            all: Measures {
                goal_rate: 0.2,
                ..m(0, 2.5)
            },
            ..summary("paper-table1", 0, 2.5)
        });
        let c = checks(&still);
        assert!(c[1].pass && c[1].detail.contains("paper-table1"), "{c:?}");
        assert!(c[2].pass);
        still.last_mut().unwrap().all.goal_rate = 0.5;
        assert!(!checks(&still)[1].pass);
    }

    #[test]
    fn the_objective_ranks_collisions_above_misses_above_time() {
        let collide = Measures {
            goal_rate: 0.9,
            ..m(10, 1.0)
        };
        let miss = Measures {
            goal_rate: 0.9,
            ..m(0, 1.0)
        };
        let slow = m(0, 1.3);
        assert!(objective(&collide) > objective(&miss));
        assert!(objective(&miss) > objective(&slow));
        assert!((objective(&collide) - 0.2).abs() < 1e-12);
        assert!((objective(&miss) - 0.1).abs() < 1e-12);
        assert!((objective(&slow) - 0.075).abs() < 1e-12);
    }

    #[test]
    fn candidates_start_at_the_preset_stay_in_range_and_repeat() {
        let a = candidates("barrier", 8, 9).unwrap();
        assert_eq!(a.len(), 8);
        assert_eq!(a[0], knobs::defaults("barrier").unwrap());
        assert_eq!(a, candidates("barrier", 8, 9).unwrap());
        assert_ne!(a, candidates("barrier", 8, 10).unwrap());
        for p in &a {
            for k in knobs::knobs("barrier").unwrap() {
                assert!(p[k.name] >= k.min && p[k.name] <= k.max);
            }
        }
        assert_eq!(candidates("paper-table1", 8, 9).unwrap().len(), 1);
    }

    #[test]
    fn the_config_refuses_shared_seeds_unknown_assists_and_duplicates() {
        assert!(BenchmarkConfig::parse("", "b.toml").is_ok());
        let e = BenchmarkConfig::parse("master_seed = 9\n", "b.toml").unwrap_err();
        assert!(e.contains("tuning_master_seed"), "{e}");
        let e = BenchmarkConfig::parse("assists = [\"zones\", \"nope\"]\n", "b.toml").unwrap_err();
        assert!(e.contains("nope"), "{e}");
        let e = BenchmarkConfig::parse("assists = [\"zones\", \"zones\"]\n", "b.toml").unwrap_err();
        assert!(e.contains("twice"), "{e}");
        let e = BenchmarkConfig::parse("\nseedz = 3\n", "b.toml").unwrap_err();
        assert!(e.contains("b.toml:2") && e.contains("seedz"), "{e}");
    }
}
