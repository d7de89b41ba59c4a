//! Fitting one sensor's [`InverseModel`] to measured `(distance_m, voltage_v)` samples,
//! without allocation.
//!
//! For a fixed `d0` the model `v = k x + v0` with `x = 1 / (d + d0)` is linear, so `k` and
//! `v0` come from weighted least squares in closed form. `d0` is then searched over
//! [`D0_BRACKET_M`]: a scan in 5 mm steps, then a golden-section search around the best
//! step, to 1e-9 m.
//!
//! What is minimised is the error in *metres*: the sum over the samples of
//! `(d_model(v_i) - d_i)^2`, where `d_model` is the model's distance for the sample's
//! voltage. That is what the assist feels: a voltage error at 80 cm, where the curve is
//! flat (0.4 V/m), is 50 times the distance error of the same voltage error at 10 cm
//! (19 V/m), so fitting voltages would spend the fit on the near samples and leave
//! centimetres of error far away. The inner least squares weights each voltage residual
//! by `(d_i + d0)^4`, the square of the inverse slope `|dd/dv| = (d + d0)^2 / k` (up to
//! the common factor `1/k^2`), so that it too minimises the distance error, to first
//! order; the outer search minimises the exact one.
//!
//! The fitted model's window is the GP2Y0A21's, 10-80 cm: the calibration moves the
//! curve, not what the sensor resolves. Change `range_min_m`/`range_max_m` for another
//! sensor.
//!
//! The samples come sorted by distance ([`sort_by_distance`] sorts them in place, without
//! allocation), so that every check is one pass: the fit is O(n) after an O(n log n) sort.

use super::{Curve, InverseModel};
use core::fmt;

/// Fewest samples [`fit`] accepts: three parameters need three points.
pub const MIN_SAMPLES: usize = 3;
/// The distances [`fit`] accepts, m: nearer than 5 cm the GP2Y0A21 is deep in its fold
/// (its voltage rises with distance there), beyond 1.5 m it barely changes.
pub const SAMPLE_DISTANCE_M: (f64, f64) = (0.05, 1.5);
/// A sample's voltage must be below that of every sample whose distance is at least this
/// factor nearer (20 %). Pairs closer than that are left to the fit: where the curve is
/// flat, noise can reorder them (at 80 cm 1 cm is 4 mV), but 20 % is 60 mV at 80 cm on
/// the typical curve, and more nearer.
pub const FALL_RATIO: f64 = 1.2;
/// The range searched for `d0`, m: from -4 cm (with samples from 5 cm, `d + d0` stays
/// above 1 cm) to 20 cm; the typical GP2Y0A21 has 1.7 cm.
pub const D0_BRACKET_M: (f64, f64) = (-0.04, 0.20);
/// A fitted `d0` nearer than this to either end of [`D0_BRACKET_M`] is refused, m: the
/// search ran into its bound, so the samples' best curve lies outside what a GP2Y0A21
/// does (the minimum is not inside the bracket) and the model would be an artefact.
pub const D0_AT_BOUND_M: f64 = 1e-4;
/// The voltages [`fit`] accepts, V: a GP2Y0A21-class sensor outputs 0 to about 3.3 V
/// (3.1 V at its peak, typical), and no output of a sensor on a 5 V supply exceeds 5.5 V
/// (the supply's own upper limit). A reading outside is not the sensor's (an ADC count
/// or millivolts in the column, a wrong reference).
pub const SAMPLE_VOLTAGE_V: (f64, f64) = (0.0, 5.5);
/// The resolution of distances, m: distinct distances are those at least this far apart
/// (see [`FitError::TooFewDistances`]).
pub const DISTINCT_DISTANCE_M: f64 = 1e-3;
/// The scan's step over [`D0_BRACKET_M`], m.
const SCAN_STEP_M: f64 = 0.005;
/// Golden-section iterations: the interval shrinks by 0.618 each, 10 mm to 1e-9 m in 34.
const GOLDEN_ITERATIONS: usize = 40;

/// A fitted model and how well it reads the samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// The model, in the GP2Y0A21's 10-80 cm window.
    pub model: InverseModel,
    /// Root mean square over the samples of the model's distance for the sample's voltage
    /// less the sample's distance, m (the curve alone, ignoring the window).
    pub rms_error_m: f64,
    /// The largest such error, in magnitude, m.
    pub max_error_m: f64,
    /// The sample with the largest error (0-based).
    pub worst_index: usize,
}

/// Why [`fit`] refused the samples. Indices are 0-based positions in the slice.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum FitError {
    /// Fewer than [`MIN_SAMPLES`] samples.
    TooFewSamples {
        /// Samples given.
        given: usize,
    },
    /// A distance or voltage is NaN or infinite.
    NonFinite {
        /// The sample.
        index: usize,
    },
    /// A distance outside [`SAMPLE_DISTANCE_M`].
    DistanceOutOfRange {
        /// The sample.
        index: usize,
        /// Its distance, m.
        distance_m: f64,
    },
    /// A voltage outside [`SAMPLE_VOLTAGE_V`]: not what the sensor outputs.
    VoltageOutOfRange {
        /// The sample.
        index: usize,
        /// Its voltage, V.
        voltage_v: f64,
    },
    /// A sample nearer than the one before it: the samples must come sorted by distance
    /// ([`sort_by_distance`]).
    NotSorted {
        /// The sample.
        index: usize,
    },
    /// A sample's voltage is not below that of a sample at least [`FALL_RATIO`] nearer:
    /// the voltage does not fall with distance (samples in the fold, columns swapped, a
    /// sensor not looking at the target).
    NotFalling {
        /// The farther sample.
        index: usize,
        /// The nearer sample whose voltage it does not fall below.
        nearer: usize,
    },
    /// Fewer than three distinct distances: three parameters need three. The count is the
    /// most distances that are pairwise at least [`DISTINCT_DISTANCE_M`] apart (in sorted
    /// order: the first distance, then each one at least that far beyond the last one
    /// counted), so samples closer together than the resolution count as one, but a
    /// dense sweep does not chain into one.
    TooFewDistances {
        /// Distinct distances given.
        distinct: usize,
    },
    /// No curve with `k > 0` reads every sample (they are far from a `1/(d + d0)` shape).
    NoFit,
    /// The best `d0` lies at an end of [`D0_BRACKET_M`] (within [`D0_AT_BOUND_M`]): the
    /// search did not find a minimum inside it, so the samples do not describe a
    /// GP2Y0A21-like curve.
    OffsetAtBound {
        /// The `d0` the search ended at, m.
        d0_m: f64,
    },
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FitError::TooFewSamples { given } => {
                write!(f, "needs at least {MIN_SAMPLES} samples, got {given}")
            }
            FitError::NonFinite { index } => {
                write!(f, "sample {index}: distance and voltage must be finite")
            }
            FitError::DistanceOutOfRange { index, distance_m } => write!(
                f,
                "sample {index}: distance {distance_m} m is outside {:.2}-{:.2} m",
                SAMPLE_DISTANCE_M.0, SAMPLE_DISTANCE_M.1
            ),
            FitError::VoltageOutOfRange { index, voltage_v } => write!(
                f,
                "sample {index}: voltage {voltage_v} V is outside {:.1}-{:.1} V",
                SAMPLE_VOLTAGE_V.0, SAMPLE_VOLTAGE_V.1
            ),
            FitError::NotSorted { index } => write!(
                f,
                "sample {index}: nearer than the sample before it (sort the samples by \
                 distance)"
            ),
            FitError::NotFalling { index, nearer } => write!(
                f,
                "sample {index}: its voltage is not below that of sample {nearer}, which is at \
                 least 20 % nearer (the voltage must fall with distance)"
            ),
            FitError::TooFewDistances { distinct } => write!(
                f,
                "needs at least 3 distinct distances (1 mm apart), got {distinct}"
            ),
            FitError::NoFit => f.write_str(
                "no curve v = k / (d + d0) + v0 with k > 0 reads every sample's voltage",
            ),
            FitError::OffsetAtBound { d0_m } => write!(
                f,
                "the best d0 is {d0_m:.4} m, at the end of the {:.2}-{:.2} m searched: the \
                 samples do not follow a GP2Y0A21-like curve",
                D0_BRACKET_M.0, D0_BRACKET_M.1
            ),
        }
    }
}

impl core::error::Error for FitError {}

/// Sorts `samples` by distance, nearest first, in place (without allocation), as [`fit`]
/// takes them. Samples at the same distance keep no particular order.
pub fn sort_by_distance(samples: &mut [(f64, f64)]) {
    samples.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
}

/// Fits an [`InverseModel`] to `samples`, `(distance_m, voltage_v)` sorted by distance
/// ([`sort_by_distance`]), minimising the squared distance error (see the
/// [module docs](self)). Time and memory: O(n), no allocation.
///
/// # Errors
/// In this order: fewer than [`MIN_SAMPLES`] samples, a non-finite value, a distance
/// outside [`SAMPLE_DISTANCE_M`], a voltage outside [`SAMPLE_VOLTAGE_V`], samples not
/// sorted by distance, a voltage that does not fall with distance
/// ([`FitError::NotFalling`], naming both samples), fewer than three distinct distances,
/// no model that reads every sample, or a best `d0` at the end of the bracket.
///
/// # Example
/// ```
/// use veer_io::ir::{Curve, InverseModel, fit};
/// let unit = InverseModel { k_vm: 0.28, d0_m: 0.03, v0_v: 0.05, ..InverseModel::GP2Y0A21_TYPICAL };
/// let samples = [0.10, 0.20, 0.40, 0.80].map(|d| (d, unit.voltage_v(d)));
/// let f = fit(&samples).unwrap();
/// assert!((f.model.d0_m - 0.03).abs() < 1e-6);
/// assert!(f.max_error_m < 1e-6);
/// ```
pub fn fit(samples: &[(f64, f64)]) -> Result<Fit, FitError> {
    check_samples(samples)?;
    let (lo, hi) = D0_BRACKET_M;
    // The scan: the best step of the bracket.
    let steps = libm::round((hi - lo) / SCAN_STEP_M) as usize;
    let mut best = (f64::INFINITY, lo);
    for i in 0..=steps {
        let d0 = lo + (hi - lo) * i as f64 / steps as f64;
        let sse = distance_sse(samples, d0);
        if sse < best.0 {
            best = (sse, d0);
        }
    }
    if !best.0.is_finite() {
        return Err(FitError::NoFit);
    }
    // Golden section between the neighbours of the best step.
    let (mut a, mut b) = (
        (best.1 - SCAN_STEP_M).max(lo),
        (best.1 + SCAN_STEP_M).min(hi),
    );
    let g = (libm::sqrt(5.0) - 1.0) / 2.0;
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (distance_sse(samples, c), distance_sse(samples, d));
    for _ in 0..GOLDEN_ITERATIONS {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = distance_sse(samples, c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = distance_sse(samples, d);
        }
    }
    let refined = if fc < fd { (fc, c) } else { (fd, d) };
    // The golden section can only improve on the scan's best, but keep whichever is lower.
    let (_, d0) = if refined.0 <= best.0 { refined } else { best };
    if d0 - lo < D0_AT_BOUND_M || hi - d0 < D0_AT_BOUND_M {
        return Err(FitError::OffsetAtBound { d0_m: d0 });
    }
    let (k_vm, v0_v) = line_for(samples, d0).ok_or(FitError::NoFit)?;
    let model = InverseModel {
        k_vm,
        d0_m: d0,
        v0_v,
        ..InverseModel::GP2Y0A21_TYPICAL
    };
    let mut sum_sq = 0.0;
    let (mut max_error_m, mut worst_index) = (0.0, 0);
    for (i, &(d, v)) in samples.iter().enumerate() {
        let e = libm::fabs(model.curve_distance_m(v) - d);
        if !e.is_finite() {
            return Err(FitError::NoFit);
        }
        sum_sq += e * e;
        if e > max_error_m {
            (max_error_m, worst_index) = (e, i);
        }
    }
    Ok(Fit {
        model,
        rms_error_m: libm::sqrt(sum_sq / samples.len() as f64),
        max_error_m,
        worst_index,
    })
}

/// The refusals of [`fit`], in its documented order; one pass each over the sorted samples.
fn check_samples(samples: &[(f64, f64)]) -> Result<(), FitError> {
    if samples.len() < MIN_SAMPLES {
        return Err(FitError::TooFewSamples {
            given: samples.len(),
        });
    }
    for (index, &(d, v)) in samples.iter().enumerate() {
        if !(d.is_finite() && v.is_finite()) {
            return Err(FitError::NonFinite { index });
        }
        if !(SAMPLE_DISTANCE_M.0..=SAMPLE_DISTANCE_M.1).contains(&d) {
            return Err(FitError::DistanceOutOfRange {
                index,
                distance_m: d,
            });
        }
        if !(SAMPLE_VOLTAGE_V.0..=SAMPLE_VOLTAGE_V.1).contains(&v) {
            return Err(FitError::VoltageOutOfRange {
                index,
                voltage_v: v,
            });
        }
    }
    if let Some(index) = (1..samples.len()).find(|&i| samples[i].0 < samples[i - 1].0) {
        return Err(FitError::NotSorted { index });
    }
    // The samples at least `FALL_RATIO` nearer than sample `i` are a prefix of the sorted
    // samples, growing with `i`: keep the lowest voltage of that prefix.
    let mut prefix = 0;
    let mut lowest: Option<(usize, f64)> = None;
    for (index, &(d, v)) in samples.iter().enumerate() {
        while prefix < samples.len() && d >= FALL_RATIO * samples[prefix].0 {
            let vn = samples[prefix].1;
            if lowest.is_none_or(|(_, lo)| vn < lo) {
                lowest = Some((prefix, vn));
            }
            prefix += 1;
        }
        if let Some((nearer, vn)) = lowest
            && v >= vn
        {
            return Err(FitError::NotFalling { index, nearer });
        }
    }
    let distinct = distinct_distances(samples);
    if distinct < 3 {
        return Err(FitError::TooFewDistances { distinct });
    }
    Ok(())
}

/// The most distances of the sorted `samples` pairwise at least [`DISTINCT_DISTANCE_M`]
/// apart: the first, then each one that far beyond the last one counted (greedy from the
/// nearest is the most). 1e-12 m of slack keeps samples written 1 mm apart (0.100,
/// 0.101) apart in binary floating point.
fn distinct_distances(samples: &[(f64, f64)]) -> usize {
    let Some(&(mut last, _)) = samples.first() else {
        return 0;
    };
    let mut distinct = 1;
    for &(d, _) in &samples[1..] {
        if d - last >= DISTINCT_DISTANCE_M - 1e-12 {
            distinct += 1;
            last = d;
        }
    }
    distinct
}

/// `k` and `v0` of the weighted least-squares line `v = k / (d + d0) + v0` for this `d0`,
/// each sample weighted by `(d + d0)^4` (see the module docs); `None` when the line is
/// undefined (`d + d0 <= 0` somewhere, all `x` equal) or does not fall (`k <= 0`).
fn line_for(samples: &[(f64, f64)], d0_m: f64) -> Option<(f64, f64)> {
    let (mut sw, mut swx, mut swv) = (0.0, 0.0, 0.0);
    for &(d, v) in samples {
        let s = d + d0_m;
        if s <= 0.0 {
            return None;
        }
        let w = s * s * s * s;
        sw += w;
        swx += w / s;
        swv += w * v;
    }
    let (x_mean, v_mean) = (swx / sw, swv / sw);
    let (mut sxx, mut sxv) = (0.0, 0.0);
    for &(d, v) in samples {
        let s = d + d0_m;
        let w = s * s * s * s;
        let dx = 1.0 / s - x_mean;
        sxx += w * dx * dx;
        sxv += w * dx * (v - v_mean);
    }
    let k = sxv / sxx;
    // `k > 0` is false for NaN too (all x equal: 0 / 0).
    if k > 0.0 && k.is_finite() {
        Some((k, v_mean - k * x_mean))
    } else {
        None
    }
}

/// The sum of squared distance errors of the best line for `d0_m`, m^2; `+inf` when
/// there is none or a sample's voltage is at or below its `v0` (no distance).
fn distance_sse(samples: &[(f64, f64)], d0_m: f64) -> f64 {
    let Some((k, v0)) = line_for(samples, d0_m) else {
        return f64::INFINITY;
    };
    samples
        .iter()
        .map(|&(d, v)| {
            if v <= v0 {
                f64::INFINITY
            } else {
                let e = k / (v - v0) - d0_m - d;
                e * e
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;

    const TYPICAL: InverseModel = InverseModel::GP2Y0A21_TYPICAL;

    fn samples_of(m: &InverseModel, distances: &[f64]) -> [(f64, f64); 8] {
        let mut out = [(0.0, 0.0); 8];
        for (o, &d) in out.iter_mut().zip(distances) {
            *o = (d, m.voltage_v(d));
        }
        out
    }

    const DISTANCES: [f64; 8] = [0.10, 0.15, 0.20, 0.30, 0.40, 0.50, 0.65, 0.80];

    #[test]
    fn exact_samples_give_back_the_model() {
        for truth in [
            TYPICAL,
            InverseModel {
                k_vm: 0.30,
                d0_m: -0.01,
                v0_v: 0.12,
                ..TYPICAL
            },
            InverseModel {
                k_vm: 0.22,
                d0_m: 0.06,
                v0_v: -0.05,
                ..TYPICAL
            },
        ] {
            let f = fit(&samples_of(&truth, &DISTANCES)).unwrap();
            assert!((f.model.k_vm - truth.k_vm).abs() < 1e-6, "{f:?}");
            assert!((f.model.d0_m - truth.d0_m).abs() < 1e-6, "{f:?}");
            assert!((f.model.v0_v - truth.v0_v).abs() < 1e-6, "{f:?}");
            assert!(f.rms_error_m < 1e-7 && f.max_error_m < 1e-7, "{f:?}");
            assert_eq!(f.model.window_m(), (0.10, 0.80));
        }
    }

    #[test]
    fn unsorted_samples_are_refused_and_sorting_gives_the_fit() {
        let s = samples_of(&TYPICAL, &DISTANCES);
        let mut r = s;
        r.reverse();
        assert_eq!(fit(&r), Err(FitError::NotSorted { index: 1 }));
        sort_by_distance(&mut r);
        assert_eq!(r, s);
        let (a, b) = (fit(&s).unwrap(), fit(&r).unwrap());
        assert!((a.model.d0_m - b.model.d0_m).abs() < 1e-9);
    }

    #[test]
    fn voltages_outside_what_the_sensor_outputs_are_refused() {
        let good = samples_of(&TYPICAL, &DISTANCES);
        let mut s = good;
        s[2].1 = -0.1;
        assert_eq!(
            fit(&s),
            Err(FitError::VoltageOutOfRange {
                index: 2,
                voltage_v: -0.1
            })
        );
        // Every voltage ten times too high (a wrong ADC reference): 23 V at 10 cm.
        let mut s = good;
        for p in &mut s {
            p.1 *= 10.0;
        }
        assert!(matches!(
            fit(&s),
            Err(FitError::VoltageOutOfRange { index: 0, .. })
        ));
        let mut s = good;
        s[7].1 = 5.5;
        s[0].1 = 0.0;
        // At the bounds: accepted by this check (refused later as not falling).
        assert!(!matches!(fit(&s), Err(FitError::VoltageOutOfRange { .. })));
    }

    #[test]
    fn a_best_offset_at_the_end_of_the_bracket_is_refused() {
        // A curve with d0 = 30 cm, beyond the 20 cm searched: the search ends at its bound.
        let far = InverseModel {
            k_vm: 0.6,
            d0_m: 0.30,
            v0_v: 0.05,
            ..TYPICAL
        };
        match fit(&samples_of(&far, &DISTANCES)) {
            Err(FitError::OffsetAtBound { d0_m }) => {
                assert!((d0_m - D0_BRACKET_M.1).abs() < D0_AT_BOUND_M, "{d0_m}")
            }
            other => panic!("{other:?}"),
        }
        let near = InverseModel {
            k_vm: 0.2,
            d0_m: -0.045,
            v0_v: 0.3,
            ..TYPICAL
        };
        assert!(matches!(
            fit(&samples_of(&near, &DISTANCES)),
            Err(FitError::OffsetAtBound { .. })
        ));
    }

    #[test]
    fn distinct_distances_do_not_chain() {
        // 1000 samples 0.7 mm apart from 0.1 m: every second one is 1 mm or more beyond
        // the last counted, so 500 (chaining neighbours would count one).
        let mut s = [(0.0, 0.0); 1000];
        for (i, p) in s.iter_mut().enumerate() {
            let d = 0.1 + 0.0007 * i as f64;
            *p = (d, TYPICAL.voltage_v(d));
        }
        assert_eq!(distinct_distances(&s), 500);
        assert!(fit(&s).is_ok());
        // 1 mm apart as written counts each.
        assert_eq!(
            distinct_distances(&[(0.100, 0.0), (0.101, 0.0), (0.102, 0.0)]),
            3
        );
        // Within the resolution of the first: one.
        assert_eq!(
            distinct_distances(&[(0.2, 0.0), (0.2005, 0.0), (0.2009, 0.0)]),
            1
        );
    }

    #[test]
    fn a_million_samples_are_fitted() {
        // The checks are one pass each over the sorted samples (they used to compare
        // every pair). Exact samples of the typical curve at 0.1-0.8 m.
        let n = 1_000_000;
        let mut s = std::vec::Vec::with_capacity(n);
        for i in 0..n {
            let d = 0.1 + 0.7 * i as f64 / (n - 1) as f64;
            s.push((d, TYPICAL.voltage_v(d)));
        }
        let f = fit(&s).unwrap();
        assert!((f.model.d0_m - TYPICAL.d0_m).abs() < 1e-6, "{f:?}");
        assert!(f.max_error_m < 1e-6, "{f:?}");
    }

    #[test]
    fn the_errors_are_in_metres_and_name_the_worst_sample() {
        let mut s = samples_of(&TYPICAL, &DISTANCES);
        // Pull the 50 cm sample's voltage down by 10 mV: 1 cm too far on the true curve
        // (0.97 V/m there); the fit takes up some of it (measured: 7 mm left).
        s[5].1 -= 0.010;
        let f = fit(&s).unwrap();
        assert_eq!(f.worst_index, 5);
        assert!(f.max_error_m > 0.005 && f.max_error_m < 0.03, "{f:?}");
        assert!(f.rms_error_m < f.max_error_m);
        // The rms is what the samples say it is.
        let sq: f64 = s
            .iter()
            .map(|&(d, v)| (f.model.curve_distance_m(v) - d).powi(2))
            .sum();
        assert!((libm::sqrt(sq / 8.0) - f.rms_error_m).abs() < 1e-12);
    }

    /// The fit this module does not do: unweighted least squares on the voltages, `d0`
    /// scanned in 0.1 mm steps for the least squared voltage error.
    fn voltage_fit(samples: &[(f64, f64)]) -> InverseModel {
        let mut best = (f64::INFINITY, TYPICAL);
        for i in 0..=2400 {
            let d0 = D0_BRACKET_M.0 + 1e-4 * i as f64;
            let n = samples.len() as f64;
            let x_mean = samples.iter().map(|&(d, _)| 1.0 / (d + d0)).sum::<f64>() / n;
            let v_mean = samples.iter().map(|&(_, v)| v).sum::<f64>() / n;
            let (mut sxx, mut sxv) = (0.0, 0.0);
            for &(d, v) in samples {
                let dx = 1.0 / (d + d0) - x_mean;
                sxx += dx * dx;
                sxv += dx * (v - v_mean);
            }
            let k = sxv / sxx;
            let m = InverseModel {
                k_vm: k,
                d0_m: d0,
                v0_v: v_mean - k * x_mean,
                ..TYPICAL
            };
            let sse: f64 = samples
                .iter()
                .map(|&(d, v)| (m.voltage_v(d) - v).powi(2))
                .sum();
            if sse < best.0 {
                best = (sse, m);
            }
        }
        best.1
    }

    fn rms_distance_error(m: &InverseModel, samples: &[(f64, f64)]) -> f64 {
        let sq: f64 = samples
            .iter()
            .map(|&(d, v)| (m.curve_distance_m(v) - d).powi(2))
            .sum();
        libm::sqrt(sq / samples.len() as f64)
    }

    #[test]
    fn fitting_distances_beats_fitting_voltages() {
        // +-5 mV alternating on the typical curve's samples.
        let mut s = samples_of(&TYPICAL, &DISTANCES);
        for (i, p) in s.iter_mut().enumerate() {
            p.1 += if i % 2 == 0 { 0.005 } else { -0.005 };
        }
        let by_distance = fit(&s).unwrap();
        let by_voltage = voltage_fit(&s);
        // Measured: 4.9 mm against 5.8 mm.
        let (d, v) = (by_distance.rms_error_m, rms_distance_error(&by_voltage, &s));
        assert!((d - rms_distance_error(&by_distance.model, &s)).abs() < 1e-12);
        assert!(d < v, "{d} {v}");
        // 5 mV at 80 cm is 1.3 cm of distance by itself.
        assert!(by_distance.max_error_m < 0.015, "{by_distance:?}");
    }

    #[test]
    fn refusals_name_the_sample() {
        let good = samples_of(&TYPICAL, &DISTANCES);
        assert_eq!(fit(&good[..2]), Err(FitError::TooFewSamples { given: 2 }));
        let mut s = good;
        s[3].1 = f64::NAN;
        assert_eq!(fit(&s), Err(FitError::NonFinite { index: 3 }));
        let mut s = good;
        s[0].0 = f64::INFINITY;
        assert_eq!(fit(&s), Err(FitError::NonFinite { index: 0 }));
        let mut s = good;
        s[6].0 = 1.6;
        assert_eq!(
            fit(&s),
            Err(FitError::DistanceOutOfRange {
                index: 6,
                distance_m: 1.6
            })
        );
        let mut s = good;
        s[0].0 = 0.04;
        assert!(matches!(
            fit(&s),
            Err(FitError::DistanceOutOfRange { index: 0, .. })
        ));
        // A sample in the fold: at 6 cm a GP2Y0A21 reads about 2.9 V, 8 cm's 3.1 V is more.
        let mut s = good;
        s[0] = (0.06, 2.9);
        s[1] = (0.08, 3.1);
        assert_eq!(
            fit(&s),
            Err(FitError::NotFalling {
                index: 1,
                nearer: 0
            })
        );
        // Columns swapped would be out of range; a flat line is caught as not falling.
        let flat = [(0.1, 1.0), (0.3, 1.0), (0.5, 1.0)];
        assert_eq!(
            fit(&flat),
            Err(FitError::NotFalling {
                index: 1,
                nearer: 0
            })
        );
        // Three samples at two distances.
        let two = [(0.2, 1.3), (0.2, 1.31), (0.4, 0.7)];
        assert_eq!(fit(&two), Err(FitError::TooFewDistances { distinct: 2 }));
    }

    #[test]
    fn noise_that_reorders_near_neighbours_is_not_refused() {
        // 80 and 79 cm, 5 mV apart the wrong way: within the 20 % left to the fit.
        let mut s = samples_of(&TYPICAL, &DISTANCES);
        s[6] = (0.79, TYPICAL.voltage_v(0.80) - 0.003);
        assert!(fit(&s).is_ok());
    }

    #[test]
    fn a_line_that_does_not_fall_or_reads_below_its_asymptote_is_no_fit() {
        // All samples at one distance: no line.
        assert_eq!(line_for(&[(0.2, 1.0), (0.2, 1.1), (0.2, 1.2)], 0.01), None);
        // Voltage rising with distance: k < 0.
        assert_eq!(line_for(&[(0.1, 1.0), (0.2, 1.1), (0.4, 1.2)], 0.01), None);
        // d + d0 <= 0.
        assert_eq!(line_for(&[(0.1, 2.0), (0.2, 1.1), (0.4, 0.6)], -0.1), None);
        assert_eq!(
            distance_sse(&[(0.1, 1.0), (0.2, 1.1), (0.4, 1.2)], 0.01),
            f64::INFINITY
        );
        // Exact samples: zero error at the true d0 and more elsewhere.
        let s = samples_of(&TYPICAL, &DISTANCES);
        assert!(distance_sse(&s, TYPICAL.d0_m) < 1e-20);
        assert!(distance_sse(&s, TYPICAL.d0_m + 0.01) > 1e-8);
    }

    #[test]
    fn messages_say_what_is_wrong() {
        assert_eq!(
            format!("{}", FitError::TooFewSamples { given: 1 }),
            "needs at least 3 samples, got 1"
        );
        assert_eq!(
            format!(
                "{}",
                FitError::DistanceOutOfRange {
                    index: 2,
                    distance_m: 1.6
                }
            ),
            "sample 2: distance 1.6 m is outside 0.05-1.50 m"
        );
        assert!(
            format!(
                "{}",
                FitError::NotFalling {
                    index: 4,
                    nearer: 1
                }
            )
            .contains("sample 1")
        );
    }
}
