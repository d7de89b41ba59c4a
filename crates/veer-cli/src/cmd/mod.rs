//! The subcommands, one module each.

pub mod bench;
pub mod benchmark;
pub mod calibrate;
pub mod check;
pub mod common;
pub mod course;
pub mod drive;
pub mod experiment;
pub mod faults;
pub mod hil;
pub mod map;
pub mod merge;
pub mod profile;
pub mod ros;
pub mod run;
pub mod stability;
pub mod tune;
