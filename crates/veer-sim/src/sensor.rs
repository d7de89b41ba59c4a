//! Infrared range sensors as cheap Sharp-type sensors behave: a ray cast from the mount,
//! a valid window, noise that grows with distance, sample-and-hold updates with a jittered
//! period and latency, fold-back below the minimum range, optional beam width, and injected
//! faults (dropouts, dead sensors, stuck readings, bias).
//!
//! Defaults are the Sharp GP2Y0A21YK0F's datasheet values (measuring period 38.3 ms
//! ± 9.6 ms, output settling within 5 ms, 10-80 cm range, fold-back below 10 cm);
//! [`IrModel::idealised`] is the model veer used before (clamped near range, 20 ms, no
//! jitter or latency), one scenario key away (`robot.sensor_model.base = "idealised"`).
//!
//! What it does not model: the sensor's analogue voltage curve itself (readings are
//! distances), surface reflectance, or cross-talk between sensors.

use crate::geometry::{Vec2, World};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use veer_assist::{FaultKind, Reading};

/// What a sensor reports for an obstacle nearer than its minimum range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NearBehaviour {
    /// Reports the minimum range (an idealised sensor).
    Clamp,
    /// Reports a farther distance, as real Sharp sensors do (the default): their output
    /// voltage peaks near the minimum range and falls again for nearer objects. Modelled as
    /// `d_min^2 / d`, which is beyond the maximum range (no return) for very near objects.
    #[default]
    FoldBack,
}

/// Fault injection, off by default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Faults {
    /// Probability, per sensor update, that the update is lost and the sensor reports no
    /// return (a dropout). Default 0.
    pub dropout_probability: f64,
    /// Rate, per second, at which the sensor gets stuck on its current reading. Default 0.
    pub stuck_rate_per_s: f64,
    /// How long a stuck reading lasts, s. Default 0.5.
    pub stuck_duration_s: f64,
    /// Constant bias added to every distance, m. Default 0.
    pub bias_m: f64,
    /// Report stuck readings as [`FaultKind::Stale`] faults instead of the stuck value (a
    /// driver that detects a frozen sensor). Default false.
    pub stuck_reports_fault: bool,
    /// The sensor never returns anything (a dead emitter or a cut wire read as "no echo").
    /// Default false.
    pub dead: bool,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            dropout_probability: 0.0,
            stuck_rate_per_s: 0.0,
            stuck_duration_s: 0.5,
            bias_m: 0.0,
            stuck_reports_fault: false,
            dead: false,
        }
    }
}

/// The sensor's behaviour, shared by all sensors unless a scenario sets one per sensor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IrModel {
    /// What an obstacle nearer than the minimum range reads as. Default `fold-back`
    /// (GP2Y0A21 datasheet, output voltage against distance).
    pub near: NearBehaviour,
    /// Noise standard deviation at zero distance, m. Default 0.002.
    pub noise_sd_m: f64,
    /// Growth of the noise standard deviation with the square of distance, 1/m: the
    /// standard deviation is `noise_sd_m + noise_sd_per_m2 * d^2` (Sharp sensors measure by
    /// triangulation, so their resolution falls with the square of distance). Default
    /// 0.02 (1.5 cm at 0.8 m).
    pub noise_sd_per_m2: f64,
    /// Mean time between updates, s (the sensor holds its reading between them). Default
    /// 0.0383 (GP2Y0A21 datasheet: measuring period 38.3 ms +- 9.6 ms).
    pub update_period_s: f64,
    /// Each period is `update_period_s` plus a uniform draw in `+-update_jitter_s`, s.
    /// Default 0.0096 (the datasheet's tolerance).
    pub update_jitter_s: f64,
    /// Delay between sampling and the reading becoming visible, s. Default 0.005 (datasheet:
    /// the output settles within 5.0 ms of a measurement).
    pub latency_s: f64,
    /// Number of rays in the beam (nearest wins). Default 1.
    pub beam_rays: u32,
    /// Full beam width, rad, over which the rays spread evenly. Default 0.
    pub beam_width_rad: f64,
    /// Injected faults.
    pub faults: Faults,
}

impl Default for IrModel {
    fn default() -> Self {
        IrModel {
            near: NearBehaviour::FoldBack,
            noise_sd_m: 0.002,
            noise_sd_per_m2: 0.02,
            update_period_s: 0.0383,
            update_jitter_s: 0.0096,
            latency_s: 0.005,
            beam_rays: 1,
            beam_width_rad: 0.0,
            faults: Faults::default(),
        }
    }
}

impl IrModel {
    /// The sensor veer modelled before the datasheet defaults: near range clamped to the
    /// minimum, a fixed 20 ms period, no latency; the same noise.
    pub fn idealised() -> IrModel {
        IrModel {
            near: NearBehaviour::Clamp,
            update_period_s: 0.02,
            update_jitter_s: 0.0,
            latency_s: 0.0,
            ..IrModel::default()
        }
    }

    /// A noiseless sensor that updates every `period_s` exactly, clamps near range, with no
    /// latency and no faults.
    pub fn ideal(period_s: f64) -> IrModel {
        IrModel {
            noise_sd_m: 0.0,
            noise_sd_per_m2: 0.0,
            update_period_s: period_s,
            ..IrModel::idealised()
        }
    }

    /// Checks the values; returns the name of the first bad field and why.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        let f = &self.faults;
        let checks: [(&'static str, f64, bool, &'static str); 10] = [
            (
                "noise_sd_m",
                self.noise_sd_m,
                self.noise_sd_m >= 0.0,
                "must be >= 0",
            ),
            (
                "noise_sd_per_m2",
                self.noise_sd_per_m2,
                self.noise_sd_per_m2 >= 0.0,
                "must be >= 0",
            ),
            (
                "update_period_s",
                self.update_period_s,
                self.update_period_s > 0.0,
                "must be > 0",
            ),
            (
                "update_jitter_s",
                self.update_jitter_s,
                (0.0..self.update_period_s).contains(&self.update_jitter_s),
                "must be in [0, update_period_s)",
            ),
            (
                "latency_s",
                self.latency_s,
                self.latency_s >= 0.0,
                "must be >= 0",
            ),
            (
                "beam_width_rad",
                self.beam_width_rad,
                (0.0..std::f64::consts::PI).contains(&self.beam_width_rad),
                "must be in [0, pi)",
            ),
            (
                "faults.dropout_probability",
                f.dropout_probability,
                (0.0..=1.0).contains(&f.dropout_probability),
                "must be in [0, 1]",
            ),
            (
                "faults.stuck_rate_per_s",
                f.stuck_rate_per_s,
                f.stuck_rate_per_s >= 0.0,
                "must be >= 0",
            ),
            (
                "faults.stuck_duration_s",
                f.stuck_duration_s,
                f.stuck_duration_s >= 0.0,
                "must be >= 0",
            ),
            ("faults.bias_m", f.bias_m, true, ""),
        ];
        for (name, v, ok, why) in checks {
            if !v.is_finite() {
                return Err((name, "must be finite"));
            }
            if !ok {
                return Err((name, why));
            }
        }
        if self.beam_rays == 0 {
            return Err(("beam_rays", "must be at least 1"));
        }
        Ok(())
    }
}

/// How far beyond its maximum range a sensor casts its rays, as a multiple of that range:
/// noise can still bring a wall a little beyond the window into range.
pub const CAST_REACH_PER_RANGE: f64 = 1.25;

/// A sensor placed on the robot: body-frame pose, window, and behaviour.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSpec {
    /// Name used in logs (`range_NAME_m`).
    pub name: String,
    /// Mount on the body (shared with the assist).
    pub mount: veer_assist::SensorMount,
    /// Behaviour.
    pub model: IrModel,
}

/// A sample waiting out its latency.
#[derive(Clone, Copy, Debug)]
struct Pending {
    visible_at_s: f64,
    reading: Reading,
}

/// Run-time state of one sensor.
#[derive(Clone, Debug)]
pub struct SensorState {
    next_update_s: f64,
    held: Reading,
    /// Up to a few samples in flight (latency longer than the period).
    pending: [Option<Pending>; 4],
    /// The earliest `visible_at_s` among `pending`, s (`+inf`: none): until then there is
    /// nothing to publish.
    next_visible_s: f64,
    stuck_until_s: f64,
    stuck_value: Reading,
    /// Precomputed ray directions in the body frame (cos, sin of beam angle offsets).
    rays_body: [(f64, f64); 8],
    n_rays: usize,
}

impl SensorState {
    /// Fresh state for `spec`: first update at `t = 0`, reading no return until then.
    pub fn new(spec: &SensorSpec) -> SensorState {
        let n = (spec.model.beam_rays as usize).clamp(1, 8);
        let mut rays_body = [(0.0, 0.0); 8];
        for (k, r) in rays_body.iter_mut().enumerate().take(n) {
            let frac = if n == 1 {
                0.0
            } else {
                k as f64 / (n - 1) as f64 - 0.5
            };
            let a = spec.mount.beam_angle_rad + frac * spec.model.beam_width_rad;
            *r = (a.cos(), a.sin());
        }
        SensorState {
            next_update_s: 0.0,
            held: Reading::NoReturn,
            pending: [None; 4],
            next_visible_s: f64::INFINITY,
            stuck_until_s: f64::NEG_INFINITY,
            stuck_value: Reading::NoReturn,
            rays_body,
            n_rays: n,
        }
    }

    /// The reading the sensor currently reports.
    pub fn reading(&self) -> Reading {
        self.held
    }

    /// Advances the sensor to time `t_s` given the robot pose; samples if an update is due.
    /// `cos_h`, `sin_h`: heading of the body; `(x, y)`: centre of gravity in the world.
    #[allow(clippy::too_many_arguments)]
    pub fn advance<R: Rng + ?Sized>(
        &mut self,
        spec: &SensorSpec,
        world: &World,
        t_s: f64,
        x_m: f64,
        y_m: f64,
        cos_h: f64,
        sin_h: f64,
        rng: &mut R,
        fault_rng: &mut R,
    ) {
        let model = &spec.model;
        // Publish samples whose latency has passed (none before the earliest is due).
        if self.next_visible_s <= t_s + 1e-12 {
            let mut next = f64::INFINITY;
            for slot in &mut self.pending {
                if let Some(p) = *slot {
                    if p.visible_at_s <= t_s + 1e-12 {
                        self.held = p.reading;
                        *slot = None;
                    } else {
                        next = next.min(p.visible_at_s);
                    }
                }
            }
            self.next_visible_s = next;
        }
        if t_s + 1e-12 < self.next_update_s {
            return;
        }
        let mut period = model.update_period_s;
        if model.update_jitter_s > 0.0 {
            period += model.update_jitter_s * (2.0 * rng.random::<f64>() - 1.0);
        }
        self.next_update_s += period;
        if self.next_update_s <= t_s {
            // Far behind (a long step): resynchronise rather than sample many times.
            self.next_update_s = t_s + period;
        }
        let sample = self.sample(spec, world, t_s, x_m, y_m, cos_h, sin_h, rng, fault_rng);
        if model.latency_s <= 0.0 {
            self.held = sample;
        } else {
            let visible_at_s = t_s + model.latency_s;
            // Keep the slot that frees first; with latency up to 4 periods nothing is lost.
            let slot = self
                .pending
                .iter_mut()
                .min_by(|a, b| {
                    let ka = a.map_or(f64::NEG_INFINITY, |p| p.visible_at_s);
                    let kb = b.map_or(f64::NEG_INFINITY, |p| p.visible_at_s);
                    ka.total_cmp(&kb)
                })
                .expect("four slots");
            let replaced = slot.is_some();
            *slot = Some(Pending {
                visible_at_s,
                reading: sample,
            });
            self.next_visible_s = if replaced {
                // A sample still in flight was dropped: the earliest is worked out anew.
                self.pending
                    .iter()
                    .flatten()
                    .map(|p| p.visible_at_s)
                    .fold(f64::INFINITY, f64::min)
            } else {
                self.next_visible_s.min(visible_at_s)
            };
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn sample<R: Rng + ?Sized>(
        &mut self,
        spec: &SensorSpec,
        world: &World,
        t_s: f64,
        x_m: f64,
        y_m: f64,
        cos_h: f64,
        sin_h: f64,
        rng: &mut R,
        fault_rng: &mut R,
    ) -> Reading {
        let model = &spec.model;
        let faults = &model.faults;
        // Faults draw from their own stream, in a fixed order, and the live reading below is
        // measured (its noise drawn) whatever they do: a faulted run shares every other
        // draw with the same seed's run without the fault (DESIGN.md, common random numbers).
        if faults.stuck_rate_per_s > 0.0 && t_s >= self.stuck_until_s {
            let p = 1.0 - (-faults.stuck_rate_per_s * model.update_period_s).exp();
            if fault_rng.random::<f64>() < p {
                self.stuck_until_s = t_s + faults.stuck_duration_s;
                self.stuck_value = self.held;
            }
        }
        let dropped = faults.dropout_probability > 0.0
            && fault_rng.random::<f64>() < faults.dropout_probability;
        let live = Self::measure(
            spec,
            &self.rays_body[..self.n_rays],
            world,
            x_m,
            y_m,
            cos_h,
            sin_h,
            rng,
        );
        if t_s < self.stuck_until_s {
            return if faults.stuck_reports_fault {
                Reading::Fault(FaultKind::Stale)
            } else {
                self.stuck_value
            };
        }
        if faults.dead || dropped {
            return Reading::NoReturn;
        }
        live
    }

    /// The live reading: the nearest hit over the beam's rays (directions in the body
    /// frame), the near behaviour, noise and bias.
    #[allow(clippy::too_many_arguments)]
    fn measure<R: Rng + ?Sized>(
        spec: &SensorSpec,
        rays_body: &[(f64, f64)],
        world: &World,
        x_m: f64,
        y_m: f64,
        cos_h: f64,
        sin_h: f64,
        rng: &mut R,
    ) -> Reading {
        let model = &spec.model;
        let mount = &spec.mount;
        let faults = &model.faults;
        // The beam: nearest hit over the rays, out to the maximum range.
        let ox = x_m + cos_h * mount.offset_m - sin_h * mount.lateral_m;
        let oy = y_m + sin_h * mount.offset_m + cos_h * mount.lateral_m;
        let origin = Vec2::new(ox, oy);
        let mut nearest = f64::INFINITY;
        // Cast a little beyond the window so noise can still bring a far wall into range.
        let reach = mount.range_max_m * CAST_REACH_PER_RANGE;
        for &(c, s) in rays_body {
            let dir = Vec2::new(cos_h * c - sin_h * s, sin_h * c + cos_h * s);
            if let Some(d) = world.cast_ray(origin, dir, reach.min(nearest)) {
                nearest = nearest.min(d);
            }
        }
        if !nearest.is_finite() {
            return Reading::NoReturn;
        }
        let mut d = nearest;
        if d < mount.range_min_m {
            d = match model.near {
                NearBehaviour::Clamp => mount.range_min_m,
                NearBehaviour::FoldBack => mount.range_min_m * mount.range_min_m / d.max(1e-9),
            };
        }
        let sd = model.noise_sd_m + model.noise_sd_per_m2 * d * d;
        if sd > 0.0 {
            let z: f64 = StandardNormal.sample(rng);
            d += sd * z;
        }
        d += faults.bias_m;
        if d > mount.range_max_m {
            Reading::NoReturn
        } else {
            // A reading below the window (noise, bias) is what the sensor reports; the
            // assist treats it as the minimum range.
            Reading::Distance(d.max(0.0))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;
    use veer_assist::SensorMount;

    fn wall_at(y: f64) -> World {
        World::new(&[Shape::Segment {
            a: Vec2::new(-10.0, y),
            b: Vec2::new(10.0, y),
        }])
    }

    fn spec(model: IrModel) -> SensorSpec {
        SensorSpec {
            name: "lf".into(),
            mount: SensorMount::left(0.1, 0.08),
            model,
        }
    }

    fn read(
        spec: &SensorSpec,
        world: &World,
        t: f64,
        state: &mut SensorState,
        rng: &mut Pcg64Mcg,
    ) -> Reading {
        // Faults draw from a stream of their own, as in the simulator (here seeded anew from
        // the test's one stream at every read).
        let mut fault_rng = Pcg64Mcg::seed_from_u64(rng.random());
        state.advance(spec, world, t, 0.0, 0.0, 1.0, 0.0, rng, &mut fault_rng);
        state.reading()
    }

    /// Asserts that a reading is a distance of `expected_m` (to 1e-12 m).
    fn assert_distance(r: Reading, expected_m: f64) {
        let d = r.distance_m().unwrap_or(f64::NAN);
        assert!(
            (d - expected_m).abs() < 1e-12,
            "{r:?}, expected {expected_m} m"
        );
    }

    #[test]
    fn ideal_sensor_reads_the_wall_distance() {
        let s = spec(IrModel::ideal(0.01));
        let mut st = SensorState::new(&s);
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        // Sensor at y = 0.08 looking +y; wall at y = 0.38: 0.30 m.
        let r = read(&s, &wall_at(0.38), 0.0, &mut st, &mut rng);
        assert!((r.distance_m().unwrap() - 0.30).abs() < 1e-12);
        // Beyond 0.8 m: no return.
        let mut st = SensorState::new(&s);
        assert_eq!(
            read(&s, &wall_at(1.0), 0.0, &mut st, &mut rng),
            Reading::NoReturn
        );
    }

    #[test]
    fn near_behaviour_clamp_and_fold_back() {
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let near = wall_at(0.13); // 0.05 m from the sensor
        let s = spec(IrModel::ideal(0.01));
        let mut st = SensorState::new(&s);
        assert_distance(read(&s, &near, 0.0, &mut st, &mut rng), 0.10);
        let s = spec(IrModel {
            near: NearBehaviour::FoldBack,
            ..IrModel::ideal(0.01)
        });
        let mut st = SensorState::new(&s);
        // 0.1^2 / 0.05 = 0.2 m: a near wall reads as farther away.
        assert_distance(read(&s, &near, 0.0, &mut st, &mut rng), 0.20);
        let mut st = SensorState::new(&s);
        // 0.1^2 / 0.01 = 1.0 m: beyond range, reads as free space.
        assert_eq!(
            read(&s, &wall_at(0.09), 0.0, &mut st, &mut rng),
            Reading::NoReturn
        );
    }

    #[test]
    fn sample_and_hold_and_latency() {
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let s = spec(IrModel {
            latency_s: 0.015,
            ..IrModel::ideal(0.02)
        });
        let mut st = SensorState::new(&s);
        let (w1, w2) = (wall_at(0.38), wall_at(0.48));
        assert_eq!(read(&s, &w1, 0.0, &mut st, &mut rng), Reading::NoReturn); // sampled, not yet visible
        assert_distance(read(&s, &w2, 0.015, &mut st, &mut rng), 0.30);
        // The 0.02 s sample (0.40 m) shows at 0.035 s; until then the old value holds.
        assert_distance(read(&s, &w2, 0.02, &mut st, &mut rng), 0.30);
        assert_distance(read(&s, &w1, 0.034, &mut st, &mut rng), 0.30);
        assert_distance(read(&s, &w1, 0.035, &mut st, &mut rng), 0.40);
    }

    #[test]
    fn samples_in_flight_show_in_order_each_after_its_latency() {
        // Latency of 2.5 periods: three samples in flight at once.
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let s = spec(IrModel {
            latency_s: 0.025,
            ..IrModel::ideal(0.01)
        });
        let mut st = SensorState::new(&s);
        // The wall at 0.30 + 0.01 k m for the sample at k * 0.01 s.
        let wall = |k: usize| wall_at(0.38 + 0.01 * k as f64);
        for step in 0..200 {
            let t = step as f64 * 0.001;
            let k = step / 10; // the sample period this step is in
            let r = read(&s, &wall(k), t, &mut st, &mut rng);
            // The newest sample whose latency has passed: taken at `t - 0.025` or before.
            match (step as f64 - 25.0) / 10.0 {
                x if x < 0.0 => assert_eq!(r, Reading::NoReturn, "{t} s"),
                x => assert_distance(r, 0.30 + 0.01 * x.floor()),
            }
        }
    }

    #[test]
    fn noise_grows_with_distance() {
        let sd_at = |y: f64| {
            let s = spec(IrModel {
                update_period_s: 0.001,
                update_jitter_s: 0.0,
                latency_s: 0.0,
                ..IrModel::default()
            });
            let mut st = SensorState::new(&s);
            let mut rng = Pcg64Mcg::seed_from_u64(7);
            let w = wall_at(y);
            let xs: Vec<f64> = (0..4000)
                .filter_map(|i| read(&s, &w, i as f64 * 0.001, &mut st, &mut rng).distance_m())
                .collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt()
        };
        // expected sd: 0.002 + 0.02 d^2: 0.0028 at 0.2 m, 0.0092 at 0.6 m
        let (near, far) = (sd_at(0.28), sd_at(0.68));
        assert!((near / 0.0028 - 1.0).abs() < 0.1, "{near}");
        assert!((far / 0.0092 - 1.0).abs() < 0.1, "{far}");
    }

    #[test]
    fn faults_dropout_stuck_bias() {
        let w = wall_at(0.38);
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let faults = Faults {
            dropout_probability: 0.3,
            ..Faults::default()
        };
        let s = spec(IrModel {
            faults,
            ..IrModel::ideal(0.001)
        });
        let mut st = SensorState::new(&s);
        let n = (0..5000)
            .filter(|i| read(&s, &w, *i as f64 * 0.001, &mut st, &mut rng) == Reading::NoReturn)
            .count();
        assert!((n as f64 / 5000.0 - 0.3).abs() < 0.03, "{n}");

        let s = spec(IrModel {
            faults: Faults {
                bias_m: 0.05,
                ..Faults::default()
            },
            ..IrModel::ideal(0.001)
        });
        let mut st = SensorState::new(&s);
        assert_distance(read(&s, &w, 0.0, &mut st, &mut rng), 0.35);

        let faults = Faults {
            stuck_rate_per_s: 1e6,
            stuck_duration_s: 0.1,
            stuck_reports_fault: true,
            ..Faults::default()
        };
        let s = spec(IrModel {
            faults,
            ..IrModel::ideal(0.001)
        });
        let mut st = SensorState::new(&s);
        assert_eq!(
            read(&s, &w, 0.0, &mut st, &mut rng),
            Reading::Fault(FaultKind::Stale)
        );
    }

    #[test]
    fn update_periods_follow_the_datasheet() {
        // Default: 38.3 ms +- 9.6 ms between updates, each visible 5 ms after its sample.
        let s = spec(IrModel {
            noise_sd_m: 0.0,
            noise_sd_per_m2: 0.0,
            ..IrModel::default()
        });
        let mut st = SensorState::new(&s);
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let mut changes = Vec::new();
        let mut last = Reading::NoReturn;
        for i in 0..20_000 {
            let t = i as f64 * 1e-4;
            // The wall moves 1 mm per 0.1 ms step, so every sample differs.
            let r = read(&s, &wall_at(0.2 + i as f64 * 1e-5), t, &mut st, &mut rng);
            if r != last {
                changes.push(t);
                last = r;
            }
        }
        let gaps: Vec<f64> = changes.windows(2).map(|w| w[1] - w[0]).collect();
        let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
        assert!((mean - 0.0383).abs() < 0.002, "{mean}");
        assert!(
            gaps.iter()
                .all(|g| (0.0287 - 2e-4..=0.0479 + 2e-4).contains(g))
        );
        assert!(gaps.iter().any(|g| *g < 0.032) && gaps.iter().any(|g| *g > 0.044));
        assert!(
            (changes[0] - 0.005).abs() < 2e-4,
            "first visible at {}",
            changes[0]
        );
    }

    #[test]
    fn a_dead_sensor_never_returns() {
        let s = spec(IrModel {
            faults: Faults {
                dead: true,
                ..Faults::default()
            },
            ..IrModel::ideal(0.001)
        });
        let mut st = SensorState::new(&s);
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        assert!((0..100).all(
            |i| read(&s, &wall_at(0.2), i as f64 * 1e-3, &mut st, &mut rng) == Reading::NoReturn
        ));
    }

    #[test]
    fn beam_width_takes_the_nearest_ray() {
        // A post ahead-left that only an off-axis ray sees.
        let w = World::new(&[Shape::Circle {
            centre: Vec2::new(0.35, 0.40),
            radius_m: 0.03,
        }]);
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let narrow = spec(IrModel::ideal(0.01));
        let mut st = SensorState::new(&narrow);
        assert_eq!(read(&narrow, &w, 0.0, &mut st, &mut rng), Reading::NoReturn);
        let wide = spec(IrModel {
            beam_rays: 7,
            beam_width_rad: 1.2,
            ..IrModel::ideal(0.01)
        });
        let mut st = SensorState::new(&wide);
        assert!(
            read(&wide, &w, 0.0, &mut st, &mut rng)
                .distance_m()
                .is_some()
        );
    }
}
