//! Hostile clients against the real binary on a loopback port: slow and
//! hoarding connections, floods of odd methods, malformed and oversized
//! input. Each test reproduces one defect found by a review of the service
//! (they hung, grew without bound or leaked backend text before), with short
//! limits so every test finishes in seconds.

use super::service_support::*;
use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

const SHORT: [&str; 6] = [
    "--header-read-timeout-s",
    "1",
    "--body-read-timeout-s",
    "1",
    "--idle-timeout-s",
    "1",
];

fn connect(server: &Server) -> TcpStream {
    let addr = server.base.trim_start_matches("http://");
    let stream = TcpStream::connect(addr).expect("connecting");
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    stream
}

/// Read until the server closes the connection; what it sent and how long
/// that took. Panics if it is still open after the read timeout.
fn read_until_closed(stream: &mut TcpStream) -> (String, Duration) {
    let started = Instant::now();
    let mut got = Vec::new();
    let mut buf = [0u8; 64 * 1024];
    loop {
        match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == ErrorKind::ConnectionReset => break,
            Err(e) => panic!(
                "the server kept the connection open ({e}) after {:?}; got {} bytes",
                started.elapsed(),
                got.len()
            ),
        }
    }
    (
        String::from_utf8_lossy(&got).into_owned(),
        started.elapsed(),
    )
}

/// Read one HTTP/1.1 answer with a `Content-Length` body; its status.
fn read_answer(reader: &mut impl std::io::BufRead) -> u16 {
    let mut line = String::new();
    reader.read_line(&mut line).unwrap();
    let status = line
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut length = 0usize;
    loop {
        let mut header = String::new();
        reader.read_line(&mut header).unwrap();
        if header.trim().is_empty() {
            break;
        }
        if let Some((name, value)) = header.split_once(':') {
            if name.eq_ignore_ascii_case("content-length") {
                length = value.trim().parse().unwrap();
            }
        }
    }
    let mut body = vec![0u8; length];
    reader.read_exact(&mut body).unwrap();
    status
}

#[test]
fn a_connection_that_sends_nothing_is_closed_at_the_header_timeout() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &SHORT);
    let mut silent = connect(&server);
    let (sent, after) = read_until_closed(&mut silent);
    assert!(after < Duration::from_secs(4), "{after:?}");
    assert!(!sent.contains("200 OK"), "{sent}");
}

#[test]
fn headers_sent_a_byte_at_a_time_are_cut_off_at_the_header_timeout() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &SHORT);
    let mut slow = connect(&server);
    let started = Instant::now();
    let request =
        b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Padding: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\r\n\r\n";
    let mut closed = false;
    for byte in request {
        if slow.write_all(&[*byte]).is_err() {
            closed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    // 70 bytes at 10 per second would take 7 s; the server stops at about 1 s.
    let (sent, _) = read_until_closed(&mut slow);
    assert!(closed || !sent.contains("200 OK"), "{sent}");
    assert!(started.elapsed() < Duration::from_secs(9));
}

#[test]
fn an_idle_keep_alive_connection_is_closed_at_the_header_timeout() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &SHORT);
    let mut client = connect(&server);
    client
        .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        .unwrap();
    let (sent, after) = read_until_closed(&mut client);
    assert!(sent.starts_with("HTTP/1.1 200"), "{sent}");
    assert!(after < Duration::from_secs(4), "{after:?}");
}

#[test]
fn a_body_that_stops_coming_is_answered_408_at_the_body_timeout() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &SHORT);
    let mut client = connect(&server);
    client
        .write_all(
            b"POST /v1/modes HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\
              Content-Length: 100\r\n\r\n{\"conduc",
        )
        .unwrap();
    let (sent, after) = read_until_closed(&mut client);
    assert!(sent.starts_with("HTTP/1.1 408"), "{sent}");
    assert!(sent.contains("application/problem+json"), "{sent}");
    assert!(sent.contains("body-timeout"), "{sent}");
    assert!(after < Duration::from_secs(4), "{after:?}");
}

#[test]
fn a_declared_length_past_the_limit_is_413_at_once() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let mut client = connect(&server);
    client
        .write_all(
            b"POST /v1/modes HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\
              Content-Length: 1000000000\r\n\r\n{}",
        )
        .unwrap();
    let mut buf = [0u8; 4096];
    let started = Instant::now();
    let n = client.read(&mut buf).expect("an answer, not a wait");
    let answer = String::from_utf8_lossy(&buf[..n]);
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer}");
    assert!(started.elapsed() < Duration::from_secs(2));
}

#[test]
fn a_client_that_stops_reading_is_dropped_at_the_idle_timeout() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &SHORT);
    let one = server.get("/openapi.json").body.len();
    let mut client = connect(&server);
    // Many pipelined requests whose answers fill every buffer between us.
    let requests = "GET /openapi.json HTTP/1.1\r\nHost: x\r\n\r\n".repeat(400);
    client.write_all(requests.as_bytes()).unwrap();
    std::thread::sleep(Duration::from_secs(4));
    let (sent, _) = read_until_closed(&mut client);
    assert!(
        sent.len() < 400 * one,
        "all {} answers were sent: no write ever stalled",
        400
    );
}

#[test]
fn past_the_connection_cap_new_connections_get_503_and_health_recovers() {
    let dir = TempDir::new();
    let server = Server::start(
        &dir,
        &["--max-connections", "20", "--header-read-timeout-s", "2"],
    );
    let held: Vec<TcpStream> = (0..20).map(|_| connect(&server)).collect();
    std::thread::sleep(Duration::from_millis(200));
    let started = Instant::now();
    let refused = server.get("/healthz");
    assert!(started.elapsed() < Duration::from_secs(1));
    let p = assert_problem(&refused, 503);
    assert_eq!(p["type"], "urn:stockbridge:problem:too-many-connections");
    // The held connections send nothing: the header timeout frees their slots.
    std::thread::sleep(Duration::from_secs(3));
    assert_eq!(server.get("/healthz").status, 200);
    drop(held);
}

#[test]
fn three_hundred_held_connections_under_a_256_descriptor_limit_leave_health_answering() {
    let dir = TempDir::new();
    let server = Server::start_with_open_file_limit(&dir, 256, &["--header-read-timeout-s", "2"]);
    // The cap applied is logged just after the listening line.
    let deadline = Instant::now() + Duration::from_secs(5);
    let applied = loop {
        if let Some(line) = server.log().iter().find(|l| l.contains("max_connections")) {
            break line.clone();
        }
        assert!(Instant::now() < deadline, "{:?}", server.log());
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(applied.contains("max_connections=192"), "{applied}");
    let held: Vec<TcpStream> = (0..300)
        .filter_map(|_| {
            let addr = server.base.trim_start_matches("http://");
            TcpStream::connect(addr).ok()
        })
        .collect();
    assert!(held.len() >= 192);
    let started = Instant::now();
    let answer = server.get("/healthz");
    assert!(matches!(answer.status, 200 | 503), "{answer:?}");
    assert!(started.elapsed() < Duration::from_secs(3));
    std::thread::sleep(Duration::from_secs(3));
    assert_eq!(server.get("/healthz").status, 200);
    drop(held);
}

#[test]
fn ten_thousand_distinct_methods_leave_metrics_small() {
    let dir = TempDir::new();
    let server = Server::start_on(
        &dir.0.join("jobs.sqlite"),
        &[],
        &[("STOCKBRIDGE_TOKEN", "secret")],
    );
    // ureq refuses methods HTTP does not define; speak HTTP/1.1 by hand.
    let mut client = connect(&server);
    client.set_nodelay(true).unwrap();
    let mut reader = std::io::BufReader::new(client.try_clone().unwrap());
    for i in 0..10_000 {
        let method = format!("M{i:05}{}", "X".repeat(100));
        let request = format!("{method} /v1/modes HTTP/1.1\r\nHost: x\r\n\r\n");
        client.write_all(request.as_bytes()).unwrap();
        let status = read_answer(&mut reader);
        assert!(matches!(status, 401 | 405), "{method}: {status}");
    }
    let agent = agent();
    let metrics = send(
        &agent,
        &server.url("/metrics"),
        "GET",
        &[("authorization", "Bearer secret")],
        None,
    );
    assert_eq!(metrics.status, 200);
    assert!(metrics.body.len() < 20_000, "{} bytes", metrics.body.len());
    assert!(
        metrics.body.contains("method=\"other\""),
        "{}",
        metrics.body
    );
    assert!(!metrics.body.contains("M00001"));
}

#[test]
fn a_path_that_is_not_utf8_is_a_problem_400_with_a_request_id() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let answer = server.get("/v1/optimisations/%C0%AF");
    let p = assert_problem(&answer, 400);
    assert!(p["request_id"].is_string(), "{p}");
    assert_eq!(answer.header("x-request-id"), p["request_id"].as_str());
}

#[test]
fn a_repeated_key_is_400_naming_it() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = r#"{"conductor":"acsr-240-40","span":{"length_m":50,"length_m":372,"tension":{"rts_percent":20}}}"#;
    let p = assert_problem(&server.post("/v1/modes", body), 400);
    assert!(
        p["detail"].as_str().unwrap().contains("span.length_m"),
        "{p}"
    );
}

#[test]
fn a_body_not_declared_json_is_415() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let body = quick_modes_case();
    for headers in [
        vec![],
        vec![("content-type", "text/plain")],
        vec![("content-type", "application/x-www-form-urlencoded")],
    ] {
        let a = server.send("POST", "/v1/modes", &headers, Some(&body));
        let p = assert_problem(&a, 415);
        assert!(
            p["detail"].as_str().unwrap().contains("application/json"),
            "{p}"
        );
    }
    let ok = server.send(
        "POST",
        "/v1/modes",
        &[("content-type", "application/json; charset=utf-8")],
        Some(&body),
    );
    assert_eq!(ok.status, 200, "{}", ok.body);
}

#[test]
fn a_long_input_is_echoed_clipped() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let name = "z".repeat(60_000);
    let body = format!(
        r#"{{"conductor":"{name}","span":{{"length_m":372,"tension":{{"rts_percent":20}}}}}}"#
    );
    let answer = server.post("/v1/modes", &body);
    let p = assert_problem(&answer, 422);
    assert!(answer.body.len() < 4_000, "{} bytes", answer.body.len());
    let reason = p["errors"][0]["reason"].as_str().unwrap();
    assert!(reason.ends_with('…'), "{reason}");
}

#[test]
fn a_locked_store_answers_in_our_words_and_logs_the_backend_text() {
    if sqlite_only("a_locked_store_answers_in_our_words_and_logs_the_backend_text") {
        return;
    }
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    // In WAL mode readers go on under an exclusive lock; a submission must write.
    let holder = rusqlite::Connection::open(&server.db).unwrap();
    holder.execute_batch("BEGIN EXCLUSIVE").unwrap();
    let answer = server.send(
        "POST",
        "/v1/optimisations",
        &[
            ("content-type", "application/json"),
            ("x-request-id", "locked-1"),
        ],
        Some(&small_optimisation()),
    );
    holder.execute_batch("COMMIT").unwrap();
    let p = assert_problem(&answer, 503);
    assert_eq!(p["request_id"], "locked-1");
    let detail = p["detail"].as_str().unwrap();
    assert!(
        !detail.contains("database") && !detail.contains("locked"),
        "{detail}"
    );
    // The server's stderr is read by a thread: the line may trail the answer.
    let deadline = Instant::now() + Duration::from_secs(5);
    while !server
        .log()
        .iter()
        .any(|l| l.contains("locked-1") && l.contains("database is locked"))
    {
        assert!(Instant::now() < deadline, "{:?}", server.log());
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn json_logs_carry_the_request_id_on_every_line_of_a_request() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--log-format", "json"]);
    let a = server.send(
        "POST",
        "/v1/optimisations",
        &[
            ("content-type", "application/json"),
            ("x-request-id", "rid-json-7"),
        ],
        Some(&small_optimisation()),
    );
    assert_eq!(a.status, 202, "{}", a.body);
    assert_eq!(a.header("x-request-id"), Some("rid-json-7"));
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let log = server.log();
        let lines: Vec<Value> = log
            .iter()
            .filter(|l| l.starts_with('{'))
            .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
            .collect();
        if let Some(queued) = lines
            .iter()
            .find(|l| l["fields"]["message"] == "job queued")
        {
            assert_eq!(queued["span"]["request_id"], "rid-json-7", "{queued}");
            break;
        }
        assert!(Instant::now() < deadline, "{log:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}
