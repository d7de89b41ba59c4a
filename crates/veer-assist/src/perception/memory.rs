//! The dead-reckoned memory of wall points and what it makes of each step's hits: range
//! readings become wall points in the body frame, kept and moved with the robot's odometry
//! for a short distance ([`Memory::perceive`]), carried through fold-back
//! ([`fold`](crate::perception::fold)), a wall a side's front sensor still sees extended
//! ahead in the direction its recent points line up in, surfaces between forward hits
//! bridged ([`bridge`](crate::perception::bridge)), and the lane kept
//! ([`lane`](crate::perception::lane)). The outcome is the step's [`Scene`].
//!
//! Frame: origin at the rear axle, `x` forward, `y` left, metres.
use crate::real::Real;

use crate::perception::Perception;
use crate::perception::beam::{Hit, Ray};
use crate::perception::bridge::bridge;
use crate::perception::fold::Carried;
use crate::perception::lane::{Lane, SideWall};
use crate::perception::scene::{
    AHEAD_POINTS, ASSUMED_POINTS, FREE, Front, MEMORY_POINTS, Point, Scene,
};

/// Most points of one sensor's track used for a wall's direction.
const TRACK_POINTS: usize = 16;

/// Perception's memory: the kept points, the last step's time and steering, the heading, the
/// lane and the walls carried through fold-back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Memory {
    points: [Point; MEMORY_POINTS],
    next: usize,
    last_s: Real,
    last_steer_rad: Real,
    /// Heading in the odometry frame (integrated from the motion model), rad.
    heading_rad: Real,
    /// Travel over the last step, m.
    step_m: Real,
    lane: Lane,
    /// Per sensor (up to 16), the travel since its last kept point.
    since_kept_m: [Real; 16],
    /// Per sensor (up to 16), the wall carried through fold-back (see [`crate::perception::fold`]).
    carried: [Carried; 16],
}

impl Memory {
    /// Records the steering actually commanded this step (after the authority cap and
    /// the servo limit), for moving the points at the next step.
    pub(crate) fn applied(&mut self, steer_rad: Real) {
        if steer_rad.is_finite() {
            self.last_steer_rad = steer_rad;
        }
    }

    /// Forgets every kept point (the lane and the heading stay).
    pub(crate) fn forget(&mut self) {
        self.points = [FREE; MEMORY_POINTS];
        self.since_kept_m = [Real::INFINITY; 16];
        self.carried = [Carried::NONE; 16];
    }

    pub(crate) const fn new() -> Memory {
        Memory {
            points: [FREE; MEMORY_POINTS],
            next: 0,
            last_s: Real::NAN,
            last_steer_rad: 0.0,
            since_kept_m: [Real::INFINITY; 16],
            carried: [Carried::NONE; 16],
            heading_rad: 0.0,
            step_m: 0.0,
            lane: Lane::new(),
        }
    }

    /// Moves the kept points by the robot's motion since the last step (kinematic bicycle
    /// on the last commanded steering and `speed_mps`), ages them, and frees the old ones.
    fn advance(&mut self, params: &Perception, now_s: Real, speed_mps: Real) {
        let dt = now_s - self.last_s;
        self.last_s = now_s;
        self.step_m = 0.0;
        // No motion on the first step, a clock going back, or a gap over `memory_gap_s`
        // (the points would have moved by an unknown amount: forget them).
        if !(dt.is_finite() && dt >= 0.0) {
            return;
        }
        if dt > params.memory_gap_s {
            self.points = [FREE; MEMORY_POINTS];
            self.carried = [Carried::NONE; 16];
            return;
        }
        let ds = speed_mps * dt;
        if ds == 0.0 {
            return;
        }
        let kappa = crate::real::tan(self.last_steer_rad) / params.wheelbase_m;
        let dpsi = ds * kappa;
        self.heading_rad += dpsi;
        self.step_m = ds;
        // Rear-axle displacement along the arc, and the rotation of the frame.
        let (dx, dy) = if dpsi.abs() < 1e-9 {
            (ds, 0.0)
        } else {
            (
                crate::real::sin(dpsi) / kappa,
                (1.0 - crate::real::cos(dpsi)) / kappa,
            )
        };
        let (s, c) = (crate::real::sin(dpsi), crate::real::cos(dpsi));
        let travel = ds.abs();
        for p in &mut self.points {
            if p.age_m >= params.memory_m {
                continue;
            }
            let (x, y) = (p.x - dx, p.y - dy);
            p.x = c * x + s * y;
            p.y = -s * x + c * y;
            p.age_m += travel;
        }
        for t in &mut self.since_kept_m {
            *t += travel;
        }
        for w in &mut self.carried {
            w.moved(dx, dy, c, s, travel);
        }
    }

    /// Keeps sensor `i`'s hit if the robot has moved `spacing_m` since its last kept one;
    /// otherwise its newest kept point is replaced by this one.
    fn keep(&mut self, params: &Perception, i: usize, hit: &Hit) {
        let point = Point {
            x: hit.x,
            y: hit.y,
            age_m: 0.0,
            sensor: i as u8,
            side_looking: hit.side_looking,
            side: hit.side,
        };
        let slot = i.min(15);
        if self.since_kept_m[slot] < params.spacing_m {
            // Replace this sensor's newest point (the one of age below the spacing).
            if let Some(p) = self
                .points
                .iter_mut()
                .find(|p| p.sensor as usize == i && p.age_m < params.spacing_m)
            {
                *p = point;
                return;
            }
        }
        self.points[self.next] = point;
        self.next = (self.next + 1) % MEMORY_POINTS;
        self.since_kept_m[slot] = 0.0;
    }

    /// One step's perception: moves and keeps the points, then assumes the walls ahead and
    /// the surfaces between forward hits, and, if `params` ask for it, works out the lane's
    /// steering. `speed` is finite; `rays`, if not
    /// empty, holds each sensor's beam, and a sensor's hit then goes through fold-back
    /// carrying ([`crate::perception::fold`]) before it is used.
    pub(crate) fn perceive(
        &mut self,
        params: &Perception,
        now_s: Real,
        measured: &[Option<Hit>],
        rays: &[Ray],
        speed: Real,
    ) -> Scene<'_> {
        self.advance(params, now_s, speed);
        // The lane's direction, for walls whose own direction is in doubt (below).
        let lane = self.lane_direction(params);
        let mut carried = [None; 16];
        let n = measured.len().min(16);
        for (i, slot) in carried.iter_mut().enumerate().take(n) {
            *slot = match rays.get(i) {
                Some(ray) => {
                    // The wall's direction if the sensor's hit enters the fold band now (only
                    // then worked out): its own track, or the line to the side's other
                    // sensor (near the fold or not: a reading coming down into the band is
                    // still true), or the lane's (below).
                    let wall = || {
                        let own = self.direction(params, i).or_else(|| {
                            let h = measured[i]?;
                            let other = measured
                                .iter()
                                .flatten()
                                .filter(|o| o.side_looking && o.side == h.side)
                                .find(|o| crate::real::fabs(o.x - h.x) > params.spacing_m)?;
                            let (rear, front) = if other.x < h.x {
                                (other, &h)
                            } else {
                                (&h, other)
                            };
                            line_direction(params, rear, front)
                        });
                        // The lane's direction too, and of the two the one that closes on
                        // the robot's side the faster: a track that crosses a taper's end
                        // or a pillar's edge mixes two surfaces (DESIGN.md).
                        let side = Real::from(ray.side);
                        match (own, lane) {
                            (Some(o), Some(l)) => Some(if side * l.1 < side * o.1 { l } else { o }),
                            (o, l) => o.or(l),
                        }
                    };
                    // A copy: the closure reads the kept points while the carry changes.
                    let mut carry = self.carried[i];
                    let hit = carry.apply(params, ray, now_s, measured[i], wall);
                    self.carried[i] = carry;
                    hit
                }
                None => measured[i],
            };
        }
        let hits = &carried[..n];
        for (i, h) in hits.iter().enumerate() {
            if let Some(h) = h {
                self.keep(params, i, h);
            }
        }

        // Points assumed this step only: walls extended ahead (first `2 * AHEAD_POINTS`),
        // then surfaces bridged between forward-looking hits.
        let mut ahead = [FREE; ASSUMED_POINTS];
        let mut walls: [Option<SideWall>; 2] = [None; 2];
        let mut fronts: [Option<Front>; 2] = [None; 2];
        let middle_x = params.rear_axle_m + 0.5 * (params.front_m - params.rear_m);

        for (k, side) in [1i8, -1].into_iter().enumerate() {
            let front = hits
                .iter()
                .enumerate()
                .filter_map(|(i, h)| h.map(|h| (i, h)))
                .filter(|(_, h)| h.side_looking && h.side == side)
                .max_by(|a, b| a.1.x.total_cmp(&b.1.x));
            let Some((i, anchor)) = front else { continue };
            // The wall's direction from the front sensor's own track; failing that (round a
            // corner the track bends), from the line through this side's two nearest hits
            // now (front and rear sensor), if they are on one surface.
            let known = self.direction(params, i).or_else(|| {
                let rear = hits
                    .iter()
                    .flatten()
                    .filter(|h| {
                        h.side_looking && h.side == side && h.x < anchor.x - params.spacing_m
                    })
                    .max_by(|a, b| a.x.total_cmp(&b.x))?;
                pair_direction(params, rear, &anchor)
            });
            // A reading just above the fold band may be a folded one (a wall nearer than
            // the minimum range reads farther): it does not place the lane. "Just above" is
            // within the range guard's noise allowance of the band (derived: a reading that
            // noise could have lifted out of the band; 0.03 m on the paper's robot).
            let ambiguous = rays.get(i).is_some_and(|r| {
                (anchor.x - r.x) * r.ux + (anchor.y - r.y) * r.uy <= r.fold_m + r.noise_m
            });
            if let (Some((ux, uy)), false) = (known, anchor.near_fold || ambiguous) {
                // Left normal of the wall line; its distance from the body's middle.
                let across = -uy * (anchor.x - middle_x) + ux * anchor.y;
                walls[k] = Some(SideWall {
                    gap_m: across * Real::from(side) - params.half_width_m,
                    angle_rad: crate::real::atan2(uy, ux),
                });
            }
            // A wall of unknown direction is assumed to run along the heading. One that runs
            // across the heading (more than `steep_rad` off it) is the face of something the
            // robot is passing, seen edge-on: it is not extended ahead.
            let (ux, uy) = known.unwrap_or((1.0, 0.0));
            let (fx, fy) = known.or(lane).unwrap_or((1.0, 0.0));
            fronts[k] = Some(Front {
                x: anchor.x,
                y: anchor.y,
                ux: fx,
                uy: fy,
                sensor: i as u8,
            });
            if crate::real::fabs(crate::real::atan2(uy, ux)) > params.steep_rad {
                continue;
            }
            // A surface the sensor came on by a jump nearer stands apart from the wall it
            // followed (a pillar, a box, the wall beyond an opening): its near edge's
            // direction says little of where it goes (a disc's tangent turns away at once),
            // so it is extended no more toward the robot than the lane runs, or than the
            // heading without a lane (DESIGN.md).
            let (ux, uy) = if self.jumped_nearer(params, i, side) {
                let (lx, ly) = lane.unwrap_or((1.0, 0.0));
                if Real::from(side) * ly > Real::from(side) * uy {
                    (lx, ly)
                } else {
                    (ux, uy)
                }
            } else {
                (ux, uy)
            };
            // Creeping (below `extrapolate_speed_mps`) the robot finds the wall by itself:
            // the guess shrinks with the speed, so a wall extended across the path cannot
            // hold a robot at rest for good.
            let reach =
                params.extrapolate_m * (speed / params.extrapolate_speed_mps).clamp(0.0, 1.0);
            let step = reach / AHEAD_POINTS as Real;
            for (j, slot) in ahead[k * AHEAD_POINTS..(k + 1) * AHEAD_POINTS]
                .iter_mut()
                .enumerate()
            {
                let d = step * (j + 1) as Real;
                *slot = Point {
                    x: anchor.x + ux * d,
                    y: anchor.y + uy * d,
                    age_m: 0.0,
                    sensor: i as u8,
                    side_looking: true,
                    side,
                };
            }
        }

        bridge(params, hits, rays, &mut ahead);

        // The lane, for a law that keeps it: this step's walls.
        let lane_steer_rad = if params.lane_keeping {
            self.lane.steer(
                &params.lane_params(),
                walls[0],
                walls[1],
                self.heading_rad,
                self.step_m,
            )
        } else {
            0.0
        };
        let looks_ahead = if rays.is_empty() {
            hits.iter().flatten().any(|h| !h.side_looking)
        } else {
            rays.iter().any(|r| !r.side_looking)
        };
        Scene {
            points: &self.points,
            memory_m: params.memory_m,
            ahead,
            walls,
            lane_steer_rad,
            beams: &[],
            fronts,
            looks_ahead,
        }
    }

    /// The direction (unit, forward) the wall sensor `sensor` sees runs in: the principal
    /// axis of its own kept points within `fit_m` of travel, newest first, up to the first
    /// jump of more than `track_jump_m` between neighbours (the edge of an opening or of
    /// an obstacle: what lies beyond it is another surface). `None` if the track has fewer
    /// than three points or spans under `fit_span_m`.
    fn direction(&self, params: &Perception, sensor: usize) -> Option<(Real, Real)> {
        let mut track = [(0.0 as Real, 0.0 as Real, 0.0 as Real); TRACK_POINTS];
        let n = self.track(sensor, |age| age <= params.fit_m, &mut track);
        let track = &track[..n];
        let mut len = track.len().min(1);
        for k in 1..track.len() {
            let (dx, dy) = (track[k].1 - track[k - 1].1, track[k].2 - track[k - 1].2);
            if dx * dx + dy * dy > params.track_jump_m * params.track_jump_m {
                break;
            }
            len = k + 1;
        }
        let track = &track[..len];
        if track.len() < 3 {
            return None;
        }
        let n = track.len() as Real;
        let mx = track.iter().map(|t| t.1).sum::<Real>() / n;
        let my = track.iter().map(|t| t.2).sum::<Real>() / n;
        let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
        for &(_, x, y) in track {
            let (dx, dy) = (x - mx, y - my);
            cxx += dx * dx;
            cxy += dx * dy;
            cyy += dy * dy;
        }
        let angle = 0.5 * crate::real::atan2(2.0 * cxy, cxx - cyy);
        let (ux, uy) = (crate::real::cos(angle), crate::real::sin(angle));
        // Spread along the axis: a uniform spread over `fit_span_m` has variance
        // `fit_span_m^2 / 12`.
        let spread = (cxx * ux * ux + 2.0 * cxy * ux * uy + cyy * uy * uy) / n;
        if !(spread.is_finite() && spread > params.fit_span_m * params.fit_span_m / 12.0) {
            return None;
        }
        // Across the axis the points must lie within the sensor's noise of a line (a
        // standard deviation under `fit_across_m`): a track round a corner is two surfaces.
        let across = (cxx * uy * uy - 2.0 * cxy * ux * uy + cyy * ux * ux) / n;
        if across.is_nan() || across >= params.fit_across_m * params.fit_across_m {
            return None;
        }
        Some(if ux < 0.0 { (-ux, -uy) } else { (ux, uy) })
    }

    /// Sensor `sensor`'s kept points whose age (m of travel) passes `within`, as `(age, x,
    /// y)`, newest first, in `out` (as many as fit); returns how many.
    fn track(
        &self,
        sensor: usize,
        within: impl Fn(Real) -> bool,
        out: &mut [(Real, Real, Real)],
    ) -> usize {
        // Fast path: walked backward from the ring's next slot the points come nearly
        // newest first (a sensor's replaced point may be the one before its newest), so an
        // insertion sort has little to do. With every age distinct the sorted order is the
        // only one, whatever the order walked; a tie, or more points than `out` holds (the
        // slot order decides which are left out), takes the path below, as before.
        let mut n = 0;
        let mut fast = true;
        let next = self.next.min(MEMORY_POINTS);
        let (recent, earlier) = self.points.split_at(next);
        for p in recent.iter().rev().chain(earlier.iter().rev()) {
            if p.sensor as usize != sensor || !within(p.age_m) {
                continue;
            }
            if n == out.len() {
                fast = false;
                break;
            }
            let mut j = n;
            while j > 0 {
                match out[j - 1].0.total_cmp(&p.age_m) {
                    core::cmp::Ordering::Greater => {
                        out[j] = out[j - 1];
                        j -= 1;
                    }
                    core::cmp::Ordering::Less => break,
                    core::cmp::Ordering::Equal => {
                        fast = false;
                        break;
                    }
                }
            }
            if !fast {
                break;
            }
            out[j] = (p.age_m, p.x, p.y);
            n += 1;
        }
        if fast {
            return n;
        }
        n = 0;
        for p in &self.points {
            if p.sensor as usize == sensor && within(p.age_m) && n < out.len() {
                out[n] = (p.age_m, p.x, p.y);
                n += 1;
            }
        }
        out[..n].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        n
    }

    /// The direction (unit, forward) the lane runs in relative to the heading, if there is a
    /// lane and it runs within `steep_rad` of the heading.
    fn lane_direction(&self, params: &Perception) -> Option<(Real, Real)> {
        self.lane
            .direction_rad(self.heading_rad)
            .filter(|a| crate::real::fabs(*a) < params.steep_rad)
            .map(|a| (crate::real::cos(a), crate::real::sin(a)))
    }

    /// Whether wall sensor `sensor` (on `side`, +1 left) came on the surface it sees now by
    /// a jump nearer: walking its points kept within `memory_m` from the newest, the first
    /// step across the heading of more than `track_jump_m` leads out, away from the
    /// robot.
    fn jumped_nearer(&self, params: &Perception, sensor: usize, side: i8) -> bool {
        let mut track = [(0.0 as Real, 0.0 as Real, 0.0 as Real); 2 * TRACK_POINTS];
        let n = self.track(sensor, |age| age < params.memory_m, &mut track);
        let side = Real::from(side);
        track[..n]
            .windows(2)
            .map(|w| side * (w[1].2 - w[0].2))
            .find(|d| crate::real::fabs(*d) > params.track_jump_m)
            .is_some_and(|d| d > 0.0)
    }
}

#[cfg(test)]
impl Memory {
    /// Turns the heading in the odometry frame by `angle_rad`.
    pub(crate) fn turn(&mut self, angle_rad: Real) {
        self.heading_rad += angle_rad;
    }

    /// The kept points, free slots included.
    pub(crate) fn kept(&self) -> &[Point] {
        &self.points
    }
}

/// The direction (unit, forward) of the line from hit `rear` to hit `front` of one side,
/// if neither is near the fold and the line runs within `steep_rad` of the heading
/// (steeper, the two hits are on two surfaces, as at the edge of an opening).
fn pair_direction(params: &Perception, rear: &Hit, front: &Hit) -> Option<(Real, Real)> {
    if rear.near_fold || front.near_fold {
        return None;
    }
    line_direction(params, rear, front)
}

/// The direction (unit, forward) of the line from hit `rear` to hit `front`, if it runs
/// within `steep_rad` of the heading.
fn line_direction(params: &Perception, rear: &Hit, front: &Hit) -> Option<(Real, Real)> {
    let (dx, dy) = (front.x - rear.x, front.y - rear.y);
    if dx.is_nan() || dx <= 0.0 || crate::real::fabs(crate::real::atan2(dy, dx)) > params.steep_rad
    {
        return None;
    }
    let d = crate::real::sqrt(dx * dx + dy * dy);
    Some((dx / d, dy / d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Lookahead;

    /// The kept points survive a gap between steps up to `memory_gap_s` and are forgotten
    /// after a longer one (the parameter, not a fixed 0.2 s, decides).
    #[test]
    fn a_gap_longer_than_memory_gap_s_forgets_the_points() {
        let hit = Hit {
            x: 0.2,
            y: 0.3,
            near_fold: false,
            side_looking: true,
            side: 1,
        };
        let kept_after = |gap_s: Real| {
            let params = Perception {
                law: Lookahead {
                    memory_gap_s: gap_s,
                    ..Lookahead::DEFAULT
                },
                lane_keeping: false,
            };
            let mut m = Memory::new();
            m.perceive(&params, 0.0, &[Some(hit)], &[], 0.3);
            m.perceive(&params, 0.3, &[None], &[], 0.3);
            m.kept()
                .iter()
                .filter(|p| p.age_m.is_finite() && p.sensor == 0)
                .count()
        };
        assert_eq!(kept_after(Lookahead::DEFAULT.memory_gap_s), 0);
        assert_eq!(kept_after(0.5), 1);
    }

    /// `Memory::track` as it was first written: the points in slot order, sorted by age.
    fn track_by_sorting(
        m: &Memory,
        sensor: usize,
        within: impl Fn(Real) -> bool,
        out: &mut [(Real, Real, Real)],
    ) -> usize {
        let mut n = 0;
        for p in &m.points {
            if p.sensor as usize == sensor && within(p.age_m) && n < out.len() {
                out[n] = (p.age_m, p.x, p.y);
                n += 1;
            }
        }
        out[..n].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        n
    }

    #[test]
    fn a_sensors_track_is_its_points_sorted_by_age_whatever_the_ring_holds() {
        // The lookahead law's defaults.
        let params = Perception {
            law: crate::lookahead_params::Lookahead::DEFAULT,
            lane_keeping: true,
        };
        let at = |x: Real, y: Real, side| {
            Some(Hit {
                x: x + params.rear_axle_m,
                y,
                near_fold: false,
                side_looking: true,
                side,
            })
        };
        let mut m = Memory::new();
        // Speeds that make the ring wrap, a sensor's newest point replaced out of slot
        // order, a stop (no ageing) and a reversal; sensor 1 sees nothing for a while.
        let mut fit_or_full = [0usize; 2];
        for k in 0..2000 {
            let t = k as Real * 0.01;
            let speed = match k % 400 {
                0..=99 => 0.45,
                100..=149 => 0.0,
                150..=199 => -0.2,
                _ => 0.3 + 0.002 * (k % 50) as Real,
            };
            let wiggle = 0.02 * crate::real::sin(0.05 * k as Real);
            let (left, right) = (0.28 + wiggle, 0.33 - wiggle);
            let mut hits = [
                at(0.10, left, 1),
                at(0.02, left, 1),
                at(0.10, -right, -1),
                at(0.02, -right, -1),
            ];
            if k % 300 > 250 {
                hits[1] = None;
            }
            let _ = m.perceive(&params, t, &hits, &[], speed);
            for sensor in 0..4 {
                // Four slots are too few for a fit's points: the slot order picks which fit.
                for (cap, within) in [
                    (4, params.fit_m),
                    (TRACK_POINTS, params.fit_m),
                    (2 * TRACK_POINTS, params.memory_m),
                ] {
                    let mut a = [(0.0, 0.0, 0.0); 2 * TRACK_POINTS];
                    let mut b = a;
                    let na = m.track(sensor, |age| age <= within, &mut a[..cap]);
                    let nb = track_by_sorting(&m, sensor, |age| age <= within, &mut b[..cap]);
                    assert_eq!((na, &a[..na]), (nb, &b[..nb]), "step {k} sensor {sensor}");
                    fit_or_full[usize::from(na == cap)] += 1;
                }
            }
        }
        // Both tracks that fit and full ones were compared.
        assert!(fit_or_full[0] > 0 && fit_or_full[1] > 0, "{fit_or_full:?}");
    }
}
