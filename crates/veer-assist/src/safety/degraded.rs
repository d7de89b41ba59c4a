//! The degraded mode: while the sensing is known to be degraded, the operator's force is
//! limited, so the robot goes slower where the assist sees less. Settings and rationale:
//! [`DegradedMode`](crate::DegradedMode).
//!
//! Degraded means, within the last `hold_s`: a faulted reading, a silent sensor reading
//! its partner's distance, a fold-back, invalid odometry, a sensor whose reading has not
//! changed by a single bit for `frozen_after_s` while the robot moves, or a sensor whose
//! outward jumps the range guard held `flaky_holds` times within `hold_s` (one hold happens
//! at every wall end; several in a second are lost samples).
use crate::real::Real;

use crate::settings::DegradedMode;
use crate::status::SensorStatus;

/// Most hold onsets remembered per sensor.
const HOLDS: usize = 8;

/// One sensor's health memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SensorHealth {
    /// The last raw distance (bits compared), and since when it has not changed, s.
    raw_last_m: Real,
    same_since_s: Real,
    /// Times at which the guard started holding this sensor's reading, newest last.
    hold_onsets_s: [Real; HOLDS],
    was_held: bool,
}

impl SensorHealth {
    pub(crate) const fn new() -> SensorHealth {
        SensorHealth {
            raw_last_m: Real::NAN,
            same_since_s: Real::NAN,
            hold_onsets_s: [Real::NEG_INFINITY; HOLDS],
            was_held: false,
        }
    }

    /// One cycle at `now_s` for a reading of raw distance `raw_m` (finite for a distance)
    /// that the assist used as `status`; `moving` says whether the robot moves. Returns
    /// whether this sensor signals degraded sensing.
    #[inline]
    pub(crate) fn degraded(
        &mut self,
        cfg: &DegradedMode,
        now_s: Real,
        raw_m: Real,
        status: SensorStatus,
        moving: bool,
    ) -> bool {
        let suspect = matches!(
            status,
            SensorStatus::Fault(_) | SensorStatus::Substituted | SensorStatus::FoldBack
        );
        // Frozen: the same bits while moving (a live sensor's noise changes every sample).
        let frozen = if raw_m.is_finite() && moving && raw_m.to_bits() == self.raw_last_m.to_bits()
        {
            now_s - self.same_since_s >= cfg.frozen_after_s
        } else {
            self.raw_last_m = raw_m;
            self.same_since_s = now_s;
            false
        };
        let held = matches!(status, SensorStatus::Held);
        if held && !self.was_held {
            self.hold_onsets_s.rotate_left(1);
            self.hold_onsets_s[HOLDS - 1] = now_s;
        }
        self.was_held = held;
        let k = (cfg.flaky_holds as usize).clamp(1, HOLDS);
        let flaky = now_s - self.hold_onsets_s[HOLDS - k] <= cfg.hold_s;
        suspect || frozen || flaky
    }
}

impl SensorHealth {
    /// Whether the reading last given to [`SensorHealth::degraded`] is frozen at `now_s`
    /// (the same bits for `frozen_after_s` while moving): a stuck sensor, whose distance
    /// says nothing of where the wall is now.
    pub(crate) fn frozen(&self, cfg: &DegradedMode, now_s: Real) -> bool {
        self.raw_last_m.is_finite() && now_s - self.same_since_s >= cfg.frozen_after_s
    }
}

/// The assist's degraded-mode state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Degraded {
    until_s: Real,
}

impl Degraded {
    pub(crate) const fn new() -> Degraded {
        Degraded {
            until_s: Real::NEG_INFINITY,
        }
    }

    /// One cycle at `now_s`; `signal` says whether anything signalled degraded sensing.
    /// Returns whether the degraded mode is in force.
    pub(crate) fn update(&mut self, cfg: &DegradedMode, now_s: Real, signal: bool) -> bool {
        if !cfg.enabled {
            return false;
        }
        if signal {
            self.until_s = now_s + cfg.hold_s;
        }
        // A NaN clock keeps the mode on once it is on.
        self.until_s > Real::NEG_INFINITY && (now_s < self.until_s || now_s.is_nan())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frozen_reading_while_moving_signals() {
        let cfg = DegradedMode::DEFAULT; // frozen after 0.2 s
        let mut h = SensorHealth::new();
        let m = SensorStatus::Measured;
        assert!(!h.degraded(&cfg, 0.0, 0.3, m, true));
        assert!(!h.degraded(&cfg, 0.19, 0.3, m, true));
        assert!(h.degraded(&cfg, 0.2, 0.3, m, true));
        assert!(h.frozen(&cfg, 0.2) && !h.frozen(&cfg, 0.19));
        // At rest an unchanging reading is normal.
        let mut h = SensorHealth::new();
        assert!(!h.degraded(&cfg, 0.0, 0.3, m, false));
        assert!(!h.degraded(&cfg, 1.0, 0.3, m, false));
        // A live reading changes.
        assert!(!h.degraded(&cfg, 1.1, 0.3001, m, true));
    }

    #[test]
    fn repeated_holds_signal_and_a_single_one_does_not() {
        let cfg = DegradedMode::DEFAULT; // 3 holds within 1 s
        let mut h = SensorHealth::new();
        let (m, held) = (SensorStatus::Measured, SensorStatus::Held);
        let mut t = 0.0;
        let mut step = |h: &mut SensorHealth, s| {
            t += 0.04;
            h.degraded(&cfg, t, 0.3 + t, s, true)
        };
        assert!(!step(&mut h, held));
        assert!(!step(&mut h, m));
        assert!(!step(&mut h, held));
        assert!(!step(&mut h, m));
        assert!(step(&mut h, held), "a third hold within a second");
        let mut h = SensorHealth::new();
        assert!(!h.degraded(&cfg, 5.0, 0.3, held, true));
        assert!(!h.degraded(&cfg, 7.0, 0.31, held, true));
    }

    #[test]
    fn the_mode_lasts_hold_s_after_the_last_signal() {
        let cfg = DegradedMode::DEFAULT; // hold 1 s
        let mut d = Degraded::new();
        assert!(!d.update(&cfg, 0.0, false));
        assert!(d.update(&cfg, 1.0, true));
        assert!(d.update(&cfg, 1.99, false));
        assert!(!d.update(&cfg, 2.0, false));
        let off = DegradedMode {
            enabled: false,
            ..DegradedMode::DEFAULT
        };
        assert!(!d.update(&off, 3.0, true));
    }
}
