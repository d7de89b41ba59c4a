//! The inverse-distance-with-offset model of a Sharp IR sensor's output:
//! `v = k / (d + d0) + v0`.
//!
//! Triangulation sensors put the spot's image at an offset that falls as `1/d`; the
//! sensor's electronics turn it into a voltage with a gain and an offset, so three
//! numbers describe one unit's curve on its falling branch. Units spread (the GP2Y0A21's
//! datasheet allows 0.25-0.55 V at 80 cm and 1.65-2.15 V between 10 and 80 cm), so a
//! robot that needs centimetres fits its own ([`fit`](super::fit())).

use super::Curve;
use crate::error::{ConfigError, check};

/// One sensor's curve `v = k_vm / (d + d0_m) + v0_v` over the window
/// `range_min_m..=range_max_m`.
///
/// Fields are public so a calibration can be a `const`; [`InverseModel::validate`] checks
/// them. With invalid values the methods still never panic (they give NaN or infinity).
///
/// # Example
/// ```
/// use veer_io::ir::{Curve, InverseModel};
/// // A unit calibrated with `veer calibrate`, in the datasheet's window.
/// const LEFT_FRONT: InverseModel = InverseModel {
///     k_vm: 0.27,
///     d0_m: 0.02,
///     v0_v: 0.06,
///     ..InverseModel::GP2Y0A21_TYPICAL
/// };
/// assert!(LEFT_FRONT.validate().is_ok());
/// let d = LEFT_FRONT.distance_m(LEFT_FRONT.voltage_v(0.42));
/// assert!((d - 0.42).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseModel {
    /// Gain `k`, V m (`> 0`: the voltage falls with distance).
    pub k_vm: f64,
    /// Distance offset `d0`, m (`d + d0 > 0` over the window).
    pub d0_m: f64,
    /// Voltage offset `v0`, V: the curve's far asymptote.
    pub v0_v: f64,
    /// Nearest distance the sensor resolves, m (`> 0`).
    pub range_min_m: f64,
    /// Farthest distance the sensor resolves, m (`> range_min_m`).
    pub range_max_m: f64,
}

impl InverseModel {
    /// The GP2Y0A21YK0F's typical curve, through three typical datasheet points: 0.40 V
    /// at 80 cm (the electro-optical table's typical output at 80 cm), 2.30 V at 10 cm
    /// (that plus the table's typical 1.9 V output difference between 10 and 80 cm), and
    /// 0.90 V at 30 cm (read from the datasheet's figure of output against distance, white
    /// paper of 90 % reflectance). That gives `d0 = 1/60 m` (1.67 cm),
    /// `k = 0.2586 V m` and `v0 = 1/12 V` (0.083 V). It reads the figure's other points
    /// within 0.05 V (1.28 V at 20 cm, 0.70 V at 40 cm, 0.50 V at 60 cm). Window 10-80
    /// cm, as the datasheet's.
    pub const GP2Y0A21_TYPICAL: InverseModel =
        through_three_points((0.10, 2.30), (0.30, 0.90), (0.80, 0.40), (0.10, 0.80));

    /// Checks the values: all finite, `k_vm > 0`, `range_min_m > 0`,
    /// `range_max_m > range_min_m`, and `range_min_m + d0_m > 0` (the curve is finite
    /// over the window).
    ///
    /// # Errors
    /// The first field at fault, with what it must be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("k_vm", self.k_vm, self.k_vm > 0.0, "be > 0")?;
        check("v0_v", self.v0_v, true, "")?;
        check(
            "range_min_m",
            self.range_min_m,
            self.range_min_m > 0.0,
            "be > 0",
        )?;
        check(
            "range_max_m",
            self.range_max_m,
            self.range_max_m > self.range_min_m,
            "be > range_min_m",
        )?;
        check(
            "d0_m",
            self.d0_m,
            self.range_min_m + self.d0_m > 0.0,
            "be > -range_min_m",
        )
    }
}

impl Curve for InverseModel {
    /// `k / (d + d0) + v0`, V; NaN where `d + d0 <= 0` (no such point on the curve) or for
    /// NaN; `v0` at infinity.
    fn voltage_v(&self, distance_m: f64) -> f64 {
        let x = distance_m + self.d0_m;
        if x > 0.0 {
            self.k_vm / x + self.v0_v
        } else {
            f64::NAN
        }
    }

    /// `k / (v - v0) - d0`, m; `+inf` at or below `v0`, NaN for NaN.
    fn curve_distance_m(&self, voltage_v: f64) -> f64 {
        if voltage_v.is_nan() {
            f64::NAN
        } else if voltage_v <= self.v0_v {
            f64::INFINITY
        } else {
            self.k_vm / (voltage_v - self.v0_v) - self.d0_m
        }
    }

    fn window_m(&self) -> (f64, f64) {
        (self.range_min_m, self.range_max_m)
    }
}

/// The model through three `(distance_m, voltage_v)` points, with the window `(min, max)`.
///
/// With `a = v1 - v3` and `b = v2 - v3`, the model gives
/// `a / b = (d3 - d1) (d2 + d0) / ((d3 - d2) (d1 + d0))`, which is linear in `d0`; then
/// `k = a (d1 + d0) (d3 + d0) / (d3 - d1)` and `v0 = v3 - k / (d3 + d0)`.
const fn through_three_points(
    p1: (f64, f64),
    p2: (f64, f64),
    p3: (f64, f64),
    window_m: (f64, f64),
) -> InverseModel {
    let ((d1, v1), (d2, v2), (d3, v3)) = (p1, p2, p3);
    let (a, b) = (v1 - v3, v2 - v3);
    let r = a * (d3 - d2) / (b * (d3 - d1));
    let d0 = (d2 - r * d1) / (r - 1.0);
    let k = a * (d1 + d0) * (d3 + d0) / (d3 - d1);
    InverseModel {
        k_vm: k,
        d0_m: d0,
        v0_v: v3 - k / (d3 + d0),
        range_min_m: window_m.0,
        range_max_m: window_m.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TYPICAL: InverseModel = InverseModel::GP2Y0A21_TYPICAL;

    #[test]
    fn the_typical_curve_has_the_stated_parameters_and_passes_its_points() {
        assert!((TYPICAL.d0_m - 1.0 / 60.0).abs() < 1e-12, "{TYPICAL:?}");
        assert!((TYPICAL.v0_v - 1.0 / 12.0).abs() < 1e-12);
        assert!((TYPICAL.k_vm - 0.258_611).abs() < 1e-6);
        for (d, v) in [(0.10, 2.30), (0.30, 0.90), (0.80, 0.40)] {
            assert!((TYPICAL.voltage_v(d) - v).abs() < 1e-12, "{d} m");
        }
        // The datasheet figure's other points, within 0.05 V.
        for (d, v) in [(0.20, 1.30), (0.40, 0.75), (0.60, 0.50)] {
            assert!((TYPICAL.voltage_v(d) - v).abs() < 0.05, "{d} m");
        }
        assert_eq!(TYPICAL.validate(), Ok(()));
    }

    #[test]
    fn the_typical_curve_reads_the_datasheet_voltages_as_its_window() {
        // 0.4 V is 80 cm, 2.3 V is 10 cm (the issue's check).
        assert!((TYPICAL.distance_m(0.4) - 0.80).abs() < 1e-9);
        assert!((TYPICAL.distance_m(2.3) - 0.10).abs() < 1e-9);
        assert!((TYPICAL.distance_m(1.277) - 0.20).abs() < 1e-3);
    }

    #[test]
    fn out_of_window_voltages_read_as_no_return_or_the_minimum_range() {
        // Below the 80 cm voltage: nothing in range.
        assert_eq!(TYPICAL.distance_m(0.39), f64::INFINITY);
        assert_eq!(TYPICAL.distance_m(0.0), f64::INFINITY);
        assert_eq!(TYPICAL.distance_m(-0.1), f64::INFINITY);
        // Above the 10 cm voltage (the peak near 7 cm is about 3.1 V): the minimum range.
        assert_eq!(TYPICAL.distance_m(2.31), 0.10);
        assert_eq!(TYPICAL.distance_m(3.1), 0.10);
        assert_eq!(TYPICAL.distance_m(5.0), 0.10);
        // Not a measurement: a fault.
        assert!(TYPICAL.distance_m(f64::NAN).is_nan());
        assert!(TYPICAL.distance_m(f64::INFINITY).is_nan());
        assert!(TYPICAL.distance_m(f64::NEG_INFINITY).is_nan());
    }

    #[test]
    fn distance_and_voltage_are_inverse_over_the_window() {
        for i in 0..=70 {
            let d = 0.10 + 0.01 * i as f64;
            let back = TYPICAL.distance_m(TYPICAL.voltage_v(d));
            assert!((back - d).abs() < 1e-12, "{d} -> {back}");
        }
        // Readings fall monotonically with voltage across the window.
        let mut last = f64::INFINITY;
        for i in 0..=200 {
            let d = TYPICAL.distance_m(0.35 + 0.01 * i as f64);
            assert!(d <= last);
            last = d;
        }
    }

    #[test]
    fn the_curve_alone_ignores_the_window() {
        assert!((TYPICAL.curve_distance_m(TYPICAL.voltage_v(1.2)) - 1.2).abs() < 1e-12);
        assert_eq!(TYPICAL.curve_distance_m(TYPICAL.v0_v), f64::INFINITY);
        assert_eq!(TYPICAL.curve_distance_m(0.0), f64::INFINITY);
        assert!(TYPICAL.voltage_v(-1.0).is_nan());
        assert!(TYPICAL.voltage_v(f64::NAN).is_nan());
        assert_eq!(TYPICAL.voltage_v(f64::INFINITY), TYPICAL.v0_v);
    }

    #[test]
    fn validate_names_the_bad_field() {
        let bad = |m: InverseModel| m.validate().map_err(|e| e.field);
        assert_eq!(
            bad(InverseModel {
                k_vm: 0.0,
                ..TYPICAL
            }),
            Err("k_vm")
        );
        assert_eq!(
            bad(InverseModel {
                v0_v: f64::NAN,
                ..TYPICAL
            }),
            Err("v0_v")
        );
        assert_eq!(
            bad(InverseModel {
                d0_m: -0.1,
                ..TYPICAL
            }),
            Err("d0_m")
        );
        assert_eq!(
            bad(InverseModel {
                range_max_m: 0.05,
                ..TYPICAL
            }),
            Err("range_max_m")
        );
        assert_eq!(
            bad(InverseModel {
                range_min_m: 0.0,
                ..TYPICAL
            }),
            Err("range_min_m")
        );
    }

    #[test]
    fn an_invalid_model_gives_nan_or_infinity_never_a_panic() {
        let upside_down = InverseModel {
            range_min_m: 0.8,
            range_max_m: 0.1,
            ..TYPICAL
        };
        for v in [-1.0, 0.0, 0.4, 1.0, 2.3, 9.0, f64::NAN] {
            let _ = upside_down.distance_m(v);
        }
        let nan = InverseModel {
            k_vm: f64::NAN,
            ..TYPICAL
        };
        assert!(nan.distance_m(1.0).is_nan());
    }
}
