//! `veer stability`: the linear stability of the assisted robot driving down a straight
//! corridor (the paper's eq. 20-27, derived again; see `docs/stability.md`).
//!
//! One case prints a table (or `--json`): the analytic matrix, its difference from the
//! numerical Jacobian of the nonlinear loop, the modes, the verdict, the settling time, the
//! critical speed and eq. 27. `--sweep` runs a grid and writes `sweep.csv`,
//! `boundary.csv`, `sweep.svg` and `sweep.png` into `--out`.

use crate::error::{CliError, CliResult};
use std::fmt::Write as _;
use std::path::PathBuf;
use veer_analysis::sweep::{self, Axis, Sweep, SweepSpec};
use veer_analysis::{AnalysisError, CriticalSpeed, Report, Setup, analyse};
use veer_report::plot::{self, Figure, Heatmap, Series, Style};

/// Arguments of `veer stability`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario TOML file, or the name of a shipped scenario (`course-fig4`): takes the robot (vehicle, sensor mounts) and the assist (laws,
    /// limits) from it. The corridor is still the straight one of `--half-width-m`.
    pub scenario: Option<String>,
    /// Assist preset whose laws to use (default `veer-calibrated`, the preset `veer
    /// experiment` runs the paper's law with; with a scenario, replaces the scenario's laws).
    #[arg(long)]
    pub preset: Option<String>,
    /// Scale on every steering law (1 = as in the preset).
    #[arg(
        long = "steer-scale",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub steer_scale: f64,
    /// Operating forward speed u_x0, m/s (negative: reverse; |u| >= 0.05).
    #[arg(
        long = "speed-mps",
        default_value_t = 0.3,
        allow_negative_numbers = true
    )]
    pub speed_mps: f64,
    /// Half the corridor width L, m (> the body half-width B).
    #[arg(
        long = "half-width-m",
        default_value_t = 0.35,
        allow_negative_numbers = true
    )]
    pub half_width_m: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Sweep: `speed=START:STOP:STEP` (1-D), or with `,gain=START:STOP:STEP` (scale on
    /// every steering law) or `,offset=START:STOP:STEP` (m added to every sensor's l_i).
    #[arg(long)]
    pub sweep: Option<String>,
    /// Folder for the sweep's files (required for 2-D sweeps); without a sweep, writes
    /// `stability.json` there.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The preset analysed without `--preset` or a scenario: the one `experiments/paper.toml`
/// runs the paper's law with.
const DEFAULT_PRESET: &str = "veer-calibrated";

/// Maps an analysis input error to the command-line argument that set it.
fn arg_error(e: AnalysisError) -> CliError {
    let AnalysisError::Input { field, message } = &e;
    let arg = match *field {
        "speed_mps" => "--speed-mps",
        "half_width_m" => "--half-width-m",
        "sweep" => "--sweep",
        "sensors" => "--preset",
        "vehicle" => "SCENARIO",
        other => other,
    };
    CliError::input(format!("{arg}: {message}"))
}

fn setup(args: &Args) -> CliResult<Setup> {
    if !args.steer_scale.is_finite() || args.steer_scale < 0.0 {
        return Err(CliError::input(format!(
            "--steer-scale: {} must be finite and >= 0",
            args.steer_scale
        )));
    }
    let unknown = |name: &str| {
        CliError::input(format!(
            "--preset: unknown preset `{name}`; known: {}",
            veer_presets::NAMES.join(", ")
        ))
    };
    let base = match &args.scenario {
        Some(arg) => {
            let mut sc = super::common::load_scenario(arg)?;
            if let Some(name) = &args.preset {
                sc.use_preset(name, 1.0, 1.0)
                    .map_err(|m| CliError::input(format!("--preset: {m}")))?;
            }
            let a = &sc.assist;
            Setup {
                vehicle: sc.setup.robot.vehicle,
                sensors: (0..a.len()).filter_map(|i| a.sensor(i).copied()).collect(),
                settings: *a.settings(),
                speed_mps: args.speed_mps,
                half_width_m: args.half_width_m,
            }
        }
        None => {
            let name = args.preset.as_deref().unwrap_or(DEFAULT_PRESET);
            let p = veer_presets::by_name(name).ok_or_else(|| unknown(name))?;
            Setup::from_preset(&p, args.speed_mps, args.half_width_m)
        }
    };
    if base.settings.law != veer_assist::Law::Shaped {
        return Err(CliError::input(
            "--preset: the lookahead law (`lookahead`, `recommended`) has no linearisation: \
             it switches between candidate steerings; docs/stability.md gives the argument \
             for its lane keeping instead"
                .to_string(),
        ));
    }
    let s = base.with_steer_scale(args.steer_scale);
    s.validate().map_err(arg_error)?;
    Ok(s)
}

/// Runs `veer stability`.
pub fn run(args: &Args) -> CliResult {
    let setup = setup(args)?;
    if let Some(spec) = &args.sweep {
        let spec: SweepSpec = spec.parse().map_err(arg_error)?;
        return run_sweep(args, &setup, &spec);
    }
    let out = args
        .out
        .as_deref()
        .map(|dir| super::common::outputs("--out", dir))
        .transpose()?;
    let report = analyse(&setup).map_err(arg_error)?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| CliError::run(e.to_string()))?;
    if let Some(mut out) = out {
        out.add("stability.json", format!("{json}\n"));
        for p in out.commit()? {
            eprintln!("wrote {}", p.display());
        }
    }
    if args.json {
        outln!("{json}");
    } else {
        out!("{}", table(&report, args));
    }
    Ok(())
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("-".into(), |x| format!("{x:.4} {unit}"))
}

fn table(r: &Report, args: &Args) -> String {
    let mut s = String::new();
    let w = &mut s;
    let name = match (&args.preset, &args.scenario) {
        (Some(p), Some(sc)) => format!("`{sc}` with preset `{p}`"),
        (Some(p), None) => format!("`{p}`"),
        (None, Some(sc)) => format!("`{sc}` (its own assist)"),
        (None, None) => format!("`{DEFAULT_PRESET}` (the experiment's preset of the paper's law)"),
    };
    writeln!(
        w,
        "stability of {name} (steer scale {}) at u0 = {} m/s, corridor half-width L = {} m",
        args.steer_scale, r.speed_mps, r.half_width_m
    )
    .unwrap();
    writeln!(
        w,
        "state z = (x [m, + right], x' [m/s], phi [rad, + left], phi' [rad/s]); ideal steering actuator\n"
    )
    .unwrap();
    writeln!(w, "sensors (B = {} m):", r.params.B_m).unwrap();
    writeln!(w, "  side   l_i (m)  d0 (m)   window      p_i (rad/m)").unwrap();
    for p in &r.params.sensors {
        writeln!(
            w,
            "  {:<6} {:>7.3}  {:>7}  {:<10}  {:>11.4e}",
            p.side,
            p.offset_m,
            p.distance_m.map_or("-".into(), |d| format!("{d:.3}")),
            p.range,
            p.p_rad_per_m
        )
        .unwrap();
    }
    writeln!(
        w,
        "  delta = k_x x + k_phi phi: k_x = {:.4e} rad/m, k_phi = {:.4e}\n",
        r.params.k_x_rad_per_m, r.params.k_phi
    )
    .unwrap();
    writeln!(w, "A (analytic):").unwrap();
    for row in &r.a {
        writeln!(
            w,
            "  [{}]",
            row.iter()
                .map(|v| format!("{v:>12.5e}"))
                .collect::<Vec<_>>()
                .join(" ")
        )
        .unwrap();
    }
    writeln!(
        w,
        "max |A - A_numeric| = {:.3e} (numerical Jacobian of the nonlinear loop)\n",
        r.jacobian_max_abs_diff
    )
    .unwrap();
    writeln!(
        w,
        "  re (1/s)      im (rad/s)   f (Hz)    zeta      tau (s)"
    )
    .unwrap();
    for m in &r.modes {
        writeln!(
            w,
            "  {:>12.5e} {:>12.5e} {:>8.4} {:>9} {:>12}",
            m.re,
            m.im,
            m.frequency_hz,
            m.damping_ratio.map_or("-".into(), |z| format!("{z:.4}")),
            m.time_constant_s.map_or("-".into(), |t| format!("{t:.4e}")),
        )
        .unwrap();
    }
    writeln!(
        w,
        "\nmax real part {:.5e} 1/s: {}",
        r.max_real,
        match r.verdict {
            // The settling time beside the verdict: stable can still mean minutes.
            "stable" => format!("STABLE, 2 % settling time {}", opt(r.settling_time_s, "s")),
            "unstable" => "UNSTABLE (a mode grows)".into(),
            _ =>
                "MARGINAL (a mode with |re| < 1e-9 1/s: nothing restores it, nothing makes it grow)"
                    .into(),
        }
    )
    .unwrap();
    writeln!(
        w,
        "2 % settling time (slowest mode, ln(50)/|max re|): {}",
        opt(r.settling_time_s, "s")
    )
    .unwrap();
    let crit = match r.critical_speed_kind {
        "crossing" => opt(r.critical_speed_mps, "m/s"),
        "none_up_to" => "none up to 6 m/s".into(),
        _ => "already growing at 0.05 m/s".into(),
    };
    writeln!(w, "critical speed: {crit}").unwrap();
    let q = &r.reduced;
    writeln!(
        w,
        "eq. 27: phi'' + c1 phi' + c2 phi = c3 x with c1 = {:.4e} 1/s, c2 = {:.4e} 1/s^2, c3 = {:.4e} rad/(m s^2){}",
        q.c1_per_s,
        q.c2_per_s2,
        q.c3_rad_per_m_s2,
        if q.exact { " (exact phi row)" } else { "" }
    )
    .unwrap();
    for warning in &r.warnings {
        writeln!(w, "warning: {warning}").unwrap();
    }
    s
}

fn run_sweep(args: &Args, setup: &Setup, spec: &SweepSpec) -> CliResult {
    if spec.second.is_some() && args.out.is_none() {
        return Err(CliError::input("--sweep: a 2-D sweep needs --out DIR"));
    }
    let out = args
        .out
        .as_deref()
        .map(|dir| super::common::outputs("--out", dir))
        .transpose()?;
    let sw = sweep::run(setup, spec).map_err(arg_error)?;
    let Some(mut out) = out else {
        out!("{}", sw.to_csv());
        return Ok(());
    };
    let size = (900, 600);
    let (svg, png) = match spec.second {
        Some((axis, _)) => {
            let h = heatmap(&sw, axis, args);
            (
                plot::heatmap_svg(&h, size).map_err(CliError::run)?,
                plot::heatmap_png(&h, size).map_err(CliError::run)?,
            )
        }
        None => {
            let f = line_plot(&sw, args);
            (
                plot::svg(std::slice::from_ref(&f), size).map_err(CliError::run)?,
                plot::png(std::slice::from_ref(&f), size).map_err(CliError::run)?,
            )
        }
    };
    out.add("sweep.csv", sw.to_csv());
    out.add("boundary.csv", sw.boundary_csv());
    out.add("sweep.svg", svg);
    out.add("sweep.png", png);
    let written = out.commit()?;
    if args.json {
        let boundary: Vec<serde_json::Value> = sw
            .boundary
            .iter()
            .map(|(p, c)| serde_json::json!({ "param": p, "critical": c }))
            .collect();
        let v = serde_json::json!({
            "sweep": args.sweep,
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "jacobian_max_abs_diff": sw.jacobian_max_abs_diff,
            "boundary": boundary,
        });
        outln!("{v:#}");
    } else {
        for p in &written {
            outln!("wrote {}", p.display());
        }
        outln!(
            "max |A - A_numeric| over the grid: {:.3e}",
            sw.jacobian_max_abs_diff
        );
    }
    Ok(())
}

fn title(args: &Args) -> String {
    format!(
        "{}: largest real part (1/s), L = {} m",
        args.preset.as_deref().unwrap_or("paper-table1"),
        args.half_width_m
    )
}

fn heatmap(sw: &Sweep, axis: Axis, args: &Args) -> Heatmap {
    let n = sw.speeds.len();
    let values: Vec<Vec<f64>> = sw
        .points
        .chunks(n)
        .map(|row| row.iter().map(|p| p.max_real).collect())
        .collect();
    // Scale the colours to the typical magnitude, so both sides of zero show.
    let mut mags: Vec<f64> = sw.points.iter().map(|p| p.max_real.abs()).collect();
    mags.sort_by(f64::total_cmp);
    let clip = mags.get(mags.len() / 2).copied().unwrap_or(1.0).max(1e-9) * 2.0;
    let boundary = sw
        .boundary
        .iter()
        .filter_map(|(p, c)| Some((c.speed_mps()?, (*p)?)))
        .collect();
    let y_label = match axis {
        Axis::Gain => format!("steering gain scale (1 = preset x {})", args.steer_scale),
        Axis::Offset => "shift of every sensor offset l_i (m)".to_string(),
    };
    Heatmap {
        title: title(args),
        x_label: "speed u0 (m/s)".into(),
        y_label,
        xs: sw.speeds.clone(),
        ys: sw.params.clone(),
        values,
        clip,
        boundary,
        boundary_label: "stability boundary (root-found per row)".into(),
        value_label: "largest real part (1/s)".into(),
    }
}

fn line_plot(sw: &Sweep, args: &Args) -> Figure {
    let pts = |k: usize| -> Vec<(f64, f64)> {
        sw.points
            .iter()
            .map(|p| (p.speed_mps, p.eigenvalues.get(k).map_or(f64::NAN, |e| e.re)))
            .collect()
    };
    let mut f = Figure::new(title(args), "speed u0 (m/s)", "real part (1/s)")
        .with(Series::new("largest real part", pts(0), Style::Line(0)))
        .with(Series::new("second", pts(2), Style::Faint(1)))
        .with(Series::new(
            "",
            vec![
                (sw.speeds[0], 0.0),
                (*sw.speeds.last().unwrap_or(&0.0), 0.0),
            ],
            Style::Faint(6),
        ));
    if let Some((_, CriticalSpeed::Crossing { speed_mps })) = sw.boundary.first() {
        f = f.with(Series::new(
            format!("critical speed {speed_mps:.3} m/s"),
            vec![(*speed_mps, 0.0)],
            Style::Points(3),
        ));
    }
    // The fast modes would flatten the plot: show the range of the slow ones.
    let lo = sw
        .points
        .iter()
        .map(|p| p.max_real)
        .fold(f64::INFINITY, f64::min);
    let hi = sw
        .points
        .iter()
        .map(|p| p.max_real)
        .fold(f64::NEG_INFINITY, f64::max);
    let pad = 0.1 * (hi - lo).abs().max(1e-6);
    f.y_range = Some(((lo - pad).min(-pad), (hi + pad).max(pad)));
    f
}
