//! `veer experiment`: the paper's experiment in simulation (six operators, manual vs the
//! assisted worst case, over seeds and courses): `results.json`, `runs.csv`, `report.md`
//! and Fig. 5-8 and course maps as SVG and PNG.

use super::common::load_course;
use crate::error::{CliError, CliResult};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;
use veer_experiment::check::count;
use veer_experiment::config::ExperimentConfig;
use veer_experiment::plots;
use veer_experiment::protocol::{self, trial_seed};
use veer_experiment::report::{self, Experiment, Notes};
use veer_experiment::work::Work;
use veer_report::output::Outputs;
use veer_report::plot::{self, Figure};

/// Arguments of `veer experiment`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Configuration file or shipped configuration's name (default: `experiments/paper.toml`
    /// here, else the copy built into `veer`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// Seeds per course and operator (overrides the configuration).
    #[arg(long, allow_hyphen_values = true)]
    pub seeds: Option<u32>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Run only shard I of N (`0/4` .. `3/4`): a fixed share of the work, the same on any
    /// machine; writes `shard.json` to `--out` for `veer merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// The configuration: `--config` (a file, or the name of a shipped configuration such as
/// `faults-fan`), else `experiments/paper.toml` here, else the copy built into the binary.
/// Returns it with a label saying where it came from and the folder its course paths are
/// relative to. A configuration named but not found is an error naming it.
pub fn load_config(arg: Option<&Path>) -> CliResult<(ExperimentConfig, String, PathBuf)> {
    let p = config_path(arg, "experiments/paper.toml")?;
    let cfg = ExperimentConfig::load(&p).map_err(CliError::input)?;
    let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok((cfg, shown_path(&p), dir))
}

/// The file of a configuration: `arg` ([`super::common::resolve`]d; a bare name `NAME`
/// that is no file here is the shipped `experiments/NAME.toml`), else the shipped file
/// `default` (`experiments/paper.toml`), here or built in.
///
/// # Errors
/// `--config`: the file named is neither here nor built in.
pub fn config_path(arg: Option<&Path>, default: &str) -> CliResult<PathBuf> {
    use super::common::{resolve, shipped};
    let p = match arg {
        Some(p) => {
            let bare = p.to_str().filter(|s| !s.contains('/') && !s.contains('.'));
            match bare {
                Some(name) if !p.exists() => {
                    shipped(&format!("experiments/{name}.toml")).unwrap_or_else(|| p.to_path_buf())
                }
                _ => resolve(p),
            }
        }
        None => shipped(default).ok_or_else(|| {
            CliError::input(format!(
                "no {default} here nor built in; pass --config FILE"
            ))
        })?,
    };
    // A path that is there but no regular file (`/dev/zero`) goes to the reader, which
    // refuses it by what it is.
    if !p.exists() && veer_input::builtin::get(&p).is_none() {
        return Err(CliError::input(format!(
            "--config: {}: no such configuration file (nor a shipped one of that name)",
            p.display()
        )));
    }
    Ok(p)
}

/// `path` as a reader would type it from the working directory: relative to it when the
/// file lies under it (`experiments/paper.toml`, not `.../crates/veer-cli/../../experiments/
/// paper.toml`), else absolute, with `.` and `..` resolved; as given if it cannot be
/// resolved.
pub fn shown_path(path: &Path) -> String {
    match (
        std::fs::canonicalize(path),
        std::env::current_dir().and_then(std::fs::canonicalize),
    ) {
        (Ok(p), Ok(cwd)) => relative_to(&p, &cwd),
        (Ok(p), Err(_)) => p.display().to_string(),
        _ => path.display().to_string(),
    }
}

/// `path` relative to `dir` if it lies under it, else `path` itself (both resolved).
fn relative_to(path: &Path, dir: &Path) -> String {
    path.strip_prefix(dir)
        .map_or_else(|_| path.display().to_string(), |r| r.display().to_string())
}

/// A rayon pool of `threads` workers (all cores if `None`).
pub fn pool(threads: Option<usize>) -> CliResult<rayon::ThreadPool> {
    if let Some(t) = threads
        && !(1..=THREADS_MAX).contains(&t)
    {
        return Err(CliError::input(format!(
            "--threads: must be 1 to {THREADS_MAX} (got {t}); leave it out for one per core"
        )));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::run(e.to_string()))
}

/// The most worker threads `--threads` may ask for.
pub const THREADS_MAX: usize = 256;

/// The exit of a command whose checks ran after its files were written: success if they
/// all passed, else exit code 1 naming what was checked and the file that lists the checks.
pub fn checks_verdict(all_pass: bool, what: &str, file: &str) -> CliResult {
    if all_pass {
        Ok(())
    } else {
        Err(CliError::run(format!(
            "a check of the {what} failed (every file was written; see {file})"
        )))
    }
}

/// A progress bar on standard error. On a terminal it redraws in place; otherwise (a log
/// file, CI) it prints a plain line at most every [`PROGRESS_LOG_EVERY_S`] seconds, so a
/// long command shows it is alive wherever its output goes.
pub fn progress(what: &str) -> ProgressBar {
    use std::io::IsTerminal as _;
    let on_terminal = std::io::stderr().is_terminal();
    let pb = if on_terminal {
        ProgressBar::new(0)
    } else {
        ProgressBar::with_draw_target(
            Some(0),
            indicatif::ProgressDrawTarget::term_like_with_hz(Box::new(LineLog::default()), 1),
        )
    };
    let template = if on_terminal {
        "{msg} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})"
    } else {
        "{msg}: {pos}/{len} done ({elapsed}, eta {eta})"
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

/// How often progress is logged when standard error is not a terminal, s.
pub const PROGRESS_LOG_EVERY_S: f64 = 5.0;

/// A "terminal" that writes the progress line to standard error as a plain line, at most
/// every [`PROGRESS_LOG_EVERY_S`] seconds (the first after that long: a short command
/// prints none), and ignores cursor movement.
#[derive(Debug)]
struct LineLog {
    last: std::sync::Mutex<Option<Instant>>,
}

impl Default for LineLog {
    fn default() -> Self {
        LineLog {
            last: std::sync::Mutex::new(Some(Instant::now())),
        }
    }
}

impl LineLog {
    fn log(&self, s: &str) -> std::io::Result<()> {
        let line = s.trim();
        if line.is_empty() {
            return Ok(());
        }
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        if last.is_none_or(|t| t.elapsed().as_secs_f64() >= PROGRESS_LOG_EVERY_S) {
            *last = Some(Instant::now());
            eprintln!("{line}");
        }
        Ok(())
    }
}

impl indicatif::TermLike for LineLog {
    fn width(&self) -> u16 {
        100
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.log(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.log(s)
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        Ok(())
    }
}

fn add_figure(
    out: &mut Outputs,
    name: &str,
    panels: &[Figure],
    width: u32,
    panel_h: u32,
) -> CliResult {
    let size = (width, panel_h * panels.len() as u32);
    out.add(
        format!("{name}.svg"),
        plot::svg(panels, size).map_err(CliError::run)?,
    );
    out.add(
        format!("{name}.png"),
        plot::png(panels, size).map_err(CliError::run)?,
    );
    Ok(())
}

/// Writes what an interrupted experiment finished: `runs.csv` with the finished cells and
/// `INTERRUPTED.md` saying what is missing; exit code 130, as for a Ctrl-C.
fn keep_finished(
    mut out: Outputs,
    source: &str,
    plan: &protocol::Plan,
    cells: &[protocol::Cell],
) -> CliResult {
    let total = protocol::jobs(plan).len();
    let dir = out.dir().to_path_buf();
    out.add("runs.csv", report::runs_csv(plan, cells));
    out.add(
        "INTERRUPTED.md",
        format!(
            "# Interrupted\n\n`veer experiment` ({source}) was stopped after {} of {total} \
             cells (course, operator, seed index) had finished. `runs.csv` has every trial of \
             those cells, in the order the experiment runs them; there is no report, since its \
             statistics need every cell. Run the command again for the whole experiment: the \
             cells are the same, seed for seed.\n",
            cells.len()
        ),
    );
    let written = out.commit()?;
    Err(CliError::interrupted(format!(
        "interrupted: {} of {total} cells finished; wrote {} files to {}",
        cells.len(),
        written.len(),
        dir.display()
    )))
}

/// The experiment's work from `--config` and `--seeds`: the configuration, where it came
/// from, and its units.
pub fn work(
    config: Option<&Path>,
    seeds: Option<u32>,
) -> CliResult<(ExperimentConfig, String, Work)> {
    let (mut cfg, source, dir) = load_config(config)?;
    if let Some(s) = seeds {
        cfg.seeds = s;
    }
    cfg.validate()
        .map_err(|e| CliError::input(format!("--seeds: {e}")))?;
    let mut scenarios = Vec::new();
    let mut texts = Vec::new();
    for c in &cfg.courses {
        let path = super::common::course_path(&dir, &source, c)?;
        // Unreadable, it is refused by name just below.
        texts.push(
            veer_input::read_text(&path, veer_input::limit::SCENARIO_BYTES).unwrap_or_default(),
        );
        scenarios.push(load_course(&dir, &source, c)?);
    }
    let work = Work::new(&cfg, scenarios, &texts).map_err(CliError::input)?;
    Ok((cfg, source, work))
}

/// Runs `veer experiment`.
pub fn run(args: &Args) -> CliResult {
    let started = Instant::now();
    let shard = super::common::parse_shard(args.shard.as_deref())?;
    let (cfg, source, work) = work(args.config.as_deref(), args.seeds)?;
    let pool = pool(args.threads)?;
    let pb = progress("experiment");
    // Ctrl-C (or SIGTERM) stops the experiment between cells and keeps what finished.
    let stop = super::common::ctrl_c()?;
    let mut out = super::common::outputs("--out", &args.out)?;
    let (done, complete) = pool.install(|| work.run(shard, &pb, &stop));
    pb.finish_and_clear();
    if let Some((i, n)) = shard {
        if !complete {
            return Err(CliError::interrupted(format!(
                "interrupted: shard {i}/{n} did not finish; nothing was written"
            )));
        }
        out.add(
            "shard.json",
            veer_experiment::work::shard_json(
                &work,
                (i, n),
                &done,
                // What `veer merge` needs to build the same work: the flags this shard ran.
                serde_json::json!({ "config": source, "seeds": args.seeds }),
            )
            .map_err(CliError::run)?,
        );
        let written = out.commit()?;
        outln!(
            "shard {i}/{n}: {} of {} units; wrote {} (combine the shards with `veer merge`)",
            done.len(),
            work.len(),
            written
                .first()
                .map_or(String::new(), |p| p.display().to_string())
        );
        return Ok(());
    }
    if !complete {
        let cells = work.main_cells(&done);
        report::check_computed(&work.plan, &cells).map_err(CliError::input)?;
        return keep_finished(out, &source, &work.plan, &cells);
    }
    let exp = veer_experiment::work::assemble(&work, done).map_err(CliError::input)?;
    write(out, &cfg, &source, &exp, started)
}

/// `veer merge` for experiment shards: the outputs of the unsharded run.
pub fn merge(
    files: &[(String, String)],
    config: Option<&Path>,
    seeds: Option<u32>,
    out: Outputs,
) -> CliResult {
    let started = Instant::now();
    let (cfg, source, work) = work(config, seeds)?;
    let done = veer_experiment::work::merge(&work, files).map_err(CliError::input)?;
    let exp = veer_experiment::work::assemble(&work, done).map_err(CliError::input)?;
    write(out, &cfg, &source, &exp, started)
}

/// Writes the experiment's files to `out` and prints its summary; the same bytes
/// whether the units ran here or came from shards.
fn write(
    mut out: Outputs,
    cfg: &ExperimentConfig,
    source: &str,
    exp: &Experiment,
    started: Instant,
) -> CliResult {
    let (plan, cells, r) = (&exp.plan, &exp.cells, &exp.results);

    // Fig. 7: the assisted worst case on the first course, first operator's seed 0.
    // Fig. 8: the first manual trial on the first course that collided, from the least
    // skilled operator that has one.
    let c0 = &plan.courses[0];
    let seed7 = trial_seed(plan.master_seed, &c0.name, &plan.drivers[0].name, 0, 0);
    let fig7 = protocol::record(c0, None, true, seed7).map_err(|f| CliError::run(f.to_string()))?;
    let crash = cells
        .iter()
        .filter(|c| c.course == 0)
        .rev()
        .find_map(|c| {
            c.manual
                .trials
                .iter()
                .find(|d| d.collided)
                .map(|d| (c.driver, d.seed))
        })
        .unwrap_or((plan.drivers.len() - 1, seed7));
    let fig8 = protocol::record(c0, Some(&plan.drivers[crash.0]), false, crash.1)
        .map_err(|f| CliError::run(f.to_string()))?;

    let notes = Notes {
        table1: report::table1_notes(),
        preset: report::preset_notes(&cfg.preset),
        // No run time or thread count here: the report is the same bytes for the same
        // inputs, on any machine, sharded or not.
        run: format!(
            "Configuration: {source}. Produced by `veer experiment`; results do not depend on \
             the number of worker threads or on sharding (`--shard`, `veer merge`)."
        ),
    };
    let mut md = report::markdown(r, &notes);
    let targets: Vec<&veer_experiment::target::TargetReport> = r
        .target
        .iter()
        .chain(r.beside.iter().filter_map(|b| b.target.as_ref()))
        .collect();
    if !targets.is_empty() {
        md.push_str(&veer_experiment::target::markdown(&targets));
    }
    md.push_str(&veer_experiment::report::tuned_on_markdown(r));
    if let Some(f) = &r.frontier {
        md.push_str(&veer_experiment::frontier::markdown(f));
    }
    md.push_str("## What differs from the paper, and why\n\n");
    md.push_str(&report::differences(r));
    md.push_str(&format!(
        "\nFig. 7 shows course `{}`, on/off operator, seed {seed7}; Fig. 8 shows `{}` driving \
         manually, seed {}.\n",
        c0.name, plan.drivers[crash.0].name, crash.1
    ));

    let out_dir = out.dir().to_path_buf();
    let json = serde_json::to_string_pretty(r).map_err(|e| CliError::run(e.to_string()))?;
    out.add("results.json", format!("{json}\n"));
    out.add("runs.csv", report::runs_csv(plan, cells));
    if !r.suite.is_empty() {
        out.add("suite.csv", veer_experiment::suite::csv(&r.suite));
    }
    for b in &r.beside {
        out.add(
            format!("suite-{}.csv", b.preset),
            veer_experiment::suite::csv(&b.suite),
        );
    }
    out.add("report.md", md);
    if let Some(f) = &r.frontier {
        out.add("frontier.csv", veer_experiment::frontier::csv(f));
        add_figure(
            &mut out,
            "frontier",
            &veer_experiment::frontier::figure(f),
            1000,
            620,
        )?;
    }
    if !targets.is_empty() {
        out.add("target.csv", veer_experiment::target::csv(&targets));
    }
    out.add(
        "config.toml",
        toml::to_string(&cfg).map_err(|e| CliError::run(e.to_string()))?,
    );
    let used = veer_presets::by_name(&cfg.preset).expect("validated");
    let table1 = veer_assist::preset::PAPER_TABLE1;
    // Fig. 5 plots shaping laws; a preset of the lookahead law has none.
    let mut fig5_presets: Vec<(&str, &[veer_assist::SensorConfig])> = Vec::new();
    if used.settings.law == veer_assist::Law::Shaped {
        fig5_presets.push((used.name, &used.sensors));
    }
    if cfg.preset != table1.name {
        fig5_presets.push((table1.name, &table1.sensors));
    }
    add_figure(&mut out, "fig5", &plots::fig5(&fig5_presets), 900, 380)?;
    add_figure(&mut out, "fig6", &plots::fig6(r, plan, cells), 900, 480)?;
    add_figure(
        &mut out,
        "fig7",
        &plots::time_panels("Fig. 7 assisted, on/off operator:", &fig7),
        900,
        300,
    )?;
    add_figure(
        &mut out,
        "fig8",
        &plots::time_panels(
            &format!("Fig. 8 manual, {}:", plan.drivers[crash.0].name),
            &fig8,
        ),
        900,
        300,
    )?;
    for (k, c) in plan.courses.iter().enumerate() {
        add_figure(
            &mut out,
            &format!("map-{}", c.name),
            &plots::map(plan, cells, k),
            1000,
            420,
        )?;
    }
    let written = out.commit()?;
    let elapsed = started.elapsed().as_secs_f64();

    for line in summary_verdict(r) {
        outln!("{line}");
    }
    outln!(
        "{} operators x {} courses x {} seeds, preset {} ({elapsed:.1} s)",
        plan.drivers.len(),
        plan.courses.len(),
        plan.seeds,
        cfg.preset
    );
    outln!(
        "operator     manual coll/series  trials  t_manual  | assisted coll  reached  t_assisted"
    );
    for o in &r.operators {
        outln!(
            "{:<12} {:>18.2} {:>7.2} {:>9} | {:>13} {:>7.0}% {:>11}",
            o.name,
            o.manual.collisions,
            o.manual.trials,
            o.manual
                .time_to_goal_s
                .map_or("-".into(), |t| format!("{t:.2}")),
            o.assisted.collisions_total,
            100.0 * o.assisted.reached_goal,
            o.assisted
                .time_to_goal_s
                .map_or("-".into(), |t| format!("{t:.2}")),
        );
    }
    outln!(
        "mean time: manual {:.2} s, on/off assisted {:.2} s; the paper's ratio, on/off over \
         manual, {} (paper 9.42 s, 10.12 s, 1.074)",
        r.mean_time_manual_s,
        r.mean_time_assisted_s,
        r.time_ratio.map_or("-".into(), |x| format!("{x:.3}"))
    );
    let show = |checks: &[veer_experiment::report::Check]| {
        for c in checks {
            outln!("{}", c.line());
        }
    };
    show(&r.checks);
    show(&r.suite_checks);
    for b in &r.beside {
        outln!(
            "beside, {} ({}): on/off {}, {}/{} at the goal, time over manual (the paper's \
             ratio) {}; human-like operators {} with the assist, {} manually",
            b.preset,
            b.resolves_to,
            count(b.on_off_collisions, "collision"),
            b.on_off_reached,
            b.runs,
            b.time_ratio.map_or("-".into(), |x| format!("{x:.3}")),
            count(b.assisted_collisions, "collision"),
            b.manual_collisions
        );
        show(&b.checks);
    }
    for t in &targets {
        outln!(
            "target, {}: {} with the assist, {} manually; time with the assist over manual \
             (human + assist, not in the paper) {}",
            t.preset,
            count(t.assisted_collisions, "collision"),
            t.manual_collisions,
            t.time_ratio.map_or("-".into(), |x| format!("{x:.3}"))
        );
        show(&t.checks);
    }
    outln!("wrote {} files to {}", written.len(), out_dir.display());
    // With a target, its checks of the main preset decide the exit; the rest is reported.
    if let Some(t) = &r.target {
        return checks_verdict(!t.checks.iter().any(|c| c.failed()), "target", "report.md");
    }
    let all_pass = !r
        .checks
        .iter()
        .chain(&r.suite_checks)
        .chain(r.beside.iter().flat_map(|b| &b.checks))
        .any(|c| c.failed());
    checks_verdict(all_pass, "experiment", "report.md")
}

/// The console summary's opening: one line per claim of the paper, then the human +
/// assist ratio (not in the paper), as `report.md` opens.
pub fn summary_verdict(r: &report::Results) -> Vec<String> {
    let mut v: Vec<String> = r.verdict.iter().map(|c| c.line()).collect();
    v.extend(r.beyond_the_paper.clone());
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_configuration_is_shown_relative_to_the_working_directory() {
        let root = Path::new("/w/veer");
        assert_eq!(
            relative_to(Path::new("/w/veer/experiments/paper.toml"), root),
            "experiments/paper.toml"
        );
        assert_eq!(
            relative_to(Path::new("/elsewhere/paper.toml"), root),
            "/elsewhere/paper.toml"
        );
        // The fallback beside the sources, seen from the working directory (the crate's
        // folder under `cargo test`): resolved, with no `..` left in it.
        let beside = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
        let shown = shown_path(&beside);
        assert!(!shown.contains(".."), "{shown}");
        assert!(shown.ends_with("experiments/paper.toml"), "{shown}");
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        assert_eq!(shown_path(&here), "Cargo.toml");
        // A path that does not resolve is shown as given.
        assert_eq!(
            shown_path(Path::new("no/such/file.toml")),
            "no/such/file.toml"
        );
    }
}
