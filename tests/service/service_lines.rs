//! Line jobs over HTTP (issue 13 item 1): a line posted to the service
//! answers exactly what `stockbridge line` answers for the same line, as
//! JSON and as its CSV table, with per-span progress on the way; a line
//! survives the server being killed mid-line.

use crate::service_support::*;
use std::process::Command;
use std::time::Duration;

/// A line of `n` distinct quick spans (and one repeat of the first), as JSON.
fn quick_line(n: usize) -> Value {
    let mut line: Value = serde_json::from_str(&small_optimisation()).unwrap();
    line.as_object_mut().unwrap().remove("span");
    line["search"]["verify"] = json!(false);
    let mut spans: Vec<Value> = (0..n)
        .map(|i| {
            json!({
                "id": format!("T{}-T{}", i + 1, i + 2),
                "length_m": 250 + 20 * i,
                "tension": {"rts_percent": 18 + i % 3},
            })
        })
        .collect();
    let mut repeat = spans[0].clone();
    repeat["id"] = json!(format!("T{}-T{}", n + 1, n + 2));
    spans.push(repeat);
    line["spans"] = Value::Array(spans);
    line
}

/// What the CLI answers for `line` in `format`.
fn cli_line(dir: &TempDir, line: &Value, format: &str) -> String {
    let file = dir.0.join("line.json");
    std::fs::write(&file, line.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_stockbridge"))
        .args(["line", "--format", format])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn post_line(server: &Server, body: &str, content_type: &str) -> Answer {
    server.send(
        "POST",
        "/v1/lines",
        &[("content-type", content_type)],
        Some(body),
    )
}

fn finished(job: &Value) -> bool {
    ["succeeded", "failed", "cancelled"].contains(&job["status"].as_str().unwrap_or(""))
}

#[test]
fn a_line_job_answers_what_the_cli_answers_as_json_and_csv() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let line = quick_line(2);
    let a = post_line(&server, &line.to_string(), "application/json");
    assert_eq!(a.status, 202, "{}", a.body);
    let href = a.header("location").unwrap().to_string();
    let mut seen_progress = false;
    let job = server.wait_job(&href, Duration::from_secs(300), |j| {
        if let Some(spans) = j["progress"].get("spans") {
            assert_eq!(spans["total"], 3, "{j}");
            assert_eq!(spans["tasks_total"], 2, "{j}");
            seen_progress = true;
        }
        finished(j)
    });
    assert_eq!(job["status"], "succeeded", "{job}");
    assert!(seen_progress, "no per-span progress was shown: {job}");
    let cli: Value = serde_json::from_str(&cli_line(&dir, &line, "json")).unwrap();
    assert_eq!(job["result"], cli, "the service and the CLI disagree");
    let table = server.send("GET", &href, &[("accept", "text/csv")], None);
    assert_eq!(table.status, 200);
    assert!(
        table
            .header("content-type")
            .is_some_and(|t| t.starts_with("text/csv")),
        "{:?}",
        table.headers
    );
    assert_eq!(table.body, cli_line(&dir, &line, "csv"));
}

#[test]
fn a_csv_span_table_is_the_same_line_as_its_json() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1"]);
    let csv =
        "id,length_m,rts_percent,conductor\r\nA1,372,20,acsr-240-40\r\nA2,372,20,acsr-240-40\r\n";
    let a = post_line(&server, csv, "text/csv");
    assert_eq!(a.status, 202, "{}", a.body);
    let href = a.header("location").unwrap().to_string();
    let cancelled = server.delete(&href);
    assert_eq!(cancelled.status, 200, "{}", cancelled.body);
    // The same table again under one idempotency key is the same job; another
    // table under that key is refused. The stored request is the line as
    // JSON, so its JSON twin under the key is the same job too.
    let keyed = |body: &str, ct: &str| {
        server.send(
            "POST",
            "/v1/lines",
            &[("content-type", ct), ("idempotency-key", "table-7")],
            Some(body),
        )
    };
    let first = keyed(csv, "text/csv");
    assert_eq!(first.status, 202, "{}", first.body);
    let again = keyed(csv, "text/csv");
    assert_eq!(again.header("idempotent-replayed"), Some("true"));
    assert_eq!(first.json()["id"], again.json()["id"]);
    let other = keyed(
        "id,length_m,rts_percent,conductor\nA1,380,20,acsr-240-40\n",
        "text/csv",
    );
    assert_eq!(other.status, 422, "{}", other.body);
    let twin = json!({
        "spans": [
            {"id": "A1", "length_m": 372, "tension": {"rts_percent": 20}, "conductor": "acsr-240-40"},
            {"id": "A2", "length_m": 372, "tension": {"rts_percent": 20}, "conductor": "acsr-240-40"},
        ]
    });
    let as_json = keyed(&twin.to_string(), "application/json");
    assert_eq!(
        as_json.header("idempotent-replayed"),
        Some("true"),
        "{}",
        as_json.body
    );
    server.delete(first.header("location").unwrap());
}

#[test]
fn a_line_survives_its_server_killed_mid_line() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1"]);
    let line = quick_line(4);
    let a = post_line(&server, &line.to_string(), "application/json");
    assert_eq!(a.status, 202, "{}", a.body);
    let href = a.header("location").unwrap().to_string();
    let at_kill = server.wait_job(&href, Duration::from_secs(300), |j| {
        j["progress"]["spans"]["tasks_done"]
            .as_u64()
            .is_some_and(|d| d >= 1)
            || finished(j)
    });
    assert!(
        !finished(&at_kill),
        "the line ended before the kill: {at_kill}"
    );
    let server = server.restart_after_kill9();
    let job = server.wait_job(&href, Duration::from_secs(300), finished);
    assert_eq!(job["status"], "succeeded", "{job}");
    let cli: Value = serde_json::from_str(&cli_line(&dir, &line, "json")).unwrap();
    assert_eq!(
        job["result"], cli,
        "the line after a kill differs from one run"
    );
}
