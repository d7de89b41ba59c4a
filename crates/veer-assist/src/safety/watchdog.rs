//! The operator command's watchdog: which command the law may use this cycle, and the
//! watchdog stop that follows a stale or lost command.
//!
//! Rules (each flagged in [`Active`]):
//! - a command with any non-finite field is replaced by the idle command
//!   ([`Active::OPERATOR_INVALID`]) and does not feed the watchdog;
//! - a command whose stamp is older than `watchdog_timeout_s`, or more than `clock_skew_s`
//!   in the future, is stale; so is the input when no valid, timely command has come for
//!   `watchdog_timeout_s`. Stale trips the watchdog stop;
//! - during the stop ([`Active::WATCHDOG`]) the operator is ignored and the assist brakes
//!   against the motion until at rest, then holds; it releases on the first fresh, valid
//!   command whose force is within `neutral_force_n` of zero;
//! - the watchdog starts with the stop on (power-up, [`Assist::new`](crate::Assist::new),
//!   [`Assist::reset`](crate::Assist::reset)): a controller that starts, or restarts, while
//!   the stick is held does not drive until that stick has been neutral once. Releasing
//!   needs a neutral command through [`Watchdog::gate`]; nothing else releases it.
use crate::real::Real;

use crate::operator::OperatorCommand;
use crate::settings::Settings;
use crate::status::Active;

/// Watchdog state: the time of the last valid, timely command and whether a stop is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Watchdog {
    last_fresh_s: Real,
    stopped: bool,
}

/// What the watchdog lets through this cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Gated {
    /// Operator steering to use, radians.
    pub steer_rad: Real,
    /// Operator force to use, newtons.
    pub force_n: Real,
    /// Whether the watchdog stop is in force.
    pub stop: bool,
}

impl Watchdog {
    /// No command seen yet: the stop is on until a fresh, valid, neutral command.
    pub(crate) const fn new() -> Watchdog {
        Watchdog {
            last_fresh_s: Real::NEG_INFINITY,
            stopped: true,
        }
    }

    /// One cycle at `now_s` with `cmd`; sets the flags it explains.
    pub(crate) fn gate(
        &mut self,
        settings: &Settings,
        now_s: Real,
        cmd: &OperatorCommand,
        active: &mut Active,
    ) -> Gated {
        let valid = cmd.steer_rad.is_finite() && cmd.force_n.is_finite();
        let timely = settings.command_is_fresh(now_s, cmd.stamp_s);
        active.set(Active::OPERATOR_INVALID, !valid);
        if valid && timely {
            self.last_fresh_s = now_s;
        }
        // A NaN age (a NaN clock) is stale too.
        let quiet_s = now_s - self.last_fresh_s;
        let silent = quiet_s.is_nan() || quiet_s > settings.watchdog_timeout_s;
        if !timely || silent {
            self.stopped = true;
        } else if self.stopped && valid && cmd.force_n.abs() <= settings.neutral_force_n {
            self.stopped = false;
        }
        active.set(Active::WATCHDOG, self.stopped);
        if self.stopped || !valid {
            Gated {
                steer_rad: 0.0,
                force_n: 0.0,
                stop: self.stopped,
            }
        } else {
            Gated {
                steer_rad: cmd.steer_rad,
                force_n: cmd.force_n,
                stop: false,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(force_n: Real, stamp_s: Real) -> OperatorCommand {
        OperatorCommand {
            steer_rad: 0.1,
            force_n,
            stamp_s,
        }
    }

    /// A watchdog that has seen one fresh neutral command at `now_s`, as after power-up.
    fn armed(now_s: Real) -> Watchdog {
        let mut w = Watchdog::new();
        let g = w.gate(
            &Settings::DEFAULT,
            now_s,
            &cmd(0.0, now_s),
            &mut Active::empty(),
        );
        assert!(!g.stop);
        w
    }

    #[test]
    fn it_starts_stopped_and_only_a_fresh_neutral_command_releases_it() {
        let s = Settings::DEFAULT;
        let mut w = Watchdog::new();
        // A stick held forward from the first cycle on, fresh every cycle: held.
        for k in 0..100 {
            let t = Real::from(k as u8) * 0.01;
            let mut a = Active::empty();
            let g = w.gate(&s, t, &cmd(0.54, t), &mut a);
            assert!(g.stop && g.force_n == 0.0 && g.steer_rad == 0.0, "{k}");
            assert!(a.contains(Active::WATCHDOG));
        }
        // Neutral, but stale, from the future or not finite: still held.
        assert!(w.gate(&s, 1.0, &cmd(0.0, 0.5), &mut Active::empty()).stop);
        assert!(w.gate(&s, 1.01, &cmd(0.0, 1.5), &mut Active::empty()).stop);
        let nan = OperatorCommand {
            steer_rad: Real::NAN,
            force_n: 0.0,
            stamp_s: 1.02,
        };
        assert!(w.gate(&s, 1.02, &nan, &mut Active::empty()).stop);
        // A force just outside the neutral band: held.
        assert!(
            w.gate(&s, 1.03, &cmd(0.051, 1.03), &mut Active::empty())
                .stop
        );
        // Fresh and neutral (the steering need not be centred): released, and the push
        // that follows drives.
        assert!(
            !w.gate(&s, 1.04, &cmd(-0.05, 1.04), &mut Active::empty())
                .stop
        );
        let mut a = Active::empty();
        let g = w.gate(&s, 1.05, &cmd(0.54, 1.05), &mut a);
        assert_eq!((g.stop, g.force_n, g.steer_rad), (false, 0.54, 0.1));
        assert!(!a.contains(Active::WATCHDOG));
    }

    #[test]
    fn a_stale_command_stops_until_a_fresh_neutral_one() {
        let s = Settings::DEFAULT;
        let mut w = armed(0.0);
        let mut a = Active::empty();
        assert_eq!(w.gate(&s, 0.0, &cmd(0.5, 0.0), &mut a).force_n, 0.5);
        // The same command 0.3 s later is stale: stop.
        let g = w.gate(&s, 0.3, &cmd(0.5, 0.0), &mut a);
        assert!(g.stop && g.force_n == 0.0 && a.contains(Active::WATCHDOG));
        // A fresh command that still pushes does not release the stop.
        assert!(w.gate(&s, 0.4, &cmd(0.5, 0.4), &mut a).stop);
        // A fresh neutral one does, and the next push goes through.
        assert!(!w.gate(&s, 0.5, &cmd(0.01, 0.5), &mut a).stop);
        let mut a = Active::empty();
        let g = w.gate(&s, 0.51, &cmd(0.5, 0.51), &mut a);
        assert_eq!((g.stop, g.force_n), (false, 0.5));
        assert!(!a.contains(Active::WATCHDOG));
    }

    #[test]
    fn invalid_commands_are_idle_and_starve_the_watchdog() {
        let s = Settings::DEFAULT;
        let mut w = armed(0.0);
        let mut a = Active::empty();
        w.gate(&s, 0.0, &cmd(0.5, 0.0), &mut a);
        let mut t = 0.0;
        // NaN steering with a valid force: idle, not half-trusted.
        let nan = OperatorCommand {
            steer_rad: Real::NAN,
            force_n: 0.5,
            stamp_s: 0.01,
        };
        let g = w.gate(&s, 0.01, &nan, &mut a);
        assert_eq!((g.steer_rad, g.force_n, g.stop), (0.0, 0.0, false));
        assert!(a.contains(Active::OPERATOR_INVALID));
        // A stream of them trips the watchdog once the timeout has passed.
        let mut stopped = false;
        while t < 0.3 && !stopped {
            t += 0.01;
            let nan = OperatorCommand { stamp_s: t, ..nan };
            stopped = w.gate(&s, t, &nan, &mut Active::empty()).stop;
        }
        assert!(stopped && t > 0.25 && t < 0.27, "{t}");
    }

    #[test]
    fn stamps_from_the_future_are_stale() {
        let s = Settings::DEFAULT;
        let mut w = armed(1.0);
        assert!(!w.gate(&s, 1.0, &cmd(0.5, 1.01), &mut Active::empty()).stop);
        assert!(w.gate(&s, 1.0, &cmd(0.5, 1.5), &mut Active::empty()).stop);
    }
}
