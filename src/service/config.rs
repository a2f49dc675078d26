//! Typed configuration of the server, from the command line and the
//! environment. Every limit the service enforces is here, with its default,
//! so an operator reads them in one place (`stockbridge serve --help`).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Environment variable holding the bearer token; unset or empty = no auth.
pub(crate) const TOKEN_ENV: &str = "STOCKBRIDGE_TOKEN";
/// Environment variable for the log level (error, warn, info, debug, trace).
pub(crate) const LOG_ENV: &str = "STOCKBRIDGE_LOG";
/// Environment variable naming user catalogue files, separated like `PATH`
/// (`:` on Unix); read by `serve` after the `--catalog` files.
pub const CATALOG_ENV: &str = "STOCKBRIDGE_CATALOG";

/// `stockbridge serve` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on; port 0 picks a free port (printed on stderr).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Job store: a SQLite file (created if missing; one server), or a
    /// PostgreSQL URL `postgres://user[:password]@host[:port]/db` shared by
    /// any number of servers (replicas).
    #[arg(long, default_value = "stockbridge.sqlite")]
    pub db: PathBuf,
    /// Optimisation jobs run at once (default: the number of cores).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Jobs waiting for a worker before submissions get 429.
    #[arg(long, default_value_t = 64)]
    pub queue: usize,
    /// Largest request body in bytes (413 above it).
    #[arg(long, default_value_t = 1024 * 1024)]
    pub max_body_bytes: usize,
    /// Time limit of a synchronous request's computation in seconds (503 past it).
    #[arg(long, default_value_t = 30.0)]
    pub request_timeout_s: f64,
    /// Synchronous computations admitted at once, running or waiting (503 above);
    /// of them at most half heavy ones (by their estimated cost).
    #[arg(long)]
    pub max_pending_requests: Option<usize>,
    /// Time limit in seconds of one computation of a job: an optimisation, or one
    /// distinct span of a line (a line run whole gets it once per computation); the job fails past it.
    #[arg(long, default_value_t = 600.0)]
    pub job_timeout_s: f64,
    /// Most dampers on one span end, in a case or an optimiser search (422 above);
    /// by default the optimiser's own limit.
    #[arg(long, default_value_t = crate::operations::MAX_DAMPERS_PER_END)]
    pub max_dampers_per_end: usize,
    /// On SIGTERM/ctrl-c, seconds to let running jobs finish; jobs still running
    /// then go back to the queue (not counted as an attempt) and run at the next start.
    #[arg(long, default_value_t = 10.0)]
    pub shutdown_grace_s: f64,
    /// Connections held at once; past it a new one is answered 503 and closed.
    /// Lowered at start-up to leave 64 file descriptors under the process's limit.
    #[arg(long, default_value_t = 512)]
    pub max_connections: usize,
    /// Seconds a client has to send a request's complete headers, from when the
    /// server starts waiting for them (connection opened, or previous answer
    /// sent): slow headers and idle keep-alive connections are closed past it.
    #[arg(long, default_value_t = 10.0)]
    pub header_read_timeout_s: f64,
    /// Seconds a client has to send a request's complete body (408 past it).
    #[arg(long, default_value_t = 30.0)]
    pub body_read_timeout_s: f64,
    /// Seconds an answer may wait for a client that takes none of it before
    /// the connection is closed.
    #[arg(long, default_value_t = 30.0)]
    pub idle_timeout_s: f64,
    /// Log lines as human-readable text or as one JSON object per line
    /// (each request's lines carry its `request_id`).
    #[arg(long, value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// A job whose runs the server died during (kill -9, a crash) this many
    /// times is failed at the next start; graceful shutdowns do not count.
    #[arg(long, default_value_t = 3)]
    pub max_attempts: u32,
    /// PostgreSQL store: seconds a replica holds a task it runs without
    /// renewing it (it renews every third of it); a task whose replica died
    /// is taken up again at once if its database session ended, else when
    /// this lease expires.
    #[arg(long, default_value_t = 15.0)]
    pub lease_s: f64,
    /// Days a succeeded, failed or cancelled job is kept after it finished,
    /// then deleted (fractions allowed); queued and running jobs are kept.
    #[arg(long, default_value_t = 30.0)]
    pub retention_days: f64,
    /// Most memory one request's computation may hold at once, in MB, as
    /// estimated before it runs (a synchronous request or a job; 422 above).
    #[arg(long, default_value_t = crate::operations::Budget::DEFAULT_MEMORY_MB)]
    pub max_request_memory_mb: u64,
    /// Most work one synchronous request may need, in estimated seconds of
    /// computation (422 above); by default the request time limit.
    #[arg(long)]
    pub max_request_work_s: Option<f64>,
    /// User catalogue files from the global `--catalog` flag (set by the CLI);
    /// those of `STOCKBRIDGE_CATALOG` follow them.
    #[arg(skip)]
    pub catalog: Vec<PathBuf>,
}

/// How log lines are written on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    Text,
    Json,
}

/// `stockbridge healthcheck` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct HealthcheckArgs {
    /// Address of the server to ask.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Seconds to wait for the answer.
    #[arg(long, default_value_t = 3.0)]
    pub timeout_s: f64,
}

/// Limits on what one request may cost.
#[derive(Debug, Clone)]
pub struct Limits {
    pub max_body_bytes: usize,
    pub request_timeout: Duration,
    pub max_pending_requests: usize,
    pub job_timeout: Duration,
    pub max_dampers_per_end: usize,
    pub body_read_timeout: Duration,
    pub max_request_memory_mb: u64,
    /// Estimated seconds of work a synchronous request may need.
    pub max_request_work_s: f64,
}

/// The resolved server configuration.
#[derive(Debug, Clone)]
pub struct Config {
    pub addr: SocketAddr,
    pub db: PathBuf,
    pub workers: usize,
    pub queue: usize,
    pub limits: Limits,
    /// Bearer token every route but health and readiness requires.
    pub token: Option<String>,
    pub shutdown_grace: Duration,
    pub connections: super::listener::ConnectionLimits,
    pub log_format: LogFormat,
    /// Crashes during one job before it is failed (`--max-attempts`).
    pub max_attempts: u32,
    /// PostgreSQL store: how long a task is held without renewal (`--lease-s`).
    pub lease: Duration,
    /// How long a finished job is kept (`--retention-days`).
    pub retention: Duration,
    /// The user catalogue files installed, and the ids they added.
    pub catalog: CatalogSummary,
}

/// What the user catalogues added, for the start-up log.
#[derive(Debug, Clone, Default)]
pub struct CatalogSummary {
    pub files: Vec<PathBuf>,
    pub conductors: Vec<String>,
    pub dampers: Vec<String>,
}

/// The user catalogue files of `serve`: `--catalog`, then `STOCKBRIDGE_CATALOG`.
fn catalog_files(flag: Vec<PathBuf>) -> Vec<PathBuf> {
    let mut files = flag;
    if let Some(list) = std::env::var_os(CATALOG_ENV) {
        files.extend(std::env::split_paths(&list).filter(|p| !p.as_os_str().is_empty()));
    }
    files
}

/// Check and install the user catalogues; the server refuses to start with
/// every problem of every file listed.
fn install_catalogs(flag: Vec<PathBuf>) -> Result<CatalogSummary, String> {
    let files = catalog_files(flag);
    let installed = crate::input::install_user_catalogues(&files).map_err(|e| e.to_string())?;
    Ok(CatalogSummary {
        files,
        conductors: installed.conductors,
        dampers: installed.dampers,
    })
}

fn seconds(name: &str, s: f64) -> Result<Duration, String> {
    if s.is_finite() && s > 0.0 && s < 1e9 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(format!(
            "--{name} must be a positive number of seconds, got {s}"
        ))
    }
}

/// Most days `--retention-days` takes (a century).
const MAX_RETENTION_DAYS: f64 = 36_525.0;

fn days(name: &str, d: f64) -> Result<Duration, String> {
    if d.is_finite() && d > 0.0 && d <= MAX_RETENTION_DAYS {
        Ok(Duration::from_secs_f64(d * 86_400.0))
    } else {
        Err(format!(
            "--{name} must be a positive number of days up to {MAX_RETENTION_DAYS}, got {d}"
        ))
    }
}

impl Config {
    /// The PostgreSQL URL, when `--db` is one (else `--db` is a SQLite file).
    pub(crate) fn postgres_url(&self) -> Option<&str> {
        postgres_url(&self.db)
    }
}

/// `db` as a PostgreSQL URL (`postgres://` or `postgresql://`), if it is one.
pub(crate) fn postgres_url(db: &std::path::Path) -> Option<&str> {
    db.to_str()
        .filter(|s| s.starts_with("postgres://") || s.starts_with("postgresql://"))
}

impl ServeArgs {
    /// Check the arguments, read the token from the environment and install
    /// the user catalogues (after every other check, so a bad flag is told
    /// first).
    pub(crate) fn into_config(self) -> Result<Config, String> {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let workers = self.workers.unwrap_or(cores);
        if workers == 0 {
            return Err("--workers must be at least 1".into());
        }
        if self.queue == 0 {
            return Err("--queue must be at least 1".into());
        }
        if self.max_body_bytes == 0 {
            return Err("--max-body-bytes must be at least 1".into());
        }
        if self.max_connections == 0 {
            return Err("--max-connections must be at least 1".into());
        }
        if self.max_attempts == 0 {
            return Err("--max-attempts must be at least 1".into());
        }
        if self.max_request_memory_mb == 0 {
            return Err("--max-request-memory-mb must be at least 1".into());
        }
        let request_timeout = seconds("request-timeout-s", self.request_timeout_s)?;
        let max_request_work_s = match self.max_request_work_s {
            Some(s) => seconds("max-request-work-s", s)?.as_secs_f64(),
            None => request_timeout.as_secs_f64(),
        };
        let token = std::env::var(TOKEN_ENV).ok().filter(|t| !t.is_empty());
        Ok(Config {
            addr: self.addr,
            db: self.db,
            workers,
            queue: self.queue,
            limits: Limits {
                max_body_bytes: self.max_body_bytes,
                request_timeout,
                max_pending_requests: self.max_pending_requests.unwrap_or(4 * cores).max(1),
                job_timeout: seconds("job-timeout-s", self.job_timeout_s)?,
                max_dampers_per_end: self.max_dampers_per_end,
                body_read_timeout: seconds("body-read-timeout-s", self.body_read_timeout_s)?,
                max_request_memory_mb: self.max_request_memory_mb,
                max_request_work_s,
            },
            token,
            shutdown_grace: seconds("shutdown-grace-s", self.shutdown_grace_s)?,
            connections: super::listener::ConnectionLimits {
                max_connections: super::listener::effective_max_connections(self.max_connections),
                header_read_timeout: seconds("header-read-timeout-s", self.header_read_timeout_s)?,
                idle_timeout: seconds("idle-timeout-s", self.idle_timeout_s)?,
                // Requests in flight at shutdown get as long as a request may take.
                shutdown_timeout: request_timeout + Duration::from_secs(1),
            },
            log_format: self.log_format,
            max_attempts: self.max_attempts,
            lease: seconds("lease-s", self.lease_s)?,
            retention: days("retention-days", self.retention_days)?,
            catalog: install_catalogs(self.catalog)?,
        })
    }
}
