//! Closed-loop throughput of the simulator: one control period at the physics rate on
//! `course-fig4` (4 IR sensors, assist on, every sensor and the assist at 1 ms).
//! Run: `cargo bench -p veer-sim`. `veer bench` reports the same loop per second and
//! across cores.
use divan::black_box;
use veer_assist::OperatorCommand;
use veer_sim::scenario::Scenario;
use veer_sim::sim::Simulator;

fn main() {
    divan::main();
}

fn simulator(preset_scale: f64) -> Simulator {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/course-fig4.toml"
    );
    let mut sc = Scenario::load(std::path::Path::new(path)).unwrap();
    // steering strong enough to follow the course, braking light enough to move
    sc.use_preset("paper-table1", preset_scale, 0.1).unwrap();
    let dt = sc.setup.timing.physics_dt_s;
    sc.setup.timing.control_dt_s = dt;
    sc.setup.timing.duration_s = 1e9;
    sc.setup.track_clearance = false;
    for s in &mut sc.setup.robot.sensors {
        s.model.update_period_s = dt;
    }
    Simulator::new(sc.setup)
}

#[divan::bench]
fn step_1ms_4_sensors(b: divan::Bencher) {
    let mut sim = simulator(100.0);
    b.bench_local(|| {
        if sim.observation().done {
            sim.reset(1);
        }
        let t = sim.observation().t_s;
        black_box(
            sim.step(OperatorCommand {
                steer_rad: 0.0,
                force_n: 0.54,
                stamp_s: t,
            })
            .t_s,
        )
    });
}
