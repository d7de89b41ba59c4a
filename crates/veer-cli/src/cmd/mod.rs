//! The subcommands, one module each.

pub mod check;
pub mod common;
pub mod profile;
pub mod run;
pub mod stability;
