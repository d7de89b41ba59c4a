//! veer's own law, `lookahead`: see [`Lookahead`].
use crate::Real;

use crate::body::{Body, Footprint, check_fields};
use crate::error::{ConfigError, Problem};
use crate::fold::{Carried, Ray};
pub use crate::lane::SideWall;
use crate::lane::{Lane, LaneParams};

/// veer's own law, `lookahead`: keep the operator's command unless the path it leads to
/// comes too close to a wall the sensors have seen, and then change it as little as keeps the
/// path clear; brake only as much as the free path ahead is short of the stopping distance.
///
/// Where the paper's law (eq. 11-12) pushes away from every wall it sees, so that at a side
/// opening the other wall's push is left unopposed, this law never acts on a wall that is not
/// in the robot's way. It draws on:
/// - the curvature-velocity method (Simmons 1996) and the dynamic window (Fox, Burgard and
///   Thrun 1997): the robot's motion over the next moments is an arc of constant curvature,
///   and the distance it can go along that arc before its body touches an obstacle is the
///   measure of danger;
/// - shared-control minimal intervention (as in wheelchair assistance, and safety filters
///   generally): the command closest to the operator's that is still safe is the one sent;
/// - occupancy from sparse range sensors by dead reckoning: each range reading is a point of
///   the wall in the body frame, kept and moved with the robot's odometry for a short
///   distance, so the walls beside and behind the sensors are known, and a wall the front
///   sensor of a side still sees is assumed to continue ahead in the direction its recent
///   points line up in.
///
/// Frame (internal): origin at the rear axle, `x` forward, `y` left, metres. The motion model
/// is the kinematic bicycle, curvature `tan(delta) / wheelbase` about the rear axle; at the
/// robot's speeds (under 1 m/s, lateral acceleration well below the tyres' grip) the slip of
/// eq. 3-10 changes the arc little, and the margin covers the difference.
///
/// # Parameters
///
/// Lengths in metres,
/// times in seconds, body extents measured from the centre of gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lookahead {
    /// Body extent ahead of the centre of gravity, m (default 0.15, veer's robot).
    pub front_m: Real,
    /// Body extent behind the centre of gravity, m (default 0.11).
    pub rear_m: Real,
    /// Half the body's width, m (default 0.08).
    pub half_width_m: Real,
    /// Wheelbase `a + b`, m (default 0.16, Table 1).
    pub wheelbase_m: Real,
    /// Distance `b` of the rear axle behind the centre of gravity, m (default 0.07).
    pub rear_axle_m: Real,
    /// Clearance the steering keeps between the body and any seen wall point when it can,
    /// m (default 0.12: the side sensors sit on the body's edge, and a Sharp GP2Y0A21 reads
    /// nothing true below 0.10 m, where it folds back; 2 cm more for noise and the servo's
    /// lag).
    pub comfort_m: Real,
    /// Clearance kept when the comfort clearance cannot be (a narrow corridor), and the one
    /// braking works to, m (default 0.03: about eight times the IR noise at 0.3 m).
    pub margin_m: Real,
    /// Time headway: the free path wanted beyond the stopping distance, as time at the
    /// current speed, s (default 1.0: a steering change has room to act before braking is
    /// needed). A steering is judged over that free path or the body's length
    /// (`front_m + rear_m`), whichever is longer; braking works to the free path.
    pub headway_s: Real,
    /// Free path always wanted, even at rest, m (default 0.02).
    pub stop_margin_m: Real,
    /// Travel over which seen wall points are kept, m (default 0.5: twice the body length,
    /// so the rear of the body knows the corner of an opening it turns past).
    pub memory_m: Real,
    /// Travel between two kept points of one sensor, m (default 0.02).
    pub spacing_m: Real,
    /// Travel over which a side's front sensor's points are fitted to find its wall's
    /// direction, m
    /// (default 0.12: about six points of each side sensor, so a bend shows within a body
    /// length).
    pub fit_m: Real,
    /// How far a wall a side's front sensor still sees is assumed to continue ahead, m
    /// (default 0.5).
    pub extrapolate_m: Real,
    /// Lane keeping: distance ahead of the point on the lane's centre line it aims at, m
    /// (default 0.6: about 1.3 s at the robot's speed, a gentle return).
    pub lane_preview_m: Real,
    /// Largest lane-keeping steering either way, rad (default 0.25: enough to follow a 30
    /// degree bend at the robot's speed with the operator's hand still).
    pub lane_max_rad: Real,
    /// Travel without a seen wall after which the lane is forgotten, m (default 2.0).
    pub lane_hold_m: Real,
    /// Operator steering at and beyond which the operator means it (a turn, a swerve), rad
    /// (default 0.7, 40 degrees: about full stick, 0.66 rad one way and 0.75 the other by
    /// eq. 30 with `V_0` = 2.65 V on a 0-5 V stick). Below it, the more the operator
    /// steers, the less lane keeping is added and the nearer the clearance the steering
    /// must keep comes down from `comfort_m` to `margin_m`, both linearly.
    pub intent_rad: Real,
    /// Braking for overruling a driver who means to steer, rad (default 0.3). The conflict
    /// is the law's steering minus the operator's, in size, times the operator's intent
    /// (the operator's steering, in size, over `intent_rad`, at most 1): braking is full
    /// when it reaches this. The driver may see what the sensors do not, and a slower
    /// robot gives both time; a large value turns it off.
    pub conflict_rad: Real,
    /// Speed a conflict slows the robot to, m/s (default 0.2, about 40 % of the robot's
    /// speed): its braking fades out from twice this speed down to it, so a conflict slows
    /// the robot and never holds it at rest.
    pub conflict_speed_mps: Real,
}

impl Lookahead {
    /// The defaults, as `Default` gives them, for `const` configuration.
    pub const DEFAULT: Lookahead = Lookahead {
        front_m: 0.15,
        rear_m: 0.11,
        half_width_m: 0.08,
        wheelbase_m: 0.16,
        rear_axle_m: 0.07,
        comfort_m: 0.12,
        margin_m: 0.03,
        headway_s: 1.0,
        stop_margin_m: 0.02,
        memory_m: 0.5,
        spacing_m: 0.02,
        fit_m: 0.12,
        extrapolate_m: 0.5,
        lane_preview_m: 0.6,
        lane_max_rad: 0.25,
        lane_hold_m: 2.0,
        intent_rad: 0.7,
        conflict_rad: 0.3,
        conflict_speed_mps: 0.2,
    };
}

impl Default for Lookahead {
    fn default() -> Self {
        Lookahead::DEFAULT
    }
}

impl Lookahead {
    /// Checks every field: finite, lengths and times positive (the rear axle may be at the
    /// centre of gravity).
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field as `lookahead.FIELD`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.footprint().validate([
            "lookahead.front_m",
            "lookahead.rear_m",
            "lookahead.half_width_m",
            "lookahead.wheelbase_m",
            "lookahead.rear_axle_m",
        ])?;
        check_fields(
            &[
                ("lookahead.comfort_m", self.comfort_m),
                ("lookahead.margin_m", self.margin_m),
                ("lookahead.headway_s", self.headway_s),
                ("lookahead.stop_margin_m", self.stop_margin_m),
                ("lookahead.memory_m", self.memory_m),
                ("lookahead.spacing_m", self.spacing_m),
                ("lookahead.fit_m", self.fit_m),
                ("lookahead.extrapolate_m", self.extrapolate_m),
                ("lookahead.lane_preview_m", self.lane_preview_m),
                ("lookahead.lane_hold_m", self.lane_hold_m),
                ("lookahead.intent_rad", self.intent_rad),
                ("lookahead.conflict_rad", self.conflict_rad),
                ("lookahead.conflict_speed_mps", self.conflict_speed_mps),
            ],
            &[("lookahead.lane_max_rad", self.lane_max_rad)],
        )?;
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        // Lengths a robot could have: no margin or memory beyond 10 m.
        for (field, v) in [
            ("lookahead.margin_m", self.margin_m),
            ("lookahead.memory_m", self.memory_m),
            ("lookahead.fit_m", self.fit_m),
            ("lookahead.extrapolate_m", self.extrapolate_m),
            ("lookahead.headway_s", self.headway_s),
        ] {
            if v > 10.0 {
                return err(field, Problem::TooLarge);
            }
        }
        if self.margin_m > self.comfort_m {
            return err("lookahead.margin_m", Problem::TooLarge);
        }
        Ok(())
    }

    /// The lane-keeping parameters (`lane.rs`) of this law.
    pub(crate) fn lane_params(&self) -> LaneParams {
        LaneParams {
            preview_m: self.lane_preview_m,
            max_rad: self.lane_max_rad,
            hold_m: self.lane_hold_m,
            wheelbase_m: self.wheelbase_m,
        }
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
}

/// Readings up to this beyond a sensor's fold band may be folded ones, m: they do not place
/// the lane.
const FOLD_AMBIGUOUS_M: Real = 0.03;

/// Points the law keeps: enough for six sensors over the default memory and spacing.
pub const MEMORY_POINTS: usize = 128;
/// Wall points assumed ahead per side.
const AHEAD_POINTS: usize = 6;
/// A wall running more than this off the heading is not extended ahead, rad (60 degrees).
const STEEP_RAD: Real = crate::real::consts::FRAC_PI_3;
/// With no clear path, another steering is sent only if its free path is longer than the
/// operator's by this, m.
const LONGER_M: Real = 0.05;
/// Below this speed a wall is extended ahead only in proportion, m/s.
const CREEP_MPS: Real = 0.1;
/// Clearances tried, from the comfort clearance down to the hard margin.
const TIERS: usize = 4;
/// Points filled in between two forward-looking hits.
const BRIDGE_POINTS: usize = 20;
/// Two forward-looking hits at most this far apart are taken as one surface, m (a little
/// more than twice the default robot's width: an obstacle the robot could not pass between).
pub const BRIDGE_M: Real = 0.4;
/// Steering candidates tried across the servo's travel.
const CANDIDATES: usize = 15;
/// Most points of one sensor's track used for a wall's direction.
const TRACK_POINTS: usize = 16;
/// A gap between neighbouring points of one sensor's track beyond which they are taken to
/// lie on different surfaces, m.
pub const TRACK_JUMP_M: Real = 0.05;
/// Halvings of the interval between the operator's steering and the nearest safe candidate.
const REFINE: usize = 5;

/// One seen wall point, in the rear-axle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point {
    x: Real,
    y: Real,
    /// Travel since it was seen, m; `>= memory_m` marks a free slot.
    age_m: Real,
    /// The sensor that saw it.
    sensor: u8,
    /// Whether that sensor looks sideways (its points tell a wall's direction).
    side_looking: bool,
    /// +1 for a left wall, -1 for right, 0 for a forward sensor.
    side: i8,
}

const FREE: Point = Point {
    x: 0.0,
    y: 0.0,
    age_m: Real::INFINITY,
    sensor: 0,
    side_looking: false,
    side: 0,
};

/// The law's memory: the kept points, the last step's time and steering.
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
    /// Per sensor (up to 16), the wall carried through fold-back (see [`crate::fold`]).
    carried: [Carried; 16],
}

/// One sensor's use this step: where its beam hit, in the rear-axle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Hit {
    pub x: Real,
    pub y: Real,
    /// Whether the distance is near enough the sensor's minimum range that it may be
    /// folded back (within 3 cm of it): too unsure to steer toward.
    pub near_fold: bool,
    pub side_looking: bool,
    pub side: i8,
}

/// Points assumed this step only: walls extended ahead, then surfaces bridged between
/// forward-looking hits.
const ASSUMED_POINTS: usize = 2 * AHEAD_POINTS + BRIDGE_POINTS;

/// Most points [`Memory::seen_points`] gives.
pub(crate) const SEEN_POINTS: usize = MEMORY_POINTS + ASSUMED_POINTS;

/// What one step's perception saw besides the kept points.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Seen {
    ahead: [Point; ASSUMED_POINTS],
    walls: [Option<SideWall>; 2],
}

/// What the law decided, before the authority cap and the brake limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathCheck {
    /// Free path along the operator's steering, m, capped at
    /// `required_m` (a value equal to `required_m` means nothing in the way).
    pub operator_free_m: Real,
    /// Free path along the chosen steering, m, capped likewise.
    pub free_m: Real,
    /// Free path wanted: stopping distance plus headway plus the stop margin, m.
    pub required_m: Real,
    /// The sensor whose point limited the path, if any.
    pub limiting_sensor: Option<usize>,
    /// The wall each side's front sensor follows, if its direction is known: left, right.
    pub walls: [Option<SideWall>; 2],
    /// Braking asked for overruling a driver who means to steer, as a share of the brake
    /// limit, 0..=1 ([`Lookahead::conflict_rad`]); the braking sent is the larger of this
    /// and the free path's.
    pub conflict_share: Real,
}

/// The outcome of one step of the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Decision {
    /// Steering to command, rad (the operator's plus the correction, before the cap).
    pub steer_rad: Real,
    /// Braking wanted as a share of the brake limit, 0..=1.
    pub brake_share: Real,
    pub check: PathCheck,
    /// The sensor the correction and braking are put down to: the one whose point limited
    /// the path.
    pub responsible: Option<usize>,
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
    fn advance(&mut self, law: &Lookahead, now_s: Real, speed_mps: Real) {
        let dt = now_s - self.last_s;
        self.last_s = now_s;
        self.step_m = 0.0;
        // No motion on the first step, a clock going back, or a gap over 0.2 s (the points
        // would have moved by an unknown amount: forget them).
        if !(dt.is_finite() && dt >= 0.0) {
            return;
        }
        if dt > 0.2 {
            self.points = [FREE; MEMORY_POINTS];
            self.carried = [Carried::NONE; 16];
            return;
        }
        let ds = speed_mps * dt;
        if ds == 0.0 {
            return;
        }
        let kappa = crate::real::tan(self.last_steer_rad) / law.wheelbase_m;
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
            if p.age_m >= law.memory_m {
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
    fn keep(&mut self, law: &Lookahead, i: usize, hit: &Hit) {
        let point = Point {
            x: hit.x,
            y: hit.y,
            age_m: 0.0,
            sensor: i as u8,
            side_looking: hit.side_looking,
            side: hit.side,
        };
        let slot = i.min(15);
        if self.since_kept_m[slot] < law.spacing_m {
            // Replace this sensor's newest point (the one of age below the spacing).
            if let Some(p) = self
                .points
                .iter_mut()
                .find(|p| p.sensor as usize == i && p.age_m < law.spacing_m)
            {
                *p = point;
                return;
            }
        }
        self.points[self.next] = point;
        self.next = (self.next + 1) % MEMORY_POINTS;
        self.since_kept_m[slot] = 0.0;
    }

    /// One step of the law.
    ///
    /// - `hits`: this step's hit per sensor (`None`: no return); at most 16 are kept.
    /// - `rays`: each sensor's beam, for carrying walls through fold-back (empty: none).
    /// - `steer_op_rad`: the operator's steering, already within the servo's travel.
    /// - `speed_mps`: the robot's (estimated) forward speed.
    /// - `steer_max_rad`: the servo's travel; `decel_mps2`: what the brake limit gives.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step(
        &mut self,
        law: &Lookahead,
        now_s: Real,
        hits: &[Option<Hit>],
        rays: &[Ray],
        steer_op_rad: Real,
        speed_mps: Real,
        steer_max_rad: Real,
        decel_mps2: Real,
    ) -> Decision {
        let speed = if speed_mps.is_finite() {
            speed_mps
        } else {
            0.0
        };
        let seen = self.perceive(law, now_s, hits, rays, speed);
        self.decide(law, &seen, steer_op_rad, speed, steer_max_rad, decel_mps2)
    }

    /// The points the law sees this step, as `(x, y, sensor)` in the rear-axle frame: the
    /// kept ones and those assumed ahead. Fills `out` from the start and returns how many.
    pub(crate) fn seen_points(
        &self,
        law: &Lookahead,
        seen: &Seen,
        out: &mut [(Real, Real, usize)],
    ) -> usize {
        let mut n = 0;
        for (p, slot) in self
            .points
            .iter()
            .filter(|p| p.age_m < law.memory_m)
            .chain(seen.ahead.iter().filter(|p| p.age_m == 0.0))
            .zip(out.iter_mut())
        {
            *slot = (p.x, p.y, p.sensor as usize);
            n += 1;
        }
        n
    }

    /// The perception half of a step: moves and keeps the points, then assumes the walls
    /// ahead and the surfaces between forward hits. `speed` is finite; `rays`, if not
    /// empty, holds each sensor's beam, and a sensor's hit then goes through fold-back
    /// carrying ([`crate::fold`]) before it is used.
    pub(crate) fn perceive(
        &mut self,
        law: &Lookahead,
        now_s: Real,
        measured: &[Option<Hit>],
        rays: &[Ray],
        speed: Real,
    ) -> Seen {
        self.advance(law, now_s, speed);
        // The lane's direction, for walls whose own direction is in doubt (below).
        let lane = self.lane_direction();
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
                        let own = self.direction(law, i).or_else(|| {
                            let h = measured[i]?;
                            let other = measured
                                .iter()
                                .flatten()
                                .filter(|o| o.side_looking && o.side == h.side)
                                .find(|o| crate::real::fabs(o.x - h.x) > 0.02)?;
                            let (rear, front) = if other.x < h.x {
                                (other, &h)
                            } else {
                                (&h, other)
                            };
                            line_direction(rear, front)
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
                    let hit = carry.apply(ray, now_s, measured[i], wall);
                    self.carried[i] = carry;
                    hit
                }
                None => measured[i],
            };
        }
        let hits = &carried[..n];
        for (i, h) in hits.iter().enumerate() {
            if let Some(h) = h {
                self.keep(law, i, h);
            }
        }

        // Points assumed this step only: walls extended ahead (first `2 * AHEAD_POINTS`),
        // then surfaces bridged between forward-looking hits.
        let mut ahead = [FREE; ASSUMED_POINTS];
        let mut walls: [Option<SideWall>; 2] = [None; 2];
        let middle_x = law.rear_axle_m + 0.5 * (law.front_m - law.rear_m);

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
            let known = self.direction(law, i).or_else(|| {
                let rear = hits
                    .iter()
                    .flatten()
                    .filter(|h| h.side_looking && h.side == side && h.x < anchor.x - 0.02)
                    .max_by(|a, b| a.x.total_cmp(&b.x))?;
                pair_direction(rear, &anchor)
            });
            // A reading just above the fold band may be a folded one (a wall nearer than
            // the minimum range reads farther): it does not place the lane.
            let ambiguous = rays.get(i).is_some_and(|r| {
                (anchor.x - r.x) * r.ux + (anchor.y - r.y) * r.uy <= r.fold_m + FOLD_AMBIGUOUS_M
            });
            if let (Some((ux, uy)), false) = (known, anchor.near_fold || ambiguous) {
                // Left normal of the wall line; its distance from the body's middle.
                let across = -uy * (anchor.x - middle_x) + ux * anchor.y;
                walls[k] = Some(SideWall {
                    gap_m: across * Real::from(side) - law.half_width_m,
                    angle_rad: crate::real::atan2(uy, ux),
                });
            }
            // A wall of unknown direction is assumed to run along the heading. One that runs
            // across the heading (more than `STEEP_RAD` off it) is the face of something the
            // robot is passing, seen edge-on: it is not extended ahead.
            let (ux, uy) = known.unwrap_or((1.0, 0.0));
            if crate::real::fabs(crate::real::atan2(uy, ux)) > STEEP_RAD {
                continue;
            }
            // A surface the sensor came on by a jump nearer stands apart from the wall it
            // followed (a pillar, a box, the wall beyond an opening): its near edge's
            // direction says little of where it goes (a disc's tangent turns away at once),
            // so it is extended no more toward the robot than the lane runs, or than the
            // heading without a lane (DESIGN.md).
            let (ux, uy) = if self.jumped_nearer(law, i, side) {
                let (lx, ly) = lane.unwrap_or((1.0, 0.0));
                if Real::from(side) * ly > Real::from(side) * uy {
                    (lx, ly)
                } else {
                    (ux, uy)
                }
            } else {
                (ux, uy)
            };
            // Creeping (below `CREEP_MPS`) the robot finds the wall by itself: the guess
            // shrinks with the speed, so a wall extended across the path cannot hold a
            // robot at rest for good.
            let reach = law.extrapolate_m * (speed / CREEP_MPS).clamp(0.0, 1.0);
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
                    crate::real::atan2(h.y, h.x - law.rear_axle_m - law.front_m)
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
            if gap > BRIDGE_M {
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

        Seen { ahead, walls }
    }

    /// The decision half of a step, on what [`Memory::perceive`] saw.
    fn decide(
        &mut self,
        law: &Lookahead,
        seen: &Seen,
        steer_op_rad: Real,
        speed: Real,
        steer_max_rad: Real,
        decel_mps2: Real,
    ) -> Decision {
        let Seen { ahead, walls } = seen;
        let walls = *walls;
        // The points every steering is checked against, gathered once: the kept ones, then
        // those assumed ahead.
        let mut gathered = [FREE; SEEN_POINTS];
        let mut n = 0;
        for (p, slot) in self
            .points
            .iter()
            .filter(|p| p.age_m < law.memory_m)
            .chain(ahead.iter().filter(|p| p.age_m == 0.0))
            .zip(gathered.iter_mut())
        {
            *slot = *p;
            n += 1;
        }
        let points = &gathered[..n];
        let u = speed.max(0.0);
        let required = u * u / (2.0 * decel_mps2) + u * law.headway_s + law.stop_margin_m;
        // A steering is judged over at least the body's length: over less, the arc of any
        // steering stays within a few millimetres of the straight line, so slowly (at the
        // start, braking to a stop) a hard turn would pass a clearance that the straight
        // line, alongside a wall just inside it, does not: the law then swung the wheels to
        // a lock for a few cycles and left the robot pointing at a wall (DESIGN.md).
        let judged = required.max(law.front_m + law.rear_m);
        let lane = self.lane.steer(
            &law.lane_params(),
            walls[0],
            walls[1],
            self.heading_rad,
            self.step_m,
        );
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
                    self.nearest_clear(law, points, preferred, judged, margin, steer_max_rad)
                })
                .unwrap_or_else(|| self.longest(law, points, preferred, judged, steer_max_rad))
        };
        let operator = self.free_path(law, points, preferred, required, law.margin_m);
        let op_free = operator.0;
        // Kept (the common case), the steering's free path is the operator's.
        let (free_m, limit) = if steer.to_bits() == preferred.to_bits() {
            operator
        } else {
            self.free_path(law, points, steer, required, law.margin_m)
        };
        let limit = if steer != preferred {
            limit.or(self.free_path(law, points, preferred, required, top_m).1)
        } else {
            limit
        };
        self.last_steer_rad = steer;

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
        Decision {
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

    /// The steering nearest `preferred` whose path keeps `margin` for `required` metres:
    /// `preferred` itself, or the boundary between it and the nearest such candidate across
    /// the servo's travel (found by halving); `None` if no candidate does. `points`: the
    /// points seen, as for [`Memory::free_path`].
    fn nearest_clear(
        &self,
        law: &Lookahead,
        points: &[Point],
        preferred: Real,
        required: Real,
        margin: Real,
        steer_max_rad: Real,
    ) -> Option<Real> {
        // Clear or not is all it needs: the scan stops at the first point within `required`.
        let clear = |delta: Real| {
            self.free_path_above(law, points, delta, required, margin, required)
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
        points: &[Point],
        preferred: Real,
        required: Real,
        steer_max_rad: Real,
    ) -> Real {
        let own = self
            .free_path(law, points, preferred, required, law.margin_m)
            .0;
        let mut best = (preferred, own);
        for c in 0..CANDIDATES {
            let delta = -steer_max_rad + 2.0 * steer_max_rad * c as Real / (CANDIDATES - 1) as Real;
            // A candidate already shorter than the best cannot win: its scan may stop there.
            let f = self
                .free_path_above(law, points, delta, required, law.margin_m, best.1)
                .0;
            let nearer = (delta - preferred).abs() < (best.0 - preferred).abs();
            if f > best.1 || (f == best.1 && nearer) {
                best = (delta, f);
            }
        }
        // Only a clearly longer path is worth leaving the operator's for.
        if best.1 >= own + LONGER_M {
            best.0
        } else {
            preferred
        }
    }

    /// The direction (unit, forward) the wall sensor `sensor` sees runs in: the principal
    /// axis of its own kept points within `fit_m` of travel, newest first, up to the first
    /// jump of more than [`TRACK_JUMP_M`] between neighbours (the edge of an opening or of
    /// an obstacle: what lies beyond it is another surface). `None` if the track has fewer
    /// than three points or spans under 5 cm.
    fn direction(&self, law: &Lookahead, sensor: usize) -> Option<(Real, Real)> {
        let mut track = [(0.0 as Real, 0.0 as Real, 0.0 as Real); TRACK_POINTS];
        let n = self.track(sensor, |age| age <= law.fit_m, &mut track);
        let track = &track[..n];
        let mut len = track.len().min(1);
        for k in 1..track.len() {
            let (dx, dy) = (track[k].1 - track[k - 1].1, track[k].2 - track[k - 1].2);
            if dx * dx + dy * dy > TRACK_JUMP_M * TRACK_JUMP_M {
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
        // Spread along the axis: a uniform spread of 5 cm has variance 0.05^2 / 12.
        let spread = (cxx * ux * ux + 2.0 * cxy * ux * uy + cyy * uy * uy) / n;
        if !(spread.is_finite() && spread > 0.05 * 0.05 / 12.0) {
            return None;
        }
        // Across the axis the points must lie within the sensor's noise of a line (a
        // standard deviation under 1 cm): a track round a corner is two surfaces.
        let across = (cxx * uy * uy - 2.0 * cxy * ux * uy + cyy * ux * ux) / n;
        if across.is_nan() || across >= 0.01 * 0.01 {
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
    /// lane and it runs within [`STEEP_RAD`] of the heading.
    fn lane_direction(&self) -> Option<(Real, Real)> {
        self.lane
            .direction_rad(self.heading_rad)
            .filter(|a| crate::real::fabs(*a) < STEEP_RAD)
            .map(|a| (crate::real::cos(a), crate::real::sin(a)))
    }

    /// Whether wall sensor `sensor` (on `side`, +1 left) came on the surface it sees now by
    /// a jump nearer: walking its points kept within `memory_m` from the newest, the first
    /// step across the heading of more than [`TRACK_JUMP_M`] leads out, away from the
    /// robot.
    fn jumped_nearer(&self, law: &Lookahead, sensor: usize, side: i8) -> bool {
        let mut track = [(0.0 as Real, 0.0 as Real, 0.0 as Real); 2 * TRACK_POINTS];
        let n = self.track(sensor, |age| age < law.memory_m, &mut track);
        let side = Real::from(side);
        track[..n]
            .windows(2)
            .map(|w| side * (w[1].2 - w[0].2))
            .find(|d| crate::real::fabs(*d) > TRACK_JUMP_M)
            .is_some_and(|d| d > 0.0)
    }

    /// The free path along steering `delta` (m, capped at `cap`) and the sensor whose point
    /// limits it, among the points `seen` (the kept and assumed ones, as `decide` gathers
    /// them).
    fn free_path(
        &self,
        law: &Lookahead,
        seen: &[Point],
        delta: Real,
        cap: Real,
        margin: Real,
    ) -> (Real, Option<usize>) {
        self.free_path_above(law, seen, delta, cap, margin, Real::NEG_INFINITY)
    }

    /// [`Memory::free_path`], but it may stop as soon as the free path is below `floor`
    /// (the value returned is then below `floor` too, the sensor may be another): for a
    /// caller that only compares it with `floor`.
    fn free_path_above(
        &self,
        law: &Lookahead,
        seen: &[Point],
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
        for p in seen {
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

/// The direction (unit, forward) of the line from hit `rear` to hit `front` of one side,
/// if neither is near the fold and the line runs within [`STEEP_RAD`] of the heading
/// (steeper, the two hits are on two surfaces, as at the edge of an opening).
fn pair_direction(rear: &Hit, front: &Hit) -> Option<(Real, Real)> {
    if rear.near_fold || front.near_fold {
        return None;
    }
    line_direction(rear, front)
}

/// The direction (unit, forward) of the line from hit `rear` to hit `front`, if it runs
/// within [`STEEP_RAD`] of the heading.
fn line_direction(rear: &Hit, front: &Hit) -> Option<(Real, Real)> {
    let (dx, dy) = (front.x - rear.x, front.y - rear.y);
    if dx.is_nan() || dx <= 0.0 || crate::real::fabs(crate::real::atan2(dy, dx)) > STEEP_RAD {
        return None;
    }
    let d = crate::real::sqrt(dx * dx + dy * dy);
    Some((dx / d, dy / d))
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn closes_in_m(seen: &Seen, hit: &Hit) -> Real {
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
                let seen = m.perceive(&law, k as Real * dt, &hits, &[], speed);
                // The lane is the decision's to keep: this step's walls.
                m.lane.steer(
                    &law.lane_params(),
                    seen.walls[0],
                    seen.walls[1],
                    m.heading_rad,
                    m.step_m,
                );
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
        m.heading_rad -= angle;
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
                - m.points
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
            rate_mps: 1.5,
            noise_m: 0.03,
            side_looking: true,
            side,
        };
        [ray(0.10, 1), ray(0.02, 1), ray(0.10, -1), ray(0.02, -1)]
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
        // apart (within `BRIDGE_M`).
        let ray = |y: Real, angle: Real| Ray {
            x: front,
            y,
            ux: crate::real::cos(angle),
            uy: crate::real::sin(angle),
            fold_m: Real::NEG_INFINITY,
            rate_mps: 1.5,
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
    fn beside_a_close_right_wall(steer_op_rad: Real, speed_mps: Real) -> Decision {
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
        let law = Lookahead::DEFAULT;
        let mut m = Memory::new();
        // Speeds that make the ring wrap, a sensor's newest point replaced out of slot
        // order, a stop (no ageing) and a reversal; sensor 1 sees nothing for a while.
        let mut fast_or_slow = [0usize; 2];
        for k in 0..2000 {
            let t = k as Real * 0.01;
            let speed = match k % 400 {
                0..=99 => 0.45,
                100..=149 => 0.0,
                150..=199 => -0.2,
                _ => 0.3 + 0.002 * (k % 50) as Real,
            };
            let wiggle = 0.02 * crate::real::sin(0.05 * k as Real);
            let mut hits = side_hits(0.2 + wiggle, 0.25 - wiggle);
            if k % 300 > 250 {
                hits[1] = None;
            }
            m.step(&law, t, &hits, &[], 0.0, speed, 0.61, 2.25);
            for sensor in 0..4 {
                // Four slots are too few for a fit's points: the slot order picks which fit.
                for (cap, within) in [
                    (4, law.fit_m),
                    (TRACK_POINTS, law.fit_m),
                    (2 * TRACK_POINTS, law.memory_m),
                ] {
                    let mut a = [(0.0, 0.0, 0.0); 2 * TRACK_POINTS];
                    let mut b = a;
                    let na = m.track(sensor, |age| age <= within, &mut a[..cap]);
                    let nb = track_by_sorting(&m, sensor, |age| age <= within, &mut b[..cap]);
                    assert_eq!((na, &a[..na]), (nb, &b[..nb]), "step {k} sensor {sensor}");
                    fast_or_slow[usize::from(na == cap)] += 1;
                }
            }
        }
        // Both tracks that fit and full ones were compared.
        assert!(
            fast_or_slow[0] > 0 && fast_or_slow[1] > 0,
            "{fast_or_slow:?}"
        );
    }
}
