//! The experiment as units of work, so that it can run whole or split across machines.
//!
//! A unit is one cell of the main plan (course, operator, seed index), one on/off trial of a
//! comparison preset, or one cell of a plan run beside (`beside` presets), in one fixed
//! order. Shard `i` of `n` runs the units whose index is `i` modulo `n`: the same work on
//! any machine, whatever its thread count. Each shard's results go to a JSON file with a
//! fingerprint of the configuration and the courses; [`assemble`] takes every unit's result,
//! from one run or from merged shards, and computes the same [`Experiment`]: the same bytes
//! in every file written from it.

use crate::config::ExperimentConfig;
use crate::protocol::{self, Cell, Course, Drive, Plan, jobs, trial_seed};
use crate::report::{self, Beside, Comparison, Experiment};
use crate::shard::{self, WireDrive};
use indicatif::ParallelProgressIterator as _;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// Everything the experiment of a configuration runs.
#[derive(Clone, Debug)]
pub struct Work {
    /// The configuration (with any `--seeds` applied).
    pub cfg: ExperimentConfig,
    /// The main plan.
    pub plan: Plan,
    /// Per comparison: preset, steering and braking scales, the courses with it.
    pub comparisons: Vec<(String, f64, f64, Vec<Course>)>,
    /// Per `beside` preset: its name and plan.
    pub beside: Vec<(String, Plan)>,
    /// The scenario files' text hashed with the configuration: shards of other inputs
    /// refuse to merge.
    pub fingerprint: String,
}

/// Which unit: a main-plan job, a comparison's (preset, course, operator, seed), or a
/// beside plan's job.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Unit {
    Main((usize, usize, u32)),
    Compare(usize, usize, usize, u32),
    Beside(usize, (usize, usize, u32)),
}

/// One unit's result.
#[derive(Clone, Debug, PartialEq)]
pub enum Done {
    /// A cell.
    Cell(Box<Cell>),
    /// An on/off trial.
    Drive(Drive),
}

impl Work {
    /// The work of `cfg` on `scenarios` (its courses, loaded); `texts` are the courses'
    /// scenario texts for the fingerprint.
    ///
    /// # Errors
    /// As [`Plan::from_config`].
    pub fn new(
        cfg: &ExperimentConfig,
        scenarios: Vec<veer_sim::scenario::Scenario>,
        texts: &[String],
    ) -> Result<Work, String> {
        let scenarios = protocol::with_layout(scenarios, cfg.robot_layout);
        let plan = Plan::from_config(cfg, scenarios.clone())?;
        let mut comparisons = Vec::new();
        for p in &cfg.compare_presets {
            for (steer, brake) in [(1.0, 1.0), (1.0, 0.0)] {
                let courses = protocol::with_preset(scenarios.clone(), p, steer, brake)?;
                comparisons.push((p.clone(), steer, brake, courses));
            }
        }
        let mut beside = Vec::new();
        for name in &cfg.beside {
            let mut other = cfg.clone();
            other.preset = name.clone();
            beside.push((name.clone(), Plan::from_config(&other, scenarios.clone())?));
        }
        let cfg_text = toml::to_string(cfg).map_err(|e| e.to_string())?;
        let fingerprint = shard::fingerprint(
            std::iter::once(cfg_text.as_str()).chain(texts.iter().map(String::as_str)),
        );
        Ok(Work {
            cfg: cfg.clone(),
            plan,
            comparisons,
            beside,
            fingerprint,
        })
    }

    fn units(&self) -> Vec<Unit> {
        let mut v: Vec<Unit> = jobs(&self.plan).into_iter().map(Unit::Main).collect();
        for (i, (_, _, _, courses)) in self.comparisons.iter().enumerate() {
            for c in 0..courses.len() {
                for o in 0..self.cfg.operators.len() {
                    for s in 0..self.cfg.seeds {
                        v.push(Unit::Compare(i, c, o, s));
                    }
                }
            }
        }
        for (b, (_, plan)) in self.beside.iter().enumerate() {
            v.extend(jobs(plan).into_iter().map(|j| Unit::Beside(b, j)));
        }
        v
    }

    /// How many units the experiment has.
    pub fn len(&self) -> usize {
        self.units().len()
    }

    /// Whether it has none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn compute(&self, u: Unit) -> Done {
        match u {
            Unit::Main(j) => Done::Cell(Box::new(protocol::cell(&self.plan, j))),
            Unit::Compare(i, c, o, s) => {
                let course = &self.comparisons[i].3[c];
                let op = &self.cfg.operators[o];
                Done::Drive(protocol::on_off_trial(
                    course,
                    self.cfg.on_off_force_n,
                    trial_seed(self.cfg.master_seed, &course.name, op, s, 0),
                ))
            }
            Unit::Beside(b, j) => Done::Cell(Box::new(protocol::cell(&self.beside[b].1, j))),
        }
    }

    /// Runs the units of shard `i` of `n` (every unit with `None`) on rayon's pool; stops
    /// starting new units once `stop` is set. Returns `(unit index, result)` in unit order,
    /// and whether every unit of the shard ran. `progress` ticks per unit.
    pub fn run(
        &self,
        shard: Option<(u32, u32)>,
        progress: &indicatif::ProgressBar,
        stop: &AtomicBool,
    ) -> (Vec<(usize, Done)>, bool) {
        let units: Vec<(usize, Unit)> = self
            .units()
            .into_iter()
            .enumerate()
            .filter(|(k, _)| shard::mine(*k, shard))
            .collect();
        progress.set_length(units.len() as u64);
        let done: Vec<Option<(usize, Done)>> = units
            .par_iter()
            .progress_with(progress.clone())
            .map(|&(k, u)| (!stop.load(Ordering::Relaxed)).then(|| (k, self.compute(u))))
            .collect();
        let complete = done.iter().all(Option::is_some);
        (done.into_iter().flatten().collect(), complete)
    }

    /// The main plan's cells among `done` (for an interrupted run's `runs.csv`).
    pub fn main_cells(&self, done: &[(usize, Done)]) -> Vec<Cell> {
        let n = jobs(&self.plan).len();
        done.iter()
            .filter(|(k, _)| *k < n)
            .filter_map(|(_, d)| match d {
                Done::Cell(c) => Some((**c).clone()),
                Done::Drive(_) => None,
            })
            .collect()
    }
}

/// The experiment from every unit's result, in unit order.
///
/// # Errors
/// A unit missing or of the wrong kind, or a trial the simulator could not compute.
pub fn assemble(work: &Work, done: Vec<(usize, Done)>) -> Result<Experiment, String> {
    let units = work.units();
    if done.len() != units.len() || done.iter().enumerate().any(|(k, (i, _))| k != *i) {
        return Err(format!(
            "{} of {} units: every unit is needed, once, in order",
            done.len(),
            units.len()
        ));
    }
    let mut it = done.into_iter().map(|(_, d)| d);
    let mut take_cells = |n: usize| -> Result<Vec<Cell>, String> {
        (0..n)
            .map(|_| match it.next() {
                Some(Done::Cell(c)) => Ok(*c),
                _ => Err("a cell was expected".to_string()),
            })
            .collect()
    };
    let cells = take_cells(jobs(&work.plan).len())?;
    report::check_computed(&work.plan, &cells)?;
    let per = work.cfg.operators.len() * work.cfg.seeds as usize;
    let mut comparisons = Vec::new();
    let mut compare_drives = Vec::new();
    for (preset, steer, brake, courses) in &work.comparisons {
        let mut drives = Vec::new();
        for _ in 0..courses.len() * per {
            match it.next() {
                Some(Done::Drive(d)) => drives.push(d),
                _ => return Err("an on/off trial was expected".into()),
            }
        }
        compare_drives.push((preset.clone(), *steer, *brake, courses, drives));
    }
    let mut beside_cells = Vec::new();
    for (_, plan) in &work.beside {
        let n = jobs(plan).len();
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            match it.next() {
                Some(Done::Cell(c)) => v.push(*c),
                _ => return Err("a cell was expected".into()),
            }
        }
        beside_cells.push(v);
    }
    for (preset, steer, brake, courses, drives) in compare_drives {
        protocol::first_failure(drives.iter().enumerate().map(|(k, d)| {
            (
                format!("preset {preset}, course {}", courses[k / per.max(1)].name),
                d,
            )
        }))?;
        comparisons.push(Comparison {
            preset,
            steer_scale: steer,
            brake_scale: brake,
            courses: courses
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    (
                        c.name.clone(),
                        report::assisted_agg(drives[k * per..(k + 1) * per].iter()),
                    )
                })
                .collect(),
        });
    }
    let mut results = report::results(
        &work.plan,
        &work.cfg.preset,
        &cells,
        comparisons,
        (work.cfg.bootstrap_resamples, work.cfg.bootstrap_seed),
    );
    for ((name, plan), c) in work.beside.iter().zip(&beside_cells) {
        report::check_computed(plan, c)?;
        results.beside.push(Beside::of(name, plan, c));
    }
    Ok(Experiment {
        plan: work.plan.clone(),
        cells,
        results,
    })
}

#[derive(Serialize, Deserialize)]
struct WireCell {
    course: usize,
    driver: usize,
    seed_index: u32,
    manual: Vec<WireDrive>,
    assisted: WireDrive,
    human_assisted: Option<WireDrive>,
}

#[derive(Serialize, Deserialize)]
#[allow(clippy::large_enum_variant)] // read and written once per unit, never stored
enum WireDone {
    Cell(Box<WireCell>),
    Drive(WireDrive),
}

/// Shard `i` of `n`'s results as JSON.
///
/// # Errors
/// Serialisation, which does not fail for these types.
pub fn shard_json(
    work: &Work,
    shard: (u32, u32),
    done: &[(usize, Done)],
) -> Result<String, String> {
    let done = done
        .iter()
        .map(|(k, d)| {
            let w = match d {
                Done::Drive(d) => WireDone::Drive(WireDrive::of(d)),
                Done::Cell(c) => WireDone::Cell(Box::new(WireCell {
                    course: c.course,
                    driver: c.driver,
                    seed_index: c.seed_index,
                    manual: c.manual.trials.iter().map(WireDrive::of).collect(),
                    assisted: WireDrive::of(&c.assisted),
                    human_assisted: c.human_assisted.as_ref().map(WireDrive::of),
                })),
            };
            (*k, w)
        })
        .collect();
    shard::write("experiment", &work.fingerprint, shard, work.len(), done)
}

/// Every unit's result from shard files `(label, text)`, checked: the same inputs, the same
/// number of shards, each shard once, every unit once.
///
/// # Errors
/// A file that is not a shard of this experiment, a shard missing or given twice.
pub fn merge(work: &Work, files: &[(String, String)]) -> Result<Vec<(usize, Done)>, String> {
    let all: Vec<WireDone> = shard::read("experiment", &work.fingerprint, work.len(), files)?;
    Ok(all
        .into_iter()
        .enumerate()
        .map(|(k, w)| {
            let d = match w {
                WireDone::Drive(d) => Done::Drive(d.into_drive()),
                WireDone::Cell(c) => Done::Cell(Box::new(Cell {
                    course: c.course,
                    driver: c.driver,
                    seed_index: c.seed_index,
                    manual: protocol::ManualSeries {
                        trials: c.manual.into_iter().map(WireDrive::into_drive).collect(),
                    },
                    assisted: c.assisted.into_drive(),
                    human_assisted: c.human_assisted.map(WireDrive::into_drive),
                })),
            };
            (k, d)
        })
        .collect())
}
