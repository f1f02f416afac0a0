//! Cancelling a run from outside, and its progress: one process-wide flag and two counters
//! (the Python binding sets the flag on Ctrl-C and reads the counters for its progress bar;
//! the command line never sets it). The flag is polled in the integrator's step loop and in
//! clarabel's termination callback, so a run stops within one integrator step or one
//! interior-point iteration, not at the end of a work unit.
//!
//! A cancelled run unwinds (without the panic hook: no message) to the nearest
//! `catch_unwind` — [`crate::batch::run_caught`] or the caller's — whose result is to be
//! discarded: the caller asks [`requested`] and reports the cancellation instead.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static CANCEL: AtomicBool = AtomicBool::new(false);
static DONE: AtomicUsize = AtomicUsize::new(0);
static TOTAL: AtomicUsize = AtomicUsize::new(0);

/// The payload a cancelled run unwinds with.
#[derive(Debug, Clone, Copy)]
pub struct Cancelled;

/// Asks every running computation of this process to stop.
pub fn request() {
    CANCEL.store(true, Ordering::Relaxed);
}

/// Clears the flag and the progress counters (before a new run).
pub fn reset() {
    CANCEL.store(false, Ordering::Relaxed);
    DONE.store(0, Ordering::Relaxed);
    TOTAL.store(0, Ordering::Relaxed);
}

/// Whether a stop was asked for since the last [`reset`].
pub fn requested() -> bool {
    CANCEL.load(Ordering::Relaxed)
}

/// Unwinds with [`Cancelled`] when a stop was asked for (no panic message is printed).
pub(crate) fn check() {
    if requested() {
        std::panic::resume_unwind(Box::new(Cancelled));
    }
}

/// (done, total) work items announced so far (designs and robustness commands of a run).
pub fn progress() -> (usize, usize) {
    (DONE.load(Ordering::Relaxed), TOTAL.load(Ordering::Relaxed))
}

/// Announces `n` more work items.
pub(crate) fn plan(n: usize) {
    TOTAL.fetch_add(n, Ordering::Relaxed);
}

/// Counts `n` work items as done.
pub(crate) fn done(n: usize) {
    DONE.fetch_add(n, Ordering::Relaxed);
}

// Tested from Python (python/tests/test_interrupt.py): a library test that sets the flag would
// stop the other tests of this process running beside it.
