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
//! the seeds it was tuned on.
//!
//! Objective, lexicographic: failures (collisions plus runs that do not reach the goal in
//! the scenario's time), then time lost (the mean of `max(0, t_assisted - t_manual)` over
//! runs, t_manual the course's manual reference; compared in 0.1 s steps so that the
//! third key can decide between near-equal times), then intervention (the mean over runs
//! of mean `|steering correction|` in rad plus mean braking force in N).

use crate::protocol::{self, Course, Driver, trial_seed};
use crate::statistics::mean;
use indicatif::ProgressBar;
use rand::{RngExt, SeedableRng};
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

fn courses_with(cand: &Candidate, scenarios: &[Scenario]) -> Vec<Course> {
    scenarios
        .iter()
        .map(|s| {
            let mut s = s.clone();
            cand.apply(&mut s).expect("candidates have four valid laws");
            Course::new(s)
        })
        .collect()
}

/// Scores runs: `drives` with the course index of each and whether a human drove.
fn score(drives: &[(usize, bool, protocol::Drive)], manual_ref: &[f64]) -> Score {
    let failed = |human: bool| {
        drives
            .iter()
            .filter(|(_, h, d)| *h == human && !d.reached_goal)
            .count() as u32
    };
    let drives: Vec<(usize, protocol::Drive)> =
        drives.iter().map(|(c, _, d)| (*c, d.clone())).collect();
    let collisions = drives.iter().filter(|(_, d)| d.collided).count() as u32;
    let timeouts = drives
        .iter()
        .filter(|(_, d)| !d.collided && !d.reached_goal)
        .count() as u32;
    let reached: Vec<(usize, f64)> = drives
        .iter()
        .filter_map(|(c, d)| d.time_to_goal_s.map(|t| (*c, t)))
        .collect();
    let lost: Vec<f64> = reached
        .iter()
        .map(|&(c, t)| (t - manual_ref[c]).max(0.0))
        .collect();
    let times: Vec<f64> = reached.iter().map(|&(_, t)| t).collect();
    let effort: Vec<f64> = drives
        .iter()
        .map(|(_, d)| d.mean_abs_correction_rad + d.mean_brake_n)
        .collect();
    let or_inf = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    Score {
        on_off_failures: failed(false),
        human_failures: failed(true),
        failures: collisions + timeouts,
        collisions,
        timeouts,
        runs: drives.len() as u32,
        time_lost_s: or_inf(mean(&lost)),
        mean_time_s: or_inf(mean(&times)),
        intervention: or_inf(mean(&effort)),
    }
}

/// Scores a candidate: on/off runs with `seeds` per course, and human-like operators with
/// the assist on, `human_seeds` per course and operator.
pub fn evaluate(
    cand: &Candidate,
    scenarios: &[Scenario],
    drivers: &[Driver],
    seeds: u32,
    human_seeds: u32,
    master_seed: u64,
    manual_ref: &[f64],
) -> Score {
    let courses = courses_with(cand, scenarios);
    let mut jobs: Vec<(usize, Option<usize>, u32)> = Vec::new();
    for c in 0..courses.len() {
        for s in 0..seeds {
            jobs.push((c, None, s));
        }
        for d in 0..drivers.len() {
            for s in 0..human_seeds {
                jobs.push((c, Some(d), s));
            }
        }
    }
    let drives: Vec<(usize, bool, protocol::Drive)> = jobs
        .par_iter()
        .map(|&(c, d, s)| {
            let course = &courses[c];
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
            (c, d.is_some(), drive)
        })
        .collect();
    score(&drives, manual_ref)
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
    courses
        .iter()
        .map(|course| {
            let jobs: Vec<(usize, u32)> = (0..drivers.len())
                .flat_map(|d| (0..seeds).map(move |s| (d, s)))
                .collect();
            let times: Vec<f64> = jobs
                .par_iter()
                .filter_map(|&(d, s)| {
                    protocol::manual_series(course, &drivers[d], s, max_trials, master_seed)
                        .time_to_goal_s()
                })
                .collect();
            mean(&times)
        })
        .collect()
}

fn sort(v: &mut [Scored]) {
    v.sort_by(|a, b| a.score.cmp_key(&b.score));
}

/// Runs the search. `progress` ticks once per candidate evaluation.
///
/// # Errors
/// A course the paper's law cannot drive (its robot has sensors beyond the four sides).
pub fn search(
    cfg: &TuneConfig,
    scenarios: &[Scenario],
    drivers: &[Driver],
    progress: &ProgressBar,
) -> Result<TuneResult, String> {
    // The paper's law has laws for the four side sensors only: a course whose robot has
    // others cannot take a candidate.
    for s in scenarios {
        let mut probe = s.clone();
        Candidate::table1()
            .apply(&mut probe)
            .map_err(|e| format!("course {}: the paper's law cannot drive it: {e}", s.name))?;
    }
    let manual_ref = manual_reference(scenarios, drivers, cfg.reference_seeds, cfg.master_seed, 10);
    let mut rng = Pcg64Mcg::seed_from_u64(cfg.search_seed);
    let candidates: Vec<Candidate> = (0..cfg.budget)
        .map(|_| Candidate::sample(&mut rng))
        .collect();
    progress.set_length((cfg.budget + 1 + cfg.top) as u64);
    let stage1_score = |c: &Candidate| {
        let s = evaluate(
            c,
            scenarios,
            drivers,
            cfg.seeds,
            cfg.stage1_human_seeds,
            cfg.master_seed,
            &manual_ref,
        );
        progress.inc(1);
        s
    };
    let table1 = Scored {
        candidate: Candidate::table1(),
        score: stage1_score(&Candidate::table1()),
    };
    // Candidates one after another; each evaluation is parallel inside, so the order of
    // evaluation (and of the progress bar) does not affect any result.
    let mut stage1: Vec<Scored> = candidates
        .iter()
        .map(|c| Scored {
            candidate: *c,
            score: stage1_score(c),
        })
        .collect();
    sort(&mut stage1);
    let mut stage2: Vec<Scored> = stage1
        .iter()
        .take(cfg.top as usize)
        .map(|s| {
            let score = evaluate(
                &s.candidate,
                scenarios,
                drivers,
                cfg.final_seeds,
                cfg.human_seeds,
                cfg.master_seed ^ 0x2,
                &manual_ref,
            );
            progress.inc(1);
            Scored {
                candidate: s.candidate,
                score,
            }
        })
        .collect();
    sort(&mut stage2);
    let winner = stage2.first().copied().unwrap_or(table1);
    Ok(TuneResult {
        schema: "veer-tune/1".into(),
        config: cfg.clone(),
        manual_reference_s: manual_ref,
        table1,
        stage1,
        stage2,
        winner,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
