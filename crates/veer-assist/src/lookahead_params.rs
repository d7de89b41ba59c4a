//! The parameters of veer's own law, [`Lookahead`], declared once ([`params!`](crate::params)):
//! the law reads them all, and perception (the kept points, the walls extended ahead, the
//! lane) reads the body, memory and lane-keeping ones, so they sit below both. The law's
//! behaviour is in `law/lookahead.rs`.
use crate::real::Real;

crate::params! {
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
/// Braking follows one rule: never faster than the robot can stop, with the margins kept,
/// within the way it knows to be free. Side sensors see nothing ahead of the body; walls
/// going on on both sides are what tells the law the way goes on. Where one side's wall has
/// ended and no sensor looks ahead, nothing shows the way is free (a corner's far wall may
/// meet the seen wall anywhere beyond), so the free path the braking works to ends a short
/// way beyond the body's front: the robot slows to a creep (0.15 m/s) that it can stop from
/// there, and creeps on, as through a doorway it must. The steering is chosen on the seen
/// points alone.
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
pub struct Lookahead in "lookahead." {
    /// Body extent ahead of the centre of gravity, m (default 0.15, veer's robot).
    pub front_m: Real = 0.15 => [above 0.0, 3.0],
    /// Body extent behind the centre of gravity, m (default 0.11).
    pub rear_m: Real = 0.11 => [above 0.0, 3.0],
    /// Half the body's width, m (default 0.08).
    pub half_width_m: Real = 0.08 => [from 0.01, 1.5],
    /// Wheelbase `a + b`, m (default 0.16, Table 1).
    pub wheelbase_m: Real = 0.16 => [from 0.01, 4.0],
    /// Distance `b` of the rear axle behind the centre of gravity, m (default 0.07).
    pub rear_axle_m: Real = 0.07 => [from 0.0, 4.0],
    /// Clearance the steering keeps between the body and any seen wall point when it can,
    /// m (default 0.12: the side sensors sit on the body's edge, and a Sharp GP2Y0A21 reads
    /// nothing true below 0.10 m, where it folds back; 2 cm more for noise and the servo's
    /// lag).
    pub comfort_m: Real = 0.12 => [above 0.0, 2.0],
    /// Clearance kept when the comfort clearance cannot be (a narrow corridor), and the one
    /// braking works to, m (default 0.03: about eight times the IR noise at 0.3 m).
    pub margin_m: Real = 0.03 => [above 0.0, 1.0],
    /// Time headway: the free path wanted beyond the stopping distance, as time at the
    /// current speed, s (default 1.0: a steering change has room to act before braking is
    /// needed). A steering is judged over that free path or the body's length
    /// (`front_m + rear_m`), whichever is longer; braking works to the free path.
    pub headway_s: Real = 1.0 => [above 0.0, 10.0],
    /// Free path always wanted, even at rest, m (default 0.02).
    pub stop_margin_m: Real = 0.02 => [above 0.0, 1.0],
    /// Travel over which seen wall points are kept, m (default 0.5: twice the body length,
    /// so the rear of the body knows the corner of an opening it turns past).
    pub memory_m: Real = 0.5 => [above 0.0, 10.0],
    /// Travel between two kept points of one sensor, m (default 0.02).
    pub spacing_m: Real = 0.02 => [from 0.001, 1.0],
    /// Travel over which a side's front sensor's points are fitted to find its wall's
    /// direction, m
    /// (default 0.12: about six points of each side sensor, so a bend shows within a body
    /// length).
    pub fit_m: Real = 0.12 => [from 0.001, 5.0],
    /// How far a wall a side's front sensor still sees is assumed to continue ahead, m
    /// (default 0.5).
    pub extrapolate_m: Real = 0.5 => [above 0.0, 10.0],
    /// Lane keeping: distance ahead of the point on the lane's centre line it aims at, m
    /// (default 0.6: about 1.3 s at the robot's speed, a gentle return).
    pub lane_preview_m: Real = 0.6 => [from 0.01, 10.0],
    /// Largest lane-keeping steering either way, rad (default 0.25: enough to follow a 30
    /// degree bend at the robot's speed with the operator's hand still).
    pub lane_max_rad: Real = 0.25 => [from 0.0, 1.2],
    /// Travel without a seen wall after which the lane is forgotten, m (default 2.0).
    pub lane_hold_m: Real = 2.0 => [above 0.0, 100.0],
    /// Operator steering at and beyond which the operator means it (a turn, a swerve), rad
    /// (default 0.7, 40 degrees: about full stick, 0.66 rad one way and 0.75 the other by
    /// eq. 30 with `V_0` = 2.65 V on a 0-5 V stick). Below it, the more the operator
    /// steers, the less lane keeping is added and the nearer the clearance the steering
    /// must keep comes down from `comfort_m` to `margin_m`, both linearly.
    pub intent_rad: Real = 0.7 => [from 0.001, 1.2],
    /// Braking for overruling a driver who means to steer, rad (default 0.3). The conflict
    /// is the law's steering minus the operator's, in size, times the operator's intent
    /// (the operator's steering, in size, over `intent_rad`, at most 1): braking is full
    /// when it reaches this. The driver may see what the sensors do not, and a slower
    /// robot gives both time; a large value turns it off.
    pub conflict_rad: Real = 0.3 => [from 0.001, 1.0e6],
    /// Speed a conflict slows the robot to, m/s (default 0.2, about 40 % of the robot's
    /// speed): its braking fades out from twice this speed down to it, so a conflict slows
    /// the robot and never holds it at rest.
    pub conflict_speed_mps: Real = 0.2 => [from 0.001, 10.0],
    /// With no clear path, another steering is sent only if its free path is longer than
    /// the operator's by this, m (default 0.05), so the steering does not swing for a gain
    /// that is within the sensors' noise.
    pub longer_m: Real = 0.05 => [from 0.0, 1.0],
    /// Speed at and above which a seen wall is extended ahead its whole `extrapolate_m`,
    /// m/s; below it the extension shrinks in proportion, so creeping the robot finds the
    /// wall by itself and a wall extended across the path cannot hold it at rest for good
    /// (default 0.1).
    pub extrapolate_speed_mps: Real = 0.1 => [above 0.0, 10.0],
    /// Longest time between two steps over which the kept points are moved by odometry, s;
    /// after a longer gap they would have moved by an unknown amount and are forgotten
    /// (default 0.2: twenty control periods at 100 Hz, five GP2Y0A21 samples).
    pub memory_gap_s: Real = 0.2 => [above 0.0, 10.0],
    /// A gap between neighbouring points of one sensor's track beyond which they are taken
    /// to lie on different surfaces (the edge of an opening or of an obstacle), m (default
    /// 0.05: the point spacing, 0.02 m, plus the range guard's noise allowance, 0.03 m).
    pub track_jump_m: Real = 0.05 => [above 0.0, 1.0],
    /// A track gives its wall's direction only if its points spread along it at least as
    /// much as points spread evenly over this length, m (default 0.05: shorter, the noise
    /// across it turns the fitted direction by more than a bend).
    pub fit_span_m: Real = 0.05 => [above 0.0, 1.0],
    /// ... and only if they lie within this standard deviation of a line across it, m
    /// (default 0.01: about the IR noise at 0.3 m; a track round a corner is two surfaces).
    pub fit_across_m: Real = 0.01 => [above 0.0, 0.5],
    /// A wall turning off the lane's direction (or the heading) by more than this is an
    /// opening's edge or the face of something beside or across, not a wall alongside, rad
    /// (default pi/3, 60 degrees): it is no bend to follow, memory does not extend it ahead,
    /// and two hits on a line this steep are on two surfaces.
    pub steep_rad: Real = crate::real::consts::FRAC_PI_3 => [above 0.0, core::f64::consts::FRAC_PI_2],
    /// Lane keeping: two sides' walls are a corridor if their directions differ by less
    /// than this, rad (default 0.15).
    pub lane_parallel_rad: Real = 0.15 => [above 0.0, 1.0],
    /// Lane keeping: a wall turning off the lane's direction by this or more is a bend (or
    /// an opening), not the sensors' noise, rad (default 0.25, about 14 degrees: three times
    /// the spread of a wall's fitted direction at the default robot's speed).
    pub lane_bend_rad: Real = 0.25 => [above 0.0, 1.5],
    /// Lane keeping: travel over which the lane's direction follows the walls', m (default
    /// 0.1: about the span of one fit of a wall's direction, `fit_m`).
    pub lane_settle_m: Real = 0.1 => [above 0.0, 10.0],
    /// Two forward-looking hits at most this far apart are taken as one surface and
    /// bridged, m (default 0.4: a little more than twice the default robot's width, an
    /// obstacle the robot could not pass between).
    pub bridge_m: Real = 0.4 => [from 0.0, 5.0],
    /// A wall carried through fold-back says nothing of a beam that meets it at an angle
    /// whose sine is below this (the beam runs along it; default 0.17, about 10 degrees).
    pub grazing_sin: Real = 0.17 => [from 0.0, 1.0],
    /// Longest time a wall carried through fold-back overrides farther readings, s
    /// (default 0.6: twice the range guard's hold for a fold-back jump for this law). Slow
    /// or at rest the robot cannot close much on a wall in that time, and a wall that was
    /// not straight (a pillar) stops holding it.
    pub fold_carry_s: Real = 0.6 => [from 0.0, 10.0],
    /// Travel over which a wall carried through fold-back overrides farther readings, m
    /// (default 0.3: about two body lengths; at the robot's 0.5 m/s, 0.6 s).
    pub fold_carry_m: Real = 0.3 => [from 0.0, 10.0],
}
}
