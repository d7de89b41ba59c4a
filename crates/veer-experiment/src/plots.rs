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
    mark_contact(traj, &mut [&mut a, &mut b, &mut c]);
    vec![a, b, c]
}

/// The first contact of a recorded run, if any, as a vertical line across each panel.
fn mark_contact(traj: &Trajectory, panels: &mut [&mut Figure]) {
    let (t, contact) = (
        traj.column("t_s").unwrap_or_default(),
        traj.column("contact").unwrap_or_default(),
    );
    if let Some(i) = contact.iter().position(|&c| c > 0.0) {
        let tc = t[i];
        for f in panels.iter_mut() {
            let (_, (lo, hi)) = f.data_range();
            f.series.push(Series::new(
                format!("collision at {tc:.2} s"),
                vec![(tc, lo), (tc, hi)],
                Style::Line(6),
            ));
        }
    }
}

/// What the assist did in a recorded run, on the time axis of [`time_panels`]: (d) the
/// speed, (e) the forces (the operator's, the one sent and the assist's braking, the sum
/// of the sensors' contributions), (f) the steering correction sent (the steering sent
/// less the operator's) and (g) each sensor's reading (gaps: no return). Four panels, from
/// the trajectory's columns alone.
pub fn assist_panels(title: &str, traj: &Trajectory) -> Vec<Figure> {
    let col = |n: &str| traj.column(n).unwrap_or_default();
    let t = col("t_s");
    let zip = |v: &[f64]| -> Vec<(f64, f64)> { t.iter().zip(v).map(|(&a, &b)| (a, b)).collect() };
    // The sensors, in column order, by their range columns.
    let sensors: Vec<&str> = traj
        .columns
        .iter()
        .filter_map(|c| c.strip_prefix("range_")?.strip_suffix("_m"))
        .collect();
    let sum = |what: &str| -> Vec<f64> {
        let cols: Vec<Vec<f64>> = sensors
            .iter()
            .filter_map(|n| {
                traj.column(&format!(
                    "{what}_{n}_{}",
                    if what == "brake" { "n" } else { "rad" }
                ))
            })
            .collect();
        (0..t.len())
            .map(|i| cols.iter().map(|c| c[i]).sum())
            .collect()
    };
    let d = Figure::new(format!("{title} (d) speed"), "time (s)", "speed (m/s)")
        .with(Series::new(
            "forward u_x",
            zip(&col("ux_mps")),
            Style::Line(0),
        ))
        .with(Series::new(
            "lateral u_y",
            zip(&col("uy_mps")),
            Style::Line(1),
        ));
    let e = Figure::new(format!("{title} (e) forces"), "time (s)", "force (N)")
        .with(Series::new(
            "operator's force",
            zip(&col("force_operator_n")),
            Style::Line(0),
        ))
        .with(Series::new(
            "force sent",
            zip(&col("force_n")),
            Style::Line(1),
        ))
        .with(Series::new(
            "assist's braking (sum over the sensors)",
            zip(&sum("brake")),
            Style::Line(2),
        ));
    let (sent, op) = (col("steer_rad"), col("steer_operator_rad"));
    let correction: Vec<f64> = sent.iter().zip(&op).map(|(s, o)| s - o).collect();
    let f = Figure::new(
        format!("{title} (f) steering correction (+ left)"),
        "time (s)",
        "steering (rad)",
    )
    .with(Series::new(
        "correction sent (sent - operator's)",
        zip(&correction),
        Style::Line(3),
    ))
    .with(Series::new(
        "sum of the sensors' contributions",
        zip(&sum("steer")),
        Style::Line(5),
    ));
    let mut g = Figure::new(
        format!("{title} (g) sensor readings (gaps: no return)"),
        "time (s)",
        "range (m)",
    );
    for (k, n) in sensors.iter().enumerate() {
        g.series.push(Series::new(
            *n,
            zip(&col(&format!("range_{n}_m"))),
            Style::Line(k),
        ));
    }
    let (mut d, mut e, mut f) = (d, e, f);
    mark_contact(traj, &mut [&mut d, &mut e, &mut f, &mut g]);
    vec![d, e, f, g]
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

/// The footprint's outline (closed, five points) with the centre of gravity at `(x, y)`
/// and heading `heading_rad`, world frame, m.
pub fn footprint_outline(
    footprint: &veer_sim::robot::Footprint,
    x_m: f64,
    y_m: f64,
    heading_rad: f64,
) -> Vec<(f64, f64)> {
    let r = veer_sim::geometry::OrientedRect::from_pose(
        x_m,
        y_m,
        heading_rad,
        footprint.centre_offset_m,
        footprint.length_m / 2.0,
        footprint.width_m / 2.0,
    );
    let c = r.corners();
    c.iter().chain(&c[..1]).map(|p| (p.x, p.y)).collect()
}

/// The pose `(x, y, heading)` of the recorded run at time `t_s`, between the two rows
/// around it (the heading the short way round); `None` outside the rows.
fn pose_at(t: &[f64], x: &[f64], y: &[f64], h: &[f64], t_s: f64) -> Option<(f64, f64, f64)> {
    let i = t.iter().position(|&ti| ti >= t_s)?;
    if i == 0 || t[i] == t_s {
        return Some((x[i], y[i], h[i]));
    }
    let s = (t_s - t[i - 1]) / (t[i] - t[i - 1]);
    let dh = (h[i] - h[i - 1] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    Some((
        x[i - 1] + s * (x[i] - x[i - 1]),
        y[i - 1] + s * (y[i] - y[i - 1]),
        h[i - 1] + s * dh,
    ))
}

/// Seconds between the pale footprints on a run's map.
pub const FOOTPRINT_EVERY_S: f64 = 1.0;

/// The map of one run (`veer run`): walls, the goal box, the centre of gravity's track,
/// the start, the footprint's outline at the start and every [`FOOTPRINT_EVERY_S`]
/// (pale), and if the robot touched the world, the footprint at the first contact and
/// the contact point (`summary.collision_point_m`, on the footprint's edge).
pub fn run_map(
    scenario: &veer_sim::scenario::Scenario,
    traj: &Trajectory,
    summary: &veer_sim::episode::Summary,
) -> Vec<Figure> {
    let mut f = Figure::new(
        format!("{}: the run", scenario.name),
        "world x (m)",
        "world y (m)",
    );
    f.equal_aspect = true;
    f.series = walls(&scenario.shapes);
    let col = |n: &str| traj.column(n).unwrap_or_default();
    let (t, x, y, h) = (col("t_s"), col("x_m"), col("y_m"), col("heading_rad"));
    let footprint = &scenario.setup.robot.footprint;
    // Pale outlines first, so that the track and the contact are drawn over them.
    let mut next_s = f64::NEG_INFINITY;
    let mut pale = Vec::new();
    for i in 0..t.len() {
        if t[i] >= next_s && x[i].is_finite() && y[i].is_finite() && h[i].is_finite() {
            if !pale.is_empty() {
                pale.push((f64::NAN, f64::NAN));
            }
            pale.extend(footprint_outline(footprint, x[i], y[i], h[i]));
            next_s = t[i] + FOOTPRINT_EVERY_S;
        }
    }
    f.series.push(Series::new(
        format!("footprint at the start and every {FOOTPRINT_EVERY_S} s"),
        pale,
        Style::Faint(0),
    ));
    f.series.push(Series::new(
        "centre of gravity",
        x.iter().zip(&y).map(|(&a, &b)| (a, b)).collect(),
        Style::Line(0),
    ));
    f.series.extend(goal_and_start(scenario));
    if let (Some(tc), Some(p)) = (summary.collision_time_s, summary.collision_point_m) {
        if let Some((xc, yc, hc)) = pose_at(&t, &x, &y, &h, tc) {
            f.series.push(Series::new(
                format!("footprint at the first contact ({tc:.2} s)"),
                footprint_outline(footprint, xc, yc, hc),
                Style::Line(1),
            ));
        }
        f.series.push(Series::new(
            "first contact",
            vec![(p[0], p[1])],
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

#[cfg(test)]
mod tests {
    use super::*;
    use veer_report::plot::{pixel_of, svg};
    use veer_sim::episode::Summary;
    use veer_sim::scenario::Scenario;
    use veer_sim::sim::Simulator;

    /// A run straight into a wall at an angle, the assist off: it ends at the first
    /// contact, at a corner of the footprint well ahead of the centre of gravity.
    fn into_the_wall() -> (Scenario, Summary, Trajectory) {
        let text = "name = \"t\"\n[assist]\nenabled = false\n[timing]\nduration_s = 10.0\n\
                    [world]\n[[world.walls]]\npoints = [[1.0, -2.0], [1.0, 2.0]]\n\
                    [start]\nx_m = 0.0\ny_m = 0.0\nheading_rad = 0.4\n\
                    [operator]\nkind = \"constant\"\nforce_n = 0.3\n";
        let s = Scenario::parse(text, "t.toml", "t").unwrap();
        let mut sim = Simulator::new(s.setup.clone());
        let mut op = s.operator.build(&s.path_m).unwrap();
        let (summary, traj) = veer_sim::episode::run(&mut sim, op.as_mut(), 1, true).unwrap();
        assert!(summary.collided, "{summary:?}");
        (s, summary, traj.unwrap())
    }

    /// The centres of the SVG's filled circles of colour `hex`.
    fn circles(svg: &str, hex: &str) -> Vec<(f64, f64)> {
        let attr = |c: &str, name: &str| -> Option<f64> {
            let v = c.split(&format!(" {name}=\"")).nth(1)?;
            v.split('"').next()?.parse().ok()
        };
        svg.split("<circle")
            .skip(1)
            .map(|c| c.split('>').next().unwrap_or(""))
            .filter(|c| c.contains(&format!("fill=\"{hex}\"")))
            .filter_map(|c| Some((attr(c, "cx")?, attr(c, "cy")?)))
            .collect()
    }

    #[test]
    fn the_first_contact_is_drawn_where_the_footprint_touched() {
        let (s, summary, traj) = into_the_wall();
        let p = summary.collision_point_m.unwrap();
        let map = run_map(&s, &traj, &summary);
        let size = (900, 420);
        let drawn = svg(&map, size).unwrap();
        let want = pixel_of(&map[0], size, (p[0], p[1])).unwrap();
        // Vermillion circles: the contact and its legend entry.
        let dots = circles(&drawn, "#D55E00");
        let at = |q: (i32, i32)| {
            dots.iter()
                .any(|d| (d.0 - q.0 as f64).abs() <= 1.0 && (d.1 - q.1 as f64).abs() <= 1.0)
        };
        assert!(at(want), "no dot at {want:?}: {dots:?}");
        // Not at the centre of gravity at the contact, which is well away from the wall.
        let last = traj.row(traj.len() - 1);
        let cog = pixel_of(&map[0], size, (last[1], last[2])).unwrap();
        assert!(
            (cog.0 - want.0).abs() + (cog.1 - want.1).abs() > 5,
            "{cog:?} {want:?}"
        );
        assert!(!at(cog));
        // The footprint at the contact is drawn, and the contact point is on its edge.
        let outline = &map[0]
            .series
            .iter()
            .find(|x| x.label.starts_with("footprint at the first contact"))
            .expect("the footprint at the contact")
            .points;
        let to_edge = outline
            .windows(2)
            .map(|e| {
                let (a, b) = (e[0], e[1]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let u =
                    (((p[0] - a.0) * dx + (p[1] - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                (p[0] - a.0 - u * dx).hypot(p[1] - a.1 - u * dy)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(to_edge < 0.005, "{to_edge} m from the footprint's edge");
        assert!(drawn.contains("footprint at the start"));
    }

    #[test]
    fn a_run_without_contact_has_no_contact_on_its_map() {
        let (s, mut summary, traj) = into_the_wall();
        summary.collided = false;
        summary.collision_point_m = None;
        summary.collision_time_s = None;
        let map = run_map(&s, &traj, &summary);
        assert!(map[0].series.iter().all(|x| !x.label.contains("contact")));
    }

    #[test]
    fn the_assist_panels_draw_the_rows_speed_forces_correction_and_ranges() {
        let names = ["front_left".to_string(), "side_right".to_string()];
        let columns = veer_sim::episode::columns(&names);
        let mut values = Vec::new();
        for i in 0..3 {
            let k = i as f64;
            let row: Vec<(&str, f64)> = vec![
                ("t_s", 0.01 * k),
                ("ux_mps", 0.3 + k),
                ("uy_mps", -0.01),
                ("steer_operator_rad", 0.1),
                ("force_operator_n", 0.3),
                ("steer_rad", 0.1 + 0.02 * k),
                ("force_n", 0.5 - 0.25 * k),
                ("range_front_left_m", if i == 1 { f64::NAN } else { 0.5 }),
                ("steer_front_left_rad", 0.01 * k),
                ("brake_front_left_n", 0.05 * k),
                ("range_side_right_m", 0.7),
                ("steer_side_right_rad", 0.01 * k),
                ("brake_side_right_n", 0.05 * k),
            ];
            for c in &columns {
                values.push(row.iter().find(|r| r.0 == c).map_or(0.0, |r| r.1));
            }
        }
        let traj = Trajectory { columns, values };
        let p = assist_panels("t:", &traj);
        assert_eq!(p.len(), 4);
        let series = |f: &Figure, label: &str| {
            f.series
                .iter()
                .find(|s| s.label.starts_with(label))
                .unwrap_or_else(|| panic!("no `{label}` in {}", f.title))
                .points
                .clone()
        };
        assert!(p[0].y_label.contains("m/s") && p[1].y_label.contains("(N)"));
        assert!(p[2].y_label.contains("rad") && p[3].y_label.contains("(m)"));
        assert_eq!(series(&p[0], "forward")[2], (0.02, 2.3));
        assert_eq!(series(&p[1], "assist's braking")[2].1, 0.2);
        assert_eq!(series(&p[1], "force sent")[1], (0.01, 0.25));
        let c = series(&p[2], "correction sent")[2].1;
        assert!((c - 0.04).abs() < 1e-12, "{c}");
        let c = series(&p[2], "sum of the sensors")[2].1;
        assert!((c - 0.04).abs() < 1e-12, "{c}");
        let r = series(&p[3], "front_left");
        assert!(r[1].1.is_nan() && r[2].1 == 0.5);
        assert_eq!(series(&p[3], "side_right").len(), 3);
        assert_eq!(p[3].series.len(), 2);
    }
}
