//! A planar laser scanner (a 2D lidar) read as range sensors.
//!
//! A scan is a set of beams with one mount ([`ScanGeometry`]): `beams` ranges, beam `i` at
//! `angle_first_rad + i * angle_increment_rad` in the scanner's frame (REP 103: `x`
//! forward, `y` left, angles counter-clockwise), the scanner at `(x_m, y_m)` on the body
//! (from the centre of gravity) turned by `yaw_rad`. Ranges follow REP 117: a distance in
//! metres, `+inf` for no return within the maximum range, `-inf` for an object nearer than
//! the minimum range, NaN for an invalid measurement.
//!
//! The assist keeps a fixed state per sensor, so a scan of up to [`MAX_SCAN_BEAMS`] beams
//! is binned into [`Sectors`]: `count` equal angular sectors of the body frame across a
//! span centred on the heading, each one range sensor at the scanner's position looking
//! along the sector's centre line ([`Sectors::mount`]), which reads the nearest return
//! among the sector's beams ([`Sectors::bin`]). Perception then takes a sector's reading
//! as it takes an IR sensor's: the same guard, the same hit on the beam, the same wall
//! points of the scene. A sector's hit lies on its centre line, so a return near the
//! sector's edge is put up to `d * sin(width / 2)` across from where it was seen (2.6 cm
//! at 0.2 m for 15 degree sectors): the price of keeping the law's per-sensor state fixed.
//!
//! [`WithScan`] reads a scanner and the other range sensors as one [`RangeSensors`]: the
//! sectors are the assist's last sensors. No allocation: the scan is read into a buffer of
//! [`MAX_SCAN_BEAMS`] reals on the stack (5.8 KB in `f64`, 2.9 KB in `f32`).
use crate::error::{ConfigError, Problem};
use crate::hal::{ErrorType, RangeSensors};
use crate::mount::{SensorMount, Side};
use crate::reading::{FaultKind, Reading};
use crate::real::Real;
use crate::real::consts::{PI, TAU};

/// Most beams a scan may have: two per degree over a full turn.
pub const MAX_SCAN_BEAMS: usize = 720;

/// Most sectors a scan may be binned into.
pub const MAX_SECTORS: usize = 64;

/// Marks a beam that falls in no sector.
const NO_SECTOR: u8 = u8::MAX;

/// Where a scanner sits, where its beams point and what it resolves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanGeometry {
    /// Scanner position ahead of the centre of gravity, m.
    pub x_m: Real,
    /// Scanner position left of the centre line, m.
    pub y_m: Real,
    /// Scanner's forward axis, rad counter-clockwise from the body's.
    pub yaw_rad: Real,
    /// First beam's angle in the scanner's frame, rad counter-clockwise from its forward
    /// axis (REP 117's `angle_min`).
    pub angle_first_rad: Real,
    /// Angle from one beam to the next, rad, counter-clockwise positive.
    pub angle_increment_rad: Real,
    /// Number of beams, 1 to [`MAX_SCAN_BEAMS`].
    pub beams: usize,
    /// Nearest distance the scanner resolves, m.
    pub range_min_m: Real,
    /// Farthest distance the scanner resolves, m.
    pub range_max_m: Real,
}

impl ScanGeometry {
    /// Beam `i`'s angle in the body frame, rad (not wrapped).
    pub fn body_angle_rad(&self, i: usize) -> Real {
        self.yaw_rad + self.angle_first_rad + i as Real * self.angle_increment_rad
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ConfigError::Setting`] naming the field (`scan.beams`, `scan.range_min_m`, ...).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        for (field, v) in [
            ("scan.x_m", self.x_m),
            ("scan.y_m", self.y_m),
            ("scan.yaw_rad", self.yaw_rad),
            ("scan.angle_first_rad", self.angle_first_rad),
            ("scan.angle_increment_rad", self.angle_increment_rad),
            ("scan.range_min_m", self.range_min_m),
            ("scan.range_max_m", self.range_max_m),
        ] {
            if !v.is_finite() {
                return err(field, Problem::NonFinite);
            }
        }
        if self.beams == 0 {
            return err("scan.beams", Problem::NotPositive);
        }
        if self.beams > MAX_SCAN_BEAMS {
            return err("scan.beams", Problem::TooLarge);
        }
        if self.angle_increment_rad <= 0.0 {
            return err("scan.angle_increment_rad", Problem::NotPositive);
        }
        // At most one turn: beams past it would see what the first ones see.
        if (self.beams - 1) as Real * self.angle_increment_rad > TAU * (1.0 + 1e-6) {
            return err("scan.angle_increment_rad", Problem::TooLarge);
        }
        if self.range_min_m <= 0.0 {
            return err("scan.range_min_m", Problem::NotPositive);
        }
        if self.range_min_m >= self.range_max_m {
            return err("scan.range_min_m", Problem::NotBelowRangeMax);
        }
        Ok(())
    }
}

/// A scan binned into equal angular sectors of the body frame, each read as one range
/// sensor (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sectors {
    geometry: ScanGeometry,
    count: usize,
    /// Body-frame angle of the first (rightmost) sector's right edge, rad.
    start_rad: Real,
    /// Each sector's width, rad.
    width_rad: Real,
    /// Each beam's sector, or [`NO_SECTOR`].
    beam_sector: [u8; MAX_SCAN_BEAMS],
}

impl Sectors {
    /// `count` sectors across `span_rad` of the body frame, centred on the heading (from
    /// `-span_rad / 2` on the right to `+span_rad / 2` on the left), of a scanner with
    /// `geometry`.
    ///
    /// # Errors
    /// A bad geometry ([`ScanGeometry::validate`]); `scan.sectors` out of 1 to
    /// [`MAX_SECTORS`]; `scan.sectors_span_rad` not in (0, 2 pi]; `scan.sectors` with a
    /// sector no beam falls in (`TooLarge`: more sectors than the beams fill); a sector
    /// whose sensor would sit on the other side than it looks (`scan.y_m`,
    /// `LateralAgainstSide`: a scanner off the centre line with sectors on both sides).
    pub fn new(
        geometry: ScanGeometry,
        count: usize,
        span_rad: Real,
    ) -> Result<Sectors, ConfigError> {
        geometry.validate()?;
        let err = |field, problem| Err(ConfigError::Setting { field, problem });
        if count == 0 {
            return err("scan.sectors", Problem::NotPositive);
        }
        if count > MAX_SECTORS {
            return err("scan.sectors", Problem::TooLarge);
        }
        if !span_rad.is_finite() {
            return err("scan.sectors_span_rad", Problem::NonFinite);
        }
        if span_rad <= 0.0 {
            return err("scan.sectors_span_rad", Problem::NotPositive);
        }
        if span_rad > TAU * (1.0 + 1e-6) {
            return err("scan.sectors_span_rad", Problem::TooLarge);
        }
        let start_rad = -0.5 * span_rad;
        let width_rad = span_rad / count as Real;
        let mut beam_sector = [NO_SECTOR; MAX_SCAN_BEAMS];
        let mut filled = [false; MAX_SECTORS];
        for (i, slot) in beam_sector.iter_mut().enumerate().take(geometry.beams) {
            let rel = geometry.body_angle_rad(i) - start_rad;
            let rel = rel - TAU * crate::real::floor(rel / TAU);
            // A beam on an edge (to rounding) goes to the sector on its left, whatever the
            // rounding of its angle.
            let k = (rel / width_rad + 1e-6) as usize;
            if k < count {
                // `count <= MAX_SECTORS < NO_SECTOR`, so the cast keeps it.
                *slot = k as u8;
                filled[k] = true;
            }
        }
        if filled[..count].iter().any(|f| !f) {
            return err("scan.sectors", Problem::TooLarge);
        }
        let s = Sectors {
            geometry,
            count,
            start_rad,
            width_rad,
            beam_sector,
        };
        for k in 0..count {
            if let Some(Err(ConfigError::Sensor { field, problem, .. })) =
                s.mount(k).map(|m| m.validate(k))
            {
                let field = if field == "lateral_m" {
                    "scan.y_m"
                } else {
                    "scan"
                };
                return err(field, problem);
            }
        }
        Ok(s)
    }

    /// Number of sectors.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether there are none (never: [`Sectors::new`] refuses zero).
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The scanner.
    pub fn geometry(&self) -> &ScanGeometry {
        &self.geometry
    }

    /// Sector `k`'s centre line in the body frame, rad (sector 0 the rightmost).
    pub fn centre_rad(&self, k: usize) -> Real {
        self.start_rad + (k as Real + 0.5) * self.width_rad
    }

    /// Sector `k`'s range sensor, or `None` past the last: at the scanner's position,
    /// looking along the sector's centre line, with the scanner's range; on the left if it
    /// looks left (or straight ahead from a scanner on or left of the centre line).
    pub fn mount(&self, k: usize) -> Option<SensorMount> {
        if k >= self.count {
            return None;
        }
        let g = &self.geometry;
        let angle = self.centre_rad(k);
        let s = crate::real::sin(angle);
        let left = s > 1e-12 || (s >= -1e-12 && g.y_m >= 0.0);
        Some(SensorMount {
            side: if left { Side::Left } else { Side::Right },
            offset_m: g.x_m,
            lateral_m: g.y_m,
            beam_angle_rad: angle.clamp(-PI, PI),
            range_min_m: g.range_min_m,
            range_max_m: g.range_max_m,
        })
    }

    /// Bins one scan (`ranges`, REP 117, one per beam; missing beams count as invalid)
    /// into one reading per sector in `out` (at most [`Sectors::len`] are written):
    ///
    /// - an object nearer than the minimum range (`-inf`, or a finite range below it) in
    ///   the sector: the minimum range, as the assist counts nearer readings;
    /// - otherwise the nearest range within the scanner's window;
    /// - otherwise, if a beam saw nothing (`+inf`, or a range beyond the maximum): no return;
    /// - otherwise (every beam invalid): a [`FaultKind::NonFinite`] fault.
    ///
    /// Invalid beams (NaN) among valid ones are left out: the sector's other beams cover
    /// its angle.
    pub fn bin(&self, ranges: &[Real], out: &mut [Reading]) {
        let g = &self.geometry;
        let mut nearest = [Real::INFINITY; MAX_SECTORS];
        // Per sector: bit 0, a beam saw nothing; bit 1, an object below the minimum range.
        let mut flags = [0u8; MAX_SECTORS];
        for (&k, &r) in self.beam_sector[..g.beams].iter().zip(ranges) {
            let Some(slot) = nearest.get_mut(k as usize) else {
                continue;
            };
            if r < g.range_min_m {
                flags[k as usize] |= 2;
            } else if r <= g.range_max_m {
                *slot = slot.min(r);
            } else if r > g.range_max_m {
                flags[k as usize] |= 1;
            }
        }
        for (k, o) in out.iter_mut().enumerate().take(self.count) {
            *o = if flags[k] & 2 != 0 {
                Reading::Distance(g.range_min_m)
            } else if nearest[k].is_finite() {
                Reading::Distance(nearest[k])
            } else if flags[k] & 1 != 0 {
                Reading::NoReturn
            } else {
                Reading::Fault(FaultKind::NonFinite)
            };
        }
    }
}

/// A planar laser scanner's driver.
pub trait LaserScanner: ErrorType {
    /// Fills `ranges` (one per beam of the scanner's [`ScanGeometry`]) with the latest
    /// complete scan, REP 117 (module docs).
    ///
    /// # Errors
    /// No scan could be read (a bus error, a scanner that stopped turning).
    fn read_scan(&mut self, ranges: &mut [Real]) -> Result<(), Self::Error>;
}

/// A scanner's sectors after the other range sensors, read as one [`RangeSensors`]: of the
/// assist's `n` sensors, the first `n - sectors.len()` are read from `ranges`, the last
/// `sectors.len()` are the scan's sectors ([`Sectors::bin`]). A failed scan makes the
/// sectors (only) [`FaultKind::Hardware`] faults; a failed read of `ranges` is its error.
#[derive(Debug)]
pub struct WithScan<'a, R, S> {
    /// The other range sensors.
    pub ranges: R,
    /// The scanner.
    pub scanner: S,
    /// How its scan is binned.
    pub sectors: &'a Sectors,
}

impl<R: RangeSensors, S: LaserScanner> ErrorType for WithScan<'_, R, S> {
    type Error = R::Error;
}

impl<R: RangeSensors, S: LaserScanner> RangeSensors for WithScan<'_, R, S> {
    fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), R::Error> {
        let first = out.len().saturating_sub(self.sectors.len());
        let (others, sectors) = out.split_at_mut(first);
        self.ranges.read_ranges(others)?;
        let mut scan = [Real::NAN; MAX_SCAN_BEAMS];
        let beams = self.sectors.geometry.beams;
        if self.scanner.read_scan(&mut scan[..beams]).is_ok() {
            self.sectors.bin(&scan[..beams], sectors);
        } else {
            sectors.fill(Reading::Fault(FaultKind::Hardware));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;

    /// A full turn of 360 beams from straight behind, as a low-cost scanner gives it.
    fn turn() -> ScanGeometry {
        ScanGeometry {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
            angle_first_rad: -PI,
            angle_increment_rad: TAU / 360.0,
            beams: 360,
            range_min_m: 0.15,
            range_max_m: 12.0,
        }
    }

    #[test]
    fn sectors_cover_the_span_with_valid_sensors_on_the_side_they_look_to() {
        let s = Sectors::new(turn(), 12, PI).unwrap();
        assert_eq!(s.len(), 12);
        for k in 0..12 {
            let m = s.mount(k).unwrap();
            assert_eq!(m.validate(k), Ok(()));
            let want = -PI / 2.0 + (k as Real + 0.5) * PI / 12.0;
            assert!((m.beam_angle_rad - want).abs() < 1e-5);
            assert_eq!(m.side, if k < 6 { Side::Right } else { Side::Left });
        }
        assert_eq!(s.mount(12), None);
        // Each sector holds 15 of the 360 beams; the rear half holds none.
        let mut per = [0usize; 12];
        for &k in &s.beam_sector[..360] {
            if k != NO_SECTOR {
                per[k as usize] += 1;
            }
        }
        assert_eq!(per, [15; 12]);
    }

    #[test]
    fn a_sector_reads_its_nearest_return_with_rep_117_out_of_range_values() {
        let s = Sectors::new(turn(), 4, PI).unwrap();
        // Beam 180 looks straight ahead: sectors 2 (0..45 deg) and 1 (-45..0 deg).
        let mut r = [Real::INFINITY; 360];
        r[185] = 2.0; // 5 deg left
        r[190] = 1.5; // 10 deg left, nearer
        r[175] = Real::NAN; // invalid, ignored
        r[170] = 3.0;
        r[100] = Real::NEG_INFINITY; // -80 deg: nearer than the minimum
        r[101] = 0.5;
        // 44..91 deg: every beam of sector 3 invalid
        r[224..272].fill(Real::NAN);
        let mut out = [Reading::NoReturn; 4];
        s.bin(&r, &mut out);
        assert_eq!(
            out,
            [
                Reading::Distance(0.15),
                Reading::Distance(3.0),
                Reading::Distance(1.5),
                Reading::Fault(FaultKind::NonFinite)
            ]
        );
        // Beyond the maximum is no return; a finite range below the minimum is the minimum.
        let mut r = [20.0; 360];
        r[200] = 0.05;
        s.bin(&r, &mut out);
        assert_eq!(
            out,
            [
                Reading::NoReturn,
                Reading::NoReturn,
                Reading::Distance(0.15),
                Reading::NoReturn
            ]
        );
    }

    #[test]
    fn a_turned_scanner_bins_by_body_angle_and_bad_layouts_are_refused() {
        // Turned a quarter left: its beam 90 (-90 deg in its frame) looks straight ahead.
        let g = ScanGeometry {
            yaw_rad: PI / 2.0,
            ..turn()
        };
        let s = Sectors::new(g, 2, 0.2).unwrap();
        let mut r = [Real::INFINITY; 360];
        r[91] = 1.0; // 1 deg left of ahead
        r[88] = 2.0; // 2 deg right of ahead
        let mut out = [Reading::NoReturn; 2];
        s.bin(&r, &mut out);
        assert_eq!(out, [Reading::Distance(2.0), Reading::Distance(1.0)]);
        let setting = |e: Result<Sectors, ConfigError>| match e {
            Err(ConfigError::Setting { field, problem }) => Some((field, problem)),
            _ => None,
        };
        // More sectors than beams fill.
        assert_eq!(
            setting(Sectors::new(turn(), 64, 0.5)),
            Some(("scan.sectors", Problem::TooLarge))
        );
        assert_eq!(
            setting(Sectors::new(turn(), 0, PI)),
            Some(("scan.sectors", Problem::NotPositive))
        );
        let many = ScanGeometry {
            beams: 721,
            ..turn()
        };
        assert_eq!(
            setting(Sectors::new(many, 4, PI)),
            Some(("scan.beams", Problem::TooLarge))
        );
        // Off the centre line, the sectors looking to the other side cannot be sensors.
        let off = ScanGeometry {
            y_m: 0.05,
            ..turn()
        };
        assert_eq!(
            setting(Sectors::new(off, 4, PI)),
            Some(("scan.y_m", Problem::LateralAgainstSide))
        );
        let near = ScanGeometry {
            range_min_m: 12.0,
            ..turn()
        };
        assert_eq!(
            setting(Sectors::new(near, 4, PI)),
            Some(("scan.range_min_m", Problem::NotBelowRangeMax))
        );
    }

    struct Ir(Result<(), ()>);
    impl ErrorType for Ir {
        type Error = ();
    }
    impl RangeSensors for Ir {
        fn read_ranges(&mut self, out: &mut [Reading]) -> Result<(), ()> {
            self.0?;
            out.fill(Reading::Distance(0.3));
            Ok(())
        }
    }
    struct Lidar(Option<Real>);
    impl ErrorType for Lidar {
        type Error = Infallible;
    }
    impl LaserScanner for Lidar {
        fn read_scan(&mut self, ranges: &mut [Real]) -> Result<(), Infallible> {
            ranges.fill(self.0.unwrap_or(Real::NAN));
            Ok(())
        }
    }
    struct Broken;
    impl ErrorType for Broken {
        type Error = ();
    }
    impl LaserScanner for Broken {
        fn read_scan(&mut self, _: &mut [Real]) -> Result<(), ()> {
            Err(())
        }
    }

    #[test]
    fn the_sectors_follow_the_other_sensors_and_a_failed_scan_faults_them_only() {
        let sectors = Sectors::new(turn(), 2, PI).unwrap();
        let mut out = [Reading::NoReturn; 4];
        let mut both = WithScan {
            ranges: Ir(Ok(())),
            scanner: Lidar(Some(1.0)),
            sectors: &sectors,
        };
        both.read_ranges(&mut out).unwrap();
        assert_eq!(
            out,
            [
                Reading::Distance(0.3),
                Reading::Distance(0.3),
                Reading::Distance(1.0),
                Reading::Distance(1.0)
            ]
        );
        let mut broken = WithScan {
            ranges: Ir(Ok(())),
            scanner: Broken,
            sectors: &sectors,
        };
        broken.read_ranges(&mut out).unwrap();
        assert_eq!(out[1], Reading::Distance(0.3));
        assert_eq!(out[2..], [Reading::Fault(FaultKind::Hardware); 2]);
        let mut ir_failed = WithScan {
            ranges: Ir(Err(())),
            scanner: Lidar(None),
            sectors: &sectors,
        };
        assert_eq!(ir_failed.read_ranges(&mut out), Err(()));
    }
}
