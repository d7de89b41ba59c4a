//! What the assist is allowed to do and how it fails: the fault policy, the watchdog, the
//! stop latch, the odometry bound, the range guard, the degraded mode, the output
//! [`Limits`] and the [`Law`].
//!
//! Every field has a documented default; [`Settings::validate`] (called by
//! [`Assist::new`](crate::Assist::new)) refuses any value the step could not honour.
use crate::real::Real;

use crate::error::ConfigError;
use crate::law::Law;
use crate::limits::Limits;

/// What the assist does with a faulted range reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum FaultPolicy {
    /// The sensor contributes nothing, as if it saw free space.
    Ignore,
    /// The sensor reads an obstacle at its minimum range: the strongest correction it can
    /// give. The default: a cheap IR sensor fails most often when something is too close.
    #[default]
    ObstacleAtMinRange,
    /// Drop the operator's force and brake against the motion with the full brake limit;
    /// latched (see [`Settings::fault_hold_s`], [`Settings::fault_clear_cycles`]). Steering
    /// corrections from the healthy sensors still apply.
    Stop,
}

crate::params! {
/// How implausible range readings are handled before the laws see them.
///
/// Two things make a cheap IR reading jump *outward* (farther) without the wall moving: a
/// lost sample (a dropout reads as no return) and, below the minimum range, fold-back (a
/// Sharp sensor's voltage falls again for nearer objects, so a very near wall reads far). An
/// outward change faster than `max_range_rate_mps` allows is held: at the last plausible
/// distance for up to `hold_s`, or, if that distance was within `fold_band_m` of the minimum
/// range, at the minimum range (near, not far) for up to `fold_hold_s` or `fold_hold_m` of
/// travel. A jump from farther
/// out, within `pair_fold_band_m`, is read the same way while another sensor on that side
/// still reads within `pair_fold_match_m` of the jumping sensor's last distance: one wall
/// on that side, so the jump is a face nearer than the minimum range or an opening, and
/// near is the safe reading of the two. Inward changes are
/// never held: a wall coming nearer always counts at once. A sensor silent beside a wall its
/// side's other sensor sees (a dead sensor reads as free space) takes that sensor's distance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct RangeGuard in "range_guard." {
    /// Whether the guard acts (default true).
    pub enabled: bool = true => [from 0.0, 1.0],
    /// Fastest plausible outward change of a reading, m/s (default 1.5: three times the
    /// default robot's top speed).
    pub max_range_rate_mps: Real = 1.5 => [from 0.01, 50.0],
    /// Allowance for noise on top of the rate, m (default 0.03: twice the GP2Y0A21's noise at
    /// 0.8 m).
    pub noise_margin_m: Real = 0.03 => [from 0.0, 0.5],
    /// Longest time an implausible outward jump is held at the last plausible distance, s
    /// (default 0.2: five samples of a GP2Y0A21).
    pub hold_s: Real = 0.2 => [from 0.0, 5.0],
    /// A reading within this of the minimum range, m, counts as "near the fold" (default
    /// 0.03).
    pub fold_band_m: Real = 0.03 => [from 0.0, 0.5],
    /// Longest time a jump from near the fold is read as the minimum range, s (default 0.6:
    /// at the default robot's top speed of 0.5 m/s, 0.3 m, about the body's length; 0, or
    /// `fold_hold_m` 0, turns this reading off: the point-based laws' perception holds
    /// fold-back instead).
    pub fold_hold_s: Real = 0.6 => [from 0.0, 5.0],
    /// Longest distance the robot travels while a jump from near the fold is read as the
    /// minimum range, m (default 0.3): the hold ends at whichever of this and `fold_hold_s`
    /// comes first, so a faster robot does not go farther on a near reading (at the default
    /// robot's speeds, up to 0.5 m/s, the time ends it first).
    pub fold_hold_m: Real = 0.3 => [from 0.0, 10.0],
    /// A jump from within this of the minimum range, m, reads as fold-back when a same-side
    /// partner confirms the wall (default 0.07: a body edge 3-4 cm from a face that stands
    /// 0.12 m out of a wall 0.15-0.17 m away, as the experiment's box).
    pub pair_fold_band_m: Real = 0.07 => [from 0.0, 0.5],
    /// How close the partner's reading must be to the jumping sensor's last distance, m
    /// (default 0.05).
    pub pair_fold_match_m: Real = 0.05 => [from 0.0, 0.5],
    /// A sensor that reports no return for this long, s, while another sensor on its side
    /// sees a wall within `silent_partner_m`, is taken as dead and reads that sensor's
    /// distance instead (default 0.5: at the default robot's speed the 8 cm between a
    /// side's two sensors pass an opening's edge in 0.16 s, so a real opening makes both
    /// silent long before).
    pub silent_after_s: Real = 0.5 => [from 0.0, 10.0],
    /// See `silent_after_s`, m (default 0.4: half the sensors' range).
    pub silent_partner_m: Real = 0.4 => [from 0.0, 10.0],
}
}

impl RangeGuard {
    /// For a point-based law (`lookahead` and the baselines that share its perception),
    /// which carries a wall through fold-back by odometry itself (perception's `fold.rs`,
    /// for `fold_carry_s` or `fold_carry_m` of the law's [`Lookahead`](crate::Lookahead)):
    /// the guard does not read a jump from near the fold as the minimum range (its fold
    /// holds are 0, so such a jump is held as any other, `hold_s`), and the pair rule is
    /// off. One layer holds fold-back: perception, which knows where the wall should be
    /// (DESIGN.md, "Which layer holds a folded-back reading?").
    pub const POINT_LAW: RangeGuard = RangeGuard {
        fold_hold_s: 0.0,
        fold_hold_m: 0.0,
        pair_fold_band_m: 0.0,
        ..RangeGuard::DEFAULT
    };

    /// The guard a preset of `law` starts from: [`RangeGuard::DEFAULT`] for the shaped law,
    /// [`RangeGuard::POINT_LAW`] for a point-based one.
    pub const fn for_law(law: &Law) -> RangeGuard {
        if law.is_shaped() {
            RangeGuard::DEFAULT
        } else {
            RangeGuard::POINT_LAW
        }
    }
}

crate::params! {
/// The degraded mode: slower while the sensing is known to be degraded (see
/// `degraded.rs` for what counts). A safety function that cannot trust its
/// sensors fully reduces speed, as mobile-robot safety standards ask of reduced sensing;
/// the assist's corrections and braking stay as they are.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct DegradedMode in "degraded." {
    /// Whether the mode acts (default true).
    pub enabled: bool = true => [from 0.0, 1.0],
    /// The operator's force is limited to this share of `drive_force_max_n` (default 0.75:
    /// the default robot's top speed falls from 0.49 to 0.40 m/s; 0.5 was slow enough that
    /// most runs with a dead sensor missed a 30 s course limit, 0.85 let a stuck sensor
    /// collide again in the fault campaign).
    pub force_share: Real = 0.75 => [above 0.0, 1.0],
    /// The mode lasts this long after the last sign of degraded sensing, s (default 1.0);
    /// also the window in which `flaky_holds` holds make a sensor flaky.
    pub hold_s: Real = 1.0 => [from 0.0, 10.0],
    /// A distance unchanged to the bit for this long while the robot moves faster than
    /// 0.05 m/s is frozen, s (default 0.2: five GP2Y0A21 samples, whose noise changes
    /// every one).
    pub frozen_after_s: Real = 0.2 => [from 0.001, 10.0],
    /// This many held outward jumps of one sensor within `hold_s` make it flaky (default 3;
    /// at most 8).
    pub flaky_holds: u32 = 3 => [from 1.0, 8.0],
}
}

crate::params! {
/// Settings shared by all sensors: the scalars are declared parameters (each with its
/// range, checked by [`Settings::validate`], and its key in a scenario file's `[assist]`
/// table); the nested tables and choices follow them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings in "" {
    /// The operator's command counts only while its stamp is at most this old, seconds
    /// (default 0.25 s: 25 cycles at 100 Hz, 12 frames of a 50 Hz link). A command that goes
    /// stale trips the watchdog stop (see `neutral_force_n`). At most 2 s
    /// (`WATCHDOG_TIMEOUT_MAX_S`).
    pub watchdog_timeout_s: Real = 0.25 => [from 0.001, 2.0],
    /// A stamp up to this far in the future, seconds, is accepted as clock skew between
    /// the operator's clock and the controller's (default 0.02 s); beyond it the command is
    /// stale.
    pub clock_skew_s: Real = 0.02 => [from 0.0, 1.0],
    /// After a watchdog stop, the assist brakes to rest and holds until a fresh command with
    /// `|force_n|` at most this arrives (default 0.05 N: the 0.22 V dead band of eq. 31's
    /// stick around `V_0`), so a link that comes back does not lurch the robot forward.
    pub neutral_force_n: Real = 0.05 => [from 0.0, 100.0],
    /// Below this speed, m/s, the part of the braking force that exceeds the operator's
    /// push fades out linearly to zero at standstill, so braking stops the robot and holds it
    /// but never drives it the other way (default 0.1 m/s). It must be well above what the
    /// full brake changes the speed by in one control period (3.0 N on 1.33 kg over 10 ms:
    /// 0.023 m/s) and above the encoder's resolution (9.4 mm/s at 10 ms), or the brake
    /// chatters through zero on a delayed, quantised speed.
    pub brake_fade_speed_mps: Real = 0.1 => [above 0.0, 2.0],
    /// A latched stop (a fault under the `stop` fault policy, or invalid odometry) lasts at
    /// least this long after the last fault, seconds (default 0.5 s).
    pub fault_hold_s: Real = 0.5 => [from 0.0, 10.0],
    /// A latched stop releases only after this many consecutive clean cycles (default 10).
    pub fault_clear_cycles: u32 = 10 => [from 1.0, 10_000.0],
    /// An odometry speed beyond this magnitude, m/s, is a fault (default 3.0 m/s: six times
    /// the default robot's top speed).
    pub speed_max_mps: Real = 3.0 => [from 0.01, 20.0],
    /// Deceleration the brake limit gives the robot with nothing else resisting, m/s^2
    /// (default 2.25, just under 3.0 N / 1.33 kg). Used only while odometry is invalid: the
    /// assist then brakes against the last valid speed and estimates the speed from this.
    pub brake_decel_mps2: Real = 2.25 => [from 0.01, 50.0],
    /// Reversing faster than this, m/s, the steering corrections are off; between it and
    /// standstill they fade out linearly (default 0.05). Why: with the side sensors ahead of
    /// the centre of gravity and front steering, the linearised loop of eq. 20-26 grows in
    /// reverse whether the corrections keep their sign or are mirrored (`veer stability
    /// --speed-mps -0.3`); braking still acts against the motion. Any positive value is
    /// accepted up to 1e6 m/s, which keeps the corrections at full strength in reverse (as
    /// the stability analysis does to show why the gate is there).
    pub reverse_gate_mps: Real = 0.05 => [above 0.0, 1.0e6],
}
and {
    /// Output bounds.
    pub limits: Limits = Limits::DEFAULT,
    /// What a faulted reading does.
    pub fault_policy: FaultPolicy = FaultPolicy::ObstacleAtMinRange,
    /// Outward jumps of range readings (dropouts, fold-back).
    pub range_guard: RangeGuard = RangeGuard::DEFAULT,
    /// Slower while the sensing is degraded.
    pub degraded: DegradedMode = DegradedMode::DEFAULT,
    /// The law (default: the paper's, [`Law::Shaped`]).
    pub law: Law = Law::Shaped,
}
}

impl Settings {
    /// The share of the steering corrections that applies at forward speed `speed_mps`:
    /// 1 at or above standstill, fading to 0 at `-reverse_gate_mps` and beyond.
    #[inline]
    pub fn correction_share(&self, speed_mps: Real) -> Real {
        (1.0 + speed_mps / self.reverse_gate_mps).clamp(0.0, 1.0)
    }

    /// The watchdog's rule on one stamp: whether a command stamped `stamp_s` counts at
    /// `now_s` (at most `watchdog_timeout_s` old and at most `clock_skew_s` in the future;
    /// a non-finite age never counts). For callers that bypass the assist but keep its rule,
    /// such as a driver with the assist switched off.
    pub fn command_is_fresh(&self, now_s: Real, stamp_s: Real) -> bool {
        let age_s = now_s - stamp_s;
        age_s.is_finite() && age_s <= self.watchdog_timeout_s && age_s >= -self.clock_skew_s
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.limits.check_params()?;
        self.check_params()?;
        self.range_guard.check_params()?;
        self.degraded.check_params()?;
        self.law.validate()
    }
}

/// The longest watchdog timeout [`Settings::validate`] accepts, seconds: a command older
/// than 2 s (Nav2's default source timeout) says nothing about the operator's intent.
pub const WATCHDOG_TIMEOUT_MAX_S: Real = 2.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Problem;

    #[test]
    fn defaults_are_valid_and_each_bad_field_is_named() {
        assert_eq!(Settings::DEFAULT.validate(), Ok(()));
        let mut s = Settings::DEFAULT;
        s.range_guard.hold_s = -1.0;
        assert_eq!(
            s.validate(),
            Err(ConfigError::Setting {
                field: "range_guard.hold_s",
                problem: Problem::Negative
            })
        );
        let s = Settings {
            fault_clear_cycles: 0,
            ..Settings::DEFAULT
        };
        assert!(s.validate().is_err());
        let s = Settings {
            watchdog_timeout_s: 10.0,
            ..Settings::DEFAULT
        };
        assert!(s.validate().is_err());
        let s = Settings {
            reverse_gate_mps: 0.0,
            ..Settings::DEFAULT
        };
        assert_eq!(
            s.validate(),
            Err(ConfigError::Setting {
                field: "reverse_gate_mps",
                problem: Problem::NotPositive
            })
        );
    }

    #[test]
    fn the_scalars_are_declared_with_their_defaults() {
        assert_eq!(Settings::PARAMS.len(), 9);
        assert_eq!(Settings::PARAMS[8].name, "reverse_gate_mps");
        let mut s = Settings::DEFAULT;
        assert_eq!(s.get("fault_clear_cycles"), Some(10.0));
        assert_eq!(s.get("limits"), None, "a nested table is no parameter");
        s.set("brake_fade_speed_mps", 0.2).unwrap();
        assert_eq!(s.brake_fade_speed_mps, 0.2);
        // The watchdog's cap is its declared maximum.
        s.watchdog_timeout_s = WATCHDOG_TIMEOUT_MAX_S;
        assert_eq!(s.validate(), Ok(()));
        s.watchdog_timeout_s = WATCHDOG_TIMEOUT_MAX_S * 1.001;
        assert_eq!(
            s.validate(),
            Err(ConfigError::Setting {
                field: "watchdog_timeout_s",
                problem: Problem::TooLarge
            })
        );
    }

    #[test]
    fn the_watchdog_rule_rejects_the_future_beyond_the_skew() {
        let s = Settings::DEFAULT;
        assert!(s.command_is_fresh(1.0, 1.0));
        assert!(s.command_is_fresh(1.0, 0.75)); // exactly the timeout old
        assert!(!s.command_is_fresh(1.0, 0.7499));
        assert!(s.command_is_fresh(1.0, 1.015)); // within the 0.02 s skew
        assert!(!s.command_is_fresh(1.0, 1.03)); // a stamp from the future
        assert!(!s.command_is_fresh(Real::NAN, 1.0));
        assert!(!s.command_is_fresh(1.0, Real::INFINITY));
    }
}
