//! The HTTP service (`stockbridge serve`): the operations of
//! [`crate::operations`] over HTTP JSON, with optimisations as persistent
//! asynchronous jobs. The contract is `api/openapi.yaml`.
//!
//! - [`config`]: typed configuration and every limit, from CLI and env.
//! - [`routes`]: the router, shared state and the synchronous handlers.
//! - [`jobs`]: the optimisation job routes (submit, poll, cancel, list).
//! - [`store`]: the job-store trait and records; [`sqlite`]: its embedded
//!   implementation. The store owns persistence; [`worker`] owns
//!   execution, the bounded queue, cancellation and the job time limit.
//! - [`compute`]: synchronous computations on a dedicated pool with a time limit.
//! - [`listener`]: accepts connections, with the connection cap and the
//!   header-read and write-stall timeouts; [`body`]: what a JSON body must be
//!   (media type, size, read timeout, no repeated keys).
//! - [`request`]: a request id on every answer and log line; every error
//!   answer as our own problem document.
//! - [`problem`]: every error as `application/problem+json`.
//! - [`auth`], [`metrics`], [`limits`], [`openapi`]: bearer token,
//!   Prometheus text, request limits, the served contract.
//! - [`healthcheck`](mod@healthcheck): the client behind `stockbridge healthcheck`.
//!
//! Start-up order matters for "a killed process loses nothing": the store
//! is opened first (refused if another server holds it or the file is
//! corrupt), jobs left `running` by a dead process are queued again before
//! the listener opens, so they run before any new submission. Shutdown
//! loses nothing either: jobs still running after the grace period are put
//! back in the queue, not counted as an attempt.

pub mod auth;
pub mod body;
pub mod compute;
pub mod config;
pub mod healthcheck;
pub mod jobs;
pub mod limits;
pub mod listener;
pub mod metrics;
pub mod openapi;
pub mod postgres;
pub mod problem;
pub mod request;
pub mod routes;
pub mod sqlite;
pub mod store;
pub mod work;
pub mod worker;

pub(crate) use config::Config;
pub use config::{HealthcheckArgs, ServeArgs};
pub use healthcheck::healthcheck;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use store::JobStore;
use worker::{store_call, Jobs};

/// `stockbridge serve`: configure, log to stderr, run until SIGTERM/ctrl-c.
pub fn serve_blocking(args: ServeArgs) -> Result<(), String> {
    let config = args.into_config()?;
    init_tracing(config.log_format);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("stockbridge-io")
        .build()
        .map_err(|e| format!("starting the async runtime: {e}"))?;
    let result = runtime.block_on(serve(config));
    // Jobs still running after the grace period were put back in the queue;
    // their threads are abandoned, not awaited.
    runtime.shutdown_timeout(Duration::from_millis(100));
    result
}

fn init_tracing(format: config::LogFormat) {
    let level = std::env::var(config::LOG_ENV)
        .ok()
        .and_then(|v| v.parse::<tracing::Level>().ok())
        .unwrap_or(tracing::Level::INFO);
    let builder = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_max_level(level)
        .with_target(false);
    let _ = match format {
        config::LogFormat::Text => builder.try_init(),
        // One object per line; a request's lines carry its span (`request_id`).
        config::LogFormat::Json => builder
            .json()
            .with_current_span(true)
            .with_span_list(false)
            .try_init(),
    };
}

/// Run the server with `config` until a shutdown signal.
pub async fn serve(config: Config) -> Result<(), String> {
    openapi::openapi_json()?;
    let (store, jobs, queued) = match config.postgres_url() {
        Some(url) => open_shared(&config, url.to_string()).await?,
        None => {
            let (store, queued) = open_store(&config).await?;
            let jobs = Jobs::new(
                store.clone(),
                config.queue,
                config.workers,
                config.limits.job_timeout,
                worker::optimiser(),
            );
            (store, jobs, queued)
        }
    };
    let dispatcher = tokio::spawn(jobs.clone().dispatch());
    jobs.enqueue_recovered(queued);
    let purge = tokio::spawn(purge_old_jobs(store, config.retention));
    let state = app_state(&config, jobs.clone())?;
    listen(&config, state).await?;
    jobs.stop();
    purge.abort();
    let _ = dispatcher.await;
    drain_jobs(&jobs, config.shutdown_grace).await;
    Ok(())
}

/// Open the PostgreSQL store shared by replicas and its executor; fails
/// the jobs whose tasks dying replicas ended too often (tasks of live
/// replicas are never touched).
async fn open_shared(
    config: &Config,
    url: String,
) -> Result<(Arc<dyn JobStore>, Arc<Jobs>, Vec<String>), String> {
    let work = worker::optimiser();
    let store = Arc::new(
        tokio::task::spawn_blocking(move || postgres::PgStore::open(&url, work))
            .await
            .map_err(|e| e.to_string())?
            .map_err(|e| e.to_string())?,
    );
    let replica = store.replica();
    let shared = postgres::shared::Shared::new(
        store.clone(),
        worker::optimiser(),
        config.workers,
        config.limits.job_timeout,
        config.lease,
        config.max_attempts,
    );
    let jobs = Jobs::new_shared(shared, config.queue);
    let now = store::now_ms();
    let max_attempts = config.max_attempts;
    let (orphaned, failed) = store_call(&jobs.store, move |s| s.recover(max_attempts, now))
        .await
        .map_err(|e| e.to_string())?;
    tracing::info!(replica, orphaned, failed, "shared job store (PostgreSQL)");
    Ok((jobs.store.clone(), jobs, Vec::new()))
}

/// Open the job store and recover what a stopped process left running;
/// gives the store and the ids to queue, oldest first.
async fn open_store(config: &Config) -> Result<(Arc<dyn JobStore>, Vec<String>), String> {
    let db = config.db.clone();
    let store: Arc<dyn JobStore> = Arc::new(
        tokio::task::spawn_blocking(move || sqlite::SqliteStore::open(&db))
            .await
            .map_err(|e| e.to_string())?
            .map_err(|e| e.to_string())?,
    );
    let now = store::now_ms();
    let max_attempts = config.max_attempts;
    let (requeued, failed) = store_call(&store, move |s| s.recover(max_attempts, now))
        .await
        .map_err(|e| e.to_string())?;
    let queued = store_call(&store, |s| s.queued_ids())
        .await
        .map_err(|e| e.to_string())?;
    if requeued + failed > 0 {
        tracing::warn!(
            requeued,
            failed,
            "recovered jobs a stopped process left running"
        );
    }
    Ok((store, queued))
}

/// Delete finished jobs past `retention`, at start and then every eighth of
/// it (between 100 ms and an hour), for the life of the server.
async fn purge_old_jobs(store: Arc<dyn JobStore>, retention: Duration) {
    let every = (retention / 8).clamp(Duration::from_millis(100), Duration::from_secs(3600));
    let retention_ms = i64::try_from(retention.as_millis()).unwrap_or(i64::MAX);
    let mut tick = tokio::time::interval(every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tick.tick().await;
        let before = store::now_ms().saturating_sub(retention_ms);
        match store_call(&store, move |s| s.purge_finished(before)).await {
            Ok(0) => {}
            Ok(purged) => tracing::info!(
                purged,
                retention_days = retention.as_secs_f64() / 86_400.0,
                "deleted finished jobs past their retention"
            ),
            Err(e) => tracing::warn!(error = %e, "purging finished jobs; trying again later"),
        }
    }
}

/// What every handler can reach: the compute pool, the jobs, the limits.
fn app_state(config: &Config, jobs: Arc<Jobs>) -> Result<routes::AppState, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let compute = compute::Compute::new(
        cores,
        config.limits.max_pending_requests,
        config.limits.request_timeout,
    )?;
    Ok(routes::AppState {
        compute: Arc::new(compute),
        jobs,
        metrics: Arc::new(metrics::Metrics::default()),
        limits: Arc::new(config.limits.clone()),
        token: config.token.as_deref().map(Arc::from),
        ready: Arc::new(AtomicBool::new(true)),
    })
}

/// Bind, serve until a shutdown signal, and finish the requests in flight.
async fn listen(config: &Config, state: routes::AppState) -> Result<(), String> {
    let listener = tokio::net::TcpListener::bind(config.addr)
        .await
        .map_err(|e| format!("binding {}: {e}", config.addr))?;
    let local = listener
        .local_addr()
        .map_err(|e| format!("reading the bound address: {e}"))?;
    // One fixed line for scripts and tests, whatever the log level.
    eprintln!("stockbridge: listening on http://{local}");
    tracing::info!(
        %local,
        db = %postgres::redacted(&config.db.display().to_string()),
        workers = config.workers,
        queue = config.queue,
        auth = config.token.is_some(),
        max_connections = config.connections.max_connections,
        "serving"
    );
    for file in &config.catalog.files {
        tracing::info!(file = %file.display(), "user catalogue installed");
    }
    if !config.catalog.files.is_empty() {
        tracing::info!(
            conductors = ?config.catalog.conductors,
            dampers = ?config.catalog.dampers,
            "user catalogue entries"
        );
    }
    let ready = state.ready.clone();
    let shutdown = async move {
        shutdown_signal().await;
        ready.store(false, Ordering::SeqCst);
        tracing::info!("shutting down: no new connections, finishing requests");
    };
    listener::serve(
        listener,
        routes::router(state),
        config.connections.clone(),
        shutdown,
    )
    .await;
    Ok(())
}

/// Give running jobs the grace period; those still running then go back
/// to the queue, their start not counted as an attempt.
async fn drain_jobs(jobs: &Jobs, grace: Duration) {
    if jobs.busy_workers() > 0 {
        tracing::info!(
            running = jobs.busy_workers(),
            grace_s = grace.as_secs_f64(),
            "waiting for running jobs"
        );
    }
    // Also waits for a job being claimed at the stop (it goes back itself).
    if jobs.drain(grace).await {
        return;
    }
    match jobs.requeue_running().await {
        Ok(requeued) => tracing::warn!(
            requeued,
            "jobs still running are queued again (not counted as an attempt); the next start runs them"
        ),
        Err(e) => tracing::error!(
            error = %e,
            "putting running jobs back in the queue; they stay `running` and the next start \
             queues them again, counting the attempt"
        ),
    }
}

async fn shutdown_signal() {
    let interrupt = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = interrupt => {},
        _ = terminate => {},
    }
}
