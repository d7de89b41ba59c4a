//! veer-report: what veer writes for people and scripts.
//!
//! - [`output`]: files written atomically, a whole set at a time, so a failed run leaves
//!   nothing half-written;
//! - [`plot`]: line charts, maps and heat maps as SVG and PNG, with a bundled free font
//!   (DejaVu Sans) so PNGs have text on any machine.
//!
//! It knows nothing about robots: callers turn their data into [`plot::Figure`]s.

pub mod output;
pub mod plot;
