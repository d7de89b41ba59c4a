//! Hostile frames to the drive protocol: arbitrary bytes as WebSocket frames (read with the
//! server's size limits), arbitrary text, and JSON messages with types, fields and values
//! drawn at random. Nothing may panic; every message is accepted or rejected with a
//! reason, and a session fed the accepted ones keeps a finite state and finite commands.
//! 10,000 cases per property (`VEER_FUZZ_CASES` for the long run); the server itself gets
//! random bytes on 200 live connections in `tests/drive.rs`.

use proptest::prelude::*;
use veer_drive::Session;
use veer_drive::protocol::parse_client;
use veer_sim::scenario::Scenario;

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

fn json_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-1.5f64..1.5).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "true",
            "false",
            "null",
            "1e400",
            "-0",
            "\"full\"",
            "\"on-off\"",
            "\"x\"",
            "[]",
            "{}",
            "NaN",
            "Infinity",
            "\"\u{0}\"",
            "1",
            "-1",
            "0.5",
        ])
        .prop_map(str::to_string),
    ]
}

fn message() -> impl Strategy<Value = String> {
    let kind = prop::sample::select(vec![
        "input", "assist", "mode", "restart", "hello", "", "INPUT", "state",
    ]);
    let field = prop::sample::select(vec![
        "steer", "throttle", "on", "mode", "type", "x", "", "steer ",
    ]);
    (kind, prop::collection::vec((field, json_value()), 0..4)).prop_map(|(k, fields)| {
        let mut s = format!("{{\"type\":\"{k}\"");
        for (f, v) in fields {
            s.push_str(&format!(",\"{f}\":{v}"));
        }
        s.push('}');
        s
    })
}

fn session() -> Session {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/course-fig4.toml"
    );
    let sc = Scenario::load(std::path::Path::new(path)).unwrap();
    Session::new(&sc, true, 1)
}

/// Reads every message a server-side WebSocket finds in `bytes`.
fn frames(bytes: Vec<u8>) -> Vec<String> {
    use tungstenite::protocol::{Role, WebSocketConfig};
    let config = WebSocketConfig::default()
        .max_message_size(Some(64 * 1024))
        .max_frame_size(Some(64 * 1024));
    let mut ws = tungstenite::WebSocket::from_raw_socket(
        std::io::Cursor::new(bytes),
        Role::Server,
        Some(config),
    );
    let mut out = Vec::new();
    while let Ok(m) = ws.read() {
        if let tungstenite::Message::Text(t) = m {
            out.push(t.as_str().to_string());
        }
    }
    out
}

/// A client frame: masked, with a random opcode, flags and payload.
fn frame() -> impl Strategy<Value = Vec<u8>> {
    (
        any::<u8>(),
        any::<[u8; 4]>(),
        prop::collection::vec(any::<u8>(), 0..200),
        message(),
    )
        .prop_map(|(head, mask, junk, json)| {
            let payload = if head & 1 == 0 {
                json.into_bytes()
            } else {
                junk
            };
            let mut f = vec![(head & 0xf0) | [1u8, 2, 8, 9, 10, 0, 3][usize::from(head) % 7]];
            f.push(0x80 | payload.len().min(125) as u8);
            f.extend_from_slice(&mask);
            f.extend(
                payload
                    .iter()
                    .take(125)
                    .enumerate()
                    .map(|(i, b)| b ^ mask[i % 4]),
            );
            f
        })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_frames_are_read_or_refused(
        raw in prop::collection::vec(any::<u8>(), 0..300),
        built in prop::collection::vec(frame(), 0..6),
    ) {
        for bytes in [raw, built.concat()] {
            for text in frames(bytes) {
                if let Err(r) = parse_client(&text) {
                    prop_assert!(!r.to_string().is_empty());
                }
            }
        }
    }

    #[test]
    fn arbitrary_text_is_accepted_or_rejected_with_a_reason(text in ".{0,300}") {
        if let Err(r) = parse_client(&text) {
            prop_assert!(!r.to_string().is_empty());
        }
    }

    #[test]
    fn a_session_fed_random_messages_stays_finite(msgs in prop::collection::vec(message(), 1..12)) {
        let mut s = session();
        for m in &msgs {
            match parse_client(m) {
                Ok(msg) => {
                    s.apply(msg);
                }
                Err(r) => prop_assert!(!r.to_string().is_empty()),
            }
            for _ in 0..3 {
                if let Some(row) = s.step() {
                    prop_assert!(row.steer_rad.is_finite() && row.force_n.is_finite(), "{:?}", row);
                }
                let o = s.observation();
                prop_assert!(o.state.is_finite());
            }
        }
    }
}
