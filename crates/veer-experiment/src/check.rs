//! A check of the experiment's outcome: what is checked, whether it holds, and the numbers
//! behind it. The paper's claim ([`crate::report`]), the suite's checks of an assist that
//! does no harm ([`crate::suite`]) and the benchmark's ([`crate::benchmark`]) are all of
//! this one type, which depends on nothing else in the crate.
//!
//! A check over nothing (no course it applies to, no collision to take a share of) is
//! neither passed nor failed: it is *not applicable* (`applicable: false`, `pass: false`),
//! reads so wherever it is printed, and does not fail the command.

use serde::Serialize;

/// Checks of the paper's claim.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// What is checked.
    pub name: String,
    /// Whether it holds (false when it is not applicable).
    pub pass: bool,
    /// Whether there was anything to check (false: a check over zero items).
    pub applicable: bool,
    /// The numbers behind it.
    pub detail: String,
}

impl Check {
    /// A check that applies: `pass` says whether it holds.
    pub fn new(name: impl Into<String>, pass: bool, detail: impl Into<String>) -> Check {
        Check {
            name: name.into(),
            pass,
            applicable: true,
            detail: detail.into(),
        }
    }

    /// A check over zero items: neither passed nor failed.
    pub fn not_applicable(name: impl Into<String>, detail: impl Into<String>) -> Check {
        Check {
            name: name.into(),
            pass: false,
            applicable: false,
            detail: detail.into(),
        }
    }

    /// `new` if there is anything to check (`items > 0`), else `not_applicable`.
    pub fn over(
        items: usize,
        name: impl Into<String>,
        pass: bool,
        detail: impl Into<String>,
    ) -> Check {
        if items > 0 {
            Check::new(name, pass, detail)
        } else {
            Check::not_applicable(name, detail)
        }
    }

    /// Whether it applies and does not hold: what makes a command exit with a failure.
    pub fn failed(&self) -> bool {
        self.applicable && !self.pass
    }

    /// `pass`, `FAIL` or `not applicable`, as the report and the console print it.
    pub fn verdict(&self) -> &'static str {
        match (self.applicable, self.pass) {
            (false, _) => "not applicable",
            (true, true) => "pass",
            (true, false) => "FAIL",
        }
    }

    /// `[verdict] name: detail`, one line.
    pub fn line(&self) -> String {
        format!("[{}] {}: {}", self.verdict(), self.name, self.detail)
    }
}

/// `n` and the noun, singular for one: `1 collision`, `0 collisions`, `2 collisions`.
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_over_nothing_is_not_applicable_and_does_not_fail() {
        let c = Check::over(0, "on every clear course", true, "0 such courses");
        assert!(!c.applicable && !c.pass && !c.failed());
        assert_eq!(c.verdict(), "not applicable");
        assert_eq!(
            c.line(),
            "[not applicable] on every clear course: 0 such courses"
        );
        let held = Check::over(2, "x", true, "d");
        assert!(held.applicable && held.pass && !held.failed());
        assert_eq!(held.line(), "[pass] x: d");
        let failed = Check::over(2, "x", false, "d");
        assert!(failed.failed() && failed.verdict() == "FAIL");
        let json = serde_json::to_string(&c).unwrap();
        assert!(json.contains("\"pass\":false") && json.contains("\"applicable\":false"));
    }

    #[test]
    fn counts_take_the_singular_for_one() {
        assert_eq!(count(1, "collision"), "1 collision");
        assert_eq!(count(0, "collision"), "0 collisions");
        assert_eq!(count(12, "run"), "12 runs");
    }
}
