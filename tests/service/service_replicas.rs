//! Several `stockbridge serve` replicas on one PostgreSQL database (issue
//! 13 item 3): tasks are shared between them, a replica killed with
//! `kill -9` loses nothing, every task ends with exactly one result equal
//! to a single-process run, and restarting every replica mid-way still
//! completes the work. Skipped (saying so) without `STOCKBRIDGE_TEST_POSTGRES`.

use crate::service_support::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const REPLICAS: usize = 3;
/// Short leases: a replica cut off is noticed in seconds (a killed one at once).
const ARGS: &[&str] = &["--workers", "1", "--lease-s", "3", "--queue", "256"];

fn finished(job: &Value) -> bool {
    matches!(
        job["status"].as_str(),
        Some("succeeded" | "failed" | "cancelled")
    )
}

/// A cheap optimisation of its own seed: distinct requests, distinct tasks.
fn job_body(seed: u64) -> String {
    let mut v: Value = serde_json::from_str(&small_optimisation()).unwrap();
    v["search"]["seed"] = json!(seed);
    v.to_string()
}

fn submit_to(server: &Server, body: &str) -> String {
    let answer = submit(server, body, &[]);
    assert_eq!(answer.status, 202, "{}", answer.body);
    answer.header("location").unwrap().to_string()
}

/// `sql` on the database at `url`: every row's columns as text.
fn query(url: &str, sql: &str) -> Vec<Vec<Option<String>>> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let (client, conn) = tokio_postgres::connect(url, tokio_postgres::NoTls)
            .await
            .unwrap();
        let driver = tokio::spawn(conn);
        let rows = client.simple_query(sql).await.unwrap();
        drop(client);
        let _ = driver.await;
        rows.into_iter()
            .filter_map(|m| match m {
                tokio_postgres::SimpleQueryMessage::Row(r) => {
                    Some((0..r.len()).map(|i| r.get(i).map(String::from)).collect())
                }
                _ => None,
            })
            .collect()
    })
}

fn start_replicas(db: &std::path::Path) -> Vec<Server> {
    (0..REPLICAS)
        .map(|_| Server::start_on(db, ARGS, &[]))
        .collect()
}

/// Wait until `n` of `hrefs` are finished (asking any live replica).
fn wait_finished(server: &Server, hrefs: &[String], n: usize, within: Duration) -> Vec<Value> {
    let deadline = Instant::now() + within;
    loop {
        let jobs: Vec<Value> = hrefs.iter().map(|h| server.get(h).json()).collect();
        if jobs.iter().filter(|j| finished(j)).count() >= n {
            return jobs;
        }
        assert!(
            Instant::now() < deadline,
            "not {n} finished in {within:?}: {jobs:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn replicas_share_tasks_survive_kill_9_and_a_full_restart() {
    let Some(pg) = postgres_server() else {
        eprintln!(
            "replicas_share_tasks_survive_kill_9_and_a_full_restart: skipped, \
             STOCKBRIDGE_TEST_POSTGRES is not set (scripts/with-postgres sets it)"
        );
        return;
    };
    let db = PathBuf::from(fresh_postgres_database(&pg, "replicas"));
    let seeds: Vec<u64> = (1..=9).collect();

    // The reference: each request alone in one process on SQLite.
    let reference: Vec<Value> = {
        let dir = TempDir::new();
        let single = Server::start_sqlite(&dir.0.join("reference.sqlite"), &["--workers", "2"]);
        let hrefs: Vec<String> = seeds
            .iter()
            .map(|s| submit_to(&single, &job_body(*s)))
            .collect();
        wait_finished(&single, &hrefs, hrefs.len(), Duration::from_secs(600))
            .into_iter()
            .map(|j| {
                assert_eq!(j["status"], "succeeded", "{j}");
                j["result"].clone()
            })
            .collect()
    };

    let mut servers = start_replicas(&db);
    // Six jobs, then kill -9 a replica while they run.
    let mut hrefs: Vec<String> = seeds[..6]
        .iter()
        .enumerate()
        .map(|(i, s)| submit_to(&servers[i % REPLICAS], &job_body(*s)))
        .collect();
    wait_finished(&servers[0], &hrefs, 1, Duration::from_secs(300));
    let mut victim = servers.remove(1);
    victim.kill9();
    let jobs = wait_finished(&servers[0], &hrefs, hrefs.len(), Duration::from_secs(600));
    for j in &jobs {
        assert_eq!(j["status"], "succeeded", "{j}");
    }

    // Three more, then every replica killed and started again mid-way.
    servers.push(Server::start_on(&db, ARGS, &[]));
    hrefs.extend(
        seeds[6..]
            .iter()
            .enumerate()
            .map(|(i, s)| submit_to(&servers[i % servers.len()], &job_body(*s))),
    );
    let url = db.to_str().unwrap().to_string();
    let running = || {
        query(&url, "SELECT count(*) FROM tasks WHERE status = 'running'")[0][0]
            .clone()
            .unwrap_or_default()
    };
    let deadline = Instant::now() + Duration::from_secs(120);
    while running() == "0" {
        assert!(Instant::now() < deadline, "no task ran");
        std::thread::sleep(Duration::from_millis(50));
    }
    for s in &mut servers {
        s.kill9();
    }
    drop(servers);
    let servers = start_replicas(&db);
    let jobs = wait_finished(&servers[2], &hrefs, hrefs.len(), Duration::from_secs(600));

    // Every job succeeded with the single-process answer, the same on every replica.
    for (i, (job, want)) in jobs.iter().zip(&reference).enumerate() {
        assert_eq!(job["status"], "succeeded", "{job}");
        assert_eq!(
            &job["result"], want,
            "job {i} differs from the single-process run"
        );
        for s in &servers {
            assert_eq!(s.get(&hrefs[i]).json()["result"], *want);
        }
    }
    // Exactly one result per task, each task done once.
    let tasks = query(
        &url,
        "SELECT job_id, count(*), bool_and(status = 'done'), bool_and(result IS NOT NULL) \
         FROM tasks GROUP BY job_id",
    );
    assert_eq!(tasks.len(), hrefs.len());
    for t in &tasks {
        assert_eq!(
            (t[1].as_deref(), t[2].as_deref(), t[3].as_deref()),
            (Some("1"), Some("t"), Some("t")),
            "{t:?}"
        );
    }
    // Tasks the killed replicas held were taken up again: more starts than tasks.
    let attempts = query(&url, "SELECT sum(attempts) FROM tasks")[0][0]
        .clone()
        .unwrap();
    eprintln!("{} tasks, {attempts} starts", hrefs.len());
    assert!(
        attempts.parse::<u64>().unwrap() > hrefs.len() as u64,
        "{attempts}"
    );
}

/// A line of 60 distinct quick spans (cheap search: the sharing is tested,
/// not the optimiser).
fn line_of_60() -> Value {
    let mut v: Value = serde_json::from_str(&small_optimisation()).unwrap();
    v.as_object_mut().unwrap().remove("span");
    v["search"]["verify"] = json!(false);
    v["search"]["particles"] = json!(6);
    v["search"]["iterations"] = json!(3);
    v["spans"] = (0..60)
        .map(|i| {
            json!({
                "id": format!("S{i:02}"),
                "length_m": 150 + 5 * i,
                "tension": {"rts_percent": 18},
            })
        })
        .collect();
    v
}

/// Tasks of the database's one line that are done.
fn tasks_done(url: &str) -> u64 {
    query(url, "SELECT count(*) FROM tasks WHERE status = 'done'")[0][0]
        .as_deref()
        .unwrap_or("0")
        .parse()
        .unwrap()
}

fn wait_tasks_done(url: &str, n: u64, within: Duration) {
    let deadline = Instant::now() + within;
    while tasks_done(url) < n {
        assert!(
            Instant::now() < deadline,
            "not {n} tasks done in {within:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_60_span_line_on_3_replicas_survives_kill_9_and_a_full_restart() {
    let Some(pg) = postgres_server() else {
        eprintln!(
            "a_60_span_line_on_3_replicas_survives_kill_9_and_a_full_restart: skipped, \
             STOCKBRIDGE_TEST_POSTGRES is not set (scripts/with-postgres sets it)"
        );
        return;
    };
    let line = line_of_60();
    // The reference: the whole line in one process (the CLI).
    let dir = TempDir::new();
    let file = dir.0.join("line.json");
    std::fs::write(&file, line.to_string()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_stockbridge"))
        .args(["line", "--format", "json"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reference: Value = serde_json::from_slice(&out.stdout).unwrap();

    let db = PathBuf::from(fresh_postgres_database(&pg, "line60"));
    let url = db.to_str().unwrap().to_string();
    let mut servers = start_replicas(&db);
    let answer = servers[0].send(
        "POST",
        "/v1/lines",
        &[("content-type", "application/json")],
        Some(&line.to_string()),
    );
    assert_eq!(answer.status, 202, "{}", answer.body);
    let href = answer.header("location").unwrap().to_string();
    // One replica killed mid-line.
    wait_tasks_done(&url, 10, Duration::from_secs(600));
    servers.remove(1).kill9();
    // Then every replica killed and started again mid-line.
    wait_tasks_done(&url, 30, Duration::from_secs(600));
    for s in &mut servers {
        s.kill9();
    }
    drop(servers);
    let done_at_restart = tasks_done(&url);
    assert!(done_at_restart < 60, "the line finished before the restart");
    let servers = start_replicas(&db);
    let job = wait_finished(
        &servers[1],
        std::slice::from_ref(&href),
        1,
        Duration::from_secs(900),
    )
    .remove(0);
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["progress"]["spans"]["done"], 60, "{job}");
    assert_eq!(
        job["result"], reference,
        "the line on 3 replicas differs from one process"
    );
    for s in &servers {
        assert_eq!(s.get(&href).json()["result"], reference);
    }
    // Every span's task ended with exactly one result.
    let tasks = query(
        &url,
        "SELECT count(*), count(DISTINCT key), bool_and(status = 'done'), \
         bool_and(result IS NOT NULL), sum(attempts) FROM tasks",
    );
    let t = &tasks[0];
    assert_eq!(
        (
            t[0].as_deref(),
            t[1].as_deref(),
            t[2].as_deref(),
            t[3].as_deref()
        ),
        (Some("60"), Some("60"), Some("t"), Some("t")),
        "{t:?}"
    );
    // The job counted each task done once (a second completion of a task
    // would count it twice).
    let counted = query(&url, "SELECT tasks_done, tasks_total FROM jobs");
    assert_eq!(
        (counted[0][0].as_deref(), counted[0][1].as_deref()),
        (Some("60"), Some("60"))
    );
    // The killed replicas' running tasks were taken again: more starts than tasks.
    let starts: u64 = t[4].as_deref().unwrap_or("0").parse().unwrap();
    eprintln!("60 tasks, {starts} starts, {done_at_restart} done at the full restart");
    assert!(
        starts > 60,
        "no task a killed replica held was taken again: {starts} starts"
    );
}
