//! Cancellation of a long computation, checked by every long loop from the
//! eigensolver up (the optimiser, the modes solve, the response's frequency
//! loops, the impedance sweep). It lives in the lowest layer that loops, so
//! the physics can stop without knowing who asked: the service sets it when
//! a synchronous request passes its time limit (or its client goes away) and
//! when a job is cancelled or times out. Cheap to clone; a check is one
//! atomic load.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// A token nobody sets: for the callers (the CLI, tests) that run to the end.
pub fn never() -> &'static CancelToken {
    static NEVER: std::sync::OnceLock<CancelToken> = std::sync::OnceLock::new();
    NEVER.get_or_init(CancelToken::new)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clone_sees_the_cancel_and_never_stays_unset() {
        let token = CancelToken::new();
        let seen = token.clone();
        assert!(!seen.is_cancelled());
        token.cancel();
        assert!(seen.is_cancelled());
        assert!(!never().is_cancelled());
    }
}
