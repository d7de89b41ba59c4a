//! `veer merge DIR... --out DIR`: the shards of a sharded run (`--shard I/N`, each with its
//! `shard.json`) combined into exactly the files of the unsharded run.

use crate::error::{CliError, CliResult};
use std::path::PathBuf;

/// Arguments of `veer merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shards' output folders (each with a `shard.json`), or the shard files.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// The configuration the shards ran (as given to them).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The `--seeds` the shards ran with, if any.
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
}

/// Runs `veer merge`.
pub fn run(args: &Args) -> CliResult {
    let mut files = Vec::new();
    let mut command = None;
    for p in &args.shards {
        let file = if p.is_dir() {
            p.join("shard.json")
        } else {
            p.clone()
        };
        let label = file.display().to_string();
        let text =
            std::fs::read_to_string(&file).map_err(|e| CliError::input(format!("{label}: {e}")))?;
        let kind = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|v| {
                v.get("command")
                    .and_then(|c| c.as_str())
                    .map(str::to_string)
            })
            .ok_or_else(|| CliError::input(format!("{label}: not a veer shard file")))?;
        if *command.get_or_insert(kind.clone()) != kind {
            return Err(CliError::input(format!(
                "{label}: a `{kind}` shard among `{}` shards",
                command.unwrap_or_default()
            )));
        }
        files.push((label, text));
    }
    match command.as_deref() {
        Some("experiment") => {
            super::experiment::merge(&files, args.config.as_deref(), args.seeds, &args.out)
        }
        Some("benchmark") => super::benchmark::merge(
            &files,
            args.config.as_deref(),
            &args.assists,
            args.seeds,
            &args.out,
        ),
        Some("faults") => super::faults::merge(
            &files,
            args.config.as_deref(),
            args.seeds,
            args.assist_preset.as_deref(),
            &args.only,
            &args.out,
        ),
        Some(other) => Err(CliError::input(format!(
            "`{other}` shards cannot be merged (`veer experiment`, `veer benchmark` and `veer \
             faults` shard)"
        ))),
        None => Err(CliError::input("no shard files")),
    }
}
