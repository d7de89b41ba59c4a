//! The experiment's results: aggregation per operator and course, `results.json` (keys
//! that scripts read are listed in `docs/experiment.md`), `runs.csv` (one row per trial)
//! and `report.md` (the paper's Table 2 and Fig. 6 beside ours, and Table 1's outcome).

pub use crate::check::Check;
use crate::check::count;
use crate::protocol::{Cell, Drive, Plan};
use crate::statistics::{Estimate, estimate, mean, mean_ci_bootstrap, ratio_of_means, wilson95};

/// Resamples and seed of the bootstrap intervals of mean collision counts.
const COUNT_BOOTSTRAP: (u32, u64) = (2000, 11);
use crate::suite::SuiteRow;
use serde::Serialize;
use std::fmt::Write as _;

/// The paper's numbers the experiment is compared with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Paper {
    /// Table 2, manual collisions of operators 1-6.
    pub table2_manual: [u32; 6],
    /// Table 2, collisions with the assist.
    pub table2_assisted: [u32; 6],
    /// Fig. 6, mean time to goal, manual (last trial), s.
    pub mean_time_manual_s: f64,
    /// Fig. 6, mean time to goal with the assist, s.
    pub mean_time_assisted_s: f64,
}

/// The paper's values (Table 2, Fig. 6 text).
pub const PAPER: Paper = Paper {
    table2_manual: [3, 2, 1, 3, 1, 2],
    table2_assisted: [0; 6],
    mean_time_manual_s: 9.42,
    mean_time_assisted_s: 10.12,
};

/// Manual series of one operator, aggregated.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ManualAgg {
    /// Mean collisions per series (Table 2's "Manual" per operator).
    pub collisions: f64,
    /// Its spread and t-interval (kept for scripts; the report uses `collisions_ci95`).
    pub collisions_estimate: Option<Estimate>,
    /// Percentile bootstrap 95 % interval of the mean collisions per series (never below
    /// zero, as the t-interval can be for counts).
    pub collisions_ci95: Option<[f64; 2]>,
    /// Series whose first trial collided (the runs the human + assist runs pair with: the
    /// same operator, course and seed).
    pub first_trial_collisions: u32,
    /// Collisions over all series.
    pub collisions_total: u32,
    /// Share of series with at least one collision.
    pub series_with_collision: f64,
    /// Its Wilson 95 % interval.
    pub series_with_collision_ci95: Option<[f64; 2]>,
    /// Mean trials per series.
    pub trials: f64,
    /// Mean time of the last trial over series that reached the goal, s (Fig. 6).
    pub time_to_goal_s: Option<f64>,
    /// Its spread and interval.
    pub time_estimate: Option<Estimate>,
    /// Share of series whose last trial reached the goal (below 1 only at the trial cap).
    pub goal_rate: f64,
    /// Series.
    pub runs: usize,
}

/// Assisted runs of one operator, aggregated.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AssistedAgg {
    /// Mean collisions per run (Table 2's "Proposed").
    pub collisions: f64,
    /// Collisions over all runs.
    pub collisions_total: u32,
    /// Wilson 95 % interval of the share of runs that collided.
    pub collisions_ci95: Option<[f64; 2]>,
    /// Mean time to goal over runs that reached it, s.
    pub time_to_goal_s: Option<f64>,
    /// Its spread and interval.
    pub time_estimate: Option<Estimate>,
    /// Share of runs that reached the goal.
    pub reached_goal: f64,
    /// Its Wilson 95 % interval.
    pub reached_goal_ci95: Option<[f64; 2]>,
    /// Whether every run reached the goal.
    pub all_reached_goal: bool,
    /// Mean |steering correction|, rad.
    pub mean_abs_correction_rad: f64,
    /// Mean braking force, N.
    pub mean_brake_n: f64,
    /// Smallest clearance over all runs, m.
    pub min_clearance_m: Option<f64>,
    /// Mean distance driven, m.
    pub distance_m: f64,
    /// Runs.
    pub runs: usize,
}

/// One operator's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OperatorAgg {
    /// Name.
    pub name: String,
    /// Case 1.
    pub manual: ManualAgg,
    /// Case 2, the on/off worst case.
    pub assisted: AssistedAgg,
    /// The human-like operator with the assist, if run.
    pub human_assisted: Option<AssistedAgg>,
}

/// One course's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CourseAgg {
    /// Course name.
    pub course: String,
    /// Per operator on this course.
    pub operators: Vec<OperatorAgg>,
    /// The on/off worst case on this course over every operator's seeds: one machine, so
    /// one aggregate (`runs` distinct seeds).
    pub on_off: AssistedAgg,
    /// Mean over operators of the manual time, s.
    pub mean_time_manual_s: f64,
    /// Mean over operators of the assisted time, s.
    pub mean_time_assisted_s: f64,
    /// Their ratio.
    pub time_ratio: f64,
}

/// The worst case with another preset (Table 1's), aggregated per course.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// Preset name.
    pub preset: String,
    /// Steering scale applied to the preset.
    pub steer_scale: f64,
    /// Braking scale applied (0: braking off).
    pub brake_scale: f64,
    /// Per course: name and aggregate.
    pub courses: Vec<(String, AssistedAgg)>,
}

/// Everything in `results.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Results {
    /// Format tag.
    pub schema: String,
    /// The assist preset of the main comparison.
    pub preset: String,
    /// Repetitions per course and operator.
    pub seeds: u32,
    /// Cap on manual trials.
    pub max_trials: u32,
    /// Master seed.
    pub master_seed: u64,
    /// Course names.
    pub courses: Vec<String>,
    /// Per operator, over all seeds and courses.
    pub operators: Vec<OperatorAgg>,
    /// Mean over operators of their mean manual (last-trial) time, s.
    pub mean_time_manual_s: f64,
    /// Mean over operators of their mean assisted (on/off) time, s.
    pub mean_time_assisted_s: f64,
    /// The course Table 2's claim is judged on: the paper's (`course-fig4`,
    /// [`crate::claim::PAPER_COURSE`]) if the plan has it; `None`: over every course.
    pub table2_course: Option<String>,
    /// Mean collisions per manual series over every operator and seed of that course (of
    /// every course without it).
    pub manual_collisions_per_series: f64,
    /// Its percentile bootstrap 95 % interval.
    pub manual_collisions_per_series_ci95: Option<[f64; 2]>,
    /// The paper's ratio (Fig. 6): mean on/off worst-case time over mean manual time (each
    /// series' last trial), over paired cells (both reached the goal).
    pub time_ratio: Option<f64>,
    /// Bootstrap 95 % interval of the ratio.
    pub time_ratio_ci95: Option<[f64; 2]>,
    /// Cells the ratio is over.
    pub time_ratio_pairs: usize,
    /// Not in the paper: the human-like operators' mean time with the assist over their own
    /// manual time (each series' first trial, the same seed), over cells where both reached
    /// the goal; `None` without human + assist runs.
    pub time_ratio_human_assisted: Option<f64>,
    /// Its bootstrap 95 % interval.
    pub time_ratio_human_assisted_ci95: Option<[f64; 2]>,
    /// Cells it is over.
    pub time_ratio_human_assisted_pairs: usize,
    /// Mean over operators of their human-assisted time, s.
    pub mean_time_human_assisted_s: Option<f64>,
    /// Per course.
    pub per_course: Vec<CourseAgg>,
    /// The paper's numbers.
    pub paper: Paper,
    /// Table 1 (and variants) in the worst case.
    pub comparisons: Vec<Comparison>,
    /// Checks of the paper's claim.
    pub checks: Vec<Check>,
    /// One line per claim of the paper, reproduced or not (`verdict`, set by the run).
    pub verdict: Vec<crate::claim::Claim>,
    /// The line after the verdict: the human + assist time ratio, which is not in the
    /// paper (`None` without such runs or without a verdict).
    pub beyond_the_paper: Option<String>,
    /// The course suite's measures for the main preset, per course and per course and
    /// operator (`docs/suite.md`); empty without the human-like operators assisted.
    pub suite: Vec<SuiteRow>,
    /// The suite's checks of an assist that does no harm, for the main preset, over the
    /// plan's suite courses (none if it has none, [`crate::suite::is_suite_course`]).
    pub suite_checks: Vec<Check>,
    /// The same plan with each preset of `beside`.
    pub beside: Vec<Beside>,
    /// The configuration's target, for the main preset (absent without `[target]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<crate::target::TargetReport>,
    /// The frontier of the paper's law over its scales (absent without `[frontier]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frontier: Option<crate::frontier::Frontier>,
}

/// Another preset on the same plan (courses, operators, seeds), beside the main one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Beside {
    /// Preset name as given (`recommended` stays `recommended`).
    pub preset: String,
    /// The preset it stands for.
    pub resolves_to: String,
    /// On/off worst case: collisions over all runs, and runs.
    pub on_off_collisions: usize,
    /// On/off runs that reached the goal.
    pub on_off_reached: usize,
    /// Runs per mode.
    pub runs: usize,
    /// Human-like operators with the assist: collisions (against `manual_collisions` of
    /// the same first trials).
    pub assisted_collisions: usize,
    /// Manual first trials that collided.
    pub manual_collisions: usize,
    /// Time ratio of the on/off worst case over manual (as the main comparison's).
    pub time_ratio: Option<f64>,
    /// Per course and per course and operator.
    pub suite: Vec<SuiteRow>,
    /// The suite's checks.
    pub checks: Vec<Check>,
    /// The configuration's target, for this preset (absent without `[target]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<crate::target::TargetReport>,
}

impl Beside {
    /// Summarises a plan run with preset `name`.
    pub fn of(name: &str, plan: &Plan, cells: &[Cell]) -> Beside {
        let pairs: Vec<(f64, f64)> = cells
            .iter()
            .filter_map(|c| Some((c.assisted.time_to_goal_s?, c.manual.time_to_goal_s()?)))
            .collect();
        let (suite, checks) = crate::suite::measure(plan, cells);
        let firsts = cells.iter().filter_map(|c| c.manual.trials.first());
        Beside {
            preset: name.into(),
            resolves_to: veer_presets::by_name(name).map_or(name.into(), |p| p.name.into()),
            on_off_collisions: cells.iter().filter(|c| c.assisted.collided).count(),
            on_off_reached: cells.iter().filter(|c| c.assisted.reached_goal).count(),
            runs: cells.len(),
            assisted_collisions: cells
                .iter()
                .filter(|c| c.human_assisted.as_ref().is_some_and(|d| d.collided))
                .count(),
            manual_collisions: firsts.filter(|d| d.collided).count(),
            time_ratio: ratio_of_means(&pairs, 0, 0).map(|r| r.0),
            suite,
            checks,
            target: None,
        }
    }
}

fn manual_agg<'a>(cells: impl Iterator<Item = &'a Cell>) -> ManualAgg {
    let cells: Vec<&Cell> = cells.collect();
    let coll: Vec<f64> = cells.iter().map(|c| c.manual.collisions() as f64).collect();
    let times: Vec<f64> = cells
        .iter()
        .filter_map(|c| c.manual.time_to_goal_s())
        .collect();
    let trials: Vec<f64> = cells.iter().map(|c| c.manual.trials.len() as f64).collect();
    let n = cells.len().max(1) as f64;
    let te = estimate(&times);
    let with = cells.iter().filter(|c| c.manual.collisions() > 0).count();
    ManualAgg {
        collisions: mean(&coll),
        collisions_estimate: estimate(&coll),
        collisions_ci95: mean_ci_bootstrap(&coll, COUNT_BOOTSTRAP.0, COUNT_BOOTSTRAP.1),
        first_trial_collisions: cells
            .iter()
            .filter(|c| c.manual.trials.first().is_some_and(|d| d.collided))
            .count() as u32,
        collisions_total: cells.iter().map(|c| c.manual.collisions()).sum(),
        series_with_collision: with as f64 / n,
        series_with_collision_ci95: wilson95(with, cells.len()),
        trials: mean(&trials),
        time_to_goal_s: te.map(|e| e.mean),
        time_estimate: te,
        goal_rate: cells.iter().filter(|c| c.manual.reached_goal()).count() as f64 / n,
        runs: cells.len(),
    }
}

/// Aggregates runs with the assist on.
pub fn assisted_agg<'a>(drives: impl Iterator<Item = &'a Drive>) -> AssistedAgg {
    let d: Vec<&Drive> = drives.collect();
    let n = d.len().max(1) as f64;
    let times: Vec<f64> = d.iter().filter_map(|x| x.time_to_goal_s).collect();
    let te = estimate(&times);
    let f = |g: fn(&Drive) -> f64| mean(&d.iter().map(|x| g(x)).collect::<Vec<_>>());
    let (collided, reached) = (
        d.iter().filter(|x| x.collided).count(),
        d.iter().filter(|x| x.reached_goal).count(),
    );
    AssistedAgg {
        collisions: collided as f64 / n,
        collisions_total: collided as u32,
        collisions_ci95: wilson95(collided, d.len()),
        time_to_goal_s: te.map(|e| e.mean),
        time_estimate: te,
        reached_goal: reached as f64 / n,
        reached_goal_ci95: wilson95(reached, d.len()),
        all_reached_goal: d.iter().all(|x| x.reached_goal),
        mean_abs_correction_rad: f(|x| x.mean_abs_correction_rad),
        mean_brake_n: f(|x| x.mean_brake_n),
        min_clearance_m: d
            .iter()
            .filter_map(|x| x.min_clearance_m)
            .min_by(f64::total_cmp),
        distance_m: f(|x| x.distance_m),
        runs: d.len(),
    }
}

fn operator_aggs(plan: &Plan, cells: &[Cell], course: Option<usize>) -> Vec<OperatorAgg> {
    plan.drivers
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let mine = || {
                cells
                    .iter()
                    .filter(move |c| c.driver == i && course.is_none_or(|k| c.course == k))
            };
            OperatorAgg {
                name: d.name.clone(),
                manual: manual_agg(mine()),
                assisted: assisted_agg(mine().map(|c| &c.assisted)),
                human_assisted: plan
                    .human_assisted
                    .then(|| assisted_agg(mine().filter_map(|c| c.human_assisted.as_ref()))),
            }
        })
        .collect()
}

fn mean_of(ops: &[OperatorAgg], f: impl Fn(&OperatorAgg) -> Option<f64>) -> f64 {
    mean(&ops.iter().filter_map(f).collect::<Vec<_>>())
}

/// Builds the results from the cells of [`crate::protocol::run`] and the comparison runs.
pub fn results(
    plan: &Plan,
    preset: &str,
    cells: &[Cell],
    comparisons: Vec<Comparison>,
    bootstrap: (u32, u64),
) -> Results {
    let operators = operator_aggs(plan, cells, None);
    let per_course: Vec<CourseAgg> = plan
        .courses
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let ops = operator_aggs(plan, cells, Some(k));
            let m = mean_of(&ops, |o| o.manual.time_to_goal_s);
            let a = mean_of(&ops, |o| o.assisted.time_to_goal_s);
            CourseAgg {
                course: c.name.clone(),
                on_off: assisted_agg(cells.iter().filter(|x| x.course == k).map(|x| &x.assisted)),
                operators: ops,
                mean_time_manual_s: m,
                mean_time_assisted_s: a,
                time_ratio: a / m,
            }
        })
        .collect();
    let pairs: Vec<(f64, f64)> = cells
        .iter()
        .filter_map(|c| Some((c.assisted.time_to_goal_s?, c.manual.time_to_goal_s()?)))
        .collect();
    let ratio = ratio_of_means(&pairs, bootstrap.0, bootstrap.1);
    // The cells the ratio leaves out (one side never at the goal), per course.
    let left_out: Vec<(String, usize, usize)> = plan
        .courses
        .iter()
        .enumerate()
        .map(|(k, course)| {
            let mine = cells.iter().filter(|c| c.course == k);
            let (n, out) = mine.fold((0, 0), |(n, out), c| {
                let paired =
                    c.assisted.time_to_goal_s.is_some() && c.manual.time_to_goal_s().is_some();
                (n + 1, out + usize::from(!paired))
            });
            (course.name.clone(), out, n)
        })
        .filter(|(_, out, _)| *out > 0)
        .collect();
    let mean_time_manual_s = mean_of(&operators, |o| o.manual.time_to_goal_s);
    let mean_time_assisted_s = mean_of(&operators, |o| o.assisted.time_to_goal_s);
    let mean_time_human_assisted_s = plan.human_assisted.then(|| {
        mean_of(&operators, |o| {
            o.human_assisted.as_ref().and_then(|h| h.time_to_goal_s)
        })
    });
    let paper_course = plan
        .courses
        .iter()
        .position(|c| c.name == crate::claim::PAPER_COURSE);
    let table2_ops = paper_course.map_or(&operators, |k| &per_course[k].operators);
    let checks = checks(
        &operators,
        table2_ops,
        paper_course.map(|k| plan.courses[k].name.as_str()),
        ratio,
        pairs.len(),
        &left_out,
    );
    let per_series: Vec<f64> = cells
        .iter()
        .filter(|c| paper_course.is_none_or(|k| c.course == k))
        .map(|c| f64::from(c.manual.collisions()))
        .collect();
    let human_pairs: Vec<(f64, f64)> = cells
        .iter()
        .filter_map(|c| {
            Some((
                c.human_assisted.as_ref()?.time_to_goal_s?,
                c.manual.trials.first()?.time_to_goal_s?,
            ))
        })
        .collect();
    let human_ratio = plan
        .human_assisted
        .then(|| ratio_of_means(&human_pairs, bootstrap.0, bootstrap.1))
        .flatten();
    let (suite, suite_checks) = if plan.human_assisted {
        crate::suite::measure(plan, cells)
    } else {
        (Vec::new(), Vec::new())
    };
    Results {
        schema: "veer-experiment/1".into(),
        preset: preset.into(),
        seeds: plan.seeds,
        max_trials: plan.max_trials,
        master_seed: plan.master_seed,
        courses: plan.courses.iter().map(|c| c.name.clone()).collect(),
        operators,
        mean_time_manual_s,
        mean_time_assisted_s,
        table2_course: paper_course.map(|k| plan.courses[k].name.clone()),
        manual_collisions_per_series: mean(&per_series),
        manual_collisions_per_series_ci95: mean_ci_bootstrap(
            &per_series,
            COUNT_BOOTSTRAP.0,
            COUNT_BOOTSTRAP.1,
        ),
        time_ratio: ratio.map(|r| r.0),
        time_ratio_ci95: ratio.map(|r| r.1),
        time_ratio_pairs: pairs.len(),
        time_ratio_human_assisted: human_ratio.map(|r| r.0),
        time_ratio_human_assisted_ci95: human_ratio.map(|r| r.1),
        time_ratio_human_assisted_pairs: human_pairs.len(),
        mean_time_human_assisted_s,
        per_course,
        paper: PAPER,
        comparisons,
        checks,
        verdict: Vec::new(),
        beyond_the_paper: None,
        suite,
        suite_checks,
        beside: Vec::new(),
        target: None,
        frontier: None,
    }
}

/// A Wilson interval as percentages.
fn pct(ci: Option<[f64; 2]>) -> String {
    ci.map_or("-".into(), |c| {
        format!("{:.1}-{:.1} %", 100.0 * c[0], 100.0 * c[1])
    })
}

/// The report's section on which courses each preset of the paper's law was tuned on, with
/// its on/off time ratio on this experiment's courses.
pub fn tuned_on_markdown(r: &Results) -> String {
    let mut s = String::from(
        "## Presets and the courses they were tuned on\n\n\
         | preset | tuned on | on/off collisions | on/off time ratio (95 % CI) |\n\
         |---|---|---|---|\n",
    );
    let on_off: u32 = r.per_course.iter().map(|c| c.on_off.collisions_total).sum();
    let runs: usize = r.per_course.iter().map(|c| c.on_off.runs).sum();
    let _ = writeln!(
        s,
        "| `{}` (main) | {} | {on_off} / {runs} | {} |",
        r.preset,
        crate::frontier::tuned_on(&r.preset),
        match (r.time_ratio, r.time_ratio_ci95) {
            (Some(x), Some(c)) => format!("{x:.3} ({:.3}-{:.3})", c[0], c[1]),
            (Some(x), None) => format!("{x:.3}"),
            _ => "-".into(),
        }
    );
    for b in &r.beside {
        let _ = writeln!(
            s,
            "| `{}` (beside) | {} | {} / {} | {} |",
            b.preset,
            crate::frontier::tuned_on(&b.preset),
            b.on_off_collisions,
            b.runs,
            crate::frontier::opt(b.time_ratio, 3)
        );
    }
    let _ = writeln!(
        s,
        "\nThe courses here ({}) are in neither tuning set.",
        r.courses.join(", ")
    );
    if let Some(b) = r.beside.iter().find(|b| b.resolves_to == "veer-calibrated") {
        let _ = writeln!(
            s,
            "`veer-calibrated` brakes more (its braking gains are {:.1} times \
             `paper-fig4-tuned`'s) because it was tuned on building geometry: a 0.50 m \
             corridor, a 90 degree corner, pillars, an opening and a T-junction, where braking \
             is what keeps the robot off the walls; on these courses that costs it time (on/off \
             ratio {}).",
            1.0 / veer_presets::FIG4_BRAKE_SCALE,
            crate::frontier::opt(b.time_ratio, 3)
        );
    }
    s.push('\n');
    s
}

/// The paper's time ratio (Fig. 6): assisted over manual.
pub fn paper_time_ratio() -> f64 {
    PAPER.mean_time_assisted_s / PAPER.mean_time_manual_s
}

/// The experiment's checks. `table2_ops` are the operators on the course Table 2's claim
/// is judged on (`table2_course`; every course if `None`), `pairs` is the number of cells
/// the time ratio is over, and `left_out` lists per course the cells it leaves out (the
/// assisted or the manual run never reached the goal) and the course's cells.
fn checks(
    ops: &[OperatorAgg],
    table2_ops: &[OperatorAgg],
    table2_course: Option<&str>,
    ratio: Option<(f64, [f64; 2])>,
    pairs: usize,
    left_out: &[(String, usize, usize)],
) -> Vec<Check> {
    let coll: u32 = ops.iter().map(|o| o.assisted.collisions_total).sum();
    let runs: usize = ops.iter().map(|o| o.assisted.runs).sum();
    let all_goal = ops.iter().all(|o| o.assisted.all_reached_goal);
    let min_share = crate::claim::SERIES_WITH_COLLISION_MIN;
    let per_op: Vec<String> = table2_ops
        .iter()
        .map(|o| {
            format!(
                "{} {:.2} per series, {:.0} % of series",
                o.name,
                o.manual.collisions,
                100.0 * o.manual.series_with_collision
            )
        })
        .collect();
    let all_collide = table2_ops
        .iter()
        .all(|o| o.manual.series_with_collision >= min_share);
    let r = ratio.map_or(f64::NAN, |x| x.0);
    let ci = ratio.map(|x| x.1);
    let paper = paper_time_ratio();
    // The paper's claims are judged only on a plan that drives the paper's course; a
    // plan without it (the course suite, the building set) has checks of its own.
    let claim = |items: usize, name: String, pass: bool, detail: String| {
        if table2_course.is_some() {
            Check::over(items, name, pass, detail)
        } else {
            Check::not_applicable(
                name,
                format!(
                    "the plan does not drive the paper's course `{}`",
                    crate::claim::PAPER_COURSE
                ),
            )
        }
    };
    let mut v = vec![
        claim(
            runs,
            "assisted worst case: no collision".into(),
            coll == 0,
            format!(
                "{} in {runs} on/off runs (distinct seeds; Wilson 95 % interval of the rate {})",
                count(coll as usize, "collision"),
                pct(wilson95(coll as usize, runs))
            ),
        ),
        claim(
            runs,
            "assisted worst case: every run reaches the goal".into(),
            all_goal,
            {
                let at: usize = ops
                    .iter()
                    .map(|o| (o.assisted.reached_goal * o.assisted.runs as f64).round() as usize)
                    .sum();
                format!(
                    "{at} of {runs} on/off runs at the goal (Wilson 95 % interval {})",
                    pct(wilson95(at, runs))
                )
            },
        ),
        claim(
            table2_ops.len(),
            format!(
                "manual: every operator collides, in at least {:.0} % of its series on {} \
                 (Table 2: every one of the paper's six did)",
                100.0 * min_share,
                table2_course.map_or("every course".to_string(), |c| format!("`{c}`"))
            ),
            all_collide,
            per_op.join(", "),
        ),
        claim(
            runs,
            format!(
                "time ratio, on/off worst case over manual last trial (the paper's Fig. 6 \
                 ratio, {paper:.3}): our 95 % interval inside {:.2}-{:.2}",
                crate::claim::TIME_RATIO_BAND[0],
                crate::claim::TIME_RATIO_BAND[1]
            ),
            ci.is_some_and(crate::claim::within_time_band),
            format!(
                "{r:.3} (bootstrap 95 % CI {}; {} the paper's {paper:.3}) over {} where both \
                 reached the goal; left out, one of the two never at the goal: {}",
                ci.map_or("-".into(), |c| format!("{:.3}-{:.3}", c[0], c[1])),
                if ci.is_some_and(|c| c[0] <= paper && paper <= c[1]) {
                    "holds"
                } else {
                    "does not hold"
                },
                count(pairs, "cell"),
                if left_out.is_empty() {
                    "none".to_string()
                } else {
                    left_out
                        .iter()
                        .map(|(c, out, n)| format!("{c} {out} of {n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            ),
        ),
    ];
    if ops.iter().all(|o| o.human_assisted.is_some()) {
        let worse: Vec<String> = ops
            .iter()
            .filter_map(|o| {
                let h = o.human_assisted.as_ref()?;
                (h.collisions_total > o.manual.first_trial_collisions).then(|| {
                    format!(
                        "{} {} vs {}",
                        o.name, h.collisions_total, o.manual.first_trial_collisions
                    )
                })
            })
            .collect();
        let (h, m): (u32, u32) = ops.iter().fold((0, 0), |(h, m), o| {
            let hc = o.human_assisted.as_ref().map_or(0, |x| x.collisions_total);
            (h + hc, m + o.manual.first_trial_collisions)
        });
        let runs: usize = ops
            .iter()
            .filter_map(|o| o.human_assisted.as_ref().map(|x| x.runs))
            .sum();
        v.push(Check::over(
            runs,
            "human + assist (not in the paper): no operator collides more often with the assist \
             than in the first manual trial of the same seeds",
            worse.is_empty(),
            format!(
                "{} with the assist vs {} manually over all operators; more with the assist: {}",
                count(h as usize, "collision"),
                m,
                if worse.is_empty() {
                    "none".to_string()
                } else {
                    worse.join(", ")
                }
            ),
        ));
    }
    v
}

/// One row per trial: course, operator, seed index, mode, trial and the trial's summary.
pub fn runs_csv(plan: &Plan, cells: &[Cell]) -> String {
    let mut out = String::from(
        "course,operator,seed_index,mode,trial,seed,reached_goal,time_to_goal_s,collided,\
         collision_time_s,collision_x_m,collision_y_m,distance_m,mean_abs_correction_rad,\
         mean_brake_n,min_clearance_m,active_share,stopped_short\n",
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    let mut row = |c: &Cell, mode: &str, trial: usize, d: &Drive| {
        writeln!(
            out,
            "{},{},{},{mode},{trial},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            plan.courses[c.course].name,
            plan.drivers[c.driver].name,
            c.seed_index,
            d.seed,
            d.reached_goal,
            opt(d.time_to_goal_s),
            d.collided,
            opt(d.collision_time_s),
            opt(d.collision_point_m.map(|p| p[0])),
            opt(d.collision_point_m.map(|p| p[1])),
            d.distance_m,
            d.mean_abs_correction_rad,
            d.mean_brake_n,
            opt(d.min_clearance_m),
            d.active_share,
            d.stopped_short,
        )
        .expect("write to String");
    };
    for c in cells {
        for (t, d) in c.manual.trials.iter().enumerate() {
            row(c, "manual", t, d);
        }
        row(c, "assisted-on-off", 0, &c.assisted);
        if let Some(h) = &c.human_assisted {
            row(c, "assisted-human", 0, h);
        }
    }
    out
}

fn opt_s(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2}"))
}

fn ci(e: &Option<Estimate>) -> String {
    e.map_or("-".into(), |e| format!("{:.2}-{:.2}", e.ci95[0], e.ci95[1]))
}

/// Extra text for the report: Table 1's evidence, the preset's laws, the run's settings.
#[derive(Clone, Debug, Default)]
pub struct Notes {
    /// A paragraph on Table 1's gains in SI units (numbers by hand from the laws).
    pub table1: String,
    /// A description of the preset used.
    pub preset: String,
    /// Anything else (seeds, run time).
    pub run: String,
}

/// Checks as a markdown list, `- [pass] name: detail` (`FAIL`, `not applicable`).
fn check_lines(w: &mut String, checks: &[Check]) {
    for c in checks {
        let _ = writeln!(w, "- {}", c.line());
    }
}

/// `report.md`.
pub fn markdown(r: &Results, notes: &Notes) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "# The paper's experiment in simulation\n");
    let _ = writeln!(w, "## Verdict\n");
    for c in &r.verdict {
        let _ = writeln!(w, "- {}", c.line());
    }
    if let Some(l) = &r.beyond_the_paper {
        let _ = writeln!(w, "\n{l}");
    }
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "Preset `{}`; {} courses ({}); {} operators; {} seeds per course and operator; \
         manual trials capped at {}; master seed {}. {}\n",
        r.preset,
        r.courses.len(),
        r.courses.join(", "),
        r.operators.len(),
        r.seeds,
        r.max_trials,
        r.master_seed,
        notes.run
    );
    let _ = writeln!(w, "## Checks\n");
    check_lines(w, &r.checks);
    let _ = writeln!(w, "\n## Table 2: collisions per operator\n");
    let _ = writeln!(
        w,
        "Paper: one series per operator on one course. Here: mean collisions per series \
         over {} seeds x {} courses, with a percentile bootstrap 95 % interval (counts: it \
         never goes below zero), and the share of series with a collision, with a Wilson 95 % \
         interval. The paper's operator numbers are people; ours are model operators \
         (docs/experiment.md), so row k is not the paper's operator k. The paper's assisted column is the on/off worst case, which does not depend \
         on the operator: it is given once per course below.\n",
        r.seeds,
        r.courses.len()
    );
    let _ = writeln!(
        w,
        "| operator | paper manual | paper assisted | manual (mean per series) | 95 % CI | series with a collision | 95 % CI | mean trials |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|");
    for (i, o) in r.operators.iter().enumerate() {
        let _ = writeln!(
            w,
            "| {} | {} | {} | {:.2} | {} | {:.0} % | {} | {:.2} |",
            o.name,
            r.paper
                .table2_manual
                .get(i)
                .map_or("-".into(), |v| v.to_string()),
            r.paper
                .table2_assisted
                .get(i)
                .map_or("-".into(), |v| v.to_string()),
            o.manual.collisions,
            o.manual
                .collisions_ci95
                .map_or("-".into(), |c| format!("{:.2}-{:.2}", c[0], c[1])),
            100.0 * o.manual.series_with_collision,
            pct(o.manual.series_with_collision_ci95),
            o.manual.trials,
        );
    }
    if let Some(c) = r
        .table2_course
        .as_ref()
        .and_then(|n| r.per_course.iter().find(|c| &c.course == n))
    {
        let _ = writeln!(
            w,
            "\nOn `{}`, the paper's course, where the verdict's claim (a) is judged:\n\n\
             | operator | manual (mean per series) | 95 % CI | series with a collision | 95 % CI |\n\
             |---|---|---|---|---|",
            c.course
        );
        for o in &c.operators {
            let _ = writeln!(
                w,
                "| {} | {:.2} | {} | {:.0} % | {} |",
                o.name,
                o.manual.collisions,
                o.manual
                    .collisions_ci95
                    .map_or("-".into(), |c| format!("{:.2}-{:.2}", c[0], c[1])),
                100.0 * o.manual.series_with_collision,
                pct(o.manual.series_with_collision_ci95),
            );
        }
    }
    let _ = writeln!(w, "\n### The on/off worst case, per course\n");
    let _ = writeln!(
        w,
        "The paper's worst case: forward full on, no steering, the assist alone keeps the \
         robot off the walls. The machine is the same whichever operator's seeds it runs on, \
         so each course has one row; `runs` are distinct seeds. Rates with Wilson 95 % \
         intervals, the time with a t-interval.\n"
    );
    let _ = writeln!(
        w,
        "| course | runs | collisions | 95 % CI of the rate | at the goal | 95 % CI | mean time (s) | 95 % CI |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|");
    for c in &r.per_course {
        let a = &c.on_off;
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            c.course,
            a.runs,
            a.collisions_total,
            pct(a.collisions_ci95),
            (a.reached_goal * a.runs as f64).round(),
            pct(a.reached_goal_ci95),
            opt_s(a.time_to_goal_s),
            ci(&a.time_estimate),
        );
    }
    if r.operators.iter().all(|o| o.human_assisted.is_some()) {
        let _ = writeln!(w, "\n### Human-like operators with the assist\n");
        let _ = writeln!(
            w,
            "Not in the paper: each model operator drives once more with the assist on, on \
             the seed of its first manual trial, so the two runs meet the same noise. This is \
             the case a person on a robot is in: the assist beside a driver who steers. The \
             check (above) asks that no operator collide more often with the assist than in \
             those first manual trials. Rates with Wilson 95 % intervals.\n"
        );
        let _ = writeln!(
            w,
            "| operator | runs | manual first trials: collisions | 95 % CI | with the assist: collisions | 95 % CI | at the goal | time with the assist (s) |"
        );
        let _ = writeln!(w, "|---|---|---|---|---|---|---|---|");
        for o in &r.operators {
            let Some(h) = &o.human_assisted else { continue };
            let _ = writeln!(
                w,
                "| {} | {} | {} | {} | {} | {} | {:.0} % | {} |",
                o.name,
                h.runs,
                o.manual.first_trial_collisions,
                pct(wilson95(
                    o.manual.first_trial_collisions as usize,
                    o.manual.runs
                )),
                h.collisions_total,
                pct(h.collisions_ci95),
                100.0 * h.reached_goal,
                opt_s(h.time_to_goal_s),
            );
        }
    }
    let _ = writeln!(w, "\n## Fig. 6: time to goal\n");
    let _ = writeln!(
        w,
        "Manual: the last (successful) trial of each series, as in Fig. 6. Assisted: the \
         on/off worst case on this operator's seeds (the same machine in every row; the rows \
         differ only in seeds). Means over seeds and courses, s, with 95 % t-intervals.\n"
    );
    let _ = writeln!(
        w,
        "| operator | manual | 95 % CI | assisted on/off | 95 % CI | human + assist | reached goal (on/off) |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|");
    for o in &r.operators {
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {:.0} % |",
            o.name,
            opt_s(o.manual.time_to_goal_s),
            ci(&o.manual.time_estimate),
            opt_s(o.assisted.time_to_goal_s),
            ci(&o.assisted.time_estimate),
            opt_s(o.human_assisted.as_ref().and_then(|h| h.time_to_goal_s)),
            100.0 * o.assisted.reached_goal,
        );
    }
    let _ = writeln!(
        w,
        "\n| | paper | ours |\n|---|---|---|\n| mean time, manual (s) | {:.2} | {:.2} |\n| mean time, assisted on/off (s) | {:.2} | {:.2} |\n| ratio, on/off worst case / manual last trial (the paper's) | {:.3} | {} |",
        r.paper.mean_time_manual_s,
        r.mean_time_manual_s,
        r.paper.mean_time_assisted_s,
        r.mean_time_assisted_s,
        r.paper.mean_time_assisted_s / r.paper.mean_time_manual_s,
        match (r.time_ratio, r.time_ratio_ci95) {
            (Some(x), Some(c)) => format!("{x:.3} (bootstrap 95 % CI {:.3}-{:.3})", c[0], c[1]),
            _ => "-".into(),
        }
    );
    if let Some(h) = r.mean_time_human_assisted_s {
        let _ = writeln!(
            w,
            "| mean time, human + assist (s) | not in the paper | {h:.2} |"
        );
    }
    if let Some(x) = r.time_ratio_human_assisted {
        let _ = writeln!(
            w,
            "| ratio, human + assist / the same operators' manual first trial | not in the paper | {x:.3} (bootstrap 95 % CI {}) |",
            r.time_ratio_human_assisted_ci95
                .map_or("-".into(), |c| format!("{:.3}-{:.3}", c[0], c[1]))
        );
    }
    let _ = writeln!(w, "\n### Per course\n");
    let _ = writeln!(
        w,
        "| course | manual time (s) | on/off time (s) | ratio on/off / manual | manual collisions per series | on/off collisions |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|");
    for c in &r.per_course {
        let mc = mean(
            &c.operators
                .iter()
                .map(|o| o.manual.collisions)
                .collect::<Vec<_>>(),
        );
        let ac: u32 = c
            .operators
            .iter()
            .map(|o| o.assisted.collisions_total)
            .sum();
        let _ = writeln!(
            w,
            "| {} | {:.2} | {:.2} | {:.3} | {:.2} | {} |",
            c.course, c.mean_time_manual_s, c.mean_time_assisted_s, c.time_ratio, mc, ac
        );
    }
    let _ = writeln!(w, "\n## Table 1's gains\n\n{}\n", notes.table1);
    let _ = writeln!(
        w,
        "| preset | steer x | brake x | course | runs | collisions | reached goal | mean distance (m) | mean time (s) | mean brake (N) |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|---|");
    for c in &r.comparisons {
        for (name, a) in &c.courses {
            let _ = writeln!(
                w,
                "| {} | {} | {} | {} | {} | {} | {:.0} % | {:.2} | {} | {:.3} |",
                c.preset,
                c.steer_scale,
                c.brake_scale,
                name,
                a.runs,
                a.collisions_total,
                100.0 * a.reached_goal,
                a.distance_m,
                opt_s(a.time_to_goal_s),
                a.mean_brake_n
            );
        }
    }
    if !r.suite.is_empty() {
        let _ = writeln!(
            w,
            "\n## Per course: `{}`\n\nManual: each series' first trial; assisted: the same \
             operator and seed with the assist; on/off: the worst case. `straight line`: \
             whether the footprint carried straight from the start, at its heading or along \
             the centre line's, reaches the goal (only there can side sensors alone bring the \
             on/off robot home). Time ratio: human + assist over the same cells' manual first \
             trials where both reached the goal (not the paper's ratio); `active`: share of \
             time the assist changed the command noticeably (`docs/suite.md`).\n\n{}",
            r.preset,
            crate::suite::markdown_table(&r.suite)
        );
        check_lines(w, &r.suite_checks);
    }
    for b in &r.beside {
        let _ = writeln!(
            w,
            "\n## Beside: `{}` ({})\n\nThe same courses, operators and seeds. On/off worst \
             case: {}, {} of {} runs at the goal, time over manual (the paper's ratio) {}. \
             Human-like operators: {} with the assist against {} manually (first trials).\n\n{}",
            b.preset,
            b.resolves_to,
            count(b.on_off_collisions, "collision"),
            b.on_off_reached,
            b.runs,
            b.time_ratio.map_or("-".into(), |x| format!("{x:.3}")),
            count(b.assisted_collisions, "collision"),
            b.manual_collisions,
            crate::suite::markdown_table(&b.suite)
        );
        check_lines(w, &b.checks);
    }
    let _ = writeln!(w, "\n## The preset used\n\n{}\n", notes.preset);
    let _ = writeln!(
        w,
        "## Figures\n\n- `fig5.png`: the preset's shaping laws (Fig. 5), Table 1's beside them.\n\
         - `fig6.png`: time to goal per operator, manual and assisted (Fig. 6).\n\
         - `fig7.png`: one assisted on/off run: stick voltages, position, heading (Fig. 7).\n\
         - `fig8.png`: one manual run that collides: the same (Fig. 8).\n\
         - `map-COURSE.png`: every trajectory on each course, manual and assisted.\n"
    );
    s
}

/// A finished experiment: the plan, every cell, and the aggregated results.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// What was run.
    pub plan: Plan,
    /// Every course x operator x seed cell, in [`crate::protocol::jobs`] order.
    pub cells: Vec<Cell>,
    /// Aggregates, checks and comparisons.
    pub results: Results,
}

/// Every trial of `cells` computed, or the first that was not, as an error.
///
/// # Errors
/// That trial, named by course, operator and mode.
pub fn check_computed(plan: &Plan, cells: &[Cell]) -> Result<(), String> {
    let mut drives = Vec::new();
    for c in cells {
        let course = &plan.courses[c.course].name;
        let driver = &plan.drivers[c.driver].name;
        for d in &c.manual.trials {
            drives.push((format!("course {course}, {driver}, manual"), d));
        }
        drives.push((
            format!("course {course}, on/off with the assist"),
            &c.assisted,
        ));
        if let Some(d) = &c.human_assisted {
            drives.push((format!("course {course}, {driver} with the assist"), d));
        }
    }
    crate::protocol::first_failure(drives)
}

/// Table 1's gains by hand, in SI units: the numbers the report's Table 1 section quotes.
pub fn table1_notes() -> String {
    use veer_assist::preset;
    let p = preset::PAPER_TABLE1;
    let r = PAPER_RANGE_MAX_M;
    let g = |i: usize, d: f64| p.sensors[i].steer.value(d, r);
    let h = |i: usize, d: f64| p.sensors[i].brake.value(d, r);
    let centred = 0.35 - preset::HALF_WIDTH_M;
    let brake_sum = 2.0 * (h(0, centred) + h(1, centred));
    let full = veer_assist::OnOff::default().force_on_n;
    let limit = veer_assist::Limits::default().brake_force_max_n;
    format!(
        "Read in SI units (d in metres), Table 1's laws give, by hand: steering \
         g_1(0.10 m) = {:.4} rad and g_2(0.10 m) = {:.4} rad ({:.2} and {:.2} degrees) at the \
         sensors' minimum range; braking for a robot centred in the 0.70 m corridor \
         (d = {centred:.2} m at all four sensors) 2 (h_1 + h_2) = {brake_sum:.2} N, against \
         {full:.4} N of full forward stick (eq. 31 at 5 V) and veer's {limit:.1} N brake limit. \
         Even one front sensor at the 0.80 m range end brakes with {:.2} N. So the robot \
         cannot start wherever a wall is in range, and the steering is two orders of \
         magnitude below what turns it away from a wall. The simulation agrees (below): \
         with Table 1 as printed the on/off robot does not move (distance 0.00 m, no \
         collision, no goal); with its braking switched off it drives, and its steering \
         is too weak to follow the course's jog, so it collides there. The paper does not \
         say in which unit d enters eq. 28-29; with d in centimetres every value above \
         shrinks by 100^(1/3) = 4.64 (braking sum {:.2} N, still above full stick, and the \
         steering weaker still), so no reading of the units rescues Table 1. It is kept as \
         a preset for this comparison; the experiment uses a calibrated one.",
        g(0, 0.10),
        g(1, 0.10),
        g(0, 0.10).to_degrees(),
        g(1, 0.10).to_degrees(),
        h(0, 0.80),
        brake_sum / 100f64.cbrt(),
    )
}

const PAPER_RANGE_MAX_M: f64 = veer_assist::PAPER_RANGE_M.1;

/// A description of a preset's laws at a few distances, for the report.
pub fn preset_notes(name: &str) -> String {
    let Some(p) = veer_presets::by_name(name) else {
        return format!("`{name}` (unknown)");
    };
    let mut s = format!("`{name}`, left sensors (the right ones mirror them):\n\n");
    s.push_str("| sensor | offset l (m) | steering law | braking law | g(0.10) rad | g(0.20) | g(0.30) | h(0.10) N | h(0.20) | h(0.30) |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (i, c) in p
        .sensors
        .iter()
        .enumerate()
        .filter(|(_, c)| c.mount.side == veer_assist::Side::Left)
    {
        let r = c.mount.range_max_m;
        let _ = writeln!(
            s,
            "| {} | {:.2} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
            i + 1,
            c.mount.offset_m,
            c.steer,
            c.brake,
            c.steer.value(0.10, r),
            c.steer.value(0.20, r),
            c.steer.value(0.30, r),
            c.brake.value(0.10, r),
            c.brake.value(0.20, r),
            c.brake.value(0.30, r),
        );
    }
    s
}

/// What differs from the paper and why, written from the results.
pub fn differences(r: &Results) -> String {
    let zero_manual: Vec<&str> = r
        .operators
        .iter()
        .filter(|o| o.manual.collisions_total == 0)
        .map(|o| o.name.as_str())
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "- Times: ours are {:.2} s manual and {:.2} s assisted against the paper's 9.42 s and \
         10.12 s. The course geometry of Fig. 4 is not given; veer's courses are about 4.9 m \
         of centre line and the robot's top speed at full stick is veer's assumption \
         (0.49 m/s), so absolute times are not comparable; the time ratio, assisted over \
         manual (the paper's ratio: on/off worst case over the manual last trial), is {} \
         here and 1.074 in the paper.",
        r.mean_time_manual_s,
        r.mean_time_assisted_s,
        r.time_ratio.map_or("-".into(), |x| format!("{x:.3}"))
    );
    let _ = writeln!(
        s,
        "- Collisions: the paper has one series per person on one course; ours are means over \
         seeds and courses of model drivers, so they are rates, not counts. {}",
        if zero_manual.is_empty() {
            "Every model operator collides in some series, as every person did in Table 2."
                .to_string()
        } else {
            format!(
                "{} never collided manually: the human model's skilled end is more skilled \
                 than the paper's unskilled operators (every one of whom collided at least \
                 once).",
                zero_manual.join(", ")
            )
        }
    );
    let _ = writeln!(
        s,
        "- Assisted: the worst case (no steering at all) is what the paper reports; ours uses \
         preset `{}` (section \"The preset used\" above), not Table 1's gains as printed \
         (section \"Table 1's gains\" above).",
        r.preset
    );
    s
}
