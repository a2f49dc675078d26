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

/// `stockbridge serve` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on; port 0 picks a free port (printed on stderr).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// SQLite database of optimisation jobs (created if missing).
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
    /// Time limit of one optimisation job in seconds (the job fails past it).
    #[arg(long, default_value_t = 600.0)]
    pub job_timeout_s: f64,
    /// Most dampers on one span end, in a case or an optimiser search (422 above);
    /// by default the optimiser's own limit.
    #[arg(long, default_value_t = crate::operations::MAX_DAMPERS_PER_END)]
    pub max_dampers_per_end: usize,
    /// On SIGTERM/ctrl-c, seconds to let running jobs finish; jobs still running
    /// then stay `running` in the database and are queued again at the next start.
    #[arg(long, default_value_t = 10.0)]
    pub shutdown_grace_s: f64,
    /// Most memory one request's computation may hold at once, in MB, as
    /// estimated before it runs (a synchronous request or a job; 422 above).
    #[arg(long, default_value_t = crate::operations::Budget::DEFAULT_MEMORY_MB)]
    pub max_request_memory_mb: u64,
    /// Most work one synchronous request may need, in estimated seconds of
    /// computation (422 above); by default the request time limit.
    #[arg(long)]
    pub max_request_work_s: Option<f64>,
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

impl ServeArgs {
    /// Check the arguments and read the token from the environment.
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
                max_request_memory_mb: self.max_request_memory_mb,
                max_request_work_s,
            },
            token,
            shutdown_grace: seconds("shutdown-grace-s", self.shutdown_grace_s)?,
        })
    }
}
