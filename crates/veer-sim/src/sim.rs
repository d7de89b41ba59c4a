//! The closed loop: world, robot, sensors, the assist of `veer-assist`, and a fixed-step
//! physics loop, behind `reset(seed)` and `step(command)`.
//!
//! Rates: physics (RK4, default 1 ms), control (the assist and the operator, default
//! 10 ms) and each sensor's own update period are separate; the control period must be a
//! whole number of physics steps.
//!
//! The assist runs through the `veer_assist::hal` traits ([`Assist::run_cycle`]), so the
//! controller code and its calling sequence are the ones a robot would run.

use crate::geometry::{OrientedRect, PreparedRect, Vec2, World};
use crate::lidar::LidarState;
use crate::odometry::OdometryState;
use crate::robot::Robot;
use crate::sensor::SensorState;
use crate::vehicle::{
    RobotKind, SteeringActuator, VehicleInput, VehicleModel, VehicleState, differential,
};
use core::convert::Infallible;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use veer_assist::hal::{Actuators, ErrorType, Odometry, OperatorInput, RangeSensors};
use veer_assist::scan::{LaserScanner, Sectors, WithScan};
use veer_assist::{Assist, AssistOutput, OperatorCommand, Reading};

/// Most sensors a simulated robot may carry (the assist's fixed capacity).
pub const MAX_SENSORS: usize = 16;

/// The assist as the simulator runs it.
pub type SimAssist = Assist<MAX_SENSORS>;

/// A pose in the world frame. In a file every key is optional (0 if left out).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Pose {
    /// Centre of gravity `x`, m.
    pub x_m: f64,
    /// Centre of gravity `y`, m.
    pub y_m: f64,
    /// Heading, rad, counter-clockwise from world `+x`.
    pub heading_rad: f64,
}

/// An axis-aligned goal region in the world frame, reached when the centre of gravity is
/// inside it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// Lower-left corner `[x, y]`, m.
    pub min_m: [f64; 2],
    /// Upper-right corner `[x, y]`, m.
    pub max_m: [f64; 2],
}

impl Goal {
    /// Whether the point is inside (edges included).
    pub fn contains(&self, x_m: f64, y_m: f64) -> bool {
        (self.min_m[0]..=self.max_m[0]).contains(&x_m)
            && (self.min_m[1]..=self.max_m[1]).contains(&y_m)
    }
}

/// What happens at the first contact with the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ContactMode {
    /// The run ends (default).
    #[default]
    End,
    /// The robot stops just short of the contact and the run goes on.
    Stop,
}

/// Step sizes and run length.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Timing {
    /// Physics step, s (RK4). Default 0.001.
    pub physics_dt_s: f64,
    /// Control period, s: the assist and the operator run once per period. A whole number
    /// of physics steps. Default 0.01 (100 Hz).
    pub control_dt_s: f64,
    /// Longest run, s. Default 30.
    pub duration_s: f64,
    /// Each control cycle runs late by a uniform draw in `[0, control_late_max_s]`, s,
    /// rounded to physics steps (a loop that misses its deadline; fault injection).
    /// Default 0.
    pub control_late_max_s: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Timing {
            physics_dt_s: 0.001,
            control_dt_s: 0.01,
            duration_s: 30.0,
            control_late_max_s: 0.0,
        }
    }
}

impl Timing {
    /// Physics steps per control period.
    pub fn substeps(&self) -> usize {
        ((self.control_dt_s / self.physics_dt_s).round() as usize).max(1)
    }
}

/// Everything a run needs except the operator.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The robot.
    pub robot: Robot,
    /// Static geometry.
    pub world: World,
    /// The assist; `None` drives the operator's command straight to the robot.
    pub assist: Option<SimAssist>,
    /// Start pose (at rest).
    pub start: Pose,
    /// Goal region, if any.
    pub goal: Option<Goal>,
    /// Rates and duration.
    pub timing: Timing,
    /// What a contact does.
    pub contact: ContactMode,
    /// Track the clearance to the world at each control step (costs a distance query).
    pub track_clearance: bool,
}

impl Setup {
    /// Whether the robot's footprint, carried straight ahead from the start pose, reaches
    /// the goal (or 20 m, with no goal) without touching the world: a course the on/off
    /// operator can finish without any steering. Swept in 1 cm steps.
    pub fn straight_line_clear(&self) -> bool {
        self.clear_along(self.start.heading_rad)
    }

    /// Whether the course runs straight from the start to the goal: the footprint carried
    /// from the start position, at the start heading or along the centre line `path_m`
    /// where the start lies beside it, reaches the goal without touching the world.
    ///
    /// A start angled toward a wall on purpose (the Fig. 2 case, an initial deviation for
    /// the assist to correct) does not make a straight corridor "blocked": the heading an
    /// operator who never steers needs is the corridor's, which side sensors can bring the
    /// robot to. A jog, a corner or a box across the centre line's direction still blocks.
    /// With fewer than two distinct path points only the start heading is tried.
    pub fn straight_line_clear_on(&self, path_m: &[[f64; 2]]) -> bool {
        self.straight_line_clear()
            || path_heading_near(path_m, self.start.x_m, self.start.y_m)
                .is_some_and(|h| self.clear_along(h))
    }

    fn clear_along(&self, h: f64) -> bool {
        let f = &self.robot.footprint;
        let (x0, y0) = (self.start.x_m, self.start.y_m);
        let (sin, cos) = h.sin_cos();
        let mut d = 0.0;
        while d <= 20.0 {
            let (x, y) = (x0 + d * cos, y0 + d * sin);
            if self.goal.is_some_and(|g| g.contains(x, y)) {
                return true;
            }
            let rect = OrientedRect::from_pose(
                x,
                y,
                h,
                f.centre_offset_m,
                f.length_m / 2.0,
                f.width_m / 2.0,
            );
            if self.world.rect_contact(&rect).is_some() {
                return false;
            }
            d += 0.01;
        }
        self.goal.is_none()
    }
}

/// The heading, rad, of the segment of `path_m` nearest to `(x, y)` (the first of equals),
/// or `None` without a segment of non-zero length.
fn path_heading_near(path_m: &[[f64; 2]], x: f64, y: f64) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for w in path_m.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        if len2 <= 1e-18 {
            continue;
        }
        let t = (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0);
        let d2 = (x - a[0] - t * dx).powi(2) + (y - a[1] - t * dy).powi(2);
        if best.is_none_or(|(bd, _)| d2 < bd) {
            best = Some((d2, dy.atan2(dx)));
        }
    }
    best.map(|(_, h)| h)
}

/// The first contact of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Contact {
    /// Time of the physics step at which the footprint first touched, s.
    pub t_s: f64,
    /// A point of the contact, world frame, m.
    pub point_m: [f64; 2],
}

/// What can be observed after a step.
#[derive(Clone, Debug)]
pub struct Observation {
    /// Simulation time, s.
    pub t_s: f64,
    /// Pose and body velocities.
    pub state: VehicleState,
    /// Actual front wheel angle after the servo, rad.
    pub wheel_angle_rad: f64,
    /// The operator's command of the last step.
    pub operator: OperatorCommand,
    /// The speed odometry reported to the controller in the last step, m/s.
    pub odometry_mps: f64,
    /// Steering command sent to the servo in the last step, rad (the assist's output, or
    /// the operator's with the assist off).
    pub steer_rad: f64,
    /// Drive force applied in the last step, N.
    pub force_n: f64,
    /// The readings the controller saw in the last step, in sensor order.
    pub readings: [Reading; MAX_SENSORS],
    /// Number of sensors.
    pub n_sensors: usize,
    /// The assist's explanation of the last step, if the assist is on.
    pub assist: Option<AssistOutput<MAX_SENSORS>>,
    /// The first contact so far.
    pub contact: Option<Contact>,
    /// Whether the robot touched the world during the last step.
    pub touching: bool,
    /// Whether the centre of gravity is in the goal region now.
    pub in_goal: bool,
    /// First time the goal was reached, s.
    pub goal_time_s: Option<f64>,
    /// Smallest clearance to the world seen so far, m (if tracked).
    pub min_clearance_m: f64,
    /// Whether the run is over (contact in `End` mode, goal reached, or time up).
    pub done: bool,
}

impl Observation {
    /// The used part of `readings`.
    pub fn readings(&self) -> &[Reading] {
        &self.readings[..self.n_sensors]
    }
}

/// Mixed into the seed for the fault stream (`Simulator::fault_rng`): any fixed value
/// apart from 0 serves; this one is the 64-bit golden ratio.
const FAULT_STREAM: u64 = 0x9e37_79b9_7f4a_7c15;

/// The simulator.
#[derive(Clone, Debug)]
pub struct Simulator {
    setup: Setup,
    model: VehicleModel,
    actuator: SteeringActuator,
    sensors: Vec<SensorState>,
    /// The robot's laser scanner, if it has one whose sectors the assist accepts: the
    /// sectors and the scanner's state. Its sectors are the last sensors; the IR sensors
    /// come first ([`Simulator::ir_sensors`]).
    lidar: Option<(Sectors, LidarState)>,
    odometry: OdometryState,
    /// Sensor noise, update jitter and odometry noise.
    rng: Pcg64Mcg,
    /// Injected faults' draws (dropouts, stuck onsets, late control cycles), apart from
    /// `rng` so that a faulted run shares every other draw with the same seed's run
    /// without the fault.
    fault_rng: Pcg64Mcg,
    state: VehicleState,
    step_count: u64,
    physics_steps: u64,
    /// RK4 steps per physics step ([`integration_steps`]).
    integration_steps: usize,
    /// Physics steps per control period ([`Timing::substeps`]).
    substeps: usize,
    /// Why the current run has no result, once it has none.
    failure: Option<SimFailure>,
    obs: Observation,
}

// The simulator as the assist's hardware: the hal traits over borrowed parts. None of
// them fails: the simulated faults arrive as the readings and speeds a failing part gives.
struct SensorBus<'a>(&'a [SensorState]);
impl ErrorType for SensorBus<'_> {
    type Error = Infallible;
}
impl RangeSensors for SensorBus<'_> {
    fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), Infallible> {
        for (i, r) in out.iter_mut().enumerate() {
            *r = self
                .0
                .get(i)
                .map_or(Reading::NoReturn, SensorState::reading);
        }
        Ok(())
    }
}
struct ScanBus<'a>(&'a LidarState);
impl ErrorType for ScanBus<'_> {
    type Error = Infallible;
}
impl LaserScanner for ScanBus<'_> {
    fn read_scan(&mut self, ranges: &mut [f64]) -> Result<(), Infallible> {
        for (r, &s) in ranges.iter_mut().zip(self.0.ranges()) {
            *r = s;
        }
        Ok(())
    }
}

/// One control cycle of `assist` on the simulated hardware: the IR sensors `sensors`, and
/// the scanner's sectors after them if there is a scanner.
#[allow(clippy::too_many_arguments)]
fn run_assist(
    assist: &mut SimAssist,
    now_s: f64,
    sensors: &[SensorState],
    lidar: Option<&(Sectors, LidarState)>,
    command: OperatorCommand,
    odometry_mps: f64,
    drive: &mut Drive,
    out: &mut AssistOutput<MAX_SENSORS>,
) {
    let (stick, encoders) = (&mut Stick(command), &mut Encoders(odometry_mps));
    let Ok(_) = match lidar {
        None => assist.run_cycle(now_s, &mut SensorBus(sensors), stick, encoders, drive, out),
        Some((sectors, state)) => {
            let ir = sensors.len().saturating_sub(sectors.len());
            let mut bus = WithScan {
                ranges: SensorBus(&sensors[..ir]),
                scanner: ScanBus(state),
                sectors,
            };
            assist.run_cycle(now_s, &mut bus, stick, encoders, drive, out)
        }
    };
}

struct Stick(OperatorCommand);
impl ErrorType for Stick {
    type Error = Infallible;
}
impl OperatorInput for Stick {
    fn operator_command(&mut self) -> Result<OperatorCommand, Infallible> {
        Ok(self.0)
    }
}
struct Encoders(f64);
impl ErrorType for Encoders {
    type Error = Infallible;
}
impl Odometry for Encoders {
    fn forward_speed_mps(&mut self) -> Result<Option<f64>, Infallible> {
        Ok(Some(self.0))
    }
}
#[derive(Default)]
struct Drive {
    steer_rad: f64,
    force_n: f64,
}
impl ErrorType for Drive {
    type Error = Infallible;
}
impl Actuators for Drive {
    fn apply(&mut self, steer_rad: f64, force_n: f64) -> Result<(), Infallible> {
        self.steer_rad = steer_rad;
        self.force_n = force_n;
        Ok(())
    }
}

/// A run the simulator could not compute: the state became non-finite or left what the
/// vehicle can physically do. A run with a failure has no result.
#[derive(Clone, Debug, PartialEq)]
pub struct SimFailure {
    /// Simulated time at which it was found, s.
    pub t_s: f64,
    /// What went wrong and the parameters that likely caused it.
    pub message: String,
}

impl std::fmt::Display for SimFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the simulation failed at t = {:.3} s: {}",
            self.t_s, self.message
        )
    }
}

impl std::error::Error for SimFailure {}

/// Physics sub-steps per physics step beyond which the integration would be too slow to
/// be useful; [`integration_steps`] never goes beyond it.
pub const MAX_INTEGRATION_STEPS: usize = 1000;

/// RK4 steps per physics step of `dt_s` that keep the integration stable for `vehicle`:
/// `ceil(dt_s / stable_step_s)`, at least 1, at most [`MAX_INTEGRATION_STEPS`]. The sensors,
/// contacts and the steering servo still run once per physics step.
pub fn integration_steps(vehicle: &crate::vehicle::VehicleParams, dt_s: f64) -> usize {
    let k = (dt_s / vehicle.stable_step_s()).ceil();
    if k.is_finite() && k >= 1.0 {
        (k as usize).min(MAX_INTEGRATION_STEPS)
    } else {
        1
    }
}

/// RK4 steps per physics step of `dt_s` for `robot`: [`integration_steps`] for a car, and
/// for a differential robot `ceil(dt_s / stable_step_s)` of its model, at least 1, at most
/// [`MAX_INTEGRATION_STEPS`].
pub fn robot_integration_steps(robot: &Robot, dt_s: f64) -> usize {
    match robot.kind {
        RobotKind::Car => integration_steps(&robot.vehicle, dt_s),
        RobotKind::Differential(p) => {
            let k = (dt_s / p.stable_step_s()).ceil();
            if k.is_finite() && k >= 1.0 {
                (k as usize).min(MAX_INTEGRATION_STEPS)
            } else {
                1
            }
        }
    }
}

/// Why a differential robot runs without the assist, as a run's failure says it.
pub const DIFFERENTIAL_ASSIST_REFUSED: &str = "the assist cannot drive a differential robot \
    (robot.kind = \"differential\"): its outputs are a front wheel angle and a drive force \
    for a front-steered car, and the paper's law (eq. 11-14) is written for front-wheel \
    steering; run it with the assist off (`[assist] enabled = false`, or `--assist off`)";

impl Simulator {
    /// Why the state at time `t_s` is not a result, if it is not: a non-finite field, or a
    /// speed beyond what the motor can give (1.5 times the top speed at the motor's largest
    /// force plus 1 m/s; without drag, that force's acceleration over the time so far; for
    /// a differential robot, 1.5 times its top speed plus 1 m/s).
    fn diverged(&self, t_s: f64) -> Option<SimFailure> {
        let s = &self.state;
        if let RobotKind::Differential(p) = self.setup.robot.kind {
            let reach = 1.5 * p.top_speed_mps() + 1.0;
            let speed = s.speed_mps();
            return (!s.is_finite() || speed > reach).then(|| SimFailure {
                t_s,
                message: format!(
                    "the robot moves at {speed:.3} m/s, beyond the {reach:.3} m/s it can \
                     reach; the integration is unstable or robot.differential is not physical"
                ),
            });
        }
        let v = &self.setup.robot.vehicle;
        let likely = "the integration is unstable or the parameters are not physical \
                      (robot.vehicle.cf_n_per_rad, cr_n_per_rad, mass_kg, yaw_inertia_kgm2, \
                      viscous_drag_n_per_mps, or timing.physics_dt_s)";
        if !s.is_finite() {
            return Some(SimFailure {
                t_s,
                message: format!("the robot's state is not finite; {likely}"),
            });
        }
        let reach = match v.top_speed_mps(v.force_max_n) {
            Some(top) => 1.5 * top.abs(),
            None => v.force_max_n / v.mass_kg * t_s,
        } + 1.0;
        // The speed is at most `|u_x| + |u_y|`: well within the reach, no root is needed.
        if (s.ux_mps.abs() + s.uy_mps.abs()) * (1.0 + 1e-9) < reach {
            return None;
        }
        let speed = s.speed_mps();
        (speed > reach).then(|| SimFailure {
            t_s,
            message: format!(
                "the robot moves at {speed:.3} m/s, beyond the {reach:.3} m/s its motor can \
                 reach; {likely}"
            ),
        })
    }

    /// Why the run has no result, if it has none ([`SimFailure`]); `None` for a run that was
    /// computed correctly (so far).
    pub fn failure(&self) -> Option<&SimFailure> {
        self.failure.as_ref()
    }

    /// RK4 steps per physics step ([`integration_steps`]).
    pub fn integration_steps(&self) -> usize {
        self.integration_steps
    }

    /// A simulator for `setup`, reset with seed 0.
    pub fn new(setup: Setup) -> Simulator {
        let model = VehicleModel::new(setup.robot.vehicle);
        let integration_steps = robot_integration_steps(&setup.robot, setup.timing.physics_dt_s);
        let actuator = setup.robot.steering;
        let n = setup.robot.sensors.len().min(MAX_SENSORS);
        let mut sim = Simulator {
            sensors: setup.robot.sensors.iter().map(SensorState::new).collect(),
            lidar: None,
            odometry: OdometryState::default(),
            model,
            actuator,
            rng: Pcg64Mcg::seed_from_u64(0),
            fault_rng: Pcg64Mcg::seed_from_u64(FAULT_STREAM),
            state: VehicleState::default(),
            step_count: 0,
            physics_steps: 0,
            integration_steps,
            substeps: setup.timing.substeps(),
            failure: None,
            obs: Observation {
                t_s: 0.0,
                state: VehicleState::default(),
                wheel_angle_rad: 0.0,
                operator: OperatorCommand::idle(0.0),
                odometry_mps: 0.0,
                steer_rad: 0.0,
                force_n: 0.0,
                readings: [Reading::NoReturn; MAX_SENSORS],
                n_sensors: n,
                assist: None,
                contact: None,
                touching: false,
                in_goal: false,
                goal_time_s: None,
                min_clearance_m: f64::INFINITY,
                done: false,
            },
            setup,
        };
        sim.reset(0);
        sim
    }

    /// The setup.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    /// Control steps taken since the last reset.
    pub fn steps(&self) -> u64 {
        self.step_count
    }

    /// Physics steps taken since the last reset.
    pub fn physics_steps(&self) -> u64 {
        self.physics_steps
    }

    /// The latest observation.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// Puts the robot at rest at the start pose, clears the sensors, the odometry and the
    /// assist's safety memory, and seeds the random source (sensor and odometry noise,
    /// faults, control jitter) with `seed`. Returns the first observation.
    ///
    /// A reset is a trial's start: the controller has been powered up and armed by a
    /// centred stick before the trial's clock starts, as in the paper's trials. The assist
    /// starts latched ([`veer_assist::Active::WATCHDOG`]: no drive force until it has seen
    /// a neutral stick), so the reset arms it through its ordinary cycle: one
    /// [`Assist::run_cycle`] at `t = 0` with the stick centred, the robot at rest and the
    /// start pose's readings, whose command is discarded. That cycle sees the same instant
    /// and readings as the first step, so it leaves the rest of the assist's memory as the
    /// first step would. [`Simulator::reset_unarmed`] is a power-up instead.
    pub fn reset(&mut self, seed: u64) -> &Observation {
        self.start(seed, true)
    }

    /// As [`Simulator::reset`], but the assist is left as it powers up: latched at rest
    /// until the operator's stick, whatever it holds from the first step on, has been
    /// neutral (force within `neutral_force_n`) once. A controller switched on, or reset,
    /// while the stick is held.
    pub fn reset_unarmed(&mut self, seed: u64) -> &Observation {
        self.start(seed, false)
    }

    fn start(&mut self, seed: u64, armed: bool) -> &Observation {
        let s = self.setup.start;
        self.state = VehicleState {
            x_m: s.x_m,
            y_m: s.y_m,
            heading_rad: s.heading_rad,
            ..VehicleState::default()
        };
        self.actuator.reset(0.0);
        self.rng = Pcg64Mcg::seed_from_u64(seed);
        self.fault_rng = Pcg64Mcg::seed_from_u64(seed ^ FAULT_STREAM);
        self.sensors = self
            .setup
            .robot
            .sensors
            .iter()
            .map(SensorState::new)
            .collect();
        // A scanner whose sectors the assist refuses is left off (a scenario reports it).
        self.lidar = self.setup.robot.lidar.and_then(|spec| {
            let (sectors, _) = spec.sector_sensors().ok()?;
            Some((sectors, LidarState::new(&spec, seed)))
        });
        self.odometry = OdometryState::default();
        if let Some(a) = &mut self.setup.assist {
            a.reset();
        }
        self.step_count = 0;
        self.physics_steps = 0;
        self.failure = None;
        let refused = matches!(self.setup.robot.kind, RobotKind::Differential(_))
            && self.setup.assist.is_some();
        if refused {
            self.failure = Some(SimFailure {
                t_s: 0.0,
                message: DIFFERENTIAL_ASSIST_REFUSED.to_string(),
            });
        }
        let o = &mut self.obs;
        o.t_s = 0.0;
        o.operator = OperatorCommand::idle(0.0);
        o.odometry_mps = 0.0;
        o.steer_rad = 0.0;
        o.force_n = 0.0;
        o.assist = None;
        o.contact = None;
        o.touching = false;
        o.goal_time_s = None;
        o.min_clearance_m = f64::INFINITY;
        o.done = false;
        let st = self.state;
        let (sin, cos) = st.heading_rad.sin_cos();
        self.sample_sensors(0.0, sin, cos);
        if armed && let Some(a) = &mut self.setup.assist {
            // The encoder of a robot at rest reads zero; the command is not applied.
            let mut discarded = AssistOutput::empty();
            run_assist(
                a,
                0.0,
                &self.sensors,
                self.lidar.as_ref(),
                OperatorCommand::idle(0.0),
                0.0,
                &mut Drive::default(),
                &mut discarded,
            );
        }
        self.refresh_observation(false);
        if self
            .setup
            .world
            .prepared_rect_contact(&self.footprint(&st, sin, cos))
            .is_some()
        {
            self.obs.touching = true;
            self.obs.contact = Some(Contact {
                t_s: 0.0,
                point_m: [st.x_m, st.y_m],
            });
            self.obs.done = self.setup.contact == ContactMode::End;
        }
        if refused {
            self.obs.done = true;
        }
        &self.obs
    }

    /// The footprint at state `s`, whose heading has sine `sin` and cosine `cos`.
    fn footprint(&self, s: &VehicleState, sin: f64, cos: f64) -> PreparedRect {
        let f = &self.setup.robot.footprint;
        let fwd = Vec2::new(cos, sin);
        let centre = Vec2::new(
            s.x_m + cos * f.centre_offset_m,
            s.y_m + sin * f.centre_offset_m,
        );
        PreparedRect::from_axes(centre, fwd, f.length_m / 2.0, f.width_m / 2.0)
    }

    /// The footprint rectangle at the current pose.
    pub fn footprint_rect(&self) -> OrientedRect {
        let f = &self.setup.robot.footprint;
        OrientedRect::from_pose(
            self.state.x_m,
            self.state.y_m,
            self.state.heading_rad,
            f.centre_offset_m,
            f.length_m / 2.0,
            f.width_m / 2.0,
        )
    }

    /// Advances every sensor to `t_s` at the current state, whose heading has sine `sin`
    /// and cosine `cos`.
    fn sample_sensors(&mut self, t_s: f64, sin: f64, cos: f64) {
        let s = &self.state;
        let ir = self.ir_sensors();
        if let (Some(spec), Some((_, lidar))) = (&self.setup.robot.lidar, &mut self.lidar) {
            lidar.advance(spec, &self.setup.world, t_s, s.x_m, s.y_m, cos, sin);
        }
        for (spec, st) in self.setup.robot.sensors[..ir]
            .iter()
            .zip(self.sensors.iter_mut())
        {
            st.advance(
                spec,
                &self.setup.world,
                t_s,
                s.x_m,
                s.y_m,
                cos,
                sin,
                &mut self.rng,
                &mut self.fault_rng,
            );
        }
    }

    /// Number of IR sensors: the robot's sensors before its scanner's sectors.
    pub fn ir_sensors(&self) -> usize {
        let sectors = self.lidar.as_ref().map_or(0, |(s, _)| s.len());
        self.sensors.len().saturating_sub(sectors)
    }

    /// The robot's scanner's state, if it has a scanner.
    pub fn lidar(&self) -> Option<&LidarState> {
        self.lidar.as_ref().map(|(_, s)| s)
    }

    fn refresh_observation(&mut self, touching: bool) {
        let ir = self.ir_sensors();
        let o = &mut self.obs;
        o.state = self.state;
        o.wheel_angle_rad = self.actuator.angle_rad();
        for (r, s) in o.readings.iter_mut().zip(&self.sensors[..ir]) {
            *r = s.reading();
        }
        if let Some((sectors, lidar)) = &self.lidar {
            let end = (ir + sectors.len()).min(MAX_SENSORS);
            sectors.bin(lidar.ranges(), &mut o.readings[ir.min(end)..end]);
        }
        o.touching = touching;
        o.in_goal = self
            .setup
            .goal
            .is_some_and(|g| g.contains(self.state.x_m, self.state.y_m));
    }

    /// One control period with the operator's `command`: the assist (if on) turns it into
    /// steering and force from the current readings, then physics runs for the period.
    /// After the run is over, further steps change nothing.
    pub fn step(&mut self, command: OperatorCommand) -> &Observation {
        if self.obs.done {
            return &self.obs;
        }
        let t0 = self.obs.t_s;
        let mut drive = Drive::default();
        let odometry_mps = self.odometry.read(
            &self.setup.robot.odometry,
            t0,
            self.state.ux_mps,
            &mut self.rng,
        );
        self.obs.odometry_mps = odometry_mps;
        match &mut self.setup.assist {
            Some(assist) => {
                // The observation's buffer is reused from step to step.
                let out = self.obs.assist.get_or_insert_with(AssistOutput::empty);
                run_assist(
                    assist,
                    t0,
                    &self.sensors,
                    self.lidar.as_ref(),
                    command,
                    odometry_mps,
                    &mut drive,
                    out,
                );
            }
            None => {
                (drive.steer_rad, drive.force_n) = (command.steer_rad, command.force_n);
                self.obs.assist = None;
            }
        }
        // The motor saturates, assist or not.
        let force_max_n = self.setup.robot.vehicle.force_max_n;
        drive.force_n = if drive.force_n.is_finite() {
            drive.force_n.clamp(-force_max_n, force_max_n)
        } else {
            0.0
        };
        self.obs.operator = command;
        self.obs.steer_rad = drive.steer_rad;
        self.obs.force_n = drive.force_n;

        let timing = self.setup.timing;
        let dt = timing.physics_dt_s;
        let mut substeps = self.substeps;
        if timing.control_late_max_s > 0.0 {
            let late_max = (timing.control_late_max_s / dt).round() as usize;
            substeps += (self.fault_rng.random::<f64>() * (late_max + 1) as f64) as usize;
        }
        let mut touching = false;
        let mut t = t0;
        let (k, h) = (self.integration_steps, dt / self.integration_steps as f64);
        // A differential robot follows the stick's (v, w) set-point; no servo, no force.
        let set_point = match self.setup.robot.kind {
            RobotKind::Car => None,
            RobotKind::Differential(p) => {
                Some((p, p.stick_set_point(drive.steer_rad, drive.force_n)))
            }
        };
        for _ in 0..substeps {
            let next = if let Some((p, (v_set, w_set))) = set_point {
                let mut next = differential::rk4_step(&p, &self.state, v_set, w_set, h);
                for _ in 1..k {
                    next = differential::rk4_step(&p, &next, v_set, w_set, h);
                }
                next
            } else {
                let wheel = self.actuator.step(drive.steer_rad, dt);
                let input = VehicleInput {
                    wheel_angle_rad: wheel,
                    drive_force_n: drive.force_n,
                };
                let mut next = self.model.rk4_step(&self.state, &input, h);
                for _ in 1..k {
                    next = self.model.rk4_step(&next, &input, h);
                }
                next
            };
            self.odometry
                .advance(0.5 * (self.state.ux_mps + next.ux_mps) * dt);
            self.physics_steps += 1;
            // Time as a multiple of the step, so it does not drift with many additions.
            t = self.physics_steps as f64 * dt;
            // One sine and cosine of the heading per step serves the footprint and the sensors.
            let (mut sin, mut cos) = next.heading_rad.sin_cos();
            if let Some(p) = self
                .setup
                .world
                .prepared_rect_contact(&self.footprint(&next, sin, cos))
            {
                touching = true;
                if self.obs.contact.is_none() {
                    self.obs.contact = Some(Contact {
                        t_s: t,
                        point_m: [p.x, p.y],
                    });
                }
                match self.setup.contact {
                    ContactMode::End => {
                        self.state = next;
                        self.obs.done = true;
                        break;
                    }
                    ContactMode::Stop => {
                        // Stay at the last free pose, at rest.
                        (sin, cos) = self.state.heading_rad.sin_cos();
                        self.state.ux_mps = 0.0;
                        self.state.uy_mps = 0.0;
                        self.state.yaw_rate_radps = 0.0;
                    }
                }
            } else {
                self.state = next;
            }
            self.sample_sensors(t, sin, cos);
            if self.obs.goal_time_s.is_none()
                && self
                    .setup
                    .goal
                    .is_some_and(|g| g.contains(self.state.x_m, self.state.y_m))
            {
                self.obs.goal_time_s = Some(t);
                self.obs.done = true;
                break;
            }
        }
        self.step_count += 1;
        self.obs.t_s = t;
        if self.failure.is_none() {
            self.failure = self.diverged(t);
        }
        if self.failure.is_some() {
            self.obs.done = true;
        }
        if t >= timing.duration_s - 1e-9 {
            self.obs.done = true;
        }
        if self.setup.track_clearance {
            let c = self.setup.world.rect_clearance(&self.footprint_rect());
            self.obs.min_clearance_m = self.obs.min_clearance_m.min(c);
        }
        self.refresh_observation(touching);
        &self.obs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::operator::Constant;
    use crate::robot::differential::DiffBase;
    use crate::scenario::Scenario;
    use crate::vehicle::DiffDriveParams;
    use crate::vehicle::differential::{full_stick_force_n, full_stick_steer_rad};

    /// The power chair on open ground with a wall across its path at `x = 3 m`.
    fn chair_before_a_wall() -> Setup {
        let base = DiffBase::PowerChair;
        Setup {
            robot: Robot {
                kind: RobotKind::Differential(base.params()),
                footprint: base.footprint(),
                ..Robot::default()
            },
            world: World::new(&[Shape::Segment {
                a: Vec2::new(3.0, -2.0),
                b: Vec2::new(3.0, 2.0),
            }]),
            assist: None,
            start: Pose::default(),
            goal: None,
            timing: Timing {
                duration_s: 10.0,
                ..Timing::default()
            },
            contact: ContactMode::End,
            track_clearance: true,
        }
    }

    #[test]
    fn a_differential_robot_follows_the_stick_and_stops_at_its_footprints_contact() {
        let setup = chair_before_a_wall();
        let p = DiffDriveParams::POWER_CHAIR;
        let mut sim = Simulator::new(setup);
        let full = OperatorCommand {
            steer_rad: 0.0,
            force_n: full_stick_force_n(),
            stamp_s: 0.0,
        };
        // At the acceleration limit from rest: v = a t until the lag takes over.
        let o = sim.step(full);
        assert!((o.state.ux_mps - p.linear_accel_max_mps2 * 0.01).abs() < 1e-9);
        let mut top = 0.0f64;
        while !sim.step(full).done {
            top = top.max(sim.observation().state.ux_mps);
        }
        let o = sim.observation();
        assert!(sim.failure().is_none());
        assert!(top > 0.99 * p.linear_speed_max_mps && top <= p.linear_speed_max_mps);
        // The front edge is 0.10 + 0.55 m ahead of the axle: contact at x = 2.35 m, within a
        // physics step's travel.
        let c = o.contact.expect("the wall is hit");
        assert!((c.point_m[0] - 3.0).abs() < 1e-9);
        assert!(
            (2.35..2.35 + 0.002).contains(&o.state.x_m),
            "{}",
            o.state.x_m
        );
        assert!(o.state.uy_mps == 0.0 && o.wheel_angle_rad == 0.0);
    }

    #[test]
    fn a_held_stick_turns_a_differential_robot_at_its_proportional_rate() {
        let mut setup = chair_before_a_wall();
        setup.world = World::new(&[]);
        let p = DiffDriveParams::POWER_CHAIR;
        let mut sim = Simulator::new(setup);
        // A quarter of full left stick, no push: turning in place at a quarter of the rate.
        let mut op = Constant {
            steer_rad: 0.25 * full_stick_steer_rad(),
            force_n: 0.0,
        };
        let (s, _) = crate::episode::run(&mut sim, &mut op, 1, false).unwrap();
        assert!(!s.collided);
        let o = sim.observation();
        assert!((o.state.yaw_rate_radps - 0.25 * p.angular_speed_max_radps).abs() < 1e-9);
        assert!(
            o.state.x_m.abs() < 1e-12 && o.state.y_m.abs() < 1e-12,
            "in place"
        );
    }

    #[test]
    fn the_assist_on_a_differential_robot_is_a_failure_naming_why() {
        let mut setup = chair_before_a_wall();
        let assisted = Scenario::parse("", "t.toml", "t").unwrap().setup;
        setup.assist = assisted.assist;
        let mut sim = Simulator::new(setup);
        let mut op = Constant {
            steer_rad: 0.0,
            force_n: 0.5,
        };
        let e = crate::episode::run(&mut sim, &mut op, 1, false).unwrap_err();
        assert_eq!(e.t_s, 0.0);
        assert!(e.message.contains("eq. 11-14"), "{e}");
        assert_eq!(sim.observation().state.x_m, 0.0, "nothing moved");
    }
}
