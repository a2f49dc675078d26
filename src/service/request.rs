//! Every request gets an id, and every error answer is the project's own
//! problem document carrying it.
//!
//! The id is the client's `X-Request-Id` when that is a short token
//! (so a line-design tool can follow its own ids through our logs), or a
//! fresh UUID; it is sent back in `X-Request-Id`, put on every log line of
//! the request (a tracing span), and added as `request_id` to every
//! `application/problem+json` body.
//!
//! An error the framework answered itself (a path segment that is not
//! UTF-8, say) arrives here as `text/plain` in the framework's words; it
//! is replaced by a problem in ours, and the framework's text is logged
//! under the id.

use super::metrics::method_label;
use super::problem::{clip, Problem, PROBLEM_JSON};
use axum::body::Body;
use axum::extract::Request;
use axum::http::{header, HeaderName, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use tracing::Instrument;

pub(crate) const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");
/// Longest client-given request id kept; longer ones are replaced.
const MAX_CLIENT_ID_LEN: usize = 64;
/// Largest error body this layer reads back (ours are a few KB at most).
const MAX_ERROR_BODY_BYTES: usize = 256 * 1024;

/// The client's id if it is 1 to 64 of `[A-Za-z0-9._:-]`, else a new UUID.
fn request_id(request: &Request) -> String {
    request
        .headers()
        .get(&REQUEST_ID)
        .and_then(|v| v.to_str().ok())
        .filter(|v| {
            !v.is_empty()
                && v.len() <= MAX_CLIENT_ID_LEN
                && v.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b"._:-".contains(&b))
        })
        .map_or_else(|| uuid::Uuid::new_v4().to_string(), str::to_string)
}

/// Middleware (outermost): the id, the span, and problem bodies as above.
pub async fn identify(request: Request, next: Next) -> Response {
    let id = request_id(&request);
    let span = tracing::info_span!(
        "request",
        request_id = %id,
        method = method_label(request.method()),
        path = %clip(request.uri().path(), 120),
    );
    let response = next.run(request).instrument(span.clone()).await;
    let mut response = as_problem(response, &id).instrument(span).await;
    if let Ok(v) = HeaderValue::from_str(&id) {
        response.headers_mut().insert(REQUEST_ID, v);
    }
    response
}

fn is_problem(response: &Response) -> bool {
    response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes() == PROBLEM_JSON.as_bytes())
}

/// An error answer as our problem document with `request_id`; other
/// answers untouched.
async fn as_problem(response: Response, id: &str) -> Response {
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let ours = is_problem(&response);
    let (mut parts, body) = response.into_parts();
    let bytes = axum::body::to_bytes(body, MAX_ERROR_BODY_BYTES)
        .await
        .unwrap_or_default();
    let mut document = if ours {
        serde_json::from_slice::<serde_json::Value>(&bytes).ok()
    } else {
        None
    };
    if document.is_none() {
        tracing::info!(
            status = status.as_u16(),
            framework = %clip(&String::from_utf8_lossy(&bytes), 500),
            "an error answered outside the handlers, replaced by a problem"
        );
        let replacement = framework_problem(status).into_response();
        let (p, b) = replacement.into_parts();
        for (name, value) in p.headers.iter() {
            parts.headers.insert(name.clone(), value.clone());
        }
        let b = axum::body::to_bytes(b, MAX_ERROR_BODY_BYTES)
            .await
            .unwrap_or_default();
        document = serde_json::from_slice(&b).ok();
    }
    let mut document = document.unwrap_or_else(|| serde_json::json!({}));
    if let Some(fields) = document.as_object_mut() {
        fields.insert("request_id".into(), serde_json::Value::String(id.into()));
    }
    parts.headers.remove(header::CONTENT_LENGTH);
    parts
        .headers
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    let body = serde_json::to_vec(&document).unwrap_or_default();
    Response::from_parts(parts, Body::from(body))
}

/// Our words for an error the framework answered.
fn framework_problem(status: StatusCode) -> Problem {
    match status {
        StatusCode::BAD_REQUEST => Problem::bad_request(
            "the request's path, query or headers cannot be read (a path segment that is not UTF-8, say)",
        ),
        StatusCode::NOT_FOUND => Problem::not_found("no such route; see /openapi.json"),
        StatusCode::PAYLOAD_TOO_LARGE => Problem::new(
            status,
            "body-too-large",
            "the request body is larger than this server's limit",
        ),
        s if s.is_server_error() => Problem::internal(
            "the server could not answer this request (a defect: please report it with its request id)",
        ),
        s => Problem::new(s, "refused", "the request was refused; see /openapi.json"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_id(id: &str) -> Request {
        Request::builder()
            .header("x-request-id", id)
            .body(Body::empty())
            .unwrap()
    }

    #[test]
    fn a_short_client_id_is_kept_and_anything_else_replaced() {
        assert_eq!(request_id(&with_id("line-42.span:7")), "line-42.span:7");
        for bad in ["", "has space", "semi;colon", &"x".repeat(65)] {
            let id = request_id(&with_id(bad));
            assert_ne!(id, bad);
            assert!(uuid::Uuid::parse_str(&id).is_ok(), "{id}");
        }
    }

    #[tokio::test]
    async fn a_framework_error_becomes_our_problem_with_the_id() {
        let plain = (StatusCode::BAD_REQUEST, "Invalid URL: invalid utf-8").into_response();
        let answer = as_problem(plain, "abc").await;
        assert_eq!(answer.status(), 400);
        assert!(is_problem(&answer));
        let body = axum::body::to_bytes(answer.into_body(), 1 << 20)
            .await
            .unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(doc["request_id"], "abc");
        assert_eq!(doc["status"], 400);
        assert!(
            !doc["detail"].as_str().unwrap().contains("Invalid URL"),
            "{doc}"
        );
    }

    #[tokio::test]
    async fn our_problem_keeps_its_words_and_headers() {
        let ours = Problem::unavailable("overloaded", "too many", 3).into_response();
        let answer = as_problem(ours, "id-1").await;
        assert_eq!(answer.headers()[header::RETRY_AFTER], "3");
        let body = axum::body::to_bytes(answer.into_body(), 1 << 20)
            .await
            .unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(
            (doc["detail"].as_str(), doc["request_id"].as_str()),
            (Some("too many"), Some("id-1"))
        );
    }
}
