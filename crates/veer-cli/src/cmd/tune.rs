//! `veer tune`: the seeded search for assist parameters that give the paper's outcome
//! (no collision in the worst case, about the manual time, least intervention); writes
//! the result file (default `out/tune/tune-result.json`) and prints the winner.
//!
//! Split across machines it runs in two rounds, since stage 2 re-scores stage 1's best:
//! `--shard I/N` runs a share of stage 1 and writes a shard file; `veer merge` of those
//! writes the stage-1 file (`merge_stage1`); `--stage1 FILE --shard I/N` runs a share of
//! stage 2; `veer merge ... --stage1 FILE` writes the unsharded result, byte for byte
//! (`merge_stage2`). docs/experiment.md, "On a cluster".

use super::common::{check_out_file, find_scenario, parse_shard};
use super::experiment::{pool, progress};
use crate::error::{CliError, CliResult};
use std::path::{Path, PathBuf};
use std::time::Instant;
use veer_experiment::protocol::Driver;
use veer_experiment::shard;
use veer_experiment::tune::units::{self, STAGE1_COMMAND};
use veer_experiment::tune::{self, Ranking, Search, TuneConfig, TuneResult, scales};
use veer_report::output::{Outputs, write_atomic};
use veer_sim::operator::human;
use veer_sim::scenario::Scenario;

/// The result file's name, and its default path.
const RESULT: &str = "tune-result.json";
/// The merged stage-1 file's name (in `veer merge`'s `--out`).
const STAGE1_FILE: &str = "stage1.json";

/// Arguments of `veer tune`. Every default is `TuneConfig`'s (see `docs/experiment.md`).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Result file, default `out/tune/tune-result.json` (the committed one is
    /// `experiments/tune-result.json`: compare, then copy over it to change the calibrated
    /// preset). With `--shard`, the shard file: default `out/tune/shard-I-of-N.json`, with
    /// `--stage1` too `out/tune/stage2-shard-I-of-N.json`.
    #[arg(long)]
    pub out: Option<PathBuf>,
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
    /// Run only shard I of N of stage 1 (with `--stage1`: of stage 2) and write a shard
    /// file to `--out`, for `veer merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The stage-1 file `veer merge` wrote from the stage-1 shards (`DIR/stage1.json`): run
    /// stage 2 from its ranking (all of it, or with `--shard` a share). The configuration
    /// comes from the file: no tune flags with it.
    #[arg(long, value_name = "FILE")]
    pub stage1: Option<PathBuf>,
    /// Instead of the search over laws and gains: scale `veer-calibrated`'s steering and
    /// braking gains on a grid, scored on the Fig. 4 family's tuning set by the same
    /// objective (`veer_experiment::tune::scales`); writes `out/tune/fig4-tune-result.json`
    /// (the committed one is `experiments/fig4-tune-result.json`, behind `paper-fig4-tuned`).
    /// Takes `--out` and `--threads` only.
    #[arg(long)]
    pub scales: bool,
}

/// A configuration with its courses loaded: what each round and merge runs.
struct Setup {
    cfg: TuneConfig,
    scenarios: Vec<Scenario>,
    drivers: Vec<Driver>,
    /// Of the configuration and the courses' scenario files.
    fingerprint: String,
}

impl Setup {
    /// Checks `cfg` and loads its courses. `file` names the file the configuration came
    /// from in errors; without one it came from the tune flags.
    fn new(cfg: TuneConfig, file: Option<&str>) -> CliResult<Setup> {
        let about = |flags: &str, e: &str| match file {
            Some(f) => CliError::input(format!("{f}: {e}")),
            None => CliError::input(format!("{flags}{e}")),
        };
        if cfg.courses.is_empty() {
            return Err(about("--courses: ", "name at least one course"));
        }
        if cfg.budget == 0 || cfg.top == 0 || cfg.seeds == 0 || cfg.final_seeds == 0 {
            return Err(about(
                "--budget, --top, --seeds and --final-seeds ",
                "must be at least 1",
            ));
        }
        let mut scenarios = Vec::new();
        let mut texts = Vec::new();
        for c in &cfg.courses {
            let path = find_scenario(c).map_err(|e| about("", &e.to_string()))?;
            let text = veer_input::read_text(&path, veer_input::limit::SCENARIO_BYTES)
                .map_err(|e| about("", &e.to_string()))?;
            texts.push(text);
            scenarios.push(Scenario::load(&path).map_err(|e| about("", &e.to_string()))?);
        }
        let drivers = human::NAMES
            .iter()
            .map(|n| Driver::named(n).expect("built-in operator"))
            .collect();
        let fingerprint = units::fingerprint(&cfg, &texts).map_err(CliError::run)?;
        Ok(Setup {
            cfg,
            scenarios,
            drivers,
            fingerprint,
        })
    }

    /// The search; `label` (a flag or a file) names the configuration in errors.
    fn search(&self, label: &str) -> CliResult<Search<'_>> {
        Search::new(&self.cfg, &self.scenarios, &self.drivers)
            .map_err(|e| CliError::input(format!("{label}: {e}")))
    }
}

/// The stage-1 file (`--stage1`), with the configuration it carries loaded.
struct Stage1 {
    label: String,
    text: String,
    setup: Setup,
}

impl Stage1 {
    fn load(path: &Path) -> CliResult<Stage1> {
        let label = path.display().to_string();
        let text = veer_input::read_text(path, veer_input::limit::TUNING_BYTES)
            .map_err(|e| CliError::input(e.to_string()))?;
        match shard::command_of(&text) {
            Some(c) if c == STAGE1_COMMAND => {}
            Some(c) => {
                return Err(CliError::input(format!(
                    "{label}: a `{c}` shard file, not the stage-1 file (`veer merge` writes it \
                     from the stage-1 shards of `veer tune --shard I/N` as DIR/{STAGE1_FILE})"
                )));
            }
            None => return Err(CliError::input(format!("{label}: not a veer shard file"))),
        }
        let cfg = units::config_of(&text).map_err(|e| CliError::input(format!("{label}: {e}")))?;
        let setup = Setup::new(cfg, Some(&label))?;
        Ok(Stage1 { label, text, setup })
    }

    /// Stage 1's ranking from the file, checked against its configuration and the course
    /// files now on disk.
    fn ranking(&self, search: &Search) -> CliResult<Ranking> {
        let files = [(self.label.clone(), self.text.clone())];
        let about = |e: String| {
            if e.starts_with(&self.label) {
                CliError::input(e)
            } else {
                CliError::input(format!(
                    "{}: {e} (give the file `veer merge` wrote from every stage-1 shard)",
                    self.label
                ))
            }
        };
        let outcomes =
            units::read_stage1(search, &self.setup.fingerprint, &files).map_err(about)?;
        search.rank(&outcomes).map_err(about)
    }
}

/// The configuration of the tune flags.
fn config(args: &Args) -> TuneConfig {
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
    cfg
}

/// The first tune flag given, if any (they may not come with `--stage1`).
fn tune_flag(args: &Args) -> Option<&'static str> {
    [
        ("--budget", args.budget.is_some()),
        ("--seeds", args.seeds.is_some()),
        ("--top", args.top.is_some()),
        ("--final-seeds", args.final_seeds.is_some()),
        ("--human-seeds", args.human_seeds.is_some()),
        ("--search-seed", args.search_seed.is_some()),
        ("--courses", args.courses.is_some()),
    ]
    .into_iter()
    .find_map(|(flag, given)| given.then_some(flag))
}

/// Runs `veer tune`.
pub fn run(args: &Args) -> CliResult {
    let started = Instant::now();
    if args.scales {
        return scales(args, started);
    }
    let shard = parse_shard(args.shard.as_deref())?;
    if let Some(file) = &args.stage1 {
        if let Some(flag) = tune_flag(args) {
            return Err(CliError::input(format!(
                "{flag}: with --stage1 the configuration comes from {}; leave out the tune flags",
                file.display()
            )));
        }
        return stage2(args, file, shard, started);
    }
    let st = Setup::new(config(args), None)?;
    let pool = pool(args.threads)?;
    let out = args.out.clone().unwrap_or_else(|| match shard {
        Some((i, n)) => PathBuf::from(format!("out/tune/shard-{i}-of-{n}.json")),
        None => default_result(),
    });
    check_out_file("--out", &out)?;
    let pb = progress("tune");
    if let Some((i, n)) = shard {
        let search = st.search("--courses")?;
        let total = search.stage1_units();
        pb.set_length(shard::count(total, shard) as u64);
        let done = pool
            .install(|| search.run_stage1(shard, &pb))
            .map_err(CliError::run)?;
        pb.finish_and_clear();
        let count = done.len();
        let text =
            units::stage1_file(&search, &st.fingerprint, (i, n), done).map_err(CliError::run)?;
        write_atomic(&out, text.as_bytes())?;
        outln!(
            "stage 1, shard {i}/{n}: {count} of {total} units; wrote {} (merge every stage-1 \
             shard with `veer merge FILE... --out DIR`)",
            out.display()
        );
        return Ok(());
    }
    let result = pool
        .install(|| tune::search(&st.cfg, &st.scenarios, &st.drivers, &pb))
        .map_err(|e| CliError::input(format!("--courses: {e}")))?;
    pb.finish_and_clear();
    write_atomic(&out, result_json(&result)?.as_bytes())?;
    report(&result, &out, started);
    Ok(())
}

/// `veer tune --scales`: the grid over `veer-calibrated`'s steering and braking scales on
/// the Fig. 4 family's tuning set.
fn scales(args: &Args, started: Instant) -> CliResult {
    if let Some(flag) = tune_flag(args)
        .or(args.shard.as_ref().map(|_| "--shard"))
        .or(args.stage1.as_ref().map(|_| "--stage1"))
    {
        return Err(CliError::input(format!(
            "{flag}: `veer tune --scales` takes --out and --threads only"
        )));
    }
    let cfg = scales::ScaleConfig::default();
    let mut scenarios = Vec::new();
    for c in &cfg.courses {
        let path = find_scenario(c)?;
        scenarios.push(Scenario::load(&path).map_err(|e| CliError::input(e.to_string()))?);
    }
    let drivers: Vec<Driver> = human::NAMES
        .iter()
        .map(|n| Driver::named(n).expect("built-in operator"))
        .collect();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out/tune").join("fig4-tune-result.json"));
    check_out_file("--out", &out)?;
    let pool = pool(args.threads)?;
    let pb = progress("tune --scales");
    pb.set_length((cfg.steer_scales.len() * cfg.brake_scales.len()) as u64 + u64::from(cfg.top));
    let result = pool
        .install(|| scales::search(&cfg, &scenarios, &drivers, &|| pb.inc(1)))
        .map_err(CliError::run)?;
    pb.finish_and_clear();
    let mut text =
        serde_json::to_string_pretty(&result).map_err(|e| CliError::run(e.to_string()))?;
    text.push('\n');
    write_atomic(&out, text.as_bytes())?;
    let w = result.winner;
    outln!(
        "winner: {} x steering, {} x braking of {}: on/off {} failures in {} runs, {:.2} s \
         lost; human + assist {} failures in {} runs",
        w.steer_scale,
        w.brake_scale,
        cfg.preset,
        w.on_off.failures,
        w.on_off.runs,
        w.on_off.time_lost_s,
        w.human.failures,
        w.human.runs,
    );
    outln!(
        "wrote {} ({:.0} s)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn default_result() -> PathBuf {
    Path::new("out/tune").join(RESULT)
}

/// `veer tune --stage1 FILE [--shard I/N]`: stage 2 from the stage-1 file's ranking.
fn stage2(args: &Args, file: &Path, shard: Option<(u32, u32)>, started: Instant) -> CliResult {
    let s1 = Stage1::load(file)?;
    let search = s1.setup.search(&s1.label)?;
    let ranking = s1.ranking(&search)?;
    let pool = pool(args.threads)?;
    let out = args.out.clone().unwrap_or_else(|| match shard {
        Some((i, n)) => PathBuf::from(format!("out/tune/stage2-shard-{i}-of-{n}.json")),
        None => default_result(),
    });
    check_out_file("--out", &out)?;
    let pb = progress("tune stage 2");
    let total = search.stage2_units();
    pb.set_length(shard::count(total, shard) as u64);
    let done = pool
        .install(|| search.run_stage2(&ranking, shard, &pb))
        .map_err(CliError::run)?;
    pb.finish_and_clear();
    if let Some((i, n)) = shard {
        let count = done.len();
        let text = units::stage2_file(&search, &s1.setup.fingerprint, &s1.text, (i, n), done)
            .map_err(CliError::run)?;
        write_atomic(&out, text.as_bytes())?;
        outln!(
            "stage 2, shard {i}/{n}: {count} of {total} units; wrote {} (merge every stage-2 \
             shard with `veer merge FILE... --stage1 {} --out DIR`)",
            out.display(),
            s1.label
        );
        return Ok(());
    }
    let outcomes: Vec<_> = done.into_iter().map(|(_, o)| o).collect();
    let result = search.result(ranking, &outcomes).map_err(CliError::run)?;
    write_atomic(&out, result_json(&result)?.as_bytes())?;
    report(&result, &out, started);
    Ok(())
}

/// `veer merge` for stage-1 tune shards: writes `out/stage1.json` (every stage-1 outcome,
/// as shard 0 of 1) and prints the command of the second round.
pub fn merge_stage1(files: &[(String, String)], mut o: Outputs) -> CliResult {
    let (label, text) = files
        .first()
        .ok_or_else(|| CliError::input("no shard files"))?;
    let cfg = units::config_of(text).map_err(|e| CliError::input(format!("{label}: {e}")))?;
    let st = Setup::new(cfg, Some(label))?;
    let search = st.search(label)?;
    let outcomes = units::read_stage1(&search, &st.fingerprint, files).map_err(CliError::input)?;
    search.rank(&outcomes).map_err(CliError::input)?;
    let done = outcomes.into_iter().enumerate().collect();
    let text = units::stage1_file(&search, &st.fingerprint, (0, 1), done).map_err(CliError::run)?;
    let file = o.dir().join(STAGE1_FILE);
    o.add(STAGE1_FILE, text);
    o.commit()?;
    outln!(
        "merged {} stage-1 shards into {}",
        files.len(),
        file.display()
    );
    outln!(
        "next, stage 2: `veer tune --stage1 {0} --shard I/N` for I = 0 .. N-1, then `veer \
         merge FILE... --stage1 {0} --out DIR` (or all of stage 2 at once: `veer tune --stage1 \
         {0}`)",
        file.display()
    );
    Ok(())
}

/// `veer merge --stage1 FILE` for stage-2 tune shards: writes `out/tune-result.json`, the
/// bytes the unsharded `veer tune` writes.
pub fn merge_stage2(
    files: &[(String, String)],
    stage1: Option<&Path>,
    mut o: Outputs,
) -> CliResult {
    let started = Instant::now();
    let file = stage1.ok_or_else(|| {
        CliError::input(format!(
            "--stage1: give the stage-1 file the stage-2 shards ran from (DIR/{STAGE1_FILE} of \
             the stage-1 merge)"
        ))
    })?;
    let s1 = Stage1::load(file)?;
    let search = s1.setup.search(&s1.label)?;
    let ranking = s1.ranking(&search)?;
    let outcomes = units::read_stage2(&search, &s1.setup.fingerprint, (&s1.label, &s1.text), files)
        .map_err(CliError::input)?;
    let result = search.result(ranking, &outcomes).map_err(CliError::input)?;
    let file = o.dir().join(RESULT);
    o.add(RESULT, result_json(&result)?);
    o.commit()?;
    report(&result, &file, started);
    Ok(())
}

/// The result file's text.
fn result_json(result: &TuneResult) -> CliResult<String> {
    let json = serde_json::to_string_pretty(result).map_err(|e| CliError::run(e.to_string()))?;
    Ok(format!("{json}\n"))
}

/// Prints the search's outcome and where it was written.
fn report(result: &TuneResult, out: &Path, started: Instant) {
    let (cfg, w) = (&result.config, &result.winner);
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
    outln!("wrote {}", out.display());
}
