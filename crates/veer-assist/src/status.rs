//! What one step did, as the output reports it: how each sensor's reading was used
//! ([`SensorStatus`], [`Contribution`]) and which limits and safety functions shaped the
//! command ([`Active`]). Shared by the fail-safe layer, the laws and the output.
use crate::real::Real;

use crate::reading::FaultKind;

/// How one sensor's reading was used this step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorStatus {
    /// A distance inside the valid window.
    Measured,
    /// A distance below the minimum range, used as the minimum range.
    ClampedToMin,
    /// An outward jump the robot's motion cannot explain (a lost sample): the last
    /// plausible distance was used ([`RangeGuard`](crate::RangeGuard)).
    Held,
    /// An outward jump from near the minimum range (IR fold-back): used as the minimum
    /// range.
    FoldBack,
    /// No return for too long while another sensor on the same side sees a wall (a dead
    /// sensor): that sensor's distance was used.
    Substituted,
    /// No return, or a distance beyond the maximum range: no contribution.
    NoReturn,
    /// A fault, handled by the fault policy.
    Fault(FaultKind),
}

impl SensorStatus {
    /// Kebab-case name (`"measured"`, `"no-return"`, `"fault"`, ...), as logs show it.
    pub const fn name(self) -> &'static str {
        match self {
            SensorStatus::Measured => "measured",
            SensorStatus::ClampedToMin => "clamped-to-min",
            SensorStatus::Held => "held",
            SensorStatus::FoldBack => "fold-back",
            SensorStatus::Substituted => "substituted",
            SensorStatus::NoReturn => "no-return",
            SensorStatus::Fault(_) => "fault",
        }
    }
}

/// One sensor's share of the command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// Signed steering contribution, radians, positive to the left: `+g` for a right sensor,
    /// `-g` for a left one (eq. 11), before the authority cap.
    pub steer_rad: Real,
    /// Braking contribution `h`, newtons, `>= 0` (eq. 12), before the brake limit.
    pub brake_n: Real,
    /// The distance used in the laws, metres, if any.
    pub distance_m: Option<Real>,
    /// How the reading was classified.
    pub status: SensorStatus,
}

impl Contribution {
    pub(crate) const NONE: Contribution = Contribution {
        steer_rad: 0.0,
        brake_n: 0.0,
        distance_m: None,
        status: SensorStatus::NoReturn,
    };
}

/// Which limits and safety functions shaped this step's command, as bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Active(u16);

impl Active {
    /// The steering command was clipped to `steer_max_rad`.
    pub const STEER_LIMIT: Active = Active(1);
    /// The correction was clipped to `correction_max_rad`.
    pub const CORRECTION_LIMIT: Active = Active(1 << 1);
    /// The operator's force was clipped to `drive_force_max_n`.
    pub const DRIVE_LIMIT: Active = Active(1 << 2);
    /// The braking sum was clipped to `brake_force_max_n`.
    pub const BRAKE_LIMIT: Active = Active(1 << 3);
    /// Braking was reduced near standstill so it would not drive the robot backward.
    pub const BRAKE_HOLD: Active = Active(1 << 4);
    /// The watchdog stop is in force: the operator's command went stale (or came from the
    /// future, or only invalid commands came for the timeout), or no fresh neutral command
    /// has come since the assist started ([`Assist::new`](crate::Assist::new), [`Assist::reset`](crate::Assist::reset)); the assist
    /// brakes to rest and holds until a fresh neutral command.
    pub const WATCHDOG: Active = Active(1 << 5);
    /// A latched stop is in force: a faulted reading under [`FaultPolicy::Stop`](crate::FaultPolicy::Stop), or invalid
    /// odometry; braking against the motion with the full brake limit.
    pub const FAULT_STOP: Active = Active(1 << 6);
    /// The operator command held a non-finite value: the idle command was used.
    pub const OPERATOR_INVALID: Active = Active(1 << 7);
    /// The odometry speed was not finite or beyond `speed_max_mps`: a fault (it latches a
    /// stop); the speed was estimated from the last valid one.
    pub const SPEED_INVALID: Active = Active(1 << 8);
    /// A reading was held by the range guard.
    pub const RANGE_HELD: Active = Active(1 << 9);
    /// A reading was taken as fold-back (near) by the range guard.
    pub const FOLD_BACK: Active = Active(1 << 10);
    /// A silent sensor read its side partner's distance (range guard).
    pub const SENSOR_SILENT: Active = Active(1 << 11);
    /// Reversing: the steering corrections were reduced or off.
    pub const REVERSE_GATE: Active = Active(1 << 12);
    /// The degraded mode limited the operator's force (a fault, silent, folded, frozen or
    /// flaky sensor, or invalid odometry, within the last `degraded.hold_s`).
    pub const DEGRADED: Active = Active(1 << 13);
    /// A point-based law (`lookahead` or a baseline) changed the operator's steering; for
    /// `lookahead`, the path it led to came within the margin of a seen wall.
    pub const PATH_STEER: Active = Active(1 << 14);
    /// A point-based law (`lookahead` or a baseline) braked; for `lookahead`, the free path
    /// was shorter than the stopping distance plus the headway.
    pub const PATH_BRAKE: Active = Active(1 << 15);

    /// Every flag with its name (kebab case, as logs and the browser page show them), in
    /// bit order.
    pub const NAMES: [(Active, &'static str); 16] = [
        (Active::STEER_LIMIT, "steer-limit"),
        (Active::CORRECTION_LIMIT, "correction-limit"),
        (Active::DRIVE_LIMIT, "drive-limit"),
        (Active::BRAKE_LIMIT, "brake-limit"),
        (Active::BRAKE_HOLD, "brake-hold"),
        (Active::WATCHDOG, "watchdog"),
        (Active::FAULT_STOP, "fault-stop"),
        (Active::OPERATOR_INVALID, "operator-invalid"),
        (Active::SPEED_INVALID, "speed-invalid"),
        (Active::RANGE_HELD, "range-held"),
        (Active::FOLD_BACK, "fold-back"),
        (Active::SENSOR_SILENT, "sensor-silent"),
        (Active::REVERSE_GATE, "reverse-gate"),
        (Active::DEGRADED, "degraded"),
        (Active::PATH_STEER, "path-steer"),
        (Active::PATH_BRAKE, "path-brake"),
    ];

    /// The names of the flags set, in bit order (the names of [`Active::NAMES`]).
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Active::NAMES
            .iter()
            .filter(move |(f, _)| self.contains(*f))
            .map(|(_, n)| *n)
    }

    /// No flag set.
    pub const fn empty() -> Active {
        Active(0)
    }
    /// Whether every flag of `other` is set.
    pub const fn contains(self, other: Active) -> bool {
        self.0 & other.0 == other.0
    }
    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// The raw bits.
    pub const fn bits(self) -> u16 {
        self.0
    }
    pub(crate) fn set(&mut self, flag: Active, on: bool) {
        if on {
            self.0 |= flag.0;
        }
    }
    /// Sets every flag of `other` too.
    pub(crate) fn insert(&mut self, other: Active) {
        self.0 |= other.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_flag_has_one_name_in_bit_order() {
        for (i, (flag, name)) in Active::NAMES.iter().enumerate() {
            assert_eq!(flag.bits(), 1 << i, "{name}");
            assert!(!name.is_empty() && name.bytes().all(|b| b.is_ascii_lowercase() || b == b'-'));
            assert_eq!(
                Active::NAMES.iter().filter(|(_, n)| n == name).count(),
                1,
                "{name}"
            );
        }
        assert_eq!(Active::NAMES.len(), u16::BITS as usize);
        let mut a = Active::empty();
        a.set(Active::WATCHDOG, true);
        a.set(Active::PATH_BRAKE, true);
        let mut names = a.names();
        assert_eq!(names.next(), Some("watchdog"));
        assert_eq!(names.next(), Some("path-brake"));
        assert_eq!(names.next(), None);
    }
}
