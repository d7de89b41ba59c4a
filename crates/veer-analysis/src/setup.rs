//! What is analysed: the robot, its sensors and assist settings, the speed and the corridor.
//!
//! This module only holds and checks the inputs; the models are in [`crate::linear`] and
//! [`crate::corridor`].

use crate::error::AnalysisError;
use veer_assist::{SensorConfig, Settings, preset::Preset};
use veer_sim::vehicle::VehicleParams;

/// Smallest operating speed magnitude analysed, m/s (the simulator's kinematic blend
/// begins below it).
pub const MIN_SPEED_MPS: f64 = 0.05;

/// Largest `|u|` analysed, m/s: beyond any robot the assist is for.
pub const MAX_SPEED_MPS: f64 = 20.0;

/// Widest corridor analysed, half-width in m: far beyond any range sensor's reach.
pub const MAX_HALF_WIDTH_M: f64 = 10.0;

/// Most sensors an analysis takes (the capacity of the [`veer_assist::Assist`] it builds).
pub const MAX_SENSORS: usize = 16;

/// One analysis case: a robot driving straight down the centre line of a straight corridor.
///
/// Corridor frame (paper eq. 15-19, Fig. 2): `x` is the lateral offset of the centre of
/// gravity from the centre line, positive toward the RIGHT wall; `phi` is the heading
/// deviation from the corridor direction, positive to the LEFT (counter-clockwise).
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// The vehicle. Only `mass_kg`, `yaw_inertia_kgm2`, `a_m`, `b_m`, `cf_n_per_rad`,
    /// `cr_n_per_rad` enter the lateral model; the drive resistances and the low-speed
    /// blend do not (see [`crate::corridor`]).
    pub vehicle: VehicleParams,
    /// The sensors with their shaping laws, in the assist's order.
    pub sensors: Vec<SensorConfig>,
    /// The assist's limits and policies.
    pub settings: Settings,
    /// Operating forward speed `u_x0`, m/s, `> 0`.
    pub speed_mps: f64,
    /// Half the corridor width `L`, m: the walls are at `x = -L` (left) and `x = +L` (right).
    pub half_width_m: f64,
}

impl Setup {
    /// A setup from an assist preset and the default (Table 1) vehicle.
    pub fn from_preset(preset: &Preset, speed_mps: f64, half_width_m: f64) -> Setup {
        Setup {
            vehicle: VehicleParams::default(),
            sensors: preset.sensors.to_vec(),
            settings: preset.settings,
            speed_mps,
            half_width_m,
        }
    }

    /// The same setup at another speed, m/s.
    pub fn at_speed(&self, speed_mps: f64) -> Setup {
        Setup {
            speed_mps,
            ..self.clone()
        }
    }

    /// The same setup with every steering law multiplied by `scale` (braking laws kept).
    pub fn with_steer_scale(&self, scale: f64) -> Setup {
        let mut s = self.clone();
        for c in &mut s.sensors {
            c.steer = c.steer.scaled(scale);
        }
        s
    }

    /// The same setup with every sensor moved forward by `shift_m` metres (negative: back):
    /// each `offset_m` (`l_i`) plus `shift_m`.
    pub fn with_offset_shift(&self, shift_m: f64) -> Setup {
        let mut s = self.clone();
        for c in &mut s.sensors {
            c.mount.offset_m += shift_m;
        }
        s
    }

    /// The body half-width `B`, m, as the sensors imply it: the largest `|lateral_m|`
    /// (0 without sensors).
    pub fn body_half_width_m(&self) -> f64 {
        self.sensors
            .iter()
            .map(|s| s.mount.lateral_m.abs())
            .fold(0.0, f64::max)
    }

    /// Checks the inputs.
    ///
    /// # Errors
    /// [`AnalysisError::Input`] naming the first bad value: a non-physical vehicle, a speed
    /// that is not finite and positive, a corridor that does not contain every sensor, more
    /// than [`MAX_SENSORS`] sensors, or an assist configuration [`veer_assist::Assist::new`]
    /// rejects.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        self.vehicle
            .validate()
            .map_err(|e| AnalysisError::input("vehicle", e.to_string()))?;
        // Reverse (negative) speeds are analysed too; near zero the slip angles, and so the
        // dynamic model, are undefined.
        if !(self.speed_mps.is_finite()
            && (MIN_SPEED_MPS..=MAX_SPEED_MPS).contains(&self.speed_mps.abs()))
        {
            return Err(AnalysisError::input(
                "speed_mps",
                format!(
                    "{} must have {MIN_SPEED_MPS} <= |u| <= {MAX_SPEED_MPS} m/s (negative: reverse)",
                    self.speed_mps
                ),
            ));
        }
        if !(self.half_width_m.is_finite() && self.half_width_m <= MAX_HALF_WIDTH_M) {
            return Err(AnalysisError::input(
                "half_width_m",
                format!(
                    "{} must be finite and at most {MAX_HALF_WIDTH_M} m",
                    self.half_width_m
                ),
            ));
        }
        let b = self.body_half_width_m();
        if self.half_width_m <= b {
            return Err(AnalysisError::input(
                "half_width_m",
                format!(
                    "{} m must exceed the body half-width B = {b} m (a sensor would be in the wall)",
                    self.half_width_m
                ),
            ));
        }
        if self.sensors.len() > MAX_SENSORS {
            return Err(AnalysisError::input(
                "sensors",
                format!("{} sensors, at most {MAX_SENSORS}", self.sensors.len()),
            ));
        }
        veer_assist::Assist::<MAX_SENSORS>::new(&self.sensors, self.settings)
            .map_err(|e| AnalysisError::input("sensors", format!("{e:?}")))?;
        Ok(())
    }
}
