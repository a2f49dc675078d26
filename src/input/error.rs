//! Errors of the input layer, and JSON parsing that names the field at fault.
//!
//! Two kinds of failure must stay apart because the interfaces answer them
//! differently: text that is not JSON at all, and JSON that cannot describe
//! a real span (every problem listed with its field path, e.g.
//! `dampers[1].distance_m`).

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Path shown for a problem with the whole document rather than one field.
pub(crate) const ROOT_PATH: &str = "$";

/// One problem with one field of a request.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FieldError {
    /// Dotted and indexed path from the document root, e.g. `dampers[1].distance_m`.
    pub path: String,
    /// What is wrong, in words an engineer can act on.
    pub reason: String,
}

impl FieldError {
    pub fn new(path: impl Into<String>, reason: impl Into<String>) -> Self {
        FieldError {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.reason)
    }
}

/// Why a request was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InputError {
    /// Not JSON at all.
    #[error("malformed JSON: {0}")]
    Malformed(String),
    /// JSON, but not a valid request; never empty.
    #[error("invalid request: {}", join_errors(.0))]
    Invalid(Vec<FieldError>),
}

impl InputError {
    /// The field errors (empty for [`InputError::Malformed`]).
    pub fn field_errors(&self) -> &[FieldError] {
        match self {
            InputError::Malformed(_) => &[],
            InputError::Invalid(errors) => errors,
        }
    }
}

fn join_errors(errors: &[FieldError]) -> String {
    errors
        .iter()
        .map(FieldError::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// Join a field name onto a path prefix (an empty prefix is the root).
pub(crate) fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_string()
    } else {
        format!("{prefix}.{field}")
    }
}

/// Index a path prefix: `dampers` + 1 → `dampers[1]`.
pub(crate) fn index(prefix: &str, i: usize) -> String {
    format!("{prefix}[{i}]")
}

/// Parse text into a JSON value. Syntax errors are [`InputError::Malformed`];
/// a number too large for an f64 is valid JSON, so it is reported as
/// [`InputError::Invalid`] at its path.
pub(crate) fn parse_value(json: &str) -> Result<serde_json::Value, InputError> {
    let mut de = serde_json::Deserializer::from_str(json);
    let value: serde_json::Value = match serde_path_to_error::deserialize(&mut de) {
        Ok(v) => v,
        Err(err) => {
            let path = display_path(err.path());
            let inner = err.into_inner();
            if inner.to_string().starts_with("number out of range") {
                return Err(InputError::Invalid(vec![FieldError::new(
                    path,
                    "number out of range: not a finite 64-bit float",
                )]));
            }
            return Err(InputError::Malformed(inner.to_string()));
        }
    };
    de.end().map_err(|e| InputError::Malformed(e.to_string()))?;
    Ok(value)
}

/// Deserialize a JSON value into `T`, naming the path of a type error.
pub(crate) fn from_value<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, InputError> {
    serde_path_to_error::deserialize(value).map_err(|err| {
        let path = display_path(err.path());
        let message = err.into_inner().to_string();
        InputError::Invalid(vec![refine(path, message)])
    })
}

/// Parse text that must hold a JSON object (`what` names it in the error)
/// into `T`.
pub(crate) fn parse_object_as<T: DeserializeOwned>(
    json: &str,
    what: &str,
) -> Result<T, InputError> {
    let value = parse_value(json)?;
    if !value.is_object() {
        return Err(InputError::Invalid(vec![FieldError::new(
            ROOT_PATH,
            format!("{what} is a JSON object, got {}", kind_of(&value)),
        )]));
    }
    from_value(value)
}

/// "a string", "an array", … for messages.
pub(crate) fn kind_of(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

fn display_path(path: &serde_path_to_error::Path) -> String {
    let shown = path.to_string();
    if shown == "." {
        String::new()
    } else {
        shown
    }
}

/// serde reports a missing or unknown field at the enclosing object; move
/// the path onto the field itself so the user sees which one.
fn refine(path: String, message: String) -> FieldError {
    if let Some(name) = backquoted_after(&message, "missing field `") {
        return FieldError::new(join(&path, name), "required field is missing");
    }
    if let Some(name) = backquoted_after(&message, "unknown field `") {
        let rest = message
            .split_once("`, ")
            .map(|(_, rest)| format!("unknown field; {rest}"))
            .unwrap_or_else(|| "unknown field".to_string());
        // serde_path_to_error already ends the path with the unknown key.
        let at_key = path == name || path.ends_with(&format!(".{name}"));
        let path = if at_key { path } else { join(&path, name) };
        return FieldError::new(path, rest);
    }
    let path = if path.is_empty() {
        ROOT_PATH.to_string()
    } else {
        path
    };
    FieldError::new(path, message)
}

fn backquoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = message.strip_prefix(prefix)?;
    let end = rest.find('`')?;
    let name = &rest[..end];
    (!name.is_empty()).then_some(name)
}
