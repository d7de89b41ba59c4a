//! The differential robots a scenario can name in `robot.differential.base`: each one's
//! drive parameters ([`DiffDriveParams`]) and footprint, with where every figure comes from
//! (docs/scenarios.md prints the same table).
//!
//! The footprint's origin is the midpoint of the driven axle, the point the robot turns
//! about (REP 103 axes: `x` forward, `y` left).

use crate::robot::Footprint;
use crate::vehicle::DiffDriveParams;
use serde::Deserialize;

/// A shipped differential robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiffBase {
    /// A mid-wheel-drive powered wheelchair with its driver
    /// ([`DiffDriveParams::POWER_CHAIR`], [`POWER_CHAIR_FOOTPRINT`]).
    #[default]
    PowerChair,
    /// The ROBOTIS TurtleBot3 Burger ([`DiffDriveParams::TURTLEBOT3_BURGER`],
    /// [`TURTLEBOT3_BURGER_FOOTPRINT`]).
    Turtlebot3Burger,
}

/// The names [`DiffBase`] reads, in its order.
pub const NAMES: [&str; 2] = ["power-chair", "turtlebot3-burger"];

/// The power chair's outline: 1.10 m long with its footrests and 0.65 m wide (typical of
/// mid-wheel-drive chairs sold for indoor and outdoor use: estimated); the drive axle 0.10 m
/// behind the rectangle's centre (estimated: a mid-wheel drive sits under the seat, and
/// the footrests reach further ahead than the rear casters behind).
pub const POWER_CHAIR_FOOTPRINT: Footprint = Footprint {
    length_m: 1.10,
    width_m: 0.65,
    centre_offset_m: 0.10,
};

/// The TurtleBot3 Burger's outline: 138 mm long and 178 mm wide across the wheels
/// (ROBOTIS e-Manual, specifications); the rectangle's centre 32 mm behind the wheel axle,
/// where the robot's description puts its body (the collision box of its URDF).
pub const TURTLEBOT3_BURGER_FOOTPRINT: Footprint = Footprint {
    length_m: 0.138,
    width_m: 0.178,
    centre_offset_m: -0.032,
};

impl DiffBase {
    /// Its drive parameters.
    pub fn params(self) -> DiffDriveParams {
        match self {
            DiffBase::PowerChair => DiffDriveParams::POWER_CHAIR,
            DiffBase::Turtlebot3Burger => DiffDriveParams::TURTLEBOT3_BURGER,
        }
    }

    /// Its outline.
    pub fn footprint(self) -> Footprint {
        match self {
            DiffBase::PowerChair => POWER_CHAIR_FOOTPRINT,
            DiffBase::Turtlebot3Burger => TURTLEBOT3_BURGER_FOOTPRINT,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_robots_are_valid_and_their_bodies_hold_their_wheels() {
        for base in [DiffBase::PowerChair, DiffBase::Turtlebot3Burger] {
            let (p, f) = (base.params(), base.footprint());
            assert_eq!(p.validate(), Ok(()));
            // The driven axle lies inside the outline, and so do both wheels' contacts.
            assert!(f.centre_offset_m.abs() < 0.5 * f.length_m);
            assert!(p.track_width_m < f.width_m);
        }
        let chair = DiffDriveParams::POWER_CHAIR;
        assert!((1.5..=2.0).contains(&chair.top_speed_mps()));
        assert_eq!(DiffBase::default(), DiffBase::PowerChair);
    }
}
