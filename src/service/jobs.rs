//! The optimisation job routes: submit, poll, cancel, list.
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

use super::limits::admit;
use super::problem::Problem;
use super::routes::{svg_response, text_response, wants_svg, wants_text, AppState, Body};
use super::store::{
    rfc3339_utc, Cancelled, Inserted, JobError, JobKind, JobRecord, JobStatus, ListQuery, NewJob,
};
use super::worker::store_call;
use crate::input::FieldError;
use crate::operations::{stored_optimisation_svg, PreparedOptimisation};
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

pub fn location(id: &str) -> String {
    format!("/v1/optimisations/{id}")
}

/// The view of a job; `with_result` false for list entries (results are large).
pub(crate) fn view(job: JobRecord, with_result: bool) -> JobView {
    JobView {
        href: location(&job.id),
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
    let href = location(&job.id);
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

/// The job stored under a key answers a retry only if the body is the same.
fn replay(existing: JobRecord, body: &str) -> Result<Response, Problem> {
    let same = match (
        serde_json::from_str::<serde_json::Value>(&existing.request),
        serde_json::from_str::<serde_json::Value>(body),
    ) {
        (Ok(a), Ok(b)) => same_json(&a, &b),
        _ => existing.request == body,
    };
    if same {
        Ok(accepted(existing, true))
    } else {
        let mut p = Problem::invalid(vec![FieldError::new(
            "Idempotency-Key",
            format!(
                "this key was used for job {} with a different request body; use a new key for a new request",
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
    if let Some(k) = key.clone() {
        if let Some(existing) =
            store_call(&state.jobs.store, move |s| s.find_by_idempotency_key(&k)).await?
        {
            return replay(existing, &body);
        }
    }
    // The optimisation's own preparation, up to the search: a job that would
    // fail it is refused now, never accepted and failed later.
    admit::<PreparedOptimisation>(&body, &state.limits)?;
    let request = canonical_request(&body)
        .ok_or_else(|| Problem::bad_request("the request body is not JSON"))?;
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
        kind: JobKind::Optimisation,
        request,
        idempotency_key: key,
        created_at_ms: super::store::now_ms(),
    };
    match store_call(&state.jobs.store, move |s| s.insert(job)).await? {
        Inserted::Created(job) => {
            tracing::info!(job = %job.id, "job queued");
            slot.send(job.id.clone());
            Ok(accepted(job, false))
        }
        // Another request with the same key won the race; this slot is not needed.
        Inserted::Existing(job) => replay(job, &body),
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
    let lookup = id.clone();
    let Some(job) = store_call(&state.jobs.store, move |s| s.get(&lookup)).await? else {
        return Err(Problem::not_found(format!("no optimisation job {id}")));
    };
    if text {
        summary_text(job).map(text_response)
    } else if svg {
        bar_chart(job).map(svg_response)
    } else {
        Ok(Json(view(job, true)).into_response())
    }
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
pub async fn cancel(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    match state.jobs.cancel(&id).await? {
        Cancelled::Now { was, job } => {
            tracing::info!(job = %id, %was, "job cancelled");
            Ok(Json(view(*job, true)).into_response())
        }
        Cancelled::AlreadyFinished(status) => Err(Problem::conflict(format!(
            "job {id} has already {status}; only queued or running jobs can be cancelled"
        ))),
        Cancelled::NotFound => Err(Problem::not_found(format!("no optimisation job {id}"))),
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
    State(state): State<AppState>,
    params: Result<Query<ListParams>, axum::extract::rejection::QueryRejection>,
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
