//! The precomputed primitives a [`World`](super::World) is flattened into (segments, discs,
//! solid regions, a prepared ray) and the exact tests of a prepared rectangle against them,
//! shared by the linear scan and the broadphase [`grid`](super::grid).

use super::{PreparedRect, Vec2};

/// Precomputed segment primitive.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(super) struct Seg {
    pub(super) a: Vec2,
    pub(super) b: Vec2,
    /// `b - a`.
    pub(super) d: Vec2,
    pub(super) min: Vec2,
    pub(super) max: Vec2,
}

impl Seg {
    pub(super) fn new(a: Vec2, b: Vec2) -> Seg {
        Seg {
            a,
            b,
            d: b.sub(a),
            min: a.min(b),
            max: a.max(b),
        }
    }

    pub(super) fn mirrored_y(&self) -> Seg {
        Seg {
            a: self.a.mirrored_y(),
            b: self.b.mirrored_y(),
            d: self.d.mirrored_y(),
            min: Vec2::new(self.min.x, -self.max.y),
            max: Vec2::new(self.max.x, -self.min.y),
        }
    }
}

/// A ray prepared for tests against primitives: origin, direction (not normalised), its
/// squared length and the bounding box of its reach (padded).
#[derive(Clone, Copy, Debug)]
pub(super) struct Ray {
    pub(super) o: Vec2,
    pub(super) u: Vec2,
    pub(super) uu: f64,
    pub(super) lo: Vec2,
    pub(super) hi: Vec2,
}

impl Ray {
    /// The ray parameter of the hit on `s`, if any (`t >= 0`, not yet compared with the
    /// best so far).
    #[inline(always)]
    pub(super) fn seg(&self, s: &Seg) -> Option<f64> {
        let (o, u, uu, lo, hi) = (self.o, self.u, self.uu, self.lo, self.hi);
        if s.min.x > hi.x || s.max.x < lo.x || s.min.y > hi.y || s.max.y < lo.y {
            return None;
        }
        // Side of each endpoint w.r.t. the ray's line (scaled by |u|).
        let (ax, ay) = (s.a.x - o.x, s.a.y - o.y);
        let (bx, by) = (s.b.x - o.x, s.b.y - o.y);
        let sa = u.x * ay - u.y * ax;
        let sb = u.x * by - u.y * bx;
        if (sa > 0.0 && sb > 0.0) || (sa < 0.0 && sb < 0.0) {
            return None;
        }
        // Projections of the endpoints on the ray (scaled by |u|²).
        let ta = u.x * ax + u.y * ay;
        let tb = u.x * bx + u.y * by;
        let t = if sa == 0.0 {
            if sb == 0.0 {
                // Collinear: first point of the overlap with t >= 0.
                if ta < 0.0 && tb < 0.0 {
                    return None;
                }
                ta.min(tb).max(0.0) / uu
            } else {
                ta / uu
            }
        } else if sb == 0.0 {
            tb / uu
        } else {
            (sa * tb - sb * ta) / ((sa - sb) * uu)
        };
        (t >= 0.0).then_some(t)
    }

    /// The ray parameter of the hit on `d`, if any.
    #[inline(always)]
    pub(super) fn disc(&self, d: &Disc) -> Option<f64> {
        let (o, u, uu) = (self.o, self.u, self.uu);
        let w = o.sub(d.c);
        let b = w.dot(u);
        let c = w.length_squared() - d.r2;
        let t = if c > 0.0 {
            // Outside: must be heading towards the centre and not miss.
            if b >= 0.0 {
                return None;
            }
            let disc = b * b - uu * c;
            if disc < 0.0 {
                return None;
            }
            // Stable near root: c / (-b + sqrt(disc)).
            c / (-b + disc.sqrt())
        } else if c == 0.0 {
            0.0
        } else {
            // Inside: exit distance (far root), computed without cancellation.
            let q = (b * b - uu * c).sqrt();
            if b <= 0.0 { (q - b) / uu } else { c / (-b - q) }
        };
        (t >= 0.0).then_some(t)
    }
}

/// Precomputed solid disc.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(super) struct Disc {
    pub(super) c: Vec2,
    pub(super) r: f64,
    pub(super) r2: f64,
}

/// A solid region bounded by a contiguous range of segments (polygon or rectangle).
#[derive(Copy, Clone, Debug, PartialEq)]
pub(super) struct Region {
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) min: Vec2,
    pub(super) max: Vec2,
}

/// Distance from the rectangle to segment `s` (disjoint convex sets: the minimum is
/// attained at a vertex of one of them), m.
#[inline]
pub(super) fn seg_clearance(r: &PreparedRect, s: &Seg) -> f64 {
    let (hl, hw) = (r.half_length_m, r.half_width_m);
    let (a, b) = (r.localize(s.a), r.localize(s.b));
    let mut best = r.local_point_distance(a).min(r.local_point_distance(b));
    for c in [
        Vec2::new(hl, hw),
        Vec2::new(-hl, hw),
        Vec2::new(-hl, -hw),
        Vec2::new(hl, -hw),
    ] {
        best = best.min(point_segment_distance(c, a, b));
    }
    best
}

/// The point of the rectangle nearest disc `d`'s centre, if the two touch.
#[inline]
pub(super) fn disc_contact(r: &PreparedRect, d: &Disc) -> Option<Vec2> {
    let rr = Vec2::new(d.r, d.r);
    if !r.aabb_overlaps(d.c.sub(rr), d.c.add(rr)) {
        return None;
    }
    let p = r.localize(d.c);
    let q = Vec2::new(
        p.x.clamp(-r.half_length_m, r.half_length_m),
        p.y.clamp(-r.half_width_m, r.half_width_m),
    );
    (p.sub(q).length_squared() <= d.r2).then(|| r.globalize(q))
}

/// Distance from the rectangle to disc `d`, m.
#[inline]
pub(super) fn disc_clearance(r: &PreparedRect, d: &Disc) -> f64 {
    (r.local_point_distance(r.localize(d.c)) - d.r).max(0.0)
}

/// Euclidean distance (m) from point `p` to the closed segment `a`..`b`.
fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let d = b.sub(a);
    let dd = d.length_squared();
    let t = if dd > 0.0 {
        (p.sub(a).dot(d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a.add(d.scale(t)))
}

/// Crossing-number point-in-polygon test over a region's edges.
pub(super) fn region_contains(segs: &[Seg], g: &Region, p: Vec2) -> bool {
    let mut inside = false;
    for s in &segs[g.start..g.end] {
        if (s.a.y > p.y) != (s.b.y > p.y) {
            let x = s.a.x + (p.y - s.a.y) * s.d.x / s.d.y;
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// A point of segment `s` inside the rectangle (Liang–Barsky clip in the local frame,
/// midpoint of the clipped parameter range; robust fallback on rounding).
pub(super) fn clip_point(r: &PreparedRect, s: &Seg, a: Vec2, b: Vec2) -> Vec2 {
    let d = b.sub(a);
    let (hl, hw) = (r.half_length_m, r.half_width_m);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x + hl),
        (d.x, hl - a.x),
        (-d.y, a.y + hw),
        (d.y, hw - a.y),
    ] {
        if p != 0.0 {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    let t = (0.5 * (t0 + t1)).clamp(0.0, 1.0);
    s.a.add(s.d.scale(t))
}
