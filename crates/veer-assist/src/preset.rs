//! The paper's parameter sets as `const`s: Table 1 on veer's default sensor layout, and the
//! laws of Fig. 5. The application presets (`veer-calibrated`, `lookahead`, the baselines,
//! `recommended`) and their names live in the `veer-presets` crate: tuned in veer's
//! simulator, they are not the paper's.
//!
//! The paper does not give the sensor positions `l_i` or the half-width `B`, so the layout
//! is veer's assumption for a robot of Table 1's size (wheelbase `a + b` = 0.16 m): two
//! sensors per side on the body's edge at `B` = 0.08 m, one near the front at `l_1` =
//! 0.10 m and one just ahead of the centre of gravity at `l_2` = 0.02 m (Fig. 2 puts all
//! sensors ahead of the centre of gravity).
use crate::real::Real;

use crate::assist::Assist;
use crate::error::ConfigError;
use crate::law::Law;
use crate::law::paper::SensorConfig;
use crate::law::shaping::Shaping;
use crate::mount::SensorMount;
use crate::settings::{RangeGuard, Settings};

/// Half-width `B` of veer's default robot body, metres (assumed; see the module docs).
pub const HALF_WIDTH_M: Real = 0.08;
/// Offset `l_1` of the front sensor pair ahead of the centre of gravity, metres (assumed).
pub const FRONT_OFFSET_M: Real = 0.10;
/// Offset `l_2` of the rear sensor pair ahead of the centre of gravity, metres (assumed).
pub const REAR_OFFSET_M: Real = 0.02;

/// Table 1: `alpha_1` = 2.0e-3 rad m^(1/3), steering gain of sensor 1 (front).
pub const TABLE1_ALPHA_1: Real = 2.0e-3;
/// Table 1: `alpha_2` = 4.6e-3 rad m^(1/3), steering gain of sensor 2 (rear).
pub const TABLE1_ALPHA_2: Real = 4.6e-3;
/// Table 1: `beta_1` = 0.4 N m^(1/3), braking gain of sensor 1 (front).
pub const TABLE1_BETA_1: Real = 0.4;
/// Table 1: `beta_2` = 0.5 N m^(1/3), braking gain of sensor 2 (rear).
pub const TABLE1_BETA_2: Real = 0.5;
/// Table 1: root degree `n` = 3 of eq. 28-29.
pub const TABLE1_N: u32 = 3;

/// Fig. 5: the gain `alpha` = 0.5 of the plotted profiles.
pub const FIG5_ALPHA: Real = 0.5;
/// Fig. 5: the root degrees plotted.
pub const FIG5_N: [u32; 3] = [1, 2, 5];

/// A named four-sensor assist configuration: left front, left rear, right front, right rear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preset {
    /// The preset's name, as the command line spells it.
    pub name: &'static str,
    /// The sensors, in the order above.
    pub sensors: [SensorConfig; 4],
    /// Limits and policies.
    pub settings: Settings,
}

impl Preset {
    /// Builds the assist.
    ///
    /// # Errors
    /// As [`Assist::new`].
    pub fn build<const N: usize>(&self) -> Result<Assist<N>, ConfigError> {
        Assist::new(&self.sensors, self.settings)
    }

    /// The preset with every steering and braking law scaled by `steer_scale` and
    /// `brake_scale`.
    pub fn scaled(&self, steer_scale: Real, brake_scale: Real) -> Preset {
        let mut p = *self;
        for s in &mut p.sensors {
            s.steer = s.steer.scaled(steer_scale);
            s.brake = s.brake.scaled(brake_scale);
        }
        p
    }
}

/// Four sensors on veer's default layout, with laws `front` for the front pair and `rear`
/// for the rear pair, each `(steer, brake)`.
pub const fn default_layout(
    front: (Shaping, Shaping),
    rear: (Shaping, Shaping),
) -> [SensorConfig; 4] {
    let (f, r) = (FRONT_OFFSET_M, REAR_OFFSET_M);
    [
        SensorConfig {
            mount: SensorMount::left(f, HALF_WIDTH_M),
            steer: front.0,
            brake: front.1,
        },
        SensorConfig {
            mount: SensorMount::left(r, HALF_WIDTH_M),
            steer: rear.0,
            brake: rear.1,
        },
        SensorConfig {
            mount: SensorMount::right(f, HALF_WIDTH_M),
            steer: front.0,
            brake: front.1,
        },
        SensorConfig {
            mount: SensorMount::right(r, HALF_WIDTH_M),
            steer: rear.0,
            brake: rear.1,
        },
    ]
}

const fn table1_law(gain: Real) -> Shaping {
    Shaping::Root { gain, n: TABLE1_N }
}

/// `paper-table1`: Table 1 as printed, read in SI units (distance in metres), root law with
/// `n` = 3, on veer's default layout, default limits. A `const`, for a firmware image:
/// `static ASSIST: Preset = PAPER_TABLE1;`.
pub const PAPER_TABLE1: Preset = Preset {
    name: "paper-table1",
    sensors: default_layout(
        (table1_law(TABLE1_ALPHA_1), table1_law(TABLE1_BETA_1)),
        (table1_law(TABLE1_ALPHA_2), table1_law(TABLE1_BETA_2)),
    ),
    settings: Settings::DEFAULT,
};

/// `paper-fig5`: the three steering profiles of Fig. 5, `0.5 / d^(1/n)` for n = 1, 2, 5.
/// A set of laws to plot, not a full assist.
pub const PAPER_FIG5: [Shaping; 3] = [
    Shaping::Root {
        gain: FIG5_ALPHA,
        n: FIG5_N[0],
    },
    Shaping::Root {
        gain: FIG5_ALPHA,
        n: FIG5_N[1],
    },
    Shaping::Root {
        gain: FIG5_ALPHA,
        n: FIG5_N[2],
    },
];

/// A point-based law (veer's own or a baseline, see [`baseline`](crate::baseline)) on
/// veer's default layout, its sensors' shaping laws off, default limits and the range
/// guard of [`RangeGuard::POINT_LAW`]: how the
/// application presets (the `veer-presets` crate) put those laws on veer's robot.
pub const fn point_law(name: &'static str, law: Law) -> Preset {
    let off = (Shaping::Off, Shaping::Off);
    let mut settings = Settings::DEFAULT;
    settings.range_guard = RangeGuard::for_law(&law);
    settings.law = law;
    Preset {
        name,
        sensors: default_layout(off, off),
        settings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_builds_and_matches_the_table() {
        let p = PAPER_TABLE1;
        assert!(p.build::<4>().is_ok());
        assert_eq!(p.sensors[0].steer, Shaping::Root { gain: 2.0e-3, n: 3 });
        assert_eq!(p.sensors[3].brake, Shaping::Root { gain: 0.5, n: 3 });
        assert!(p.build::<3>().is_err());
        assert_eq!(p.settings, Settings::default());
    }

    #[test]
    fn a_point_law_turns_the_shaping_laws_off() {
        let p = point_law("x", Law::Lookahead(crate::Lookahead::DEFAULT));
        assert!(p.build::<4>().is_ok());
        assert!(
            p.sensors
                .iter()
                .all(|s| s.steer == Shaping::Off && s.brake == Shaping::Off)
        );
        assert_eq!(PAPER_FIG5[2], Shaping::Root { gain: 0.5, n: 5 });
    }
}
