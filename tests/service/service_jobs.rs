//! Optimisation jobs against a real server: submit (202 + Location, row
//! committed first), poll, list with paging, idempotency keys, 404/409/422,
//! the bounded queue (429 + Retry-After), cancellation, the job time limit,
//! and survival of `kill -9`.

use crate::service_support::*;
use std::time::Duration;

fn submitted(server: &Server, body: &str) -> (String, Value) {
    let a = submit(server, body, &[]);
    assert_eq!(a.status, 202, "{}", a.body);
    let location = a.header("location").expect("Location").to_string();
    let job = a.json();
    assert_eq!(job["href"], location.as_str());
    (location, job)
}

fn finished(job: &Value) -> bool {
    ["succeeded", "failed", "cancelled"].contains(&job["status"].as_str().unwrap())
}

/// Drop fields that honestly differ between two runs (timings).
fn without_timings(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| {
                    !(k.contains("elapsed") || k.contains("duration") || k.ends_with("time_s"))
                })
                .map(|(k, v)| (k.clone(), without_timings(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_timings).collect()),
        other => other.clone(),
    }
}

#[test]
fn a_submission_is_stored_before_the_202() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let (location, job) = submitted(&server, &small_optimisation());
    assert!(location.starts_with("/v1/optimisations/"));
    assert!(["queued", "running", "succeeded", "failed"].contains(&job["status"].as_str().unwrap()));
    assert!(job["created_at"].as_str().unwrap().ends_with('Z'));
    // The row is visible at once, and stays after the job ends.
    let polled = server.get(&location);
    assert_eq!(polled.status, 200);
    assert_eq!(polled.json()["id"], job["id"]);
    let done = server.wait_job(&location, Duration::from_secs(120), finished);
    assert!(done["finished_at"].is_string(), "{done}");
}

#[test]
fn an_invalid_optimisation_is_422_not_a_failed_job() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let mut bad: Value = serde_json::from_str(&small_optimisation()).unwrap();
    bad["span"]["length_m"] = json!(0);
    let p = assert_problem(&submit(&server, &bad.to_string(), &[]), 422);
    assert_eq!(p["errors"][0]["path"], "span.length_m", "{p}");
    let mut bad_search: Value = serde_json::from_str(&small_optimisation()).unwrap();
    bad_search["search"]["distance_m"] = json!([5, 1]);
    bad_search["search"]["max_per_end"] = json!(-1);
    let p = assert_problem(&submit(&server, &bad_search.to_string(), &[]), 422);
    let path = p["errors"][0]["path"].as_str().unwrap();
    assert!(path.starts_with("search."), "{p}");
    assert_problem(&submit(&server, "[1, 2", &[]), 400);
    let list = server.get("/v1/optimisations").json();
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0, "{list}");
}

/// Issue 8: a conductor without a diameter, tensioned in newtons, was
/// accepted (202) and the job then failed on `conductor.diameter_m`, while
/// `POST /v1/response` refused the same case with 422. Submission now runs
/// the optimisation's own preparation, so it is refused at once, with the
/// same errors the response route gives, and no job is stored.
#[test]
fn a_barbieri_cable_in_newtons_is_422_at_submission_not_a_failed_job() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let case = json!({
        "conductor": "barbieri-test-cable",
        "span": {"length_m": 30, "tension": {"newtons": 10000}},
        "wind": {"speed_m_s": [1, 7]},
        "limit": {"strain_pp_ue": 150},
        "search": {"max_per_end": 1, "seed": 1}
    })
    .to_string();
    let p = assert_problem(&submit(&server, &case, &[]), 422);
    let paths = error_paths(&p);
    assert!(paths.contains(&"conductor.diameter_m"), "{p}");
    let response = assert_problem(&server.post("/v1/response", &case), 422);
    assert_eq!(p["errors"], response["errors"], "one validation path");
    let list = server.get("/v1/optimisations").json();
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0, "{list}");
}

#[test]
fn the_same_idempotency_key_gives_the_same_job() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = small_optimisation();
    let first = submit(&server, &body, &[("idempotency-key", "line-42-span-7")]);
    assert_eq!(first.status, 202, "{}", first.body);
    // Same body, spelt differently (as JSON it is equal).
    let respelt = serde_json::to_string_pretty(&first_request(&body)).unwrap();
    let again = submit(&server, &respelt, &[("idempotency-key", "line-42-span-7")]);
    assert_eq!(again.status, 202, "{}", again.body);
    assert_eq!(again.json()["id"], first.json()["id"]);
    assert_eq!(again.header("location"), first.header("location"));
    assert_eq!(again.header("idempotent-replayed"), Some("true"));

    let mut other = first_request(&body);
    other["span"]["length_m"] = json!(300);
    let p = assert_problem(
        &submit(
            &server,
            &other.to_string(),
            &[("idempotency-key", "line-42-span-7")],
        ),
        422,
    );
    assert_eq!(p["errors"][0]["path"], "Idempotency-Key", "{p}");
    // Without a key, the same body is a new job.
    let fresh = submit(&server, &body, &[]);
    assert_ne!(fresh.json()["id"], first.json()["id"]);
    assert_eq!(
        server.get("/v1/optimisations").json()["jobs"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
}

fn first_request(body: &str) -> Value {
    serde_json::from_str(body).unwrap()
}

#[test]
fn unknown_jobs_are_404_and_finished_jobs_cannot_be_cancelled() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    assert_problem(&server.get("/v1/optimisations/no-such-job"), 404);
    assert_problem(&server.delete("/v1/optimisations/no-such-job"), 404);
    let (location, _) = submitted(&server, &small_optimisation());
    let done = server.wait_job(&location, Duration::from_secs(120), finished);
    let p = assert_problem(&server.delete(&location), 409);
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains(done["status"].as_str().unwrap()),
        "{p}"
    );
}

#[test]
fn the_list_pages_newest_first_and_filters_by_status() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let mut ids = Vec::new();
    for _ in 0..5 {
        let (_, job) = submitted(&server, &small_optimisation());
        ids.push(job["id"].as_str().unwrap().to_string());
    }
    ids.reverse();
    let mut seen = Vec::new();
    let mut path = "/v1/optimisations?limit=2".to_string();
    loop {
        let page = server.get(&path);
        assert_eq!(page.status, 200, "{}", page.body);
        let page = page.json();
        let jobs = page["jobs"].as_array().unwrap();
        assert!(jobs.len() <= 2);
        assert!(
            jobs.iter().all(|j| j.get("result").is_none()),
            "lists carry no results"
        );
        seen.extend(jobs.iter().map(|j| j["id"].as_str().unwrap().to_string()));
        match page["next_cursor"].as_str() {
            Some(c) => path = format!("/v1/optimisations?limit=2&cursor={c}"),
            None => break,
        }
    }
    assert_eq!(seen, ids);
    for j in &ids {
        server.wait_job(
            &format!("/v1/optimisations/{j}"),
            Duration::from_secs(300),
            finished,
        );
    }
    let queued = server.get("/v1/optimisations?status=queued").json();
    assert_eq!(queued["jobs"].as_array().unwrap().len(), 0, "{queued}");
    assert_problem(&server.get("/v1/optimisations?status=done"), 400);
    assert_problem(&server.get("/v1/optimisations?limit=0"), 400);
    assert_problem(&server.get("/v1/optimisations?cursor=abc"), 400);
}

#[test]
fn a_job_runs_to_success_with_progress_and_result() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let (location, _) = submitted(&server, &small_optimisation());
    let mut statuses = Vec::new();
    let done = server.wait_job(&location, Duration::from_secs(120), |job| {
        let s = job["status"].as_str().unwrap().to_string();
        if statuses.last() != Some(&s) {
            statuses.push(s);
        }
        if let Some(f) = job["progress"]["fraction"].as_f64() {
            assert!((0.0..=1.0).contains(&f), "{job}");
        }
        finished(job)
    });
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(statuses.last().unwrap(), "succeeded");
    assert_eq!(done["progress"]["fraction"], 1.0, "{done}");
    let result = &done["result"];
    assert!(result["best"]["worst_ratio"].is_number(), "{result}");
    assert!(result["best"]["dampers"].is_array(), "{result}");
    let verdict = result["verdict"].as_str().unwrap();
    assert_eq!(
        verdict == "recommended",
        result["recommended"].is_object(),
        "{result}"
    );
    assert!(done["progress"]["phase"].is_string(), "{done}");
    // The same answer as one screen of text, by Accept or by query.
    let text = server.send("GET", &location, &[("accept", "text/plain")], None);
    assert_eq!(text.status, 200, "{}", text.body);
    assert_eq!(
        text.header("content-type"),
        Some("text/plain; charset=utf-8")
    );
    assert!(text.body.starts_with("Damper design:"), "{}", text.body);
    assert!(text.body.lines().count() <= 32, "{}", text.body);
    assert_eq!(
        server.get(&format!("{location}?format=text")).body,
        text.body
    );
    assert!(
        !result["by_count"].as_array().unwrap().is_empty(),
        "{result}"
    );
    assert!(result["baselines"].is_array(), "{result}");
    assert!(result["evaluations"].as_u64().unwrap() > 0, "{result}");
    assert_eq!(done["attempts"], 1);
    let succeeded = r#"stockbridge_jobs{status="succeeded"}"#;
    assert_eq!(server.metric(succeeded), 1.0);
}

#[test]
fn a_full_queue_is_429_and_cancel_works_queued_and_running() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1", "--queue", "1"]);
    let heavy = heavy_optimisation();
    let (running, _) = submitted(&server, &heavy);
    server.wait_job(&running, Duration::from_secs(60), |j| {
        j["status"] != "queued"
    });
    let (queued, job) = submitted(&server, &heavy);
    assert_eq!(job["status"], "queued");
    let full = submit(&server, &heavy, &[]);
    let p = assert_problem(&full, 429);
    assert!(
        full.header("retry-after").unwrap().parse::<u64>().unwrap() > 0,
        "{p}"
    );
    assert_eq!(server.metric("stockbridge_job_queue_depth"), 1.0);
    assert_eq!(
        server.get("/v1/optimisations").json()["jobs"]
            .as_array()
            .unwrap()
            .len(),
        2,
        "a refused job leaves no row"
    );

    // Cancel the queued one: it never starts.
    let c = server.delete(&queued);
    assert_eq!(c.status, 200, "{}", c.body);
    assert_eq!(c.json()["status"], "cancelled");
    // Cancel the running one: it stops, and stays cancelled.
    let c = server.delete(&running);
    assert_eq!(c.status, 200, "{}", c.body);
    assert_eq!(c.json()["status"], "cancelled");
    std::thread::sleep(Duration::from_millis(500));
    for href in [&queued, &running] {
        let j = server.get(href).json();
        assert_eq!(j["status"], "cancelled", "{j}");
        assert!(j.get("result").is_none(), "{j}");
    }
    assert_problem(&server.delete(&running), 409);
    // Once the optimiser notices the cancel, the worker is free, the
    // cancelled queued job gives back its slot, and a new job runs.
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let next = loop {
        let a = submit(&server, &small_optimisation(), &[]);
        if a.status == 202 {
            break a.header("location").unwrap().to_string();
        }
        assert_eq!(a.status, 429, "{}", a.body);
        assert!(
            std::time::Instant::now() < deadline,
            "the cancelled job never stopped"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let done = server.wait_job(&next, Duration::from_secs(120), finished);
    assert_eq!(done["status"], "succeeded", "{done}");
    let queued_job = server.get(&queued).json();
    assert!(queued_job["started_at"].is_null(), "{queued_job}");
}

#[test]
fn a_job_past_its_time_limit_fails() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--job-timeout-s", "0.3"]);
    let (location, _) = submitted(&server, &heavy_optimisation());
    let done = server.wait_job(&location, Duration::from_secs(30), finished);
    assert_eq!(done["status"], "failed", "{done}");
    let message = done["error"]["message"].as_str().unwrap();
    assert!(message.contains("time limit"), "{done}");
}

#[test]
fn a_job_survives_kill_9_with_the_same_result() {
    let body = heavy_optimisation();
    // The reference: an uninterrupted run.
    let reference_dir = TempDir::new();
    let reference = Server::start(&reference_dir, &["--workers", "1"]);
    let (href, _) = submitted(&reference, &body);
    let uninterrupted = reference.wait_job(&href, Duration::from_secs(300), finished);
    assert_eq!(uninterrupted["status"], "succeeded", "{uninterrupted}");
    drop(reference);

    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1"]);
    let (href, _) = submitted(&server, &body);
    let caught = server.wait_job(&href, Duration::from_secs(60), |j| j["status"] != "queued");
    assert_eq!(
        caught["status"], "running",
        "the job ended before it could be killed: {caught}"
    );
    let server = server.restart_after_kill9();
    let resumed = server.wait_job(&href, Duration::from_secs(300), finished);
    assert_eq!(resumed["status"], "succeeded", "{resumed}");
    assert_eq!(resumed["attempts"], 2, "{resumed}");
    assert_eq!(
        without_timings(&resumed["result"]),
        without_timings(&uninterrupted["result"])
    );
}

#[test]
fn a_queued_job_survives_kill_9() {
    // Killed right after the 202, the job is queued, running or finished;
    // after a restart it must still exist and reach a final status.
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1"]);
    let (href, job) = submitted(&server, &small_optimisation());
    let server = server.restart_after_kill9();
    let after = server.wait_job(&href, Duration::from_secs(300), finished);
    assert_eq!(after["id"], job["id"]);
}

#[test]
fn a_succeeded_job_answers_its_bar_chart_as_svg() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    assert_problem(&server.get("/v1/optimisations/no-such-job?format=svg"), 404);
    // A job cancelled before it finished has no result to draw.
    let (cancelled, _) = submitted(&server, &small_optimisation());
    let c = server.delete(&cancelled);
    assert_eq!(c.status, 200, "{}", c.body);
    let p = assert_problem(&server.get(&format!("{cancelled}?format=svg")), 409);
    assert!(p["detail"].as_str().unwrap().contains("cancelled"), "{p}");

    let (href, _) = submitted(&server, &small_optimisation());
    let done = server.wait_job(&href, Duration::from_secs(120), finished);
    assert_eq!(done["status"], "succeeded", "{done}");
    let chart = server.get(&format!("{href}?format=svg"));
    assert_eq!(chart.status, 200, "{}", chart.body);
    assert_eq!(chart.header("content-type"), Some("image/svg+xml"));
    assert!(chart.body.starts_with("<svg"), "{}", chart.body);
    for text in [
        "optimised, 0 + 0 dampers",
        "optimised, 1 + 1 dampers",
        "within the margin",
        "over the limit",
        "conductor acsr-240-40",
        "limit 150 µε pp",
    ] {
        assert!(chart.body.contains(text), "missing {text:?}");
    }
    let by_accept = server.send("GET", &href, &[("accept", "image/svg+xml")], None);
    assert_eq!(by_accept.body, chart.body);
    // JSON by default, and when forced over Accept.
    let json = server.send(
        "GET",
        &format!("{href}?format=json"),
        &[("accept", "image/svg+xml")],
        None,
    );
    assert_eq!(json.header("content-type"), Some("application/json"));
    assert_eq!(json.json()["status"], "succeeded");
    assert_problem(&server.get(&format!("{href}?format=png")), 400);
}

/// Issue 10: a cancelled job keeps its best verified design so far in its
/// progress (the outcome is discarded, the design found is not).
#[test]
fn a_cancelled_job_keeps_its_best_verified_design() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let (location, _) = submitted(&server, &heavy_optimisation());
    let seen = server.wait_job(&location, Duration::from_secs(120), |j| {
        j["progress"]["best"]["per_end"] == json!([1, 1]) || finished(j)
    });
    assert_eq!(seen["status"], "running", "{seen}");
    let c = server.delete(&location);
    assert_eq!(c.status, 200, "{}", c.body);
    std::thread::sleep(Duration::from_millis(1500));
    let j = server.get(&location).json();
    assert_eq!(j["status"], "cancelled", "{j}");
    let best = &j["progress"]["best"];
    assert!(best["worst_ratio"].is_number(), "{j}");
    assert!(!best["dampers"].as_array().unwrap().is_empty(), "{j}");
    assert_eq!(j["progress"]["best_ratio"], best["worst_ratio"], "{j}");
}
