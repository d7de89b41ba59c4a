//! The search behind `paper-fig4-tuned` (`veer tune --scales`): a named preset's steering
//! and braking gains scaled by `steer_scale` and `brake_scale` (every sensor's steering law
//! times the one, braking law times the other), on a grid, scored on a set of courses by
//! the objective `veer tune` calibrates every other preset with ([`Score::cmp_key`]), over
//! every assisted run, the on/off worst case's and the human-like operators' together:
//! failures (collisions plus runs short of the goal), then time lost against the manual
//! reference (the mean of `max(0, t - t_manual)`, in 0.1 s steps), then intervention (mean
//! |correction| in rad plus mean braking in N).

//! Procedure, all seeded: the manual reference per course (as [`super::manual_reference`]);
//! stage 1: every grid point with `seeds` on/off runs per course and `human_seeds` runs per
//! course and human-like operator with the assist on; stage 2: the best `top` again with
//! `final_seeds` and `final_human_seeds`; the best of stage 2 wins. Tuning seeds come from
//! their own master seed, not the experiment's. Runs go in parallel and are scored in a fixed
//! order: the result does not depend on the number of threads.
//!
//! The default courses are the Fig. 4 family's tuning set
//! (`scenarios/fig4-family/fig4-1-*.toml`, family seed [`veer_sim::map::fig4::TUNING_SEED`]):
//! the experiment's evaluation set (seed 4, `course-fig4` and its mirror) stays unseen.

use super::{Job, RunSummary, Score, jobs, manual_reference, run_job, score};
use crate::protocol::Driver;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use veer_sim::scenario::Scenario;

/// Settings of a scale search. Defaults are `veer tune --scales`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScaleConfig {
    /// The preset whose gains are scaled. Default `veer-calibrated` (the paper's law,
    /// eq. 28-29 with the continuous root, as `veer tune` found it).
    pub preset: String,
    /// Steering scales of the grid.
    pub steer_scales: Vec<f64>,
    /// Braking scales of the grid.
    pub brake_scales: Vec<f64>,
    /// On/off runs per course in stage 1. Default 4.
    pub seeds: u32,
    /// Runs per course and human-like operator with the assist on in stage 1. Default 1.
    pub human_seeds: u32,
    /// Grid points carried into stage 2. Default 8.
    pub top: u32,
    /// On/off runs per course in stage 2. Default 40: the experiment runs hundreds per
    /// course, and an on/off collision rate of a few in a thousand shows only there.
    pub final_seeds: u32,
    /// Runs per course and human-like operator in stage 2. Default 12, as `veer tune`'s
    /// stage 2: with 4, the human-like operators' collisions (a few in 192 runs at most
    /// points) are noise.
    pub final_human_seeds: u32,
    /// Seeds per course and operator of the manual reference. Default 3.
    pub reference_seeds: u32,
    /// Master seed of the tuning runs (not the experiment's 2015). Default 4343.
    pub master_seed: u64,
    /// Courses (names or paths, relative to the working directory). Default: the Fig. 4
    /// family's tuning set.
    pub courses: Vec<String>,
}

/// The default grid's steering scales, in steps of about 1.4 (up to 5.6: with 2.0, then 4.0
/// at the top the winner sat on the edge).
pub const STEER_SCALES: [f64; 9] = [0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0, 5.6, 8.0];
/// The default grid's braking scales: from `veer-calibrated`'s braking down to a tenth.
pub const BRAKE_SCALES: [f64; 7] = [0.1, 0.15, 0.2, 0.3, 0.45, 0.7, 1.0];

/// The Fig. 4 family's tuning set, as paths from the repository's root.
pub fn tuning_courses() -> Vec<String> {
    (1..=veer_sim::map::fig4::TUNING_MEMBERS)
        .map(|k| {
            format!(
                "scenarios/fig4-family/fig4-{}-{k:02}.toml",
                veer_sim::map::fig4::TUNING_SEED
            )
        })
        .collect()
}

impl Default for ScaleConfig {
    fn default() -> Self {
        ScaleConfig {
            preset: "veer-calibrated".into(),
            steer_scales: STEER_SCALES.to_vec(),
            brake_scales: BRAKE_SCALES.to_vec(),
            seeds: 4,
            human_seeds: 1,
            top: 8,
            final_seeds: 40,
            final_human_seeds: 12,
            reference_seeds: 3,
            master_seed: 4343,
            courses: tuning_courses(),
        }
    }
}

impl ScaleConfig {
    /// Checks the values.
    ///
    /// # Errors
    /// The first bad field, as text.
    pub fn validate(&self) -> Result<(), String> {
        if veer_presets::by_name(&self.preset).is_none() {
            return Err(format!(
                "unknown preset `{}`; known: {}",
                veer_input::excerpt(&self.preset),
                veer_presets::NAMES.join(", ")
            ));
        }
        for v in self.steer_scales.iter().chain(&self.brake_scales) {
            if !(v.is_finite() && *v >= 0.0 && *v <= 100.0) {
                return Err("scales must be finite, 0 to 100".into());
            }
        }
        if self.steer_scales.is_empty() || self.brake_scales.is_empty() {
            return Err("the grid needs at least one steering and one braking scale".into());
        }
        if self.seeds == 0 || self.final_seeds == 0 || self.top == 0 || self.courses.is_empty() {
            return Err("seeds, final seeds, top and courses must be at least 1".into());
        }
        Ok(())
    }
}

/// One grid point with its scores: the on/off worst case's runs and the human-like
/// operators' runs, each scored as `veer tune` scores a candidate's runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScaledScore {
    /// Steering scale.
    pub steer_scale: f64,
    /// Braking scale.
    pub brake_scale: f64,
    /// The on/off worst case's runs.
    pub on_off: Score,
    /// The human-like operators' runs with the assist on.
    pub human: Score,
    /// Every run of the point, both kinds together: what the objective compares.
    pub all: Score,
}

/// The objective's order, lower first: `veer tune`'s ([`Score::cmp_key`]) over every
/// run of the point (module docs).
pub fn cmp_objective(a: &ScaledScore, b: &ScaledScore) -> Ordering {
    a.all.cmp_key(&b.all)
}

/// The outcome of a scale search (`experiments/fig4-tune-result.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScaleResult {
    /// Format tag.
    pub schema: String,
    /// The objective, in words.
    pub objective: String,
    /// The settings used.
    pub config: ScaleConfig,
    /// Manual reference time per course, s (course order of the config).
    pub manual_reference_s: Vec<f64>,
    /// Stage 1, best first (every grid point).
    pub stage1: Vec<ScaledScore>,
    /// Stage 2, best first.
    pub stage2: Vec<ScaledScore>,
    /// The best of stage 2.
    pub winner: ScaledScore,
}

/// The objective, as the result file states it.
pub const OBJECTIVE: &str = "veer tune's, over every assisted run (on/off worst case and \
     human-like operators together): failures (collisions plus runs short of the goal), then \
     time lost against the manual reference (mean of max(0, t - t_manual), 0.1 s steps), then \
     intervention (mean |correction| rad + mean brake N)";

/// Scores `preset` scaled by `(steer, brake)` on `scenarios`.
///
/// # Errors
/// The preset does not fit a course, or a run the simulator could not compute.
#[allow(clippy::too_many_arguments)]
fn evaluate(
    preset: &str,
    (steer, brake): (f64, f64),
    scenarios: &[Scenario],
    drivers: &[Driver],
    seeds: u32,
    human_seeds: u32,
    master_seed: u64,
    manual_ref: &[f64],
) -> Result<(Score, Score, Score), String> {
    let courses = crate::protocol::with_preset(scenarios.to_vec(), preset, steer, brake)?;
    let all: Vec<Job> = jobs(courses.len(), drivers.len(), seeds, human_seeds);
    let runs: Vec<Result<(usize, bool, RunSummary), String>> = all
        .par_iter()
        .map(|&j| {
            let r = run_job(&courses[j.0], drivers, j, master_seed)?;
            Ok((j.0, j.1.is_some(), r))
        })
        .collect();
    let runs = runs.into_iter().collect::<Result<Vec<_>, _>>()?;
    let all = score(&runs, manual_ref);
    let (human, on_off): (Vec<_>, Vec<_>) = runs.into_iter().partition(|r| r.1);
    Ok((score(&on_off, manual_ref), score(&human, manual_ref), all))
}

/// Runs the search of `cfg` on `scenarios` (its courses, loaded) with `drivers`.
///
/// # Errors
/// A bad configuration, or as [`evaluate`].
pub fn search(
    cfg: &ScaleConfig,
    scenarios: &[Scenario],
    drivers: &[Driver],
    tick: &(dyn Fn() + Sync),
) -> Result<ScaleResult, String> {
    cfg.validate()?;
    let manual = manual_reference(
        scenarios,
        drivers,
        cfg.reference_seeds,
        cfg.master_seed,
        super::REFERENCE_MAX_TRIALS,
    );
    let grid: Vec<(f64, f64)> = cfg
        .steer_scales
        .iter()
        .flat_map(|&s| cfg.brake_scales.iter().map(move |&b| (s, b)))
        .collect();
    let mut stage1 = Vec::new();
    for &(s, b) in &grid {
        let (on_off, human, all) = evaluate(
            &cfg.preset,
            (s, b),
            scenarios,
            drivers,
            cfg.seeds,
            cfg.human_seeds,
            cfg.master_seed,
            &manual,
        )?;
        tick();
        stage1.push(ScaledScore {
            steer_scale: s,
            brake_scale: b,
            on_off,
            human,
            all,
        });
    }
    sort(&mut stage1);
    let mut stage2 = Vec::new();
    for p in stage1.iter().take(cfg.top as usize) {
        let (on_off, human, all) = evaluate(
            &cfg.preset,
            (p.steer_scale, p.brake_scale),
            scenarios,
            drivers,
            cfg.final_seeds,
            cfg.final_human_seeds,
            // Stage 2's seeds are not stage 1's.
            cfg.master_seed.wrapping_add(1),
            &manual,
        )?;
        tick();
        stage2.push(ScaledScore {
            on_off,
            human,
            all,
            ..*p
        });
    }
    sort(&mut stage2);
    Ok(ScaleResult {
        schema: "veer-tune-scales/1".into(),
        objective: OBJECTIVE.into(),
        config: cfg.clone(),
        manual_reference_s: manual,
        winner: stage2[0],
        stage1,
        stage2,
    })
}

/// Best first by the objective; a tie keeps grid order (a stable sort).
fn sort(v: &mut [ScaledScore]) {
    v.sort_by(cmp_objective);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_grid_holds_the_presets_own_gains_and_the_tuning_set_only() {
        let c = ScaleConfig::default();
        c.validate().unwrap();
        assert!(c.steer_scales.contains(&1.0) && c.brake_scales.contains(&1.0));
        assert_eq!(
            c.courses.len(),
            veer_sim::map::fig4::TUNING_MEMBERS as usize
        );
        assert!(c.courses.iter().all(|p| p.contains("fig4-1-")));
        let bad = ScaleConfig {
            brake_scales: vec![f64::NAN],
            ..ScaleConfig::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn failures_of_either_kind_decide_before_time_as_in_veer_tune() {
        let sc = |failures, time_lost_s| Score {
            failures,
            collisions: failures,
            timeouts: 0,
            on_off_failures: 0,
            human_failures: 0,
            runs: 10,
            time_lost_s,
            mean_time_s: 10.0,
            intervention: 0.1,
        };
        let p = |all| ScaledScore {
            steer_scale: 1.0,
            brake_scale: 1.0,
            on_off: sc(0, 0.0),
            human: sc(0, 0.0),
            all,
        };
        // One failure outweighs any time lost.
        assert_eq!(
            cmp_objective(&p(sc(0, 5.0)), &p(sc(1, 0.0))),
            Ordering::Less
        );
        // Within the same 0.1 s step of time lost, intervention decides.
        let mut less = sc(0, 0.04);
        less.intervention = 0.05;
        assert_eq!(cmp_objective(&p(less), &p(sc(0, 0.0))), Ordering::Less);
        assert_eq!(
            cmp_objective(&p(sc(0, 0.3)), &p(sc(0, 0.0))),
            Ordering::Greater
        );
    }
}
