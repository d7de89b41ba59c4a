//! The broadphase: a uniform grid over the world's bounding box. Each cell lists the
//! primitives (segments, discs, solid regions) whose bounding boxes touch it, in compact
//! arrays built once; queries allocate nothing.
//!
//! - A ray walks the cells along it in order (Amanatides and Woo's traversal) and stops at
//!   the first cell whose far edge lies beyond the nearest hit found so far.
//! - A footprint tests the primitives of the cells under its bounding box, and returns the
//!   contact with the lowest-indexed primitive, as the linear scan does (so the reported
//!   contact point is the same).
//! - A clearance grows rings of cells around the footprint until the ring's distance exceeds
//!   the nearest distance found.
//!
//! Every query computes the same candidate tests as the linear scan and takes the same
//! minimum, so the answers are identical to the bit; the grid only skips primitives that
//! cannot matter.

use super::prim::{
    Disc, Ray, Region, Seg, clip_point, disc_clearance, disc_contact, region_contains,
    seg_clearance,
};
use super::{PreparedRect, Vec2};

/// Worlds with more primitives than this get a grid; below it a linear scan is as fast.
pub const GRID_MIN_ITEMS: usize = 48;

/// Target number of primitive references per cell (sets the cell size).
const ITEMS_PER_CELL: f64 = 2.0;

/// The smallest cell, m.
const CELL_MIN_M: f64 = 0.05;

/// The most cells along one axis.
const CELLS_MAX: usize = 4096;

/// Cell lists in compressed form: cell `k`'s items are `items[start[k]..start[k + 1]]`.
#[derive(Clone, Debug, PartialEq)]
struct Lists {
    start: Vec<u32>,
    items: Vec<u32>,
}

/// The grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    origin: Vec2,
    cell_m: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    segs: Lists,
    discs: Lists,
    regions: Lists,
}

impl Grid {
    /// A grid for these primitives, or `None` for a world small enough to scan (or one
    /// whose bounds are not finite).
    pub(super) fn build(segs: &[Seg], discs: &[Disc], regions: &[Region]) -> Option<Grid> {
        let n = segs.len() + discs.len();
        if n <= GRID_MIN_ITEMS {
            return None;
        }
        let boxes_s: Vec<(Vec2, Vec2)> = segs.iter().map(|s| (s.min, s.max)).collect();
        let boxes_d: Vec<(Vec2, Vec2)> = discs
            .iter()
            .map(|d| {
                let r = Vec2::new(d.r, d.r);
                (d.c.sub(r), d.c.add(r))
            })
            .collect();
        let boxes_r: Vec<(Vec2, Vec2)> = regions.iter().map(|g| (g.min, g.max)).collect();
        let (lo, hi) = boxes_s
            .iter()
            .chain(&boxes_d)
            .copied()
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))?;
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        // A margin so that nothing lies on the outer edge.
        let span = hi.sub(lo);
        let pad = 1e-6 * (1.0 + span.x.max(span.y));
        let origin = lo.sub(Vec2::new(pad, pad));
        let (w, h) = (span.x + 2.0 * pad, span.y + 2.0 * pad);
        let cell_m = (w * h * ITEMS_PER_CELL / n as f64)
            .sqrt()
            .max(CELL_MIN_M)
            .max(w.max(h) / CELLS_MAX as f64);
        let nx = ((w / cell_m).ceil() as usize).clamp(1, CELLS_MAX);
        let ny = ((h / cell_m).ceil() as usize).clamp(1, CELLS_MAX);
        let mut g = Grid {
            origin,
            cell_m,
            inv_cell: 1.0 / cell_m,
            nx,
            ny,
            segs: Lists {
                start: Vec::new(),
                items: Vec::new(),
            },
            discs: Lists {
                start: Vec::new(),
                items: Vec::new(),
            },
            regions: Lists {
                start: Vec::new(),
                items: Vec::new(),
            },
        };
        g.segs = g.lists(&boxes_s);
        g.discs = g.lists(&boxes_d);
        g.regions = g.lists(&boxes_r);
        Some(g)
    }

    /// The cell range `(x0, y0, x1, y1)` (inclusive, clamped) that a box touches, padded so
    /// that a box on a cell edge is in both cells.
    fn range(&self, min: Vec2, max: Vec2) -> (usize, usize, usize, usize) {
        let eps = 1e-9 * self.cell_m;
        let cx = |x: f64| {
            let c = ((x - self.origin.x) * self.inv_cell).floor();
            c.clamp(0.0, (self.nx - 1) as f64) as usize
        };
        let cy = |y: f64| {
            let c = ((y - self.origin.y) * self.inv_cell).floor();
            c.clamp(0.0, (self.ny - 1) as f64) as usize
        };
        (
            cx(min.x - eps),
            cy(min.y - eps),
            cx(max.x + eps),
            cy(max.y + eps),
        )
    }

    fn lists(&self, boxes: &[(Vec2, Vec2)]) -> Lists {
        let cells = self.nx * self.ny;
        let mut count = vec![0u32; cells + 1];
        for (min, max) in boxes {
            let (x0, y0, x1, y1) = self.range(*min, *max);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    count[y * self.nx + x + 1] += 1;
                }
            }
        }
        for k in 0..cells {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[cells] as usize];
        for (i, (min, max)) in boxes.iter().enumerate() {
            let (x0, y0, x1, y1) = self.range(*min, *max);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let k = y * self.nx + x;
                    items[fill[k] as usize] = i as u32;
                    fill[k] += 1;
                }
            }
        }
        Lists {
            start: count,
            items,
        }
    }

    #[inline]
    fn cell(lists: &Lists, k: usize) -> &[u32] {
        &lists.items[lists.start[k] as usize..lists.start[k + 1] as usize]
    }

    /// As [`World::cast_ray`](super::World::cast_ray), through the cells along the ray.
    pub(super) fn cast_ray(
        &self,
        segs: &[Seg],
        discs: &[Disc],
        ray: &Ray,
        max_m: f64,
    ) -> Option<f64> {
        let (o, u) = (ray.o, ray.u);
        // Clip the ray to the grid's box (all geometry is inside it).
        let (gx0, gy0) = (self.origin.x, self.origin.y);
        let (gx1, gy1) = (
            gx0 + self.nx as f64 * self.cell_m,
            gy0 + self.ny as f64 * self.cell_m,
        );
        let (mut t0, mut t1) = (0.0f64, max_m);
        for (oc, uc, lo, hi) in [(o.x, u.x, gx0, gx1), (o.y, u.y, gy0, gy1)] {
            if uc == 0.0 {
                if oc < lo || oc > hi {
                    return None;
                }
            } else {
                let (a, b) = ((lo - oc) / uc, (hi - oc) / uc);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return None;
        }
        let p = o.add(u.scale(t0));
        let clampi = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        let mut cx = clampi((p.x - gx0) * self.inv_cell, self.nx);
        let mut cy = clampi((p.y - gy0) * self.inv_cell, self.ny);
        let step_x: isize = if u.x > 0.0 { 1 } else { -1 };
        let step_y: isize = if u.y > 0.0 { 1 } else { -1 };
        // Ray parameter at which the walk crosses the next cell edge in x and in y.
        let next_edge = |c: usize, step: isize, g0: f64, oc: f64, uc: f64| -> (f64, f64) {
            if uc == 0.0 {
                return (f64::INFINITY, f64::INFINITY);
            }
            let edge = g0 + (c as f64 + if step > 0 { 1.0 } else { 0.0 }) * self.cell_m;
            ((edge - oc) / uc, self.cell_m / uc.abs())
        };
        let (mut tx, dtx) = next_edge(cx, step_x, gx0, o.x, u.x);
        let (mut ty, dty) = next_edge(cy, step_y, gy0, o.y, u.y);
        let mut best = max_m;
        let mut found = false;
        loop {
            let k = cy * self.nx + cx;
            for &i in Grid::cell(&self.segs, k) {
                if let Some(t) = ray.seg(&segs[i as usize])
                    && t <= best
                {
                    best = t;
                    found = true;
                }
            }
            for &i in Grid::cell(&self.discs, k) {
                if let Some(t) = ray.disc(&discs[i as usize])
                    && t <= best
                {
                    best = t;
                    found = true;
                }
            }
            let t_exit = tx.min(ty);
            // A hit before this cell's far edge cannot be beaten by a later cell.
            if (found && best < t_exit) || t_exit > t1 {
                break;
            }
            if tx <= ty {
                let n = cx as isize + step_x;
                if n < 0 || n >= self.nx as isize {
                    break;
                }
                cx = n as usize;
                tx += dtx;
            } else {
                let n = cy as isize + step_y;
                if n < 0 || n >= self.ny as isize {
                    break;
                }
                cy = n as usize;
                ty += dty;
            }
        }
        found.then_some(best)
    }

    /// The cells under the rectangle's bounding box.
    fn rect_range(&self, r: &PreparedRect) -> (usize, usize, usize, usize) {
        let h = r.aabb_half;
        self.range(r.centre.sub(h), r.centre.add(h))
    }

    /// As [`World::prepared_rect_contact`](super::World::prepared_rect_contact): the contact
    /// with the lowest-indexed segment, else disc, else the centre if it lies in a solid
    /// region.
    pub(super) fn rect_contact(
        &self,
        segs: &[Seg],
        discs: &[Disc],
        regions: &[Region],
        r: &PreparedRect,
    ) -> Option<Vec2> {
        let (x0, y0, x1, y1) = self.rect_range(r);
        let mut first: Option<usize> = None;
        for y in y0..=y1 {
            for x in x0..=x1 {
                for &i in Grid::cell(&self.segs, y * self.nx + x) {
                    let i = i as usize;
                    if first.is_some_and(|f| f <= i) {
                        continue;
                    }
                    let s = &segs[i];
                    if r.aabb_overlaps(s.min, s.max)
                        && r.local_segment_overlaps(r.localize(s.a), r.localize(s.b))
                    {
                        first = Some(i);
                    }
                }
            }
        }
        if let Some(i) = first {
            let s = &segs[i];
            return Some(clip_point(r, s, r.localize(s.a), r.localize(s.b)));
        }
        let mut first: Option<(usize, Vec2)> = None;
        for y in y0..=y1 {
            for x in x0..=x1 {
                for &i in Grid::cell(&self.discs, y * self.nx + x) {
                    let i = i as usize;
                    if first.is_some_and(|(f, _)| f <= i) {
                        continue;
                    }
                    if let Some(p) = disc_contact(r, &discs[i]) {
                        first = Some((i, p));
                    }
                }
            }
        }
        if let Some((_, p)) = first {
            return Some(p);
        }
        let c = r.centre;
        let (cx, cy, _, _) = self.range(c, c);
        for &i in Grid::cell(&self.regions, cy * self.nx + cx) {
            let g = &regions[i as usize];
            if c.x < g.min.x || c.x > g.max.x || c.y < g.min.y || c.y > g.max.y {
                continue;
            }
            if region_contains(segs, g, c) {
                return Some(c);
            }
        }
        None
    }

    /// As [`World::rect_clearance`](super::World::rect_clearance) for a rectangle in contact
    /// with nothing.
    pub(super) fn rect_clearance(&self, segs: &[Seg], discs: &[Disc], r: &PreparedRect) -> f64 {
        let (x0, y0, x1, y1) = self.rect_range(r);
        let mut best = f64::INFINITY;
        let rings = self.nx.max(self.ny);
        for ring in 0..=rings {
            let (rx0, ry0) = (x0.saturating_sub(ring), y0.saturating_sub(ring));
            let (rx1, ry1) = ((x1 + ring).min(self.nx - 1), (y1 + ring).min(self.ny - 1));
            for y in ry0..=ry1 {
                for x in rx0..=rx1 {
                    // Only the ring's border: the inside was done before.
                    let inner = ring > 0 && {
                        let (px0, py0) = (x0.saturating_sub(ring - 1), y0.saturating_sub(ring - 1));
                        let (px1, py1) = (
                            (x1 + ring - 1).min(self.nx - 1),
                            (y1 + ring - 1).min(self.ny - 1),
                        );
                        (px0..=px1).contains(&x) && (py0..=py1).contains(&y)
                    };
                    if inner {
                        continue;
                    }
                    let k = y * self.nx + x;
                    for &i in Grid::cell(&self.segs, k) {
                        best = best.min(seg_clearance(r, &segs[i as usize]));
                    }
                    for &i in Grid::cell(&self.discs, k) {
                        best = best.min(disc_clearance(r, &discs[i as usize]));
                    }
                }
            }
            // Anything not yet seen lies in cells outside this ring: at least `ring` cells
            // from the rectangle's box.
            if best <= ring as f64 * self.cell_m {
                break;
            }
            if rx0 == 0 && ry0 == 0 && rx1 == self.nx - 1 && ry1 == self.ny - 1 {
                break; // the whole grid is done
            }
        }
        best
    }
}
