//! Errors as HTTP answers: every refusal the service gives is an RFC 9457
//! `application/problem+json` document, so a line-design tool can handle
//! them all with one parser. A 422 lists the bad fields with their paths
//! (`errors: [{path, reason}]`), as the input layer found them, at most
//! [`MAX_FIELD_ERRORS`] of them (`errors_omitted` counts the rest).
//!
//! Every text a client sees is the project's own: what the client sent is
//! echoed at most [`MAX_ECHO_CHARS`] characters long, and a backend's own
//! words (the database's, the framework's) go to the log under the
//! request's id, never into the answer. [`super::request`] adds that id
//! (`request_id`) to every problem body.

use crate::input::{FieldError, InputError};
use crate::operations::OperationError;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// The media type of every error body.
pub(crate) const PROBLEM_JSON: &str = "application/problem+json";
/// Most field errors one answer lists.
pub(crate) const MAX_FIELD_ERRORS: usize = 100;
/// Most characters of a detail, path or reason in an answer.
pub(crate) const MAX_ECHO_CHARS: usize = 300;

/// `text` cut to at most `max_chars` characters, with an ellipsis if cut.
pub(crate) fn clip(text: &str, max_chars: usize) -> String {
    match text.char_indices().nth(max_chars) {
        None => text.to_string(),
        Some((end, _)) => format!("{}…", &text[..end]),
    }
}

/// One refusal, ready to be sent.
#[derive(Debug, Clone, Serialize)]
pub struct Problem {
    /// A URI naming the kind of problem (stable; clients may switch on it).
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    /// Field errors of a 422, in the order the input layer reported them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
    /// Field errors found beyond the first [`MAX_FIELD_ERRORS`], not listed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors_omitted: Option<u32>,
    /// Seconds to send in `Retry-After` (429, 503).
    #[serde(skip)]
    pub retry_after_s: Option<u32>,
}

impl Problem {
    /// A problem of HTTP `status`; `slug` names its type.
    pub fn new(status: StatusCode, slug: &str, detail: impl Into<String>) -> Self {
        Problem {
            kind: format!("urn:stockbridge:problem:{slug}"),
            title: status.canonical_reason().unwrap_or("Error").to_string(),
            status: status.as_u16(),
            detail: detail.into(),
            errors: Vec::new(),
            errors_omitted: None,
            retry_after_s: None,
        }
    }

    pub(crate) fn bad_request(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, "malformed-request", detail)
    }

    pub(crate) fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", detail)
    }

    pub(crate) fn conflict(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, "conflict", detail)
    }

    pub fn invalid(mut errors: Vec<FieldError>) -> Self {
        let found = errors.len();
        let detail = format!(
            "the request cannot be computed as given (a value no real span has, or past a limit of this server): {found} problem{}",
            if found == 1 { "" } else { "s" }
        );
        errors.truncate(MAX_FIELD_ERRORS);
        Problem {
            errors,
            errors_omitted: (found > MAX_FIELD_ERRORS)
                .then(|| u32::try_from(found - MAX_FIELD_ERRORS).unwrap_or(u32::MAX)),
            ..Self::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid-request", detail)
        }
    }

    /// 408: the body did not arrive within the body-read timeout.
    pub(crate) fn body_timeout(limit: std::time::Duration) -> Self {
        Self::new(
            StatusCode::REQUEST_TIMEOUT,
            "body-timeout",
            format!(
                "the request body did not arrive within this server's {} s limit",
                limit.as_secs_f64()
            ),
        )
    }

    /// The problem as sent: echoed texts clipped to [`MAX_ECHO_CHARS`].
    fn bounded(mut self) -> Self {
        self.detail = clip(&self.detail, MAX_ECHO_CHARS);
        for e in &mut self.errors {
            e.path = clip(&e.path, MAX_ECHO_CHARS);
            e.reason = clip(&e.reason, MAX_ECHO_CHARS);
        }
        self
    }

    pub(crate) fn too_many(detail: impl Into<String>, retry_after_s: u64) -> Self {
        Problem {
            retry_after_s: Some(u32::try_from(retry_after_s).unwrap_or(u32::MAX)),
            ..Self::new(StatusCode::TOO_MANY_REQUESTS, "queue-full", detail)
        }
    }

    pub(crate) fn unavailable(slug: &str, detail: impl Into<String>, retry_after_s: u64) -> Self {
        Problem {
            retry_after_s: Some(u32::try_from(retry_after_s).unwrap_or(u32::MAX)),
            ..Self::new(StatusCode::SERVICE_UNAVAILABLE, slug, detail)
        }
    }

    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", detail)
    }
}

/// The HTTP status of each kind of failed operation: the one place the
/// operations' error kinds become statuses (answers and stored job errors).
pub(crate) fn operation_status(e: &OperationError) -> StatusCode {
    match e {
        OperationError::Input(InputError::Malformed(_)) => StatusCode::BAD_REQUEST,
        OperationError::Input(InputError::Invalid(_)) => StatusCode::UNPROCESSABLE_ENTITY,
        OperationError::Compute(_) => StatusCode::INTERNAL_SERVER_ERROR,
        OperationError::Cancelled => StatusCode::CONFLICT,
    }
}

impl From<OperationError> for Problem {
    fn from(e: OperationError) -> Self {
        match e {
            OperationError::Input(InputError::Invalid(errors)) if !errors.is_empty() => {
                Problem::invalid(errors)
            }
            OperationError::Input(InputError::Malformed(_)) => Problem::bad_request(e.to_string()),
            _ => Problem::new(operation_status(&e), "computation-failed", e.to_string()),
        }
    }
}

impl From<super::store::StoreError> for Problem {
    /// The store's own words go to the log (with the request's id), not to the client.
    fn from(e: super::store::StoreError) -> Self {
        tracing::error!(error = %e, "job store");
        Problem::unavailable(
            "store-unavailable",
            "the job store did not answer; try again shortly",
            5,
        )
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let this = self.bounded();
        let body = serde_json::to_vec(&this).unwrap_or_default();
        let mut response = (status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = this.retry_after_s {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if status == StatusCode::UNAUTHORIZED {
            headers.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        if status == StatusCode::REQUEST_TIMEOUT {
            // The rest of the body is unread: this connection cannot carry another request.
            headers.insert(header::CONNECTION, HeaderValue::from_static("close"));
        }
        response
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sent(p: Problem) -> serde_json::Value {
        serde_json::to_value(p.bounded()).unwrap()
    }

    #[test]
    fn a_long_error_list_is_capped_with_a_count_of_the_rest() {
        let errors = (0..100_000)
            .map(|i| FieldError::new(format!("points[{i}]"), "must be positive"))
            .collect();
        let p = sent(Problem::invalid(errors));
        assert_eq!(p["errors"].as_array().unwrap().len(), MAX_FIELD_ERRORS);
        assert_eq!(p["errors_omitted"], 100_000 - MAX_FIELD_ERRORS);
        assert!(p["detail"].as_str().unwrap().contains("100000 problems"));
        let few = sent(Problem::invalid(vec![FieldError::new("a", "b")]));
        assert!(few.get("errors_omitted").is_none());
    }

    #[test]
    fn echoed_text_is_clipped() {
        let p = sent(Problem::invalid(vec![FieldError::new(
            "conductor",
            format!("no conductor named {}", "é".repeat(10_000)),
        )]));
        let reason = p["errors"][0]["reason"].as_str().unwrap();
        assert_eq!(reason.chars().count(), MAX_ECHO_CHARS + 1);
        assert!(reason.ends_with('…'));
        assert_eq!(clip("short", 10), "short");
    }
}
