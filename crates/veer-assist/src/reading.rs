//! What a range sensor reports.
//!
//! A reading is one of three things: a distance, *no return* (nothing within the sensor's
//! range: free space) or a *fault* (the value cannot be trusted). This module classifies raw
//! values; how a fault changes the command is the assist's [`FaultPolicy`](crate::FaultPolicy).
use crate::real::Real;

/// Why a reading cannot be trusted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FaultKind {
    /// The value is older than the driver accepts (set by the sensor driver).
    Stale,
    /// NaN or minus infinity (plus infinity is no return).
    NonFinite,
    /// Below zero.
    Negative,
    /// The sensor or its bus reported an error (set by the sensor driver).
    Hardware,
    /// The assist was given fewer readings than it has sensors.
    Missing,
}

/// One sensor's reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reading {
    /// A measured distance from the sensor along its beam, in metres. Build it with
    /// [`Reading::from_distance_m`] to classify bad values.
    Distance(Real),
    /// Nothing within the sensor's maximum range: free space, no correction.
    NoReturn,
    /// The reading cannot be trusted.
    Fault(FaultKind),
}

impl Reading {
    /// Classifies a raw distance in metres: `+inf` is no return (how many drivers report
    /// "no echo"), NaN, `-inf` and negative values are faults, anything else a
    /// [`Reading::Distance`]. Range limits are applied by the assist, which knows each
    /// sensor's window.
    pub fn from_distance_m(distance_m: Real) -> Reading {
        if distance_m == Real::INFINITY {
            Reading::NoReturn
        } else if !distance_m.is_finite() {
            Reading::Fault(FaultKind::NonFinite)
        } else if distance_m < 0.0 {
            Reading::Fault(FaultKind::Negative)
        } else {
            Reading::Distance(distance_m)
        }
    }

    /// The distance in metres, if this is a distance.
    pub fn distance_m(&self) -> Option<Real> {
        match *self {
            Reading::Distance(d) => Some(d),
            _ => None,
        }
    }
}
