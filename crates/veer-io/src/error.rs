//! Why a configuration was refused: the field at fault and what it must be.

use core::fmt;

/// A refused configuration value (a model, a table, a filter or an actuator's settings).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// The field, for example `"k_vm"` or `"pulse_max_us"`.
    pub field: &'static str,
    /// The position within the field, for a list such as a table's `points`.
    pub index: Option<usize>,
    /// What the value must be, completing "`field` must ...", for example `"be > 0"`.
    pub requirement: &'static str,
}

impl ConfigError {
    /// A problem with `field` as a whole.
    pub const fn field(field: &'static str, requirement: &'static str) -> ConfigError {
        ConfigError {
            field,
            index: None,
            requirement,
        }
    }

    /// A problem with entry `index` (0-based) of the list `field`.
    pub const fn entry(
        field: &'static str,
        index: usize,
        requirement: &'static str,
    ) -> ConfigError {
        ConfigError {
            field,
            index: Some(index),
            requirement,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(i) => write!(f, "`{}[{}]` must {}", self.field, i, self.requirement),
            None => write!(f, "`{}` must {}", self.field, self.requirement),
        }
    }
}

/// `Ok` if `value` is finite and `ok` holds, else the error for `field`.
pub(crate) fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), ConfigError> {
    if !value.is_finite() {
        Err(ConfigError::field(field, "be finite"))
    } else if !ok {
        Err(ConfigError::field(field, requirement))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;

    #[test]
    fn the_message_names_the_field_and_the_entry() {
        assert_eq!(
            format!("{}", ConfigError::field("k_vm", "be > 0")),
            "`k_vm` must be > 0"
        );
        assert_eq!(
            format!("{}", ConfigError::entry("points", 3, "fall in voltage")),
            "`points[3]` must fall in voltage"
        );
    }

    #[test]
    fn check_refuses_non_finite_before_the_requirement() {
        assert_eq!(
            check("x", f64::NAN, true, "be > 0"),
            Err(ConfigError::field("x", "be finite"))
        );
        assert_eq!(
            check("x", -1.0, false, "be > 0"),
            Err(ConfigError::field("x", "be > 0"))
        );
        assert_eq!(check("x", 1.0, true, "be > 0"), Ok(()));
    }
}
