//! The line request (docs/interfaces.md "Line request"): the shared settings
//! of an optimisation request and a list of spans, each becoming one
//! single-span optimisation case.
//!
//! Nothing here checks a span's physics: [`LineRequest::case`] writes the
//! span into the single-span case a user would give `optimise`, and the
//! operations layer prepares that case through the one optimisation path,
//! so a span is refused for exactly what a single span would be. Its field
//! errors are then moved onto the line's own names by
//! [`LineRequest::locate`]: `span.length_m` of the fourth span becomes
//! `spans[3].length_m` in a JSON line and `row 5, column length_ft` in a CSV
//! one ([`super::line_csv`]).

use super::error::{kind_of, parse_value, FieldError, InputError, ROOT_PATH};
use serde_json::{Map, Value};
use std::collections::HashMap;

/// Most spans in one line request: a long line's worth (a 400 kV line of
/// 300 km has about 800 spans) with room, and a bound on the work one
/// request may queue.
pub const MAX_LINE_SPANS: usize = 2000;

/// Longest span id, characters.
const MAX_ID_CHARS: usize = 100;

/// The fields a span of a line may have.
const SPAN_FIELDS: &[&str] = &[
    "id",
    "length_m",
    "length_ft",
    "tension",
    "terrain",
    "supports",
    "conductor",
];

/// The fields of a single-span case a line's shared settings may not have.
const NOT_SHARED: &[(&str, &str)] = &[
    (
        "span",
        "a line gives its spans in `spans`, each with its length and tension",
    ),
    (
        "dampers",
        "a line is designed, not checked: name the candidate dampers in search.dampers",
    ),
];

/// One span of a line, as given (only its shape checked).
#[derive(Debug, Clone, PartialEq)]
pub struct LineSpan {
    pub id: String,
    /// `length_m` (or `length_ft`), `tension`, `terrain`, `supports`: the
    /// single-span case's `span` object.
    pub span: Map<String, Value>,
    /// The span's own conductor (a section of another conductor), overriding
    /// the shared one.
    pub conductor: Option<Value>,
}

/// Where a span's fields came from, to name them in errors.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Origin {
    /// A JSON line: `spans[i].field`.
    #[default]
    Json,
    /// A CSV span table: `row R, column HEADER`, the header row being row 1;
    /// `columns` maps a span field (`length_m`, `tension`, `terrain`,
    /// `supports`, `conductor`, `id`) to the header the file names it by;
    /// `rows` holds each span's row number in the file.
    Csv {
        columns: HashMap<String, String>,
        rows: Vec<usize>,
    },
}

/// A line request whose shape is checked: the shared settings and the spans.
#[derive(Debug, Clone, PartialEq)]
pub struct LineRequest {
    /// Every top-level field but `spans` and `one_model_for_line`.
    pub shared: Map<String, Value>,
    pub spans: Vec<LineSpan>,
    pub one_model_for_line: bool,
    pub origin: Origin,
    /// What reading the request assumed or converted (CSV units), one sentence each.
    pub assumptions: Vec<String>,
}

impl LineRequest {
    /// The single-span optimisation case of span `i`: the shared settings,
    /// the span's conductor (its own, else the shared one) and its `span`.
    pub fn case(&self, i: usize) -> Value {
        let s = &self.spans[i];
        let mut case = self.shared.clone();
        if let Some(c) = &s.conductor {
            case.insert("conductor".into(), c.clone());
        }
        case.insert("span".into(), Value::Object(s.span.clone()));
        Value::Object(case)
    }

    /// The line as a JSON line request (a CSV line with its spans written
    /// out): parsing it again gives the same line.
    pub fn to_json(&self) -> Value {
        let mut root = self.shared.clone();
        let spans: Vec<Value> = self
            .spans
            .iter()
            .map(|s| {
                let mut o = Map::new();
                o.insert("id".into(), Value::String(s.id.clone()));
                for (k, v) in &s.span {
                    o.insert(k.clone(), v.clone());
                }
                if let Some(c) = &s.conductor {
                    o.insert("conductor".into(), c.clone());
                }
                Value::Object(o)
            })
            .collect();
        root.insert("spans".into(), Value::Array(spans));
        if self.one_model_for_line {
            root.insert("one_model_for_line".into(), Value::Bool(true));
        }
        Value::Object(root)
    }

    /// A problem found in span `i`'s single-span case, named as the line's
    /// user wrote it. `added_tension` is the index in
    /// `search.scenarios.tension_rts_percent` of the span's own tension, when
    /// the line added it there. Problems with the shared settings keep
    /// their paths (the same for every span).
    pub fn locate(&self, i: usize, e: FieldError, added_tension: Option<usize>) -> FieldError {
        let path = &e.path;
        let field = if path == "span" {
            Some(String::new())
        } else if let Some(rest) = path.strip_prefix("span.") {
            Some(rest.to_string())
        } else if path == "conductor"
            || path.starts_with("conductor.")
            || path.starts_with("conductor[")
        {
            if self.spans[i].conductor.is_some() {
                Some(path.clone())
            } else if matches!(self.origin, Origin::Csv { .. }) {
                // A shared conductor from the settings file: its own path there.
                return FieldError::new(format!("settings: {path}"), e.reason);
            } else {
                None
            }
        } else if added_tension
            .is_some_and(|k| path == &format!("search.scenarios.tension_rts_percent[{k}]"))
        {
            Some("tension".to_string())
        } else {
            None
        };
        let Some(field) = field else {
            return match self.origin {
                Origin::Csv { .. } if path != ROOT_PATH => {
                    FieldError::new(format!("settings: {path}"), e.reason)
                }
                _ => e,
            };
        };
        let at = match &self.origin {
            Origin::Json => {
                if field.is_empty() {
                    format!("spans[{i}]")
                } else {
                    format!("spans[{i}].{field}")
                }
            }
            Origin::Csv { columns, rows } => {
                let head = field
                    .split(['.', '['])
                    .next()
                    .unwrap_or_default()
                    .to_string();
                let key = if head == "length_ft" {
                    "length_m".to_string()
                } else {
                    head
                };
                match columns.get(&key) {
                    Some(col) => format!("row {}, column {col}", rows[i]),
                    None => format!("row {}", rows[i]),
                }
            }
        };
        FieldError::new(at, e.reason)
    }

    /// The span's name in words: `spans[3] ("S4")` or `row 5 ("S4")`.
    pub fn span_name(&self, i: usize) -> String {
        match &self.origin {
            Origin::Json => format!("spans[{i}] (\"{}\")", self.spans[i].id),
            Origin::Csv { rows, .. } => format!("row {} (\"{}\")", rows[i], self.spans[i].id),
        }
    }
}

/// Parse a JSON line request. Its shape (an object, `spans` a list of
/// span objects with ids, at most [`MAX_LINE_SPANS`]) is checked here, every
/// problem at once; each span's values are checked by the single-span case.
pub fn parse_line(json: &str) -> Result<LineRequest, InputError> {
    let value = parse_value(json)?;
    let Value::Object(mut root) = value else {
        return Err(InputError::Invalid(vec![FieldError::new(
            ROOT_PATH,
            format!("a line request is a JSON object, got {}", kind_of(&value)),
        )]));
    };
    let mut errors = Vec::new();
    let one_model_for_line = match root.remove("one_model_for_line") {
        None | Some(Value::Bool(false)) => false,
        Some(Value::Bool(true)) => true,
        Some(other) => {
            errors.push(FieldError::new(
                "one_model_for_line",
                format!("must be true or false, got {}", kind_of(&other)),
            ));
            false
        }
    };
    let spans = match root.remove("spans") {
        None => {
            errors.push(FieldError::new(
                "spans",
                "missing: a line request lists its spans",
            ));
            Vec::new()
        }
        Some(Value::Array(list)) => json_spans(list, &mut errors),
        Some(other) => {
            errors.push(FieldError::new(
                "spans",
                format!("must be an array of spans, got {}", kind_of(&other)),
            ));
            Vec::new()
        }
    };
    check_shared(&root, "", &mut errors);
    if !errors.is_empty() {
        return Err(InputError::Invalid(errors));
    }
    Ok(LineRequest {
        shared: root,
        spans,
        one_model_for_line,
        origin: Origin::Json,
        assumptions: Vec::new(),
    })
}

/// The shared settings may not carry a single span's own fields.
pub(crate) fn check_shared(
    shared: &Map<String, Value>,
    prefix: &str,
    errors: &mut Vec<FieldError>,
) {
    for (field, why) in NOT_SHARED {
        if shared.contains_key(*field) {
            errors.push(FieldError::new(format!("{prefix}{field}"), *why));
        }
    }
}

/// Check the number of spans (before anything is done per span).
pub(crate) fn check_count(n: usize, path: &str, errors: &mut Vec<FieldError>) -> bool {
    if n == 0 {
        errors.push(FieldError::new(path, "give at least one span"));
        false
    } else if n > MAX_LINE_SPANS {
        errors.push(FieldError::new(
            path,
            format!("{n} spans: at most {MAX_LINE_SPANS} in one line request (split the line)"),
        ));
        false
    } else {
        true
    }
}

fn json_spans(list: Vec<Value>, errors: &mut Vec<FieldError>) -> Vec<LineSpan> {
    if !check_count(list.len(), "spans", errors) {
        return Vec::new();
    }
    let mut spans = Vec::with_capacity(list.len());
    let mut ids = Ids::default();
    for (i, entry) in list.into_iter().enumerate() {
        let at = format!("spans[{i}]");
        let Value::Object(mut o) = entry else {
            errors.push(FieldError::new(
                at,
                format!("a span is an object, got {}", kind_of(&entry)),
            ));
            continue;
        };
        for key in o.keys() {
            if !SPAN_FIELDS.contains(&key.as_str()) {
                errors.push(FieldError::new(
                    format!("{at}.{key}"),
                    format!("unknown field, expected one of {}", SPAN_FIELDS.join(", ")),
                ));
            }
        }
        let id = match o.remove("id") {
            Some(Value::String(s)) => Some(s),
            Some(Value::Number(n)) => Some(n.to_string()),
            None => {
                errors.push(FieldError::new(
                    format!("{at}.id"),
                    "missing: every span has an id",
                ));
                None
            }
            Some(other) => {
                errors.push(FieldError::new(
                    format!("{at}.id"),
                    format!("must be a string, got {}", kind_of(&other)),
                ));
                None
            }
        };
        let id = id.and_then(|id| ids.check(id, &format!("{at}.id"), &at, errors));
        let conductor = o.remove("conductor");
        o.retain(|k, _| SPAN_FIELDS.contains(&k.as_str()));
        as_floats(&mut o);
        if let Some(id) = id {
            spans.push(LineSpan {
                id,
                span: o,
                conductor,
            });
        }
    }
    spans
}

/// A span's lengths and tension as floats, so that `300` and `300.0`
/// (a JSON line and a CSV one) give one request and one task. The terrain
/// stays a whole number.
fn as_floats(span: &mut Map<String, Value>) {
    let float = |v: &mut Value| {
        if let Some(x) = v.as_f64().filter(|_| v.is_number()) {
            *v = Value::from(x);
        }
    };
    for key in ["length_m", "length_ft"] {
        if let Some(v) = span.get_mut(key) {
            float(v);
        }
    }
    if let Some(Value::Object(t)) = span.get_mut("tension") {
        for v in t.values_mut() {
            float(v);
        }
    }
}

/// Span ids seen so far: each must be non-empty, short and unique.
#[derive(Default)]
pub(crate) struct Ids {
    seen: HashMap<String, String>,
}

impl Ids {
    /// The id trimmed, or None with its problem recorded at `path`; `name`
    /// is how a later duplicate names this span.
    pub(crate) fn check(
        &mut self,
        id: String,
        path: &str,
        name: &str,
        errors: &mut Vec<FieldError>,
    ) -> Option<String> {
        let id = id.trim().to_string();
        if id.is_empty() {
            errors.push(FieldError::new(path, "must not be empty"));
            return None;
        }
        if id.chars().count() > MAX_ID_CHARS {
            errors.push(FieldError::new(
                path,
                format!("at most {MAX_ID_CHARS} characters"),
            ));
            return None;
        }
        if let Some(first) = self.seen.get(&id) {
            errors.push(FieldError::new(
                path,
                format!("\"{id}\" is already the id of {first}: span ids are unique"),
            ));
            return None;
        }
        self.seen.insert(id.clone(), name.to_string());
        Some(id)
    }
}
