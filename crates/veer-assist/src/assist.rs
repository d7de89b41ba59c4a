//! The assist law of eq. 11-12: the operator's command plus a steering correction, less a
//! braking force, from the side sensors' distances, behind the fail-safe layer (the
//! [watchdog](crate::watchdog), the [stop latch and odometry check](crate::latch) and the
//! [range guard](crate::guard)).
//!
//! The step keeps a small fixed state (those safety functions' memory) and allocates
//! nothing; it never panics and gives a finite, in-limit output for any input, NaN and
//! infinities included.
use crate::Real;

use crate::baseline::{Beam, Inputs, RangeRate, Verdict};
use crate::degraded::{Degraded, SensorHealth};
use crate::error::ConfigError;
use crate::fold::Ray;
use crate::guard::{Guard, Guarded};
use crate::latch::{OdometryCheck, StopLatch};
use crate::lookahead::{Hit, Lookahead, Memory, PathCheck, SEEN_POINTS};
use crate::mount::SensorMount;
use crate::operator::OperatorCommand;
use crate::reading::{FaultKind, Reading};
use crate::settings::{FaultPolicy, Law, Settings};
use crate::shaping::{RootPlan, Shaping, inv_root};
use crate::watchdog::Watchdog;

/// `cos(10 deg)`: sensors whose beams differ by more are not partners for the silent-sensor
/// check of the range guard. Partners look the same way, so they see the same wall: beams
/// 15 degrees apart (a fan across the front) see a side wall and the open way ahead.
const PARTNER_COS: Real = 0.984_807_753_012_208_f64 as Real;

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
    /// The watchdog stop is in force: the operator's command went stale (or came from the
    /// future, or only invalid commands came for the timeout), or no fresh neutral command
    /// has come since the assist started ([`Assist::new`], [`Assist::reset`]); the assist
    /// brakes to rest and holds until a fresh neutral command.
    pub const WATCHDOG: Active = Active(1 << 5);
    /// A latched stop is in force: a faulted reading under [`FaultPolicy::Stop`], or invalid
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
}

/// The command the assist emits, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssistOutput<const N: usize> {
    /// Steering command `delta` of eq. 11, radians, positive to the left, within
    /// `±steer_max_rad`.
    pub steer_rad: Real,
    /// Rear drive force `f_xr` of eq. 12, newtons, forward positive, within
    /// `±(drive_force_max_n + brake_force_max_n)`. The braking part acts against the
    /// motion (at rest, against the operator's push) and never drives the robot the other
    /// way; so the force exceeds `drive_force_max_n` only when it slows a reversing robot.
    pub force_n: Real,
    /// The correction added to the operator's steering after the authority cap, radians.
    pub correction_rad: Real,
    /// The braking force applied after the brake limit and standstill hold, newtons, `>= 0`,
    /// acting against the motion.
    pub brake_n: Real,
    /// Each sensor's contribution; entries at and beyond `len` are unused (whatever an
    /// earlier step left there).
    pub contributions: [Contribution; N],
    /// Number of sensors.
    pub len: usize,
    /// Limits and safety functions that were active.
    pub active: Active,
    /// The `lookahead` law's view of the path (`None` under the paper's law).
    pub path: Option<PathCheck>,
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
            path: None,
        }
    }

    /// The used part of `contributions` (never more than `N`, whatever `len` says).
    pub fn contributions(&self) -> &[Contribution] {
        &self.contributions[..self.len.min(N)]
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
    steer_inv_root_max: Real,
    brake_inv_root_max: Real,
    /// The root both laws share (same degree), so one root serves both.
    shared_root: Option<RootPlan>,
    /// Bit `j`: sensor `j` (below 64) is this one's partner for the silent-sensor check
    /// ([`partners`]).
    partners: u64,
}

/// Whether sensor `o` is a partner of sensor `p` for the silent-sensor check of the range
/// guard: on the same side and looking the same way (within 10 degrees), so a
/// forward-looking sensor's silence says nothing of the side wall.
fn partners(p: &SensorConfig, o: &SensorConfig) -> bool {
    let (a, b) = (p.mount.beam_angle_rad, o.mount.beam_angle_rad);
    o.mount.side == p.mount.side
        && crate::real::cos(a - b).partial_cmp(&PARTNER_COS) != Some(core::cmp::Ordering::Less)
}

/// The safety functions' memory, one per assist.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State<const N: usize> {
    watchdog: Watchdog,
    latch: StopLatch,
    odometry: OdometryCheck,
    guards: [Guard; N],
    degraded: Degraded,
    health: [SensorHealth; N],
    memory: Memory,
    rates: [RangeRate; N],
}

impl<const N: usize> State<N> {
    const fn new() -> State<N> {
        State {
            watchdog: Watchdog::new(),
            latch: StopLatch::new(),
            odometry: OdometryCheck::new(),
            guards: [Guard::new(); N],
            degraded: Degraded::new(),
            health: [SensorHealth::new(); N],
            memory: Memory::new(),
            rates: [RangeRate::new(); N],
        }
    }
}

/// A configuration that [`Assist::new`] accepts but that can stop the robot for good:
/// with every sensor at its minimum range (a wall close on both sides) the braking is at
/// least the operator's largest push, so the robot can never move there. Table 1 read in SI
/// units is such a configuration. `veer check` prints it as a warning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deadlock {
    /// Summed braking with every sensor at its minimum range, after the brake limit, N.
    pub brake_at_min_range_n: Real,
    /// The operator's largest force, `drive_force_max_n`, N.
    pub drive_force_max_n: Real,
}

impl core::fmt::Display for Deadlock {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "with every sensor at its minimum range the braking ({:.3} N) is at least the \
             operator's largest push ({:.3} N): the robot can deadlock between close walls",
            self.brake_at_min_range_n, self.drive_force_max_n
        )
    }
}

/// The assist for up to `N` sensors, validated and ready to step.
///
/// It keeps the memory of its safety functions (watchdog stop, stop latch, odometry
/// estimate, range guard), so [`Assist::step`] takes `&mut self`; [`Assist::reset`] forgets
/// it. Cloning copies that memory too.
///
/// It starts latched at rest: built or reset, it gives no drive force, and brakes a robot
/// that is already rolling to rest, until a fresh command with the force neutral (within
/// [`Settings::neutral_force_n`]) has passed its watchdog ([`Active::WATCHDOG`] says so).
///
/// # Example
/// ```
/// use veer_assist::{Active, Assist, OperatorCommand, Reading, preset};
/// let mut assist: Assist<4> = preset::PAPER_TABLE1.build().unwrap();
/// // Sensor order of the preset: left front, left rear, right front, right rear.
/// let readings = [Reading::NoReturn, Reading::NoReturn, Reading::Distance(0.15), Reading::NoReturn];
/// let push = |stamp_s| OperatorCommand { steer_rad: 0.0, force_n: 0.3, stamp_s };
/// // Started with the stick held forward: held, no drive force.
/// let held = assist.step(0.0, &push(0.0), &readings, 0.0);
/// assert!(held.force_n <= 0.0 && held.active.contains(Active::WATCHDOG));
/// // A neutral stick arms it; then the push drives, and the wall on the right steers left
/// // and brakes.
/// assist.step(0.01, &OperatorCommand::idle(0.01), &readings, 0.0);
/// let out = assist.step(0.02, &push(0.02), &readings, 0.4);
/// assert!(out.steer_rad > 0.0);
/// assert!(out.force_n < 0.3);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assist<const N: usize> {
    sensors: [Option<Prepared>; N],
    len: usize,
    settings: Settings,
    state: State<N>,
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
            let mut mask = 0;
            for (j, o) in sensors.iter().enumerate().take(64) {
                if j != index && partners(s, o) {
                    mask |= 1 << j;
                }
            }
            *slot = Some(Prepared {
                config: *s,
                steer_inv_root_max: max_root(&s.steer),
                brake_inv_root_max: max_root(&s.brake),
                shared_root,
                partners: mask,
            });
        }
        Ok(Assist {
            sensors: prepared,
            len: sensors.len(),
            settings,
            state: State::new(),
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

    /// Forgets the safety functions' memory: no latched stop, no range history, speed
    /// estimate zero, and the watchdog as at power-up: holding (no drive force, braking to
    /// rest) until a fresh neutral command. For a new run; a robot calls it only at
    /// power-up.
    pub fn reset(&mut self) {
        self.state = State::new();
    }

    /// The configuration's deadlock risk, if it has one (see [`Deadlock`]).
    pub fn deadlock(&self) -> Option<Deadlock> {
        let limits = &self.settings.limits;
        let brake: Real = self
            .sensors
            .iter()
            .flatten()
            .map(|p| {
                let m = &p.config.mount;
                p.config.brake.value(m.range_min_m, m.range_max_m)
            })
            .sum();
        let brake = brake.min(limits.brake_force_max_n);
        (brake >= limits.drive_force_max_n).then_some(Deadlock {
            brake_at_min_range_n: brake,
            drive_force_max_n: limits.drive_force_max_n,
        })
    }

    /// One control step.
    ///
    /// - `now_s`: the controller's clock, seconds; compared with `operator.stamp_s` by the
    ///   watchdog and used by the latch and the range guard.
    /// - `operator`: the operator's command (`delta_d`, `f_d` of eq. 11-12).
    /// - `readings`: one per sensor, in configuration order. Missing readings are faults of
    ///   kind [`FaultKind::Missing`]; extra ones are ignored.
    /// - `speed_mps`: the robot's forward speed `u_x` from odometry, for braking against
    ///   the motion; invalid values are a fault, never standstill.
    ///
    /// Returns the command and its explanation. Never panics; the command is finite and
    /// within the limits whatever the inputs.
    pub fn step(
        &mut self,
        now_s: Real,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: Real,
    ) -> AssistOutput<N> {
        // Built from a local array rather than through `step_into`: returning a filled
        // buffer cost a second copy of the whole output.
        let mut contributions = [Contribution::NONE; N];
        let (steer_rad, force_n, correction_rad, brake_n, active, path) =
            self.compute(now_s, operator, readings, speed_mps, &mut contributions);
        AssistOutput {
            steer_rad,
            force_n,
            correction_rad,
            brake_n,
            contributions,
            len: self.len,
            active,
            path,
        }
    }

    /// [`Assist::step`] writing into `out`, which is overwritten whole: for callers that
    /// keep one output buffer (a microcontroller's static, the simulator's observation)
    /// and would rather not move a few hundred bytes per step.
    pub fn step_into(
        &mut self,
        now_s: Real,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: Real,
        out: &mut AssistOutput<N>,
    ) {
        let (steer_rad, force_n, correction_rad, brake_n, active, path) =
            self.compute(now_s, operator, readings, speed_mps, &mut out.contributions);
        out.path = path;
        out.steer_rad = steer_rad;
        out.force_n = force_n;
        out.correction_rad = correction_rad;
        out.brake_n = brake_n;
        out.len = self.len;
        out.active = active;
    }

    /// The law behind the safety functions: fills the first `len` contributions and
    /// returns `(steer_rad, force_n, correction_rad, brake_n, active, path)`.
    #[inline(always)]
    fn compute(
        &mut self,
        now_s: Real,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: Real,
        contributions: &mut [Contribution; N],
    ) -> (Real, Real, Real, Real, Active, Option<PathCheck>) {
        let Assist {
            sensors,
            settings,
            state,
            len: self_len,
        } = self;
        let self_len = *self_len;
        let limits = &settings.limits;
        let mut active = Active::empty();

        // The operator's command through the watchdog, the speed through the odometry check.
        let gated = state.watchdog.gate(settings, now_s, operator, &mut active);
        let (speed, speed_fault) = state.odometry.update(settings, now_s, speed_mps);
        // Without a measured speed the lookahead law's kept points cannot be moved with the
        // robot: forget them (it then knows only what its sensors see now).
        if speed_fault {
            state.memory.forget();
        }
        active.set(Active::SPEED_INVALID, speed_fault);
        let drive_max = limits.drive_force_max_n;
        active.set(Active::DRIVE_LIMIT, gated.force_n.abs() > drive_max);
        let force_op = gated.force_n.clamp(-drive_max, drive_max);

        // Each sensor's contribution (eq. 11-12 with eq. 13-14 or 28-29), written in place;
        // entries at and beyond `len` are left as they are (documented as unused).
        let mut correction = 0.0;
        let mut brake = 0.0;
        let mut fault_stop = false;
        // Each sensor's nearest same-side partner reading, for the silent-sensor check.
        let mut partner_m = [Real::INFINITY; N];
        for (i, (pi, slot)) in partner_m.iter_mut().zip(sensors.iter()).enumerate() {
            let Some(p) = slot else { break };
            for (j, other) in sensors.iter().enumerate() {
                let Some(o) = other else { break };
                // Worked out once in `new` for the first 64 sensors.
                let partner = if j < 64 {
                    p.partners >> j & 1 == 1
                } else {
                    j != i && partners(&p.config, &o.config)
                };
                if !partner {
                    continue;
                }
                if let Some(&Reading::Distance(d)) = readings.get(j)
                    && d >= 0.0
                    && d <= o.config.mount.range_max_m
                {
                    *pi = pi.min(d);
                }
            }
        }
        let moving = speed.abs() > 0.05;
        // Sensors whose reading is frozen (stuck): the lookahead law leaves their hits out.
        let mut frozen = [false; N];
        let mut degraded_signal = speed_fault;
        // Each sensor's reading through its range guard, then the roots of the shaped laws
        // in a loop of their own: each root is a long chain of dependent multiplications,
        // and side by side the sensors' chains overlap (the same operations, the same bits).
        let mut guarded = [(None, SensorStatus::NoReturn); N];
        for (i, ((slot, guard), g)) in sensors
            .iter()
            .zip(state.guards.iter_mut())
            .zip(guarded.iter_mut())
            .enumerate()
        {
            let Some(p) = slot else { break };
            let reading = readings
                .get(i)
                .copied()
                .unwrap_or(Reading::Fault(FaultKind::Missing));
            *g = guarded_distance(
                settings,
                p,
                guard,
                now_s,
                reading,
                partner_m[i],
                speed,
                &mut fault_stop,
            );
        }
        let mut roots = [0.0; N];
        for ((slot, g), root) in sensors.iter().zip(&guarded).zip(roots.iter_mut()) {
            let Some(p) = slot else { break };
            if let (Some(plan), Some(d)) = (p.shared_root, g.0) {
                *root = plan.eval(d);
            }
        }
        for (i, ((slot, c), health)) in sensors
            .iter()
            .zip(contributions.iter_mut())
            .zip(state.health.iter_mut())
            .enumerate()
        {
            let Some(p) = slot else { break };
            let reading = readings
                .get(i)
                .copied()
                .unwrap_or(Reading::Fault(FaultKind::Missing));
            // Field by field: building a whole `Contribution` and copying it stalled on store
            // forwarding of its one-byte status, a third of the step's time.
            let (steer, brake_n, distance_m, status) = match guarded[i] {
                (Some(d), status) => law(p, d, roots[i], status),
                (None, status) => (0.0, 0.0, None, status),
            };
            active.set(Active::RANGE_HELD, status == SensorStatus::Held);
            active.set(Active::SENSOR_SILENT, status == SensorStatus::Substituted);
            let raw_m = match reading {
                Reading::Distance(d) => d,
                _ => Real::NAN,
            };
            degraded_signal |= health.degraded(&settings.degraded, now_s, raw_m, status, moving);
            frozen[i] = health.frozen(&settings.degraded, now_s);
            active.set(Active::FOLD_BACK, status == SensorStatus::FoldBack);
            correction += steer;
            brake += brake_n;
            c.steer_rad = steer;
            c.brake_n = brake_n;
            c.distance_m = distance_m;
            c.status = status;
        }
        let latched = state
            .latch
            .update(settings, now_s, fault_stop || speed_fault);
        active.set(Active::FAULT_STOP, latched);
        let degraded = state
            .degraded
            .update(&settings.degraded, now_s, degraded_signal);
        active.set(Active::DEGRADED, degraded);
        let slow_max = drive_max * settings.degraded.force_share;
        let force_op = if degraded {
            force_op.clamp(-slow_max, slow_max)
        } else {
            force_op
        };

        // A point-based law, if chosen: from the guarded distances, in place of the shaped
        // sums. Each sensor's guarded distance becomes a hit in the rear-axle frame.
        let mut path = None;
        if !settings.law.is_shaped() {
            // The perception: `lookahead`'s own, or its defaults on the baseline's body.
            let perception = match &settings.law {
                Law::Lookahead(l) => Some(*l),
                Law::Zones(z) => Some(Lookahead::DEFAULT.with_footprint(z.body)),
                Law::Barrier(b) => Some(Lookahead::DEFAULT.with_footprint(b.body)),
                Law::Window(w) => Some(Lookahead::DEFAULT.with_footprint(w.body)),
                Law::Shaped | Law::TtcBrake(_) => None,
            };
            let rear_axle_m = perception.map_or(0.0, |l| l.rear_axle_m);
            // Only `ttc-brake` uses the measured range rate: the others skip its update.
            let rate_filter_s = match &settings.law {
                Law::TtcBrake(t) => Some(t.rate_filter_s),
                _ => None,
            };
            let smax = limits.steer_max_rad;
            let mut hits: [Option<Hit>; N] = [None; N];
            let mut beams: [Option<Beam>; N] = [None; N];
            let mut rays = [Ray::NONE; N];
            for ((((((slot, c), hit), beam), &stuck), rate), ray) in sensors
                .iter()
                .zip(contributions.iter())
                .zip(&mut hits)
                .zip(&mut beams)
                .zip(&frozen)
                .zip(state.rates.iter_mut())
                .zip(&mut rays)
            {
                let Some(p) = slot else { break };
                let m = &p.config.mount;
                let (sin_b, cos_b) = (
                    crate::real::sin(m.beam_angle_rad),
                    crate::real::cos(m.beam_angle_rad),
                );
                let side = match m.side {
                    crate::mount::Side::Left => 1,
                    crate::mount::Side::Right => -1,
                };
                let side_looking = sin_b.abs() >= crate::real::consts::FRAC_1_SQRT_2;
                let fold_m = m.range_min_m + settings.range_guard.fold_band_m;
                *ray = Ray {
                    x: m.offset_m + rear_axle_m,
                    y: m.lateral_m,
                    ux: cos_b,
                    uy: sin_b,
                    // Walls are carried through fold-back only while the range guard acts.
                    fold_m: if settings.range_guard.enabled {
                        fold_m
                    } else {
                        Real::NEG_INFINITY
                    },
                    rate_mps: settings.range_guard.max_range_rate_mps,
                    noise_m: settings.range_guard.noise_margin_m,
                    side_looking,
                    side,
                };
                let distance = c.distance_m.filter(|_| !stuck);
                let range_rate_mps = rate_filter_s.map_or(0.0, |f| rate.update(f, now_s, distance));
                let Some(d) = distance else { continue };
                *beam = Some(Beam {
                    distance_m: d,
                    cos_beam: cos_b,
                    range_rate_mps,
                });
                *hit = Some(Hit {
                    x: m.offset_m + d * cos_b + rear_axle_m,
                    y: m.lateral_m + d * sin_b,
                    near_fold: d <= fold_m,
                    side_looking,
                    side,
                });
            }
            let n = self_len.min(N);
            let rays = &rays[..n];
            let steer_op = gated.steer_rad.clamp(-smax, smax);
            let finite_speed = if speed.is_finite() { speed } else { 0.0 };
            let verdict = match &settings.law {
                Law::Lookahead(law) => {
                    let d = state.memory.step(
                        law,
                        now_s,
                        &hits[..n],
                        rays,
                        steer_op,
                        speed,
                        smax,
                        settings.brake_decel_mps2,
                    );
                    path = Some(d.check);
                    Verdict {
                        steer_rad: d.steer_rad,
                        brake_n: d.brake_share * limits.brake_force_max_n,
                        responsible: d.responsible,
                    }
                }
                baseline => {
                    // The baselines see what `lookahead`'s perception sees (`ttc-brake`
                    // needs only the beams).
                    let mut points = [(0.0, 0.0, 0usize); SEEN_POINTS];
                    let seen_len = perception.map_or(0, |l| {
                        let seen = state
                            .memory
                            .perceive(&l, now_s, &hits[..n], rays, finite_speed);
                        state.memory.seen_points(&l, &seen, &mut points)
                    });
                    let inputs = Inputs {
                        points: &points[..seen_len],
                        beams: &beams[..n],
                        steer_op_rad: steer_op,
                        force_op_n: force_op,
                        speed_mps: finite_speed,
                        steer_max_rad: smax,
                        drive_max_n: drive_max,
                        brake_max_n: limits.brake_force_max_n,
                    };
                    match baseline {
                        Law::Zones(z) => z.decide(&inputs),
                        Law::TtcBrake(t) => t.decide(&inputs),
                        Law::Barrier(b) => b.decide(&inputs),
                        Law::Window(w) => w.decide(&inputs),
                        // Not reached (shaped laws are summed above, lookahead is the arm
                        // before); keeps the sums if it were.
                        Law::Shaped | Law::Lookahead(_) => Verdict {
                            steer_rad: steer_op + correction,
                            brake_n: brake,
                            responsible: None,
                        },
                    }
                }
            };
            correction = verdict.steer_rad - steer_op;
            brake = verdict.brake_n;
            for c in contributions.iter_mut().take(self_len) {
                c.steer_rad = 0.0;
                c.brake_n = 0.0;
            }
            if let Some(c) = verdict.responsible.and_then(|i| contributions.get_mut(i)) {
                c.steer_rad = correction;
                c.brake_n = brake;
            }
            active.set(Active::PATH_STEER, correction.abs() > 1e-12);
            active.set(Active::PATH_BRAKE, brake > 0.0);
        }

        // Authority cap, then the steering limit. Only saturated laws on both sides
        // (+inf and -inf) can make the sum NaN; they cancel, so use zero. Reversing, the
        // corrections are gated off (see `Settings::reverse_gate_mps`).
        let correction = if correction.is_nan() { 0.0 } else { correction };
        let cmax = limits.correction_max_rad;
        active.set(Active::CORRECTION_LIMIT, correction.abs() > cmax);
        // The gate scales the capped (finite) correction: an infinite sum times 0 is NaN.
        let share = settings.correction_share(speed);
        active.set(Active::REVERSE_GATE, share < 1.0);
        let correction = correction.clamp(-cmax, cmax) * share;
        // The operator's steering is limited to what the servo can do before the correction
        // is added (eq. 11's delta_d beyond the servo is not achievable), so a stick held
        // past the limit does not use up the assist's authority.
        let smax = limits.steer_max_rad;
        let steer_op = gated.steer_rad.clamp(-smax, smax);
        let steer_raw = steer_op + correction;
        active.set(
            Active::STEER_LIMIT,
            gated.steer_rad.abs() > smax || steer_raw.abs() > smax,
        );
        let steer_rad = steer_raw.clamp(-smax, smax);

        // Braking: a stop drops the operator's force and brakes with the full limit;
        // otherwise the summed braking of eq. 12, limited.
        let bmax = limits.brake_force_max_n;
        let (force_op, brake) = if gated.stop || latched {
            (0.0, bmax)
        } else {
            active.set(Active::BRAKE_LIMIT, brake > bmax);
            (force_op, brake.min(bmax))
        };
        // The brake first cancels the operator's push: fully when the push is along the
        // motion, and for a push against the motion (the operator braking) only as the robot
        // nears rest, where that push would start it the other way. What is left acts
        // against the motion and fades out below the fade speed, so braking stops and holds
        // the robot but never drives it the other way, even on a noisy speed near zero.
        let fade = (speed.abs() / settings.brake_fade_speed_mps).min(1.0);
        let motion = if speed > 0.0 {
            1.0
        } else if speed < 0.0 {
            -1.0
        } else {
            0.0
        };
        let push = if force_op > 0.0 {
            1.0
        } else if force_op < 0.0 {
            -1.0
        } else {
            0.0
        };
        let weight = if push * motion < 0.0 { 1.0 - fade } else { 1.0 };
        let cancel = brake.min(force_op.abs()) * weight;
        let against_motion = (brake - cancel) * fade;
        let brake_applied = cancel + against_motion;
        active.set(Active::BRAKE_HOLD, brake_applied < brake);
        let force_n = force_op - push * cancel - motion * against_motion;

        state.memory.applied(steer_rad);
        (steer_rad, force_n, correction, brake_applied, active, path)
    }
}

/// One sensor's reading after the range guard: the distance the laws take (`None`: no
/// contribution) and how the reading was used; sets `stop` for a fault under
/// [`FaultPolicy::Stop`].
#[inline]
#[allow(clippy::too_many_arguments)]
fn guarded_distance(
    settings: &Settings,
    p: &Prepared,
    guard: &mut Guard,
    now_s: Real,
    reading: Reading,
    partner_m: Real,
    speed_mps: Real,
    stop: &mut bool,
) -> (Option<Real>, SensorStatus) {
    let mount = &p.config.mount;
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
                FaultPolicy::ObstacleAtMinRange => (Some(mount.range_min_m), status),
                FaultPolicy::Ignore => (None, status),
                FaultPolicy::Stop => {
                    *stop = true;
                    (None, status)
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
    match guarded {
        Guarded::Accepted(d) if d == Real::INFINITY => (None, SensorStatus::NoReturn),
        Guarded::Accepted(d) if d < mount.range_min_m => {
            (Some(mount.range_min_m), SensorStatus::ClampedToMin)
        }
        Guarded::Accepted(d) => (Some(d), SensorStatus::Measured),
        Guarded::Held(d) => (Some(d.max(mount.range_min_m)), SensorStatus::Held),
        Guarded::FoldBack => (Some(mount.range_min_m), SensorStatus::FoldBack),
        Guarded::Substituted(d) => (Some(d.max(mount.range_min_m)), SensorStatus::Substituted),
    }
}

/// The shaping laws at distance `d` (within the sensor's window): `(signed g, h, d, status)`.
/// `root` is the shared root `RootPlan::eval(d)` when the sensor has one (unused without).
#[inline]
fn law(
    p: &Prepared,
    d: Real,
    root: Real,
    status: SensorStatus,
) -> (Real, Real, Option<Real>, SensorStatus) {
    let mount = &p.config.mount;
    let (g, h) = match p.shared_root {
        Some(_) => (
            p.config
                .steer
                .value_with_root(d, root, p.steer_inv_root_max),
            p.config
                .brake
                .value_with_root(d, root, p.brake_inv_root_max),
        ),
        None => (
            p.config.steer.value(d, mount.range_max_m),
            p.config.brake.value(d, mount.range_max_m),
        ),
    };
    (mount.side.steer_sign() * g, h, Some(d), status)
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
