//! Synchronous routes compute here, off the async runtime.
//!
//! A modes or response computation is milliseconds to seconds of pure CPU;
//! run on a tokio worker it would stall every other connection. So each goes
//! to a dedicated rayon pool (sized to the cores) and the handler awaits a
//! oneshot with the request time limit. A semaphore admits a bounded number
//! of computations, running or waiting, and refuses the rest at once with
//! 503: under overload the service answers quickly instead of queueing
//! without end. A computation past its limit cannot be stopped mid-flight; it
//! keeps its admission slot until it returns, so timeouts still push back.

use super::problem::Problem;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{oneshot, Semaphore};

pub struct Compute {
    pool: rayon::ThreadPool,
    admitted: Arc<Semaphore>,
    timeout: Duration,
}

impl Compute {
    pub fn new(threads: usize, max_pending: usize, timeout: Duration) -> Result<Self, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("compute-{i}"))
            .build()
            .map_err(|e| format!("starting the compute pool: {e}"))?;
        Ok(Compute {
            pool,
            admitted: Arc::new(Semaphore::new(max_pending)),
            timeout,
        })
    }

    /// Computations admitted and not yet returned.
    pub(crate) fn in_flight(&self, max_pending: usize) -> usize {
        max_pending.saturating_sub(self.admitted.available_permits())
    }

    /// Run `work` on the pool; a panic becomes a 500, the time limit a 503.
    pub async fn run<T, F>(&self, work: F) -> Result<T, Problem>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        let permit = self.admitted.clone().try_acquire_owned().map_err(|_| {
            Problem::unavailable(
                "overloaded",
                "too many computations in progress; try again shortly",
                1,
            )
        })?;
        let (tx, rx) = oneshot::channel();
        self.pool.spawn(move || {
            let outcome = catch_unwind(AssertUnwindSafe(work));
            drop(permit);
            let _ = tx.send(outcome);
        });
        match tokio::time::timeout(self.timeout, rx).await {
            Ok(Ok(Ok(value))) => Ok(value),
            Ok(Ok(Err(_panic))) => Err(Problem::internal(
                "the computation failed unexpectedly (a defect: please report the request)",
            )),
            Ok(Err(_dropped)) => Err(Problem::internal("the computation was lost")),
            Err(_elapsed) => Err(Problem::unavailable(
                "timeout",
                format!(
                    "the computation did not finish within the {} s request limit; \
                     submit it as an optimisation job or ask for less (fewer modes, a narrower band)",
                    self.timeout.as_secs_f64()
                ),
                5,
            )),
        }
    }
}
