//! The Fig. 4 family (`veer_sim::map::fig4`): the shipped files are what the generator
//! draws, every member loads, and the robot's body swept along each member's centre line
//! keeps clear of every wall and of the obstacle.

use std::path::Path;
use veer_sim::geometry::OrientedRect;
use veer_sim::map::fig4::{self, EVALUATION_SEED, TUNING_SEED};
use veer_sim::map::generate;
use veer_sim::robot::Robot;
use veer_sim::scenario::Scenario;

/// Clearance the body keeps from every wall along the centre line, m (as the building
/// routes' test asks).
const BODY_MARGIN_M: f64 = 0.04;

/// Path samples are this far apart, m.
const STEP_M: f64 = 0.01;

fn dir() -> &'static Path {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig4-family"
    ))
}

/// The least clearance of the body placed every [`STEP_M`] along `path` with its heading on
/// the path's tangent (over the chord from 0.03 m before to 0.03 m after), and where.
fn swept_clearance_m(s: &Scenario, path: &[[f64; 2]]) -> (f64, [f64; 2]) {
    let fp = Robot::default().footprint;
    let mut cum = vec![0.0];
    for w in path.windows(2) {
        cum.push(cum[cum.len() - 1] + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let total = cum[cum.len() - 1];
    let along = |d: f64| {
        let d = d.clamp(0.0, total);
        let i = cum.partition_point(|&c| c <= d).clamp(1, cum.len() - 1);
        let (a, b) = (path[i - 1], path[i]);
        let l = cum[i] - cum[i - 1];
        let t = if l > 0.0 { (d - cum[i - 1]) / l } else { 0.0 };
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    };
    let mut worst = (f64::INFINITY, path[0]);
    // From where the body's rear clears the wall behind the start to where its front
    // reaches the far end: the start pose and the goal.
    let n = (total / STEP_M).ceil() as usize;
    for k in 0..=n {
        let d = total * k as f64 / n as f64;
        let p = along(d);
        if p[0] < 0.0 || p[0] > path[path.len() - 1][0] - 0.2 {
            continue;
        }
        let (a, b) = (along(d - 0.03), along(d + 0.03));
        let h = (b[1] - a[1]).atan2(b[0] - a[0]);
        let rect = OrientedRect::from_pose(
            p[0],
            p[1],
            h,
            fp.centre_offset_m,
            0.5 * fp.length_m,
            0.5 * fp.width_m,
        );
        let c = s.setup.world.rect_clearance(&rect);
        if c < worst.0 {
            worst = (c, p);
        }
    }
    worst
}

#[test]
fn the_shipped_members_are_the_generators_and_load() {
    let regenerate = std::env::var_os("VEER_REGENERATE").is_some();
    for seed in [TUNING_SEED, EVALUATION_SEED] {
        for (name, text) in fig4::files(seed, fig4::members_of(seed)) {
            let path = dir().join(&name);
            if regenerate {
                std::fs::create_dir_all(dir()).unwrap();
                std::fs::write(&path, &text).unwrap();
            }
            let shipped = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{name}: {e} (VEER_REGENERATE=1 writes it)"));
            assert!(
                shipped == text,
                "{name} is not what the generator draws (VEER_REGENERATE=1 rewrites it)"
            );
            let s = Scenario::load(&path).unwrap();
            assert_eq!(format!("{}.toml", s.name), name);
        }
    }
    // Nothing else in the folder: a member left over from another draw would be run by
    // no configuration and checked by no test.
    let mut shipped: Vec<String> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    shipped.sort();
    let mut want: Vec<String> = [TUNING_SEED, EVALUATION_SEED]
        .iter()
        .flat_map(|&s| fig4::files(s, fig4::members_of(s)).into_iter().map(|f| f.0))
        .collect();
    want.sort();
    assert_eq!(shipped, want);
}

#[test]
fn the_body_swept_along_every_members_centre_line_keeps_clear() {
    let min_radius = generate::min_turn_radius_m(&Robot::default());
    for seed in [TUNING_SEED, 2, 3, EVALUATION_SEED] {
        for (m, (name, text)) in fig4::members(seed, 16).iter().zip(fig4::files(seed, 16)) {
            let s = Scenario::parse(&text, &name, &m.name()).unwrap();
            let path = &s.path_m;
            let (c, at) = swept_clearance_m(&s, path);
            assert!(
                c >= BODY_MARGIN_M,
                "{name}: the body comes within {c:.3} m of a wall at {at:?}"
            );
            // The corners are arcs the robot can turn: the radius is above its smallest.
            assert!(generate::turn_radius_m() > min_radius);
            // The goal is at the centre line's end, inside the corridor.
            let end = path[path.len() - 1];
            let goal = s.setup.goal.expect("a goal");
            assert!(
                goal.contains(end[0], end[1]),
                "{name}: the path ends outside the goal"
            );
        }
    }
}
