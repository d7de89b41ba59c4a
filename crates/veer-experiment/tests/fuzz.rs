//! Hostile input to the TOML readers: arbitrary bytes, and the shipped scenario and
//! experiment files with values replaced, keys added or removed at random. Nothing may
//! panic or hang; a scenario that is accepted must simulate (30 control cycles here) with
//! a finite state or a reported failure.
//!
//! 10,000 cases per property by default; `VEER_FUZZ_CASES=1000000 cargo test --release -p
//! veer-experiment --test fuzz` is the long run.

use proptest::prelude::*;
use std::path::Path;
use toml::{Table, Value};
use veer_experiment::config::ExperimentConfig;
use veer_sim::operator::{OnOff, Operator};
use veer_sim::scenario::{Scenario, bounds};
use veer_sim::sim::Simulator;

fn cases() -> u32 {
    std::env::var("VEER_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Every shipped scenario and experiment configuration, parsed.
fn bases(folder: &str) -> Vec<Table> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(root().join(folder)).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            out.push(
                std::fs::read_to_string(&p)
                    .unwrap()
                    .parse::<Table>()
                    .unwrap(),
            );
        }
    }
    assert!(!out.is_empty(), "{folder}");
    out
}

/// Keys the formats know (the last part of every bounded key, and the string-valued ones),
/// so insertions often land on a real key.
fn key() -> impl Strategy<Value = String> {
    let mut known: Vec<String> = bounds::BOUNDS
        .iter()
        .map(|b| {
            b.key
                .rsplit('.')
                .next()
                .unwrap()
                .trim_end_matches("[]")
                .to_string()
        })
        .collect();
    known.extend(
        [
            "name",
            "kind",
            "law",
            "preset",
            "side",
            "base",
            "near",
            "file",
            "courses",
            "operators",
            "seeds",
            "beside",
            "points",
            "centre",
            "size",
            "enabled",
            "x",
            "",
        ]
        .map(String::from),
    );
    prop_oneof![3 => prop::sample::select(known), 1 => "[a-z_]{1,12}"]
}

fn value() -> impl Strategy<Value = Value> {
    let number = prop_oneof![
        any::<f64>(),
        prop::sample::select(vec![
            0.0,
            -0.0,
            1e-300,
            1e300,
            -1.0,
            1e-3,
            0.5,
            1e6,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ]),
    ];
    let words = prop::sample::select(vec![
        "left",
        "right",
        "root",
        "off",
        "linear",
        "root-continuous",
        "human",
        "replay",
        "on-off",
        "constant",
        "recommended",
        "lookahead",
        "paper-table1",
        "fold-back",
        "idealised",
        "stop",
        "end",
        "../x",
        "/tmp/x",
        "",
        "operator-3",
        "course-fig4",
    ]);
    let leaf = prop_oneof![
        number.prop_map(Value::Float),
        prop_oneof![any::<i64>(), -3i64..2000].prop_map(Value::Integer),
        words.prop_map(|w| Value::String(w.to_string())),
        ".{0,16}".prop_map(Value::String),
        any::<bool>().prop_map(Value::Boolean),
    ];
    leaf.prop_recursive(2, 12, 5, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec((key(), inner), 0..4)
                .prop_map(|kv| Value::Table(kv.into_iter().collect())),
        ]
    })
}

/// One edit of a document: at the `at`-th value (in a walk of all of them), replace it,
/// remove it, or add a key beside it.
#[derive(Clone, Debug)]
enum Edit {
    Replace(Value),
    Remove,
    Insert(String, Value),
}

fn edit() -> impl Strategy<Value = (usize, Edit)> {
    (
        any::<usize>(),
        prop_oneof![
            3 => value().prop_map(Edit::Replace),
            1 => Just(Edit::Remove),
            2 => (key(), value()).prop_map(|(k, v)| Edit::Insert(k, v)),
        ],
    )
}

/// Applies `edit` to the `at`-th value of `doc` (modulo the number of values); returns
/// whether it did.
fn apply(doc: &mut Table, at: usize, edit: &Edit) -> bool {
    fn count(t: &Table) -> usize {
        t.values().map(count_value).sum::<usize>() + 1
    }
    fn count_value(v: &Value) -> usize {
        1 + match v {
            Value::Table(t) => count(t) - 1,
            Value::Array(a) => a.iter().map(count_value).sum(),
            _ => 0,
        }
    }
    fn visit(t: &mut Table, n: &mut usize, edit: &Edit) -> bool {
        if *n == 0
            && let Edit::Insert(k, v) = edit
        {
            t.insert(k.clone(), v.clone());
            return true;
        }
        *n = n.saturating_sub(1);
        let keys: Vec<String> = t.keys().cloned().collect();
        for k in keys {
            if *n == 0 {
                match edit {
                    Edit::Replace(v) => {
                        t.insert(k, v.clone());
                    }
                    Edit::Remove => {
                        t.remove(&k);
                    }
                    Edit::Insert(..) => {}
                }
                return true;
            }
            *n -= 1;
            let done = match t.get_mut(&k) {
                Some(Value::Table(inner)) => visit(inner, n, edit),
                Some(Value::Array(items)) => items.iter_mut().any(|item| match item {
                    Value::Table(inner) => visit(inner, n, edit),
                    other => {
                        if *n == 0 {
                            if let Edit::Replace(v) = edit {
                                *other = v.clone();
                            }
                            return true;
                        }
                        *n -= 1;
                        false
                    }
                }),
                _ => false,
            };
            if done {
                return true;
            }
        }
        false
    }
    let mut n = at % count(doc).max(1);
    visit(doc, &mut n, edit)
}

/// A scenario that parses must simulate without a panic: each cycle ends with a finite
/// state, or the run reports why it could not be computed.
fn simulate(s: &Scenario) {
    let mut sim = Simulator::new(s.setup.clone());
    let mut op = OnOff::default();
    Operator::reset(&mut op, 1);
    sim.reset(1);
    for _ in 0..30 {
        let cmd = Operator::command(&mut op, sim.observation());
        let o = sim.step(cmd);
        let done = o.done;
        assert!(
            o.state.is_finite() || sim.failure().is_some(),
            "a non-finite state without a failure"
        );
        if done {
            break;
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_are_refused_or_read(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(s) = Scenario::parse(&text, "fuzz.toml", "fuzz") {
            simulate(&s);
        }
        let _ = ExperimentConfig::parse(&text, "fuzz.toml");
    }

    #[test]
    fn edited_scenarios_are_refused_by_name_or_simulate(
        pick in any::<usize>(),
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let all = bases("scenarios");
        let mut doc = all[pick % all.len()].clone();
        for (at, e) in &edits {
            apply(&mut doc, *at, e);
        }
        let Ok(text) = toml::to_string(&doc) else { return Ok(()) };
        match Scenario::parse(&text, "fuzz.toml", "fuzz") {
            Ok(s) => simulate(&s),
            Err(e) => {
                // Every refusal says where and what.
                prop_assert_eq!(e.file.as_str(), "fuzz.toml");
                prop_assert!(!e.message.is_empty());
            }
        }
    }

    #[test]
    fn edited_experiment_configs_are_refused_or_read(
        pick in any::<usize>(),
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let all = bases("experiments");
        let mut doc = all[pick % all.len()].clone();
        for (at, e) in &edits {
            apply(&mut doc, *at, e);
        }
        let Ok(text) = toml::to_string(&doc) else { return Ok(()) };
        if let Err(e) = ExperimentConfig::parse(&text, "fuzz.toml") {
            prop_assert!(e.starts_with("fuzz.toml"), "{}", e);
        }
    }
}

/// The edits reach deep keys: a replaced value shows up in the document.
#[test]
fn edits_reach_every_value() {
    let base = bases("scenarios").remove(0);
    let mut changed = 0;
    for at in 0..200 {
        let mut doc = base.clone();
        apply(&mut doc, at, &Edit::Replace(Value::String("FUZZ".into())));
        if toml::to_string(&doc).unwrap().contains("FUZZ") {
            changed += 1;
        }
    }
    assert!(changed >= 150, "{changed} of 200 edits took");
}
