//! The laws that turn the guarded readings into a correction and a braking force, each a
//! [`Decide`]:
//!
//! - [`shaping`] and [`paper`]: the paper's law, eq. 11-14 and 28-29;
//! - [`lookahead`]: veer's own law, on the scene [`perception`](crate::perception) gives;
//! - [`baseline`] (feature `baselines`): the assists people use today, for comparison.
//!
//! [`Law`] says which one an assist runs.
use crate::body::Footprint;
use crate::error::ConfigError;
#[cfg(feature = "baselines")]
use crate::law::baseline::{Barrier, TtcBrake, Window, Zones};
use crate::law::decide::Decide;
use crate::law::lookahead::Lookahead;
use crate::law::paper::Paper;

#[cfg(feature = "baselines")]
pub mod baseline;
pub(crate) mod decide;
pub(crate) mod lookahead;
pub(crate) mod paper;
pub(crate) mod path;
pub(crate) mod shaping;

/// Which law turns the readings into a correction and a braking force.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Law {
    /// The paper's law (eq. 11-12): each sensor's steering and braking shaped by its
    /// distance ([`SensorConfig::steer`](crate::SensorConfig::steer) and
    /// [`SensorConfig::brake`](crate::SensorConfig::brake)), summed. The default.
    #[default]
    Shaped,
    /// veer's own law: the least change of the operator's steering that keeps the predicted
    /// path clear of the seen walls, and braking on the free path left
    /// ([`Lookahead`]); the sensors' shaping laws are not used.
    Lookahead(Lookahead),
    /// Baseline: stop and slowdown zones and the approach mode ([`Zones`]).
    #[cfg(feature = "baselines")]
    Zones(Zones),
    /// Baseline: per-beam time to collision, full braking below a threshold ([`TtcBrake`]).
    #[cfg(feature = "baselines")]
    TtcBrake(TtcBrake),
    /// Baseline: a control-barrier-function safety filter ([`Barrier`]).
    #[cfg(feature = "baselines")]
    Barrier(Barrier),
    /// Baseline: a shared-control dynamic window ([`Window`]).
    #[cfg(feature = "baselines")]
    Window(Window),
}

impl Law {
    /// The law on the body `fp` (laws without a body are returned as they are).
    pub fn with_footprint(self, fp: Footprint) -> Law {
        match self {
            Law::Lookahead(l) => Law::Lookahead(l.with_footprint(fp)),
            #[cfg(feature = "baselines")]
            Law::Zones(z) => Law::Zones(Zones { body: fp, ..z }),
            #[cfg(feature = "baselines")]
            Law::Barrier(b) => Law::Barrier(Barrier { body: fp, ..b }),
            #[cfg(feature = "baselines")]
            Law::Window(w) => Law::Window(Window { body: fp, ..w }),
            other => other,
        }
    }

    /// Whether the law uses the sensors' shaping laws (only [`Law::Shaped`] does).
    pub const fn is_shaped(&self) -> bool {
        matches!(self, Law::Shaped)
    }

    /// Checks the law's own parameters.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self {
            Law::Shaped => Ok(()),
            Law::Lookahead(l) => l.validate(),
            #[cfg(feature = "baselines")]
            Law::Zones(z) => z.validate(),
            #[cfg(feature = "baselines")]
            Law::TtcBrake(t) => t.validate(),
            #[cfg(feature = "baselines")]
            Law::Barrier(b) => b.validate(),
            #[cfg(feature = "baselines")]
            Law::Window(w) => w.validate(),
        }
    }
}

impl Law {
    /// The law to run, as a [`Decide`]; `paper` is the paper's law on the assist's sensors.
    pub(crate) fn decider<'a>(&'a self, paper: &'a Paper<'a>) -> &'a dyn Decide {
        match self {
            Law::Shaped => paper,
            Law::Lookahead(l) => l,
            #[cfg(feature = "baselines")]
            Law::Zones(z) => z,
            #[cfg(feature = "baselines")]
            Law::TtcBrake(t) => t,
            #[cfg(feature = "baselines")]
            Law::Barrier(b) => b,
            #[cfg(feature = "baselines")]
            Law::Window(w) => w,
        }
    }
}
