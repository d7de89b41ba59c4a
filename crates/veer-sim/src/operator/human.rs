//! A human-like driver for manual runs: it follows the course's centre line with the
//! two-point visual control model of steering, sees the world late, trembles, sometimes
//! stops paying attention, wants to drive at its own speed, and moves a joystick whose two
//! voltages are read by an ADC and mapped by eq. 30-31.
//!
//! Steering (Salvucci & Gray 2004, "A two-point visual control model of steering"): two
//! points on the centre line, a near one `d_near` and a far one `d_far` ahead (by arc length)
//! of the robot's projection on the path, are seen at angles `theta_near`, `theta_far`
//! relative to the heading (counter-clockwise positive). The steering angle changes at
//!
//! ```text
//! d(delta)/dt = g (k_far theta_far' + k_near theta_near' + k_I theta_near)
//! ```
//!
//! with `g` a gain scale; `delta` is the integral, clamped to the joystick's range.
//!
//! Throttle: a PI law on the error between a preferred speed and the perceived forward
//! speed gives a force; the force and `delta` are turned into stick voltages by the inverse
//! of eq. 30-31.
//!
//! Imperfections:
//! - delay: every step's percept (both angles and the speed) goes into a ring buffer; the
//!   driver acts on the newest percept at least `delay_s` old (so the delay is rounded up
//!   to a whole control step). Until the first percept is that old the stick stays centred.
//! - noise: an Ornstein-Uhlenbeck process (first-order low-pass filtered Gaussian) with a set
//!   standard deviation and corner frequency is added to each stick voltage. It is advanced
//!   with its exact discretisation, so its statistics do not depend on the control step.
//! - lapses: lapses start as a Poisson process; during one (exponentially distributed
//!   length) the stick voltages are held as they were and the steering integrator and
//!   speed integrator are frozen.
//! - the ADC: voltages are clamped to `0..adc_full_scale_v` and quantised to
//!   `adc_bits` bits before eq. 30-31.
//!
//! What it does not do: look at the obstacles or the range sensors (it trusts the centre
//! line), slow down for bends, or model the arm's neuromuscular dynamics beyond the noise.
//! It needs a course path of at least two distinct points.

use super::Operator;
use crate::sim::Observation;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::f64::consts::PI;
use veer_assist::{Joystick, OperatorCommand};

/// Names of the skilled-to-unskilled set, from skilled (`operator-1`, who seldom collides)
/// to unskilled (`operator-6`): the spread the course suite, the benchmark, the fault
/// campaign and `veer tune` drive with.
pub const NAMES: [&str; 6] = [
    "operator-1",
    "operator-2",
    "operator-3",
    "operator-4",
    "operator-5",
    "operator-6",
];

/// Names of the set calibrated to the paper's Table 2, the operators of the paper's
/// experiment (`experiments/paper.toml`): six model people who each collide in most
/// manual series on `course-fig4`, 1-3 times per series before a clean run, as every one
/// of the paper's six did (12 collisions in 6 series). `person-k` is not the paper's
/// operator k: they differ in speed and steadiness, not in rank (DESIGN.md, "Why are the
/// paper's experiment's operators a set of their own?").
pub const PERSONS: [&str; 6] = [
    "person-1", "person-2", "person-3", "person-4", "person-5", "person-6",
];

/// Every built-in operator's name: the skilled-to-unskilled set, then the Table 2 set.
pub fn known_names() -> impl Iterator<Item = &'static str> {
    NAMES.iter().chain(PERSONS.iter()).copied()
}

/// Everything that makes one driver differ from another. Every field has a default (the
/// skilled `operator-1`), so a scenario may set only what it changes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HumanParams {
    /// Perception-reaction delay, s. Default 0.18: a simple visual reaction time and the
    /// effective delay of human tracking models (McRuer & Jex 1967 report 0.1-0.3 s).
    pub delay_s: f64,
    /// Near point look-ahead along the path, m. Default 0.25 (about 0.5 s ahead at the
    /// robot's speed; Salvucci & Gray place the near point just ahead of the vehicle).
    pub near_lookahead_m: f64,
    /// Far point look-ahead along the path, m. Default 0.9 (about 2 s ahead, the time
    /// headway of Salvucci & Gray's far point, scaled to the robot's 0.47 m/s).
    pub far_lookahead_m: f64,
    /// Gain on the far angle's rate, rad of steering per rad. Default 0.8: Salvucci &
    /// Gray's ordering `k_far > k_near`, values tuned by simulation on course-fig4 for the
    /// 0.16 m wheelbase.
    pub k_far: f64,
    /// Gain on the near angle's rate, rad per rad. Default 0.4 (tuned as `k_far`).
    pub k_near: f64,
    /// Gain on the near angle itself, rad of steering per second per rad. Default 0.6
    /// (tuned as `k_far`).
    pub k_i_per_s: f64,
    /// Scale on all three steering gains (1 = as given). Default 1.
    pub gain_scale: f64,
    /// Standard deviation of the steering stick noise, V (1 V is 16.2 deg by eq. 30).
    /// Default 0.05 (about 0.8 deg: assumed, a steady hand).
    pub steer_noise_std_v: f64,
    /// Corner frequency of the steering noise, Hz. Default 0.5 (assumed: human remnant
    /// power lies mostly below 1-2 Hz).
    pub steer_noise_corner_hz: f64,
    /// Standard deviation of the throttle stick noise, V (1 V is 0.23 N by eq. 31).
    /// Default 0.05 (assumed).
    pub force_noise_std_v: f64,
    /// Corner frequency of the throttle noise, Hz. Default 0.3 (assumed).
    pub force_noise_corner_hz: f64,
    /// Rate at which lapses of attention start, 1/s (Poisson). Default 0.03 (one per 33 s:
    /// assumed for a rested, attentive operator).
    pub lapse_rate_per_s: f64,
    /// Mean length of a lapse, s (exponential). Default 0.4 (assumed).
    pub lapse_mean_s: f64,
    /// Preferred forward speed, m/s. Default 0.47 (the top speed with full stick is about
    /// 0.49 m/s; the paper's manual runs took 9.42 s on average, Fig. 6).
    pub speed_mps: f64,
    /// Proportional gain of the speed law, N per m/s. Default 3 (assumed; it saturates the
    /// stick when starting).
    pub speed_kp_n_per_mps: f64,
    /// Integral gain of the speed law, N per m (per m/s and s). Default 1.5 (assumed; it
    /// removes the offset the drive resistance would leave).
    pub speed_ki_n_per_m: f64,
    /// ADC resolution, bits. Default 10 (assumed; the paper does not give it).
    pub adc_bits: u32,
    /// ADC full scale, V: voltages are clamped to `0..adc_full_scale_v`. Default 5 (the
    /// joystick's 0-5 V).
    pub adc_full_scale_v: f64,
}

impl Default for HumanParams {
    fn default() -> Self {
        HumanParams {
            delay_s: 0.18,
            near_lookahead_m: 0.25,
            far_lookahead_m: 0.9,
            k_far: 0.8,
            k_near: 0.4,
            k_i_per_s: 0.6,
            gain_scale: 1.0,
            steer_noise_std_v: 0.05,
            steer_noise_corner_hz: 0.5,
            force_noise_std_v: 0.05,
            force_noise_corner_hz: 0.3,
            lapse_rate_per_s: 0.03,
            lapse_mean_s: 0.4,
            speed_mps: 0.47,
            speed_kp_n_per_mps: 3.0,
            speed_ki_n_per_m: 1.5,
            adc_bits: 10,
            adc_full_scale_v: 5.0,
        }
    }
}

impl HumanParams {
    /// Checks every field; the error names the field and says what it must be.
    ///
    /// # Errors
    /// `(field, requirement)` for the first field out of range.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let nonneg = |v: f64, name: &'static str| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err((name, format!("must be a finite number >= 0 (got {v})")))
            }
        };
        let pos = |v: f64, name: &'static str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((name, format!("must be a finite number > 0 (got {v})")))
            }
        };
        nonneg(self.delay_s, "delay_s")?;
        if self.delay_s > 5.0 {
            return Err((
                "delay_s",
                format!("must be at most 5 s (got {})", self.delay_s),
            ));
        }
        pos(self.near_lookahead_m, "near_lookahead_m")?;
        pos(self.far_lookahead_m, "far_lookahead_m")?;
        nonneg(self.k_far, "k_far")?;
        nonneg(self.k_near, "k_near")?;
        nonneg(self.k_i_per_s, "k_i_per_s")?;
        nonneg(self.gain_scale, "gain_scale")?;
        nonneg(self.steer_noise_std_v, "steer_noise_std_v")?;
        pos(self.steer_noise_corner_hz, "steer_noise_corner_hz")?;
        nonneg(self.force_noise_std_v, "force_noise_std_v")?;
        pos(self.force_noise_corner_hz, "force_noise_corner_hz")?;
        nonneg(self.lapse_rate_per_s, "lapse_rate_per_s")?;
        nonneg(self.lapse_mean_s, "lapse_mean_s")?;
        nonneg(self.speed_mps, "speed_mps")?;
        nonneg(self.speed_kp_n_per_mps, "speed_kp_n_per_mps")?;
        nonneg(self.speed_ki_n_per_m, "speed_ki_n_per_m")?;
        if !(1..=24).contains(&self.adc_bits) {
            return Err((
                "adc_bits",
                format!("must be between 1 and 24 (got {})", self.adc_bits),
            ));
        }
        pos(self.adc_full_scale_v, "adc_full_scale_v")?;
        Ok(())
    }

    /// The ADC's step, V: full scale over `2^bits - 1` codes.
    pub fn adc_step_v(&self) -> f64 {
        self.adc_full_scale_v / f64::from((1u32 << self.adc_bits) - 1)
    }
}

/// The six built-in operators, skilled to unskilled. Columns in the order of
/// [`HumanParams`]' first sixteen fields (ADC as default).
#[rustfmt::skip]
const TABLE: [[f64; 16]; 6] = [
    // delay near  far   kfar knear kI   gain  sStd  sHz  fStd  fHz  lapse lapMean speed kp   ki
    [0.18, 0.25, 0.90, 0.80, 0.40, 0.60, 1.00, 0.05, 0.5, 0.05, 0.3, 0.03, 0.40, 0.47, 3.0, 1.5],
    [0.25, 0.25, 0.85, 0.80, 0.40, 0.60, 1.05, 0.10, 0.6, 0.06, 0.3, 0.06, 0.55, 0.48, 3.0, 1.5],
    [0.31, 0.22, 0.80, 0.75, 0.40, 0.60, 1.10, 0.14, 0.6, 0.08, 0.3, 0.10, 0.65, 0.49, 3.0, 1.5],
    [0.36, 0.22, 0.75, 0.75, 0.40, 0.65, 1.10, 0.15, 0.6, 0.10, 0.4, 0.14, 0.75, 0.52, 3.5, 1.5],
    [0.41, 0.20, 0.72, 0.70, 0.45, 0.70, 1.10, 0.16, 0.7, 0.12, 0.4, 0.17, 0.85, 0.55, 4.0, 1.5],
    [0.46, 0.20, 0.70, 0.70, 0.45, 0.70, 1.10, 0.18, 0.8, 0.15, 0.5, 0.20, 0.95, 0.60, 4.0, 1.5],
];

/// The Table 2 set ([`PERSONS`]), columns as [`TABLE`]. Calibrated on `course-fig4`
/// driving manually in the experiment's series (master seed 1, not the experiment's 2015;
/// `crates/veer-experiment/tests/operators.rs`), aiming at Table 2's pooled rate (2
/// collisions per series, a collision in two thirds of the trials); the test holds each to
/// 1-3 collisions per series and a collision in at least 60 % of series, the six means
/// summing to 10-14 (the paper's 12; docs/experiment.md).
/// The reaction delay sets most of the rate (above about 0.4 s the two-point steering
/// overshoots the jog); each person gets there another way:
/// 1. brisk (full speed), a steady hand, few lapses, late (0.48 s);
/// 2. slow (0.41 m/s), a shaky hand on both sticks, late (0.48 s);
/// 3. steady and unhurried (0.46 m/s), the latest (0.49 s);
/// 4. quick (0.31 s) but often inattentive: a lapse every 3.6 s, 1 s long on average;
/// 5. brisk, noisy, corrects weakly (gain 0.8), 0.39 s;
/// 6. slow (0.43 m/s), weak gains (0.9), lapses of 0.9 s every 5.6 s, 0.41 s.
#[rustfmt::skip]
const TABLE2: [[f64; 16]; 6] = [
    // delay near  far   kfar knear kI   gain  sStd  sHz  fStd  fHz  lapse lapMean speed kp   ki
    [0.48, 0.22, 0.75, 0.75, 0.40, 0.65, 1.10, 0.10, 0.6, 0.10, 0.4, 0.08, 0.50, 0.49, 4.0, 1.5],
    [0.48, 0.22, 0.75, 0.75, 0.40, 0.65, 1.10, 0.24, 0.8, 0.15, 0.4, 0.12, 0.70, 0.41, 3.5, 1.5],
    [0.49, 0.22, 0.75, 0.75, 0.40, 0.65, 1.10, 0.11, 0.6, 0.10, 0.4, 0.08, 0.60, 0.46, 3.5, 1.5],
    [0.31, 0.22, 0.75, 0.75, 0.40, 0.65, 1.10, 0.12, 0.6, 0.10, 0.4, 0.28, 1.00, 0.47, 3.5, 1.5],
    [0.39, 0.22, 0.75, 0.75, 0.40, 0.65, 0.80, 0.18, 0.6, 0.10, 0.4, 0.10, 0.50, 0.49, 4.0, 1.5],
    [0.41, 0.22, 0.75, 0.75, 0.40, 0.65, 0.90, 0.13, 0.6, 0.10, 0.4, 0.18, 0.90, 0.43, 3.5, 1.5],
];

fn from_row(r: &[f64; 16]) -> HumanParams {
    HumanParams {
        delay_s: r[0],
        near_lookahead_m: r[1],
        far_lookahead_m: r[2],
        k_far: r[3],
        k_near: r[4],
        k_i_per_s: r[5],
        gain_scale: r[6],
        steer_noise_std_v: r[7],
        steer_noise_corner_hz: r[8],
        force_noise_std_v: r[9],
        force_noise_corner_hz: r[10],
        lapse_rate_per_s: r[11],
        lapse_mean_s: r[12],
        speed_mps: r[13],
        speed_kp_n_per_mps: r[14],
        speed_ki_n_per_m: r[15],
        ..HumanParams::default()
    }
}

/// The built-in operator called `name` (one of [`NAMES`] or [`PERSONS`]), if there is one.
///
/// # Example
/// ```
/// use veer_sim::operator::human;
/// let skilled = human::named("operator-1").unwrap();
/// let unskilled = human::named("operator-6").unwrap();
/// assert!(skilled.delay_s < unskilled.delay_s);
/// assert!(human::named("person-4").is_some());
/// assert!(human::named("operator-7").is_none());
/// ```
pub fn named(name: &str) -> Option<HumanParams> {
    let find = |names: &[&str; 6], table: &[[f64; 16]; 6]| {
        names
            .iter()
            .position(|n| *n == name)
            .map(|i| from_row(&table[i]))
    };
    find(&NAMES, &TABLE).or_else(|| find(&PERSONS, &TABLE2))
}

/// `n` operators drawn at random (deterministic in `seed`).
///
/// Each draws a skill `u ~ U(0, 1)` (0 = like `operator-1`, 1 = like `operator-6`); every
/// parameter of the table is the linear interpolation between those two operators at `u`
/// (so the parameters are correlated, as skill moves them together), times an independent
/// log-normal factor `exp(0.15 z)`, `z ~ N(0, 1)` (individual differences of about 15 %).
/// The ADC is the default one.
pub fn population(seed: u64, n: usize) -> Vec<HumanParams> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let u: f64 = rng.random::<f64>();
            let mut row = [0.0; 16];
            for (j, v) in row.iter_mut().enumerate() {
                let z: f64 = StandardNormal.sample(&mut rng);
                let base = TABLE[0][j] + u * (TABLE[5][j] - TABLE[0][j]);
                *v = base * (0.15 * z).exp();
            }
            from_row(&row)
        })
        .collect()
}

/// What the driver saw at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Percept {
    t_s: f64,
    theta_near_rad: f64,
    theta_far_rad: f64,
    speed_mps: f64,
}

/// The course's centre line with its arc length.
#[derive(Clone, Debug)]
struct Path {
    points: Vec<[f64; 2]>,
    /// Arc length at each point, m.
    s_m: Vec<f64>,
}

impl Path {
    fn new(points_m: &[[f64; 2]]) -> Option<Path> {
        let mut points: Vec<[f64; 2]> = Vec::with_capacity(points_m.len());
        for p in points_m {
            if points
                .last()
                .is_none_or(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-9)
            {
                points.push(*p);
            }
        }
        if points.len() < 2 {
            return None;
        }
        let mut s_m = vec![0.0];
        for w in points.windows(2) {
            let last = *s_m.last().expect("non-empty");
            s_m.push(last + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        Some(Path { points, s_m })
    }

    /// Arc length of the closest point on the path.
    fn project(&self, x: f64, y: f64) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for i in 0..self.points.len() - 1 {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0);
            let (px, py) = (a[0] + t * dx, a[1] + t * dy);
            let d2 = (x - px).powi(2) + (y - py).powi(2);
            if d2 < best.0 {
                best = (d2, self.s_m[i] + t * len2.sqrt());
            }
        }
        best.1
    }

    /// The point at arc length `s`, extended along the end segments beyond the ends.
    fn at(&self, s: f64) -> [f64; 2] {
        let n = self.points.len();
        let i = self.s_m.partition_point(|&v| v <= s).clamp(1, n - 1) - 1;
        let (a, b) = (self.points[i], self.points[i + 1]);
        let len = self.s_m[i + 1] - self.s_m[i];
        let t = (s - self.s_m[i]) / len;
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }
}

/// An Ornstein-Uhlenbeck process: stationary standard deviation `std`, autocorrelation
/// `exp(-2 pi f_c tau)`.
#[derive(Clone, Copy, Debug)]
struct Ou {
    std: f64,
    corner_hz: f64,
    x: f64,
}

impl Ou {
    /// Exact update over `dt_s` with the standard normal draw `z`.
    fn advance(&mut self, dt_s: f64, z: f64) {
        let a = (-2.0 * PI * self.corner_hz * dt_s).exp();
        self.x = a * self.x + self.std * (1.0 - a * a).sqrt() * z;
    }
}

/// The human-like driver. See the module docs for the model.
#[derive(Clone, Debug)]
pub struct Human {
    params: HumanParams,
    path: Path,
    joystick: Joystick,
    rng: Pcg64Mcg,
    percepts: VecDeque<Percept>,
    last_used: Option<Percept>,
    last_t_s: Option<f64>,
    steer_rad: f64,
    speed_error_int_m: f64,
    steer_noise: Ou,
    force_noise: Ou,
    lapse_until_s: f64,
    voltages_v: (f64, f64),
}

impl Human {
    /// A driver with `params` following the centre line `path_m` (world frame, m).
    ///
    /// # Errors
    /// A message if the parameters are out of range (naming the field) or the path has
    /// fewer than two distinct points.
    pub fn new(params: HumanParams, path_m: &[[f64; 2]]) -> Result<Human, String> {
        params
            .validate()
            .map_err(|(f, why)| format!("`{f}` {why}"))?;
        let path = Path::new(path_m).ok_or_else(|| {
            "a human operator needs a course path (`course.path`) of at least two distinct points"
                .to_string()
        })?;
        // Room for the delay at a 1 ms control step; a finer step grows it once.
        let capacity = (params.delay_s / 0.001).ceil() as usize + 4;
        let mut h = Human {
            params,
            path,
            joystick: Joystick::default(),
            rng: Pcg64Mcg::seed_from_u64(0),
            percepts: VecDeque::with_capacity(capacity),
            last_used: None,
            last_t_s: None,
            steer_rad: 0.0,
            speed_error_int_m: 0.0,
            steer_noise: Ou {
                std: params.steer_noise_std_v,
                corner_hz: params.steer_noise_corner_hz,
                x: 0.0,
            },
            force_noise: Ou {
                std: params.force_noise_std_v,
                corner_hz: params.force_noise_corner_hz,
                x: 0.0,
            },
            lapse_until_s: f64::NEG_INFINITY,
            voltages_v: (0.0, 0.0),
        };
        h.reset(0);
        Ok(h)
    }

    /// The parameters.
    pub fn params(&self) -> &HumanParams {
        &self.params
    }

    /// The stick voltages `(V_s, V_f)` of the last command, V, after clamping and
    /// quantisation (eq. 30-31's inputs).
    pub fn voltages_v(&self) -> (f64, f64) {
        self.voltages_v
    }

    /// Whether the last command was given during a lapse of attention.
    pub fn in_lapse(&self) -> bool {
        self.last_t_s.is_some_and(|t| t < self.lapse_until_s)
    }

    fn quantise(&self, v: f64) -> f64 {
        let q = self.params.adc_step_v();
        let full = self.params.adc_full_scale_v;
        ((v.clamp(0.0, full) / q).round() * q).clamp(0.0, full)
    }

    fn perceive(&self, obs: &Observation) -> Percept {
        let s = &obs.state;
        let s0 = self.path.project(s.x_m, s.y_m);
        let angle = |d: f64| {
            let p = self.path.at(s0 + d);
            let a = (p[1] - s.y_m).atan2(p[0] - s.x_m) - s.heading_rad;
            // Wrap to (-pi, pi]: the heading is continuous, not reduced.
            let w = a.rem_euclid(2.0 * PI);
            if w > PI { w - 2.0 * PI } else { w }
        };
        Percept {
            t_s: obs.t_s,
            theta_near_rad: angle(self.params.near_lookahead_m),
            theta_far_rad: angle(self.params.far_lookahead_m),
            speed_mps: s.ux_mps,
        }
    }

    fn steer_range_rad(&self) -> (f64, f64) {
        let j = &self.joystick;
        let lo = j.steer_gain_rad_per_v() * (j.v_min_v() - j.v0_v());
        let hi = j.steer_gain_rad_per_v() * (j.v_max_v() - j.v0_v());
        (lo, hi)
    }
}

impl Operator for Human {
    fn reset(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
        self.percepts.clear();
        self.last_used = None;
        self.last_t_s = None;
        self.steer_rad = 0.0;
        self.speed_error_int_m = 0.0;
        // Start the noise from its stationary distribution, not from zero.
        let z1: f64 = StandardNormal.sample(&mut self.rng);
        let z2: f64 = StandardNormal.sample(&mut self.rng);
        self.steer_noise.x = self.params.steer_noise_std_v * z1;
        self.force_noise.x = self.params.force_noise_std_v * z2;
        self.lapse_until_s = f64::NEG_INFINITY;
        let v0 = self.joystick.v0_v();
        self.voltages_v = (self.quantise(v0), self.quantise(v0));
    }

    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        let p = &self.params;
        let t = obs.t_s;
        let dt = self.last_t_s.map_or(0.0, |l| (t - l).max(0.0));
        self.last_t_s = Some(t);

        // The same draws every step, whatever happens, so runs stay comparable.
        let z_s: f64 = StandardNormal.sample(&mut self.rng);
        let z_f: f64 = StandardNormal.sample(&mut self.rng);
        let u_lapse: f64 = self.rng.random::<f64>();
        let u_len: f64 = self.rng.random::<f64>();
        self.steer_noise.advance(dt, z_s);
        self.force_noise.advance(dt, z_f);

        let now = self.perceive(obs);
        self.percepts.push_back(now);
        let target = t - p.delay_s + 1e-9;
        while self.percepts.len() >= 2 && self.percepts[1].t_s <= target {
            self.percepts.pop_front();
        }
        let seen = self.percepts[0];
        let ready = seen.t_s <= target;

        let lapsing = t < self.lapse_until_s;
        if !lapsing && dt > 0.0 && u_lapse < 1.0 - (-p.lapse_rate_per_s * dt).exp() {
            // Exponential length by inversion; at least one step.
            self.lapse_until_s = t + (-p.lapse_mean_s * (1.0 - u_len).ln()).max(dt * 0.5);
        }
        if t < self.lapse_until_s {
            self.last_used = ready.then_some(seen);
            let (vs, vf) = self.voltages_v;
            return self.joystick.command(vs, vf, t);
        }
        if !ready {
            let v0 = self.quantise(self.joystick.v0_v());
            self.voltages_v = (v0, v0);
            return self.joystick.command(v0, v0, t);
        }

        // Steering: the two-point model on the delayed percept.
        let (far_rate, near_rate) = match self.last_used {
            Some(l) if seen.t_s > l.t_s => {
                let h = seen.t_s - l.t_s;
                (
                    (seen.theta_far_rad - l.theta_far_rad) / h,
                    (seen.theta_near_rad - l.theta_near_rad) / h,
                )
            }
            _ => (0.0, 0.0),
        };
        self.last_used = Some(seen);
        let rate = p.gain_scale
            * (p.k_far * far_rate + p.k_near * near_rate + p.k_i_per_s * seen.theta_near_rad);
        let (lo, hi) = self.steer_range_rad();
        self.steer_rad = (self.steer_rad + rate * dt).clamp(lo, hi);

        // Throttle: PI on the perceived speed, with the integral frozen while saturated
        // in the direction of the error (anti-windup).
        let j = self.joystick;
        let f_max = j.full_forward_n();
        let f_min = j.force_gain_n_per_v() * (j.v_min_v() - j.v0_v());
        let err = p.speed_mps - seen.speed_mps;
        let raw = p.speed_kp_n_per_mps * err + p.speed_ki_n_per_m * self.speed_error_int_m;
        let force = if obs.in_goal {
            0.0
        } else {
            if (raw < f_max || err < 0.0) && (raw > f_min || err > 0.0) {
                self.speed_error_int_m += err * dt;
            }
            raw.clamp(f_min, f_max)
        };

        let vs = j.v0_v() + self.steer_rad / j.steer_gain_rad_per_v() + self.steer_noise.x;
        let vf = j.v0_v() + force / j.force_gain_n_per_v() + self.force_noise.x;
        self.voltages_v = (self.quantise(vs), self.quantise(vf));
        let (vs, vf) = self.voltages_v;
        j.command(vs, vf, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_projection_and_extension() {
        let p = Path::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0]]).unwrap();
        assert_eq!(p.points.len(), 3);
        assert!((p.project(0.5, 0.2) - 0.5).abs() < 1e-12);
        assert!((p.project(1.3, 0.6) - 1.6).abs() < 1e-12);
        assert_eq!(p.at(1.5), [1.0, 0.5]);
        assert_eq!(p.at(-0.5), [-0.5, 0.0]);
        assert_eq!(p.at(3.0), [1.0, 2.0]);
        assert!(Path::new(&[[0.0, 0.0], [0.0, 0.0]]).is_none());
    }

    #[test]
    fn ou_variance_is_stationary_and_step_independent() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        for dt in [0.001, 0.01, 0.05] {
            let mut ou = Ou {
                std: 2.0,
                corner_hz: 1.0,
                x: 0.0,
            };
            let n = (400.0 / dt) as usize;
            let mut s2 = 0.0;
            for _ in 0..n {
                ou.advance(dt, StandardNormal.sample(&mut rng));
                s2 += ou.x * ou.x;
            }
            let std = (s2 / n as f64).sqrt();
            assert!((std - 2.0).abs() < 0.2, "dt {dt}: std {std}");
        }
    }

    #[test]
    fn named_operators_validate_and_are_ordered() {
        let all: Vec<HumanParams> = NAMES.iter().map(|n| named(n).unwrap()).collect();
        for (n, p) in NAMES.iter().zip(&all) {
            assert!(p.validate().is_ok(), "{n}");
        }
        for w in all.windows(2) {
            assert!(w[0].delay_s < w[1].delay_s);
            assert!(w[0].steer_noise_std_v < w[1].steer_noise_std_v);
            assert!(w[0].lapse_rate_per_s < w[1].lapse_rate_per_s);
            assert!(w[0].speed_mps < w[1].speed_mps);
        }
        assert_eq!(named("operator-1").unwrap(), HumanParams::default());
    }

    #[test]
    fn the_table2_set_is_known_valid_and_not_six_copies() {
        let all: Vec<HumanParams> = PERSONS.iter().map(|n| named(n).unwrap()).collect();
        assert!(all.iter().all(|p| p.validate().is_ok()));
        let names: Vec<&str> = known_names().collect();
        assert_eq!(names.len(), 12);
        assert!(names.contains(&"person-6") && names.contains(&"operator-1"));
        // A spread of speed and steadiness, not one driver six times.
        let spread = |f: fn(&HumanParams) -> f64| {
            let v: Vec<f64> = all.iter().map(f).collect();
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!(spread(|p| p.speed_mps) >= 0.05);
        assert!(spread(|p| p.steer_noise_std_v) >= 0.1);
        assert!(spread(|p| p.lapse_rate_per_s) >= 0.15);
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn population_is_deterministic_and_valid() {
        let a = population(7, 20);
        assert_eq!(a, population(7, 20));
        assert_ne!(a, population(8, 20));
        assert!(a.iter().all(|p| p.validate().is_ok()));
    }

    #[test]
    fn bad_params_name_the_field() {
        let p = HumanParams {
            far_lookahead_m: -1.0,
            ..HumanParams::default()
        };
        let e = Human::new(p, &[[0.0, 0.0], [1.0, 0.0]]).unwrap_err();
        assert!(e.contains("far_lookahead_m"), "{e}");
        let e = Human::new(HumanParams::default(), &[]).unwrap_err();
        assert!(e.contains("course.path"), "{e}");
    }
}
