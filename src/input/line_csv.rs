//! A span table in CSV, as line-design tools export one (docs/interfaces.md
//! "Line request", "CSV span table"), read into a [`LineRequest`].
//!
//! A header row names the columns, units in the name: `id`, a length
//! (`length_m` or `length_ft`), exactly one tension column (`tension_n`,
//! `tension_kn`, `tension_lbf`, `rts_percent`, `h_over_w_m`, `h_over_w_ft`),
//! and optionally `terrain`, `supports`, `conductor`. What exporters do is
//! tolerated: a byte-order mark, CRLF line ends, spaces around fields and
//! headers, quoted fields, blank lines, columns this table does not use
//! (ignored, and said so), and `;` as the separator when the header row has
//! a `;` but no `,` (then a decimal comma is read as a point). Feet and
//! pounds are turned into SI with the NIST SP 811 factors of [`super::units`]
//! unless the settings say `"units": "us"`, in which case the span keeps the
//! US field and the single-span case converts it.
//!
//! Every bad cell is reported at once as `row R, column HEADER` (the header
//! is row 1, rows counted as the file's lines).

use super::error::{kind_of, parse_value, FieldError, InputError};
use super::line::{check_count, check_shared, Ids, LineRequest, LineSpan, Origin, MAX_LINE_SPANS};
use super::units::{M_PER_FT, N_PER_LBF};
use serde_json::{Map, Value};
use std::collections::HashMap;

/// How a tension column is written into the span's `tension` object.
struct TensionColumn {
    header: &'static str,
    /// The SI case's field and the factor from the column's unit to it.
    si: (&'static str, f64),
    /// The field a US case takes it in, if any (its own unit).
    us: Option<&'static str>,
    unit_words: &'static str,
}

const TENSION_COLUMNS: &[TensionColumn] = &[
    TensionColumn {
        header: "tension_n",
        si: ("newtons", 1.0),
        us: None,
        unit_words: "N",
    },
    TensionColumn {
        header: "tension_kn",
        si: ("newtons", 1000.0),
        us: None,
        unit_words: "kN",
    },
    TensionColumn {
        header: "tension_lbf",
        si: ("newtons", N_PER_LBF),
        us: Some("lbf"),
        unit_words: "lbf",
    },
    TensionColumn {
        header: "rts_percent",
        si: ("rts_percent", 1.0),
        us: Some("rts_percent"),
        unit_words: "% RTS",
    },
    TensionColumn {
        header: "h_over_w_m",
        si: ("h_over_w_m", 1.0),
        us: None,
        unit_words: "m",
    },
    TensionColumn {
        header: "h_over_w_ft",
        si: ("h_over_w_m", M_PER_FT),
        us: Some("h_over_w_ft"),
        unit_words: "ft",
    },
];

const OTHER_COLUMNS: &[&str] = &[
    "id",
    "length_m",
    "length_ft",
    "terrain",
    "supports",
    "conductor",
];

/// The columns found in the header row, by their index.
#[derive(Default)]
struct Columns {
    id: Option<usize>,
    /// Index, and whether it is in feet.
    length: Option<(usize, bool)>,
    tension: Option<(usize, &'static TensionColumn)>,
    terrain: Option<usize>,
    supports: Option<usize>,
    conductor: Option<usize>,
}

/// Read a CSV span table, with the shared settings (JSON, as an
/// optimisation request without its `span`) when given.
pub fn parse_line_csv(
    csv_text: &str,
    settings_json: Option<&str>,
) -> Result<LineRequest, InputError> {
    let mut errors = Vec::new();
    let (mut shared, one_model_for_line) = match settings_json {
        None => (Map::new(), false),
        Some(text) => settings(text, &mut errors)?,
    };
    let us = shared.get("units") == Some(&Value::String("us".into()));
    let text = csv_text.strip_prefix('\u{feff}').unwrap_or(csv_text);
    let delimiter = delimiter(text);
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .flexible(true)
        .has_headers(true)
        .from_reader(text.as_bytes());
    let headers: Vec<String> = match reader.headers() {
        Ok(h) => h.iter().map(|s| unquote(s).to_lowercase()).collect(),
        Err(e) => return Err(InputError::Malformed(format!("CSV header row: {e}"))),
    };
    let mut assumptions = Vec::new();
    if delimiter == b';' {
        assumptions.push(
            "CSV: the header row is separated by \";\": fields read as separated by \";\", and a \
             decimal comma as a decimal point"
                .to_string(),
        );
    }
    let columns = columns(&headers, us, &mut errors, &mut assumptions);
    if columns.conductor.is_none() && !shared.contains_key("conductor") {
        errors.push(FieldError::new(
            "column conductor",
            if settings_json.is_some() {
                "the settings name no conductor and the CSV has no conductor column: give one of them"
            } else {
                "no settings were given (--settings), so the CSV needs a conductor column"
            },
        ));
    }
    if !errors.is_empty() {
        return Err(InputError::Invalid(errors));
    }
    let mut spans = Vec::new();
    let mut rows = Vec::new();
    let mut ids = Ids::default();
    let mut record = csv::StringRecord::new();
    let mut data_rows = 0;
    loop {
        let row = reader.position().line() as usize;
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                errors.push(FieldError::new(
                    format!("row {row}"),
                    format!("not CSV: {e}"),
                ));
                break;
            }
        }
        let row = record.position().map_or(row, |p| p.line() as usize);
        if record.iter().all(str::is_empty) {
            continue;
        }
        data_rows += 1;
        if data_rows > MAX_LINE_SPANS {
            return Err(InputError::Invalid(vec![FieldError::new(
                "rows",
                format!(
                    "more than {MAX_LINE_SPANS} spans: at most {MAX_LINE_SPANS} in one line request \
                     (split the line)"
                ),
            )]));
        }
        if let Some(span) = read_row(
            &record,
            row,
            &headers,
            &columns,
            us,
            shared.contains_key("conductor"),
            delimiter,
            &mut ids,
            &mut errors,
        ) {
            spans.push(span);
            rows.push(row);
        }
    }
    if !check_count(data_rows, "rows", &mut errors) {
        return Err(InputError::Invalid(errors));
    }
    if !errors.is_empty() {
        return Err(InputError::Invalid(errors));
    }
    let mut names = HashMap::new();
    let name = |i: usize| headers[i].clone();
    names.insert("id".to_string(), name(columns.id.unwrap_or(0)));
    if let Some((i, _)) = columns.length {
        names.insert("length_m".to_string(), name(i));
    }
    if let Some((i, _)) = columns.tension {
        names.insert("tension".to_string(), name(i));
    }
    for (field, at) in [
        ("terrain", columns.terrain),
        ("supports", columns.supports),
        ("conductor", columns.conductor),
    ] {
        if let Some(i) = at {
            names.insert(field.to_string(), name(i));
        }
    }
    shared.remove("spans");
    Ok(LineRequest {
        shared,
        spans,
        one_model_for_line,
        origin: Origin::Csv {
            columns: names,
            rows,
        },
        assumptions,
    })
}

/// The settings file: a JSON object, errors prefixed `settings: `.
fn settings(
    text: &str,
    errors: &mut Vec<FieldError>,
) -> Result<(Map<String, Value>, bool), InputError> {
    let value = parse_value(text).map_err(|e| match e {
        InputError::Malformed(m) => InputError::Malformed(format!("settings: {m}")),
        InputError::Invalid(list) => InputError::Invalid(
            list.into_iter()
                .map(|f| FieldError::new(format!("settings: {}", f.path), f.reason))
                .collect(),
        ),
    })?;
    let Value::Object(mut o) = value else {
        return Err(InputError::Invalid(vec![FieldError::new(
            "settings",
            format!("the settings are a JSON object, got {}", kind_of(&value)),
        )]));
    };
    if o.contains_key("spans") {
        errors.push(FieldError::new(
            "settings: spans",
            "the spans of a CSV line come from the CSV: remove them from the settings",
        ));
    }
    let one = match o.remove("one_model_for_line") {
        None | Some(Value::Bool(false)) => false,
        Some(Value::Bool(true)) => true,
        Some(other) => {
            errors.push(FieldError::new(
                "settings: one_model_for_line",
                format!("must be true or false, got {}", kind_of(&other)),
            ));
            false
        }
    };
    check_shared(&o, "settings: ", errors);
    Ok((o, one))
}

/// `;` when the header row has one and no `,` (a European export);
/// a tab likewise; else `,`.
fn delimiter(text: &str) -> u8 {
    let header = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    if header.contains(',') {
        b','
    } else if header.contains(';') {
        b';'
    } else if header.contains('\t') {
        b'\t'
    } else {
        b','
    }
}

fn columns(
    headers: &[String],
    us: bool,
    errors: &mut Vec<FieldError>,
    assumptions: &mut Vec<String>,
) -> Columns {
    let mut c = Columns::default();
    let mut lengths = Vec::new();
    let mut tensions = Vec::new();
    for (i, h) in headers.iter().enumerate() {
        let place = format!("row 1, column {h}");
        let slot = match h.as_str() {
            "id" => &mut c.id,
            "terrain" => &mut c.terrain,
            "supports" => &mut c.supports,
            "conductor" => &mut c.conductor,
            "length_m" | "length_ft" => {
                lengths.push((i, h == "length_ft"));
                continue;
            }
            other => {
                if let Some(t) = TENSION_COLUMNS.iter().find(|t| t.header == other) {
                    tensions.push((i, t));
                } else if other.is_empty() {
                    assumptions.push(format!("CSV: column {} has no header: ignored", i + 1));
                } else {
                    assumptions.push(format!(
                        "CSV: column \"{other}\" is not a span field ({}, {}): ignored",
                        OTHER_COLUMNS.join(", "),
                        TENSION_COLUMNS
                            .iter()
                            .map(|t| t.header)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                continue;
            }
        };
        if slot.is_some() {
            errors.push(FieldError::new(place, "this column appears twice"));
        }
        *slot = Some(i);
    }
    if c.id.is_none() {
        errors.push(FieldError::new(
            "column id",
            "missing: every span has an id",
        ));
    }
    match lengths.as_slice() {
        [] => errors.push(FieldError::new(
            "column length_m",
            "missing: give the span length as length_m or length_ft",
        )),
        [one] => c.length = Some(*one),
        [_, more @ ..] => {
            for (i, _) in more {
                errors.push(FieldError::new(
                    format!("row 1, column {}", headers[*i]),
                    "give the length in one column only (length_m or length_ft)",
                ));
            }
        }
    }
    match tensions.as_slice() {
        [] => errors.push(FieldError::new(
            "column tension_n",
            format!(
                "missing: give the tension in exactly one of {}",
                TENSION_COLUMNS
                    .iter()
                    .map(|t| t.header)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
        [one] => c.tension = Some(*one),
        [_, more @ ..] => {
            for (i, _) in more {
                errors.push(FieldError::new(
                    format!("row 1, column {}", headers[*i]),
                    "give the tension in exactly one column",
                ));
            }
        }
    }
    if us {
        if let Some((i, false)) = c.length {
            errors.push(FieldError::new(
                format!("row 1, column {}", headers[i]),
                "the settings are in US units (\"units\": \"us\"): give length_ft",
            ));
        }
        if let Some((i, t)) = c.tension.filter(|(_, t)| t.us.is_none()) {
            errors.push(FieldError::new(
                format!("row 1, column {}", headers[i]),
                format!(
                    "the settings are in US units (\"units\": \"us\"): give {} in tension_lbf, \
                     rts_percent or h_over_w_ft",
                    t.unit_words
                ),
            ));
        }
    } else {
        if let Some((_, true)) = c.length {
            assumptions.push(format!(
                "CSV: column length_ft in feet taken in metres (1 ft = {M_PER_FT} m, NIST SP 811)"
            ));
        }
        if let Some((_, t)) = c.tension.filter(|(_, t)| t.si.1 != 1.0) {
            assumptions.push(format!(
                "CSV: column {} in {} taken as {} (× {})",
                t.header,
                t.unit_words,
                if t.si.0 == "newtons" {
                    "newtons"
                } else {
                    "metres"
                },
                t.si.1
            ));
        }
    }
    c
}

/// A cell trimmed, and unquoted when spaces kept the CSV reader from
/// seeing its quotes (` "T101" `).
fn unquote(cell: &str) -> String {
    let t = cell.trim();
    match t.strip_prefix('"').and_then(|r| r.strip_suffix('"')) {
        Some(inner) => inner.replace("\"\"", "\"").trim().to_string(),
        None => t.to_string(),
    }
}

/// One data row as a span, or None with its problems recorded.
#[allow(clippy::too_many_arguments)]
fn read_row(
    record: &csv::StringRecord,
    row: usize,
    headers: &[String],
    c: &Columns,
    us: bool,
    shared_conductor: bool,
    delimiter: u8,
    ids: &mut Ids,
    errors: &mut Vec<FieldError>,
) -> Option<LineSpan> {
    let before = errors.len();
    let at = |i: usize| format!("row {row}, column {}", headers[i]);
    let cells: Vec<String> = record.iter().map(unquote).collect();
    let cell = |i: usize| cells.get(i).map_or("", String::as_str);
    let number = |i: usize, errors: &mut Vec<FieldError>| -> Option<f64> {
        let text = cell(i);
        if text.is_empty() {
            errors.push(FieldError::new(at(i), "empty: a number is needed"));
            return None;
        }
        let read = if delimiter == b';' && !text.contains('.') {
            text.replacen(',', ".", 1)
        } else {
            text.to_string()
        };
        match read.parse::<f64>() {
            Ok(v) if v.is_finite() => Some(v),
            _ => {
                errors.push(FieldError::new(at(i), format!("not a number: \"{text}\"")));
                None
            }
        }
    };
    let id_col = c.id?;
    let id = ids.check(
        cell(id_col).to_string(),
        &at(id_col),
        &format!("row {row}"),
        errors,
    );
    let mut span = Map::new();
    if let Some((i, feet)) = c.length {
        if let Some(v) = number(i, errors) {
            match (feet, us) {
                (true, true) => span.insert("length_ft".into(), Value::from(v)),
                (true, false) => span.insert("length_m".into(), Value::from(v * M_PER_FT)),
                (false, _) => span.insert("length_m".into(), Value::from(v)),
            };
        }
    }
    if let Some((i, t)) = c.tension {
        if let Some(v) = number(i, errors) {
            let mut o = Map::new();
            match (us, t.us) {
                (true, Some(field)) => o.insert(field.into(), Value::from(v)),
                _ => o.insert(t.si.0.into(), Value::from(v * t.si.1)),
            };
            span.insert("tension".into(), Value::Object(o));
        }
    }
    if let Some(i) = c.terrain.filter(|&i| !cell(i).is_empty()) {
        match cell(i).parse::<u64>() {
            Ok(n) => {
                span.insert("terrain".into(), Value::from(n));
            }
            Err(_) => errors.push(FieldError::new(
                at(i),
                format!(
                    "a terrain category is a whole number 1 to 4, got \"{}\"",
                    cell(i)
                ),
            )),
        }
    }
    if let Some(i) = c.supports.filter(|&i| !cell(i).is_empty()) {
        let text = cell(i).to_lowercase();
        let value = match text.split_once('/') {
            None => Value::String(text),
            Some((a, b)) => serde_json::json!({"a": a.trim(), "b": b.trim()}),
        };
        span.insert("supports".into(), value);
    }
    let conductor = c
        .conductor
        .map(cell)
        .filter(|s| !s.is_empty())
        .map(|s| Value::String(s.to_string()));
    if let Some(i) = c
        .conductor
        .filter(|_| conductor.is_none() && !shared_conductor)
    {
        errors.push(FieldError::new(
            at(i),
            "empty, and the settings name no conductor: give the conductor's id",
        ));
    }
    if errors.len() != before {
        return None;
    }
    Some(LineSpan {
        id: id?,
        span,
        conductor,
    })
}
