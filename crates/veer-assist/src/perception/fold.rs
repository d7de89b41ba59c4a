//! Fold-back by dead reckoning: a wall a sensor saw near its minimum range is carried along
//! by odometry, and while it is still that near, a farther reading is not believed.
//!
//! Below its minimum range a Sharp IR sensor folds back: its output falls again, so a wall
//! that keeps coming nearer reads *farther*, smoothly, at about the rate the robot closes
//! on it (veer's model reads `min^2 / d`), or jumps out when it closes fast. A rise, smooth
//! or sudden, cannot be told from a wall falling away by the reading alone (the range
//! guard, which sees only readings, can only hold a jump for a while). What can tell them
//! apart is the robot's own motion: a wall seen at the edge of the fold, moved with the
//! robot, says where that wall should be now. While that place is within the fold band, a
//! reading beyond it is taken as folded, and the sensor reads the carried wall instead.
//! For the point-based laws this is the only fold-back hold: their range guard does not
//! read a jump from the fold as near (`fold_hold_s` 0 in
//! [`RangeGuard::POINT_LAW`](crate::RangeGuard::POINT_LAW)).
//!
//! The carried wall is a line through the hit that entered the fold band: along the wall
//! direction the [memory](crate::perception::memory) gives for it (side sensors: the sensor's own
//! track, the line to its side's other sensor, or the lane's direction where that closes
//! on the robot faster; along the heading if none), or across the beam (forward sensors,
//! which see a face). It is dropped when odometry says
//! the robot has moved back out of the band, when the beam runs along it, or after
//! `fold_carry_m` of travel or `fold_carry_s` (a wall that really ended is believed then;
//! both in [`Lookahead`](crate::Lookahead)).
//!
//! Frame: the rear-axle frame of [perception](crate::perception), `x` forward, `y` left, m.
use crate::real::Real;

use crate::perception::Perception;
use crate::perception::beam::{Hit, Ray};

/// One sensor's carried wall: a point of it and its direction, in the rear-axle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Carried {
    x: Real,
    y: Real,
    ux: Real,
    uy: Real,
    /// Travel since the wall entered the fold band, m; infinite: none carried.
    travel_m: Real,
    /// When the wall entered the fold band, s.
    since_s: Real,
}

impl Carried {
    pub(crate) const NONE: Carried = Carried {
        x: 0.0,
        y: 0.0,
        ux: 1.0,
        uy: 0.0,
        travel_m: Real::INFINITY,
        since_s: Real::NAN,
    };

    /// Moves the wall by the robot's motion: the rear axle moved `(dx, dy)` and the frame
    /// turned by the angle whose cosine and sine are `(c, s)`, over `travel_m` of travel.
    pub(crate) fn moved(&mut self, dx: Real, dy: Real, c: Real, s: Real, travel_m: Real) {
        if self.travel_m.is_infinite() {
            return;
        }
        let (x, y) = (self.x - dx, self.y - dy);
        self.x = c * x + s * y;
        self.y = -s * x + c * y;
        let (ux, uy) = (self.ux, self.uy);
        self.ux = c * ux + s * uy;
        self.uy = -s * ux + c * uy;
        self.travel_m += travel_m;
    }

    /// Distance along `ray` to the carried wall at `now_s`, m (`None` if none is carried,
    /// it is held no longer, the beam runs along it, or the wall would be at or behind the
    /// beam's start: the robot would be touching it, so the carried line is wrong, as for a
    /// curved surface extended along its tangent).
    fn along(&self, params: &Perception, ray: &Ray, now_s: Real) -> Option<Real> {
        if !(self.travel_m <= params.fold_carry_m && now_s - self.since_s <= params.fold_carry_s) {
            return None;
        }
        let cross = ray.ux * self.uy - ray.uy * self.ux;
        if cross.is_nan() || crate::real::fabs(cross) < params.grazing_sin {
            return None;
        }
        let (px, py) = (self.x - ray.x, self.y - ray.y);
        Some((px * self.uy - py * self.ux) / cross).filter(|&r| r > 0.0)
    }

    /// This step's hit at `now_s` for the sensor of `ray`, given what it measured (`None`:
    /// no return) and, asked only when a wall enters the fold band, the direction that wall
    /// runs in, if known (unit, forward).
    ///
    /// While the carried wall is within the fold band, a reading nearer than it moves it
    /// there, and a farther one, whether it rose smoothly or jumped (or the return was
    /// lost), is taken as folded: the carried wall's hit is used. This is the one fold-back
    /// hold of the point-based laws (their range guard does not read a jump from the fold
    /// as near, [`RangeGuard::POINT_LAW`](crate::RangeGuard::POINT_LAW)).
    pub(crate) fn apply(
        &mut self,
        params: &Perception,
        ray: &Ray,
        now_s: Real,
        hit: Option<Hit>,
        wall: impl FnOnce() -> Option<(Real, Real)>,
    ) -> Option<Hit> {
        let measured = hit.map_or(Real::INFINITY, |h| {
            (h.x - ray.x) * ray.ux + (h.y - ray.y) * ray.uy
        });
        if let Some(r) = self.along(params, ray, now_s).filter(|&r| r <= ray.fold_m) {
            if let Some(h) = hit
                && measured <= r
            {
                // Nearer than carried: the wall is where the sensor says.
                self.x = h.x;
                self.y = h.y;
                return hit;
            }
            return Some(Hit {
                x: ray.x + r * ray.ux,
                y: ray.y + r * ray.uy,
                near_fold: true,
                side_looking: ray.side_looking,
                side: ray.side,
            });
        }
        self.travel_m = Real::INFINITY;
        if let Some(h) = hit
            && measured <= ray.fold_m
        {
            let (ux, uy) = if ray.side_looking {
                wall().unwrap_or((1.0, 0.0))
            } else {
                (-ray.uy, ray.ux)
            };
            (self.x, self.y, self.ux, self.uy) = (h.x, h.y, ux, uy);
            self.travel_m = 0.0;
            self.since_s = now_s;
        }
        hit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law's default perception.
    const P: Perception = Perception {
        law: crate::Lookahead::DEFAULT,
        lane_keeping: false,
    };

    /// A left sensor at the origin looking left, minimum range 0.10 m, band 0.03 m.
    const LEFT: Ray = Ray {
        x: 0.0,
        y: 0.0,
        ux: 0.0,
        uy: 1.0,
        fold_m: 0.13,
        noise_m: 0.03,
        side_looking: true,
        side: 1,
    };
    /// Control period, s.
    const DT: Real = 0.02;

    fn hit(d: Real) -> Option<Hit> {
        Some(Hit {
            x: 0.0,
            y: d,
            near_fold: d <= 0.13,
            side_looking: true,
            side: 1,
        })
    }

    /// Steps a robot driving at `closing_rad` toward a straight left wall first `d0` away,
    /// 1 cm of travel per step, with the sensor folding back below 0.10 m; returns the
    /// distance used at each step and the true one.
    fn closing(d0: Real, closing_rad: Real, steps: usize) -> ([Real; 64], [Real; 64]) {
        let (mut used, mut truth) = ([0.0; 64], [0.0; 64]);
        let mut c = Carried::NONE;
        let mut d = d0;
        // The wall's direction in the body frame: turned toward the robot.
        let wall = (
            crate::real::cos(closing_rad),
            -crate::real::sin(closing_rad),
        );
        for k in 0..steps.min(64) {
            let read = if d < 0.10 { 0.01 / d.max(1e-6) } else { d };
            let seen = if read > 0.8 { None } else { hit(read) };
            let got = c.apply(&P, &LEFT, k as Real * DT, seen, || Some(wall));
            used[k] = got.map_or(Real::INFINITY, |h| h.y);
            truth[k] = d;
            // Straight on, 1 cm forward: along the beam the wall comes nearer by
            // tan(angle) cm.
            c.moved(0.01, 0.0, 1.0, 0.0, 0.01);
            d -= 0.01 * crate::real::tan(closing_rad);
        }
        (used, truth)
    }

    #[test]
    fn a_wall_closing_past_the_fold_reads_where_odometry_carries_it() {
        // 15 degrees toward the wall from 0.16 m: below 0.10 m after 22 cm, where the
        // sensor's reading rises again (0.11 m at 9 cm true).
        let (used, truth) = closing(0.16, 0.26, 30);
        for k in 0..30 {
            assert!(
                (used[k] - truth[k]).abs() < 1e-9,
                "step {k}: used {} for true {}",
                used[k],
                truth[k]
            );
        }
        assert!(
            truth[29] < 0.09,
            "the run must reach the fold: {}",
            truth[29]
        );
    }

    #[test]
    fn a_wall_falling_away_is_believed() {
        // Leaving a wall first at 0.12 m: the reading grows, and odometry agrees.
        let (used, truth) = closing(0.12, -0.3, 30);
        for k in 0..30 {
            assert!(
                (used[k] - truth[k]).abs() < 1e-9,
                "step {k}: {} vs {}",
                used[k],
                truth[k]
            );
        }
    }

    #[test]
    fn a_smooth_rise_or_a_jump_is_taken_as_folded_while_the_carried_wall_is_near() {
        let along = Some((1.0, 0.0));
        let mut c = Carried::NONE;
        let mut t = 0.0;
        assert_eq!(c.apply(&P, &LEFT, t, hit(0.11), || along), hit(0.11));
        // The reading rises 1 cm per step beside a wall odometry says is still 0.11 m
        // away: folded, for P.fold_carry_m of travel; then believed.
        let mut read = 0.11;
        let mut travelled = 0.0;
        while travelled < P.fold_carry_m - 0.011 {
            c.moved(0.01, 0.0, 1.0, 0.0, 0.01);
            (travelled, read, t) = (travelled + 0.01, read + 0.01, t + DT);
            let got = c.apply(&P, &LEFT, t, hit(read), || along).expect("carried");
            assert!((got.y - 0.11).abs() < 1e-9 && got.near_fold, "{got:?}");
        }
        c.moved(0.02, 0.0, 1.0, 0.0, 0.02);
        assert_eq!(
            c.apply(&P, &LEFT, t + DT, hit(read + 0.01), || along),
            hit(read + 0.01)
        );
        // A jump from the band, or a lost return, is held the same way: this is the point
        // laws' one fold-back hold (their range guard no longer reads it as near).
        let mut c = Carried::NONE;
        c.apply(&P, &LEFT, 0.0, hit(0.11), || along);
        c.moved(0.01, 0.0, 1.0, 0.0, 0.01);
        let got = c
            .apply(&P, &LEFT, DT, hit(0.30), || along)
            .expect("carried");
        assert!((got.y - 0.11).abs() < 1e-9 && got.near_fold, "{got:?}");
        c.moved(0.01, 0.0, 1.0, 0.0, 0.01);
        let got = c
            .apply(&P, &LEFT, 2.0 * DT, None, || along)
            .expect("carried");
        assert!((got.y - 0.11).abs() < 1e-9 && got.near_fold, "{got:?}");
        // Once odometry says the robot has moved back out of the band, the jump stands.
        c.moved(0.0, -0.05, 1.0, 0.0, 0.05);
        assert_eq!(c.apply(&P, &LEFT, 3.0 * DT, hit(0.30), || along), hit(0.30));
    }

    #[test]
    fn at_rest_the_carried_wall_holds_for_its_time_only() {
        let along = Some((1.0, 0.0));
        let mut c = Carried::NONE;
        c.apply(&P, &LEFT, 0.0, hit(0.12), || along);
        // Not moving, the reading creeps up (a pillar's curve, or noise): carried at first,
        // believed once P.fold_carry_s has passed.
        let got = c
            .apply(&P, &LEFT, 0.1, hit(0.15), || along)
            .expect("carried");
        assert!((got.y - 0.12).abs() < 1e-9, "{got:?}");
        assert_eq!(
            c.apply(&P, &LEFT, P.fold_carry_s + 0.01, hit(0.15), || along),
            hit(0.15)
        );
    }

    #[test]
    fn a_slow_sensor_repeating_its_reading_is_judged_on_its_new_readings() {
        // The sensor updates every 40 ms, the loop runs every 10 ms: the rise arrives in one
        // step, but over 40 ms it is smooth (1.5 m/s * 0.04 s + 0.03 m = 0.09 m).
        let along = Some((1.0, 0.0));
        let mut c = Carried::NONE;
        c.apply(&P, &LEFT, 0.0, hit(0.12), || along);
        for k in 1..4 {
            assert!(
                c.apply(&P, &LEFT, 0.01 * k as Real, hit(0.12), || along)
                    .is_some()
            );
        }
        let got = c
            .apply(&P, &LEFT, 0.04, hit(0.19), || along)
            .expect("carried");
        assert!((got.y - 0.12).abs() < 1e-9, "{got:?}");
    }

    #[test]
    fn a_carried_wall_that_reaches_the_sensor_is_dropped() {
        // A line closing at 45 degrees from 0.12 m: after 12 cm of travel it would meet
        // the sensor, which means the robot would be touching a wall it has not hit: the
        // line was wrong (a pillar's tangent), and the reading is believed again.
        let wall = Some((crate::real::sqrt(0.5), -crate::real::sqrt(0.5)));
        let mut c = Carried::NONE;
        c.apply(&P, &LEFT, 0.0, hit(0.12), || wall);
        c.moved(0.06, 0.0, 1.0, 0.0, 0.06);
        let got = c.apply(&P, &LEFT, DT, hit(0.14), || wall).expect("carried");
        assert!((got.y - 0.06).abs() < 1e-9, "{got:?}");
        c.moved(0.07, 0.0, 1.0, 0.0, 0.07);
        assert_eq!(c.apply(&P, &LEFT, 2.0 * DT, hit(0.16), || wall), hit(0.16));
    }

    #[test]
    fn a_forward_sensor_carries_the_face_it_sees() {
        let ahead = Ray {
            ux: 1.0,
            uy: 0.0,
            side_looking: false,
            side: 0,
            ..LEFT
        };
        let at = |d: Real| {
            Some(Hit {
                x: d,
                y: 0.0,
                near_fold: d <= 0.13,
                side_looking: false,
                side: 0,
            })
        };
        let mut c = Carried::NONE;
        assert_eq!(c.apply(&P, &ahead, 0.0, at(0.12), || None), at(0.12));
        // 4 cm closer the face is at 0.08 m and the sensor reads 0.125 m.
        c.moved(0.04, 0.0, 1.0, 0.0, 0.04);
        let got = c
            .apply(&P, &ahead, DT, at(0.125), || None)
            .expect("carried");
        assert!((got.x - 0.08).abs() < 1e-9, "{got:?}");
        // Backing off 5 cm per odometry: 0.13 m, the band's edge, then out of it.
        c.moved(-0.05, 0.0, 1.0, 0.0, 0.05);
        let got = c
            .apply(&P, &ahead, 2.0 * DT, at(0.13), || None)
            .expect("at the edge");
        assert!((got.x - 0.13).abs() < 1e-9, "{got:?}");
        c.moved(-0.01, 0.0, 1.0, 0.0, 0.01);
        assert_eq!(c.apply(&P, &ahead, 3.0 * DT, at(0.14), || None), at(0.14));
    }
}
