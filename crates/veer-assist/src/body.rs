//! The robot's body as the point-based laws see it: a rectangle about the centre of gravity
//! carried on a kinematic bicycle, and the exact arc length it can travel at a constant
//! curvature before it touches a point.
//!
//! Frame (internal): origin at the rear axle, `x` forward, `y` left, metres. Curvature
//! `kappa = tan(delta) / wheelbase`, 1/m, positive turning left.
use crate::real::Real;

use crate::error::{ConfigError, Problem};

/// The body of a car-like robot: a rectangle around the centre of gravity, and where its
/// axles are. Lengths in metres, measured from the centre of gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// Body extent ahead of the centre of gravity, m (default 0.15, veer's robot).
    pub front_m: Real,
    /// Body extent behind the centre of gravity, m (default 0.11).
    pub rear_m: Real,
    /// Half the body's width, m (default 0.08).
    pub half_width_m: Real,
    /// Wheelbase `a + b`, m (default 0.16, Table 1).
    pub wheelbase_m: Real,
    /// Distance `b` of the rear axle behind the centre of gravity, m (default 0.07).
    pub rear_axle_m: Real,
}

impl Footprint {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Footprint = Footprint {
        front_m: 0.15,
        rear_m: 0.11,
        half_width_m: 0.08,
        wheelbase_m: 0.16,
        rear_axle_m: 0.07,
    };
}

impl Default for Footprint {
    fn default() -> Self {
        Footprint::DEFAULT
    }
}

impl Footprint {
    /// Checks every field: finite, positive and at most 10 m (the rear axle may sit at the
    /// centre of gravity, but not behind the body). `fields` names them in errors, in the
    /// order `front_m, rear_m, half_width_m, wheelbase_m, rear_axle_m`.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field.
    pub fn validate(&self, fields: [&'static str; 5]) -> Result<(), ConfigError> {
        let [front, rear, half, wheelbase, axle] = fields;
        check_fields(
            &[
                (front, self.front_m),
                (rear, self.rear_m),
                (half, self.half_width_m),
                (wheelbase, self.wheelbase_m),
            ],
            &[(axle, self.rear_axle_m)],
        )?;
        for (field, v) in [
            (front, self.front_m),
            (rear, self.rear_m),
            (half, self.half_width_m),
            (wheelbase, self.wheelbase_m),
        ] {
            if v > 10.0 {
                return Err(ConfigError::Setting {
                    field,
                    problem: Problem::TooLarge,
                });
            }
        }
        if self.rear_axle_m > self.rear_m {
            return Err(ConfigError::Setting {
                field: axle,
                problem: Problem::TooLarge,
            });
        }
        Ok(())
    }

    /// Curvature of the path at steering `steer_rad`, 1/m (left positive).
    pub fn curvature(&self, steer_rad: Real) -> Real {
        crate::real::tan(steer_rad) / self.wheelbase_m
    }
}

/// Every value finite; `positive` ones above zero, `non_negative` ones at least zero.
pub(crate) fn check_fields(
    positive: &[(&'static str, Real)],
    non_negative: &[(&'static str, Real)],
) -> Result<(), ConfigError> {
    let err = |field, problem| Err(ConfigError::Setting { field, problem });
    for &(field, v) in positive.iter().chain(non_negative) {
        if !v.is_finite() {
            return err(field, Problem::NonFinite);
        }
    }
    for &(field, v) in positive {
        if v <= 0.0 {
            return err(field, Problem::NotPositive);
        }
    }
    for &(field, v) in non_negative {
        if v < 0.0 {
            return err(field, Problem::Negative);
        }
    }
    Ok(())
}

/// The body rectangle in the rear-axle frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Body {
    pub x_rear: Real,
    pub x_front: Real,
    pub half_width: Real,
    /// Farthest body point from the rear axle, m.
    pub reach: Real,
}

impl Body {
    pub fn of(fp: &Footprint) -> Body {
        let x_front = fp.front_m + fp.rear_axle_m;
        let x_rear = fp.rear_axle_m - fp.rear_m;
        let w = fp.half_width_m;
        let far = x_front.max(-x_rear);
        let reach = crate::real::sqrt(far * far + w * w);
        Body {
            x_rear,
            x_front,
            half_width: w,
            reach,
        }
    }

    /// Distance from the point `(x, y)` to the body rectangle, m, and the unit vector from
    /// the rectangle's nearest point to it (`None` if the point is inside).
    #[cfg_attr(not(feature = "baselines"), allow(dead_code))]
    pub fn distance(&self, x: Real, y: Real) -> (Real, Option<(Real, Real)>) {
        let cx = x.clamp(self.x_rear, self.x_front);
        let cy = y.clamp(-self.half_width, self.half_width);
        let (dx, dy) = (x - cx, y - cy);
        let d = crate::real::sqrt(dx * dx + dy * dy);
        if d > 0.0 {
            (d, Some((dx / d, dy / d)))
        } else {
            (0.0, None)
        }
    }

    /// Whether the body grown by `margin` holds the point `(x, y)`.
    #[cfg_attr(not(feature = "baselines"), allow(dead_code))]
    pub fn holds(&self, x: Real, y: Real, margin: Real) -> bool {
        Rect {
            x0: self.x_rear - margin,
            x1: self.x_front + margin,
            w: self.half_width + margin,
        }
        .contains(x, y)
    }

    /// A conservative bound on where the body grown by `margin` goes while the rear axle
    /// travels up to `cap` metres at curvature `kappa` (1/m, left positive): for every point
    /// [`Sweep::may_reach`] turns down, [`Body::contact`] with the same `kappa` and `margin`
    /// gives at least `cap`. Worked out once per steering, it spares the exact contact (four
    /// to eight `atan2`) for the points beside and behind the path.
    pub fn sweep(&self, kappa: Real, margin: Real, cap: Real) -> Sweep {
        // Straight (as `Rect::contact`, below 1e-6 1/m) the exact test is already cheap.
        if kappa.is_nan() || kappa.abs() < 1e-6 {
            return Sweep::ANY;
        }
        let grown = Rect {
            x0: self.x_rear - margin,
            x1: self.x_front + margin,
            w: self.half_width + margin,
        };
        // As `Rect::contact`: a right turn mirrored into a left one, about the turning
        // centre `(0, r)`, where the grown rectangle spans x0..x1 by y0..y1.
        let sign = if kappa < 0.0 { -1.0 } else { 1.0 };
        let kappa = kappa.abs();
        let r = 1.0 / kappa;
        let (x0, x1) = (grown.x0, grown.x1);
        let (y0, y1) = (-grown.w - r, grown.w - r);
        // The radii the rectangle covers about the centre: a point on a circle outside them
        // never meets it.
        let near_x = if x0 > 0.0 {
            x0
        } else if x1 < 0.0 {
            -x1
        } else {
            0.0
        };
        let near_y = if y1 < 0.0 { -y1 } else { 0.0 };
        let inner = (near_x * near_x + near_y * near_y) * (1.0 - SWEEP_SLACK);
        let outer = ((x0 * x0).max(x1 * x1) + y0 * y0) * (1.0 + SWEEP_SLACK);
        // The angles it covers: with the centre off its side (y1 < 0) and the rear axle
        // between the rectangle's ends (x0 <= 0 <= x1, as every valid footprint has it), the
        // rectangle lies below the centre, between the angles of its inner corners (x0, y1)
        // and (x1, y1), less than a half turn apart. A point turns clockwise about the centre
        // by `kappa` per metre, so it meets the rectangle within `cap` only from the angles
        // up to `cap * kappa` beyond them. The edges are rotated outward by the slack.
        let mut sector = None;
        if y1 < 0.0 && x0 <= 0.0 && x1 >= 0.0 {
            let span = crate::real::atan2(y1 * (x0 - x1), x0 * x1 + y1 * y1);
            let turn = cap * kappa + SWEEP_SLACK;
            let width = span + turn + SWEEP_SLACK;
            if width < crate::real::consts::TAU - SWEEP_SLACK {
                let (st, ct) = (crate::real::sin(turn), crate::real::cos(turn));
                sector = Some(Sector {
                    // (x0, y1) turned clockwise by atan(SWEEP_SLACK) (and lengthened a
                    // little, which the cross products do not mind).
                    a: (x0 + SWEEP_SLACK * y1, y1 - SWEEP_SLACK * x0),
                    // (x1, y1) turned counterclockwise by `turn`.
                    b: (x1 * ct - y1 * st, x1 * st + y1 * ct),
                    wide: width > crate::real::consts::PI,
                });
            }
        }
        Sweep {
            bound: Some(Bound {
                sign,
                r,
                inner,
                outer,
                sector,
            }),
        }
    }

    /// Arc length the rear axle travels at curvature `kappa` (1/m, left positive) before
    /// the body grown by `margin` reaches the point `(x, y)`; if the point is already inside
    /// the grown body, before the body itself does (0 if inside it). Infinite if never.
    pub fn contact(&self, x: Real, y: Real, kappa: Real, margin: Real) -> Real {
        let grown = Rect {
            x0: self.x_rear - margin,
            x1: self.x_front + margin,
            w: self.half_width + margin,
        };
        if !grown.contains(x, y) {
            return grown.contact(x, y, kappa);
        }
        let own = Rect {
            x0: self.x_rear,
            x1: self.x_front,
            w: self.half_width,
        };
        if own.contains(x, y) {
            0.0
        } else {
            own.contact(x, y, kappa)
        }
    }
}

/// Relative slack of [`Sweep`]'s bounds (radians for its angles), far above the rounding
/// of `Rect::contact` (a few ulps), so the bound never turns down a point the exact
/// contact puts within the cap.
const SWEEP_SLACK: Real = 1e4 * Real::EPSILON;

/// A conservative bound on the region a grown body sweeps along an arc ([`Body::sweep`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sweep {
    /// `None`: no bound (every point may be reached).
    bound: Option<Bound>,
}

#[derive(Clone, Copy, Debug)]
struct Bound {
    /// -1 mirrors a right turn into a left one.
    sign: Real,
    /// Turning radius, m; the centre is at `(0, r)` after the mirror.
    r: Real,
    /// Squared radii about the centre between which the body lies, m^2 (with slack).
    inner: Real,
    outer: Real,
    sector: Option<Sector>,
}

/// The angles about the turning centre a point must be at to be reached: from the direction
/// of `a` counterclockwise to that of `b` (vectors, not unit), more than a half turn if `wide`.
#[derive(Clone, Copy, Debug)]
struct Sector {
    a: (Real, Real),
    b: (Real, Real),
    wide: bool,
}

impl Sweep {
    const ANY: Sweep = Sweep { bound: None };

    /// Whether the body may reach the point `(x, y)` (rear-axle frame) within the cap:
    /// `false` only where [`Body::contact`] is at least the cap (NaN inputs: `true`).
    #[inline]
    pub fn may_reach(&self, x: Real, y: Real) -> bool {
        let Some(b) = &self.bound else {
            return true;
        };
        let (qx, qy) = (x, b.sign * y - b.r);
        let rho2 = qx * qx + qy * qy;
        if rho2 < b.inner || rho2 > b.outer {
            return false;
        }
        let Some(s) = &b.sector else {
            return true;
        };
        // Cross products with the sector's edges: positive on the counterclockwise side.
        let from_a = s.a.0 * qy - s.a.1 * qx;
        let to_b = qx * s.b.1 - qy * s.b.0;
        if s.wide {
            // Outside a sector of more than a half turn: strictly within the rest, which is
            // less than one.
            !(from_a < 0.0 && to_b < 0.0)
        } else {
            !(from_a < 0.0 || to_b < 0.0)
        }
    }
}

/// An axis-aligned rectangle `x0..x1` by `-w..w` in the rear-axle frame.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: Real,
    x1: Real,
    w: Real,
}

impl Rect {
    fn contains(&self, x: Real, y: Real) -> bool {
        x >= self.x0 && x <= self.x1 && y.abs() <= self.w
    }

    /// For a point outside: the arc length to first contact (infinite if none).
    fn contact(&self, x: Real, y: Real, kappa: Real) -> Real {
        if kappa.abs() < 1e-6 {
            // Straight ahead: the point comes back along x.
            return if y.abs() <= self.w && x > self.x1 {
                x - self.x1
            } else {
                Real::INFINITY
            };
        }
        // Mirror a right turn into a left one (the rectangle is symmetric).
        let (y, kappa) = if kappa < 0.0 {
            (-y, -kappa)
        } else {
            (y, kappa)
        };
        let r = 1.0 / kappa;
        // About the turning centre (0, r) the point turns clockwise relative to the body;
        // in centre coordinates the rectangle spans x0..x1 by (-w - r)..(w - r).
        let (qx, qy) = (x, y - r);
        let rho2 = qx * qx + qy * qy;
        let (y0, y1) = (-self.w - r, self.w - r);
        let alpha = crate::real::atan2(qy, qx);
        let mut first = Real::INFINITY;
        let mut consider = |ex: Real, ey: Real| {
            let theta = crate::real::atan2(ey, ex);
            let tau = crate::real::consts::TAU;
            let mut turn = alpha - theta;
            while turn < 0.0 {
                turn += tau;
            }
            while turn >= tau {
                turn -= tau;
            }
            if turn < first {
                first = turn;
            }
        };
        for ex in [self.x0, self.x1] {
            let h = rho2 - ex * ex;
            if h >= 0.0 {
                let ey = crate::real::sqrt(h);
                for ey in [ey, -ey] {
                    if ey >= y0 && ey <= y1 {
                        consider(ex, ey);
                    }
                }
            }
        }
        for ey in [y0, y1] {
            let h = rho2 - ey * ey;
            if h >= 0.0 {
                let ex = crate::real::sqrt(h);
                for ex in [ex, -ex] {
                    if ex >= self.x0 && ex <= self.x1 {
                        consider(ex, ey);
                    }
                }
            }
        }
        first * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn body() -> Body {
        Body::of(&Footprint::DEFAULT)
    }

    #[test]
    fn the_sweep_turns_down_the_walls_beside_and_behind_a_gentle_turn() {
        let b = body();
        // Left turn of 2 m radius, 0.12 m margin, over 0.5 m.
        let sweep = b.sweep(0.5, 0.12, 0.5);
        // Walls 0.35 m either side, beside and behind the body: not reached.
        for x in [-0.4, -0.2, 0.0, 0.1] {
            for y in [0.35, -0.35] {
                assert!(!sweep.may_reach(x, y), "({x}, {y})");
                assert!(b.contact(x, y, 0.5, 0.12) >= 0.5);
            }
        }
        // A point ahead on the path may be.
        assert!(sweep.may_reach(0.5, 0.05));
        assert!(b.contact(0.5, 0.05, 0.5, 0.12) < 0.5);
        // Behind on the centre line: reached only after most of a circle (about 12 m), so
        // turned down within 0.5 m but not without a cap.
        assert!(!sweep.may_reach(-0.4, 0.0));
        let around = b.contact(-0.4, 0.0, 0.5, 0.12);
        assert!(around.is_finite() && around > 10.0, "{around}");
        assert!(b.sweep(0.5, 0.12, Real::INFINITY).may_reach(-0.4, 0.0));
        // Straight on there is no bound.
        assert!(b.sweep(0.0, 0.12, 0.5).may_reach(-0.4, 0.35));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        /// Every point the sweep turns down has an exact contact of at least the cap, so a
        /// scan for the shortest contact below the cap gives the same bits with and without
        /// it.
        #[test]
        fn the_sweep_turns_down_only_points_the_contact_puts_beyond_the_cap(
            x in -1.5f64..1.5,
            y in -1.5f64..1.5,
            kappa in prop_oneof![-8.0f64..8.0, -1e-3f64..1e-3, Just(1e-6), Just(-5.0)],
            margin in 0.0f64..0.2,
            cap in 0.0f64..3.0,
        ) {
            let (x, y, kappa, margin, cap) =
                (x as Real, y as Real, kappa as Real, margin as Real, cap as Real);
            let b = body();
            if !b.sweep(kappa, margin, cap).may_reach(x, y) {
                let s = b.contact(x, y, kappa, margin);
                prop_assert!(s >= cap || s.is_nan(), "({x}, {y}) kappa {kappa} margin {margin}: {s} < {cap}");
            }
        }

        /// Points near the edge of the swept region, where rounding would show first.
        #[test]
        fn the_sweep_is_safe_at_the_edge_of_the_region(
            k in 0.05f64..6.0,
            left in any::<bool>(),
            angle in -3.2f64..3.2,
            rim in prop_oneof![Just(0.0f64), Just(1.0f64), 0.0f64..1.0],
            margin in 0.0f64..0.2,
            cap in 0.01f64..2.0,
        ) {
            // A point on the circle through a corner of the grown body about the turning
            // centre, at any angle: on the inner or outer rim of the annulus or between.
            let (k, angle, rim, margin, cap) =
                (k as Real, angle as Real, rim as Real, margin as Real, cap as Real);
            let b = body();
            let kappa = if left { k } else { -k };
            let r = 1.0 / k;
            let w = b.half_width + margin;
            let inner = if r > w { r - w } else { 0.0 };
            let outer = crate::real::sqrt(
                (b.x_front + margin) * (b.x_front + margin) + (w + r) * (w + r),
            );
            let rho = inner + (outer - inner) * rim;
            let (qx, qy) = (rho * crate::real::cos(angle), rho * crate::real::sin(angle));
            let (x, y) = (qx, if left { qy + r } else { -(qy + r) });
            if !b.sweep(kappa, margin, cap).may_reach(x, y) {
                let s = b.contact(x, y, kappa, margin);
                prop_assert!(s >= cap || s.is_nan(), "({x}, {y}) kappa {kappa}: {s} < {cap}");
            }
        }
    }
}
