//! Eigenvalues of a 4x4 system matrix read as modes: decay rate, frequency, damping, time
//! constant, the stability verdict and a settling time.
//!
//! It does not compute eigenvectors (which state a mode moves) or transfer functions.

use nalgebra::Matrix4;
use serde::Serialize;

/// A real part with `|re|` below this, 1/s, counts as zero: marginal, not stable.
pub const MARGINAL_RE: f64 = 1e-9;

/// One eigenvalue `lambda = re + i im` of `A`, 1/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Eigenvalue {
    /// Real part, 1/s: negative decays, positive grows.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
}

/// One eigenvalue read as a mode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Mode {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
    /// Damped frequency `|im|`, rad/s.
    pub frequency_radps: f64,
    /// Damped frequency `|im| / (2 pi)`, Hz.
    pub frequency_hz: f64,
    /// Natural frequency `|lambda|`, rad/s.
    pub natural_frequency_radps: f64,
    /// Damping ratio `-re / |lambda|` (1 for a decaying real mode, negative for a growing
    /// one); `None` for `lambda = 0`.
    pub damping_ratio: Option<f64>,
    /// Time constant `-1 / re`, s: positive for decay, negative for growth (e-folding
    /// time); `None` for a marginal mode (`|re| < MARGINAL_RE`).
    pub time_constant_s: Option<f64>,
}

impl Mode {
    /// The mode of eigenvalue `e`.
    pub fn of(e: Eigenvalue) -> Mode {
        let mag = e.re.hypot(e.im);
        Mode {
            re: e.re,
            im: e.im,
            frequency_radps: e.im.abs(),
            frequency_hz: e.im.abs() / std::f64::consts::TAU,
            natural_frequency_radps: mag,
            damping_ratio: (mag > 0.0).then(|| -e.re / mag),
            time_constant_s: (e.re.abs() >= MARGINAL_RE).then(|| -1.0 / e.re),
        }
    }
}

/// Eigenvalues of `a`, sorted by real part (largest first), then by imaginary part
/// (largest first). Imaginary parts below `1e-12 |lambda|` are set to exactly 0.
pub fn eigenvalues(a: &Matrix4<f64>) -> Vec<Eigenvalue> {
    let ev = a.complex_eigenvalues();
    let mut out: Vec<Eigenvalue> = ev
        .iter()
        .map(|c| {
            let im = if c.im.abs() <= 1e-12 * c.norm() {
                0.0
            } else {
                c.im
            };
            Eigenvalue { re: c.re, im }
        })
        .collect();
    out.sort_by(|p, q| q.re.total_cmp(&p.re).then(q.im.total_cmp(&p.im)));
    out
}

/// Largest real part, 1/s (`-inf` for an empty list).
pub fn max_real(eigs: &[Eigenvalue]) -> f64 {
    eigs.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max)
}

/// Stable iff every real part is below `-MARGINAL_RE` (a marginal mode is not stable).
pub fn is_stable(eigs: &[Eigenvalue]) -> bool {
    max_real(eigs) < -MARGINAL_RE
}

/// The verdict on a set of eigenvalues: `"stable"` (every real part below
/// `-MARGINAL_RE`), `"unstable"` (some real part above `+MARGINAL_RE`), else `"marginal"`
/// (the largest real part is zero within `MARGINAL_RE`: nothing restores that mode, as
/// when the walls are out of the sensors' reach, but nothing makes it grow either).
pub fn verdict(eigs: &[Eigenvalue]) -> &'static str {
    if is_stable(eigs) {
        "stable"
    } else if is_growing(eigs) {
        "unstable"
    } else {
        "marginal"
    }
}

/// Growing iff some real part exceeds `+MARGINAL_RE` (the test the critical speed uses:
/// marginal modes, such as the two zero eigenvalues without assist, do not count).
pub fn is_growing(eigs: &[Eigenvalue]) -> bool {
    max_real(eigs) > MARGINAL_RE
}

/// 2 % settling time, s, of the slowest mode: `ln(50) / |re_max|` (the time its
/// exponential envelope takes to fall to 2 %; modal coupling and the mode's initial
/// amplitude are ignored). `None` unless stable.
pub fn settling_time_2pct_s(eigs: &[Eigenvalue]) -> Option<f64> {
    is_stable(eigs).then(|| 50f64.ln() / max_real(eigs).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_and_oscillator() {
        // x'' + 2 zeta w x' + w^2 x = 0 with w = 2, zeta = 0.3, plus a pole at -1, one at 0.
        let (w, z) = (2.0, 0.3);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -w * w, -2.0 * z * w, 0.0, 0.0,
            0.0, 0.0, -1.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
        );
        let e = eigenvalues(&a);
        assert!(e[0].re.abs() < 1e-12 && e[0].im == 0.0);
        assert!(!is_stable(&e) && !is_growing(&e));
        let m = Mode::of(e[1]);
        assert!((m.re + z * w).abs() < 1e-12, "{m:?}");
        assert!((m.damping_ratio.unwrap() - z).abs() < 1e-12);
        assert!((m.natural_frequency_radps - w).abs() < 1e-12);
        assert!(Mode::of(e[0]).time_constant_s.is_none());
        // Without the zero pole: settling set by re = -0.6.
        let mut b = a;
        b[(3, 3)] = -5.0;
        let e = eigenvalues(&b);
        assert!(is_stable(&e));
        let ts = settling_time_2pct_s(&e).unwrap();
        assert!((ts - 50f64.ln() / 0.6).abs() < 1e-9);
    }
}
