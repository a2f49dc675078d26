//! The embedded job store: one SQLite file in WAL mode, one server.
//!
//! WAL with `synchronous=NORMAL` makes every commit survive a killed
//! process (only a power cut can lose the last commits), and readers never
//! block the writer. One connection behind a mutex is plenty: each call is
//! a short transaction, far cheaper than the computations it bookkeeps.
//! `busy_timeout` covers a second process (an operator's `sqlite3` shell)
//! holding the lock for a moment; longer, the worker retries its writes.
//!
//! One server per file: two would each re-queue the other's live jobs as
//! left over by a dead process. The store holds an exclusive lock on
//! `<db>.lock` for its life (an OS file lock, released by the kernel when
//! the process dies, so a crash leaves no stale lock), and a second server
//! refuses to start. The lock file itself stays; it is empty.
//!
//! At open, `PRAGMA quick_check` refuses a corrupt file (a server that
//! started on one would fail jobs one by one); it reads the whole file, a
//! second or so for hundreds of MB. Readiness reads the jobs table through a
//! fresh connection, which has no page cache to hide a damaged file.
//!
//! Space: requests are stored as canonical JSON and finished jobs are purged
//! after `--retention-days`; a new file uses `auto_vacuum=INCREMENTAL` and
//! each purge gives the freed pages back to the file system. A file made by
//! an older release keeps its mode (switching needs a full `VACUUM`): its
//! freed pages are reused by new jobs, so it stops growing, but does not shrink.
//!
//! The schema carries `user_version`; version 2 added `drained` (starts a
//! graceful shutdown put back) and the index on `finished_at_ms`; version 3
//! added `kind` (optimisation or line; older jobs are optimisations).

use super::store::{
    Cancelled, Inserted, JobError, JobKind, JobRecord, JobStatus, JobStore, ListQuery, NewJob,
    Outcome, Page, StoreError,
};
use crate::optimise::control::Progress;
use rusqlite::{params, Connection, ErrorCode, OpenFlags, OptionalExtension, Row};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

const SCHEMA_VERSION: i64 = 3;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs (
    seq             INTEGER PRIMARY KEY AUTOINCREMENT,
    id              TEXT NOT NULL UNIQUE,
    status          TEXT NOT NULL
                    CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    request         TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,
    created_at_ms   INTEGER NOT NULL,
    started_at_ms   INTEGER,
    finished_at_ms  INTEGER,
    attempts        INTEGER NOT NULL DEFAULT 0,
    progress        TEXT,
    result          TEXT,
    error           TEXT,
    drained         INTEGER NOT NULL DEFAULT 0,
    kind            TEXT NOT NULL DEFAULT 'optimisation'
                    CHECK (kind IN ('optimisation', 'line'))
);
CREATE INDEX IF NOT EXISTS jobs_status_created ON jobs (status, created_at_ms);
CREATE INDEX IF NOT EXISTS jobs_finished ON jobs (finished_at_ms) WHERE finished_at_ms IS NOT NULL;
";

/// From schema version 1 (before the `CREATE`s of [`SCHEMA`], which add the index).
const MIGRATE_FROM_1: &str = "ALTER TABLE jobs ADD COLUMN drained INTEGER NOT NULL DEFAULT 0;";
/// From schema version 2: every job stored before lines existed is an optimisation.
const MIGRATE_FROM_2: &str =
    "ALTER TABLE jobs ADD COLUMN kind TEXT NOT NULL DEFAULT 'optimisation' \
                              CHECK (kind IN ('optimisation', 'line'));";

const COLUMNS: &str = "seq, id, status, request, idempotency_key, created_at_ms, started_at_ms, \
                       finished_at_ms, attempts, progress, result, error, drained, kind";

/// Where a store waits for another process's lock before a call fails.
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);
/// Rows deleted per transaction by a purge, so other calls get the lock between.
const PURGE_BATCH: usize = 500;

pub(crate) struct SqliteStore {
    conn: Mutex<Connection>,
    /// The file, for readiness's own connection; `None` in memory.
    path: Option<PathBuf>,
    /// The server's exclusive lock on `<db>.lock`, held while the store lives.
    _lock: Option<File>,
}

fn backend(e: impl std::fmt::Display) -> StoreError {
    StoreError::Backend(e.to_string())
}

/// The lock file next to the database: `<db>.lock`.
pub(crate) fn lock_path(db: &Path) -> PathBuf {
    let mut name = db.as_os_str().to_owned();
    name.push(".lock");
    PathBuf::from(name)
}

/// Take the one-server lock of `db`, or say who holds it.
fn lock_database(db: &Path) -> Result<File, StoreError> {
    let path = lock_path(db);
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| {
            StoreError::Unusable(format!(
                "cannot create the lock file {} of the job database {}: {e}",
                path.display(),
                db.display()
            ))
        })?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(StoreError::Unusable(format!(
            "the job database {} is in use by another stockbridge server (it holds {}); \
             the SQLite job store serves one server: stop the other one or give this one \
             its own --db (a store shared by several servers, such as PostgreSQL, is not \
             implemented yet)",
            db.display(),
            path.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) => Err(StoreError::Unusable(format!(
            "cannot lock {} for the job database {}: {e}",
            path.display(),
            db.display()
        ))),
    }
}

/// An SQLite error that means the file is damaged or not a database.
fn is_corruption(e: &rusqlite::Error) -> bool {
    matches!(
        e.sqlite_error_code(),
        Some(ErrorCode::DatabaseCorrupt | ErrorCode::NotADatabase)
    )
}

fn corrupt(db: &str, detail: impl std::fmt::Display) -> StoreError {
    StoreError::Unusable(format!(
        "the job database {db} is corrupt ({detail}); move it aside (or restore a backup) \
         and start again: the server then creates an empty one"
    ))
}

impl SqliteStore {
    /// Open (creating if needed) the database at `path`, as the only server on it.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        Self::open_with(path, BUSY_TIMEOUT)
    }

    /// [`Self::open`] with another busy timeout (tests hold locks briefly).
    pub(crate) fn open_with(path: &Path, busy_timeout: Duration) -> Result<Self, StoreError> {
        let lock = lock_database(path)?;
        let name = path.display().to_string();
        let conn = Connection::open(path).map_err(|e| backend(format!("{name}: {e}")))?;
        let mut store = Self::init(conn, busy_timeout, &name)?;
        store.path = Some(path.to_path_buf());
        store._lock = Some(lock);
        Ok(store)
    }

    /// A private in-memory database (tests).
    #[cfg(test)]
    pub(crate) fn in_memory() -> Result<Self, StoreError> {
        Self::init(
            Connection::open_in_memory().map_err(backend)?,
            BUSY_TIMEOUT,
            ":memory:",
        )
    }

    fn init(conn: Connection, busy_timeout: Duration, name: &str) -> Result<Self, StoreError> {
        let fail = |e: rusqlite::Error| {
            if is_corruption(&e) {
                corrupt(name, e)
            } else {
                backend(format!("opening the job database {name}: {e}"))
            }
        };
        conn.busy_timeout(busy_timeout).map_err(fail)?;
        // Takes effect only on a new file (before its first table).
        conn.execute_batch("PRAGMA auto_vacuum = INCREMENTAL;")
            .map_err(fail)?;
        check_integrity(&conn, name)?;
        // `journal_mode` answers with the mode in force (memory databases stay "memory").
        let _mode: String = conn
            .query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))
            .map_err(fail)?;
        conn.execute_batch("PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;")
            .map_err(fail)?;
        let version: i64 = conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(fail)?;
        if version > SCHEMA_VERSION {
            return Err(StoreError::Unusable(format!(
                "the job database {name} has schema version {version}, this build knows \
                 {SCHEMA_VERSION}: use a newer stockbridge"
            )));
        }
        if version < SCHEMA_VERSION {
            // A new file (version 0) gets the whole schema from the `CREATE`s.
            let migrate = match version {
                1 => format!("{MIGRATE_FROM_1} {MIGRATE_FROM_2}"),
                2 => MIGRATE_FROM_2.to_string(),
                _ => String::new(),
            };
            conn.execute_batch(&format!(
                "BEGIN IMMEDIATE; {migrate} {SCHEMA} PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;"
            ))
            .map_err(fail)?;
        }
        Ok(SqliteStore {
            conn: Mutex::new(conn),
            path: None,
            _lock: None,
        })
    }

    fn with<T>(
        &self,
        f: impl FnOnce(&mut Connection) -> rusqlite::Result<T>,
    ) -> Result<T, StoreError> {
        // A panic while holding the lock cannot leave a half transaction
        // (rusqlite rolls back on drop), so a poisoned lock is still usable.
        let mut conn = self.conn.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut conn).map_err(backend)
    }
}

/// `PRAGMA quick_check`: every page and index is well formed, or the file is refused.
fn check_integrity(conn: &Connection, name: &str) -> Result<(), StoreError> {
    let found = conn.prepare("PRAGMA quick_check(5)").and_then(|mut stmt| {
        stmt.query_map([], |r| r.get::<_, String>(0))?
            .collect::<rusqlite::Result<Vec<String>>>()
    });
    match found {
        Ok(lines) if lines == ["ok"] => Ok(()),
        Ok(lines) => Err(corrupt(name, lines.join("; "))),
        Err(e) if is_corruption(&e) => Err(corrupt(name, e)),
        Err(e) => Err(backend(format!("checking the job database {name}: {e}"))),
    }
}

/// The latest row of the jobs table, read as a new process would.
fn read_jobs_table(conn: &Connection) -> rusqlite::Result<()> {
    conn.query_row("SELECT seq FROM jobs ORDER BY seq DESC LIMIT 1", [], |_| {
        Ok(())
    })
    .optional()
    .map(|_| ())
}

fn json_column<T: serde::de::DeserializeOwned>(text: Option<String>) -> Option<T> {
    text.and_then(|t| serde_json::from_str(&t).ok())
}

fn record(row: &Row<'_>) -> rusqlite::Result<JobRecord> {
    let status: String = row.get(2)?;
    let kind: String = row.get(13)?;
    Ok(JobRecord {
        id: row.get(1)?,
        // The CHECK constraint admits only known kinds.
        kind: JobKind::parse(&kind).unwrap_or(JobKind::Optimisation),
        // The CHECK constraint admits only known statuses.
        status: JobStatus::parse(&status).unwrap_or(JobStatus::Failed),
        request: row.get(3)?,
        idempotency_key: row.get(4)?,
        created_at_ms: row.get(5)?,
        started_at_ms: row.get(6)?,
        finished_at_ms: row.get(7)?,
        attempts: row.get(8)?,
        progress: json_column::<Progress>(row.get(9)?),
        result: json_column(row.get(10)?),
        error: json_column(row.get(11)?),
        drained: row.get(12)?,
    })
}

fn get_by(conn: &Connection, column: &str, value: &str) -> rusqlite::Result<Option<JobRecord>> {
    conn.query_row(
        &format!("SELECT {COLUMNS} FROM jobs WHERE {column} = ?1"),
        [value],
        record,
    )
    .optional()
}

impl JobStore for SqliteStore {
    fn insert(&self, job: NewJob) -> Result<Inserted, StoreError> {
        self.with(|conn| {
            let tx = conn.transaction()?;
            if let Some(key) = &job.idempotency_key {
                if let Some(existing) = get_by(&tx, "idempotency_key", key)? {
                    return Ok(Inserted::Existing(existing));
                }
            }
            tx.execute(
                "INSERT INTO jobs (id, kind, status, request, idempotency_key, created_at_ms) \
                 VALUES (?1, ?2, 'queued', ?3, ?4, ?5)",
                params![
                    job.id,
                    job.kind.as_str(),
                    job.request,
                    job.idempotency_key,
                    job.created_at_ms
                ],
            )?;
            let created =
                get_by(&tx, "id", &job.id)?.ok_or(rusqlite::Error::QueryReturnedNoRows)?;
            tx.commit()?;
            Ok(Inserted::Created(created))
        })
    }

    fn get(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        self.with(|conn| get_by(conn, "id", id))
    }

    fn find_by_idempotency_key(&self, key: &str) -> Result<Option<JobRecord>, StoreError> {
        self.with(|conn| get_by(conn, "idempotency_key", key))
    }

    fn claim(&self, id: &str, now_ms: i64) -> Result<Option<JobRecord>, StoreError> {
        self.with(|conn| {
            let tx = conn.transaction()?;
            let changed = tx.execute(
                "UPDATE jobs SET status = 'running', started_at_ms = ?2, attempts = attempts + 1 \
                 WHERE id = ?1 AND status = 'queued'",
                params![id, now_ms],
            )?;
            let job = if changed == 1 {
                get_by(&tx, "id", id)?
            } else {
                None
            };
            tx.commit()?;
            Ok(job)
        })
    }

    fn record_progress(&self, id: &str, progress: &Progress) -> Result<(), StoreError> {
        let text = serde_json::to_string(progress).map_err(backend)?;
        self.with(|conn| {
            conn.execute(
                // A cancelled job keeps its last progress: the best verified design so far.
                "UPDATE jobs SET progress = ?2 WHERE id = ?1 AND status IN ('running', 'cancelled')",
                params![id, text],
            )
            .map(|_| ())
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
            Outcome::Failed(e) => (
                "failed",
                None,
                Some(serde_json::to_string(e).map_err(backend)?),
            ),
        };
        let progress = progress
            .map(serde_json::to_string)
            .transpose()
            .map_err(backend)?;
        self.with(|conn| {
            conn.execute(
                "UPDATE jobs SET status = ?2, result = ?3, error = ?4, finished_at_ms = ?5, \
                 progress = COALESCE(?6, progress) WHERE id = ?1 AND status = 'running'",
                params![id, status, result, error, now_ms, progress],
            )
            .map(|n| n == 1)
        })
    }

    fn cancel(&self, id: &str, now_ms: i64) -> Result<Cancelled, StoreError> {
        self.with(|conn| {
            let tx = conn.transaction()?;
            let Some(job) = get_by(&tx, "id", id)? else {
                return Ok(Cancelled::NotFound);
            };
            if job.status.is_finished() {
                return Ok(Cancelled::AlreadyFinished(job.status));
            }
            tx.execute(
                "UPDATE jobs SET status = 'cancelled', finished_at_ms = ?2 WHERE id = ?1",
                params![id, now_ms],
            )?;
            let now = get_by(&tx, "id", id)?.ok_or(rusqlite::Error::QueryReturnedNoRows)?;
            tx.commit()?;
            Ok(Cancelled::Now {
                was: job.status,
                job: Box::new(now),
            })
        })
    }

    fn list(&self, query: &ListQuery) -> Result<Page, StoreError> {
        let before = query.before_seq()?;
        let status = query.status.map(JobStatus::as_str);
        let kind = query.kind.map(JobKind::as_str);
        let limit = query.limit.max(1);
        self.with(|conn| {
            let mut stmt = conn.prepare_cached(&format!(
                "SELECT {COLUMNS} FROM jobs \
                 WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR seq < ?2) \
                 AND (?4 IS NULL OR kind = ?4) \
                 ORDER BY seq DESC LIMIT ?3"
            ))?;
            let mut rows = stmt.query(params![status, before, (limit + 1) as i64, kind])?;
            let mut jobs = Vec::new();
            let mut last_seq = None;
            let mut more = false;
            while let Some(row) = rows.next()? {
                if jobs.len() == limit {
                    more = true;
                    break;
                }
                last_seq = Some(row.get::<_, i64>(0)?);
                jobs.push(record(row)?);
            }
            Ok(Page {
                jobs,
                next_cursor: if more {
                    last_seq.map(|s| s.to_string())
                } else {
                    None
                },
            })
        })
    }

    fn recover(&self, max_attempts: u32, now_ms: i64) -> Result<(usize, usize), StoreError> {
        let error = serde_json::to_string(&JobError::message(format!(
            "the server died while this job ran, {max_attempts} times (a graceful shutdown \
             does not count); it is not retried again (serve --max-attempts {max_attempts})"
        )))
        .map_err(backend)?;
        self.with(|conn| {
            let tx = conn.transaction()?;
            let failed = tx.execute(
                "UPDATE jobs SET status = 'failed', error = ?2, finished_at_ms = ?3 \
                 WHERE status = 'running' AND attempts - drained >= ?1",
                params![max_attempts, error, now_ms],
            )?;
            let requeued = tx.execute(
                "UPDATE jobs SET status = 'queued', started_at_ms = NULL WHERE status = 'running'",
                [],
            )?;
            tx.commit()?;
            Ok((requeued, failed))
        })
    }

    fn requeue_drained(&self, ids: &[String]) -> Result<usize, StoreError> {
        self.with(|conn| {
            let tx = conn.transaction()?;
            let mut requeued = 0;
            for id in ids {
                requeued += tx.execute(
                    "UPDATE jobs SET status = 'queued', started_at_ms = NULL, drained = drained + 1 \
                     WHERE id = ?1 AND status = 'running'",
                    [id],
                )?;
            }
            tx.commit()?;
            Ok(requeued)
        })
    }

    fn purge_finished(&self, finished_before_ms: i64) -> Result<usize, StoreError> {
        let mut purged = 0;
        loop {
            let deleted = self.with(|conn| {
                conn.execute(
                    "DELETE FROM jobs WHERE seq IN (SELECT seq FROM jobs \
                     WHERE finished_at_ms < ?1 AND status IN ('succeeded', 'failed', 'cancelled') \
                     LIMIT ?2)",
                    params![finished_before_ms, PURGE_BATCH as i64],
                )
            })?;
            purged += deleted;
            if deleted < PURGE_BATCH {
                break;
            }
        }
        if purged > 0 {
            // Gives the free pages back to the file system (a no-op on a file
            // made without auto_vacuum; see the module docs).
            // Each step frees one page: step to the end.
            self.with(|conn| {
                let mut stmt = conn.prepare("PRAGMA incremental_vacuum")?;
                let mut rows = stmt.query([])?;
                while rows.next()?.is_some() {}
                Ok(())
            })?;
        }
        Ok(purged)
    }

    fn queued_ids(&self) -> Result<Vec<String>, StoreError> {
        self.with(|conn| {
            let mut stmt = conn.prepare_cached(
                "SELECT id FROM jobs WHERE status = 'queued' ORDER BY created_at_ms, seq",
            )?;
            let ids = stmt.query_map([], |r| r.get(0))?;
            ids.collect()
        })
    }

    fn count_by_status(&self) -> Result<Vec<(JobStatus, u64)>, StoreError> {
        self.with(|conn| {
            let mut stmt =
                conn.prepare_cached("SELECT status, COUNT(*) FROM jobs GROUP BY status")?;
            let rows = stmt.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)?)))?;
            let mut counts: Vec<(JobStatus, u64)> =
                JobStatus::ALL.iter().map(|s| (*s, 0)).collect();
            for row in rows {
                let (status, n) = row?;
                if let Some(slot) = counts.iter_mut().find(|(s, _)| s.as_str() == status) {
                    slot.1 = n as u64;
                }
            }
            Ok(counts)
        })
    }

    fn ping(&self) -> Result<(), StoreError> {
        let Some(path) = &self.path else {
            return self.with(|conn| read_jobs_table(conn));
        };
        // Not `CREATE`: a database deleted under the server is not ready either.
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(|e| backend(format!("{}: {e}", path.display())))?;
        conn.busy_timeout(Duration::from_secs(1)).map_err(backend)?;
        read_jobs_table(&conn).map_err(|e| backend(format!("{}: {e}", path.display())))
    }
}

/// A database file in the temp directory, removed (with its WAL, shm and
/// lock files) on drop.
#[cfg(test)]
pub(crate) struct TempDb(pub PathBuf);

#[cfg(test)]
impl TempDb {
    pub(crate) fn new(tag: &str) -> TempDb {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        TempDb(std::env::temp_dir().join(format!(
            "stockbridge-{tag}-{}-{n}.sqlite",
            std::process::id()
        )))
    }
}

#[cfg(test)]
impl Drop for TempDb {
    fn drop(&mut self) {
        for suffix in ["", "-wal", "-shm", ".lock"] {
            let mut name = self.0.as_os_str().to_owned();
            name.push(suffix);
            let _ = std::fs::remove_file(PathBuf::from(name));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::store::contract::{self, job};

    #[test]
    fn life_cycle_and_conditional_updates() {
        contract::life_cycle_and_conditional_updates(&SqliteStore::in_memory().unwrap());
    }

    #[test]
    fn cancel_wins_over_a_finishing_worker() {
        contract::cancel_wins_over_a_finishing_worker(&SqliteStore::in_memory().unwrap());
    }

    #[test]
    fn idempotency_key_returns_the_existing_job() {
        contract::idempotency_key_returns_the_existing_job(&SqliteStore::in_memory().unwrap());
    }

    #[test]
    fn recover_requeues_running_and_fails_repeat_offenders() {
        let s = SqliteStore::in_memory().unwrap();
        for id in ["a", "b", "c"] {
            s.insert(job(id, None, 1)).unwrap();
        }
        s.claim("a", 2).unwrap();
        s.claim("b", 2).unwrap();
        // b has crashed the process twice already.
        s.recover(9, 3).unwrap();
        s.claim("b", 4).unwrap();
        s.claim("a", 4).unwrap();
        s.with(|c| c.execute("UPDATE jobs SET attempts = 3 WHERE id = 'b'", []))
            .unwrap();
        assert_eq!(s.recover(3, 5).unwrap(), (1, 1));
        assert_eq!(s.get("b").unwrap().unwrap().status, JobStatus::Failed);
        assert_eq!(s.queued_ids().unwrap(), vec!["a", "c"]);
    }

    #[test]
    fn listing_pages_newest_first_and_filters() {
        contract::listing_pages_newest_first_and_filters(&SqliteStore::in_memory().unwrap());
    }

    /// Issue 11 item 6: a start a graceful shutdown put back does not count
    /// toward the limit; a start a dying process ended does.
    #[test]
    fn drained_starts_do_not_count_toward_the_attempt_limit() {
        let s = SqliteStore::in_memory().unwrap();
        s.insert(job("a", None, 1)).unwrap();
        for t in 0..4 {
            s.claim("a", 10 + t).unwrap().unwrap();
            assert_eq!(s.requeue_drained(&["a".into(), "zz".into()]).unwrap(), 1);
        }
        let a = s.get("a").unwrap().unwrap();
        assert_eq!(
            (a.status, a.attempts, a.drained, a.started_at_ms),
            (JobStatus::Queued, 4, 4, None)
        );
        // Two crashes on top: under a limit of 3 it is queued again...
        s.claim("a", 20).unwrap().unwrap();
        assert_eq!(s.recover(3, 21).unwrap(), (1, 0));
        s.claim("a", 22).unwrap().unwrap();
        assert_eq!(s.recover(3, 23).unwrap(), (1, 0));
        // ...and the third fails it.
        s.claim("a", 24).unwrap().unwrap();
        assert_eq!(s.recover(3, 25).unwrap(), (0, 1));
        let a = s.get("a").unwrap().unwrap();
        assert_eq!(a.status, JobStatus::Failed);
        let message = a.error.unwrap().message;
        assert!(message.contains("--max-attempts 3"), "{message}");
        // A job that is not running is not put back.
        assert_eq!(s.requeue_drained(&["a".into()]).unwrap(), 0);
    }

    /// Issue 11 item 8: the purge deletes finished jobs older than the
    /// cut-off, by `finished_at`, and never a queued or running one.
    #[test]
    fn purge_removes_old_finished_jobs_only() {
        contract::purge_removes_old_finished_jobs_only(&SqliteStore::in_memory().unwrap());
    }

    /// More rows than one purge batch, on a file: all go, and the freed
    /// pages go back to the file system.
    #[test]
    fn purge_works_in_batches_and_gives_the_space_back() {
        let db = TempDb::new("purge");
        let s = SqliteStore::open(&db.0).unwrap();
        let padding = "x".repeat(2000);
        for i in 0..(PURGE_BATCH + 20) {
            s.insert(NewJob {
                id: format!("j{i}"),
                kind: JobKind::Optimisation,
                request: format!("{{\"pad\": \"{padding}\"}}"),
                idempotency_key: None,
                created_at_ms: 0,
            })
            .unwrap();
            s.cancel(&format!("j{i}"), 1).unwrap();
        }
        s.insert(job("q", None, 0)).unwrap();
        let pages = |s: &SqliteStore| {
            s.with(|c| c.query_row("PRAGMA page_count", [], |r| r.get::<_, i64>(0)))
                .unwrap()
        };
        let before = pages(&s);
        assert_eq!(s.purge_finished(2).unwrap(), PURGE_BATCH + 20);
        let after = pages(&s);
        assert!(after * 10 < before, "{before} pages, then {after}");
        let free = s
            .with(|c| c.query_row("PRAGMA freelist_count", [], |r| r.get::<_, i64>(0)))
            .unwrap();
        assert_eq!(free, 0);
        assert_eq!(s.queued_ids().unwrap(), vec!["q"]);
    }

    /// Issue 11 item 7: a second store (a second server) on the same file
    /// is refused, naming the file; once the first is gone the file opens.
    #[test]
    fn one_server_per_database_file() {
        let db = TempDb::new("lock");
        let first = SqliteStore::open(&db.0).unwrap();
        let err = SqliteStore::open(&db.0)
            .err()
            .expect("a second open is refused");
        let message = err.to_string();
        assert!(matches!(err, StoreError::Unusable(_)), "{message}");
        assert!(message.contains(&db.0.display().to_string()), "{message}");
        assert!(message.contains("another stockbridge server"), "{message}");
        assert!(message.contains("PostgreSQL"), "{message}");
        drop(first);
        SqliteStore::open(&db.0).expect("the lock goes with the store");
    }

    /// Overwrite the page of `table` (a table or index) in the main file.
    fn damage(db: &Path, table: &str) {
        let (page, size): (i64, i64) = {
            let c = Connection::open(db).unwrap();
            let page = c
                .query_row(
                    "SELECT rootpage FROM sqlite_schema WHERE name = ?1",
                    [table],
                    |r| r.get(0),
                )
                .unwrap();
            let size = c.query_row("PRAGMA page_size", [], |r| r.get(0)).unwrap();
            // Everything in the main file, nothing left in the WAL.
            c.query_row("PRAGMA wal_checkpoint(TRUNCATE)", [], |_| Ok(()))
                .unwrap();
            (page, size)
        };
        use std::io::{Seek, SeekFrom, Write};
        let mut f = File::options().write(true).open(db).unwrap();
        f.seek(SeekFrom::Start(((page - 1) * size) as u64)).unwrap();
        f.write_all(&vec![0xA5; size as usize]).unwrap();
    }

    /// Issue 11 item 9: readiness reads the jobs table from the file, so a
    /// damaged table fails it while the server runs; and a damaged file is
    /// refused at open with a message naming it.
    #[test]
    fn a_damaged_file_fails_readiness_and_is_refused_at_open() {
        let db = TempDb::new("corrupt");
        let s = SqliteStore::open(&db.0).unwrap();
        for i in 0..50 {
            s.insert(job(&format!("j{i}"), None, i)).unwrap();
        }
        s.ping().unwrap();
        damage(&db.0, "jobs");
        let err = s.ping().expect_err("a damaged jobs table is not ready");
        assert!(err.to_string().contains("malformed"), "{err}");
        drop(s);
        let err = SqliteStore::open(&db.0).err().expect("refused");
        let message = err.to_string();
        assert!(matches!(err, StoreError::Unusable(_)), "{message}");
        assert!(message.contains(&db.0.display().to_string()), "{message}");
        assert!(message.contains("is corrupt"), "{message}");
        // Not a database at all: the same refusal.
        std::fs::write(&db.0, vec![b'x'; 8192]).unwrap();
        let message = SqliteStore::open(&db.0).err().expect("refused").to_string();
        assert!(message.contains("is corrupt"), "{message}");
    }

    /// A file of schema version 1 gains the `drained` column, keeping its jobs.
    #[test]
    fn a_version_1_file_is_migrated() {
        let db = TempDb::new("migrate");
        {
            let c = Connection::open(&db.0).unwrap();
            c.execute_batch(
                "CREATE TABLE jobs (seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE, \
                 status TEXT NOT NULL, request TEXT NOT NULL, idempotency_key TEXT UNIQUE, \
                 created_at_ms INTEGER NOT NULL, started_at_ms INTEGER, finished_at_ms INTEGER, \
                 attempts INTEGER NOT NULL DEFAULT 0, progress TEXT, result TEXT, error TEXT); \
                 INSERT INTO jobs (id, status, request, created_at_ms, attempts) \
                 VALUES ('old', 'running', '{}', 1, 2); PRAGMA user_version = 1;",
            )
            .unwrap();
        }
        let s = SqliteStore::open(&db.0).unwrap();
        let old = s.get("old").unwrap().unwrap();
        assert_eq!((old.attempts, old.drained), (2, 0));
        assert_eq!(s.recover(3, 5).unwrap(), (1, 0));
        let version: i64 = s
            .with(|c| c.query_row("PRAGMA user_version", [], |r| r.get(0)))
            .unwrap();
        assert_eq!(version, SCHEMA_VERSION);
    }

    /// A file of schema version 2 gains the `kind` column: its jobs are
    /// optimisations, and a line job can be stored beside them.
    #[test]
    fn a_version_2_file_is_migrated() {
        let db = TempDb::new("migrate2");
        {
            let c = Connection::open(&db.0).unwrap();
            c.execute_batch(
                "CREATE TABLE jobs (seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE, \
                 status TEXT NOT NULL, request TEXT NOT NULL, idempotency_key TEXT UNIQUE, \
                 created_at_ms INTEGER NOT NULL, started_at_ms INTEGER, finished_at_ms INTEGER, \
                 attempts INTEGER NOT NULL DEFAULT 0, progress TEXT, result TEXT, error TEXT, \
                 drained INTEGER NOT NULL DEFAULT 0); \
                 CREATE INDEX jobs_status_created ON jobs (status, created_at_ms); \
                 CREATE INDEX jobs_finished ON jobs (finished_at_ms) WHERE finished_at_ms IS NOT NULL; \
                 INSERT INTO jobs (id, status, request, created_at_ms, attempts, drained) \
                 VALUES ('old', 'queued', '{}', 1, 2, 1); PRAGMA user_version = 2;",
            )
            .unwrap();
        }
        let s = SqliteStore::open(&db.0).unwrap();
        let old = s.get("old").unwrap().unwrap();
        assert_eq!(
            (old.kind, old.status, old.attempts, old.drained),
            (JobKind::Optimisation, JobStatus::Queued, 2, 1)
        );
        let mut line = job("l", None, 2);
        line.kind = JobKind::Line;
        s.insert(line).unwrap();
        assert_eq!(s.get("l").unwrap().unwrap().kind, JobKind::Line);
        assert_eq!(s.queued_ids().unwrap(), vec!["old", "l"]);
        let version: i64 = s
            .with(|c| c.query_row("PRAGMA user_version", [], |r| r.get(0)))
            .unwrap();
        assert_eq!(version, SCHEMA_VERSION);
        // The CHECK constraint came with the column.
        let refused = s.with(|c| c.execute("UPDATE jobs SET kind = 'span' WHERE id = 'l'", []));
        assert!(refused.is_err());
    }
}
