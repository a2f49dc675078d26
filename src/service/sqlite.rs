//! The embedded job store: one SQLite file in WAL mode.
//!
//! WAL with `synchronous=NORMAL` makes every commit survive a killed
//! process (only a power cut can lose the last commits), and readers never
//! block the writer. One connection behind a mutex is plenty: each call is
//! a short transaction, far cheaper than the computations it bookkeeps.
//! `busy_timeout` covers a second process (an operator's `sqlite3` shell)
//! holding the lock for a moment. The schema carries `user_version` so a
//! later release can migrate it.

use super::store::{
    Cancelled, Inserted, JobError, JobRecord, JobStatus, JobStore, ListQuery, NewJob, Outcome,
    Page, StoreError,
};
use crate::optimise::control::Progress;
use rusqlite::{params, Connection, OptionalExtension, Row};
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

const SCHEMA_VERSION: i64 = 1;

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
    error           TEXT
);
CREATE INDEX IF NOT EXISTS jobs_status_created ON jobs (status, created_at_ms);
";

const COLUMNS: &str = "seq, id, status, request, idempotency_key, created_at_ms, started_at_ms, \
                       finished_at_ms, attempts, progress, result, error";

pub(crate) struct SqliteStore {
    conn: Mutex<Connection>,
}

fn backend(e: impl std::fmt::Display) -> StoreError {
    StoreError::Backend(e.to_string())
}

impl SqliteStore {
    /// Open (creating if needed) the database at `path`.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        let conn =
            Connection::open(path).map_err(|e| backend(format!("{}: {e}", path.display())))?;
        Self::init(conn)
    }

    /// A private in-memory database (tests).
    #[cfg(test)]
    pub(crate) fn in_memory() -> Result<Self, StoreError> {
        Self::init(Connection::open_in_memory().map_err(backend)?)
    }

    fn init(conn: Connection) -> Result<Self, StoreError> {
        conn.busy_timeout(Duration::from_secs(5)).map_err(backend)?;
        // `journal_mode` answers with the mode in force (memory databases stay "memory").
        let _mode: String = conn
            .query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))
            .map_err(backend)?;
        conn.execute_batch("PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;")
            .map_err(backend)?;
        let version: i64 = conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(backend)?;
        if version > SCHEMA_VERSION {
            return Err(backend(format!(
                "the database has schema version {version}, this build knows {SCHEMA_VERSION}: use a newer stockbridge"
            )));
        }
        conn.execute_batch(SCHEMA).map_err(backend)?;
        conn.execute_batch(&format!("PRAGMA user_version = {SCHEMA_VERSION}"))
            .map_err(backend)?;
        Ok(SqliteStore {
            conn: Mutex::new(conn),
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

fn json_column<T: serde::de::DeserializeOwned>(text: Option<String>) -> Option<T> {
    text.and_then(|t| serde_json::from_str(&t).ok())
}

fn record(row: &Row<'_>) -> rusqlite::Result<JobRecord> {
    let status: String = row.get(2)?;
    Ok(JobRecord {
        id: row.get(1)?,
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
                "INSERT INTO jobs (id, status, request, idempotency_key, created_at_ms) \
                 VALUES (?1, 'queued', ?2, ?3, ?4)",
                params![job.id, job.request, job.idempotency_key, job.created_at_ms],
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
        let before: Option<i64> = match &query.cursor {
            None => None,
            Some(c) => Some(
                c.parse::<i64>()
                    .ok()
                    .filter(|v| *v > 0)
                    .ok_or_else(|| StoreError::BadCursor(c.clone()))?,
            ),
        };
        let status = query.status.map(JobStatus::as_str);
        let limit = query.limit.max(1);
        self.with(|conn| {
            let mut stmt = conn.prepare_cached(&format!(
                "SELECT {COLUMNS} FROM jobs \
                 WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR seq < ?2) \
                 ORDER BY seq DESC LIMIT ?3"
            ))?;
            let mut rows = stmt.query(params![status, before, (limit + 1) as i64])?;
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
            "the job was interrupted {max_attempts} times (the server stopped while it ran); not retried again"
        )))
        .map_err(backend)?;
        self.with(|conn| {
            let tx = conn.transaction()?;
            let failed = tx.execute(
                "UPDATE jobs SET status = 'failed', error = ?2, finished_at_ms = ?3 \
                 WHERE status = 'running' AND attempts >= ?1",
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
        self.with(|conn| conn.query_row("SELECT 1", [], |_| Ok(())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(id: &str, key: Option<&str>, t: i64) -> NewJob {
        NewJob {
            id: id.into(),
            request: format!("{{\"n\": \"{id}\"}}"),
            idempotency_key: key.map(String::from),
            created_at_ms: t,
        }
    }

    #[test]
    fn life_cycle_and_conditional_updates() {
        let s = SqliteStore::in_memory().unwrap();
        assert!(matches!(
            s.insert(job("a", None, 1)).unwrap(),
            Inserted::Created(_)
        ));
        let claimed = s.claim("a", 5).unwrap().unwrap();
        assert_eq!((claimed.status, claimed.attempts), (JobStatus::Running, 1));
        assert!(s.claim("a", 6).unwrap().is_none(), "claimed twice");
        let p = Progress::simple(0.5, 10, Some(0.8));
        s.record_progress("a", &p).unwrap();
        assert_eq!(s.get("a").unwrap().unwrap().progress, Some(p));
        let done = Outcome::Succeeded(serde_json::json!({"x": 1}));
        assert!(s.finish("a", &done, None, 9).unwrap());
        assert!(!s.finish("a", &done, None, 9).unwrap(), "finished twice");
        let a = s.get("a").unwrap().unwrap();
        assert_eq!(a.status, JobStatus::Succeeded);
        assert_eq!(a.result, Some(serde_json::json!({"x": 1})));
        assert_eq!(
            s.cancel("a", 10).unwrap(),
            Cancelled::AlreadyFinished(JobStatus::Succeeded)
        );
        assert_eq!(s.cancel("zz", 10).unwrap(), Cancelled::NotFound);
    }

    #[test]
    fn cancel_wins_over_a_finishing_worker() {
        let s = SqliteStore::in_memory().unwrap();
        s.insert(job("a", None, 1)).unwrap();
        s.claim("a", 2).unwrap().unwrap();
        assert!(matches!(
            s.cancel("a", 3).unwrap(),
            Cancelled::Now {
                was: JobStatus::Running,
                ..
            }
        ));
        let done = Outcome::Succeeded(serde_json::json!(1));
        assert!(!s.finish("a", &done, None, 4).unwrap());
        assert_eq!(s.get("a").unwrap().unwrap().status, JobStatus::Cancelled);
    }

    #[test]
    fn idempotency_key_returns_the_existing_job() {
        let s = SqliteStore::in_memory().unwrap();
        s.insert(job("a", Some("k"), 1)).unwrap();
        match s.insert(job("b", Some("k"), 2)).unwrap() {
            Inserted::Existing(j) => assert_eq!(j.id, "a"),
            other => panic!("{other:?}"),
        }
        assert_eq!(s.find_by_idempotency_key("k").unwrap().unwrap().id, "a");
        assert!(s.get("b").unwrap().is_none());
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
        let s = SqliteStore::in_memory().unwrap();
        for i in 0..5 {
            s.insert(job(&format!("j{i}"), None, i)).unwrap();
        }
        s.claim("j1", 9).unwrap();
        let mut q = ListQuery {
            status: None,
            limit: 2,
            cursor: None,
        };
        let mut seen = Vec::new();
        loop {
            let page = s.list(&q).unwrap();
            seen.extend(page.jobs.iter().map(|j| j.id.clone()));
            match page.next_cursor {
                Some(c) => q.cursor = Some(c),
                None => break,
            }
        }
        assert_eq!(seen, vec!["j4", "j3", "j2", "j1", "j0"]);
        q.status = Some(JobStatus::Running);
        q.cursor = None;
        let running = s.list(&q).unwrap();
        assert_eq!(running.jobs.len(), 1);
        assert_eq!(running.jobs[0].id, "j1");
        q.cursor = Some("x".into());
        assert!(matches!(s.list(&q), Err(StoreError::BadCursor(_))));
        let counts = s.count_by_status().unwrap();
        assert!(counts.contains(&(JobStatus::Queued, 4)));
    }
}
