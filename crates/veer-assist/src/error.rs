//! Why a set of assist parameters was refused.

use core::fmt;

/// What is wrong with one value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Problem {
    /// NaN or infinite.
    NonFinite,
    /// Below zero where only zero or more makes sense.
    Negative,
    /// Zero or below where only a positive value makes sense (a limit, a range, a timeout).
    NotPositive,
    /// The root degree `n` of eq. 28-29 is zero.
    ZeroRootDegree,
    /// The minimum range is not below the maximum range.
    NotBelowRangeMax,
    /// Larger than the documented maximum for this field.
    TooLarge,
    /// Smaller than the documented minimum for this field (a minimum above zero).
    TooSmall,
    /// A sensor's `side` disagrees with where its beam points.
    BeamAgainstSide,
    /// A sensor's `side` disagrees with where it sits (`lateral_m` on the other side).
    LateralAgainstSide,
    /// The lowest value is not below the highest (a joystick's voltage range).
    EmptyRange,
    /// Not a share in (0, 1].
    NotAShare,
    /// A slowdown zone smaller than the stop zone it must contain.
    BelowStopMargin,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Problem::NonFinite => "must be finite",
            Problem::Negative => "must not be negative",
            Problem::NotPositive => "must be greater than zero",
            Problem::ZeroRootDegree => "root degree n must be a positive integer",
            Problem::NotBelowRangeMax => "must be below range_max_m",
            Problem::TooLarge => "is larger than the documented maximum",
            Problem::TooSmall => "is smaller than the documented minimum",
            Problem::BeamAgainstSide => {
                "points to the other side than `side` says (a left sensor must look left, a right one right)"
            }
            Problem::LateralAgainstSide => {
                "puts the sensor on the other side than `side` says (left needs lateral_m >= 0, right <= 0)"
            }
            Problem::EmptyRange => "the lowest value must be below the highest",
            Problem::NotAShare => "must be a share in (0, 1]",
            Problem::BelowStopMargin => {
                "must be at least stop_margin_m (the slowdown zone contains the stop zone)"
            }
        })
    }
}

/// A refused assist configuration, naming the field at fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A value of sensor number `index` (0-based, in the order given).
    Sensor {
        /// 0-based position of the sensor in the configuration.
        index: usize,
        /// Name of the field, for example `"range_min_m"` or `"steer.gain"`.
        field: &'static str,
        /// What is wrong with it.
        problem: Problem,
    },
    /// A value of the limits or settings shared by all sensors.
    Setting {
        /// Name of the field, for example `"steer_max_rad"`.
        field: &'static str,
        /// What is wrong with it.
        problem: Problem,
    },
    /// More sensors than the assist's fixed capacity `N`.
    TooManySensors {
        /// Sensors given.
        given: usize,
        /// Capacity of the assist.
        capacity: usize,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Sensor {
                index,
                field,
                problem,
            } => {
                write!(f, "sensor {index}: `{field}` {problem}")
            }
            ConfigError::Setting { field, problem } => write!(f, "`{field}` {problem}"),
            ConfigError::TooManySensors { given, capacity } => {
                write!(
                    f,
                    "{given} sensors given, but this assist holds at most {capacity}"
                )
            }
        }
    }
}

impl core::error::Error for ConfigError {}
