//! veer's own law (`lookahead`, the `recommended` preset) in the closed loop, against the
//! paper's law, on the course suite's geometry: what it must never do at an opening, and
//! what the scenario keys that choose it accept and refuse.

use veer_assist::{Active, Law};
use veer_sim::episode;
use veer_sim::operator::{OnOff, Operator};
use veer_sim::scenario::Scenario;
use veer_sim::sim::Simulator;

fn shipped(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(std::path::Path::new(&path)).unwrap()
}

/// Runs `scenario` with preset `preset` and the on/off operator; returns the largest lateral
/// offset from the start line while passing `x0..x1`, and whether it collided.
fn on_off(scenario: &Scenario, preset: &str, seed: u64, x0: f64, x1: f64) -> (f64, bool, bool) {
    let mut s = scenario.clone();
    s.use_preset(preset, 1.0, 1.0).unwrap();
    let mut op = OnOff::default();
    let mut sim = Simulator::new(s.setup.clone());
    let (summary, traj) = episode::run(&mut sim, &mut op, seed, true).expect("the run is computed");
    let traj = traj.unwrap();
    let (x, y) = (traj.column("x_m").unwrap(), traj.column("y_m").unwrap());
    let off = x
        .iter()
        .zip(&y)
        .filter(|(x, _)| (x0..x1).contains(*x))
        .map(|(_, y)| y.abs())
        .fold(0.0, f64::max);
    (off, summary.collided, summary.reached_goal)
}

#[test]
fn a_side_opening_does_not_pull_the_robot_in_and_the_papers_law_does() {
    // A 0.8 m side corridor on the right, passed straight (the T-junction of the suite).
    let sc = shipped("suite-opening-right-0.8");
    for seed in 1..4 {
        let (off, collided, reached) = on_off(&sc, "recommended", seed, 1.5, 3.5);
        assert!(!collided && reached, "seed {seed}: recommended");
        assert!(
            off < 0.05,
            "seed {seed}: {off} m off the line at the opening"
        );
        // The paper's law, tuned for corridors, turns into the opening.
        let (off, collided, _) = on_off(&sc, "veer-calibrated", seed, 1.5, 3.5);
        assert!(
            collided || off > 0.2,
            "seed {seed}: the paper's law kept the line"
        );
    }
}

#[test]
fn a_free_corridor_leaves_the_operator_alone() {
    // Centred and parallel in a straight corridor, nothing is in the way: no correction,
    // no braking, after the first few centimetres (the walls' direction is learnt first).
    let mut sc = shipped("suite-angled-start-right");
    sc.setup.start.y_m = 0.0;
    sc.setup.start.heading_rad = 0.0;
    sc.use_preset("recommended", 1.0, 1.0).unwrap();
    let mut op = OnOff::default();
    let mut sim = Simulator::new(sc.setup.clone());
    let (summary, traj) = episode::run(&mut sim, &mut op, 2, true).expect("the run is computed");
    let traj = traj.unwrap();
    assert!(summary.reached_goal && !summary.collided);
    let brake: f64 = ["lf", "lr", "rf", "rr"]
        .iter()
        .flat_map(|n| traj.column(&format!("brake_{n}_n")).unwrap())
        .filter(|b| b.is_finite()) // the final row commands nothing
        .sum();
    assert_eq!(brake, 0.0, "braked in a free corridor");
}

#[test]
fn the_forward_layout_sees_a_box_ahead_and_brakes_for_it() {
    // The on/off operator drives straight at a box on the centre line: with forward
    // sensors the assist steers round it or stops short; it must not drive into it at speed.
    let sc = shipped("suite-forward-box");
    assert_eq!(sc.setup.robot.sensors.len(), 6);
    let Some(assist) = sc.setup.assist else {
        panic!("assist off")
    };
    assert!(matches!(assist.settings().law, Law::Lookahead(_)));
    let mut sim = Simulator::new(sc.setup.clone());
    let mut op = OnOff::default();
    Operator::reset(&mut op, 1);
    sim.reset(1);
    let mut braked = false;
    while !sim.observation().done {
        let cmd = Operator::command(&mut op, sim.observation());
        let o = sim.step(cmd);
        if let Some(a) = &o.assist {
            braked |=
                a.active.contains(Active::PATH_BRAKE) || a.active.contains(Active::PATH_STEER);
        }
    }
    let o = sim.observation();
    assert!(braked, "never acted on the box");
    if let Some(c) = o.contact {
        // A graze while swerving round it, never a head-on hit at speed.
        assert!(
            o.state.ux_mps < 0.3,
            "hit the box at {} m/s at {:?}",
            o.state.ux_mps,
            c
        );
    }
}

#[test]
fn scenario_keys_choose_the_law_and_refuse_what_does_not_apply() {
    let base = std::fs::read_to_string(format!(
        "{}/../../scenarios/suite-opening-right-0.8.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    // Lookahead parameters with the paper's law are refused, naming the key.
    let text = base.replace(
        "preset = \"recommended\"",
        "preset = \"veer-calibrated\"\n[assist.lookahead]\nmargin_m = 0.05",
    );
    let e = Scenario::parse(&text, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("assist.lookahead"), "{e}");
    // A bad value names its field.
    let text = base.replace(
        "preset = \"recommended\"",
        "preset = \"recommended\"\n[assist.lookahead]\nheadway_s = -1",
    );
    let e = Scenario::parse(&text, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("assist.lookahead.headway_s"), "{e}");
    // The body defaults to the robot's footprint.
    let text = base.replace("[world]", "[robot.footprint]\nwidth_m = 0.2\n\n[world]");
    let s = Scenario::parse(&text, "x.toml", "x").unwrap();
    let Law::Lookahead(l) = s.assist.settings().law else {
        panic!("not lookahead")
    };
    assert_eq!(l.half_width_m, 0.1);
    // Layout and explicit sensors together are refused.
    let text = base.replace(
        "[world]",
        "[robot]\nlayout = \"paper-forward\"\n[[robot.sensors]]\nname = \"a\"\nside = \"left\"\noffset_m = 0.1\n\n[world]",
    );
    let e = Scenario::parse(&text, "x.toml", "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("robot.layout"), "{e}");
}

#[test]
fn straight_line_clear_tells_courses_apart() {
    assert!(
        shipped("suite-opening-right-0.8")
            .setup
            .straight_line_clear()
    );
    assert!(shipped("suite-hall").setup.straight_line_clear());
    assert!(!shipped("suite-corner-90-left").setup.straight_line_clear());
    assert!(!shipped("suite-swerve").setup.straight_line_clear());
    assert!(!shipped("course-fig4").setup.straight_line_clear());
}

#[test]
fn an_angled_start_does_not_block_a_straight_corridor() {
    // Carried along its start heading (5 degrees toward the right wall) the footprint
    // meets that wall; along the corridor's own line it reaches the goal.
    let straight = shipped("corridor-straight");
    assert!(!straight.setup.straight_line_clear());
    assert!(straight.setup.straight_line_clear_on(&straight.path_m));
    for name in ["suite-angled-start-left", "suite-angled-start-right"] {
        let s = shipped(name);
        assert!(s.setup.straight_line_clear_on(&s.path_m), "{name}");
    }
    // A jog, a corner or a box across the line still blocks.
    for name in [
        "course-fig4",
        "course-fig4-mirrored",
        "suite-corner-90-left",
        "suite-swerve",
        "suite-t-junction",
    ] {
        let s = shipped(name);
        assert!(!s.setup.straight_line_clear_on(&s.path_m), "{name}");
    }
    // Clear along the start heading stays clear.
    let hall = shipped("suite-hall");
    assert!(hall.setup.straight_line_clear_on(&hall.path_m));
}

#[test]
fn the_on_off_robot_is_steered_round_bends_even_with_a_biased_outer_side() {
    // The paper's course (two 30 degree bends) and a 45 degree corner, with an operator who
    // never steers: the lane follows each bend's inner wall from where it turns. With the
    // outer side's sensors reading 5 cm long (`veer faults`' sensor-bias), the margin the
    // bends leave must still hold. Sensors fold back below 0.10 m (the default).
    for name in [
        "course-fig4",
        "course-fig4-mirrored",
        "suite-corner-45-left",
    ] {
        for bias_side in [
            None,
            Some(veer_assist::Side::Left),
            Some(veer_assist::Side::Right),
        ] {
            let mut sc = shipped(name);
            for s in &mut sc.setup.robot.sensors {
                if Some(s.mount.side) == bias_side {
                    s.model.faults.bias_m = 0.05;
                }
            }
            for seed in 1..4 {
                let (_, collided, reached) = on_off(&sc, "recommended", seed, 0.0, 0.0);
                assert!(
                    !collided && reached,
                    "{name}, bias on {bias_side:?}, seed {seed}: collided {collided}, at the goal {reached}"
                );
            }
        }
    }
}
