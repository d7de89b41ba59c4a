//! The broadphase grid answers every query exactly as the linear scan does (the same bits),
//! on random worlds of segments, polylines, rectangles, polygons and discs, for rays from
//! inside and outside, finite and unbounded, and for footprints anywhere.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use veer_sim::geometry::{OrientedRect, Shape, Vec2, World};

fn world(rng: &mut Pcg64Mcg, n: usize, size_m: f64) -> Vec<Shape> {
    let mut p = || Vec2::new(rng.random::<f64>() * size_m, rng.random::<f64>() * size_m);
    let mut shapes = Vec::new();
    for k in 0..n {
        let a = p();
        let shape = match k % 5 {
            0 | 1 => Shape::Segment {
                a,
                b: a.add(Vec2::new(
                    0.5 - (k % 7) as f64 * 0.15,
                    0.3 * ((k % 3) as f64 - 1.0),
                )),
            },
            2 => Shape::Polyline {
                points: vec![a, a.add(Vec2::new(0.4, 0.0)), a.add(Vec2::new(0.4, 0.7))],
            },
            3 => Shape::Rect {
                centre: a,
                half_extents: Vec2::new(0.2, 0.05 + (k % 4) as f64 * 0.05),
                angle_rad: k as f64 * 0.37,
            },
            _ => Shape::Circle {
                centre: a,
                radius_m: 0.05 + (k % 3) as f64 * 0.1,
            },
        };
        shapes.push(shape);
    }
    // A long wall across the whole world, and a solid triangle.
    shapes.push(Shape::Segment {
        a: Vec2::new(-1.0, size_m * 0.5),
        b: Vec2::new(size_m + 1.0, size_m * 0.5 + 0.3),
    });
    shapes.push(Shape::Polygon {
        points: vec![
            Vec2::new(1.0, 1.0),
            Vec2::new(3.0, 1.2),
            Vec2::new(2.0, 3.0),
        ],
    });
    shapes
}

#[test]
fn grid_queries_equal_the_linear_scan_to_the_bit() {
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for (n, size) in [(60, 5.0), (400, 20.0), (2000, 40.0)] {
        let g = World::new(&world(&mut rng, n, size));
        assert!(g.has_broadphase(), "{n} shapes");
        let lin = g.without_broadphase();
        let m = g.mirrored_y();
        let m_lin = m.without_broadphase();
        let (mut hits, mut contacts) = (0, 0);
        for _ in 0..4000 {
            let o = Vec2::new(
                rng.random::<f64>() * (size + 4.0) - 2.0,
                rng.random::<f64>() * (size + 4.0) - 2.0,
            );
            let dir = Vec2::from_angle(rng.random::<f64>() * std::f64::consts::TAU);
            let max_m = match rng.random::<u32>() % 4 {
                0 => f64::INFINITY,
                1 => 0.8,
                2 => 0.0,
                _ => rng.random::<f64>() * size,
            };
            hits += usize::from(lin.cast_ray(o, dir, max_m).is_some());
            assert_eq!(
                g.cast_ray(o, dir, max_m).map(f64::to_bits),
                lin.cast_ray(o, dir, max_m).map(f64::to_bits),
                "ray from {o:?} along {dir:?} to {max_m}"
            );
            let om = o.mirrored_y();
            let dm = dir.mirrored_y();
            assert_eq!(
                m.cast_ray(om, dm, max_m).map(f64::to_bits),
                m_lin.cast_ray(om, dm, max_m).map(f64::to_bits)
            );
            let rect = OrientedRect {
                centre: o,
                heading_rad: rng.random::<f64>() * 6.3,
                half_length_m: 0.13,
                half_width_m: 0.08,
            };
            let (a, b) = (g.rect_contact(&rect), lin.rect_contact(&rect));
            contacts += usize::from(b.is_some());
            assert_eq!(
                a.map(|p| (p.x.to_bits(), p.y.to_bits())),
                b.map(|p| (p.x.to_bits(), p.y.to_bits())),
                "footprint at {o:?}"
            );
            assert_eq!(
                g.rect_clearance(&rect).to_bits(),
                lin.rect_clearance(&rect).to_bits(),
                "clearance at {o:?}"
            );
        }
        // The comparison means something: many rays hit and many footprints touch.
        assert!(
            hits > 1000 && contacts > 200,
            "{n}: {hits} hits, {contacts} contacts"
        );
    }
}

#[test]
fn small_worlds_keep_the_linear_scan() {
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    let w = World::new(&world(&mut rng, 12, 3.0));
    assert!(!w.has_broadphase());
}
