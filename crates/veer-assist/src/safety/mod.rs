//! The fail-safe layer every law sits behind: the operator command's [watchdog],
//! the [stop latch and odometry check](latch), the [range guard](guard) and the
//! [degraded mode](degraded).
pub(crate) mod degraded;
pub(crate) mod guard;
pub(crate) mod latch;
pub(crate) mod watchdog;
