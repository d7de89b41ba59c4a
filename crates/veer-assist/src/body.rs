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
