//! `veer course generate`: a family of courses drawn from a seed (today the Fig. 4 family,
//! `veer_sim::map::fig4`; docs/experiment.md).

use crate::error::{CliError, CliResult};
use std::path::PathBuf;
use veer_sim::map::fig4;

/// Arguments of `veer course`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

/// What `veer course` does.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Draw `--count` courses of a family from a seed: a scenario `fig4-SEED-NN.toml` per
    /// member, in `--out`.
    Generate(GenerateArgs),
}

/// Arguments of `veer course generate`.
#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The family: `fig4` (straight, jog, obstacle, as the paper's Fig. 4).
    #[arg(long)]
    pub family: String,
    /// The family seed: the same seed gives the same files on every machine (the shipped
    /// tuning set is seed 1, the evaluation set seed 4).
    #[arg(long)]
    pub seed: u64,
    /// How many members (1 to 1000); member `k` does not depend on the count.
    #[arg(long, default_value_t = fig4::EVALUATION_MEMBERS)]
    pub count: u32,
    /// Folder to write into (made if missing); files of the same names are replaced,
    /// others left alone.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `veer course`.
pub fn run(args: &Args) -> CliResult {
    match &args.command {
        Command::Generate(g) => run_generate(g),
    }
}

fn run_generate(args: &GenerateArgs) -> CliResult {
    if args.family != "fig4" {
        return Err(CliError::input(format!(
            "--family: `{}` is not a family of courses; known: fig4",
            veer_input::excerpt(&args.family)
        )));
    }
    if !(1..=1000).contains(&args.count) {
        return Err(CliError::input("--count: must be 1 to 1000".to_string()));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::input(format!("--out: cannot make {}: {e}", args.out.display())))?;
    let files = fig4::files(args.seed, args.count);
    for ((name, text), m) in files.iter().zip(fig4::members(args.seed, args.count)) {
        let path = args.out.join(name);
        veer_report::output::write_atomic(&path, text.as_bytes())
            .map_err(|e| CliError::run(format!("cannot write {}: {e}", path.display())))?;
        outln!(
            "  {}: {:.2} m wide, jog {:.0} degrees {} ({:.2} m over {:.2} m), obstacle {:.3} m deep, {:.1} m",
            m.name(),
            m.width_m,
            m.jog_angle_rad().to_degrees(),
            if m.mirrored { "right" } else { "left" },
            m.jog_offset_m,
            m.jog_length_m,
            m.obstacle_depth_m,
            m.length_m()
        );
    }
    outln!("wrote {} files to {}", files.len(), args.out.display());
    Ok(())
}
