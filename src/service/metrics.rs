//! Prometheus metrics in the text exposition format, counted by hand: a few
//! counters and one latency histogram do not justify a metrics framework.
//!
//! Every label value comes from a fixed set, so no client can grow the
//! number of series: requests are labelled by route *template*
//! (`/v1/optimisations/{id}`, or `unmatched`), never by the raw path, and by
//! method only if it is one HTTP defines (anything else is `other`). Job
//! gauges are read from the store at scrape time, so they are right after
//! a restart.

use super::store::JobStatus;
use axum::extract::{MatchedPath, Request, State};
use axum::http::Method;
use axum::middleware::Next;
use axum::response::Response;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Mutex;
use std::time::Instant;

/// Upper bounds of the latency histogram buckets, in seconds.
const BUCKETS_S: [f64; 12] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 5.0, 30.0,
];

#[derive(Default)]
struct Latency {
    buckets: [u64; BUCKETS_S.len()],
    count: u64,
    sum_s: f64,
}

#[derive(Default)]
pub struct Metrics {
    /// (method, route, status) → requests.
    requests: Mutex<BTreeMap<(&'static str, String, u16), u64>>,
    /// (method, route) → latency.
    latency: Mutex<BTreeMap<(&'static str, String), Latency>>,
}

/// The method as a label: one of the methods HTTP defines, or `other`.
pub(crate) fn method_label(method: &Method) -> &'static str {
    const KNOWN: [Method; 9] = [
        Method::GET,
        Method::POST,
        Method::PUT,
        Method::DELETE,
        Method::HEAD,
        Method::OPTIONS,
        Method::PATCH,
        Method::CONNECT,
        Method::TRACE,
    ];
    KNOWN
        .iter()
        .find(|m| *m == method)
        .map_or("other", Method::as_str)
}

/// Gauges known only at scrape time.
pub(crate) struct Snapshot {
    pub jobs: Vec<(JobStatus, u64)>,
    pub queue_depth: usize,
    pub queue_capacity: usize,
    pub busy_workers: usize,
    pub workers: usize,
    pub computations_in_flight: usize,
}

impl Metrics {
    fn observe(&self, method: &'static str, route: &str, status: u16, elapsed_s: f64) {
        let key = (method, route.to_string());
        if let Ok(mut requests) = self.requests.lock() {
            *requests.entry((key.0, key.1.clone(), status)).or_default() += 1;
        }
        if let Ok(mut latency) = self.latency.lock() {
            let l = latency.entry(key).or_default();
            for (bucket, bound) in l.buckets.iter_mut().zip(BUCKETS_S) {
                if elapsed_s <= bound {
                    *bucket += 1;
                }
            }
            l.count += 1;
            l.sum_s += elapsed_s;
        }
    }

    /// The exposition text.
    pub(crate) fn render(&self, snapshot: &Snapshot) -> String {
        let mut out = String::new();
        self.render_requests(&mut out);
        self.render_latency(&mut out);
        render_jobs(&mut out, snapshot);
        out
    }

    fn render_requests(&self, out: &mut String) {
        out.push_str("# HELP stockbridge_http_requests_total HTTP requests answered, by route template and status.\n");
        out.push_str("# TYPE stockbridge_http_requests_total counter\n");
        if let Ok(requests) = self.requests.lock() {
            for ((method, route, status), n) in requests.iter() {
                let _ = writeln!(
                    out,
                    "stockbridge_http_requests_total{{method=\"{method}\",route=\"{route}\",status=\"{status}\"}} {n}"
                );
            }
        }
    }

    fn render_latency(&self, out: &mut String) {
        out.push_str(
            "# HELP stockbridge_http_request_duration_seconds Time to answer, by route template.\n",
        );
        out.push_str("# TYPE stockbridge_http_request_duration_seconds histogram\n");
        if let Ok(latency) = self.latency.lock() {
            for ((method, route), l) in latency.iter() {
                render_histogram(out, &format!("method=\"{method}\",route=\"{route}\""), l);
            }
        }
    }
}

/// One route's latency histogram: cumulative buckets, +Inf, sum and count.
fn render_histogram(out: &mut String, labels: &str, l: &Latency) {
    for (bound, n) in BUCKETS_S.iter().zip(l.buckets) {
        let _ = writeln!(
            out,
            "stockbridge_http_request_duration_seconds_bucket{{{labels},le=\"{bound}\"}} {n}"
        );
    }
    let _ = writeln!(
        out,
        "stockbridge_http_request_duration_seconds_bucket{{{labels},le=\"+Inf\"}} {}",
        l.count
    );
    let _ = writeln!(
        out,
        "stockbridge_http_request_duration_seconds_sum{{{labels}}} {}",
        l.sum_s
    );
    let _ = writeln!(
        out,
        "stockbridge_http_request_duration_seconds_count{{{labels}}} {}",
        l.count
    );
}

/// The job gauges of the scrape-time snapshot.
fn render_jobs(out: &mut String, snapshot: &Snapshot) {
    out.push_str("# HELP stockbridge_jobs Optimisation jobs in the store, by status.\n");
    out.push_str("# TYPE stockbridge_jobs gauge\n");
    for (status, n) in &snapshot.jobs {
        let _ = writeln!(out, "stockbridge_jobs{{status=\"{status}\"}} {n}");
    }
    let gauges = [
        (
            "stockbridge_job_queue_depth",
            "Jobs waiting for a worker.",
            snapshot.queue_depth,
        ),
        (
            "stockbridge_job_queue_capacity",
            "Jobs the queue holds before 429.",
            snapshot.queue_capacity,
        ),
        (
            "stockbridge_job_workers_busy",
            "Workers running a job.",
            snapshot.busy_workers,
        ),
        (
            "stockbridge_job_workers",
            "Size of the worker pool.",
            snapshot.workers,
        ),
        (
            "stockbridge_computations_in_flight",
            "Synchronous computations admitted and not yet returned.",
            snapshot.computations_in_flight,
        ),
    ];
    for (name, help, value) in gauges {
        let _ = writeln!(
            out,
            "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {value}"
        );
    }
}

/// Middleware: count every answer, including refusals by later layers.
pub async fn track(
    State(metrics): State<std::sync::Arc<Metrics>>,
    request: Request,
    next: Next,
) -> Response {
    let started = Instant::now();
    let method = method_label(request.method());
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string());
    let response = next.run(request).await;
    let elapsed_s = started.elapsed().as_secs_f64();
    let status = response.status().as_u16();
    metrics.observe(method, &route, status, elapsed_s);
    tracing::debug!(method, %route, status, elapsed_ms = elapsed_s * 1e3, "request");
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_counters_and_histogram() {
        let m = Metrics::default();
        m.observe("POST", "/v1/modes", 200, 0.003);
        m.observe("POST", "/v1/modes", 200, 0.2);
        m.observe("POST", "/v1/modes", 422, 0.001);
        let text = m.render(&Snapshot {
            jobs: vec![(JobStatus::Queued, 2)],
            queue_depth: 2,
            queue_capacity: 8,
            busy_workers: 1,
            workers: 2,
            computations_in_flight: 0,
        });
        assert!(text.contains(
            "stockbridge_http_requests_total{method=\"POST\",route=\"/v1/modes\",status=\"200\"} 2"
        ));
        assert!(text.contains("route=\"/v1/modes\",le=\"0.005\"} 2"));
        assert!(text.contains("route=\"/v1/modes\",le=\"+Inf\"} 3"));
        assert!(text.contains("stockbridge_jobs{status=\"queued\"} 2"));
        assert!(text.contains("stockbridge_job_queue_depth 2"));
    }

    #[test]
    fn unknown_methods_share_one_label() {
        assert_eq!(method_label(&Method::POST), "POST");
        let odd = Method::from_bytes(&[b'X'; 1000]).unwrap();
        assert_eq!(method_label(&odd), "other");
    }
}
