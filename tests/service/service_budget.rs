//! Bounded work and memory for every request (issue 11, items 1 and 4),
//! against a real server: what the estimate says cannot be answered within
//! the budget is a 422 at once naming the field and the limit; a request
//! past its time limit is stopped, and its slot and memory come back; cheap
//! requests keep answering while heavy ones run; the extreme numbers of the
//! issue are 422 at their field.

use crate::service_support::*;
use std::time::{Duration, Instant};

/// The span of the issue: ACSR 240/40, 372 m at 20 % RTS.
fn issue_span(modes: Value) -> String {
    json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 372, "tension": {"rts_percent": 20}},
        "modes": modes
    })
    .to_string()
}

/// The server's process id: the process whose command line names its database.
fn server_pid(server: &Server) -> u32 {
    let db = server.db.to_string_lossy().to_string();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        let args: Vec<String> = cmdline
            .split(|&b| b == 0)
            .map(|a| String::from_utf8_lossy(a).to_string())
            .collect();
        if args.iter().any(|a| a == "serve") && args.contains(&db) {
            return pid;
        }
    }
    panic!("no server process for {db}");
}

/// A `/proc/PID/status` line in MB (VmRSS, VmHWM).
fn status_mb(pid: u32, key: &str) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix(key))
        .and_then(|rest| rest.trim_start_matches(':').split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {key} in {status}"));
    kb / 1024.0
}

/// The one field error of a 422, as (path, reason).
fn only_error(answer: &Answer) -> (String, String) {
    let p = assert_problem(answer, 422);
    let errors = p["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 1, "{p}");
    (
        errors[0]["path"].as_str().unwrap().to_string(),
        errors[0]["reason"].as_str().unwrap().to_string(),
    )
}

#[test]
fn a_band_to_2000_hz_is_refused_at_once_naming_modes_to_hz_and_the_limit() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let started = Instant::now();
    let answer = server.post(
        "/v1/modes",
        &issue_span(json!({"from_hz": 0, "to_hz": 2000})),
    );
    let took = started.elapsed();
    let (path, reason) = only_error(&answer);
    assert_eq!(path, "modes.to_hz");
    assert!(
        reason.contains("above the limit of 30 s per request (--max-request-work-s)"),
        "{reason}"
    );
    assert!(took < Duration::from_secs(3), "refused only after {took:?}");
}

#[test]
fn nine_thousand_modes_are_refused_naming_modes_count() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let (path, reason) = only_error(&server.post("/v1/modes", &issue_span(json!({"count": 9000}))));
    assert_eq!(path, "modes.count");
    assert!(reason.contains("9000 modes"), "{reason}");
    assert!(reason.contains("--max-request-work-s"), "{reason}");
}

#[test]
fn a_response_above_the_memory_budget_is_refused_naming_the_band_and_the_limit() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--max-request-work-s", "1000"]);
    let mut case: Value =
        serde_json::from_str(&repo_file("examples/acsr-240-40-372m.json")).unwrap();
    case["wind"]["speed_m_s"] = json!([1, 30]);
    case["response"] = json!({"model": "modal"});
    let (path, reason) = only_error(&server.post("/v1/response", &case.to_string()));
    assert_eq!(path, "wind.speed_m_s");
    assert!(
        reason.contains("above the limit of 512 MB per request (--max-request-memory-mb)"),
        "{reason}"
    );
    // A smaller limit refuses even a small case, at its own field.
    let small = Server::start(&TempDir::new(), &["--max-request-memory-mb", "1"]);
    let (path, reason) = only_error(&small.post("/v1/modes", &quick_modes_case()));
    assert_eq!(path, "modes.count");
    assert!(reason.contains("limit of 1 MB"), "{reason}");
}

#[test]
fn an_optimisation_above_the_memory_budget_is_refused_at_submission() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--max-request-memory-mb", "1"]);
    let answer = server.post("/v1/optimisations", &small_optimisation());
    let (path, reason) = only_error(&answer);
    assert_eq!(path, "wind.speed_m_s");
    assert!(reason.contains("--max-request-memory-mb"), "{reason}");
    assert!(server.get("/v1/optimisations").json()["jobs"]
        .as_array()
        .is_some_and(Vec::is_empty));
}

/// Polls `computations_in_flight` until it is 0; how long that took.
fn until_idle(server: &Server, within: Duration) -> Duration {
    let started = Instant::now();
    while server.metric("stockbridge_computations_in_flight") > 0.0 {
        assert!(
            started.elapsed() < within,
            "a computation still holds its slot after {within:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    started.elapsed()
}

#[test]
fn a_request_past_its_time_limit_is_stopped_and_its_slot_and_memory_come_back() {
    let dir = TempDir::new();
    // One heavy slot, a 2 s limit, and no work limit in the way.
    let server = Server::start(
        &dir,
        &[
            "--request-timeout-s",
            "2",
            "--max-request-work-s",
            "1000",
            "--max-pending-requests",
            "2",
        ],
    );
    let pid = server_pid(&server);
    let idle_mb = status_mb(pid, "VmRSS");
    // ~8 s of damped modes holding ~250 MB of shapes when done.
    let mut heavy: Value =
        serde_json::from_str(&repo_file("examples/acsr-240-40-372m.json")).unwrap();
    heavy["wind"]["speed_m_s"] = json!([1, 15]);
    heavy["response"] = json!({"model": "modal"});
    let heavy = heavy.to_string();
    let started = Instant::now();
    let p = assert_problem(&server.post("/v1/response", &heavy), 503);
    assert_eq!(p["type"], "urn:stockbridge:problem:timeout", "{p}");
    assert!(started.elapsed() < Duration::from_secs(5));
    let grown_mb = status_mb(pid, "VmRSS") - idle_mb;
    let freed_after = until_idle(&server, Duration::from_secs(2));
    // The slot is free again: the next heavy request is admitted (and times
    // out too), not refused as overloaded; a cheap one is answered.
    let p = assert_problem(&server.post("/v1/response", &heavy), 503);
    assert_eq!(p["type"], "urn:stockbridge:problem:timeout", "{p}");
    until_idle(&server, Duration::from_secs(2));
    assert_eq!(server.post("/v1/modes", &quick_modes_case()).status, 200);
    let after_mb = status_mb(pid, "VmRSS") - idle_mb;
    eprintln!(
        "stopped {freed_after:?} after its 503; RSS over idle: {grown_mb:.0} MB at the 503, \
         {after_mb:.0} MB once stopped (peak {:.0} MB)",
        status_mb(pid, "VmHWM")
    );
    assert!(
        grown_mb > 20.0,
        "the computation held only {grown_mb:.0} MB"
    );
    assert!(
        after_mb < 0.5 * grown_mb,
        "{after_mb:.0} MB still held of {grown_mb:.0} MB"
    );
}

#[test]
fn cheap_requests_stay_fast_beside_four_heavy_ones() {
    let dir = TempDir::new();
    let server = Server::start(
        &dir,
        &["--request-timeout-s", "120", "--max-request-work-s", "1000"],
    );
    // Each ~1.6 s of eigen-solve alone (estimated heavy, within budget).
    let heavy = issue_span(json!({"from_hz": 0, "to_hz": 100}));
    let window = Duration::from_secs(6);
    let started = Instant::now();
    let heavy_answers: Vec<_> = (0..4)
        .map(|_| {
            let (url, body) = (server.url("/v1/modes"), heavy.clone());
            std::thread::spawn(move || {
                let agent = agent();
                let mut statuses = Vec::new();
                while started.elapsed() < window {
                    let headers = [("content-type", "application/json")];
                    statuses.push(send(&agent, &url, "POST", &headers, Some(&body)).status);
                }
                statuses
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let cheap = quick_modes_case();
    let mut latencies = Vec::new();
    while started.elapsed() < window {
        let t = Instant::now();
        let answer = server.post("/v1/modes", &cheap);
        latencies.push(t.elapsed());
        assert_eq!(answer.status, 200, "{}", answer.body);
    }
    for handle in heavy_answers {
        let statuses = handle.join().unwrap();
        assert!(
            !statuses.is_empty() && statuses.iter().all(|&s| s == 200),
            "{statuses:?}"
        );
    }
    latencies.sort();
    let p99 = latencies[(latencies.len() * 99).div_ceil(100) - 1];
    eprintln!(
        "{} cheap /v1/modes beside 4 heavy: median {:?}, p99 {p99:?}, max {:?}",
        latencies.len(),
        latencies[latencies.len() / 2],
        latencies[latencies.len() - 1]
    );
    assert!(
        latencies.len() >= 20,
        "only {} cheap answers",
        latencies.len()
    );
    assert!(p99 < Duration::from_secs(1), "p99 {p99:?}");
}

/// The seven inputs of issue 11 item 4 that were answered 500: route, body,
/// and the field the 422 must name.
fn issue_11_inputs() -> Vec<(&'static str, Value, &'static str)> {
    let base = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 372, "tension": {"rts_percent": 20}},
        "dampers": [{"damper": "thesis-4r", "end": "A", "distance_m": 1.1}]
    });
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        edit(&mut v);
        v
    };
    let arm_ei = |ei: f64, model: &str| {
        with(&|v| {
            v["dampers"][0]["damper"] = json!({
                "clamp_height_m": 0.05, "clamp_mass_kg": 0.0, "clamp_inertia_kg_m2": 0.0,
                "arms": [
                    {"name": "right", "length_m": 0.15, "ei_nm2": ei, "mass_kg_m": 0.498,
                     "counterweight_kg": 0.856, "inertia_kg_m2": 0.001814},
                    {"name": "left", "length_m": 0.2, "ei_nm2": 3.19, "mass_kg_m": 0.498,
                     "counterweight_kg": 1.5, "inertia_kg_m2": 0.00741}
                ]
            });
            v["response"] = json!({"model": model});
        })
    };
    let arm = "dampers[0].damper.arms[0].ei_nm2";
    vec![
        (
            "/v1/modes",
            with(&|v| v["modes"] = json!({"from_hz": 0, "to_hz": 1e308})),
            "modes.to_hz",
        ),
        (
            "/v1/response",
            with(&|v| v["span"]["tension"] = json!({"newtons": 0})),
            "span.tension.newtons",
        ),
        (
            "/v1/response",
            with(&|v| v["wind"] = json!({"speed_m_s": [1e-300, 1e-299]})),
            "wind.speed_m_s",
        ),
        (
            "/v1/modes",
            with(&|v| {
                v["conductor"] =
                    json!({"mass_kg_m": 1e-300, "ei_min_nm2": 1e300, "diameter_m": 0.0219})
            }),
            "conductor.mass_kg_m",
        ),
        ("/v1/modes", arm_ei(1e-300, "travelling_wave"), arm),
        ("/v1/response", arm_ei(1e300, "travelling_wave"), arm),
        ("/v1/response", arm_ei(1e300, "modal"), arm),
    ]
}

#[test]
fn the_seven_inputs_of_issue_11_and_other_extremes_are_422_at_their_field() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    for (route, body, field) in issue_11_inputs() {
        let p = assert_problem(&server.post(route, &body.to_string()), 422);
        assert!(error_paths(&p).contains(&field), "{route} {body}: {p}");
    }
    let extremes = [
        (
            "/v1/dampers/impedance",
            json!({"damper": "thesis-4r", "from_hz": 5e-324, "to_hz": 100}),
            "from_hz",
        ),
        (
            "/v1/response",
            json!({"conductor": "acsr-240-40", "span": {"length_m": 1e300, "tension": {"rts_percent": 20}}}),
            "span.length_m",
        ),
        (
            "/v1/response",
            json!({"conductor": "acsr-240-40", "span": {"length_m": 372, "tension": {"rts_percent": 20}},
                   "self_damping": {"k": 1e300}}),
            "self_damping.k",
        ),
    ];
    for (route, body, field) in extremes {
        let p = assert_problem(&server.post(route, &body.to_string()), 422);
        assert!(error_paths(&p).contains(&field), "{route} {body}: {p}");
    }
}
