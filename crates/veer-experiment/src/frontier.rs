//! The frontier (`[frontier]` of an experiment's configuration): one preset of the paper's
//! law with its steering and braking gains scaled over a grid, each grid point run on the
//! experiment's courses by the on/off worst case and by the human-like operators with the
//! assist, on the first `seeds` seed indices of every course and operator.
//!
//! Each run uses the seed of the main plan's cell (course, operator, seed index; trial 0),
//! so a grid point's on/off run is paired with that cell's manual series, and its time
//! ratio (on/off over the manual series' last trial, over cells where both reached the
//! goal) is the main comparison's, with the same bootstrap. The human-like operators'
//! collisions stand beside the same cells' first manual trials.
//!
//! What it shows: how much of the paper's 1.074 time ratio the law can give with no on/off
//! collision, and what each scale costs; the tuned preset and `veer-calibrated` are points
//! of it (`report.md` marks them with their own measured ratio).

use crate::check::Check;
pub use crate::config::FrontierConfig;
use crate::protocol::{Cell, Course, Drive};
use crate::statistics::{ratio_of_means, wilson95};
use serde::Serialize;
use std::fmt::Write as _;
use veer_report::plot::{Figure, Series, Style};

/// One grid point's outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrontierPoint {
    /// Steering scale.
    pub steer_scale: f64,
    /// Braking scale.
    pub brake_scale: f64,
    /// On/off runs, collisions, and runs at the goal.
    pub on_off_runs: usize,
    /// On/off runs that collided.
    pub on_off_collisions: usize,
    /// Wilson 95 % interval of the on/off collision rate.
    pub on_off_collisions_ci95: Option<[f64; 2]>,
    /// Share of on/off runs at the goal.
    pub on_off_reached_goal: f64,
    /// Human-like operators' runs with the assist, and those that collided.
    pub human_runs: usize,
    /// Human-like runs with the assist that collided.
    pub human_collisions: usize,
    /// Share of human-like runs with the assist at the goal.
    pub human_reached_goal: f64,
    /// First manual trials of the same cells that collided.
    pub manual_collisions: usize,
    /// On/off time over manual (last trial) time, over the paired cells.
    pub time_ratio: Option<f64>,
    /// Its percentile bootstrap 95 % interval.
    pub time_ratio_ci95: Option<[f64; 2]>,
    /// Cells the ratio is over.
    pub pairs: usize,
}

/// A preset measured on the whole plan, marked on the frontier.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mark {
    /// Preset name.
    pub preset: String,
    /// Its on/off time ratio on the main plan.
    pub time_ratio: Option<f64>,
    /// Its share of on/off runs that collided.
    pub on_off_collision_share: f64,
    /// Its share of human-like runs with the assist that collided.
    pub human_collision_share: f64,
    /// Courses it was tuned on, in words.
    pub tuned_on: String,
}

/// The frontier of an experiment (`results.json` key `frontier`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frontier {
    /// The preset scaled.
    pub preset: String,
    /// Seed indices per course and operator.
    pub seeds: u32,
    /// Courses.
    pub courses: Vec<String>,
    /// Per grid point, in grid order.
    pub points: Vec<FrontierPoint>,
    /// The presets of the experiment, measured on its whole plan.
    pub marks: Vec<Mark>,
}

/// The runs of one grid point, for one cell: `(course, driver, seed index)` in main-plan
/// order, on/off first.
pub type Job = (usize, usize, usize, u32, bool);

/// The frontier's runs in their fixed order: per grid point, per course, driver and seed
/// index, the on/off run then the human-like one.
pub fn jobs(points: usize, courses: usize, drivers: usize, seeds: u32) -> Vec<Job> {
    let mut v = Vec::new();
    for p in 0..points {
        for c in 0..courses {
            for d in 0..drivers {
                for s in 0..seeds {
                    v.push((p, c, d, s, false));
                    v.push((p, c, d, s, true));
                }
            }
        }
    }
    v
}

/// The frontier from its runs (in [`jobs`] order) and the main plan's cells (for the manual
/// side), `bootstrap` as the experiment's.
pub fn measure(
    cfg: &FrontierConfig,
    courses: &[Course],
    drivers: usize,
    main_seeds: u32,
    cells: &[Cell],
    drives: &[Drive],
    bootstrap: (u32, u64),
) -> Frontier {
    let per_point = courses.len() * drivers * cfg.seeds as usize * 2;
    let points = cfg
        .points()
        .iter()
        .enumerate()
        .map(|(p, &(steer, brake))| {
            let mine = &drives[p * per_point..(p + 1) * per_point];
            let (mut on_off, mut human, mut manual_first, mut pairs) =
                (Vec::new(), Vec::new(), 0usize, Vec::new());
            let mut k = 0;
            for c in 0..courses.len() {
                for d in 0..drivers {
                    for s in 0..cfg.seeds {
                        let cell = &cells[(c * drivers + d) * main_seeds as usize + s as usize];
                        let (o, h) = (&mine[k], &mine[k + 1]);
                        k += 2;
                        on_off.push(o);
                        human.push(h);
                        manual_first +=
                            usize::from(cell.manual.trials.first().is_some_and(|t| t.collided));
                        if let (Some(a), Some(m)) = (o.time_to_goal_s, cell.manual.time_to_goal_s())
                        {
                            pairs.push((a, m));
                        }
                    }
                }
            }
            let share = |v: &[&Drive]| {
                v.iter().filter(|d| d.reached_goal).count() as f64 / v.len().max(1) as f64
            };
            let coll = |v: &[&Drive]| v.iter().filter(|d| d.collided).count();
            let ratio = ratio_of_means(&pairs, bootstrap.0, bootstrap.1);
            FrontierPoint {
                steer_scale: steer,
                brake_scale: brake,
                on_off_runs: on_off.len(),
                on_off_collisions: coll(&on_off),
                on_off_collisions_ci95: wilson95(coll(&on_off), on_off.len()),
                on_off_reached_goal: share(&on_off),
                human_runs: human.len(),
                human_collisions: coll(&human),
                human_reached_goal: share(&human),
                manual_collisions: manual_first,
                time_ratio: ratio.map(|r| r.0),
                time_ratio_ci95: ratio.map(|r| r.1),
                pairs: pairs.len(),
            }
        })
        .collect();
    Frontier {
        preset: cfg.preset.clone(),
        seeds: cfg.seeds,
        courses: courses.iter().map(|c| c.name.clone()).collect(),
        points,
        marks: Vec::new(),
    }
}

/// Which courses preset `name` was tuned on, in words.
pub fn tuned_on(name: &str) -> String {
    match veer_presets::by_name(name).map(|p| p.name) {
        Some("paper-fig4-tuned") => {
            "the Fig. 4 family's tuning set (`scenarios/fig4-family/fig4-1-*`)".into()
        }
        Some("veer-calibrated") => {
            "the suite's corridors (`veer_experiment::tune::CALIBRATION_COURSES`)".into()
        }
        Some("paper-table1") => "none: Table 1 as printed".into(),
        Some("lookahead") => "none: veer's own law, its defaults".into(),
        _ => "none: a baseline's defaults".into(),
    }
}

pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |x| format!("{x:.digits$}"))
}

/// `frontier.csv`: one row per grid point.
pub fn csv(f: &Frontier) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record([
        "steer_scale",
        "brake_scale",
        "on_off_runs",
        "on_off_collisions",
        "on_off_collision_rate_lo",
        "on_off_collision_rate_hi",
        "on_off_reached_goal",
        "human_runs",
        "human_collisions",
        "human_reached_goal",
        "manual_first_trial_collisions",
        "time_ratio",
        "time_ratio_lo",
        "time_ratio_hi",
        "pairs",
    ]);
    for p in &f.points {
        let ci = |k: usize| p.time_ratio_ci95.map(|c| c[k]);
        let wi = |k: usize| p.on_off_collisions_ci95.map(|c| c[k]);
        let _ = w.write_record([
            format!("{}", p.steer_scale),
            format!("{}", p.brake_scale),
            p.on_off_runs.to_string(),
            p.on_off_collisions.to_string(),
            opt(wi(0), 4),
            opt(wi(1), 4),
            format!("{:.4}", p.on_off_reached_goal),
            p.human_runs.to_string(),
            p.human_collisions.to_string(),
            format!("{:.4}", p.human_reached_goal),
            p.manual_collisions.to_string(),
            opt(p.time_ratio, 4),
            opt(ci(0), 4),
            opt(ci(1), 4),
            p.pairs.to_string(),
        ]);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// The check the frontier gives: some grid point has no on/off collision (else the law
/// has no safe point on these courses whatever its scales).
pub fn check(f: &Frontier) -> Check {
    let safe: Vec<&FrontierPoint> = f
        .points
        .iter()
        .filter(|p| p.on_off_collisions == 0 && p.on_off_reached_goal == 1.0)
        .collect();
    let best = safe
        .iter()
        .filter_map(|p| p.time_ratio.map(|r| (r, p)))
        .min_by(|a, b| (a.0 - 1.074).abs().total_cmp(&(b.0 - 1.074).abs()));
    Check::over(
        f.points.len(),
        "frontier: some grid point has no on/off collision and every on/off run at the goal",
        !safe.is_empty(),
        match best {
            Some((r, p)) => format!(
                "{} of {} points; the nearest the paper's 1.074: {} x steering, {} x braking, \
                 ratio {r:.3}",
                safe.len(),
                f.points.len(),
                p.steer_scale,
                p.brake_scale
            ),
            None => format!("{} of {} points", safe.len(), f.points.len()),
        },
    )
}

/// The report's section on the frontier.
pub fn markdown(f: &Frontier) -> String {
    let mut s = String::new();
    let runs = f.points.first().map_or(0, |p| p.on_off_runs);
    let _ = writeln!(
        s,
        "## Frontier: the paper's law over its steering and braking scales\n\n\
         `{}` with its steering gains times `steer` and its braking gains times `brake`, on \
         the {} courses above, {} seed index(es) per course and operator: {runs} on/off runs \
         and as many human-like runs with the assist per point, each paired with the main \
         plan's cell of the same seed. Ratio: on/off time over the manual series' last trial, \
         over cells where both reached the goal (bootstrap 95 % interval). Manual: the same \
         cells' first trials. `frontier.csv` has every column, `frontier.png` the plot.\n",
        f.preset,
        f.courses.len(),
        f.seeds
    );
    s.push_str(
        "| steer | brake | on/off coll. | on/off at goal | human + assist coll. | manual coll. | ratio (95 % CI) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for p in &f.points {
        let _ = writeln!(
            s,
            "| {} | {} | {} / {} | {:.1} % | {} / {} | {} | {} |",
            p.steer_scale,
            p.brake_scale,
            p.on_off_collisions,
            p.on_off_runs,
            100.0 * p.on_off_reached_goal,
            p.human_collisions,
            p.human_runs,
            p.manual_collisions,
            match (p.time_ratio, p.time_ratio_ci95) {
                (Some(r), Some(c)) => format!("{r:.3} ({:.3}-{:.3})", c[0], c[1]),
                (Some(r), None) => format!("{r:.3}"),
                _ => "-".into(),
            }
        );
    }
    let c = check(f);
    let _ = writeln!(
        s,
        "\n- [{}] {}: {}",
        if c.pass { "x" } else { " " },
        c.name,
        c.detail
    );
    if !f.marks.is_empty() {
        s.push_str(
            "\nThe experiment's presets of the same law, on the whole plan (marked on the plot):\n\n\
             | preset | tuned on | on/off ratio | on/off collision share | human + assist collision share |\n\
             |---|---|---|---|---|\n",
        );
        for m in &f.marks {
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {:.2} % | {:.2} % |",
                m.preset,
                m.tuned_on,
                opt(m.time_ratio, 3),
                100.0 * m.on_off_collision_share,
                100.0 * m.human_collision_share
            );
        }
    }
    s.push('\n');
    s
}

/// The plot: x the on/off time ratio, y the share of runs that collided (on/off, and the
/// human-like operators with the assist), every grid point; the paper's point (1.074, no
/// collision) and the experiment's presets marked.
pub fn figure(f: &Frontier) -> Vec<Figure> {
    let mut fig = Figure::new(
        format!(
            "Frontier: {} scaled, {} x {} grid, {} courses",
            f.preset,
            f.points
                .iter()
                .map(|p| p.steer_scale.to_bits())
                .collect::<std::collections::BTreeSet<_>>()
                .len(),
            f.points
                .iter()
                .map(|p| p.brake_scale.to_bits())
                .collect::<std::collections::BTreeSet<_>>()
                .len(),
            f.courses.len()
        ),
        "on/off time ratio, assisted / manual",
        "share of runs that collided",
    );
    let pts = |human: bool, safe: Option<bool>| -> Vec<(f64, f64)> {
        f.points
            .iter()
            .filter(|p| safe.is_none_or(|s| (p.on_off_collisions == 0) == s))
            .filter_map(|p| {
                let y = if human {
                    p.human_collisions as f64 / p.human_runs.max(1) as f64
                } else {
                    p.on_off_collisions as f64 / p.on_off_runs.max(1) as f64
                };
                p.time_ratio.map(|r| (r, y))
            })
            .collect()
    };
    // Each point's interval as a horizontal line.
    for p in &f.points {
        if let (Some(c), true) = (p.time_ratio_ci95, p.on_off_runs > 0) {
            let y = p.on_off_collisions as f64 / p.on_off_runs as f64;
            fig.series
                .push(Series::new("", vec![(c[0], y), (c[1], y)], Style::Faint(6)));
        }
    }
    fig.series.push(Series::new(
        "grid point, human-like operators with the assist",
        pts(true, None),
        Style::Points(5),
    ));
    fig.series.push(Series::new(
        "grid point, on/off: no collision",
        pts(false, Some(true)),
        Style::Points(2),
    ));
    fig.series.push(Series::new(
        "grid point, on/off: some collided",
        pts(false, Some(false)),
        Style::Points(1),
    ));
    let ys: Vec<f64> = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .collect();
    let top = ys.iter().copied().fold(0.0f64, f64::max).max(0.01);
    fig.series.push(Series::new(
        "",
        vec![(1.074, 0.0), (1.074, 0.5 * top)],
        Style::Line(0),
    ));
    fig.series.push(Series::new(
        "paper: 0 collisions, ratio 1.074 (and the vertical line)",
        vec![(1.074, 0.0)],
        Style::Points(0),
    ));
    for (i, m) in f.marks.iter().enumerate() {
        if let Some(r) = m.time_ratio {
            fig.series.push(Series::new(
                format!(
                    "{} (on/off, whole plan): ratio {r:.3}, {:.2} % collided",
                    m.preset,
                    100.0 * m.on_off_collision_share
                ),
                vec![(r, m.on_off_collision_share)],
                Style::Points([3, 4, 6][i % 3]),
            ));
        }
    }
    fig.y_range = Some((-0.05 * top, 1.1 * top));
    fig.share_y = true;
    vec![fig]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frontier_share_axis_passes_no_one_however_many_collide() {
        let point = |steer_scale, collisions| FrontierPoint {
            steer_scale,
            brake_scale: 1.0,
            on_off_runs: 10,
            on_off_collisions: collisions,
            on_off_collisions_ci95: None,
            on_off_reached_goal: 0.1,
            human_runs: 10,
            human_collisions: 9,
            human_reached_goal: 0.1,
            manual_collisions: 0,
            time_ratio: Some(1.0 + steer_scale / 10.0),
            time_ratio_ci95: None,
            pairs: 10,
        };
        let f = Frontier {
            preset: "veer-calibrated".into(),
            seeds: 1,
            courses: vec!["course-fig4".into()],
            points: vec![point(0.5, 10), point(1.0, 2), point(2.0, 0)],
            marks: vec![Mark {
                preset: "recommended".into(),
                time_ratio: Some(1.05),
                on_off_collision_share: 0.0,
                human_collision_share: 0.1,
                tuned_on: "course-fig4".into(),
            }],
        };
        let fig = figure(&f);
        let ((_, hi), beside) = veer_report::plot::drawn_y_range(&fig[0], (1000, 620));
        assert!(hi <= veer_report::plot::SHARE_TOP && beside, "{hi}");
    }

    #[test]
    fn a_grid_is_checked_against_the_experiments_seeds() {
        let f = FrontierConfig {
            preset: "veer-calibrated".into(),
            steer_scales: vec![1.0, 2.0],
            brake_scales: vec![0.5],
            seeds: 2,
        };
        f.validate(2).unwrap();
        assert_eq!(f.points(), vec![(1.0, 0.5), (2.0, 0.5)]);
        assert!(f.validate(1).unwrap_err().contains("frontier.seeds"));
        let bad = FrontierConfig {
            brake_scales: vec![],
            ..f.clone()
        };
        assert!(bad.validate(2).is_err());
        let bad = FrontierConfig {
            preset: "nope".into(),
            ..f
        };
        assert!(bad.validate(2).unwrap_err().contains("frontier.preset"));
        assert_eq!(jobs(2, 3, 2, 1).len(), 2 * 3 * 2 * 2);
    }
}
