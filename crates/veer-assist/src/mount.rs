//! Where a range sensor sits on the robot and where it looks.
//!
//! Body frame (paper eq. 15-16; README, Conventions): `x` forward from the centre of
//! gravity, `y` to the left. This module only describes mounts; it does not measure anything.
use crate::real::Real;

use crate::error::{ConfigError, Problem};

/// The side of the robot a sensor is on.
///
/// In eq. 11 a sensor on the right steers the robot left (positive) and a sensor on the
/// left steers it right (negative).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Side {
    /// Left side: looks toward `+y` of the body frame.
    Left,
    /// Right side: looks toward `-y` of the body frame.
    Right,
}

impl Side {
    /// The other side.
    pub const fn mirrored(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// Sign of eq. 11 for this side: `+1` for right (steers left), `-1` for left.
    pub const fn steer_sign(self) -> Real {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }

    /// Lower-case name, `"left"` or `"right"`.
    pub const fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// The measurable window of the paper's infrared sensors: 0.10 m (10 cm) to 0.80 m (80 cm),
/// from the paper's "Experiments" section.
pub const PAPER_RANGE_M: (Real, Real) = (0.10, 0.80);

/// One range sensor's pose on the body and its valid range.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensorMount {
    /// Which side the sensor serves in eq. 11-12.
    pub side: Side,
    /// `l_i` of eq. 15-16: offset along the body `x` axis from the centre of gravity, in
    /// metres, forward positive.
    pub offset_m: Real,
    /// Offset along the body `y` axis from the centre line, in metres, left positive.
    /// A left sensor on the body's side has `+B`, a right one `-B` (eq. 15-16).
    pub lateral_m: Real,
    /// Beam direction in the body frame, radians counter-clockwise from the forward axis.
    /// Perpendicular to the side by default: `+pi/2` on the left, `-pi/2` on the right.
    pub beam_angle_rad: Real,
    /// Nearest distance the sensor resolves, metres. Nearer readings count as this.
    pub range_min_m: Real,
    /// Farthest distance the sensor resolves, metres. Beyond it there is no return.
    pub range_max_m: Real,
}

impl SensorMount {
    /// A sensor on the left side at `offset_m` ahead of the centre of gravity and
    /// `half_width_m` to the left of the centre line, looking straight left, with the
    /// paper's 0.10-0.80 m range.
    pub const fn left(offset_m: Real, half_width_m: Real) -> SensorMount {
        SensorMount {
            side: Side::Left,
            offset_m,
            lateral_m: half_width_m,
            beam_angle_rad: crate::real::consts::FRAC_PI_2,
            range_min_m: PAPER_RANGE_M.0,
            range_max_m: PAPER_RANGE_M.1,
        }
    }

    /// A sensor on the right side at `offset_m` ahead of the centre of gravity and
    /// `half_width_m` to the right of the centre line (so `lateral_m = -half_width_m`),
    /// looking straight right, with the paper's 0.10-0.80 m range.
    pub const fn right(offset_m: Real, half_width_m: Real) -> SensorMount {
        SensorMount {
            side: Side::Right,
            offset_m,
            lateral_m: -half_width_m,
            beam_angle_rad: -crate::real::consts::FRAC_PI_2,
            range_min_m: PAPER_RANGE_M.0,
            range_max_m: PAPER_RANGE_M.1,
        }
    }

    /// The same mount with another beam angle (radians, counter-clockwise from forward).
    pub const fn with_beam_angle_rad(mut self, beam_angle_rad: Real) -> SensorMount {
        self.beam_angle_rad = beam_angle_rad;
        self
    }

    /// The same mount with another valid range, metres.
    pub const fn with_range_m(mut self, range_min_m: Real, range_max_m: Real) -> SensorMount {
        self.range_min_m = range_min_m;
        self.range_max_m = range_max_m;
        self
    }

    /// The mount reflected through the body's centre line: the other side, `lateral_m` and
    /// `beam_angle_rad` negated.
    pub fn mirrored(&self) -> SensorMount {
        SensorMount {
            side: self.side.mirrored(),
            lateral_m: -self.lateral_m,
            beam_angle_rad: -self.beam_angle_rad,
            ..*self
        }
    }

    /// Checks that every field is finite, the range is ordered, and the sensor is where its
    /// `side` says: a left sensor must not look right (`sin(beam_angle_rad) >= 0`; straight
    /// ahead is allowed, for forward-looking sensors) and must sit on the
    /// left half (`lateral_m >= 0`), a right one the mirror image. The steering sign of
    /// eq. 11 comes from `side`, so a miswired sensor would steer the robot into the wall.
    ///
    /// # Errors
    /// [`ConfigError::Sensor`] naming sensor `index` and the field at fault.
    pub fn validate(&self, index: usize) -> Result<(), ConfigError> {
        let err = |field, problem| {
            Err(ConfigError::Sensor {
                index,
                field,
                problem,
            })
        };
        for (field, v) in [
            ("offset_m", self.offset_m),
            ("lateral_m", self.lateral_m),
            ("beam_angle_rad", self.beam_angle_rad),
            ("range_min_m", self.range_min_m),
            ("range_max_m", self.range_max_m),
        ] {
            if !v.is_finite() {
                return err(field, Problem::NonFinite);
            }
        }
        if self.range_min_m <= 0.0 {
            return err("range_min_m", Problem::NotPositive);
        }
        if self.range_min_m >= self.range_max_m {
            return err("range_min_m", Problem::NotBelowRangeMax);
        }
        // +1 for a side whose beam and position are on the body's +y (left) half.
        let toward = match self.side {
            Side::Left => 1.0,
            Side::Right => -1.0,
        };
        // A beam straight ahead (or back) may serve either side.
        if crate::real::sin(self.beam_angle_rad) * toward < -1e-12 {
            return err("beam_angle_rad", Problem::BeamAgainstSide);
        }
        if self.lateral_m * toward < 0.0 {
            return err("lateral_m", Problem::LateralAgainstSide);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sensor_must_be_on_the_side_it_serves() {
        assert_eq!(SensorMount::left(0.1, 0.08).validate(0), Ok(()));
        assert_eq!(SensorMount::right(0.1, 0.08).validate(0), Ok(()));
        // A forward-left beam is still a left sensor.
        assert_eq!(
            SensorMount::left(0.1, 0.08)
                .with_beam_angle_rad(0.5)
                .validate(0),
            Ok(())
        );
        let problem = |m: SensorMount| match m.validate(3) {
            Err(ConfigError::Sensor {
                index: 3,
                field,
                problem,
            }) => Some((field, problem)),
            _ => None,
        };
        // A left sensor whose beam points right, or straight ahead.
        let bad = SensorMount::left(0.1, 0.08).with_beam_angle_rad(-1.2);
        assert_eq!(
            problem(bad),
            Some(("beam_angle_rad", Problem::BeamAgainstSide))
        );
        // A beam straight ahead serves either side (a forward-looking sensor).
        let ahead = SensorMount::right(0.1, 0.08).with_beam_angle_rad(0.0);
        assert_eq!(problem(ahead), None);
        // A left sensor on the right edge.
        let mut bad = SensorMount::left(0.1, 0.08);
        bad.lateral_m = -0.08;
        assert_eq!(
            problem(bad),
            Some(("lateral_m", Problem::LateralAgainstSide))
        );
        assert_eq!(problem(SensorMount::left(0.1, 0.08).mirrored()), None);
    }
}
