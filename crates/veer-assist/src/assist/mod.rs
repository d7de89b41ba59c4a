//! The assist: the operator's command plus a steering correction, less a braking force
//! (eq. 11-12), behind the fail-safe layer, one step at a time.
//!
//! [`Assist::step`] runs the [pipeline]: gate, guard, perceive, decide, limit,
//! brake. The assist keeps a small fixed state (the safety functions' memory and
//! perception's) and allocates nothing; it never panics and gives a finite, in-limit output
//! for any input, NaN and infinities included.
use crate::real::Real;

use crate::assist::output::AssistOutput;
use crate::assist::pipeline::{Outcome, Partners, State, cycle};
use crate::error::ConfigError;
use crate::law::paper::{Prepared, SensorConfig};
use crate::operator::OperatorCommand;
use crate::reading::Reading;
use crate::settings::Settings;
use crate::status::Contribution;

pub(crate) mod output;
pub(crate) mod pipeline;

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
/// [`Settings::neutral_force_n`]) has passed its watchdog ([`Active::WATCHDOG`](crate::Active::WATCHDOG) says so).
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
    /// The range guard's partner sets, from the mounts.
    partners: Partners<N>,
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
            *slot = Some(Prepared::new(s));
        }
        Ok(Assist {
            partners: Partners::new(&prepared),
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
    ///   kind [`FaultKind::Missing`](crate::FaultKind::Missing); extra ones are ignored.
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
        let o = self.compute(now_s, operator, readings, speed_mps, &mut contributions);
        AssistOutput {
            steer_rad: o.steer_rad,
            force_n: o.force_n,
            correction_rad: o.correction_rad,
            brake_n: o.brake_n,
            contributions,
            len: self.len,
            active: o.active,
            path: o.path,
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
        let o = self.compute(now_s, operator, readings, speed_mps, &mut out.contributions);
        out.path = o.path;
        out.steer_rad = o.steer_rad;
        out.force_n = o.force_n;
        out.correction_rad = o.correction_rad;
        out.brake_n = o.brake_n;
        out.len = self.len;
        out.active = o.active;
    }

    /// The pipeline on this assist's sensors, settings and state: fills the first `len`
    /// contributions.
    #[inline(always)]
    fn compute(
        &mut self,
        now_s: Real,
        operator: &OperatorCommand,
        readings: &[Reading],
        speed_mps: Real,
        contributions: &mut [Contribution; N],
    ) -> Outcome {
        let Assist {
            sensors,
            partners,
            settings,
            state,
            len,
        } = self;
        cycle(
            sensors,
            partners,
            *len,
            settings,
            state,
            now_s,
            operator,
            readings,
            speed_mps,
            contributions,
        )
    }
}
