//! Oriented rectangles (the robot footprint), and their prepared form for trig-free
//! queries.

use super::Vec2;

/// An oriented rectangle, typically the robot footprint, in the world frame.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct OrientedRect {
    /// Centre of the rectangle (m, world frame).
    pub centre: Vec2,
    /// Direction of the rectangle's length axis, radians counter-clockwise from world `+x`.
    pub heading_rad: f64,
    /// Half of the extent along the heading (m).
    pub half_length_m: f64,
    /// Half of the extent perpendicular to the heading (m).
    pub half_width_m: f64,
}

impl OrientedRect {
    /// Footprint of a robot whose reference point (e.g. centre of gravity) is at
    /// `(x_m, y_m)` with heading `heading_rad` (radians CCW from world `+x`); the rectangle
    /// centre sits `centre_offset_m` metres ahead of the reference point along the heading
    /// (negative: behind).
    pub fn from_pose(
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
        centre_offset_m: f64,
        half_length_m: f64,
        half_width_m: f64,
    ) -> OrientedRect {
        let (s, c) = heading_rad.sin_cos();
        OrientedRect {
            centre: Vec2::new(x_m + centre_offset_m * c, y_m + centre_offset_m * s),
            heading_rad,
            half_length_m,
            half_width_m,
        }
    }

    /// The four corners (m, world frame), counter-clockwise starting front-left:
    /// front-left, rear-left, rear-right, front-right.
    pub fn corners(&self) -> [Vec2; 4] {
        self.prepare().corners()
    }

    /// Precomputes the axes (one `sin_cos`) for repeated or trig-free queries.
    #[inline]
    pub fn prepare(&self) -> PreparedRect {
        let (s, c) = self.heading_rad.sin_cos();
        PreparedRect::from_axes(
            self.centre,
            Vec2::new(c, s),
            self.half_length_m,
            self.half_width_m,
        )
    }
}

/// An oriented rectangle with precomputed axes, for trig-free queries in the hot loop
/// (e.g. when the caller already has `cos`/`sin` of the heading). World frame, metres.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PreparedRect {
    /// Centre (m, world frame).
    pub centre: Vec2,
    /// Unit vector along the length axis (heading direction), world frame.
    pub fwd: Vec2,
    /// Half length along `fwd` (m).
    pub half_length_m: f64,
    /// Half width along `fwd.perp()` (m).
    pub half_width_m: f64,
    /// Half extents of the world-frame AABB (m), slightly inflated (conservative).
    pub(super) aabb_half: Vec2,
}

impl PreparedRect {
    /// Builds the rectangle from its centre, the unit heading vector
    /// `fwd_unit = (cos h, sin h)` and half extents (m). `fwd_unit` must be unit length.
    #[inline]
    pub fn from_axes(
        centre: Vec2,
        fwd_unit: Vec2,
        half_length_m: f64,
        half_width_m: f64,
    ) -> PreparedRect {
        let (c, s) = (fwd_unit.x.abs(), fwd_unit.y.abs());
        let ex = half_length_m * c + half_width_m * s;
        let ey = half_length_m * s + half_width_m * c;
        // Conservative inflation: the AABB is only a broad-phase reject, so rounding in the
        // corner computation can never turn an exact touch into a miss.
        let pad = (ex + ey) * 1e-12;
        PreparedRect {
            centre,
            fwd: fwd_unit,
            half_length_m,
            half_width_m,
            aabb_half: Vec2::new(ex + pad, ey + pad),
        }
    }

    /// World point -> rectangle-local coordinates (`x` along `fwd`, `y` to its left).
    #[inline]
    pub(super) fn localize(&self, p: Vec2) -> Vec2 {
        let r = p.sub(self.centre);
        Vec2::new(
            r.x * self.fwd.x + r.y * self.fwd.y,
            r.y * self.fwd.x - r.x * self.fwd.y,
        )
    }

    /// Rectangle-local coordinates -> world point.
    #[inline]
    pub(super) fn globalize(&self, l: Vec2) -> Vec2 {
        Vec2::new(
            self.centre.x + l.x * self.fwd.x - l.y * self.fwd.y,
            self.centre.y + l.x * self.fwd.y + l.y * self.fwd.x,
        )
    }

    /// The four corners (m, world frame): front-left, rear-left, rear-right, front-right.
    pub fn corners(&self) -> [Vec2; 4] {
        let (l, w) = (self.half_length_m, self.half_width_m);
        [
            self.globalize(Vec2::new(l, w)),
            self.globalize(Vec2::new(-l, w)),
            self.globalize(Vec2::new(-l, -w)),
            self.globalize(Vec2::new(l, -w)),
        ]
    }

    #[inline]
    pub(super) fn aabb_overlaps(&self, min: Vec2, max: Vec2) -> bool {
        let c = self.centre;
        let h = self.aabb_half;
        min.x <= c.x + h.x && max.x >= c.x - h.x && min.y <= c.y + h.y && max.y >= c.y - h.y
    }

    /// Distance from a local point to the (solid) rectangle, m.
    #[inline]
    pub(super) fn local_point_distance(&self, p: Vec2) -> f64 {
        let dx = (p.x.abs() - self.half_length_m).max(0.0);
        let dy = (p.y.abs() - self.half_width_m).max(0.0);
        dx.hypot(dy)
    }

    /// Closed-set SAT overlap test of a local-frame segment `a`..`b` with the rectangle.
    #[inline]
    pub(super) fn local_segment_overlaps(&self, a: Vec2, b: Vec2) -> bool {
        let (hl, hw) = (self.half_length_m, self.half_width_m);
        if a.x.min(b.x) > hl || a.x.max(b.x) < -hl || a.y.min(b.y) > hw || a.y.max(b.y) < -hw {
            return false;
        }
        let d = b.sub(a);
        d.cross(a).abs() <= hl * d.y.abs() + hw * d.x.abs()
    }
}
