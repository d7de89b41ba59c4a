//! `veer faults`: the fault-injection campaign over the experiment's courses, with the on/off
//! operator and the human-like operators, each fault against the same seeds without it:
//! `faults.json`, `faults.md` and a plot. Exit code 1 (after writing every file) if a check
//! fails.

use super::common::load_course;
use super::experiment::{checks_verdict, load_config, pool, progress};
use crate::error::{CliError, CliResult};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use veer_experiment::faults::{self, Campaign, FaultSummary};
use veer_experiment::protocol::{Driver, with_preset};
use veer_report::output::Outputs;
use veer_report::plot::{self, Figure, Series, Style};

/// Arguments of `veer faults`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Experiment configuration whose courses, operators and master seed to use (default
    /// as for `veer experiment`, but with the skilled-to-unskilled `operator-1` ..
    /// `operator-6` in place of the paper's Table 2 set: a fault is tried on the spread).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/faults")]
    pub out: PathBuf,
    /// Seeds per course and operator (default: the configuration's `seeds`).
    #[arg(long, allow_hyphen_values = true)]
    pub seeds: Option<u32>,
    /// The assist to test (default: the configuration's preset).
    #[arg(long)]
    pub assist_preset: Option<String>,
    /// Only these faults, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Print `faults.json` on standard output instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
    /// Run only shard I of N of the campaign's jobs; writes `shard.json` to `--out` for
    /// `veer merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// What a campaign runs.
struct Setup {
    source: String,
    preset: String,
    seeds: u32,
    courses: Vec<veer_experiment::protocol::Course>,
    drivers: Vec<Driver>,
    list: Vec<faults::Fault>,
    master_seed: u64,
    on_off_force_n: f64,
    fingerprint: String,
}

impl Setup {
    fn campaign(&self) -> Campaign<'_> {
        Campaign {
            courses: &self.courses,
            drivers: &self.drivers,
            seeds: self.seeds,
            master_seed: self.master_seed,
            on_off_force_n: self.on_off_force_n,
            faults: &self.list,
        }
    }
}

/// The campaign of `--config`, `--seeds`, `--assist-preset` and `--only`.
fn setup(
    config: Option<&std::path::Path>,
    seeds: Option<u32>,
    assist_preset: Option<&str>,
    only: &[String],
) -> CliResult<Setup> {
    let (mut cfg, source, dir) = load_config(config)?;
    if config.is_none() {
        // The default configuration is the paper's experiment, whose operators are the
        // Table 2 set; the campaign tries each fault on the skilled-to-unskilled spread.
        cfg.operators = veer_sim::operator::human::NAMES
            .iter()
            .map(|s| s.to_string())
            .collect();
    }
    let seeds = seeds.unwrap_or(cfg.seeds);
    if seeds == 0 || seeds > 10_000 {
        return Err(CliError::input("--seeds: must be 1 to 10000"));
    }
    let preset = assist_preset.map_or(cfg.preset.clone(), str::to_string);
    let list = if only.is_empty() {
        faults::ALL.to_vec()
    } else {
        only.iter()
            .map(|n| {
                faults::Fault::by_name(n).ok_or_else(|| {
                    let known: Vec<&str> = faults::ALL.iter().map(|f| f.name()).collect();
                    CliError::input(format!(
                        "--only: unknown fault `{n}`; known: {}",
                        known.join(", ")
                    ))
                })
            })
            .collect::<CliResult<Vec<_>>>()?
    };
    let mut texts = vec![
        toml::to_string(&cfg).map_err(|e| CliError::run(e.to_string()))?,
        format!(
            "{seeds} {preset} {:?}",
            list.iter().map(|f| f.name()).collect::<Vec<_>>()
        ),
    ];
    let mut scenarios = Vec::new();
    for c in &cfg.courses {
        let path = super::common::course_path(&dir, &source, c)?;
        // Unreadable, it is refused by name just below.
        texts.push(
            veer_input::read_text(&path, veer_input::limit::SCENARIO_BYTES).unwrap_or_default(),
        );
        scenarios.push(load_course(&dir, &source, c)?);
    }
    // The robot the configuration names (`robot_layout`), as the experiment runs it.
    let scenarios = veer_experiment::protocol::with_layout(scenarios, cfg.robot_layout);
    let courses = with_preset(scenarios, &preset, 1.0, 1.0)
        .map_err(|e| CliError::input(format!("--assist-preset: {e}")))?;
    let drivers: Vec<Driver> = cfg
        .operators
        .iter()
        .map(|n| {
            Driver::named(n)
                .ok_or_else(|| CliError::input(format!("{source}: unknown operator `{n}`")))
        })
        .collect::<CliResult<_>>()?;
    Ok(Setup {
        source,
        preset,
        seeds,
        courses,
        drivers,
        list,
        master_seed: cfg.master_seed,
        on_off_force_n: cfg.on_off_force_n,
        fingerprint: veer_experiment::shard::fingerprint(texts.iter().map(String::as_str)),
    })
}

/// `veer merge` for fault-campaign shards.
pub fn merge(
    files: &[(String, String)],
    config: Option<&std::path::Path>,
    seeds: Option<u32>,
    assist_preset: Option<&str>,
    only: &[String],
    out: Outputs,
) -> CliResult {
    let started = Instant::now();
    let st = setup(config, seeds, assist_preset, only)?;
    let campaign = st.campaign();
    let results = campaign
        .read_shards(&st.fingerprint, files)
        .map_err(CliError::input)?;
    let summaries = campaign.summarise(&results).map_err(CliError::run)?;
    finish(&st, &summaries, out, false, started)
}

/// Runs `veer faults`.
pub fn run(args: &Args) -> CliResult {
    let started = Instant::now();
    let shard = super::common::parse_shard(args.shard.as_deref())?;
    let st = setup(
        args.config.as_deref(),
        args.seeds,
        args.assist_preset.as_deref(),
        &args.only,
    )?;
    let campaign = st.campaign();
    let (courses, drivers, list) = (&st.courses, &st.drivers, &st.list);
    let pool = pool(args.threads)?;
    let mut out = super::common::outputs("--out", &args.out)?;
    if let Some((i, n)) = shard {
        use rayon::prelude::*;
        let jobs = campaign.jobs();
        let total = jobs.len();
        let mine: Vec<(usize, (usize, usize, usize, u32))> = jobs
            .into_iter()
            .enumerate()
            .filter(|(k, _)| veer_experiment::shard::mine(*k, shard))
            .collect();
        let done: Vec<(usize, (faults::FaultRun, faults::FaultRun))> = pool.install(|| {
            mine.par_iter()
                .map(|&(k, j)| (k, campaign.pair(j)))
                .collect()
        });
        let count = done.len();
        // What `veer merge` needs to build the same campaign: the flags this shard ran. The
        // configuration as given (none: the default, whose operators the campaign replaces
        // with the skilled-to-unskilled set, as it does only when none is named).
        let inputs = serde_json::json!({
            "config": args.config.as_ref().map(|_| &st.source), "seeds": args.seeds,
            "assist_preset": args.assist_preset, "only": args.only,
        });
        let text = veer_experiment::shard::write_with_inputs(
            "faults",
            &st.fingerprint,
            (i, n),
            total,
            done,
            inputs,
        )
        .map_err(CliError::run)?;
        out.add("shard.json", text);
        out.commit()?;
        outln!(
            "shard {i}/{n}: {count} of {total} jobs; wrote {} (combine the shards with `veer merge`)",
            args.out.join("shard.json").display()
        );
        return Ok(());
    }
    let pb = progress("faults");
    pb.set_length((list.len() * courses.len() * (drivers.len() + 1)) as u64 * st.seeds as u64);
    let tick = || pb.inc(1);
    let summaries = pool
        .install(|| campaign.run(&tick))
        .map_err(CliError::run)?;
    pb.finish_and_clear();
    finish(&st, &summaries, out, args.json, started)
}

/// Checks the summaries, writes the campaign's files and prints its table; the same bytes
/// whether the jobs ran here or came from shards.
fn finish(
    st: &Setup,
    summaries: &[FaultSummary],
    mut out: Outputs,
    json_out: bool,
    started: Instant,
) -> CliResult {
    let (courses, drivers, preset, source) = (&st.courses, &st.drivers, &st.preset, &st.source);
    let checks = faults::checks(summaries);
    let elapsed = started.elapsed().as_secs_f64();

    // Each course's robot's sensors, by name (courses may differ; `robot_layout` in the
    // configuration makes them all one robot).
    fn names(c: &veer_experiment::protocol::Course) -> Vec<&str> {
        let robot = &c.scenario.setup.robot;
        robot.sensors.iter().map(|x| x.name.as_str()).collect()
    }
    let sensors: serde_json::Map<String, serde_json::Value> = courses
        .iter()
        .map(|c| (c.name.clone(), serde_json::json!(names(c))))
        .collect();
    // The robots, each with the courses it runs on, in the courses' order.
    let mut robots: Vec<(Vec<&str>, Vec<&str>)> = Vec::new();
    for c in courses {
        let n = names(c);
        match robots.iter_mut().find(|(r, _)| *r == n) {
            Some((_, on)) => on.push(&c.name),
            None => robots.push((n, vec![&c.name])),
        }
    }
    let json = serde_json::json!({
        "faults": summaries,
        "checks": checks,
        "preset": preset,
        "seeds": st.seeds,
        "courses": courses.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        "operators": std::iter::once(faults::ON_OFF.to_string())
            .chain(drivers.iter().map(|d| d.name.clone()))
            .collect::<Vec<_>>(),
        "sensors": sensors,
        "rest_speed_mps": faults::REST_SPEED_MPS,
        "onset_s": faults::ONSET_S,
    });
    let json = serde_json::to_string_pretty(&json).map_err(|e| CliError::run(e.to_string()))?;
    let mut md = markdown(
        summaries,
        preset,
        st.seeds,
        &courses.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(),
        &robots,
    );
    md.push_str("\n## Checks\n\n");
    for c in &checks {
        let _ = writeln!(md, "- {c}");
    }
    let _ = writeln!(
        md,
        "\nConfiguration: {source}. Produced by `veer faults --seeds {}` (the same bytes for \
         the same inputs, on any machine and thread count).",
        st.seeds
    );
    let out_dir = out.dir().to_path_buf();
    out.add("faults.json", format!("{json}\n"));
    out.add("faults.md", md);
    let fig = figure(summaries);
    let size = (900, FAULTS_PANEL_PX * fig.len() as u32);
    out.add("faults.svg", plot::svg(&fig, size).map_err(CliError::run)?);
    out.add("faults.png", plot::png(&fig, size).map_err(CliError::run)?);
    let written = out.commit()?;

    if json_out {
        outln!("{json}");
    } else {
        outln!(
            "fault             runs  collisions  baseline  only with / without  sign test p  at goal  stopped  max stop time"
        );
        for f in summaries {
            let [name, runs, with, without, only, p, goal, stopped, stop] = cells(f);
            outln!(
                "{name:<16} {runs:>5} {with:>11} {without:>9} {only:>20} {p:>12} {goal:>8} {stopped:>8} {stop:>14}"
            );
        }
        for c in &checks {
            outln!("{c}");
        }
        outln!(
            "wrote {} files to {} ({elapsed:.1} s)",
            written.len(),
            out_dir.display()
        );
    }
    checks_verdict(checks.iter().all(|c| c.pass), "fault campaign", "faults.md")
}

/// One fault's row, as the console table and `faults.md` both show it: name, runs,
/// collisions with and without the fault, those only with it and only without it, the
/// sign test over those, at the goal, stopped, longest stop time.
fn cells(f: &FaultSummary) -> [String; 9] {
    [
        f.name.clone(),
        f.runs.to_string(),
        f.collisions.to_string(),
        f.baseline_collisions.to_string(),
        format!("{} / {}", f.caused_collisions, f.prevented_collisions),
        if f.sign_test_p < 0.001 {
            "< 0.001".to_string()
        } else {
            format!("{:.3}", f.sign_test_p)
        },
        f.reached_goal.to_string(),
        f.stopped.to_string(),
        f.max_stop_time_s
            .map_or("-".into(), |t| format!("{t:.3} s")),
    ]
}

fn markdown(
    summaries: &[FaultSummary],
    preset: &str,
    seeds: u32,
    courses: &[&str],
    robots: &[(Vec<&str>, Vec<&str>)],
) -> String {
    let robot = |r: &[&str]| format!("{} sensors ({})", r.len(), r.join(", "));
    let robots = match robots {
        [(r, _)] => format!("a robot with {}", robot(r)),
        _ => {
            let each: Vec<String> = robots
                .iter()
                .map(|(r, on)| {
                    let on: Vec<String> = on.iter().map(|c| format!("`{c}`")).collect();
                    format!("{} on {}", robot(r), on.join(", "))
                })
                .collect();
            format!("robots with {}", each.join("; "))
        }
    };
    let mut md = String::new();
    let _ = writeln!(md, "# Fault campaign\n");
    let _ = writeln!(
        md,
        "Assist `{preset}`, courses {}, {robots}, the on/off operator and \
         the human-like operators, {seeds} seeds each; every run with the fault is paired with the same seed without it. \
         Stopped: ended at rest (below {} m/s) before the goal without a collision; the stop \
         time runs from the fault's onset ({} s for the timed faults, 0 for the others). \
         Only with / only without: the pairs that collided on one side only; the sign test \
         (exact, two-sided) says how likely so uneven a split is if the fault changed \
         nothing. The check is the count itself, collisions with the fault at most those \
         without it; a small p says that the difference, whichever way the two columns \
         before show it, is more than chance.\n",
        courses
            .iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(", "),
        faults::REST_SPEED_MPS,
        faults::ONSET_S,
    );
    md.push_str(
        "| fault | runs | collisions | without the fault | only with / only without | sign test p | at the goal | stopped | longest stop time |\n",
    );
    md.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for f in summaries {
        let [name, rest @ ..] = cells(f);
        let _ = writeln!(md, "| `{name}` | {} |", rest.join(" | "));
    }
    md.push_str("\n## Collisions per operator (with / without the fault, all courses)\n\n");
    let mut ops: Vec<&str> = Vec::new();
    for f in summaries {
        for c in &f.cells {
            if !ops.contains(&c.0.as_str()) {
                ops.push(&c.0);
            }
        }
    }
    let _ = writeln!(md, "| fault | {} |", ops.join(" | "));
    let _ = writeln!(md, "|---|{}", "---:|".repeat(ops.len()));
    for f in summaries {
        let cells: Vec<String> = ops
            .iter()
            .map(|o| {
                let (a, b) = f
                    .cells
                    .iter()
                    .filter(|c| c.0 == *o)
                    .fold((0, 0), |(a, b), c| (a + c.3, b + c.4));
                format!("{a} / {b}")
            })
            .collect();
        let _ = writeln!(md, "| `{}` | {} |", f.name, cells.join(" | "));
    }
    let caused: Vec<&FaultSummary> = summaries
        .iter()
        .filter(|f| !f.caused_runs.is_empty())
        .collect();
    if !caused.is_empty() {
        md.push_str(
            "\n## Collisions the fault caused\n\nRuns that collided with the fault and not \
             without it. `veer run COURSE --operator OPERATOR --seed SEED` reruns one without \
             the fault; the fault's setting is in docs/faults.md.\n\n",
        );
        md.push_str("| fault | operator | course | seed |\n|---|---|---|---:|\n");
        for f in caused {
            for r in &f.caused_runs {
                let _ = writeln!(
                    md,
                    "| `{}` | {} | `{}` | {} |",
                    f.name, r.operator, r.course, r.seed
                );
            }
        }
    }
    md
}

/// Height of one panel of `faults.png`, px.
const FAULTS_PANEL_PX: u32 = 380;

/// `faults.png`: every fault of the campaign. (a) The collisions with and without each
/// fault on the campaign's robot; (b) link loss's, which runs on a frictionless robot whose
/// baseline collides often, on a scale of its own (on the first, its bars would flatten
/// the others); (c) the share of faulted runs at the goal and stopped short of it, every
/// fault. A panel with no fault to show is left out.
fn figure(summaries: &[FaultSummary]) -> Vec<Figure> {
    let link = faults::Fault::LinkLoss.name();
    let short = |f: &FaultSummary| f.name.trim_start_matches("sensor-").to_string();
    let bars = |shown: &[&FaultSummary], f: &dyn Fn(&FaultSummary) -> f64, colour, offset| {
        Series::new(
            "",
            shown
                .iter()
                .enumerate()
                .map(|(i, s)| ((i + 1) as f64, f(s)))
                .collect(),
            Style::Bar {
                colour,
                offset,
                width: 0.35,
            },
        )
    };
    let x_label = "fault (sensor faults without the `sensor-` prefix)".to_string();
    let collisions = |shown: &[&FaultSummary], title: &str| {
        let max_c = shown
            .iter()
            .map(|s| s.collisions.max(s.baseline_collisions))
            .max()
            .unwrap_or(0);
        // With no bar to draw, the title says so, lest an empty panel look like a lost plot.
        let title = if max_c == 0 {
            format!("{title}: none")
        } else {
            title.to_string()
        };
        let mut f = Figure::new(title, x_label.clone(), "collisions (same seeds)");
        f.x_names = shown.iter().map(|s| short(s)).collect();
        f.series.push(Series {
            label: "with the fault".into(),
            ..bars(shown, &|s| s.collisions as f64, 0, -0.2)
        });
        f.series.push(Series {
            label: "without".into(),
            ..bars(shown, &|s| s.baseline_collisions as f64, 1, 0.2)
        });
        f.x_range = Some((0.4, shown.len() as f64 + 0.6));
        // Head room above the tallest bar for the legend.
        f.y_range = Some((0.0, (max_c as f64 * 1.6).max(4.0)));
        f
    };
    let mut panels = Vec::new();
    let robot: Vec<&FaultSummary> = summaries.iter().filter(|s| s.name != link).collect();
    if !robot.is_empty() {
        panels.push(collisions(
            &robot,
            "Collisions with and without each fault (the campaign's robot)",
        ));
    }
    let frictionless: Vec<&FaultSummary> = summaries.iter().filter(|s| s.name == link).collect();
    if let Some(l) = frictionless.first() {
        let mut f = collisions(
            &frictionless,
            &format!(
                "Link loss, on a frictionless robot: {} collisions with, {} without",
                l.collisions, l.baseline_collisions
            ),
        );
        // Its bars as wide as the first panel's, in the middle.
        let half = (robot.len().max(1) as f64 + 0.2) / 2.0;
        f.x_range = Some((1.0 - half, 1.0 + half));
        panels.push(f);
    }
    let all: Vec<&FaultSummary> = summaries.iter().collect();
    let mut stops = Figure::new(
        "Share of runs with the fault at the goal and stopped short of it",
        x_label,
        "share of runs",
    )
    .share_axis();
    let share = |n: usize, s: &FaultSummary| n as f64 / s.runs.max(1) as f64;
    stops.series.push(Series {
        label: "at the goal".into(),
        ..bars(&all, &|s| share(s.reached_goal, s), 3, -0.2)
    });
    stops.series.push(Series {
        label: "stopped".into(),
        ..bars(&all, &|s| share(s.stopped, s), 2, 0.2)
    });
    stops.x_range = Some((0.4, all.len() as f64 + 0.6));
    stops.x_names = all.iter().map(|s| short(s)).collect();
    panels.push(stops);
    panels
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(name: &str, collisions: usize, baseline: usize, stopped: usize) -> FaultSummary {
        FaultSummary {
            name: name.into(),
            runs: 100,
            collisions,
            baseline_collisions: baseline,
            collisions_before_onset: 0,
            caused_collisions: 0,
            prevented_collisions: 0,
            sign_test_p: 1.0,
            reached_goal: 100 - stopped - collisions,
            stopped,
            max_stop_time_s: None,
            cells: Vec::new(),
            caused_runs: Vec::new(),
        }
    }

    #[test]
    fn the_faults_plot_names_every_fault_and_its_shares_end_at_one() {
        let summaries: Vec<FaultSummary> = faults::ALL
            .iter()
            .map(|f| match f {
                faults::Fault::LinkLoss => summary(f.name(), 0, 46, 100),
                _ => summary(f.name(), 2, 1, 0),
            })
            .collect();
        let fig = figure(&summaries);
        assert_eq!(fig.len(), 3);
        let size = (900, FAULTS_PANEL_PX * fig.len() as u32);
        let svg = plot::svg(&fig, size).unwrap();
        let named = |f: &Figure, name: &str| f.x_names.iter().any(|n| n == name);
        // The texts of the SVG (plotters writes each on a line of its own).
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| Some(t.split_once('>')?.1.split_once("</text>")?.0.trim()))
            .collect();
        for f in faults::ALL {
            let short = f.name().trim_start_matches("sensor-");
            assert!(texts.contains(&short), "{short} not drawn: {texts:?}");
            // In a collisions panel, and in the shares.
            assert!(named(&fig[0], short) || named(&fig[1], short), "{short}");
            assert!(named(&fig[2], short), "{short}");
        }
        // Link loss on its own scale: its 46 do not set the others' axis.
        assert!(named(&fig[1], "link-loss") && !named(&fig[0], "link-loss"));
        assert!(fig[0].y_range.unwrap().1 < 10.0);
        // The shares' axis ends at 1, and link loss's stopped share is drawn at 1.
        let (_, (_, top)) = fig[2].data_range();
        assert!((1.0..=plot::SHARE_TOP).contains(&top), "{top}");
        let ((_, drawn), _) = plot::drawn_y_range(&fig[2], (900, FAULTS_PANEL_PX));
        assert!(drawn <= plot::SHARE_TOP, "{drawn}");
        let stopped = &fig[2].series.iter().find(|s| s.label == "stopped").unwrap();
        assert!(stopped.points.contains(&(7.0, 1.0)), "{:?}", stopped.points);
    }

    #[test]
    fn a_campaign_without_link_loss_has_two_panels() {
        let fig = figure(&[summary("sensor-dead", 1, 1, 0)]);
        assert_eq!(fig.len(), 2);
        assert_eq!(fig[1].x_names, vec!["dead".to_string()]);
    }
}
