//! Progress reporting and cancellation shared by every long computation: the
//! CLI draws a progress bar from it, the service stores it in the job row and
//! sets the token on `DELETE`. Cheap to clone; checking costs one atomic load.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A snapshot of a running optimisation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Progress {
    /// Fraction of the planned work done, 0..=1.
    pub fraction: f64,
    /// Objective evaluations so far.
    pub evaluations: u64,
    /// Best worst-case strain ratio found so far, if any.
    pub best_ratio: Option<f64>,
}

/// Set from outside to ask a computation to stop at its next check.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    pub(crate) fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}
