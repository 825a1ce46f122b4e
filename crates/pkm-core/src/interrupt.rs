//! Cooperative interruption of the long computations (optimize, the study, the hole search,
//! certification): a caller that cannot kill the process — the Python module on Ctrl-C, a
//! server cancelling a request — asks them to stop, and they return [`Error::Interrupted`] at
//! their next check (within a fraction of a second).
//!
//! The request is process-wide: it stops every computation running at the time.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Ask the running computations to stop.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Withdraw the request (before starting a new computation).
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// True when a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Error::Interrupted)` when a stop was requested.
pub fn check() -> Result<()> {
    if requested() {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}
