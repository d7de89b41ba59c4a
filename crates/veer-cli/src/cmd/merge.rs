//! `veer merge DIR... --out DIR`: the shards of a sharded run (`--shard I/N`, each with its
//! `shard.json`) combined into exactly the files of the unsharded run, dispatched by the
//! shard files' `command`: `experiment`, `benchmark` and `faults` (one round), and `veer
//! tune`'s two rounds: `tune` shards (stage 1) merge into `DIR/stage1.json`, `tune-stage2`
//! shards with `--stage1 FILE` into `DIR/tune-result.json`. Shard files carry their
//! configuration (tune shards) or the configuration file and flags they ran (the others), so
//! a merge takes no other flags.

use crate::error::{CliError, CliResult};
use std::path::PathBuf;

/// The flags an `experiment`, `benchmark` or `faults` shard ran with, as its file carries
/// them (`inputs`): the merge uses them where its own command line leaves them out.
#[derive(serde::Deserialize, Default, Debug, PartialEq)]
#[serde(default, deny_unknown_fields)]
struct Carried {
    config: Option<PathBuf>,
    seeds: Option<u32>,
    assists: Vec<String>,
    assist_preset: Option<String>,
    only: Vec<String>,
}

/// The flags the first shard file carries (none for a shard written without them); the
/// shards' fingerprints then check that every shard ran the same inputs.
fn carried(files: &[(String, String)]) -> CliResult<Carried> {
    let Some((label, text)) = files.first() else {
        return Ok(Carried::default());
    };
    match veer_experiment::shard::inputs_of(text) {
        serde_json::Value::Null => Ok(Carried::default()),
        v => serde_json::from_value(v).map_err(|_| {
            CliError::input(format!(
                "{label}: field `inputs`: not the flags of a veer shard"
            ))
        }),
    }
}

/// Arguments of `veer merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shards' output folders (each with a `shard.json`), or the shard files (`veer
    /// tune`'s shards are files).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// The configuration the shards ran (default: the one their files name).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The `--seeds` the shards ran with (default: as their files say).
    #[arg(long, allow_hyphen_values = true)]
    pub seeds: Option<u32>,
    /// The `--assists` benchmark shards ran with, if any.
    #[arg(long, value_delimiter = ',')]
    pub assists: Vec<String>,
    /// The `--assist-preset` fault-campaign shards ran with, if any.
    #[arg(long)]
    pub assist_preset: Option<String>,
    /// The `--only` fault-campaign shards ran with, if any.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// The stage-1 file `veer tune` stage-2 shards ran from (`--stage1` of `veer tune`).
    #[arg(long, value_name = "FILE")]
    pub stage1: Option<PathBuf>,
}

/// Runs `veer merge`.
pub fn run(args: &Args) -> CliResult {
    let out = super::common::outputs("--out", &args.out)?;
    let mut files = Vec::new();
    let mut command = None;
    for p in &args.shards {
        let file = if p.is_dir() {
            p.join("shard.json")
        } else {
            p.clone()
        };
        let label = file.display().to_string();
        let text = veer_input::read_text(&file, veer_input::limit::SHARD_BYTES)
            .map_err(|e| CliError::input(e.to_string()))?;
        let kind = veer_experiment::shard::command_of(&text).ok_or_else(|| {
            // Where the text stops being a shard, never what it holds.
            let why = match serde_json::from_str::<serde_json::Value>(&text) {
                Err(e) if e.is_eof() => format!(
                    ": cut short (line {}, column {}): an interrupted copy?",
                    e.line(),
                    e.column()
                ),
                Err(e) => format!(": not JSON (line {}, column {})", e.line(), e.column()),
                Ok(_) => " (no `command`)".into(),
            };
            CliError::input(format!("{label}: not a veer shard file{why}"))
        })?;
        if *command.get_or_insert(kind.clone()) != kind {
            return Err(CliError::input(format!(
                "{label}: {} shard, where the first file is {} shard",
                veer_experiment::shard::shown_command(&kind),
                veer_experiment::shard::shown_command(&command.unwrap_or_default())
            )));
        }
        files.push((label, text));
    }
    let tune = matches!(command.as_deref(), Some("tune" | "tune-stage2"));
    if args.stage1.is_some() && command.as_deref() != Some("tune-stage2") {
        return Err(CliError::input(
            "--stage1: only for the stage-2 shards of `veer tune --stage1 FILE --shard I/N`",
        ));
    }
    if let Some(flag) = [
        ("--config", args.config.is_some()),
        ("--seeds", args.seeds.is_some()),
        ("--assists", !args.assists.is_empty()),
        ("--assist-preset", args.assist_preset.is_some()),
        ("--only", !args.only.is_empty()),
    ]
    .into_iter()
    .find_map(|(flag, given)| (tune && given).then_some(flag))
    {
        return Err(CliError::input(format!(
            "{flag}: `veer tune` shards carry their configuration; leave it out"
        )));
    }
    let carried = if tune {
        Carried::default()
    } else {
        carried(&files)?
    };
    let config = args.config.clone().or(carried.config);
    let config = config.as_deref();
    let seeds = args.seeds.or(carried.seeds);
    let assists = if args.assists.is_empty() {
        carried.assists
    } else {
        args.assists.clone()
    };
    let assist_preset = args.assist_preset.clone().or(carried.assist_preset);
    let only = if args.only.is_empty() {
        carried.only
    } else {
        args.only.clone()
    };
    match command.as_deref() {
        Some("tune") => super::tune::merge_stage1(&files, out),
        Some("tune-stage2") => super::tune::merge_stage2(&files, args.stage1.as_deref(), out),
        Some("experiment") => super::experiment::merge(&files, config, seeds, out),
        Some("benchmark") => super::benchmark::merge(&files, config, &assists, seeds, out),
        Some("faults") => {
            super::faults::merge(&files, config, seeds, assist_preset.as_deref(), &only, out)
        }
        Some(other) => Err(CliError::input(format!(
            "{} shard cannot be merged (`veer experiment`, `veer benchmark`, `veer faults` \
             and `veer tune` shard)",
            veer_experiment::shard::shown_command(other)
        ))),
        None => Err(CliError::input("no shard files")),
    }
}
