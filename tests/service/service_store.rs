//! The job store against real servers (issue 11, items 6–10 and 12b):
//! graceful restarts do not fail a job, crashes still do; one server per
//! database file; requests stored compactly and finished jobs purged;
//! readiness and start-up refuse a damaged file; cancelling queued jobs
//! frees their places; idempotent retries compare numbers by value.

use crate::service_support::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Submit, expect 202, give the job's path.
fn submitted(server: &Server, body: &str) -> String {
    let a = submit(server, body, &[]);
    assert_eq!(a.status, 202, "{}", a.body);
    a.header("location").expect("Location").to_string()
}

fn finished(job: &Value) -> bool {
    ["succeeded", "failed", "cancelled"].contains(&job["status"].as_str().unwrap())
}

fn running(server: &Server, href: &str) -> Value {
    let job = server.wait_job(href, Duration::from_secs(60), |j| {
        j["status"] == "running" || finished(j)
    });
    assert_eq!(
        job["status"], "running",
        "the job ended before it was interrupted: {job}"
    );
    job
}

/// Run `stockbridge serve` expecting it to refuse to start; its stderr.
fn refused(db: &Path, args: &[&str]) -> String {
    let mut child = Command::new(env!("CARGO_BIN_EXE_stockbridge"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db"])
        .arg(db)
        .args(args)
        .env_remove("STOCKBRIDGE_TOKEN")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting stockbridge serve");
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the server started instead of refusing");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(!status.success(), "{stderr}");
    assert!(!stderr.contains("listening on"), "{stderr}");
    stderr
}

/// Overwrite the page of `table` in the main database file, after moving
/// everything from the WAL into it.
fn damage(db: &Path, table: &str) {
    let (page, size): (i64, i64) = {
        let c = rusqlite::Connection::open(db).unwrap();
        let page = c
            .query_row(
                "SELECT rootpage FROM sqlite_schema WHERE name = ?1",
                [table],
                |r| r.get(0),
            )
            .unwrap();
        let size = c.query_row("PRAGMA page_size", [], |r| r.get(0)).unwrap();
        c.query_row("PRAGMA wal_checkpoint(TRUNCATE)", [], |_| Ok(()))
            .unwrap();
        (page, size)
    };
    use std::io::{Seek, SeekFrom, Write};
    let mut f = std::fs::File::options().write(true).open(db).unwrap();
    f.seek(SeekFrom::Start(((page - 1) * size) as u64)).unwrap();
    f.write_all(&vec![0xA5; size as usize]).unwrap();
}

/// Issue 11 item 6: four SIGTERMs (graceful drains) during one job used to
/// fail it ("interrupted 3 times"); a drain now puts it back without
/// counting an attempt, and it succeeds. (The small optimisation runs for
/// seconds; each SIGTERM comes milliseconds after its start.)
#[test]
fn graceful_restarts_during_a_job_do_not_fail_it() {
    let dir = TempDir::new();
    let db = dir.0.join("jobs.sqlite");
    let args = ["--workers", "1", "--shutdown-grace-s", "0.1"];
    let mut server = Server::start_on(&db, &args, &[]);
    let href = submitted(&server, &small_optimisation());
    for _ in 0..4 {
        running(&server, &href);
        assert!(server.terminate(Duration::from_secs(10)), "no exit");
        server = Server::start_on(&db, &args, &[]);
    }
    let done = server.wait_job(&href, Duration::from_secs(300), finished);
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["attempts"], 5, "{done}");
}

/// Issue 11 item 6: crashes still count: killed three times during one
/// job, it is failed at the next start (the default `--max-attempts` 3).
#[test]
fn three_crashes_during_a_job_fail_it() {
    let dir = TempDir::new();
    let mut server = Server::start(&dir, &["--workers", "1"]);
    let href = submitted(&server, &small_optimisation());
    for _ in 0..3 {
        running(&server, &href);
        server = server.restart_after_kill9();
    }
    let done = server.wait_job(&href, Duration::from_secs(30), finished);
    assert_eq!(done["status"], "failed", "{done}");
    assert_eq!(done["attempts"], 3, "{done}");
    let message = done["error"]["message"].as_str().unwrap();
    assert!(message.contains("3 times"), "{message}");
    assert!(message.contains("--max-attempts 3"), "{message}");
}

/// `--max-attempts` sets the limit: with 1, one crash fails the job.
#[test]
fn max_attempts_sets_how_many_crashes_fail_a_job() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1", "--max-attempts", "1"]);
    let href = submitted(&server, &small_optimisation());
    running(&server, &href);
    let server = server.restart_after_kill9();
    let done = server.wait_job(&href, Duration::from_secs(30), finished);
    assert_eq!(done["status"], "failed", "{done}");
    let message = done["error"]["message"].as_str().unwrap();
    assert!(message.contains("--max-attempts 1"), "{message}");
}

#[test]
fn serve_refuses_bad_store_flags_naming_them() {
    let dir = TempDir::new();
    let db = dir.0.join("jobs.sqlite");
    let cases: [(&[&str], &str); 4] = [
        (
            &["--max-attempts", "0"],
            "--max-attempts must be at least 1",
        ),
        (
            &["--retention-days", "0"],
            "--retention-days must be a positive number of days",
        ),
        (
            &["--retention-days=-1"],
            "--retention-days must be a positive number of days",
        ),
        (
            &["--retention-days", "NaN"],
            "--retention-days must be a positive number of days",
        ),
    ];
    for (args, message) in cases {
        let stderr = refused(&db, args);
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
}

/// Issue 11 item 7: a second server on the same SQLite file used to start
/// and re-run the first one's live jobs; it now refuses, naming the file.
#[test]
fn a_second_server_on_the_same_database_refuses_to_start() {
    if sqlite_only("a_second_server_on_the_same_database_refuses_to_start") {
        return;
    }
    let dir = TempDir::new();
    let db = dir.0.join("jobs.sqlite");
    let mut first = Server::start_on(&db, &[], &[]);
    let stderr = refused(&db, &[]);
    assert!(stderr.contains(&db.display().to_string()), "{stderr}");
    assert!(stderr.contains("another stockbridge server"), "{stderr}");
    assert!(stderr.contains("PostgreSQL"), "{stderr}");
    assert_eq!(first.get("/readyz").status, 200);
    // The lock goes with the process: a server starts once the first has stopped.
    assert!(first.terminate(Duration::from_secs(10)));
    let second = Server::start_on(&db, &[], &[]);
    assert_eq!(second.get("/readyz").status, 200);
}

/// Issue 11 item 8: requests were stored verbatim (a padded body kept its
/// padding); they are stored as canonical JSON.
#[test]
fn padded_submissions_are_stored_compactly() {
    if sqlite_only("padded_submissions_are_stored_compactly") {
        return;
    }
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1"]);
    let body = small_optimisation();
    let canonical = serde_json::from_str::<Value>(&body).unwrap().to_string();
    let padded = format!("{{{}{}", " \n".repeat(100_000), &body.trim()[1..]);
    assert!(padded.len() > 200_000);
    for _ in 0..3 {
        submitted(&server, &padded);
    }
    let c = rusqlite::Connection::open(&server.db).unwrap();
    let lengths: Vec<i64> = c
        .prepare("SELECT length(request) FROM jobs")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(lengths, vec![canonical.len() as i64; 3]);
}

/// Issue 11 item 8: finished jobs were never deleted. With a retention of
/// about 2 s, a cancelled job goes; a running and a queued one stay.
#[test]
fn finished_jobs_past_their_retention_are_purged_and_live_ones_kept() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1", "--retention-days", "0.0000232"]);
    let heavy = heavy_optimisation();
    let live = submitted(&server, &heavy);
    running(&server, &live);
    let waiting = submitted(&server, &heavy);
    let cancelled = submitted(&server, &heavy);
    assert_eq!(server.delete(&cancelled).status, 200);
    let deadline = Instant::now() + Duration::from_secs(15);
    while server.get(&cancelled).status != 404 {
        assert!(
            Instant::now() < deadline,
            "the cancelled job was never purged"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Kept: neither has finished (the heavy job runs for seconds).
    assert_eq!(server.get(&live).json()["status"], "running");
    assert_eq!(server.get(&waiting).json()["status"], "queued");
}

/// Issue 11 item 9: `/readyz` answered ready on a damaged database (its
/// ping never read a table); it now reads the jobs table from the file.
#[test]
fn readyz_is_503_when_the_database_is_damaged() {
    if sqlite_only("readyz_is_503_when_the_database_is_damaged") {
        return;
    }
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let href = submitted(&server, &small_optimisation());
    server.wait_job(&href, Duration::from_secs(120), finished);
    assert_eq!(server.get("/readyz").status, 200);
    damage(&server.db, "jobs");
    let p = assert_problem(&server.get("/readyz"), 503);
    // The client gets our words; SQLite's own goes to the log under the request id.
    assert_eq!(
        p["type"], "urn:stockbridge:problem:store-unavailable",
        "{p}"
    );
    let id = p["request_id"].as_str().unwrap();
    // The server's stderr is read by a thread: the line may trail the answer.
    let deadline = Instant::now() + Duration::from_secs(5);
    while !server
        .log()
        .iter()
        .any(|l| l.contains(id) && l.contains("malformed"))
    {
        assert!(Instant::now() < deadline, "{:?}", server.log());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Issue 11 item 9: a server started on a damaged file used to start and
/// fail later; it now refuses, naming the file.
#[test]
fn a_corrupt_database_is_refused_at_start() {
    if sqlite_only("a_corrupt_database_is_refused_at_start") {
        return;
    }
    let dir = TempDir::new();
    let db = dir.0.join("jobs.sqlite");
    let mut server = Server::start_on(&db, &[], &[]);
    let href = submitted(&server, &small_optimisation());
    server.wait_job(&href, Duration::from_secs(120), finished);
    assert!(server.terminate(Duration::from_secs(10)));
    damage(&db, "jobs");
    let stderr = refused(&db, &[]);
    assert!(stderr.contains(&db.display().to_string()), "{stderr}");
    assert!(stderr.contains("is corrupt"), "{stderr}");
    // Not a database at all: the same refusal.
    std::fs::write(&db, vec![b'x'; 8192]).unwrap();
    let stderr = refused(&db, &[]);
    assert!(stderr.contains("is corrupt"), "{stderr}");
}

/// Issue 11 item 10: cancelled queued jobs kept their queue places (429 "3
/// jobs waiting" with none waiting) until a worker came to skip them.
#[test]
fn cancelling_queued_jobs_frees_their_places_at_once() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1", "--queue", "3"]);
    let heavy = heavy_optimisation();
    let busy = submitted(&server, &heavy);
    running(&server, &busy);
    let queued: Vec<String> = (0..3).map(|_| submitted(&server, &heavy)).collect();
    assert_problem(&submit(&server, &heavy, &[]), 429);
    for href in &queued {
        assert_eq!(server.delete(href).status, 200);
    }
    assert_eq!(server.metric("stockbridge_job_queue_depth"), 0.0);
    for _ in 0..3 {
        submitted(&server, &heavy);
    }
    assert_problem(&submit(&server, &heavy, &[]), 429);
    assert_eq!(server.get(&busy).json()["status"], "running");
}

/// Issue 11 item 12b: a retry that spells a number differently (`372.0`
/// for `372`) is the same request, not a reused key.
#[test]
fn an_idempotent_retry_compares_numbers_by_value() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = small_optimisation();
    assert!(body.contains("\"length_m\": 372,"), "{body}");
    let key = [("idempotency-key", "span-372")];
    let first = submit(&server, &body, &key);
    assert_eq!(first.status, 202, "{}", first.body);
    let respelt = body.replace("\"length_m\": 372,", "\"length_m\": 372.0,");
    let again = submit(&server, &respelt, &key);
    assert_eq!(again.status, 202, "{}", again.body);
    assert_eq!(again.json()["id"], first.json()["id"]);
    assert_eq!(again.header("idempotent-replayed"), Some("true"));
    let other = body.replace("\"length_m\": 372,", "\"length_m\": 372.5,");
    assert_problem(&submit(&server, &other, &key), 422);
}
