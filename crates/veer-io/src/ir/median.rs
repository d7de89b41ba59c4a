//! A median-of-three filter for distances: one spike among three samples is dropped.
//!
//! A Sharp sensor now and then returns one wild measurement (a lost return, a reflection);
//! the median of the last three drops it at the cost of one sample of delay on a real
//! step. Feed it fresh measurements only ([`FreshDetector`](super::FreshDetector)): a held
//! value counted three times would outvote the next measurement.
//!
//! Ordering: NaN (a fault) sorts below every distance, as the nearest possible, and with
//! fewer than three samples the filter gives the lower median. So one NaN among three is
//! outvoted and the nearer of the other two stands (the safe side for distances); two
//! NaN give NaN; with two samples the nearer one (or the NaN) stands. `+inf` (no return)
//! is an ordinary, farthest value: a single dropout is dropped.

/// The last up to three samples and their median.
///
/// # Example
/// ```
/// use veer_io::ir::Median3;
/// let mut m = Median3::new();
/// m.push(0.30);
/// m.push(f64::INFINITY); // a lost return
/// assert_eq!(m.push(0.31), 0.31);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Median3 {
    samples: [f64; 3],
    len: usize,
    /// Where the next sample goes.
    next: usize,
}

impl Default for Median3 {
    fn default() -> Self {
        Median3::new()
    }
}

impl Median3 {
    /// An empty filter.
    pub const fn new() -> Median3 {
        Median3 {
            samples: [f64::NAN; 3],
            len: 0,
            next: 0,
        }
    }

    /// Forgets the samples.
    pub fn reset(&mut self) {
        *self = Median3::new();
    }

    /// Adds a sample, m, and returns the median of the last three (the lower median of
    /// fewer; see the [module docs](self) for NaN).
    pub fn push(&mut self, distance_m: f64) -> f64 {
        self.samples[self.next] = distance_m;
        self.next = (self.next + 1) % 3;
        self.len = (self.len + 1).min(3);
        self.median()
    }

    /// The current median, m (NaN when empty).
    pub fn median(&self) -> f64 {
        let mut s = self.samples;
        let s = &mut s[..self.len];
        // A three-element sorting network: (0,1), (1,2), (0,1).
        for (i, j) in [(0, 1), (1, 2), (0, 1)] {
            if j < s.len() && before(s[j], s[i]) {
                s.swap(i, j);
            }
        }
        match s.len() {
            0 => f64::NAN,
            3 => s[1],
            _ => s[0],
        }
    }
}

/// Whether `a` sorts strictly before `b`: NaN before everything else.
fn before(a: f64, b: f64) -> bool {
    if a.is_nan() {
        !b.is_nan()
    } else {
        !b.is_nan() && a < b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn median_of(xs: &[f64]) -> f64 {
        let mut m = Median3::new();
        let mut out = f64::NAN;
        for &x in xs {
            out = m.push(x);
        }
        out
    }

    #[test]
    fn the_median_of_the_last_three() {
        assert_eq!(median_of(&[0.3, 0.1, 0.2]), 0.2);
        assert_eq!(median_of(&[0.1, 0.2, 0.3]), 0.2);
        assert_eq!(median_of(&[0.3, 0.2, 0.1]), 0.2);
        assert_eq!(median_of(&[0.2, 0.3, 0.1]), 0.2);
        // Only the last three count.
        assert_eq!(median_of(&[9.0, 9.0, 0.1, 0.2, 0.3]), 0.2);
        // Every permutation of three distinct values.
        for p in [
            [1, 2, 3],
            [1, 3, 2],
            [2, 1, 3],
            [2, 3, 1],
            [3, 1, 2],
            [3, 2, 1],
        ] {
            let xs = p.map(|k| k as f64 * 0.1);
            assert_eq!(median_of(&xs), 0.2, "{xs:?}");
        }
    }

    #[test]
    fn a_single_spike_is_dropped_and_a_step_passes_one_sample_late() {
        let mut m = Median3::new();
        m.push(0.30);
        m.push(0.30);
        assert_eq!(m.push(f64::INFINITY), 0.30);
        assert_eq!(m.push(0.30), 0.30);
        assert_eq!(m.push(0.30), 0.30);
        assert_eq!(m.push(0.50), 0.30);
        assert_eq!(m.push(0.50), 0.50);
    }

    #[test]
    fn faults_sort_nearest() {
        assert_eq!(median_of(&[0.3, f64::NAN, 0.5]), 0.3);
        assert!(median_of(&[0.3, f64::NAN, f64::NAN]).is_nan());
        assert_eq!(median_of(&[f64::NAN, f64::INFINITY, 0.4]), 0.4);
        // Warm-up: one sample is itself, two give the nearer.
        assert_eq!(median_of(&[0.4]), 0.4);
        assert_eq!(median_of(&[0.4, 0.2]), 0.2);
        assert!(median_of(&[0.4, f64::NAN]).is_nan());
        assert!(Median3::new().median().is_nan());
    }

    #[test]
    fn reset_forgets() {
        let mut m = Median3::new();
        m.push(0.1);
        m.push(0.1);
        m.reset();
        assert_eq!(m.push(0.7), 0.7);
    }
}
