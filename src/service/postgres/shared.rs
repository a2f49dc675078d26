//! The shared executor: this replica's workers taking tasks from the
//! PostgreSQL store, beside the workers of every other replica.
//!
//! Each of `workers` permits takes one task at a time
//! ([`PgStore::claim_task`]); with none to take it waits for an
//! announcement (`LISTEN`) or a slow poll. A heartbeat renews the leases of
//! the tasks running here every third of the lease; a task whose lease it
//! could not renew (its job was cancelled, or another replica took it over
//! after this one was cut off) has its computation stopped. The replica
//! that stores a job's last result assembles the answer and finishes the
//! job; the poll also assembles jobs whose every task is done but whose
//! replica died before the answer. On shutdown the tasks still running
//! after the grace period go back to the queue, counted as drained.

use super::{ClaimedTask, Completable, PgStore, TaskStored};
use crate::optimise::control::{CancelToken, Progress};
use crate::service::store::{now_ms, JobError, JobStore, Outcome, StoreError};
use crate::service::work::Work;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio::sync::{watch, OwnedSemaphorePermit, Semaphore};

/// With nothing announced, look for tasks this often anyway.
const POLL: Duration = Duration::from_secs(2);
/// Progress of a one-task job is written at most this often.
const PROGRESS_INTERVAL: Duration = crate::service::worker::PROGRESS_INTERVAL;

/// A task running here.
struct Running {
    job_id: String,
    token: CancelToken,
}

pub(crate) struct Shared {
    pub(crate) store: Arc<PgStore>,
    work: Arc<dyn Work>,
    workers: usize,
    job_timeout: Duration,
    lease: Duration,
    max_attempts: u32,
    running: Mutex<HashMap<i64, Running>>,
    busy: Arc<Semaphore>,
    stopping: watch::Sender<bool>,
}

impl Shared {
    pub(crate) fn new(
        store: Arc<PgStore>,
        work: Arc<dyn Work>,
        workers: usize,
        job_timeout: Duration,
        lease: Duration,
        max_attempts: u32,
    ) -> Arc<Shared> {
        Arc::new(Shared {
            store,
            work,
            workers,
            job_timeout,
            lease,
            max_attempts,
            running: Mutex::new(HashMap::new()),
            busy: Arc::new(Semaphore::new(workers)),
            stopping: watch::channel(false).0,
        })
    }

    fn lock_running(&self) -> MutexGuard<'_, HashMap<i64, Running>> {
        self.running.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Tasks running here.
    pub(crate) fn busy_workers(&self) -> usize {
        self.lock_running().len()
    }

    /// Stop the computations of job `id`'s tasks running here (cancelled).
    pub(crate) fn signal_cancel(&self, id: &str) {
        for r in self.lock_running().values() {
            if r.job_id == id {
                r.token.cancel();
            }
        }
    }

    pub(crate) fn stop(&self) {
        self.stopping.send_replace(true);
    }

    /// Take and run tasks until [`Self::stop`]; the heartbeat runs beside.
    pub(crate) async fn dispatch(self: Arc<Self>) {
        let heartbeat = tokio::spawn(self.clone().heartbeat());
        let mut stop = self.stopping.subscribe();
        loop {
            let permit = tokio::select! {
                p = self.busy.clone().acquire_owned() => match p {
                    Ok(p) => p,
                    Err(_) => break,
                },
                _ = stop.wait_for(|&s| s) => break,
            };
            // Subscribe before looking, so an announcement in between is not missed.
            let announced = self.store.announced.clone();
            let wake = announced.notified();
            tokio::pin!(wake);
            wake.as_mut().enable();
            let claim = self
                .store
                .call(
                    self.store
                        .claim_task(now_ms(), self.lease, self.max_attempts),
                )
                .await;
            match claim {
                Ok(Some(task)) => {
                    tokio::spawn(self.clone().run(task, permit));
                    continue;
                }
                Ok(None) => {}
                Err(e) => tracing::warn!(error = %e, "taking a task; trying again"),
            }
            drop(permit);
            self.assemble_completable().await;
            tokio::select! {
                _ = &mut wake => {}
                _ = tokio::time::sleep(POLL) => {}
                _ = stop.wait_for(|&s| s) => break,
            }
        }
        heartbeat.abort();
    }

    /// Renew the leases of the tasks running here every third of the lease;
    /// stop those no longer held.
    async fn heartbeat(self: Arc<Self>) {
        let mut tick = tokio::time::interval(self.lease / 3);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
            let seqs: Vec<i64> = self.lock_running().keys().copied().collect();
            if seqs.is_empty() {
                continue;
            }
            match self
                .store
                .call(self.store.renew(seqs.clone(), now_ms(), self.lease))
                .await
            {
                Ok(held) => {
                    for seq in seqs.iter().filter(|s| !held.contains(s)) {
                        if let Some(r) = self.lock_running().get(seq) {
                            tracing::info!(job = %r.job_id, task = seq, "task no longer held here (job cancelled or task taken over); stopping it");
                            r.token.cancel();
                        }
                    }
                }
                Err(e) => tracing::warn!(error = %e, "renewing task leases; trying again"),
            }
        }
    }

    async fn run(self: Arc<Self>, task: ClaimedTask, permit: OwnedSemaphorePermit) {
        let token = CancelToken::new();
        self.lock_running().insert(
            task.seq,
            Running {
                job_id: task.job_id.clone(),
                token: token.clone(),
            },
        );
        tracing::info!(job = %task.job_id, task = %task.key, attempt = task.attempts, "task started");
        let started = Instant::now();
        let latest: Arc<Mutex<Option<Progress>>> = Arc::new(Mutex::new(None));
        let writer = (task.tasks_total == 1).then(|| {
            tokio::spawn(write_progress(
                self.store.clone(),
                task.job_id.clone(),
                task.seq,
                latest.clone(),
            ))
        });
        let outcome = self.compute(&task, &token, &latest).await;
        if let Some(w) = writer {
            w.abort();
        }
        if !token.is_cancelled() || matches!(outcome, Err(TaskEnd::TimedOut(_))) {
            self.record(&task, outcome, &latest, started).await;
        } else {
            tracing::info!(job = %task.job_id, task = %task.key, "task stopped (cancelled, taken over, or put back at shutdown); its outcome is discarded");
        }
        self.lock_running().remove(&task.seq);
        drop(permit);
    }

    /// Run the task on a blocking thread, at most the job time limit.
    async fn compute(
        &self,
        task: &ClaimedTask,
        token: &CancelToken,
        latest: &Arc<Mutex<Option<Progress>>>,
    ) -> Result<serde_json::Value, TaskEnd> {
        let (work, kind, request) = (self.work.clone(), task.kind, task.request.clone());
        let (t, sink) = (token.clone(), latest.clone());
        let mut handle = tokio::task::spawn_blocking(move || {
            catch_unwind(AssertUnwindSafe(|| {
                work.run_task(
                    kind,
                    &request,
                    &|p| *sink.lock().unwrap_or_else(|e| e.into_inner()) = Some(p),
                    &t,
                )
            }))
        });
        match tokio::time::timeout(self.job_timeout, &mut handle).await {
            Ok(Ok(Ok(Ok(v)))) => Ok(v),
            Ok(Ok(Ok(Err(e)))) => Err(TaskEnd::Failed(e)),
            Ok(Ok(Err(_panic))) => Err(TaskEnd::Failed(JobError::message(
                "the optimiser failed unexpectedly (a defect: please report the request)",
            ))),
            Ok(Err(_lost)) => Err(TaskEnd::Failed(JobError::message("the job was lost"))),
            Err(_elapsed) => {
                token.cancel();
                // The worker stays busy until the computation notices.
                let _ = handle.await;
                Err(TaskEnd::TimedOut(JobError::message(format!(
                    "the job ran past its time limit of {} s and was stopped",
                    self.job_timeout.as_secs_f64()
                ))))
            }
        }
    }

    /// Store a task's outcome (retrying while the store fails); the last
    /// result of a job assembles and finishes it.
    async fn record(
        &self,
        task: &ClaimedTask,
        outcome: Result<serde_json::Value, TaskEnd>,
        latest: &Mutex<Option<Progress>>,
        started: Instant,
    ) {
        let progress = latest.lock().unwrap_or_else(|e| e.into_inner()).clone();
        match outcome {
            Ok(value) => {
                let (job, seq) = (task.job_id.clone(), task.seq);
                let stored = self
                    .retry("storing a task result", &task.job_id, || {
                        self.store.store_result(job.clone(), seq, value.clone())
                    })
                    .await;
                match stored {
                    Some(TaskStored::Stored { remaining: 0 }) => {
                        tracing::info!(job = %task.job_id, task = %task.key, elapsed_s = started.elapsed().as_secs_f64(), "task done, the job's last");
                        // A job of several tasks keeps the progress its last
                        // task's result wrote (every task, every span done).
                        let progress = if task.tasks_total == 1 {
                            progress.map(|p| Progress { fraction: 1.0, ..p })
                        } else {
                            None
                        };
                        let job = Completable {
                            id: task.job_id.clone(),
                            kind: task.kind,
                            request: String::new(),
                        };
                        self.assemble(job, progress).await;
                    }
                    Some(TaskStored::Stored { remaining }) => {
                        tracing::info!(job = %task.job_id, task = %task.key, remaining, elapsed_s = started.elapsed().as_secs_f64(), "task done");
                    }
                    Some(TaskStored::Duplicate) => tracing::info!(
                        job = %task.job_id,
                        task = %task.key,
                        "a late duplicate result is ignored (the task was done already, or its job is over)"
                    ),
                    None => {}
                }
            }
            Err(TaskEnd::Failed(e) | TaskEnd::TimedOut(e)) => {
                let job = task.job_id.clone();
                let outcome = Outcome::Failed(e);
                let store = self.store.clone();
                let failed = self
                    .retry("storing a failed task", &task.job_id, || {
                        let (store, job, outcome, p) = (
                            store.clone(),
                            job.clone(),
                            outcome.clone(),
                            progress.clone(),
                        );
                        async move {
                            tokio::task::spawn_blocking(move || {
                                store.finish(&job, &outcome, p.as_ref(), now_ms())
                            })
                            .await
                            .map_err(|e| StoreError::Backend(e.to_string()))?
                        }
                    })
                    .await;
                if failed == Some(true) {
                    tracing::info!(job = %task.job_id, task = %task.key, "task failed: the job fails");
                }
            }
        }
    }

    /// Assemble the answer of a job whose every task is done and finish it
    /// (a conditional update: of replicas racing to, one wins).
    async fn assemble(&self, job: Completable, progress: Option<Progress>) {
        let Some(results) = self
            .retry("reading task results", &job.id, || {
                self.store.task_results(job.id.clone())
            })
            .await
        else {
            return;
        };
        let request = if job.request.is_empty() {
            let (store, id) = (self.store.clone(), job.id.clone());
            match tokio::task::spawn_blocking(move || store.get(&id)).await {
                Ok(Ok(Some(record))) => record.request,
                _ => return, // The poll assembles it later.
            }
        } else {
            job.request.clone()
        };
        let (work, kind) = (self.work.clone(), job.kind);
        let answer = tokio::task::spawn_blocking(move || {
            catch_unwind(AssertUnwindSafe(|| work.assemble(kind, &request, &results)))
        })
        .await;
        let outcome = match answer {
            Ok(Ok(Ok(v))) => Outcome::Succeeded(v),
            Ok(Ok(Err(e))) => Outcome::Failed(e),
            _ => Outcome::Failed(JobError::message(
                "assembling the answer failed unexpectedly (a defect: please report the request)",
            )),
        };
        let status = match &outcome {
            Outcome::Succeeded(_) => "succeeded",
            Outcome::Failed(_) => "failed",
        };
        let (store, id) = (self.store.clone(), job.id.clone());
        let finished = self
            .retry("storing the outcome", &job.id, || {
                let (store, id, outcome, p) =
                    (store.clone(), id.clone(), outcome.clone(), progress.clone());
                async move {
                    tokio::task::spawn_blocking(move || {
                        store.finish(&id, &outcome, p.as_ref(), now_ms())
                    })
                    .await
                    .map_err(|e| StoreError::Backend(e.to_string()))?
                }
            })
            .await;
        if finished == Some(true) {
            tracing::info!(job = %job.id, status, "job finished");
        }
    }

    /// Jobs whose replica died between their last result and their answer.
    async fn assemble_completable(&self) {
        let jobs = match self.store.call(self.store.completable()).await {
            Ok(jobs) => jobs,
            Err(e) => {
                tracing::warn!(error = %e, "looking for jobs to assemble");
                return;
            }
        };
        for job in jobs {
            tracing::info!(job = %job.id, "every task is done: assembling the answer a stopped replica left");
            self.assemble(job, None).await;
        }
    }

    /// Run a store call until it succeeds, 50 ms doubling to 2 s between
    /// tries; `None` if the server stops first.
    async fn retry<T, F, Fut>(&self, what: &str, job: &str, f: F) -> Option<T>
    where
        T: Send + 'static,
        F: Fn() -> Fut,
        Fut: std::future::Future<Output = Result<T, StoreError>> + Send + 'static,
    {
        let mut wait = Duration::from_millis(50);
        let mut stop = self.stopping.subscribe();
        loop {
            match self.store.call(f()).await {
                Ok(v) => return Some(v),
                Err(e) => {
                    tracing::warn!(job, error = %e, retry_in_ms = wait.as_millis() as u64, "{what}: retrying")
                }
            }
            tokio::select! {
                _ = tokio::time::sleep(wait) => {}
                _ = stop.wait_for(|&s| s) => return None,
            }
            wait = (wait * 2).min(Duration::from_secs(2));
        }
    }

    /// Wait until no task runs here, or `grace` has passed; true if none runs.
    pub(crate) async fn drain(&self, grace: Duration) -> bool {
        let all = u32::try_from(self.workers).unwrap_or(u32::MAX);
        tokio::time::timeout(grace, self.busy.acquire_many(all))
            .await
            .is_ok_and(|p| p.is_ok())
    }

    /// After the grace period: this replica's running tasks go back to the
    /// queue, counted as drained, and their computations stop. Returns how
    /// many jobs went back to queued.
    pub(crate) async fn requeue_running(&self) -> Result<usize, StoreError> {
        let jobs = self.store.call(self.store.release_mine()).await?;
        let store = self.store.clone();
        let requeued = tokio::task::spawn_blocking(move || store.requeue_drained(&jobs))
            .await
            .map_err(|e| StoreError::Backend(e.to_string()))??;
        for r in self.lock_running().values() {
            r.token.cancel();
        }
        Ok(requeued)
    }

    pub(crate) fn workers(&self) -> usize {
        self.workers
    }
}

/// How a task ended without a result.
enum TaskEnd {
    Failed(JobError),
    TimedOut(JobError),
}

/// Store a one-task job's latest progress at most every [`PROGRESS_INTERVAL`].
async fn write_progress(
    store: Arc<PgStore>,
    job: String,
    seq: i64,
    latest: Arc<Mutex<Option<Progress>>>,
) {
    let mut written: Option<Progress> = None;
    loop {
        tokio::time::sleep(PROGRESS_INTERVAL).await;
        let p = latest.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let Some(p) = p.filter(|p| written.as_ref() != Some(p)) else {
            continue;
        };
        match store
            .call(store.task_progress(job.clone(), seq, p.clone()))
            .await
        {
            Ok(()) => written = Some(p),
            Err(e) => tracing::warn!(job = %job, error = %e, "storing progress; trying again"),
        }
    }
}
