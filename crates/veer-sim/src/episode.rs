//! One run from reset to done: the operator drives, the simulator steps, and the run is
//! summarised (and, if asked, recorded one row per control step).

use crate::operator::Operator;
use crate::sim::{MAX_SENSORS, SimFailure, Simulator};
use crate::vehicle::VehicleState;
use serde::Serialize;
use std::fmt::Write as _;
use veer_assist::{AssistOutput, OperatorCommand, Reading};

/// A sensor as the summary lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorInfo {
    /// Name.
    pub name: String,
    /// `"left"` or `"right"`.
    pub side: &'static str,
    /// Offset ahead of the centre of gravity, m.
    pub offset_m: f64,
    /// Offset to the left of the centre line, m.
    pub lateral_m: f64,
    /// Beam angle, rad, counter-clockwise from forward.
    pub angle_rad: f64,
    /// Minimum range, m.
    pub range_min_m: f64,
    /// Maximum range, m.
    pub range_max_m: f64,
}

/// The robot as the summary lists it. For a differential robot the car's fields are 0
/// but the mass and the footprint, and `differential` holds its drive.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct RobotInfo {
    /// Mass, kg.
    pub m_kg: f64,
    /// Yaw inertia, kg m^2.
    pub I_kgm2: f64,
    /// Centre of gravity to front axle, m.
    pub a_m: f64,
    /// Centre of gravity to rear axle, m.
    pub b_m: f64,
    /// Front cornering stiffness, N/rad.
    pub cf_n_per_rad: f64,
    /// Rear cornering stiffness, N/rad.
    pub cr_n_per_rad: f64,
    /// Footprint length, m.
    pub length_m: f64,
    /// Footprint width, m.
    pub width_m: f64,
    /// A differential robot's drive (absent for a car).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub differential: Option<crate::vehicle::DiffDriveParams>,
}

/// What happened in a run. Field names are stable: scripts read them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Whether the centre of gravity reached the goal region.
    pub reached_goal: bool,
    /// Time of reaching the goal, s.
    pub time_to_goal_s: Option<f64>,
    /// Whether the footprint touched the world.
    pub collided: bool,
    /// Time of the first contact, s.
    pub collision_time_s: Option<f64>,
    /// A point of the first contact, world frame, m.
    pub collision_point_m: Option<[f64; 2]>,
    /// Smallest distance between the footprint and the world at the control steps, m
    /// (0 after a contact; null if not tracked or the world is empty).
    pub min_clearance_m: Option<f64>,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Control steps.
    pub steps: u64,
    /// Physics steps.
    pub physics_steps: u64,
    /// Seed of the run.
    pub seed: u64,
    /// Whether the assist was on.
    pub assist: bool,
    /// The sensors.
    pub sensors: Vec<SensorInfo>,
    /// The robot.
    pub robot: RobotInfo,
}

/// The recorded run: a header and one row of numbers per control step.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Column names, with units.
    pub columns: Vec<String>,
    /// Rows, flattened; `NaN` stands for an empty cell (no return).
    pub values: Vec<f64>,
}

impl Trajectory {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.values.len() / self.columns.len().max(1)
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.columns.len();
        &self.values[i * w..(i + 1) * w]
    }

    /// The column called `name`, if any.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some((0..self.len()).map(|i| self.row(i)[j]).collect())
    }

    /// As CSV text: the header, then each row; numbers in Rust's shortest round-trip form,
    /// empty cells for `NaN`. Byte-identical for identical runs.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.values.len() * 10);
        out.push_str(&self.columns.join(","));
        out.push('\n');
        for i in 0..self.len() {
            push_csv_row(&mut out, self.row(i));
        }
        out
    }
}

/// Appends one trajectory row to `out` as a CSV line, as [`Trajectory::to_csv`] writes it.
pub fn push_csv_row(out: &mut String, row: &[f64]) {
    for (j, v) in row.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        if v.is_finite() {
            write!(out, "{v}").expect("write to String");
        }
    }
    out.push('\n');
}

/// Column names of a trajectory for these sensor names.
pub fn columns(sensor_names: &[String]) -> Vec<String> {
    let mut c: Vec<String> = [
        "t_s",
        "x_m",
        "y_m",
        "heading_rad",
        "ux_mps",
        "uy_mps",
        "yaw_rate_radps",
        "steer_operator_rad",
        "force_operator_n",
        "steer_rad",
        "force_n",
        "wheel_angle_rad",
        "contact",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for n in sensor_names {
        c.push(format!("range_{n}_m"));
        c.push(format!("steer_{n}_rad"));
        c.push(format!("brake_{n}_n"));
    }
    c
}

/// The summary's description of the simulator's robot and sensors.
pub fn describe(sim: &Simulator) -> (Vec<SensorInfo>, RobotInfo) {
    let robot = &sim.setup().robot;
    let sensors = robot
        .sensors
        .iter()
        .map(|s| SensorInfo {
            name: s.name.clone(),
            side: s.mount.side.name(),
            offset_m: s.mount.offset_m,
            lateral_m: s.mount.lateral_m,
            angle_rad: s.mount.beam_angle_rad,
            range_min_m: s.mount.range_min_m,
            range_max_m: s.mount.range_max_m,
        })
        .collect();
    let v = &robot.vehicle;
    let info = match robot.kind {
        crate::vehicle::RobotKind::Car => RobotInfo {
            m_kg: v.mass_kg,
            I_kgm2: v.yaw_inertia_kgm2,
            a_m: v.a_m,
            b_m: v.b_m,
            cf_n_per_rad: v.cf_n_per_rad,
            cr_n_per_rad: v.cr_n_per_rad,
            length_m: robot.footprint.length_m,
            width_m: robot.footprint.width_m,
            differential: None,
        },
        crate::vehicle::RobotKind::Differential(p) => RobotInfo {
            m_kg: p.mass_kg,
            I_kgm2: 0.0,
            a_m: 0.0,
            b_m: 0.0,
            cf_n_per_rad: 0.0,
            cr_n_per_rad: 0.0,
            length_m: robot.footprint.length_m,
            width_m: robot.footprint.width_m,
            differential: Some(p),
        },
    };
    (sensors, info)
}

/// Runs `operator` on `sim` from `reset(seed)` until the run is done. Records a
/// trajectory in memory if `record` is set (for long runs, [`run_with`] streams the rows).
///
/// # Errors
/// The [`SimFailure`] of a run the simulator could not compute: no summary is made.
pub fn run(
    sim: &mut Simulator,
    operator: &mut dyn Operator,
    seed: u64,
    record: bool,
) -> Result<(Summary, Option<Trajectory>), SimFailure> {
    if !record {
        return Ok((run_with(sim, operator, seed, None)?, None));
    }
    let mut t = Trajectory {
        columns: columns(&sensor_names(sim)),
        values: Vec::new(),
    };
    let summary = run_with(
        sim,
        operator,
        seed,
        Some(&mut |row: &[f64]| t.values.extend_from_slice(row)),
    )?;
    Ok((summary, Some(t)))
}

/// Where [`run_with`] hands each trajectory row.
pub type RowSink<'a> = &'a mut dyn FnMut(&[f64]);

/// The names of `sim`'s sensors, in order.
pub fn sensor_names(sim: &Simulator) -> Vec<String> {
    sim.setup()
        .robot
        .sensors
        .iter()
        .map(|s| s.name.clone())
        .collect()
}

/// As [`run`], handing each trajectory row (in [`columns`] order) to `row` as it is made,
/// if given.
///
/// A row is one control cycle at its start time `t_s`: the state, the wheel angle and
/// whether the robot touched the world then; the readings the assist read in that cycle;
/// the operator's command, what the assist made of it (each sensor's steering and braking
/// contribution) and the command sent, which is applied from `t_s` for one control
/// period. A last row holds the final state and readings with the command columns empty
/// (`NaN`): nothing is commanded after it.
///
/// # Errors
/// As [`run`].
pub fn run_with(
    sim: &mut Simulator,
    operator: &mut dyn Operator,
    seed: u64,
    row: Option<RowSink<'_>>,
) -> Result<Summary, SimFailure> {
    match row {
        None => run_rows(sim, operator, seed, None),
        Some(sink) => run_rows(sim, operator, seed, Some(&mut |r: &[f64], _| sink(r))),
    }
}

/// Where [`run_explained`] hands each trajectory row with the assist's explanation of
/// that cycle (`None` with the assist off, and for the last row, which commands nothing).
pub type ExplainedSink<'a> = &'a mut dyn FnMut(&[f64], Option<&AssistOutput<MAX_SENSORS>>);

/// As [`run_with`], handing each row together with the assist's output for its cycle:
/// the flags of the limits and safety functions that shaped the command and each sensor's
/// status (what a log of the run for people shows besides the numbers).
///
/// # Errors
/// As [`run`].
pub fn run_explained(
    sim: &mut Simulator,
    operator: &mut dyn Operator,
    seed: u64,
    row: ExplainedSink<'_>,
) -> Result<Summary, SimFailure> {
    run_rows(sim, operator, seed, Some(row))
}

/// Appends one trajectory row (in [`columns`] order) to `buf`: the cycle's start time
/// `t_s` (s), the state, the operator's command and the command sent, the wheel angle
/// (rad), whether the robot touched the world, and per sensor its reading (m, `NaN` for
/// no return or a fault) and, from `assist`, its steering (rad) and braking (N)
/// contributions (0 with no assist). `commands` of `None` leaves the four command columns
/// `NaN` and the contributions `NaN` (the last row, which commands nothing).
#[allow(clippy::too_many_arguments)]
pub fn push_row(
    buf: &mut Vec<f64>,
    t_s: f64,
    state: &VehicleState,
    commands: Option<(&OperatorCommand, f64, f64)>,
    wheel_angle_rad: f64,
    touching: bool,
    readings: &[Reading],
    assist: Option<&AssistOutput<MAX_SENSORS>>,
) {
    push_state(buf, t_s, state);
    let (op_steer, op_force, steer, force) = commands.map_or(
        (f64::NAN, f64::NAN, f64::NAN, f64::NAN),
        |(op, steer, force)| (op.steer_rad, op.force_n, steer, force),
    );
    buf.extend_from_slice(&[
        op_steer,
        op_force,
        steer,
        force,
        wheel_angle_rad,
        if touching { 1.0 } else { 0.0 },
    ]);
    for (i, r) in readings.iter().enumerate() {
        let (steer, brake) = match (commands, assist) {
            (None, _) => (f64::NAN, f64::NAN),
            (Some(_), None) => (0.0, 0.0),
            (Some(_), Some(a)) => a
                .contributions()
                .get(i)
                .map_or((0.0, 0.0), |c| (c.steer_rad, c.brake_n)),
        };
        buf.extend_from_slice(&[distance(r), steer, brake]);
    }
}

fn run_rows(
    sim: &mut Simulator,
    operator: &mut dyn Operator,
    seed: u64,
    mut row: Option<ExplainedSink<'_>>,
) -> Result<Summary, SimFailure> {
    operator.reset(seed);
    sim.reset(seed);
    let mut buf: Vec<f64> = Vec::new();
    while !sim.observation().done {
        let cmd = operator.command(sim.observation());
        let Some(sink) = row.as_mut() else {
            sim.step(cmd);
            continue;
        };
        let before = sim.observation();
        let (t_s, state, wheel, touching) = (
            before.t_s,
            before.state,
            before.wheel_angle_rad,
            before.touching,
        );
        let readings = before.readings;
        let o = sim.step(cmd);
        buf.clear();
        push_row(
            &mut buf,
            t_s,
            &state,
            Some((&o.operator, o.steer_rad, o.force_n)),
            wheel,
            touching,
            &readings[..o.n_sensors],
            o.assist.as_ref(),
        );
        sink(&buf, o.assist.as_ref());
    }
    if let Some(sink) = row.as_mut() {
        let o = sim.observation();
        buf.clear();
        push_row(
            &mut buf,
            o.t_s,
            &o.state,
            None,
            o.wheel_angle_rad,
            o.touching,
            o.readings(),
            None,
        );
        sink(&buf, None);
    }
    if let Some(f) = sim.failure() {
        return Err(f.clone());
    }
    let o = sim.observation();
    let (sensors, robot) = describe(sim);
    let summary = Summary {
        reached_goal: o.goal_time_s.is_some(),
        time_to_goal_s: o.goal_time_s,
        collided: o.contact.is_some(),
        collision_time_s: o.contact.map(|c| c.t_s),
        collision_point_m: o.contact.map(|c| c.point_m),
        min_clearance_m: if o.contact.is_some() {
            Some(0.0)
        } else {
            o.min_clearance_m.is_finite().then_some(o.min_clearance_m)
        },
        sim_time_s: o.t_s,
        steps: sim.steps(),
        physics_steps: sim.physics_steps(),
        seed,
        assist: sim.setup().assist.is_some(),
        sensors,
        robot,
    };
    Ok(summary)
}

fn push_state(buf: &mut Vec<f64>, t_s: f64, s: &VehicleState) {
    buf.extend_from_slice(&[
        t_s,
        s.x_m,
        s.y_m,
        s.heading_rad,
        s.ux_mps,
        s.uy_mps,
        s.yaw_rate_radps,
    ]);
}

fn distance(r: &Reading) -> f64 {
    match r {
        Reading::Distance(d) => *d,
        _ => f64::NAN,
    }
}
