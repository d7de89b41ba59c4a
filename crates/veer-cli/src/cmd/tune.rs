//! `veer tune`: the seeded search for assist parameters that give the paper's outcome
//! (no collision in the worst case, about the manual time, least intervention); writes
//! the result file (default `experiments/tune-result.json`) and prints the winner.

use super::common::load_scenario;
use super::experiment::{pool, progress};
use crate::error::{CliError, CliResult};
use std::path::PathBuf;
use std::time::Instant;
use veer_experiment::protocol::Driver;
use veer_experiment::tune::{self, TuneConfig};
use veer_report::output::write_atomic;
use veer_sim::operator::human;

/// Arguments of `veer tune`. Every default is `TuneConfig`'s (see `docs/experiment.md`).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Result file (the committed one is `experiments/tune-result.json`: compare, then copy
    /// over it to change the calibrated preset).
    #[arg(long, default_value = "out/tune/tune-result.json")]
    pub out: PathBuf,
    /// Random candidates in stage 1.
    #[arg(long)]
    pub budget: Option<u32>,
    /// Seeds per course in stage 1.
    #[arg(long, allow_hyphen_values = true)]
    pub seeds: Option<u32>,
    /// Candidates carried into stage 2.
    #[arg(long)]
    pub top: Option<u32>,
    /// Seeds per course (on/off) in stage 2.
    #[arg(long)]
    pub final_seeds: Option<u32>,
    /// Seeds per course and human-like operator (assist on) in stage 2; 0 skips them.
    #[arg(long)]
    pub human_seeds: Option<u32>,
    /// Seed of the candidate sampler.
    #[arg(long)]
    pub search_seed: Option<u64>,
    /// Courses to tune on, comma-separated (default: the suite's corridors,
    /// `veer_experiment::tune::CALIBRATION_COURSES`, none of which the experiment drives).
    #[arg(long, value_delimiter = ',')]
    pub courses: Option<Vec<String>>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
}

/// Runs `veer tune`.
pub fn run(args: &Args) -> CliResult {
    let started = Instant::now();
    let mut cfg = TuneConfig::default();
    let set = |v: Option<u32>, f: &mut u32| {
        if let Some(v) = v {
            *f = v;
        }
    };
    set(args.budget, &mut cfg.budget);
    set(args.seeds, &mut cfg.seeds);
    set(args.top, &mut cfg.top);
    set(args.final_seeds, &mut cfg.final_seeds);
    set(args.human_seeds, &mut cfg.human_seeds);
    if let Some(s) = args.search_seed {
        cfg.search_seed = s;
    }
    if let Some(c) = &args.courses {
        cfg.courses = c.clone();
    }
    if cfg.courses.is_empty() {
        return Err(CliError::input("--courses: name at least one course"));
    }
    if cfg.budget == 0 || cfg.top == 0 || cfg.seeds == 0 || cfg.final_seeds == 0 {
        return Err(CliError::input(
            "--budget, --top, --seeds and --final-seeds must be at least 1",
        ));
    }
    let scenarios = cfg
        .courses
        .iter()
        .map(|c| load_scenario(c))
        .collect::<CliResult<Vec<_>>>()?;
    let drivers: Vec<Driver> = human::NAMES
        .iter()
        .map(|n| Driver {
            name: n.to_string(),
            params: human::named(n).expect("built-in operator"),
        })
        .collect();
    let pool = pool(args.threads)?;
    let pb = progress("tune");
    let result = pool
        .install(|| tune::search(&cfg, &scenarios, &drivers, &pb))
        .map_err(|e| CliError::input(format!("--courses: {e}")))?;
    pb.finish_and_clear();
    let json = serde_json::to_string_pretty(&result).map_err(|e| CliError::run(e.to_string()))?;
    write_atomic(&args.out, format!("{json}\n").as_bytes())?;
    let w = &result.winner;
    let c = &w.candidate;
    outln!(
        "tune: {} candidates, top {} re-scored ({:.1} s)",
        cfg.budget,
        cfg.top,
        started.elapsed().as_secs_f64()
    );
    outln!(
        "table 1 as printed: {} failures in {} runs ({} collisions, {} without the goal)",
        result.table1.score.failures,
        result.table1.score.runs,
        result.table1.score.collisions,
        result.table1.score.timeouts
    );
    outln!(
        "winner: law {:?}, n = {}, alpha_1 = {:.6}, alpha_2 = {:.6}, beta_1 = {:.6}, beta_2 = {:.6}",
        c.law,
        c.n,
        c.alpha_front,
        c.alpha_rear,
        c.beta_front,
        c.beta_rear
    );
    outln!(
        "  {} failures in {} runs, time lost {:.3} s (mean time {:.2} s), intervention {:.4}",
        w.score.failures,
        w.score.runs,
        w.score.time_lost_s,
        w.score.mean_time_s,
        w.score.intervention
    );
    outln!("wrote {}", args.out.display());
    Ok(())
}
