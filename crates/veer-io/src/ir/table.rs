//! A measured lookup table of a sensor's curve: up to [`TABLE_CAPACITY`] points,
//! piecewise linear between them.
//!
//! For a unit whose curve the three-parameter model does not follow closely enough (a
//! different sensor family, a filter capacitor that bends the curve), or when the points
//! come straight from a calibration rig. Linear interpolation between points 5 cm apart
//! reads the typical GP2Y0A21 curve within 2 mm beyond 30 cm, but errs up to 4.5 mm
//! nearer, where the curve bends most: put the points closer together there.

use super::Curve;
use crate::error::ConfigError;

/// The most points a [`Table`] holds.
pub const TABLE_CAPACITY: usize = 32;

/// A sensor's curve as `(distance_m, voltage_v)` points, distances rising and voltages
/// falling, point by point; piecewise linear between them. The window is the first to
/// the last point's distance.
///
/// # Example
/// ```
/// use veer_io::ir::{Curve, Table};
/// const CURVE: Table = match Table::new(&[(0.10, 2.30), (0.20, 1.28), (0.40, 0.70), (0.80, 0.40)]) {
///     Ok(t) => t,
///     Err(_) => panic!("a bad table"), // at compile time
/// };
/// assert!((CURVE.distance_m(0.99) - 0.30).abs() < 1e-12); // halfway from 1.28 to 0.70 V
/// assert_eq!(CURVE.window_m(), (0.10, 0.80));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table {
    points: [(f64, f64); TABLE_CAPACITY],
    len: usize,
}

impl Table {
    /// A table of `points`, `(distance_m, voltage_v)`, nearest first.
    ///
    /// # Errors
    /// `points` (with the index of the first point at fault where there is one) unless
    /// there are 2 to [`TABLE_CAPACITY`] points, all finite, distances above zero and
    /// strictly rising, voltages strictly falling.
    pub const fn new(points: &[(f64, f64)]) -> Result<Table, ConfigError> {
        if points.len() < 2 || points.len() > TABLE_CAPACITY {
            return Err(ConfigError::field("points", "hold 2 to 32 points"));
        }
        let mut out = [(0.0, 0.0); TABLE_CAPACITY];
        let mut i = 0;
        while i < points.len() {
            let (d, v) = points[i];
            if !d.is_finite() || !v.is_finite() {
                return Err(ConfigError::entry("points", i, "be finite"));
            }
            if d <= 0.0 {
                return Err(ConfigError::entry("points", i, "have a distance > 0"));
            }
            if i > 0 {
                let (d_prev, v_prev) = points[i - 1];
                if d <= d_prev {
                    return Err(ConfigError::entry(
                        "points",
                        i,
                        "be farther than the point before",
                    ));
                }
                if v >= v_prev {
                    return Err(ConfigError::entry(
                        "points",
                        i,
                        "have a lower voltage than the point before",
                    ));
                }
            }
            out[i] = (d, v);
            i += 1;
        }
        Ok(Table {
            points: out,
            len: points.len(),
        })
    }

    /// The points, `(distance_m, voltage_v)`, nearest first.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points[..self.len]
    }

    /// The segment, as its two points, that covers `x` along one coordinate (`pick` takes
    /// it from a point); `rising` says whether that coordinate rises along the table. The
    /// end segments cover everything beyond them.
    fn segment(
        &self,
        x: f64,
        pick: fn((f64, f64)) -> f64,
        rising: bool,
    ) -> ((f64, f64), (f64, f64)) {
        let p = self.points();
        let mut i = 1;
        while i + 1 < p.len() {
            let beyond = if rising {
                x > pick(p[i])
            } else {
                x < pick(p[i])
            };
            if !beyond {
                break;
            }
            i += 1;
        }
        (p[i - 1], p[i])
    }
}

impl Curve for Table {
    /// Linear between the points (and beyond the ends along the end segments), V; NaN for
    /// NaN.
    fn voltage_v(&self, distance_m: f64) -> f64 {
        if distance_m.is_nan() {
            return f64::NAN;
        }
        let ((d0, v0), (d1, v1)) = self.segment(distance_m, |p| p.0, true);
        v0 + (v1 - v0) * (distance_m - d0) / (d1 - d0)
    }

    /// Linear between the points (and beyond the ends along the end segments), m; NaN for
    /// NaN. Never infinite: the table knows no asymptote.
    fn curve_distance_m(&self, voltage_v: f64) -> f64 {
        if voltage_v.is_nan() {
            return f64::NAN;
        }
        let ((d0, v0), (d1, v1)) = self.segment(voltage_v, |p| p.1, false);
        d0 + (d1 - d0) * (voltage_v - v0) / (v1 - v0)
    }

    fn window_m(&self) -> (f64, f64) {
        let p = self.points();
        (p[0].0, p[p.len() - 1].0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::InverseModel;

    const POINTS: [(f64, f64); 4] = [(0.10, 2.30), (0.20, 1.28), (0.40, 0.70), (0.80, 0.40)];

    fn table() -> Table {
        Table::new(&POINTS).unwrap()
    }

    #[test]
    fn it_interpolates_linearly_and_passes_its_points() {
        let t = table();
        for (d, v) in POINTS {
            assert!((t.voltage_v(d) - v).abs() < 1e-12);
            assert!((t.distance_m(v) - d).abs() < 1e-12);
        }
        assert!((t.voltage_v(0.30) - 0.99).abs() < 1e-12);
        assert!((t.distance_m(0.55) - 0.60).abs() < 1e-12);
        // The window's rule: no return below the last point, minimum range above the first.
        assert_eq!(t.distance_m(0.39), f64::INFINITY);
        assert_eq!(t.distance_m(2.9), 0.10);
        assert!(t.distance_m(f64::NAN).is_nan());
        // The curve alone extends along the end segments.
        assert!((t.curve_distance_m(0.25) - 1.0).abs() < 1e-12);
        assert!((t.voltage_v(0.05) - 2.81).abs() < 1e-12);
    }

    #[test]
    fn a_fine_table_of_the_typical_curve_reads_within_a_few_millimetres() {
        // 15 points, 5 cm apart: linear interpolation of a 1/d curve errs most near.
        let m = InverseModel::GP2Y0A21_TYPICAL;
        let mut pts = [(0.0, 0.0); 15];
        for (i, p) in pts.iter_mut().enumerate() {
            let d = 0.10 + 0.05 * i as f64;
            *p = (d, m.voltage_v(d));
        }
        let t = Table::new(&pts).unwrap();
        let mut worst_near: f64 = 0.0;
        let mut worst_far: f64 = 0.0;
        for i in 0..=700 {
            let d = 0.10 + 0.001 * i as f64;
            let e = (t.distance_m(m.voltage_v(d)) - d).abs();
            if d < 0.30 {
                worst_near = worst_near.max(e);
            } else {
                worst_far = worst_far.max(e);
            }
        }
        // Measured: 4.4 mm and 1.8 mm.
        assert!(worst_near < 0.005, "{worst_near}");
        assert!(worst_far < 0.002, "{worst_far}");
    }

    #[test]
    fn bad_tables_are_refused_naming_the_point() {
        let err = |p: &[(f64, f64)]| Table::new(p).unwrap_err();
        assert_eq!(err(&[(0.1, 2.0)]).field, "points");
        assert_eq!(err(&[(0.1, 2.0); 33]).index, None);
        assert_eq!(err(&[(0.1, 2.0), (0.2, f64::NAN)]).index, Some(1));
        assert_eq!(err(&[(0.0, 2.0), (0.2, 1.0)]).index, Some(0));
        let e = err(&[(0.1, 2.0), (0.3, 1.0), (0.2, 0.5)]);
        assert_eq!(
            (e.index, e.requirement),
            (Some(2), "be farther than the point before")
        );
        let e = err(&[(0.1, 2.0), (0.3, 1.0), (0.4, 1.0)]);
        assert_eq!(
            (e.index, e.requirement),
            (Some(2), "have a lower voltage than the point before")
        );
        // The full capacity is accepted.
        let mut full = [(0.0, 0.0); TABLE_CAPACITY];
        for (i, p) in full.iter_mut().enumerate() {
            *p = (0.1 + 0.02 * i as f64, 3.0 - 0.05 * i as f64);
        }
        assert_eq!(Table::new(&full).unwrap().points().len(), TABLE_CAPACITY);
    }

    #[test]
    fn a_two_point_table_is_one_segment() {
        let t = Table::new(&[(0.1, 2.0), (0.5, 1.0)]).unwrap();
        assert!((t.distance_m(1.5) - 0.3).abs() < 1e-12);
        assert_eq!(t.window_m(), (0.1, 0.5));
    }
}
