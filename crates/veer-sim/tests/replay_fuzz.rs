//! Hostile replay files: arbitrary bytes, and recordings with cells, rows and columns
//! replaced at random. Nothing may panic; an accepted replay plays back commands that are
//! finite whatever the time asked for. 10,000 cases per property (`VEER_FUZZ_CASES` for
//! the long run, as in `veer-experiment/tests/fuzz.rs`).

use proptest::prelude::*;
use veer_sim::operator::{Operator, Replay};
use veer_sim::scenario::Scenario;
use veer_sim::sim::Simulator;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("VEER_FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(10_000),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-2.0f64..6.0).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "", "nan", "NaN", "inf", "-inf", "1e309", "-", "1,5", "\"0\"", "0x10", " 1 ", "1e-320",
        ])
        .prop_map(str::to_string),
        "[ -~]{0,6}",
    ]
}

fn header() -> impl Strategy<Value = String> {
    let names = prop::sample::select(vec![
        "t_s",
        "steer_rad",
        "force_n",
        "v_s_v",
        "v_f_v",
        "x_m",
        "",
        "T_S",
        "t_s ",
    ]);
    prop::collection::vec(names, 1..6).prop_map(|v| v.join(","))
}

/// Plays `r` back at odd times: every command must be finite.
fn play(r: &mut Replay) {
    let sim = Simulator::new(Scenario::parse("", "t", "t").unwrap().setup);
    let mut obs = sim.observation().clone();
    r.reset(1);
    for t in [0.0, -1.0, 1e-9, 0.5, 3.0, 1e9, f64::NAN, f64::INFINITY] {
        obs.t_s = t;
        let c = r.command(&obs);
        assert!(
            c.steer_rad.is_finite() && c.force_n.is_finite(),
            "{c:?} at t = {t}"
        );
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_are_refused_or_read(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        if let Ok(mut r) = Replay::from_csv_text(&String::from_utf8_lossy(&bytes)) {
            play(&mut r);
        }
    }

    #[test]
    fn odd_recordings_are_refused_with_a_line_or_play_finite_commands(
        head in header(),
        rows in prop::collection::vec(prop::collection::vec(cell(), 0..6), 0..8),
        crlf in any::<bool>(),
    ) {
        let nl = if crlf { "\r\n" } else { "\n" };
        let mut text = head + nl;
        for r in rows {
            text.push_str(&r.join(","));
            text.push_str(nl);
        }
        match Replay::from_csv_text(&text) {
            Ok(mut r) => play(&mut r),
            Err(e) => prop_assert!(e.to_string().starts_with("<csv>"), "{}", e),
        }
    }
}
