//! The synchronous routes against a real `stockbridge serve`: answers,
//! problem+json for 400/404/405/413/422 with field paths, service limits,
//! health, metrics counters, and many clients at once.

use crate::service_support::*;
use std::time::Duration;

#[test]
fn modes_answer_like_the_cli() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let answer = server.post("/v1/modes", &quick_modes_case());
    assert_eq!(answer.status, 200, "{}", answer.body);
    assert_eq!(answer.header("content-type"), Some("application/json"));
    let v = answer.json();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    assert_eq!(modes[0]["index"], 1);
    assert!(modes[0]["frequency_hz"].as_f64().unwrap() > 0.0);
    assert!(v["dofs"].as_u64().unwrap() > 0);
    assert!(v["assumptions"].is_array());
}

#[test]
fn invalid_cases_are_422_with_field_paths() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let bad = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": -5, "tension": {"rts_percent": 20}},
        "dampers": [{"damper": "thesis-4r", "end": "A", "distance_m": 1.1}]
    });
    let p = assert_problem(&server.post("/v1/modes", &bad.to_string()), 422);
    let paths = error_paths(&p);
    assert!(paths.contains(&"span.length_m"), "{p}");
    for e in p["errors"].as_array().unwrap() {
        assert!(!e["reason"].as_str().unwrap().is_empty());
    }

    let typo =
        json!({"conductor": "acsr-240-40", "span": {"lenght_m": 50, "tension": {"newtons": 1e4}}});
    let p = assert_problem(&server.post("/v1/modes", &typo.to_string()), 422);
    assert!(
        p["errors"][0]["path"]
            .as_str()
            .unwrap()
            .starts_with("span."),
        "{p}"
    );

    let p = assert_problem(
        &server.post("/v1/dampers/impedance", r#"{"damper": "no-such"}"#),
        422,
    );
    assert_eq!(p["errors"][0]["path"], "damper", "{p}");
}

#[test]
fn malformed_json_is_400_and_unknown_routes_are_404() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    assert_problem(&server.post("/v1/modes", "{\"conductor\": "), 400);
    assert_problem(
        &server.post("/v1/response?format=png", &quick_modes_case()),
        400,
    );
    assert_problem(&server.get("/v1/nothing-here"), 404);
    assert_problem(&server.get("/v1/modes"), 405);
}

#[test]
fn a_body_over_the_limit_is_413() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--max-body-bytes", "2000"]);
    let padding = " ".repeat(4000);
    let body = format!("{}{padding}", quick_modes_case());
    let p = assert_problem(&server.post("/v1/modes", &body), 413);
    assert!(p["detail"].as_str().unwrap().contains("2000"), "{p}");
    // Under the limit the same request is fine.
    assert_eq!(server.post("/v1/modes", &quick_modes_case()).status, 200);
}

#[test]
fn dampers_per_end_are_limited() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--max-dampers-per-end", "2"]);
    let damper = |d: f64| json!({"damper": "thesis-4r", "end": "A", "distance_m": d});
    let case = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 50, "tension": {"rts_percent": 20}},
        "dampers": [damper(1.0), damper(2.0), damper(3.0)]
    });
    let p = assert_problem(&server.post("/v1/modes", &case.to_string()), 422);
    assert_eq!(p["errors"][0]["path"], "dampers", "{p}");
    let search = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 50, "tension": {"rts_percent": 20}},
        "search": {"max_per_end": 3}
    });
    let p = assert_problem(&server.post("/v1/optimisations", &search.to_string()), 422);
    assert_eq!(p["errors"][0]["path"], "search.max_per_end", "{p}");
}

/// Issue 8: the service's damper limit defaulted to 6 while the optimiser
/// allows at most 4 per end; it now defaults to the optimiser's own limit.
#[test]
fn the_damper_limit_defaults_to_the_optimisers() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let damper = |d: f64| json!({"damper": "thesis-4r", "end": "B", "distance_m": d});
    let mut case = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 50, "tension": {"rts_percent": 20}},
        "modes": {"count": 3},
        "dampers": [damper(1.0), damper(2.0), damper(3.0), damper(4.0)]
    });
    assert_eq!(server.post("/v1/modes", &case.to_string()).status, 200);
    case["dampers"].as_array_mut().unwrap().push(damper(5.0));
    let p = assert_problem(&server.post("/v1/modes", &case.to_string()), 422);
    assert_eq!(p["errors"][0]["path"], "dampers", "{p}");
    assert!(
        p["errors"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("at most 4"),
        "{p}"
    );
    let mut search: Value = serde_json::from_str(&small_optimisation()).unwrap();
    search["search"]["max_per_end"] = json!(5);
    let p = assert_problem(&server.post("/v1/optimisations", &search.to_string()), 422);
    assert_eq!(p["errors"][0]["path"], "search.max_per_end", "{p}");
    assert_eq!(
        p["errors"].as_array().unwrap().len(),
        1,
        "reported once: {p}"
    );
}

#[test]
fn a_mesh_past_the_dof_limit_is_422() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let case = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 1000, "tension": {"rts_percent": 20}},
        "mesh": {"max_element_m": 0.001}
    });
    let answer = server.post("/v1/modes", &case.to_string());
    let p = assert_problem(&answer, 422);
    assert!(!p["errors"].as_array().unwrap().is_empty(), "{p}");
}

#[test]
fn impedance_curve_of_a_catalogue_damper() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let answer = server.post(
        "/v1/dampers/impedance",
        &repo_file("api/examples/impedance.json"),
    );
    assert_eq!(answer.status, 200, "{}", answer.body);
    let v = answer.json();
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 50);
    assert!(points[0]["impedance_ns_m"]["magnitude"].as_f64().unwrap() > 0.0);
    assert!(points[0]["power_w_at_0_1_m_s"].is_number());
}

#[test]
fn catalogue_lists_conductors_and_dampers() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let c = server.get("/v1/catalog/conductors");
    assert_eq!(c.status, 200);
    let ids: Vec<String> = c.json()["conductors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["id"].as_str().unwrap().to_string())
        .collect();
    assert!(ids.contains(&"acsr-240-40".to_string()), "{ids:?}");
    let d = server.get("/v1/catalog/dampers").json();
    assert!(d["dampers"]
        .as_array()
        .unwrap()
        .iter()
        .any(|x| x["id"] == "thesis-4r"));
}

#[test]
fn health_and_readiness() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let h = server.get("/healthz");
    assert_eq!((h.status, h.json()["status"].clone()), (200, json!("ok")));
    assert_eq!(server.get("/readyz").status, 200);
    // The container's HEALTHCHECK: the binary asks the server itself.
    let addr = server.base.trim_start_matches("http://");
    let ok = std::process::Command::new(env!("CARGO_BIN_EXE_stockbridge"))
        .args(["healthcheck", "--addr", addr])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn healthcheck_fails_without_a_server() {
    // Port 1 on loopback: nothing listens there.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_stockbridge"))
        .args(["healthcheck", "--addr", "127.0.0.1:1", "--timeout-s", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
}

#[test]
fn metrics_counters_move() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let ok = r#"stockbridge_http_requests_total{method="POST",route="/v1/modes",status="200"}"#;
    let bad = r#"stockbridge_http_requests_total{method="POST",route="/v1/modes",status="422"}"#;
    assert_eq!(server.metric(ok), 0.0);
    for _ in 0..3 {
        assert_eq!(server.post("/v1/modes", &quick_modes_case()).status, 200);
    }
    server.post("/v1/modes", r#"{"conductor": "acsr-240-40"}"#);
    assert_eq!(server.metric(ok), 3.0);
    assert_eq!(server.metric(bad), 1.0);
    let text = server.get("/metrics");
    assert!(text
        .header("content-type")
        .unwrap()
        .starts_with("text/plain"));
    for series in [
        "stockbridge_jobs{status=\"queued\"}",
        "stockbridge_job_queue_depth",
        "stockbridge_http_request_duration_seconds_count{method=\"POST\",route=\"/v1/modes\"}",
    ] {
        assert!(
            text.body.contains(series),
            "{series} missing:\n{}",
            text.body
        );
    }
}

#[test]
fn many_concurrent_clients_all_get_answers() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--max-pending-requests", "64"]);
    let case = quick_modes_case();
    let expected = server.post("/v1/modes", &case).json();
    let (threads, each) = (16, 8);
    std::thread::scope(|s| {
        for t in 0..threads {
            let (server, case, expected) = (&server, &case, &expected);
            s.spawn(move || {
                let agent = agent();
                for i in 0..each {
                    if (t + i) % 4 == 0 {
                        let a = send(&agent, &server.url("/v1/catalog/dampers"), "GET", &[], None);
                        assert_eq!(a.status, 200);
                    } else {
                        let a = send(
                            &agent,
                            &server.url("/v1/modes"),
                            "POST",
                            &[("content-type", "application/json")],
                            Some(case),
                        );
                        assert_eq!(a.status, 200, "{}", a.body);
                        assert_eq!(&a.json(), expected);
                    }
                }
            });
        }
    });
    let modes = server
        .metric(r#"stockbridge_http_requests_total{method="POST",route="/v1/modes",status="200"}"#);
    let catalogue = server.metric(
        r#"stockbridge_http_requests_total{method="GET",route="/v1/catalog/dampers",status="200"}"#,
    );
    assert_eq!(modes + catalogue, (threads * each + 1) as f64);
}

#[test]
fn sigterm_stops_an_idle_server_promptly() {
    let dir = TempDir::new();
    let mut server = Server::start(&dir, &[]);
    assert_eq!(server.get("/healthz").status, 200);
    assert!(
        server.terminate(Duration::from_secs(10)),
        "{:?}",
        server.log()
    );
}

#[test]
fn response_answers_json_or_svg_on_request() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = repo_file("api/examples/response.json");
    let answer = server.post("/v1/response", &body);
    assert_eq!(answer.status, 200, "{}", answer.body);
    let v = answer.json();
    assert!(!v["resonances"].as_array().unwrap().is_empty(), "{v}");
    let clamp = &v["resonances"][0]["clamps"][0];
    for field in [
        "location",
        "x_m",
        "y_b_pp_m",
        "stress_zp_pa",
        "strain_pp_ue",
        "ratio",
    ] {
        assert!(!clamp[field].is_null(), "{field} missing: {clamp}");
    }
    assert!(v["worst"]["ratio"].as_f64().unwrap() > 0.0, "{v}");
    assert!(v["assumptions"].is_array());

    let by_query = server.post("/v1/response?format=svg", &body);
    let by_accept = server.send(
        "POST",
        "/v1/response",
        &[
            ("accept", "image/svg+xml"),
            ("content-type", "application/json"),
        ],
        Some(&body),
    );
    for svg in [&by_query, &by_accept] {
        assert_eq!(svg.status, 200, "{}", svg.body);
        assert_eq!(svg.header("content-type"), Some("image/svg+xml"));
        assert!(
            svg.body.starts_with("<svg") && svg.body.contains("bare span"),
            "{}",
            svg.body
        );
    }
    assert_eq!(by_query.body, by_accept.body);
    // An explicit ?format=json wins over Accept.
    let json = server.send(
        "POST",
        "/v1/response?format=json",
        &[
            ("accept", "image/svg+xml"),
            ("content-type", "application/json"),
        ],
        Some(&body),
    );
    assert_eq!(json.header("content-type"), Some("application/json"));

    let impedance = repo_file("api/examples/impedance.json");
    let plot = server.post("/v1/dampers/impedance?format=svg", &impedance);
    assert_eq!(plot.status, 200, "{}", plot.body);
    assert_eq!(plot.header("content-type"), Some("image/svg+xml"));
    assert!(
        plot.body.starts_with("<svg") && plot.body.contains("N·s/m"),
        "{}",
        plot.body
    );
}

#[test]
fn response_draws_the_envelope_plot_on_request() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = repo_file("api/examples/response.json");
    let envelope = server.post("/v1/response?format=svg&plot=envelope", &body);
    assert_eq!(envelope.status, 200, "{}", envelope.body);
    assert_eq!(envelope.header("content-type"), Some("image/svg+xml"));
    for text in [
        "Amplitude along the span",
        "end A, from its clamp",
        "end B, from its clamp",
        "\nD1 1.10 m\n",
        "\nD2 1.10 m\n",
        "conductor acsr-240-40",
        "limit 150 µε pp",
    ] {
        assert!(envelope.body.contains(text), "missing {text:?}");
    }
    let by_accept = server.send(
        "POST",
        "/v1/response?plot=envelope",
        &[
            ("accept", "image/svg+xml"),
            ("content-type", "application/json"),
        ],
        Some(&body),
    );
    assert_eq!(by_accept.body, envelope.body);
    // The default plot is the strain plot, also when named.
    let strain = server.post("/v1/response?format=svg&plot=strain", &body);
    assert!(strain.body.contains("bare span"), "{}", strain.body);
    assert_eq!(
        strain.body,
        server.post("/v1/response?format=svg", &body).body
    );
    // JSON stays JSON whatever plot is named.
    let json = server.post("/v1/response?plot=envelope", &body);
    assert_eq!(json.header("content-type"), Some("application/json"));
    assert!(json.json()["worst"]["ratio"].is_number());

    let p = assert_problem(
        &server.post("/v1/response?format=svg&plot=envelop", &body),
        400,
    );
    let detail = p["detail"].as_str().unwrap();
    assert!(detail.contains("plot") && detail.contains("envelop"), "{p}");
    assert_problem(&server.post("/v1/response?plot=bars", &body), 400);
}

/// Issue 10 item 5: the text summary, by `?format=text` or `Accept: text/plain`;
/// the JSON lists the governing rows unless `response.detail` is `all`.
#[test]
fn response_answers_text_on_request_and_json_by_detail() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = repo_file("api/examples/response.json");
    let by_query = server.post("/v1/response?format=text", &body);
    let by_accept = server.send(
        "POST",
        "/v1/response",
        &[
            ("accept", "text/plain"),
            ("content-type", "application/json"),
        ],
        Some(&body),
    );
    for text in [&by_query, &by_accept] {
        assert_eq!(text.status, 200, "{}", text.body);
        assert_eq!(
            text.header("content-type"),
            Some("text/plain; charset=utf-8")
        );
        assert!(text.body.lines().count() <= 30, "{}", text.body);
        assert!(text.body.contains("acsr-240-40"), "{}", text.body);
        assert!(text.body.contains("EXCEEDS the limit"), "{}", text.body);
    }
    assert_eq!(by_query.body, by_accept.body);
    // ?format=json wins over Accept: text/plain.
    let json = server.send(
        "POST",
        "/v1/response?format=json",
        &[
            ("accept", "text/plain"),
            ("content-type", "application/json"),
        ],
        Some(&body),
    );
    assert_eq!(json.header("content-type"), Some("application/json"));
    let default = json.json();
    assert_eq!(default["detail"], "worst");
    let governing = default["summary"]["governing"].as_array().unwrap().len();
    assert_eq!(default["resonances"].as_array().unwrap().len(), governing);
    let worst = default["summary"]["worst"]["location"].as_str().unwrap();
    assert!(by_query.body.contains(worst), "{}", by_query.body);

    let mut all: Value = serde_json::from_str(&body).unwrap();
    all["response"] = json!({"detail": "all"});
    let answer = server.post("/v1/response", &all.to_string());
    assert_eq!(answer.status, 200, "{}", answer.body);
    let v = answer.json();
    assert_eq!(v["resonances"].as_array().unwrap().len(), 120);
    assert_eq!(v["summary"], default["summary"]);

    all["response"] = json!({"detail": "full"});
    let p = assert_problem(&server.post("/v1/response", &all.to_string()), 422);
    assert_eq!(error_paths(&p), ["response.detail"], "{p}");
    let p = assert_problem(&server.post("/v1/response?format=txt", &body), 400);
    assert!(p["detail"].as_str().unwrap().contains("\"text\""), "{p}");
}
