//! One person's drive: the simulator, the assist switched at run time, the operator's
//! stick with its watchdog, collision counting and the timer. Time here is simulation time
//! only; the server paces [`Session::step`] against the wall clock.
//!
//! The simulator runs without its own assist (`Setup.assist = None`) and the session calls
//! [`veer_sim::sim::SimAssist::step`] itself every cycle, with the readings and speed the
//! simulator would have used, and applies its command while the assist is on (with it off,
//! that of an assist with no sensors: the fail-safe layer alone), so the assist can be
//! switched without resetting the robot.

use crate::protocol::{ClientMsg, Mode, SensorMsg, ShapeMsg, StateMsg, WorldMsg};
use veer_assist::{Active, AssistOutput, Joystick, OnOff, OperatorCommand, Reading, Stick};
use veer_report::mcap::RunInfo;
use veer_sim::geometry::Shape;
use veer_sim::scenario::Scenario;
use veer_sim::sim::{ContactMode, MAX_SENSORS, Observation, SimAssist, Simulator};
use veer_sim::vehicle::VehicleState;

/// One control step as the recorder writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Time at which the command was applied, s.
    pub t_s: f64,
    /// The operator's command after the mode and the watchdog.
    pub operator: OperatorCommand,
    /// Joystick voltages `(v_s, v_f)` giving `operator` (eq. 30-31 inverted).
    pub voltages_v: (f64, f64),
    /// Assist on.
    pub assist: bool,
    /// Mode.
    pub mode: Mode,
    /// Steering applied, rad.
    pub steer_rad: f64,
    /// Force applied, N.
    pub force_n: f64,
    /// Pose at `t_s`: `x_m`, `y_m`, `heading_rad`.
    pub pose: [f64; 3],
    /// Forward speed at `t_s`, m/s.
    pub ux_mps: f64,
    /// Whether the robot touched the world in the period that ended at `t_s`.
    pub touching: bool,
    /// Collisions up to `t_s`.
    pub collisions: u32,
    /// The whole state at `t_s` (pose, body velocities).
    pub state: VehicleState,
    /// Front wheel angle at `t_s`, rad.
    pub wheel_angle_rad: f64,
    /// The readings the step used, in sensor order; entries at and beyond `n_sensors` are
    /// unused.
    pub readings: [Reading; MAX_SENSORS],
    /// Number of sensors.
    pub n_sensors: usize,
    /// The assist's explanation of the step (`None` with the assist off).
    pub explanation: Option<AssistOutput<MAX_SENSORS>>,
}

impl StepRecord {
    /// The step as a row of `veer run`'s `trajectory.csv` (`veer_sim::episode::columns` of
    /// the session's sensors), appended to `buf`.
    pub fn push_trajectory_row(&self, buf: &mut Vec<f64>) {
        veer_sim::episode::push_row(
            buf,
            self.t_s,
            &self.state,
            Some((&self.operator, self.steer_rad, self.force_n)),
            self.wheel_angle_rad,
            self.touching,
            &self.readings[..self.n_sensors.min(MAX_SENSORS)],
            self.explanation.as_ref(),
        );
    }
}

/// What applying a message did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Applied {
    /// The session changed in place.
    Changed,
    /// The drive was restarted: the previous one is over.
    Restarted,
}

/// A drive in progress.
#[derive(Debug)]
pub struct Session {
    name: String,
    shapes: Vec<Shape>,
    path_m: Vec<[f64; 2]>,
    sim: Simulator,
    assist: SimAssist,
    /// The assist with no sensor: what drives the robot with the assist off.
    bare: SimAssist,
    seed: u64,
    assist_on: bool,
    mode: Mode,
    /// The switches as the last step used them (what the state reports with that step).
    step_switches: (bool, Mode),
    stick: Stick,
    on_off: OnOff,
    joystick: Joystick,
    /// Last stick position received, and the simulation time it arrived.
    input: [f64; 2],
    input_stamp_s: f64,
    operator: OperatorCommand,
    assist_out: Option<AssistOutput<MAX_SENSORS>>,
    stale: bool,
    /// Whether the watchdog holds the robot (a stale stick, or none neutral since the
    /// drive began); with the assist on its output says so too.
    held: bool,
    collisions: u32,
    drive: u32,
    started_s: Option<f64>,
}

impl Session {
    /// A session on `scenario`, assist on or off, sensor noise seeded with `seed`. The
    /// scenario's contact mode is replaced by [`ContactMode::Stop`] (the robot stops at a
    /// wall and the person backs off or restarts) and its duration by no limit.
    pub fn new(scenario: &Scenario, assist_on: bool, seed: u64) -> Session {
        let mut setup = scenario.setup.clone();
        setup.assist = None;
        setup.contact = ContactMode::Stop;
        setup.timing.duration_s = f64::INFINITY;
        setup.track_clearance = false;
        let assist = scenario.assist;
        let stick = Stick::new(
            assist.settings().limits.steer_max_rad,
            Joystick::default().full_forward_n(),
        )
        .expect("validated limits and the paper's joystick are positive");
        // With the assist off the robot still runs the assist crate's safety functions (the
        // watchdog stop, the odometry check, the limits): an assist with no sensors.
        let bare = SimAssist::new(&[], *assist.settings())
            .expect("the settings were validated with the sensors");
        let mut sim = Simulator::new(setup);
        sim.reset(seed);
        Session {
            name: scenario.name.clone(),
            shapes: scenario.shapes.clone(),
            path_m: scenario.path_m.clone(),
            sim,
            assist,
            bare,
            seed,
            assist_on,
            mode: Mode::Full,
            step_switches: (assist_on, Mode::Full),
            stick,
            on_off: OnOff::default(),
            joystick: Joystick::default(),
            input: [0.0, 0.0],
            input_stamp_s: f64::NEG_INFINITY,
            operator: OperatorCommand::idle(0.0),
            assist_out: None,
            stale: true,
            held: true,
            collisions: 0,
            drive: 1,
            started_s: None,
        }
    }

    /// The control period, s.
    pub fn control_dt_s(&self) -> f64 {
        self.sim.setup().timing.control_dt_s
    }

    /// The operator watchdog, s (the assist's setting, applied with the assist off too).
    pub fn watchdog_timeout_s(&self) -> f64 {
        self.assist.settings().watchdog_timeout_s
    }

    /// Drive number, from 1.
    pub fn drive(&self) -> u32 {
        self.drive
    }

    /// The latest observation.
    pub fn observation(&self) -> &Observation {
        self.sim.observation()
    }

    /// Assist on.
    pub fn assist_on(&self) -> bool {
        self.assist_on
    }

    /// Mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Collisions in this drive.
    pub fn collisions(&self) -> u32 {
        self.collisions
    }

    /// The world and robot of the drive, for an MCAP log of it.
    pub fn run_info(&self) -> RunInfo<'_> {
        RunInfo {
            name: &self.name,
            setup: self.sim.setup(),
            shapes: &self.shapes,
            path_m: &self.path_m,
        }
    }

    /// Applies a checked message from the driver. Input is stamped with the current
    /// simulation time, which the watchdog compares against.
    pub fn apply(&mut self, msg: ClientMsg) -> Applied {
        match msg {
            ClientMsg::Input { steer, throttle } => {
                self.input = [steer, throttle];
                self.input_stamp_s = self.sim.observation().t_s;
            }
            ClientMsg::Assist { on } => self.assist_on = on,
            ClientMsg::Mode { mode } => self.mode = mode,
            ClientMsg::Restart {} => {
                self.restart();
                return Applied::Restarted;
            }
        }
        Applied::Changed
    }

    /// The driver has gone: centre the stick now rather than wait for the watchdog.
    pub fn release_input(&mut self) {
        self.input = [0.0, 0.0];
        self.input_stamp_s = f64::NEG_INFINITY;
    }

    /// Back to the start, same assist and mode, stick centred, counters cleared. The
    /// assist (on or off) is reset as at power-up: it holds the robot until the stick has
    /// been centred, so a restart with a key or trigger held does not drive away.
    pub fn restart(&mut self) {
        self.sim.reset(self.seed);
        self.assist.reset();
        self.bare.reset();
        self.release_input();
        self.operator = OperatorCommand::idle(0.0);
        self.assist_out = None;
        self.stale = true;
        self.held = true;
        self.collisions = 0;
        self.drive += 1;
        self.started_s = None;
        self.step_switches = (self.assist_on, self.mode);
    }

    /// The operator's command at `now_s` from the stick and the mode, stamped when the stick
    /// was last heard from.
    fn stick_command(&self) -> OperatorCommand {
        let [steer, throttle] = self.input;
        match self.mode {
            Mode::Full => self.stick.command(steer, throttle, self.input_stamp_s),
            Mode::OnOff => self.on_off.command(throttle >= 0.5, self.input_stamp_s),
        }
    }

    /// One control period. Returns what was applied, or `None` once the drive is over
    /// (goal reached: the robot stays there until a restart).
    pub fn step(&mut self) -> Option<StepRecord> {
        let obs = self.sim.observation();
        if obs.done {
            return None;
        }
        let now = obs.t_s;
        let state = obs.state;
        let pose = [state.x_m, state.y_m, state.heading_rad];
        let ux_mps = state.ux_mps;
        let odometry_mps = obs.odometry_mps;
        let (wheel_angle_rad, readings, n_sensors) =
            (obs.wheel_angle_rad, obs.readings, obs.n_sensors);
        let raw = self.stick_command();
        self.stale = !self.assist.settings().command_is_fresh(now, raw.stamp_s);
        let operator = if self.stale {
            OperatorCommand::idle(now)
        } else {
            OperatorCommand {
                stamp_s: now,
                ..raw
            }
        };
        // Both run every cycle, as on a robot whose assist is only switched out of the
        // command: the one switched in drives. So each has seen the stick centred (they
        // start held until then) and the assist's memory of the walls is current when it
        // is switched on mid-drive.
        let out = self.assist.step(now, &raw, obs.readings(), odometry_mps);
        // The same watchdog stop with the assist off: a lost stick brakes to rest, and a
        // drive (a new session, a restart) holds until the stick has been centred.
        let bare = self.bare.step(now, &raw, &[], odometry_mps);
        let (steer_rad, force_n) = if self.assist_on {
            self.assist_out = Some(out);
            self.held = out.active.contains(Active::WATCHDOG);
            (out.steer_rad, out.force_n)
        } else {
            self.assist_out = None;
            self.held = bare.active.contains(Active::WATCHDOG);
            (bare.steer_rad, bare.force_n)
        };
        if self.started_s.is_none() && (operator.steer_rad != 0.0 || operator.force_n != 0.0) {
            self.started_s = Some(now);
        }
        self.operator = operator;
        self.step_switches = (self.assist_on, self.mode);
        let was_touching = obs.touching;
        let collisions = self.collisions;
        let obs = self.sim.step(OperatorCommand {
            steer_rad,
            force_n,
            stamp_s: now,
        });
        if obs.touching && !was_touching {
            self.collisions += 1;
        }
        // The row is the cycle at its start, as in `trajectory.csv`: the pose, contact and
        // collision count at `t_s`, and the command applied from `t_s`.
        let (touching, collisions) = (was_touching, collisions);
        Some(StepRecord {
            t_s: now,
            operator,
            voltages_v: self.joystick.voltages(&operator),
            assist: self.assist_on,
            mode: self.mode,
            steer_rad,
            force_n,
            pose,
            ux_mps,
            touching,
            collisions,
            state,
            wheel_angle_rad,
            readings,
            n_sensors,
            explanation: self.assist_out,
        })
    }

    /// Whether the robot is at rest (every body velocity under 1 mm/s or 1 mrad/s) or the
    /// drive is over: stepping on would record nothing but idle rows.
    pub fn at_rest(&self) -> bool {
        let o = self.sim.observation();
        let s = &o.state;
        o.done || (s.ux_mps.abs() < 1e-3 && s.uy_mps.abs() < 1e-3 && s.yaw_rate_radps.abs() < 1e-3)
    }

    /// The timer: from the first nonzero command of the drive to the goal, or to now.
    pub fn timer_s(&self) -> f64 {
        let obs = self.sim.observation();
        match self.started_s {
            None => 0.0,
            Some(t0) => obs.goal_time_s.unwrap_or(obs.t_s) - t0,
        }
    }

    /// The state for the page.
    pub fn state_msg(&self) -> StateMsg {
        let obs = self.sim.observation();
        let (correction_rad, brake_n, active) = match &self.assist_out {
            Some(out) => (
                out.correction_rad,
                out.brake_n,
                out.active.names().map(str::to_string).collect(),
            ),
            None if self.stale || self.held => (0.0, 0.0, vec!["watchdog".to_string()]),
            None => (0.0, 0.0, Vec::new()),
        };
        StateMsg {
            kind: "state".into(),
            drive: self.drive,
            t_s: obs.t_s,
            x_m: obs.state.x_m,
            y_m: obs.state.y_m,
            heading_rad: obs.state.heading_rad,
            ux_mps: obs.state.ux_mps,
            wheel_rad: obs.wheel_angle_rad,
            input: self.input,
            op_steer_rad: self.operator.steer_rad,
            op_force_n: self.operator.force_n,
            steer_rad: obs.steer_rad,
            force_n: obs.force_n,
            assist: self.step_switches.0,
            mode: self.step_switches.1,
            correction_rad,
            brake_n,
            active,
            stale: self.stale,
            readings: obs
                .readings()
                .iter()
                .map(|r| match r {
                    Reading::Distance(d) => Some(*d),
                    Reading::NoReturn => None,
                    Reading::Fault(_) => Some(-1.0),
                })
                .collect(),
            touching: obs.touching,
            collisions: self.collisions,
            timer_s: self.timer_s(),
            goal_s: obs
                .goal_time_s
                .and_then(|g| self.started_s.map(|t0| g - t0)),
            done: obs.done,
        }
    }

    /// The course and robot for the page.
    pub fn world_msg(&self) -> WorldMsg {
        let setup = self.sim.setup();
        let p = |v: veer_sim::geometry::Vec2| [v.x, v.y];
        let shapes = self
            .shapes
            .iter()
            .map(|s| match s {
                Shape::Segment { a, b } => ShapeMsg::Segment { a: p(*a), b: p(*b) },
                Shape::Polyline { points } => ShapeMsg::Polyline {
                    points: points.iter().copied().map(p).collect(),
                },
                Shape::Polygon { points } => ShapeMsg::Polygon {
                    points: points.iter().copied().map(p).collect(),
                },
                Shape::Rect {
                    centre,
                    half_extents,
                    angle_rad,
                } => ShapeMsg::Rect {
                    centre: p(*centre),
                    half_extents: p(*half_extents),
                    angle_rad: *angle_rad,
                },
                Shape::Circle { centre, radius_m } => ShapeMsg::Circle {
                    centre: p(*centre),
                    radius_m: *radius_m,
                },
            })
            .collect();
        let f = setup.robot.footprint;
        WorldMsg {
            kind: "world".into(),
            name: self.name.clone(),
            shapes,
            goal_m: setup
                .goal
                .map(|g| [g.min_m[0], g.min_m[1], g.max_m[0], g.max_m[1]]),
            path_m: self.path_m.clone(),
            start: [setup.start.x_m, setup.start.y_m, setup.start.heading_rad],
            footprint_length_m: f.length_m,
            footprint_width_m: f.width_m,
            footprint_offset_m: f.centre_offset_m,
            sensors: setup
                .robot
                .sensors
                .iter()
                .map(|s| SensorMsg {
                    name: s.name.clone(),
                    mount: s.mount,
                })
                .collect(),
            steer_max_rad: self.stick.steer_max_rad(),
            force_max_n: self.stick.force_max_n(),
            watchdog_timeout_s: self.watchdog_timeout_s(),
        }
    }
}
