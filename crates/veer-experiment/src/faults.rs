//! The fault-injection campaign behind `veer faults`: each fault, on every course, with the
//! on/off operator and the human-like operators, against the same seeds without the fault.
//!
//! A run is *stopped* when it ends at rest (below [`REST_SPEED_MPS`]) before the goal and
//! without a collision; its stop time is from the fault's onset to the start of that final
//! rest. A run that has moved after the onset and then been at rest for [`REST_END_S`]
//! ends there, so a stopped robot does not idle out the rest of the scenario's duration.

use crate::protocol::{Course, Driver, human, trial_seed};
use rayon::prelude::*;
use serde::Serialize;
use veer_assist::OperatorCommand;
use veer_sim::operator::{OnOff, Operator};
use veer_sim::sensor::NearBehaviour;
use veer_sim::sim::{Observation, Setup, Simulator};

/// Below this speed, m/s, the robot counts as at rest (about one encoder count per control
/// period).
pub const REST_SPEED_MPS: f64 = 0.01;
/// A run at rest this long after the fault's onset, s, ends.
pub const REST_END_S: f64 = 2.0;
/// When the timed faults (odometry, link) start, s.
pub const ONSET_S: f64 = 3.0;

/// A fault, by the name `veer faults` reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// 20 % of every sensor's samples lost (read as no return).
    SensorDropout,
    /// One sensor never returns (which one rotates with the seed index).
    SensorDead,
    /// One sensor frozen for 1 s at a time, about once every 2 s.
    SensorStuck,
    /// +5 cm on every sensor of one side (which side alternates with the seed index).
    SensorBias,
    /// Near-range fold-back on every sensor; the run without it clamps near readings.
    SensorFoldback,
    /// Odometry reads NaN for 1 s from [`ONSET_S`].
    OdometryNan,
    /// Operator commands stop arriving at [`ONSET_S`], on a robot with no rolling
    /// resistance and no viscous drag (the run without it has the same robot).
    LinkLoss,
    /// Every control cycle runs late by up to one control period.
    ControlJitter,
}

/// Every fault, in report order.
pub const ALL: [Fault; 8] = [
    Fault::SensorDropout,
    Fault::SensorDead,
    Fault::SensorStuck,
    Fault::SensorBias,
    Fault::SensorFoldback,
    Fault::OdometryNan,
    Fault::LinkLoss,
    Fault::ControlJitter,
];

impl Fault {
    /// The name on the command line and in `faults.json`.
    pub const fn name(self) -> &'static str {
        match self {
            Fault::SensorDropout => "sensor-dropout",
            Fault::SensorDead => "sensor-dead",
            Fault::SensorStuck => "sensor-stuck",
            Fault::SensorBias => "sensor-bias",
            Fault::SensorFoldback => "sensor-foldback",
            Fault::OdometryNan => "odometry-nan",
            Fault::LinkLoss => "link-loss",
            Fault::ControlJitter => "control-jitter",
        }
    }

    /// The fault by name.
    pub fn by_name(name: &str) -> Option<Fault> {
        ALL.into_iter().find(|f| f.name() == name)
    }

    /// When the fault starts, s.
    pub const fn onset_s(self) -> f64 {
        match self {
            Fault::OdometryNan | Fault::LinkLoss => ONSET_S,
            _ => 0.0,
        }
    }

    /// The setup of the run without the fault (the baseline): the course as it is, but for
    /// the fold-back fault (near readings clamped) and link loss (the frictionless robot).
    pub fn baseline(self, setup: &Setup) -> Setup {
        let mut s = setup.clone();
        match self {
            Fault::SensorFoldback => {
                for sensor in &mut s.robot.sensors {
                    sensor.model.near = NearBehaviour::Clamp;
                }
            }
            Fault::LinkLoss => {
                s.robot.vehicle.rolling_resistance_n = 0.0;
                s.robot.vehicle.viscous_drag_n_per_mps = 0.0;
            }
            _ => {}
        }
        s
    }

    /// The setup of the run with the fault, for seed index `k`.
    pub fn faulted(self, setup: &Setup, k: u32) -> Setup {
        let mut s = self.baseline(setup);
        let n = s.robot.sensors.len().max(1);
        let one = k as usize % n;
        match self {
            Fault::SensorDropout => {
                for sensor in &mut s.robot.sensors {
                    sensor.model.faults.dropout_probability = 0.2;
                }
            }
            Fault::SensorDead => s.robot.sensors[one].model.faults.dead = true,
            Fault::SensorStuck => {
                let f = &mut s.robot.sensors[one].model.faults;
                f.stuck_rate_per_s = 0.5;
                f.stuck_duration_s = 1.0;
            }
            Fault::SensorBias => {
                let side = s.robot.sensors[k as usize % 2 * (n - 1)].mount.side;
                for sensor in &mut s.robot.sensors {
                    if sensor.mount.side == side {
                        sensor.model.faults.bias_m = 0.05;
                    }
                }
            }
            Fault::SensorFoldback => {
                for sensor in &mut s.robot.sensors {
                    sensor.model.near = NearBehaviour::FoldBack;
                }
            }
            Fault::OdometryNan => {
                s.robot.odometry.invalid_from_s = Some(ONSET_S);
                s.robot.odometry.invalid_for_s = 1.0;
            }
            Fault::LinkLoss => {}
            Fault::ControlJitter => s.timing.control_late_max_s = s.timing.control_dt_s,
        }
        s
    }
}

/// An operator whose commands stop arriving at `from_s`: the controller keeps seeing the
/// last command that came, with its old stamp.
pub struct LinkLoss<'a> {
    inner: &'a mut dyn Operator,
    from_s: f64,
    last: OperatorCommand,
}

impl<'a> LinkLoss<'a> {
    /// `inner`'s commands until `from_s`, then silence.
    pub fn new(inner: &'a mut dyn Operator, from_s: f64) -> LinkLoss<'a> {
        LinkLoss {
            inner,
            from_s,
            last: OperatorCommand::idle(0.0),
        }
    }
}

impl Operator for LinkLoss<'_> {
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed);
        self.last = OperatorCommand::idle(0.0);
    }
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        if obs.t_s < self.from_s {
            self.last = self.inner.command(obs);
        }
        self.last
    }
}

/// One run of the campaign.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct FaultRun {
    /// Whether the footprint touched the world.
    pub collided: bool,
    /// Whether it touched before the fault's onset (the fault cannot be the cause).
    pub collided_before_onset: bool,
    /// Whether the goal was reached.
    pub reached_goal: bool,
    /// Whether the run ended at rest before the goal without a collision.
    pub stopped: bool,
    /// From the onset to the final rest, s, if stopped.
    pub stop_time_s: Option<f64>,
    /// Why the simulator could not compute the run, if it could not (then the run has no
    /// result and [`Campaign::run`] refuses to summarise).
    pub failure: Option<String>,
}

impl FaultRun {
    /// Checks that the run is one the campaign could produce on a course whose runs last
    /// at most `max_s`: a stop time if and only if it stopped, within the run, and flags
    /// that agree.
    ///
    /// # Errors
    /// The first field that is wrong.
    pub fn check(&self, max_s: f64) -> Result<(), crate::shard::Bad> {
        use crate::shard::{Bad, check_failure, in_range};
        check_failure(self.failure.as_deref())?;
        match self.stop_time_s {
            Some(t) if self.stopped => in_range("stop_time_s", t, 0.0, max_s)?,
            None if !self.stopped => {}
            _ => {
                return Err(Bad::at(
                    ".stop_time_s",
                    "does not agree with `stopped` (a time if and only if it stopped)",
                ));
            }
        }
        if self.stopped && (self.collided || self.reached_goal) {
            return Err(Bad::at(
                ".stopped",
                "set for a run that collided or reached the goal",
            ));
        }
        if self.collided_before_onset && !self.collided {
            return Err(Bad::at(
                ".collided_before_onset",
                "set for a run that did not collide",
            ));
        }
        Ok(())
    }
}

/// Runs one trial on `setup` with `operator` from `reset(seed)`; `onset_s` is the fault's.
pub fn fault_run(setup: &Setup, operator: &mut dyn Operator, seed: u64, onset_s: f64) -> FaultRun {
    let mut sim = Simulator::new(setup.clone());
    operator.reset(seed);
    sim.reset(seed);
    // Start of the current stretch at rest after the onset, if the robot is at rest, and
    // whether it has moved since the onset (an operator may wait a while before starting).
    let mut rest_since: Option<f64> = None;
    let mut moved = false;
    while !sim.observation().done {
        let cmd = operator.command(sim.observation());
        let o = sim.step(cmd);
        let t = o.t_s;
        if t >= onset_s && o.state.ux_mps.abs() < REST_SPEED_MPS {
            let since = *rest_since.get_or_insert(t);
            if moved && t - since >= REST_END_S {
                break;
            }
        } else {
            rest_since = None;
            moved |= t >= onset_s;
        }
    }
    let o = sim.observation();
    let collided = o.contact.is_some();
    let collided_before_onset = o.contact.is_some_and(|c| c.t_s < onset_s);
    let reached_goal = o.goal_time_s.is_some();
    let stopped = !collided && !reached_goal && rest_since.is_some();
    FaultRun {
        collided,
        collided_before_onset,
        reached_goal,
        stopped,
        stop_time_s: rest_since
            .filter(|_| stopped)
            .map(|t| (t - onset_s).max(0.0)),
        failure: sim.failure().map(ToString::to_string),
    }
}

/// One fault's results over the whole campaign. Field names are stable: scripts read
/// them from `faults.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FaultSummary {
    /// The fault's name.
    pub name: String,
    /// Runs with the fault (the same number without it).
    pub runs: usize,
    /// Collisions with the fault.
    pub collisions: usize,
    /// Collisions in the same seeds without the fault.
    pub baseline_collisions: usize,
    /// Collisions with the fault that happened before its onset.
    pub collisions_before_onset: usize,
    /// Collisions with the fault in runs whose twin without the fault did not collide:
    /// the collisions the fault caused.
    pub caused_collisions: usize,
    /// Collisions without the fault in runs whose twin with the fault did not collide.
    pub prevented_collisions: usize,
    /// Two-sided exact sign test over the runs that collided on one side only
    /// (`caused_collisions` against `prevented_collisions`): how likely so uneven a split
    /// is if the fault made no difference (1: no such run). Runs that flip either way in
    /// about equal numbers show the closed loop's sensitivity to any change; a small p
    /// shows the fault's effect.
    pub sign_test_p: f64,
    /// Runs with the fault that reached the goal.
    pub reached_goal: usize,
    /// Runs with the fault that ended at rest before the goal.
    pub stopped: usize,
    /// Longest time from the onset to rest over the stopped runs, s (null if none stopped).
    pub max_stop_time_s: Option<f64>,
    /// Runs with the fault per operator (`on-off` first) and course: `[operator, course,
    /// runs, collisions, baseline collisions]`.
    pub cells: Vec<(String, String, usize, usize, usize)>,
    /// The runs counted in `caused_collisions`, to rerun one: `veer run COURSE --operator
    /// OPERATOR --seed SEED` with the fault's setting gives the same run.
    pub caused_runs: Vec<RunId>,
}

/// One run of the campaign: operator, course and the seed it ran on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunId {
    /// The operator's name (`on-off`, `operator-1` ..).
    pub operator: String,
    /// The course's name.
    pub course: String,
    /// The seed of the run (for the simulator and the operator).
    pub seed: u64,
}

/// What the campaign runs: courses (with the assist configured), operators, seeds.
pub struct Campaign<'a> {
    /// Courses, each with its assist.
    pub courses: &'a [Course],
    /// Human-like operators; the on/off operator always runs too.
    pub drivers: &'a [Driver],
    /// Seeds per course and operator.
    pub seeds: u32,
    /// Root of the seeds (the experiment's seeds: the same noise as there).
    pub master_seed: u64,
    /// Force of the on/off operator, N.
    pub on_off_force_n: f64,
    /// The faults to run.
    pub faults: &'a [Fault],
}

/// The name of the on/off operator in the campaign's results.
pub const ON_OFF: &str = "on-off";

impl Campaign<'_> {
    /// Runs every fault's cells in parallel (rayon's current pool) and summarises; the
    /// result is identical for any number of threads. `tick` is called once per job.
    ///
    /// # Errors
    /// A run the simulator could not compute, named by fault, course, operator and seed.
    pub fn run(&self, tick: &(dyn Fn() + Sync)) -> Result<Vec<FaultSummary>, String> {
        let results: Vec<(FaultRun, FaultRun)> = self
            .jobs()
            .par_iter()
            .map(|&j| {
                let out = self.pair(j);
                tick();
                out
            })
            .collect();
        self.summarise(&results)
    }

    /// The campaign's jobs in their fixed order: fault, course, operator (0: on/off), seed.
    pub fn jobs(&self) -> Vec<(usize, usize, usize, u32)> {
        let n_ops = self.drivers.len() + 1;
        let mut jobs = Vec::new();
        for (f, _) in self.faults.iter().enumerate() {
            for c in 0..self.courses.len() {
                for o in 0..n_ops {
                    for s in 0..self.seeds {
                        jobs.push((f, c, o, s));
                    }
                }
            }
        }
        jobs
    }

    /// Every job's pair from fault-campaign shard files `(label, text)` of `fingerprint`,
    /// in [`Campaign::jobs`] order, each run checked for what the campaign could produce
    /// (flags that agree, a stop time within the run).
    ///
    /// # Errors
    /// As [`crate::shard::read_checked`].
    pub fn read_shards(
        &self,
        fingerprint: &str,
        files: &[(String, String)],
    ) -> Result<Vec<(FaultRun, FaultRun)>, String> {
        let jobs = self.jobs();
        crate::shard::read_checked(
            "faults",
            fingerprint,
            jobs.len(),
            files,
            |u, (a, b): &(FaultRun, FaultRun)| {
                let (_, c, _, _) = jobs[u];
                let timing = self.courses[c].setup(true).timing;
                let max_s = timing.duration_s + 2.0 * timing.control_dt_s + 1e-6;
                a.check(max_s)
                    .map_err(|e| e.under("[0]"))
                    .and_then(|()| b.check(max_s).map_err(|e| e.under("[1]")))
            },
        )
    }

    /// One job: the run with the fault and the same seed's run without it.
    pub fn pair(&self, (f, c, o, s): (usize, usize, usize, u32)) -> (FaultRun, FaultRun) {
        self.job(self.faults[f], &self.courses[c], o, s)
    }

    /// The summaries from every job's pair, in [`Campaign::jobs`] order (from one run or
    /// merged shards).
    ///
    /// # Errors
    /// As [`Campaign::run`].
    pub fn summarise(&self, results: &[(FaultRun, FaultRun)]) -> Result<Vec<FaultSummary>, String> {
        let n_ops = self.drivers.len() + 1;
        let jobs = self.jobs();
        if jobs.len() != results.len() {
            return Err(format!("{} results for {} jobs", results.len(), jobs.len()));
        }
        for (&(f, c, o, s), (a, b)) in jobs.iter().zip(results) {
            if let Some(why) = a.failure.as_ref().or(b.failure.as_ref()) {
                return Err(format!(
                    "fault {}, course {}, {}, seed index {s}: {why}",
                    self.faults[f].name(),
                    self.courses[c].name,
                    self.operator_name(o)
                ));
            }
        }
        Ok(self
            .faults
            .iter()
            .enumerate()
            .map(|(f, fault)| {
                let mine: Vec<_> = jobs
                    .iter()
                    .zip(results)
                    .filter(|((jf, ..), _)| *jf == f)
                    .collect();
                let count = |p: &dyn Fn(&FaultRun, &FaultRun) -> bool| {
                    mine.iter().filter(|(_, (a, b))| p(a, b)).count()
                };
                let mut cells = Vec::new();
                for (c, course) in self.courses.iter().enumerate() {
                    for o in 0..n_ops {
                        let here: Vec<_> = mine
                            .iter()
                            .filter(|((_, jc, jo, _), _)| *jc == c && *jo == o)
                            .collect();
                        cells.push((
                            self.operator_name(o).to_string(),
                            course.name.clone(),
                            here.len(),
                            here.iter().filter(|(_, (a, _))| a.collided).count(),
                            here.iter().filter(|(_, (_, b))| b.collided).count(),
                        ));
                    }
                }
                let caused = count(&|a, b| a.collided && !b.collided);
                let prevented = count(&|a, b| !a.collided && b.collided);
                FaultSummary {
                    name: fault.name().to_string(),
                    runs: mine.len(),
                    collisions: count(&|a, _| a.collided),
                    baseline_collisions: count(&|_, b| b.collided),
                    collisions_before_onset: count(&|a, _| a.collided_before_onset),
                    caused_collisions: caused,
                    prevented_collisions: prevented,
                    sign_test_p: crate::statistics::sign_test_p(caused, prevented),
                    reached_goal: count(&|a, _| a.reached_goal),
                    stopped: count(&|a, _| a.stopped),
                    max_stop_time_s: mine
                        .iter()
                        .filter_map(|(_, (a, _))| a.stop_time_s)
                        .reduce(f64::max),
                    cells,
                    caused_runs: mine
                        .iter()
                        .filter(|(_, (a, b))| a.collided && !b.collided)
                        .map(|((_, c, o, s), _)| RunId {
                            operator: self.operator_name(*o).to_string(),
                            course: self.courses[*c].name.clone(),
                            seed: self.seed(&self.courses[*c], *o, *s),
                        })
                        .collect(),
                }
            })
            .collect())
    }

    /// The seed of run `s` of operator `o` on `course`.
    fn seed(&self, course: &Course, o: usize, s: u32) -> u64 {
        trial_seed(self.master_seed, &course.name, self.operator_name(o), s, 0)
    }

    fn operator_name(&self, o: usize) -> &str {
        if o == 0 {
            ON_OFF
        } else {
            &self.drivers[o - 1].name
        }
    }

    /// One seed of one fault on one course with operator `o` (0: on/off): the run with the
    /// fault and the run without it, on the same seed.
    fn job(&self, fault: Fault, course: &Course, o: usize, s: u32) -> (FaultRun, FaultRun) {
        let seed = self.seed(course, o, s);
        let assisted = course.setup(true);
        let run = |setup: Setup, lose_link: bool| {
            let mut on_off = OnOff {
                force_on_n: self.on_off_force_n,
            };
            let mut person;
            let op: &mut dyn Operator = if o == 0 {
                &mut on_off
            } else {
                person = human(&self.drivers[o - 1].params, course);
                &mut person
            };
            if lose_link {
                let mut lossy = LinkLoss::new(op, ONSET_S);
                fault_run(&setup, &mut lossy, seed, fault.onset_s())
            } else {
                fault_run(&setup, op, seed, fault.onset_s())
            }
        };
        let with = run(fault.faulted(assisted, s), fault == Fault::LinkLoss);
        let without = run(fault.baseline(assisted), false);
        (with, without)
    }
}

/// A check of the campaign.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FaultCheck {
    /// What is checked.
    pub name: String,
    /// Whether it holds.
    pub pass: bool,
    /// The figures behind it.
    pub detail: String,
}

impl std::fmt::Display for FaultCheck {
    /// `[pass] name: detail` or `[FAIL] name: detail`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let verdict = if self.pass { "pass" } else { "FAIL" };
        write!(f, "[{verdict}] {}: {}", self.name, self.detail)
    }
}

/// The campaign's checks: every fault collides no more than its baseline; link loss ends
/// every run at rest within 1.0 s of the onset, with no collision.
pub fn checks(summaries: &[FaultSummary]) -> Vec<FaultCheck> {
    let mut out: Vec<FaultCheck> = summaries
        .iter()
        .map(|f| FaultCheck {
            name: format!("{}: collisions <= baseline", f.name),
            pass: f.collisions <= f.baseline_collisions,
            detail: format!(
                "{} with the fault, {} without, in {} runs",
                f.collisions, f.baseline_collisions, f.runs
            ),
        })
        .collect();
    if let Some(f) = summaries.iter().find(|f| f.name == Fault::LinkLoss.name()) {
        // Every run that did not collide must be at rest within 1.0 s of the loss, and the
        // loss must cause no collision: a run whose twin without the loss collides too
        // (the frictionless robot already on its way into the wall) is not the loss's.
        let t = f.max_stop_time_s;
        out.push(FaultCheck {
            name:
                "link-loss: every run at rest within 1.0 s of the loss, no collision caused by it"
                    .into(),
            pass: f.stopped + f.collisions == f.runs
                && f.caused_collisions == 0
                && t.is_none_or(|t| t <= 1.0),
            detail: format!(
                concat!(
                    "{} of {} at rest, longest {} s after the loss; {} collisions, {} of them ",
                    "caused by the loss ({} before it; the others also in the run without it)"
                ),
                f.stopped,
                f.runs,
                t.map_or("-".into(), |t| format!("{t:.3}")),
                f.collisions,
                f.caused_collisions,
                f.collisions_before_onset
            ),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fault_run_the_campaign_could_not_produce_is_refused_by_field() {
        let good = FaultRun {
            collided: false,
            collided_before_onset: false,
            reached_goal: false,
            stopped: true,
            stop_time_s: Some(2.5),
            failure: None,
        };
        assert_eq!(good.check(30.0), Ok(()));
        let bad = |edit: fn(&mut FaultRun), path: &str| {
            let mut r = good.clone();
            edit(&mut r);
            assert_eq!(r.check(30.0).unwrap_err().path, path);
        };
        bad(|r| r.stop_time_s = Some(-1e300), ".stop_time_s");
        bad(|r| r.stop_time_s = Some(f64::NAN), ".stop_time_s");
        bad(|r| r.stop_time_s = Some(1e9), ".stop_time_s");
        bad(|r| r.stop_time_s = None, ".stop_time_s");
        bad(|r| r.collided = true, ".stopped");
        bad(|r| r.collided_before_onset = true, ".collided_before_onset");
        bad(|r| r.failure = Some("x\u{1b}[2J".into()), ".failure");
    }

    #[test]
    fn names_round_trip() {
        for f in ALL {
            assert_eq!(Fault::by_name(f.name()), Some(f));
        }
        assert_eq!(Fault::by_name("nope"), None);
    }
}
