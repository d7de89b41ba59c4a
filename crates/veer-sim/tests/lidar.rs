//! The planar laser scanner in the closed loop: the `lidar` layout's scan, binned into the
//! assist's sectors, drives veer's own law through the shipped lidar scenarios.

use veer_sim::episode;
use veer_sim::operator::OnOff;
use veer_sim::scenario::Scenario;
use veer_sim::sim::Simulator;

fn shipped(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(std::path::Path::new(&path)).unwrap()
}

/// Runs `scenario` with the on/off operator and seed `seed`: the summary and the
/// trajectory's bits.
fn on_off(scenario: &Scenario, seed: u64) -> (episode::Summary, Vec<u64>) {
    let mut sim = Simulator::new(scenario.setup.clone());
    let (summary, traj) =
        episode::run(&mut sim, &mut OnOff::default(), seed, true).expect("the run is computed");
    let bits = traj.unwrap().values.iter().map(|v| v.to_bits()).collect();
    (summary, bits)
}

#[test]
fn the_lidar_robot_drives_the_shipped_corridor_and_corner_without_contact() {
    for name in ["lidar-corridor-straight", "lidar-corner-90-left"] {
        let sc = shipped(name);
        assert_eq!(sc.setup.robot.sensors.len(), 12, "{name}");
        for seed in [1, 2] {
            let (s, _) = on_off(&sc, seed);
            assert!(!s.collided && s.reached_goal, "{name}, seed {seed}: {s:?}");
        }
    }
}

#[test]
fn a_lidar_run_is_the_same_for_a_seed_and_its_sectors_read_the_walls() {
    let sc = shipped("lidar-corridor-straight");
    let (a, bits_a) = on_off(&sc, 3);
    let (b, bits_b) = on_off(&sc, 3);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(bits_a, bits_b);
    let (_, bits_c) = on_off(&sc, 4);
    assert_ne!(bits_a, bits_c, "another seed, other noise");
    // At the start (0.25 m from the right wall, 0.45 m from the left one, turned 5 degrees
    // right), the straight-right sector reads the right wall and the straight-left one the
    // left wall, within the scan's noise and the sector's width.
    let mut sim = Simulator::new(sc.setup.clone());
    let obs = sim.reset(3).clone();
    let n = obs.n_sensors;
    let right = obs.readings()[0].distance_m().unwrap();
    let left = obs.readings()[n - 1].distance_m().unwrap();
    assert!((0.2..0.28).contains(&right), "{right}");
    assert!((0.4..0.48).contains(&left), "{left}");
    assert_eq!(sim.lidar().and_then(|l| l.stamp_s()), Some(0.0));
}
