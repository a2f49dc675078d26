//! What a JSON request body must be before any operation reads it: one
//! place for the rules every JSON route shares.
//!
//! - `Content-Type` is `application/json` (or a `+json` type): 415 otherwise.
//!   A line's route also takes its span table as `text/csv` ([`LineBody`]).
//! - A declared `Content-Length` above the body limit is a 413 at once,
//!   without waiting for bytes that may never come; a body that grows past
//!   the limit is a 413 too.
//! - The whole body arrives within the body-read timeout: 408 otherwise,
//!   and the connection is closed.
//! - No object repeats a key: JSON parsers disagree on which copy wins, so
//!   a duplicate is refused with 400 naming its path rather than guessed.

use super::problem::Problem;
use super::routes::AppState;
use axum::extract::{FromRequest, Request};
use axum::http::{header, HeaderMap, StatusCode};
use serde::de::{DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::collections::HashSet;
use std::fmt;

/// A request body as text, checked as the module doc says.
pub struct Body(pub String);

impl FromRequest<AppState> for Body {
    type Rejection = Problem;

    async fn from_request(request: Request, state: &AppState) -> Result<Self, Problem> {
        match read(request, state, Accepts::Json).await? {
            Declared::Json(text) => Ok(Body(text)),
            Declared::Csv(_) => unreachable!("only JSON is accepted here"),
        }
    }
}

/// A line's body: JSON, or the span table as CSV (`Content-Type: text/csv`,
/// RFC 7111), which line-design tools export.
pub enum LineBody {
    Json(String),
    Csv(String),
}

impl FromRequest<AppState> for LineBody {
    type Rejection = Problem;

    async fn from_request(request: Request, state: &AppState) -> Result<Self, Problem> {
        Ok(match read(request, state, Accepts::JsonOrCsv).await? {
            Declared::Json(text) => LineBody::Json(text),
            Declared::Csv(text) => LineBody::Csv(text),
        })
    }
}

/// The media types a route reads.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Accepts {
    Json,
    JsonOrCsv,
}

/// A body read as text, with the type it was declared as.
enum Declared {
    Json(String),
    Csv(String),
}

async fn read(request: Request, state: &AppState, accepts: Accepts) -> Result<Declared, Problem> {
    let limits = &state.limits;
    let csv = check_content_type(request.headers(), accepts)?;
    check_declared_length(request.headers(), limits.max_body_bytes)?;
    let read = String::from_request(request, state);
    let text = match tokio::time::timeout(limits.body_read_timeout, read).await {
        Err(_elapsed) => return Err(Problem::body_timeout(limits.body_read_timeout)),
        Ok(Ok(text)) => text,
        Ok(Err(rejection)) if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE => {
            return Err(too_large(limits.max_body_bytes))
        }
        Ok(Err(rejection)) => {
            tracing::info!(rejection = %rejection.body_text(), "unreadable request body");
            return Err(Problem::bad_request(
                "the request body could not be read as UTF-8 text",
            ));
        }
    };
    if csv {
        return Ok(Declared::Csv(text));
    }
    if let Some(path) = first_duplicate_key(&text) {
        return Err(Problem::bad_request(format!(
            "the key {path} appears twice in one object; give each key once"
        )));
    }
    Ok(Declared::Json(text))
}

fn too_large(max_body_bytes: usize) -> Problem {
    Problem::new(
        StatusCode::PAYLOAD_TOO_LARGE,
        "body-too-large",
        format!("the request body is larger than this server's limit of {max_body_bytes} bytes"),
    )
}

/// 415 unless the body is declared JSON (or CSV, where the route takes
/// it); true for CSV.
fn check_content_type(headers: &HeaderMap, accepts: Accepts) -> Result<bool, Problem> {
    let declared = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        });
    let csv_too = accepts == Accepts::JsonOrCsv;
    match declared.as_deref() {
        Some("application/json") => Ok(false),
        Some(t) if t.starts_with("application/") && t.ends_with("+json") => Ok(false),
        Some("text/csv") if csv_too => Ok(true),
        other => {
            let wanted = if csv_too {
                "as JSON with Content-Type: application/json, or as a span table with Content-Type: text/csv"
            } else {
                "as JSON with Content-Type: application/json"
            };
            Err(Problem::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                match other {
                    None => format!("the request has no Content-Type; send the body {wanted}"),
                    Some(t) => format!(
                        "the body is declared {}; send it {wanted}",
                        super::problem::clip(t, 80)
                    ),
                },
            ))
        }
    }
}

/// 413 at once if the declared length passes the limit.
fn check_declared_length(headers: &HeaderMap, max_body_bytes: usize) -> Result<(), Problem> {
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    match declared {
        Some(n) if n > max_body_bytes as u64 => Err(too_large(max_body_bytes)),
        _ => Ok(()),
    }
}

/// The path (`span.tension.rts_percent`, `dampers[1].damper`) of the first
/// key that appears twice in one object, if any. Text that is not JSON
/// gives `None`: the operation's own parser then explains what is wrong.
pub(crate) fn first_duplicate_key(text: &str) -> Option<String> {
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let mut found = None;
    let walk = Walk {
        path: String::new(),
        found: &mut found,
    };
    walk.deserialize(&mut deserializer).ok()?;
    found
}

/// Walks one JSON value, recording the first repeated key under `path`.
struct Walk<'a> {
    path: String,
    found: &'a mut Option<String>,
}

impl<'de> DeserializeSeed<'de> for Walk<'_> {
    type Value = ();

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

fn child(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

impl<'de> Visitor<'de> for Walk<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if self.found.is_some() {
                map.next_value::<IgnoredAny>()?;
                continue;
            }
            let path = child(&self.path, &super::problem::clip(&key, 60));
            if !seen.insert(key) {
                *self.found = Some(path);
                map.next_value::<IgnoredAny>()?;
                continue;
            }
            map.next_value_seed(Walk {
                path,
                found: self.found,
            })?;
        }
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0usize;
        while seq
            .next_element_seed(Walk {
                path: format!("{}[{i}]", self.path),
                found: self.found,
            })?
            .is_some()
        {
            i += 1;
        }
        Ok(())
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicate_keys_are_found_with_their_path() {
        assert_eq!(first_duplicate_key(r#"{"a":1,"b":2}"#), None);
        assert_eq!(
            first_duplicate_key(r#"{"a":1,"a":2}"#).as_deref(),
            Some("a")
        );
        assert_eq!(
            first_duplicate_key(r#"{"span":{"tension":{"rts_percent":20,"rts_percent":25}}}"#)
                .as_deref(),
            Some("span.tension.rts_percent")
        );
        assert_eq!(
            first_duplicate_key(r#"{"dampers":[{"x":1},{"damper":"a","damper":"b"}]}"#).as_deref(),
            Some("dampers[1].damper")
        );
        // The same key in two objects is no duplicate; escapes are decoded first.
        assert_eq!(first_duplicate_key(r#"[{"a":1},{"a":2}]"#), None);
        assert_eq!(
            first_duplicate_key(r#"{"a":1,"\u0061":2}"#).as_deref(),
            Some("a")
        );
        // Not JSON: left to the operation's parser.
        assert_eq!(first_duplicate_key(r#"{"a":"#), None);
    }

    #[test]
    fn only_json_media_types_are_taken() {
        let with = |v: &str| {
            let mut h = HeaderMap::new();
            h.insert(header::CONTENT_TYPE, v.parse().unwrap());
            check_content_type(&h, Accepts::Json)
        };
        assert!(with("application/json").is_ok());
        assert!(with("Application/JSON; charset=utf-8").is_ok());
        assert!(with("application/problem+json").is_ok());
        assert_eq!(with("text/plain").unwrap_err().status, 415);
        assert_eq!(
            with("application/x-www-form-urlencoded")
                .unwrap_err()
                .status,
            415
        );
        assert_eq!(
            check_content_type(&HeaderMap::new(), Accepts::Json)
                .unwrap_err()
                .status,
            415
        );
        assert_eq!(with("text/csv").unwrap_err().status, 415);
    }

    #[test]
    fn a_line_route_takes_csv_too() {
        let with = |v: &str| {
            let mut h = HeaderMap::new();
            h.insert(header::CONTENT_TYPE, v.parse().unwrap());
            check_content_type(&h, Accepts::JsonOrCsv)
        };
        assert!(!with("application/json").unwrap());
        assert!(with("text/csv; charset=utf-8").unwrap());
        let refused = with("text/plain").unwrap_err();
        assert_eq!(refused.status, 415);
        assert!(refused.detail.contains("text/csv"), "{}", refused.detail);
    }
}
