//! `veer run`: simulate a scenario once and write `trajectory.csv`, `summary.json`, a map
//! of the run and its time series (`map.svg`/`.png`, `timeseries.svg`/`.png`), and with
//! `--mcap FILE` an MCAP log of the run for Foxglove (docs/mcap.md).

use super::common::{AssistArgs, load_scenario};
use crate::error::{CliError, CliResult};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use veer_report::mcap::{RunInfo, RunLog};
use veer_sim::episode::{self, Trajectory};
use veer_sim::scenario::{OperatorKind, OperatorSpec};
use veer_sim::sim::Simulator;

/// The most trajectory rows the plots of a run draw.
const PLOT_ROWS: usize = 20_000;

/// Arguments of `veer run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file, or the name of a shipped scenario (`course-fig4`).
    pub scenario: String,
    #[command(flatten)]
    pub assist: AssistArgs,
    /// Seed for sensor noise and the operator (default: the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// Drive with a replay of this CSV (`t_s` and `v_s_v,v_f_v` or `steer_rad,force_n`)
    /// instead of the scenario's operator; relative to the working directory.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Drive with this operator instead of the scenario's: `on-off` (the paper's worst
    /// case) or a human-like one (`operator-1` .. `operator-6`, `person-1` .. `person-6`;
    /// needs the scenario's `course.path`).
    #[arg(long, value_name = "NAME", conflicts_with = "replay")]
    pub operator: Option<String>,
    /// Output folder (default `out/run/NAME`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// Also write the run as an MCAP log that Foxglove opens (docs/mcap.md), to FILE
    /// (relative to the working directory; its folder must exist). It is written with the
    /// other outputs: all of them or none.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
}

/// `summary.json`: the run's summary after the names of what ran.
#[derive(serde::Serialize)]
struct Named<'a> {
    /// The scenario's name.
    scenario: &'a str,
    /// Who drove (`on-off`, `operator-3`, `replay of FILE`, `constant command`).
    operator: &'a str,
    /// The assist preset (`null`: the assist was off).
    assist_preset: Option<&'a str>,
    #[serde(flatten)]
    summary: &'a veer_sim::episode::Summary,
}

/// Checks `--mcap FILE` before anything runs: FILE names a file in a folder that exists.
fn check_mcap(file: &Path) -> CliResult {
    let folder = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if file.file_name().is_none() {
        return Err(CliError::input(format!(
            "--mcap: `{}` names no file",
            file.display()
        )));
    }
    if !folder.is_dir() {
        return Err(CliError::input(format!(
            "--mcap: cannot write `{}`: the folder `{}` does not exist",
            file.display(),
            folder.display()
        )));
    }
    if file.is_dir() {
        return Err(CliError::input(format!(
            "--mcap: `{}` is a folder, not a file",
            file.display()
        )));
    }
    Ok(())
}

/// Runs `veer run`.
pub fn run(args: &Args) -> CliResult {
    if let Some(file) = &args.mcap {
        check_mcap(file)?;
    }
    let mut scenario = load_scenario(&args.scenario)?;
    args.assist.apply(&mut scenario)?;
    let seed = args.seed.unwrap_or(scenario.seed);
    if let Some(file) = &args.replay {
        scenario.operator = OperatorSpec {
            kind: OperatorKind::Replay,
            file: Some(file.display().to_string()),
            base_dir: None,
            ..OperatorSpec::default()
        };
    }
    if let Some(name) = &args.operator {
        scenario.operator = match name.as_str() {
            "on-off" => OperatorSpec::default(),
            n if veer_sim::operator::human::named(n).is_some() => OperatorSpec {
                kind: OperatorKind::Human,
                name: Some(n.to_string()),
                ..OperatorSpec::default()
            },
            n => {
                return Err(CliError::input(format!(
                    "--operator: unknown operator `{n}`; known: on-off, {}",
                    veer_sim::operator::human::known_names()
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        };
    }
    let driver = match scenario.operator.kind {
        OperatorKind::OnOff => "on-off".to_string(),
        OperatorKind::Constant => "constant command".to_string(),
        OperatorKind::Human => scenario
            .operator
            .name
            .clone()
            .unwrap_or_else(|| "operator-1".into()),
        OperatorKind::Replay => format!(
            "replay of {}",
            scenario.operator.file.as_deref().unwrap_or("?")
        ),
    };
    let flag = if args.replay.is_some() {
        "--replay"
    } else if args.operator.is_some() {
        "--operator"
    } else {
        "operator"
    };
    let mut operator = scenario.operator.build(&scenario.path_m).map_err(|e| {
        // With --replay the file is the flag's, not a key of the scenario.
        let e = if args.replay.is_some() {
            e.replace("field `operator.file`: ", "")
        } else {
            e
        };
        CliError::input(format!("{}: {flag}: {e}", scenario.name))
    })?;
    let mut sim = Simulator::new(scenario.setup.clone());
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/run").join(&scenario.name));
    let mut out = super::common::outputs("--out", &dir)?;
    // The trajectory streams to its file as it is made; the plots take every k-th row (at
    // most PLOT_ROWS of them) and the last.
    let columns = episode::columns(&episode::sensor_names(&sim));
    let mut csv = out.stream("trajectory.csv")?;
    let mut line = columns.join(",");
    line.push('\n');
    let mut written = csv.write_all(line.as_bytes());
    // The MCAP log streams beside the set, into a hidden file in FILE's folder.
    let mut mcap = match &args.mcap {
        Some(file) => {
            let stream = out
                .stream_beside(file)
                .map_err(|e| CliError::input(format!("--mcap: cannot write there: {e}")))?;
            let log = RunLog::new(stream, &RunInfo::of(&scenario), &columns)
                .map_err(|e| CliError::run(format!("--mcap: {}: {e}", file.display())))?;
            Some((file, log))
        }
        None => None,
    };
    let mut logged: std::io::Result<()> = Ok(());
    let timing = scenario.setup.timing;
    let rows = (timing.duration_s / timing.control_dt_s).ceil() + 2.0;
    let every = ((rows / PLOT_ROWS as f64).ceil() as usize).max(1);
    let mut traj = Trajectory {
        columns,
        values: Vec::new(),
    };
    let (mut n, mut last) = (0usize, Vec::new());
    let summary = episode::run_explained(
        &mut sim,
        operator.as_mut(),
        seed,
        &mut |row: &[f64], explained| {
            line.clear();
            episode::push_csv_row(&mut line, row);
            if written.is_ok() {
                written = csv.write_all(line.as_bytes());
            }
            if let Some((_, log)) = mcap.as_mut()
                && logged.is_ok()
            {
                logged = log.row(row, explained);
            }
            if n.is_multiple_of(every) {
                traj.values.extend_from_slice(row);
                last.clear();
            } else {
                last.clear();
                last.extend_from_slice(row);
            }
            n += 1;
        },
    )
    .map_err(|f| CliError::run(format!("{}: {f}", scenario.name)))?;
    traj.values.extend_from_slice(&last);
    written.and_then(|()| csv.finish())?;
    if let Some((file, log)) = mcap {
        logged
            .and_then(|()| log.finish())
            .and_then(|stream| stream.finish())
            .map_err(|e| CliError::run(format!("--mcap: {}: {e}", file.display())))?;
    }
    // What ran, named: the scenario, the operator and the assist preset (none when off).
    let preset = summary.assist.then_some(scenario.assist_preset.as_str());
    let named = Named {
        scenario: &scenario.name,
        operator: &driver,
        assist_preset: preset,
        summary: &summary,
    };
    let json = serde_json::to_string_pretty(&named).map_err(|e| CliError::run(e.to_string()))?;
    out.add("summary.json", format!("{json}\n"));
    let what = format!(
        "{}, {}, operator {driver}",
        scenario.name,
        preset.map_or("assist off".to_string(), |p| format!("assist {p}"))
    );
    let mut map = veer_experiment::plots::run_map(&scenario, &traj, &summary);
    if let Some(f) = map.first_mut() {
        f.title = format!("{what}: the run");
    }
    let figures = [
        ("map", map, 420),
        (
            "timeseries",
            {
                let title = format!("{what}:");
                let mut panels = veer_experiment::plots::time_panels(&title, &traj);
                panels.extend(veer_experiment::plots::assist_panels(&title, &traj));
                panels
            },
            300,
        ),
    ];
    for (name, panels, panel_h) in figures {
        let size = (900, panel_h * panels.len() as u32);
        out.add(
            format!("{name}.svg"),
            veer_report::plot::svg(&panels, size).map_err(CliError::run)?,
        );
        out.add(
            format!("{name}.png"),
            veer_report::plot::png(&panels, size).map_err(CliError::run)?,
        );
    }
    let written = out.commit()?;
    if args.json {
        outln!("{json}");
    } else {
        let outcome = super::common::outcome(&summary);
        outln!(
            "{} (assist {}, operator {driver}, seed {seed}): {outcome}",
            scenario.name,
            preset.map_or("off".to_string(), |p| format!("on, preset {p}"))
        );
        for p in written {
            outln!("wrote {}", p.display());
        }
    }
    Ok(())
}
