//! # veer-experiment
//!
//! The paper's experiment (Experiments section, Tables 1-2, Fig. 6-8) in simulation, and
//! the search for assist parameters that give its outcome.
//!
//! - [`config`]: what to run (courses, operators, seeds, preset), from TOML with defaults.
//! - [`protocol`]: the manual protocol (drive, and after a collision start again, up to a
//!   cap) and the assisted worst case (the on/off operator, steering and braking by the
//!   assist alone), seeded per trial by a fixed hash, run in parallel in a fixed order.
//! - [`statistics`]: mean, standard deviation, t-based and bootstrap 95 % intervals.
//! - [`report`]: `results.json` and `report.md`, the paper's numbers beside ours; [`check`]:
//!   the one type of every check (the paper's claim, the suite's, the benchmark's).
//! - [`verdict`]: one line per claim of the paper, reproduced or not, with the figure, its
//!   interval and where the method differs; `report.md` and the console open with them.
//! - [`work`]: the experiment as units of work, run whole ([`work::run_experiment`]) or
//!   split across machines and merged.
//! - [`plots`]: Fig. 5-8 and maps of the trajectories, as SVG and PNG.
//! - [`tune`]: the documented, reproducible search behind the `veer-calibrated` preset.
//! - [`suite`]: the course suite's measures per course and operator, and the checks of an
//!   assist that does no harm.
//! - [`target`]: a configuration's thresholds (share of manual collisions left, harm per
//!   course, time ratio), checked per preset.
//! - [`frontier`]: the paper's law over a grid of steering and braking scales, on the
//!   experiment's courses and seeds, with the presets of the experiment marked.
//! - [`faults`]: the fault-injection campaign behind `veer faults`, each fault against the
//!   same seeds without it.
//! - [`benchmark`]: every assist (today's baselines, the paper's law, veer's own) on the
//!   same courses, operators and seeds, each tuned the same way; [`knobs`]: each assist's
//!   tunable parameters and their ranges.
//!
//! What it leaves out: command-line parsing and file locations (the `veer` binary does
//! that), and any model of its own: operators, robot and assist come from `veer-sim` and
//! `veer-assist`.

pub mod benchmark;
pub mod check;
pub mod claim;
pub mod config;
pub mod faults;
pub mod frontier;
pub mod knobs;
pub mod plots;
pub mod protocol;
pub mod report;
pub mod shard;
pub mod statistics;
pub mod suite;
pub mod target;
pub mod tune;
pub mod verdict;
pub mod work;
