//! How one sensor's distance becomes a steering angle (`g`) or a braking force (`h`).
//!
//! The paper gives two families: linear in the distance (eq. 13-14) and an inverse root
//! (eq. 28-29, `gain / d^(1/n)`). veer adds a continuous variant of the root law that falls
//! to zero at the sensor's maximum range.
//!
//! Why the continuous variant: with eq. 28 a wall that moves out of range makes the output
//! jump from `gain / d_max^(1/n)` to zero in one control period. On the robot that is a
//! step in the steering command each time a wall enters or leaves the beam (a servo kick, and
//! at speed a yaw jerk), and for braking a step in the force that the operator feels as a
//! lurch. The continuous law subtracts that offset, so the output is zero at `d_max` and
//! grows smoothly as the wall comes nearer.
//!
//! Units: `g` laws return radians, `h` laws newtons; the gain carries the unit
//! (`rad m^(1/n)` or `N m^(1/n)`, as in Table 1). Distances are metres.
use crate::real::ROOT_DOMAIN;
use crate::real::Real;

use crate::error::{ConfigError, Problem};

/// A shaping law: distance in metres to a non-negative output (radians or newtons).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shaping {
    /// No contribution at any distance.
    Off,
    /// Eq. 13-14: `max(0, q - p d)`. `p` in output units per metre, `q` in output units.
    /// The paper assumes the result is positive; veer clamps it at zero so a far wall never
    /// pulls the robot toward it.
    Linear {
        /// Slope `p_i` (eq. 13) or `p-hat_i` (eq. 14), output unit per metre, `>= 0`.
        p: Real,
        /// Offset `q_i` or `q-hat_i`, output unit, `>= 0`.
        q: Real,
    },
    /// Eq. 28-29: `gain / d^(1/n)`.
    Root {
        /// `alpha_i` (rad m^(1/n)) or `beta_i` (N m^(1/n)), `>= 0`.
        gain: Real,
        /// Root degree `n >= 1`. `n = 1, 2, 3` use exact division, `sqrt` and `cbrt`.
        n: u32,
    },
    /// `gain * (d^(-1/n) - d_max^(-1/n))`: eq. 28-29 less its value at the sensor's maximum
    /// range, so it is continuous and zero where the wall leaves the beam.
    RootContinuous {
        /// As in [`Shaping::Root`].
        gain: Real,
        /// As in [`Shaping::Root`].
        n: u32,
    },
}

/// The law as a formula of the distance `d` (m), for reports.
///
/// ```
/// use veer_assist::Shaping;
/// let law = Shaping::RootContinuous { gain: 0.169139, n: 1 };
/// assert_eq!(law.to_string(), "0.169139 (d^(-1/1) - d_max^(-1/1))");
/// assert_eq!(Shaping::Root { gain: 0.5, n: 3 }.to_string(), "0.5 / d^(1/3)");
/// ```
impl core::fmt::Display for Shaping {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Shaping::Off => f.write_str("off"),
            Shaping::Linear { p, q } => write!(f, "max(0, {q} - {p} d)"),
            Shaping::Root { gain, n } => write!(f, "{gain} / d^(1/{n})"),
            Shaping::RootContinuous { gain, n } => {
                write!(f, "{gain} (d^(-1/{n}) - d_max^(-1/{n}))")
            }
        }
    }
}

/// `d^(-1/n)` for `d > 0`: exact for the common degrees, `pow` otherwise.
#[inline]
pub(crate) fn inv_root(d: Real, n: u32) -> Real {
    RootPlan::new(n).eval(d)
}

/// `x^(-1/n)` prepared for one degree `n`: division for 1, `sqrt` for 2, [`inv_cbrt`] for
/// 3, and for 4 to 8 the same scheme as `inv_cbrt` with three fourth-order passes
/// (measured: within 0.83 ulp over 1e-3..1e3); `pow` beyond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RootPlan {
    n: u32,
    /// First-guess constant: `(1 + 1/n)` times the bits of 1.0.
    magic: crate::real::Bits,
    /// Taylor coefficients of `(1 - e)^(-1/n)`, orders 1 to 4.
    c: [Real; 4],
}

impl RootPlan {
    pub(crate) fn new(n: u32) -> RootPlan {
        let n = n.max(1);
        let a = 1.0 / n as Real;
        let c1 = a;
        let c2 = c1 * (a + 1.0) / 2.0;
        let c3 = c2 * (a + 2.0) / 3.0;
        let c4 = c3 * (a + 3.0) / 4.0;
        let one = (1.0 as Real).to_bits();
        RootPlan {
            n,
            magic: one + one / n as crate::real::Bits,
            c: [c1, c2, c3, c4],
        }
    }

    #[inline(always)]
    pub(crate) fn eval(&self, x: Real) -> Real {
        // One copy of the passes per degree: with `n` known the power is a straight run of
        // multiplications and the guess's division a multiplication, the same operations
        // in the same order as a loop over `n` (so the same bits), without its branches and
        // its 64-bit division.
        match self.n {
            1 => 1.0 / x,
            2 => 1.0 / crate::real::sqrt(x),
            3 => inv_cbrt(x),
            4 => self.eval_degree::<4>(x),
            5 => self.eval_degree::<5>(x),
            6 => self.eval_degree::<6>(x),
            7 => self.eval_degree::<7>(x),
            8 => self.eval_degree::<8>(x),
            n => crate::real::pow(x, -1.0 / n as Real),
        }
    }

    /// `x^(-1/N)` for `self.n == N` in 4..=8: three fourth-order passes from a bit-level
    /// guess within the root domain, `pow` outside it.
    #[inline(always)]
    fn eval_degree<const N: u32>(&self, x: Real) -> Real {
        if !(ROOT_DOMAIN.0..=ROOT_DOMAIN.1).contains(&x) {
            return crate::real::pow(x, -1.0 / N as Real);
        }
        let [c1, c2, c3, c4] = self.c;
        let mut r = Real::from_bits(self.magic - x.to_bits() / N as crate::real::Bits);
        for _ in 0..3 {
            let mut p = r;
            for _ in 1..N {
                p *= r;
            }
            let e = 1.0 - x * p;
            r += r * e * (c1 + e * (c2 + e * (c3 + e * c4)));
        }
        r
    }
}

/// `x^(-1/3)` for `x > 0`, within one ulp, without a division or a library call.
///
/// Why not `1 / crate::real::cbrt(x)`: libm's cbrt is correctly rounded and calls out to a
/// software FMA; with the division it was half the cost of a whole control step. Here a
/// bit-level first guess (the exponent divided by three, within 3.5 %) is refined by the
/// expansion of `(1 - e)^(-1/3)` with `e = 1 - x r^3`: to second order (error about
/// `e^3`, 2e-4), then to fourth order (error about `e^5`), which reaches rounding level
/// (measured: at most 0.87 ulp over 1e-3..1e3). Outside 1e-300..1e300, where `r^3` would
/// leave the normal range, it falls back to libm.
#[inline]
pub(crate) fn inv_cbrt(x: Real) -> Real {
    if !(ROOT_DOMAIN.0..=ROOT_DOMAIN.1).contains(&x) {
        return 1.0 / crate::real::cbrt(x);
    }
    // 4/3 of the exponent bias, less a shift that balances the guess's error over an octave
    // (for f32: the plain 4/3 of the bits of 1.0, whose larger first error the two passes
    // still bring to rounding level at single precision).
    #[cfg(not(feature = "f32"))]
    const MAGIC: crate::real::Bits = 0x553e_f100_0000_0000;
    #[cfg(feature = "f32")]
    const MAGIC: crate::real::Bits = 0x3f80_0000 + 0x3f80_0000 / 3;
    let mut r = Real::from_bits(MAGIC - x.to_bits() / 3);
    let e = 1.0 - x * (r * r * r);
    r += r * e * (1.0 / 3.0 + e * (2.0 / 9.0));
    let e = 1.0 - x * (r * r * r);
    r + r * e * (1.0 / 3.0 + e * (2.0 / 9.0 + e * (14.0 / 81.0 + e * (35.0 / 243.0))))
}

impl Shaping {
    /// The root degree of a root law, `None` for the others.
    pub const fn root_degree(&self) -> Option<u32> {
        match *self {
            Shaping::Root { n, .. } | Shaping::RootContinuous { n, .. } => Some(n),
            _ => None,
        }
    }

    /// Output at distance `d_m` (metres, at least the sensor's minimum range) for a sensor
    /// whose maximum range is `range_max_m`. Never negative for a valid law.
    ///
    /// # Example
    /// ```
    /// use veer_assist::Shaping;
    /// // Fig. 5: alpha = 0.5, n = 2, at d = 0.25 m: 0.5 / 0.5 = 1.0 rad.
    /// let g = Shaping::Root { gain: 0.5, n: 2 };
    /// assert!((g.value(0.25, 0.8) - 1.0).abs() < 1e-12);
    /// ```
    pub fn value(&self, d_m: Real, range_max_m: Real) -> Real {
        match *self {
            Shaping::Off => 0.0,
            Shaping::Linear { p, q } => (q - p * d_m).max(0.0),
            Shaping::Root { gain, n } => gain * inv_root(d_m, n),
            Shaping::RootContinuous { gain, n } => {
                (gain * (inv_root(d_m, n) - inv_root(range_max_m, n))).max(0.0)
            }
        }
    }

    /// `value` given a precomputed `d^(-1/n)` (and `d_max^(-1/n)`), so steering and braking
    /// laws of the same degree share one root per sensor and step.
    #[inline]
    pub(crate) fn value_with_root(&self, d_m: Real, inv_root_d: Real, inv_root_max: Real) -> Real {
        match *self {
            Shaping::Off => 0.0,
            Shaping::Linear { p, q } => (q - p * d_m).max(0.0),
            Shaping::Root { gain, .. } => gain * inv_root_d,
            Shaping::RootContinuous { gain, .. } => (gain * (inv_root_d - inv_root_max)).max(0.0),
        }
    }

    /// Derivative of the output with respect to distance at `d_m` (output unit per metre).
    /// The linearisation of eq. 28-29 into eq. 13-14 uses `p = -slope`.
    pub fn slope(&self, d_m: Real, range_max_m: Real) -> Real {
        match *self {
            Shaping::Off => 0.0,
            Shaping::Linear { p, q } => {
                if q - p * d_m > 0.0 {
                    -p
                } else {
                    0.0
                }
            }
            Shaping::Root { gain, n } | Shaping::RootContinuous { gain, n } => {
                if matches!(self, Shaping::RootContinuous { .. }) && d_m >= range_max_m {
                    return 0.0;
                }
                // d/dd [gain d^(-1/n)] = -(gain / n) d^(-1/n) / d
                -(gain / n as Real) * inv_root(d_m, n) / d_m
            }
        }
    }

    /// Checks the law's parameters.
    ///
    /// # Errors
    /// [`ConfigError::Sensor`] for sensor `index`, with `field` naming the law (for example
    /// `"steer"`).
    pub fn validate(&self, index: usize, field: &'static str) -> Result<(), ConfigError> {
        let err = |problem| {
            Err(ConfigError::Sensor {
                index,
                field,
                problem,
            })
        };
        let (a, b) = match *self {
            Shaping::Off => return Ok(()),
            Shaping::Linear { p, q } => (p, q),
            Shaping::Root { gain, n } | Shaping::RootContinuous { gain, n } => {
                if n == 0 {
                    return err(Problem::ZeroRootDegree);
                }
                (gain, 0.0)
            }
        };
        if !a.is_finite() || !b.is_finite() {
            return err(Problem::NonFinite);
        }
        if a < 0.0 || b < 0.0 {
            return err(Problem::Negative);
        }
        Ok(())
    }

    /// The same law with its gain (or `p` and `q`) multiplied by `scale`.
    pub fn scaled(&self, scale: Real) -> Shaping {
        match *self {
            Shaping::Off => Shaping::Off,
            Shaping::Linear { p, q } => Shaping::Linear {
                p: p * scale,
                q: q * scale,
            },
            Shaping::Root { gain, n } => Shaping::Root {
                gain: gain * scale,
                n,
            },
            Shaping::RootContinuous { gain, n } => Shaping::RootContinuous {
                gain: gain * scale,
                n,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_law_by_hand() {
        // Table 1, alpha_1 = 2.0e-3 rad m^(1/3), n = 3, d = 0.125 m:
        // cbrt(0.125) = 0.5, so g = 2.0e-3 / 0.5 = 4.0e-3 rad.
        let g = Shaping::Root { gain: 2.0e-3, n: 3 };
        assert!((g.value(0.125, 0.8) - 4.0e-3).abs() < 1e-15);
        // n = 1: 0.5 / 0.2 = 2.5; n = 5: 0.5 / 0.03125^(1/5) = 0.5 / 0.5 = 1.0.
        assert!((Shaping::Root { gain: 0.5, n: 1 }.value(0.2, 0.8) - 2.5).abs() < 1e-15);
        assert!((Shaping::Root { gain: 0.5, n: 5 }.value(0.03125, 0.8) - 1.0).abs() < 1e-12);
    }

    #[test]
    #[cfg(not(feature = "f32"))] // its edge values are f64s
    fn inverse_cube_root_is_within_an_ulp_or_two() {
        // against libm's correctly rounded cbrt, over the sensor range and far beyond
        let mut x = 1e-6;
        while x < 1e6 {
            let expected = 1.0 / crate::real::cbrt(x);
            let got = inv_cbrt(x);
            assert!(
                (got - expected).abs() <= 2.0 * Real::EPSILON * expected,
                "{x}: {got} vs {expected}"
            );
            x *= 1.0137;
        }
        for x in [
            Real::MIN_POSITIVE,
            1e-310,
            1e301,
            Real::MAX,
            0.125,
            1.0,
            8.0,
        ] {
            let expected = 1.0 / crate::real::cbrt(x);
            assert!(
                (inv_cbrt(x) - expected).abs() <= 2.0 * Real::EPSILON * expected,
                "{x}"
            );
        }
        assert_eq!(inv_cbrt(0.125), 2.0);
    }

    #[test]
    fn general_roots_are_within_an_ulp_or_two() {
        for n in 1..=12u32 {
            let plan = RootPlan::new(n);
            let mut x = 1e-5;
            while x < 1e5 {
                let expected = crate::real::pow(x, -1.0 / n as Real);
                let got = plan.eval(x);
                // pow itself is within about an ulp; allow two each side
                assert!(
                    (got - expected).abs() <= 4.0 * Real::EPSILON * expected,
                    "n {n}, {x}: {got} vs {expected}"
                );
                x *= 1.0173;
            }
        }
        assert_eq!(RootPlan::new(4).eval(16.0), 0.5);
    }

    #[test]
    fn each_degrees_own_passes_give_the_bits_of_the_loop_over_the_degree() {
        // The passes as a loop over a run-time degree, as they were written first.
        fn looped(plan: &RootPlan, x: Real) -> Real {
            let [c1, c2, c3, c4] = plan.c;
            let mut r = Real::from_bits(plan.magic - x.to_bits() / plan.n as crate::real::Bits);
            for _ in 0..3 {
                let mut p = r;
                for _ in 1..plan.n {
                    p *= r;
                }
                let e = 1.0 - x * p;
                r += r * e * (c1 + e * (c2 + e * (c3 + e * c4)));
            }
            r
        }
        for n in 4..=8 {
            let plan = RootPlan::new(n);
            let mut x: Real = 1e-4;
            while x < 1e4 {
                assert_eq!(
                    plan.eval(x).to_bits(),
                    looped(&plan, x).to_bits(),
                    "n {n}, {x}"
                );
                x *= 1.0007;
            }
        }
    }

    #[test]
    fn continuous_root_is_zero_at_max_range() {
        let g = Shaping::RootContinuous { gain: 0.5, n: 2 };
        assert!(g.value(0.8, 0.8).abs() < 1e-15);
        // 0.5 * (1/sqrt(0.25) - 1/sqrt(1.0)) = 0.5 * (2 - 1) = 0.5
        assert!((g.value(0.25, 1.0) - 0.5).abs() < 1e-15);
        assert_eq!(g.value(0.9, 0.8), 0.0);
    }

    #[test]
    fn linear_law_by_hand_and_never_negative() {
        // eq. 13 with p = 2 rad/m, q = 0.6 rad: at 0.1 m, 0.6 - 0.2 = 0.4 rad; at 0.5 m, 0.
        let g = Shaping::Linear { p: 2.0, q: 0.6 };
        assert!((g.value(0.1, 0.8) - 0.4).abs() < 1e-15);
        assert_eq!(g.value(0.5, 0.8), 0.0);
        assert_eq!(g.slope(0.1, 0.8), -2.0);
        assert_eq!(g.slope(0.5, 0.8), 0.0);
    }

    #[test]
    fn slope_matches_finite_difference() {
        for law in [
            Shaping::Root { gain: 0.3, n: 1 },
            Shaping::Root { gain: 0.3, n: 3 },
            Shaping::RootContinuous { gain: 0.3, n: 4 },
        ] {
            let (d, h) = (0.3, 1e-6);
            let fd = (law.value(d + h, 0.8) - law.value(d - h, 0.8)) / (2.0 * h);
            assert!((law.slope(d, 0.8) - fd).abs() < 1e-6, "{law:?}");
        }
    }

    #[test]
    fn validation_rejects_bad_laws() {
        assert!(
            Shaping::Root { gain: 1.0, n: 0 }
                .validate(0, "steer")
                .is_err()
        );
        assert!(
            Shaping::Root { gain: -1.0, n: 1 }
                .validate(0, "steer")
                .is_err()
        );
        assert!(
            Shaping::Linear {
                p: Real::NAN,
                q: 0.0
            }
            .validate(0, "brake")
            .is_err()
        );
        assert!(
            Shaping::RootContinuous { gain: 0.1, n: 7 }
                .validate(0, "brake")
                .is_ok()
        );
    }
}
