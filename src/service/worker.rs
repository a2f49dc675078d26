//! Execution of optimisation jobs: the bounded queue, the worker pool,
//! cancellation, the time limit, and store writes that outlast a locked
//! database.
//!
//! The queue is a list of job ids in front of the store, bounded by
//! `--queue`. A submission first reserves a place ([`Jobs::reserve`]: full →
//! 429, nothing written), then commits the row, then puts the id in its
//! place, so the queue never holds more than its capacity and a refused job
//! leaves no orphan row. Cancelling a queued job takes its id out at once,
//! so its place is free for the next submission. A dispatcher takes an id
//! only when one of the `workers` permits is free and claims the row (queued
//! → running). Each job runs on a blocking thread inside `catch_unwind`, so a
//! panic fails the job, not the worker.
//!
//! Store writes are retried (50 ms doubling to 2 s) until they succeed: a
//! database locked by another process for longer than its busy timeout
//! delays a job, never loses it. A claim gives up only when the server stops
//! (the job stays queued for the next start); an outcome is retried for as
//! long as the process lives, and if the process ends first the job is
//! queued again by the drain, or stays `running` and is re-run at the next
//! start. Progress goes through a latest-value slot that a writer task
//! drains at most every [`PROGRESS_INTERVAL`]: the optimiser's thread never
//! waits for the store.
//!
//! Cancellation and the time limit both set the job's [`CancelToken`]; the
//! store's conditional updates decide the final status (a cancelled job
//! stays cancelled even if the optimiser then returns a result). On
//! shutdown the dispatcher stops taking jobs; running jobs get the grace
//! period and, if still running, are put back in the queue with their start
//! counted as drained, not as an attempt (a job is recomputed from its
//! stored request: the optimiser is deterministic for a given seed, so the
//! result is the same).

use super::postgres::shared::Shared;
use super::store::{
    now_ms, Cancelled, JobError, JobKind, JobRecord, JobStatus, JobStore, Outcome, StoreError,
};
use super::work::{Operations, Work};
use crate::optimise::control::{CancelToken, Progress};
use std::collections::{HashMap, VecDeque};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio::sync::{oneshot, watch, Notify, OwnedSemaphorePermit, Semaphore};

/// Progress is written to the store at most this often.
pub(crate) const PROGRESS_INTERVAL: Duration = Duration::from_millis(250);
/// The wait before the first retry of a failed store write; it doubles up to [`RETRY_MAX`].
const RETRY_FIRST: Duration = Duration::from_millis(50);
const RETRY_MAX: Duration = Duration::from_secs(2);

/// Run a store call on a blocking thread.
pub async fn store_call<T, F>(store: &Arc<dyn JobStore>, f: F) -> Result<T, StoreError>
where
    T: Send + 'static,
    F: FnOnce(&dyn JobStore) -> Result<T, StoreError> + Send + 'static,
{
    let store = store.clone();
    tokio::task::spawn_blocking(move || f(store.as_ref()))
        .await
        .map_err(|e| StoreError::Backend(format!("store call aborted: {e}")))?
}

/// Run a store write until it succeeds, waiting [`RETRY_FIRST`] doubling to
/// [`RETRY_MAX`] between tries; `None` if `give_up` turned true first
/// (never, without one).
async fn store_retry<T, F>(
    store: &Arc<dyn JobStore>,
    what: &str,
    job: &str,
    mut give_up: Option<watch::Receiver<bool>>,
    f: F,
) -> Option<T>
where
    T: Send + 'static,
    F: Fn(&dyn JobStore) -> Result<T, StoreError> + Clone + Send + 'static,
{
    let mut wait = RETRY_FIRST;
    let mut failures = 0u32;
    loop {
        match store_call(store, f.clone()).await {
            Ok(v) => {
                if failures > 0 {
                    tracing::info!(job, failures, "{what}: stored after retrying");
                }
                return Some(v);
            }
            Err(e) => {
                failures += 1;
                tracing::warn!(job, error = %e, retry_in_ms = wait.as_millis() as u64, "{what}: retrying");
            }
        }
        match give_up.as_mut() {
            Some(stop) => {
                tokio::select! {
                    _ = tokio::time::sleep(wait) => {}
                    _ = stop.wait_for(|&s| s) => return None,
                }
            }
            None => tokio::time::sleep(wait).await,
        }
        wait = (wait * 2).min(RETRY_MAX);
    }
}

/// What jobs compute: the operations in the server, a stand-in in the
/// worker's own tests. Answers are stored as JSON.
pub(crate) type Runner = Arc<dyn Work>;

/// The operations, as jobs run them: each prepared from the stored request
/// (as the submission was), then run.
pub(crate) fn optimiser() -> Runner {
    Arc::new(Operations)
}

/// The ids waiting for a worker, oldest first, and the places reserved by
/// submissions still committing their row.
struct Queue {
    capacity: usize,
    state: Mutex<QueueState>,
    /// Rung when an id is added (the dispatcher waits on it).
    added: Notify,
}

#[derive(Default)]
struct QueueState {
    ids: VecDeque<String>,
    reserved: usize,
}

impl Queue {
    fn lock(&self) -> MutexGuard<'_, QueueState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn push(&self, ids: impl IntoIterator<Item = String>, reserved: bool) {
        let mut q = self.lock();
        if reserved {
            q.reserved -= 1;
        }
        q.ids.extend(ids);
        drop(q);
        self.added.notify_one();
    }
}

/// A place in the queue, taken by [`Jobs::reserve`]; given back if dropped unused.
pub(crate) struct Slot<'a> {
    queue: &'a Queue,
    used: bool,
    shared: bool,
}

impl Slot<'_> {
    /// Put the committed job's id in this place (with a shared store the
    /// row itself is the queue: the place is only given back).
    pub(crate) fn send(mut self, id: String) {
        self.used = true;
        if self.shared {
            self.queue.lock().reserved -= 1;
        } else {
            self.queue.push([id], true);
        }
    }
}

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        if !self.used {
            self.queue.lock().reserved -= 1;
        }
    }
}

/// The job runner shared by the routes and the dispatcher.
pub struct Jobs {
    pub store: Arc<dyn JobStore>,
    queue: Queue,
    workers: usize,
    job_timeout: Duration,
    runner: Runner,
    /// Cancel tokens of the jobs running in this process.
    running: Mutex<HashMap<String, CancelToken>>,
    busy: Arc<Semaphore>,
    /// True once the server stops: no job starts, claims stop retrying.
    stopping: watch::Sender<bool>,
    /// Hint for `Retry-After` when the queue is full, in seconds.
    pub retry_after_s: u64,
    /// With a store shared by replicas (PostgreSQL), the executor that takes
    /// tasks from it; the in-memory queue then only counts reservations.
    shared: Option<Arc<Shared>>,
    /// Queued jobs in the shared store at the last look (metrics).
    shared_depth: AtomicUsize,
}

impl Jobs {
    pub(crate) fn new(
        store: Arc<dyn JobStore>,
        capacity: usize,
        workers: usize,
        job_timeout: Duration,
        runner: Runner,
    ) -> Arc<Jobs> {
        Arc::new(Jobs {
            store,
            queue: Queue {
                capacity,
                state: Mutex::new(QueueState::default()),
                added: Notify::new(),
            },
            workers,
            job_timeout,
            runner,
            running: Mutex::new(HashMap::new()),
            busy: Arc::new(Semaphore::new(workers)),
            stopping: watch::channel(false).0,
            retry_after_s: 5,
            shared: None,
            shared_depth: AtomicUsize::new(0),
        })
    }

    /// Jobs on a store shared by replicas: `shared` takes their tasks, the
    /// queue bound counts the queued jobs in the database.
    pub(crate) fn new_shared(shared: Arc<Shared>, capacity: usize) -> Arc<Jobs> {
        let store: Arc<dyn JobStore> = shared.store.clone();
        let workers = shared.workers();
        let mut jobs = Jobs::new(
            store,
            capacity,
            workers,
            Duration::from_secs(1),
            Arc::new(Operations),
        );
        Arc::get_mut(&mut jobs)
            .expect("a new Jobs has one owner")
            .shared = Some(shared);
        jobs
    }

    /// Ids waiting in the queue (with a shared store: queued jobs in the
    /// database at the last submission or look).
    pub(crate) fn queue_depth(&self) -> usize {
        match &self.shared {
            Some(shared) => self.shared_queued(shared),
            None => self.queue.lock().ids.len(),
        }
    }

    /// Queued jobs in the shared store now (the last count if it cannot
    /// be read: the store's own errors are told where it is written).
    fn shared_queued(&self, shared: &Shared) -> usize {
        let store = shared.store.clone();
        let count = || store.queued_count();
        let queued = match tokio::runtime::Handle::try_current() {
            Ok(h) if h.runtime_flavor() == tokio::runtime::RuntimeFlavor::MultiThread => {
                tokio::task::block_in_place(count)
            }
            _ => count(),
        };
        match queued {
            Ok(n) => {
                self.shared_depth.store(n, Ordering::Relaxed);
                n
            }
            Err(e) => {
                tracing::warn!(error = %e, "counting queued jobs");
                self.shared_depth.load(Ordering::Relaxed)
            }
        }
    }

    pub(crate) fn queue_capacity(&self) -> usize {
        self.queue.capacity
    }

    /// Workers busy with a job (the dispatcher's waiting permit is not one).
    pub(crate) fn busy_workers(&self) -> usize {
        match &self.shared {
            Some(shared) => shared.busy_workers(),
            None => self.lock_running().len(),
        }
    }

    pub fn workers(&self) -> usize {
        self.workers
    }

    /// A place in the queue, or `None` if it is full.
    /// With a shared store the queued jobs are counted in the database
    /// (every replica's), plus this replica's submissions still committing;
    /// replicas submitting at the same instant may each take the last place.
    pub(crate) fn reserve(&self) -> Option<Slot<'_>> {
        let shared = self.shared.as_ref().map(|s| self.shared_queued(s));
        let mut q = self.queue.lock();
        let waiting = shared.unwrap_or(q.ids.len());
        if waiting + q.reserved >= self.queue.capacity {
            return None;
        }
        q.reserved += 1;
        Some(Slot {
            queue: &self.queue,
            used: false,
            shared: self.shared.is_some(),
        })
    }

    /// Queue jobs found in the store at start (oldest first). More than the
    /// capacity wait their turn; new submissions get 429 until they fit.
    pub(crate) fn enqueue_recovered(&self, ids: Vec<String>) {
        if self.shared.is_none() {
            self.queue.push(ids, false);
        }
    }

    /// Cancel a queued or running job: in the store (which decides), then
    /// its place in the queue is freed or its computation asked to stop.
    pub(crate) async fn cancel(&self, id: &str) -> Result<Cancelled, StoreError> {
        let target = id.to_string();
        let now = now_ms();
        let cancelled = store_call(&self.store, move |s| s.cancel(&target, now)).await?;
        if let Cancelled::Now { was, .. } = &cancelled {
            match was {
                JobStatus::Queued => self.queue.lock().ids.retain(|q| q != id),
                _ => self.signal_cancel(id),
            }
        }
        Ok(cancelled)
    }

    /// Ask a job running in this process to stop.
    fn signal_cancel(&self, id: &str) {
        if let Some(shared) = &self.shared {
            shared.signal_cancel(id);
        }
        if let Some(token) = self.lock_running().get(id) {
            token.cancel();
        }
    }

    fn lock_running(&self) -> MutexGuard<'_, HashMap<String, CancelToken>> {
        self.running.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Stop taking jobs: the dispatcher returns, claims stop retrying.
    pub fn stop(&self) {
        self.stopping.send_replace(true);
        if let Some(shared) = &self.shared {
            shared.stop();
        }
    }

    fn is_stopping(&self) -> bool {
        *self.stopping.borrow()
    }

    /// Take ids from the queue and run them, `workers` at a time, until
    /// [`Self::stop`]. Returns when no new job will start.
    pub async fn dispatch(self: Arc<Self>) {
        if let Some(shared) = &self.shared {
            return shared.clone().dispatch().await;
        }
        let mut stop = self.stopping.subscribe();
        loop {
            let permit = tokio::select! {
                p = self.busy.clone().acquire_owned() => match p {
                    Ok(p) => p,
                    Err(_) => break,
                },
                _ = stop.wait_for(|&s| s) => break,
            };
            let id = loop {
                if let Some(id) = self.queue.lock().ids.pop_front() {
                    break Some(id);
                }
                // An id added since the check left a permit: this returns at once.
                tokio::select! {
                    _ = self.queue.added.notified() => {}
                    _ = stop.wait_for(|&s| s) => break None,
                }
            };
            let Some(id) = id else { break };
            tokio::spawn(self.clone().run(id, permit));
        }
    }

    /// Wait until no job runs, or `grace` has passed; true if none runs.
    pub async fn drain(&self, grace: Duration) -> bool {
        if let Some(shared) = &self.shared {
            return shared.drain(grace).await;
        }
        let all = u32::try_from(self.workers).unwrap_or(u32::MAX);
        tokio::time::timeout(grace, self.busy.acquire_many(all))
            .await
            .is_ok_and(|p| p.is_ok())
    }

    /// After the grace period: put the jobs still running back in the queue,
    /// their start counted as drained, then stop their computations (their
    /// outcome can no longer be stored over the queued row). Returns how
    /// many were put back.
    pub async fn requeue_running(&self) -> Result<usize, StoreError> {
        if let Some(shared) = &self.shared {
            return shared.requeue_running().await;
        }
        let ids: Vec<String> = self.lock_running().keys().cloned().collect();
        let requeued = store_call(&self.store, move |s| s.requeue_drained(&ids)).await?;
        for token in self.lock_running().values() {
            token.cancel();
        }
        Ok(requeued)
    }

    async fn run(self: Arc<Self>, id: String, permit: OwnedSemaphorePermit) {
        let Some(job) = self.claim(&id).await else {
            return;
        };
        if self.is_stopping() {
            // Claimed as the server stops: back to the queue, not an attempt.
            let ids = vec![id.clone()];
            if let Err(e) = store_call(&self.store, move |s| s.requeue_drained(&ids)).await {
                tracing::warn!(job = %id, error = %e, "putting a job claimed at shutdown back");
            }
            return;
        }
        tracing::info!(job = %id, attempt = job.attempts, "job started");
        let token = CancelToken::new();
        self.lock_running().insert(id.clone(), token.clone());
        let sink = Arc::new(ProgressSink::new());
        let writer = tokio::spawn(sink.clone().write(self.store.clone(), id.clone()));
        let started = Instant::now();
        let limit = self.time_limit(job.kind, &job.request).await;
        let mut rx = self.start(job.kind, job.request, &token, &sink);
        let (outcome, timed_out) = self.outcome(&mut rx, &token, limit).await;
        // No progress write may land after the outcome.
        sink.close();
        let _ = writer.await;
        self.record(&id, outcome, &sink, started).await;
        // A job stopped by its time limit holds its worker until the optimiser
        // notices the token: the pool never runs more than `workers` at once.
        if timed_out {
            let _ = rx.await;
        }
        self.lock_running().remove(&id);
        drop(permit);
    }

    /// Claim a queued job (queued → running), retrying while the store fails;
    /// None if it was cancelled while queued, or the server stops first (it
    /// stays queued for the next start).
    async fn claim(&self, id: &str) -> Option<JobRecord> {
        let claim_id = id.to_string();
        store_retry(
            &self.store,
            "claiming a job",
            id,
            Some(self.stopping.subscribe()),
            move |s| s.claim(&claim_id, now_ms()),
        )
        .await
        .flatten()
    }

    /// Run the job on a blocking thread; a panic is caught and sent as the outcome.
    fn start(
        &self,
        kind: JobKind,
        request: String,
        token: &CancelToken,
        sink: &Arc<ProgressSink>,
    ) -> RunReceiver {
        let (tx, rx) = oneshot::channel();
        let (runner, token, sink) = (self.runner.clone(), token.clone(), sink.clone());
        tokio::task::spawn_blocking(move || {
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                runner.run_whole(kind, &request, &|p| sink.offer(p), &token)
            }));
            let _ = tx.send(outcome);
        });
        rx
    }

    /// The time limit of a job run whole here: `--job-timeout-s` for each
    /// of its tasks (a line of n distinct spans gets n times it), the limit a
    /// shared store puts on each task.
    async fn time_limit(&self, kind: JobKind, request: &str) -> Duration {
        let (runner, request) = (self.runner.clone(), request.to_string());
        let tasks =
            tokio::task::spawn_blocking(move || runner.plan(kind, &request).map_or(1, |t| t.len()))
                .await
                .unwrap_or(1);
        self.job_timeout
            .saturating_mul(u32::try_from(tasks.max(1)).unwrap_or(u32::MAX))
    }

    /// Wait for the run, at most `limit` (then cancel it); true with the
    /// outcome if the limit stopped it.
    async fn outcome(
        &self,
        rx: &mut RunReceiver,
        token: &CancelToken,
        limit: Duration,
    ) -> (Outcome, bool) {
        match tokio::time::timeout(limit, rx).await {
            Ok(Ok(Ok(Ok(result)))) => (Outcome::Succeeded(result), false),
            Ok(Ok(Ok(Err(e)))) => (Outcome::Failed(e), false),
            Ok(Ok(Err(_panic))) => (
                Outcome::Failed(JobError::message(
                    "the optimiser failed unexpectedly (a defect: please report the request)",
                )),
                false,
            ),
            Ok(Err(_lost)) => (
                Outcome::Failed(JobError::message("the job was lost")),
                false,
            ),
            Err(_elapsed) => {
                token.cancel();
                let message = format!(
                    "the job ran past its time limit of {} s and was stopped",
                    limit.as_secs_f64()
                );
                (Outcome::Failed(JobError::message(message)), true)
            }
        }
    }

    /// Store how the job ended (retrying until it is stored), unless it was
    /// cancelled meanwhile.
    async fn record(&self, id: &str, outcome: Outcome, sink: &ProgressSink, started: Instant) {
        // A finished job shows complete progress whatever the last report was.
        let progress = match &outcome {
            Outcome::Succeeded(_) => sink.latest().map(|p| Progress { fraction: 1.0, ..p }),
            Outcome::Failed(_) => sink.latest(),
        };
        let status = match &outcome {
            Outcome::Succeeded(_) => "succeeded",
            Outcome::Failed(_) => "failed",
        };
        let fin_id = id.to_string();
        let written = store_retry(&self.store, "storing the outcome", id, None, move |s| {
            s.finish(&fin_id, &outcome, progress.as_ref(), now_ms())
        })
        .await;
        if written == Some(true) {
            tracing::info!(job = %id, status, elapsed_s = started.elapsed().as_secs_f64(), "job finished");
            return;
        }
        // Cancelled meanwhile: the outcome goes, the best verified design so far stays.
        if let Some(p) = sink.latest() {
            let fin_id = id.to_string();
            store_retry(
                &self.store,
                "storing a cancelled job's last progress",
                id,
                Some(self.stopping.subscribe()),
                move |s| s.record_progress(&fin_id, &p),
            )
            .await;
        }
        tracing::info!(job = %id, "job was cancelled (or put back in the queue at shutdown); its outcome is discarded, its last progress kept")
    }
}

/// The outcome of one run, panics caught.
type RunReceiver = oneshot::Receiver<std::thread::Result<Result<serde_json::Value, JobError>>>;

/// The latest progress of a running job: the optimiser (from any of its
/// threads) overwrites it, [`ProgressSink::write`] stores it at most every
/// [`PROGRESS_INTERVAL`]. Offering never waits for the store.
struct ProgressSink {
    latest: Mutex<Option<Progress>>,
    /// Rung on each offer and on close.
    changed: Notify,
    closed: watch::Sender<bool>,
}

impl ProgressSink {
    fn new() -> Self {
        ProgressSink {
            latest: Mutex::new(None),
            changed: Notify::new(),
            closed: watch::channel(false).0,
        }
    }

    fn offer(&self, progress: Progress) {
        *self.latest.lock().unwrap_or_else(|p| p.into_inner()) = Some(progress);
        self.changed.notify_one();
    }

    fn latest(&self) -> Option<Progress> {
        self.latest
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// The job is over: the writer stops (after a write in flight).
    fn close(&self) {
        self.closed.send_replace(true);
    }

    /// Store each new progress, at most every [`PROGRESS_INTERVAL`],
    /// retrying while the store fails, until [`Self::close`].
    async fn write(self: Arc<Self>, store: Arc<dyn JobStore>, id: String) {
        let mut closed = self.closed.subscribe();
        let mut written: Option<Progress> = None;
        loop {
            tokio::select! {
                _ = self.changed.notified() => {}
                _ = closed.wait_for(|&c| c) => return,
            }
            let Some(p) = self.latest().filter(|p| written.as_ref() != Some(p)) else {
                continue;
            };
            let job = id.clone();
            let value = p.clone();
            let stored = store_retry(
                &store,
                "storing progress",
                &id,
                Some(closed.clone()),
                move |s| s.record_progress(&job, &value),
            )
            .await;
            if stored.is_none() {
                return;
            }
            written = Some(p);
            tokio::select! {
                _ = tokio::time::sleep(PROGRESS_INTERVAL) => {}
                _ = closed.wait_for(|&c| c) => return,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The worker machinery with a stand-in optimiser (the real one is
    //! exercised by tests/service/): panics, the time limit, cancellation,
    //! the bounded queue, progress, a locked database and the drain.

    use super::*;
    use crate::service::sqlite::{SqliteStore, TempDb};
    use crate::service::store::{Cancelled, Inserted, JobKind, JobRecord, JobStatus, NewJob};

    fn stand_in() -> Runner {
        Arc::new(crate::service::work::stand_in::StandIn)
    }

    fn start_on(
        store: Arc<dyn JobStore>,
        capacity: usize,
        workers: usize,
        timeout: Duration,
    ) -> Arc<Jobs> {
        let jobs = Jobs::new(store, capacity, workers, timeout, stand_in());
        tokio::spawn(jobs.clone().dispatch());
        jobs
    }

    fn start(capacity: usize, workers: usize, timeout: Duration) -> Arc<Jobs> {
        start_on(
            Arc::new(SqliteStore::in_memory().unwrap()),
            capacity,
            workers,
            timeout,
        )
    }

    /// As the submit route does it: reserve, commit, send.
    fn submit(jobs: &Jobs, id: &str, request: serde_json::Value) -> bool {
        let Some(slot) = jobs.reserve() else {
            return false;
        };
        let new = NewJob {
            id: id.into(),
            kind: JobKind::Optimisation,
            request: request.to_string(),
            idempotency_key: None,
            created_at_ms: now_ms(),
        };
        assert!(matches!(
            jobs.store.insert(new).unwrap(),
            Inserted::Created(_)
        ));
        slot.send(id.into());
        true
    }

    async fn wait_for(jobs: &Jobs, id: &str, what: impl Fn(&JobRecord) -> bool) -> JobRecord {
        for _ in 0..400 {
            let job = jobs.store.get(id).unwrap().unwrap();
            if what(&job) {
                return job;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        panic!("job {id} never got there: {:?}", jobs.store.get(id));
    }

    fn finished(j: &JobRecord) -> bool {
        j.status.is_finished()
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_panic_fails_the_job_and_the_worker_goes_on() {
        let jobs = start(4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "p", serde_json::json!({"panic": true})));
        assert!(submit(&jobs, "ok", serde_json::json!({"x": 1})));
        let p = wait_for(&jobs, "p", finished).await;
        assert_eq!(p.status, JobStatus::Failed);
        assert!(p.error.unwrap().message.contains("unexpectedly"));
        let ok = wait_for(&jobs, "ok", finished).await;
        assert_eq!(ok.status, JobStatus::Succeeded);
        assert_eq!(ok.attempts, 1);
    }

    /// Issue 11 item 10: cancelling a queued job gives its place back at
    /// once (it used to hold it until a worker came to skip it).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_queue_is_bounded_and_cancelling_a_queued_job_frees_its_place_at_once() {
        let jobs = start(2, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "a", serde_json::json!({"spin": true})));
        wait_for(&jobs, "a", |j| j.status == JobStatus::Running).await;
        assert!(submit(&jobs, "b", serde_json::json!({"spin": true})));
        assert!(submit(&jobs, "c", serde_json::json!({})));
        assert_eq!(jobs.queue_depth(), 2);
        assert!(
            !submit(&jobs, "x", serde_json::json!({})),
            "a full queue takes nothing"
        );
        assert!(jobs.store.get("x").unwrap().is_none(), "and stores nothing");
        // An unused reservation gives its place back.
        drop(jobs.reserve());

        for id in ["b", "c"] {
            assert!(matches!(
                jobs.cancel(id).await.unwrap(),
                Cancelled::Now {
                    was: JobStatus::Queued,
                    ..
                }
            ));
        }
        // While `a` still spins, both places are free again.
        assert_eq!(jobs.queue_depth(), 0);
        assert!(submit(&jobs, "d", serde_json::json!({})));
        assert!(submit(&jobs, "e", serde_json::json!({})));
        assert_eq!(
            jobs.store.get("a").unwrap().unwrap().status,
            JobStatus::Running
        );
        assert!(matches!(
            jobs.cancel("a").await.unwrap(),
            Cancelled::Now {
                was: JobStatus::Running,
                ..
            }
        ));
        for id in ["d", "e"] {
            assert_eq!(
                wait_for(&jobs, id, finished).await.status,
                JobStatus::Succeeded
            );
        }
        for id in ["a", "b", "c"] {
            let j = jobs.store.get(id).unwrap().unwrap();
            assert_eq!((j.status, j.result), (JobStatus::Cancelled, None), "{id}");
        }
        for id in ["b", "c"] {
            assert!(jobs.store.get(id).unwrap().unwrap().started_at_ms.is_none());
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_job_past_its_time_limit_fails_and_frees_its_worker() {
        let jobs = start(4, 1, Duration::from_millis(100));
        assert!(submit(&jobs, "slow", serde_json::json!({"spin": true})));
        assert!(submit(&jobs, "next", serde_json::json!({})));
        let slow = wait_for(&jobs, "slow", finished).await;
        assert_eq!(slow.status, JobStatus::Failed);
        let message = slow.error.unwrap().message;
        assert!(message.contains("time limit of 0.1 s"), "{message}");
        assert_eq!(
            wait_for(&jobs, "next", finished).await.status,
            JobStatus::Succeeded
        );
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn progress_is_stored_while_running_and_complete_at_the_end() {
        let jobs = start(4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "p", serde_json::json!({"progress": 300})));
        let running = wait_for(&jobs, "p", |j| j.progress.is_some()).await;
        assert_eq!(running.status, JobStatus::Running);
        assert!(running.progress.unwrap().fraction < 1.0);
        let done = wait_for(&jobs, "p", finished).await;
        assert_eq!(done.status, JobStatus::Succeeded);
        assert_eq!(done.progress.as_ref().unwrap().fraction, 1.0);
        assert_eq!(done.progress.unwrap().evaluations, 299);
    }

    /// A second connection holding `BEGIN EXCLUSIVE` on `db` until dropped.
    fn lock_exclusively(db: &TempDb) -> rusqlite::Connection {
        let c = rusqlite::Connection::open(&db.0).unwrap();
        c.execute_batch("BEGIN EXCLUSIVE").unwrap();
        c
    }

    /// Issue 11 item 5: the database is locked by another process for longer
    /// than the busy timeout while a job finishes and the next is claimed.
    /// The outcome used to be dropped (the job `running` for ever) and the
    /// next job left queued until a restart; now both wait for the lock.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_locked_database_delays_jobs_and_loses_nothing() {
        let db = TempDb::new("locked");
        let busy = Duration::from_millis(100);
        let store: Arc<dyn JobStore> = Arc::new(SqliteStore::open_with(&db.0, busy).unwrap());
        let jobs = start_on(store, 4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "a", serde_json::json!({"progress": 30})));
        assert!(submit(&jobs, "b", serde_json::json!({"x": 2})));
        wait_for(&jobs, "a", |j| j.status == JobStatus::Running).await;
        let lock = lock_exclusively(&db);
        // `a` ends (about 300 ms) while the lock lasts ten busy timeouts.
        tokio::time::sleep(10 * busy).await;
        assert_eq!(jobs.busy_workers(), 1, "the outcome is still being stored");
        drop(lock);
        let a = wait_for(&jobs, "a", finished).await;
        assert_eq!(a.status, JobStatus::Succeeded, "{a:?}");
        assert!(a.result.is_some());
        assert_eq!(a.progress.unwrap().fraction, 1.0);
        let b = wait_for(&jobs, "b", finished).await;
        assert_eq!((b.status, b.attempts), (JobStatus::Succeeded, 1), "{b:?}");
    }

    /// Issue 11 item 5: reporting progress never waits for the store,
    /// however long the database is locked (the optimiser's thread used to
    /// write it, waiting a busy timeout per write).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn progress_never_waits_for_the_store() {
        let db = TempDb::new("progress");
        let busy = Duration::from_secs(1);
        let store: Arc<dyn JobStore> = Arc::new(SqliteStore::open_with(&db.0, busy).unwrap());
        let jobs = start_on(store, 4, 1, Duration::from_secs(10));
        // 30 reports over about 300 ms, after 200 ms to take the lock.
        let request = serde_json::json!({"sleep_ms": 200, "progress": 30});
        assert!(submit(&jobs, "p", request));
        wait_for(&jobs, "p", |j| j.status == JobStatus::Running).await;
        let lock = lock_exclusively(&db);
        tokio::time::sleep(3 * busy / 2).await;
        drop(lock);
        let done = wait_for(&jobs, "p", finished).await;
        assert_eq!(done.status, JobStatus::Succeeded);
        let run_ms = done.result.unwrap()["run_ms"].as_u64().unwrap();
        assert!(run_ms < 800, "the run took {run_ms} ms");
        assert_eq!(done.progress.unwrap().evaluations, 29);
    }

    /// Issue 11 item 6: at shutdown a job still running after the grace is
    /// put back in the queue, its start counted as drained.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn shutdown_stops_taking_jobs_and_puts_running_ones_back() {
        let jobs = start(4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "a", serde_json::json!({"spin": true})));
        assert!(submit(&jobs, "b", serde_json::json!({})));
        wait_for(&jobs, "a", |j| j.status == JobStatus::Running).await;
        jobs.stop();
        assert!(
            !jobs.drain(Duration::from_millis(100)).await,
            "a spinning job keeps running"
        );
        assert_eq!(jobs.requeue_running().await.unwrap(), 1);
        let a = jobs.store.get("a").unwrap().unwrap();
        assert_eq!((a.status, a.attempts, a.drained), (JobStatus::Queued, 1, 1));
        // Its computation is stopped, and its outcome does not overwrite the queued row.
        assert!(jobs.drain(Duration::from_secs(5)).await);
        let a = jobs.store.get("a").unwrap().unwrap();
        assert_eq!((a.status, a.result), (JobStatus::Queued, None));
        assert_eq!(
            jobs.store.get("b").unwrap().unwrap().status,
            JobStatus::Queued
        );
    }
}
