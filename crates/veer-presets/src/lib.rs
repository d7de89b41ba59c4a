#![no_std]
#![forbid(unsafe_code)]
//! # veer-presets
//!
//! The assist presets veer's tools know by name: the paper's Table 1 (from
//! [`veer_assist::preset`]), `veer-calibrated` (the paper's law with gains `veer tune` found
//! in simulation), `paper-fig4-tuned` (the same law with its gains scaled as found on
//! Fig. 4-like courses), veer's own `lookahead`, the baselines people use today (`zones`,
//! `ttc-brake`, `barrier`, `window`), and `recommended`, the name that always means the
//! project's recommended assist. All are `const`s on veer's default robot (four side
//! sensors, 0.16 m wheelbase; see [`veer_assist::preset`]): on another robot, start from one
//! and change its mounts and body fields.
//!
//! They live outside `veer-assist` because they are veer's application choices, tuned in
//! veer's simulator, not part of the paper's law; `no_std` so that a firmware image can use
//! them too.
//!
//! ```
//! let p = veer_presets::by_name("recommended").unwrap();
//! assert_eq!(p.name, "lookahead");
//! assert!(p.build::<4>().is_ok());
//! ```

use veer_assist::preset::{PAPER_TABLE1, Preset, default_layout, point_law};
use veer_assist::{Barrier, Law, Lookahead, Real, Settings, Shaping, TtcBrake, Window, Zones};

/// `veer-calibrated`, root degree `n` (from `experiments/tune-result.json`, the winner of
/// `veer tune` with its defaults: tuned on the suite's corridors, none of which the paper's
/// experiment drives; see `docs/experiment.md`).
pub const CALIBRATED_N: u32 = 5;
/// `veer-calibrated`, front steering gain `alpha_1`, rad m^(1/n) (tune result, as above).
pub const CALIBRATED_ALPHA_1: Real = 2.120185;
/// `veer-calibrated`, rear steering gain `alpha_2`, rad m^(1/n) (tune result, as above).
pub const CALIBRATED_ALPHA_2: Real = 0.179046;
/// `veer-calibrated`, front braking gain `beta_1`, N m^(1/n) (tune result, as above).
pub const CALIBRATED_BETA_1: Real = 0.372384;
/// `veer-calibrated`, rear braking gain `beta_2`, N m^(1/n) (tune result, as above).
pub const CALIBRATED_BETA_2: Real = 0.072777;

const fn calibrated_law(gain: Real) -> Shaping {
    Shaping::RootContinuous {
        gain,
        n: CALIBRATED_N,
    }
}

/// `veer-calibrated`: the continuous root law (zero at the sensors' 0.80 m range) with the
/// gains found by `veer tune` (the `CALIBRATED_*` constants), on veer's default layout,
/// default limits. Table 1's gains read in SI units do not give the paper's outcome in
/// simulation (the braking stops the robot, the steering is too weak); this preset does.
pub const VEER_CALIBRATED: Preset = Preset {
    name: "veer-calibrated",
    sensors: default_layout(
        (
            calibrated_law(CALIBRATED_ALPHA_1),
            calibrated_law(CALIBRATED_BETA_1),
        ),
        (
            calibrated_law(CALIBRATED_ALPHA_2),
            calibrated_law(CALIBRATED_BETA_2),
        ),
    ),
    settings: Settings::DEFAULT,
};

/// `paper-fig4-tuned`, the steering scale on `veer-calibrated`'s steering gains (from
/// `experiments/fig4-tune-result.json`, the winner of `veer tune --scales`: tuned on the
/// Fig. 4 family's tuning set, `scenarios/fig4-family/fig4-1-*.toml`, none of which the
/// experiment drives; see `docs/experiment.md`).
pub const FIG4_STEER_SCALE: Real = 2.8;
/// `paper-fig4-tuned`, the braking scale on `veer-calibrated`'s braking gains (tune
/// result, as above).
pub const FIG4_BRAKE_SCALE: Real = 1.0;

/// `paper-fig4-tuned`: the paper's law as `veer-calibrated` has it (eq. 11-12 with the
/// continuous root shaping of eq. 28-29, n = 5) with every steering gain times
/// [`FIG4_STEER_SCALE`] and every braking gain times [`FIG4_BRAKE_SCALE`], the scales
/// `veer tune --scales` found on the Fig. 4 family's tuning set (the way the paper's
/// authors tuned theirs, on a course like their Fig. 4, rather than on building
/// geometry). Front steering 5.94 rad m^(1/5), rear 0.50; braking as `veer-calibrated`'s.
pub const PAPER_FIG4_TUNED: Preset = Preset {
    name: "paper-fig4-tuned",
    sensors: default_layout(
        (
            calibrated_law(CALIBRATED_ALPHA_1 * FIG4_STEER_SCALE),
            calibrated_law(CALIBRATED_BETA_1 * FIG4_BRAKE_SCALE),
        ),
        (
            calibrated_law(CALIBRATED_ALPHA_2 * FIG4_STEER_SCALE),
            calibrated_law(CALIBRATED_BETA_2 * FIG4_BRAKE_SCALE),
        ),
    ),
    settings: Settings::DEFAULT,
};

/// `lookahead`: veer's own law ([`Lookahead`], default parameters, sized for veer's
/// default robot) on veer's default layout; the sensors' shaping laws are off. On a robot
/// of another size, set the body fields of [`Lookahead`] to that robot's.
pub const LOOKAHEAD: Preset = point_law("lookahead", Law::Lookahead(Lookahead::DEFAULT));

/// `zones`: stop and slowdown zones and the approach mode ([`Zones`]).
pub const ZONES: Preset = point_law("zones", Law::Zones(Zones::DEFAULT));

/// `ttc-brake`: per-beam time to collision, full braking below a threshold ([`TtcBrake`]).
pub const TTC_BRAKE: Preset = point_law("ttc-brake", Law::TtcBrake(TtcBrake::DEFAULT));

/// `barrier`: a control-barrier-function safety filter ([`Barrier`]).
pub const BARRIER: Preset = point_law("barrier", Law::Barrier(Barrier::DEFAULT));

/// `window`: a shared-control dynamic window ([`Window`]).
pub const WINDOW: Preset = point_law("window", Law::Window(Window::DEFAULT));

/// The name that always means the project's recommended assist: today [`LOOKAHEAD`].
pub const RECOMMENDED: &str = "recommended";

/// Names of the assist presets [`by_name`] knows; `recommended` is an alias.
pub const NAMES: &[&str] = &[
    "paper-table1",
    "veer-calibrated",
    "paper-fig4-tuned",
    "lookahead",
    RECOMMENDED,
    "zones",
    "ttc-brake",
    "barrier",
    "window",
];

/// The assist preset called `name`, if there is one. `recommended` gives the recommended
/// preset under its own name.
pub const fn by_name(name: &str) -> Option<Preset> {
    Some(match name.as_bytes() {
        b"paper-table1" => PAPER_TABLE1,
        b"veer-calibrated" => VEER_CALIBRATED,
        b"paper-fig4-tuned" => PAPER_FIG4_TUNED,
        b"lookahead" | b"recommended" => LOOKAHEAD,
        b"zones" => ZONES,
        b"ttc-brake" => TTC_BRAKE,
        b"barrier" => BARRIER,
        b"window" => WINDOW,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_builds_under_its_own_name_and_recommended_is_lookahead() {
        for name in NAMES {
            let p = by_name(name).unwrap();
            assert!(p.build::<4>().is_ok(), "{name}");
            if *name != RECOMMENDED {
                assert_eq!(p.name, *name);
            }
        }
        assert_eq!(by_name(RECOMMENDED), Some(LOOKAHEAD));
        assert!(matches!(LOOKAHEAD.settings.law, Law::Lookahead(_)));
        // The point-based laws carry walls through fold-back themselves; the shaped laws
        // lean on the range guard's longer hold and its pair rule.
        for p in [LOOKAHEAD, ZONES, TTC_BRAKE, BARRIER, WINDOW] {
            assert_eq!(
                p.settings.range_guard,
                veer_assist::RangeGuard::POINT_LAW,
                "{}",
                p.name
            );
        }
        for p in [PAPER_TABLE1, VEER_CALIBRATED, PAPER_FIG4_TUNED] {
            assert_eq!(
                p.settings.range_guard,
                veer_assist::RangeGuard::DEFAULT,
                "{}",
                p.name
            );
        }
        assert_eq!(by_name("paper-table1"), Some(PAPER_TABLE1));
        assert_eq!(by_name("nope"), None);
    }

    #[test]
    fn calibrated_is_the_continuous_root_law_with_the_tuned_gains() {
        let s = VEER_CALIBRATED.sensors;
        assert_eq!(
            s[0].steer,
            Shaping::RootContinuous {
                gain: 2.120185,
                n: 5
            }
        );
        assert_eq!(
            s[3].brake,
            Shaping::RootContinuous {
                gain: 0.072777,
                n: 5
            }
        );
    }

    #[test]
    fn fig4_tuned_is_calibrated_with_its_gains_scaled() {
        let (c, f) = (VEER_CALIBRATED.sensors, PAPER_FIG4_TUNED.sensors);
        for (c, f) in c.iter().zip(&f) {
            assert_eq!(f.steer, c.steer.scaled(FIG4_STEER_SCALE));
            assert_eq!(f.brake, c.brake.scaled(FIG4_BRAKE_SCALE));
            assert_eq!(f.mount, c.mount);
        }
        assert_eq!(PAPER_FIG4_TUNED.settings, VEER_CALIBRATED.settings);
    }
}
