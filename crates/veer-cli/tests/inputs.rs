//! Every file the `veer` binary reads goes through the bounded reader: a device such as
//! `/dev/zero` or a file over its kind's limit is refused quickly with exit code 2 and a
//! message naming the file, and no error quotes a file's contents (a scenario whose
//! `world.map` names a private key says where and what was expected, not what the key is).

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
    let d = std::env::temp_dir().join(format!("veer-inputs-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A file that looks like secrets: an SSH private key and a `.env` line.
const SECRET: &str = "-----BEGIN OPENSSH PRIVATE KEY-----\n\
b3BlbnNzaC1rZXktdjEAAAAABG5vbmUAAAAEbm9uZQAAAAAAAAABAAAAMwAAAAtzc2gtZW\n\
QyNTUxOQAAACDsGxXl0sKd8vQqNhWbLzXyaRr9mQk3y1pTqXo7cWn5zwAAAJgPq2sTD6tr\n\
-----END OPENSSH PRIVATE KEY-----\n\
AWS_SECRET=wJalrXUtnFEMIK7MDENGbPxRfiCYEXAMPLEKEY\n";

/// Pieces of [`SECRET`] no error may show: every token of 6 characters or more.
fn secret_pieces() -> Vec<&'static str> {
    SECRET
        .split(|c: char| c.is_whitespace() || c == '-' || c == '=')
        .filter(|t| t.len() >= 6)
        .collect()
}

/// Asserts that `o` failed with exit code 2, that its error names `path` and shows no
/// piece of the secret.
fn refused_quietly(o: &Output, path: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains(path), "names {path}: {e}");
    for piece in secret_pieces() {
        assert!(!e.contains(piece), "shows `{piece}`: {e}");
    }
    assert!(!e.contains("OPENSSH") && !e.contains("AWS_SECRET"), "{e}");
}

/// A scenario in `dir` whose `world.map` is `map`.
fn scenario_with_map(dir: &Path, map: &str) -> PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        format!("name = \"s\"\n[world]\nmap = \"{map}\"\n[start]\nx_m = 0.5\ny_m = 0.5\n"),
    )
    .unwrap();
    p
}

#[test]
fn a_map_naming_a_secret_file_shows_its_path_not_its_contents() {
    let dir = tmp("secret-map");
    let key = dir.join("id_ed25519");
    std::fs::write(&key, SECRET).unwrap();
    let s = scenario_with_map(&dir, key.to_str().unwrap());
    let o = veer(&["check", s.to_str().unwrap()]);
    refused_quietly(&o, key.to_str().unwrap());
    assert!(stderr(&o).contains("world.map"), "{}", stderr(&o));
    // The same file as the map's image, and a text PGM whose pixels are the secret.
    let pgm = dir.join("key.pgm");
    std::fs::write(&pgm, format!("P2\n4 4\n255\n{SECRET}")).unwrap();
    for image in [key.to_str().unwrap(), "key.pgm"] {
        std::fs::write(
            dir.join("m.yaml"),
            format!("image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"),
        )
        .unwrap();
        let s = scenario_with_map(&dir, "m.yaml");
        let o = veer(&["check", s.to_str().unwrap()]);
        refused_quietly(&o, "m.yaml");
        assert!(stderr(&o).contains("image"), "{}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scenario_params_file_or_calibration_that_is_a_secret_is_not_shown() {
    let dir = tmp("secret-files");
    let key = dir.join("secret.toml");
    std::fs::write(&key, SECRET).unwrap();
    let k = key.to_str().unwrap();
    refused_quietly(&veer(&["check", k]), k);
    refused_quietly(&veer(&["ros", "--params", k]), k);
    refused_quietly(&veer(&["calibrate", k]), k);
    refused_quietly(&veer(&["experiment", "--config", k]), k);
    // A secret as the value of a key: a string where a number belongs.
    let s = dir.join("v.toml");
    std::fs::write(
        &s,
        "[robot.vehicle]\nmass_kg = \"wJalrXUtnFEMIK7MDENGbPxRfiCYEXAMPLEKEY\"\n",
    )
    .unwrap();
    let o = veer(&["check", s.to_str().unwrap()]);
    refused_quietly(&o, "v.toml:2");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_huge_field_is_quoted_a_few_dozen_characters_at_most() {
    let dir = tmp("huge-field");
    let huge = "7".repeat(4 << 20) + "V";
    let csv = dir.join("c.csv");
    std::fs::write(&csv, format!("distance_m,voltage_v\n0.1,{huge}\n")).unwrap();
    let params = dir.join("p.yaml");
    std::fs::write(
        &params,
        // Within the 1 MiB of a params file.
        format!(
            "veer:\n  ros__parameters:\n    odom_topic: /{}\n",
            &huge[..500_000]
        ),
    )
    .unwrap();
    let scenario = dir.join("s.toml");
    std::fs::write(
        &scenario,
        format!("[assist]\npreset = \"{}\"\n", &huge[..500_000]),
    )
    .unwrap();
    for (args, at) in [
        (vec!["calibrate", csv.to_str().unwrap()], "c.csv:2"),
        (
            vec!["ros", "--params", params.to_str().unwrap()],
            "p.yaml:3",
        ),
        (vec!["check", scenario.to_str().unwrap()], "s.toml:2"),
    ] {
        let o = veer(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e:.300}");
        assert!(e.contains(at), "{e:.300}");
        assert!(e.len() < 600, "{} bytes: {e:.300}", e.len());
        assert!(!e.contains(&"7".repeat(40)), "{e:.300}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Asserts that `args` exit 2 naming `/dev/zero` (what the reader refuses: a device).
fn refuses_dev_zero(args: &[&str]) {
    let o = veer(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(
        e.contains("/dev/zero") && e.contains("not a regular file"),
        "{args:?}: {e}"
    );
}

#[cfg(unix)]
#[test]
fn no_command_reads_dev_zero() {
    refuses_dev_zero(&["check", "/dev/zero"]);
    refuses_dev_zero(&["calibrate", "/dev/zero"]);
    refuses_dev_zero(&["ros", "--params", "/dev/zero"]);
    refuses_dev_zero(&["bag", "/dev/null", "--params", "/dev/zero"]);
    refuses_dev_zero(&["run", "corridor-straight", "--replay", "/dev/zero"]);
    refuses_dev_zero(&["experiment", "--config", "/dev/zero"]);
    refuses_dev_zero(&["benchmark", "--config", "/dev/zero"]);
    refuses_dev_zero(&["faults", "--config", "/dev/zero"]);
    let dir = tmp("dev-zero");
    let s = scenario_with_map(&dir, "/dev/zero");
    refuses_dev_zero(&["check", s.to_str().unwrap()]);
    std::fs::write(
        dir.join("m.yaml"),
        "image: /dev/zero\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let s = scenario_with_map(&dir, "m.yaml");
    refuses_dev_zero(&["check", s.to_str().unwrap()]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sparse file of `len` bytes (of zeros) at `dir/name`: cheap to make at any size.
fn sparse(dir: &Path, name: &str, len: u64) -> PathBuf {
    let p = dir.join(name);
    std::fs::File::create(&p).unwrap().set_len(len).unwrap();
    p
}

#[test]
fn a_file_over_its_limit_is_refused_naming_the_limit() {
    use veer_input::limit;
    let dir = tmp("over-limit");
    let cases: [(&str, u64, &[&str], &str); 5] = [
        ("s.toml", limit::SCENARIO_BYTES, &["check"], "1 MiB"),
        ("p.yaml", limit::PARAMS_BYTES, &["ros", "--params"], "1 MiB"),
        ("c.csv", limit::CALIBRATION_BYTES, &["calibrate"], "16 MiB"),
        (
            "e.toml",
            limit::CONFIG_BYTES,
            &["experiment", "--config"],
            "1 MiB",
        ),
        (
            "d.csv",
            limit::REPLAY_BYTES,
            &["run", "corridor-straight", "--replay"],
            "64 MiB",
        ),
    ];
    for (name, limit_bytes, args, shown) in cases {
        let p = sparse(&dir, name, limit_bytes + 1);
        let mut args = args.to_vec();
        args.push(p.to_str().unwrap());
        let o = veer(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains(name) && e.contains(&format!("longer than the limit of {shown}")),
            "{args:?}: {e}"
        );
    }
    // A map header over 64 KiB, and a map image over 64 MiB.
    sparse(&dir, "big.yaml", limit::MAP_HEADER_BYTES + 1);
    let s = scenario_with_map(&dir, "big.yaml");
    let e = stderr(&veer(&["check", s.to_str().unwrap()]));
    assert!(e.contains("big.yaml") && e.contains("64 KiB"), "{e}");
    sparse(&dir, "big.pgm", limit::MAP_IMAGE_BYTES + 1);
    std::fs::write(
        dir.join("m.yaml"),
        "image: big.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let s = scenario_with_map(&dir, "m.yaml");
    let e = stderr(&veer(&["check", s.to_str().unwrap()]));
    assert!(e.contains("big.pgm") && e.contains("64 MiB"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
