//! The analysis crate's error.

use std::fmt;

/// Why an analysis could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    /// An input value is out of its domain.
    Input {
        /// The input at fault (`speed_mps`, `half_width_m`, `sweep`, ...).
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
}

impl AnalysisError {
    pub(crate) fn input(field: &'static str, message: impl Into<String>) -> AnalysisError {
        AnalysisError::Input {
            field,
            message: message.into(),
        }
    }
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::Input { field, message } => write!(f, "{field}: {message}"),
        }
    }
}

impl std::error::Error for AnalysisError {}
