//! A check of the experiment's outcome: what is checked, whether it holds, and the numbers
//! behind it. The paper's claim ([`crate::report`]), the suite's checks of an assist that
//! does no harm ([`crate::suite`]) and the benchmark's ([`crate::benchmark`]) are all of
//! this one type, which depends on nothing else in the crate.

use serde::Serialize;

/// Checks of the paper's claim.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// What is checked.
    pub name: String,
    /// Whether it holds.
    pub pass: bool,
    /// The numbers behind it.
    pub detail: String,
}
