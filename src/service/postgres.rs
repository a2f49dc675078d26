//! The shared job store: PostgreSQL, for any number of `stockbridge serve`
//! replicas on one database (`serve --db postgres://…`).
//!
//! Jobs live in `jobs` as in the SQLite store; each job's work lives in
//! `tasks`, one row per task that [`Work::plan`] gives for its stored
//! request, inserted in the job's own transaction. Workers of every replica
//! take tasks, not jobs ([`shared`]): `SELECT … FOR UPDATE SKIP LOCKED` under
//! a lease (owner = this replica's id, expiry renewed by a heartbeat). A
//! result is written once: the write is conditional on the task not being
//! done, so a duplicate (a replica that lost its lease and finished anyway)
//! is ignored. Completions of one job are serialised by a lock on its row,
//! so exactly one of them sees the last task done; that replica assembles
//! the answer and finishes the job (a conditional update, as everywhere).
//!
//! Liveness: each replica holds a session advisory lock
//! `pg_advisory_lock(LOCK_CLASS, id)` on its own connection (which also
//! `LISTEN`s for new tasks). The database drops the lock when that session
//! ends, so a task whose owner's lock is gone (the replica was killed) is
//! taken up again at once; one whose lease expired (a replica cut off from
//! the database, or hung) too. Start-up never re-queues a task whose owner
//! still holds its lock. A task taken up again counts an attempt; once the
//! attempts that dying replicas ended reach `--max-attempts`, the job fails
//! (a task that kills every replica must not loop).
//!
//! The trait is synchronous: calls run on the store's own small runtime and
//! the caller waits for the answer (from a blocking thread, as the service
//! calls every store); the executor awaits the same futures without
//! blocking. Migrations are versioned (`schema_migrations`) and applied at
//! open under a transaction advisory lock, so replicas starting together
//! apply each exactly once.

pub(crate) mod shared;

use super::store::{
    Cancelled, Inserted, JobError, JobKind, JobRecord, JobStatus, JobStore, ListQuery, NewJob,
    Outcome, Page, StoreError,
};
use super::work::{shared_progress, Work};
use crate::optimise::control::Progress;
use deadpool_postgres::{Manager, ManagerConfig, Pool, RecyclingMethod};
use std::collections::{HashMap, HashSet};
use std::future::Future;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Notify;
use tokio_postgres::error::SqlState;
use tokio_postgres::{AsyncMessage, GenericClient, NoTls, Row};

/// The first key of every advisory lock this store takes ("SB").
const LOCK_CLASS: i32 = 0x5342;
/// The second key of the migration lock; replica ids are 1 and above.
const MIGRATION_LOCK: i32 = 0;
/// The channel a new or released task is announced on.
const CHANNEL: &str = "stockbridge_tasks";
/// Connections per replica, beside the session connection.
const POOL_SIZE: usize = 16;
/// Rows deleted per transaction by a purge.
const PURGE_BATCH: i64 = 500;

/// The migrations, in order: version `i + 1` is `MIGRATIONS[i]`.
const MIGRATIONS: &[&str] = &["
CREATE TABLE jobs (
    seq             BIGSERIAL PRIMARY KEY,
    id              TEXT NOT NULL UNIQUE,
    kind            TEXT NOT NULL DEFAULT 'optimisation'
                    CHECK (kind IN ('optimisation', 'line')),
    status          TEXT NOT NULL
                    CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    request         TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,
    created_at_ms   BIGINT NOT NULL,
    started_at_ms   BIGINT,
    finished_at_ms  BIGINT,
    attempts        INTEGER NOT NULL DEFAULT 0,
    drained         INTEGER NOT NULL DEFAULT 0,
    progress        TEXT,
    result          TEXT,
    error           TEXT,
    tasks_total     INTEGER NOT NULL DEFAULT 0,
    tasks_done      INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX jobs_status_created ON jobs (status, created_at_ms);
CREATE INDEX jobs_finished ON jobs (finished_at_ms) WHERE finished_at_ms IS NOT NULL;
CREATE TABLE tasks (
    seq              BIGSERIAL PRIMARY KEY,
    job_id           TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    key              TEXT NOT NULL,
    request          TEXT NOT NULL,
    status           TEXT NOT NULL
                     CHECK (status IN ('queued', 'running', 'done', 'cancelled')),
    lease_owner      INTEGER,
    lease_expires_ms BIGINT,
    attempts         INTEGER NOT NULL DEFAULT 0,
    drained          INTEGER NOT NULL DEFAULT 0,
    result           TEXT,
    error            TEXT,
    UNIQUE (job_id, key)
);
CREATE INDEX tasks_open ON tasks (seq) WHERE status IN ('queued', 'running');
"];

const COLUMNS: &str = "seq, id, kind, status, request, idempotency_key, created_at_ms, \
                       started_at_ms, finished_at_ms, attempts, drained, progress, result, error";

/// The tasks whose owner is gone: its session lock released (the replica
/// died) or its lease expired. `$1` is now in ms. Only this database's locks
/// count: a replica of another database on the server may have the same id.
const ORPHANED: &str = "t.status = 'running' AND (t.lease_expires_ms < $1 OR t.lease_owner NOT IN \
     (SELECT l.objid::bigint FROM pg_locks l WHERE l.locktype = 'advisory' \
      AND l.classid = 21314 AND l.objsubid = 2 AND l.granted \
      AND l.database = (SELECT oid FROM pg_database WHERE datname = current_database())))";

fn backend(e: impl std::fmt::Display) -> StoreError {
    StoreError::Backend(e.to_string())
}

/// A task this replica now holds.
#[derive(Debug, Clone)]
pub(crate) struct ClaimedTask {
    pub seq: i64,
    pub job_id: String,
    pub kind: JobKind,
    pub key: String,
    pub request: String,
    pub attempts: u32,
    /// How many tasks the job has.
    pub tasks_total: u32,
}

/// What storing a task's result did.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum TaskStored {
    /// Stored; the job's tasks left to do.
    Stored { remaining: u32 },
    /// The task was done already (or its job is over): this result is ignored.
    Duplicate,
}

/// A job whose every task is done, waiting to be assembled.
#[derive(Debug, Clone)]
pub(crate) struct Completable {
    pub id: String,
    pub kind: JobKind,
    pub request: String,
}

pub(crate) struct PgStore {
    runtime: Option<tokio::runtime::Runtime>,
    pool: Pool,
    config: tokio_postgres::Config,
    work: Arc<dyn Work>,
    /// This replica's id: the owner of the leases it takes, the second key
    /// of its session lock.
    replica: i32,
    /// Rung when a task is announced (and when the session reconnects).
    pub(crate) announced: Arc<Notify>,
}

impl Drop for PgStore {
    fn drop(&mut self) {
        if let Some(rt) = self.runtime.take() {
            rt.shutdown_background();
        }
    }
}

/// `url` with its password replaced, for logs.
pub(crate) fn redacted(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    let (auth, host) = match rest.rsplit_once('@') {
        Some((auth, host)) => (auth, host),
        None => return url.to_string(),
    };
    match auth.split_once(':') {
        Some((user, _)) => format!("{scheme}://{user}:***@{host}"),
        None => url.to_string(),
    }
}

impl PgStore {
    /// Connect to `url`, apply the migrations, and take this replica's
    /// session lock; jobs are planned into tasks by `work`.
    pub(crate) fn open(url: &str, work: Arc<dyn Work>) -> Result<PgStore, StoreError> {
        let shown = redacted(url);
        let mut config: tokio_postgres::Config = url.parse().map_err(|e| {
            StoreError::Unusable(format!("--db {shown} is not a PostgreSQL URL: {e}"))
        })?;
        config.application_name("stockbridge");
        config.connect_timeout(Duration::from_secs(10));
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("stockbridge-pg")
            .enable_all()
            .build()
            .map_err(backend)?;
        let manager = Manager::from_config(
            config.clone(),
            NoTls,
            ManagerConfig {
                recycling_method: RecyclingMethod::Fast,
            },
        );
        let pool = runtime
            .block_on(async { Pool::builder(manager).max_size(POOL_SIZE).build() })
            .map_err(backend)?;
        let mut store = PgStore {
            runtime: Some(runtime),
            pool,
            config,
            work,
            replica: 0,
            announced: Arc::new(Notify::new()),
        };
        store
            .block(migrate(store.pool.clone()))
            .map_err(|e| StoreError::Unusable(format!("opening the job database {shown}: {e}")))?;
        store.replica =
            store.block(start_session(store.config.clone(), store.announced.clone()))?;
        Ok(store)
    }

    /// This replica's id (the owner of its leases).
    pub(crate) fn replica(&self) -> i32 {
        self.replica
    }

    fn handle(&self) -> &tokio::runtime::Handle {
        self.runtime
            .as_ref()
            .expect("the runtime lives as long as the store")
            .handle()
    }

    /// Run `fut` on the store's runtime and wait for it here (any thread).
    fn block<T: Send + 'static>(
        &self,
        fut: impl Future<Output = Result<T, StoreError>> + Send + 'static,
    ) -> Result<T, StoreError> {
        let (tx, rx) = std::sync::mpsc::channel();
        self.handle().spawn(async move {
            let _ = tx.send(fut.await);
        });
        rx.recv()
            .map_err(|_| StoreError::Backend("the job store's runtime stopped".into()))?
    }

    /// Run `fut` on the store's runtime and await it.
    pub(crate) async fn call<T: Send + 'static>(
        &self,
        fut: impl Future<Output = Result<T, StoreError>> + Send + 'static,
    ) -> Result<T, StoreError> {
        self.handle()
            .spawn(fut)
            .await
            .map_err(|e| StoreError::Backend(format!("store call aborted: {e}")))?
    }

    fn pool(&self) -> Pool {
        self.pool.clone()
    }
}

async fn client(pool: &Pool) -> Result<deadpool_postgres::Object, StoreError> {
    pool.get()
        .await
        .map_err(|e| backend(format!("connecting to the job database: {e}")))
}

fn db(e: tokio_postgres::Error) -> StoreError {
    backend(e)
}

/// Apply every migration not yet applied, under the migration lock.
async fn migrate(pool: Pool) -> Result<(), StoreError> {
    let mut conn = client(&pool).await?;
    let tx = conn.transaction().await.map_err(db)?;
    tx.execute(
        "SELECT pg_advisory_xact_lock($1, $2)",
        &[&LOCK_CLASS, &MIGRATION_LOCK],
    )
    .await
    .map_err(db)?;
    tx.batch_execute(
        "CREATE TABLE IF NOT EXISTS schema_migrations \
         (version INTEGER PRIMARY KEY, applied_at_ms BIGINT NOT NULL)",
    )
    .await
    .map_err(db)?;
    let applied: i32 = tx
        .query_one(
            "SELECT COALESCE(MAX(version), 0) FROM schema_migrations",
            &[],
        )
        .await
        .map_err(db)?
        .get(0);
    let known = MIGRATIONS.len() as i32;
    if applied > known {
        return Err(StoreError::Unusable(format!(
            "the job database has schema version {applied}, this build knows {known}: \
             use a newer stockbridge"
        )));
    }
    for (i, sql) in MIGRATIONS.iter().enumerate().skip(applied as usize) {
        tx.batch_execute(sql).await.map_err(db)?;
        tx.execute(
            "INSERT INTO schema_migrations (version, applied_at_ms) VALUES ($1, $2)",
            &[&(i as i32 + 1), &super::store::now_ms()],
        )
        .await
        .map_err(db)?;
        tracing::info!(version = i + 1, "job database migrated");
    }
    tx.commit().await.map_err(db)
}

/// Open the replica's session: pick an id whose lock is free, hold the lock
/// and `LISTEN` for tasks; the session reconnects (same id) if it drops.
async fn start_session(
    config: tokio_postgres::Config,
    announced: Arc<Notify>,
) -> Result<i32, StoreError> {
    let (client, mut connection) = config
        .connect(NoTls)
        .await
        .map_err(|e| backend(format!("connecting to the job database: {e}")))?;
    let (ready_tx, ready_rx) = tokio::sync::oneshot::channel::<Result<i32, StoreError>>();
    tokio::spawn(async move {
        let bell = announced.clone();
        let drive = drive(&mut connection, &bell);
        tokio::pin!(drive);
        let setup = async {
            for _ in 0..16 {
                let id = (uuid::Uuid::new_v4().as_u128() as u32 & 0x7fff_ffff).max(1) as i32;
                if take_session(&client, id).await? {
                    return Ok(id);
                }
            }
            Err(backend("no free replica id after 16 tries"))
        };
        let id = tokio::select! {
            id = setup => id,
            _ = &mut drive => Err(backend("the job database closed the session")),
        };
        let ok = id.as_ref().ok().copied();
        let _ = ready_tx.send(id);
        let Some(id) = ok else { return };
        drive.await;
        drop(client);
        keep_session(config, id, announced).await;
    });
    ready_rx
        .await
        .map_err(|_| backend("the session task ended"))?
}

/// Lock `id` for this session (false if another holds it) and listen.
async fn take_session(client: &tokio_postgres::Client, id: i32) -> Result<bool, StoreError> {
    let locked: bool = client
        .query_one("SELECT pg_try_advisory_lock($1, $2)", &[&LOCK_CLASS, &id])
        .await
        .map_err(db)?
        .get(0);
    if locked {
        client
            .batch_execute(&format!("LISTEN {CHANNEL}"))
            .await
            .map_err(db)?;
    }
    Ok(locked)
}

/// Poll the session's connection, ringing `announced` on each notification,
/// until it ends.
async fn drive(
    connection: &mut tokio_postgres::Connection<
        tokio_postgres::Socket,
        tokio_postgres::tls::NoTlsStream,
    >,
    announced: &Notify,
) {
    loop {
        match std::future::poll_fn(|cx| connection.poll_message(cx)).await {
            Some(Ok(AsyncMessage::Notification(_))) => announced.notify_waiters(),
            Some(Ok(_)) => {}
            Some(Err(e)) => {
                tracing::warn!(error = %e, "the job database session failed");
                return;
            }
            None => return,
        }
    }
}

/// Reconnect a lost session under the same id, for the life of the store.
async fn keep_session(config: tokio_postgres::Config, id: i32, announced: Arc<Notify>) {
    loop {
        tracing::warn!(replica = id, "job database session lost; reconnecting");
        tokio::time::sleep(Duration::from_secs(1)).await;
        let Ok((client, mut connection)) = config.connect(NoTls).await else {
            continue;
        };
        let drive = drive(&mut connection, &announced);
        tokio::pin!(drive);
        let taken = tokio::select! {
            t = take_session(&client, id) => t,
            _ = &mut drive => continue,
        };
        match taken {
            Ok(true) => {
                tracing::info!(replica = id, "job database session restored");
                // Look for work announced while away.
                announced.notify_waiters();
                drive.await;
            }
            Ok(false) => tracing::error!(
                replica = id,
                "another session holds this replica's lock; retrying"
            ),
            Err(e) => tracing::warn!(error = %e, "restoring the job database session"),
        }
    }
}

fn json_column<T: serde::de::DeserializeOwned>(text: Option<String>) -> Option<T> {
    text.and_then(|t| serde_json::from_str(&t).ok())
}

fn record(row: &Row) -> JobRecord {
    let status: String = row.get(3);
    let kind: String = row.get(2);
    JobRecord {
        id: row.get(1),
        // The CHECK constraints admit only known kinds and statuses.
        kind: JobKind::parse(&kind).unwrap_or(JobKind::Optimisation),
        status: JobStatus::parse(&status).unwrap_or(JobStatus::Failed),
        request: row.get(4),
        idempotency_key: row.get(5),
        created_at_ms: row.get(6),
        started_at_ms: row.get(7),
        finished_at_ms: row.get(8),
        attempts: row.get::<_, i32>(9).max(0) as u32,
        drained: row.get::<_, i32>(10).max(0) as u32,
        progress: json_column::<Progress>(row.get(11)),
        result: json_column(row.get(12)),
        error: json_column(row.get(13)),
    }
}

async fn get_by(
    c: &impl GenericClient,
    column: &str,
    value: &str,
) -> Result<Option<JobRecord>, StoreError> {
    let row = c
        .query_opt(
            &format!("SELECT {COLUMNS} FROM jobs WHERE {column} = $1"),
            &[&value],
        )
        .await
        .map_err(db)?;
    Ok(row.as_ref().map(record))
}

fn to_json<T: serde::Serialize>(v: &T) -> Result<String, StoreError> {
    serde_json::to_string(v).map_err(backend)
}

/// The error a job gets when dying replicas ended its tasks `max_attempts` times.
fn too_many_crashes(max_attempts: u32) -> JobError {
    JobError::message(format!(
        "the server died while this job ran, {max_attempts} times (a graceful shutdown \
         does not count); it is not retried again (serve --max-attempts {max_attempts})"
    ))
}

/// Fail job `id` (if not finished) and close its open tasks; true if it was failed here.
async fn fail_job(
    c: &impl GenericClient,
    id: &str,
    error: &JobError,
    now_ms: i64,
) -> Result<bool, StoreError> {
    let error = to_json(error)?;
    let n = c
        .execute(
            "UPDATE jobs SET status = 'failed', error = $2, finished_at_ms = $3 \
             WHERE id = $1 AND status IN ('queued', 'running')",
            &[&id, &error, &now_ms],
        )
        .await
        .map_err(db)?;
    close_tasks(c, id).await?;
    Ok(n == 1)
}

/// The open tasks of a job that is over are never taken again.
async fn close_tasks(c: &impl GenericClient, id: &str) -> Result<(), StoreError> {
    c.execute(
        "UPDATE tasks SET status = 'cancelled', lease_owner = NULL, lease_expires_ms = NULL \
         WHERE job_id = $1 AND status IN ('queued', 'running')",
        &[&id],
    )
    .await
    .map_err(db)?;
    Ok(())
}

/// What [`settle_orphan`] did with an orphaned task.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Settled {
    /// Back in the queue (its attempts kept, counted at the next start).
    Requeued,
    /// Dying replicas ended it `max_attempts` times: its job failed.
    Failed,
    /// Not orphaned any more (taken meanwhile), or its job is over.
    Gone,
}

/// Settle task `seq` of `job_id` if it is still orphaned (its owner's
/// session ended, or its lease expired): fail its job if dying replicas
/// ended it `max_attempts` times, else put it back in the queue (and the
/// job too when none of its tasks runs or is done). Locks the job row
/// before the task, as every writer does, so writers never deadlock.
async fn settle_orphan(
    pool: &Pool,
    job_id: &str,
    seq: i64,
    max_attempts: u32,
    now_ms: i64,
) -> Result<Settled, StoreError> {
    let mut conn = client(pool).await?;
    let tx = conn.transaction().await.map_err(db)?;
    let job = tx
        .query_opt(
            "SELECT 1 FROM jobs WHERE id = $1 AND status IN ('queued', 'running') FOR UPDATE",
            &[&job_id],
        )
        .await
        .map_err(db)?;
    if job.is_none() {
        return Ok(Settled::Gone);
    }
    let task = tx
        .query_opt(
            &format!(
                "SELECT t.attempts - t.drained FROM tasks t WHERE t.seq = $2 AND {ORPHANED} \
                 FOR UPDATE"
            ),
            &[&now_ms, &seq],
        )
        .await
        .map_err(db)?;
    let Some(task) = task else {
        return Ok(Settled::Gone);
    };
    let crashes: i32 = task.get(0);
    let settled = if crashes >= max_attempts as i32 {
        fail_job(&*tx, job_id, &too_many_crashes(max_attempts), now_ms).await?;
        Settled::Failed
    } else {
        tx.execute(
            "UPDATE tasks SET status = 'queued', lease_owner = NULL, lease_expires_ms = NULL \
             WHERE seq = $1",
            &[&seq],
        )
        .await
        .map_err(db)?;
        tx.execute(
            "UPDATE jobs SET status = 'queued', started_at_ms = NULL WHERE id = $1 \
             AND status = 'running' AND NOT EXISTS (SELECT 1 FROM tasks \
             WHERE tasks.job_id = jobs.id AND tasks.status IN ('running', 'done'))",
            &[&job_id],
        )
        .await
        .map_err(db)?;
        tx.execute("SELECT pg_notify($1, '')", &[&CHANNEL])
            .await
            .map_err(db)?;
        Settled::Requeued
    };
    tx.commit().await.map_err(db)?;
    Ok(settled)
}

impl JobStore for PgStore {
    fn insert(&self, job: NewJob) -> Result<Inserted, StoreError> {
        let planned = self.work.plan(job.kind, &job.request);
        let pool = self.pool();
        self.block(async move {
            let mut conn = client(&pool).await?;
            if let Some(key) = &job.idempotency_key {
                if let Some(existing) = get_by(&**conn, "idempotency_key", key).await? {
                    return Ok(Inserted::Existing(existing));
                }
            }
            let tx = conn.transaction().await.map_err(db)?;
            let (status, error, tasks) = match &planned {
                Ok(tasks) => ("queued", None, tasks.as_slice()),
                // Refused before a submission is stored: not expected, but
                // a job that cannot be planned fails, it is not lost.
                Err(e) => ("failed", Some(to_json(e)?), &[][..]),
            };
            let finished = error.as_ref().map(|_| job.created_at_ms);
            let inserted = tx
                .execute(
                    "INSERT INTO jobs (id, kind, status, request, idempotency_key, created_at_ms, \
                     finished_at_ms, error, tasks_total) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)",
                    &[
                        &job.id,
                        &job.kind.as_str(),
                        &status,
                        &job.request,
                        &job.idempotency_key,
                        &job.created_at_ms,
                        &finished,
                        &error,
                        &(tasks.len() as i32),
                    ],
                )
                .await;
            match inserted {
                Ok(_) => {}
                Err(e) if e.code() == Some(&SqlState::UNIQUE_VIOLATION) => {
                    // Another replica stored the same key meanwhile.
                    drop(tx);
                    if let Some(key) = &job.idempotency_key {
                        if let Some(existing) = get_by(&**conn, "idempotency_key", key).await? {
                            return Ok(Inserted::Existing(existing));
                        }
                    }
                    return Err(db(e));
                }
                Err(e) => return Err(db(e)),
            }
            let stmt = tx
                .prepare(
                    "INSERT INTO tasks (job_id, key, request, status) VALUES ($1, $2, $3, 'queued')",
                )
                .await
                .map_err(db)?;
            for (key, request) in tasks {
                tx.execute(&stmt, &[&job.id, key, request])
                    .await
                    .map_err(db)?;
            }
            // Delivered at commit: idle workers of every replica wake.
            tx.execute("SELECT pg_notify($1, '')", &[&CHANNEL])
                .await
                .map_err(db)?;
            let created = get_by(&*tx, "id", &job.id)
                .await?
                .ok_or_else(|| backend("the inserted job is not there"))?;
            tx.commit().await.map_err(db)?;
            Ok(Inserted::Created(created))
        })
    }

    fn get(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        let (pool, id) = (self.pool(), id.to_string());
        self.block(async move { get_by(&**client(&pool).await?, "id", &id).await })
    }

    fn find_by_idempotency_key(&self, key: &str) -> Result<Option<JobRecord>, StoreError> {
        let (pool, key) = (self.pool(), key.to_string());
        self.block(async move { get_by(&**client(&pool).await?, "idempotency_key", &key).await })
    }

    /// The whole job queued → running. The shared executor takes tasks
    /// ([`PgStore::claim_task`]) instead; this keeps the trait's contract.
    fn claim(&self, id: &str, now_ms: i64) -> Result<Option<JobRecord>, StoreError> {
        let (pool, id) = (self.pool(), id.to_string());
        self.block(async move {
            let row = client(&pool)
                .await?
                .query_opt(
                    &format!(
                        "UPDATE jobs SET status = 'running', started_at_ms = $2, \
                         attempts = attempts + 1 WHERE id = $1 AND status = 'queued' \
                         RETURNING {COLUMNS}"
                    ),
                    &[&id, &now_ms],
                )
                .await
                .map_err(db)?;
            Ok(row.as_ref().map(record))
        })
    }

    fn record_progress(&self, id: &str, progress: &Progress) -> Result<(), StoreError> {
        let (pool, id, text) = (self.pool(), id.to_string(), to_json(progress)?);
        self.block(async move {
            client(&pool)
                .await?
                .execute(
                    "UPDATE jobs SET progress = $2 WHERE id = $1 \
                     AND status IN ('running', 'cancelled')",
                    &[&id, &text],
                )
                .await
                .map_err(db)?;
            Ok(())
        })
    }

    fn finish(
        &self,
        id: &str,
        outcome: &Outcome,
        progress: Option<&Progress>,
        now_ms: i64,
    ) -> Result<bool, StoreError> {
        let (status, result, error) = match outcome {
            Outcome::Succeeded(v) => ("succeeded", Some(v.to_string()), None),
            Outcome::Failed(e) => ("failed", None, Some(to_json(e)?)),
        };
        let progress = progress.map(to_json).transpose()?;
        let (pool, id) = (self.pool(), id.to_string());
        self.block(async move {
            let mut conn = client(&pool).await?;
            let tx = conn.transaction().await.map_err(db)?;
            let n = tx
                .execute(
                    "UPDATE jobs SET status = $2, result = $3, error = $4, finished_at_ms = $5, \
                     progress = COALESCE($6, progress) WHERE id = $1 AND status = 'running'",
                    &[&id, &status, &result, &error, &now_ms, &progress],
                )
                .await
                .map_err(db)?;
            if n == 1 {
                close_tasks(&*tx, &id).await?;
            }
            tx.commit().await.map_err(db)?;
            Ok(n == 1)
        })
    }

    fn cancel(&self, id: &str, now_ms: i64) -> Result<Cancelled, StoreError> {
        let (pool, id) = (self.pool(), id.to_string());
        self.block(async move {
            let mut conn = client(&pool).await?;
            let tx = conn.transaction().await.map_err(db)?;
            let row = tx
                .query_opt(
                    &format!("SELECT {COLUMNS} FROM jobs WHERE id = $1 FOR UPDATE"),
                    &[&id],
                )
                .await
                .map_err(db)?;
            let Some(job) = row.as_ref().map(record) else {
                return Ok(Cancelled::NotFound);
            };
            if job.status.is_finished() {
                return Ok(Cancelled::AlreadyFinished(job.status));
            }
            tx.execute(
                "UPDATE jobs SET status = 'cancelled', finished_at_ms = $2 WHERE id = $1",
                &[&id, &now_ms],
            )
            .await
            .map_err(db)?;
            close_tasks(&*tx, &id).await?;
            let now = get_by(&*tx, "id", &id)
                .await?
                .ok_or_else(|| backend("the cancelled job is not there"))?;
            tx.commit().await.map_err(db)?;
            Ok(Cancelled::Now {
                was: job.status,
                job: Box::new(now),
            })
        })
    }

    fn list(&self, query: &ListQuery) -> Result<Page, StoreError> {
        let before = query.before_seq()?;
        let status = query.status.map(|s| s.as_str().to_string());
        let kind = query.kind.map(|k| k.as_str().to_string());
        let limit = query.limit.max(1);
        let pool = self.pool();
        self.block(async move {
            let rows = client(&pool)
                .await?
                .query(
                    &format!(
                        "SELECT {COLUMNS} FROM jobs \
                         WHERE ($1::TEXT IS NULL OR status = $1) AND ($2::BIGINT IS NULL OR seq < $2) \
                         AND ($4::TEXT IS NULL OR kind = $4) \
                         ORDER BY seq DESC LIMIT $3"
                    ),
                    &[&status, &before, &(limit as i64 + 1), &kind],
                )
                .await
                .map_err(db)?;
            let more = rows.len() > limit;
            let rows = &rows[..rows.len().min(limit)];
            Ok(Page {
                jobs: rows.iter().map(record).collect(),
                next_cursor: if more {
                    rows.last().map(|r| r.get::<_, i64>(0).to_string())
                } else {
                    None
                },
            })
        })
    }

    /// The tasks whose replica died (its session ended) or whose lease
    /// expired go back to the queue, their jobs too when nothing else of
    /// them runs, unless dying replicas have ended them `max_attempts`
    /// times already (then their jobs fail). A task whose replica lives is
    /// never touched. Returns (tasks re-queued, jobs failed).
    fn recover(&self, max_attempts: u32, now_ms: i64) -> Result<(usize, usize), StoreError> {
        let pool = self.pool();
        self.block(async move {
            let rows = client(&pool)
                .await?
                .query(
                    &format!("SELECT t.job_id, t.seq FROM tasks t WHERE {ORPHANED} ORDER BY t.seq"),
                    &[&now_ms],
                )
                .await
                .map_err(db)?;
            let (mut requeued, mut failed) = (0, 0);
            for row in &rows {
                let job: String = row.get(0);
                match settle_orphan(&pool, &job, row.get(1), max_attempts, now_ms).await? {
                    Settled::Requeued => requeued += 1,
                    Settled::Failed => failed += 1,
                    Settled::Gone => {}
                }
            }
            Ok((requeued, failed))
        })
    }

    /// Puts this replica's running tasks of these jobs back, counted as
    /// drained; a job none of whose tasks runs or is done goes back to queued.
    fn requeue_drained(&self, ids: &[String]) -> Result<usize, StoreError> {
        let (pool, ids, me) = (self.pool(), ids.to_vec(), self.replica);
        self.block(async move {
            let mut conn = client(&pool).await?;
            let tx = conn.transaction().await.map_err(db)?;
            // Job rows first, in one order, as every writer locks them.
            tx.execute(
                "SELECT 1 FROM jobs WHERE id = ANY($1) ORDER BY id FOR UPDATE",
                &[&ids],
            )
            .await
            .map_err(db)?;
            tx.execute(
                "UPDATE tasks SET status = 'queued', lease_owner = NULL, lease_expires_ms = NULL, \
                 drained = drained + 1 WHERE job_id = ANY($1) AND status = 'running' \
                 AND lease_owner = $2",
                &[&ids, &me],
            )
            .await
            .map_err(db)?;
            let n = tx
                .execute(
                    "UPDATE jobs SET status = 'queued', started_at_ms = NULL, drained = drained + 1 \
                     WHERE id = ANY($1) AND status = 'running' AND NOT EXISTS (SELECT 1 FROM tasks \
                     WHERE tasks.job_id = jobs.id AND tasks.status IN ('running', 'done'))",
                    &[&ids],
                )
                .await
                .map_err(db)?;
            tx.execute("SELECT pg_notify($1, '')", &[&CHANNEL])
                .await
                .map_err(db)?;
            tx.commit().await.map_err(db)?;
            Ok(n as usize)
        })
    }

    fn purge_finished(&self, finished_before_ms: i64) -> Result<usize, StoreError> {
        let pool = self.pool();
        self.block(async move {
            let conn = client(&pool).await?;
            let mut purged = 0;
            loop {
                let n = conn
                    .execute(
                        "DELETE FROM jobs WHERE seq IN (SELECT seq FROM jobs \
                         WHERE finished_at_ms < $1 \
                         AND status IN ('succeeded', 'failed', 'cancelled') LIMIT $2)",
                        &[&finished_before_ms, &PURGE_BATCH],
                    )
                    .await
                    .map_err(db)?;
                purged += n as usize;
                if (n as i64) < PURGE_BATCH {
                    return Ok(purged);
                }
            }
        })
    }

    fn queued_ids(&self) -> Result<Vec<String>, StoreError> {
        let pool = self.pool();
        self.block(async move {
            let rows = client(&pool)
                .await?
                .query(
                    "SELECT id FROM jobs WHERE status = 'queued' ORDER BY created_at_ms, seq",
                    &[],
                )
                .await
                .map_err(db)?;
            Ok(rows.iter().map(|r| r.get(0)).collect())
        })
    }

    fn count_by_status(&self) -> Result<Vec<(JobStatus, u64)>, StoreError> {
        let pool = self.pool();
        self.block(async move {
            let rows = client(&pool)
                .await?
                .query("SELECT status, COUNT(*) FROM jobs GROUP BY status", &[])
                .await
                .map_err(db)?;
            let mut counts: Vec<(JobStatus, u64)> =
                JobStatus::ALL.iter().map(|s| (*s, 0)).collect();
            for row in &rows {
                let status: String = row.get(0);
                let n: i64 = row.get(1);
                if let Some(slot) = counts.iter_mut().find(|(s, _)| s.as_str() == status) {
                    slot.1 = n as u64;
                }
            }
            Ok(counts)
        })
    }

    fn ping(&self) -> Result<(), StoreError> {
        let pool = self.pool();
        self.block(async move {
            let conn = client(&pool).await?;
            tokio::time::timeout(
                Duration::from_secs(2),
                conn.query_opt("SELECT seq FROM jobs ORDER BY seq DESC LIMIT 1", &[]),
            )
            .await
            .map_err(|_| backend("the job database did not answer within 2 s"))?
            .map_err(db)?;
            Ok(())
        })
    }
}

/// The task methods of the shared executor; each is one transaction.
impl PgStore {
    /// Take the oldest job's next claimable task: queued, or orphaned (its
    /// owner's session ended or its lease expired). An orphaned task that
    /// dying replicas already ended `max_attempts` times fails its job
    /// instead. `None` if there is none.
    pub(crate) fn claim_task(
        &self,
        now_ms: i64,
        lease: Duration,
        max_attempts: u32,
    ) -> impl Future<Output = Result<Option<ClaimedTask>, StoreError>> + Send + 'static {
        let (pool, me) = (self.pool(), self.replica);
        let expires = now_ms + lease.as_millis() as i64;
        async move {
            let mut conn = client(&pool).await?;
            loop {
                let tx = conn.transaction().await.map_err(db)?;
                let row = tx
                    .query_opt(
                        &format!(
                            "SELECT t.seq, t.job_id, j.kind, t.key, t.request, t.status, \
                             t.attempts - t.drained, j.tasks_total \
                             FROM tasks t JOIN jobs j ON j.id = t.job_id \
                             WHERE (t.status = 'queued' OR ({ORPHANED})) \
                             AND j.status IN ('queued', 'running') \
                             ORDER BY j.created_at_ms, j.seq, t.seq LIMIT 1 \
                             FOR UPDATE OF t SKIP LOCKED"
                        ),
                        &[&now_ms],
                    )
                    .await
                    .map_err(db)?;
                let Some(row) = row else {
                    return Ok(None);
                };
                let seq: i64 = row.get(0);
                let job_id: String = row.get(1);
                let status: String = row.get(5);
                let crashes: i32 = row.get(6);
                if status == "running" && crashes >= max_attempts as i32 {
                    // Job row before task row, in a transaction of its own.
                    tx.rollback().await.map_err(db)?;
                    if settle_orphan(&pool, &job_id, seq, max_attempts, now_ms).await?
                        == Settled::Failed
                    {
                        tracing::warn!(job = %job_id, crashes, "a task ended by dying replicas too often fails its job");
                    }
                    continue;
                }
                let attempts: i32 = tx
                    .query_one(
                        "UPDATE tasks SET status = 'running', lease_owner = $2, \
                         lease_expires_ms = $3, attempts = attempts + 1 WHERE seq = $1 \
                         RETURNING attempts",
                        &[&seq, &me, &expires],
                    )
                    .await
                    .map_err(db)?
                    .get(0);
                tx.commit().await.map_err(db)?;
                // After the task's commit: no transaction holds a task row
                // while it waits for a job row (writers lock the job first).
                // A cancel in between leaves the job as it is (conditional)
                // and the heartbeat stops the task.
                conn.execute(
                    "UPDATE jobs SET status = 'running', \
                     started_at_ms = COALESCE(started_at_ms, $2), \
                     attempts = GREATEST(attempts, $3), \
                     drained = GREATEST(drained, (SELECT drained FROM tasks WHERE seq = $4)) \
                     WHERE id = $1 AND status IN ('queued', 'running')",
                    &[&job_id, &now_ms, &attempts, &seq],
                )
                .await
                .map_err(db)?;
                let kind: String = row.get(2);
                return Ok(Some(ClaimedTask {
                    seq,
                    job_id,
                    kind: JobKind::parse(&kind).unwrap_or(JobKind::Optimisation),
                    key: row.get(3),
                    request: row.get(4),
                    attempts: attempts.max(0) as u32,
                    tasks_total: row.get::<_, i32>(7).max(0) as u32,
                }));
            }
        }
    }

    /// Renew this replica's leases on `seqs`; gives the tasks it still holds
    /// (a task missing was cancelled with its job, or taken over).
    pub(crate) fn renew(
        &self,
        seqs: Vec<i64>,
        now_ms: i64,
        lease: Duration,
    ) -> impl Future<Output = Result<Vec<i64>, StoreError>> + Send + 'static {
        let (pool, me) = (self.pool(), self.replica);
        let expires = now_ms + lease.as_millis() as i64;
        async move {
            let mut conn = client(&pool).await?;
            let tx = conn.transaction().await.map_err(db)?;
            // Rows another transaction holds (a cancel) are not waited
            // for: they count as held until the next beat looks again.
            let rows = tx
                .query(
                    "SELECT seq, lease_owner = $2 AND status = 'running' FROM tasks \
                     WHERE seq = ANY($1) FOR UPDATE SKIP LOCKED",
                    &[&seqs, &me],
                )
                .await
                .map_err(db)?;
            let seen: Vec<i64> = rows.iter().map(|r| r.get(0)).collect();
            let mine: Vec<i64> = rows
                .iter()
                .filter(|r| r.get::<_, Option<bool>>(1) == Some(true))
                .map(|r| r.get(0))
                .collect();
            tx.execute(
                "UPDATE tasks SET lease_expires_ms = $2 WHERE seq = ANY($1)",
                &[&mine, &expires],
            )
            .await
            .map_err(db)?;
            tx.commit().await.map_err(db)?;
            let lost: Vec<i64> = seen.iter().filter(|s| !mine.contains(s)).copied().collect();
            Ok(seqs.into_iter().filter(|s| !lost.contains(s)).collect())
        }
    }

    /// Store the result of task `seq` of `job_id`, once: ignored if the task
    /// is done already or its job is over. Completions of one job are
    /// serialised on its row, so exactly one sees `remaining: 0`.
    pub(crate) fn store_result(
        &self,
        job_id: String,
        seq: i64,
        result: serde_json::Value,
    ) -> impl Future<Output = Result<TaskStored, StoreError>> + Send + 'static {
        let pool = self.pool();
        let text = result.to_string();
        async move {
            let mut conn = client(&pool).await?;
            let tx = conn.transaction().await.map_err(db)?;
            let job = tx
                .query_opt(
                    "SELECT tasks_total FROM jobs WHERE id = $1 AND status = 'running' FOR UPDATE",
                    &[&job_id],
                )
                .await
                .map_err(db)?;
            let Some(job) = job else {
                return Ok(TaskStored::Duplicate);
            };
            let total: i32 = job.get(0);
            let n = tx
                .execute(
                    "UPDATE tasks SET status = 'done', result = $2, lease_owner = NULL, \
                     lease_expires_ms = NULL WHERE seq = $1 AND status IN ('queued', 'running')",
                    &[&seq, &text],
                )
                .await
                .map_err(db)?;
            if n == 0 {
                return Ok(TaskStored::Duplicate);
            }
            let done: i32 = tx
                .query_one(
                    "UPDATE jobs SET tasks_done = tasks_done + 1 WHERE id = $1 RETURNING tasks_done",
                    &[&job_id],
                )
                .await
                .map_err(db)?
                .get(0);
            if total > 1 {
                let job = tx
                    .query_one("SELECT kind, request FROM jobs WHERE id = $1", &[&job_id])
                    .await
                    .map_err(db)?;
                let kind = JobKind::parse(job.get::<_, &str>(0)).unwrap_or(JobKind::Line);
                let done_keys: HashSet<String> = tx
                    .query(
                        "SELECT key FROM tasks WHERE job_id = $1 AND status = 'done'",
                        &[&job_id],
                    )
                    .await
                    .map_err(db)?
                    .iter()
                    .map(|r| r.get::<_, String>(0))
                    .collect();
                let progress = to_json(&shared_progress(
                    kind,
                    job.get::<_, &str>(1),
                    &done_keys,
                    total as usize,
                ))?;
                tx.execute(
                    "UPDATE jobs SET progress = $2 WHERE id = $1",
                    &[&job_id, &progress],
                )
                .await
                .map_err(db)?;
            }
            tx.commit().await.map_err(db)?;
            Ok(TaskStored::Stored {
                remaining: (total - done).max(0) as u32,
            })
        }
    }

    /// Store a one-task job's progress while this replica holds its task.
    pub(crate) fn task_progress(
        &self,
        job_id: String,
        seq: i64,
        progress: Progress,
    ) -> impl Future<Output = Result<(), StoreError>> + Send + 'static {
        let (pool, me) = (self.pool(), self.replica);
        async move {
            let text = to_json(&progress)?;
            client(&pool)
                .await?
                .execute(
                    "UPDATE jobs SET progress = $2 WHERE id = $1 AND status IN ('running', 'cancelled') \
                     AND tasks_total = 1 AND EXISTS (SELECT 1 FROM tasks WHERE seq = $3 \
                     AND lease_owner = $4)",
                    &[&job_id, &text, &seq, &me],
                )
                .await
                .map_err(db)?;
            Ok(())
        }
    }

    /// Every task result of a job, by key.
    pub(crate) fn task_results(
        &self,
        job_id: String,
    ) -> impl Future<Output = Result<HashMap<String, serde_json::Value>, StoreError>> + Send + 'static
    {
        let pool = self.pool();
        async move {
            let rows = client(&pool)
                .await?
                .query(
                    "SELECT key, result FROM tasks WHERE job_id = $1 AND status = 'done'",
                    &[&job_id],
                )
                .await
                .map_err(db)?;
            let mut results = HashMap::with_capacity(rows.len());
            for row in &rows {
                let text: Option<String> = row.get(1);
                let value = text
                    .as_deref()
                    .map(serde_json::from_str)
                    .transpose()
                    .map_err(backend)?
                    .unwrap_or(serde_json::Value::Null);
                results.insert(row.get(0), value);
            }
            Ok(results)
        }
    }

    /// Running jobs whose every task is done: a replica died between the
    /// last result and the answer. Any replica may assemble them.
    pub(crate) fn completable(
        &self,
    ) -> impl Future<Output = Result<Vec<Completable>, StoreError>> + Send + 'static {
        let pool = self.pool();
        async move {
            let rows = client(&pool)
                .await?
                .query(
                    "SELECT id, kind, request FROM jobs WHERE status = 'running' \
                     AND tasks_total > 0 AND tasks_done >= tasks_total ORDER BY seq LIMIT 16",
                    &[],
                )
                .await
                .map_err(db)?;
            Ok(rows
                .iter()
                .map(|r| Completable {
                    id: r.get(0),
                    kind: JobKind::parse(r.get::<_, &str>(1)).unwrap_or(JobKind::Optimisation),
                    request: r.get(2),
                })
                .collect())
        }
    }

    /// Queued jobs in the database (the queue bound counts them).
    pub(crate) fn queued_count(&self) -> Result<usize, StoreError> {
        let pool = self.pool();
        self.block(async move {
            let n: i64 = client(&pool)
                .await?
                .query_one("SELECT COUNT(*) FROM jobs WHERE status = 'queued'", &[])
                .await
                .map_err(db)?
                .get(0);
            Ok(n.max(0) as usize)
        })
    }

    /// Put every task this replica runs back in the queue, counted as
    /// drained (graceful shutdown); gives the jobs they belong to.
    pub(crate) fn release_mine(
        &self,
    ) -> impl Future<Output = Result<Vec<String>, StoreError>> + Send + 'static {
        let (pool, me) = (self.pool(), self.replica);
        async move {
            let rows = client(&pool)
                .await?
                .query(
                    "SELECT DISTINCT job_id FROM tasks WHERE lease_owner = $1 AND status = 'running'",
                    &[&me],
                )
                .await
                .map_err(db)?;
            Ok(rows.iter().map(|r| r.get(0)).collect())
        }
    }

    /// Run a raw statement (tests).
    #[cfg(test)]
    pub(crate) fn execute(
        &self,
        sql: &str,
        params: Vec<Box<dyn tokio_postgres::types::ToSql + Send + Sync>>,
    ) -> Result<u64, StoreError> {
        let (pool, sql) = (self.pool(), sql.to_string());
        self.block(async move {
            let refs: Vec<&(dyn tokio_postgres::types::ToSql + Sync)> = params
                .iter()
                .map(|p| p.as_ref() as &(dyn tokio_postgres::types::ToSql + Sync))
                .collect();
            client(&pool).await?.execute(&sql, &refs).await.map_err(db)
        })
    }
}

#[cfg(test)]
pub(crate) mod tests;
