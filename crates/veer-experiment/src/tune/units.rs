//! The search as units of work, so that it can run whole or split across machines in two
//! rounds (`veer tune --shard I/N`, `veer merge`).
//!
//! Stage 1's units, in one fixed order: the manual reference series (course, driver, seed
//! index), then every run of every stage-1 candidate (Table 1 as printed first, then the
//! sampled ones in the order drawn; per candidate the runs of [`jobs`]). Stage 2's units:
//! the runs of the best `top` candidates of stage 1's ranking with stage 2's seeds, so stage
//! 2 can only be listed once stage 1 is complete. A unit gives an [`Outcome`]: a reference
//! time or a [`RunSummary`], what the objective needs of a run and nothing more. Scores are
//! computed from the outcomes in unit order, wherever they were run: the same
//! [`TuneResult`] to the bit.
//!
//! Shard files (see [`crate::shard`]) carry the configuration (`inputs.config`), so that a
//! merge needs no tune flags. Stage 1's command is [`STAGE1_COMMAND`]; the merged stage-1
//! file is its shard 0 of 1. Stage 2's command is [`STAGE2_COMMAND`]; its files name the
//! stage-1 file they ran from (`inputs.stage1`, a fingerprint of its text), and their
//! fingerprint covers it.

use super::{
    Candidate, Job, REFERENCE_MAX_TRIALS, RunSummary, Scored, TuneConfig, TuneResult, course_with,
    jobs, reference_jobs, reference_means, reference_time, run_job, score, sort,
};
use crate::protocol::{Course, Driver};
use crate::shard;
use indicatif::ProgressBar;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use veer_sim::scenario::Scenario;

/// The command of stage-1 shard files, and of the merged stage-1 file (shard 0 of 1).
pub const STAGE1_COMMAND: &str = "tune";
/// The command of stage-2 shard files.
pub const STAGE2_COMMAND: &str = "tune-stage2";

/// What one unit gave.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// A manual reference series: the time of its last trial, s (`None`: it never reached
    /// the goal).
    Reference(Option<f64>),
    /// A candidate's run.
    Run(RunSummary),
}

/// One unit: a manual reference series (course, driver, seed index), or run `Job` of the
/// stage's candidate of that index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Unit {
    Reference(usize, usize, u32),
    Run(usize, Job),
}

/// Stage 1's ranking: what stage 2 and the result need of stage 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Ranking {
    /// Manual reference time per course, s.
    pub manual_reference_s: Vec<f64>,
    /// Table 1 as printed, scored as in stage 1.
    pub table1: Scored,
    /// The sampled candidates, best first.
    pub stage1: Vec<Scored>,
}

/// A search's units: its settings, courses, drivers and candidates.
#[derive(Debug)]
pub struct Search<'a> {
    cfg: &'a TuneConfig,
    scenarios: &'a [Scenario],
    drivers: &'a [Driver],
    /// Table 1 as printed, then the sampled candidates in the order drawn.
    candidates: Vec<Candidate>,
}

impl<'a> Search<'a> {
    /// The search of `cfg` on `scenarios` (the courses of `cfg`, loaded) with `drivers`.
    ///
    /// # Errors
    /// A course the paper's law cannot drive (its robot has sensors beyond the four sides).
    pub fn new(
        cfg: &'a TuneConfig,
        scenarios: &'a [Scenario],
        drivers: &'a [Driver],
    ) -> Result<Search<'a>, String> {
        // The paper's law has laws for the four side sensors only: a course whose robot has
        // others cannot take a candidate.
        for s in scenarios {
            let mut probe = s.clone();
            Candidate::table1()
                .apply(&mut probe)
                .map_err(|e| format!("course {}: the paper's law cannot drive it: {e}", s.name))?;
        }
        let mut rng = Pcg64Mcg::seed_from_u64(cfg.search_seed);
        let candidates = std::iter::once(Candidate::table1())
            .chain((0..cfg.budget).map(|_| Candidate::sample(&mut rng)))
            .collect();
        Ok(Search {
            cfg,
            scenarios,
            drivers,
            candidates,
        })
    }

    fn stage1(&self) -> Vec<Unit> {
        let cfg = self.cfg;
        let (courses, drivers) = (self.scenarios.len(), self.drivers.len());
        let mut v: Vec<Unit> = reference_jobs(courses, drivers, cfg.reference_seeds)
            .into_iter()
            .map(|(c, d, s)| Unit::Reference(c, d, s))
            .collect();
        let runs = jobs(courses, drivers, cfg.seeds, cfg.stage1_human_seeds);
        for k in 0..self.candidates.len() {
            v.extend(runs.iter().map(|&j| Unit::Run(k, j)));
        }
        v
    }

    /// How many candidates stage 2 re-scores.
    fn stage2_candidates(&self) -> usize {
        (self.cfg.top as usize).min(self.cfg.budget as usize)
    }

    fn stage2(&self) -> Vec<Unit> {
        let cfg = self.cfg;
        let runs = jobs(
            self.scenarios.len(),
            self.drivers.len(),
            cfg.final_seeds,
            cfg.human_seeds,
        );
        (0..self.stage2_candidates())
            .flat_map(|k| runs.iter().map(move |&j| Unit::Run(k, j)))
            .collect()
    }

    /// How many units stage 1 has.
    pub fn stage1_units(&self) -> usize {
        self.stage1().len()
    }

    /// How many units stage 2 has (known before stage 1 has run).
    pub fn stage2_units(&self) -> usize {
        self.stage2().len()
    }

    /// Runs `units`' units of shard `shard` (every unit with `None`), candidates indexed
    /// into `candidates`, runs seeded from `master_seed`, in parallel; `(unit index,
    /// outcome)` in unit order. `progress` ticks per unit.
    ///
    /// # Errors
    /// A run the simulator could not compute (the first in unit order).
    fn run(
        &self,
        units: Vec<Unit>,
        candidates: &[Candidate],
        master_seed: u64,
        shard: Option<(u32, u32)>,
        progress: &ProgressBar,
    ) -> Result<Vec<(usize, Outcome)>, String> {
        let mine: Vec<(usize, Unit)> = units
            .into_iter()
            .enumerate()
            .filter(|(k, _)| shard::mine(*k, shard))
            .collect();
        mine.par_iter()
            .map(|&(k, u)| {
                let o = match u {
                    Unit::Reference(c, d, s) => Outcome::Reference(reference_time(
                        &Course::new(self.scenarios[c].clone()),
                        &self.drivers[d],
                        s,
                        REFERENCE_MAX_TRIALS,
                        self.cfg.master_seed,
                    )),
                    Unit::Run(i, j) => {
                        let course = course_with(&candidates[i], &self.scenarios[j.0]);
                        match run_job(&course, self.drivers, j, master_seed) {
                            Ok(r) => Outcome::Run(r),
                            Err(e) => return Err(e),
                        }
                    }
                };
                progress.inc(1);
                Ok((k, o))
            })
            .collect::<Vec<_>>()
            .into_iter()
            .collect()
    }

    /// Runs stage 1's units of `shard` (all with `None`).
    pub fn run_stage1(
        &self,
        shard: Option<(u32, u32)>,
        progress: &ProgressBar,
    ) -> Result<Vec<(usize, Outcome)>, String> {
        self.run(
            self.stage1(),
            &self.candidates,
            self.cfg.master_seed,
            shard,
            progress,
        )
    }

    /// Stage 1's ranking from every stage-1 unit's outcome, in unit order.
    ///
    /// # Errors
    /// Outcomes missing, or of the wrong kind for their unit.
    pub fn rank(&self, outcomes: &[Outcome]) -> Result<Ranking, String> {
        let (times, runs) = group(&self.stage1(), outcomes, self.candidates.len())?;
        let manual_reference_s = reference_means(self.scenarios.len(), &times);
        let mut stage1: Vec<Scored> = self
            .candidates
            .iter()
            .zip(&runs)
            .map(|(c, r)| Scored {
                candidate: *c,
                score: score(r, &manual_reference_s),
            })
            .collect();
        let table1 = stage1.remove(0);
        sort(&mut stage1);
        Ok(Ranking {
            manual_reference_s,
            table1,
            stage1,
        })
    }

    /// The candidates stage 2 re-scores: the best of `ranking`.
    fn top(&self, ranking: &Ranking) -> Vec<Candidate> {
        ranking
            .stage1
            .iter()
            .take(self.stage2_candidates())
            .map(|s| s.candidate)
            .collect()
    }

    /// Runs stage 2's units of `shard` (all with `None`): the best of `ranking` again,
    /// with stage 2's seeds.
    pub fn run_stage2(
        &self,
        ranking: &Ranking,
        shard: Option<(u32, u32)>,
        progress: &ProgressBar,
    ) -> Result<Vec<(usize, Outcome)>, String> {
        self.run(
            self.stage2(),
            &self.top(ranking),
            self.cfg.master_seed ^ 0x2,
            shard,
            progress,
        )
    }

    /// The search's result from stage 1's ranking and every stage-2 unit's outcome, in
    /// unit order.
    ///
    /// # Errors
    /// Outcomes missing, or of the wrong kind for their unit.
    pub fn result(&self, ranking: Ranking, outcomes: &[Outcome]) -> Result<TuneResult, String> {
        let top = self.top(&ranking);
        let (_, runs) = group(&self.stage2(), outcomes, top.len())?;
        let mut stage2: Vec<Scored> = top
            .iter()
            .zip(&runs)
            .map(|(c, r)| Scored {
                candidate: *c,
                score: score(r, &ranking.manual_reference_s),
            })
            .collect();
        sort(&mut stage2);
        let winner = stage2.first().copied().unwrap_or(ranking.table1);
        Ok(TuneResult {
            schema: "veer-tune/1".into(),
            config: self.cfg.clone(),
            manual_reference_s: ranking.manual_reference_s,
            table1: ranking.table1,
            stage1: ranking.stage1,
            stage2,
            winner,
        })
    }
}

/// Runs scored per candidate, as [`score`] takes them.
type Runs = Vec<(usize, bool, RunSummary)>;

/// Reference times as (course index, time, s).
type Times = Vec<(usize, Option<f64>)>;

/// `outcomes` of `units` (in unit order) sorted out: the reference times (course, time),
/// and per candidate (of `candidates`) its runs.
fn group(
    units: &[Unit],
    outcomes: &[Outcome],
    candidates: usize,
) -> Result<(Times, Vec<Runs>), String> {
    if units.len() != outcomes.len() {
        return Err(format!(
            "{} outcomes for {} units: every unit is needed, once, in order",
            outcomes.len(),
            units.len()
        ));
    }
    let mut times = Vec::new();
    let mut runs: Vec<Runs> = vec![Vec::new(); candidates];
    for (k, (u, o)) in units.iter().zip(outcomes).enumerate() {
        match (u, o) {
            (Unit::Reference(c, _, _), Outcome::Reference(t)) => times.push((*c, *t)),
            (Unit::Run(i, j), Outcome::Run(r)) => runs[*i].push((j.0, j.1.is_some(), *r)),
            (Unit::Reference(..), _) => {
                return Err(format!("unit {k}: a reference time was expected"));
            }
            (Unit::Run(..), _) => return Err(format!("unit {k}: a run was expected")),
        }
    }
    Ok((times, runs))
}

/// The fingerprint of a search's inputs: `cfg` and the scenario text of each of its
/// courses, in the order of `cfg.courses`.
///
/// # Errors
/// Serialisation, which does not fail for a configuration.
pub fn fingerprint(cfg: &TuneConfig, course_texts: &[String]) -> Result<String, String> {
    let cfg_text = serde_json::to_string(cfg).map_err(|e| e.to_string())?;
    Ok(shard::fingerprint(
        std::iter::once(cfg_text.as_str()).chain(course_texts.iter().map(String::as_str)),
    ))
}

/// The fingerprint of the stage-1 file `text`, as stage-2 shard files name it.
fn stage1_id(text: &str) -> String {
    shard::fingerprint([text])
}

/// The fingerprint of stage 2: stage 1's inputs (`fingerprint`) and the stage-1 file.
fn stage2_fingerprint(fingerprint: &str, stage1_text: &str) -> String {
    shard::fingerprint([fingerprint, &stage1_id(stage1_text)])
}

/// What tune shard files carry besides their outcomes: the configuration, and for stage 2
/// the stage-1 file's fingerprint.
fn inputs(cfg: &TuneConfig, stage1_text: Option<&str>) -> Result<serde_json::Value, String> {
    let mut v = serde_json::json!({
        "config": serde_json::to_value(cfg).map_err(|e| e.to_string())?,
    });
    if let Some(t) = stage1_text {
        v["stage1"] = stage1_id(t).into();
    }
    Ok(v)
}

/// The configuration a tune shard file (of either stage, or the merged stage-1 file)
/// carries.
///
/// # Errors
/// The file carries none, or not a valid one.
pub fn config_of(text: &str) -> Result<TuneConfig, String> {
    let inputs = shard::inputs_of(text);
    let cfg = inputs
        .get("config")
        .ok_or("carries no tune configuration (not written by `veer tune` or `veer merge`)")?;
    serde_json::from_value(cfg.clone()).map_err(|e| format!("its tune configuration: {e}"))
}

/// Stage 1's shard file: shard `shard` of `search`'s stage-1 units with `done` (from
/// [`Search::run_stage1`]); shard `(0, 1)` with every outcome is the merged stage-1 file.
/// `fingerprint` is [`fingerprint`]'s of the search's inputs.
///
/// # Errors
/// Serialisation.
pub fn stage1_file(
    search: &Search,
    fingerprint: &str,
    shard: (u32, u32),
    done: Vec<(usize, Outcome)>,
) -> Result<String, String> {
    shard::write_with_inputs(
        STAGE1_COMMAND,
        fingerprint,
        shard,
        search.stage1_units(),
        done,
        inputs(search.cfg, None)?,
    )
}

/// Every stage-1 outcome from stage-1 shard files `(label, text)`, or from the merged
/// stage-1 file alone, checked as [`shard::read`] does.
///
/// # Errors
/// As [`shard::read`].
pub fn read_stage1(
    search: &Search,
    fingerprint: &str,
    files: &[(String, String)],
) -> Result<Vec<Outcome>, String> {
    let units = search.stage1();
    shard::read_checked(STAGE1_COMMAND, fingerprint, units.len(), files, |k, o| {
        check_outcome(units[k], o)
    })
}

/// Whether `o` is an outcome unit `u` could give: of its kind, with times and means that a
/// run has (a non-finite mean only from a run the simulator could not finish).
fn check_outcome(u: Unit, o: &Outcome) -> Result<(), shard::Bad> {
    use shard::{Bad, in_range};
    match (u, o) {
        (Unit::Reference(..), Outcome::Reference(t)) => match t {
            Some(t) => in_range("reference", *t, 0.0, f64::MAX),
            None => Ok(()),
        }
        .map_err(|b| Bad::at(".reference", b.why)),
        (Unit::Run(..), Outcome::Run(r)) => {
            let at = |b: Bad| b.under(".run");
            match (r.reached_goal, r.time_to_goal_s) {
                (true, Some(t)) => in_range("time_to_goal_s", t, 0.0, f64::MAX).map_err(at)?,
                (false, None) => {}
                _ => {
                    return Err(at(Bad::at(
                        ".time_to_goal_s",
                        "does not agree with `reached_goal`",
                    )));
                }
            }
            for (name, x) in [
                ("mean_abs_correction_rad", r.mean_abs_correction_rad),
                ("mean_brake_n", r.mean_brake_n),
            ] {
                if x.is_finite() && x < 0.0 {
                    return Err(at(Bad::at(format!(".{name}"), "negative")));
                }
            }
            Ok(())
        }
        (Unit::Reference(..), _) => Err(Bad::at("", "a run, where this unit is a reference")),
        (Unit::Run(..), _) => Err(Bad::at("", "a reference, where this unit is a run")),
    }
}

/// Stage 2's shard file: shard `shard` of `search`'s stage-2 units with `done` (from
/// [`Search::run_stage2`] on the ranking of the stage-1 file `stage1_text`).
///
/// # Errors
/// Serialisation.
pub fn stage2_file(
    search: &Search,
    fingerprint: &str,
    stage1_text: &str,
    shard: (u32, u32),
    done: Vec<(usize, Outcome)>,
) -> Result<String, String> {
    shard::write_with_inputs(
        STAGE2_COMMAND,
        &stage2_fingerprint(fingerprint, stage1_text),
        shard,
        search.stage2_units(),
        done,
        inputs(search.cfg, Some(stage1_text))?,
    )
}

/// Every stage-2 outcome from stage-2 shard files `(label, text)` that ran from the
/// stage-1 file `stage1` (label, text), checked as [`shard::read`] does.
///
/// # Errors
/// A shard of another stage-1 file (naming both), or as [`shard::read`].
pub fn read_stage2(
    search: &Search,
    fingerprint: &str,
    (stage1_label, stage1_text): (&str, &str),
    files: &[(String, String)],
) -> Result<Vec<Outcome>, String> {
    let id = stage1_id(stage1_text);
    for (label, text) in files {
        let inputs = shard::inputs_of(text);
        if inputs
            .get("stage1")
            .and_then(serde_json::Value::as_str)
            .is_some_and(|s| s != id)
        {
            return Err(format!(
                "{label}: ran stage 2 from another stage-1 file than {stage1_label}"
            ));
        }
    }
    let units = search.stage2();
    shard::read_checked(
        STAGE2_COMMAND,
        &stage2_fingerprint(fingerprint, stage1_text),
        units.len(),
        files,
        |k, o| check_outcome(units[k], o),
    )
}

/// Runs the search, every unit of a stage in parallel ([`Search`]). `progress` ticks once
/// per unit (a manual reference series or a candidate's run).
///
/// # Errors
/// A course the paper's law cannot drive (its robot has sensors beyond the four sides).
pub fn search(
    cfg: &TuneConfig,
    scenarios: &[Scenario],
    drivers: &[Driver],
    progress: &ProgressBar,
) -> Result<TuneResult, String> {
    let search = Search::new(cfg, scenarios, drivers)?;
    progress.set_length((search.stage1_units() + search.stage2_units()) as u64);
    let stage1 = search.run_stage1(None, progress)?;
    let ranking = search.rank(&outcomes(stage1))?;
    let stage2 = search.run_stage2(&ranking, None, progress)?;
    search.result(ranking, &outcomes(stage2))
}

/// The outcomes of `(unit index, outcome)` in unit order, without the indices.
fn outcomes(done: Vec<(usize, Outcome)>) -> Vec<Outcome> {
    done.into_iter().map(|(_, o)| o).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A search small enough for a unit test: one course, two drivers, one seed of each.
    fn tiny() -> (TuneConfig, Vec<Scenario>, Vec<Driver>) {
        let cfg = TuneConfig {
            budget: 3,
            seeds: 1,
            stage1_human_seeds: 1,
            top: 2,
            final_seeds: 1,
            human_seeds: 1,
            reference_seeds: 1,
            courses: vec!["suite-s-bend".into()],
            ..TuneConfig::default()
        };
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let scenarios = vec![Scenario::load(&dir.join("suite-s-bend.toml")).unwrap()];
        let drivers = ["operator-1", "operator-6"]
            .iter()
            .map(|n| Driver::named(n).unwrap())
            .collect();
        (cfg, scenarios, drivers)
    }

    /// Shard files of `n` shards of one stage, as `(label, text)`.
    fn files(n: u32, file: impl Fn((u32, u32)) -> String) -> Vec<(String, String)> {
        (0..n).map(|i| (format!("s{i}"), file((i, n)))).collect()
    }

    /// Two rounds of shards through their files give the unsharded search's result, to the
    /// bit; stage-2 shards of another stage-1 file are refused.
    #[test]
    fn sharded_rounds_merge_into_the_unsharded_result() {
        let (cfg, scenarios, drivers) = tiny();
        let pb = ProgressBar::hidden();
        let whole = super::super::search(&cfg, &scenarios, &drivers, &pb).unwrap();
        let search = Search::new(&cfg, &scenarios, &drivers).unwrap();
        let fp = fingerprint(&cfg, &["course text".into()]).unwrap();
        let stage1 = files(2, |s| {
            stage1_file(&search, &fp, s, search.run_stage1(Some(s), &pb).unwrap()).unwrap()
        });
        assert_eq!(config_of(&stage1[1].1).unwrap(), cfg);
        let outcomes = read_stage1(&search, &fp, &stage1).unwrap();
        let merged = stage1_file(
            &search,
            &fp,
            (0, 1),
            outcomes.into_iter().enumerate().collect(),
        )
        .unwrap();
        let stage1_files = [("stage1".to_string(), merged.clone())];
        let ranking = search
            .rank(&read_stage1(&search, &fp, &stage1_files).unwrap())
            .unwrap();
        let stage2 = files(3, |s| {
            let done = search.run_stage2(&ranking, Some(s), &pb).unwrap();
            stage2_file(&search, &fp, &merged, s, done).unwrap()
        });
        let outcomes = read_stage2(&search, &fp, ("stage1", &merged), &stage2).unwrap();
        let result = search.result(ranking, &outcomes).unwrap();
        assert_eq!(
            serde_json::to_string_pretty(&result).unwrap(),
            serde_json::to_string_pretty(&whole).unwrap()
        );
        assert_eq!(result, whole);
        // The stage-2 shards ran from `merged`, not from a stage-1 file of other inputs.
        let other = stage1_file(&search, "0000", (0, 1), Vec::new()).unwrap();
        let e = read_stage2(&search, &fp, ("other.json", &other), &stage2).unwrap_err();
        assert!(
            e.contains("s0: ran stage 2 from another stage-1 file than other.json"),
            "{e}"
        );
        let e = read_stage2(&search, &fp, ("stage1", &merged), &stage2[..2]).unwrap_err();
        assert!(e.contains("shards [2] of 3 are missing"), "{e}");
    }

    /// The units of stage 1 then stage 2 are what the search runs: the reference series,
    /// every candidate's runs, then the top candidates' runs.
    #[test]
    fn the_stages_list_every_run_once() {
        let (cfg, scenarios, drivers) = tiny();
        let search = Search::new(&cfg, &scenarios, &drivers).unwrap();
        // 2 reference series; 4 candidates (Table 1 and 3 drawn) of 1 on/off + 2 human runs.
        assert_eq!(search.stage1_units(), 2 + 4 * 3);
        assert_eq!(search.stage2_units(), 2 * 3);
        let e = search.rank(&[]).unwrap_err();
        assert!(e.contains("0 outcomes for 14 units"), "{e}");
        let wrong = vec![Outcome::Reference(None); 14];
        assert_eq!(
            search.rank(&wrong).unwrap_err(),
            "unit 2: a run was expected"
        );
    }

    /// A run's summary survives JSON even where a mean is not finite.
    #[test]
    fn run_summaries_carry_non_finite_means() {
        for x in [0.25, 0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let r = Outcome::Run(RunSummary {
                reached_goal: true,
                collided: false,
                time_to_goal_s: Some(12.34),
                mean_abs_correction_rad: x,
                mean_brake_n: 0.1 + 0.2,
            });
            let back: Outcome = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
            let Outcome::Run(b) = back else {
                panic!("{back:?}")
            };
            assert_eq!(b.mean_abs_correction_rad.to_bits(), x.to_bits());
            assert_eq!(b.mean_brake_n, 0.1 + 0.2);
        }
    }
}
