//! Lane keeping for the `lookahead` law: the steering that would bring the robot back to
//! the middle of the corridor it is in, added to the operator's while the operator is not
//! steering deliberately, so a drifting hand is corrected before the robot reaches what the
//! side sensors cannot see ahead (a pillar's face, the wall after a doorway, a taper).
//!
//! - Both sides see walls that run the same way (a corridor): aim at the centre line.
//! - One side sees a wall (an opening on the other): keep the distance to that wall that
//!   the robot's lane had, so the seen wall's side never pushes unopposed toward the
//!   opening.
//! - Neither side (a hall): hold the heading the walls last had.
//!
//! The aim is pure pursuit (Coulter 1992) of a point `lane_preview_m` ahead on the lane's
//! centre line: steering `atan(2 L sin(alpha) / l)`, `alpha` the angle to that point, `l`
//! its distance. After `lane_hold_m` of travel without a wall, the lane is forgotten.
use crate::real::Real;

/// A side's wall as the `lookahead` law sees it this step: a line through the side's front
/// sensor's newest point, in the direction its recent points run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideWall {
    /// Gap from the body's side to the wall line at the body's middle, m.
    pub gap_m: Real,
    /// Direction of the wall relative to the heading, rad, counter-clockwise.
    pub angle_rad: Real,
}

/// Lane parameters, from [`Lookahead`](crate::Lookahead).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LaneParams {
    pub preview_m: Real,
    pub max_rad: Real,
    pub hold_m: Real,
    pub wheelbase_m: Real,
    /// `lane_parallel_rad`, `lane_bend_rad`, `steep_rad`, `lane_settle_m`.
    pub parallel_rad: Real,
    pub bend_rad: Real,
    pub steep_rad: Real,
    pub settle_m: Real,
}

/// The lane's memory: the half-width of the corridor last seen and the heading its walls
/// had, in the odometry frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lane {
    /// Gap to each side's wall at the lane's centre, m (NaN: no lane).
    half_gap_m: Real,
    /// Heading of the lane in the odometry frame, rad (NaN: no lane).
    heading_rad: Real,
    /// Travel since a wall was last seen, m.
    unseen_m: Real,
    /// Lateral offset of the lane's centre line from the robot, m, left positive, measured
    /// across the lane's direction: set whenever walls give an aim, carried by odometry
    /// between (NaN: no lane).
    centre_m: Real,
}

impl Lane {
    pub(crate) const fn new() -> Lane {
        Lane {
            half_gap_m: Real::NAN,
            heading_rad: Real::NAN,
            unseen_m: 0.0,
            centre_m: Real::NAN,
        }
    }

    /// The direction the lane runs in relative to the robot's heading `heading_rad` (in the
    /// odometry frame), rad, counter-clockwise; `None` while there is no lane.
    pub(crate) fn direction_rad(&self, heading_rad: Real) -> Option<Real> {
        let a = wrap(self.heading_rad - heading_rad);
        a.is_finite().then_some(a)
    }

    /// The lane-keeping steering, rad (left positive), given each side's wall (left, right),
    /// the robot's heading in the odometry frame and the travel since the last step.
    pub(crate) fn steer(
        &mut self,
        p: &LaneParams,
        left: Option<SideWall>,
        right: Option<SideWall>,
        heading_rad: Real,
        travel_m: Real,
    ) -> Real {
        // Lateral offset of the lane's centre from the robot, m, left positive, the lane's
        // direction relative to the heading, rad, and whether that direction is the lane's
        // from now on (not while a bend is being followed: the walls' directions are
        // judged against the lane's before the bend until they agree again).
        let known = !self.half_gap_m.is_nan() && !self.heading_rad.is_nan();
        if known {
            // The robot moved across the lane by `travel sin(heading - lane heading)`.
            self.centre_m -= travel_m * crate::real::sin(wrap(heading_rad - self.heading_rad));
        }
        // How far a wall turns off the lane's last direction, rad, positive away from the
        // robot (`side` +1 for the left wall).
        let turn =
            |w: SideWall, side: Real| side * wrap(heading_rad + w.angle_rad - self.heading_rad);
        let centre = |l: SideWall, r: SideWall| {
            (
                0.5 * (l.gap_m - r.gap_m),
                0.5 * (l.angle_rad + r.angle_rad),
                true,
            )
        };
        // Keep the lane's half gap from one wall (`toward` +1: the left one).
        let beside = |w: SideWall, toward: Real, half_gap_m: Real| {
            (toward * (w.gap_m - half_gap_m), w.angle_rad, true)
        };
        let aim = match (left, right) {
            (Some(l), Some(r)) if (l.angle_rad - r.angle_rad).abs() < p.parallel_rad => {
                self.half_gap_m = 0.5 * (l.gap_m + r.gap_m);
                Some(centre(l, r))
            }
            // Two walls that do not run together, in a known lane. One turning away from the
            // robot by a bend's angle while the other runs on is where the corridor goes
            // (the inner wall of a bend turns first, the outer one is seen only once the
            // robot is in the bend): keep the lane's half gap from it. One turning away
            // steeper is the edge of an opening or the face of something beside: keep to
            // the other. One turning toward the robot while the other runs on is a
            // narrowing: the middle between them, along the wall that runs on (the closing
            // wall is the path check's; its direction holds only as far as the taper goes,
            // and seen on one side first, the taper of a narrowing on both would steer the
            // robot at the other side's). Both near the lane's direction (the sensors'
            // noise), or both turned (well into a bend, or a corridor that widens or
            // narrows on both sides): the middle.
            (Some(l), Some(r)) if known => {
                let (tl, tr) = (turn(l, 1.0), turn(r, -1.0));
                let (bend, other, toward) = if tl >= tr { (l, r, 1.0) } else { (r, l, -1.0) };
                let (most, least) = (tl.max(tr), tl.min(tr));
                Some(if most >= p.steep_rad && least.abs() < p.steep_rad {
                    beside(other, -toward, self.half_gap_m)
                } else if most >= p.bend_rad && least.abs() < p.bend_rad {
                    let (offset, angle, _) = beside(bend, toward, self.half_gap_m);
                    (offset, angle, false)
                } else if least <= -p.bend_rad && most.abs() < p.bend_rad {
                    // `bend` is the wall that turned the most: here, the one that runs on.
                    let (offset, _, _) = centre(l, r);
                    (offset, bend.angle_rad, false)
                } else {
                    centre(l, r)
                })
            }
            // One wall, in a known lane: the lane's distance from it (an opening on the
            // other side), or the lane's centre line carried by odometry, whichever aims
            // nearer the seen wall: the unseen side is where nothing can be checked. Where
            // the corridor narrows on the seen side while the other wall is out of sight (as
            // below an IR sensor's minimum range), the old distance from the near wall would
            // push the robot into that unseen wall; the centre line does not.
            (Some(w), None) | (None, Some(w)) if known => {
                let toward = if left.is_some() { 1.0 } else { -1.0 };
                let (offset, angle, settled) = beside(w, toward, self.half_gap_m);
                let offset = if self.centre_m.is_finite() {
                    toward * (toward * offset).max(toward * self.centre_m)
                } else {
                    offset
                };
                Some((offset, angle, settled))
            }
            // No lane yet: the walls' direction keeps the heading, but gives no aim.
            (Some(w), _) | (_, Some(w)) => {
                self.heading_rad = heading_rad + w.angle_rad;
                self.unseen_m = 0.0;
                return 0.0;
            }
            (None, None) => None,
        };
        let (offset_m, angle_rad) = match aim {
            Some((offset, angle, settled)) => {
                self.unseen_m = 0.0;
                self.centre_m = offset;
                if !settled {
                    (offset, angle)
                } else if known {
                    // The walls' direction moves the lane's by the share of `settle_m`
                    // travelled: one fit's noise (a tenth of a radian and more for a wall
                    // 0.5 m off) does not turn the lane, a bend's walls do within a body
                    // length.
                    let k = (travel_m.abs() / p.settle_m).min(1.0);
                    self.heading_rad += k * wrap(heading_rad + angle - self.heading_rad);
                    (offset, wrap(self.heading_rad - heading_rad))
                } else {
                    self.heading_rad = heading_rad + angle;
                    (offset, angle)
                }
            }
            None => {
                self.unseen_m += travel_m.abs();
                if self.heading_rad.is_nan() || self.unseen_m > p.hold_m {
                    *self = Lane::new();
                    return 0.0;
                }
                (0.0, wrap(self.heading_rad - heading_rad))
            }
        };
        // Pure pursuit of the lane's centre `preview_m` ahead.
        let (tx, ty) = (
            p.preview_m * crate::real::cos(angle_rad) - offset_m * crate::real::sin(angle_rad),
            p.preview_m * crate::real::sin(angle_rad) + offset_m * crate::real::cos(angle_rad),
        );
        let l2 = tx * tx + ty * ty;
        if !(l2.is_finite() && l2 > 0.0) {
            return 0.0;
        }
        // sin(alpha) / l = ty / l^2.
        let delta = crate::real::atan(2.0 * p.wheelbase_m * ty / l2);
        if delta.is_finite() {
            delta.clamp(-p.max_rad, p.max_rad)
        } else {
            0.0
        }
    }
}

/// `a` wrapped to (-pi, pi].
fn wrap(a: Real) -> Real {
    let tau = crate::real::consts::TAU;
    let mut a = a % tau;
    if a > crate::real::consts::PI {
        a -= tau;
    } else if a <= -crate::real::consts::PI {
        a += tau;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: LaneParams = LaneParams {
        preview_m: 0.6,
        max_rad: 0.15,
        hold_m: 2.0,
        wheelbase_m: 0.16,
        parallel_rad: 0.15,
        bend_rad: 0.25,
        steep_rad: crate::real::consts::FRAC_PI_3,
        settle_m: 0.1,
    };

    fn wall(gap_m: Real) -> Option<SideWall> {
        Some(SideWall {
            gap_m,
            angle_rad: 0.0,
        })
    }

    #[test]
    fn off_centre_in_a_corridor_steers_back_to_the_middle() {
        let mut lane = Lane::new();
        // Nearer the right wall: steer left.
        assert!(lane.steer(&P, wall(0.35), wall(0.19), 0.0, 0.01) > 0.0);
        // Centred and aligned: nothing.
        assert_eq!(lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01), 0.0);
    }

    #[test]
    fn an_opening_does_not_pull_toward_it() {
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        // The left wall ends; the right wall is where it was: no steering either way.
        let s = lane.steer(&P, None, wall(0.27), 0.0, 0.01);
        assert!(s.abs() < 1e-12, "{s}");
        // Drifting toward the opening, it steers back toward the right wall's lane.
        assert!(lane.steer(&P, None, wall(0.32), 0.0, 0.01) < 0.0);
    }

    #[test]
    fn a_corridor_narrowing_on_the_seen_side_keeps_the_centre_line() {
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        // The left wall drops out of sight and the right one comes 0.1 m nearer (the
        // corridor narrows on both sides): the robot is still on the centre line, so no
        // push away from the right wall toward the unseen left one.
        let s = lane.steer(&P, None, wall(0.17), 0.0, 0.01);
        assert!(s.abs() < 1e-12, "{s}");
        // Heading 0.1 rad left of the wall over 0.5 m carries the robot 5 cm left of the
        // centre line: steer back right, although the right wall is nearer than the lane's
        // half gap (keeping that gap would aim 0.1 m left, and steer left).
        let mut s = 0.0;
        for _ in 0..50 {
            s = lane.steer(&P, None, at(0.17, -0.1), 0.1, 0.01);
        }
        assert!(s < 0.0, "{s}");
    }

    #[test]
    fn a_hall_holds_the_heading_then_forgets() {
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        // No walls, heading turned 0.1 rad left: steer right, back to the lane's heading.
        assert!(lane.steer(&P, None, None, 0.1, 0.01) < 0.0);
        assert_eq!(lane.steer(&P, None, None, 0.1, 3.0), 0.0);
        // Forgotten: a heading far off the old lane's gets no steering.
        assert_eq!(lane.steer(&P, None, None, 0.5, 0.01), 0.0);
    }

    fn at(gap_m: Real, angle_rad: Real) -> Option<SideWall> {
        Some(SideWall { gap_m, angle_rad })
    }

    #[test]
    fn the_inner_wall_of_a_bend_is_followed_until_the_walls_agree_again() {
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        // A bend to the right: the right wall turns away by 30 degrees, the left runs on.
        // The lane follows the right wall (steer right), and keeps doing so while the robot
        // turns (its heading in the odometry frame going right, the walls' angles with it).
        let bend = -0.52;
        let mut heading = 0.0;
        for _ in 0..5 {
            let s = lane.steer(
                &P,
                at(0.27, -heading),
                at(0.27, bend - heading),
                heading,
                0.01,
            );
            assert!(s < -0.05, "{s} at heading {heading}");
            heading -= 0.05;
        }
        // A turn toward the robot (the right wall closing in by 0.3 rad, a narrowing) is the
        // path check's, not a bend to follow: the lane aims at the middle, along the wall
        // that runs on. Centred, that is no steering; the walls' mean direction (0.15 rad)
        // would steer about 0.08 rad left, and following the closing wall twice that. Once
        // the closing wall is nearer, the middle is to the left.
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        let s = lane.steer(&P, at(0.27, 0.0), at(0.27, 0.3), 0.0, 0.01);
        assert!(s.abs() < 1e-9, "{s}");
        let s = lane.steer(&P, at(0.27, 0.0), at(0.17, 0.3), 0.0, 0.01);
        assert!(s > 0.03, "{s}");
        // Both walls turning away (a corridor widening on both sides): the middle, straight
        // on.
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        let s = lane.steer(&P, at(0.27, 0.6), at(0.27, -0.6), 0.0, 0.01);
        assert!(s.abs() < 1e-9, "{s}");
    }

    #[test]
    fn the_lane_turns_with_its_walls_over_travel_not_at_one_fit() {
        let mut lane = Lane::new();
        lane.steer(&P, wall(0.27), wall(0.27), 0.0, 0.01);
        // One step (5 mm) on which both walls' fits read 0.35 rad to the right, as the noise
        // of a wall 0.6 m off can: the lane hardly turns (taking the fit as the lane's
        // direction would steer about -0.18 rad, past the 0.15 rad limit).
        let s = lane.steer(&P, at(0.27, -0.35), at(0.27, -0.35), 0.0, 0.005);
        assert!(s < 0.0 && s > -0.02, "{s}");
        // Walls that keep that direction over 0.3 m of travel are the corridor's: the lane
        // turns with them.
        let mut s = 0.0;
        for _ in 0..60 {
            s = lane.steer(&P, at(0.27, -0.35), at(0.27, -0.35), 0.0, 0.005);
        }
        assert!(s < -0.14, "{s}");
    }

    #[test]
    fn walls_that_do_not_run_together_give_no_aim() {
        let mut lane = Lane::new();
        let alcove = Some(SideWall {
            gap_m: 0.6,
            angle_rad: 0.8,
        });
        assert_eq!(lane.steer(&P, wall(0.27), alcove, 0.0, 0.01), 0.0);
    }
}
