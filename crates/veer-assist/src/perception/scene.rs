//! What perception gives the laws each step: the [`Scene`], one type for every law that
//! reads points (veer's own and the baselines).
use crate::real::Real;

use crate::perception::beam::Beam;
use crate::perception::lane::SideWall;

/// Points the law keeps: enough for six sensors over the default memory and spacing.
pub const MEMORY_POINTS: usize = 128;
/// Wall points assumed ahead per side.
pub(crate) const AHEAD_POINTS: usize = 6;
/// Points filled in between two forward-looking hits.
pub(crate) const BRIDGE_POINTS: usize = 20;

/// One seen wall point, in the rear-axle frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Point {
    pub x: Real,
    pub y: Real,
    /// Travel since it was seen, m; `>= memory_m` marks a free slot.
    pub age_m: Real,
    /// The sensor that saw it.
    pub sensor: u8,
    /// Whether that sensor looks sideways (its points tell a wall's direction).
    pub side_looking: bool,
    /// +1 for a left wall, -1 for right, 0 for a forward sensor.
    pub side: i8,
}

/// A free slot.
pub(crate) const FREE: Point = Point {
    x: 0.0,
    y: 0.0,
    age_m: Real::INFINITY,
    sensor: 0,
    side_looking: false,
    side: 0,
};

/// Points assumed this step only: walls extended ahead, then surfaces bridged between
/// forward-looking hits.
pub(crate) const ASSUMED_POINTS: usize = 2 * AHEAD_POINTS + BRIDGE_POINTS;

/// Most points [`Scene::seen_points`] gives.
#[cfg_attr(not(feature = "baselines"), allow(dead_code))]
pub(crate) const SEEN_POINTS: usize = MEMORY_POINTS + ASSUMED_POINTS;

/// One step's view of the surroundings, in the rear-axle frame: the wall points kept from
/// earlier steps and those assumed this step (walls extended ahead, surfaces bridged),
/// each side's wall, the lane's steering, and each sensor's beam.
///
/// A law that needs no points (the paper's, `ttc-brake`) gets a scene without them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scene<'a> {
    /// The kept points, free slots included: a point counts while its age is below
    /// `memory_m`.
    pub points: &'a [Point],
    /// Travel over which kept points count, m.
    #[cfg_attr(not(feature = "baselines"), allow(dead_code))]
    pub memory_m: Real,
    /// Points assumed this step only (walls extended ahead, then surfaces bridged); one
    /// counts if its age is zero.
    pub ahead: [Point; ASSUMED_POINTS],
    /// The wall each side's front sensor follows, if its direction is known: left, right.
    pub walls: [Option<SideWall>; 2],
    /// The lane-keeping steering, rad, left positive (0 unless the perception keeps the
    /// lane, [`Perception::lane_keeping`](crate::perception::Perception::lane_keeping)).
    pub lane_steer_rad: Real,
    /// Each sensor's guarded distance and its rate (`None`: no return, or a frozen reading).
    #[cfg_attr(not(feature = "baselines"), allow(dead_code))]
    pub beams: &'a [Option<Beam>],
    /// Per side (left, right), this step's foremost hit of its side-looking sensors and the
    /// direction its wall is taken to run in.
    pub fronts: [Option<Front>; 2],
    /// Whether a sensor looks ahead (not sideways): then the way ahead is its to see.
    pub looks_ahead: bool,
}

/// A side's foremost wall hit this step, in the rear-axle frame, and the direction (unit,
/// forward) its wall runs in: its own track's, the lane's, or the heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Front {
    pub x: Real,
    pub y: Real,
    pub ux: Real,
    pub uy: Real,
    /// The sensor that saw it.
    pub sensor: u8,
}

impl<'a> Scene<'a> {
    /// A scene without points: for laws that read only the beams, or nothing.
    pub(crate) const fn without_points(beams: &'a [Option<Beam>]) -> Scene<'a> {
        Scene {
            points: &[],
            memory_m: 0.0,
            ahead: [FREE; ASSUMED_POINTS],
            walls: [None; 2],
            lane_steer_rad: 0.0,
            beams,
            fronts: [None; 2],
            looks_ahead: false,
        }
    }

    /// The points seen this step, as `(x, y, sensor)` in the rear-axle frame: the kept ones
    /// and those assumed ahead. Fills `out` from the start and returns how many.
    #[cfg_attr(not(feature = "baselines"), allow(dead_code))]
    pub(crate) fn seen_points(&self, out: &mut [(Real, Real, usize)]) -> usize {
        let mut n = 0;
        for (p, slot) in self
            .points
            .iter()
            .filter(|p| p.age_m < self.memory_m)
            .chain(self.ahead.iter().filter(|p| p.age_m == 0.0))
            .zip(out.iter_mut())
        {
            *slot = (p.x, p.y, p.sensor as usize);
            n += 1;
        }
        n
    }
}
