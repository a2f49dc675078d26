//! The PostgreSQL store against a real server: `STOCKBRIDGE_TEST_POSTGRES`
//! names one (`scripts/with-postgres` starts a private one); without it
//! every test here says it is skipped and passes. Each test gets its own
//! fresh database.

use super::*;
use crate::service::store::contract::{self, job};
use crate::service::work::stand_in::StandIn;

/// `STOCKBRIDGE_TEST_POSTGRES`, or `None` after saying the test is skipped.
fn server(test: &str) -> Option<String> {
    match std::env::var("STOCKBRIDGE_TEST_POSTGRES") {
        Ok(url) if !url.is_empty() => Some(url),
        _ => {
            eprintln!("{test}: skipped, STOCKBRIDGE_TEST_POSTGRES is not set (scripts/with-postgres sets it)");
            None
        }
    }
}

/// A fresh database on `server`: its URL.
pub(crate) fn fresh_database(server: &str, tag: &str) -> String {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let name = format!("sb_unit_{tag}_{}_{n}", std::process::id());
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let (client, conn) = tokio_postgres::connect(server, NoTls).await.unwrap();
        let driver = tokio::spawn(conn);
        // One statement each: CREATE DATABASE runs outside a transaction.
        client
            .batch_execute(&format!("DROP DATABASE IF EXISTS {name}"))
            .await
            .unwrap();
        client
            .batch_execute(&format!("CREATE DATABASE {name}"))
            .await
            .unwrap();
        drop(client);
        let _ = driver.await;
    });
    let base = server.rsplit_once('/').map_or(server, |(b, _)| b);
    format!("{base}/{name}")
}

fn open(url: &str) -> PgStore {
    PgStore::open(url, Arc::new(StandIn)).unwrap()
}

/// A fresh store, or `None` (skipped).
fn store(test: &str) -> Option<(PgStore, String)> {
    let server = server(test)?;
    let url = fresh_database(&server, test.get(..12).unwrap_or(test));
    Some((open(&url), url))
}

macro_rules! contract_test {
    ($name:ident) => {
        #[test]
        fn $name() {
            if let Some((s, _)) = store(stringify!($name)) {
                contract::$name(&s);
            }
        }
    };
}

contract_test!(life_cycle_and_conditional_updates);
contract_test!(cancel_wins_over_a_finishing_worker);
contract_test!(idempotency_key_returns_the_existing_job);
contract_test!(listing_pages_newest_first_and_filters);
contract_test!(purge_removes_old_finished_jobs_only);

fn line(id: &str, xs: &[i64]) -> NewJob {
    let spans: Vec<serde_json::Value> = xs
        .iter()
        .enumerate()
        .map(|(i, x)| serde_json::json!({"id": format!("s{i}"), "x": x}))
        .collect();
    NewJob {
        id: id.into(),
        kind: JobKind::Line,
        request: serde_json::json!({ "spans": spans }).to_string(),
        idempotency_key: None,
        created_at_ms: 1,
    }
}

fn run<T>(s: &PgStore, fut: impl Future<Output = Result<T, StoreError>> + Send + 'static) -> T
where
    T: Send + 'static,
{
    s.block(fut).unwrap()
}

const LEASE: Duration = Duration::from_secs(30);

/// Two replicas take the tasks of one line: each task once (SKIP LOCKED),
/// a duplicate result is ignored, and exactly one completion is the last.
#[test]
fn replicas_take_each_task_once_and_one_result_counts() {
    let Some((a, url)) = store("replicas_take_each_task_once") else {
        return;
    };
    let b = open(&url);
    assert_ne!(a.replica(), b.replica());
    // Five spans, three distinct tasks.
    a.insert(line("l", &[2, 3, 2, 5, 3])).unwrap();
    let mut taken = Vec::new();
    for s in [&a, &b, &a, &b] {
        if let Some(t) = run(s, s.claim_task(10, LEASE, 3)) {
            taken.push((t, s));
        }
    }
    let mut keys: Vec<&str> = taken.iter().map(|(t, _)| t.key.as_str()).collect();
    keys.sort();
    assert_eq!(keys, vec!["x2", "x3", "x5"]);
    assert_eq!(a.get("l").unwrap().unwrap().status, JobStatus::Running);
    let mut remaining = Vec::new();
    for (t, s) in &taken {
        let x: f64 = t.key[1..].parse().unwrap();
        let stored = run(
            s,
            s.store_result(t.job_id.clone(), t.seq, serde_json::json!(x * x)),
        );
        let TaskStored::Stored { remaining: r } = stored else {
            panic!("{stored:?}");
        };
        remaining.push(r);
        // The same result again (a replica that lost its lease): ignored.
        let again = run(
            s,
            s.store_result(t.job_id.clone(), t.seq, serde_json::json!(-1)),
        );
        assert_eq!(again, TaskStored::Duplicate);
    }
    assert_eq!(remaining, vec![2, 1, 0]);
    let progress = a.get("l").unwrap().unwrap().progress.unwrap();
    assert_eq!((progress.fraction, progress.evaluations), (1.0, 3));
    let results = run(&a, a.task_results("l".into()));
    assert_eq!(results["x5"], serde_json::json!(25.0));
    assert_eq!(results.len(), 3);
    assert_eq!(run(&a, a.completable()).len(), 1, "done, not yet assembled");
    let answer = StandIn
        .assemble(
            JobKind::Line,
            &a.get("l").unwrap().unwrap().request,
            &results,
        )
        .unwrap();
    assert!(a
        .finish("l", &Outcome::Succeeded(answer), None, 20)
        .unwrap());
    assert!(run(&a, a.completable()).is_empty());
    assert!(run(&b, b.claim_task(30, LEASE, 3)).is_none());
}

/// A task whose replica's session ended is taken up again at once; one whose
/// replica lives is not, until its lease expires; start-up recovery leaves
/// the live replica's task alone.
#[test]
fn a_dead_replicas_task_is_taken_again_and_a_live_ones_is_not() {
    let Some((a, url)) = store("a_dead_replicas_task") else {
        return;
    };
    a.insert(job("j", None, 1)).unwrap();
    a.insert(job("k", None, 2)).unwrap();
    let dying = open(&url);
    let t = run(&dying, dying.claim_task(10, LEASE, 3)).unwrap();
    assert_eq!((t.job_id.as_str(), t.attempts), ("j", 1));
    let live = open(&url);
    let u = run(&live, live.claim_task(10, LEASE, 3)).unwrap();
    assert_eq!(u.job_id, "k");
    // Both alive: nothing to take, and recovery touches neither.
    assert!(run(&a, a.claim_task(11, LEASE, 3)).is_none());
    assert_eq!(a.recover(3, 11).unwrap(), (0, 0));
    // The lease renews only for its owner.
    assert_eq!(
        run(&live, live.renew(vec![u.seq, t.seq], 11, LEASE)),
        vec![u.seq]
    );
    drop(dying);
    // The session's end reaches the server within moments.
    let mut again = None;
    for _ in 0..100 {
        again = run(&a, a.claim_task(13, LEASE, 3));
        if again.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let again = again.expect("the dead replica's task is taken again");
    assert_eq!((again.job_id.as_str(), again.attempts), ("j", 2));
    assert_eq!(a.get("j").unwrap().unwrap().attempts, 2);
    // A live replica's task past its lease (cut off, hung) is taken too.
    // Past `k`'s lease (renewed at 11), not past `j`'s (taken again at 13).
    let late = LEASE.as_millis() as i64 + 12;
    let taken = run(&a, a.claim_task(late, LEASE, 3)).unwrap();
    assert_eq!(taken.job_id, "k");
    // The first holder's result still counts once; the new holder's is a duplicate.
    assert!(matches!(
        run(
            &live,
            live.store_result("k".into(), u.seq, serde_json::json!(1))
        ),
        TaskStored::Stored { remaining: 0 }
    ));
    assert_eq!(
        run(
            &a,
            a.store_result("k".into(), taken.seq, serde_json::json!(2))
        ),
        TaskStored::Duplicate
    );
}

/// A task ended by dying replicas `--max-attempts` times fails its job
/// instead of running again; drained releases do not count.
#[test]
fn a_task_that_kills_every_replica_fails_its_job() {
    let Some((a, url)) = store("a_task_that_kills") else {
        return;
    };
    a.insert(job("j", None, 1)).unwrap();
    // A graceful release first: not counted.
    let t = run(&a, a.claim_task(1, LEASE, 2)).unwrap();
    assert_eq!(run(&a, a.release_mine()), vec!["j".to_string()]);
    assert_eq!(a.requeue_drained(&["j".into()]).unwrap(), 1);
    let j = a.get("j").unwrap().unwrap();
    assert_eq!((j.status, j.attempts, j.drained), (JobStatus::Queued, 1, 1));
    assert_eq!(t.attempts, 1);
    for attempt in 2..=3 {
        let dying = open(&url);
        let t = run(&dying, dying.claim_task(2, LEASE, 2)).expect("taken");
        assert_eq!(t.attempts, attempt);
        drop(dying);
        std::thread::sleep(Duration::from_millis(100));
    }
    // Two crashes under a limit of 2: the job fails, nothing more to take.
    let mut gone = false;
    for _ in 0..50 {
        if a.get("j").unwrap().unwrap().status == JobStatus::Failed {
            gone = true;
            break;
        }
        assert!(run(&a, a.claim_task(3, LEASE, 2)).is_none());
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(gone, "{:?}", a.get("j"));
    let message = a.get("j").unwrap().unwrap().error.unwrap().message;
    assert!(message.contains("--max-attempts 2"), "{message}");
}

/// Cancelling a job closes its tasks: none is taken, a running one's lease
/// is not renewed (its replica stops it), and its result is ignored.
#[test]
fn a_cancelled_jobs_tasks_are_closed() {
    let Some((a, _)) = store("a_cancelled_jobs") else {
        return;
    };
    a.insert(line("l", &[1, 2, 3])).unwrap();
    let t = run(&a, a.claim_task(1, LEASE, 3)).unwrap();
    assert!(matches!(
        a.cancel("l", 2).unwrap(),
        Cancelled::Now {
            was: JobStatus::Running,
            ..
        }
    ));
    assert!(run(&a, a.claim_task(3, LEASE, 3)).is_none());
    assert!(run(&a, a.renew(vec![t.seq], 3, LEASE)).is_empty());
    assert_eq!(
        run(&a, a.store_result("l".into(), t.seq, serde_json::json!(1))),
        TaskStored::Duplicate
    );
    assert_eq!(a.get("l").unwrap().unwrap().status, JobStatus::Cancelled);
}

/// Replicas starting together apply the migrations once; a database of a
/// newer schema is refused, naming the versions.
#[test]
fn migrations_are_applied_once_and_a_newer_schema_is_refused() {
    let Some(server) = server("migrations") else {
        return;
    };
    let url = fresh_database(&server, "migrations");
    let opened: Vec<PgStore> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4).map(|_| scope.spawn(|| open(&url))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let s = &opened[0];
    let versions = run(s, {
        let pool = s.pool();
        async move {
            let rows = client(&pool)
                .await?
                .query(
                    "SELECT version FROM schema_migrations ORDER BY version",
                    &[],
                )
                .await
                .map_err(db)?;
            Ok(rows.iter().map(|r| r.get::<_, i32>(0)).collect::<Vec<_>>())
        }
    });
    assert_eq!(versions, (1..=MIGRATIONS.len() as i32).collect::<Vec<_>>());
    s.execute("INSERT INTO schema_migrations VALUES (999, 0)", Vec::new())
        .unwrap();
    let err = PgStore::open(&url, Arc::new(StandIn))
        .err()
        .expect("refused");
    let message = err.to_string();
    assert!(matches!(err, StoreError::Unusable(_)), "{message}");
    assert!(message.contains("schema version 999"), "{message}");
}

#[test]
fn passwords_are_not_logged() {
    assert_eq!(
        redacted("postgres://sb:secret@db:5432/jobs"),
        "postgres://sb:***@db:5432/jobs"
    );
    assert_eq!(redacted("postgres://sb@db/jobs"), "postgres://sb@db/jobs");
}
