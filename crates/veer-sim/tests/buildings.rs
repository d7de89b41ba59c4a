//! Generated building floors (`veer_sim::map::generate`): drivable routes, the same bytes
//! for the same seed, and the shipped set (`scenarios/buildings/`) is what the generator
//! draws.

use std::path::Path;
use veer_sim::map::generate::{self, Kind, ROUTE_CLEARANCE_MIN_M};
use veer_sim::scenario::Scenario;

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
