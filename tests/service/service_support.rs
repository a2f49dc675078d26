//! Test harness for the service tests: starts the built `stockbridge serve`
//! on 127.0.0.1 at a port the OS picks (read back from the line the server
//! prints on stderr), with its own temporary database, and speaks HTTP to it.
//! Each test gets a real process, so restarts and `kill -9` are real too.
//!
//! With `STOCKBRIDGE_TEST_POSTGRES` set (`scripts/with-postgres` sets it),
//! every server runs on the PostgreSQL store instead: each database path a
//! test names becomes its own fresh database on that server (the same path,
//! as in a restart, the same database), and `Server::db` is its URL. Tests
//! of SQLite itself (file damage, file locks) skip there, saying so.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[allow(unused_imports)]
pub use serde_json::{json, Value};

static NEXT_DIR: AtomicUsize = AtomicUsize::new(0);

/// The PostgreSQL server the tests run on, if `STOCKBRIDGE_TEST_POSTGRES` names one.
pub fn postgres_server() -> Option<String> {
    std::env::var("STOCKBRIDGE_TEST_POSTGRES")
        .ok()
        .filter(|s| !s.is_empty())
}

/// True (after saying so) when the tests run on PostgreSQL: `test` checks
/// the SQLite file itself and is skipped there.
pub fn sqlite_only(test: &str) -> bool {
    if postgres_server().is_some() {
        eprintln!("{test}: skipped on PostgreSQL (it checks the SQLite file itself)");
        return true;
    }
    false
}

/// A fresh database on `server`, named after `tag`: its URL.
pub fn fresh_postgres_database(server: &str, tag: &str) -> String {
    static NEXT_DB: AtomicUsize = AtomicUsize::new(0);
    let name = format!(
        "sb_{tag}_{}_{}",
        std::process::id(),
        NEXT_DB.fetch_add(1, Ordering::SeqCst)
    );
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a runtime");
    rt.block_on(async {
        let (client, conn) = tokio_postgres::connect(server, tokio_postgres::NoTls)
            .await
            .unwrap_or_else(|e| panic!("connecting to {server}: {e}"));
        let driver = tokio::spawn(conn);
        client
            .batch_execute(&format!("CREATE DATABASE {name}"))
            .await
            .unwrap_or_else(|e| panic!("CREATE DATABASE {name}: {e}"));
        drop(client);
        let _ = driver.await;
    });
    let base = server.rsplit_once('/').map_or(server, |(b, _)| b);
    format!("{base}/{name}")
}

/// The `--db` a server on `db` gets: the path itself, or under PostgreSQL
/// the database made for that path (made on first use).
fn database_for(db: PathBuf) -> PathBuf {
    let Some(server) = postgres_server() else {
        return db;
    };
    if db.to_string_lossy().starts_with("postgres") {
        return db;
    }
    static DATABASES: Mutex<Vec<(PathBuf, PathBuf)>> = Mutex::new(Vec::new());
    let mut known = DATABASES.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((_, url)) = known.iter().find(|(p, _)| *p == db) {
        return url.clone();
    }
    let url = PathBuf::from(fresh_postgres_database(&server, "svc"));
    known.push((db, url.clone()));
    url
}

/// A directory removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new() -> TempDir {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let dir = std::env::temp_dir().join(format!(
            "stockbridge-service-{}-{}-{nanos}",
            std::process::id(),
            NEXT_DIR.fetch_add(1, Ordering::SeqCst)
        ));
        std::fs::create_dir_all(&dir).expect("creating a temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A running server.
pub struct Server {
    child: Child,
    pub base: String,
    pub db: PathBuf,
    args: Vec<String>,
    envs: Vec<(String, String)>,
    log: Arc<Mutex<Vec<String>>>,
}

/// An HTTP answer.
#[derive(Debug)]
pub struct Answer {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Answer {
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.body))
    }

    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

pub fn repo_file(path: &str) -> String {
    let full = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

impl Server {
    /// Start a server on `db` with extra `serve` arguments and environment.
    pub fn start_on(db: &Path, args: &[&str], envs: &[(&str, &str)]) -> Server {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        let envs: Vec<(String, String)> = envs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Self::spawn(db.to_path_buf(), args, envs)
    }

    /// Start a server on a fresh database under an open-file limit of `max_open_files`.
    pub fn start_with_open_file_limit(dir: &TempDir, max_open_files: u64, args: &[&str]) -> Server {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        Self::spawn_limited(
            database_for(dir.0.join("jobs.sqlite")),
            args,
            Vec::new(),
            Some(max_open_files),
        )
    }

    fn spawn(db: PathBuf, args: Vec<String>, envs: Vec<(String, String)>) -> Server {
        Self::spawn_limited(database_for(db), args, envs, None)
    }

    /// Start a server on the SQLite file `db`, even when the tests run on PostgreSQL.
    pub fn start_sqlite(db: &Path, args: &[&str]) -> Server {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        Self::spawn_limited(db.to_path_buf(), args, Vec::new(), None)
    }

    fn spawn_limited(
        db: PathBuf,
        args: Vec<String>,
        envs: Vec<(String, String)>,
        max_open_files: Option<u64>,
    ) -> Server {
        let mut command = Command::new(env!("CARGO_BIN_EXE_stockbridge"));
        if let Some(n) = max_open_files {
            use std::os::unix::process::CommandExt;
            // SAFETY: setrlimit is async-signal-safe; the closure allocates nothing.
            unsafe {
                command.pre_exec(move || {
                    let limit = libc::rlimit {
                        rlim_cur: n as libc::rlim_t,
                        rlim_max: n as libc::rlim_t,
                    };
                    if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) == 0 {
                        Ok(())
                    } else {
                        Err(std::io::Error::last_os_error())
                    }
                });
            }
        }
        command
            .args(["serve", "--addr", "127.0.0.1:0", "--db"])
            .arg(&db)
            .args(&args)
            .env_remove("STOCKBRIDGE_TOKEN")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        for (k, v) in &envs {
            command.env(k, v);
        }
        let mut child = command.spawn().expect("starting stockbridge serve");
        let stderr = child.stderr.take().expect("stderr is piped");
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel();
        let sink = log.clone();
        // Keep draining stderr for the server's whole life, or it blocks on a full pipe.
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("listening on ").nth(1) {
                    let _ = tx.send(rest.trim().to_string());
                }
                if std::env::var_os("STOCKBRIDGE_TEST_LOG").is_some() {
                    eprintln!("[server] {line}");
                }
                sink.lock().unwrap().push(line);
            }
        });
        let base = match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(base) => base,
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("server did not start: {:?}", log.lock().unwrap());
            }
        };
        Server {
            child,
            base,
            db,
            args,
            envs,
            log,
        }
    }

    /// Start a server on a fresh database inside `dir`.
    pub fn start(dir: &TempDir, args: &[&str]) -> Server {
        Self::start_on(&dir.0.join("jobs.sqlite"), args, &[])
    }

    /// `kill -9`: no shutdown, no drain.
    pub fn kill9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Kill the process and start a new one on the same database and arguments.
    pub fn restart_after_kill9(mut self) -> Server {
        self.kill9();
        Self::spawn(self.db.clone(), self.args.clone(), self.envs.clone())
    }

    /// SIGTERM, then wait for the exit; returns whether it exited in `within`.
    pub fn terminate(&mut self, within: Duration) -> bool {
        let pid = self.child.id().to_string();
        let _ = Command::new("kill").args(["-TERM", &pid]).status();
        let deadline = Instant::now() + within;
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    pub fn log(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub fn send(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<&str>,
    ) -> Answer {
        send(&agent(), &self.url(path), method, headers, body)
    }

    pub fn get(&self, path: &str) -> Answer {
        self.send("GET", path, &[], None)
    }

    pub fn post(&self, path: &str, body: &str) -> Answer {
        self.send(
            "POST",
            path,
            &[("content-type", "application/json")],
            Some(body),
        )
    }

    pub fn delete(&self, path: &str) -> Answer {
        self.send("DELETE", path, &[], None)
    }

    /// Poll a job until `done` holds for it, or panic after `timeout`.
    pub fn wait_job(
        &self,
        href: &str,
        timeout: Duration,
        mut done: impl FnMut(&Value) -> bool,
    ) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let job = self.get(href);
            assert_eq!(job.status, 200, "{}", job.body);
            let job = job.json();
            if done(&job) {
                return job;
            }
            assert!(
                Instant::now() < deadline,
                "job did not get there in {timeout:?}: {job}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// A counter of /metrics, 0 if absent.
    pub fn metric(&self, series: &str) -> f64 {
        let text = self.get("/metrics").body;
        text.lines()
            .find_map(|l| {
                l.strip_prefix(series)
                    .and_then(|rest| rest.trim().parse().ok())
            })
            .unwrap_or(0.0)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.kill9();
    }
}

/// A client that reports every status as an answer, not an error.
pub fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(60)))
        .build()
        .into()
}

pub fn send(
    agent: &ureq::Agent,
    url: &str,
    method: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> Answer {
    let mut request = ureq::http::Request::builder().method(method).uri(url);
    for (k, v) in headers {
        request = request.header(*k, *v);
    }
    let response = match body {
        Some(b) => agent.run(request.body(b.to_string()).expect("a request")),
        None => agent.run(request.body(ureq::SendBody::none()).expect("a request")),
    }
    .unwrap_or_else(|e| panic!("{method} {url}: {e}"));
    let status = response.status().as_u16();
    let headers = response
        .headers()
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_str().unwrap_or("").to_string()))
        .collect();
    let body = response
        .into_body()
        .read_to_string()
        .unwrap_or_else(|e| panic!("{method} {url}: reading the body: {e}"));
    Answer {
        status,
        headers,
        body,
    }
}

/// The small optimisation the job tests submit (one damper per end at most).
pub fn small_optimisation() -> String {
    repo_file("api/examples/optimisation.json")
}

/// An optimisation heavy enough to be caught running (3 per end, 3 tensions).
pub fn heavy_optimisation() -> String {
    let mut v: Value = serde_json::from_str(&small_optimisation()).unwrap();
    v["search"] = json!({
        "max_per_end": 3,
        "scenarios": {"tension_rts_percent": [15, 20, 25]},
        "seed": 7
    });
    v.to_string()
}

/// `POST /v1/optimisations` with a JSON body and extra `headers`.
pub fn submit(server: &Server, body: &str, headers: &[(&str, &str)]) -> Answer {
    let mut h = vec![("content-type", "application/json")];
    h.extend_from_slice(headers);
    server.send("POST", "/v1/optimisations", &h, Some(body))
}

/// A case whose modes take milliseconds.
pub fn quick_modes_case() -> String {
    repo_file("examples/clamped-acsr-240-40-50m.json")
}

/// Assert a problem+json answer of `status`.
pub fn assert_problem(answer: &Answer, status: u16) -> Value {
    assert_eq!(answer.status, status, "{}", answer.body);
    assert_eq!(
        answer.header("content-type"),
        Some("application/problem+json"),
        "{answer:?}"
    );
    let p = answer.json();
    assert_eq!(p["status"], status);
    assert!(
        p["type"].is_string() && p["title"].is_string() && p["detail"].is_string(),
        "{p}"
    );
    p
}

/// The field paths of a 422 problem's `errors`.
pub fn error_paths(problem: &Value) -> Vec<&str> {
    problem["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["path"].as_str().unwrap())
        .collect()
}
