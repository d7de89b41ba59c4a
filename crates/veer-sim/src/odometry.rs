//! Wheel-encoder odometry as the assist sees it: the forward speed from counts of a
//! quantised encoder over each control period, with noise, and an injectable invalid window.
//!
//! Defaults: the paper's 500 PPR encoders read in quadrature (2000 counts per turn) on a
//! 0.03 m wheel (the paper gives no wheel size; a 6 cm wheel suits a 0.26 m robot): one
//! count is 94 um of travel, 9.4 mm/s at a 10 ms control period. Noise proportional to the
//! speed, 2 % (wheel slip; an assumption): a wheel at rest reads exactly zero, as a real
//! encoder does. What it does not model: wheel slip as a bias, or the two
//! rear wheels differing in a turn (it reads the body's `u_x`).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The encoder and the odometry faults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Encoder {
    /// Exact speed, no quantisation or noise (the model veer used before). Default false.
    pub ideal: bool,
    /// Counts per wheel revolution after decoding. Default 2000 (500 PPR, quadrature).
    pub counts_per_rev: u32,
    /// Wheel radius, m. Default 0.03 (assumed).
    pub wheel_radius_m: f64,
    /// Standard deviation of the noise on each speed estimate as a fraction of the true
    /// speed (wheel slip). Default 0.02.
    pub slip_noise_fraction: f64,
    /// Start of a window in which odometry reports NaN, s (fault injection). Default: none.
    pub invalid_from_s: Option<f64>,
    /// Length of that window, s. Default 1.0.
    pub invalid_for_s: f64,
}

impl Default for Encoder {
    fn default() -> Self {
        Encoder {
            ideal: false,
            counts_per_rev: 2000,
            wheel_radius_m: 0.03,
            slip_noise_fraction: 0.02,
            invalid_from_s: None,
            invalid_for_s: 1.0,
        }
    }
}

impl Encoder {
    /// Travel per count, m.
    pub fn metres_per_count(&self) -> f64 {
        core::f64::consts::TAU * self.wheel_radius_m / self.counts_per_rev as f64
    }

    /// Checks the values; returns the name of the first bad field and why.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        if self.counts_per_rev == 0 {
            return Err(("counts_per_rev", "must be at least 1"));
        }
        if !(self.wheel_radius_m.is_finite() && self.wheel_radius_m > 0.0) {
            return Err(("wheel_radius_m", "must be a finite number > 0"));
        }
        if !(self.slip_noise_fraction.is_finite()
            && (0.0..=1.0).contains(&self.slip_noise_fraction))
        {
            return Err(("slip_noise_fraction", "must be in [0, 1]"));
        }
        if self.invalid_from_s.is_some_and(|t| !t.is_finite()) {
            return Err(("invalid_from_s", "must be finite"));
        }
        if !(self.invalid_for_s.is_finite() && self.invalid_for_s >= 0.0) {
            return Err(("invalid_for_s", "must be a finite number >= 0"));
        }
        Ok(())
    }
}

/// Run-time state: the wheel's travel and the count at the last read.
#[derive(Clone, Copy, Debug, Default)]
pub struct OdometryState {
    travel_m: f64,
    last_count: i64,
    last_read_s: f64,
}

impl OdometryState {
    /// Adds `distance_m` of wheel travel (signed, forward positive).
    pub fn advance(&mut self, distance_m: f64) {
        self.travel_m += distance_m;
    }

    /// The speed the encoder reports at `t_s` for a true speed `true_mps`, m/s.
    pub fn read<R: Rng + ?Sized>(
        &mut self,
        enc: &Encoder,
        t_s: f64,
        true_mps: f64,
        rng: &mut R,
    ) -> f64 {
        // An invalid window only hides the reading: the encoder counts and the noise is drawn
        // as without it, so the run shares its draws with the same seed's run without it.
        let invalid = enc
            .invalid_from_s
            .is_some_and(|from| t_s >= from && t_s < from + enc.invalid_for_s);
        if enc.ideal {
            return if invalid { f64::NAN } else { true_mps };
        }
        let count = (self.travel_m / enc.metres_per_count()).floor() as i64;
        let dt = t_s - self.last_read_s;
        let speed = if dt > 0.0 {
            (count - self.last_count) as f64 * enc.metres_per_count() / dt
        } else {
            0.0
        };
        self.last_count = count;
        self.last_read_s = t_s;
        // One draw per read whatever the speed, so runs stay comparable seed by seed.
        let z: f64 = StandardNormal.sample(rng);
        if invalid {
            return f64::NAN;
        }
        speed * (1.0 + enc.slip_noise_fraction * z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn speed_is_quantised_by_the_count() {
        let enc = Encoder {
            slip_noise_fraction: 0.0,
            ..Encoder::default()
        };
        let q = enc.metres_per_count();
        assert!((q - 9.42478e-5).abs() < 1e-9);
        let mut st = OdometryState::default();
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        // 0.3 m/s for 10 ms is 3 mm = 31.8 counts: reads 31 or 32 counts' worth.
        let mut reads = Vec::new();
        for k in 1..=100 {
            st.advance(0.003);
            reads.push(st.read(&enc, k as f64 * 0.01, 0.3, &mut rng));
        }
        for r in &reads {
            let counts = r * 0.01 / q;
            assert!(
                (counts - counts.round()).abs() < 1e-6 && (31.0..=32.0).contains(&counts.round())
            );
        }
        let mean = reads.iter().sum::<f64>() / reads.len() as f64;
        assert!((mean - 0.3).abs() < q / 0.01 / 100.0 + 1e-9, "{mean}");
    }

    #[test]
    fn a_wheel_at_rest_reads_exactly_zero() {
        let mut st = OdometryState::default();
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        st.advance(0.01);
        st.read(&Encoder::default(), 0.01, 1.0, &mut rng);
        assert!((1..100).all(|k| st.read(
            &Encoder::default(),
            0.01 + k as f64 * 0.01,
            0.0,
            &mut rng
        ) == 0.0));
    }

    #[test]
    fn the_invalid_window_reads_nan() {
        let enc = Encoder {
            invalid_from_s: Some(1.0),
            ..Encoder::default()
        };
        let mut st = OdometryState::default();
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        assert!(st.read(&enc, 0.99, 0.3, &mut rng).is_finite());
        assert!(st.read(&enc, 1.0, 0.3, &mut rng).is_nan());
        assert!(st.read(&enc, 1.99, 0.3, &mut rng).is_nan());
        assert!(st.read(&enc, 2.0, 0.3, &mut rng).is_finite());
    }
}
