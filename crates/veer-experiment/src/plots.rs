//! The experiment's figures, after the paper's: Fig. 5 (shaping laws), Fig. 6 (time to
//! goal per operator), Fig. 7-8 (stick voltages, position and orientation over time, one
//! assisted and one manual run) and a map of every trajectory on each course. Each is
//! returned as panels for `veer_report::plot::{svg, png}`.

use crate::protocol::{Cell, Plan};
use crate::report::Results;
use veer_assist::PAPER_RANGE_M;
use veer_assist::{Joystick, OperatorCommand, SensorConfig, Side};
use veer_report::plot::{Figure, Series, Style};
use veer_sim::episode::Trajectory;
use veer_sim::geometry::Shape;

/// Fig. 5: the steering (`g`) and braking (`h`) laws of the left sensors of each preset
/// over distance, from 0.05 m to 0.90 m. Two panels.
pub fn fig5(presets: &[(&str, &[SensorConfig])]) -> Vec<Figure> {
    let ds: Vec<f64> = (5..=90).map(|i| i as f64 / 100.0).collect();
    let mut steer = Figure::new(
        "Fig. 5: steering g(d) per sensor",
        "distance d (m)",
        "g (rad)",
    );
    let mut brake = Figure::new("Fig. 5: braking h(d) per sensor", "distance d (m)", "h (N)");
    let mut k = 0;
    for (name, sensors) in presets {
        for (i, s) in sensors
            .iter()
            .enumerate()
            .filter(|(_, s)| s.mount.side == Side::Left)
        {
            let label = format!("{name} sensor {} (l = {:.2} m)", i + 1, s.mount.offset_m);
            let pts = |law: veer_assist::Shaping| {
                ds.iter()
                    .map(|&d| (d, law.value(d, s.mount.range_max_m)))
                    .collect::<Vec<_>>()
            };
            steer
                .series
                .push(Series::new(label.clone(), pts(s.steer), Style::Line(k)));
            brake
                .series
                .push(Series::new(label, pts(s.brake), Style::Line(k)));
            k += 1;
        }
    }
    for f in [&mut steer, &mut brake] {
        let top = f
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .fold(0.0f64, f64::max);
        for (i, edge) in [PAPER_RANGE_M.0, PAPER_RANGE_M.1].into_iter().enumerate() {
            let label = if i == 0 {
                "sensor range 0.10-0.80 m"
            } else {
                ""
            };
            f.series.push(Series::new(
                label,
                vec![(edge, 0.0), (edge, top)],
                Style::Line(6),
            ));
        }
    }
    vec![steer, brake]
}

/// Fig. 6: mean time to goal per operator, manual (last trial) and assisted (on/off), with
/// 95 % intervals as vertical lines, every run as a faint point, and the paper's two means
/// as horizontal lines.
pub fn fig6(r: &Results, plan: &Plan, cells: &[Cell]) -> Vec<Figure> {
    let mut f = Figure::new(
        format!(
            "Fig. 6: time to goal ({} seeds x {} courses)",
            r.seeds,
            r.courses.len()
        ),
        "operator",
        "time to goal (s)",
    );
    let n = r.operators.len() as f64;
    f.x_names = r.operators.iter().map(|o| o.name.clone()).collect();
    f.x_range = Some((0.5, n + 0.5));
    for (mode, off, colour) in [
        ("manual (last trial)", -0.18, 0usize),
        ("assisted, on/off operator", 0.18, 1),
    ] {
        let pts: Vec<(f64, f64)> = cells
            .iter()
            .filter_map(|c| {
                let t = if colour == 0 {
                    c.manual.time_to_goal_s()
                } else {
                    c.assisted.time_to_goal_s
                }?;
                // spread the runs a little so they do not sit on one pixel
                let jitter = ((c.seed_index as f64 * 0.618_034).fract() - 0.5) * 0.12;
                Some((c.driver as f64 + 1.0 + off + jitter, t))
            })
            .collect();
        // each run in a light shade of its mean's colour: sky blue with blue, orange with
        // vermillion
        let (runs_colour, runs_label) = if colour == 0 {
            (5, "manual, each series")
        } else {
            (4, "assisted, each run")
        };
        f.series
            .push(Series::new(runs_label, pts, Style::Points(runs_colour)));
        let mut means = Vec::new();
        for (i, o) in r.operators.iter().enumerate() {
            let e = if colour == 0 {
                o.manual.time_estimate
            } else {
                o.assisted.time_estimate
            };
            if let Some(e) = e {
                let x = i as f64 + 1.0 + off;
                means.push((x, e.mean));
                f.series.push(Series::new(
                    "",
                    vec![(x, e.ci95[0]), (x, e.ci95[1])],
                    Style::Line(colour),
                ));
            }
        }
        f.series.push(Series::new(
            format!("{mode}: mean, 95 % CI"),
            means,
            Style::Points(colour),
        ));
    }
    for (label, t, colour) in [
        (
            "paper, manual mean 9.42 s",
            r.paper.mean_time_manual_s,
            0usize,
        ),
        (
            "paper, assisted mean 10.12 s",
            r.paper.mean_time_assisted_s,
            1,
        ),
    ] {
        f.series.push(Series::new(
            label,
            vec![(0.5, t), (n + 0.5, t)],
            Style::Line(colour),
        ));
    }
    f.x_range = Some((0.5, n + 0.5));
    let _ = plan;
    vec![f]
}

/// Fig. 7-8: (a) the stick voltages `V_s`, `V_f` that give the operator's command through
/// eq. 30-31, (b) the position `x`, `y` and (c) the heading over time, for one recorded
/// run. Three panels.
pub fn time_panels(title: &str, traj: &Trajectory) -> Vec<Figure> {
    let col = |n: &str| traj.column(n).unwrap_or_default();
    let t = col("t_s");
    let (steer, force) = (col("steer_operator_rad"), col("force_operator_n"));
    let j = Joystick::default();
    let (mut vs, mut vf) = (Vec::new(), Vec::new());
    for i in 0..t.len() {
        if !(steer[i].is_finite() && force[i].is_finite()) {
            continue; // the final row: nothing commanded
        }
        let (a, b) = j.voltages(&OperatorCommand {
            steer_rad: steer[i],
            force_n: force[i],
            stamp_s: t[i],
        });
        vs.push((t[i], a));
        vf.push((t[i], b));
    }
    let zip = |v: &[f64], k: f64| t.iter().zip(v).map(|(&a, &b)| (a, b * k)).collect();
    let mut a = Figure::new(
        format!("{title} (a) stick voltages (eq. 30-31)"),
        "time (s)",
        "voltage (V)",
    )
    .with(Series::new("V_s (steering)", vs, Style::Line(0)))
    .with(Series::new("V_f (force)", vf, Style::Line(1)));
    a.y_range = Some((0.0, 5.2));
    let mut b = Figure::new(format!("{title} (b) position"), "time (s)", "position (m)")
        .with(Series::new("x", zip(&col("x_m"), 1.0), Style::Line(0)))
        .with(Series::new("y", zip(&col("y_m"), 1.0), Style::Line(1)));
    let mut c = Figure::new(
        format!("{title} (c) orientation"),
        "time (s)",
        "heading (deg)",
    )
    .with(Series::new(
        "heading",
        zip(&col("heading_rad"), 180.0 / std::f64::consts::PI),
        Style::Line(2),
    ))
    .with(Series::new(
        "steering command (deg)",
        zip(&col("steer_rad"), 180.0 / std::f64::consts::PI),
        Style::Line(3),
    ));
    // The first contact, if any, as a vertical line across each panel.
    let contact = col("contact");
    if let Some(i) = contact.iter().position(|&c| c > 0.0) {
        let tc = t[i];
        for f in [&mut a, &mut b, &mut c] {
            let (_, (lo, hi)) = f.data_range();
            f.series.push(Series::new(
                format!("collision at {tc:.2} s"),
                vec![(tc, lo), (tc, hi)],
                Style::Line(6),
            ));
        }
    }
    vec![a, b, c]
}

/// The shapes of a world as wall polylines.
pub fn walls(shapes: &[Shape]) -> Vec<Series> {
    let pts = |v: &[veer_sim::geometry::Vec2], close: bool| {
        let mut p: Vec<(f64, f64)> = v.iter().map(|q| (q.x, q.y)).collect();
        if close && let Some(&f) = p.first() {
            p.push(f);
        }
        p
    };
    shapes
        .iter()
        .map(|s| {
            let p = match s {
                Shape::Segment { a, b } => vec![(a.x, a.y), (b.x, b.y)],
                Shape::Polyline { points } => pts(points, false),
                Shape::Polygon { points } => pts(points, true),
                Shape::Rect {
                    centre,
                    half_extents,
                    angle_rad,
                } => {
                    let (sn, cs) = angle_rad.sin_cos();
                    let mut v: Vec<(f64, f64)> = [
                        (-1.0, -1.0),
                        (1.0, -1.0),
                        (1.0, 1.0),
                        (-1.0, 1.0),
                        (-1.0, -1.0),
                    ]
                    .iter()
                    .map(|&(u, w)| {
                        let (x, y) = (u * half_extents.x, w * half_extents.y);
                        (centre.x + cs * x - sn * y, centre.y + sn * x + cs * y)
                    })
                    .collect();
                    v.shrink_to_fit();
                    v
                }
                Shape::Circle { centre, radius_m } => (0..=32)
                    .map(|i| {
                        let a = i as f64 / 32.0 * std::f64::consts::TAU;
                        (centre.x + radius_m * a.cos(), centre.y + radius_m * a.sin())
                    })
                    .collect(),
            };
            Series::new("", p, Style::Wall)
        })
        .collect()
}

/// A scenario's goal box (if it has one) and start point, labelled, for a map.
fn goal_and_start(scenario: &veer_sim::scenario::Scenario) -> Vec<Series> {
    let mut out = Vec::new();
    if let Some(g) = &scenario.setup.goal {
        let (a, b) = (g.min_m, g.max_m);
        out.push(Series::new(
            "goal",
            vec![
                (a[0], a[1]),
                (b[0], a[1]),
                (b[0], b[1]),
                (a[0], b[1]),
                (a[0], a[1]),
            ],
            // grey: the maps' tracks use the colours
            Style::Line(6),
        ));
    }
    let s = scenario.setup.start;
    out.push(Series::new("start", vec![(s.x_m, s.y_m)], Style::Points(3)));
    out
}

/// The map of one run (`veer run`): walls, the goal box, the centre of gravity's track,
/// the start, and the first contact if there was one.
pub fn run_map(scenario: &veer_sim::scenario::Scenario, traj: &Trajectory) -> Vec<Figure> {
    let mut f = Figure::new(
        format!("{}: the run", scenario.name),
        "world x (m)",
        "world y (m)",
    );
    f.equal_aspect = true;
    f.series = walls(&scenario.shapes);
    let col = |n: &str| traj.column(n).unwrap_or_default();
    let (x, y, contact) = (col("x_m"), col("y_m"), col("contact"));
    f.series.push(Series::new(
        "centre of gravity",
        x.iter().zip(&y).map(|(&a, &b)| (a, b)).collect(),
        Style::Line(0),
    ));
    f.series.extend(goal_and_start(scenario));
    if let Some(i) = contact.iter().position(|&c| c > 0.0) {
        f.series.push(Series::new(
            "first contact",
            vec![(x[i], y[i])],
            Style::Points(1),
        ));
    }
    vec![f]
}

/// A map of course `k`: walls, every manual trial (faint), every assisted run (faint) and
/// the manual collision points. Two panels: manual, assisted.
pub fn map(plan: &Plan, cells: &[Cell], k: usize) -> Vec<Figure> {
    let course = &plan.courses[k];
    let mine: Vec<&Cell> = cells.iter().filter(|c| c.course == k).collect();
    let base = |title: String| {
        let mut f = Figure::new(title, "world x (m)", "world y (m)");
        f.equal_aspect = true;
        f.series = walls(&course.scenario.shapes);
        f.series.extend(goal_and_start(&course.scenario));
        f
    };
    let track = |t: &[[f64; 2]]| t.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
    let mut manual = base(format!("{}: manual, every trial", course.name));
    let mut hits = Vec::new();
    for c in &mine {
        for d in &c.manual.trials {
            let colour = if d.collided { 1 } else { 0 };
            manual
                .series
                .push(Series::new("", track(&d.track_m), Style::Faint(colour)));
            if let Some(p) = d.collision_point_m {
                hits.push((p[0], p[1]));
            }
        }
    }
    manual.series.push(Series::new(
        format!("collision points ({})", hits.len()),
        hits,
        Style::Points(1),
    ));
    let mut assisted = base(format!("{}: with the assist", course.name));
    for c in &mine {
        assisted
            .series
            .push(Series::new("", track(&c.assisted.track_m), Style::Faint(2)));
        if let Some(h) = &c.human_assisted {
            assisted
                .series
                .push(Series::new("", track(&h.track_m), Style::Faint(3)));
        }
    }
    let hits: Vec<(f64, f64)> = mine
        .iter()
        .flat_map(|c| std::iter::once(&c.assisted).chain(c.human_assisted.as_ref()))
        .filter_map(|d| d.collision_point_m.map(|p| (p[0], p[1])))
        .collect();
    assisted.series.push(Series::new(
        format!("collision points ({})", hits.len()),
        hits,
        Style::Points(1),
    ));
    // legend entries for the faint families
    let key =
        |label: &str, colour| Series::new(label, vec![(f64::NAN, f64::NAN)], Style::Line(colour));
    manual.series.push(key("trial that reached the goal", 0));
    manual.series.push(key("trial that collided", 1));
    assisted.series.push(key("on/off operator", 2));
    if plan.human_assisted {
        assisted.series.push(key("human-like operator", 3));
    }
    vec![manual, assisted]
}
