//! Infrared range sensors (Sharp GP2Y0A21 and its kin): from ADC volts to metres.
//!
//! The sensor's output voltage falls with distance, roughly as `1/(d + d0)`, over its
//! window (10-80 cm for the GP2Y0A21); it peaks near 7-10 cm and falls again for nearer
//! objects (fold-back), so one voltage means two distances and only history tells them
//! apart. A reading chain on a robot, in order:
//!
//! 1. [`FreshDetector`]: the sensor measures every 38 ms or so and holds its output in
//!    between; a faster control loop must tell a new measurement from the held one.
//! 2. [`Curve::distance_m`]: the fresh voltage to metres, through the datasheet curve
//!    ([`InverseModel::GP2Y0A21_TYPICAL`]), a per-unit fit ([`fit`]) or a measured
//!    [`Table`].
//! 3. [`FoldDetector`]: a jump outward from near the minimum range is flagged as possibly
//!    folded and reads as the minimum range.
//! 4. [`Median3`]: one spike (a lost or glitched measurement) among three is dropped.
//!
//! Fresh samples only go into the fold detector and the median (a held value counted three
//! times would outvote the next measurement). The fold detector comes before the median so
//! that it sees the jump on the first folded sample, one measuring period after the last
//! near one; behind the median the jump would arrive a sample later, when the rate
//! allowance has grown (a dropout next to the fold costs one sample at the minimum
//! range instead, the safe side). The assist has its own range guard on top; this chain
//! is what a driver can do with the voltage and the sensor's own timing, which the assist
//! does not see.
//!
//! What it does not do: read the ADC, or correct for surface colour and ambient light
//! (calibrate on the surfaces the robot will meet).

pub mod calibration;
pub mod fold;
pub mod fresh;
pub mod inverse;
pub mod median;
pub mod table;

pub use calibration::{
    D0_AT_BOUND_M, D0_BRACKET_M, DISTINCT_DISTANCE_M, FALL_RATIO, Fit, FitError, MIN_SAMPLES,
    SAMPLE_DISTANCE_M, SAMPLE_VOLTAGE_V, fit, sort_by_distance,
};
pub use fold::{FoldCheck, FoldConfig, FoldDetector};
pub use fresh::{FreshConfig, FreshDetector, Freshness};
pub use inverse::InverseModel;
pub use median::Median3;
pub use table::{TABLE_CAPACITY, Table};

/// A sensor's output curve on its falling branch (voltage falls as distance grows), and
/// the window of distances the sensor resolves.
///
/// Implementors give the curve both ways and the window; [`Curve::distance_m`] is the
/// reading a driver reports, the same rule for every curve.
pub trait Curve {
    /// The output voltage for an object at `distance_m`, V. Nearer than the window a real
    /// sensor folds back; the curve does not model that.
    fn voltage_v(&self, distance_m: f64) -> f64;

    /// The distance whose voltage is `voltage_v` by the curve alone, m, ignoring the
    /// window: `+inf` where the curve gives no distance (at or below its far asymptote),
    /// NaN for NaN. For fitting and checking a calibration; drivers want
    /// [`Curve::distance_m`].
    fn curve_distance_m(&self, voltage_v: f64) -> f64;

    /// The window `(range_min_m, range_max_m)`, m: the nearest and farthest distances the
    /// sensor resolves.
    fn window_m(&self) -> (f64, f64);

    /// The reading for an ADC voltage, m, in the assist's convention:
    ///
    /// - below the voltage at the window's far end: `+inf`, no return (nothing in range);
    /// - at or above the voltage at the window's near end: the minimum range. This covers
    ///   the peak of the curve (7-10 cm for the GP2Y0A21) and anything higher: the nearest
    ///   the sensor resolves, and the safe side;
    /// - between: the curve's distance;
    /// - NaN or infinite: NaN, a fault (an infinite voltage is no measurement).
    ///
    /// A very near object (below the peak) reads like a far one here; that takes history,
    /// see [`FoldDetector`].
    fn distance_m(&self, voltage_v: f64) -> f64 {
        if !voltage_v.is_finite() {
            return f64::NAN;
        }
        let (near_m, far_m) = self.window_m();
        if voltage_v < self.voltage_v(far_m) {
            f64::INFINITY
        } else if voltage_v >= self.voltage_v(near_m) {
            near_m
        } else {
            // Only guards rounding at the ends (and never panics, as `f64::clamp` would on
            // a window given the wrong way round).
            crate::clamp(self.curve_distance_m(voltage_v), near_m, far_m)
        }
    }
}
