//! Shard files: the results of one shard's units (`--shard I/N`), and their merge back into
//! every unit's result, checked (the same command and inputs, each shard once, every unit
//! once). Commands that split their work keep a fixed unit order; unit `k` belongs to shard
//! `k mod N`.
//!
//! A shard file carries the SHA-256 of its results (`results_sha256`, over their JSON as
//! written), and a merge refuses a file whose results do not match it: an edit by hand or a
//! damaged copy is caught. It is not a signature: whoever edits the results can write the
//! digest again. So every result is checked as well for what the unsharded run could
//! produce (a unit's own seed, times within the run, shares within 0 to 1, a manual series
//! no longer than the cap ...), and an error names the file and the field (as a JSON path,
//! `done[3][1].time_to_goal_s`), never the value found there.

use crate::protocol::Drive;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The version of the shard file format (2: the results' digest).
pub const FORMAT: u32 = 2;

/// The most shards a run splits into (`--shard I/N` with `N` up to this).
pub const SHARDS_MAX: u32 = 10_000;

/// Whether unit `k` is in `shard` (all are without one).
pub fn mine(k: usize, shard: Option<(u32, u32)>) -> bool {
    shard.is_none_or(|(i, n)| k as u64 % n as u64 == i as u64)
}

/// How many of `units` units are in `shard` (all are without one).
pub fn count(units: usize, shard: Option<(u32, u32)>) -> usize {
    (0..units).filter(|&k| mine(k, shard)).count()
}

/// A fingerprint (FNV-1a, 64 bits) of the texts that determine a run.
pub fn fingerprint<'a>(parts: impl IntoIterator<Item = &'a str>) -> String {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

#[derive(Serialize, Deserialize)]
struct File<T> {
    format: u32,
    command: String,
    fingerprint: String,
    shard: [u32; 2],
    units: usize,
    /// What the command needs besides its files to merge (`veer tune`'s configuration);
    /// absent for commands that take their inputs on the merge's command line.
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    inputs: serde_json::Value,
    /// SHA-256 of `done` as serde_json writes it, in lower-case hex (absent in format 1,
    /// which is refused by its format).
    #[serde(default)]
    results_sha256: String,
    done: Vec<(usize, T)>,
}

/// SHA-256 of the results `done` as JSON, in lower-case hex.
fn digest<T: Serialize>(done: &[(usize, T)]) -> Result<String, String> {
    let bytes = serde_json::to_vec(done).map_err(|e| e.to_string())?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// A value a shard file holds that the unsharded run could not have produced: where (a JSON
/// path below the result, such as `.assisted.seed`, or empty for the result itself) and
/// why, in words that never quote the value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bad {
    /// The JSON path below the result.
    pub path: String,
    /// What is wrong.
    pub why: String,
}

impl Bad {
    /// `why` at `path`.
    pub fn at(path: impl Into<String>, why: impl Into<String>) -> Bad {
        Bad {
            path: path.into(),
            why: why.into(),
        }
    }
    /// The same, below `prefix` (a field or index of an enclosing value).
    pub fn under(self, prefix: &str) -> Bad {
        Bad {
            path: format!("{prefix}{}", self.path),
            why: self.why,
        }
    }
}

/// What a trial of a unit must be: its seed and its course's timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Expect {
    /// The seed the unit's trial runs with.
    pub seed: u64,
    /// The course's simulated duration, s.
    pub duration_s: f64,
    /// The course's control step, s.
    pub control_dt_s: f64,
}

impl Expect {
    /// A trial with `seed` on the course of `setup`.
    pub fn on(setup: &veer_sim::sim::Setup, seed: u64) -> Expect {
        Expect {
            seed,
            duration_s: setup.timing.duration_s,
            control_dt_s: setup.timing.control_dt_s,
        }
    }
    /// The longest a run of this course lasts, s (its last step may pass the duration).
    pub fn max_time_s(&self) -> f64 {
        self.duration_s + 2.0 * self.control_dt_s + 1e-6
    }
}

/// Checks that `x` (the field `name`) is a finite number in `lo..=hi`.
///
/// # Errors
/// The field and the range.
pub fn in_range(name: &str, x: f64, lo: f64, hi: f64) -> Result<(), Bad> {
    if !x.is_finite() {
        return Err(Bad::at(format!(".{name}"), "not a finite number"));
    }
    if x < lo || x > hi {
        let range = if hi == f64::MAX {
            format!("below {lo}, where the run's values are {lo} or more")
        } else {
            format!("outside {lo}..{hi}, where the run's values lie")
        };
        return Err(Bad::at(format!(".{name}"), range));
    }
    Ok(())
}

/// Checks a simulator's failure message as a shard carries it: short, one line of plain
/// text (the merge prints it).
///
/// # Errors
/// At `.failure`.
pub fn check_failure(failure: Option<&str>) -> Result<(), Bad> {
    match failure {
        Some(f) if f.len() > 1000 || f.chars().any(char::is_control) => Err(Bad::at(
            ".failure",
            "not a simulator's message (over 1000 bytes, or control characters)",
        )),
        _ => Ok(()),
    }
}

/// Shard `i` of `n` of `command`'s `units`, with the results `done` (unit index, result).
///
/// # Errors
/// Serialisation.
pub fn write<T: Serialize>(
    command: &str,
    fingerprint: &str,
    shard: (u32, u32),
    units: usize,
    done: Vec<(usize, T)>,
) -> Result<String, String> {
    write_with_inputs(
        command,
        fingerprint,
        shard,
        units,
        done,
        serde_json::Value::Null,
    )
}

/// [`write`], carrying `inputs` (read back by [`inputs_of`]): what the merge needs to know
/// of the run besides the shard files, so that it takes no flags (`Null`: none).
///
/// # Errors
/// Serialisation.
pub fn write_with_inputs<T: Serialize>(
    command: &str,
    fingerprint: &str,
    (i, n): (u32, u32),
    units: usize,
    done: Vec<(usize, T)>,
    inputs: serde_json::Value,
) -> Result<String, String> {
    serde_json::to_string(&File {
        format: FORMAT,
        command: command.into(),
        fingerprint: fingerprint.into(),
        shard: [i, n],
        units,
        inputs,
        results_sha256: digest(&done)?,
        done,
    })
    .map_err(|e| e.to_string())
}

/// The inputs a shard file carries ([`write_with_inputs`]); `Null` if none or not a shard
/// file.
pub fn inputs_of(text: &str) -> serde_json::Value {
    serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|mut v| v.get_mut("inputs").map(serde_json::Value::take))
        .unwrap_or_default()
}

/// A shard file's command as an error may show it: `` a `NAME` `` for a plain name of up
/// to 32 letters, digits and `-`, else `an unknown` (a file's text is not echoed).
pub fn shown_command(command: &str) -> String {
    if !command.is_empty()
        && command.len() <= 32
        && command
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-')
    {
        format!("a `{command}`")
    } else {
        "an unknown".into()
    }
}

/// The command a shard file is of, if it is one.
pub fn command_of(text: &str) -> Option<String> {
    serde_json::from_str::<serde_json::Value>(text)
        .ok()?
        .get("command")?
        .as_str()
        .map(str::to_string)
}

/// Every unit's result from shard files `(label, text)`, with no check of the results
/// beyond their digest and types ([`read_checked`] checks each).
///
/// # Errors
/// As [`read_checked`].
pub fn read<T: DeserializeOwned + Serialize>(
    command: &str,
    fingerprint: &str,
    units: usize,
    files: &[(String, String)],
) -> Result<Vec<T>, String> {
    read_checked(command, fingerprint, units, files, |_, _| Ok(()))
}

/// A serde_json error as `path: what`, without the value the file held there (serde's
/// messages quote it: `invalid type: string "...", expected f64`).
fn parse_error(e: &serde_path_to_error::Error<serde_json::Error>) -> String {
    let inner = e.inner();
    let at = format!("line {}, column {}", inner.line(), inner.column());
    let path = e.path().to_string();
    match inner.classify() {
        serde_json::error::Category::Eof => format!("cut short ({at}): an interrupted copy?"),
        serde_json::error::Category::Syntax | serde_json::error::Category::Io => {
            format!("not JSON ({at})")
        }
        serde_json::error::Category::Data => {
            let text = inner.to_string();
            let text = text.split(" at line ").next().unwrap_or_default();
            let what = match text.split_once(", expected ") {
                Some((_, expected)) => format!("expected {expected}"),
                None if text.starts_with("missing field")
                    || text.starts_with("duplicate field") =>
                {
                    text.to_string()
                }
                None => "not a value a veer shard holds here".into(),
            };
            let path = if path == "." { String::new() } else { path };
            format!("{path}: {what} ({at})")
        }
    }
}

/// Every unit's result from shard files `(label, text)`, checked: the format, command and
/// inputs (`fingerprint`, `units`), each shard `I/N` once with `I < N <= SHARDS_MAX`, the
/// results' digest, each unit in its shard and given once, every unit of each shard, and
/// each result by `check(unit, result)`.
///
/// # Errors
/// The first file that fails, named with the field (a JSON path) and what is wrong; a
/// shard missing.
pub fn read_checked<T: DeserializeOwned + Serialize>(
    command: &str,
    fingerprint: &str,
    units: usize,
    files: &[(String, String)],
    check: impl Fn(usize, &T) -> Result<(), Bad>,
) -> Result<Vec<T>, String> {
    let mut n_shards = None;
    let mut seen = Vec::new();
    let mut all: Vec<Option<T>> = (0..units).map(|_| None).collect();
    for (label, text) in files {
        let f: File<T> =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
                .map_err(|e| format!("{label}: not a veer shard file: {}", parse_error(&e)))?;
        if f.format != FORMAT || f.command != command {
            return Err(format!(
                "{label}: {} shard of format {}, not a `{command}` shard of format {FORMAT} \
                 (run the shard again with this veer)",
                shown_command(&f.command),
                f.format
            ));
        }
        if f.fingerprint != fingerprint || f.units != units {
            return Err(format!(
                "{label}: made from other inputs (configuration, seeds or course files differ)"
            ));
        }
        let [i, n] = f.shard;
        if n == 0 || n > SHARDS_MAX || i >= n {
            return Err(format!(
                "{label}: shard: not I/N with 0 <= I < N <= {SHARDS_MAX}"
            ));
        }
        if digest(&f.done)? != f.results_sha256 {
            return Err(format!(
                "{label}: results_sha256: the results do not match their digest (edited or \
                 damaged since the shard wrote them)"
            ));
        }
        let expected = *n_shards.get_or_insert(n);
        if expected != n {
            return Err(format!(
                "{label}: shard {i}/{n}, but other shards are of {expected}"
            ));
        }
        if seen.contains(&i) {
            return Err(format!("{label}: shard {i}/{n} is given twice"));
        }
        seen.push(i);
        let mine_count = count(units, Some((i, n)));
        for (pos, (k, t)) in f.done.into_iter().enumerate() {
            if k >= all.len() || !mine(k, Some((i, n))) {
                return Err(format!(
                    "{label}: done[{pos}][0]: not a unit of shard {i}/{n} (of {units} units)"
                ));
            }
            if all[k].is_some() {
                return Err(format!("{label}: done[{pos}][0]: unit {k} is given twice"));
            }
            check(k, &t).map_err(|b| format!("{label}: done[{pos}][1]{}: {}", b.path, b.why))?;
            all[k] = Some(t);
        }
        let have = (0..units)
            .filter(|&k| mine(k, Some((i, n))) && all[k].is_some())
            .count();
        if have != mine_count {
            return Err(format!(
                "{label}: done: {have} of shard {i}/{n}'s {mine_count} units (an interrupted \
                 or cut shard?)"
            ));
        }
    }
    let n = n_shards.ok_or("no shard files")?;
    let missing: Vec<u32> = (0..n).filter(|i| !seen.contains(i)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(20).map(u32::to_string).collect();
        return Err(format!(
            "shards [{}{}] of {n} are missing",
            shown.join(", "),
            if missing.len() > 20 { ", ..." } else { "" }
        ));
    }
    all.into_iter()
        .enumerate()
        .map(|(k, t)| t.ok_or(format!("unit {k} is missing (an interrupted shard?)")))
        .collect()
}

/// A trial as a shard file carries it: every field, the track and the failure too.
#[derive(Serialize, Deserialize)]
pub struct WireDrive {
    #[serde(flatten)]
    drive: Drive,
    track_m: Vec<[f64; 2]>,
    failure: Option<String>,
}

impl WireDrive {
    /// The wire form of `d`.
    pub fn of(d: &Drive) -> WireDrive {
        WireDrive {
            drive: d.clone(),
            track_m: d.track_m.clone(),
            failure: d.failure.clone(),
        }
    }
    /// The trial (without its track and failure).
    pub fn drive_ref(&self) -> &Drive {
        &self.drive
    }
    /// The trial back.
    pub fn into_drive(self) -> Drive {
        Drive {
            track_m: self.track_m,
            failure: self.failure,
            ..self.drive
        }
    }

    /// Checks that the trial is one the simulator could have run for `expect`: its seed,
    /// times within the run, shares within 0 to 1, non-negative means, clearance and
    /// distance, flags that agree with their times, a track of the run's length. A trial
    /// the simulator could not finish (`failure`) is checked for its seed and message only:
    /// the merge refuses it, naming it.
    ///
    /// # Errors
    /// The first field that is wrong.
    pub fn check(&self, expect: &Expect) -> Result<(), Bad> {
        let d = &self.drive;
        if d.seed != expect.seed {
            return Err(Bad::at(
                ".seed",
                format!("not this unit's seed ({})", expect.seed),
            ));
        }
        check_failure(self.failure.as_deref())?;
        if self.failure.is_some() {
            return Ok(());
        }
        let t_max = expect.max_time_s();
        in_range("sim_time_s", d.sim_time_s, 0.0, t_max)?;
        let t = d.sim_time_s;
        // A time within the run; the bound is the file's own, so it is named, not shown.
        let within = |name: &str, x: f64| {
            in_range(name, x, 0.0, f64::MAX)?;
            if x > t {
                return Err(Bad::at(
                    format!(".{name}"),
                    "after the run's end (sim_time_s)",
                ));
            }
            Ok(())
        };
        let pair = |name: &str, flag: bool, time: Option<f64>| match time {
            Some(x) if flag => within(name, x),
            None if !flag => Ok(()),
            _ => Err(Bad::at(
                format!(".{name}"),
                "does not agree with its flag (a time if and only if it happened)",
            )),
        };
        pair("time_to_goal_s", d.reached_goal, d.time_to_goal_s)?;
        pair("collision_time_s", d.collided, d.collision_time_s)?;
        match d.collision_point_m {
            Some(p) if d.collided => {
                in_range("collision_point_m[0]", p[0], -1e9, 1e9)?;
                in_range("collision_point_m[1]", p[1], -1e9, 1e9)?;
            }
            None if !d.collided => {}
            _ => {
                return Err(Bad::at(
                    ".collision_point_m",
                    "does not agree with `collided` (a point if and only if it collided)",
                ));
            }
        }
        in_range("distance_m", d.distance_m, 0.0, f64::MAX)?;
        in_range(
            "mean_abs_correction_rad",
            d.mean_abs_correction_rad,
            0.0,
            std::f64::consts::TAU,
        )?;
        in_range("mean_brake_n", d.mean_brake_n, 0.0, f64::MAX)?;
        match d.min_clearance_m {
            Some(c) if d.collided && c != 0.0 => {
                return Err(Bad::at(".min_clearance_m", "not 0 after a collision"));
            }
            Some(c) => in_range("min_clearance_m", c, 0.0, f64::MAX)?,
            None => {}
        }
        in_range("active_share", d.active_share, 0.0, 1.0)?;
        in_range("agreement", d.agreement, 0.0, 1.0)?;
        if d.stopped_short && (d.reached_goal || d.collided) {
            return Err(Bad::at(
                ".stopped_short",
                "set for a run that reached the goal or collided",
            ));
        }
        if let Some(b) = d.brake_to_rest_s {
            within("brake_to_rest_s", b)?;
        }
        // The track: the start, a point every `every` control steps, and the last.
        let dt = expect.control_dt_s.max(1e-9);
        let every = ((0.1 / dt).round()).max(1.0);
        let most = (t / dt).ceil() / every + 3.0;
        if self.track_m.is_empty() || self.track_m.len() as f64 > most {
            return Err(Bad::at(
                ".track_m",
                format!("not a track of this run's length (1 to {most:.0} points)"),
            ));
        }
        for (k, p) in self.track_m.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(Bad::at(format!(".track_m[{k}]"), "not a finite point"));
            }
        }
        Ok(())
    }
}

/// The shard file `text` with its digest written again for its results as they now are
/// (what someone who edits a shard can do), if it is a shard file of `T`: for tests of the
/// checks behind the digest.
#[cfg(test)]
pub(crate) fn redigest<T: DeserializeOwned + Serialize>(text: &str) -> Option<String> {
    let mut f: File<T> = serde_json::from_str(text).ok()?;
    f.results_sha256 = digest(&f.done).ok()?;
    serde_json::to_string(&f).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(texts: &[String]) -> Vec<(String, String)> {
        texts
            .iter()
            .enumerate()
            .map(|(i, t)| (format!("s{i}.json"), t.clone()))
            .collect()
    }

    fn two_shards() -> Vec<String> {
        (0..2)
            .map(|i| {
                let done = (0..5)
                    .filter(|k| k % 2 == i)
                    .map(|k| (k, k as f64))
                    .collect();
                write("x", "f", (i as u32, 2), 5, done).unwrap()
            })
            .collect()
    }

    fn read_err(texts: &[String]) -> String {
        read::<f64>("x", "f", 5, &files(texts)).unwrap_err()
    }

    #[test]
    fn an_edited_result_is_refused_by_its_digest() {
        let mut t = two_shards();
        assert_eq!(
            read::<f64>("x", "f", 5, &files(&t)).unwrap(),
            [0.0, 1.0, 2.0, 3.0, 4.0]
        );
        t[1] = t[1].replace("[3,3.0]", "[3,-1e300]");
        let e = read_err(&t);
        assert!(e.starts_with("s1.json: results_sha256:"), "{e}");
        // Written again with the digest, the value passes the digest but not the checks.
        t[1] = redigest::<f64>(&t[1]).unwrap();
        let e = read_checked::<f64>("x", "f", 5, &files(&t), |_, x| in_range("t", *x, 0.0, 9.0))
            .unwrap_err();
        assert!(e.starts_with("s1.json: done[1][1].t: outside"), "{e}");
        // An old shard without a digest is of another format.
        let old = t[0]
            .replace("\"format\":2", "\"format\":1")
            .replace("\"results_sha256\"", "\"x\"");
        assert!(read_err(&[old, t[1].clone()]).contains("format 1"));
    }

    #[test]
    fn crafted_headers_and_indices_are_refused_without_a_panic() {
        let t = two_shards();
        let edit = |i: usize, from: &str, to: &str| {
            let mut v = t.clone();
            assert!(v[i].contains(from), "{from}");
            v[i] = redigest::<f64>(&v[i].replacen(from, to, 1)).unwrap();
            v
        };
        for (v, want) in [
            (
                edit(0, "\"shard\":[0,2]", "\"shard\":[0,0]"),
                "s0.json: shard: not I/N",
            ),
            (
                edit(0, "\"shard\":[0,2]", "\"shard\":[2,2]"),
                "s0.json: shard: not I/N",
            ),
            (
                edit(0, "\"shard\":[0,2]", "\"shard\":[0,4294967295]"),
                "s0.json: shard:",
            ),
            (
                edit(0, "[0,0.0]", "[99,0.0]"),
                "s0.json: done[0][0]: not a unit",
            ),
            (
                edit(0, "[0,0.0]", "[1,0.0]"),
                "s0.json: done[0][0]: not a unit",
            ),
            (
                edit(0, "[0,0.0]", "[2,0.0]"),
                "s0.json: done[1][0]: unit 2 is given twice",
            ),
            (
                edit(0, "[0,0.0],", ""),
                "s0.json: done: 2 of shard 0/2's 3 units",
            ),
            (
                edit(1, "\"units\":5", "\"units\":6"),
                "s1.json: made from other inputs",
            ),
        ] {
            let e = read_err(&v);
            assert!(e.starts_with(want), "{want}: {e}");
        }
        // Not JSON, cut short, the wrong type: named by place, the value never quoted.
        let mut v = t.clone();
        v[0] = v[0][..v[0].len() / 2].to_string();
        assert!(read_err(&v).contains("s0.json: not a veer shard file: cut short"));
        let mut v = t.clone();
        v[0] = v[0].replacen("[0,0.0]", "[0,\"SECRET\"]", 1);
        let e = read_err(&v);
        assert!(e.contains("done[0][1]: expected f64"), "{e}");
        assert!(!e.contains("SECRET"), "{e}");
        let mut v = t.clone();
        v[0] = v[0].replacen("[0,0.0]", "[0,null]", 1);
        assert!(read_err(&v).contains("done[0][1]"));
        let mut v = t.clone();
        v[0] = v[0].replacen("\"command\":\"x\"", "\"command\":\"\\u001b[2J\"", 1);
        assert!(!read_err(&v).contains('\u{1b}'));
        // A shard of many more units than the run has, each one refused at the first.
        let huge = write(
            "x",
            "f",
            (0, 1),
            5,
            (0..100_000).map(|k| (k, 0.0)).collect(),
        )
        .unwrap();
        assert!(read_err(&[huge]).contains("done[5][0]: not a unit"));
    }

    #[test]
    fn every_unit_is_in_exactly_one_shard() {
        for n in 1..8 {
            for k in 0..50 {
                let owners = (0..n).filter(|&i| mine(k, Some((i, n)))).count();
                assert_eq!(owners, 1, "unit {k} of {n} shards");
                assert!(mine(k, None));
            }
            let per: Vec<usize> = (0..n).map(|i| count(50, Some((i, n)))).collect();
            assert_eq!(per.iter().sum::<usize>(), 50);
        }
    }

    #[test]
    fn inputs_are_carried_and_left_out_when_none() {
        let plain = write("x", "f", (0, 1), 1, vec![(0, 1.5)]).unwrap();
        assert!(!plain.contains("inputs"), "{plain}");
        assert!(inputs_of(&plain).is_null());
        let with = write_with_inputs(
            "x",
            "f",
            (0, 1),
            1,
            vec![(0, 1.5)],
            serde_json::json!({"a": 1}),
        )
        .unwrap();
        assert_eq!(inputs_of(&with)["a"], 1);
        let back: Vec<f64> = read("x", "f", 1, &[("w".into(), with)]).unwrap();
        assert_eq!(back, [1.5]);
    }
}
