//! What the sensors saw, for the laws that read points (veer's own and the baselines): each
//! guarded distance as a [beam and a hit](beam), kept and moved with the robot by dead
//! reckoning in perception's [memory], [carried through fold-back](fold), extended
//! ahead along a side's wall, [bridged](bridge) between forward hits, with the [lane]
//! the walls make; the outcome each step is one [`Scene`](scene::Scene).
use crate::lookahead_params::Lookahead;
use crate::perception::lane::LaneParams;

pub(crate) mod beam;
pub(crate) mod bridge;
pub(crate) mod fold;
pub(crate) mod lane;
pub(crate) mod memory;
pub(crate) mod scene;

/// What perception needs to know of the robot and how long it remembers: the parameters of
/// the law it serves, [`Lookahead`], whose fields it reads (`front_m`, `rear_m`,
/// `half_width_m`, `wheelbase_m`, `rear_axle_m`, `memory_m`, `spacing_m`, `fit_m`,
/// `extrapolate_m`, the `lane_*` ones, and those of the fit, the fold-back carry and the
/// bridging, from `extrapolate_speed_mps` on; declared there once);
/// the baselines use its defaults on their own body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Perception {
    /// The law's parameters, read through `Deref`.
    pub law: Lookahead,
    /// Whether the lane-keeping steering is worked out each step (veer's law keeps the
    /// lane; the baselines do not, and their lane stays unknown).
    pub lane_keeping: bool,
}

impl core::ops::Deref for Perception {
    type Target = Lookahead;
    fn deref(&self) -> &Lookahead {
        &self.law
    }
}

impl Perception {
    /// The lane-keeping parameters (`lane.rs`).
    pub(crate) fn lane_params(&self) -> LaneParams {
        LaneParams {
            preview_m: self.lane_preview_m,
            max_rad: self.lane_max_rad,
            hold_m: self.lane_hold_m,
            wheelbase_m: self.wheelbase_m,
            parallel_rad: self.lane_parallel_rad,
            bend_rad: self.lane_bend_rad,
            steep_rad: self.steep_rad,
            settle_m: self.lane_settle_m,
        }
    }
}
