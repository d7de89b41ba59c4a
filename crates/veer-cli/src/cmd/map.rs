//! `veer map generate`: a building floor drawn from a seed (an occupancy-grid map in the
//! ROS map_server format) and a scenario per route through it (docs/buildings.md).

use crate::error::{CliError, CliResult};
use std::path::PathBuf;
use veer_sim::map::generate::{self, Kind};

/// Arguments of `veer map`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

/// What `veer map` does.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Draw a building floor from a seed: `KIND-SEED.pgm`, `KIND-SEED.yaml` and a scenario
    /// `KIND-SEED-ROUTE.toml` per route, in `--out`.
    Generate(GenerateArgs),
}

/// Arguments of `veer map generate`.
#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The kind of floor: `office`, `maze` or `mall`.
    #[arg(long)]
    pub kind: String,
    /// The seed: the same kind and seed give the same files on every machine.
    #[arg(long)]
    pub seed: u64,
    /// Folder to write into (made if missing); files of the same names are replaced,
    /// others left alone.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `veer map`.
pub fn run(args: &Args) -> CliResult {
    match &args.command {
        Command::Generate(g) => run_generate(g),
    }
}

fn run_generate(args: &GenerateArgs) -> CliResult {
    let kind = Kind::parse(&args.kind).ok_or_else(|| {
        CliError::input(format!(
            "--kind: `{}` is not a kind of floor; known: {}",
            veer_input::excerpt(&args.kind),
            Kind::ALL.map(Kind::name).join(", ")
        ))
    })?;
    let b = generate::generate(kind, args.seed);
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::input(format!("--out: cannot make {}: {e}", args.out.display())))?;
    let files = b.files();
    for (name, bytes) in &files {
        let path = args.out.join(name);
        veer_report::output::write_atomic(&path, bytes)
            .map_err(|e| CliError::run(format!("cannot write {}: {e}", path.display())))?;
    }
    outln!("{}: {}", b.name(), b.description);
    for r in &b.routes {
        outln!(
            "  {}-{}: {:.1} m, least clearance {:.3} m (at least {:.2} m), tightest turn {:.2} m",
            b.name(),
            r.name,
            r.length_m(),
            b.route_clearance_m(r),
            generate::ROUTE_CLEARANCE_MIN_M,
            r.tightest_turn_m
        );
    }
    outln!("wrote {} files to {}", files.len(), args.out.display());
    Ok(())
}
