//! Shard files: the results of one shard's units (`--shard I/N`), and their merge back into
//! every unit's result, checked (the same command and inputs, each shard once, every unit
//! once). Commands that split their work keep a fixed unit order; unit `k` belongs to shard
//! `k mod N`.

use crate::protocol::Drive;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The version of the shard file format.
pub const FORMAT: u32 = 1;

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
    done: Vec<(usize, T)>,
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

/// The command a shard file is of, if it is one.
pub fn command_of(text: &str) -> Option<String> {
    serde_json::from_str::<serde_json::Value>(text)
        .ok()?
        .get("command")?
        .as_str()
        .map(str::to_string)
}

/// Every unit's result from shard files `(label, text)`.
///
/// # Errors
/// A file that is not a shard of this command and these inputs, a shard missing or given
/// twice, a unit missing or in the wrong shard.
pub fn read<T: DeserializeOwned>(
    command: &str,
    fingerprint: &str,
    units: usize,
    files: &[(String, String)],
) -> Result<Vec<T>, String> {
    let mut n_shards = None;
    let mut seen = Vec::new();
    let mut all: Vec<Option<T>> = (0..units).map(|_| None).collect();
    for (label, text) in files {
        let f: File<T> = serde_json::from_str(text)
            .map_err(|e| format!("{label}: not a veer shard file: {e}"))?;
        if f.format != FORMAT || f.command != command {
            return Err(format!(
                "{label}: a `{}` shard of format {}, not a `{command}` shard of format {FORMAT}",
                f.command, f.format
            ));
        }
        if f.fingerprint != fingerprint || f.units != units {
            return Err(format!(
                "{label}: made from other inputs (configuration, seeds or course files differ)"
            ));
        }
        let [i, n] = f.shard;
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
        for (k, t) in f.done {
            if k >= all.len() || !mine(k, Some((i, n))) || all[k].is_some() {
                return Err(format!(
                    "{label}: unit {k} does not belong to shard {i}/{n}"
                ));
            }
            all[k] = Some(t);
        }
    }
    let n = n_shards.ok_or("no shard files")?;
    let missing: Vec<u32> = (0..n).filter(|i| !seen.contains(i)).collect();
    if !missing.is_empty() {
        return Err(format!("shards {missing:?} of {n} are missing"));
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
    /// The trial back.
    pub fn into_drive(self) -> Drive {
        Drive {
            track_m: self.track_m,
            failure: self.failure,
            ..self.drive
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
