//! One control step of the assist, 4 and 8 sensors, root law (Table 1, n = 3), every
//! sensor seeing a wall: `step` (returns the output by value) and `step_into` (fills a
//! caller-owned output). Run: `cargo bench -p veer-assist`.
use divan::black_box;
use veer_assist::{Assist, OperatorCommand, Reading, SensorConfig, preset};

fn main() {
    divan::main();
}

fn sensors8() -> [SensorConfig; 8] {
    let t = preset::PAPER_TABLE1.sensors;
    let mut more = t;
    for s in &mut more {
        s.mount.offset_m -= 0.06;
    }
    [t[0], t[1], t[2], t[3], more[0], more[1], more[2], more[3]]
}

#[divan::bench]
fn step_4_sensors_root(b: divan::Bencher) {
    let mut assist: Assist<4> = preset::PAPER_TABLE1.build().unwrap();
    let readings = [
        Reading::Distance(0.31),
        Reading::Distance(0.27),
        Reading::Distance(0.12),
        Reading::Distance(0.45),
    ];
    let op = OperatorCommand {
        steer_rad: 0.05,
        force_n: 0.5,
        stamp_s: 0.0,
    };
    // Armed by a neutral stick, as after power-up, so the steps time the law, not the hold.
    assist.step(0.0, &OperatorCommand::idle(0.0), &readings, 0.4);
    b.bench_local(|| {
        assist.step(
            black_box(0.01),
            black_box(&op),
            black_box(&readings),
            black_box(0.4),
        )
    });
}

#[divan::bench]
fn step_8_sensors_root(b: divan::Bencher) {
    let mut assist: Assist<8> = Assist::new(&sensors8(), preset::PAPER_TABLE1.settings).unwrap();
    let readings = [
        Reading::Distance(0.31),
        Reading::Distance(0.27),
        Reading::Distance(0.12),
        Reading::NoReturn,
        Reading::Distance(0.41),
        Reading::Distance(0.22),
        Reading::Distance(0.52),
        Reading::Distance(0.7),
    ];
    let op = OperatorCommand {
        steer_rad: 0.05,
        force_n: 0.5,
        stamp_s: 0.0,
    };
    // Armed by a neutral stick, as after power-up, so the steps time the law, not the hold.
    assist.step(0.0, &OperatorCommand::idle(0.0), &readings, 0.4);
    b.bench_local(|| {
        assist.step(
            black_box(0.01),
            black_box(&op),
            black_box(&readings),
            black_box(0.4),
        )
    });
}

#[divan::bench]
fn step_into_4_sensors_root(b: divan::Bencher) {
    let mut assist: Assist<4> = preset::PAPER_TABLE1.build().unwrap();
    let readings = [
        Reading::Distance(0.31),
        Reading::Distance(0.27),
        Reading::Distance(0.12),
        Reading::Distance(0.45),
    ];
    let op = OperatorCommand {
        steer_rad: 0.05,
        force_n: 0.5,
        stamp_s: 0.0,
    };
    // Armed by a neutral stick, as after power-up, so the steps time the law, not the hold.
    assist.step(0.0, &OperatorCommand::idle(0.0), &readings, 0.4);
    let mut out = veer_assist::AssistOutput::empty();
    b.bench_local(|| {
        assist.step_into(
            black_box(0.01),
            black_box(&op),
            black_box(&readings),
            black_box(0.4),
            &mut out,
        );
        black_box(out.steer_rad)
    });
}
