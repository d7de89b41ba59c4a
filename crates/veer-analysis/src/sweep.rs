//! Parameter sweeps: the linear analysis over a grid of speeds, optionally crossed with a
//! scale on every steering gain or a shift of every sensor's offset, with the stability
//! boundary found by root finding along the speed axis (not read off the grid).
//!
//! Spec syntax (`--sweep`): `speed=START:STOP:STEP` for 1-D, and
//! `speed=START:STOP:STEP,gain=START:STOP:STEP` or `speed=...,offset=START:STOP:STEP` for
//! 2-D. Ranges include both ends. `gain` multiplies every steering law (braking laws are
//! kept; they do not enter the lateral model). `offset` adds the same distance, m, to every
//! sensor's `l_i` (moves the whole sensor array forward), so the layout keeps its shape and
//! the look-ahead `sum p_i l_i / sum p_i` grows by exactly the shift.
//!
//! Both the analytic and the numerical matrix are computed at every grid point; the largest
//! difference over the grid is kept. Nothing here draws or writes files.

use crate::corridor::ClosedLoop;
use crate::critical::{CriticalSpeed, critical_speed_in};
use crate::error::AnalysisError;
use crate::linear::analytic_matrix;
use crate::modes::{Eigenvalue, eigenvalues, is_stable, max_real};
use crate::setup::Setup;
use std::fmt::Write as _;
use std::str::FromStr;

/// Most values one axis may take.
pub const MAX_AXIS_POINTS: usize = 2000;
/// Most grid points a sweep may have.
pub const MAX_GRID_POINTS: usize = 200_000;

/// An inclusive range `start:stop:step`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// First value.
    pub start: f64,
    /// Last value (reached within a step tolerance of 1e-9 steps).
    pub stop: f64,
    /// Step, `> 0`.
    pub step: f64,
}

impl Range {
    /// The values `start, start + step, ...` up to `stop`.
    pub fn values(&self) -> Vec<f64> {
        let n = ((self.stop - self.start) / self.step + 1e-9).floor() as usize + 1;
        (0..n).map(|k| self.start + k as f64 * self.step).collect()
    }

    fn parse(name: &str, text: &str) -> Result<Range, AnalysisError> {
        let bad = |why: &str| {
            AnalysisError::input(
                "sweep",
                format!("`{name}={text}`: {why} (expected START:STOP:STEP)"),
            )
        };
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("needs three numbers"));
        }
        let mut v = [0.0; 3];
        for (slot, p) in v.iter_mut().zip(&parts) {
            *slot = p
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(&format!("`{p}` is not a finite number")))?;
        }
        let r = Range {
            start: v[0],
            stop: v[1],
            step: v[2],
        };
        if r.step <= 0.0 {
            return Err(bad("STEP must be > 0"));
        }
        if r.stop < r.start {
            return Err(bad("STOP must be >= START"));
        }
        if (r.stop - r.start) / r.step + 1.0 > MAX_AXIS_POINTS as f64 {
            return Err(bad(&format!("more than {MAX_AXIS_POINTS} values")));
        }
        Ok(r)
    }
}

/// The second sweep axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Scale on every steering gain, dimensionless.
    Gain,
    /// Shift of every sensor offset `l_i`, m, forward positive.
    Offset,
}

impl Axis {
    /// The spec's name of the axis, `gain` or `offset`.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Gain => "gain",
            Axis::Offset => "offset",
        }
    }

    /// CSV column name with unit.
    pub fn column(self) -> &'static str {
        match self {
            Axis::Gain => "gain_scale",
            Axis::Offset => "offset_shift_m",
        }
    }

    /// `setup` with this axis at `value`.
    pub fn apply(self, setup: &Setup, value: f64) -> Setup {
        match self {
            Axis::Gain => setup.with_steer_scale(value),
            Axis::Offset => setup.with_offset_shift(value),
        }
    }
}

/// A parsed `--sweep` spec.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepSpec {
    /// Speeds, m/s (each `> 0`).
    pub speed: Range,
    /// The optional second axis.
    pub second: Option<(Axis, Range)>,
}

impl FromStr for SweepSpec {
    type Err = AnalysisError;

    /// Parses `speed=A:B:C[,gain=...|,offset=...]`.
    fn from_str(text: &str) -> Result<SweepSpec, AnalysisError> {
        let mut speed = None;
        let mut second = None;
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = item.split_once('=').ok_or_else(|| {
                AnalysisError::input("sweep", format!("`{item}`: expected NAME=START:STOP:STEP"))
            })?;
            let name = name.trim();
            let r = Range::parse(name, value)?;
            match name {
                "speed" if speed.is_none() => speed = Some(r),
                "gain" | "offset" if second.is_none() => {
                    let axis = if name == "gain" {
                        Axis::Gain
                    } else {
                        Axis::Offset
                    };
                    second = Some((axis, r));
                }
                "speed" | "gain" | "offset" => {
                    return Err(AnalysisError::input(
                        "sweep",
                        format!("`{name}` given twice, or two second axes"),
                    ));
                }
                other => {
                    return Err(AnalysisError::input(
                        "sweep",
                        format!("unknown axis `{other}`; known: speed, gain, offset"),
                    ));
                }
            }
        }
        let speed = speed
            .ok_or_else(|| AnalysisError::input("sweep", "needs a `speed=START:STOP:STEP` axis"))?;
        if speed.start <= 0.0 {
            return Err(AnalysisError::input("sweep", "speeds must be > 0"));
        }
        if let Some((_, r)) = second
            && speed.values().len() * r.values().len() > MAX_GRID_POINTS
        {
            return Err(AnalysisError::input(
                "sweep",
                format!("more than {MAX_GRID_POINTS} grid points"),
            ));
        }
        Ok(SweepSpec { speed, second })
    }
}

/// One grid point.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Second-axis value (`None` in 1-D).
    pub param: Option<f64>,
    /// Eigenvalues of the analytic `A`, largest real part first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Largest real part, 1/s.
    pub max_real: f64,
    /// The verdict of [`crate::modes::is_stable`].
    pub stable: bool,
    /// Largest `|A - A_numeric|` at this point.
    pub jacobian_max_abs_diff: f64,
}

/// A computed sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The spec.
    pub spec: SweepSpec,
    /// Speed values, m/s.
    pub speeds: Vec<f64>,
    /// Second-axis values (empty in 1-D).
    pub params: Vec<f64>,
    /// Grid points, second axis outer, speed inner.
    pub points: Vec<Point>,
    /// Per second-axis value (one entry in 1-D): the first speed in the sweep's speed range
    /// where the loop starts to grow.
    pub boundary: Vec<(Option<f64>, CriticalSpeed)>,
    /// Largest `|A - A_numeric|` over the grid.
    pub jacobian_max_abs_diff: f64,
}

fn point(setup: &Setup, param: Option<f64>) -> Result<Point, AnalysisError> {
    let (a, _) = analytic_matrix(setup);
    let a_num = ClosedLoop::new(setup)?.jacobian();
    let eigs = eigenvalues(&a);
    Ok(Point {
        speed_mps: setup.speed_mps,
        param,
        max_real: max_real(&eigs),
        stable: is_stable(&eigs),
        eigenvalues: eigs,
        jacobian_max_abs_diff: (a - a_num).abs().max(),
    })
}

/// Runs `spec` around `base` (its speed is replaced by the grid's).
///
/// # Errors
/// [`AnalysisError::Input`] if a grid point is an invalid setup (for example an offset
/// shift that is not finite).
pub fn run(base: &Setup, spec: &SweepSpec) -> Result<Sweep, AnalysisError> {
    let speeds = spec.speed.values();
    let scan_step = spec.speed.step.min(0.01);
    let (u0, u1) = (speeds[0], *speeds.last().unwrap_or(&speeds[0]));
    let mut points = Vec::new();
    let mut boundary = Vec::new();
    let params = match spec.second {
        Some((_, r)) => r.values(),
        None => Vec::new(),
    };
    let cases: Vec<(Option<f64>, Setup)> = match spec.second {
        Some((axis, _)) => params
            .iter()
            .map(|&v| (Some(v), axis.apply(base, v)))
            .collect(),
        None => vec![(None, base.clone())],
    };
    for (param, setup) in &cases {
        for &u in &speeds {
            points.push(point(&setup.at_speed(u), *param)?);
        }
        boundary.push((*param, critical_speed_in(setup, u0, u1, scan_step)));
    }
    let diff = points
        .iter()
        .map(|p| p.jacobian_max_abs_diff)
        .fold(0.0, f64::max);
    Ok(Sweep {
        spec: *spec,
        speeds,
        params,
        points,
        boundary,
        jacobian_max_abs_diff: diff,
    })
}

impl Sweep {
    /// The grid as CSV: `speed_mps`, the second axis column if any, `max_real_per_s`,
    /// `stable` (0/1), `re_k_per_s`, `im_k_radps` for k = 1..4, `jacobian_max_abs_diff`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("speed_mps");
        if let Some((axis, _)) = self.spec.second {
            write!(s, ",{}", axis.column()).unwrap();
        }
        s.push_str(",max_real_per_s,stable");
        for k in 1..=4 {
            write!(s, ",re_{k}_per_s,im_{k}_radps").unwrap();
        }
        s.push_str(",jacobian_max_abs_diff\n");
        // Grid values as the spec meant them: `0.1 + 2 * 0.1` is written 0.3, not
        // 0.30000000000000004 (12 significant digits are far below any step).
        let tidy = |x: f64| format!("{}", format!("{x:.12e}").parse::<f64>().unwrap_or(x));
        for p in &self.points {
            write!(s, "{}", tidy(p.speed_mps)).unwrap();
            if let Some(v) = p.param {
                write!(s, ",{}", tidy(v)).unwrap();
            }
            write!(s, ",{:.9e},{}", p.max_real, u8::from(p.stable)).unwrap();
            for e in &p.eigenvalues {
                write!(s, ",{:.9e},{:.9e}", e.re, e.im).unwrap();
            }
            writeln!(s, ",{:.3e}", p.jacobian_max_abs_diff).unwrap();
        }
        s
    }

    /// The boundary as CSV: the second axis column (if any), `critical_speed_mps` (empty if
    /// none in range), `kind`.
    pub fn boundary_csv(&self) -> String {
        let mut s = String::new();
        if let Some((axis, _)) = self.spec.second {
            write!(s, "{},", axis.column()).unwrap();
        }
        s.push_str("critical_speed_mps,kind\n");
        for (param, c) in &self.boundary {
            if let Some(v) = param {
                write!(s, "{v},").unwrap();
            }
            let kind = match c {
                CriticalSpeed::Crossing { .. } => "crossing",
                CriticalSpeed::NoneUpTo { .. } => "none_up_to",
                CriticalSpeed::GrowingFrom { .. } => "growing_from",
            };
            match c.speed_mps() {
                Some(u) => writeln!(s, "{u:.9},{kind}").unwrap(),
                None => writeln!(s, ",{kind}").unwrap(),
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use veer_assist::preset;

    #[test]
    fn parses_good_specs_and_names_bad_ones() {
        let s: SweepSpec = "speed=0.05:3:0.05".parse().unwrap();
        assert_eq!(s.speed.values().len(), 60);
        assert!(s.second.is_none());
        let s: SweepSpec = "speed=0.05:3:0.05,gain=0.5:20:0.5".parse().unwrap();
        let (axis, r) = s.second.unwrap();
        assert_eq!((axis, r.values().len()), (Axis::Gain, 40));
        let s: SweepSpec = "offset=0:0.2:0.01, speed=0.1:1:0.1".parse().unwrap();
        assert_eq!(s.second.unwrap().1.values().len(), 21);
        for bad in [
            "",
            "gain=1:2:1",
            "speed=0:1:0.1",
            "speed=1:0.5:0.1",
            "speed=0.1:1:0",
            "speed=0.1:1",
            "speed=a:1:0.1",
            "speed=0.1:1:0.1,yaw=1:2:1",
            "speed=0.1:1:0.1,gain=1:2:1,offset=0:1:1",
            "speed=0.1:1000:0.001",
        ] {
            let e = bad.parse::<SweepSpec>().unwrap_err();
            assert!(e.to_string().starts_with("sweep"), "{bad}: {e}");
        }
    }

    #[test]
    fn small_sweep_runs() {
        let base = Setup::from_preset(&preset::PAPER_TABLE1, 0.3, 0.35);
        let spec: SweepSpec = "speed=0.1:0.5:0.2,gain=1:3:1".parse().unwrap();
        let sw = run(&base, &spec).unwrap();
        assert_eq!(sw.points.len(), 9);
        assert_eq!(sw.boundary.len(), 3);
        assert!(sw.jacobian_max_abs_diff < 1e-5);
        assert_eq!(sw.to_csv().lines().count(), 10);
        // Grid values as written in the spec, not their binary sums.
        let spec: SweepSpec = "speed=0.1:0.5:0.1".parse().unwrap();
        let speeds: Vec<String> = run(&base, &spec)
            .unwrap()
            .to_csv()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_string())
            .collect();
        assert_eq!(speeds, ["0.1", "0.2", "0.3", "0.4", "0.5"]);
        assert!(
            sw.boundary_csv()
                .starts_with("gain_scale,critical_speed_mps")
        );
    }
}
