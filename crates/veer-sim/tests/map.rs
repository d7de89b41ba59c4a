//! Occupancy-grid maps as worlds: a corridor drawn as a PGM reads as the same corridor drawn
//! as walls (within one cell), a run on it ends as the run on the walls does, and the
//! shipped building floor is the one veer draws.

use std::path::{Path, PathBuf};
use veer_sim::episode;
use veer_sim::geometry::Vec2;
use veer_sim::map;
use veer_sim::scenario::Scenario;
use veer_sim::sim::Simulator;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("veer-map-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// corridor-straight's corridor (0.70 m wide, from x = -0.3 to 5.3 m, closed behind the
/// start) as a map of `res` m cells whose grid is offset from the walls by a third of a cell.
fn corridor_map(d: &Path, res: f64) {
    let (x0, y0) = (-0.5 - res / 3.0, -0.6 - res / 3.0);
    let (w, h) = (((6.0) / res).ceil() as usize, (1.2 / res).ceil() as usize);
    let mut free = vec![false; w * h];
    for r in 0..h {
        for c in 0..w {
            let (x, y) = (x0 + (c as f64 + 0.5) * res, y0 + (r as f64 + 0.5) * res);
            free[r * w + c] = (-0.3..5.3).contains(&x) && (-0.35..0.35).contains(&y);
        }
    }
    std::fs::write(d.join("corridor.pgm"), map::write_pgm(w, h, &free)).unwrap();
    std::fs::write(
        d.join("corridor.yaml"),
        format!(
            "image: corridor.pgm\nresolution: {res}\norigin: [{x0}, {y0}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n"
        ),
    )
    .unwrap();
}

fn with_map(walls: &str, d: &Path) -> Scenario {
    // The shipped corridor, its walls replaced by the map.
    let text = walls;
    let start = text.find("[world]").unwrap();
    let end = text.find("[start]").unwrap();
    let mapped = format!(
        "{}[world]\nmap = \"corridor.yaml\"\n\n{}",
        &text[..start],
        &text[end..]
    );
    Scenario::parse_in(&mapped, "mapped.toml", "mapped", Some(d)).unwrap()
}

#[test]
fn a_corridor_drawn_as_a_map_reads_and_drives_as_the_same_corridor_drawn_as_walls() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/corridor-straight.toml"
    ))
    .unwrap();
    let walls = Scenario::parse(&text, "corridor-straight.toml", "c").unwrap();
    let d = dir("corridor");
    let res = 0.02;
    corridor_map(&d, res);
    let mapped = with_map(&text, &d);
    let (a, b) = (&walls.setup.world, &mapped.setup.world);
    // Rays from poses along the corridor, every direction: the same reading within a cell
    // (0.8 m sensor range). The walls' corridor is open at its far end and the map's is
    // closed by the image's edge, so origins stay 0.8 m short of it.
    let mut compared = 0;
    for i in 0..45 {
        for k in 0..36 {
            let o = Vec2::new(0.0 + 0.1 * i as f64, -0.25 + 0.01 * (i % 50) as f64);
            let dir = Vec2::from_angle(k as f64 * std::f64::consts::TAU / 36.0);
            let (ra, rb) = (a.cast_ray(o, dir, 0.8), b.cast_ray(o, dir, 0.8));
            match (ra, rb) {
                (Some(x), Some(y)) => {
                    // A cell's width along the ray: at most res / |cos| of the angle to the
                    // wall's normal; grazing rays are left out.
                    let cos = dir.y.abs().max(dir.x.abs());
                    if cos > 0.3 {
                        assert!(
                            (x - y).abs() <= res / cos + 1e-9,
                            "{o:?} {dir:?}: {x} vs {y}"
                        );
                        compared += 1;
                    }
                }
                (None, None) => {}
                (x, y) => {
                    // Only at the edge of the range can one hit and the other not.
                    let hit = x.or(y).unwrap();
                    assert!(hit > 0.8 - 2.0 * res, "{o:?} {dir:?}: {x:?} vs {y:?}");
                }
            }
        }
    }
    assert!(compared > 500, "{compared}");
    // The closed loop: both reach the goal, with clearances within 2 cm.
    let run = |s: &Scenario| {
        let mut sim = Simulator::new(s.setup.clone());
        let mut op = s.operator.build(&s.path_m).unwrap();
        episode::run(&mut sim, op.as_mut(), s.seed, false)
            .unwrap()
            .0
    };
    let (sa, sb) = (run(&walls), run(&mapped));
    assert!(sa.reached_goal && !sa.collided, "{sa:?}");
    assert!(sb.reached_goal && !sb.collided, "{sb:?}");
    let (ca, cb) = (sa.min_clearance_m.unwrap(), sb.min_clearance_m.unwrap());
    assert!((ca - cb).abs() <= 0.02, "clearance {ca} vs {cb}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_shipped_building_floor_is_the_one_veer_draws() {
    let (w, h, free) = map::building_floor(0.025);
    let pgm = map::write_pgm(w, h, &free);
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/maps/building.pgm"
    );
    if std::env::var_os("VEER_REGENERATE").is_some() {
        std::fs::write(shipped, &pgm).unwrap();
    }
    assert_eq!(
        std::fs::read(shipped).unwrap(),
        pgm,
        "VEER_REGENERATE=1 rewrites it"
    );
    // And the course on it loads, with the map's walls as its world.
    let s = Scenario::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/map-building.toml"
    )))
    .unwrap();
    assert!(s.setup.world.segment_count() > 20);
}
