//! The job routes, for both kinds of job: optimisations (`/v1/optimisations`)
//! and lines (`/v1/lines`, a whole line of spans, its body JSON or a CSV
//! span table). Submit, poll, cancel and list are one code path each; what
//! a kind differs in is [`JobKind`]'s collection, noun and preparation.
//!
//! A submission is prepared as the optimiser will run it, up to the search
//! (a bad one is a 422 now, not a failed job later), then takes a queue
//! slot (429 if none), then is committed, and only then answered 202 with
//! `Location`. The request is stored as canonical JSON (parsed and written
//! again compactly, keys sorted): what runs is the same, padding and
//! spelling are not kept. `Idempotency-Key` makes a retried submission
//! safe: the same key with the same body (equal as JSON, numbers compared
//! by value, so `372` and `372.0` are the same) answers with the job already
//! made; the same key with another body is a 422, as the IETF
//! idempotency-key draft recommends.

use super::body::LineBody;
use super::limits::{admit, admit_prepared};
use super::problem::Problem;
use super::routes::{
    svg_response, text_response, wants_svg, wants_text, AppState, Body, FormatQuery,
};
use super::store::{
    rfc3339_utc, Cancelled, Inserted, JobError, JobKind, JobRecord, JobStatus, ListQuery, NewJob,
};
use super::worker::store_call;
use crate::input::FieldError;
use crate::operations::line::{stored_line_csv, stored_line_text, PreparedLine};
use crate::operations::{stored_optimisation_svg, Prepare, PreparedOptimisation};
use crate::optimise::control::Progress;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, HeaderName, HeaderValue, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};

pub(crate) const IDEMPOTENCY_KEY: &str = "idempotency-key";
/// Most characters in an idempotency key.
pub(crate) const MAX_IDEMPOTENCY_KEY_LEN: usize = 255;
pub(crate) const DEFAULT_PAGE: usize = 20;
pub(crate) const MAX_PAGE: usize = 100;

/// A job as the API shows it.
#[derive(Debug, Serialize)]
pub(crate) struct JobView {
    pub id: String,
    pub status: JobStatus,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub attempts: u32,
    pub progress: Option<Progress>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub result: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<JobError>,
    pub href: String,
}

/// Where jobs of a kind live.
pub fn collection(kind: JobKind) -> &'static str {
    match kind {
        JobKind::Optimisation => "/v1/optimisations",
        JobKind::Line => "/v1/lines",
    }
}

/// What the answers call a job of a kind.
fn noun(kind: JobKind) -> &'static str {
    match kind {
        JobKind::Optimisation => "optimisation job",
        JobKind::Line => "line job",
    }
}

pub fn location(kind: JobKind, id: &str) -> String {
    format!("{}/{id}", collection(kind))
}

/// The view of a job; `with_result` false for list entries (results are large).
pub(crate) fn view(job: JobRecord, with_result: bool) -> JobView {
    JobView {
        href: location(job.kind, &job.id),
        id: job.id,
        status: job.status,
        created_at: rfc3339_utc(job.created_at_ms),
        started_at: job.started_at_ms.map(rfc3339_utc),
        finished_at: job.finished_at_ms.map(rfc3339_utc),
        attempts: job.attempts,
        progress: job.progress,
        result: if with_result { job.result } else { None },
        error: job.error,
    }
}

fn accepted(job: JobRecord, replayed: bool) -> Response {
    let href = location(job.kind, &job.id);
    let mut response = (StatusCode::ACCEPTED, Json(view(job, true))).into_response();
    let headers = response.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&href) {
        headers.insert(header::LOCATION, v);
    }
    if replayed {
        headers.insert(
            HeaderName::from_static("idempotent-replayed"),
            HeaderValue::from_static("true"),
        );
    }
    response
}

fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, Problem> {
    let Some(value) = headers.get(IDEMPOTENCY_KEY) else {
        return Ok(None);
    };
    let key = value
        .to_str()
        .ok()
        .map(str::trim)
        .filter(|k| !k.is_empty() && k.len() <= MAX_IDEMPOTENCY_KEY_LEN)
        .ok_or_else(|| {
            Problem::bad_request(format!(
                "Idempotency-Key must be 1 to {MAX_IDEMPOTENCY_KEY_LEN} visible ASCII characters"
            ))
        })?;
    Ok(Some(key.to_string()))
}

/// The request as stored: compact JSON with sorted keys, or `None` if it is
/// not JSON (then preparing it has refused it already).
fn canonical_request(body: &str) -> Option<String> {
    serde_json::from_str::<serde_json::Value>(body)
        .ok()
        .map(|v| v.to_string())
}

/// Equal as JSON values, numbers by value: integers exactly, any other
/// pair of numbers as `f64` (`372` = `372.0` = `3.72e2`).
fn same_json(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_i128(), y.as_i128()) {
            (Some(i), Some(j)) => i == j,
            _ => x.as_f64() == y.as_f64(),
        },
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(u, v)| same_json(u, v))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, u)| y.get(k).is_some_and(|v| same_json(u, v)))
        }
        _ => a == b,
    }
}

/// The job stored under a key answers a retry only if it is the same
/// request: the same kind of job and an equal body.
fn replay(existing: JobRecord, kind: JobKind, request: &str) -> Result<Response, Problem> {
    let same = existing.kind == kind
        && match (
            serde_json::from_str::<serde_json::Value>(&existing.request),
            serde_json::from_str::<serde_json::Value>(request),
        ) {
            (Ok(a), Ok(b)) => same_json(&a, &b),
            _ => existing.request == request,
        };
    if same {
        Ok(accepted(existing, true))
    } else {
        let mut p = Problem::invalid(vec![FieldError::new(
            "Idempotency-Key",
            format!(
                "this key was used for {} {} with a different request body; use a new key for a new request",
                noun(existing.kind),
                existing.id
            ),
        )]);
        p.kind = "urn:stockbridge:problem:idempotency-key-reused".into();
        p.detail = "the Idempotency-Key was already used with a different request".into();
        Err(p)
    }
}

/// `POST /v1/optimisations`
pub async fn submit(
    State(state): State<AppState>,
    headers: HeaderMap,
    Body(body): Body,
) -> Result<Response, Problem> {
    let key = idempotency_key(&headers)?;
    if let Some(existing) = stored_under(&state, &key).await? {
        return replay(existing, JobKind::Optimisation, &body);
    }
    // The optimisation's own preparation, up to the search: a job that would
    // fail it is refused now, never accepted and failed later.
    admit::<PreparedOptimisation>(&body, &state.limits)?;
    let request = canonical_request(&body)
        .ok_or_else(|| Problem::bad_request("the request body is not JSON"))?;
    enqueue(&state, JobKind::Optimisation, request, key).await
}

/// `POST /v1/lines`: a line as JSON, or its span table as CSV (the shared
/// settings then take their defaults). Every span is checked before the
/// job exists; the stored request is the line as JSON either way.
pub async fn submit_line(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: LineBody,
) -> Result<Response, Problem> {
    let key = idempotency_key(&headers)?;
    let prepared = match &body {
        LineBody::Json(text) => PreparedLine::from_json(text)?,
        LineBody::Csv(text) => PreparedLine::from_csv(text, None)?,
    };
    let prepared = admit_prepared(prepared, &state.limits)?;
    let request = prepared.canonical_request();
    if let Some(existing) = stored_under(&state, &key).await? {
        return replay(existing, JobKind::Line, &request);
    }
    enqueue(&state, JobKind::Line, request, key).await
}

/// The job already stored under an idempotency key, if any.
async fn stored_under(
    state: &AppState,
    key: &Option<String>,
) -> Result<Option<JobRecord>, Problem> {
    let Some(k) = key.clone() else {
        return Ok(None);
    };
    Ok(store_call(&state.jobs.store, move |s| s.find_by_idempotency_key(&k)).await?)
}

/// Take a queue slot (429 if none), commit the job, and answer 202 with its
/// `Location`.
async fn enqueue(
    state: &AppState,
    kind: JobKind,
    request: String,
    key: Option<String>,
) -> Result<Response, Problem> {
    let Some(slot) = state.jobs.reserve() else {
        return Err(Problem::too_many(
            format!(
                "the job queue is full ({} jobs waiting); retry later",
                state.jobs.queue_capacity()
            ),
            state.jobs.retry_after_s,
        ));
    };
    let job = NewJob {
        id: uuid::Uuid::new_v4().to_string(),
        kind,
        request: request.clone(),
        idempotency_key: key,
        created_at_ms: super::store::now_ms(),
    };
    match store_call(&state.jobs.store, move |s| s.insert(job)).await? {
        Inserted::Created(job) => {
            tracing::info!(job = %job.id, kind = noun(kind), "job queued");
            slot.send(job.id.clone());
            Ok(accepted(job, false))
        }
        // Another request with the same key won the race; this slot is not needed.
        Inserted::Existing(job) => replay(job, kind, &request),
    }
}

/// A job of this kind, or 404 (a job of the other kind is not found here).
async fn lookup(state: &AppState, kind: JobKind, id: &str) -> Result<JobRecord, Problem> {
    let target = id.to_string();
    match store_call(&state.jobs.store, move |s| s.get(&target)).await? {
        Some(job) if job.kind == kind => Ok(job),
        _ => Err(Problem::not_found(format!("no {} {id}", noun(kind)))),
    }
}

/// `GET /v1/optimisations/{id}`: the job; with `?format=svg` (or `Accept:
/// image/svg+xml`) the bar chart of its result; with `?format=text` (or
/// `Accept: text/plain`) its one-screen summary.
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    uri: Uri,
) -> Result<Response, Problem> {
    let text = wants_text(&headers, &uri)?;
    let svg = !text && wants_svg(&headers, &uri)?;
    let job = lookup(&state, JobKind::Optimisation, &id).await?;
    if text {
        summary_text(job).map(text_response)
    } else if svg {
        bar_chart(job).map(svg_response)
    } else {
        Ok(Json(view(job, true)).into_response())
    }
}

/// How a line's answer is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LineFormat {
    Json,
    /// The span table, one row per span (`Accept: text/csv`, `?format=csv`).
    Csv,
    Text,
}

/// `?format=json|csv|text`, else the first of `text/csv` or `text/plain`
/// that `Accept` names, else JSON.
fn line_format(headers: &HeaderMap, uri: &Uri) -> Result<LineFormat, Problem> {
    let Query(q) = Query::<FormatQuery>::try_from_uri(uri)
        .map_err(|e| Problem::bad_request(format!("query string: {}", e.body_text())))?;
    match q.format.as_deref() {
        Some("json") => return Ok(LineFormat::Json),
        Some("csv") => return Ok(LineFormat::Csv),
        Some("text") => return Ok(LineFormat::Text),
        Some(other) => {
            return Err(Problem::bad_request(format!(
                "format must be \"json\", \"csv\" or \"text\", got {other:?}"
            )))
        }
        None => {}
    }
    let accept: Vec<&str> = headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .collect();
    Ok(if accept.iter().any(|v| v.contains("text/csv")) {
        LineFormat::Csv
    } else if accept.iter().any(|v| v.contains("text/plain")) {
        LineFormat::Text
    } else {
        LineFormat::Json
    })
}

/// `GET /v1/lines/{id}`: the job (per-span progress while it runs); its
/// answer as a CSV table with `Accept: text/csv` or `?format=csv`, as text
/// with `text/plain` or `?format=text`.
pub async fn get_line(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    uri: Uri,
) -> Result<Response, Problem> {
    let format = line_format(&headers, &uri)?;
    let job = lookup(&state, JobKind::Line, &id).await?;
    match format {
        LineFormat::Json => Ok(Json(view(job, true)).into_response()),
        LineFormat::Csv => {
            let result = succeeded_result(&job, "span table")?;
            let table = stored_line_csv(result).ok_or_else(|| unreadable(&job, "tabulated"))?;
            Ok(csv_response(table))
        }
        LineFormat::Text => {
            let result = succeeded_result(&job, "summary")?;
            stored_line_text(result)
                .map(text_response)
                .ok_or_else(|| unreadable(&job, "summarised"))
        }
    }
}

/// A stored result this release cannot read back: a 500 naming the job.
fn unreadable(job: &JobRecord, what: &str) -> Problem {
    Problem::internal(format!(
        "the stored result of job {} cannot be {what}",
        job.id
    ))
}

/// A CSV table as a `text/csv` answer (RFC 4180, with its header row).
fn csv_response(table: String) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/csv; charset=utf-8; header=present"),
        )],
        table,
    )
        .into_response()
}

/// A succeeded job's result; any other job has none to show `what` of: 409,
/// as cancelling a finished job is.
fn succeeded_result<'a>(job: &'a JobRecord, what: &str) -> Result<&'a serde_json::Value, Problem> {
    match (job.status, &job.result) {
        (JobStatus::Succeeded, Some(result)) => Ok(result),
        (status, _) => Err(Problem::conflict(format!(
            "job {} has status {status}; its {what} exists once it has succeeded",
            job.id
        ))),
    }
}

/// The text summary of a succeeded job's result.
fn summary_text(job: JobRecord) -> Result<String, Problem> {
    let result = succeeded_result(&job, "summary")?;
    crate::operations::text::optimisation_text(result).ok_or_else(|| {
        Problem::internal(format!(
            "the stored result of job {} cannot be summarised",
            job.id
        ))
    })
}

/// The bar chart of a succeeded job, drawn from its stored request and result.
fn bar_chart(job: JobRecord) -> Result<String, Problem> {
    let result = succeeded_result(&job, "bar chart")?;
    stored_optimisation_svg(&job.request, result).map_err(|e| {
        Problem::internal(format!(
            "the stored result of job {} cannot be drawn: {e}",
            job.id
        ))
    })
}

/// `DELETE /v1/optimisations/{id}`: cancel a queued or running job.
pub async fn cancel(state: State<AppState>, id: Path<String>) -> Result<Response, Problem> {
    cancel_job(state, id, JobKind::Optimisation).await
}

/// `DELETE /v1/lines/{id}`: cancel a queued or running line (the spans
/// not yet computed are not started; a running span is stopped).
pub async fn cancel_line(state: State<AppState>, id: Path<String>) -> Result<Response, Problem> {
    cancel_job(state, id, JobKind::Line).await
}

async fn cancel_job(
    State(state): State<AppState>,
    Path(id): Path<String>,
    kind: JobKind,
) -> Result<Response, Problem> {
    lookup(&state, kind, &id).await?;
    match state.jobs.cancel(&id).await? {
        Cancelled::Now { was, job } => {
            tracing::info!(job = %id, %was, "job cancelled");
            Ok(Json(view(*job, true)).into_response())
        }
        Cancelled::AlreadyFinished(status) => Err(Problem::conflict(format!(
            "job {id} has already {status}; only queued or running jobs can be cancelled"
        ))),
        Cancelled::NotFound => Err(Problem::not_found(format!("no {} {id}", noun(kind)))),
    }
}

#[derive(Deserialize)]
pub struct ListParams {
    status: Option<String>,
    limit: Option<String>,
    cursor: Option<String>,
}

#[derive(Serialize)]
struct ListView {
    jobs: Vec<JobView>,
    next_cursor: Option<String>,
}

/// `GET /v1/optimisations?status=&limit=&cursor=`: newest first.
pub async fn list(
    state: State<AppState>,
    params: Result<Query<ListParams>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, Problem> {
    list_jobs(state, params, JobKind::Optimisation).await
}

/// `GET /v1/lines?status=&limit=&cursor=`: newest first.
pub async fn list_lines(
    state: State<AppState>,
    params: Result<Query<ListParams>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, Problem> {
    list_jobs(state, params, JobKind::Line).await
}

async fn list_jobs(
    State(state): State<AppState>,
    params: Result<Query<ListParams>, axum::extract::rejection::QueryRejection>,
    kind: JobKind,
) -> Result<Response, Problem> {
    let Query(params) =
        params.map_err(|e| Problem::bad_request(format!("query string: {}", e.body_text())))?;
    let status = match params.status.as_deref() {
        None | Some("") => None,
        Some(s) => Some(JobStatus::parse(s).ok_or_else(|| {
            Problem::bad_request(format!(
                "status must be one of queued, running, succeeded, failed, cancelled; got {s:?}"
            ))
        })?),
    };
    let limit = match params.limit.as_deref() {
        None | Some("") => DEFAULT_PAGE,
        Some(l) => l
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=MAX_PAGE).contains(n))
            .ok_or_else(|| {
                Problem::bad_request(format!(
                    "limit must be an integer from 1 to {MAX_PAGE}, got {l:?}"
                ))
            })?,
    };
    let query = ListQuery {
        kind: Some(kind),
        status,
        limit,
        cursor: params.cursor.filter(|c| !c.is_empty()),
    };
    let page = store_call(&state.jobs.store, move |s| s.list(&query))
        .await
        .map_err(|e| match e {
            super::store::StoreError::BadCursor(c) => {
                Problem::bad_request(format!("cursor {c:?} is not one this server gave"))
            }
            other => Problem::from(other),
        })?;
    Ok(Json(ListView {
        jobs: page.jobs.into_iter().map(|j| view(j, false)).collect(),
        next_cursor: page.next_cursor,
    })
    .into_response())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// Issue 11 item 12b: numbers equal by value are the same request.
    #[test]
    fn json_compares_numbers_by_value() {
        let a = json!({"span": {"length_m": 372, "t": [1, 2.5]}, "k": "x"});
        let respelt: serde_json::Value =
            serde_json::from_str(r#"{"k": "x", "span": {"t": [1.0, 2.50], "length_m": 3.72e2}}"#)
                .unwrap();
        assert_ne!(a, respelt, "serde_json alone tells them apart");
        assert!(same_json(&a, &respelt));
        for other in [
            json!({"span": {"length_m": 372.5, "t": [1, 2.5]}, "k": "x"}),
            json!({"span": {"length_m": 372, "t": [1, 2.5, 3]}, "k": "x"}),
            json!({"span": {"length_m": 372, "t": [1, 2.5]}}),
            json!({"span": {"length_m": "372", "t": [1, 2.5]}, "k": "x"}),
        ] {
            assert!(!same_json(&a, &other), "{other}");
        }
        // Integers too large for f64 to tell apart are compared exactly.
        assert!(!same_json(
            &json!(9007199254740993u64),
            &json!(9007199254740992u64)
        ));
    }

    /// Issue 11 item 8: padding and key order are not stored.
    #[test]
    fn requests_are_stored_canonical() {
        let padded = "{ \"b\" :\n\n [1 ,  2.0] ,\t\"a\": {\"y\": null, \"x\": true} }";
        assert_eq!(
            canonical_request(padded).unwrap(),
            r#"{"a":{"x":true,"y":null},"b":[1,2.0]}"#
        );
        assert_eq!(canonical_request("[1, 2"), None);
    }
}
