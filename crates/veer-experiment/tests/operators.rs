//! The operators of the paper's experiment against their calibration targets: on the
//! paper's course (`course-fig4`), driving manually as the experiment's series do (after a
//! collision the operator starts again, up to the trial cap), on calibration seeds that
//! are not the experiment's (master seed [`CALIBRATION_MASTER_SEED`], not 2015).

use rayon::prelude::*;
use std::path::PathBuf;
use veer_experiment::protocol::{self, Course, Driver};
use veer_sim::operator::human::{self, HumanParams};
use veer_sim::scenario::Scenario;

/// The master seed of the calibration series (the experiment's is 2015).
const CALIBRATION_MASTER_SEED: u64 = 1;
/// The experiment's trial cap (`experiments/paper.toml`).
const MAX_TRIALS: u32 = 10;
/// Calibration series per operator in the test (modest: a few seconds in all).
const SEEDS: u32 = 60;

/// The calibration targets, from Table 2: every person collided in their one manual series,
/// 1 to 3 times (3, 2, 1, 3, 1, 2: 12 in 6 series). Each model person: 1 to 3 collisions
/// per series, a collision in most series (at least 60 %); the six means summing to about
/// the paper's 12. (The hard check, on the experiment's own seeds: 0.5-3.5 and at least
/// half the series.)
const MEAN_PER_SERIES: (f64, f64) = (1.0, 3.0);
const SHARE_WITH_COLLISION_MIN: f64 = 0.6;
const SUM_OF_MEANS: (f64, f64) = (10.0, 14.0);

fn course(name: &str) -> Course {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    Course::new(Scenario::load(&path).expect("shipped course loads"))
}

fn course_fig4() -> Course {
    course("course-fig4")
}

/// One operator's manual series on the course: mean collisions per series, share of series
/// with a collision, mean time of the last trial over series at the goal.
#[derive(Clone, Copy, Debug)]
struct Figures {
    collisions_per_series: f64,
    share_with_collision: f64,
    time_s: f64,
}

fn figures(course: &Course, driver: &Driver, seeds: u32, master: u64) -> Figures {
    let series: Vec<protocol::ManualSeries> = (0..seeds)
        .into_par_iter()
        .map(|s| protocol::manual_series(course, driver, s, MAX_TRIALS, master))
        .collect();
    let n = f64::from(seeds);
    let times: Vec<f64> = series.iter().filter_map(|s| s.time_to_goal_s()).collect();
    Figures {
        collisions_per_series: series
            .iter()
            .map(|s| f64::from(s.collisions()))
            .sum::<f64>()
            / n,
        share_with_collision: series.iter().filter(|s| s.collisions() > 0).count() as f64 / n,
        time_s: times.iter().sum::<f64>() / times.len().max(1) as f64,
    }
}

fn driver(name: &str) -> Driver {
    Driver::named(name).expect("built-in operator")
}

#[test]
fn the_table2_set_meets_its_calibration_targets_on_course_fig4() {
    let course = course_fig4();
    let mut sum = 0.0;
    let mut report = Vec::new();
    for name in human::PERSONS {
        let f = figures(&course, &driver(name), SEEDS, CALIBRATION_MASTER_SEED);
        report.push(format!("{name} {f:?}"));
        assert!(
            (MEAN_PER_SERIES.0..=MEAN_PER_SERIES.1).contains(&f.collisions_per_series),
            "{name}: {f:?}"
        );
        assert!(
            f.share_with_collision >= SHARE_WITH_COLLISION_MIN,
            "{name}: {f:?}"
        );
        sum += f.collisions_per_series;
    }
    assert!(
        (SUM_OF_MEANS.0..=SUM_OF_MEANS.1).contains(&sum),
        "sum {sum}: {report:?}"
    );
}

#[test]
fn the_table2_set_is_not_six_copies_in_speed() {
    // Their last-trial times spread over at least a second: some hurry, some do not.
    let course = course_fig4();
    let times: Vec<f64> = human::PERSONS
        .iter()
        .map(|n| figures(&course, &driver(n), 20, CALIBRATION_MASTER_SEED).time_s)
        .collect();
    let (lo, hi) = times
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &t| (l.min(t), h.max(t)));
    assert!(hi - lo >= 1.0, "{times:?}");
}

#[test]
fn the_skilled_to_unskilled_set_keeps_its_spread() {
    // The suite's, the benchmark's and the fault campaign's operators: the skilled end
    // seldom collides on course-fig4, the unskilled end nearly always.
    let course = course_fig4();
    let first = figures(&course, &driver("operator-1"), 20, CALIBRATION_MASTER_SEED);
    let last = figures(&course, &driver("operator-6"), 20, CALIBRATION_MASTER_SEED);
    assert!(first.share_with_collision <= 0.1, "{first:?}");
    assert!(last.share_with_collision >= 0.8, "{last:?}");
}

/// Calibration aid: prints every built-in operator's figures on `VEER_SEEDS` (default 40)
/// series of master seed `VEER_MASTER` (default the calibration's, 1); with
/// `VEER_CANDIDATES=FILE` (one JSON object of `HumanParams` fields a line) each candidate's
/// instead. `cargo test -p veer-experiment --test operators -- --ignored --nocapture`;
/// `VEER_MASTER=2015 VEER_SEEDS=50` gives the experiment's own series on course-fig4;
/// `VEER_COURSE=NAME` another shipped course.
#[test]
#[ignore]
fn print_candidates() {
    let course = course(&std::env::var("VEER_COURSE").unwrap_or_else(|_| "course-fig4".into()));
    let seeds: u32 = std::env::var("VEER_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let master: u64 = std::env::var("VEER_MASTER")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(CALIBRATION_MASTER_SEED);
    let Ok(file) = std::env::var("VEER_CANDIDATES") else {
        // Without candidates, the built-in sets under their own names (so with the
        // experiment's master seed, 2015, these are the experiment's own series).
        for name in human::PERSONS.iter().chain(&human::NAMES) {
            let f = figures(&course, &driver(name), seeds, master);
            println!(
                "{name}: {:.2} collisions per series, {:.0} % of series, last trial {:.2} s",
                f.collisions_per_series,
                100.0 * f.share_with_collision,
                f.time_s
            );
        }
        return;
    };
    let text = std::fs::read_to_string(file).expect("candidates file");
    let mut total = 0.0;
    for (i, line) in text
        .lines()
        .filter(|l| l.trim_start().starts_with('{'))
        .enumerate()
    {
        let params: HumanParams = serde_json::from_str(line).expect("candidate parses");
        let driver = Driver {
            name: format!("candidate-{}", i + 1),
            params,
        };
        let f = figures(&course, &driver, seeds, master);
        total += f.collisions_per_series;
        println!(
            "{}: {:.2} collisions per series, {:.0} % of series, last trial {:.2} s",
            driver.name,
            f.collisions_per_series,
            100.0 * f.share_with_collision,
            f.time_s
        );
    }
    println!("sum of means {total:.2}");
}
