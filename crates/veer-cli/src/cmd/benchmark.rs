//! `veer benchmark`: every assist (the baselines people use today, the paper's law and
//! veer's own) on the same courses, operators and seeds, each with the parameters of its
//! own tuning: `benchmark.json`, `benchmark.md`, `runs.csv` and two figures. Exit code 1
//! (after writing every file) if a check fails. `--tune` runs the per-assist tuning instead
//! and writes `benchmark-tuning.json`.

use super::common::load_course;
use super::experiment::{checks_verdict, pool, progress};
use crate::error::{CliError, CliResult};
use std::path::{Path, PathBuf};
use std::time::Instant;
use veer_experiment::benchmark::report::{self, Context};
use veer_experiment::benchmark::{self, BenchmarkConfig, Contender, Field, Tuning};
use veer_experiment::protocol::Driver;
use veer_input::limit;
use veer_report::output::Outputs;
use veer_report::plot;

/// Arguments of `veer benchmark`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Benchmark configuration (default `experiments/benchmark.toml`); its course and
    /// tuning paths are relative to its folder.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Only these assists, comma-separated (default: the configuration's).
    #[arg(long, value_delimiter = ',')]
    pub assists: Vec<String>,
    /// Output folder.
    #[arg(long, default_value = "out/benchmark")]
    pub out: PathBuf,
    /// Seeds per course and operator (default: the configuration's; with `--tune`, the
    /// tuning seeds).
    #[arg(long, allow_hyphen_values = true)]
    pub seeds: Option<u32>,
    /// Run the per-assist tuning on the tuning courses and seeds and write
    /// `benchmark-tuning.json` to the output folder, instead of the benchmark.
    #[arg(long)]
    pub tune: bool,
    /// Print `benchmark.json` on standard output instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Run only shard I of N of the benchmark's trials; writes `shard.json` to `--out` for
    /// `veer merge` (not with `--tune`).
    #[arg(long, value_name = "I/N", conflicts_with = "tune")]
    pub shard: Option<String>,
}

/// What a benchmark runs: its configuration, courses, tuned contenders and operators.
struct Setup {
    cfg: BenchmarkConfig,
    label: String,
    scenarios: Vec<veer_sim::scenario::Scenario>,
    tuning: Tuning,
    contenders: Vec<Contender>,
    drivers: Vec<Driver>,
    fingerprint: String,
}

impl Setup {
    fn field(&self) -> Field<'_> {
        Field {
            drivers: &self.drivers,
            seeds: self.cfg.seeds,
            master_seed: self.cfg.master_seed,
            on_off_force_n: self.cfg.on_off_force_n,
        }
    }
}

/// The benchmark of a checked configuration `cfg` (from `label`, paths relative to `dir`).
fn setup(cfg: BenchmarkConfig, label: String, dir: &Path) -> CliResult<Setup> {
    let drivers: Vec<Driver> = cfg
        .operators
        .iter()
        .map(|n| Driver::named(n).expect("validated"))
        .collect();
    let mut texts = vec![toml::to_string(&cfg).map_err(|e| CliError::run(e.to_string()))?];
    let mut scenarios = Vec::new();
    for c in &cfg.courses {
        let path = super::common::course_path(dir, &label, c)?;
        // Unreadable, it is refused by name just below.
        texts.push(veer_input::read_text(&path, limit::SCENARIO_BYTES).unwrap_or_default());
        scenarios.push(load_course(dir, &label, c)?);
    }
    let tuning_label = dir.join(&cfg.tuning).display().to_string();
    let tuning_text = veer_input::read_text(dir.join(&cfg.tuning), limit::TUNING_BYTES)
        .map_err(|e| CliError::input(e.to_string()))?;
    let tuning: Tuning = serde_json::from_str(&tuning_text).map_err(|e| {
        CliError::input(format!(
            "{tuning_label}: {}",
            veer_input::scrub(&e.to_string())
        ))
    })?;
    texts.push(tuning_text);
    let contenders = cfg
        .assists
        .iter()
        .map(|name| {
            let params = tuning
                .params(name, &tuning_label)
                .map_err(CliError::input)?;
            Contender::new(name, &params, &scenarios).map_err(CliError::input)
        })
        .collect::<CliResult<Vec<_>>>()?;
    Ok(Setup {
        cfg,
        label,
        scenarios,
        tuning,
        contenders,
        drivers,
        fingerprint: veer_experiment::shard::fingerprint(texts.iter().map(String::as_str)),
    })
}

/// `veer merge` for benchmark shards: the unsharded benchmark's files.
pub fn merge(
    files: &[(String, String)],
    config: Option<&Path>,
    assists: &[String],
    seeds: Option<u32>,
    out: Outputs,
) -> CliResult {
    let started = Instant::now();
    let (mut cfg, label, dir) = load(config)?;
    if !assists.is_empty() {
        cfg.assists = assists.to_vec();
    }
    if let Some(s) = seeds {
        cfg.seeds = s;
    }
    cfg.validate()
        .map_err(|e| CliError::input(format!("{label} with the command's options: {e}")))?;
    let st = setup(cfg, label, &dir)?;
    let field = st.field();
    let drives = benchmark::read_shards(&st.contenders, &field, &st.fingerprint, files)
        .map_err(CliError::input)?;
    let runs = benchmark::assemble(&st.contenders, &field, drives);
    finish(&st, runs, seeds, out, false, started)
}

/// The configuration and the folder its paths are relative to.
fn load(arg: Option<&Path>) -> CliResult<(BenchmarkConfig, String, PathBuf)> {
    let path = super::experiment::config_path(arg, "experiments/benchmark.toml")?;
    let label = path.display().to_string();
    let text = veer_input::read_text(&path, limit::CONFIG_BYTES)
        .map_err(|e| CliError::input(e.to_string()))?;
    let cfg = BenchmarkConfig::parse(&text, &label).map_err(CliError::input)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok((cfg, label, dir))
}

/// Runs `veer benchmark`.
pub fn run(args: &Args) -> CliResult {
    let started = Instant::now();
    let (mut cfg, label, dir) = load(args.config.as_deref())?;
    if !args.assists.is_empty() {
        cfg.assists = args.assists.clone();
    }
    if let Some(s) = args.seeds {
        if args.tune {
            cfg.tuning_seeds = s;
        } else {
            cfg.seeds = s;
        }
    }
    cfg.validate()
        .map_err(|e| CliError::input(format!("{label} with the command's options: {e}")))?;
    let drivers: Vec<Driver> = cfg
        .operators
        .iter()
        .map(|n| Driver::named(n).expect("validated"))
        .collect();
    let pool = pool(args.threads)?;
    if args.tune {
        let out = super::common::outputs("--out", &args.out)?;
        return tune(args, out, &cfg, &label, &dir, &drivers, &pool, started);
    }
    let shard = super::common::parse_shard(args.shard.as_deref())?;
    let st = setup(cfg, label, &dir)?;
    let field = st.field();
    let out = super::common::outputs("--out", &args.out)?;
    if let Some((i, n)) = shard {
        let inputs = serde_json::json!({
            "config": st.label, "seeds": args.seeds, "assists": args.assists,
        });
        return run_shard(&st, (i, n), &pool, out, inputs);
    }
    let pb = progress("benchmark");
    pb.set_length(benchmark::jobs(&st.contenders, &field).len() as u64);
    let tick = || pb.inc(1);
    let runs = pool.install(|| benchmark::run(&st.contenders, &field, &tick));
    pb.finish_and_clear();
    finish(&st, runs, args.seeds, out, args.json, started)
}

/// Shard `i` of `n`: its trials, to `out/shard.json`, carrying `inputs` (the flags it ran,
/// for `veer merge`).
fn run_shard(
    st: &Setup,
    (i, n): (u32, u32),
    pool: &rayon::ThreadPool,
    mut o: Outputs,
    inputs: serde_json::Value,
) -> CliResult {
    use rayon::prelude::*;
    use veer_experiment::shard::{self, WireDrive};
    let field = st.field();
    let jobs = benchmark::jobs(&st.contenders, &field);
    let total = jobs.len();
    let mine: Vec<(usize, benchmark::Job)> = jobs
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard::mine(*k, Some((i, n))))
        .collect();
    let done: Vec<(usize, WireDrive)> = pool.install(|| {
        mine.par_iter()
            .map(|&(k, j)| {
                (
                    k,
                    WireDrive::of(&benchmark::trial(&st.contenders, &field, j)),
                )
            })
            .collect()
    });
    let count = done.len();
    let text = shard::write_with_inputs("benchmark", &st.fingerprint, (i, n), total, done, inputs)
        .map_err(CliError::run)?;
    let file = o.dir().join("shard.json");
    o.add("shard.json", text);
    o.commit()?;
    outln!(
        "shard {i}/{n}: {count} of {total} trials; wrote {} (combine the shards with `veer merge`)",
        file.display()
    );
    Ok(())
}

/// Checks the runs, writes the benchmark's files and prints its table; the same bytes
/// whether the trials ran here or came from shards.
fn finish(
    st: &Setup,
    runs: benchmark::Runs,
    seeds_arg: Option<u32>,
    mut out: Outputs,
    json_out: bool,
    started: Instant,
) -> CliResult {
    let (scenarios, contenders, cfg, tuning, label) = (
        &st.scenarios,
        &st.contenders,
        &st.cfg,
        &st.tuning,
        &st.label,
    );
    let field = st.field();
    let named = |c: usize, d| (format!("course {}", scenarios[c].name), d);
    veer_experiment::protocol::first_failure(
        runs.assisted
            .iter()
            .flatten()
            .map(|r| named(r.course, &r.drive))
            .chain(
                runs.manual
                    .iter()
                    .map(|d| ("a manual reference run".to_string(), d)),
            ),
    )
    .map_err(CliError::run)?;
    let seen: Vec<bool> = scenarios
        .iter()
        .map(|s| tuning.courses.contains(&s.name))
        .collect();
    let summaries = benchmark::summaries(contenders, &runs, &field, &seen);
    let rows = benchmark::course_rows(contenders, &runs, &field);
    let checks = benchmark::checks(&summaries);
    let manual = benchmark::manual_measures(&runs);
    let elapsed = started.elapsed().as_secs_f64();
    let ctx = Context {
        courses: scenarios.iter().map(|s| s.name.clone()).collect(),
        tuning_courses: tuning.courses.clone(),
        operators: field.operator_names(),
        seeds: cfg.seeds,
        master_seed: cfg.master_seed,
        tuning: format!(
            "`{}`: {} candidates per assist on {} seeds (master seed {})",
            cfg.tuning, tuning.budget, tuning.seeds, tuning.master_seed
        ),
        produced_by: format!(
            "Configuration: {label}. Produced by `veer benchmark{}` (the same bytes for the same \
             inputs, on any machine and thread count).",
            seeds_arg.map_or(String::new(), |s| format!(" --seeds {s}"))
        ),
    };
    let json = serde_json::json!({
        "assists": summaries,
        "manual": manual,
        "courses": rows,
        "checks": checks,
        "course_names": ctx.courses,
        "tuning_courses": ctx.tuning_courses,
        "operators": ctx.operators,
        "seeds": cfg.seeds,
        "master_seed": cfg.master_seed,
        "tuning": { "file": cfg.tuning, "budget": tuning.budget, "seeds": tuning.seeds,
                    "master_seed": tuning.master_seed, "objective": tuning.objective },
    });
    let json = serde_json::to_string_pretty(&json).map_err(|e| CliError::run(e.to_string()))?;
    let out_dir = out.dir().to_path_buf();
    out.add("benchmark.json", format!("{json}\n"));
    out.add(
        "benchmark.md",
        report::markdown(&ctx, &summaries, &manual, &rows, &checks),
    );
    out.add(
        "runs.csv",
        report::runs_csv(contenders, &runs, &field).map_err(CliError::run)?,
    );
    for (name, fig) in [
        ("pareto", report::pareto(&summaries)),
        ("clearance", report::clearance(contenders, &runs)),
    ] {
        out.add(
            format!("{name}.svg"),
            plot::svg(&fig, (900, 560)).map_err(CliError::run)?,
        );
        out.add(
            format!("{name}.png"),
            plot::png(&fig, (900, 560)).map_err(CliError::run)?,
        );
    }
    let written = out.commit()?;
    if json_out {
        outln!("{json}");
    } else {
        outln!(
            "assist            runs  collisions  goal rate  time ratio  false stops  clearance (m)"
        );
        for s in &summaries {
            let m = &s.all;
            outln!(
                "{:<16} {:>5} {:>11} {:>10.3} {:>11} {:>12} {:>14}",
                s.name,
                m.runs,
                m.collisions,
                m.goal_rate,
                m.time_ratio.map_or("-".into(), |t| format!("{t:.3}")),
                m.false_stops,
                m.min_clearance_m.map_or("-".into(), |c| format!("{c:.3}")),
            );
        }
        for c in &checks {
            outln!("[{}] {}: {}", c.verdict(), c.name, c.detail);
        }
        outln!(
            "wrote {} files to {} ({elapsed:.1} s)",
            written.len(),
            out_dir.display()
        );
    }
    checks_verdict(
        !checks.iter().any(|c| c.failed()),
        "benchmark",
        "benchmark.md",
    )
}

#[allow(clippy::too_many_arguments)] // one call, from `run`
fn tune(
    args: &Args,
    mut out: Outputs,
    cfg: &BenchmarkConfig,
    label: &str,
    dir: &Path,
    drivers: &[Driver],
    pool: &rayon::ThreadPool,
    started: Instant,
) -> CliResult {
    let scenarios = cfg
        .tuning_courses
        .iter()
        .map(|c| load_course(dir, label, c))
        .collect::<CliResult<Vec<_>>>()?;
    let field = Field {
        drivers,
        seeds: cfg.tuning_seeds,
        master_seed: cfg.tuning_master_seed,
        on_off_force_n: cfg.on_off_force_n,
    };
    let pb = progress("tuning");
    let per = scenarios.len() as u64 * cfg.tuning_seeds as u64;
    let candidates: u64 = cfg
        .assists
        .iter()
        .map(|a| {
            benchmark::candidates(a, cfg.tuning_budget, cfg.tuning_master_seed)
                .map_or(0, |c| c.len() as u64)
        })
        .sum();
    pb.set_length(per * ((drivers.len() as u64 + 1) * candidates + drivers.len() as u64));
    let tick = || pb.inc(1);
    let tuning = pool
        .install(|| benchmark::tune(&cfg.assists, &scenarios, &field, cfg.tuning_budget, &tick))
        .map_err(CliError::input)?;
    pb.finish_and_clear();
    let json = serde_json::to_string_pretty(&tuning).map_err(|e| CliError::run(e.to_string()))?;
    out.add("benchmark-tuning.json", format!("{json}\n"));
    let written = out.commit()?;
    if args.json {
        outln!("{json}");
    } else {
        outln!("assist            objective  (preset's own)  parameters");
        for t in &tuning.assists {
            let own = t
                .candidates
                .first()
                .and_then(|c| c.objective)
                .unwrap_or(f64::NAN);
            let p: Vec<String> = t
                .params
                .iter()
                .map(|(k, v)| format!("{k}={v:.4}"))
                .collect();
            outln!(
                "{:<16} {:>10.4} {:>15.4}  {}",
                t.name,
                t.objective,
                own,
                p.join(" ")
            );
        }
        outln!(
            "wrote {} to {} ({:.1} s); copy it over {} to use it",
            written.len(),
            args.out.display(),
            started.elapsed().as_secs_f64(),
            dir.join(&cfg.tuning).display()
        );
    }
    Ok(())
}
