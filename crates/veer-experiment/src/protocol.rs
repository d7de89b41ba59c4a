//! The experiment's protocol, after the paper's Experiments section.
//!
//! - Manual (case 1): a human-like operator drives with the assist off. A collision ends
//!   the trial and the operator starts again from the start with the next trial's seed,
//!   until a trial ends without a collision or the cap on trials is reached. The series
//!   records its collisions, its trials and the time of its last trial (the time Fig. 6
//!   plots), if that trial reached the goal.
//! - Assisted worst case (case 2): the on/off operator (forward force on, no steering,
//!   off at the goal); steering and braking are the assist's alone. One trial.
//! - Human assisted (not in the paper): the same human-like operator with the assist on.
//!
//! Randomness: every trial's seed is [`trial_seed`] of (master seed, course, operator,
//! seed index, trial), a fixed hash, and seeds both the operator's noise and the
//! simulator's sensor noise. The assisted runs use trial 0, as does the first manual trial:
//! common random numbers, so the comparison is paired. Jobs run in parallel (rayon) and are
//! collected in a fixed order, so results do not depend on the number of threads.

use indicatif::{ParallelProgressIterator, ProgressBar};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use veer_sim::episode::{self, Trajectory};
use veer_sim::operator::human::{Human, HumanParams};
use veer_sim::operator::{OnOff, Operator};
use veer_sim::robot::Layout;
use veer_sim::scenario::Scenario;
use veer_sim::sim::{Setup, Simulator};

/// One course, ready to run with the assist off or on.
#[derive(Clone, Debug)]
pub struct Course {
    /// Name, as in reports and seeds.
    pub name: String,
    /// The scenario, with the assist configured (its `assist` is used when on).
    pub scenario: Scenario,
    manual: Setup,
    assisted: Setup,
}

impl Course {
    /// A course from a scenario whose `assist` holds the laws to use when assisting.
    pub fn new(scenario: Scenario) -> Course {
        let mut s = scenario.clone();
        s.set_assist(false);
        let manual = s.setup.clone();
        s.set_assist(true);
        let assisted = s.setup.clone();
        Course {
            name: scenario.name.clone(),
            scenario,
            manual,
            assisted,
        }
    }

    /// The setup with the assist off (`false`) or on (`true`).
    pub fn setup(&self, assist: bool) -> &Setup {
        if assist { &self.assisted } else { &self.manual }
    }

    /// The course's centre line, m.
    pub fn path_m(&self) -> &[[f64; 2]] {
        &self.scenario.path_m
    }
}

/// A named human-like operator.
#[derive(Clone, Debug, PartialEq)]
pub struct Driver {
    /// Name (`operator-1` ...).
    pub name: String,
    /// Its parameters.
    pub params: HumanParams,
}

impl Driver {
    /// The built-in human-like operator called `name` (`veer_sim::operator::human::NAMES`).
    pub fn named(name: &str) -> Option<Driver> {
        veer_sim::operator::human::named(name).map(|params| Driver {
            name: name.to_string(),
            params,
        })
    }
}

/// Everything [`run`] needs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Courses, in report order.
    pub courses: Vec<Course>,
    /// Operators, in report order.
    pub drivers: Vec<Driver>,
    /// Repetitions per course and operator.
    pub seeds: u32,
    /// Cap on manual trials per series.
    pub max_trials: u32,
    /// Root of the seeds.
    pub master_seed: u64,
    /// On/off operator's force while on, N.
    pub on_off_force_n: f64,
    /// Whether to run the human-assisted mode too.
    pub human_assisted: bool,
}

impl Plan {
    /// The plan of `cfg` on `scenarios` (in the config's course order): each scenario gets
    /// the config's preset, each operator its built-in parameters.
    ///
    /// # Errors
    /// An unknown preset or operator, or a course a human-like operator cannot drive.
    pub fn from_config(
        cfg: &crate::config::ExperimentConfig,
        scenarios: Vec<Scenario>,
    ) -> Result<Plan, String> {
        cfg.validate()?;
        let courses = with_preset(scenarios, &cfg.preset, 1.0, 1.0)?;
        let drivers: Vec<Driver> = cfg
            .operators
            .iter()
            .map(|n| Driver::named(n).expect("validated"))
            .collect();
        for c in &courses {
            check_course(c, &drivers[0].params)?;
        }
        Ok(Plan {
            courses,
            drivers,
            seeds: cfg.seeds,
            max_trials: cfg.max_trials,
            master_seed: cfg.master_seed,
            on_off_force_n: cfg.on_off_force_n,
            human_assisted: cfg.human_assisted,
        })
    }
}

/// `scenarios` with every robot's sensors replaced by `layout`'s (each with the model of
/// the robot's first sensor, the course's `robot.sensor_model`); unchanged for `None`.
pub fn with_layout(mut scenarios: Vec<Scenario>, layout: Option<Layout>) -> Vec<Scenario> {
    if let Some(layout) = layout {
        for s in &mut scenarios {
            let robot = &mut s.setup.robot;
            let model = robot.sensors.first().map(|x| x.model).unwrap_or_default();
            robot.sensors = layout.sensors(model);
        }
    }
    scenarios
}

/// Courses from `scenarios` with preset `name`'s laws (scaled) on each.
///
/// # Errors
/// As `Scenario::use_preset`, naming the course.
pub fn with_preset(
    scenarios: Vec<Scenario>,
    name: &str,
    steer_scale: f64,
    brake_scale: f64,
) -> Result<Vec<Course>, String> {
    scenarios
        .into_iter()
        .map(|mut s| {
            s.use_preset(name, steer_scale, brake_scale)
                .map_err(|e| format!("course `{}`: {e}", s.name))?;
            Ok(Course::new(s))
        })
        .collect()
}

/// 64-bit finaliser of SplitMix64 (Steele, Lea, Flood 2014): a bijection that spreads
/// every input bit over the output.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// FNV-1a, 64 bit, of a name: stable across platforms and Rust versions (unlike
/// `std::hash`).
fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The seed of one trial: a fixed hash of the master seed, course name, operator name,
/// seed index and trial number. Changing any of them gives an unrelated seed; the same
/// inputs give the same seed on every machine.
///
/// # Example
/// ```
/// use veer_experiment::protocol::trial_seed;
/// let a = trial_seed(2015, "course-fig4", "operator-1", 0, 0);
/// assert_eq!(a, trial_seed(2015, "course-fig4", "operator-1", 0, 0));
/// assert_ne!(a, trial_seed(2015, "course-fig4", "operator-1", 0, 1));
/// assert_ne!(a, trial_seed(2015, "course-fig4", "operator-2", 0, 0));
/// ```
pub fn trial_seed(master: u64, course: &str, operator: &str, seed_index: u32, trial: u32) -> u64 {
    let mut h = mix(master);
    h = mix(h ^ fnv1a(course));
    h = mix(h ^ fnv1a(operator));
    h = mix(h ^ seed_index as u64);
    mix(h ^ ((trial as u64) << 32 | 0x5eed))
}

/// One trial, summarised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    /// Seed of the trial.
    pub seed: u64,
    /// Whether the centre of gravity reached the goal region.
    pub reached_goal: bool,
    /// Time of reaching the goal, s.
    pub time_to_goal_s: Option<f64>,
    /// Whether the footprint touched the world.
    pub collided: bool,
    /// Time of the first contact, s.
    pub collision_time_s: Option<f64>,
    /// Point of the first contact, world frame, m.
    pub collision_point_m: Option<[f64; 2]>,
    /// Length of the path driven by the centre of gravity, m.
    pub distance_m: f64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Mean over control steps of the assist's steering correction magnitude, rad (0 with
    /// the assist off).
    pub mean_abs_correction_rad: f64,
    /// Mean over control steps of the assist's braking force, N.
    pub mean_brake_n: f64,
    /// Smallest clearance between footprint and world, m (0 after a contact).
    pub min_clearance_m: Option<f64>,
    /// Share of control steps in which the assist noticeably changed the command (a
    /// correction over [`ACTIVE_CORRECTION_RAD`] or braking over [`ACTIVE_BRAKE_N`]).
    pub active_share: f64,
    /// Whether the run ended at rest (under 0.05 m/s) short of the goal, without a
    /// collision: the robot stopped, or was stopped, and stayed.
    pub stopped_short: bool,
    /// Time from the assist's first braking (over [`ACTIVE_BRAKE_N`]) of the moving robot
    /// (at [`MOVING_MPS`] or more) to its next rest (under [`REST_MPS`]), s; `None` if it
    /// never braked while moving or never came to rest after.
    pub brake_to_rest_s: Option<f64>,
    /// Share of control steps in which the command sent agrees with the operator's: the
    /// steering within [`AGREE_STEER_RAD`] and the force within [`AGREE_FORCE_N`] (1 with
    /// the assist off).
    pub agreement: f64,
    /// The centre of gravity every 0.1 s, world frame, m (for maps; not serialised).
    #[serde(skip)]
    pub track_m: Vec<[f64; 2]>,
    /// Why the simulator could not compute this trial ([`veer_sim::sim::SimFailure`]), if it
    /// could not: such a trial has no result, and the commands refuse to report one
    /// ([`first_failure`]). Not serialised.
    #[serde(skip)]
    pub failure: Option<String>,
}

/// The first trial among `drives` that the simulator could not compute, as an error
/// message naming `what` (course, operator, seed) and the failure.
///
/// # Errors
/// That message.
pub fn first_failure<'a>(
    drives: impl IntoIterator<Item = (String, &'a Drive)>,
) -> Result<(), String> {
    for (what, d) in drives {
        if let Some(f) = &d.failure {
            return Err(format!("{what}, seed {}: {f}", d.seed));
        }
    }
    Ok(())
}

/// A correction larger than this counts as the assist acting, rad (about half a degree).
pub const ACTIVE_CORRECTION_RAD: f64 = 0.01;
/// Braking larger than this counts as the assist acting, N.
pub const ACTIVE_BRAKE_N: f64 = 0.01;
/// Below this speed the robot is at rest, m/s.
pub const REST_MPS: f64 = 0.01;
/// At this speed or more the robot is moving, m/s.
pub const MOVING_MPS: f64 = 0.05;
/// A sent steering within this of the operator's agrees with it, rad (about 3 degrees).
pub const AGREE_STEER_RAD: f64 = 0.05;
/// A sent force within this of the operator's agrees with it, N (a tenth of a full push).
pub const AGREE_FORCE_N: f64 = 0.06;

/// Runs one trial on a fresh simulator.
pub fn drive(setup: &Setup, operator: &mut dyn Operator, seed: u64) -> Drive {
    let mut sim = Simulator::new(setup.clone());
    drive_on(&mut sim, operator, seed)
}

/// Runs one trial on `sim` from `reset(seed)` (the loop of `veer_sim::episode::run`,
/// without the recording, with the assist's effort summed).
pub fn drive_on(sim: &mut Simulator, operator: &mut dyn Operator, seed: u64) -> Drive {
    operator.reset(seed);
    sim.reset(seed);
    let dt = sim.setup().timing.control_dt_s;
    let every = ((0.1 / dt).round() as u64).max(1);
    let (mut steps, mut corr, mut brake, mut dist, mut active) = (0u64, 0.0, 0.0, 0.0, 0u64);
    let mut agree = 0u64;
    let (mut first_brake_s, mut brake_to_rest_s) = (None::<f64>, None::<f64>);
    let s0 = sim.observation().state;
    let mut last = [s0.x_m, s0.y_m];
    let mut track = vec![last];
    while !sim.observation().done {
        let cmd = operator.command(sim.observation());
        let o = sim.step(cmd);
        if let Some(a) = &o.assist {
            corr += a.correction_rad.abs();
            brake += a.brake_n;
            if a.correction_rad.abs() > ACTIVE_CORRECTION_RAD || a.brake_n > ACTIVE_BRAKE_N {
                active += 1;
            }
            if (a.steer_rad - cmd.steer_rad).abs() <= AGREE_STEER_RAD
                && (a.force_n - cmd.force_n).abs() <= AGREE_FORCE_N
            {
                agree += 1;
            }
            if a.brake_n > ACTIVE_BRAKE_N
                && o.state.ux_mps.abs() >= MOVING_MPS
                && first_brake_s.is_none()
            {
                first_brake_s = Some(o.t_s);
            }
        } else {
            agree += 1;
        }
        if let (Some(t0), None) = (first_brake_s, brake_to_rest_s)
            && o.state.ux_mps.abs() < REST_MPS
        {
            brake_to_rest_s = Some(o.t_s - t0);
        }
        let p = [o.state.x_m, o.state.y_m];
        dist += (p[0] - last[0]).hypot(p[1] - last[1]);
        last = p;
        steps += 1;
        if steps % every == 0 || o.done {
            track.push(p);
        }
    }
    let o = sim.observation();
    let per = |s: f64| if steps > 0 { s / steps as f64 } else { 0.0 };
    Drive {
        seed,
        reached_goal: o.goal_time_s.is_some(),
        time_to_goal_s: o.goal_time_s,
        collided: o.contact.is_some(),
        collision_time_s: o.contact.map(|c| c.t_s),
        collision_point_m: o.contact.map(|c| c.point_m),
        distance_m: dist,
        sim_time_s: o.t_s,
        mean_abs_correction_rad: per(corr),
        mean_brake_n: per(brake),
        min_clearance_m: if o.contact.is_some() {
            Some(0.0)
        } else {
            o.min_clearance_m.is_finite().then_some(o.min_clearance_m)
        },
        active_share: per(active as f64),
        stopped_short: o.goal_time_s.is_none()
            && o.contact.is_none()
            && o.state.ux_mps.abs() < 0.05,
        brake_to_rest_s,
        agreement: per(agree as f64),
        track_m: track,
        failure: sim.failure().map(ToString::to_string),
    }
}

/// The human-like driver for `params` on `course`.
///
/// # Panics
/// If the course has no centre line or the parameters are invalid: courses and operators
/// are checked when the plan is built ([`check_course`]).
pub fn human(params: &HumanParams, course: &Course) -> Human {
    Human::new(*params, course.path_m()).expect("checked when the plan was built")
}

/// Whether a human-like operator can drive `course` (it needs a centre line).
///
/// # Errors
/// The operator's message, naming the course.
pub fn check_course(course: &Course, params: &HumanParams) -> Result<(), String> {
    Human::new(*params, course.path_m())
        .map(|_| ())
        .map_err(|e| format!("course `{}`: {e}", course.name))
}

/// A manual series: the trials in order; every trial but possibly the last collided.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManualSeries {
    /// The trials.
    pub trials: Vec<Drive>,
}

impl ManualSeries {
    /// Collisions in the series.
    pub fn collisions(&self) -> u32 {
        self.trials.iter().filter(|d| d.collided).count() as u32
    }
    /// Whether the last trial reached the goal.
    pub fn reached_goal(&self) -> bool {
        self.trials.last().is_some_and(|d| d.reached_goal)
    }
    /// Time to goal of the last trial, s, if it reached the goal (Fig. 6's manual value).
    pub fn time_to_goal_s(&self) -> Option<f64> {
        self.trials.last().and_then(|d| d.time_to_goal_s)
    }
}

/// The manual protocol for one operator, course and seed index.
pub fn manual_series(
    course: &Course,
    driver: &Driver,
    seed_index: u32,
    max_trials: u32,
    master_seed: u64,
) -> ManualSeries {
    let mut sim = Simulator::new(course.setup(false).clone());
    let mut op = human(&driver.params, course);
    let mut trials = Vec::new();
    for trial in 0..max_trials {
        let seed = trial_seed(master_seed, &course.name, &driver.name, seed_index, trial);
        let d = drive_on(&mut sim, &mut op, seed);
        let again = d.collided;
        trials.push(d);
        if !again {
            break;
        }
    }
    ManualSeries { trials }
}

/// The assisted worst case: the on/off operator on `course` with the assist on.
pub fn on_off_trial(course: &Course, force_on_n: f64, seed: u64) -> Drive {
    let mut op = OnOff { force_on_n };
    drive(course.setup(true), &mut op, seed)
}

/// A human-like operator on `course` with the assist on.
pub fn human_assisted_trial(course: &Course, driver: &Driver, seed: u64) -> Drive {
    let mut op = human(&driver.params, course);
    drive(course.setup(true), &mut op, seed)
}

/// The results for one course, operator and seed index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Index into the plan's courses.
    pub course: usize,
    /// Index into the plan's drivers.
    pub driver: usize,
    /// Seed index, `0..seeds`.
    pub seed_index: u32,
    /// Case 1: manual series.
    pub manual: ManualSeries,
    /// Case 2: the on/off worst case with the assist.
    pub assisted: Drive,
    /// The human-like operator with the assist, if the plan asks for it.
    pub human_assisted: Option<Drive>,
}

/// The jobs of a plan in their fixed order: course, then operator, then seed index.
pub fn jobs(plan: &Plan) -> Vec<(usize, usize, u32)> {
    let mut v = Vec::new();
    for c in 0..plan.courses.len() {
        for d in 0..plan.drivers.len() {
            for s in 0..plan.seeds {
                v.push((c, d, s));
            }
        }
    }
    v
}

/// One cell of the plan: job `(course, driver, seed index)`.
pub fn cell(plan: &Plan, (c, d, s): (usize, usize, u32)) -> Cell {
    let course = &plan.courses[c];
    let driver = &plan.drivers[d];
    let seed0 = trial_seed(plan.master_seed, &course.name, &driver.name, s, 0);
    Cell {
        course: c,
        driver: d,
        seed_index: s,
        manual: manual_series(course, driver, s, plan.max_trials, plan.master_seed),
        assisted: on_off_trial(course, plan.on_off_force_n, seed0),
        human_assisted: plan
            .human_assisted
            .then(|| human_assisted_trial(course, driver, seed0)),
    }
}

/// Runs every cell of the plan in parallel on rayon's current pool, ticking `progress`
/// once per cell. The result is in [`jobs`] order and identical for any number of threads.
pub fn run(plan: &Plan, progress: &ProgressBar) -> Vec<Cell> {
    let never = std::sync::atomic::AtomicBool::new(false);
    run_until(plan, progress, &never).0
}

/// As [`run`], except that once `stop` is set no further cell starts (cells already
/// running finish). Returns the finished cells in [`jobs`] order, and whether every cell
/// finished.
pub fn run_until(
    plan: &Plan,
    progress: &ProgressBar,
    stop: &std::sync::atomic::AtomicBool,
) -> (Vec<Cell>, bool) {
    use std::sync::atomic::Ordering;
    let jobs = jobs(plan);
    progress.set_length(jobs.len() as u64);
    let cells: Vec<Option<Cell>> = jobs
        .par_iter()
        .progress_with(progress.clone())
        .map(|&(c, d, s)| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            Some(cell(plan, (c, d, s)))
        })
        .collect();
    let complete = cells.iter().all(Option::is_some);
    (cells.into_iter().flatten().collect(), complete)
}

/// The on/off worst case only, for every course, operator name and seed index, in
/// [`jobs`] order (used for the comparison presets and by the tuner).
pub fn run_on_off(
    courses: &[Course],
    operators: &[String],
    seeds: u32,
    master_seed: u64,
    force_on_n: f64,
) -> Vec<Drive> {
    let mut jobs = Vec::new();
    for c in 0..courses.len() {
        for o in operators {
            for s in 0..seeds {
                jobs.push((c, o.as_str(), s));
            }
        }
    }
    jobs.par_iter()
        .map(|&(c, o, s)| {
            let course = &courses[c];
            on_off_trial(
                course,
                force_on_n,
                trial_seed(master_seed, &course.name, o, s, 0),
            )
        })
        .collect()
}

/// A recorded trial (one row per control step), for Fig. 7-8: `assist` on or off, the
/// on/off operator if `driver` is `None`.
///
/// # Errors
/// The simulator's failure, if it could not compute the trial.
pub fn record(
    course: &Course,
    driver: Option<&Driver>,
    assist: bool,
    seed: u64,
) -> Result<Trajectory, veer_sim::sim::SimFailure> {
    let mut sim = Simulator::new(course.setup(assist).clone());
    let mut op: Box<dyn Operator> = match driver {
        Some(d) => Box::new(human(&d.params, course)),
        None => Box::new(OnOff::default()),
    };
    Ok(episode::run(&mut sim, op.as_mut(), seed, true)?
        .1
        .expect("recording was asked for"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_in_every_input() {
        let base = trial_seed(1, "a", "b", 0, 0);
        let others = [
            trial_seed(2, "a", "b", 0, 0),
            trial_seed(1, "c", "b", 0, 0),
            trial_seed(1, "a", "c", 0, 0),
            trial_seed(1, "a", "b", 1, 0),
            trial_seed(1, "a", "b", 0, 1),
            // names and numbers do not alias: course "ab" + operator "" is not "a" + "b"
            trial_seed(1, "ab", "", 0, 0),
        ];
        for o in others {
            assert_ne!(base, o);
        }
        // pinned: the hash is part of the results' reproducibility
        assert_eq!(mix(0), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn a_layout_replaces_every_robots_sensors_and_keeps_their_model() {
        let text = "name = \"t\"\n[robot.sensor_model]\nnear = \"clamp\"\n\
                    [world]\n[[world.walls]]\npoints = [[0, 1], [5, 1]]\n";
        let s = Scenario::parse(text, "t.toml", "t").unwrap();
        assert_eq!(s.setup.robot.sensors.len(), 4);
        let model = s.setup.robot.sensors[0].model;
        let same = with_layout(vec![s.clone()], None);
        assert_eq!(same[0].setup.robot.sensors, s.setup.robot.sensors);
        let fan = with_layout(vec![s], Some(Layout::PaperFan));
        let sensors = fan[0].setup.robot.sensors.clone();
        assert_eq!(sensors.len(), 15);
        assert!(sensors.iter().all(|x| x.model == model));
        // And the assist a preset then puts on it has a law slot for each.
        let courses = with_preset(fan, "recommended", 1.0, 1.0).unwrap();
        let assist = courses[0].setup(true).assist.as_ref().expect("assist on");
        assert_eq!(assist.len(), 15);
        assert_eq!(assist.sensor(14).map(|c| c.mount), Some(sensors[14].mount));
    }
}
