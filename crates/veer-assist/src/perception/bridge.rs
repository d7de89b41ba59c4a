//! Bridging: forward-looking sensors sample a surface ahead at a few points only, so the
//! hits of two neighbouring beams, if near each other, are taken as one surface and points
//! are filled in between them.
use crate::real::Real;

use crate::perception::Perception;
use crate::perception::beam::{Hit, Ray};
use crate::perception::scene::{AHEAD_POINTS, ASSUMED_POINTS, BRIDGE_POINTS, Point};

/// Fills the bridged points into `ahead` after the walls extended ahead (from
/// `2 * AHEAD_POINTS` on), from this step's `hits` and, if not empty, each sensor's `rays`.
pub(crate) fn bridge(
    params: &Perception,
    hits: &[Option<Hit>],
    rays: &[Ray],
    ahead: &mut [Point; ASSUMED_POINTS],
) {
    // Forward-looking sensors sample a surface ahead at a few points only: the hits of
    // two sensors next to each other in beam direction, if near each other, are taken
    // as one surface between them. Only neighbours, and a beam with no return between
    // two breaks the surface: with many forward sensors, the two walls of a narrow
    // corridor are near each other with the open corridor between them. Beam
    // directions come from `rays`; without them (none given), from where the hits are.
    let mut order = [(0usize, 0.0 as Real); 16];
    let mut m = 0;
    for (i, &hit) in hits.iter().enumerate() {
        let bearing = match (rays.get(i), hit) {
            (Some(r), _) if !r.side_looking => crate::real::atan2(r.uy, r.ux),
            (None, Some(h)) if !h.side_looking => {
                crate::real::atan2(h.y, h.x - params.rear_axle_m - params.front_m)
            }
            _ => continue,
        };
        order[m] = (i, bearing);
        m += 1;
    }
    let order = &mut order[..m];
    order.sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let bridge = &mut ahead[2 * AHEAD_POINTS..];
    let mut n = 0;
    for pair in order.windows(2) {
        // The lower index first, so the bridged points are put down to the same sensor
        // as before for two forward sensors.
        let (i, j) = (pair[0].0.min(pair[1].0), pair[0].0.max(pair[1].0));
        let (Some(a), Some(b)) = (hits[i], hits[j]) else {
            continue;
        };
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let gap = crate::real::sqrt(dx * dx + dy * dy);
        if gap > params.bridge_m {
            continue;
        }
        let parts = ((gap / 0.02) as usize).clamp(1, BRIDGE_POINTS);
        for k in 1..parts {
            if n == BRIDGE_POINTS {
                break;
            }
            let t = k as Real / parts as Real;
            bridge[n] = Point {
                x: a.x + t * dx,
                y: a.y + t * dy,
                age_m: 0.0,
                sensor: i as u8,
                side_looking: false,
                side: 0,
            };
            n += 1;
        }
    }
}
