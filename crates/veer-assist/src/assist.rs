//! The assist law of eq. 11-12: the operator's command plus a steering correction, less a
//! braking force, from the side sensors' distances.
//!
//! The step is a pure function of its inputs (`&self`): no state, no allocation, no panic,
//! and a finite, in-limit output for any input, NaN and infinities included.

use crate::error::{ConfigError, Problem};
use crate::mount::SensorMount;
use crate::operator::OperatorCommand;
use crate::reading::{FaultKind, Reading};
use crate::shaping::{RootPlan, Shaping, inv_root};

/// One sensor as the assist sees it: where it is and how its distance is shaped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// Pose and valid range.
    pub mount: SensorMount,
    /// `g` of eq. 11: steering away from this sensor's side, radians.
    pub steer: Shaping,
    /// `h` of eq. 12: braking force, newtons.
    pub brake: Shaping,
}

/// What the assist does with a faulted reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FaultPolicy {
    /// The sensor contributes nothing, as if it saw free space.
    Ignore,
    /// The sensor reads an obstacle at its minimum range: the strongest correction it can
    /// give. The default: a cheap IR sensor fails most often when something is too close.
    #[default]
    ObstacleAtMinRange,
    /// Drop the operator's force and brake with the full brake limit, until the fault clears.
    /// Steering corrections from the healthy sensors still apply.
    Stop,
}

/// Bounds on the command the assist emits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest steering command either way, radians (default 0.61 rad = 35 deg, a hobby
    /// servo's usual travel; the paper gives none).
    pub steer_max_rad: f64,
    /// Largest correction the assist may add to the operator's steering either way,
    /// radians (default: as `steer_max_rad`, full authority, as in the paper).
    pub correction_max_rad: f64,
    /// Largest operator drive force either way, newtons (default 0.6 N: just above the
    /// 0.54 N of eq. 31 at a 5 V stick).
    pub drive_force_max_n: f64,
    /// Largest total braking force the assist adds, newtons (default 1.0 N).
    pub brake_force_max_n: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            steer_max_rad: 0.61,
            correction_max_rad: 0.61,
            drive_force_max_n: 0.6,
            brake_force_max_n: 1.0,
        }
    }
}

/// Settings shared by all sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Output bounds.
    pub limits: Limits,
    /// What a faulted reading does.
    pub fault_policy: FaultPolicy,
    /// An operator command older than this, seconds, is replaced by zero steering and zero
    /// force (default 0.5 s).
    pub watchdog_timeout_s: f64,
    /// Below this forward speed, m/s, the part of the braking force that exceeds the
    /// operator's forward force fades out linearly to zero at standstill, so braking stops
    /// the robot and holds it but never drives it backward (default 0.02 m/s).
    pub brake_fade_speed_mps: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            limits: Limits::default(),
            fault_policy: FaultPolicy::default(),
            watchdog_timeout_s: 0.5,
            brake_fade_speed_mps: 0.02,
        }
    }
}

impl Settings {
    /// The watchdog's rule: whether a command stamped `stamp_s` still counts at `now_s`
    /// (its age, either way, within `watchdog_timeout_s`; a non-finite age never counts).
    /// For callers that bypass the assist but keep its rule, such as a driver with the
    /// assist switched off.
    pub fn command_is_fresh(&self, now_s: f64, stamp_s: f64) -> bool {
        let age_s = now_s - stamp_s;
        age_s.is_finite() && age_s.abs() <= self.watchdog_timeout_s
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        for (field, v) in [
            ("steer_max_rad", l.steer_max_rad),
            ("correction_max_rad", l.correction_max_rad),
            ("drive_force_max_n", l.drive_force_max_n),
            ("brake_force_max_n", l.brake_force_max_n),
            ("watchdog_timeout_s", self.watchdog_timeout_s),
            ("brake_fade_speed_mps", self.brake_fade_speed_mps),
        ] {
            let problem = if !v.is_finite() {
                Problem::NonFinite
            } else if v <= 0.0 {
                Problem::NotPositive
            } else {
                continue;
            };
            return Err(ConfigError::Setting { field, problem });
        }
        Ok(())
    }
}

/// How one sensor's reading was used this step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorStatus {
    /// A distance inside the valid window.
    Measured,
    /// A distance below the minimum range, used as the minimum range.
    ClampedToMin,
    /// No return, or a distance beyond the maximum range: no contribution.
    NoReturn,
    /// A fault, handled by the fault policy.
    Fault(FaultKind),
}

/// One sensor's share of the command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// Signed steering contribution, radians, positive to the left: `+g` for a right sensor,
    /// `-g` for a left one (eq. 11), before the authority cap.
    pub steer_rad: f64,
    /// Braking contribution `h`, newtons, `>= 0` (eq. 12), before the brake limit.
    pub brake_n: f64,
    /// The distance used in the laws, metres, if any.
    pub distance_m: Option<f64>,
    /// How the reading was classified.
    pub status: SensorStatus,
}

impl Contribution {
    const NONE: Contribution = Contribution {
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
    /// The operator command was stale: zero steering and force were used.
    pub const WATCHDOG: Active = Active(1 << 5);
    /// A fault with [`FaultPolicy::Stop`] commanded a stop.
    pub const FAULT_STOP: Active = Active(1 << 6);
    /// The operator command held a non-finite value, replaced by zero.
    pub const OPERATOR_INVALID: Active = Active(1 << 7);
    /// The speed given was not finite; standstill was assumed.
    pub const SPEED_INVALID: Active = Active(1 << 8);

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
    fn set(&mut self, flag: Active, on: bool) {
        if on {
            self.0 |= flag.0;
        }
    }
}

/// The command the assist emits, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssistOutput<const N: usize> {
    /// Steering command `delta` of eq. 11, radians, positive to the left, within
    /// `±steer_max_rad`.
    pub steer_rad: f64,
    /// Rear drive force `f_xr` of eq. 12, newtons, forward positive, within
    /// `[-(drive_force_max_n + brake_force_max_n), drive_force_max_n]`.
    pub force_n: f64,
    /// The correction added to the operator's steering after the authority cap, radians.
    pub correction_rad: f64,
    /// The braking force applied after the brake limit and standstill hold, newtons, `>= 0`.
    pub brake_n: f64,
    /// Each sensor's contribution; entries at and beyond `len` are unused (whatever an
    /// earlier step left there).
    pub contributions: [Contribution; N],
    /// Number of sensors.
    pub len: usize,
    /// Limits and safety functions that were active.
    pub active: Active,
}

impl<const N: usize> AssistOutput<N> {
    /// An output with no sensor and a zero command, to be filled by [`Assist::step_into`].
    pub const fn empty() -> AssistOutput<N> {
        AssistOutput {
            steer_rad: 0.0,
            force_n: 0.0,
            correction_rad: 0.0,
            brake_n: 0.0,
            contributions: [Contribution::NONE; N],
            len: 0,
            active: Active::empty(),
        }
    }

    /// The used part of `contributions`.
    pub fn contributions(&self) -> &[Contribution] {
        &self.contributions[..self.len]
    }
    /// Whether any sensor reading was faulted.
    pub fn any_fault(&self) -> bool {
        self.contributions()
            .iter()
            .any(|c| matches!(c.status, SensorStatus::Fault(_)))
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Prepared {
    config: SensorConfig,
    /// `d_max^(-1/n)` of the steering and braking laws, for the continuous root law.
    steer_inv_root_max: f64,
    brake_inv_root_max: f64,
    /// The root both laws share (same degree), so one root serves both.
    shared_root: Option<RootPlan>,
}

/// The assist for up to `N` sensors, validated and ready to step.
///
/// # Example
/// ```
/// use veer_assist::{Assist, OperatorCommand, Reading, preset};
/// let assist: Assist<4> = preset::paper_table1().build().unwrap();
/// let operator = OperatorCommand { steer_rad: 0.0, force_n: 0.3, stamp_s: 0.0 };
/// // Sensor order of the preset: left front, left rear, right front, right rear.
/// let readings = [Reading::NoReturn, Reading::NoReturn, Reading::Distance(0.15), Reading::NoReturn];
/// let out = assist.step(0.0, &operator, &readings, 0.4);
/// assert!(out.steer_rad > 0.0); // a wall on the right steers left
/// assert!(out.force_n < 0.3); // and brakes
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assist<const N: usize> {
    sensors: [Option<Prepared>; N],
    len: usize,
    settings: Settings,
}

impl<const N: usize> Assist<N> {
    /// Validates the sensors and settings and builds the assist.
    ///
    /// # Errors
    /// The first invalid value, as a [`ConfigError`] naming the sensor and field, or
    /// [`ConfigError::TooManySensors`] if there are more than `N`.
    pub fn new(sensors: &[SensorConfig], settings: Settings) -> Result<Self, ConfigError> {
        if sensors.len() > N {
            return Err(ConfigError::TooManySensors {
                given: sensors.len(),
                capacity: N,
            });
        }
        settings.validate()?;
        let mut prepared = [None; N];
        for (index, (slot, s)) in prepared.iter_mut().zip(sensors).enumerate() {
            s.mount.validate(index)?;
            s.steer.validate(index, "steer")?;
            s.brake.validate(index, "brake")?;
            let max_root = |law: &Shaping| {
                law.root_degree()
                    .map_or(0.0, |n| inv_root(s.mount.range_max_m, n))
            };
            let shared_root = match (s.steer.root_degree(), s.brake.root_degree()) {
                (Some(a), Some(b)) if a == b => Some(RootPlan::new(a)),
                _ => None,
            };
            *slot = Some(Prepared {
                config: *s,
                steer_inv_root_max: max_root(&s.steer),
                brake_inv_root_max: max_root(&s.brake),
                shared_root,
            });
        }
        Ok(Assist {
            sensors: prepared,
            len: sensors.len(),
            settings,
        })
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the assist has no sensor (it then passes the operator's command through,
    /// clamped to the limits).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The settings in force.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Sensor `index`'s configuration.
    pub fn sensor(&self, index: usize) -> Option<&SensorConfig> {
        self.sensors.get(index)?.as_ref().map(|p| &p.config)
    }

    /// One control step.
    ///
    /// - `now_s`: the controller's clock, seconds; compared with `operator.stamp_s` by the
    ///   watchdog.
    /// - `operator`: the operator's command (`delta_d`, `f_d` of eq. 11-12).
    /// - `readings`: one per sensor, in configuration order. Missing readings are faults of
    ///   kind [`FaultKind::Missing`]; extra ones are ignored.
    /// - `speed_mps`: the robot's forward speed `u_x`, for the standstill hold of braking.
    ///
    /// Returns the command and its explanation. Never panics; the command is finite and
    /// within the limits whatever the inputs.
    pub fn step(
        &self,
        now_s: f64,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: f64,
    ) -> AssistOutput<N> {
        // Built from a local array rather than through `step_into`: returning a filled
        // buffer cost a second copy of the whole output.
        let mut contributions = [Contribution::NONE; N];
        let (steer_rad, force_n, correction_rad, brake_n, active) =
            self.compute(now_s, operator, readings, speed_mps, &mut contributions);
        AssistOutput {
            steer_rad,
            force_n,
            correction_rad,
            brake_n,
            contributions,
            len: self.len,
            active,
        }
    }

    /// [`Assist::step`] writing into `out`, which is overwritten whole: for callers that
    /// keep one output buffer (a microcontroller's static, the simulator's observation)
    /// and would rather not move a few hundred bytes per step.
    pub fn step_into(
        &self,
        now_s: f64,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: f64,
        out: &mut AssistOutput<N>,
    ) {
        let (steer_rad, force_n, correction_rad, brake_n, active) =
            self.compute(now_s, operator, readings, speed_mps, &mut out.contributions);
        out.steer_rad = steer_rad;
        out.force_n = force_n;
        out.correction_rad = correction_rad;
        out.brake_n = brake_n;
        out.len = self.len;
        out.active = active;
    }

    /// The law itself: fills the first `len` contributions and returns
    /// `(steer_rad, force_n, correction_rad, brake_n, active)`.
    #[inline(always)]
    fn compute(
        &self,
        now_s: f64,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: f64,
        contributions: &mut [Contribution; N],
    ) -> (f64, f64, f64, f64, Active) {
        let limits = &self.settings.limits;
        let mut active = Active::empty();

        // Operator command, guarded by the watchdog.
        let fresh = self.settings.command_is_fresh(now_s, operator.stamp_s);
        active.set(Active::WATCHDOG, !fresh);
        let (mut steer_op, mut force_op) = if fresh {
            (operator.steer_rad, operator.force_n)
        } else {
            (0.0, 0.0)
        };
        if !steer_op.is_finite() || !force_op.is_finite() {
            active.set(Active::OPERATOR_INVALID, true);
            steer_op = if steer_op.is_finite() { steer_op } else { 0.0 };
            force_op = if force_op.is_finite() { force_op } else { 0.0 };
        }
        let drive_max = limits.drive_force_max_n;
        active.set(Active::DRIVE_LIMIT, force_op.abs() > drive_max);
        let force_op = force_op.clamp(-drive_max, drive_max);

        // Each sensor's contribution (eq. 11-12 with eq. 13-14 or 28-29), written in place;
        // entries at and beyond `len` are left as they are (documented as unused).
        let mut correction = 0.0;
        let mut brake = 0.0;
        let mut stop = false;
        for (i, (slot, c)) in self
            .sensors
            .iter()
            .zip(contributions.iter_mut())
            .enumerate()
        {
            let Some(p) = slot else { break };
            let reading = readings
                .get(i)
                .copied()
                .unwrap_or(Reading::Fault(FaultKind::Missing));
            // Field by field: building a whole `Contribution` and copying it stalled on store
            // forwarding of its one-byte status, a third of the step's time.
            let (steer, brake_n, distance_m, status) = self.contribution(p, reading, &mut stop);
            correction += steer;
            brake += brake_n;
            c.steer_rad = steer;
            c.brake_n = brake_n;
            c.distance_m = distance_m;
            c.status = status;
        }

        // Authority cap, then the steering limit. Only saturated laws on both sides
        // (+inf and -inf) can make the sum NaN; they cancel, so use zero.
        let correction = if correction.is_nan() { 0.0 } else { correction };
        let cmax = limits.correction_max_rad;
        active.set(Active::CORRECTION_LIMIT, correction.abs() > cmax);
        let correction = correction.clamp(-cmax, cmax);
        let steer_raw = steer_op + correction;
        let smax = limits.steer_max_rad;
        active.set(Active::STEER_LIMIT, steer_raw.abs() > smax);
        let steer_rad = steer_raw.clamp(-smax, smax);

        // Braking: limited, and faded near standstill so it never reverses the robot.
        let force_op = if stop {
            active.set(Active::FAULT_STOP, true);
            brake = limits.brake_force_max_n;
            0.0
        } else {
            force_op
        };
        let bmax = limits.brake_force_max_n;
        active.set(Active::BRAKE_LIMIT, brake > bmax);
        let brake = brake.min(bmax);
        let speed = if speed_mps.is_finite() {
            speed_mps
        } else {
            active.set(Active::SPEED_INVALID, true);
            0.0
        };
        // The part of the brake that cancels the operator's forward push always applies;
        // the rest (which would push backward at rest) scales with speed / fade speed.
        let cancel = brake.min(force_op.max(0.0));
        let fade = (speed / self.settings.brake_fade_speed_mps).clamp(0.0, 1.0);
        let brake_applied = cancel + (brake - cancel) * fade;
        active.set(Active::BRAKE_HOLD, brake_applied < brake);
        let force_n = force_op - brake_applied;

        (steer_rad, force_n, correction, brake_applied, active)
    }

    /// One sensor's contribution; sets `stop` for a fault under [`FaultPolicy::Stop`].
    #[inline]
    fn contribution(
        &self,
        p: &Prepared,
        reading: Reading,
        stop: &mut bool,
    ) -> (f64, f64, Option<f64>, SensorStatus) {
        let mount = &p.config.mount;
        let reading = match reading {
            Reading::Distance(d) => Reading::from_distance_m(d),
            other => other,
        };
        let (d, status) = match reading {
            Reading::Distance(d) if d > mount.range_max_m => {
                return (0.0, 0.0, None, SensorStatus::NoReturn);
            }
            Reading::Distance(d) if d < mount.range_min_m => {
                (mount.range_min_m, SensorStatus::ClampedToMin)
            }
            Reading::Distance(d) => (d, SensorStatus::Measured),
            Reading::NoReturn => return (0.0, 0.0, None, SensorStatus::NoReturn),
            Reading::Fault(kind) => {
                let status = SensorStatus::Fault(kind);
                match self.settings.fault_policy {
                    FaultPolicy::ObstacleAtMinRange => (mount.range_min_m, status),
                    FaultPolicy::Ignore => {
                        return (0.0, 0.0, None, status);
                    }
                    FaultPolicy::Stop => {
                        *stop = true;
                        return (0.0, 0.0, None, status);
                    }
                }
            }
        };
        let (g, h) = match p.shared_root {
            Some(plan) => {
                let r = plan.eval(d);
                (
                    p.config.steer.value_with_root(d, r, p.steer_inv_root_max),
                    p.config.brake.value_with_root(d, r, p.brake_inv_root_max),
                )
            }
            None => (
                p.config.steer.value(d, mount.range_max_m),
                p.config.brake.value(d, mount.range_max_m),
            ),
        };
        (mount.side.steer_sign() * g, h, Some(d), status)
    }
}
