//! Named parameter sets: the paper's Table 1 on veer's default sensor layout, and the laws
//! of Fig. 5.
//!
//! The paper does not give the sensor positions `l_i` or the half-width `B`, so the layout
//! is veer's assumption for a robot of Table 1's size (wheelbase `a + b` = 0.16 m): two
//! sensors per side on the body's edge at `B` = 0.08 m, one near the front at `l_1` =
//! 0.10 m and one just ahead of the centre of gravity at `l_2` = 0.02 m (Fig. 2 puts all
//! sensors ahead of the centre of gravity).

use crate::assist::{Assist, SensorConfig};
use crate::baseline::{Barrier, TtcBrake, Window, Zones};
use crate::error::ConfigError;
use crate::lookahead::Lookahead;
use crate::mount::SensorMount;
use crate::settings::{Law, Settings};
use crate::shaping::Shaping;

/// Half-width `B` of veer's default robot body, metres (assumed; see the module docs).
pub const HALF_WIDTH_M: f64 = 0.08;
/// Offset `l_1` of the front sensor pair ahead of the centre of gravity, metres (assumed).
pub const FRONT_OFFSET_M: f64 = 0.10;
/// Offset `l_2` of the rear sensor pair ahead of the centre of gravity, metres (assumed).
pub const REAR_OFFSET_M: f64 = 0.02;

/// Table 1: `alpha_1` = 2.0e-3 rad m^(1/3), steering gain of sensor 1 (front).
pub const TABLE1_ALPHA_1: f64 = 2.0e-3;
/// Table 1: `alpha_2` = 4.6e-3 rad m^(1/3), steering gain of sensor 2 (rear).
pub const TABLE1_ALPHA_2: f64 = 4.6e-3;
/// Table 1: `beta_1` = 0.4 N m^(1/3), braking gain of sensor 1 (front).
pub const TABLE1_BETA_1: f64 = 0.4;
/// Table 1: `beta_2` = 0.5 N m^(1/3), braking gain of sensor 2 (rear).
pub const TABLE1_BETA_2: f64 = 0.5;
/// Table 1: root degree `n` = 3 of eq. 28-29.
pub const TABLE1_N: u32 = 3;

/// Fig. 5: the gain `alpha` = 0.5 of the plotted profiles.
pub const FIG5_ALPHA: f64 = 0.5;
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
    pub fn scaled(&self, steer_scale: f64, brake_scale: f64) -> Preset {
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
pub fn default_layout(front: (Shaping, Shaping), rear: (Shaping, Shaping)) -> [SensorConfig; 4] {
    let s = |mount, (steer, brake): (Shaping, Shaping)| SensorConfig {
        mount,
        steer,
        brake,
    };
    [
        s(SensorMount::left(FRONT_OFFSET_M, HALF_WIDTH_M), front),
        s(SensorMount::left(REAR_OFFSET_M, HALF_WIDTH_M), rear),
        s(SensorMount::right(FRONT_OFFSET_M, HALF_WIDTH_M), front),
        s(SensorMount::right(REAR_OFFSET_M, HALF_WIDTH_M), rear),
    ]
}

/// `paper-table1`: Table 1 as printed, read in SI units (distance in metres), root law with
/// `n` = 3, on veer's default layout, default limits.
pub fn paper_table1() -> Preset {
    let law = |gain| Shaping::Root { gain, n: TABLE1_N };
    Preset {
        name: "paper-table1",
        sensors: default_layout(
            (law(TABLE1_ALPHA_1), law(TABLE1_BETA_1)),
            (law(TABLE1_ALPHA_2), law(TABLE1_BETA_2)),
        ),
        settings: Settings::default(),
    }
}

/// `paper-fig5`: the three steering profiles of Fig. 5, `0.5 / d^(1/n)` for n = 1, 2, 5.
/// A set of laws to plot, not a full assist.
pub fn paper_fig5() -> [Shaping; 3] {
    FIG5_N.map(|n| Shaping::Root {
        gain: FIG5_ALPHA,
        n,
    })
}

/// `veer-calibrated`, root degree `n` (from `experiments/tune-result.json`, the winner of
/// `veer tune` with its defaults: tuned on the suite's corridors, none of which the paper's
/// experiment drives; see `docs/experiment.md`).
pub const CALIBRATED_N: u32 = 5;
/// `veer-calibrated`, front steering gain `alpha_1`, rad m^(1/n) (tune result, as above).
pub const CALIBRATED_ALPHA_1: f64 = 2.120185;
/// `veer-calibrated`, rear steering gain `alpha_2`, rad m^(1/n) (tune result, as above).
pub const CALIBRATED_ALPHA_2: f64 = 0.179046;
/// `veer-calibrated`, front braking gain `beta_1`, N m^(1/n) (tune result, as above).
pub const CALIBRATED_BETA_1: f64 = 0.372384;
/// `veer-calibrated`, rear braking gain `beta_2`, N m^(1/n) (tune result, as above).
pub const CALIBRATED_BETA_2: f64 = 0.072777;

/// `veer-calibrated`: the continuous root law (zero at the sensors' 0.80 m range) with the
/// gains found by `veer tune` (the `CALIBRATED_*` constants), on veer's default layout,
/// default limits. Table 1's gains read in SI units do not give the paper's outcome in
/// simulation (the braking stops the robot, the steering is too weak); this preset does.
pub fn veer_calibrated() -> Preset {
    let law = |gain| Shaping::RootContinuous {
        gain,
        n: CALIBRATED_N,
    };
    Preset {
        name: "veer-calibrated",
        sensors: default_layout(
            (law(CALIBRATED_ALPHA_1), law(CALIBRATED_BETA_1)),
            (law(CALIBRATED_ALPHA_2), law(CALIBRATED_BETA_2)),
        ),
        settings: Settings::default(),
    }
}

/// `lookahead`: veer's own law ([`Lookahead`], default parameters, sized for veer's
/// default robot) on veer's default layout; the sensors' shaping laws are off. On a robot
/// of another size, set the body fields of [`Lookahead`] to that robot's.
pub fn lookahead() -> Preset {
    point_law("lookahead", Law::Lookahead(Lookahead::default()))
}

/// A point-based law (veer's own or a baseline, see [`baseline`](crate::baseline)) on
/// veer's default layout, sized for veer's default robot; the sensors' shaping laws are off.
fn point_law(name: &'static str, law: Law) -> Preset {
    let off = (Shaping::Off, Shaping::Off);
    Preset {
        name,
        sensors: default_layout(off, off),
        settings: Settings {
            law,
            ..Settings::default()
        },
    }
}

/// `zones`: stop and slowdown zones and the approach mode ([`Zones`]).
pub fn zones() -> Preset {
    point_law("zones", Law::Zones(Zones::default()))
}

/// `ttc-brake`: per-beam time to collision, full braking below a threshold ([`TtcBrake`]).
pub fn ttc_brake() -> Preset {
    point_law("ttc-brake", Law::TtcBrake(TtcBrake::default()))
}

/// `barrier`: a control-barrier-function safety filter ([`Barrier`]).
pub fn barrier() -> Preset {
    point_law("barrier", Law::Barrier(Barrier::default()))
}

/// `window`: a shared-control dynamic window ([`Window`]).
pub fn window() -> Preset {
    point_law("window", Law::Window(Window::default()))
}

/// The name that always means the project's recommended assist: today [`lookahead`].
pub const RECOMMENDED: &str = "recommended";

/// Names of the assist presets [`by_name`] knows; `recommended` is an alias.
pub const NAMES: &[&str] = &[
    "paper-table1",
    "veer-calibrated",
    "lookahead",
    RECOMMENDED,
    "zones",
    "ttc-brake",
    "barrier",
    "window",
];

/// The assist preset called `name`, if there is one. `recommended` gives the recommended
/// preset under its own name.
pub fn by_name(name: &str) -> Option<Preset> {
    match name {
        "paper-table1" => Some(paper_table1()),
        "veer-calibrated" => Some(veer_calibrated()),
        "lookahead" | RECOMMENDED => Some(lookahead()),
        "zones" => Some(zones()),
        "ttc-brake" => Some(ttc_brake()),
        "barrier" => Some(barrier()),
        "window" => Some(window()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_builds_and_matches_the_table() {
        let p = paper_table1();
        assert!(p.build::<4>().is_ok());
        assert_eq!(p.sensors[0].steer, Shaping::Root { gain: 2.0e-3, n: 3 });
        assert_eq!(p.sensors[3].brake, Shaping::Root { gain: 0.5, n: 3 });
        assert!(p.build::<3>().is_err());
        assert_eq!(by_name("paper-table1"), Some(p));
        assert_eq!(by_name("nope"), None);
    }

    #[test]
    fn every_name_builds_and_recommended_is_lookahead() {
        for name in NAMES {
            let p = by_name(name).unwrap();
            assert!(p.build::<4>().is_ok(), "{name}");
        }
        assert_eq!(by_name(RECOMMENDED), Some(lookahead()));
        assert!(matches!(lookahead().settings.law, Law::Lookahead(_)));
    }
}
