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
