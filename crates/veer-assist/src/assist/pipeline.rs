//! One step of the assist as a pipeline of named stages, each a function over named
//! structs:
//!
//! 1. [`gate`]: the operator's command through the watchdog, the speed through the odometry
//!    check, the force within the drive limit ([`Gate`]);
//! 2. [`guard`]: each reading through the range guard and the fault policy, then the stop
//!    latch and the degraded mode ([`Screening`]; the contributions' distances and statuses);
//! 3. [`perceive`]: the guarded distances as beams and hits, and, for a law that reads
//!    points, perception's memory ([`Scene`]);
//! 4. [`decide`]: the law ([`Decision`]; the contributions' shares);
//! 5. [`limit`]: the authority cap, the reverse gate and the steering limit ([`Limited`]);
//! 6. [`brake`]: stops, the brake limit and the standstill hold ([`Braked`]).
use crate::real::Real;

use crate::law::decide::{Decide, Decision, Request};
use crate::law::paper::{Paper, Prepared};
use crate::law::path::PathCheck;
use crate::operator::OperatorCommand;
use crate::perception::beam::{Beam, Hit, RangeRate, Ray};
use crate::perception::memory::Memory;
use crate::perception::scene::Scene;
use crate::reading::{FaultKind, Reading};
use crate::safety::degraded::{Degraded, SensorHealth};
use crate::safety::guard::{Guard, Screened, screen};
use crate::safety::latch::{OdometryCheck, StopLatch};
use crate::safety::watchdog::Watchdog;
use crate::settings::Settings;
use crate::status::{Active, Contribution, SensorStatus};

/// `cos(10 deg)`: sensors whose beams differ by more are not partners for the silent-sensor
/// check of the range guard. Partners look the same way, so they see the same wall: beams
/// 15 degrees apart (a fan across the front) see a side wall and the open way ahead.
const PARTNER_COS: Real = 0.984_807_753_012_208_f64 as Real;

/// Each sensor's partners for the range guard's silent-sensor check: the other sensors on
/// its side whose beams look the same way (within 10 degrees, [`PARTNER_COS`]). They
/// depend on the mounts only, so they are worked out once, when the assist is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Partners<const N: usize> {
    /// Sensor `i`'s partners' indices in configuration order, then [`Partners::END`].
    of: [[u8; N]; N],
}

impl<const N: usize> Partners<N> {
    /// Marks the end of a sensor's partner list.
    const END: u8 = u8::MAX;

    /// The partners of `sensors` (in configuration order, `None` past the last one).
    pub(crate) fn new(sensors: &[Option<Prepared>; N]) -> Partners<N> {
        // Indices are stored in a byte, and one value marks the end.
        const { assert!(N < u8::MAX as usize, "Assist<N>: at most 254 sensors") };
        let mut of = [[Self::END; N]; N];
        for (i, (list, slot)) in of.iter_mut().zip(sensors.iter()).enumerate() {
            let Some(p) = slot else { break };
            let mut k = 0;
            for (j, other) in sensors.iter().enumerate() {
                let Some(o) = other else { break };
                // A partner is on the same side and looks the same way: a
                // forward-looking sensor's silence says nothing of the side wall.
                let (a, b) = (p.config.mount.beam_angle_rad, o.config.mount.beam_angle_rad);
                if j == i
                    || o.config.mount.side != p.config.mount.side
                    || crate::real::cos(a - b) < PARTNER_COS
                {
                    continue;
                }
                // `j < N < END`, so the cast keeps it.
                list[k] = j as u8;
                k += 1;
            }
        }
        Partners { of }
    }
}

/// The safety functions' memory and perception's, one per assist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct State<const N: usize> {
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
    pub(crate) const fn new() -> State<N> {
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

/// What one step gives: the command and its explanation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Outcome {
    /// Steering command, rad.
    pub steer_rad: Real,
    /// Drive force, N.
    pub force_n: Real,
    /// Correction after the authority cap, rad.
    pub correction_rad: Real,
    /// Braking applied, N.
    pub brake_n: Real,
    /// Limits and safety functions that were active.
    pub active: Active,
    /// veer's law's view of the path.
    pub path: Option<PathCheck>,
}

/// One step at `now_s`: the stages in order. Fills the first `len` contributions.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn cycle<const N: usize>(
    sensors: &[Option<Prepared>; N],
    partners: &Partners<N>,
    len: usize,
    settings: &Settings,
    state: &mut State<N>,
    now_s: Real,
    operator: &OperatorCommand,
    readings: &[Reading],
    speed_mps: Real,
    contributions: &mut [Contribution; N],
) -> Outcome {
    let mut active = Active::empty();
    let gate = gate(settings, state, now_s, operator, speed_mps, &mut active);
    let screening = guard(
        sensors,
        partners,
        settings,
        state,
        now_s,
        readings,
        &gate,
        contributions,
        &mut active,
    );
    let paper = Paper { sensors };
    let law = settings.law.decider(&paper);
    let mut beams = [None; N];
    let scene = perceive(
        law,
        sensors,
        len,
        settings,
        &mut state.memory,
        &mut state.rates,
        now_s,
        &gate,
        &screening,
        contributions,
        &mut beams,
    );
    // A law that reads no points gets the one empty scene, not a fresh one each step.
    let scene = scene.as_ref().unwrap_or(&NO_POINTS);
    let decision = decide(
        law,
        scene,
        settings,
        &gate,
        &screening,
        len,
        contributions,
        &mut active,
    );
    let limited = limit(settings, &gate, decision.correction_rad, &mut active);
    let braked = brake(settings, &gate, &screening, decision.brake_n, &mut active);
    state.memory.applied(limited.steer_rad);
    Outcome {
        steer_rad: limited.steer_rad,
        force_n: braked.force_n,
        correction_rad: limited.correction_rad,
        brake_n: braked.brake_n,
        active,
        path: decision.path,
    }
}

/// The operator's command and the speed the step works with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Gate {
    /// The operator's steering through the watchdog (not yet within the servo's travel),
    /// rad.
    pub steer_rad: Real,
    /// The operator's force through the watchdog, within the drive limit, N.
    pub force_op_n: Real,
    /// Whether the watchdog stop is in force.
    pub stop: bool,
    /// The odometry check's speed, m/s.
    pub speed_mps: Real,
    /// Whether the measured speed was invalid.
    pub speed_fault: bool,
}

/// Stage 1: the operator's command through the watchdog, the speed through the odometry
/// check.
#[inline(always)]
fn gate<const N: usize>(
    settings: &Settings,
    state: &mut State<N>,
    now_s: Real,
    operator: &OperatorCommand,
    speed_mps: Real,
    active: &mut Active,
) -> Gate {
    let limits = &settings.limits;
    let gated = state.watchdog.gate(settings, now_s, operator, active);
    let (speed, speed_fault) = state.odometry.update(settings, now_s, speed_mps);
    active.set(Active::SPEED_INVALID, speed_fault);
    let drive_max = limits.drive_force_max_n;
    active.set(Active::DRIVE_LIMIT, gated.force_n.abs() > drive_max);
    let force_op = gated.force_n.clamp(-drive_max, drive_max);
    Gate {
        steer_rad: gated.steer_rad,
        force_op_n: force_op,
        stop: gated.stop,
        speed_mps: speed,
        speed_fault,
    }
}

/// What the fail-safe layer made of the readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Screening<const N: usize> {
    /// Sensors whose reading is frozen (stuck).
    pub frozen: [bool; N],
    /// Whether a latched stop is in force.
    pub latched: bool,
    /// The operator's force within the drive limit and the degraded mode's, N.
    pub force_op_n: Real,
}

/// Stage 2: each reading through the range guard and the fault policy (its distance and
/// status written in place; entries at and beyond `len` are left as they are, documented
/// as unused), then the stop latch and the degraded mode.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn guard<const N: usize>(
    sensors: &[Option<Prepared>; N],
    partners: &Partners<N>,
    settings: &Settings,
    state: &mut State<N>,
    now_s: Real,
    readings: &[Reading],
    gate: &Gate,
    contributions: &mut [Contribution; N],
    active: &mut Active,
) -> Screening<N> {
    let (speed, speed_fault) = (gate.speed_mps, gate.speed_fault);
    let drive_max = settings.limits.drive_force_max_n;
    let force_op = gate.force_op_n;
    let mut fault_stop = false;
    // Each sensor's nearest partner reading, for the silent-sensor check.
    let mut partner_m = [Real::INFINITY; N];
    for ((pi, of), slot) in partner_m.iter_mut().zip(&partners.of).zip(sensors) {
        if slot.is_none() {
            break;
        }
        for &j in of.iter().take_while(|&&j| j != Partners::<N>::END) {
            let j = usize::from(j);
            if let (Some(&Reading::Distance(d)), Some(Some(o))) = (readings.get(j), sensors.get(j))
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
    let (mut held, mut silent, mut folded) = (false, false, false);
    for (i, (((slot, c), guard), health)) in sensors
        .iter()
        .zip(contributions.iter_mut())
        .zip(state.guards.iter_mut())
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
        let Screened { distance_m, status } = screen(
            settings,
            &p.config.mount,
            guard,
            now_s,
            reading,
            partner_m[i],
            speed,
            &mut fault_stop,
        );
        held |= matches!(status, SensorStatus::Held);
        silent |= matches!(status, SensorStatus::Substituted);
        folded |= matches!(status, SensorStatus::FoldBack);
        let raw_m = match reading {
            Reading::Distance(d) => d,
            _ => Real::NAN,
        };
        degraded_signal |= health.degraded(&settings.degraded, now_s, raw_m, status, moving);
        frozen[i] = health.frozen(&settings.degraded, now_s);
        c.distance_m = distance_m;
        c.status = status;
    }
    // The flags once for all sensors, as set per sensor.
    active.set(Active::RANGE_HELD, held);
    active.set(Active::SENSOR_SILENT, silent);
    active.set(Active::FOLD_BACK, folded);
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
    Screening {
        frozen,
        latched,
        force_op_n: force_op,
    }
}

/// The scene of a law that reads no points.
const NO_POINTS: Scene<'static> = Scene::without_points(&[]);

/// Stage 3: for a law that reads points, each sensor's guarded distance as a beam and, if
/// the law needs perception, as a hit in the rear-axle frame through perception's memory.
/// Without a measured speed the kept points cannot be moved with the robot: they are
/// forgotten (perception then knows only what its sensors see now). `None` for a law that
/// reads no points.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn perceive<'a, const N: usize>(
    law: &dyn Decide,
    sensors: &[Option<Prepared>; N],
    len: usize,
    settings: &Settings,
    memory: &'a mut Memory,
    rates: &mut [RangeRate; N],
    now_s: Real,
    gate: &Gate,
    screening: &Screening<N>,
    contributions: &[Contribution; N],
    beams: &'a mut [Option<Beam>; N],
) -> Option<Scene<'a>> {
    if gate.speed_fault {
        memory.forget();
    }
    if !law.reads_points() {
        return None;
    }
    // The perception: `lookahead`'s own, or its defaults on the baseline's body.
    let perception = law.perception();
    let rear_axle_m = perception.map_or(0.0, |l| l.rear_axle_m);
    // Only `ttc-brake` uses the measured range rate: the others skip its update.
    let rate_filter_s = law.range_rate_filter_s();
    let mut hits: [Option<Hit>; N] = [None; N];
    let mut rays = [Ray::NONE; N];
    for ((((((slot, c), hit), beam), &stuck), rate), ray) in sensors
        .iter()
        .zip(contributions.iter())
        .zip(&mut hits)
        .zip(beams.iter_mut())
        .zip(&screening.frozen)
        .zip(rates.iter_mut())
        .zip(&mut rays)
    {
        let Some(p) = slot else { break };
        let m = &p.config.mount;
        let (sin_b, cos_b) = (p.sin_beam, p.cos_beam);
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
    let n = len.min(N);
    let rays = &rays[..n];
    let speed = gate.speed_mps;
    let finite_speed = if speed.is_finite() { speed } else { 0.0 };
    let beams: &'a [Option<Beam>; N] = beams;
    let beams = &beams[..n];
    Some(match perception {
        Some(p) => Scene {
            beams,
            ..memory.perceive(&p, now_s, &hits[..n], rays, finite_speed)
        },
        None => Scene::without_points(beams),
    })
}

/// Stage 4: the law on the scene, with the operator's command within the servo's travel.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn decide<const N: usize>(
    law: &dyn Decide,
    scene: &Scene<'_>,
    settings: &Settings,
    gate: &Gate,
    screening: &Screening<N>,
    len: usize,
    contributions: &mut [Contribution; N],
    active: &mut Active,
) -> Decision {
    let limits = &settings.limits;
    let smax = limits.steer_max_rad;
    let speed = gate.speed_mps;
    let request = Request {
        steer_op_rad: gate.steer_rad.clamp(-smax, smax),
        force_op_n: screening.force_op_n,
        speed_mps: if speed.is_finite() { speed } else { 0.0 },
        steer_max_rad: smax,
        drive_max_n: limits.drive_force_max_n,
        brake_max_n: limits.brake_force_max_n,
        decel_mps2: settings.brake_decel_mps2,
    };
    let decision = law.decide(scene, &request, &mut contributions[..len.min(N)]);
    active.insert(decision.active);
    decision
}

/// The steering command after the limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limited {
    /// Steering command, rad, within the servo's travel.
    pub steer_rad: Real,
    /// The correction after the authority cap and the reverse gate, rad.
    pub correction_rad: Real,
}

/// Stage 5: the authority cap, the reverse gate and the steering limit.
#[inline(always)]
fn limit(settings: &Settings, gate: &Gate, correction: Real, active: &mut Active) -> Limited {
    let limits = &settings.limits;
    let speed = gate.speed_mps;
    let gated = gate;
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
    Limited {
        steer_rad,
        correction_rad: correction,
    }
}

/// The drive force after braking.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Braked {
    /// Drive force, N.
    pub force_n: Real,
    /// Braking applied, N, `>= 0`, against the motion.
    pub brake_n: Real,
}

/// Stage 6: a stop drops the operator's force and brakes with the full limit; otherwise
/// the law's braking within the brake limit, acting against the motion.
#[inline(always)]
fn brake<const N: usize>(
    settings: &Settings,
    gate: &Gate,
    screening: &Screening<N>,
    brake: Real,
    active: &mut Active,
) -> Braked {
    let limits = &settings.limits;
    let (gated, latched) = (gate, screening.latched);
    let (force_op, speed) = (screening.force_op_n, gate.speed_mps);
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
    Braked {
        force_n,
        brake_n: brake_applied,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::paper::SensorConfig;
    use crate::law::shaping::Shaping;
    use crate::mount::SensorMount;

    fn prepared(mount: SensorMount) -> Option<Prepared> {
        Some(Prepared::new(&SensorConfig {
            mount,
            steer: Shaping::Off,
            brake: Shaping::Off,
        }))
    }

    /// Sensor `i`'s partners, in order.
    fn of<const N: usize>(p: &Partners<N>, i: usize) -> &[u8] {
        let list = &p.of[i];
        let n = list
            .iter()
            .position(|&j| j == Partners::<N>::END)
            .unwrap_or(N);
        &list[..n]
    }

    #[test]
    fn partners_are_the_sides_other_sensors_looking_the_same_way() {
        let left_fan =
            SensorMount::left(0.12, 0.08).with_beam_angle_rad(75.0_f64.to_radians() as Real);
        let sensors = [
            prepared(SensorMount::left(0.1, 0.08)),
            prepared(SensorMount::left(-0.1, 0.08)),
            prepared(SensorMount::right(0.1, 0.08)),
            prepared(SensorMount::right(-0.1, 0.08)),
            // 15 degrees toward the front: it sees the way ahead, not the side wall.
            prepared(left_fan),
            prepared(SensorMount::left(0.0, 0.08)),
            None,
            None,
        ];
        let p = Partners::new(&sensors);
        assert_eq!(of(&p, 0), [1, 5]);
        assert_eq!(of(&p, 1), [0, 5]);
        assert_eq!(of(&p, 2), [3]);
        assert_eq!(of(&p, 3), [2]);
        assert!(of(&p, 4).is_empty());
        assert_eq!(of(&p, 5), [0, 1]);
        for i in 6..8 {
            assert!(of(&p, i).is_empty());
        }
    }
}
