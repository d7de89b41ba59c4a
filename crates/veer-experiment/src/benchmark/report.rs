//! The benchmark's files: `benchmark.md` (a table per assist and per course),
//! `runs.csv` (one row per trial) and the figures (collisions against time ratio, the
//! Pareto view; clearance distributions).

use super::{AssistSummary, Contender, CourseRow, Field, Measures, Runs};
use crate::check::Check;
use std::fmt::Write as _;
use veer_report::plot::{Figure, Series, Style};

/// What `benchmark.md` says besides the tables.
#[derive(Clone, Debug, Default)]
pub struct Context {
    /// Courses evaluated.
    pub courses: Vec<String>,
    /// Of them, the ones the tuning ran on.
    pub tuning_courses: Vec<String>,
    /// Operators, on/off first.
    pub operators: Vec<String>,
    /// Evaluation seeds per course and operator.
    pub seeds: u32,
    /// Evaluation master seed.
    pub master_seed: u64,
    /// The tuning file, its master seed and budget.
    pub tuning: String,
    /// The command that made it and how long it took.
    pub produced_by: String,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.digits$}"))
}

fn row(m: &Measures) -> String {
    format!(
        "{} | {} | {:.3} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {}",
        m.runs,
        m.collisions,
        m.goal_rate,
        opt(m.time_ratio, 3),
        m.false_stops,
        opt(m.min_clearance_m, 3),
        opt(m.clearance_p10_m, 3),
        m.mean_abs_correction_rad,
        m.mean_brake_n,
        m.active_share,
        m.agreement,
        opt(m.brake_to_rest_s, 2),
    )
}

const HEAD: &str = "| runs | collisions | goal rate | time ratio | false stops | clearance median (m) | clearance p10 (m) | mean abs correction (rad) | mean braking (N) | active share | agreement | brake to rest (s) |";
const RULE: &str = "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|";

/// `benchmark.md`.
pub fn markdown(
    ctx: &Context,
    summaries: &[AssistSummary],
    manual: &Measures,
    courses: &[CourseRow],
    checks: &[Check],
) -> String {
    let mut md = String::from("# Benchmark: the assists people use today, and veer's\n\n");
    let list = |v: &[String]| {
        v.iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        md,
        "Every assist on the same {} courses, operators {} and {} seeds each (master seed {}), \
         with the parameters of its own tuning ({}). The tuning ran on {}; {} of the courses \
         here are among them (marked), the others were never seen by it. The time ratio is the human-like operators' assisted \
         time over their manual time on the same seeds (a trial that misses the goal counts \
         the course's time limit); a false stop is a trial that ended at rest short of the \
         goal without a collision. docs/benchmark.md defines every column.\n",
        ctx.courses.len(),
        list(&ctx.operators),
        ctx.seeds,
        ctx.master_seed,
        ctx.tuning,
        list(&ctx.tuning_courses),
        ctx.courses
            .iter()
            .filter(|c| ctx.tuning_courses.contains(c))
            .count(),
    );
    md.push_str("## Checks\n\n");
    for c in checks {
        let _ = writeln!(md, "- [{}] {}: {}", c.verdict(), c.name, c.detail);
    }
    let table =
        |md: &mut String, title: &str, pick: &dyn Fn(&AssistSummary) -> Option<&Measures>| {
            let _ = writeln!(md, "\n## {title}\n\n| assist {HEAD}\n|---{RULE}");
            for s in summaries {
                if let Some(m) = pick(s) {
                    let _ = writeln!(md, "| `{}` | {} |", s.name, row(m));
                }
            }
        };
    table(&mut md, "Per assist, all trials", &|s| Some(&s.all));
    table(&mut md, "Per assist, the human-like operators", &|s| {
        Some(&s.human)
    });
    let _ = writeln!(
        md,
        "| none (the same trials driven manually) | {} |",
        row(manual)
    );
    table(
        &mut md,
        "Per assist, the on/off operator (no steering of its own)",
        &|s| Some(&s.on_off),
    );
    if summaries.iter().any(|s| s.unseen.is_some()) {
        table(
            &mut md,
            "Per assist, courses the tuning never ran on",
            &|s| s.unseen.as_ref(),
        );
    }
    md.push_str("\n## Parameters\n\n| assist | parameters |\n|---|---|\n");
    for s in summaries {
        let p: Vec<String> = s
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {v:.4}"))
            .collect();
        let _ = writeln!(
            md,
            "| `{}` | {} |",
            s.name,
            if p.is_empty() {
                "as printed (not tuned)".into()
            } else {
                p.join(", ")
            }
        );
    }
    // Per course: collisions / goal rate / time ratio, one column per assist.
    let names: Vec<&str> = summaries.iter().map(|s| s.name.as_str()).collect();
    let _ = writeln!(
        md,
        "\n## Per course: collisions, goal rate, time ratio\n\n| course | {} |\n|---|{}",
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(names.len())
    );
    for c in &ctx.courses {
        let cells: Vec<String> = names
            .iter()
            .map(|n| {
                courses
                    .iter()
                    .find(|r| &r.course == c && r.assist == *n)
                    .map_or("-".into(), |r| {
                        format!(
                            "{} / {:.2} / {}",
                            r.measures.collisions,
                            r.measures.goal_rate,
                            opt(r.measures.time_ratio, 2)
                        )
                    })
            })
            .collect();
        let seen = if ctx.tuning_courses.contains(c) {
            " (tuning)"
        } else {
            ""
        };
        let _ = writeln!(md, "| `{c}`{seen} | {} |", cells.join(" | "));
    }
    let _ = writeln!(md, "\n{}", ctx.produced_by);
    md
}

/// `runs.csv`: one row per assisted trial.
///
/// # Errors
/// The CSV writer's error, as text.
pub fn runs_csv(contenders: &[Contender], runs: &Runs, field: &Field) -> Result<String, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let ops = field.operator_names();
    let e = |e: csv::Error| e.to_string();
    w.write_record([
        "assist",
        "course",
        "operator",
        "seed_index",
        "seed",
        "collided",
        "reached_goal",
        "time_to_goal_s",
        "manual_time_to_goal_s",
        "min_clearance_m",
        "false_stop",
        "brake_to_rest_s",
        "mean_abs_correction_rad",
        "mean_brake_n",
        "active_share",
        "agreement",
    ])
    .map_err(e)?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for (k, c) in contenders.iter().enumerate() {
        for r in &runs.assisted[k] {
            let d = &r.drive;
            let manual = runs
                .manual(field, r.course, r.operator, r.seed_index)
                .and_then(|m| m.time_to_goal_s);
            w.write_record([
                c.name.clone(),
                c.courses[r.course].name.clone(),
                ops[r.operator].clone(),
                r.seed_index.to_string(),
                d.seed.to_string(),
                d.collided.to_string(),
                d.reached_goal.to_string(),
                opt(d.time_to_goal_s),
                opt(manual),
                opt(d.min_clearance_m),
                d.stopped_short.to_string(),
                opt(d.brake_to_rest_s),
                d.mean_abs_correction_rad.to_string(),
                d.mean_brake_n.to_string(),
                d.active_share.to_string(),
                d.agreement.to_string(),
            ])
            .map_err(e)?;
        }
    }
    String::from_utf8(w.into_inner().map_err(|e| e.to_string())?).map_err(|e| e.to_string())
}

/// The Pareto view: each assist's collision share against its time ratio, one marker per
/// assist (all trials, and the courses the tuning never saw if any).
pub fn pareto(summaries: &[AssistSummary]) -> Vec<Figure> {
    let mut f = Figure::new(
        "Collisions against time: lower left is better",
        "time ratio (assisted / manual, human-like operators)",
        "share of trials with a collision",
    );
    for (i, s) in summaries.iter().enumerate() {
        let share = |m: &Measures| m.collisions as f64 / m.runs.max(1) as f64;
        if let Some(t) = s.all.time_ratio {
            f.series.push(Series::new(
                s.name.clone(),
                vec![(t, share(&s.all))],
                Style::Points(i),
            ));
        }
    }
    let xs: Vec<f64> = summaries.iter().filter_map(|s| s.all.time_ratio).collect();
    let ys: Vec<f64> = summaries
        .iter()
        .map(|s| s.all.collisions as f64 / s.all.runs.max(1) as f64)
        .collect();
    let max_x = xs.iter().copied().fold(1.0, f64::max);
    let min_x = xs.iter().copied().fold(1.0, f64::min);
    let max_y = ys.iter().copied().fold(0.0, f64::max);
    // Room to the right for the legend.
    f.x_range = Some((min_x.min(0.9) - 0.05, max_x + 0.45 * (max_x - min_x + 0.1)));
    f.y_range = Some((-0.01, (max_y * 1.15).max(0.05)));
    f.share_y = true;
    vec![f]
}

/// Clearance distributions: per assist, the share of trials whose smallest clearance is at
/// most `x` (an empirical distribution function; collisions sit at 0).
pub fn clearance(contenders: &[Contender], runs: &Runs) -> Vec<Figure> {
    let mut f = Figure::new(
        "Smallest clearance per trial (all trials)",
        "smallest clearance (m)",
        "share of trials at or below",
    );
    let mut top = 0.0f64;
    for (k, c) in contenders.iter().enumerate() {
        let mut v: Vec<f64> = runs.assisted[k]
            .iter()
            .filter_map(|r| r.drive.min_clearance_m)
            .collect();
        v.sort_by(f64::total_cmp);
        let n = v.len().max(1) as f64;
        let mut pts = vec![(0.0, 0.0)];
        for (i, x) in v.iter().enumerate() {
            pts.push((*x, i as f64 / n));
            pts.push((*x, (i + 1) as f64 / n));
            top = top.max(*x);
        }
        f.series
            .push(Series::new(c.name.clone(), pts, Style::Line(k)));
    }
    // A share axis: the legend goes beside the plot, so the x axis ends just past the
    // largest clearance.
    f.x_range = Some((0.0, (top * 1.05).max(0.05)));
    vec![f.share_axis()]
}

#[cfg(test)]
mod tests {
    use super::super::Run;
    use super::*;
    use crate::knobs::Params;
    use crate::protocol::Drive;
    use veer_report::plot::{SHARE_TOP, drawn_y_range};

    fn drive(min_clearance_m: f64) -> Drive {
        Drive {
            seed: 0,
            reached_goal: true,
            time_to_goal_s: Some(9.0),
            collided: false,
            collision_time_s: None,
            collision_point_m: None,
            distance_m: 5.0,
            sim_time_s: 9.0,
            mean_abs_correction_rad: 0.0,
            mean_brake_n: 0.0,
            min_clearance_m: Some(min_clearance_m),
            active_share: 0.0,
            stopped_short: false,
            brake_to_rest_s: None,
            agreement: 1.0,
            track_m: Vec::new(),
            failure: None,
        }
    }

    #[test]
    fn the_clearance_plot_is_drawn_on_a_share_axis_ending_at_one() {
        let contenders: Vec<Contender> = ["zones", "barrier"]
            .iter()
            .map(|n| Contender {
                name: n.to_string(),
                params: Params::new(),
                courses: Vec::new(),
            })
            .collect();
        let runs = Runs {
            assisted: (0..2)
                .map(|k| {
                    (0..20)
                        .map(|i| Run {
                            course: 0,
                            operator: 0,
                            seed_index: i,
                            drive: drive(0.01 * (i + k) as f64),
                        })
                        .collect()
                })
                .collect(),
            manual: Vec::new(),
            limits_s: Vec::new(),
        };
        let f = clearance(&contenders, &runs);
        let top = f[0]
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .fold(0.0, f64::max);
        assert_eq!(top, 1.0);
        let ((lo, hi), _) = drawn_y_range(&f[0], (900, 560));
        assert!(lo == 0.0 && (1.0..=SHARE_TOP).contains(&hi), "{lo} {hi}");
    }

    #[test]
    fn the_pareto_share_axis_passes_no_one_however_many_collide() {
        let s = |name: &str, collisions| {
            let m = Measures {
                runs: 100,
                collisions,
                goal_rate: 0.0,
                time_ratio: Some(1.2),
                false_stops: 0,
                min_clearance_m: None,
                clearance_p10_m: None,
                mean_abs_correction_rad: 0.0,
                mean_brake_n: 0.0,
                active_share: 0.0,
                agreement: 1.0,
                brake_to_rest_s: None,
            };
            AssistSummary {
                name: name.into(),
                params: Params::new(),
                all: m.clone(),
                on_off: m.clone(),
                human: m,
                unseen: None,
            }
        };
        let f = pareto(&[s("a", 95), s("b", 10)]);
        let ((_, hi), beside) = drawn_y_range(&f[0], (900, 560));
        assert!(hi <= SHARE_TOP && beside, "{hi}");
    }
}
