//! Property tests of `veer_sim::geometry` against parry2d-f64 used as an independent oracle.
//!
//! What is checked, over random worlds of 1-4 shapes (segments, polylines, solid discs and
//! solid rotated rectangles) and random rays / footprints:
//! * `World::cast_ray` agrees with parry's ray casts (hit/miss and distance), with solid
//!   shapes hit from inside at their exit point (parry's `solid = false`);
//! * rays aimed exactly at a vertex (segment / polyline endpoint, rectangle corner) hit it
//!   (or something nearer, as parry reports) wherever the ray must cross the outline there;
//!   at a silhouette vertex a sub-ulp graze may miss (see that test's comment);
//! * `World::rect_contact` agrees with parry's `intersection_test` (closed-set overlap,
//!   including containment), and `World::rect_clearance` with parry's `distance`.
//!
//! Why parry is only an oracle: the simulator needs allocation-free, trig-free queries with
//! veer's exact semantics (solid vs. hollow shapes, inclusive range limit), so it keeps its
//! own small implementation; parry is a `dev-dependency` used here solely to cross-check it.
//! Cases that are numerically ambiguous for either implementation (a hit within 1e-9 of the
//! range limit, shapes within 1e-9 of touching) are skipped rather than compared.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{self, Ray};
use parry2d_f64::shape::{self as pshape, Shape as PShape};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::Config;
use veer_sim::geometry::{OrientedRect, Shape, Vec2, World};

/// Far enough that no parry cast is truncated (worlds span a few metres).
const PARRY_MAX: f64 = 1e3;
/// Tolerance on distances, and the width of the skipped "ambiguous" band.
const TOL: f64 = 1e-9;
/// Vertex-aimed rays need at least this sine between the ray and the vertex's edges.
const MIN_GRAZE_SIN: f64 = 0.05;

fn config() -> Config {
    Config {
        cases: 512,
        // Never write a `*.proptest-regressions` file next to this test.
        failure_persistence: None,
        ..Config::default()
    }
}

fn pv(p: Vec2) -> Vector {
    Vector::new(p.x, p.y)
}

fn coord() -> impl Strategy<Value = f64> {
    -3.0..3.0f64
}

fn point() -> impl Strategy<Value = Vec2> {
    (coord(), coord()).prop_map(|(x, y)| Vec2::new(x, y))
}

fn segment() -> impl Strategy<Value = Shape> {
    (point(), point()).prop_map(|(a, b)| Shape::Segment { a, b })
}

fn polyline() -> impl Strategy<Value = Shape> {
    prop::collection::vec(point(), 2..6).prop_map(|points| Shape::Polyline { points })
}

fn circle() -> impl Strategy<Value = Shape> {
    (point(), 0.05..1.5f64).prop_map(|(centre, radius_m)| Shape::Circle { centre, radius_m })
}

fn rect() -> impl Strategy<Value = Shape> {
    (
        point(),
        0.05..1.5f64,
        0.05..1.5f64,
        -std::f64::consts::PI..std::f64::consts::PI,
    )
        .prop_map(|(centre, hx, hy, angle_rad)| Shape::Rect {
            centre,
            half_extents: Vec2::new(hx, hy),
            angle_rad,
        })
}

fn any_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![segment(), polyline(), circle(), rect()]
}

fn world_shapes() -> impl Strategy<Value = Vec<Shape>> {
    prop::collection::vec(any_shape(), 1..5)
}

fn unit_dir() -> impl Strategy<Value = Vec2> {
    (-std::f64::consts::PI..std::f64::consts::PI).prop_map(Vec2::from_angle)
}

fn footprint() -> impl Strategy<Value = OrientedRect> {
    (
        point(),
        -std::f64::consts::PI..std::f64::consts::PI,
        0.05..1.5f64,
        0.05..1.0f64,
    )
        .prop_map(
            |(centre, heading_rad, half_length_m, half_width_m)| OrientedRect {
                centre,
                heading_rad,
                half_length_m,
                half_width_m,
            },
        )
}

/// The parry counterpart of a veer shape, with its pose.
fn to_parry(s: &Shape) -> (Pose, Box<dyn PShape>) {
    match s {
        Shape::Segment { a, b } => (
            Pose::IDENTITY,
            Box::new(pshape::Segment::new(pv(*a), pv(*b))),
        ),
        Shape::Polyline { points } => (
            Pose::IDENTITY,
            Box::new(pshape::Polyline::new(
                points.iter().copied().map(pv).collect(),
                None,
            )),
        ),
        Shape::Polygon { .. } => unreachable!("polygons are not generated"),
        Shape::Rect {
            centre,
            half_extents,
            angle_rad,
        } => (
            Pose::new(pv(*centre), *angle_rad),
            Box::new(pshape::Cuboid::new(pv(*half_extents))),
        ),
        Shape::Circle { centre, radius_m } => (
            Pose::from_translation(pv(*centre)),
            Box::new(pshape::Ball::new(*radius_m)),
        ),
    }
}

/// Nearest parry hit over all shapes (unbounded in practice), solids hit from inside.
fn parry_ray(shapes: &[Shape], origin: Vec2, dir: Vec2) -> Option<f64> {
    let ray = Ray::new(pv(origin), pv(dir));
    shapes
        .iter()
        .filter_map(|s| {
            let (pose, sh) = to_parry(s);
            sh.cast_ray(&pose, &ray, PARRY_MAX, false)
        })
        .reduce(f64::min)
}

fn footprint_parry(r: &OrientedRect) -> (Pose, pshape::Cuboid) {
    (
        Pose::new(pv(r.centre), r.heading_rad),
        pshape::Cuboid::new(Vector::new(r.half_length_m, r.half_width_m)),
    )
}

/// Parry's verdict for one footprint/shape pair.
#[derive(Copy, Clone, Debug, PartialEq)]
enum Verdict {
    /// Overlapping by more than `TOL` (penetration depth).
    Overlap,
    /// Separated by more than `TOL`; carries the distance.
    Apart(f64),
    /// Within `TOL` of touching: skipped.
    Ambiguous,
}

fn parry_verdict(r: &OrientedRect, s: &Shape) -> Verdict {
    let (p1, cub) = footprint_parry(r);
    let (p2, sh) = to_parry(s);
    let dist = query::distance(&p1, &cub, &p2, &*sh).unwrap().distance;
    if dist > TOL {
        return Verdict::Apart(dist);
    }
    if !query::intersection_test(&p1, &cub, &p2, &*sh)
        .unwrap()
        .intersecting
    {
        return Verdict::Ambiguous;
    }
    match query::contact(&p1, &cub, &p2, &*sh, 0.0).unwrap() {
        Some(c) if c.dist < -TOL => Verdict::Overlap,
        _ => Verdict::Ambiguous,
    }
}

/// Combined verdict over the world: `Some(None)` = in contact, `Some(Some(d))` = apart with
/// clearance `d`, `None` = ambiguous.
fn world_verdict(r: &OrientedRect, shapes: &[Shape]) -> Option<Option<f64>> {
    let verdicts: Vec<Verdict> = shapes.iter().map(|s| parry_verdict(r, s)).collect();
    if verdicts.contains(&Verdict::Overlap) {
        return Some(None);
    }
    let mut clearance = f64::INFINITY;
    for v in verdicts {
        match v {
            Verdict::Apart(d) => clearance = clearance.min(d),
            _ => return None,
        }
    }
    Some(Some(clearance))
}

/// Vertices a ray can be aimed at (segment / polyline points and rectangle corners, computed
/// exactly as `World::new` computes them), each with its neighbours along the outline.
fn vertices(s: &Shape) -> Vec<(Vec2, Vec<Vec2>)> {
    let chain = |p: &[Vec2], closed: bool| -> Vec<(Vec2, Vec<Vec2>)> {
        let n = p.len();
        (0..n)
            .map(|i| {
                let mut nb = Vec::new();
                if i > 0 || closed {
                    nb.push(p[(i + n - 1) % n]);
                }
                if i + 1 < n || closed {
                    nb.push(p[(i + 1) % n]);
                }
                (p[i], nb)
            })
            .collect()
    };
    match s {
        Shape::Segment { a, b } => chain(&[*a, *b], false),
        Shape::Polyline { points } => chain(points, false),
        Shape::Polygon { points } => chain(points, true),
        Shape::Rect {
            centre,
            half_extents,
            angle_rad,
        } => {
            let corners = OrientedRect {
                centre: *centre,
                heading_rad: *angle_rad,
                half_length_m: half_extents.x.abs(),
                half_width_m: half_extents.y.abs(),
            }
            .corners();
            chain(&corners, true)
        }
        Shape::Circle { .. } => vec![],
    }
}

fn rel_tol(x: f64) -> f64 {
    TOL * x.abs().max(1.0)
}

proptest! {
    #![proptest_config(config())]

    /// Random rays into random worlds: same hit/miss and distance as parry (cast unbounded,
    /// range limit applied here, since parry's limited cuboid cast truncates exits).
    #[test]
    fn cast_ray_matches_parry(
        shapes in world_shapes(),
        origin in point(),
        dir in unit_dir(),
        max_m in 0.1..5.0f64,
    ) {
        let parry = parry_ray(&shapes, origin, dir);
        if let Some(p) = parry {
            prop_assume!((p - max_m).abs() > rel_tol(max_m));
        }
        let expected = parry.filter(|&p| p <= max_m);
        let got = World::new(&shapes).cast_ray(origin, dir, max_m);
        match (got, expected) {
            (None, None) => {}
            (Some(t), Some(p)) => prop_assert!(
                (t - p).abs() <= rel_tol(p),
                "veer {t} vs parry {p} (diff {:e})",
                t - p
            ),
            _ => prop_assert!(false, "hit/miss differs: veer {got:?} vs parry {expected:?}"),
        }
    }

    /// A ray aimed at a vertex, `dir = normalized(vertex - origin)`, from either a random
    /// origin or one displaced from the vertex along a world axis (then the f64 ray passes
    /// through the vertex exactly). It must hit at the vertex, or nearer where parry sees
    /// something in front, whenever the ray really has to meet the outline there: exact
    /// axis aim, or the vertex's outline neighbours on strictly opposite sides of the ray
    /// (a polyline joint crossed, a rectangle entered or left through its corner). At a
    /// silhouette vertex (all neighbours on one side: segment ends, convex tips, grazed
    /// corners) the rounded direction can pass a sub-ulp beside the vertex, so a miss is
    /// allowed there, but no hit may be reported in front of the vertex.
    #[test]
    fn cast_ray_aimed_at_vertex_hits_it(
        target in prop_oneof![segment(), polyline(), rect()],
        others in prop::collection::vec(any_shape(), 0..4),
        pick in any::<Index>(),
        random_origin in point(),
        axis_aim in prop::option::of((0..4usize, 0.01..4.0f64)),
    ) {
        let vs = vertices(&target);
        let (v, neighbours) = vs[pick.index(vs.len())].clone();
        let origin = match axis_aim {
            None => random_origin,
            Some((axis, k)) => {
                let step = [Vec2::new(k, 0.0), Vec2::new(0.0, k)][axis % 2];
                if axis < 2 { v.sub(step) } else { v.add(step) }
            }
        };
        let to_v = v.sub(origin);
        let e = to_v.length();
        prop_assume!(e > 1e-3);
        let dir = to_v.normalized();
        let sides: Vec<f64> = neighbours.iter().map(|n| dir.cross(n.sub(origin))).collect();
        // Skip outline edges (nearly) along the ray: which end is hit first is ambiguous,
        // and at grazing incidence the hit distance is ill-conditioned (parry was seen off
        // by ~1e-8 at a 3e-4 rad graze where veer matched the exact rational answer).
        prop_assume!(sides.iter().all(|s| s.abs() > TOL));
        prop_assume!(neighbours.iter().all(|n| {
            let edge = n.sub(v);
            dir.cross(edge).abs() > MIN_GRAZE_SIN * edge.length()
        }));
        let must_hit = axis_aim.is_some()
            || (sides.iter().any(|&s| s > 0.0) && sides.iter().any(|&s| s < 0.0));
        let mut shapes = others;
        shapes.push(target);
        let expected = parry_ray(&shapes, origin, dir).map_or(e, |p| p.min(e));
        let got = World::new(&shapes).cast_ray(origin, dir, e + 1.0);
        if must_hit || expected < e - rel_tol(e) {
            let Some(t) = got else {
                return Err(TestCaseError::fail(format!(
                    "missed vertex {v:?} at {e} (expected {expected}, sides {sides:?})"
                )));
            };
            prop_assert!(
                (t - expected).abs() <= rel_tol(expected),
                "veer {t} vs expected {expected} (vertex at {e}, diff {:e})",
                t - expected
            );
        } else if let Some(t) = got {
            prop_assert!(
                t >= e - rel_tol(e),
                "silhouette vertex at {e}: veer reports a hit in front at {t}"
            );
        }
    }

    /// Closed-set footprint overlap (touching, containment either way) as parry sees it.
    #[test]
    fn rect_contact_matches_parry(shapes in world_shapes(), r in footprint()) {
        let verdict = world_verdict(&r, &shapes);
        prop_assume!(verdict.is_some());
        let parry_contact = verdict.unwrap().is_none();
        let got = World::new(&shapes).rect_contact(&r);
        prop_assert_eq!(
            got.is_some(),
            parry_contact,
            "veer contact {:?}, parry verdict {:?}",
            got,
            verdict
        );
    }

    /// Clearance equals parry's minimum distance when apart, and is exactly 0 in contact.
    #[test]
    fn rect_clearance_matches_parry(shapes in world_shapes(), r in footprint()) {
        let verdict = world_verdict(&r, &shapes);
        prop_assume!(verdict.is_some());
        let c = World::new(&shapes).rect_clearance(&r);
        match verdict.unwrap() {
            None => prop_assert_eq!(c, 0.0, "in contact per parry, clearance {}", c),
            Some(d) => prop_assert!(
                (c - d).abs() <= TOL,
                "veer clearance {c} vs parry distance {d} (diff {:e})",
                c - d
            ),
        }
    }
}
