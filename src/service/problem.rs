//! Errors as HTTP answers: every refusal the service gives is an RFC 9457
//! `application/problem+json` document, so a line-design tool can handle
//! them all with one parser. A 422 lists every bad field with its path
//! (`errors: [{path, reason}]`), exactly as the input layer found them.

use crate::input::{FieldError, InputError};
use crate::operations::OperationError;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// The media type of every error body.
pub(crate) const PROBLEM_JSON: &str = "application/problem+json";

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
    /// Seconds to send in `Retry-After` (429, 503).
    #[serde(skip)]
    pub retry_after_s: Option<u64>,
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

    pub fn invalid(errors: Vec<FieldError>) -> Self {
        let detail = format!(
            "the request cannot describe a real span: {} problem{}",
            errors.len(),
            if errors.len() == 1 { "" } else { "s" }
        );
        Problem {
            errors,
            ..Self::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid-request", detail)
        }
    }

    pub(crate) fn too_many(detail: impl Into<String>, retry_after_s: u64) -> Self {
        Problem {
            retry_after_s: Some(retry_after_s),
            ..Self::new(StatusCode::TOO_MANY_REQUESTS, "queue-full", detail)
        }
    }

    pub(crate) fn unavailable(slug: &str, detail: impl Into<String>, retry_after_s: u64) -> Self {
        Problem {
            retry_after_s: Some(retry_after_s),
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
    fn from(e: super::store::StoreError) -> Self {
        tracing::error!(error = %e, "job store");
        Problem::unavailable("store-unavailable", e.to_string(), 5)
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&self).unwrap_or_default();
        let mut response = (status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = self.retry_after_s {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if status == StatusCode::UNAUTHORIZED {
            headers.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}
