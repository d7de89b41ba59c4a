//! What the sensors saw, for the laws that read points (veer's own and the baselines): each
//! guarded distance as a [beam and a hit](beam), kept and moved with the robot by dead
//! reckoning in perception's [memory], [carried through fold-back](fold), extended
//! ahead along a side's wall, [bridged](bridge) between forward hits, with the [lane]
//! the walls make; the outcome each step is one [`Scene`](scene::Scene).
use crate::perception::lane::LaneParams;
use crate::real::Real;

pub(crate) mod beam;
pub(crate) mod bridge;
pub(crate) mod fold;
pub(crate) mod lane;
pub(crate) mod memory;
pub(crate) mod scene;

/// What perception needs to know of the robot and how long it remembers, from the law it
/// serves ([`Lookahead`](crate::Lookahead)'s fields of the same names; the baselines use
/// the defaults on their own body). Lengths in metres, body extents from the centre of
/// gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Perception {
    pub front_m: Real,
    pub rear_m: Real,
    pub half_width_m: Real,
    pub wheelbase_m: Real,
    pub rear_axle_m: Real,
    pub memory_m: Real,
    pub spacing_m: Real,
    pub fit_m: Real,
    pub extrapolate_m: Real,
    pub lane_preview_m: Real,
    pub lane_max_rad: Real,
    pub lane_hold_m: Real,
    /// Whether the lane-keeping steering is worked out each step (veer's law keeps the
    /// lane; the baselines do not, and their lane stays unknown).
    pub lane_keeping: bool,
}

impl Perception {
    /// The lane-keeping parameters (`lane.rs`).
    pub(crate) fn lane_params(&self) -> LaneParams {
        LaneParams {
            preview_m: self.lane_preview_m,
            max_rad: self.lane_max_rad,
            hold_m: self.lane_hold_m,
            wheelbase_m: self.wheelbase_m,
        }
    }
}
