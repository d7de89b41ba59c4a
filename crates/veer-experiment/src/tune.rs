//! The search for assist parameters (`veer tune`): which steering and braking gains, root
//! degree and law give the paper's outcome (no collision, about the manual time) on
//! veer's robot and courses.
//!
//! Search space, per candidate: the law (eq. 28-29 `Root`, or veer's `RootContinuous`,
//! zero at the sensor's 0.80 m range), the degree `n` in {1, 2, 3, 5} (Fig. 5 and
//! Table 1), and four gains `alpha_1, alpha_2` (front and rear sensor steering) and
//! `beta_1, beta_2` (braking). The gains are drawn through their effect at a reference
//! distance of 0.15 m (log-uniform: steering 0.02-1.0 rad, braking 0.003-0.5 N), so
//! that every degree gets comparable strengths; the gain is that value divided by the law
//! at 0.15 m.
//!
//! Procedure, all seeded: (1) manual reference times per course from the human-like
//! operators with the assist off; (2) stage 1: `budget` random candidates (plus Table 1
//! as printed, for reference), each in the on/off worst case on every course and with
//! each human-like operator driving with the assist on; (3) stage 2: the best `top` of
//! stage 1 again with more seeds of both; the best of stage 2 wins. Tuning seeds come
//! from their own master seed, not the experiment's, so the experiment is not scored on
//! the seeds it was tuned on. Each stage is a fixed list of units of work (a manual
//! reference series, a candidate's run), run in parallel and scored in a fixed order, so
//! that the search can also be split across machines ([`units`], `veer tune --shard`).
//!
//! Objective, lexicographic: failures (collisions plus runs that do not reach the goal in
//! the scenario's time), then time lost (the mean of `max(0, t_assisted - t_manual)` over
//! runs, t_manual the course's manual reference; compared in 0.1 s steps so that the
//! third key can decide between near-equal times), then intervention (the mean over runs
//! of mean `|steering correction|` in rad plus mean braking force in N).

pub mod scales;
pub mod units;

pub use units::{Outcome, Ranking, Search, search};

use crate::protocol::{self, Course, Drive, Driver, trial_seed};
use crate::statistics::mean;
use rand::RngExt;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use veer_assist::PAPER_RANGE_M;
use veer_assist::{SensorConfig, Shaping, preset};
use veer_sim::scenario::Scenario;

/// A root law's family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    /// Eq. 28-29: `gain / d^(1/n)`.
    Root,
    /// `gain (d^(-1/n) - d_max^(-1/n))`: zero at the sensor's maximum range.
    RootContinuous,
}

/// One point of the search space.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Law family.
    pub law: Law,
    /// Root degree `n`.
    pub n: u32,
    /// `alpha_1`, steering gain of the front sensors, rad m^(1/n).
    pub alpha_front: f64,
    /// `alpha_2`, steering gain of the rear sensors, rad m^(1/n).
    pub alpha_rear: f64,
    /// `beta_1`, braking gain of the front sensors, N m^(1/n).
    pub beta_front: f64,
    /// `beta_2`, braking gain of the rear sensors, N m^(1/n).
    pub beta_rear: f64,
}

/// Reference distance at which the search draws the laws' strengths, m.
pub const REFERENCE_DISTANCE_M: f64 = 0.15;

impl Candidate {
    /// Table 1 as printed, in SI units.
    pub fn table1() -> Candidate {
        Candidate {
            law: Law::Root,
            n: preset::TABLE1_N,
            alpha_front: preset::TABLE1_ALPHA_1,
            alpha_rear: preset::TABLE1_ALPHA_2,
            beta_front: preset::TABLE1_BETA_1,
            beta_rear: preset::TABLE1_BETA_2,
        }
    }

    fn shaping(&self, gain: f64) -> Shaping {
        match self.law {
            Law::Root => Shaping::Root { gain, n: self.n },
            Law::RootContinuous => Shaping::RootContinuous { gain, n: self.n },
        }
    }

    /// The four sensors' laws on veer's default layout (left front, left rear, right
    /// front, right rear).
    pub fn sensors(&self) -> [SensorConfig; 4] {
        preset::default_layout(
            (
                self.shaping(self.alpha_front),
                self.shaping(self.beta_front),
            ),
            (self.shaping(self.alpha_rear), self.shaping(self.beta_rear)),
        )
    }

    /// The law's value per unit gain at distance `d_m`.
    fn unit_value(law: Law, n: u32, d_m: f64) -> f64 {
        let c = Candidate {
            law,
            n,
            alpha_front: 1.0,
            alpha_rear: 0.0,
            beta_front: 0.0,
            beta_rear: 0.0,
        };
        c.shaping(1.0).value(d_m, PAPER_RANGE_M.1)
    }

    /// Steering of the front sensor at the reference distance, rad.
    pub fn steer_at_reference_rad(&self) -> f64 {
        self.shaping(self.alpha_front)
            .value(REFERENCE_DISTANCE_M, PAPER_RANGE_M.1)
    }

    /// Puts the candidate's laws on `scenario`'s sensors (mounts and settings kept), as
    /// `Scenario::use_preset` does for a named preset.
    ///
    /// # Errors
    /// The robot does not have four sensors, or a law is invalid.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), String> {
        let laws: Vec<(Shaping, Shaping)> =
            self.sensors().iter().map(|l| (l.steer, l.brake)).collect();
        scenario.use_laws(&laws)
    }

    /// A random candidate (see the module docs for the distribution).
    pub fn sample(rng: &mut Pcg64Mcg) -> Candidate {
        let law = if rng.random::<f64>() < 0.5 {
            Law::Root
        } else {
            Law::RootContinuous
        };
        let n = [1, 2, 3, 5][rng.random_range(0..4usize)];
        let log_uniform = |rng: &mut Pcg64Mcg, lo: f64, hi: f64| {
            (lo.ln() + rng.random::<f64>() * (hi / lo).ln()).exp()
        };
        let unit = Candidate::unit_value(law, n, REFERENCE_DISTANCE_M);
        Candidate {
            law,
            n,
            alpha_front: log_uniform(rng, 0.02, 1.0) / unit,
            alpha_rear: log_uniform(rng, 0.02, 1.0) / unit,
            beta_front: log_uniform(rng, 0.003, 0.5) / unit,
            beta_rear: log_uniform(rng, 0.003, 0.5) / unit,
        }
    }
}

/// How a candidate did. Lower is better, compared by [`Score::cmp_key`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Collisions plus runs that did not reach the goal.
    pub failures: u32,
    /// Runs that collided.
    pub collisions: u32,
    /// Runs that neither collided nor reached the goal (stopped, or too slow).
    pub timeouts: u32,
    /// Failures of the on/off worst case.
    pub on_off_failures: u32,
    /// Failures of the human-like operators with the assist.
    pub human_failures: u32,
    /// Runs scored.
    pub runs: u32,
    /// Mean of `max(0, t - t_manual)` over runs that reached the goal, s.
    pub time_lost_s: f64,
    /// Mean time to goal over runs that reached it, s.
    pub mean_time_s: f64,
    /// Mean of (mean |correction| in rad + mean braking in N) over runs.
    pub intervention: f64,
}

impl Score {
    /// The lexicographic order of the objective (module docs).
    pub fn cmp_key(&self, other: &Score) -> Ordering {
        let q = |t: f64| {
            if t.is_finite() {
                (t / 0.1).round() as i64
            } else {
                i64::MAX
            }
        };
        self.failures
            .cmp(&other.failures)
            .then(q(self.time_lost_s).cmp(&q(other.time_lost_s)))
            .then(self.intervention.total_cmp(&other.intervention))
    }
}

/// The courses `veer-calibrated` is tuned on: the benchmark's tuning courses
/// (`experiments/benchmark.toml`) that a robot with the four side sensors can drive (the
/// forward-box course needs the forward layout). So the calibration and the benchmark's
/// per-assist tuning see the same courses, and the rest of the suite, the held-out variants
/// and the paper's three courses (`course-fig4`, `corridor-straight`,
/// `course-fig4-mirrored`) stay unseen by both.
pub const CALIBRATION_COURSES: [&str; 7] = [
    "suite-angled-start-right",
    "suite-corner-90-left",
    "suite-narrow-0.50",
    "suite-opening-left-0.5",
    "suite-pillars",
    "suite-s-bend",
    "suite-t-junction",
];

/// Settings of a search. Defaults are `veer tune`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TuneConfig {
    /// Random candidates in stage 1. Default 300.
    pub budget: u32,
    /// Seeds per course in stage 1 (on/off worst case). Default 4.
    pub seeds: u32,
    /// Seeds per course and operator for the human-like operators with the assist in
    /// stage 1. Default 1.
    pub stage1_human_seeds: u32,
    /// Candidates carried into stage 2. Default 12.
    pub top: u32,
    /// Seeds per course for the on/off worst case in stage 2. Default 16.
    pub final_seeds: u32,
    /// Seeds per course and operator for the human-like operators with the assist in
    /// stage 2 (0: skip them). Default 12: with 4, the winner on the datasheet sensors
    /// lost only 3.6 s but let 19 of the experiment's 900 human + assist runs collide
    /// (seeds the tuning never saw); with 12 the winner's 1 in 900 holds up.
    pub human_seeds: u32,
    /// Seeds per course and operator for the manual reference times. Default 3.
    pub reference_seeds: u32,
    /// Seed of the candidate sampler. Default 1.
    pub search_seed: u64,
    /// Master seed of the tuning runs (different from the experiment's). Default 4242.
    pub master_seed: u64,
    /// Courses (names or paths). Default [`CALIBRATION_COURSES`]: corridor courses of the
    /// suite, none of which the paper's experiment drives, so the experiment evaluates the
    /// calibration on courses it never saw.
    pub courses: Vec<String>,
}

impl Default for TuneConfig {
    fn default() -> Self {
        TuneConfig {
            budget: 300,
            seeds: 4,
            stage1_human_seeds: 1,
            top: 12,
            final_seeds: 16,
            human_seeds: 12,
            reference_seeds: 3,
            search_seed: 1,
            master_seed: 4242,
            courses: CALIBRATION_COURSES.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// A candidate with its score.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    /// The candidate.
    pub candidate: Candidate,
    /// Its score.
    pub score: Score,
}

/// The outcome of a search, as written to `experiments/tune-result.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneResult {
    /// Format tag.
    pub schema: String,
    /// The settings used.
    pub config: TuneConfig,
    /// Manual reference time per course, s (course order of the config).
    pub manual_reference_s: Vec<f64>,
    /// Table 1 as printed, scored as in stage 1.
    pub table1: Scored,
    /// Stage 1, best first (all candidates).
    pub stage1: Vec<Scored>,
    /// Stage 2, best first.
    pub stage2: Vec<Scored>,
    /// The best of stage 2.
    pub winner: Scored,
}

/// Most trials of a manual series behind a reference time.
pub const REFERENCE_MAX_TRIALS: u32 = 10;

/// `scenario` with the candidate's laws, as a course.
fn course_with(cand: &Candidate, scenario: &Scenario) -> Course {
    let mut s = scenario.clone();
    cand.apply(&mut s).expect("candidates have four valid laws");
    Course::new(s)
}

/// One run of a candidate: the course's index, the human-like driver's index (`None`: the
/// on/off worst case) and the seed index.
pub type Job = (usize, Option<usize>, u32);

/// A candidate's runs in their fixed order: per course, `seeds` on/off runs, then
/// `human_seeds` per driver.
pub fn jobs(courses: usize, drivers: usize, seeds: u32, human_seeds: u32) -> Vec<Job> {
    let mut v = Vec::new();
    for c in 0..courses {
        for s in 0..seeds {
            v.push((c, None, s));
        }
        for d in 0..drivers {
            for s in 0..human_seeds {
                v.push((c, Some(d), s));
            }
        }
    }
    v
}

/// What the objective needs of one run (never the track).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Whether the run reached the goal.
    pub reached_goal: bool,
    /// Whether it collided.
    pub collided: bool,
    /// Time of reaching the goal, s.
    pub time_to_goal_s: Option<f64>,
    /// Mean |steering correction| over control steps, rad.
    #[serde(with = "any_f64")]
    pub mean_abs_correction_rad: f64,
    /// Mean braking force over control steps, N.
    #[serde(with = "any_f64")]
    pub mean_brake_n: f64,
}

impl RunSummary {
    /// The summary of a trial.
    pub fn of(d: &Drive) -> RunSummary {
        RunSummary {
            reached_goal: d.reached_goal,
            collided: d.collided,
            time_to_goal_s: d.time_to_goal_s,
            mean_abs_correction_rad: d.mean_abs_correction_rad,
            mean_brake_n: d.mean_brake_n,
        }
    }
}

/// An `f64` in JSON that survives being non-finite: a number if finite, else `"NaN"`,
/// `"inf"` or `"-inf"` (JSON has no such numbers; a run the simulator could not finish may
/// have such a mean, and a merge must score it as the unsharded run does).
mod any_f64 {
    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            v if v.is_finite() => s.serialize_f64(v),
            v if v.is_nan() => s.serialize_str("NaN"),
            v if v > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        struct AnyF64;
        impl Visitor<'_> for AnyF64 {
            type Value = f64;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number, \"NaN\", \"inf\" or \"-inf\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
                Ok(v)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
                match v {
                    "NaN" => Ok(f64::NAN),
                    "inf" => Ok(f64::INFINITY),
                    "-inf" => Ok(f64::NEG_INFINITY),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(AnyF64)
    }
}

/// Runs job `(_, d, s)` on `course` (the candidate's laws on the job's course).
///
/// # Errors
/// The simulator could not compute the run (a result not computed is not scored).
fn run_job(
    course: &Course,
    drivers: &[Driver],
    (_, d, s): Job,
    master_seed: u64,
) -> Result<RunSummary, String> {
    let drive = match d {
        None => {
            let seed = trial_seed(master_seed, &course.name, "on-off", s, 0);
            protocol::on_off_trial(course, veer_assist::OnOff::default().force_on_n, seed)
        }
        Some(d) => {
            let driver = &drivers[d];
            let seed = trial_seed(master_seed, &course.name, &driver.name, s, 0);
            protocol::human_assisted_trial(course, driver, seed)
        }
    };
    match &drive.failure {
        Some(f) => Err(format!(
            "course {}, {} seed {s}: the simulator could not compute the run: {f}",
            course.name,
            d.map_or("on-off", |d| drivers[d].name.as_str())
        )),
        None => Ok(RunSummary::of(&drive)),
    }
}

/// Scores runs: `runs` with the course index of each and whether a human drove.
fn score(runs: &[(usize, bool, RunSummary)], manual_ref: &[f64]) -> Score {
    let failed = |human: bool| {
        runs.iter()
            .filter(|(_, h, r)| *h == human && !r.reached_goal)
            .count() as u32
    };
    let collisions = runs.iter().filter(|(_, _, r)| r.collided).count() as u32;
    let timeouts = runs
        .iter()
        .filter(|(_, _, r)| !r.collided && !r.reached_goal)
        .count() as u32;
    let reached: Vec<(usize, f64)> = runs
        .iter()
        .filter_map(|(c, _, r)| r.time_to_goal_s.map(|t| (*c, t)))
        .collect();
    let lost: Vec<f64> = reached
        .iter()
        .map(|&(c, t)| (t - manual_ref[c]).max(0.0))
        .collect();
    let times: Vec<f64> = reached.iter().map(|&(_, t)| t).collect();
    let effort: Vec<f64> = runs
        .iter()
        .map(|(_, _, r)| r.mean_abs_correction_rad + r.mean_brake_n)
        .collect();
    let or_inf = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    Score {
        on_off_failures: failed(false),
        human_failures: failed(true),
        failures: collisions + timeouts,
        collisions,
        timeouts,
        runs: runs.len() as u32,
        time_lost_s: or_inf(mean(&lost)),
        mean_time_s: or_inf(mean(&times)),
        intervention: or_inf(mean(&effort)),
    }
}

/// Scores a candidate: on/off runs with `seeds` per course, and human-like operators with
/// the assist on, `human_seeds` per course and operator.
///
/// # Errors
/// A run the simulator could not compute (the first in job order).
pub fn evaluate(
    cand: &Candidate,
    scenarios: &[Scenario],
    drivers: &[Driver],
    seeds: u32,
    human_seeds: u32,
    master_seed: u64,
    manual_ref: &[f64],
) -> Result<Score, String> {
    let courses: Vec<Course> = scenarios.iter().map(|s| course_with(cand, s)).collect();
    let runs: Vec<Result<(usize, bool, RunSummary), String>> =
        jobs(courses.len(), drivers.len(), seeds, human_seeds)
            .par_iter()
            .map(|&j| {
                let r = run_job(&courses[j.0], drivers, j, master_seed)?;
                Ok((j.0, j.1.is_some(), r))
            })
            .collect();
    let runs = runs.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(score(&runs, manual_ref))
}

/// The manual reference series in their fixed order: per course, per driver, `seeds` seed
/// indices (course, driver, seed index).
fn reference_jobs(courses: usize, drivers: usize, seeds: u32) -> Vec<(usize, usize, u32)> {
    (0..courses)
        .flat_map(|c| (0..drivers).flat_map(move |d| (0..seeds).map(move |s| (c, d, s))))
        .collect()
}

/// The time of the manual protocol's last trial, s, if it reached the goal.
fn reference_time(
    course: &Course,
    driver: &Driver,
    seed_index: u32,
    max_trials: u32,
    master_seed: u64,
) -> Option<f64> {
    protocol::manual_series(course, driver, seed_index, max_trials, master_seed).time_to_goal_s()
}

/// The mean reference time per course of `courses`, s, from `(course index, time)` in the
/// order of [`reference_jobs`] (series that never reached the goal left out).
fn reference_means(courses: usize, times: &[(usize, Option<f64>)]) -> Vec<f64> {
    (0..courses)
        .map(|c| {
            let t: Vec<f64> = times
                .iter()
                .filter(|(k, _)| *k == c)
                .filter_map(|(_, t)| *t)
                .collect();
            mean(&t)
        })
        .collect()
}

/// Mean time of the manual protocol's last trial per course, s, over `drivers` and
/// `seeds` seed indices (the "t_manual" of the objective).
pub fn manual_reference(
    scenarios: &[Scenario],
    drivers: &[Driver],
    seeds: u32,
    master_seed: u64,
    max_trials: u32,
) -> Vec<f64> {
    let courses: Vec<Course> = scenarios.iter().cloned().map(Course::new).collect();
    let times: Vec<(usize, Option<f64>)> = reference_jobs(courses.len(), drivers.len(), seeds)
        .par_iter()
        .map(|&(c, d, s)| {
            let t = reference_time(&courses[c], &drivers[d], s, max_trials, master_seed);
            (c, t)
        })
        .collect();
    reference_means(courses.len(), &times)
}

fn sort(v: &mut [Scored]) {
    v.sort_by(|a, b| a.score.cmp_key(&b.score));
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn sampled_strength_is_the_drawn_value() {
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        for _ in 0..50 {
            let c = Candidate::sample(&mut rng);
            let g = c.steer_at_reference_rad();
            assert!((0.02 - 1e-9..=1.0 + 1e-9).contains(&g), "{c:?} {g}");
        }
    }

    #[test]
    fn objective_is_lexicographic() {
        let s = |failures, time_lost_s, intervention| Score {
            failures,
            on_off_failures: 0,
            human_failures: failures,
            collisions: failures,
            timeouts: 0,
            runs: 10,
            time_lost_s,
            mean_time_s: 10.0,
            intervention,
        };
        assert_eq!(s(0, 5.0, 9.0).cmp_key(&s(1, 0.0, 0.0)), Ordering::Less);
        assert_eq!(s(0, 0.5, 9.0).cmp_key(&s(0, 1.0, 0.0)), Ordering::Less);
        // within the same 0.1 s step, less intervention wins
        assert_eq!(s(0, 0.51, 0.1).cmp_key(&s(0, 0.52, 0.2)), Ordering::Less);
    }
}
