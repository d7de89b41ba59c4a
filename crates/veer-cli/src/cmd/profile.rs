//! `veer profile`: the shaping laws of a preset over distance, as `profile.csv` (0.02-1.00
//! m) and `profile.svg`/`.png` (the sensor's range, 0.10-0.80 m; the paper's Fig. 5 for
//! `paper-fig5`).

use crate::error::{CliError, CliResult};
use std::fmt::Write as _;
use std::path::PathBuf;
use veer_assist::{PAPER_RANGE_M, Shaping, preset};
use veer_report::plot::{self, Figure, Series, Style};

/// Arguments of `veer profile`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Preset whose laws to draw: `paper-fig5` (Fig. 5: alpha = 0.5, n = 1, 2, 5) or an
    /// assist preset such as `paper-table1`.
    #[arg(long, default_value = "paper-fig5")]
    pub preset: String,
    /// Folder to write `profile.csv`, `profile.svg` and `profile.png` into.
    #[arg(long)]
    pub out: PathBuf,
}

/// One curve: a column name with unit, a legend label, the law and which panel it goes in.
struct Curve {
    column: String,
    label: String,
    law: Shaping,
    braking: bool,
}

fn curves(name: &str) -> CliResult<Vec<Curve>> {
    if name == "paper-fig5" {
        return Ok(preset::PAPER_FIG5
            .iter()
            .map(|&law| {
                let n = law.root_degree().unwrap_or(0);
                Curve {
                    column: format!("g_n{n}_rad"),
                    label: format!("0.5 / d^(1/{n})"),
                    law,
                    braking: false,
                }
            })
            .collect());
    }
    let p = veer_presets::by_name(name).ok_or_else(|| {
        CliError::input(format!(
            "--preset: unknown preset `{name}`; known: paper-fig5, {}",
            veer_presets::NAMES.join(", ")
        ))
    })?;
    if !p.settings.law.is_shaped() {
        return Err(CliError::input(format!(
            "--preset: `{name}` uses a point-based law, which has no shaping laws over \
             distance to draw (the shaped presets: paper-fig5, paper-table1, veer-calibrated)"
        )));
    }
    // The presets are symmetric: the left sensors (first half) carry every distinct law.
    let mut out = Vec::new();
    for (i, s) in p
        .sensors
        .iter()
        .enumerate()
        .filter(|(_, s)| s.mount.side == veer_assist::Side::Left)
    {
        let k = i + 1;
        out.push(Curve {
            column: format!("g_{k}_rad"),
            label: format!("g_{k} (sensor {k}, l = {:.2} m)", s.mount.offset_m),
            law: s.steer,
            braking: false,
        });
        out.push(Curve {
            column: format!("h_{k}_n"),
            label: format!("h_{k} (sensor {k})"),
            law: s.brake,
            braking: true,
        });
    }
    Ok(out)
}

/// Runs `veer profile`.
pub fn run(args: &Args) -> CliResult {
    let curves = curves(&args.preset)?;
    let mut out = super::common::outputs("--out", &args.out)?;
    let range_max = PAPER_RANGE_M.1;
    // 0.02 m to 1.00 m in 0.01 m steps: the law itself, outside the sensor window too.
    let distances: Vec<f64> = (2..=100).map(|i| i as f64 / 100.0).collect();

    let mut csv = String::from("distance_m");
    for c in &curves {
        write!(csv, ",{}", c.column).unwrap();
    }
    csv.push('\n');
    for &d in &distances {
        write!(csv, "{d:.2}").unwrap();
        for c in &curves {
            write!(csv, ",{:.6e}", c.law.value(d, range_max)).unwrap();
        }
        csv.push('\n');
    }

    // The plot shows the sensor's window, where the laws act: below it a 1/d law climbs to
    // 25 rad at 0.02 m and flattens every other curve (the CSV keeps the whole range).
    let (lo, hi) = PAPER_RANGE_M;
    let window: Vec<f64> = distances
        .iter()
        .copied()
        .filter(|&d| d >= lo - 1e-9 && d <= hi + 1e-9)
        .collect();
    let panel = |braking: bool| {
        let (title, unit) = if braking {
            ("braking h(d)", "h (N)")
        } else {
            ("steering g(d)", "g (rad)")
        };
        let mut fig = Figure::new(
            format!("{}: {title}", args.preset),
            format!("distance d (m), the sensor's range {lo:.2}-{hi:.2} m"),
            unit,
        );
        for (k, c) in curves.iter().filter(|c| c.braking == braking).enumerate() {
            let pts: Vec<(f64, f64)> = window
                .iter()
                .map(|&d| (d, c.law.value(d, range_max)))
                .collect();
            fig = fig.with(Series::new(c.label.clone(), pts, Style::Line(k)));
        }
        fig.x_range = Some((lo - 0.01, hi + 0.02));
        fig
    };
    let mut panels = vec![panel(false)];
    if curves.iter().any(|c| c.braking) {
        panels.push(panel(true));
    }
    let size = (800, 380 * panels.len() as u32);
    let svg = plot::svg(&panels, size).map_err(CliError::run)?;
    let png = plot::png(&panels, size).map_err(CliError::run)?;

    out.add("profile.csv", csv);
    out.add("profile.svg", svg);
    out.add("profile.png", png);
    for p in out.commit()? {
        outln!("wrote {}", p.display());
    }
    Ok(())
}
