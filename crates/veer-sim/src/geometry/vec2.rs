//! The 2D vector of the world geometry, in metres.

use std::ops::{Add, Mul, Neg, Sub};

/// A 2D vector / point in metres (world frame unless stated otherwise).
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct Vec2 {
    /// `x` component, metres.
    pub x: f64,
    /// `y` component, metres.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector / world origin.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// Creates a vector from its components (metres).
    #[inline]
    pub const fn new(x: f64, y: f64) -> Vec2 {
        Vec2 { x, y }
    }

    /// Unit vector at `angle_rad` radians counter-clockwise from `+x`.
    #[inline]
    pub fn from_angle(angle_rad: f64) -> Vec2 {
        let (s, c) = angle_rad.sin_cos();
        Vec2 { x: c, y: s }
    }

    /// Component-wise sum `self + o`.
    #[inline]
    #[allow(clippy::should_implement_trait)] // also implemented; inherent so no `use std::ops` is needed
    pub fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }

    /// Component-wise difference `self - o`.
    #[inline]
    #[allow(clippy::should_implement_trait)] // also implemented; inherent so no `use std::ops` is needed
    pub fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }

    /// Scales both components by `k`.
    #[inline]
    pub fn scale(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }

    /// Dot product.
    #[inline]
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// 2D cross product (z component of the 3D cross product): `self.x*o.y - self.y*o.x`.
    /// Positive when `o` is counter-clockwise from `self`.
    #[inline]
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Squared Euclidean length (m²).
    #[inline]
    pub fn length_squared(self) -> f64 {
        self.dot(self)
    }

    /// Euclidean length (m).
    #[inline]
    pub fn length(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Euclidean distance to `o` (m).
    #[inline]
    pub fn distance(self, o: Vec2) -> f64 {
        self.sub(o).length()
    }

    /// Unit vector in the same direction; returns [`Vec2::ZERO`] when the length is zero or
    /// not finite.
    #[inline]
    pub fn normalized(self) -> Vec2 {
        let l = self.length();
        if l > 0.0 && l.is_finite() {
            Vec2::new(self.x / l, self.y / l)
        } else {
            Vec2::ZERO
        }
    }

    /// The vector rotated by +90° (counter-clockwise): `(-y, x)`.
    #[inline]
    pub fn perp(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }

    /// The vector rotated counter-clockwise by `angle_rad` radians.
    #[inline]
    pub fn rotated(self, angle_rad: f64) -> Vec2 {
        let (s, c) = angle_rad.sin_cos();
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }

    /// Mirror image about the world `x` axis: `(x, -y)`.
    #[inline]
    pub fn mirrored_y(self) -> Vec2 {
        Vec2::new(self.x, -self.y)
    }

    /// `true` when both components are finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }

    #[inline]
    pub(super) fn min(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x.min(o.x), self.y.min(o.y))
    }

    #[inline]
    pub(super) fn max(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x.max(o.x), self.y.max(o.y))
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::add(self, o)
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::sub(self, o)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, k: f64) -> Vec2 {
        self.scale(k)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}
