//! A configuration's target (`[target]`, `docs/buildings.md`): the share of the manual
//! collisions the assist may leave, harm on no course, and a time ratio bound, checked for
//! each preset of the run; the command's exit follows the main preset's checks alone.
//!
//! Manual runs are each series' first trial, paired with the same operator's run with the
//! assist on the same seed (as in [`crate::suite`]). A course is harmed if the operators
//! collide more often with the assist than manually, or reach the goal less often.

pub use crate::config::Target;
use crate::protocol::{Cell, Plan};
use crate::report::Check;
use crate::statistics::ratio_of_means;
use serde::Serialize;
use std::fmt::Write as _;

/// One course's outcome, manual first trials against the assisted runs of the same seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CourseHarm {
    /// Course name.
    pub course: String,
    /// Cells (operator x seed).
    pub runs: usize,
    /// Manual first trials that collided.
    pub manual_collisions: usize,
    /// Runs with the assist that collided.
    pub assisted_collisions: usize,
    /// Manual first trials at the goal.
    pub manual_reached: usize,
    /// Runs with the assist at the goal.
    pub assisted_reached: usize,
    /// Cells whose manual first trial reached the goal and whose run with the assist did
    /// not.
    pub goal_lost: usize,
    /// More collisions with the assist, or fewer runs at the goal.
    pub harm: bool,
}

/// The target's measures and checks for one preset.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetReport {
    /// Preset name as given.
    pub preset: String,
    /// Manual first trials that collided, over every course.
    pub manual_collisions: usize,
    /// Runs with the assist that collided.
    pub assisted_collisions: usize,
    /// `assisted_collisions / manual_collisions` (`None` with no manual collision).
    pub share_left: Option<f64>,
    /// Per course.
    pub courses: Vec<CourseHarm>,
    /// Mean time with the assist over mean manual time, over `paired` cells.
    pub time_ratio: Option<f64>,
    /// Bootstrap 95 % interval of the ratio.
    pub time_ratio_ci95: Option<[f64; 2]>,
    /// Cells where both the manual first trial and the run with the assist reached the goal.
    pub paired: usize,
    /// The target's checks.
    pub checks: Vec<Check>,
}

/// The target's measures for a plan run with the human-like operators assisted.
pub fn measure(
    target: &Target,
    preset: &str,
    plan: &Plan,
    cells: &[Cell],
    bootstrap: (u32, u64),
) -> TargetReport {
    let courses: Vec<CourseHarm> = plan
        .courses
        .iter()
        .enumerate()
        .map(|(k, course)| {
            let mine: Vec<&Cell> = cells.iter().filter(|c| c.course == k).collect();
            let first = |c: &Cell| c.manual.trials.first().cloned();
            let (mut mc, mut ac, mut mr, mut ar, mut lost) = (0, 0, 0, 0, 0);
            for c in &mine {
                let m = first(c);
                let a = c.human_assisted.as_ref();
                let m_goal = m.as_ref().is_some_and(|d| d.reached_goal);
                let a_goal = a.is_some_and(|d| d.reached_goal);
                mc += usize::from(m.as_ref().is_some_and(|d| d.collided));
                ac += usize::from(a.is_some_and(|d| d.collided));
                mr += usize::from(m_goal);
                ar += usize::from(a_goal);
                lost += usize::from(m_goal && !a_goal);
            }
            CourseHarm {
                course: course.name.clone(),
                runs: mine.len(),
                manual_collisions: mc,
                assisted_collisions: ac,
                manual_reached: mr,
                assisted_reached: ar,
                goal_lost: lost,
                harm: ac > mc || ar < mr,
            }
        })
        .collect();
    let manual: usize = courses.iter().map(|c| c.manual_collisions).sum();
    let assisted: usize = courses.iter().map(|c| c.assisted_collisions).sum();
    let share_left = (manual > 0).then(|| assisted as f64 / manual as f64);
    let pairs: Vec<(f64, f64)> = cells
        .iter()
        .filter_map(|c| {
            Some((
                c.human_assisted.as_ref()?.time_to_goal_s?,
                c.manual.trials.first()?.time_to_goal_s?,
            ))
        })
        .collect();
    let ratio = ratio_of_means(&pairs, bootstrap.0, bootstrap.1);
    let checks = checks(target, &courses, ratio, pairs.len());
    TargetReport {
        preset: preset.into(),
        manual_collisions: manual,
        assisted_collisions: assisted,
        share_left,
        courses,
        time_ratio: ratio.map(|x| x.0),
        time_ratio_ci95: ratio.map(|x| x.1),
        paired: pairs.len(),
        checks,
    }
}

/// The target's checks over per-course outcomes and the time ratio (with its interval) over
/// `paired` cells.
fn checks(
    target: &Target,
    courses: &[CourseHarm],
    ratio: Option<(f64, [f64; 2])>,
    paired: usize,
) -> Vec<Check> {
    let manual: usize = courses.iter().map(|c| c.manual_collisions).sum();
    let assisted: usize = courses.iter().map(|c| c.assisted_collisions).sum();
    let share_left = (manual > 0).then(|| assisted as f64 / manual as f64);
    let harmed: Vec<String> = courses
        .iter()
        .filter(|c| c.harm)
        .map(|c| {
            format!(
                "{} (collisions {} vs {}, at the goal {} vs {})",
                c.course,
                c.assisted_collisions,
                c.manual_collisions,
                c.assisted_reached,
                c.manual_reached
            )
        })
        .collect();
    let share_pass = match share_left {
        Some(s) => s <= target.collision_share_max,
        None => assisted == 0,
    };
    let r = ratio.map_or(f64::NAN, |x| x.0);
    vec![
        Check::over(
            manual + assisted,
            format!(
                "target: collisions with the assist at most {:.0} % of the manual ones (first \
                 trials, same seeds)",
                target.collision_share_max * 100.0
            ),
            share_pass,
            format!(
                "{assisted} vs {manual} ({} left)",
                share_left.map_or("-".into(), |s| format!("{:.1} %", s * 100.0))
            ),
        ),
        Check::over(
            courses.len(),
            "target: do no harm on any course: with the assist no more collisions and no \
             fewer runs at the goal than manually",
            harmed.is_empty(),
            format!(
                "{} of {} courses harmed: {}",
                harmed.len(),
                courses.len(),
                if harmed.is_empty() {
                    "none".to_string()
                } else {
                    harmed.join(", ")
                }
            ),
        ),
        Check::new(
            format!(
                "target: time with the assist over the same operators' manual time (human + \
                 assist, not in the paper) at most {:.2}",
                target.time_ratio_max
            ),
            r <= target.time_ratio_max,
            format!(
                "{r:.3} (bootstrap 95 % CI {}) over {}",
                ratio.map_or("-".into(), |x| format!("{:.3}-{:.3}", x.1[0], x.1[1])),
                crate::check::count(paired, "paired run")
            ),
        ),
    ]
}

/// The reports as a markdown section: a summary table per preset, then per course.
pub fn markdown(reports: &[&TargetReport]) -> String {
    let mut s = String::from(
        "## Target\n\nManual: each series' first trial; with the assist: the same operator \
         and seed. A course is harmed if the operators collide more often with the assist or \
         reach the goal less often. The time ratio is the operators' time with the assist over \
         their own manual time (human + assist, not in the paper, so not set against its \
         1.074). The command's exit follows the first preset's checks.\n\n\
         | preset | manual coll. | assisted coll. | share left | courses harmed | time ratio | \
         95 % CI | paired |\n| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: |\n",
    );
    for r in reports {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} of {} | {} | {} | {} |",
            r.preset,
            r.manual_collisions,
            r.assisted_collisions,
            r.share_left
                .map_or("-".into(), |x| format!("{:.1} %", x * 100.0)),
            r.courses.iter().filter(|c| c.harm).count(),
            r.courses.len(),
            r.time_ratio.map_or("-".into(), |x| format!("{x:.3}")),
            r.time_ratio_ci95
                .map_or("-".into(), |c| format!("{:.3}-{:.3}", c[0], c[1])),
            r.paired
        );
    }
    for r in reports {
        let _ = writeln!(
            s,
            "\n### `{}` per course\n\n| course | runs | manual coll. | assisted coll. | manual \
             goal | assisted goal | goal lost | harm |\n| --- | ---: | ---: | ---: | ---: | ---: \
             | ---: | --- |",
            r.preset
        );
        for c in &r.courses {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                c.course,
                c.runs,
                c.manual_collisions,
                c.assisted_collisions,
                c.manual_reached,
                c.assisted_reached,
                c.goal_lost,
                if c.harm { "harm" } else { "-" }
            );
        }
        s.push('\n');
        for c in &r.checks {
            let _ = writeln!(s, "- {}", c.line());
        }
    }
    s.push('\n');
    s
}

/// Every course of every report as CSV, the preset first.
pub fn csv(reports: &[&TargetReport]) -> String {
    let mut s = String::from(
        "preset,course,runs,manual_collisions,assisted_collisions,manual_reached,\
         assisted_reached,goal_lost,harm\n",
    );
    for r in reports {
        for c in &r.courses {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{}",
                r.preset,
                c.course,
                c.runs,
                c.manual_collisions,
                c.assisted_collisions,
                c.manual_reached,
                c.assisted_reached,
                c.goal_lost,
                c.harm
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn course(name: &str, mc: usize, ac: usize, mr: usize, ar: usize) -> CourseHarm {
        CourseHarm {
            course: name.into(),
            runs: 60,
            manual_collisions: mc,
            assisted_collisions: ac,
            manual_reached: mr,
            assisted_reached: ar,
            goal_lost: mr.saturating_sub(ar),
            harm: ac > mc || ar < mr,
        }
    }

    const T: Target = Target {
        collision_share_max: 0.10,
        time_ratio_max: 1.15,
    };

    #[test]
    fn the_target_names_each_course_harmed_by_collisions_or_by_the_goal() {
        let good = [course("a", 30, 2, 30, 58), course("b", 20, 1, 40, 59)];
        let c = checks(&T, &good, Some((1.1, [1.05, 1.16])), 80);
        assert!(c.iter().all(|c| c.pass), "{c:?}");
        assert!(
            c[0].detail.contains("3 vs 50 (6.0 % left)"),
            "{}",
            c[0].detail
        );
        assert!(
            c[2].detail
                .contains("1.100 (bootstrap 95 % CI 1.050-1.160)")
        );
        // `b` reaches the goal less often with the assist: harm, though it collides less.
        let bad = [course("a", 30, 2, 30, 58), course("b", 20, 1, 40, 39)];
        let c = checks(&T, &bad, Some((1.2, [1.1, 1.3])), 80);
        assert!(!c[1].pass && c[1].detail.contains("1 of 2 courses harmed: b ("));
        assert!(!c[1].detail.contains("a ("), "{}", c[1].detail);
        assert!(!c[2].pass);
        // 4 of 30 left: above 10 %.
        let c = checks(&T, &[course("a", 30, 4, 30, 56)], None, 0);
        assert!(
            !c[0].pass && c[0].detail.contains("13.3 %"),
            "{}",
            c[0].detail
        );
        // No time ratio at all fails the time check.
        assert!(!c[2].pass && c[2].detail.contains("over 0 paired runs"));
        // No collision manually or with the assist: no share to take.
        let c = checks(&T, &[course("a", 0, 0, 30, 30)], Some((1.0, [0.9, 1.1])), 1);
        assert!(!c[0].applicable && !c[0].failed(), "{c:?}");
        assert!(
            c[2].detail.ends_with("over 1 paired run"),
            "{}",
            c[2].detail
        );
    }

    #[test]
    fn a_target_out_of_range_is_refused_by_name() {
        let cfg = "seeds = 2\n[target]\ncollision_share_max = 1.5\ntime_ratio_max = 1.15\n";
        let e = crate::config::ExperimentConfig::parse(cfg, "f.toml").unwrap_err();
        assert!(e.contains("target.collision_share_max"), "{e}");
        let cfg = "seeds = 2\n[target]\ncollision_share = 0.1\ntime_ratio_max = 1.15\n";
        let e = crate::config::ExperimentConfig::parse(cfg, "f.toml").unwrap_err();
        assert!(
            e.contains("f.toml:3") && e.contains("collision_share"),
            "{e}"
        );
    }
}
