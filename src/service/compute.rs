//! Synchronous routes compute here, off the async runtime, in two lanes.
//!
//! A modes or response computation is milliseconds to minutes of pure CPU;
//! run on a tokio worker it would stall every other connection. So each goes
//! to a dedicated rayon pool and the handler awaits a oneshot with the
//! request time limit. Every request is first prepared and its cost
//! estimated ([`crate::operations::Cost`]) on the *light* lane; what the
//! estimate calls heavy ([`is_heavy`]) then computes on the *heavy* lane,
//! the rest stays light. Each lane is its own pool (sized to the cores) with
//! its own admission semaphore, refusing at once with 503 when full: a heavy
//! computation's inner parallelism stays inside the heavy pool, so it can
//! never occupy the threads a cheap request needs, and the OS shares the
//! cores between the two pools' threads. Under four heavy requests on two
//! cores a cheap one waits for its share of the CPU, not for them. The
//! heavy lane admits half as many computations as the light one, each
//! within the memory budget, which bounds what the service holds at once.
//!
//! Every computation carries a cancel token. The time limit sets it (so
//! does the client going away: the handler's future is dropped), and the
//! computation stops at its next check, giving back its memory and its
//! admission slot at once; the answer stays a 503. A computation still
//! queued when its token is set does not start.

use super::config::Limits;
use super::limits::admit_with_cost;
use super::problem::Problem;
use crate::linalg::cancel::CancelToken;
use crate::operations::{Cost, OperationError, Prepare};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{oneshot, OwnedSemaphorePermit, Semaphore};
use tokio::time::Instant;

/// Estimated seconds of work above which a computation is heavy: more than
/// a cheap request should ever wait behind.
pub(crate) const HEAVY_WORK_S: f64 = 0.2;
/// Estimated memory above which a computation is heavy, MB.
pub(crate) const HEAVY_MEMORY_MB: f64 = 64.0;

/// Whether a computation of `cost` goes to the heavy lane.
pub(crate) fn is_heavy(cost: &Cost) -> bool {
    cost.work_s.is_some_and(|s| s > HEAVY_WORK_S) || cost.memory_mb() > HEAVY_MEMORY_MB
}

/// One pool with its admission semaphore.
struct Lane {
    pool: rayon::ThreadPool,
    admitted: Arc<Semaphore>,
    capacity: usize,
    /// Give freed heap back to the OS after each computation (the heavy lane).
    trims: bool,
}

/// Return the heap's free pages to the OS. glibc keeps what a large
/// computation freed in its per-thread arenas, so without this a stopped or
/// finished heavy request would leave the process's RSS at its peak.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn release_free_heap() {
    // SAFETY: malloc_trim only walks glibc's own arenas.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn release_free_heap() {}

impl Lane {
    fn new(
        name: &'static str,
        threads: usize,
        capacity: usize,
        trims: bool,
    ) -> Result<Self, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(move |i| format!("{name}-{i}"))
            .build()
            .map_err(|e| format!("starting the {name} compute pool: {e}"))?;
        Ok(Lane {
            pool,
            admitted: Arc::new(Semaphore::new(capacity)),
            capacity,
            trims,
        })
    }

    fn in_flight(&self) -> usize {
        self.capacity
            .saturating_sub(self.admitted.available_permits())
    }

    fn admit(&self) -> Result<OwnedSemaphorePermit, Problem> {
        self.admitted.clone().try_acquire_owned().map_err(|_| {
            Problem::unavailable(
                "overloaded",
                "too many computations in progress; try again shortly",
                1,
            )
        })
    }

    /// Run `work` on the pool holding `permit` until it returns; it does not
    /// start if `cancel` is set by then.
    fn spawn<T, F>(
        &self,
        permit: OwnedSemaphorePermit,
        cancel: CancelToken,
        work: F,
    ) -> oneshot::Receiver<std::thread::Result<Result<T, Problem>>>
    where
        T: Send + 'static,
        F: FnOnce(&CancelToken) -> Result<T, Problem> + Send + 'static,
    {
        let (tx, rx) = oneshot::channel();
        let trims = self.trims;
        self.pool.spawn(move || {
            let outcome = if cancel.is_cancelled() {
                Ok(Err(OperationError::Cancelled.into()))
            } else {
                catch_unwind(AssertUnwindSafe(|| work(&cancel)))
            };
            if trims {
                release_free_heap();
            }
            drop(permit);
            let _ = tx.send(outcome);
        });
        rx
    }
}

/// Sets the token when dropped: on the time limit, and when the client goes
/// away and the handler's future is dropped mid-await.
struct CancelOnDrop(CancelToken);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

pub struct Compute {
    light: Lane,
    heavy: Lane,
    timeout: Duration,
    threads: usize,
}

impl Compute {
    /// Two pools of `threads` each; the light lane admits `max_pending`
    /// computations (running or waiting), the heavy lane half as many (at
    /// least one).
    pub fn new(threads: usize, max_pending: usize, timeout: Duration) -> Result<Self, String> {
        Ok(Compute {
            light: Lane::new("compute", threads, max_pending, false)?,
            heavy: Lane::new("compute-heavy", threads, (max_pending / 2).max(1), true)?,
            timeout,
            threads,
        })
    }

    /// Computations admitted and not yet returned, both lanes.
    pub(crate) fn in_flight(&self) -> usize {
        self.light.in_flight() + self.heavy.in_flight()
    }

    /// Prepare the request `body` as a `P` and check it against `limits`
    /// (light lane), then run `work` on it in the lane its estimated cost
    /// picks, with a cancel token the time limit sets. A panic becomes a
    /// 500, the time limit a 503.
    pub async fn run_request<P, T, F>(
        &self,
        body: String,
        limits: Arc<Limits>,
        work: F,
    ) -> Result<T, Problem>
    where
        P: Prepare + Send + 'static,
        T: Send + 'static,
        F: FnOnce(P, &CancelToken) -> Result<T, OperationError> + Send + 'static,
    {
        let deadline = Instant::now() + self.timeout;
        let cancel = CancelToken::new();
        let _cancel_on_drop = CancelOnDrop(cancel.clone());
        let threads = self.threads;
        let prepared = self
            .light
            .spawn(self.light.admit()?, cancel.clone(), move |_| {
                admit_with_cost::<P>(&body, &limits, threads)
            });
        let (prepared, cost) = self.wait(prepared, deadline).await?;
        let lane = if is_heavy(&cost) {
            &self.heavy
        } else {
            &self.light
        };
        let answer = lane.spawn(lane.admit()?, cancel.clone(), move |cancel| {
            Ok(work(prepared, cancel)?)
        });
        self.wait(answer, deadline).await
    }

    async fn wait<T>(
        &self,
        rx: oneshot::Receiver<std::thread::Result<Result<T, Problem>>>,
        deadline: Instant,
    ) -> Result<T, Problem> {
        match tokio::time::timeout_at(deadline, rx).await {
            Ok(Ok(Ok(value))) => value,
            Ok(Ok(Err(_panic))) => Err(Problem::internal(
                "the computation failed unexpectedly (a defect: please report the request)",
            )),
            Ok(Err(_dropped)) => Err(Problem::internal("the computation was lost")),
            Err(_elapsed) => Err(Problem::unavailable(
                "timeout",
                format!(
                    "the computation did not finish within the {} s request limit and was \
                     stopped; submit it as an optimisation job or ask for less (fewer modes, \
                     a narrower band)",
                    self.timeout.as_secs_f64()
                ),
                5,
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cost(memory_mb: f64, work_s: Option<f64>) -> Cost {
        Cost {
            memory_bytes: memory_mb * 1024.0 * 1024.0,
            work_s,
            field: "modes.to_hz",
            drivers: String::new(),
            advice: "",
        }
    }

    #[test]
    fn the_estimate_sends_long_or_large_computations_to_the_heavy_lane() {
        assert!(!is_heavy(&cost(5.0, Some(0.01))));
        assert!(is_heavy(&cost(5.0, Some(2.0))));
        assert!(is_heavy(&cost(200.0, Some(0.01))));
        // A job's cost has no work estimate: its memory decides.
        assert!(!is_heavy(&cost(5.0, None)));
    }
}
