//! The experiment as units of work, so that it can run whole or split across machines.
//!
//! A unit is one cell of the main plan (course, operator, seed index), one on/off trial of a
//! comparison preset, or one cell of a plan run beside (`beside` presets), in one fixed
//! order. Shard `i` of `n` runs the units whose index is `i` modulo `n`: the same work on
//! any machine, whatever its thread count. Each shard's results go to a JSON file with a
//! fingerprint of the configuration and the courses; [`assemble`] takes every unit's result,
//! from one run or from merged shards, and computes the same [`Experiment`]: the same bytes
//! in every file written from it. [`run_experiment`] runs every unit here and assembles.

use crate::config::ExperimentConfig;
use crate::protocol::{self, Cell, Course, Drive, Plan, jobs, trial_seed};
use crate::report::{self, Beside, Comparison, Experiment};
use crate::shard::{self, Bad, Expect, WireDrive};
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
    /// Per frontier grid point: the courses with the frontier's preset so scaled.
    pub frontier: Vec<Vec<Course>>,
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
    Frontier(crate::frontier::Job),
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
        let mut frontier = Vec::new();
        if let Some(f) = &cfg.frontier {
            for (steer, brake) in f.points() {
                frontier.push(protocol::with_preset(
                    scenarios.clone(),
                    &f.preset,
                    steer,
                    brake,
                )?);
            }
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
            frontier,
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
        if let Some(f) = &self.cfg.frontier {
            v.extend(
                crate::frontier::jobs(
                    self.frontier.len(),
                    self.plan.courses.len(),
                    self.plan.drivers.len(),
                    f.seeds,
                )
                .into_iter()
                .map(Unit::Frontier),
            );
        }
        v
    }

    /// The course, seed and operator of frontier run `(p, c, d, s, human)`.
    fn frontier_run(&self, (p, c, d, s, human): crate::frontier::Job) -> (&Course, u64, bool) {
        let course = &self.frontier[p][c];
        let driver = &self.plan.drivers[d];
        let seed = trial_seed(self.cfg.master_seed, &course.name, &driver.name, s, 0);
        (course, seed, human)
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
            Unit::Frontier(j) => {
                let (course, seed, human) = self.frontier_run(j);
                Done::Drive(if human {
                    protocol::human_assisted_trial(course, &self.plan.drivers[j.2], seed)
                } else {
                    protocol::on_off_trial(course, self.cfg.on_off_force_n, seed)
                })
            }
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
    let mut frontier_drives = Vec::new();
    for d in it.by_ref() {
        match d {
            Done::Drive(d) => frontier_drives.push(d),
            Done::Cell(_) => return Err("a frontier run was expected".into()),
        }
    }
    protocol::first_failure(frontier_drives.iter().map(|d| ("frontier".to_string(), d)))?;
    let mut results = report::results(
        &work.plan,
        &work.cfg.preset,
        &cells,
        comparisons,
        (work.cfg.bootstrap_resamples, work.cfg.bootstrap_seed),
    );
    // The verdict is on the paper's claims, so only for a plan that drives its course.
    if results.table2_course.is_some() {
        results.verdict = crate::verdict::claims(&results);
        results.beyond_the_paper = crate::verdict::beyond_the_paper(&results);
    }
    let bootstrap = (work.cfg.bootstrap_resamples, work.cfg.bootstrap_seed);
    if let Some(t) = &work.cfg.target {
        let main = crate::target::measure(t, &work.cfg.preset, &work.plan, &cells, bootstrap);
        results.target = Some(main);
    }
    for ((name, plan), c) in work.beside.iter().zip(&beside_cells) {
        report::check_computed(plan, c)?;
        let mut b = Beside::of(name, plan, c);
        b.target = work
            .cfg
            .target
            .as_ref()
            .map(|t| crate::target::measure(t, name, plan, c, bootstrap));
        results.beside.push(b);
    }
    if let Some(f) = &work.cfg.frontier {
        let mut fr = crate::frontier::measure(
            f,
            &work.plan.courses,
            work.plan.drivers.len(),
            work.plan.seeds,
            &cells,
            &frontier_drives,
            bootstrap,
        );
        fr.marks = frontier_marks(&work.cfg.preset, &cells, &results.beside);
        results.frontier = Some(fr);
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

/// Shard `i` of `n`'s results as JSON, carrying `inputs`: what `veer merge` needs to
/// build the same work again (the configuration and flags the shard ran; `Null`: none).
///
/// # Errors
/// Serialisation, which does not fail for these types.
pub fn shard_json(
    work: &Work,
    shard: (u32, u32),
    done: &[(usize, Done)],
    inputs: serde_json::Value,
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
    shard::write_with_inputs(
        "experiment",
        &work.fingerprint,
        shard,
        work.len(),
        done,
        inputs,
    )
}

/// Every unit's result from shard files `(label, text)`, checked: the same inputs, the same
/// number of shards, each shard once, every unit once, the results' digest, and each
/// result for what the unsharded run could produce (its unit's kind, course, operator and
/// seeds, a manual series as the protocol runs it, each trial as [`WireDrive::check`]).
///
/// # Errors
/// A file that is not a shard of this experiment or holds a result it could not have, a
/// shard missing or given twice: the file, the field (JSON path) and what is wrong.
pub fn merge(work: &Work, files: &[(String, String)]) -> Result<Vec<(usize, Done)>, String> {
    let units = work.units();
    let all: Vec<WireDone> = shard::read_checked(
        "experiment",
        &work.fingerprint,
        units.len(),
        files,
        |k, w| work.check(units[k], w),
    )?;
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

impl Work {
    /// Whether `w` is a result unit `u` could have.
    fn check(&self, u: Unit, w: &WireDone) -> Result<(), Bad> {
        match (u, w) {
            (Unit::Main(j), WireDone::Cell(c)) => {
                check_cell(&self.plan, j, c).map_err(|b| b.under(".Cell"))
            }
            (Unit::Beside(b, j), WireDone::Cell(c)) => {
                check_cell(&self.beside[b].1, j, c).map_err(|b| b.under(".Cell"))
            }
            (Unit::Compare(i, c, o, s), WireDone::Drive(d)) => {
                let course = &self.comparisons[i].3[c];
                let op = &self.cfg.operators[o];
                let seed = trial_seed(self.cfg.master_seed, &course.name, op, s, 0);
                d.check(&Expect::on(course.setup(true), seed))
                    .map_err(|b| b.under(".Drive"))
            }
            (Unit::Frontier(j), WireDone::Drive(d)) => {
                let (course, seed, _) = self.frontier_run(j);
                d.check(&Expect::on(course.setup(true), seed))
                    .map_err(|b| b.under(".Drive"))
            }
            (Unit::Compare(..) | Unit::Frontier(..), WireDone::Cell(_)) => Err(Bad::at(
                "",
                "a cell, where this unit is an on/off trial (`Drive`)",
            )),
            (_, WireDone::Drive(_)) => Err(Bad::at(
                "",
                "an on/off trial, where this unit is a cell (`Cell`)",
            )),
        }
    }
}

/// Whether `w` is cell `(c, d, s)` of `plan` as the protocol runs it.
fn check_cell(plan: &Plan, (c, d, s): (usize, usize, u32), w: &WireCell) -> Result<(), Bad> {
    for (field, found, want) in [
        ("course", w.course, c),
        ("driver", w.driver, d),
        ("seed_index", w.seed_index as usize, s as usize),
    ] {
        if found != want {
            return Err(Bad::at(
                format!(".{field}"),
                format!("not this unit's index ({want})"),
            ));
        }
    }
    let (course, driver) = (&plan.courses[c], &plan.drivers[d]);
    let seed = |trial| trial_seed(plan.master_seed, &course.name, &driver.name, s, trial);
    let n = w.manual.len();
    if n == 0 || n > plan.max_trials as usize {
        return Err(Bad::at(
            ".manual",
            format!("not 1 to {} trials (the plan's cap)", plan.max_trials),
        ));
    }
    for (t, trial) in w.manual.iter().enumerate() {
        let at = format!(".manual[{t}]");
        trial
            .check(&Expect::on(course.setup(false), seed(t as u32)))
            .map_err(|b| b.under(&at))?;
        let last = t + 1 == n;
        let collided = trial.drive_ref().collided;
        if (!last && !collided) || (last && collided && n < plan.max_trials as usize) {
            return Err(Bad::at(
                format!("{at}.collided"),
                "a series goes on after a collision and ends at the first run without one, \
                 or at the cap",
            ));
        }
    }
    w.assisted
        .check(&Expect::on(course.setup(true), seed(0)))
        .map_err(|b| b.under(".assisted"))?;
    match (&w.human_assisted, plan.human_assisted) {
        (Some(h), true) => h
            .check(&Expect::on(course.setup(true), seed(0)))
            .map_err(|b| b.under(".human_assisted")),
        (None, false) => Ok(()),
        _ => Err(Bad::at(
            ".human_assisted",
            "present if and only if the plan runs the human-like operators assisted",
        )),
    }
}

/// Runs the experiment of `cfg` on `scenarios` (the config's courses, loaded): the main
/// plan with the config's preset, then the worst case with each comparison preset as
/// printed and with its braking off. `progress` ticks once per cell of the main plan.
///
/// # Errors
/// As [`Plan::from_config`].
pub fn run_experiment(
    cfg: &ExperimentConfig,
    scenarios: Vec<veer_sim::scenario::Scenario>,
    progress: &indicatif::ProgressBar,
) -> Result<Experiment, String> {
    let never = AtomicBool::new(false);
    match run_experiment_until(cfg, scenarios, progress, &never)? {
        Outcome::Done(e) => Ok(*e),
        Outcome::Interrupted { .. } => unreachable!("nothing sets the flag"),
    }
}

/// How [`run_experiment_until`] ended.
#[derive(Debug)]
pub enum Outcome {
    /// Every cell ran, and the results are computed.
    Done(Box<Experiment>),
    /// `stop` was set: the cells that finished (in job order), and no results, since the
    /// statistics need every cell.
    Interrupted {
        /// The plan.
        plan: Plan,
        /// The finished cells.
        cells: Vec<Cell>,
    },
}

/// As [`run_experiment`], stopping early (no new cell starts) once `stop` is set.
///
/// # Errors
/// As [`run_experiment`].
pub fn run_experiment_until(
    cfg: &ExperimentConfig,
    scenarios: Vec<veer_sim::scenario::Scenario>,
    progress: &indicatif::ProgressBar,
    stop: &AtomicBool,
) -> Result<Outcome, String> {
    let work = Work::new(cfg, scenarios, &[])?;
    let (done, complete) = work.run(None, progress, stop);
    if !complete {
        let cells = work.main_cells(&done);
        report::check_computed(&work.plan, &cells)?;
        return Ok(Outcome::Interrupted {
            plan: work.plan,
            cells,
        });
    }
    Ok(Outcome::Done(Box::new(assemble(&work, done)?)))
}

/// The marks of the main preset (on `cells`) and of each `beside` preset whose law is the
/// paper's (shaped), each on the whole plan.
fn frontier_marks(
    preset: &str,
    cells: &[Cell],
    beside: &[report::Beside],
) -> Vec<crate::frontier::Mark> {
    let shaped = |n: &str| veer_presets::by_name(n).is_some_and(|p| p.settings.law.is_shaped());
    let n = cells.len().max(1) as f64;
    let pairs: Vec<(f64, f64)> = cells
        .iter()
        .filter_map(|c| Some((c.assisted.time_to_goal_s?, c.manual.time_to_goal_s()?)))
        .collect();
    let mut v = vec![crate::frontier::Mark {
        preset: preset.into(),
        time_ratio: crate::statistics::ratio_of_means(&pairs, 0, 0).map(|r| r.0),
        on_off_collision_share: cells.iter().filter(|c| c.assisted.collided).count() as f64 / n,
        human_collision_share: cells
            .iter()
            .filter(|c| c.human_assisted.as_ref().is_some_and(|d| d.collided))
            .count() as f64
            / n,
        tuned_on: crate::frontier::tuned_on(preset),
    }];
    for b in beside.iter().filter(|b| shaped(&b.preset)) {
        let n = b.runs.max(1) as f64;
        v.push(crate::frontier::Mark {
            preset: b.preset.clone(),
            time_ratio: b.time_ratio,
            on_off_collision_share: b.on_off_collisions as f64 / n,
            human_collision_share: b.assisted_collisions as f64 / n,
            tuned_on: crate::frontier::tuned_on(&b.preset),
        });
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DEFAULT_COURSES;
    use serde_json::{Value, json};

    /// One course, two operators, one seed, the Table 1 comparison, the human-like
    /// operators assisted and a frontier of two points: every kind of unit, in seconds.
    fn tiny() -> Work {
        let cfg = ExperimentConfig {
            seeds: 1,
            courses: vec![DEFAULT_COURSES[1].into()],
            operators: vec!["operator-1".into(), "operator-6".into()],
            human_assisted: true,
            bootstrap_resamples: 20,
            frontier: Some(crate::frontier::FrontierConfig {
                preset: "veer-calibrated".into(),
                steer_scales: vec![1.0],
                brake_scales: vec![0.2, 1.0],
                seeds: 1,
            }),
            ..ExperimentConfig::default()
        };
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let path = dir.join(format!("{}.toml", DEFAULT_COURSES[1]));
        let sc = veer_sim::scenario::Scenario::load(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        Work::new(&cfg, vec![sc], &[text]).unwrap()
    }

    fn shards(work: &Work, n: u32) -> Vec<(String, String)> {
        let never = AtomicBool::new(false);
        (0..n)
            .map(|i| {
                let pb = indicatif::ProgressBar::hidden();
                let (done, complete) = work.run(Some((i, n)), &pb, &never);
                assert!(complete);
                (
                    format!("s{i}.json"),
                    shard_json(work, (i, n), &done, serde_json::Value::Null).unwrap(),
                )
            })
            .collect()
    }

    /// `files` with shard 0 changed by `edit` (on its JSON) and its digest written again.
    fn crafted(files: &[(String, String)], edit: impl Fn(&mut Value)) -> Vec<(String, String)> {
        let mut v: Value = serde_json::from_str(&files[0].1).unwrap();
        edit(&mut v);
        let text = v.to_string();
        let text = shard::redigest::<WireDone>(&text).unwrap_or(text);
        let mut out = files.to_vec();
        out[0].1 = text;
        out
    }

    #[test]
    fn the_frontier_runs_the_main_plans_seeds_and_its_own_point_matches_it() {
        let work = tiny();
        let never = AtomicBool::new(false);
        let (done, _) = work.run(None, &indicatif::ProgressBar::hidden(), &never);
        let exp = assemble(&work, done).unwrap();
        let f = exp.results.frontier.as_ref().unwrap();
        assert_eq!(f.points.len(), 2);
        assert!(
            f.points
                .iter()
                .all(|p| p.on_off_runs == 2 && p.human_runs == 2)
        );
        // (1, 1) is the main preset itself: the same runs as the main plan's, so the same
        // collisions, goals and ratio.
        let same = &f.points[1];
        assert_eq!((same.steer_scale, same.brake_scale), (1.0, 1.0));
        let main_collided = exp.cells.iter().filter(|c| c.assisted.collided).count();
        assert_eq!(same.on_off_collisions, main_collided);
        let mark = &f.marks[0];
        assert_eq!(mark.preset, "veer-calibrated");
        assert_eq!(same.time_ratio, mark.time_ratio);
        // Less braking is faster.
        assert!(f.points[0].time_ratio.unwrap() < same.time_ratio.unwrap());
        assert!(crate::frontier::csv(f).lines().count() == 3);
    }

    #[test]
    fn shards_merge_into_every_unit_and_an_edit_is_refused() {
        let work = tiny();
        let files = shards(&work, 2);
        let never = AtomicBool::new(false);
        let (whole, _) = work.run(None, &indicatif::ProgressBar::hidden(), &never);
        assert_eq!(merge(&work, &files).unwrap(), whole);
        // One time edited by hand: refused by the digest, naming the file.
        let mut edited = files.clone();
        let at = edited[0].1.find("\"time_to_goal_s\":").unwrap() + 17;
        let end = at + edited[0].1[at..].find([',', '}']).unwrap();
        edited[0].1.replace_range(at..end, "-1e300");
        let e = merge(&work, &edited).unwrap_err();
        assert!(e.starts_with("s0.json: results_sha256:"), "{e}");
    }

    #[test]
    fn crafted_results_are_refused_naming_the_file_and_the_field() {
        let work = tiny();
        let files = shards(&work, 2);
        let cell = "/done/0/1/Cell";
        type Edit = Box<dyn Fn(&mut Value)>;
        let set = |path: String, x: Value| -> Edit {
            Box::new(move |v: &mut Value| *v.pointer_mut(&path).expect(&path) = x.clone())
        };
        let cases: Vec<(Edit, &str)> = vec![
            (
                set(format!("{cell}/course"), json!(5)),
                "done[0][1].Cell.course",
            ),
            (
                set(format!("{cell}/driver"), json!(99)),
                "done[0][1].Cell.driver",
            ),
            (
                set(format!("{cell}/seed_index"), json!(7)),
                "done[0][1].Cell.seed_index",
            ),
            (
                set(format!("{cell}/assisted/time_to_goal_s"), json!(-1e300)),
                "done[0][1].Cell.assisted.time_to_goal_s",
            ),
            (
                set(format!("{cell}/assisted/time_to_goal_s"), json!(null)),
                "done[0][1].Cell.assisted.time_to_goal_s",
            ),
            (
                set(format!("{cell}/assisted/sim_time_s"), json!(1e9)),
                "done[0][1].Cell.assisted.sim_time_s",
            ),
            (
                set(format!("{cell}/assisted/active_share"), json!(1.5)),
                "done[0][1].Cell.assisted.active_share",
            ),
            (
                set(format!("{cell}/manual/0/seed"), json!(1)),
                "done[0][1].Cell.manual[0].seed",
            ),
            (
                set(format!("{cell}/human_assisted"), json!(null)),
                "done[0][1].Cell.human_assisted",
            ),
            (
                set(format!("{cell}/assisted/failure"), json!("a\u{1b}[2J")),
                "done[0][1].Cell.assisted.failure",
            ),
            (set("/shard".into(), json!([0, 0])), "s0.json: shard:"),
            (set("/done/0/0".into(), json!(1u64 << 40)), "done[0][0]"),
            (set(format!("{cell}/course"), json!("zero")), "done[0][1]"),
            (
                set(format!("{cell}/assisted/distance_m"), json!(null)),
                "done[0][1]",
            ),
            (
                set("/done".into(), json!([])),
                "s0.json: done: 0 of shard 0/2",
            ),
            (
                Box::new(|v: &mut Value| {
                    let trials = v.pointer_mut("/done/0/1/Cell/manual").unwrap();
                    let one = trials[0].clone();
                    *trials = Value::Array(vec![one; 5000]);
                }),
                "done[0][1].Cell.manual",
            ),
            (
                Box::new(|v: &mut Value| {
                    let done = v["done"].as_array_mut().unwrap();
                    let first = done[0].clone();
                    done.push(first);
                }),
                "is given twice",
            ),
            (
                Box::new(|v: &mut Value| {
                    let drive = v["done"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .find_map(|u| u[1].get("Drive").map(|d| json!({ "Drive": d.clone() })));
                    v["done"][0][1] = drive.unwrap();
                }),
                "done[0][1]: an on/off trial, where this unit is a cell",
            ),
        ];
        for (edit, want) in cases {
            let e = merge(&work, &crafted(&files, edit)).unwrap_err();
            assert!(e.starts_with("s0.json: "), "{want}: {e}");
            assert!(e.contains(want), "{want}: {e}");
            assert!(!e.contains("zero") && !e.contains('\u{1b}'), "{e}");
        }
        // Cut short.
        let mut cut = files.clone();
        let third = cut[1].1.len() / 3;
        cut[1].1.truncate(third);
        let e = merge(&work, &cut).unwrap_err();
        assert!(
            e.starts_with("s1.json: not a veer shard file: cut short"),
            "{e}"
        );
    }

    /// Every number, flag and string of a genuine shard, replaced by hostile values (with
    /// and without the digest written again): the merge refuses or takes it and the
    /// experiment assembles, never a panic.
    #[test]
    fn mutated_shards_never_panic() {
        let work = tiny();
        let files = shards(&work, 2);
        let v: Value = serde_json::from_str(&files[0].1).unwrap();
        let mut leaves = Vec::new();
        fn walk(v: &Value, path: String, out: &mut Vec<String>) {
            match v {
                Value::Array(a) => {
                    // The tracks are long and alike: their first points stand for them.
                    for (k, x) in a.iter().enumerate().take(3) {
                        walk(x, format!("{path}/{k}"), out);
                    }
                }
                Value::Object(m) => {
                    for (k, x) in m {
                        walk(x, format!("{path}/{k}"), out);
                    }
                }
                _ => out.push(path),
            }
        }
        walk(&v, String::new(), &mut leaves);
        assert!(leaves.len() > 50, "{}", leaves.len());
        let hostile = [
            json!(-1.0),
            json!(-1e300),
            json!(1e300),
            json!(0),
            json!(u64::MAX),
            json!(null),
            json!("x"),
            json!(true),
            json!([]),
        ];
        let mut taken = 0;
        for leaf in &leaves {
            for x in &hostile {
                let edit = |v: &mut Value| *v.pointer_mut(leaf).unwrap() = x.clone();
                if let Ok(done) = merge(&work, &crafted(&files, edit)) {
                    taken += 1;
                    let _ = assemble(&work, done);
                }
            }
        }
        // Some values are ones the run could produce (a 0 for a 0): taken, not refused.
        assert!(taken < leaves.len() * hostile.len() / 2, "{taken}");
    }
}
