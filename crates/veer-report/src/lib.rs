//! veer-report: what veer writes for people and scripts.
//!
//! - [`output`]: files written atomically, a whole set at a time, so a failed run leaves
//!   nothing half-written;
//! - [`plot`]: line charts, maps and heat maps as SVG and PNG, with a bundled free font
//!   (DejaVu Sans) so PNGs have text on any machine;
//! - [`mcap`]: a run as an MCAP log for Foxglove (frames, scene, commands, sensors, flags).
//!
//! Its plots know nothing about robots: callers turn their data into [`plot::Figure`]s.
//! The MCAP log is the exception: it reads `veer-sim`'s scenario and trajectory rows and
//! `veer-assist`'s explanation, since what it shows is a veer run.

pub mod mcap;
pub mod output;
pub mod plot;
