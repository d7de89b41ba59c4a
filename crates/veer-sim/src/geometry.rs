//! 2D world geometry: static obstacles, ray casts for the infrared range sensors, and
//! exact footprint-contact / clearance queries for the robot body.
//!
//! All lengths are in metres, all angles in radians, counter-clockwise from the world `+x`
//! axis. Every point and direction is given in the world frame unless stated otherwise.
//!
//! What it does:
//! * [`World::new`] flattens a list of [`Shape`]s once into flat arrays of precomputed
//!   primitives (segments with endpoints, direction and AABB; discs; solid-region index
//!   ranges), so that the per-step queries ([`World::cast_ray`], [`World::rect_contact`])
//!   are allocation-free tight loops without trigonometry.
//! * Ray casts report the distance to the first surface. Solid shapes (polygon, rectangle,
//!   disc) are hit *from inside* as well: a ray starting inside reports the distance to where
//!   it exits. An origin lying on a surface reports `0`.
//! * Contact is closed-set overlap: touching (distance exactly `0`) counts as contact, and so
//!   does a footprint lying entirely inside a solid shape or entirely containing one.
//!
//! * Worlds of more than [`grid::GRID_MIN_ITEMS`] primitives get a uniform grid
//!   ([`grid`]): a ray visits only the cells along it, a footprint only the cells under it,
//!   so a query's cost barely depends on the size of the world. Every query returns exactly
//!   what the linear scan returns (the same bits: a test compares them on random worlds).
//!
//! What it does not do:
//! * No sensor model (beam width, noise, reflectance) and no collision response; those live
//!   elsewhere in the simulator.
//! * No validation: non-finite coordinates, negative radii or self-intersecting polygons
//!   are not rejected here (the scenario loader validates input). Results for such input are
//!   unspecified but never panic.
//! * Exactness is that of IEEE `f64` orientation predicates: hits through shared vertices are
//!   consistent (each endpoint's side of the ray is computed once, from the same numbers),
//!   but no arbitrary-precision arithmetic is used.

pub mod grid;
mod prim;
mod rect;
mod vec2;

use grid::Grid;
use prim::{
    Disc, Ray, Region, Seg, clip_point, disc_clearance, disc_contact, region_contains,
    seg_clearance,
};
pub use rect::{OrientedRect, PreparedRect};
pub use vec2::Vec2;

/// A static obstacle, in world-frame metres / radians.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A single wall segment from `a` to `b` (zero thickness).
    Segment {
        /// First endpoint (m).
        a: Vec2,
        /// Second endpoint (m).
        b: Vec2,
    },
    /// An open chain of segments through `points` (zero thickness). Repeat the first point
    /// at the end to get a closed, *hollow* outline (e.g. arena walls the robot drives inside).
    Polyline {
        /// Vertices (m), in order.
        points: Vec<Vec2>,
    },
    /// A closed, *solid* simple polygon (either winding). A ray starting inside hits its
    /// boundary on the way out; a footprint lying inside counts as contact. Do not use it for
    /// enclosing arena walls (use a closed [`Shape::Polyline`]).
    Polygon {
        /// Vertices (m), in order; the closing edge is implicit.
        points: Vec<Vec2>,
    },
    /// A solid oriented rectangle (box).
    Rect {
        /// Centre (m).
        centre: Vec2,
        /// Half length along the box's own `x` axis and half width along its `y` axis (m).
        half_extents: Vec2,
        /// Rotation of the box's `x` axis, radians counter-clockwise from world `+x`.
        angle_rad: f64,
    },
    /// A solid disc.
    Circle {
        /// Centre (m).
        centre: Vec2,
        /// Radius (m), expected `>= 0`.
        radius_m: f64,
    },
}

impl Shape {
    /// Mirror image of the shape about the world `x` axis (`y -> -y`, angles negated).
    pub fn mirrored_y(&self) -> Shape {
        let mirror_all = |p: &[Vec2]| p.iter().map(|v| v.mirrored_y()).collect::<Vec<_>>();
        match self {
            Shape::Segment { a, b } => Shape::Segment {
                a: a.mirrored_y(),
                b: b.mirrored_y(),
            },
            Shape::Polyline { points } => Shape::Polyline {
                points: mirror_all(points),
            },
            Shape::Polygon { points } => Shape::Polygon {
                points: mirror_all(points),
            },
            Shape::Rect {
                centre,
                half_extents,
                angle_rad,
            } => Shape::Rect {
                centre: centre.mirrored_y(),
                half_extents: *half_extents,
                angle_rad: -angle_rad,
            },
            Shape::Circle { centre, radius_m } => Shape::Circle {
                centre: centre.mirrored_y(),
                radius_m: *radius_m,
            },
        }
    }
}

/// The static world: all obstacles flattened into precomputed primitives (world frame,
/// metres). Build once with [`World::new`]; queries never allocate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct World {
    segs: Vec<Seg>,
    discs: Vec<Disc>,
    regions: Vec<Region>,
    /// The broadphase, for worlds of more than [`grid::GRID_MIN_ITEMS`] primitives.
    grid: Option<Grid>,
}

impl World {
    /// Flattens `shapes` into primitives. Segments, polylines and polygon / rectangle
    /// outlines become straight edges (a polyline or polygon with a single point becomes one
    /// zero-length edge; an empty one is ignored); polygons with at least three points and
    /// all rectangles also become solid regions; circles become solid discs (negative radii
    /// are clamped to 0).
    pub fn new(shapes: &[Shape]) -> World {
        let mut w = World::default();
        for shape in shapes {
            match shape {
                Shape::Segment { a, b } => w.segs.push(Seg::new(*a, *b)),
                Shape::Polyline { points } => match points.len() {
                    0 => {}
                    1 => w.segs.push(Seg::new(points[0], points[0])),
                    _ => w
                        .segs
                        .extend(points.windows(2).map(|p| Seg::new(p[0], p[1]))),
                },
                Shape::Polygon { points } => w.push_polygon(points),
                Shape::Rect {
                    centre,
                    half_extents,
                    angle_rad,
                } => {
                    let r = OrientedRect {
                        centre: *centre,
                        heading_rad: *angle_rad,
                        half_length_m: half_extents.x.abs(),
                        half_width_m: half_extents.y.abs(),
                    };
                    w.push_polygon(&r.corners());
                }
                Shape::Circle { centre, radius_m } => {
                    let r = radius_m.max(0.0);
                    w.discs.push(Disc {
                        c: *centre,
                        r,
                        r2: r * r,
                    });
                }
            }
        }
        w.grid = Grid::build(&w.segs, &w.discs, &w.regions);
        w
    }

    /// The same world without its broadphase (every query a linear scan), for tests and
    /// benchmarks that compare the two.
    pub fn without_broadphase(&self) -> World {
        World {
            grid: None,
            ..self.clone()
        }
    }

    /// Whether queries go through the broadphase grid.
    pub fn has_broadphase(&self) -> bool {
        self.grid.is_some()
    }

    fn push_polygon(&mut self, points: &[Vec2]) {
        let n = points.len();
        match n {
            0 => return,
            1 => {
                self.segs.push(Seg::new(points[0], points[0]));
                return;
            }
            _ => {}
        }
        let start = self.segs.len();
        let (mut min, mut max) = (points[0], points[0]);
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            min = min.min(a);
            max = max.max(a);
            self.segs.push(Seg::new(a, b));
        }
        if n >= 3 {
            self.regions.push(Region {
                start,
                end: self.segs.len(),
                min,
                max,
            });
        }
    }

    /// Number of straight edges after flattening (segments, polyline pieces, polygon and
    /// rectangle edges).
    pub fn segment_count(&self) -> usize {
        self.segs.len()
    }

    /// Number of solid discs.
    pub fn circle_count(&self) -> usize {
        self.discs.len()
    }

    /// Axis-aligned bounding box `(min, max)` of all geometry (m, world frame); `None` for
    /// an empty world.
    pub fn bounds(&self) -> Option<(Vec2, Vec2)> {
        let segs = self.segs.iter().map(|s| (s.min, s.max));
        let discs = self.discs.iter().map(|d| {
            let r = Vec2::new(d.r, d.r);
            (d.c.sub(r), d.c.add(r))
        });
        segs.chain(discs)
            .reduce(|(amin, amax), (bmin, bmax)| (amin.min(bmin), amax.max(bmax)))
    }

    /// The world mirrored about the world `x` axis (`y -> -y`). Mirroring is exact (sign
    /// flips only), so queries on the mirrored world with mirrored inputs give bit-identical
    /// distances.
    pub fn mirrored_y(&self) -> World {
        let mut w = World {
            grid: None,
            segs: self.segs.iter().map(Seg::mirrored_y).collect(),
            discs: self
                .discs
                .iter()
                .map(|d| Disc {
                    c: d.c.mirrored_y(),
                    ..*d
                })
                .collect(),
            regions: self
                .regions
                .iter()
                .map(|r| Region {
                    min: Vec2::new(r.min.x, -r.max.y),
                    max: Vec2::new(r.max.x, -r.min.y),
                    ..*r
                })
                .collect(),
        };
        if self.grid.is_some() {
            w.grid = Grid::build(&w.segs, &w.discs, &w.regions);
        }
        w
    }

    /// Casts a ray from `origin` (m, world frame) along `dir_unit` and returns the distance
    /// to the first surface hit, within `[0, max_m]`, or `None`.
    ///
    /// * The result is the ray parameter `t` with hit point `origin + t * dir_unit`; it is in
    ///   metres when `dir_unit` has unit length (it is not renormalised, to keep the hot path
    ///   cheap). A zero or non-finite direction, a non-finite origin, or a `max_m` that is
    ///   negative or NaN returns `None`.
    /// * Solid shapes are hit from inside: an origin inside a polygon, rectangle or disc
    ///   reports the distance to the boundary where the ray exits.
    /// * An origin on a surface reports `0`. A ray collinear with an edge reports the first
    ///   point of the overlap (or `0` if the origin lies on the edge).
    /// * A ray passing exactly through a vertex (e.g. a shared polyline endpoint or a
    ///   rectangle corner) hits it; a ray grazing a disc tangentially hits it.
    #[inline]
    pub fn cast_ray(&self, origin: Vec2, dir_unit: Vec2, max_m: f64) -> Option<f64> {
        let u = dir_unit;
        let uu = u.length_squared();
        if !(uu > 0.0 && uu.is_finite() && origin.is_finite() && max_m >= 0.0) {
            return None;
        }
        let mut best = max_m;
        let mut found = false;
        let o = origin;
        // Broad phase: AABB of the ray's reach (unbounded when max_m is infinite).
        let end = o.add(u.scale(max_m));
        let (lo, hi) = if end.is_finite() {
            // Conservative pad so rounding in `end` can never reject a hit at exactly max_m.
            let pad = 1e-12 * (1.0 + max_m + o.x.abs() + o.y.abs());
            let p = Vec2::new(pad, pad);
            (o.min(end).sub(p), o.max(end).add(p))
        } else {
            (Vec2::new(f64::MIN, f64::MIN), Vec2::new(f64::MAX, f64::MAX))
        };
        let ray = Ray { o, u, uu, lo, hi };
        if let Some(g) = &self.grid {
            return g.cast_ray(&self.segs, &self.discs, &ray, max_m);
        }
        for s in &self.segs {
            if let Some(t) = ray.seg(s)
                && t <= best
            {
                best = t;
                found = true;
            }
        }
        for d in &self.discs {
            if let Some(t) = ray.disc(d)
                && t <= best
            {
                best = t;
                found = true;
            }
        }
        found.then_some(best)
    }

    /// Exact closed-set overlap test of the oriented rectangle `rect` (robot footprint, world
    /// frame) with all geometry. Touching (distance exactly `0`) counts as contact, as do a
    /// rectangle lying entirely inside a solid polygon / rectangle / disc and one entirely
    /// containing a shape. Returns a world-frame contact point: a point of the first
    /// touching edge inside the rectangle (midpoint of the clipped part), the point of the
    /// rectangle nearest a touching disc's centre, or the rectangle centre when it lies
    /// entirely inside a solid region. Costs one `sin_cos`; see
    /// [`World::prepared_rect_contact`] for a trig-free variant.
    #[inline]
    pub fn rect_contact(&self, rect: &OrientedRect) -> Option<Vec2> {
        self.prepared_rect_contact(&rect.prepare())
    }

    /// As [`World::rect_contact`], with precomputed axes.
    pub fn prepared_rect_contact(&self, r: &PreparedRect) -> Option<Vec2> {
        if let Some(g) = &self.grid {
            return g.rect_contact(&self.segs, &self.discs, &self.regions, r);
        }
        for s in &self.segs {
            if !r.aabb_overlaps(s.min, s.max) {
                continue;
            }
            let (a, b) = (r.localize(s.a), r.localize(s.b));
            if r.local_segment_overlaps(a, b) {
                return Some(clip_point(r, s, a, b));
            }
        }
        for d in &self.discs {
            if let Some(p) = disc_contact(r, d) {
                return Some(p);
            }
        }
        // No edge touches the rectangle: it is either entirely inside or entirely outside each
        // solid region, so testing its centre suffices.
        let c = r.centre;
        for g in &self.regions {
            if c.x < g.min.x || c.x > g.max.x || c.y < g.min.y || c.y > g.max.y {
                continue;
            }
            if region_contains(&self.segs, g, c) {
                return Some(c);
            }
        }
        None
    }

    /// Minimum Euclidean distance (m) between the oriented rectangle and any geometry:
    /// `0.0` when in contact (see [`World::rect_contact`]), `f64::INFINITY` for an empty
    /// world.
    pub fn rect_clearance(&self, rect: &OrientedRect) -> f64 {
        let r = rect.prepare();
        if self.prepared_rect_contact(&r).is_some() {
            return 0.0;
        }
        if let Some(g) = &self.grid {
            return g.rect_clearance(&self.segs, &self.discs, &r);
        }
        let mut best = f64::INFINITY;
        for s in &self.segs {
            best = best.min(seg_clearance(&r, s));
        }
        for d in &self.discs {
            best = best.min(disc_clearance(&r, d));
        }
        best
    }
}

/// Whether segments `a-b` and `c-d` share a point (touching counts).
pub fn segments_touch(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let orient = |p: Vec2, q: Vec2, r: Vec2| q.sub(p).cross(r.sub(p));
    let on = |p: Vec2, q: Vec2, r: Vec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Whether the closed polygon through `points` is simple: at least three vertices, no
/// repeated consecutive vertex, and no two edges meeting except neighbours at their shared
/// vertex. `O(n^2)` in the number of vertices.
pub fn polygon_is_simple(points: &[Vec2]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let edge = |i: usize| (points[i], points[(i + 1) % n]);
    if (0..n).any(|i| edge(i).0 == edge(i).1) {
        return false;
    }
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = edge(i);
            let (c, d) = edge(j);
            let neighbours = j == i + 1 || (i == 0 && j == n - 1);
            if neighbours {
                // Neighbours share one vertex; they must not fold back over each other.
                let (p, q, r) = if j == i + 1 { (a, b, d) } else { (c, a, b) };
                let folded = q.sub(p).cross(r.sub(q)) == 0.0 && q.sub(p).dot(r.sub(q)) < 0.0;
                if folded {
                    return false;
                }
            } else if segments_touch(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::{Vec2, polygon_is_simple};

    #[test]
    fn simple_polygons_are_told_from_crossed_and_degenerate_ones() {
        let v = |p: &[(f64, f64)]| p.iter().map(|&(x, y)| Vec2::new(x, y)).collect::<Vec<_>>();
        assert!(polygon_is_simple(&v(&[
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0)
        ])));
        assert!(polygon_is_simple(&v(&[
            (0.0, 0.0),
            (0.0, 1.0),
            (1.0, 1.0),
            (1.0, 0.0)
        ])));
        // A concave L is simple.
        assert!(polygon_is_simple(&v(&[
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0)
        ])));
        // A bow tie crosses itself.
        assert!(!polygon_is_simple(&v(&[
            (0.0, 0.0),
            (1.0, 1.0),
            (1.0, 0.0),
            (0.0, 1.0)
        ])));
        // A repeated vertex, a spike folding back on its edge, too few points.
        assert!(!polygon_is_simple(&v(&[
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 0.0),
            (0.0, 1.0)
        ])));
        assert!(!polygon_is_simple(&v(&[
            (0.0, 0.0),
            (2.0, 0.0),
            (1.0, 0.0),
            (0.0, 1.0)
        ])));
        assert!(!polygon_is_simple(&v(&[(0.0, 0.0), (1.0, 0.0)])));
        // A vertex touching a far edge.
        assert!(!polygon_is_simple(&v(&[
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 2.0),
            (1.0, 0.0),
            (0.0, 2.0)
        ])));
    }

    use super::*;

    const X: Vec2 = Vec2::new(1.0, 0.0);
    const Y: Vec2 = Vec2::new(0.0, 1.0);

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Shape {
        Shape::Segment {
            a: v(ax, ay),
            b: v(bx, by),
        }
    }

    fn rect(cx: f64, cy: f64, h: f64, hl: f64, hw: f64) -> OrientedRect {
        OrientedRect {
            centre: v(cx, cy),
            heading_rad: h,
            half_length_m: hl,
            half_width_m: hw,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn vec2_basics() {
        let a = v(3.0, 4.0);
        assert_eq!(a.length(), 5.0);
        assert_eq!(a.normalized(), v(0.6, 0.8));
        assert_eq!(Vec2::ZERO.normalized(), Vec2::ZERO);
        assert_eq!(X.cross(Y), 1.0);
        assert_eq!(a.dot(v(1.0, 1.0)), 7.0);
        assert_eq!(a + a - a * 2.0, Vec2::ZERO);
        assert_eq!(-a, v(-3.0, -4.0));
        assert_eq!(a.perp(), v(-4.0, 3.0));
        assert!(
            a.rotated(std::f64::consts::FRAC_PI_2)
                .distance(v(-4.0, 3.0))
                < 1e-12
        );
    }

    #[test]
    fn counts_and_bounds() {
        let w = World::new(&[
            seg(0.0, 0.0, 1.0, 0.0),
            Shape::Polyline {
                points: vec![v(0.0, 0.0), v(1.0, 1.0), v(2.0, 0.0)],
            },
            Shape::Polygon {
                points: vec![v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)],
            },
            Shape::Rect {
                centre: v(5.0, 5.0),
                half_extents: v(1.0, 0.5),
                angle_rad: 0.0,
            },
            Shape::Circle {
                centre: v(-3.0, 0.0),
                radius_m: 1.0,
            },
        ]);
        assert_eq!(w.segment_count(), 1 + 2 + 3 + 4);
        assert_eq!(w.circle_count(), 1);
        assert_eq!(w.bounds(), Some((v(-4.0, -1.0), v(6.0, 5.5))));
        assert_eq!(World::new(&[]).bounds(), None);
    }

    #[test]
    fn ray_hits_segment_at_computed_distance() {
        let w = World::new(&[seg(2.0, -1.0, 2.0, 1.0)]);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 10.0), Some(2.0));
        // 45° ray hits x=2 at y=2? no: segment only spans y in [-1,1], hits at (2, 2*tan).
        let d = v(2.0, 1.0).normalized();
        let t = w.cast_ray(Vec2::ZERO, d, 10.0).unwrap();
        assert!(close(t, 5f64.sqrt()));
        // Oblique segment: line x + y = 2 from (2,0) to (0,2); ray along +x hits at 2.
        let w2 = World::new(&[seg(2.0, 0.0, 0.0, 2.0)]);
        let d = v(1.0, 1.0).normalized();
        assert!(close(
            w2.cast_ray(Vec2::ZERO, d, 10.0).unwrap(),
            2f64.sqrt()
        ));
        // Pointing away.
        assert_eq!(w.cast_ray(Vec2::ZERO, -X, 10.0), None);
    }

    #[test]
    fn ray_through_vertices() {
        // Shared polyline vertex exactly on the ray.
        let w = World::new(&[Shape::Polyline {
            points: vec![v(3.0, -1.0), v(3.0, 0.0), v(4.0, 1.0)],
        }]);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 10.0), Some(3.0));
        // A convex "tip" vertex (both segments on the same side) is still hit.
        let tip = World::new(&[Shape::Polyline {
            points: vec![v(5.0, 1.0), v(3.0, 0.0), v(5.0, -1.0)],
        }]);
        assert_eq!(tip.cast_ray(Vec2::ZERO, X, 10.0), Some(3.0));
        let tip2 = World::new(&[Shape::Polyline {
            points: vec![v(3.0, 1.0), v(4.0, 0.0), v(5.0, 1.0)],
        }]);
        assert_eq!(tip2.cast_ray(Vec2::ZERO, X, 10.0), Some(4.0));
        // Rectangle corner along the diagonal.
        let r = World::new(&[Shape::Rect {
            centre: v(3.0, 3.0),
            half_extents: v(1.0, 1.0),
            angle_rad: 0.0,
        }]);
        let t = r
            .cast_ray(Vec2::ZERO, v(1.0, 1.0).normalized(), 10.0)
            .unwrap();
        assert!(close(t, 2.0 * 2f64.sqrt()));
        // Ray just grazing the top-right corner from the side.
        assert_eq!(r.cast_ray(v(0.0, 4.0), X, 10.0), Some(2.0));
        // Missing the corner by a hair.
        assert_eq!(r.cast_ray(v(0.0, 4.0 + 1e-12), X, 10.0), None);
        assert_eq!(
            World::new(&[seg(2.0, 1e-12, 2.0, 1.0)]).cast_ray(Vec2::ZERO, X, 10.0),
            None
        );
    }

    #[test]
    fn ray_along_edge() {
        let w = World::new(&[seg(2.0, 0.0, 5.0, 0.0)]);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 10.0), Some(2.0));
        assert_eq!(w.cast_ray(v(3.0, 0.0), X, 10.0), Some(0.0));
        assert_eq!(w.cast_ray(v(3.0, 0.0), -X, 10.0), Some(0.0));
        assert_eq!(w.cast_ray(v(6.0, 0.0), -X, 10.0), Some(1.0));
        assert_eq!(w.cast_ray(v(6.0, 0.0), X, 10.0), None);
        // Reversed segment orientation, same answers.
        let w = World::new(&[seg(5.0, 0.0, 2.0, 0.0)]);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 10.0), Some(2.0));
        // Along the edge of a rect.
        let r = World::new(&[Shape::Rect {
            centre: v(3.0, 1.0),
            half_extents: v(1.0, 1.0),
            angle_rad: 0.0,
        }]);
        assert_eq!(r.cast_ray(Vec2::ZERO, X, 10.0), Some(2.0));
    }

    #[test]
    fn ray_from_inside_solids() {
        let r = World::new(&[Shape::Rect {
            centre: Vec2::ZERO,
            half_extents: v(2.0, 1.0),
            angle_rad: 0.0,
        }]);
        assert_eq!(r.cast_ray(Vec2::ZERO, X, 10.0), Some(2.0));
        assert_eq!(r.cast_ray(Vec2::ZERO, Y, 10.0), Some(1.0));
        let c = World::new(&[Shape::Circle {
            centre: v(1.0, 0.0),
            radius_m: 2.0,
        }]);
        assert_eq!(c.cast_ray(Vec2::ZERO, X, 10.0), Some(3.0));
        assert_eq!(c.cast_ray(Vec2::ZERO, -X, 10.0), Some(1.0));
        assert!(close(c.cast_ray(Vec2::ZERO, Y, 10.0).unwrap(), 3f64.sqrt()));
        // On the surface.
        assert_eq!(c.cast_ray(v(3.0, 0.0), X, 10.0), Some(0.0));
        let p = World::new(&[Shape::Polygon {
            points: vec![v(-1.0, -1.0), v(4.0, -1.0), v(4.0, 3.0), v(-1.0, 3.0)],
        }]);
        assert_eq!(p.cast_ray(Vec2::ZERO, X, 10.0), Some(4.0));
        assert_eq!(p.cast_ray(Vec2::ZERO, -Y, 10.0), Some(1.0));
    }

    #[test]
    fn ray_circle_outside_and_tangent() {
        let c = World::new(&[Shape::Circle {
            centre: v(5.0, 0.0),
            radius_m: 1.0,
        }]);
        assert_eq!(c.cast_ray(Vec2::ZERO, X, 10.0), Some(4.0));
        assert_eq!(c.cast_ray(v(0.0, 1.0), X, 10.0), Some(5.0));
        assert_eq!(c.cast_ray(v(0.0, 1.0 + 1e-12), X, 10.0), None);
        assert_eq!(c.cast_ray(Vec2::ZERO, -X, 10.0), None);
    }

    #[test]
    fn ray_max_range_and_bad_input() {
        let w = World::new(&[seg(2.0, -1.0, 2.0, 1.0)]);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 2.0), Some(2.0));
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 1.999), None);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, -1.0), None);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, f64::NAN), None);
        assert_eq!(w.cast_ray(Vec2::ZERO, Vec2::ZERO, 10.0), None);
        assert_eq!(w.cast_ray(Vec2::ZERO, v(f64::NAN, 0.0), 10.0), None);
        assert_eq!(w.cast_ray(Vec2::ZERO, v(f64::INFINITY, 0.0), 10.0), None);
        assert_eq!(w.cast_ray(v(f64::NAN, 0.0), X, 10.0), None);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, f64::INFINITY), Some(2.0));
        // Non-unit direction: the result is the ray parameter.
        assert_eq!(w.cast_ray(Vec2::ZERO, v(2.0, 0.0), 10.0), Some(1.0));
        // Nearest of several.
        let w = World::new(&[seg(5.0, -1.0, 5.0, 1.0), seg(3.0, -1.0, 3.0, 1.0)]);
        assert_eq!(w.cast_ray(Vec2::ZERO, X, 10.0), Some(3.0));
        assert_eq!(World::new(&[]).cast_ray(Vec2::ZERO, X, 10.0), None);
    }

    #[test]
    fn contact_touching_and_grazing() {
        let wall = World::new(&[seg(-5.0, 1.0, 5.0, 1.0)]);
        // Footprint top edge exactly on the wall: contact.
        let p = wall.rect_contact(&rect(0.0, 0.5, 0.0, 1.0, 0.5)).unwrap();
        assert_eq!(p.y, 1.0);
        // Parallel at a tiny positive gap: no contact.
        let r = rect(0.0, 0.5 - 1e-9, 0.0, 1.0, 0.5);
        assert_eq!(wall.rect_contact(&r), None);
        assert!((wall.rect_clearance(&r) - 1e-9).abs() < 1e-15);
        // Corner-into-edge: a 45° rotated square whose corner reaches the wall exactly.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let r = rect(0.0, 0.0, std::f64::consts::FRAC_PI_4, s, s);
        assert!(wall.rect_contact(&r).is_some() || wall.rect_clearance(&r) < 1e-15);
        // Exact corner-into-edge: diagonal wall x + y = 1.5 through the corner (1, 0.5).
        let diag = World::new(&[seg(0.0, 1.5, 2.0, -0.5)]);
        let r = rect(0.0, 0.0, 0.0, 1.0, 0.5);
        assert_eq!(diag.rect_contact(&r), Some(v(1.0, 0.5)));
        assert_eq!(diag.rect_clearance(&r), 0.0);
        let r = rect(-1e-9, -1e-9, 0.0, 1.0, 0.5);
        assert_eq!(diag.rect_contact(&r), None);
        assert!((diag.rect_clearance(&r) - 2e-9 / 2f64.sqrt()).abs() < 1e-15);
        let r = rect(0.0, -0.01, std::f64::consts::FRAC_PI_4, s, s);
        assert_eq!(wall.rect_contact(&r), None);
        assert!((wall.rect_clearance(&r) - 0.01).abs() < 1e-12);
        let r = rect(0.0, 0.01, std::f64::consts::FRAC_PI_4, s, s);
        let p = wall.rect_contact(&r).unwrap();
        assert!(close(p.y, 1.0) && p.x.abs() < 0.011);
        // Edge-into-corner: segment endpoint just poking into the rect's side.
        let stub = World::new(&[seg(1.0, 0.0, 3.0, 0.0)]);
        assert_eq!(
            stub.rect_contact(&rect(0.0, 0.0, 0.0, 1.0, 0.5)),
            Some(v(1.0, 0.0))
        );
        assert_eq!(stub.rect_contact(&rect(-1e-9, 0.0, 0.0, 1.0, 0.5)), None);
        // Touching corner to corner.
        let corner = World::new(&[seg(1.0, 0.5, 2.0, 1.0)]);
        assert_eq!(
            corner.rect_contact(&rect(0.0, 0.0, 0.0, 1.0, 0.5)),
            Some(v(1.0, 0.5))
        );
    }

    #[test]
    fn contact_containment() {
        let poly = World::new(&[Shape::Polygon {
            points: vec![v(-10.0, -10.0), v(10.0, -10.0), v(0.0, 10.0)],
        }]);
        let r = rect(0.0, 0.0, 0.3, 1.0, 0.5);
        assert_eq!(poly.rect_contact(&r), Some(r.centre));
        assert_eq!(poly.rect_clearance(&r), 0.0);
        // The same outline as a closed polyline is hollow: no contact inside.
        let hollow = World::new(&[Shape::Polyline {
            points: vec![
                v(-10.0, -10.0),
                v(10.0, -10.0),
                v(0.0, 10.0),
                v(-10.0, -10.0),
            ],
        }]);
        assert_eq!(hollow.rect_contact(&r), None);
        assert!(hollow.rect_clearance(&r) > 1.0);
        // Footprint fully containing a small circle and a small polygon.
        let small = World::new(&[Shape::Circle {
            centre: v(0.1, 0.1),
            radius_m: 0.05,
        }]);
        assert_eq!(small.rect_contact(&r), Some(v(0.1, 0.1)));
        let tri = World::new(&[Shape::Polygon {
            points: vec![v(0.0, 0.0), v(0.1, 0.0), v(0.0, 0.1)],
        }]);
        assert!(tri.rect_contact(&r).is_some());
        // Inside a big disc / rect.
        let disc = World::new(&[Shape::Circle {
            centre: Vec2::ZERO,
            radius_m: 5.0,
        }]);
        assert!(disc.rect_contact(&r).is_some());
        let bx = World::new(&[Shape::Rect {
            centre: Vec2::ZERO,
            half_extents: v(5.0, 5.0),
            angle_rad: 1.0,
        }]);
        assert_eq!(bx.rect_contact(&r), Some(r.centre));
        // Outside a concave polygon but inside its AABB: no contact.
        let u_shape = World::new(&[Shape::Polygon {
            points: vec![
                v(-5.0, -5.0),
                v(5.0, -5.0),
                v(5.0, 5.0),
                v(3.0, 5.0),
                v(3.0, -3.0),
                v(-3.0, -3.0),
                v(-3.0, 5.0),
                v(-5.0, 5.0),
            ],
        }]);
        assert_eq!(u_shape.rect_contact(&r), None);
        assert!(close(
            u_shape.rect_clearance(&rect(0.0, 0.0, 0.0, 1.0, 0.5)),
            2.0
        ));
    }

    #[test]
    fn contact_circle_touching() {
        let c = World::new(&[Shape::Circle {
            centre: v(2.0, 0.0),
            radius_m: 1.0,
        }]);
        assert_eq!(
            c.rect_contact(&rect(0.0, 0.0, 0.0, 1.0, 0.5)),
            Some(v(1.0, 0.0))
        );
        let r = rect(-1e-9, 0.0, 0.0, 1.0, 0.5);
        assert_eq!(c.rect_contact(&r), None);
        assert!((c.rect_clearance(&r) - 1e-9).abs() < 1e-15);
        // Near a corner: distance from corner (1, 0.5) to centre (2, 1.5) is sqrt(2).
        let c = World::new(&[Shape::Circle {
            centre: v(2.0, 1.5),
            radius_m: 1.0,
        }]);
        let r = rect(0.0, 0.0, 0.0, 1.0, 0.5);
        assert_eq!(c.rect_contact(&r), None);
        assert!(close(c.rect_clearance(&r), 2f64.sqrt() - 1.0));
    }

    #[test]
    fn rotated_rect_vs_rotated_rect() {
        // Obstacle: unit square rotated 45°, centred at (3, 0): left tip at (3 - sqrt2, 0).
        let w = World::new(&[Shape::Rect {
            centre: v(3.0, 0.0),
            half_extents: v(1.0, 1.0),
            angle_rad: std::f64::consts::FRAC_PI_4,
        }]);
        let tip = 3.0 - 2f64.sqrt();
        // Footprint rotated 90°: extends 0.5 in x. Front face at x = cx + 0.5.
        let r = rect(tip - 0.5 - 1e-6, 0.0, std::f64::consts::FRAC_PI_2, 1.0, 0.5);
        assert_eq!(w.rect_contact(&r), None);
        assert!((w.rect_clearance(&r) - 1e-6).abs() < 1e-9);
        let r = rect(tip - 0.5 + 1e-6, 0.0, std::f64::consts::FRAC_PI_2, 1.0, 0.5);
        let p = w.rect_contact(&r).unwrap();
        assert!((p.x - tip).abs() < 1e-5 && p.y.abs() < 1e-5);
        // Both rotated 45°: face-to-face; footprint square half 0.5 at distance.
        // Two 45° squares tip-to-tip along the x axis, gap 1e-6.
        let r = rect(
            3.0 - 1.5 * 2f64.sqrt() - 1e-6,
            0.0,
            std::f64::consts::FRAC_PI_4,
            0.5,
            0.5,
        );
        assert_eq!(w.rect_contact(&r), None);
        assert!((w.rect_clearance(&r) - 1e-6).abs() < 1e-9);
        let r = rect(
            3.0 - 1.5 * 2f64.sqrt() + 0.01,
            0.0,
            std::f64::consts::FRAC_PI_4,
            0.5,
            0.5,
        );
        assert!(w.rect_contact(&r).is_some());
    }

    #[test]
    fn from_pose_and_corners() {
        let r = OrientedRect::from_pose(1.0, 2.0, std::f64::consts::FRAC_PI_2, 0.1, 0.2, 0.1);
        assert!(r.centre.distance(v(1.0, 2.1)) < 1e-15);
        let c = r.corners();
        assert!(c[0].distance(v(0.9, 2.3)) < 1e-12);
        assert!(c[1].distance(v(0.9, 1.9)) < 1e-12);
        assert!(c[2].distance(v(1.1, 1.9)) < 1e-12);
        assert!(c[3].distance(v(1.1, 2.3)) < 1e-12);
    }

    #[test]
    fn clearance_by_hand() {
        let w = World::new(&[seg(3.0, -1.0, 3.0, 1.0)]);
        assert_eq!(w.rect_clearance(&rect(0.0, 0.0, 0.0, 1.0, 0.5)), 2.0);
        // Segment end nearest a corner: corner (1,0.5) to endpoint (2,1.5).
        let w = World::new(&[seg(2.0, 1.5, 5.0, 5.0)]);
        assert!(close(
            w.rect_clearance(&rect(0.0, 0.0, 0.0, 1.0, 0.5)),
            2f64.sqrt()
        ));
        assert_eq!(
            World::new(&[]).rect_clearance(&rect(0.0, 0.0, 0.0, 1.0, 0.5)),
            f64::INFINITY
        );
    }

    #[test]
    fn mirrored_y_symmetry() {
        let shapes = vec![
            seg(1.0, 0.3, 4.0, 2.0),
            Shape::Polyline {
                points: vec![v(-2.0, 1.0), v(-1.0, 3.0), v(2.5, 2.2)],
            },
            Shape::Polygon {
                points: vec![v(5.0, 1.0), v(7.0, 1.5), v(6.0, 3.0)],
            },
            Shape::Rect {
                centre: v(-4.0, 2.0),
                half_extents: v(0.7, 0.3),
                angle_rad: 0.4,
            },
            Shape::Circle {
                centre: v(0.0, 5.0),
                radius_m: 0.8,
            },
        ];
        let w = World::new(&shapes);
        let m = w.mirrored_y();
        let mirrored_shapes: Vec<Shape> = shapes.iter().map(Shape::mirrored_y).collect();
        let m2 = World::new(&mirrored_shapes);
        let (lo, hi) = w.bounds().unwrap();
        assert_eq!(m.bounds(), Some((v(lo.x, -hi.y), v(hi.x, -lo.y))));
        for i in 0..360 {
            let a = (i as f64).to_radians();
            let o = v(0.5, 0.7);
            let d = Vec2::new(a.cos(), a.sin());
            let r1 = w.cast_ray(o, d, 20.0);
            assert_eq!(r1, m.cast_ray(o.mirrored_y(), d.mirrored_y(), 20.0));
            let r2 = m2.cast_ray(o.mirrored_y(), d.mirrored_y(), 20.0);
            assert_eq!(r1.is_some(), r2.is_some());
            if let (Some(a), Some(b)) = (r1, r2) {
                assert!(close(a, b));
            }
            let fr = rect(0.3 * (i as f64 / 30.0), 1.5 + a.sin(), a, 0.6, 0.3);
            let mut mfr = fr;
            mfr.centre = fr.centre.mirrored_y();
            mfr.heading_rad = -fr.heading_rad;
            assert_eq!(
                w.rect_contact(&fr).map(Vec2::mirrored_y),
                m.rect_contact(&mfr)
            );
            assert_eq!(w.rect_clearance(&fr), m.rect_clearance(&mfr));
        }
    }
}
