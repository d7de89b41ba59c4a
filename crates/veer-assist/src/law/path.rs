//! veer's law's view of the path, as the output reports it ([`PathCheck`]).
use crate::real::Real;

use crate::perception::lane::SideWall;

/// What veer's law (`lookahead`) decided, before the authority cap and the brake limit.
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
    /// limit, 0..=1 ([`Lookahead::conflict_rad`](crate::Lookahead::conflict_rad)); the braking sent is the larger of this
    /// and the free path's.
    pub conflict_share: Real,
}
