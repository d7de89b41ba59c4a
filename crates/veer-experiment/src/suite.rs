//! The course suite's measures: per course (and per course and operator), what the assist
//! did against the same operators manually on the same seeds, and the checks an assist
//! that does no harm must pass (`docs/suite.md`).
//!
//! Manual runs are each series' first trial, so that a manual run and an assisted run of
//! one cell share the operator, the seed and the noise; later trials of a series (after a
//! collision) have no assisted twin.

use crate::check::Check;
use crate::protocol::{Cell, Drive, Plan};
use crate::statistics::mean;
use serde::Serialize;
use std::fmt::Write as _;

/// Whether `course` is one of the course suite's (`scenarios/suite-*.toml`) or their
/// held-out variants (`scenarios/heldout/heldout-*.toml`): the courses the suite's checks
/// are about. A plan without any (the paper's experiment, the building set) gets the
/// suite's measures per course but none of its checks.
pub fn is_suite_course(course: &str) -> bool {
    course.starts_with("suite-") || course.starts_with("heldout-")
}

/// Collisions with the assist may be at most this share of the manual ones over the suite.
pub const COLLISION_SHARE_MAX: f64 = 0.10;
/// The mean time with the assist may be at most this many times the manual one.
pub const TIME_RATIO_MAX: f64 = 1.15;

/// One group of runs (a course, or a course and an operator), summarised.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SuiteRow {
    /// Course name.
    pub course: String,
    /// Operator name, or `"all"`.
    pub operator: String,
    /// Whether the footprint carried straight ahead from the start reaches the goal
    /// untouched (the on/off check applies only there: side sensors cannot see ahead).
    pub straight_line_clear: bool,
    /// Cells (operator x seed).
    pub runs: usize,
    /// On/off worst case with the assist: collisions, runs at the goal, runs stopped short.
    pub on_off_collisions: usize,
    /// As above: runs at the goal.
    pub on_off_reached: usize,
    /// As above: runs that ended at rest short of the goal.
    pub on_off_stopped: usize,
    /// Manual first trials that collided.
    pub manual_collisions: usize,
    /// Manual first trials that reached the goal.
    pub manual_reached: usize,
    /// Human-like operators with the assist: collisions.
    pub assisted_collisions: usize,
    /// ... runs at the goal.
    pub assisted_reached: usize,
    /// ... runs that ended at rest short of the goal.
    pub assisted_stopped: usize,
    /// Mean time with the assist over mean manual time, over cells where both reached the
    /// goal (`None` if there is none).
    pub time_ratio: Option<f64>,
    /// Smallest clearance over the assisted runs that did not collide, m.
    pub min_clearance_m: Option<f64>,
    /// Mean |correction| over the assisted runs, rad.
    pub mean_abs_correction_rad: f64,
    /// Mean share of time the assist acted noticeably, over the assisted runs.
    pub active_share: f64,
}

impl SuiteRow {
    fn of(
        plan: &Plan,
        course: usize,
        straight_line_clear: bool,
        operator: Option<usize>,
        cells: &[&Cell],
    ) -> SuiteRow {
        let firsts: Vec<&Drive> = cells
            .iter()
            .filter_map(|c| c.manual.trials.first())
            .collect();
        let assisted: Vec<&Drive> = cells
            .iter()
            .filter_map(|c| c.human_assisted.as_ref())
            .collect();
        let count = |d: &[&Drive], f: fn(&Drive) -> bool| d.iter().filter(|x| f(x)).count();
        let on_off: Vec<&Drive> = cells.iter().map(|c| &c.assisted).collect();
        let pairs: Vec<(f64, f64)> = cells
            .iter()
            .filter_map(|c| {
                let a = c.human_assisted.as_ref()?.time_to_goal_s?;
                let m = c.manual.trials.first()?.time_to_goal_s?;
                Some((a, m))
            })
            .collect();
        let time_ratio = (!pairs.is_empty()).then(|| {
            let a: f64 = pairs.iter().map(|p| p.0).sum();
            let m: f64 = pairs.iter().map(|p| p.1).sum();
            a / m
        });
        SuiteRow {
            course: plan.courses[course].name.clone(),
            operator: operator.map_or("all".into(), |d| plan.drivers[d].name.clone()),
            straight_line_clear,
            runs: cells.len(),
            on_off_collisions: count(&on_off, |d| d.collided),
            on_off_reached: count(&on_off, |d| d.reached_goal),
            on_off_stopped: count(&on_off, |d| d.stopped_short),
            manual_collisions: count(&firsts, |d| d.collided),
            manual_reached: count(&firsts, |d| d.reached_goal),
            assisted_collisions: count(&assisted, |d| d.collided),
            assisted_reached: count(&assisted, |d| d.reached_goal),
            assisted_stopped: count(&assisted, |d| d.stopped_short),
            time_ratio,
            min_clearance_m: assisted
                .iter()
                .filter(|d| !d.collided)
                .filter_map(|d| d.min_clearance_m)
                .reduce(f64::min),
            mean_abs_correction_rad: mean(
                &assisted
                    .iter()
                    .map(|d| d.mean_abs_correction_rad)
                    .collect::<Vec<_>>(),
            ),
            active_share: mean(&assisted.iter().map(|d| d.active_share).collect::<Vec<_>>()),
        }
    }
}

/// The suite's rows: one per course (operator `"all"`), and, if `per_operator`, one per
/// course and operator after each course's.
pub fn rows(plan: &Plan, cells: &[Cell], per_operator: bool) -> Vec<SuiteRow> {
    let mut out = Vec::new();
    for k in 0..plan.courses.len() {
        let of_course: Vec<&Cell> = cells.iter().filter(|c| c.course == k).collect();
        // One sweep per course, shared by its rows.
        let course = &plan.courses[k];
        let clear = course.setup(true).straight_line_clear_on(course.path_m());
        out.push(SuiteRow::of(plan, k, clear, None, &of_course));
        if per_operator {
            for d in 0..plan.drivers.len() {
                let of_op: Vec<&Cell> = of_course
                    .iter()
                    .copied()
                    .filter(|c| c.driver == d)
                    .collect();
                out.push(SuiteRow::of(plan, k, clear, Some(d), &of_op));
            }
        }
    }
    out
}

/// The checks of an assist that does no harm, over the per-course rows (operator
/// `"all"`) of a plan run with the human-like operators assisted; the time check is
/// [`time_check`].
pub fn checks(rows: &[SuiteRow]) -> Vec<Check> {
    let courses: Vec<&SuiteRow> = rows.iter().filter(|r| r.operator == "all").collect();
    let on_off_bad: Vec<String> = courses
        .iter()
        .filter(|r| r.straight_line_clear && (r.on_off_collisions > 0 || r.on_off_reached < r.runs))
        .map(|r| {
            format!(
                "{} ({} collisions, {}/{} at the goal)",
                r.course, r.on_off_collisions, r.on_off_reached, r.runs
            )
        })
        .collect();
    let clear = courses.iter().filter(|r| r.straight_line_clear).count();
    let harm: Vec<String> = courses
        .iter()
        .filter(|r| r.assisted_collisions > r.manual_collisions)
        .map(|r| {
            format!(
                "{} ({} vs {})",
                r.course, r.assisted_collisions, r.manual_collisions
            )
        })
        .collect();
    let manual: usize = courses.iter().map(|r| r.manual_collisions).sum();
    let assisted: usize = courses.iter().map(|r| r.assisted_collisions).sum();
    let share = if manual > 0 {
        assisted as f64 / manual as f64
    } else if assisted == 0 {
        0.0
    } else {
        f64::INFINITY
    };
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    vec![
        Check::over(
            clear,
            "suite: on/off with the assist, no collision and every run at the goal on every \
             course with a clear straight line",
            on_off_bad.is_empty(),
            format!(
                "{} such {}; failing: {}",
                clear,
                if clear == 1 { "course" } else { "courses" },
                list(&on_off_bad)
            ),
        ),
        Check::over(
            courses.len(),
            "suite: do no harm, on every course the operators collide no more often with the \
             assist than manually (same seeds)",
            harm.is_empty(),
            format!(
                "courses where they do (assisted vs manual): {}",
                list(&harm)
            ),
        ),
        Check::over(
            manual + assisted,
            format!(
                "suite: collisions with the assist at most {:.0} % of manual ones",
                COLLISION_SHARE_MAX * 100.0
            ),
            share <= COLLISION_SHARE_MAX,
            if manual + assisted == 0 {
                "no collision manually or with the assist".to_string()
            } else {
                format!("{assisted} vs {manual} ({:.1} %)", share * 100.0)
            },
        ),
    ]
}

/// The suite's time check: time with the assist over the same operators' manual time
/// (each series' first trial, the same seed), over every cell where both reached the goal.
/// Not the paper's ratio (its assisted runs are the on/off worst case): it is not set
/// against the paper's 1.074.
pub fn time_check(cells: &[&Cell]) -> Check {
    let (mut a, mut m, mut n) = (0.0, 0.0, 0usize);
    for c in cells {
        if let (Some(x), Some(y)) = (
            c.human_assisted.as_ref().and_then(|d| d.time_to_goal_s),
            c.manual.trials.first().and_then(|d| d.time_to_goal_s),
        ) {
            a += x;
            m += y;
            n += 1;
        }
    }
    let r = if n > 0 { a / m } else { f64::NAN };
    Check::new(
        format!(
            "suite: time with the assist over the same operators' manual time (human + \
             assist, not in the paper) at most {TIME_RATIO_MAX:.2}"
        ),
        r <= TIME_RATIO_MAX,
        format!("{r:.3} over {}", crate::check::count(n, "paired run")),
    )
}

/// The suite's rows (per course and per course and operator, every course of the plan)
/// and its checks over the plan's suite courses ([`is_suite_course`]), the time check
/// last; no check at all if the plan has no suite course.
pub fn measure(plan: &Plan, cells: &[Cell]) -> (Vec<SuiteRow>, Vec<Check>) {
    let rows = rows(plan, cells, true);
    let suite_rows: Vec<SuiteRow> = rows
        .iter()
        .filter(|r| is_suite_course(&r.course))
        .cloned()
        .collect();
    if suite_rows.is_empty() {
        return (rows, Vec::new());
    }
    let mut all = checks(&suite_rows);
    let suite_cells: Vec<&Cell> = cells
        .iter()
        .filter(|c| is_suite_course(&plan.courses[c.course].name))
        .collect();
    all.push(time_check(&suite_cells));
    (rows, all)
}

/// The per-course rows as a markdown table.
pub fn markdown_table(rows: &[SuiteRow]) -> String {
    let mut s = String::from(
        "| course | straight line | on/off coll. | on/off goal | manual coll. | assisted coll. | \
         assisted goal | stopped | time ratio | min clearance m | mean abs corr. rad | active |\n\
         | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in rows.iter().filter(|r| r.operator == "all") {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}/{} | {} | {} | {}/{} | {} | {} | {} | {:.3} | {:.0} % |",
            r.course,
            if r.straight_line_clear {
                "clear"
            } else {
                "blocked"
            },
            r.on_off_collisions,
            r.on_off_reached,
            r.runs,
            r.manual_collisions,
            r.assisted_collisions,
            r.assisted_reached,
            r.runs,
            r.assisted_stopped,
            r.time_ratio.map_or("-".into(), |x| format!("{x:.3}")),
            r.min_clearance_m.map_or("-".into(), |x| format!("{x:.3}")),
            r.mean_abs_correction_rad,
            r.active_share * 100.0,
        );
    }
    s
}

/// Every row (per course and per course and operator) as CSV.
pub fn csv(rows: &[SuiteRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).expect("serialise to memory");
    }
    String::from_utf8(w.into_inner().expect("flush to memory")).expect("CSV is UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(course: &str, clear: bool, manual: usize, assisted: usize, on_off: usize) -> SuiteRow {
        SuiteRow {
            course: course.into(),
            operator: "all".into(),
            straight_line_clear: clear,
            runs: 30,
            on_off_collisions: on_off,
            on_off_reached: 30 - on_off,
            on_off_stopped: 0,
            manual_collisions: manual,
            manual_reached: 30 - manual,
            assisted_collisions: assisted,
            assisted_reached: 30 - assisted,
            assisted_stopped: 0,
            time_ratio: Some(1.0),
            min_clearance_m: Some(0.05),
            mean_abs_correction_rad: 0.01,
            active_share: 0.1,
        }
    }

    #[test]
    fn the_checks_name_the_courses_that_fail_them() {
        let rows = [
            row("a", true, 5, 0, 0),
            row("b", false, 2, 3, 10),
            row("c", true, 5, 0, 1),
        ];
        let c = checks(&rows);
        // On/off: only clear courses count; `c` fails, `b` (blocked) does not.
        assert!(!c[0].pass && c[0].detail.contains('c') && !c[0].detail.contains("b ("));
        // Do no harm: `b` has more collisions with the assist.
        assert!(
            !c[1].pass && c[1].detail.contains("b (3 vs 2)"),
            "{}",
            c[1].detail
        );
        // 3 of 12: 25 %.
        assert!(
            !c[2].pass && c[2].detail.contains("3 vs 12"),
            "{}",
            c[2].detail
        );
        let good = [row("a", true, 20, 1, 0), row("b", false, 10, 0, 3)];
        assert!(checks(&good).iter().all(|c| c.pass));
        // Per-operator rows do not count twice.
        let mut op = row("a", true, 0, 9, 9);
        op.operator = "operator-1".into();
        assert!(
            checks(&[row("a", true, 20, 1, 0), op])
                .iter()
                .all(|c| c.pass)
        );
    }

    #[test]
    fn a_suite_check_over_no_course_is_not_applicable() {
        // No course with a clear straight line: the on/off check has nothing to check.
        let c = checks(&[row("a", false, 5, 0, 3), row("b", false, 4, 0, 0)]);
        assert!(!c[0].applicable && !c[0].failed(), "{c:?}");
        assert_eq!(c[0].verdict(), "not applicable");
        assert!(c[0].detail.starts_with("0 such courses"), "{}", c[0].detail);
        assert!(c[1].applicable && c[1].pass && c[2].applicable && c[2].pass);
        // One clear course: "1 such course", and it applies.
        let c = checks(&[row("a", true, 5, 0, 0)]);
        assert!(c[0].applicable && c[0].pass && c[0].detail.starts_with("1 such course;"));
        // No collision at all, manually or with the assist: no share to take.
        let c = checks(&[row("a", true, 0, 0, 0)]);
        assert!(
            !c[2].applicable && c[2].verdict() == "not applicable",
            "{c:?}"
        );
        // Only the suite's own courses (and their held-out variants) are suite courses.
        assert!(is_suite_course("suite-hall") && is_suite_course("heldout-hall"));
        assert!(!is_suite_course("course-fig4") && !is_suite_course("corridor-straight"));
    }
}
