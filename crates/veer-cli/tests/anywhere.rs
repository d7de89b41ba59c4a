//! A copied `veer` binary, run where there is no source tree: the shipped scenarios and
//! experiment configurations are built into it, found by name, and a configuration named
//! but not there is an error naming it, never a silent fallback.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh folder of this test's own.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("veer-anywhere-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The built binary copied into a folder of its own, and an empty working folder.
fn copied() -> (PathBuf, PathBuf) {
    let root = tmp("root");
    let bin = root.join("bin");
    let work = root.join("work");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    let exe = bin.join("veer");
    std::fs::copy(env!("CARGO_BIN_EXE_veer"), &exe).unwrap();
    (exe, work)
}

fn run(exe: &Path, work: &Path, args: &[&str]) -> Output {
    Command::new(exe)
        .args(args)
        .current_dir(work)
        .output()
        .expect("run the copied veer")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn shard(work: &Path, dir: &str) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(work.join(dir).join("shard.json")).unwrap()).unwrap()
}

#[test]
fn a_copied_binary_finds_the_shipped_scenarios_and_configurations() {
    let (exe, work) = copied();
    // A shipped scenario by name, and one with a map (its YAML and image built in too).
    let o = run(&exe, &work, &["run", "course-fig4", "--json", "--out", "o"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["scenario"], "course-fig4");
    assert_eq!(summary["assist_preset"], "veer-calibrated");
    assert!(work.join("o/summary.json").is_file());
    let o = run(&exe, &work, &["check", "map-building", "corridor-straight"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).matches(": ok").count(),
        2
    );

    // The experiment runs from the built-in paper.toml, and says so.
    let o = run(&exe, &work, &["experiment", "--seeds", "1", "--out", "x"]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    let report = std::fs::read_to_string(work.join("x/report.md")).unwrap();
    assert!(
        report.contains("Configuration: <built-in>/experiments/paper.toml."),
        "{report}"
    );
    assert!(work.join("x/results.json").is_file());

    // Its seeds are paper.toml's 50 (not the 20 of a configuration-less default): a
    // one-unit shard of the default run counts as many units as one of `--seeds 50`.
    let units = |args: &[&str], dir: &str| {
        let mut a = args.to_vec();
        a.extend(["--shard", "0/10000", "--threads", "1", "--out", dir]);
        let o = run(&exe, &work, &a);
        assert!(o.status.success(), "{}", stderr(&o));
        let s = shard(&work, dir);
        (s["units"].as_u64().unwrap(), s["inputs"].clone())
    };
    let (default, inputs) = units(&["experiment"], "e-default");
    assert_eq!(inputs["config"], "<built-in>/experiments/paper.toml");
    assert_eq!(default, units(&["experiment", "--seeds", "50"], "e-50").0);
    assert_ne!(default, units(&["experiment", "--seeds", "20"], "e-20").0);
    // `veer faults` takes the same 50: one fault on paper.toml's 11 courses, 6 operators
    // and the on/off one, 50 seeds each.
    let (faults, _) = units(&["faults", "--only", "link-loss"], "f-default");
    assert_eq!(faults, 11 * 7 * 50);

    // A configuration named on the command line that is not there: an error naming it.
    let o = run(
        &exe,
        &work,
        &["experiment", "--config", "nope.toml", "--out", "y"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("nope.toml"), "{}", stderr(&o));
    assert!(!work.join("y").exists());
    // A shipped configuration by its source-tree path or by name.
    for name in ["experiments/faults-fan.toml", "faults-fan"] {
        let dir = format!("fan-{}", name.len());
        let (_, inputs) = units(&["faults", "--only", "link-loss", "--config", name], &dir);
        assert_eq!(inputs["config"], "<built-in>/experiments/faults-fan.toml");
    }
}
