//! One error type for the command line: a message printed as one line, and an exit code.

use std::fmt;

/// A failed command: what went wrong, in one line, naming the file, line, field or argument.
#[derive(Debug)]
pub struct CliError {
    message: String,
    code: u8,
}

impl CliError {
    /// A failure of the input (bad file, bad argument): exit code 2.
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: 2,
        }
    }
    /// A failure while running or writing: exit code 1.
    pub fn run(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: 1,
        }
    }
    /// Stopped by Ctrl-C or SIGTERM, after keeping what was finished: exit code 130.
    pub fn interrupted(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: 130,
        }
    }
    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        self.code
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::run(e.to_string())
    }
}

/// Result of a subcommand.
pub type CliResult<T = ()> = Result<T, CliError>;
