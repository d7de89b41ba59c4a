//! Drive the simulated robot yourself: `veer drive` serves a page on the loopback address,
//! runs the simulation in real time, streams its state over a WebSocket and takes the
//! driver's stick (keyboard or gamepad) back, with the assist switched on or off at will.
//! Each drive is recorded as CSV for the replay operator, or as an MCAP log for Foxglove.
//!
//! - [`protocol`]: the JSON messages and their checks;
//! - [`session`]: one drive (simulator, run-time assist switch, watchdog, counters);
//! - [`recorder`]: atomic CSV or MCAP recordings;
//! - [`server`]: HTTP + WebSocket on one port, threads, no async runtime.
//!
//! It does not open a browser, serve anything beyond loopback, or let two people drive at
//! once.

pub mod protocol;
pub mod recorder;
pub mod server;
pub mod session;

pub use protocol::{ClientMsg, Mode, Role};
pub use server::{Server, Summary};
pub use session::Session;
