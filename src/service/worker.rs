//! Execution of optimisation jobs: the bounded queue, the worker pool,
//! cancellation and the time limit.
//!
//! The queue is a bounded channel of job ids in front of the store. A
//! submission first reserves a slot (`try_reserve`: full → 429, nothing
//! written), then commits the row, then sends the id, so the queue never
//! holds more than its capacity and a refused job leaves no orphan row. A
//! dispatcher takes an id only when one of the `workers` permits is free and
//! claims the row (queued → running); a job cancelled while queued fails the
//! claim and is skipped (its queue slot is freed then, not at the cancel). Each job runs on a blocking thread inside
//! `catch_unwind`, so a panic fails the job, not the worker. Its progress is
//! written at most every [`PROGRESS_INTERVAL`].
//!
//! Cancellation and the time limit both set the job's [`CancelToken`]; the
//! store's conditional updates decide the final status (a cancelled job
//! stays cancelled even if the optimiser then returns a result). On
//! shutdown the dispatcher stops taking jobs; running jobs get the grace
//! period and, if still running, are left `running` for the next start to
//! queue again (a job is recomputed from its stored request: the optimiser
//! is deterministic for a given seed, so the result is the same).

use super::problem::operation_status;
use super::store::{now_ms, JobError, JobRecord, JobStore, Outcome, StoreError};
use crate::operations::{OperationError, Prepare, PreparedOptimisation};
use crate::optimise::control::{CancelToken, Progress};
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, oneshot, watch, OwnedSemaphorePermit, Semaphore};

/// Progress is written to the store at most this often.
pub(crate) const PROGRESS_INTERVAL: Duration = Duration::from_millis(250);
/// A job started this many times by processes that died is failed at start.
pub(crate) const MAX_ATTEMPTS: u32 = 3;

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

/// What a job computes: the optimiser in the server, a stand-in in the
/// worker's own tests. Its answer is stored as JSON.
pub(crate) type Runner = Arc<
    dyn Fn(&str, &(dyn Fn(Progress) + Sync), &CancelToken) -> Result<serde_json::Value, JobError>
        + Send
        + Sync,
>;

/// The optimiser, as jobs run it: the operation prepared from the stored
/// request (as the submission was), then run.
pub fn optimiser() -> Runner {
    Arc::new(
        |request: &str, progress: &(dyn Fn(Progress) + Sync), cancel: &CancelToken| {
            let answer = PreparedOptimisation::from_json(request)
                .and_then(|p| p.run(progress, cancel))
                .map_err(|e| operation_error(&e))?;
            serde_json::to_value(&answer)
                .map_err(|e| JobError::message(format!("the optimiser's answer is not JSON: {e}")))
        },
    )
}

/// The job runner shared by the routes and the dispatcher.
pub struct Jobs {
    pub store: Arc<dyn JobStore>,
    queue: mpsc::Sender<String>,
    capacity: usize,
    workers: usize,
    job_timeout: Duration,
    runner: Runner,
    /// Cancel tokens of the jobs running in this process.
    running: Mutex<HashMap<String, CancelToken>>,
    busy: Arc<Semaphore>,
    /// Hint for `Retry-After` when the queue is full, in seconds.
    pub retry_after_s: u64,
}

/// The dispatcher's end of the queue; give it to [`Jobs::dispatch`].
pub struct QueueReceiver(mpsc::Receiver<String>);

impl Jobs {
    pub fn new(
        store: Arc<dyn JobStore>,
        capacity: usize,
        workers: usize,
        job_timeout: Duration,
        runner: Runner,
    ) -> (Arc<Jobs>, QueueReceiver) {
        let (tx, rx) = mpsc::channel(capacity);
        let jobs = Arc::new(Jobs {
            store,
            queue: tx,
            capacity,
            workers,
            job_timeout,
            runner,
            running: Mutex::new(HashMap::new()),
            busy: Arc::new(Semaphore::new(workers)),
            retry_after_s: 5,
        });
        (jobs, QueueReceiver(rx))
    }

    /// Ids waiting in the queue.
    pub(crate) fn queue_depth(&self) -> usize {
        self.capacity - self.queue.capacity()
    }

    pub(crate) fn queue_capacity(&self) -> usize {
        self.capacity
    }

    /// Workers busy with a job (the dispatcher's waiting permit is not one).
    pub(crate) fn busy_workers(&self) -> usize {
        self.lock_running().len()
    }

    pub fn workers(&self) -> usize {
        self.workers
    }

    /// A place in the queue, or `None` if it is full.
    pub(crate) fn reserve(&self) -> Option<mpsc::OwnedPermit<String>> {
        self.queue.clone().try_reserve_owned().ok()
    }

    /// Queue jobs found in the store at start (oldest first). More than the
    /// capacity wait their turn; new submissions get 429 until they fit.
    pub(crate) fn enqueue_recovered(&self, ids: Vec<String>) {
        let queue = self.queue.clone();
        tokio::spawn(async move {
            for id in ids {
                if queue.send(id).await.is_err() {
                    break;
                }
            }
        });
    }

    /// Ask a job running in this process to stop (it was cancelled in the store).
    pub(crate) fn signal_cancel(&self, id: &str) {
        if let Some(token) = self.lock_running().get(id) {
            token.cancel();
        }
    }

    fn lock_running(&self) -> std::sync::MutexGuard<'_, HashMap<String, CancelToken>> {
        self.running.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Take ids from the queue and run them, `workers` at a time, until
    /// `shutdown` turns true. Returns when no new job will start.
    pub async fn dispatch(self: Arc<Self>, rx: QueueReceiver, mut shutdown: watch::Receiver<bool>) {
        let mut rx = rx.0;
        loop {
            let permit = tokio::select! {
                p = self.busy.clone().acquire_owned() => match p {
                    Ok(p) => p,
                    Err(_) => break,
                },
                _ = shutdown.wait_for(|&s| s) => break,
            };
            let id = tokio::select! {
                id = rx.recv() => match id {
                    Some(id) => id,
                    None => break,
                },
                _ = shutdown.wait_for(|&s| s) => break,
            };
            tokio::spawn(self.clone().run(id, permit));
        }
    }

    /// Wait until no job runs, or `grace` has passed; true if none runs.
    pub async fn drain(&self, grace: Duration) -> bool {
        let all = u32::try_from(self.workers).unwrap_or(u32::MAX);
        tokio::time::timeout(grace, self.busy.acquire_many(all))
            .await
            .is_ok_and(|p| p.is_ok())
    }

    async fn run(self: Arc<Self>, id: String, permit: OwnedSemaphorePermit) {
        let Some(job) = self.claim(&id).await else {
            return;
        };
        tracing::info!(job = %id, attempt = job.attempts, "job started");
        let token = CancelToken::new();
        self.lock_running().insert(id.clone(), token.clone());
        let sink = Arc::new(ProgressSink::new(self.store.clone(), id.clone()));
        let started = Instant::now();
        let mut rx = self.start(job.request, &token, &sink);
        let (outcome, timed_out) = self.outcome(&mut rx, &token).await;
        self.record(&id, outcome, &sink, started).await;
        // A job stopped by its time limit holds its worker until the optimiser
        // notices the token: the pool never runs more than `workers` at once.
        if timed_out {
            let _ = rx.await;
        }
        self.lock_running().remove(&id);
        drop(permit);
    }

    /// Claim a queued job (queued → running); None if it was cancelled while
    /// queued, or the store failed (it stays queued for the next start).
    async fn claim(&self, id: &str) -> Option<JobRecord> {
        let claim_id = id.to_string();
        match store_call(&self.store, move |s| s.claim(&claim_id, now_ms())).await {
            Ok(job) => job,
            Err(e) => {
                tracing::error!(job = %id, error = %e, "claiming a job; it stays queued for the next start");
                None
            }
        }
    }

    /// Run the job on a blocking thread; a panic is caught and sent as the outcome.
    fn start(&self, request: String, token: &CancelToken, sink: &Arc<ProgressSink>) -> RunReceiver {
        let (tx, rx) = oneshot::channel();
        let (runner, token, sink) = (self.runner.clone(), token.clone(), sink.clone());
        tokio::task::spawn_blocking(move || {
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                runner(&request, &|p| sink.offer(p), &token)
            }));
            let _ = tx.send(outcome);
        });
        rx
    }

    /// Wait for the run, at most the job time limit (then cancel it); true
    /// with the outcome if the limit stopped it.
    async fn outcome(&self, rx: &mut RunReceiver, token: &CancelToken) -> (Outcome, bool) {
        match tokio::time::timeout(self.job_timeout, rx).await {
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
                    self.job_timeout.as_secs_f64()
                );
                (Outcome::Failed(JobError::message(message)), true)
            }
        }
    }

    /// Store how the job ended, unless it was cancelled meanwhile.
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
        let written = store_call(&self.store, move |s| {
            s.finish(&fin_id, &outcome, progress.as_ref(), now_ms())
        })
        .await;
        match written {
            Ok(true) => {
                tracing::info!(job = %id, status, elapsed_s = started.elapsed().as_secs_f64(), "job finished")
            }
            Ok(false) => {
                // Cancelled meanwhile: the outcome goes, the best verified design so far stays.
                if let Some(p) = sink.latest() {
                    let (store, fin_id) = (self.store.clone(), id.to_string());
                    if let Err(e) =
                        store_call(&store, move |s| s.record_progress(&fin_id, &p)).await
                    {
                        tracing::warn!(job = %id, error = %e, "storing a cancelled job's last progress");
                    }
                }
                tracing::info!(job = %id, "job was cancelled; its outcome is discarded, its last progress kept")
            }
            Err(e) => tracing::error!(job = %id, error = %e, "storing the outcome"),
        }
    }
}

/// The outcome of one run, panics caught.
type RunReceiver = oneshot::Receiver<std::thread::Result<Result<serde_json::Value, JobError>>>;

/// A failed operation as stored in the job's `error`, with the status the
/// same failure gets as a synchronous answer.
fn operation_error(e: &OperationError) -> JobError {
    JobError {
        errors: match e {
            OperationError::Input(input) => input.field_errors().to_vec(),
            _ => Vec::new(),
        },
        message: e.to_string(),
        status: Some(operation_status(e).as_u16()),
    }
}

/// Receives progress from the optimiser (from any of its threads) and writes
/// it to the store at most every [`PROGRESS_INTERVAL`].
struct ProgressSink {
    store: Arc<dyn JobStore>,
    id: String,
    last_write: Mutex<Option<Instant>>,
    latest: Mutex<Option<Progress>>,
}

impl ProgressSink {
    fn new(store: Arc<dyn JobStore>, id: String) -> Self {
        ProgressSink {
            store,
            id,
            last_write: Mutex::new(None),
            latest: Mutex::new(None),
        }
    }

    fn offer(&self, progress: Progress) {
        if let Ok(mut latest) = self.latest.lock() {
            *latest = Some(progress.clone());
        }
        // Another thread writing right now: this snapshot is not needed.
        let Ok(mut last) = self.last_write.try_lock() else {
            return;
        };
        if last.is_some_and(|t| t.elapsed() < PROGRESS_INTERVAL) {
            return;
        }
        *last = Some(Instant::now());
        if let Err(e) = self.store.record_progress(&self.id, &progress) {
            tracing::warn!(job = %self.id, error = %e, "storing progress");
        }
    }

    fn latest(&self) -> Option<Progress> {
        self.latest.lock().ok().and_then(|p| p.clone())
    }
}

#[cfg(test)]
mod tests {
    //! The worker machinery with a stand-in optimiser (the real one is
    //! exercised by tests/service/service_jobs.rs): panics, the time limit,
    //! cancellation, the bounded queue and progress.

    use super::*;
    use crate::service::sqlite::SqliteStore;
    use crate::service::store::{Cancelled, Inserted, JobRecord, JobStatus, NewJob};

    /// A stand-in: `{"panic": true}` panics, `{"spin": true}` runs until
    /// cancelled, `{"progress": n}` reports n times over about 300 ms.
    fn stand_in() -> Runner {
        Arc::new(
            |request: &str, progress: &(dyn Fn(Progress) + Sync), cancel: &CancelToken| {
                let v: serde_json::Value = serde_json::from_str(request).unwrap();
                if v["panic"] == true {
                    panic!("stand-in optimiser panics on purpose");
                }
                if v["spin"] == true {
                    while !cancel.is_cancelled() {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    return Ok(serde_json::json!({"partial": true}));
                }
                let n = v["progress"].as_u64().unwrap_or(0);
                for i in 0..n {
                    progress(Progress::simple(i as f64 / n as f64, i, Some(1.0)));
                    std::thread::sleep(Duration::from_micros(300_000 / n));
                }
                Ok(serde_json::json!({"done": request}))
            },
        )
    }

    fn start(
        capacity: usize,
        workers: usize,
        timeout: Duration,
    ) -> (Arc<Jobs>, watch::Sender<bool>) {
        let store: Arc<dyn JobStore> = Arc::new(SqliteStore::in_memory().unwrap());
        let (jobs, rx) = Jobs::new(store, capacity, workers, timeout, stand_in());
        let (stop, stop_rx) = watch::channel(false);
        tokio::spawn(jobs.clone().dispatch(rx, stop_rx));
        (jobs, stop)
    }

    /// As the submit route does it: reserve, commit, send.
    fn submit(jobs: &Jobs, id: &str, request: serde_json::Value) -> bool {
        let Some(slot) = jobs.reserve() else {
            return false;
        };
        let new = NewJob {
            id: id.into(),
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
        let (jobs, _stop) = start(4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "p", serde_json::json!({"panic": true})));
        assert!(submit(&jobs, "ok", serde_json::json!({"x": 1})));
        let p = wait_for(&jobs, "p", finished).await;
        assert_eq!(p.status, JobStatus::Failed);
        assert!(p.error.unwrap().message.contains("unexpectedly"));
        let ok = wait_for(&jobs, "ok", finished).await;
        assert_eq!(ok.status, JobStatus::Succeeded);
        assert_eq!(ok.attempts, 1);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_queue_is_bounded_and_cancel_stops_queued_and_running_jobs() {
        let (jobs, _stop) = start(1, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "a", serde_json::json!({"spin": true})));
        wait_for(&jobs, "a", |j| j.status == JobStatus::Running).await;
        assert!(submit(&jobs, "b", serde_json::json!({"spin": true})));
        assert_eq!(jobs.queue_depth(), 1);
        assert!(
            !submit(&jobs, "c", serde_json::json!({})),
            "a full queue takes nothing"
        );
        assert!(jobs.store.get("c").unwrap().is_none(), "and stores nothing");

        assert!(matches!(
            jobs.store.cancel("b", now_ms()).unwrap(),
            Cancelled::Now { .. }
        ));
        assert!(matches!(
            jobs.store.cancel("a", now_ms()).unwrap(),
            Cancelled::Now { .. }
        ));
        jobs.signal_cancel("a");
        // The worker frees up and skips the cancelled queued job, which held
        // its queue slot until then; then the next job runs.
        for _ in 0..200 {
            if jobs.queue_depth() == 0 && jobs.busy_workers() == 0 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        assert!(submit(&jobs, "d", serde_json::json!({})));
        let d = wait_for(&jobs, "d", finished).await;
        assert_eq!(d.status, JobStatus::Succeeded);
        for id in ["a", "b"] {
            let j = jobs.store.get(id).unwrap().unwrap();
            assert_eq!((j.status, j.result), (JobStatus::Cancelled, None), "{id}");
        }
        assert!(jobs
            .store
            .get("b")
            .unwrap()
            .unwrap()
            .started_at_ms
            .is_none());
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_job_past_its_time_limit_fails_and_frees_its_worker() {
        let (jobs, _stop) = start(4, 1, Duration::from_millis(100));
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
        let (jobs, _stop) = start(4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "p", serde_json::json!({"progress": 300})));
        let running = wait_for(&jobs, "p", |j| j.progress.is_some()).await;
        assert_eq!(running.status, JobStatus::Running);
        assert!(running.progress.unwrap().fraction < 1.0);
        let done = wait_for(&jobs, "p", finished).await;
        assert_eq!(done.status, JobStatus::Succeeded);
        assert_eq!(done.progress.as_ref().unwrap().fraction, 1.0);
        assert_eq!(done.progress.unwrap().evaluations, 299);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn shutdown_stops_taking_jobs_and_drains() {
        let (jobs, stop) = start(4, 1, Duration::from_secs(10));
        assert!(submit(&jobs, "a", serde_json::json!({"spin": true})));
        wait_for(&jobs, "a", |j| j.status == JobStatus::Running).await;
        stop.send(true).unwrap();
        assert!(
            !jobs.drain(Duration::from_millis(100)).await,
            "a spinning job keeps running"
        );
        // Left running: the next start re-queues it.
        assert_eq!(
            jobs.store.get("a").unwrap().unwrap().status,
            JobStatus::Running
        );
        jobs.signal_cancel("a");
        assert!(jobs.drain(Duration::from_secs(5)).await);
    }
}
