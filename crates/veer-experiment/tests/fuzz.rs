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
    // In name order, so a case picks the same file on every machine.
    let mut paths: Vec<_> = std::fs::read_dir(root().join(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    let out: Vec<Table> = paths
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .unwrap()
                .parse::<Table>()
                .unwrap()
        })
        .collect();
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

/// Applies `edit` to the `at`-th value of `doc` in a pre-order walk of every value, at any
/// depth (0 is the document itself, where only an insertion applies; indices wrap modulo
/// the number of values). Returns whether it did.
fn apply(doc: &mut Table, at: usize, edit: &Edit) -> bool {
    fn count(v: &Value) -> usize {
        1 + match v {
            Value::Table(t) => t.values().map(count).sum(),
            Value::Array(a) => a.iter().map(count).sum(),
            _ => 0,
        }
    }
    fn in_table(t: &mut Table, n: &mut usize, edit: &Edit) -> bool {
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
                    Edit::Insert(key, v) => match t.get_mut(&k) {
                        Some(Value::Table(inner)) => {
                            inner.insert(key.clone(), v.clone());
                        }
                        _ => {
                            t.insert(key.clone(), v.clone());
                        }
                    },
                }
                return true;
            }
            *n -= 1;
            if t.get_mut(&k).is_some_and(|v| in_value(v, n, edit)) {
                return true;
            }
        }
        false
    }
    fn in_value(v: &mut Value, n: &mut usize, edit: &Edit) -> bool {
        match v {
            Value::Table(t) => in_table(t, n, edit),
            Value::Array(items) => {
                for i in 0..items.len() {
                    if *n == 0 {
                        match edit {
                            Edit::Replace(x) => items[i] = x.clone(),
                            Edit::Remove => {
                                items.remove(i);
                            }
                            Edit::Insert(key, x) => match &mut items[i] {
                                Value::Table(t) => {
                                    t.insert(key.clone(), x.clone());
                                }
                                _ => items.insert(i, x.clone()),
                            },
                        }
                        return true;
                    }
                    *n -= 1;
                    if in_value(&mut items[i], n, edit) {
                        return true;
                    }
                }
                false
            }
            _ => false,
        }
    }
    let total = 1 + doc.values().map(count).sum::<usize>();
    let mut n = at % total;
    if n == 0 {
        return match edit {
            Edit::Insert(k, v) => {
                doc.insert(k.clone(), v.clone());
                true
            }
            _ => false,
        };
    }
    n -= 1;
    in_table(doc, &mut n, edit)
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

/// The edits reach values at every depth: top-level keys and numbers inside arrays inside
/// arrays of tables (`world.walls[i].points[j][k]`), not only the first table.
#[test]
fn edits_reach_every_depth() {
    fn depth(v: &Value, d: usize) -> Option<usize> {
        match v {
            Value::String(s) if s == "FUZZ" => Some(d),
            Value::Table(t) => t.values().find_map(|x| depth(x, d + 1)),
            Value::Array(a) => a.iter().find_map(|x| depth(x, d + 1)),
            _ => None,
        }
    }
    let base = bases("scenarios").remove(0);
    let mut depths = Vec::new();
    for at in 0..400 {
        let mut doc = base.clone();
        apply(&mut doc, at, &Edit::Replace(Value::String("FUZZ".into())));
        if let Some(d) = doc.values().find_map(|v| depth(v, 1)) {
            depths.push(d);
        }
    }
    assert!(depths.contains(&1), "no top-level key replaced");
    // A wall point's coordinate: world (1) . walls (2) [i] (3) . points (4) [j] (5) [k] (6).
    assert!(
        depths.iter().any(|&d| d >= 6),
        "deepest edit at {:?}",
        depths.iter().max()
    );
}
