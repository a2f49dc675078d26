//! Where optimisation jobs live: the [`JobStore`] trait and its records.
//!
//! The store is the source of truth, the in-memory queue only a doorbell: a
//! job exists once its row is committed (before the 202 is sent), and every
//! state change is a conditional update, so a cancel racing a finishing
//! worker has one winner. The trait is synchronous and object safe; the
//! service calls it from blocking threads. [`super::sqlite::SqliteStore`] is
//! the embedded default and serves one server (it locks its file); a
//! PostgreSQL store (`FOR UPDATE SKIP LOCKED`, leases) would implement the
//! same trait to share jobs between replicas.
//!
//! Attempts: `attempts` counts every start; `drained` counts the starts a
//! graceful shutdown put back. Only the difference, starts that a dying
//! process ended, counts toward `--max-attempts`: a job that crashes the
//! server every time must not loop for ever, a job that merely outlives
//! restarts must not fail.

use crate::input::FieldError;
use crate::optimise::control::Progress;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Where a job is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobStatus {
    pub(crate) const ALL: [JobStatus; 5] = [
        JobStatus::Queued,
        JobStatus::Running,
        JobStatus::Succeeded,
        JobStatus::Failed,
        JobStatus::Cancelled,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<JobStatus> {
        JobStatus::ALL.into_iter().find(|v| v.as_str() == s)
    }

    /// No further change can happen to a job in this state.
    pub(crate) fn is_finished(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }
}

impl fmt::Display for JobStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What a job computes: one optimisation (one task), or a whole line (one
/// task per distinct span).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JobKind {
    Optimisation,
    Line,
}

impl JobKind {
    pub(crate) const ALL: [JobKind; 2] = [JobKind::Optimisation, JobKind::Line];

    pub fn as_str(self) -> &'static str {
        match self {
            JobKind::Optimisation => "optimisation",
            JobKind::Line => "line",
        }
    }

    pub fn parse(s: &str) -> Option<JobKind> {
        JobKind::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

impl fmt::Display for JobKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A stored job.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    pub id: String,
    pub kind: JobKind,
    pub status: JobStatus,
    /// The request as canonical JSON (compact, keys sorted), run again after a restart.
    pub request: String,
    pub idempotency_key: Option<String>,
    pub created_at_ms: i64,
    pub started_at_ms: Option<i64>,
    pub finished_at_ms: Option<i64>,
    /// How many times a worker has started it (more than one after a restart).
    pub attempts: u32,
    /// How many of those starts a graceful shutdown put back in the queue.
    pub drained: u32,
    pub progress: Option<Progress>,
    pub result: Option<serde_json::Value>,
    /// Why it failed.
    pub error: Option<JobError>,
}

/// Why a job failed, as stored and shown: `{"message", "status"?, "errors"?}`.
/// The fields are in the order the JSON has always shown them (alphabetical).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobError {
    /// The field errors of a request the operation refused.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
    pub message: String,
    /// The HTTP status the same failure gets as a synchronous answer, when
    /// the operation itself failed (not the machinery around it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<u16>,
}

impl JobError {
    /// A failure of the job machinery (a panic, the time limit, a restart).
    pub fn message(message: impl Into<String>) -> Self {
        JobError {
            errors: Vec::new(),
            message: message.into(),
            status: None,
        }
    }
}

/// A job to insert, queued.
#[derive(Debug, Clone)]
pub struct NewJob {
    pub id: String,
    pub kind: JobKind,
    pub request: String,
    pub idempotency_key: Option<String>,
    pub created_at_ms: i64,
}

/// What [`JobStore::insert`] did.
#[derive(Debug, Clone)]
pub enum Inserted {
    Created(JobRecord),
    /// A job with the same idempotency key already existed; nothing was written.
    Existing(JobRecord),
}

/// How a job ended, as a worker reports it.
#[derive(Debug, Clone)]
pub enum Outcome {
    Succeeded(serde_json::Value),
    Failed(JobError),
}

/// What [`JobStore::cancel`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum Cancelled {
    /// The job was queued or running (`was`) and is now cancelled.
    Now {
        was: JobStatus,
        job: Box<JobRecord>,
    },
    /// The job had already finished with this status; nothing changed.
    AlreadyFinished(JobStatus),
    NotFound,
}

/// A page of the job list, newest first.
#[derive(Debug, Clone, Default)]
pub struct ListQuery {
    /// Only jobs of this kind (each kind's route lists its own).
    pub kind: Option<JobKind>,
    pub status: Option<JobStatus>,
    pub limit: usize,
    /// Opaque: the `next_cursor` of the previous page.
    pub cursor: Option<String>,
}

impl ListQuery {
    /// The sequence number the page starts below (the cursor both stores
    /// give: the last row's `seq`), or `BadCursor` for one no store gave.
    pub(crate) fn before_seq(&self) -> Result<Option<i64>, StoreError> {
        match &self.cursor {
            None => Ok(None),
            Some(c) => c
                .parse::<i64>()
                .ok()
                .filter(|v| *v > 0)
                .map(Some)
                .ok_or_else(|| StoreError::BadCursor(c.clone())),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Page {
    pub jobs: Vec<JobRecord>,
    pub next_cursor: Option<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A call failed; it may succeed again (a lock held by another process).
    #[error("job store failure: {0}")]
    Backend(String),
    /// The store cannot be opened at all (in use, corrupt, too new): the
    /// message says why and what to do.
    #[error("{0}")]
    Unusable(String),
    #[error("invalid cursor: {0:?}")]
    BadCursor(String),
}

/// Persistence of jobs. Every method is one transaction.
pub trait JobStore: Send + Sync {
    /// Insert a queued job, or return the one already stored under its
    /// idempotency key.
    fn insert(&self, job: NewJob) -> Result<Inserted, StoreError>;
    fn get(&self, id: &str) -> Result<Option<JobRecord>, StoreError>;
    fn find_by_idempotency_key(&self, key: &str) -> Result<Option<JobRecord>, StoreError>;
    /// Queued → running (counting the attempt); `None` if the job is not
    /// queued any more (cancelled meanwhile) or does not exist.
    fn claim(&self, id: &str, now_ms: i64) -> Result<Option<JobRecord>, StoreError>;
    /// Store progress of a running job (ignored once it is not running).
    fn record_progress(&self, id: &str, progress: &Progress) -> Result<(), StoreError>;
    /// Running → succeeded/failed; `false` if the job was not running any
    /// more (cancelled, or failed by its time limit) and nothing changed.
    fn finish(
        &self,
        id: &str,
        outcome: &Outcome,
        progress: Option<&Progress>,
        now_ms: i64,
    ) -> Result<bool, StoreError>;
    /// Queued or running → cancelled.
    fn cancel(&self, id: &str, now_ms: i64) -> Result<Cancelled, StoreError>;
    fn list(&self, query: &ListQuery) -> Result<Page, StoreError>;
    /// At start: jobs a dead process left running become queued again, unless
    /// a dying process has ended `max_attempts` of their starts already
    /// (then they fail: a job that kills the process every time must not loop
    /// for ever). Starts a drain put back do not count. Returns (re-queued, failed).
    fn recover(&self, max_attempts: u32, now_ms: i64) -> Result<(usize, usize), StoreError>;
    /// On graceful shutdown: these running jobs go back to the queue, their
    /// start counted as drained (not toward `max_attempts`). Jobs not running
    /// any more are left alone. Returns how many were put back.
    fn requeue_drained(&self, ids: &[String]) -> Result<usize, StoreError>;
    /// Delete succeeded, failed and cancelled jobs that finished before
    /// `finished_before_ms`; queued and running jobs are never touched.
    /// Returns how many were deleted. May commit in several transactions.
    fn purge_finished(&self, finished_before_ms: i64) -> Result<usize, StoreError>;
    /// Ids of queued jobs, oldest first.
    fn queued_ids(&self) -> Result<Vec<String>, StoreError>;
    fn count_by_status(&self) -> Result<Vec<(JobStatus, u64)>, StoreError>;
    /// Readiness: a real read of the jobs table as a new connection sees it
    /// (so a file damaged under the running server is noticed), cheap enough
    /// for every probe.
    fn ping(&self) -> Result<(), StoreError>;
}

/// Milliseconds since the Unix epoch, now.
pub(crate) fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis() as i64)
        .unwrap_or(0)
}

/// RFC 3339 UTC timestamp with milliseconds for a Unix time in ms.
pub(crate) fn rfc3339_utc(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let millis = ms.rem_euclid(1000);
    let days = secs.div_euclid(86_400);
    let second_of_day = secs.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{millis:03}Z",
        second_of_day / 3600,
        second_of_day / 60 % 60,
        second_of_day % 60
    )
}

/// Proleptic Gregorian date of a day count from 1970-01-01 (the era
/// arithmetic of H. Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_rfc3339() {
        assert_eq!(rfc3339_utc(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(rfc3339_utc(951_782_400_123), "2000-02-29T00:00:00.123Z");
        assert_eq!(rfc3339_utc(1_798_761_599_999), "2026-12-31T23:59:59.999Z");
    }

    #[test]
    fn statuses_round_trip() {
        for s in JobStatus::ALL {
            assert_eq!(JobStatus::parse(s.as_str()), Some(s));
        }
        assert_eq!(JobStatus::parse("done"), None);
        for k in JobKind::ALL {
            assert_eq!(JobKind::parse(k.as_str()), Some(k));
        }
        assert_eq!(JobKind::parse("span"), None);
    }
}

/// The behaviour every [`JobStore`] shares, run against each store's own
/// tests (SQLite always; PostgreSQL when `STOCKBRIDGE_TEST_POSTGRES` is set).
#[cfg(test)]
pub(crate) mod contract {
    use super::*;

    pub(crate) fn job(id: &str, key: Option<&str>, t: i64) -> NewJob {
        NewJob {
            id: id.into(),
            kind: JobKind::Optimisation,
            request: format!("{{\"n\": \"{id}\"}}"),
            idempotency_key: key.map(String::from),
            created_at_ms: t,
        }
    }

    pub(crate) fn life_cycle_and_conditional_updates(s: &dyn JobStore) {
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

    pub(crate) fn cancel_wins_over_a_finishing_worker(s: &dyn JobStore) {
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

    pub(crate) fn idempotency_key_returns_the_existing_job(s: &dyn JobStore) {
        s.insert(job("a", Some("k"), 1)).unwrap();
        match s.insert(job("b", Some("k"), 2)).unwrap() {
            Inserted::Existing(j) => assert_eq!(j.id, "a"),
            other => panic!("{other:?}"),
        }
        assert_eq!(s.find_by_idempotency_key("k").unwrap().unwrap().id, "a");
        assert!(s.get("b").unwrap().is_none());
    }

    pub(crate) fn listing_pages_newest_first_and_filters(s: &dyn JobStore) {
        for i in 0..5 {
            s.insert(job(&format!("j{i}"), None, i)).unwrap();
        }
        s.claim("j1", 9).unwrap();
        let mut q = ListQuery {
            kind: None,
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
        // Each kind's route lists its own jobs only.
        s.insert(NewJob {
            kind: JobKind::Line,
            ..job("L", None, 6)
        })
        .unwrap();
        let of = |kind| {
            let q = ListQuery {
                kind: Some(kind),
                status: None,
                limit: 10,
                cursor: None,
            };
            let page = s.list(&q).unwrap();
            page.jobs.into_iter().map(|j| j.id).collect::<Vec<_>>()
        };
        assert_eq!(of(JobKind::Line), vec!["L"]);
        assert_eq!(
            of(JobKind::Optimisation),
            vec!["j4", "j3", "j2", "j1", "j0"]
        );
    }

    pub(crate) fn purge_removes_old_finished_jobs_only(s: &dyn JobStore) {
        for id in [
            "old-ok",
            "old-failed",
            "old-cancelled",
            "new-ok",
            "queued",
            "running",
        ] {
            s.insert(job(id, None, 0)).unwrap();
        }
        let ok = Outcome::Succeeded(serde_json::json!(1));
        let failed = Outcome::Failed(JobError::message("no"));
        s.claim("old-ok", 1).unwrap();
        s.finish("old-ok", &ok, None, 100).unwrap();
        s.claim("old-failed", 1).unwrap();
        s.finish("old-failed", &failed, None, 200).unwrap();
        s.cancel("old-cancelled", 300).unwrap();
        // Created long ago, finished after the cut-off.
        s.claim("new-ok", 1).unwrap();
        s.finish("new-ok", &ok, None, 1000).unwrap();
        s.claim("running", 1).unwrap();
        assert_eq!(s.purge_finished(500).unwrap(), 3);
        for gone in ["old-ok", "old-failed", "old-cancelled"] {
            assert!(s.get(gone).unwrap().is_none(), "{gone}");
        }
        for kept in ["new-ok", "queued", "running"] {
            assert!(s.get(kept).unwrap().is_some(), "{kept}");
        }
        // Far in the future only the finished one goes.
        assert_eq!(s.purge_finished(i64::MAX).unwrap(), 1);
        assert_eq!(s.queued_ids().unwrap(), vec!["queued"]);
        assert_eq!(
            s.get("running").unwrap().unwrap().status,
            JobStatus::Running
        );
    }
}
