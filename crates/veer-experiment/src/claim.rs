//! One claim of the paper and what the reproduction found, as the verdict
//! ([`crate::verdict`]) states it and the report ([`crate::report`]) prints it, with the
//! constants both judge it by. It depends on nothing else in the crate.

use serde::Serialize;

/// The paper's course (Fig. 4), on which Table 2 was counted: claim (a) is judged on it
/// when the plan has it, on every course otherwise.
pub const PAPER_COURSE: &str = "course-fig4";

/// A manual operator counts as colliding as the paper's people did if it collides in at
/// least this share of its series (every one of the six did in their one series).
pub const SERIES_WITH_COLLISION_MIN: f64 = 0.5;

/// The band the on/off time ratio's 95 % interval must lie in for the paper's time claim
/// (Fig. 6: 1.074) to count as reproduced: 1.074 give or take 0.125, about an eighth
/// (DESIGN.md, "Why an equivalence band for the time ratio?"). The paper's figure is the mean
/// of six people's last runs on one course, with no interval; our courses, robot speed and
/// operators are readings of the paper, not its robot; and a test of whether 1.074 lies
/// inside our own interval gets stricter with every run we add.
pub const TIME_RATIO_BAND: [f64; 2] = [0.95, 1.20];

/// Whether an interval lies inside [`TIME_RATIO_BAND`].
pub fn within_time_band(ci: [f64; 2]) -> bool {
    TIME_RATIO_BAND[0] <= ci[0] && ci[1] <= TIME_RATIO_BAND[1]
}

/// One claim of the paper and what the reproduction found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// Its letter, `a` ...
    pub id: char,
    /// The claim, as the paper makes it (paraphrased, with its table or figure).
    pub claim: String,
    /// Whether the reproduction finds it.
    pub reproduced: bool,
    /// Our figure with its interval, beside the paper's.
    pub figure: String,
    /// Where the reproduction differs in method.
    pub method: String,
}

impl Claim {
    /// `(a) CLAIM: reproduced. FIGURE. Differs in method: METHOD.`, one line.
    pub fn line(&self) -> String {
        format!(
            "({}) {}: {}. {}. Differs in method: {}.",
            self.id,
            self.claim,
            if self.reproduced {
                "reproduced"
            } else {
                "not reproduced"
            },
            self.figure,
            self.method
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_band_holds_the_papers_ratio_and_an_interval_must_lie_wholly_inside() {
        let paper = 10.12 / 9.42;
        assert!(TIME_RATIO_BAND[0] < paper && paper < TIME_RATIO_BAND[1]);
        assert!(within_time_band([1.05, 1.10]));
        // An interval that reaches out of the band does not count, at either end.
        assert!(!within_time_band([0.94, 1.00]));
        assert!(!within_time_band([1.15, 1.21]));
    }
}
