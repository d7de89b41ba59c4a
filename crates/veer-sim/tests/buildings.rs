//! Generated building floors (`veer_sim::map::generate`): drivable routes, the same bytes
//! for the same seed, and the shipped set (`scenarios/buildings/`) is what the generator
//! draws.

use std::path::Path;
use veer_sim::map::Occupancy;
use veer_sim::map::generate::{self, Kind, ROUTE_CLEARANCE_MIN_M};
use veer_sim::robot::Robot;
use veer_sim::scenario::Scenario;

/// Clearance the robot's body keeps from every wall along a route, m.
const BODY_MARGIN_M: f64 = 0.04;

/// Path samples and body-outline samples are this far apart, m.
const STEP_M: f64 = 0.01;

/// The default robot's smallest turning radius, m: wheelbase over the tangent of the
/// steering limit (of the rear axle's path, the bicycle model's kinematic limit).
fn min_turn_radius_m() -> f64 {
    let r = Robot::default();
    r.vehicle.wheelbase_m() / r.steering.max_angle_rad.tan()
}

/// The point `s_m` along `path` and the path's heading there (rad), the heading taken over
/// the chord from 0.03 m before to 0.03 m after (so a rounded corner's vertices turn it
/// smoothly).
fn along(path: &[[f64; 2]], cum: &[f64], s_m: f64) -> [f64; 2] {
    let s = s_m.clamp(0.0, cum[cum.len() - 1]);
    let i = cum.partition_point(|&c| c <= s).clamp(1, cum.len() - 1);
    let (a, b) = (path[i - 1], path[i]);
    let l = cum[i] - cum[i - 1];
    let t = if l > 0.0 { (s - cum[i - 1]) / l } else { 0.0 };
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// The least distance from the robot's body, placed every [`STEP_M`] along `path` with its
/// heading along the path's tangent, to a solid cell of `map` (looked for within 0.1 m),
/// and where it is. The outline is sampled every [`STEP_M`], so the true distance is at
/// most half a step less.
fn swept_clearance_m(map: &Occupancy, path: &[[f64; 2]]) -> (f64, [f64; 2]) {
    let fp = Robot::default().footprint;
    let (front, rear) = (
        fp.centre_offset_m + 0.5 * fp.length_m,
        fp.centre_offset_m - 0.5 * fp.length_m,
    );
    let half = 0.5 * fp.width_m;
    // The body's outline in its own frame (x forward from the centre of gravity, y left).
    let mut outline = Vec::new();
    let n_x = ((front - rear) / STEP_M).ceil() as usize;
    let n_y = (2.0 * half / STEP_M).ceil() as usize;
    for k in 0..=n_x {
        let x = rear + (front - rear) * k as f64 / n_x as f64;
        outline.push([x, -half]);
        outline.push([x, half]);
    }
    for k in 0..=n_y {
        let y = -half + 2.0 * half * k as f64 / n_y as f64;
        outline.push([rear, y]);
        outline.push([front, y]);
    }
    let mut cum = vec![0.0];
    for w in path.windows(2) {
        let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        cum.push(cum[cum.len() - 1] + d);
    }
    let total = cum[cum.len() - 1];
    let mut worst = (f64::INFINITY, path[0]);
    let n = (total / STEP_M).ceil() as usize;
    for k in 0..=n {
        let s = total * k as f64 / n as f64;
        let p = along(path, &cum, s);
        let (a, b) = (along(path, &cum, s - 0.03), along(path, &cum, s + 0.03));
        let h = (b[1] - a[1]).atan2(b[0] - a[0]);
        let (sin, cos) = h.sin_cos();
        for q in &outline {
            let w = [
                p[0] + q[0] * cos - q[1] * sin,
                p[1] + q[0] * sin + q[1] * cos,
            ];
            let c = generate::clearance_m(map, w, 0.1);
            if c < worst.0 {
                worst = (c, p);
            }
        }
    }
    worst
}

/// The tightest radius of `path` (a polyline whose corners are arcs drawn as short
/// chords), m, and where: over every pair of its segments at least 0.05 m apart, the
/// distance between their middles over the heading change between them, with 0.05 rad
/// allowed for the millimetre rounding of the points. Also the largest turn at one vertex, rad: a corner
/// that is not rounded turns at once.
fn tightest_radius_m(path: &[[f64; 2]]) -> (f64, [f64; 2], f64) {
    let seg: Vec<([f64; 2], f64, f64)> = path
        .windows(2)
        .map(|w| {
            let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            (
                [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])],
                dy.atan2(dx),
                dx.hypot(dy),
            )
        })
        .collect();
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    let mut worst = (f64::INFINITY, path[0], 0.0f64);
    for i in 0..seg.len() {
        if i + 1 < seg.len() {
            worst.2 = worst.2.max(wrap(seg[i + 1].1 - seg[i].1).abs());
        }
        // Distance along the path from segment i's middle to segment j's, and the heading
        // change accumulated over it.
        let (mut d, mut turn) = (0.5 * seg[i].2, 0.0);
        for j in i + 1..seg.len() {
            d += 0.5 * seg[j].2;
            turn += wrap(seg[j].1 - seg[j - 1].1);
            let excess = turn.abs() - 0.05;
            if d >= 0.05 && excess > 0.0 && d / excess < worst.0 {
                worst = (d / excess, seg[j].0, worst.2);
            }
            d += 0.5 * seg[j].2;
            if d > 1.5 {
                break;
            }
        }
    }
    worst
}

#[test]
fn the_robots_body_swept_along_every_route_keeps_clear_and_no_turn_is_too_tight() {
    let r_min = min_turn_radius_m();
    assert!((0.22..0.24).contains(&r_min), "{r_min}");
    let mut failures = Vec::new();
    for kind in Kind::ALL {
        for seed in 1..=8 {
            let b = generate::generate(kind, seed);
            for r in &b.routes {
                let (c, at) = swept_clearance_m(&b.map, &r.path_m);
                if c < BODY_MARGIN_M + 0.5 * STEP_M {
                    failures.push(format!(
                        "{} {}: the body comes {c:.3} m from a wall at ({:.2}, {:.2})",
                        b.name(),
                        r.name,
                        at[0],
                        at[1]
                    ));
                }
                let (radius, at, sharpest) = tightest_radius_m(&r.path_m);
                if radius < r_min {
                    failures.push(format!(
                        "{} {}: a turn of {radius:.3} m radius at ({:.2}, {:.2}), below {r_min:.3} m",
                        b.name(),
                        r.name,
                        at[0],
                        at[1]
                    ));
                }
                if sharpest > 0.25 {
                    failures.push(format!(
                        "{} {}: a corner turning {sharpest:.2} rad at once",
                        b.name(),
                        r.name
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The floors shipped in `scenarios/buildings/`: seed 1 of each kind for tuning, seed 2
/// held out (docs/buildings.md).
const SHIPPED: [(Kind, u64); 6] = [
    (Kind::Office, 1),
    (Kind::Maze, 1),
    (Kind::Mall, 1),
    (Kind::Office, 2),
    (Kind::Maze, 2),
    (Kind::Mall, 2),
];

#[test]
fn every_route_keeps_the_robots_half_width_and_a_margin_from_every_wall() {
    for kind in Kind::ALL {
        for seed in 1..=8 {
            let b = generate::generate(kind, seed);
            assert!(!b.routes.is_empty(), "{}", b.name());
            for r in &b.routes {
                let c = b.route_clearance_m(r);
                assert!(
                    c >= ROUTE_CLEARANCE_MIN_M,
                    "{} {}: clearance {c:.3} m below {ROUTE_CLEARANCE_MIN_M} m",
                    b.name(),
                    r.name
                );
                // The body at the start (0.11 m behind the centre of gravity) is clear too.
                let (s, h) = (r.path_m[0], r.start_heading_rad);
                let rear = [s[0] - 0.11 * h.cos(), s[1] - 0.11 * h.sin()];
                assert!(
                    generate::clearance_m(&b.map, rear, 0.5) >= generate::ROBOT_HALF_WIDTH_M,
                    "{} {}: the start's rear is in a wall",
                    b.name(),
                    r.name
                );
                // The goal is on the route's end, and the route is of a building's length.
                let end = r.path_m[r.path_m.len() - 1];
                assert!(
                    (r.goal_min_m[0]..=r.goal_max_m[0]).contains(&end[0])
                        && (r.goal_min_m[1]..=r.goal_max_m[1]).contains(&end[1])
                );
                assert!(
                    (2.0..20.0).contains(&r.length_m()),
                    "{} {}",
                    b.name(),
                    r.name
                );
            }
        }
    }
}

#[test]
fn a_seed_gives_the_same_bytes_and_another_seed_another_building() {
    for kind in Kind::ALL {
        let a = generate::generate(kind, 5).files();
        let b = generate::generate(kind, 5).files();
        assert_eq!(a, b, "{kind:?}");
        let c = generate::generate(kind, 6).files();
        assert_ne!(a[0].1, c[0].1, "{kind:?}: seeds 5 and 6 drew the same map");
    }
}

#[test]
fn the_shipped_buildings_are_the_generators_and_their_routes_load() {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/buildings"
    ));
    let regenerate = std::env::var_os("VEER_REGENERATE").is_some();
    for (kind, seed) in SHIPPED {
        let b = generate::generate(kind, seed);
        for (name, bytes) in b.files() {
            let path = dir.join(&name);
            if regenerate {
                std::fs::create_dir_all(dir).unwrap();
                std::fs::write(&path, &bytes).unwrap();
            }
            let shipped = std::fs::read(&path)
                .unwrap_or_else(|e| panic!("{name}: {e} (VEER_REGENERATE=1 writes it)"));
            assert!(
                shipped == bytes,
                "{name} is not what the generator draws (VEER_REGENERATE=1 rewrites it)"
            );
            if name.ends_with(".toml") {
                let s = Scenario::load(&path).unwrap();
                assert!(s.setup.world.segment_count() > 20, "{name}");
            }
        }
    }
}
