//! The `veer` binary end to end: outputs, their stable names, determinism, and bad input
//! (a clear message naming file, line and field, a non-zero exit, nothing written).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn veer(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_veer"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("run veer")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("veer-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts that folders `a` and `b` hold the same files, byte for byte; returns how many.
fn same_files(a: &Path, b: &Path) -> usize {
    let list = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        v.sort();
        v
    };
    let names = list(a);
    assert_eq!(names, list(b));
    for f in &names {
        let same = std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap();
        assert!(same, "{f:?} differs");
    }
    names.len()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn run_writes_the_documented_columns_and_keys() {
    let dir = tmp("run");
    let out = dir.join("o");
    let o = veer(&[
        "run",
        "corridor-straight",
        "--assist-preset",
        "paper-table1",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The run's pictures: a map and the time series, as SVG (text) and PNG.
    for name in ["map", "timeseries"] {
        let svg = std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("corridor-straight"),
            "{name}"
        );
        let png = std::fs::read(out.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..4], b"\x89PNG", "{name}");
    }
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t_s",
        "x_m",
        "y_m",
        "heading_rad",
        "ux_mps",
        "uy_mps",
        "yaw_rate_radps",
        "steer_operator_rad",
        "force_operator_n",
        "steer_rad",
        "force_n",
        "wheel_angle_rad",
        "contact",
        "range_lf_m",
        "steer_lf_rad",
        "brake_lf_n",
        "range_rr_m",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "missing {col} in {header}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "reached_goal",
        "time_to_goal_s",
        "collided",
        "collision_time_s",
        "min_clearance_m",
        "sim_time_s",
        "steps",
        "sensors",
        "robot",
    ] {
        assert!(summary.get(key).is_some(), "missing {key}");
    }
    for key in [
        "name",
        "side",
        "offset_m",
        "lateral_m",
        "angle_rad",
        "range_min_m",
        "range_max_m",
    ] {
        assert!(
            summary["sensors"][0].get(key).is_some(),
            "missing sensors[].{key}"
        );
    }
    for key in [
        "m_kg",
        "I_kgm2",
        "a_m",
        "b_m",
        "cf_n_per_rad",
        "cr_n_per_rad",
        "length_m",
        "width_m",
    ] {
        assert!(summary["robot"].get(key).is_some(), "missing robot.{key}");
    }
    // --json prints the same summary
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, summary);
    // One row per control cycle, and one for the final state.
    assert_eq!(
        summary["steps"].as_u64().unwrap() as usize + 1,
        csv.lines().count() - 1
    );
}

#[test]
fn same_scenario_and_seed_give_byte_identical_trajectories() {
    let dir = tmp("det");
    let (a, b) = (dir.join("a"), dir.join("b"));
    for d in [&a, &b] {
        let o = veer(&[
            "run",
            "course-fig4",
            "--seed",
            "7",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (ta, tb) = (
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap(),
    );
    assert!(ta.len() > 1000);
    assert_eq!(ta, tb);
}

fn bad_input(name: &str, toml: &str, line: usize, needle: &str) {
    let dir = tmp(name);
    let file = dir.join("bad.toml");
    std::fs::write(&file, toml).unwrap();
    let out = dir.join("out");
    let o = veer(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(&format!("bad.toml:{line}:")),
        "line {line} in: {err}"
    );
    assert!(err.contains(needle), "{needle} in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "nothing may be written");
    // veer check says the same
    let c = veer(&["check", file.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(2));
    assert!(stderr(&c).contains(&format!("bad.toml:{line}:")));
}

#[test]
fn syntax_error() {
    bad_input(
        "syntax",
        "seed = 1\n[timing\nduration_s = 2.0\n",
        2,
        "bad.toml",
    );
}

#[test]
fn unknown_key() {
    bad_input(
        "unknown",
        "seed = 1\n\n[timing]\nduraton_s = 2.0\n",
        4,
        "duraton_s",
    );
}

#[test]
fn wrong_type() {
    bad_input(
        "type",
        "[robot.vehicle]\nmass_kg = \"heavy\"\n",
        2,
        "robot.vehicle.mass_kg",
    );
}

#[test]
fn value_out_of_range() {
    bad_input(
        "range",
        "[world]\n[[world.circles]]\ncentre = [1.0, 0.0]\nradius_m = -0.5\n",
        4,
        "world.circles[0].radius_m",
    );
    bad_input(
        "range2",
        "[robot.vehicle]\nmass_kg = -1.0\n",
        2,
        "robot.vehicle.mass_kg",
    );
}

#[test]
fn names_and_replays_are_checked_before_anything_runs() {
    bad_input("name", "name = \"../../../../x\"\n", 1, "`name`");
    bad_input("abs", "name = \"/tmp/x\"\n", 1, "`name`");
    bad_input(
        "replay",
        "[operator]\nkind = \"replay\"\nfile = \"nope.csv\"\n",
        3,
        "operator.file",
    );
    bad_input(
        "replay-dir",
        "[operator]\nkind = \"replay\"\nfile = \".\"\n",
        3,
        "operator.file",
    );
    bad_input(
        "bounds",
        "[timing]\nduration_s = 1e12\n",
        2,
        "timing.duration_s",
    );
}

/// A scenario named like a path, run without `--out` from a folder two levels down,
/// writes nothing anywhere: not up the tree, not in the working folder.
#[test]
fn a_scenario_name_never_writes_outside_the_output_folder() {
    let dir = tmp("escape");
    let cwd = dir.join("a/b");
    std::fs::create_dir_all(&cwd).unwrap();
    std::fs::write(cwd.join("s.toml"), "name = \"../../escaped\"\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_veer"))
        .args(["run", "s.toml"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.join("escaped").exists() && !cwd.join("out").exists());
    // An experiment whose course has such a name stops before it runs.
    std::fs::write(cwd.join("e.toml"), "courses = [\"s.toml\"]\nseeds = 1\n").unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_veer"))
        .args([
            "experiment",
            "--config",
            "e.toml",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("s.toml:1:"), "{}", stderr(&o));
    assert!(!out.exists() && !dir.join("escaped").exists());
}

/// When one file of a run's set cannot be written (a folder stands where
/// `summary.json` goes), none of the set is: no trajectory without its summary.
#[test]
fn an_output_set_is_written_whole_or_not_at_all() {
    let dir = tmp("partial");
    let out = dir.join("o");
    std::fs::create_dir_all(out.join("summary.json/x")).unwrap();
    let o = veer(&["run", "corridor-straight", "--out", out.to_str().unwrap()]);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("summary.json"), "{}", stderr(&o));
    assert!(!out.join("trajectory.csv").exists());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .collect();
    assert_eq!(left.len(), 1, "staging left behind: {left:?}");
}

#[test]
fn missing_file() {
    let dir = tmp("missing");
    let out = dir.join("out");
    let o = veer(&["run", "no/such/file.toml", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no/such/file.toml"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn bad_arguments_are_named() {
    let o = veer(&[
        "run",
        "course-fig4",
        "--assist-preset",
        "nope",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--assist-preset"), "{}", stderr(&o));
    assert!(!Path::new("/nonexistent/x").exists());
    let o = veer(&["profile", "--preset", "nope", "--out", "/nonexistent/y"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--preset"));
    // Resource caps: threads, seeds; stability's inputs.
    let o = veer(&[
        "experiment",
        "--threads",
        "100000",
        "--out",
        "/nonexistent/z",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--threads"), "{}", stderr(&o));
    let o = veer(&[
        "experiment",
        "--seeds",
        "1000000",
        "--out",
        "/nonexistent/z",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("seeds"), "{}", stderr(&o));
    assert!(!Path::new("/nonexistent/z").exists());
    for speed in ["1e-300", "1e300", "NaN"] {
        let o = veer(&["stability", "--speed-mps", speed]);
        assert_eq!(o.status.code(), Some(2), "{speed}");
        assert!(stderr(&o).contains("--speed-mps"), "{}", stderr(&o));
    }
    let o = veer(&["stability", "--half-width-m", "1e9"]);
    assert_eq!(o.status.code(), Some(2));
}

/// With the walls beyond every sensor's reach the loop has a zero eigenvalue (computed as
/// about 3e-15): the verdict is marginal, within the documented 1e-9 1/s, not "not stable".
#[test]
fn stability_calls_a_zero_real_part_marginal() {
    let o = veer(&["stability", "--half-width-m", "0.9"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains(": MARGINAL"), "{text}");
    let o = veer(&["stability", "--half-width-m", "0.9", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["verdict"], "marginal");
    assert_eq!(j["stable"], false);
    let o = veer(&["stability", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["verdict"], "stable");
}

#[test]
fn check_accepts_the_shipped_scenarios() {
    let o = veer(&[
        "check",
        "scenarios/corridor-straight.toml",
        "scenarios/course-fig4.toml",
        "scenarios/open-loop-turn.toml",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).matches(": ok").count(),
        3
    );
    // The paper's side sensors cannot see ahead, and the check says so for each file.
    assert_eq!(stderr(&o).matches("no sensor sees ahead").count(), 3);
    let o = veer(&["check", "lidar-corner-90-left"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("sees ahead"), "{}", stderr(&o));
}

#[test]
fn profile_writes_fig5() {
    let dir = tmp("profile");
    let o = veer(&["profile", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
    assert!(csv.starts_with("distance_m,g_n1_rad,g_n2_rad,g_n5_rad\n"));
    // Fig. 5 at d = 0.25 m: 0.5 / 0.25 = 2.0 (n = 1), 0.5 / 0.5 = 1.0 (n = 2)
    let row: Vec<f64> = csv
        .lines()
        .find(|l| l.starts_with("0.25,"))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((row[1] - 2.0).abs() < 1e-5 && (row[2] - 1.0).abs() < 1e-5);
    assert!(
        std::fs::read_to_string(dir.join("profile.svg"))
            .unwrap()
            .contains("<svg")
    );
    assert!(std::fs::metadata(dir.join("profile.png")).unwrap().len() > 1000);
}

#[test]
fn stability_json_has_the_documented_keys() {
    let o = veer(&[
        "stability",
        "--preset",
        "paper-table1",
        "--speed-mps",
        "0.3",
        "--half-width-m",
        "0.25",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "speed_mps",
        "half_width_m",
        "state",
        "A",
        "A_numeric",
        "jacobian_max_abs_diff",
        "eigenvalues",
        "max_real",
        "stable",
        "settling_time_s",
        "critical_speed_mps",
        "params",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert!(v["jacobian_max_abs_diff"].as_f64().unwrap() < 1e-6);
    assert_eq!(v["A"].as_array().unwrap().len(), 4);
    for key in [
        "m_kg",
        "I_kgm2",
        "a_m",
        "b_m",
        "cf_n_per_rad",
        "cr_n_per_rad",
        "B_m",
        "sensors",
    ] {
        assert!(v["params"].get(key).is_some(), "missing params.{key}");
    }
    // Reverse is analysed (negative speed); speeds too near standstill are refused.
    let o = veer(&["stability", "--speed-mps", "-0.3", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = veer(&["stability", "--speed-mps", "0.01"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--speed-mps"), "{}", stderr(&o));
    // The lookahead law is not linearised: refused, not analysed as a law that does nothing.
    let o = veer(&["stability", "--preset", "recommended"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("lookahead"), "{}", stderr(&o));
}

#[test]
fn benchmark_refuses_bad_configurations_and_assists_and_writes_nothing() {
    let dir = tmp("benchmark");
    let out = dir.join("o");
    let cfg = dir.join("b.toml");
    std::fs::write(&cfg, "seeds = 2\nassists = [\"zones\", \"barier\"]\n").unwrap();
    let o = veer(&[
        "benchmark",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("b.toml") && e.contains("barier") && e.contains("window"),
        "{e}"
    );
    std::fs::write(&cfg, "seeds = 2\n\nseedz = 1\n").unwrap();
    let o = veer(&["benchmark", "--config", cfg.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(e.contains("b.toml:3") && e.contains("seedz"), "{e}");
    // A tuning file that does not exist: named, relative to the configuration's folder.
    std::fs::write(&cfg, "tuning = \"nowhere.json\"\n").unwrap();
    let o = veer(&[
        "benchmark",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(&*dir.join("nowhere.json").to_string_lossy()));
    let o = veer(&[
        "benchmark",
        "--assists",
        "zones,nope",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope"));
    assert!(!out.exists(), "nothing written");
}

#[test]
fn stability_takes_a_shipped_name_and_a_closed_pipe_ends_it_quietly() {
    let o = veer(&["stability", "course-fig4", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The reader goes away before anything is written (as `| head -c 1` may).
    let mut child = Command::new(env!("CARGO_BIN_EXE_veer"))
        .args(["stability", "--json"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert!(
        o.status.success() && !e.contains("panicked"),
        "{:?} {e}",
        o.status
    );
}

#[test]
fn run_names_its_operator_takes_one_by_flag_and_suggests_a_misspelled_scenario() {
    let out = tmp("run-operator");
    let o = veer(&[
        "run",
        "course-fig4",
        "--operator",
        "operator-6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("operator operator-6"));
    let o = veer(&["run", "course-fig4", "--operator", "operator-9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--operator") && stderr(&o).contains("on-off"));
    let o = veer(&["run", "course-fig5"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("Did you mean `course-fig4`?") && e.contains("corridor-straight"),
        "{e}"
    );
}

#[test]
fn a_negative_seed_is_refused_by_name_without_a_misleading_tip() {
    let o = veer(&["run", "course-fig4", "--seed", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("'--seed <SEED>'") && !e.contains("-- -1"), "{e}");
}

/// Ctrl-C stops an experiment between cells and keeps what finished: `runs.csv` with the
/// finished cells' trials, `INTERRUPTED.md`, exit code 130, and no report.
#[test]
fn an_interrupted_experiment_keeps_what_it_finished() {
    let dir = tmp("interrupt");
    let out = dir.join("o");
    let child = Command::new(env!("CARGO_BIN_EXE_veer"))
        .args([
            "experiment",
            "--config",
            "experiments/suite.toml",
            "--seeds",
            "50",
        ])
        .args(["--out", out.to_str().unwrap()])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(runs.starts_with("course,operator,seed_index,mode"));
    assert!(runs.lines().count() > 1, "nothing finished in 3 s");
    assert!(
        std::fs::read_to_string(out.join("INTERRUPTED.md"))
            .unwrap()
            .contains("cells")
    );
    assert!(!out.join("report.md").exists());
}

/// `veer run --mcap FILE`: an MCAP file (magic at both ends, the summary naming the
/// topics and Foxglove's schemas; the crate's own test reads it back whole), written with
/// the run's other files or not at all; a FILE whose folder does not exist is refused by
/// the flag's name before anything runs.
#[test]
fn run_writes_an_mcap_log_with_its_set_or_refuses_the_file() {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    let dir = tmp("mcap");
    let file = dir.join("run.mcap");
    let out = dir.join("o");
    let o = veer(&[
        "run",
        "course-fig4",
        "--mcap",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("wrote {}", file.display())));
    let bytes = std::fs::read(&file).unwrap();
    assert!(bytes.starts_with(MAGIC) && bytes.ends_with(MAGIC));
    // The summary section (uncompressed) holds the channels and schemas.
    let text = String::from_utf8_lossy(&bytes);
    for name in [
        "/tf",
        "/scene",
        "/veer/beams",
        "/veer/command",
        "/veer/sensors",
        "/veer/flags",
        "foxglove.FrameTransform",
        "foxglove.SceneUpdate",
        "jsonschema",
    ] {
        assert!(text.contains(name), "{name}");
    }
    assert!(out.join("trajectory.csv").exists());
    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&dir), ["o", "run.mcap"], "a temporary file left");

    // A folder that does not exist: exit 2, the message names --mcap, nothing written.
    let missing = dir.join("no/such/run.mcap");
    let out2 = dir.join("o2");
    let o = veer(&[
        "run",
        "course-fig4",
        "--mcap",
        missing.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--mcap") && stderr(&o).contains("does not exist"),
        "{}",
        stderr(&o)
    );
    assert!(!out2.exists() && !dir.join("no").exists());

    // A set that fails (a folder where summary.json goes) writes no MCAP file either.
    let out3 = dir.join("o3");
    std::fs::create_dir_all(out3.join("summary.json/x")).unwrap();
    let file3 = dir.join("run3.mcap");
    let o = veer(&[
        "run",
        "course-fig4",
        "--mcap",
        file3.to_str().unwrap(),
        "--out",
        out3.to_str().unwrap(),
    ]);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(names(&dir), ["o", "o3", "run.mcap"], "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn calibrate_fits_the_shipped_samples_within_a_centimetre_and_names_bad_lines() {
    let o = veer(&["calibrate", "docs/examples/ir-samples.csv", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["k_vm", "d0_m", "v0_v"] {
        assert!(j["model"][key].as_f64().is_some_and(f64::is_finite), "{j}");
    }
    assert!(j["rms_error_m"].as_f64().unwrap() < 0.01, "{j}");
    assert!(j["max_error_m"].as_f64().unwrap() >= j["rms_error_m"].as_f64().unwrap());
    let dir = tmp("calibrate");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "distance_m,voltage_v\n0.1,2.3\n0.2,x\n").unwrap();
    let o = veer(&["calibrate", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.csv:3"), "{e}");
}

#[test]
fn a_sharded_experiment_merges_into_the_unsharded_files_byte_for_byte() {
    let dir = tmp("shards");
    let d = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let ok = |o: Output| assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    ok(veer(&["experiment", "--seeds", "2", "--out", &d("whole")]));
    for i in 0..3 {
        let o = veer(&[
            "experiment",
            "--seeds",
            "2",
            "--shard",
            &format!("{i}/3"),
            "--threads",
            "1",
            "--out",
            &d(&format!("s{i}")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        // A shard writes its results and nothing else (besides the hidden list of them).
        let names: Vec<_> = std::fs::read_dir(dir.join(format!("s{i}")))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n != ".veer-outputs")
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("shard.json")]);
    }
    // The shards carry the flags they ran (`--seeds 2`): the merge needs none.
    ok(veer(&[
        "merge",
        &d("s2"),
        &d("s0"),
        &d("s1"),
        "--out",
        &d("merged"),
    ]));
    assert!(same_files(&dir.join("whole"), &dir.join("merged")) > 10);
    // A shard whose results were edited (one time, far below any other): refused, naming
    // the file, with nothing written.
    let edited = dir.join("edited");
    std::fs::create_dir_all(&edited).unwrap();
    let text = std::fs::read_to_string(dir.join("s1/shard.json")).unwrap();
    let at = text.find("\"time_to_goal_s\":").unwrap() + 17;
    let end = at + text[at..].find([',', '}']).unwrap();
    let text = format!("{}-1e300{}", &text[..at], &text[end..]);
    std::fs::write(edited.join("shard.json"), text).unwrap();
    let o = veer(&[
        "merge",
        &d("s0"),
        &d("edited"),
        &d("s2"),
        "--seeds",
        "2",
        "--out",
        &d("bad"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("edited/shard.json: results_sha256"), "{e}");
    assert!(!dir.join("bad").exists());
    // Cut short in a copy: named as such.
    let text = std::fs::read_to_string(dir.join("s1/shard.json")).unwrap();
    std::fs::write(edited.join("shard.json"), &text[..text.len() / 2]).unwrap();
    let o = veer(&["merge", &d("s0"), &d("edited"), "--out", &d("bad")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("edited/shard.json: not a veer shard file: cut short"));
    // A shard missing, given twice, or of other seeds: refused, nothing written.
    for (args, want) in [
        (vec![d("s0"), d("s1")], "shards [2] of 3 are missing"),
        (vec![d("s0"), d("s0"), d("s1")], "given twice"),
    ] {
        let mut a = vec!["merge".to_string()];
        a.extend(args);
        a.extend(["--seeds".into(), "2".into(), "--out".into(), d("bad")]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = veer(&a);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(want), "{}", stderr(&o));
    }
    let o = veer(&[
        "merge",
        &d("s0"),
        &d("s1"),
        &d("s2"),
        "--seeds",
        "3",
        "--out",
        &d("bad"),
    ]);
    assert!(
        stderr(&o).contains("made from other inputs"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("bad").exists());
    let o = veer(&["experiment", "--shard", "3/3", "--out", &d("x")]);
    assert!(stderr(&o).contains("--shard: `3/3`"), "{}", stderr(&o));
}

#[test]
fn a_sharded_benchmark_merges_into_the_unsharded_files_byte_for_byte() {
    let dir = tmp("bench-shards");
    let d = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let common = ["--seeds", "1", "--assists", "zones,recommended"];
    let ok = |o: Output| assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    let mut a = vec!["benchmark"];
    a.extend(common);
    let whole = d("whole");
    a.extend(["--out", &whole]);
    ok(veer(&a));
    for i in 0..2 {
        let (shard, out) = (format!("{i}/2"), d(&format!("s{i}")));
        let mut a = vec!["benchmark", "--shard", &shard, "--out", &out];
        a.extend(common);
        let o = veer(&a);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let merged = d("merged");
    let (s0, s1) = (d("s0"), d("s1"));
    // The shards carry `--seeds` and `--assists`: the merge needs neither.
    ok(veer(&["merge", &s1, &s0, "--out", &merged]));
    assert!(same_files(&dir.join("whole"), &dir.join("merged")) >= 5);
    // Shards of a benchmark are not an experiment's.
    let o = veer(&["merge", &s0, &d("nothing"), "--out", &d("bad")]);
    assert_eq!(o.status.code(), Some(2));
}

/// `veer tune` in two rounds of shards (stage 1, merge, stage 2 from the merged stage-1
/// file, merge) writes the unsharded result byte for byte; a shard missing, shards of other
/// inputs and a wrong stage-1 file are refused by name, with nothing written.
#[test]
fn a_sharded_tune_merges_in_two_rounds_into_the_unsharded_result_byte_for_byte() {
    let dir = tmp("tune-shards");
    let d = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let flags = |budget| {
        [
            "--budget",
            budget,
            "--top",
            "2",
            "--seeds",
            "1",
            "--final-seeds",
            "1",
            "--human-seeds",
            "1",
            "--courses",
            "suite-s-bend",
        ]
    };
    let veer_ok = |args: &[&str]| {
        let o = veer(args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let refused = |args: &[&str], want: &str| {
        let o = veer(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    };
    let whole = d("whole.json");
    veer_ok(&[&["tune", "--out", &whole][..], &flags("3")].concat());
    let (s0, s1) = (d("s0.json"), d("s1.json"));
    for (shard, out) in [("0/2", &s0), ("1/2", &s1)] {
        let threads = if shard == "0/2" { "1" } else { "2" };
        let a = ["tune", "--shard", shard, "--threads", threads, "--out", out];
        veer_ok(&[&a[..], &flags("3")].concat());
    }
    let m1 = d("m1");
    let said = veer_ok(&["merge", &s1, &s0, "--out", &m1]);
    let stage1 = dir.join("m1/stage1.json").to_str().unwrap().to_string();
    assert!(
        said.contains(&format!("veer tune --stage1 {stage1} --shard I/N")),
        "{said}"
    );
    let t: Vec<String> = (0..3).map(|i| d(&format!("t{i}.json"))).collect();
    for (i, out) in t.iter().enumerate() {
        let shard = format!("{i}/3");
        veer_ok(&["tune", "--stage1", &stage1, "--shard", &shard, "--out", out]);
    }
    let m2 = d("m2");
    veer_ok(&[
        "merge", &t[2], &t[0], &t[1], "--stage1", &stage1, "--out", &m2,
    ]);
    let merged = std::fs::read(dir.join("m2/tune-result.json")).unwrap();
    assert!(
        merged == std::fs::read(&whole).unwrap(),
        "tune-result.json differs"
    );

    let bad = d("bad");
    // A stage-2 shard missing; stage 2 without its stage-1 file, or with a stage-1 shard.
    refused(
        &["merge", &t[0], &t[1], "--stage1", &stage1, "--out", &bad],
        "shards [2] of 3 are missing",
    );
    refused(
        &["merge", &t[0], &t[1], &t[2], "--out", &bad],
        "--stage1: give",
    );
    refused(
        &["merge", &t[0], &t[1], &t[2], "--stage1", &s0, "--out", &bad],
        &format!("{s0}: shards [1] of 2 are missing"),
    );
    refused(
        &["tune", "--stage1", &s0, "--out", &bad],
        &format!("{s0}: shards [1] of 2 are missing"),
    );
    // Stage-1 shards of another budget do not merge with these.
    let other = d("other.json");
    let a = ["tune", "--shard", "1/2", "--out", &other];
    veer_ok(&[&a[..], &flags("4")].concat());
    refused(
        &["merge", &s0, &other, "--out", &bad],
        "made from other inputs",
    );
    // With --stage1 the configuration is the file's.
    refused(
        &["tune", "--stage1", &stage1, "--budget", "4", "--out", &bad],
        "--budget: with --stage1",
    );
    assert!(!dir.join("bad").exists());
}

#[test]
fn a_sharded_fault_campaign_merges_into_the_unsharded_files_byte_for_byte() {
    let dir = tmp("fault-shards");
    let d = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let common = ["--seeds", "2", "--only", "sensor-bias,link-loss"];
    let ok = |o: Output| assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    let whole = d("whole");
    let mut a = vec!["faults", "--out", &whole];
    a.extend(common);
    ok(veer(&a));
    let (s0, s1, merged) = (d("s0"), d("s1"), d("merged"));
    for (shard, out) in [("0/2", &s0), ("1/2", &s1)] {
        let mut a = vec!["faults", "--shard", shard, "--out", out];
        a.extend(common);
        let o = veer(&a);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // The shards carry `--seeds` and `--only`: the merge needs neither.
    ok(veer(&["merge", &s0, &s1, "--out", &merged]));
    assert!(same_files(&dir.join("whole"), &dir.join("merged")) >= 4);
    // Merged with other options than they ran, the shards are refused.
    let o = veer(&["merge", &s0, &s1, "--out", &d("bad"), "--only", "link-loss"]);
    assert!(
        stderr(&o).contains("made from other inputs"),
        "{}",
        stderr(&o)
    );
}

/// Runs `veer faults --only link-loss` with `seeds` seeds on configuration `text` (written
/// to `dir/name.toml`); its `faults.json` and `faults.md`.
fn link_loss_campaign(
    dir: &Path,
    name: &str,
    text: &str,
    seeds: &str,
) -> (serde_json::Value, String) {
    let cfg = dir.join(format!("{name}.toml"));
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join(name);
    let o = veer(&[
        "faults",
        "--config",
        cfg.to_str().unwrap(),
        "--seeds",
        seeds,
        "--only",
        "link-loss",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = serde_json::from_slice(&std::fs::read(out.join("faults.json")).unwrap()).unwrap();
    (
        json,
        std::fs::read_to_string(out.join("faults.md")).unwrap(),
    )
}

#[test]
fn a_fault_campaign_runs_on_the_robot_its_configuration_names() {
    let dir = tmp("fault-layout");
    let run = |layout: &str| {
        let mut text =
            "courses = [\"corridor-straight\"]\noperators = [\"operator-1\"]\n".to_string();
        if layout != "default" {
            text.push_str(&format!("robot_layout = \"{layout}\"\n"));
        }
        let (json, md) = link_loss_campaign(&dir, layout, &text, "1");
        (
            json["sensors"]["corridor-straight"]
                .as_array()
                .unwrap()
                .len(),
            md,
        )
    };
    // The paper's four side sensors, unless `robot_layout` says otherwise; the campaign
    // once ignored the key and ran the paper's robot whatever the file said.
    let (four, md) = run("default");
    assert_eq!(four, 4);
    assert!(
        md.contains("a robot with 4 sensors (lf, lr, rf, rr)"),
        "{md}"
    );
    let (fan, md) = run("paper-fan");
    assert_eq!(fan, 15);
    assert!(
        md.contains("a robot with 15 sensors") && md.contains("f0"),
        "{md}"
    );
    // Courses whose robots differ are each named with their own.
    let text =
        "courses = [\"corridor-straight\", \"suite-forward-box\"]\noperators = [\"operator-1\"]\n";
    let (json, md) = link_loss_campaign(&dir, "mixed", text, "1");
    assert_eq!(
        json["sensors"]["suite-forward-box"]
            .as_array()
            .unwrap()
            .len(),
        6
    );
    assert!(
        md.contains("robots with 4 sensors (lf, lr, rf, rr) on `corridor-straight`; 6 sensors")
            && md.contains("on `suite-forward-box`"),
        "{md}"
    );
}

#[test]
fn a_fault_campaign_counts_the_runs_each_side_alone_collides_in_and_tests_the_split() {
    // Link loss on the frictionless robot: without the loss it runs into the Fig. 4 jog,
    // with it the watchdog stops it first.
    let dir = tmp("fault-split");
    let text = "courses = [\"course-fig4\"]\noperators = [\"operator-6\"]\n";
    let (json, _) = link_loss_campaign(&dir, "fig4", text, "3");
    let f = &json["faults"][0];
    let n = |k: &str| f[k].as_u64().unwrap_or_else(|| panic!("{k}: {f}"));
    // The runs that collided on both sides, counted from either side.
    assert_eq!(
        n("collisions") - n("caused_collisions"),
        n("baseline_collisions") - n("prevented_collisions"),
        "{f}"
    );
    assert!(n("prevented_collisions") >= 2, "{f}");
    // With one side at 0 the exact two-sided test is 2 * 0.5^(the other side).
    assert_eq!(n("caused_collisions"), 0, "{f}");
    let want = 2.0 * 0.5f64.powi(n("prevented_collisions") as i32);
    let p = f["sign_test_p"].as_f64().unwrap();
    assert!((p - want.min(1.0)).abs() < 1e-12, "{p} against {want}: {f}");
}

/// Every command that writes files checks its `--out` (and `--mcap`) before it runs: a
/// place that cannot be written fails at once, exit code 2, naming the argument.
#[test]
fn an_output_that_cannot_be_written_is_refused_before_the_run() {
    let dir = tmp("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("out");
    let under_file = under_file.to_str().unwrap();
    let file_s = file.to_str().unwrap();
    let s1 = ["--seeds", "1"];
    let tune = [
        "tune",
        "--budget",
        "1",
        "--top",
        "1",
        "--seeds",
        "1",
        "--final-seeds",
        "1",
        "--human-seeds",
        "0",
        "--courses",
        "suite-s-bend",
    ];
    for (args, flag) in [
        (vec!["experiment", "--out", "/proc/veer-x"], "--out"),
        (
            vec!["experiment", "--shard", "0/2", "--out", under_file],
            "--out",
        ),
        (vec!["experiment", "--out", file_s], "--out"),
        (
            vec!["faults", "--only", "link-loss", "--out", "/proc/veer-x"],
            "--out",
        ),
        (
            vec!["benchmark", "--assists", "zones", "--out", "/proc/veer-x"],
            "--out",
        ),
        (vec!["run", "course-fig4", "--out", "/proc/veer-x"], "--out"),
        (
            vec!["run", "course-fig4", "--mcap", "/proc/veer-x.mcap"],
            "--mcap",
        ),
        (vec!["profile", "--out", "/proc/veer-x"], "--out"),
        (
            vec![
                "stability",
                "--sweep",
                "speed=0.2:0.4:0.1",
                "--out",
                "/proc/veer-x",
            ],
            "--out",
        ),
        (vec!["stability", "--out", under_file], "--out"),
        (
            vec!["merge", "no-such-shard", "--out", "/proc/veer-x"],
            "--out",
        ),
        (
            [&tune[..], &["--out", "/proc/veer-x.json"]].concat(),
            "--out",
        ),
        (
            [&tune[..], &["--shard", "0/2", "--out", under_file]].concat(),
            "--out",
        ),
    ] {
        let mut a = args.clone();
        if matches!(a[0], "experiment" | "faults" | "benchmark") {
            a.extend(s1);
        }
        let o = veer(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("error: {flag}: cannot write there")),
            "{a:?}: {}",
            stderr(&o)
        );
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Waits until `path` exists, for at most a minute (a bound, not a measure).
fn wait_for(path: &Path) -> bool {
    for _ in 0..600 {
        if path.exists() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    false
}

/// A run over an older one's folder: while it runs the older results are marked
/// (`INCOMPLETE`); stopped by Ctrl-C it writes what finished and the older report and
/// results are gone; killed outright the mark stays; a run that finishes leaves its set
/// alone.
#[test]
fn an_interrupted_run_over_an_older_one_leaves_no_older_results_unmarked() {
    let dir = tmp("over-older");
    let out = dir.join("out");
    let o = veer(&["experiment", "--seeds", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    assert!(out.join("report.md").exists() && out.join("results.json").exists());
    let start = || {
        Command::new(env!("CARGO_BIN_EXE_veer"))
            .args(["experiment", "--seeds", "40", "--threads", "1", "--out"])
            .arg(&out)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("run veer")
    };
    let signal = |child: &std::process::Child, sig: &str| {
        let ok = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    };
    // Killed outright while it runs: the older results stay, marked as not this run's.
    let mut child = start();
    assert!(wait_for(&out.join("INCOMPLETE")), "no mark while running");
    signal(&child, "-KILL");
    child.wait().unwrap();
    let mark = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(mark.contains("earlier run"), "{mark}");
    assert!(out.join("report.md").exists());
    // Stopped by SIGTERM: what finished replaces the older set whole.
    std::fs::remove_file(out.join("INCOMPLETE")).unwrap();
    let child = start();
    assert!(wait_for(&out.join("INCOMPLETE")));
    signal(&child, "-TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    for gone in ["report.md", "results.json", "fig6.png", "INCOMPLETE"] {
        assert!(
            !out.join(gone).exists(),
            "{gone} left beside an interrupted run"
        );
    }
    assert!(out.join("INTERRUPTED.md").exists() && out.join("runs.csv").exists());
    // A shard into the folder replaces that set too: only its own file is left.
    let o = veer(&[
        "experiment",
        "--seeds",
        "1",
        "--shard",
        "0/9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, [".veer-outputs", "shard.json"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The main job: its summary opens with one verdict line per claim of the paper, its report
/// names the configuration as typed from the working directory, and a failed check (the
/// time ratio) exits with 1, not with bad input's 2.
#[test]
fn the_main_job_opens_with_its_verdict_and_a_failed_check_exits_1() {
    let dir = tmp("verdict");
    let out = dir.join("out");
    let o = veer(&["experiment", "--seeds", "1", "--out", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let lines: Vec<&str> = text.lines().collect();
    for (line, id) in lines
        .iter()
        .zip(["(a) Table 2", "(b) The on/off", "(c) Fig. 6"])
    {
        assert!(line.starts_with(id), "{line}");
    }
    assert!(lines[2].contains("1.074") && lines[3].starts_with("Not in the paper:"));
    assert!(
        !text.contains("suite:") && !text.contains(" 1 collisions"),
        "{text}"
    );
    let failed = text.lines().any(|l| l.starts_with("[FAIL]"));
    assert_eq!(
        o.status.code(),
        Some(if failed { 1 } else { 0 }),
        "{}",
        stderr(&o)
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("Configuration: experiments/paper.toml."),
        "{md}"
    );
}

/// `veer faults` runs the configuration's `seeds` unless `--seeds` says otherwise.
#[test]
fn faults_take_the_configurations_seeds() {
    let dir = tmp("faults-seeds");
    let cfg = dir.join("one.toml");
    std::fs::write(
        &cfg,
        "courses = [\"corridor-straight\"]\noperators = [\"operator-1\"]\nseeds = 1\n",
    )
    .unwrap();
    let faults_json = |extra: &[&str], name: &str| {
        let out = dir.join(name);
        let mut a = vec![
            "faults",
            "--config",
            cfg.to_str().unwrap(),
            "--only",
            "link-loss",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend(extra);
        let o = veer(&a);
        assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
        let j: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("faults.json")).unwrap()).unwrap();
        j["seeds"].as_u64().unwrap()
    };
    assert_eq!(faults_json(&[], "own"), 1);
    assert_eq!(faults_json(&["--seeds", "2"], "flag"), 2);
}

/// `veer stability` without a preset analyses the experiment's preset of the paper's law
/// and shows the settling time beside the verdict; `veer profile` refuses a point-based
/// law as `veer stability` does, rather than drawing zeros.
#[test]
fn stability_defaults_to_the_experiments_preset_and_profile_refuses_a_point_law() {
    let o = veer(&["stability"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("stability of `veer-calibrated`"), "{text}");
    assert!(text.contains(": STABLE, 2 % settling time "), "{text}");
    let dir = tmp("profile-point-law");
    let out = dir.join("o");
    for preset in ["recommended", "zones"] {
        let o = veer(&[
            "profile",
            "--preset",
            preset,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{preset}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("--preset") && e.contains("point-based law"),
            "{e}"
        );
        assert!(!out.exists(), "nothing written");
    }
}

/// `veer run` names what ran: the run line, `summary.json` and the plots' titles carry
/// the scenario, the assist preset and the operator.
#[test]
fn a_run_names_its_scenario_preset_and_operator() {
    let out = tmp("run-named");
    let o = veer(&[
        "run",
        "corridor-straight",
        "--assist-preset",
        "zones",
        "--operator",
        "operator-2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8_lossy(&o.stdout);
    assert!(
        line.starts_with("corridor-straight (assist on, preset zones, operator operator-2, seed "),
        "{line}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "corridor-straight");
    assert_eq!(summary["operator"], "operator-2");
    assert_eq!(summary["assist_preset"], "zones");
    for name in ["map", "timeseries"] {
        let svg = std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.contains("corridor-straight, assist zones, operator operator-2"),
            "{name}"
        );
    }
    // With the assist off there is no preset to name.
    let o = veer(&[
        "run",
        "open-loop-turn",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["assist_preset"], serde_json::Value::Null);
    assert_eq!(summary["operator"], "constant command");
}

/// `veer sim-ros --cmd-timeout-s` takes a positive number of seconds.
#[test]
fn sim_ros_refuses_a_command_timeout_that_is_not_positive() {
    for bad in ["0", "-1", "NaN"] {
        let o = veer(&["sim-ros", "course-fig4", "--cmd-timeout-s", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains("--cmd-timeout-s"), "{}", stderr(&o));
    }
}

/// A differential robot runs with the assist off, reaching its goal or stopping at its
/// footprint's contact; the assist put on it is refused with the reason, nothing written.
#[test]
fn a_differential_robot_runs_with_the_assist_off_and_refuses_it_on() {
    let dir = tmp("diff");
    let out = dir.join("o");
    let o = veer(&[
        "run",
        "diff-power-chair-corridor",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"reached_goal\": true"), "{summary}");
    let o = veer(&["run", "diff-turtlebot3-wall", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("\"collided\": true"), "{text}");
    for bad in [
        &["--assist", "on"][..],
        &["--assist-preset", "lookahead"][..],
    ] {
        let refused = dir.join("refused");
        let mut args = vec!["run", "diff-power-chair-corridor"];
        args.extend_from_slice(bad);
        args.extend_from_slice(&["--out", refused.to_str().unwrap()]);
        let o = veer(&args);
        assert_ne!(o.status.code(), Some(0), "{bad:?}");
        assert!(stderr(&o).contains("differential robot"), "{}", stderr(&o));
        assert!(!refused.exists(), "{bad:?}");
    }
}
