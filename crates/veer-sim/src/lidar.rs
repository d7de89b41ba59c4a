//! A simulated planar laser scanner (a 2D lidar) of the low-cost kind (RPLIDAR A1, LDS-01):
//! a turn of beams cast through the world's broadphase, Gaussian range noise, a complete
//! scan every `1 / scan_rate_hz` seconds, and REP 117 values out of range (`+inf` beyond
//! the maximum range, `-inf` below the minimum, NaN for an invalid beam).
//!
//! The assist reads the scan through [`veer_assist::scan`]: binned into
//! [`sectors`](Lidar::sectors) across [`sectors_span_rad`](Lidar::sectors_span_rad), each
//! sector one of its range sensors, after the robot's IR sensors.
//!
//! What it does not model: the scan's skew (every beam of a scan is cast from the pose at
//! the scan's time, not the pose at its own point of the turn), surface reflectance, or
//! the motor's speed wander.

use crate::geometry::{Vec2, World};
use crate::sensor::{IrModel, SensorSpec};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use veer_assist::scan::{ScanGeometry, Sectors};

/// Mixed into the run's seed for the scanner's noise stream, apart from the IR sensors'
/// and the faults' so that adding a scanner changes no other draw (any fixed value but 0
/// and the fault stream's; this one is the 64-bit golden ratio's first digits reversed).
const LIDAR_STREAM: u64 = 0x51c7_a4f7_9b97_79e3;

/// A scanner on the robot, as the `[robot.lidar]` table gives it. Defaults are a
/// low-cost scanner of the RPLIDAR A1 / LDS-01 class.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lidar {
    /// Beams per scan. Default 360 (RPLIDAR A1 datasheet: 2000 samples/s at a 5.5 Hz
    /// turn; LDS-01 datasheet: 1 degree angular resolution).
    pub beams: u32,
    /// Field of view, rad, centred on the scanner's forward axis. Default `2 pi`, a full
    /// turn (both datasheets: 360 degrees). A full turn spaces the beams `2 pi / beams`
    /// apart from straight behind; a narrower one spreads them from edge to edge.
    pub fov_rad: f64,
    /// Nearest range measured, m. Default 0.15 (RPLIDAR A1 datasheet; the LDS-01's is
    /// 0.12). A nearer object reads `-inf`.
    pub range_min_m: f64,
    /// Farthest range measured, m. Default 12 (RPLIDAR A1M8 datasheet; the LDS-01's is
    /// 3.5). Nothing within it reads `+inf`.
    pub range_max_m: f64,
    /// Range noise, m, one standard deviation, the same at every distance. Default 0.01
    /// (LDS-01 datasheet: accuracy +-10 mm from 0.12 to 0.5 m; RPLIDAR A1: under 1 % of
    /// the distance up to 3 m).
    pub noise_sd_m: f64,
    /// Probability that a beam is invalid (reads NaN), per beam and scan. Default 0.
    pub invalid_probability: f64,
    /// Complete scans per second, Hz. Default 5.5 (RPLIDAR A1 datasheet, typical; 10 at
    /// most; the LDS-01 turns at 5).
    pub scan_rate_hz: f64,
    /// Scanner position ahead of the centre of gravity, m. Default 0 (on top of the body
    /// above the centre of gravity, seeing over it).
    pub x_m: f64,
    /// Scanner position left of the centre line, m. Default 0.
    pub y_m: f64,
    /// Scanner's forward axis, rad counter-clockwise from the body's. Default 0.
    pub yaw_rad: f64,
    /// Sectors the assist bins the scan into, each one range sensor
    /// ([`veer_assist::scan::Sectors`]). Default 12.
    pub sectors: u32,
    /// Angle the sectors span, rad, centred on the heading. Default `pi` (from straight
    /// right to straight left, 15 degrees a sector by default): what the assist's laws
    /// look at; the rear half of the scan is not read.
    pub sectors_span_rad: f64,
}

impl Default for Lidar {
    fn default() -> Self {
        Lidar {
            beams: 360,
            fov_rad: TAU,
            range_min_m: 0.15,
            range_max_m: 12.0,
            noise_sd_m: 0.01,
            invalid_probability: 0.0,
            scan_rate_hz: 5.5,
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
            sectors: 12,
            sectors_span_rad: PI,
        }
    }
}

impl Lidar {
    /// Whether the field of view is a full turn.
    fn full_turn(&self) -> bool {
        self.fov_rad >= TAU - 1e-9
    }

    /// The scanner as the assist sees it: its pose, its beams' angles and its range.
    pub fn geometry(&self) -> ScanGeometry {
        let n = self.beams.max(1) as f64;
        let (first, step) = if self.full_turn() {
            (-PI, TAU / n)
        } else if self.beams <= 1 {
            (0.0, self.fov_rad)
        } else {
            (-0.5 * self.fov_rad, self.fov_rad / (n - 1.0))
        };
        ScanGeometry {
            x_m: self.x_m,
            y_m: self.y_m,
            yaw_rad: self.yaw_rad,
            angle_first_rad: first,
            angle_increment_rad: step,
            beams: self.beams as usize,
            range_min_m: self.range_min_m,
            range_max_m: self.range_max_m,
        }
    }

    /// Checks the values the assist does not ([`Lidar::sector_sensors`] checks the rest);
    /// returns the name of the first bad field and why.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        for (name, v) in [
            ("fov_rad", self.fov_rad),
            ("noise_sd_m", self.noise_sd_m),
            ("invalid_probability", self.invalid_probability),
            ("scan_rate_hz", self.scan_rate_hz),
        ] {
            if !v.is_finite() {
                return Err((name, "must be finite"));
            }
        }
        if !(self.fov_rad > 0.0 && self.fov_rad <= TAU + 1e-9) {
            return Err(("fov_rad", "must be in (0, 2 pi]"));
        }
        if self.noise_sd_m < 0.0 {
            return Err(("noise_sd_m", "must be >= 0"));
        }
        if !(0.0..=1.0).contains(&self.invalid_probability) {
            return Err(("invalid_probability", "must be in [0, 1]"));
        }
        if self.scan_rate_hz <= 0.0 {
            return Err(("scan_rate_hz", "must be > 0"));
        }
        Ok(())
    }

    /// The assist's sectors of this scanner and their range sensors, named `lidar0`
    /// (rightmost) on, for the robot's sensor list (after the IR sensors).
    ///
    /// # Errors
    /// The key at fault (`beams`, `range_min_m`, `sectors`, `y_m`, ...) and why.
    pub fn sector_sensors(&self) -> Result<(Sectors, Vec<SensorSpec>), (&'static str, String)> {
        let sectors = Sectors::new(
            self.geometry(),
            self.sectors as usize,
            self.sectors_span_rad,
        )
        .map_err(|e| match e {
            veer_assist::ConfigError::Setting { field, problem } => {
                let key = match field {
                    "scan.angle_increment_rad" | "scan.angle_first_rad" => "fov_rad",
                    "scan.sectors" if problem == veer_assist::Problem::TooLarge => {
                        return (
                            "sectors",
                            format!(
                                "{} sectors leave some without a beam of the scan \
                                 (give fewer sectors or more beams)",
                                self.sectors
                            ),
                        );
                    }
                    f => f.strip_prefix("scan.").unwrap_or(f),
                };
                let key = KEYS
                    .iter()
                    .find(|k| **k == key)
                    .copied()
                    .unwrap_or("sectors");
                (key, problem.to_string())
            }
            other => ("sectors", other.to_string()),
        })?;
        let specs = (0..sectors.len())
            .filter_map(|k| sectors.mount(k).map(|m| (k, m)))
            .map(|(k, mount)| SensorSpec {
                name: format!("lidar{k}"),
                mount,
                model: IrModel::default(),
            })
            .collect();
        Ok((sectors, specs))
    }
}

/// The keys of `[robot.lidar]`, for naming one in an error.
const KEYS: [&str; 12] = [
    "beams",
    "fov_rad",
    "range_min_m",
    "range_max_m",
    "noise_sd_m",
    "invalid_probability",
    "scan_rate_hz",
    "x_m",
    "y_m",
    "yaw_rad",
    "sectors",
    "sectors_span_rad",
];

/// Run-time state of a scanner: its latest complete scan and when the next is due.
#[derive(Clone, Debug)]
pub struct LidarState {
    /// Each beam's direction in the body frame (cos, sin).
    dirs_body: Vec<(f64, f64)>,
    /// The latest complete scan, m, REP 117 (`+inf` before the first).
    ranges: Vec<f64>,
    /// Scans taken so far.
    scans: u64,
    /// Time of the latest scan, s (`NaN` before the first).
    stamp_s: f64,
    rng: Pcg64Mcg,
}

impl LidarState {
    /// Fresh state for `spec` in a run seeded with `seed`: the first scan at `t = 0`.
    pub fn new(spec: &Lidar, seed: u64) -> LidarState {
        let g = spec.geometry();
        let dirs_body = (0..g.beams)
            .map(|i| {
                let (s, c) = g.body_angle_rad(i).sin_cos();
                (c, s)
            })
            .collect();
        LidarState {
            dirs_body,
            ranges: vec![f64::INFINITY; g.beams],
            scans: 0,
            stamp_s: f64::NAN,
            rng: Pcg64Mcg::seed_from_u64(seed ^ LIDAR_STREAM),
        }
    }

    /// The latest complete scan, one range per beam, m, REP 117.
    pub fn ranges(&self) -> &[f64] {
        &self.ranges
    }

    /// When the latest scan was taken, s, if there was one.
    pub fn stamp_s(&self) -> Option<f64> {
        (!self.stamp_s.is_nan()).then_some(self.stamp_s)
    }

    /// Scans taken so far.
    pub fn scans(&self) -> u64 {
        self.scans
    }

    /// Advances to time `t_s` at the pose `(x_m, y_m)` (centre of gravity, world frame)
    /// with heading cosine `cos_h` and sine `sin_h`: scans if one is due. Scan `k` is due at
    /// `k / scan_rate_hz`; one that a long step skipped is not made up.
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        spec: &Lidar,
        world: &World,
        t_s: f64,
        x_m: f64,
        y_m: f64,
        cos_h: f64,
        sin_h: f64,
    ) {
        let period = 1.0 / spec.scan_rate_hz;
        // Multiples of the period, so the schedule does not drift with additions.
        if t_s + 1e-9 < self.scans as f64 * period {
            return;
        }
        self.scan(spec, world, x_m, y_m, cos_h, sin_h);
        self.stamp_s = t_s;
        // The next scan's index: the first due after now.
        self.scans = ((t_s + 1e-9) / period).floor() as u64 + 1;
    }

    // Out of line: a scan's cost is counted per scan (scripts/cycle-instructions.sh).
    #[inline(never)]
    fn scan(&mut self, spec: &Lidar, world: &World, x_m: f64, y_m: f64, cos_h: f64, sin_h: f64) {
        let origin = Vec2::new(
            x_m + cos_h * spec.x_m - sin_h * spec.y_m,
            y_m + sin_h * spec.x_m + cos_h * spec.y_m,
        );
        let (min, max) = (spec.range_min_m, spec.range_max_m);
        for (r, &(c, s)) in self.ranges.iter_mut().zip(&self.dirs_body) {
            let dir = Vec2::new(cos_h * c - sin_h * s, sin_h * c + cos_h * s);
            *r = match world.cast_ray(origin, dir, max) {
                None => f64::INFINITY,
                Some(d) if d < min => f64::NEG_INFINITY,
                Some(d) => {
                    let noisy = if spec.noise_sd_m > 0.0 {
                        let z: f64 = StandardNormal.sample(&mut self.rng);
                        d + spec.noise_sd_m * z
                    } else {
                        d
                    };
                    // Noise does not take a measured range out of the window.
                    noisy.clamp(min, max)
                }
            };
            if spec.invalid_probability > 0.0 && self.rng.random::<f64>() < spec.invalid_probability
            {
                *r = f64::NAN;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;

    /// A wall along world `y = wall_y_m`, from `x = -50` to `x = 50` m.
    fn wall(wall_y_m: f64) -> World {
        World::new(&[Shape::Polyline {
            points: vec![Vec2::new(-50.0, wall_y_m), Vec2::new(50.0, wall_y_m)],
        }])
    }

    fn quiet() -> Lidar {
        Lidar {
            noise_sd_m: 0.0,
            ..Lidar::default()
        }
    }

    #[test]
    fn each_beam_reads_the_analytic_distance_to_a_wall_at_a_known_pose() {
        // The robot at (1, -0.4) heading 30 degrees left; the scanner 0.1 m ahead and 0.02
        // m left of the centre of gravity, turned 10 degrees right; a wall along y = 1.
        let spec = Lidar {
            x_m: 0.1,
            y_m: 0.02,
            yaw_rad: -10f64.to_radians(),
            ..quiet()
        };
        let world = wall(1.0);
        let h = 30f64.to_radians();
        let (x, y) = (1.0, -0.4);
        let mut st = LidarState::new(&spec, 7);
        st.advance(&spec, &world, 0.0, x, y, h.cos(), h.sin());
        let g = spec.geometry();
        let oy = y + h.sin() * spec.x_m + h.cos() * spec.y_m;
        let mut hits = 0;
        for (i, &r) in st.ranges().iter().enumerate() {
            let a = h + g.body_angle_rad(i);
            // The ray meets y = 1 at distance (1 - oy) / sin(a) if it points up.
            let want = if a.sin() > 1e-9 {
                (1.0 - oy) / a.sin()
            } else {
                f64::INFINITY
            };
            if want > spec.range_max_m {
                assert_eq!(r, f64::INFINITY, "beam {i}");
            } else {
                assert!((r - want).abs() < 1e-9, "beam {i}: {r} against {want}");
                hits += 1;
            }
        }
        assert!(hits > 150, "{hits}");
        // The beam straight ahead of the scanner (beam 180 of a full turn) looks 20 degrees
        // left in the world.
        let want = (1.0 - oy) / 20f64.to_radians().sin();
        assert!((st.ranges()[180] - want).abs() < 1e-9);
    }

    #[test]
    fn out_of_range_returns_follow_rep_117() {
        // A wall 0.1 m to the left: below the minimum range straight left, in range at a
        // slant, beyond the maximum range nearly along it.
        let spec = Lidar {
            range_max_m: 2.0,
            ..quiet()
        };
        let mut st = LidarState::new(&spec, 1);
        st.advance(&spec, &wall(0.1), 0.0, 0.0, 0.0, 1.0, 0.0);
        let r = st.ranges();
        assert_eq!(r[270], f64::NEG_INFINITY, "straight left at 0.1 m");
        assert!((r[180 + 20] - 0.1 / 20f64.to_radians().sin()).abs() < 1e-9);
        assert_eq!(r[182], f64::INFINITY, "2 degrees left: 2.9 m");
        assert_eq!(r[90], f64::INFINITY, "straight right: nothing");
        // Invalid beams read NaN; with noise, no range leaves the window.
        let spec = Lidar {
            invalid_probability: 0.5,
            noise_sd_m: 0.5,
            ..spec
        };
        let mut st = LidarState::new(&spec, 1);
        st.advance(&spec, &wall(0.5), 0.0, 0.0, 0.0, 1.0, 0.0);
        let nan = st.ranges().iter().filter(|r| r.is_nan()).count();
        assert!((120..240).contains(&nan), "{nan}");
        assert!(
            st.ranges()
                .iter()
                .filter(|r| r.is_finite())
                .all(|r| (0.15..=2.0).contains(r))
        );
    }

    #[test]
    fn scans_come_at_the_scan_rate() {
        let spec = Lidar {
            scan_rate_hz: 8.0,
            ..Lidar::default()
        };
        let world = wall(1.0);
        let mut st = LidarState::new(&spec, 3);
        let mut stamps = Vec::new();
        for k in 0..=1000 {
            // 1 ms steps, as the physics runs.
            let t = k as f64 * 0.001;
            st.advance(&spec, &world, t, 0.0, 0.0, 1.0, 0.0);
            if stamps.last() != st.stamp_s().as_ref() {
                stamps.push(st.stamp_s().unwrap());
            }
        }
        // One scan every 125 ms, from t = 0, each at its first step.
        let want: Vec<f64> = (0..=8).map(|k| k as f64 * 0.125).collect();
        assert_eq!(stamps.len(), want.len(), "{stamps:?}");
        for (s, w) in stamps.iter().zip(&want) {
            assert!((s - w).abs() < 1e-9, "{stamps:?}");
        }
        assert_eq!(st.scans(), 9);
    }

    #[test]
    fn a_seed_gives_the_same_scans_and_another_seed_others() {
        let spec = Lidar::default();
        let world = wall(1.0);
        let run = |seed| {
            let mut st = LidarState::new(&spec, seed);
            let mut all = Vec::new();
            for k in 0..5 {
                st.advance(
                    &spec,
                    &world,
                    k as f64 * 0.2,
                    0.01 * k as f64,
                    0.0,
                    1.0,
                    0.0,
                );
                all.extend(st.ranges().iter().map(|r| r.to_bits()));
            }
            all
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11), run(12));
    }

    #[test]
    fn the_default_sectors_are_twelve_valid_sensors_across_the_front() {
        let (sectors, specs) = Lidar::default().sector_sensors().unwrap();
        assert_eq!((sectors.len(), specs.len()), (12, 12));
        for (i, s) in specs.iter().enumerate() {
            assert_eq!(s.mount.validate(i), Ok(()), "{}", s.name);
            assert_eq!(s.mount.range_min_m, 0.15);
        }
        assert_eq!(specs[0].name, "lidar0");
        let bad = Lidar {
            y_m: 0.05,
            ..Lidar::default()
        };
        assert_eq!(bad.sector_sensors().unwrap_err().0, "y_m");
        let few = Lidar {
            beams: 8,
            ..Lidar::default()
        };
        assert_eq!(few.sector_sensors().unwrap_err().0, "sectors");
    }
}
