//! The range guard: outward jumps of a reading that the robot's motion cannot explain are
//! held, and a jump from near the minimum range (IR fold-back) is read as near, not far.
//! Settings and rationale: [`RangeGuard`].
use crate::real::Real;

use crate::mount::SensorMount;
use crate::reading::Reading;
use crate::settings::{FaultPolicy, RangeGuard, Settings};
use crate::status::SensorStatus;

/// What the guard made of one reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Guarded {
    /// The reading stands: a distance in metres, or `+inf` for no return.
    Accepted(Real),
    /// An implausible outward jump, held at the last plausible distance, m.
    Held(Real),
    /// An outward jump from near the fold, read as the minimum range.
    FoldBack,
    /// Silent (no return) for too long while a sensor on the same side sees a wall: its
    /// distance, m, stands in.
    Substituted(Real),
}

/// One sensor's guard state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Guard {
    /// Last accepted distance, m (`+inf`: no return; NaN: none yet).
    last_m: Real,
    last_s: Real,
    /// Since when a jump is being held or read as fold-back, s (NaN: not).
    since_s: Real,
    folded: bool,
    /// Distance the robot travelled since the fold-back began, m.
    fold_travel_m: Real,
    /// When the guard last ran, s (NaN: never).
    seen_s: Real,
    /// Since when the sensor has been silent while its side's partner saw a wall, s.
    silent_since_s: Real,
}

impl Guard {
    pub(crate) const fn new() -> Guard {
        Guard {
            last_m: Real::NAN,
            last_s: Real::NAN,
            since_s: Real::NAN,
            folded: false,
            fold_travel_m: 0.0,
            seen_s: Real::NAN,
            silent_since_s: Real::NAN,
        }
    }

    /// Forgets the history (after a fault the next reading is taken as it is).
    pub(crate) fn forget(&mut self) {
        *self = Guard::new();
    }

    /// One cycle at `now_s` with distance `d_m` (`+inf` for no return), for a sensor whose
    /// minimum range is `range_min_m`; `partner_m` is the nearest distance another sensor
    /// on the same side reads now (`+inf` if none); `speed_mps` is the robot's speed (its
    /// magnitude counts the distance a fold-back is held over).
    #[inline]
    pub(crate) fn apply(
        &mut self,
        cfg: &RangeGuard,
        now_s: Real,
        d_m: Real,
        range_min_m: Real,
        partner_m: Real,
        speed_mps: Real,
    ) -> Guarded {
        let step_s = now_s - self.seen_s; // NaN on the first call
        self.seen_s = now_s;
        if cfg.enabled && d_m == Real::INFINITY && partner_m <= cfg.silent_partner_m {
            if self.silent_since_s.is_nan() {
                self.silent_since_s = now_s;
            }
            if now_s - self.silent_since_s >= cfg.silent_after_s {
                return Guarded::Substituted(partner_m);
            }
        } else {
            self.silent_since_s = Real::NAN;
        }
        if !cfg.enabled || self.last_m.is_nan() || !now_s.is_finite() {
            return self.accept(now_s, d_m);
        }
        let waited = now_s - self.since_s; // NaN when nothing is held
        if self.folded {
            if step_s > 0.0 && speed_mps.is_finite() {
                self.fold_travel_m += speed_mps.abs() * step_s;
            }
            // Fold-back ends when the reading comes back down to the fold (the robot moved
            // back out past the minimum range), or after the hold's time or distance.
            if d_m <= range_min_m + cfg.fold_band_m
                || waited.is_nan()
                || waited > cfg.fold_hold_s
                || self.fold_travel_m > cfg.fold_hold_m
            {
                return self.accept(now_s, d_m);
            }
            return Guarded::FoldBack;
        }
        let dt = (now_s - self.last_s).max(0.0);
        let allowed = self.last_m + cfg.max_range_rate_mps * dt + cfg.noise_margin_m;
        if d_m <= allowed {
            return self.accept(now_s, d_m);
        }
        if self.since_s.is_nan() {
            self.since_s = now_s;
            // Near the fold, or nearer than the pair band with the side's other sensor
            // still on the same wall: a face nearer than the minimum range, read as near.
            let pair_wall = self.last_m <= range_min_m + cfg.pair_fold_band_m
                && (partner_m - self.last_m).abs() <= cfg.pair_fold_match_m;
            let fold_hold = cfg.fold_hold_s > 0.0 && cfg.fold_hold_m > 0.0;
            if fold_hold && (self.last_m <= range_min_m + cfg.fold_band_m || pair_wall) {
                self.folded = true;
                self.fold_travel_m = 0.0;
                return Guarded::FoldBack;
            }
        }
        if now_s - self.since_s <= cfg.hold_s {
            Guarded::Held(self.last_m)
        } else {
            self.accept(now_s, d_m)
        }
    }

    fn accept(&mut self, now_s: Real, d_m: Real) -> Guarded {
        self.last_m = d_m;
        self.last_s = now_s;
        self.since_s = Real::NAN;
        self.folded = false;
        Guarded::Accepted(d_m)
    }
}

/// One sensor's reading after [`screen`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Screened {
    /// The distance the law shapes, m, if any.
    pub distance_m: Option<Real>,
    /// How the reading was used.
    pub status: SensorStatus,
}

impl Screened {
    const fn at(d: Real, status: SensorStatus) -> Screened {
        Screened {
            distance_m: Some(d),
            status,
        }
    }
    const fn none(status: SensorStatus) -> Screened {
        Screened {
            distance_m: None,
            status,
        }
    }
}

/// One sensor's reading through the range guard and the fault policy: the distance the
/// law shapes, if any, and how the reading was used; sets `stop` for a fault under
/// [`FaultPolicy::Stop`].
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn screen(
    settings: &Settings,
    mount: &SensorMount,
    guard: &mut Guard,
    now_s: Real,
    reading: Reading,
    partner_m: Real,
    speed_mps: Real,
    stop: &mut bool,
) -> Screened {
    let reading = match reading {
        Reading::Distance(d) => Reading::from_distance_m(d),
        other => other,
    };
    let raw_m = match reading {
        Reading::Distance(d) if d > mount.range_max_m => Real::INFINITY,
        Reading::Distance(d) => d,
        Reading::NoReturn => Real::INFINITY,
        Reading::Fault(kind) => {
            guard.forget();
            let status = SensorStatus::Fault(kind);
            return match settings.fault_policy {
                FaultPolicy::ObstacleAtMinRange => Screened::at(mount.range_min_m, status),
                FaultPolicy::Ignore => Screened::none(status),
                FaultPolicy::Stop => {
                    *stop = true;
                    Screened::none(status)
                }
            };
        }
    };
    let guarded = guard.apply(
        &settings.range_guard,
        now_s,
        raw_m,
        mount.range_min_m,
        partner_m,
        speed_mps,
    );
    let (d, status) = match guarded {
        Guarded::Accepted(d) if d == Real::INFINITY => {
            return Screened::none(SensorStatus::NoReturn);
        }
        Guarded::Accepted(d) if d < mount.range_min_m => {
            (mount.range_min_m, SensorStatus::ClampedToMin)
        }
        Guarded::Accepted(d) => (d, SensorStatus::Measured),
        Guarded::Held(d) => (d.max(mount.range_min_m), SensorStatus::Held),
        Guarded::FoldBack => (mount.range_min_m, SensorStatus::FoldBack),
        Guarded::Substituted(d) => (d.max(mount.range_min_m), SensorStatus::Substituted),
    };
    Screened::at(d, status)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: Real = 0.10;

    #[test]
    fn the_point_laws_guard_holds_a_jump_from_the_fold_as_any_other() {
        // Perception carries the wall for these laws: the guard's fold-back reading is off.
        let cfg = RangeGuard::POINT_LAW;
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.11, MIN, Real::INFINITY, 0.3);
        assert_eq!(
            g.apply(&cfg, 0.01, 0.40, MIN, Real::INFINITY, 0.3),
            Guarded::Held(0.11)
        );
        let mut g = Guard::new();
        let cfg = RangeGuard::DEFAULT;
        g.apply(&cfg, 0.0, 0.11, MIN, Real::INFINITY, 0.3);
        assert_eq!(
            g.apply(&cfg, 0.01, 0.40, MIN, Real::INFINITY, 0.3),
            Guarded::FoldBack
        );
    }

    #[test]
    fn a_dropout_is_held_then_accepted() {
        let cfg = RangeGuard::DEFAULT; // 1.5 m/s, 0.03 m margin, hold 0.2 s
        let mut g = Guard::new();
        assert_eq!(
            g.apply(&cfg, 0.0, 0.30, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.30)
        );
        // A lost sample reads as no return 38 ms later: implausible, held at 0.30 m.
        assert_eq!(
            g.apply(&cfg, 0.038, Real::INFINITY, MIN, Real::INFINITY, 0.3),
            Guarded::Held(0.30)
        );
        // The next good sample is accepted and ends the hold.
        assert_eq!(
            g.apply(&cfg, 0.076, 0.31, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.31)
        );
        // A wall that really ends: held for 0.2 s, then believed.
        assert_eq!(
            g.apply(&cfg, 0.1, Real::INFINITY, MIN, Real::INFINITY, 0.3),
            Guarded::Held(0.31)
        );
        assert_eq!(
            g.apply(&cfg, 0.3, Real::INFINITY, MIN, Real::INFINITY, 0.3),
            Guarded::Held(0.31)
        );
        assert_eq!(
            g.apply(&cfg, 0.31, Real::INFINITY, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(Real::INFINITY)
        );
    }

    #[test]
    fn plausible_changes_and_inward_jumps_pass_at_once() {
        let cfg = RangeGuard::DEFAULT;
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.30, MIN, Real::INFINITY, 0.3);
        // 0.3 + 1.5 * 0.04 + 0.03 = 0.39 m is the most that is plausible after 40 ms.
        assert_eq!(
            g.apply(&cfg, 0.04, 0.385, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.385)
        );
        assert_eq!(
            g.apply(&cfg, 0.05, 0.12, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.12)
        );
    }

    #[test]
    fn a_jump_from_the_fold_reads_near_until_it_comes_back() {
        let cfg = RangeGuard::DEFAULT; // fold band 0.03 m, fold hold 0.6 s
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.11, MIN, Real::INFINITY, 0.3);
        // Nearer than 0.10 m a Sharp sensor reads farther (0.01 / 0.04 = 0.25 m at 4 cm).
        assert_eq!(
            g.apply(&cfg, 0.04, 0.25, MIN, Real::INFINITY, 0.3),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 0.08, Real::INFINITY, MIN, Real::INFINITY, 0.3),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 0.2, 0.2, MIN, Real::INFINITY, 0.3),
            Guarded::FoldBack
        );
        // Moving back out, the reading passes the fold again: believed from there on.
        assert_eq!(
            g.apply(&cfg, 0.25, 0.105, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.105)
        );
        // A fold that never comes back (the wall really ended) is believed after the hold.
        g.apply(&cfg, 1.0, 0.11, MIN, Real::INFINITY, 0.3);
        assert_eq!(
            g.apply(&cfg, 1.04, 0.5, MIN, Real::INFINITY, 0.3),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 1.63, 0.5, MIN, Real::INFINITY, 0.3),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 1.65, 0.5, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.5)
        );
    }

    #[test]
    fn a_fold_is_held_over_at_most_its_distance_however_fast_the_robot() {
        // At 1.5 m/s (a wheelchair) the 0.3 m of `fold_hold_m` pass in 0.2 s, long before
        // the 0.6 s of `fold_hold_s`: a fast robot does not drive 0.9 m on a near reading.
        let cfg = RangeGuard::DEFAULT;
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.11, MIN, Real::INFINITY, 1.5);
        assert_eq!(
            g.apply(&cfg, 0.04, 0.4, MIN, Real::INFINITY, 1.5),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 0.23, 0.4, MIN, Real::INFINITY, 1.5),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 0.25, 0.4, MIN, Real::INFINITY, 1.5),
            Guarded::Accepted(0.4)
        );
        // At rest the distance never runs out; the time does.
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.11, MIN, Real::INFINITY, 0.0);
        assert_eq!(
            g.apply(&cfg, 0.04, 0.4, MIN, Real::INFINITY, 0.0),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 0.63, 0.4, MIN, Real::INFINITY, 0.0),
            Guarded::FoldBack
        );
        assert_eq!(
            g.apply(&cfg, 0.65, 0.4, MIN, Real::INFINITY, 0.0),
            Guarded::Accepted(0.4)
        );
    }

    #[test]
    fn a_jump_from_beside_a_wall_the_partner_still_sees_reads_near() {
        // The experiment's box: the left front sensor 0.147 m from the wall passes the
        // leading edge of a face 0.12 m nearer, 3 cm away, and reads 0.01 / 0.03 = 0.33 m;
        // the rear sensor, 8 cm behind, still reads the wall at 0.162 m.
        let cfg = RangeGuard::DEFAULT; // pair band 0.07 m, match 0.05 m
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.147, MIN, 0.162, 0.3);
        assert_eq!(
            g.apply(&cfg, 0.04, 0.33, MIN, 0.162, 0.3),
            Guarded::FoldBack
        );
        assert_eq!(g.apply(&cfg, 0.5, 0.30, MIN, 0.25, 0.3), Guarded::FoldBack);
        // The same jump with the rear sensor on no wall near (it reads 0.25 m, or nothing):
        // an opening or a wall turning away, held as any other jump.
        for partner in [0.25, Real::INFINITY] {
            let mut g = Guard::new();
            g.apply(&cfg, 0.0, 0.147, MIN, partner, 0.3);
            assert_eq!(
                g.apply(&cfg, 0.04, 0.33, MIN, partner, 0.3),
                Guarded::Held(0.147)
            );
        }
        // And from farther out than the pair band (0.18 m > 0.17 m), held as well.
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.18, MIN, 0.18, 0.3);
        assert_eq!(
            g.apply(&cfg, 0.04, 0.40, MIN, 0.18, 0.3),
            Guarded::Held(0.18)
        );
    }

    #[test]
    fn a_sensor_silent_beside_a_seen_wall_takes_its_partners_distance() {
        let cfg = RangeGuard::DEFAULT; // silent after 0.5 s while the partner is within 0.4 m
        let mut g = Guard::new();
        let inf = Real::INFINITY;
        // Silent from the start (a dead sensor) with the partner at 0.25 m.
        assert_eq!(
            g.apply(&cfg, 0.0, inf, MIN, 0.25, 0.3),
            Guarded::Accepted(inf)
        );
        assert_eq!(
            g.apply(&cfg, 0.49, inf, MIN, 0.25, 0.3),
            Guarded::Accepted(inf)
        );
        assert_eq!(
            g.apply(&cfg, 0.5, inf, MIN, 0.26, 0.3),
            Guarded::Substituted(0.26)
        );
        // It comes back: its own reading again.
        assert_eq!(
            g.apply(&cfg, 0.6, 0.27, MIN, 0.26, 0.3),
            Guarded::Accepted(0.27)
        );
        // A partner that also sees nothing near (an opening on that side) never substitutes.
        let mut g = Guard::new();
        assert_eq!(
            g.apply(&cfg, 0.0, inf, MIN, 0.6, 0.3),
            Guarded::Accepted(inf)
        );
        assert_eq!(
            g.apply(&cfg, 2.0, inf, MIN, inf, 0.3),
            Guarded::Accepted(inf)
        );
    }

    #[test]
    fn off_or_without_history_it_passes_everything() {
        let cfg = RangeGuard {
            enabled: false,
            ..RangeGuard::DEFAULT
        };
        let mut g = Guard::new();
        g.apply(&cfg, 0.0, 0.11, MIN, Real::INFINITY, 0.3);
        assert_eq!(
            g.apply(&cfg, 0.01, 0.7, MIN, Real::INFINITY, 0.3),
            Guarded::Accepted(0.7)
        );
        let mut g = Guard::new();
        assert_eq!(
            g.apply(
                &RangeGuard::DEFAULT,
                0.0,
                Real::INFINITY,
                MIN,
                Real::INFINITY,
                0.3
            ),
            Guarded::Accepted(Real::INFINITY)
        );
    }
}
