//! veer's own law, `lookahead`: see [`Lookahead`]. Its perception (the kept points, the
//! walls extended ahead, the lane) is [`perception`](crate::perception)'s; this is the
//! decision on the [`Scene`] it gives.
use crate::real::Real;

use crate::body::{Body, Footprint};
use crate::error::{ConfigError, Problem};
use crate::law::decide::{Decide, Decision, Request, Verdict};
use crate::law::path::PathCheck;
use crate::perception::Perception;
use crate::perception::scene::{ASSUMED_POINTS, FREE, MEMORY_POINTS, Point, Scene};
use crate::status::Contribution;

pub use crate::lookahead_params::Lookahead;

impl Lookahead {
    /// Checks every field against its declared range ([`Lookahead::PARAMS`]), then the
    /// relations between them: the body's (the rear axle within the body), and the hard
    /// margin at most the comfort clearance.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field as `lookahead.FIELD`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_params()?;
        self.footprint().validate([
            "lookahead.front_m",
            "lookahead.rear_m",
            "lookahead.half_width_m",
            "lookahead.wheelbase_m",
            "lookahead.rear_axle_m",
        ])?;
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        if self.margin_m > self.comfort_m {
            return err("lookahead.margin_m", Problem::TooLarge);
        }
        Ok(())
    }
    /// The body these parameters describe.
    pub fn footprint(&self) -> Footprint {
        Footprint {
            front_m: self.front_m,
            rear_m: self.rear_m,
            half_width_m: self.half_width_m,
            wheelbase_m: self.wheelbase_m,
            rear_axle_m: self.rear_axle_m,
        }
    }

    /// These parameters on the body `fp`.
    pub fn with_footprint(self, fp: Footprint) -> Lookahead {
        Lookahead {
            front_m: fp.front_m,
            rear_m: fp.rear_m,
            half_width_m: fp.half_width_m,
            wheelbase_m: fp.wheelbase_m,
            rear_axle_m: fp.rear_axle_m,
            ..self
        }
    }

    /// What this law's perception needs: its body, memory and lane keeping.
    pub(crate) fn perception_params(&self) -> Perception {
        Perception {
            law: *self,
            lane_keeping: true,
        }
    }
}

/// Clearances tried, from the comfort clearance down to the hard margin.
const TIERS: usize = 4;
/// Speed the robot is let on at where the way ahead is not known to be free
/// ([`Arcs::unseen`]), m/s (0.15, about a third of the robot's speed: from it the robot
/// stops in 5 mm, and the suite's time with the assist over manual stays within its check;
/// 0.1 m/s made it 1.14, DESIGN.md, "Why does the robot slow to a creep where a wall
/// ends?").
const UNSEEN_CREEP_MPS: Real = 0.15;
/// Points across the way where it is not known to be free ([`Arcs::unseen`]): 4 cm apart,
/// well under the body's width, so no arc passes between them.
const UNSEEN_POINTS: usize = 26;
/// How far across the way, from the seen wall toward the open side, it is not known to be
/// free, m (1.0: the side sensors' 0.8 m range plus the body's width; beyond that nothing
/// is seen on that side either).
const UNSEEN_WIDTH_M: Real = 1.0;
/// Steering candidates tried across the servo's travel.
const CANDIDATES: usize = 15;
/// Halvings of the interval between the operator's steering and the nearest safe candidate.
const REFINE: usize = 5;

/// The outcome of one step of the law.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Choice {
    /// Steering to command, rad (the operator's plus the correction, before the cap).
    pub steer_rad: Real,
    /// Braking wanted as a share of the brake limit, 0..=1.
    pub brake_share: Real,
    pub check: PathCheck,
    /// The sensor the correction and braking are put down to: the one whose point limited
    /// the path.
    pub responsible: Option<usize>,
}

impl Decide for Lookahead {
    fn perception(&self) -> Option<Perception> {
        Some(self.perception_params())
    }

    fn decide(
        &self,
        scene: &Scene<'_>,
        request: &Request,
        shares: &mut [Contribution],
    ) -> Decision {
        let d = Arcs {
            points: scene.points,
        }
        .decide(
            self,
            scene,
            request.steer_op_rad,
            request.speed_mps,
            request.steer_max_rad,
            request.decel_mps2,
        );
        Verdict {
            steer_rad: d.steer_rad,
            brake_n: d.brake_share * request.brake_max_n,
            responsible: d.responsible,
        }
        .decision(request, Some(d.check), shares)
    }
}

/// The scene's kept points, as the law measures free paths among them.
struct Arcs<'a> {
    points: &'a [Point],
}

impl Arcs<'_> {
    /// The law's decision on `scene` (the steering the pipeline commands in the end is
    /// recorded by [`Memory::applied`](crate::perception::memory::Memory::applied)).
    #[allow(clippy::too_many_arguments)]
    fn decide(
        &self,
        law: &Lookahead,
        scene: &Scene<'_>,
        steer_op_rad: Real,
        speed: Real,
        steer_max_rad: Real,
        decel_mps2: Real,
    ) -> Choice {
        let (ahead, walls) = (&scene.ahead[..], scene.walls);
        // The kept points every steering is checked against, gathered once (in order).
        let mut gathered = [FREE; MEMORY_POINTS];
        let mut n = 0;
        for (p, slot) in self
            .points
            .iter()
            .filter(|p| p.age_m < law.memory_m)
            .zip(gathered.iter_mut())
        {
            *slot = *p;
            n += 1;
        }
        let kept = Arcs {
            points: &gathered[..n],
        };
        let u = speed.max(0.0);
        let required = u * u / (2.0 * decel_mps2) + u * law.headway_s + law.stop_margin_m;
        // What the braking works to: the seen points and the end of the way known to be free
        // (`unseen`); the steering is chosen on the seen points alone.
        let mut known = [FREE; ASSUMED_POINTS + UNSEEN_POINTS];
        known[..ASSUMED_POINTS].copy_from_slice(ahead);
        Self::unseen(law, scene, decel_mps2, &mut known[ASSUMED_POINTS..]);
        // A steering is judged over at least the body's length: over less, the arc of any
        // steering stays within a few millimetres of the straight line, so slowly (at the
        // start, braking to a stop) a hard turn would pass a clearance that the straight
        // line, alongside a wall just inside it, does not: the law then swung the wheels to
        // a lock for a few cycles and left the robot pointing at a wall (DESIGN.md).
        let judged = required.max(law.front_m + law.rear_m);
        let lane = scene.lane_steer_rad;
        // The assist's share of the say: all of it with the stick centred, none at
        // `intent_rad`. Lane keeping fades with it, and so does the clearance kept beyond
        // the hard margin: a driver who steers means to pass closer than comfort, and is
        // stopped only short of contact (DESIGN.md).
        let share = (1.0 - steer_op_rad.abs() / law.intent_rad).clamp(0.0, 1.0);
        let top_m = law.margin_m + (law.comfort_m - law.margin_m) * share;
        let lane = if speed > 0.0 { lane * share } else { 0.0 };
        let preferred = (steer_op_rad + lane).clamp(-steer_max_rad, steer_max_rad);
        // The steering: the operator's if its path keeps `top_m`, else the nearest
        // that does; failing that, the same with clearances stepped down to the hard
        // margin (the most clearance that can be had, nearest the operator); failing that,
        // the one with the longest free path. Reversing it is left alone (the arcs are forward).
        let steer = if speed < 0.0 {
            preferred
        } else {
            (0..TIERS)
                .find_map(|tier| {
                    let margin =
                        top_m + (law.margin_m - top_m) * tier as Real / (TIERS - 1) as Real;
                    kept.nearest_clear(law, ahead, preferred, judged, margin, steer_max_rad)
                })
                .unwrap_or_else(|| kept.longest(law, ahead, preferred, judged, steer_max_rad))
        };
        let operator = kept.free_path(law, &known, preferred, required, law.margin_m);
        let op_free = operator.0;
        // Kept (the common case), the steering's free path is the operator's.
        let (free_m, limit) = if steer.to_bits() == preferred.to_bits() {
            operator
        } else {
            kept.free_path(law, &known, steer, required, law.margin_m)
        };
        let limit = if steer != preferred {
            limit.or(kept.free_path(law, ahead, preferred, required, top_m).1)
        } else {
            limit
        };

        // Braking: none while the free path covers the stopping distance, the headway and
        // the stop margin; full once it is down to the stopping distance and the margin.
        let band = (u * law.headway_s).max(law.stop_margin_m);
        // Reversing, the forward arcs say nothing: no braking from them.
        let (brake_share, conflict) = if speed < 0.0 {
            (0.0, 0.0)
        } else {
            let path = ((required - free_m.max(0.0)) / band).clamp(0.0, 1.0);
            // Overruling a driver who means to steer, the law slows the robot as well: the
            // more it overrules and the more the driver means it, the harder, fading out
            // as the robot comes down to `conflict_speed_mps` (DESIGN.md).
            let slow = law.conflict_speed_mps;
            let conflict = ((steer - steer_op_rad).abs() * (1.0 - share) / law.conflict_rad)
                .min(1.0)
                * ((u - slow) / slow).clamp(0.0, 1.0);
            (path.max(conflict), conflict)
        };
        Choice {
            responsible: limit,
            steer_rad: steer,
            brake_share,
            check: PathCheck {
                operator_free_m: op_free,
                free_m,
                required_m: required,
                limiting_sensor: limit,
                walls,
                conflict_share: conflict,
            },
        }
    }

    /// The end of the way known to be free, where only one side's wall is in sight and no
    /// sensor looks ahead (DESIGN.md, "Why does the robot slow to a creep where a wall
    /// ends?"). Side sensors see nothing ahead of the body: the law takes the way as free
    /// while walls go on on both sides (a corridor goes on). Where one side's wall has
    /// ended, nothing shows that: a wall across the way (a corner's far wall) may meet the
    /// seen wall anywhere beyond. Points across the way, at right angles to the seen wall,
    /// from it toward the open side for [`UNSEEN_WIDTH_M`], beyond the foremost of the body's
    /// front and the seen wall's foremost hit by the free path a robot at
    /// [`UNSEEN_CREEP_MPS`] wants, with the hard margin: braking to them, the robot goes on at that speed, and
    /// is never held at rest. Fills `out` (all free slots otherwise).
    fn unseen(law: &Lookahead, scene: &Scene<'_>, decel_mps2: Real, out: &mut [Point]) {
        let (f, side) = match scene.fronts {
            _ if scene.looks_ahead => return,
            [Some(f), None] => (f, 1.0),
            [None, Some(f)] => (f, -1.0),
            _ => return,
        };
        let (ux, uy) = (f.ux, f.uy);
        // Along the wall: the body's foremost front corner, and the hit.
        let (xf, hw) = (law.rear_axle_m + law.front_m, law.half_width_m);
        let body = xf * ux + hw * crate::real::fabs(uy);
        let hit = f.x * ux + f.y * uy;
        let v = UNSEEN_CREEP_MPS;
        let creep = v * v / (2.0 * decel_mps2.max(Real::MIN_POSITIVE))
            + v * law.headway_s
            + law.stop_margin_m
            + law.margin_m;
        let along = body.max(hit) + creep - hit;
        // From the seen wall toward the open side (its normal, pointing away from the wall).
        let (nx, ny) = (side * uy, -side * ux);
        let n = out.len().max(2);
        for (j, p) in out.iter_mut().enumerate() {
            let t = UNSEEN_WIDTH_M * j as Real / (n - 1) as Real;
            *p = Point {
                x: f.x + along * ux + t * nx,
                y: f.y + along * uy + t * ny,
                age_m: 0.0,
                sensor: f.sensor,
                side_looking: false,
                side: 0,
            };
        }
    }

    /// The steering nearest `preferred` whose path keeps `margin` for `required` metres:
    /// `preferred` itself, or the boundary between it and the nearest such candidate across
    /// the servo's travel (found by halving); `None` if no candidate does.
    fn nearest_clear(
        &self,
        law: &Lookahead,
        ahead: &[Point],
        preferred: Real,
        required: Real,
        margin: Real,
        steer_max_rad: Real,
    ) -> Option<Real> {
        // Clear or not is all it needs: the scan stops at the first point within `required`.
        let clear = |delta: Real| {
            self.free_path_above(law, ahead, delta, required, margin, required)
                .0
                >= required
        };
        if clear(preferred) {
            return Some(preferred);
        }
        let mut best: Option<Real> = None;
        for c in 0..CANDIDATES {
            let delta = -steer_max_rad + 2.0 * steer_max_rad * c as Real / (CANDIDATES - 1) as Real;
            let nearer = best.is_none_or(|b| (delta - preferred).abs() < (b - preferred).abs());
            if nearer && clear(delta) {
                best = Some(delta);
            }
        }
        let safe = best?;
        let (mut lo, mut hi) = (preferred, safe);
        for _ in 0..REFINE {
            let mid = 0.5 * (lo + hi);
            if clear(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi)
    }

    /// The candidate steering with the longest free path under the hard margin (ties to
    /// the one nearest `preferred`).
    fn longest(
        &self,
        law: &Lookahead,
        ahead: &[Point],
        preferred: Real,
        required: Real,
        steer_max_rad: Real,
    ) -> Real {
        let own = self
            .free_path(law, ahead, preferred, required, law.margin_m)
            .0;
        let mut best = (preferred, own);
        for c in 0..CANDIDATES {
            let delta = -steer_max_rad + 2.0 * steer_max_rad * c as Real / (CANDIDATES - 1) as Real;
            // A candidate already shorter than the best cannot win: its scan may stop there.
            let f = self
                .free_path_above(law, ahead, delta, required, law.margin_m, best.1)
                .0;
            let nearer = (delta - preferred).abs() < (best.0 - preferred).abs();
            if f > best.1 || (f == best.1 && nearer) {
                best = (delta, f);
            }
        }
        // Only a clearly longer path is worth leaving the operator's for.
        if best.1 >= own + law.longer_m {
            best.0
        } else {
            preferred
        }
    }

    /// The free path along steering `delta` (m, capped at `cap`) and the sensor whose point
    /// limits it.
    fn free_path(
        &self,
        law: &Lookahead,
        ahead: &[Point],
        delta: Real,
        cap: Real,
        margin: Real,
    ) -> (Real, Option<usize>) {
        self.free_path_above(law, ahead, delta, cap, margin, Real::NEG_INFINITY)
    }

    /// [`Arcs::free_path`], but it may stop as soon as the free path is below `floor` (the
    /// value returned is then below `floor` too, the sensor may be another): for a caller
    /// that only compares it with `floor`.
    fn free_path_above(
        &self,
        law: &Lookahead,
        ahead: &[Point],
        delta: Real,
        cap: Real,
        margin: Real,
        floor: Real,
    ) -> (Real, Option<usize>) {
        let body = Body::of(&law.footprint());
        let kappa = crate::real::tan(delta) / law.wheelbase_m;
        let reach = cap + body.reach + margin;
        // Points the body cannot reach within `cap` give a contact of at least `cap`: never
        // shorter than `free`, so they are passed over without the exact contact.
        let sweep = body.sweep(kappa, margin, cap);
        let mut free = cap;
        let mut limit = None;
        for p in self
            .points
            .iter()
            .filter(|p| p.age_m < law.memory_m)
            .chain(ahead.iter().filter(|p| p.age_m == 0.0))
        {
            if p.x * p.x + p.y * p.y > reach * reach || !sweep.may_reach(p.x, p.y) {
                continue;
            }
            let s = body.contact(p.x, p.y, kappa, margin);
            if s < free {
                free = s;
                limit = Some(p.sensor as usize);
                if free < floor {
                    break;
                }
            }
        }
        (free, limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::beam::{Hit, Ray};
    use crate::perception::memory::Memory;
    use crate::perception::scene::AHEAD_POINTS;

    /// One step of the law as the assist runs it: perception, the decision, and the
    /// decision's steering recorded as the one commanded.
    trait Step {
        #[allow(clippy::too_many_arguments)]
        fn step(
            &mut self,
            law: &Lookahead,
            now_s: Real,
            hits: &[Option<Hit>],
            rays: &[Ray],
            steer_op_rad: Real,
            speed_mps: Real,
            steer_max_rad: Real,
            decel_mps2: Real,
        ) -> Choice;
    }

    impl Step for Memory {
        fn step(
            &mut self,
            law: &Lookahead,
            now_s: Real,
            hits: &[Option<Hit>],
            rays: &[Ray],
            steer_op_rad: Real,
            speed_mps: Real,
            steer_max_rad: Real,
            decel_mps2: Real,
        ) -> Choice {
            let speed = if speed_mps.is_finite() {
                speed_mps
            } else {
                0.0
            };
            let scene = self.perceive(&law.perception_params(), now_s, hits, rays, speed);
            let d = Arcs {
                points: scene.points,
            }
            .decide(law, &scene, steer_op_rad, speed, steer_max_rad, decel_mps2);
            self.applied(d.steer_rad);
            d
        }
    }

    fn body() -> Body {
        Body::of(&Lookahead::DEFAULT.footprint())
    }

    #[test]
    fn a_point_straight_ahead_is_reached_after_the_gap() {
        let b = body();
        // Front edge at 0.22 m from the rear axle; a point 0.5 m ahead on the centre line.
        let s = b.contact(0.72, 0.0, 0.0, 0.0);
        assert!((s - 0.5).abs() < 1e-12, "{s}");
        // Beside the body's path: never.
        assert_eq!(b.contact(0.72, 0.1, 0.0, 0.0), Real::INFINITY);
        // Behind: never.
        assert_eq!(b.contact(-0.3, 0.0, 0.0, 0.0), Real::INFINITY);
    }

    #[test]
    fn turning_away_from_a_point_beside_never_touches_it_and_turning_toward_does() {
        let b = body();
        // A wall point 4 cm right of the body's side, ahead of the front axle. (One level
        // with the front axle is never touched turning toward it: it lies inside the circle
        // the body's inner side sweeps.)
        let (x, y) = (0.35, -0.12);
        assert_eq!(b.contact(0.16, -0.13, -2.0, 0.0), Real::INFINITY);
        assert_eq!(b.contact(x, y, 2.0, 0.0), Real::INFINITY);
        let s = b.contact(x, y, -2.0, 0.0);
        assert!(s.is_finite() && s > 0.0 && s < 0.3, "{s}");
        // Straight on passes it.
        assert_eq!(b.contact(x, y, 0.0, 0.0), Real::INFINITY);
    }

    #[test]
    fn the_arc_contact_agrees_with_stepping_the_body_along_the_arc() {
        let b = body();
        for &(x, y, kappa) in &[
            (0.6, 0.2, 1.5),
            (0.5, -0.3, -2.0),
            (0.9, 0.05, 0.3),
            (0.3, 0.3, 2.5),
        ] {
            let s = b.contact(x, y, kappa, 0.0);
            // March the rear axle along the arc in 1 mm steps and test the point.
            let mut marched = Real::INFINITY;
            let mut t = 0.0;
            while t < 3.0 {
                let phi = t * kappa;
                let (px, py) = (
                    crate::real::sin(phi) / kappa,
                    (1.0 - crate::real::cos(phi)) / kappa,
                );
                let (dx, dy) = (x - px, y - py);
                let (c, sn) = (crate::real::cos(phi), crate::real::sin(phi));
                let (bx, by) = (c * dx + sn * dy, -sn * dx + c * dy);
                if bx >= b.x_rear && bx <= b.x_front && by.abs() <= b.half_width {
                    marched = t;
                    break;
                }
                t += 0.001;
            }
            assert!(
                (s - marched).abs() < 0.002 || (s.is_infinite() && marched.is_infinite()),
                "({x}, {y}, {kappa}): {s} vs {marched}"
            );
        }
    }

    fn side_hits(left_m: Real, right_m: Real) -> [Option<Hit>; 4] {
        let law = Lookahead::DEFAULT;
        let at = |x: Real, y: Real, side| {
            Some(Hit {
                x: x + law.rear_axle_m,
                y,
                near_fold: false,
                side_looking: true,
                side,
            })
        };
        [
            at(0.10, 0.08 + left_m, 1),
            at(0.02, 0.08 + left_m, 1),
            at(0.10, -0.08 - right_m, -1),
            at(0.02, -0.08 - right_m, -1),
        ]
    }

    #[test]
    fn parallel_walls_leave_the_operator_alone_and_a_lost_side_adds_no_push() {
        let law = Lookahead::DEFAULT;
        let mut m = Memory::new();
        let mut t = 0.0;
        let mut last = None;
        for _ in 0..100 {
            last = Some(m.step(&law, t, &side_hits(0.27, 0.27), &[], 0.0, 0.45, 0.61, 2.25));
            t += 0.01;
        }
        let d = last.unwrap();
        assert!(d.steer_rad.abs() < 1e-9 && d.brake_share == 0.0, "{d:?}");
        // The left wall ends (an opening): nothing on the left, the right wall unchanged.
        let mut hits = side_hits(0.27, 0.27);
        hits[0] = None;
        hits[1] = None;
        for _ in 0..50 {
            let d = m.step(&law, t, &hits, &[], 0.0, 0.45, 0.61, 2.25);
            assert!(d.steer_rad.abs() < 1e-9, "{d:?}");
            t += 0.01;
        }
    }

    #[test]
    fn a_driver_who_steers_toward_a_wall_may_pass_inside_the_comfort_clearance_not_into_it() {
        // A wall 0.10 m right of the body: inside the 0.12 m comfort clearance, outside the
        // 0.03 m hard margin. With the stick still the law steers away from it, to keep
        // comfort. A driver steering right (a swerve toward the wall, as through a gap whose
        // other side the side sensors have not seen) is not turned away from the wall, and
        // not let into it either: the steering keeps the hard margin.
        let law = Lookahead::DEFAULT;
        let run = |op: Real| {
            let mut m = Memory::new();
            let mut t = 0.0;
            let mut last = None;
            for _ in 0..30 {
                last = Some(m.step(&law, t, &side_hits(0.6, 0.10), &[], op, 0.45, 0.61, 2.25));
                t += 0.01;
            }
            last.unwrap()
        };
        let still = run(0.0);
        assert!(still.steer_rad > 0.0, "{still:?}");
        for op in [-0.3, -0.5] {
            // `free_m` is the free path along the sent steering at the hard margin.
            let d = run(op);
            assert!(d.steer_rad <= 0.0, "operator {op}: {d:?}");
            assert!(d.check.free_m >= d.check.required_m, "operator {op}: {d:?}");
        }
    }

    #[test]
    fn starting_slowly_between_walls_inside_the_comfort_clearance_the_law_keeps_straight() {
        // A 0.36 m corridor: 0.10 m each side of the body, inside the 0.12 m comfort
        // clearance, which the straight line therefore cannot keep for long. At a crawl
        // (below 0.08 m/s the free path wanted is under 0.1 m) a hard turn keeps it that
        // far; judged over the body's length it does not, and straight on keeps the next
        // clearance down.
        let law = Lookahead::DEFAULT;
        let mut m = Memory::new();
        let mut t = 0.0;
        for k in 0..40 {
            let speed = 0.002 * k as Real;
            let d = m.step(&law, t, &side_hits(0.10, 0.10), &[], 0.0, speed, 0.61, 2.25);
            assert!(d.steer_rad.abs() < 1e-9, "at {speed} m/s: {d:?}");
            t += 0.01;
        }
    }

    #[test]
    fn a_wall_closing_in_is_known_at_once_from_its_sides_two_sensors() {
        let law = Lookahead::DEFAULT;
        // First step, no track yet: the left front sensor reads 0.14 m, the rear 0.20 m,
        // 8 cm behind it: a wall closing in at 37 degrees, and the right side open.
        let mut hits = side_hits(0.14, 0.3);
        hits[1] = hits[1].map(|h| Hit {
            y: 0.08 + 0.20,
            ..h
        });
        hits[2] = None;
        hits[3] = None;
        let d = Memory::new().step(&law, 0.0, &hits, &[], 0.0, 0.45, 0.61, 2.25);
        let wall = d.check.walls[0].expect("the left wall's direction");
        assert!(
            (wall.angle_rad + crate::real::atan2(0.06, 0.08)).abs() < 1e-9,
            "{wall:?}"
        );
        // Extended ahead it crosses the path: the law turns right, away from it.
        assert!(d.steer_rad < -0.05, "{d:?}");
        // The same two hits on two surfaces (the front one 0.3 m nearer: the face of
        // something beside, steeper than 60 degrees) give no direction.
        hits[1] = hits[1].map(|h| Hit {
            y: 0.08 + 0.44,
            ..h
        });
        let d = Memory::new().step(&law, 0.0, &hits, &[], 0.0, 0.45, 0.61, 2.25);
        assert!(d.check.walls[0].is_none(), "{d:?}");
    }

    /// How much nearer the robot's axis than `hit` the ahead points put down on its side
    /// this step come, at most, m (0: none nearer).
    fn closes_in_m(seen: &Scene<'_>, hit: &Hit) -> Real {
        let side = Real::from(hit.side);
        seen.ahead[..2 * AHEAD_POINTS]
            .iter()
            .filter(|p| p.age_m == 0.0 && p.side == hit.side)
            .map(|p| side * (hit.y - p.y))
            .fold(0.0, Real::max)
    }

    #[test]
    fn a_surface_met_by_a_jump_nearer_is_extended_along_the_lane_not_toward_the_robot() {
        // A corridor 0.40 m each side; then the right front sensor's reading closes in at
        // 0.6 rad, either smoothly from the wall (a taper) or after a jump to 0.155 m (the
        // face of a pillar standing apart from the wall). The rear sensor still sees the wall.
        let law = Lookahead::DEFAULT;
        let (speed, dt) = (0.45, 0.01);
        let ds = speed * dt;
        let run = |jump: bool| {
            let mut m = Memory::new();
            let mut out = 0.0;
            for k in 0..51 {
                let s = (k as Real - 40.0) * ds;
                let right = if s < 0.0 {
                    0.40
                } else if jump {
                    0.155 - s * crate::real::tan(0.6)
                } else {
                    0.40 - s * crate::real::tan(0.6)
                };
                let mut hits = side_hits(0.40, 0.40);
                hits[2] = side_hits(0.40, right)[2];
                // Perception keeps the lane too: this step's walls.
                let seen = m.perceive(&law.perception_params(), k as Real * dt, &hits, &[], speed);
                out = closes_in_m(&seen, &hits[2].unwrap());
            }
            out
        };
        // The taper, 4.5 cm on, is extended ahead as it runs (along the line from the rear
        // sensor's hit, as the front one's track bends): closing in by a tenth of a metre.
        let taper = run(false);
        assert!(taper > 0.1, "{taper}");
        // The pillar's face is extended along the lane, which the corridor's walls set.
        let pillar = run(true);
        assert!(pillar < 0.01, "{pillar}");
    }

    #[test]
    fn a_wall_entering_the_fold_band_without_a_track_of_its_own_is_carried_along_the_lane() {
        // A corridor learnt at heading 0; then the robot is 0.39 rad right of it, closing on
        // a right wall that it first sees inside the fold band (after an opening: no track
        // of its own, the rear sensor sees nothing). Below 0.10 m the reading folds back
        // (0.01 / d). The wall carried through the fold must close in as the lane's wall
        // does, not run along the robot.
        let law = Lookahead::DEFAULT;
        let (speed, dt) = (0.45, 0.01);
        let ds = speed * dt;
        let rays = side_rays();
        let mut m = Memory::new();
        let mut t = 0.0;
        for _ in 0..60 {
            m.step(&law, t, &side_hits(0.3, 0.3), &rays, 0.0, speed, 0.61, 2.25);
            m.applied(0.0);
            t += dt;
        }
        let angle: Real = 0.39;
        m.turn(-angle);
        m.forget();
        let mut used = Real::NAN;
        let mut truth = Real::NAN;
        for k in 0..26 {
            let s = k as Real * ds;
            truth = 0.115 - s * crate::real::tan(angle);
            let read = if truth < 0.10 { 0.01 / truth } else { truth };
            let mut hits = [None; 4];
            hits[2] = side_hits(0.3, read)[2];
            m.step(&law, t, &hits, &rays, 0.0, speed, 0.61, 2.25);
            m.applied(0.0);
            t += dt;
            used = -0.08
                - m.kept()
                    .iter()
                    .filter(|p| p.sensor == 2 && p.age_m < law.spacing_m)
                    .map(|p| p.y)
                    .fold(Real::NAN, Real::max);
        }
        // 11 cm on, the wall is 7 cm off and reads 14.5 cm; the law uses where it is.
        assert!(truth < 0.07 && 0.01 / truth > 0.14, "{truth}");
        assert!(
            (used - truth).abs() < 0.01,
            "used {used} m, wall at {truth} m"
        );
    }

    /// The four side sensors' beams of [`side_hits`], minimum range 0.10 m, fold band 3 cm.
    fn side_rays() -> [Ray; 4] {
        let law = Lookahead::DEFAULT;
        let ray = |x: Real, side: i8| Ray {
            x: x + law.rear_axle_m,
            y: 0.08 * Real::from(side),
            ux: 0.0,
            uy: Real::from(side),
            fold_m: 0.13,
            noise_m: 0.03,
            side_looking: true,
            side,
        };
        [ray(0.10, 1), ray(0.02, 1), ray(0.10, -1), ray(0.02, -1)]
    }

    /// Thirty steps (0.3 s) at a steady `speed_mps`, stick centred; the last decision.
    fn steady(hits: &[Option<Hit>], rays: &[Ray], speed_mps: Real) -> Choice {
        let law = Lookahead::DEFAULT;
        let mut m = Memory::new();
        let mut d = None;
        for k in 0..30 {
            let t = k as Real * 0.01;
            d = Some(m.step(&law, t, hits, rays, 0.0, speed_mps, 0.61, 2.25));
        }
        d.unwrap()
    }

    #[test]
    fn where_one_wall_ends_the_robot_is_slowed_to_a_creep_and_never_held_at_rest() {
        let rays = side_rays();
        let both = side_hits(0.27, 0.27);
        let mut right_only = both;
        right_only[0] = None;
        right_only[1] = None;
        // Walls on both sides: the corridor goes on, no braking.
        assert_eq!(steady(&both, &rays, 0.45).brake_share, 0.0);
        // The left wall has ended: nothing shows the way ahead is free (a corner's far wall
        // may stand anywhere beyond), so the robot is braked at speed; the steering is the
        // operator's still (the same as with both walls).
        let d = steady(&right_only, &rays, 0.45);
        assert!(d.brake_share > 0.5, "{d:?}");
        assert!(
            d.check.free_m < 0.2 && d.check.free_m < d.check.required_m,
            "{d:?}"
        );
        assert!(d.steer_rad.abs() < 1e-9, "{d:?}");
        // At the creeping speed and at rest it brakes no more: it creeps on.
        for speed in [0.9 * UNSEEN_CREEP_MPS, 0.0] {
            let d = steady(&right_only, &rays, speed);
            assert!(d.brake_share < 1e-9, "at {speed} m/s: {d:?}");
        }
        // Neither wall (a hall): the heading is held, no braking, as before.
        assert_eq!(steady(&[None; 4], &rays, 0.45).brake_share, 0.0);
    }

    #[test]
    fn a_sensor_looking_ahead_sees_the_way_for_itself() {
        // The same one-wall case with a forward-looking sensor on the front edge that sees
        // nothing: the way ahead is its to see, and nothing brakes.
        let law = Lookahead::DEFAULT;
        let side = side_rays();
        let ahead = Ray {
            x: law.rear_axle_m + law.front_m,
            y: 0.0,
            ux: 1.0,
            uy: 0.0,
            side_looking: false,
            side: 0,
            ..side[0]
        };
        let rays = [side[0], side[1], side[2], side[3], ahead];
        let mut hits = [None; 5];
        hits[2..4].copy_from_slice(&side_hits(0.27, 0.27)[2..4]);
        let d = steady(&hits, &rays, 0.45);
        assert_eq!(d.brake_share, 0.0, "{d:?}");
        assert_eq!(d.check.free_m, d.check.required_m, "{d:?}");
    }

    #[test]
    fn a_reading_just_above_the_fold_band_does_not_place_the_lane() {
        let law = Lookahead::DEFAULT;
        let run = |left_m: Real, right_m: Real| {
            let mut m = Memory::new();
            let mut d = None;
            for k in 0..30 {
                let t = k as Real * 0.01;
                d = Some(m.step(
                    &law,
                    t,
                    &side_hits(left_m, right_m),
                    &side_rays(),
                    0.0,
                    0.3,
                    0.61,
                    2.25,
                ));
            }
            d.unwrap().check.walls
        };
        // 0.14 m may be a wall folded from below the 0.10 m minimum range: no lane from it.
        assert_eq!(run(0.14, 0.14), [None, None]);
        assert!(matches!(run(0.14, 0.30), [None, Some(_)]));
        // 0.17 m is beyond the ambiguous 3 cm: both walls place the lane.
        assert!(matches!(run(0.17, 0.17), [Some(_), Some(_)]));
    }

    #[test]
    fn forgotten_points_no_longer_limit_the_path() {
        let law = Lookahead::DEFAULT;
        let mut m = Memory::new();
        // A wall point straight ahead, seen once by a forward-looking sensor.
        let ahead = Hit {
            x: 0.40,
            y: 0.0,
            near_fold: false,
            side_looking: false,
            side: 0,
        };
        let d = m.step(&law, 0.0, &[Some(ahead)], &[], 0.0, 0.3, 0.61, 2.25);
        assert!(d.check.operator_free_m < d.check.required_m, "{d:?}");
        m.forget();
        let d = m.step(&law, 0.01, &[None], &[], 0.0, 0.3, 0.61, 2.25);
        assert_eq!(d.check.operator_free_m, d.check.required_m, "{d:?}");
    }

    #[test]
    fn forward_hits_are_one_surface_only_between_neighbouring_beams() {
        let law = Lookahead::DEFAULT;
        let front = law.rear_axle_m + law.front_m;
        // Three beams from the front edge: 30 degrees left, straight ahead, 30 degrees
        // right. The outer two meet the walls of a 0.36 m corridor 0.24 m ahead, 0.36 m
        // apart (within `bridge_m`).
        let ray = |y: Real, angle: Real| Ray {
            x: front,
            y,
            ux: crate::real::cos(angle),
            uy: crate::real::sin(angle),
            fold_m: Real::NEG_INFINITY,
            noise_m: 0.03,
            side_looking: false,
            side: if angle >= 0.0 { 1 } else { -1 },
        };
        let a = 30f64.to_radians() as Real;
        let rays = [ray(0.04, a), ray(0.0, 0.0), ray(-0.04, -a)];
        let hit = |x: Real, y: Real, side| {
            Some(Hit {
                x,
                y,
                near_fold: false,
                side_looking: false,
                side,
            })
        };
        let walls = |middle: Option<Hit>| {
            [
                hit(front + 0.24, 0.18, 1),
                middle,
                hit(front + 0.24, -0.18, -1),
            ]
        };
        let free = |middle: Option<Hit>, rays: &[Ray]| {
            let mut m = Memory::new();
            let d = m.step(&law, 0.0, &walls(middle), rays, 0.0, 0.3, 0.61, 2.25);
            (d.check.operator_free_m, d.check.required_m)
        };
        // The beam between them has no return: the corridor is open, nothing is bridged.
        let (f, r) = free(None, &rays);
        assert_eq!(f, r, "the way ahead must be free");
        // It sees a face 0.3 m ahead: left, middle and right are one surface across.
        let (f, r) = free(hit(front + 0.3, 0.0, 1), &rays);
        assert!(f < r - 0.1, "the face must block: {f} of {r}");
        // Without the beams' directions (no rays), neighbours are taken by where the hits
        // are, and the two wall hits are neighbours: bridged, as with two sensors.
        let (f, r) = free(None, &[]);
        assert!(f < r - 0.1, "{f} of {r}");
    }

    /// Ten steps (0.1 s) beside a right wall 4 cm from the body, the operator steering
    /// `steer_op_rad` at `speed_mps`. The readings are fixed to the body, so once the law
    /// has turned the robot by a tenth of a radian they describe a wall that turns with it,
    /// closing in: longer, they would no longer be a wall.
    fn beside_a_close_right_wall(steer_op_rad: Real, speed_mps: Real) -> Choice {
        let law = Lookahead::DEFAULT;
        let mut m = Memory::new();
        let mut d = None;
        for k in 0..10 {
            let hits = side_hits(0.5, 0.04);
            let t = k as Real * 0.01;
            d = Some(m.step(&law, t, &hits, &[], steer_op_rad, speed_mps, 0.61, 2.25));
        }
        d.unwrap()
    }

    #[test]
    fn heading_for_a_close_wall_is_turned_away_and_braked_only_for_overruling_the_driver() {
        let d = beside_a_close_right_wall(-0.3, 0.45);
        assert!(d.steer_rad > -0.3, "{d:?}");
        // The turned path is clear: the free path asks no braking; all of it is the
        // conflict's.
        assert!(d.check.free_m >= d.check.required_m - 1e-9, "{d:?}");
        assert!(d.check.conflict_share > 0.0, "{d:?}");
        assert_eq!(d.brake_share, d.check.conflict_share, "{d:?}");
    }

    #[test]
    fn the_conflict_parameters_are_refused_by_name_unless_positive_and_finite() {
        let refused = |law: Lookahead| match law.validate() {
            Err(ConfigError::Setting { field, problem }) => Some((field, problem)),
            _ => None,
        };
        let d = Lookahead::DEFAULT;
        for bad in [0.0, -0.3, Real::NAN, Real::INFINITY] {
            let law = Lookahead {
                conflict_rad: bad,
                ..d
            };
            let (field, _) = refused(law).expect("conflict_rad refused");
            assert_eq!(field, "lookahead.conflict_rad");
            let law = Lookahead {
                conflict_speed_mps: bad,
                ..d
            };
            let (field, _) = refused(law).expect("conflict_speed_mps refused");
            assert_eq!(field, "lookahead.conflict_speed_mps");
        }
        assert!(d.validate().is_ok());
    }

    #[test]
    fn overruling_a_driver_slows_the_robot_the_more_the_driver_means_it_and_never_holds_it() {
        let law = Lookahead::DEFAULT;
        // The share by the rule: the override times the intent, over `conflict_rad`.
        let d = beside_a_close_right_wall(-0.3, 0.45);
        let intent = 0.3 / law.intent_rad;
        let expected = ((d.steer_rad + 0.3) * intent / law.conflict_rad).min(1.0);
        assert!((d.check.conflict_share - expected).abs() < 1e-12, "{d:?}");
        // The more the driver means it, the harder, up to full braking.
        let harder = beside_a_close_right_wall(-0.6, 0.45);
        assert!(
            harder.check.conflict_share > d.check.conflict_share,
            "{harder:?}"
        );
        // With the stick centred the law still turns away from the wall, and does not brake.
        let centred = beside_a_close_right_wall(0.0, 0.45);
        assert!(centred.steer_rad > 0.0, "{centred:?}");
        assert_eq!(centred.brake_share, 0.0, "{centred:?}");
        // At `conflict_speed_mps` and below, a conflict brakes no more: it slows the robot
        // and cannot hold it at rest.
        for speed in [law.conflict_speed_mps, 0.5 * law.conflict_speed_mps, 0.0] {
            let slow = beside_a_close_right_wall(-0.6, speed);
            assert!(slow.steer_rad > -0.6, "{slow:?}");
            assert_eq!(slow.check.conflict_share, 0.0, "{slow:?}");
        }
        // Halfway down the fade, half the braking.
        let half = beside_a_close_right_wall(-0.6, 1.5 * law.conflict_speed_mps);
        let full = ((half.steer_rad + 0.6) * (0.6 / law.intent_rad) / law.conflict_rad).min(1.0);
        assert!(
            (half.check.conflict_share - 0.5 * full).abs() < 1e-12,
            "{half:?}"
        );
    }
}
