//! The line request (docs/interfaces.md "Line request"): JSON and CSV read
//! into the same tasks, units in CSV headers equal to their SI twins, what
//! exporters do tolerated, every bad row reported at once with its row and
//! column, equal spans computed once, and the bounds. Nothing here computes:
//! a line is checked whole before anything runs.

use stockbridge::input::line::MAX_LINE_SPANS;
use stockbridge::operations::line::{PreparedLine, SpanTask};
use stockbridge::operations::{OperationError, Prepare, PreparedOptimisation};

fn example(name: &str) -> String {
    std::fs::read_to_string(format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn json_line() -> PreparedLine {
    PreparedLine::from_json(&example("line-two-sections.json")).unwrap()
}

fn csv_line(csv: &str) -> Result<PreparedLine, OperationError> {
    PreparedLine::from_csv(csv, Some(&example("line-settings.json")))
}

/// The field paths of a refusal.
fn paths(e: OperationError) -> Vec<String> {
    match e {
        OperationError::Input(i) => i.field_errors().iter().map(|f| f.path.clone()).collect(),
        other => panic!("not an input error: {other}"),
    }
}

fn reasons(e: OperationError) -> Vec<(String, String)> {
    match e {
        OperationError::Input(i) => i
            .field_errors()
            .iter()
            .map(|f| (f.path.clone(), f.reason.clone()))
            .collect(),
        other => panic!("not an input error: {other}"),
    }
}

fn tasks(line: &PreparedLine) -> Vec<SpanTask> {
    line.tasks().to_vec()
}

const SETTINGS: &str = r#"{
  "conductor": "acsr-240-40",
  "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false}
}"#;

#[test]
fn the_csv_example_gives_the_json_examples_tasks_exactly() {
    let json = json_line();
    let csv = csv_line(&example("line-two-sections.csv")).unwrap();
    assert_eq!(tasks(&json), tasks(&csv));
    // The CSV's canonical request is a JSON line with the same tasks.
    let again = PreparedLine::from_json(&csv.canonical_request()).unwrap();
    assert_eq!(tasks(&again), tasks(&json));
}

#[test]
fn equal_spans_share_one_task_in_line_order() {
    let line = json_line();
    assert_eq!(line.span_count(), 8);
    let t = line.tasks();
    assert_eq!(t.len(), 7, "T102-T103 and T103-T104 are the same span");
    assert_eq!(t[1].span_ids, ["T102-T103", "T103-T104"]);
    assert_eq!(t[0].span_ids, ["T101-T102"]);
    assert_eq!(t[6].span_ids, ["T108-T109"]);
    // Keys are a digest of the request: the same line gives the same keys,
    // and distinct requests distinct keys.
    let keys: Vec<&str> = t.iter().map(|t| t.key.as_str()).collect();
    let again = json_line();
    let keys_again: Vec<&str> = again.tasks().iter().map(|t| t.key.as_str()).collect();
    assert_eq!(keys, keys_again);
    let mut unique = keys.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), keys.len());
}

#[test]
fn a_spans_task_is_the_single_span_request_optimise_takes() {
    let line = json_line();
    // The section change: span T106-T107 carries its own conductor.
    let task: serde_json::Value = serde_json::from_str(&line.tasks()[4].request).unwrap();
    assert_eq!(line.tasks()[4].span_ids, ["T106-T107"]);
    assert_eq!(task["conductor"], "acsr-lynx");
    assert_eq!(task["span"]["length_m"], 220.0);
    assert_eq!(task["span"]["tension"]["rts_percent"], 20.0);
    let first: serde_json::Value = serde_json::from_str(&line.tasks()[0].request).unwrap();
    assert_eq!(first["conductor"], "acsr-240-40");
    for t in line.tasks() {
        PreparedOptimisation::from_json(&t.request).unwrap();
    }
}

#[test]
fn units_in_csv_headers_equal_their_si_twins() {
    let feet = "id,length_ft,tension_kn,terrain\nA,1000,17.5,1\nB,820.5,15.25,2\n";
    let si = format!(
        "id,length_m,tension_n,terrain\nA,{},{},1\nB,{},{},2\n",
        1000.0 * 0.3048,
        17.5 * 1000.0,
        820.5 * 0.3048,
        15.25 * 1000.0
    );
    let a = PreparedLine::from_csv(feet, Some(SETTINGS)).unwrap();
    let b = PreparedLine::from_csv(&si, Some(SETTINGS)).unwrap();
    assert_eq!(tasks(&a), tasks(&b));
    // Pounds-force and H/w in feet likewise (NIST SP 811: 1 lbf = 4.4482216152605 N).
    let lbf = "id,length_m,tension_lbf\nA,300,4000\n";
    let n = format!(
        "id,length_m,tension_n\nA,300,{}\n",
        4000.0 * 4.4482216152605
    );
    assert_eq!(
        tasks(&PreparedLine::from_csv(lbf, Some(SETTINGS)).unwrap()),
        tasks(&PreparedLine::from_csv(&n, Some(SETTINGS)).unwrap())
    );
    let hw_ft = "id,length_m,h_over_w_ft\nA,300,5000\n";
    let hw_m = format!("id,length_m,h_over_w_m\nA,300,{}\n", 5000.0 * 0.3048);
    assert_eq!(
        tasks(&PreparedLine::from_csv(hw_ft, Some(SETTINGS)).unwrap()),
        tasks(&PreparedLine::from_csv(&hw_m, Some(SETTINGS)).unwrap())
    );
}

#[test]
fn what_exporters_do_is_read_as_the_plain_table() {
    let plain = example("line-two-sections.csv");
    let reference = tasks(&csv_line(&plain).unwrap());
    // A byte-order mark, CRLF, spaces around fields and headers, quoted
    // fields, blank lines at the end.
    let mut messy = String::from("\u{feff}");
    for (k, line) in plain.lines().enumerate() {
        let cells: Vec<String> = line
            .split(',')
            .enumerate()
            .map(|(i, c)| {
                if k > 0 && i == 0 {
                    format!(" \"{c}\" ")
                } else {
                    format!(" {c} ")
                }
            })
            .collect();
        messy.push_str(&cells.join(","));
        messy.push_str("\r\n");
    }
    messy.push_str("\r\n\r\n,,,,\r\n");
    assert_eq!(tasks(&csv_line(&messy).unwrap()), reference);
    // A European export: `;` separators and decimal commas.
    let european = "id;length_m;rts_percent\nA;285,5;18\nB;310;17,5\n";
    let english = "id,length_m,rts_percent\nA,285.5,18\nB,310,17.5\n";
    assert_eq!(
        tasks(&PreparedLine::from_csv(european, Some(SETTINGS)).unwrap()),
        tasks(&PreparedLine::from_csv(english, Some(SETTINGS)).unwrap())
    );
}

#[test]
fn every_bad_csv_row_is_reported_at_once_with_its_row_and_column() {
    let csv = "id,length_m,rts_percent,terrain\n\
               A,300,18,1\n\
               B,abc,18,1\n\
               C,300,150,1\n\
               D,2,18,1\n\
               A,300,18,9\n\
               E,300,,1\n";
    let e = PreparedLine::from_csv(csv, Some(SETTINGS)).err().unwrap();
    let found = paths(e);
    for want in [
        "row 3, column length_m",
        "row 6, column id",
        "row 7, column rts_percent",
    ] {
        assert!(
            found.iter().any(|p| p == want),
            "{want} missing from {found:?}"
        );
    }
    // Rows whose cells are numbers but not a real span are refused by the
    // single-span rules, at once with the others once the table reads.
    let csv = "id,length_m,rts_percent,terrain\nA,300,18,1\nC,300,150,1\nD,-3,18,1\nF,300,18,9\n";
    let found = paths(PreparedLine::from_csv(csv, Some(SETTINGS)).err().unwrap());
    assert_eq!(
        found,
        [
            "row 3, column rts_percent",
            "row 4, column length_m",
            "row 5, column terrain"
        ],
        "{found:?}"
    );
}

#[test]
fn every_bad_json_span_is_reported_at_once_with_its_path() {
    let line = r#"{
      "conductor": "acsr-240-40",
      "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false},
      "spans": [
        {"id": "A", "length_m": 300, "tension": {"rts_percent": 18}},
        {"id": "B", "length_m": -3, "tension": {"rts_percent": 18}},
        {"id": "C", "length_m": 300, "tension": {"rts_percent": 150}},
        {"id": "D", "length_m": 300, "tension": {"rts_percent": 18}, "conductor": "no-such"},
        {"id": "E", "length_m": 300, "tension": {"rts_percent": 18}, "sag_m": 3},
        {"id": "A", "length_m": 300, "tension": {"rts_percent": 18}}
      ]
    }"#;
    let found = paths(PreparedLine::from_json(line).err().unwrap());
    for want in ["spans[4].sag_m", "spans[5].id"] {
        assert!(
            found.iter().any(|p| p == want),
            "{want} missing from {found:?}"
        );
    }
    // With the shape right, each span's values are checked by the single-span rules.
    let line = r#"{
      "conductor": "acsr-240-40",
      "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false},
      "spans": [
        {"id": "A", "length_m": 300, "tension": {"rts_percent": 18}},
        {"id": "B", "length_m": -3, "tension": {"rts_percent": 18}},
        {"id": "C", "length_m": 300, "tension": {"rts_percent": 150}},
        {"id": "D", "length_m": 300, "tension": {"rts_percent": 18}, "conductor": "no-such"},
        {"id": "E", "length_m": 300, "tension": {"rts_percent": 18}}
      ]
    }"#;
    let found = paths(PreparedLine::from_json(line).err().unwrap());
    assert_eq!(
        found,
        [
            "spans[1].length_m",
            "spans[2].tension.rts_percent",
            "spans[3].conductor"
        ],
        "{found:?}"
    );
}

/// A span is refused for what a single span is refused for, in the same words.
#[test]
fn a_bad_span_has_the_single_span_optimisations_reason() {
    let single = r#"{"conductor": "acsr-240-40", "span": {"length_m": -3, "tension": {"rts_percent": 18}},
                    "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false}}"#;
    let single = reasons(PreparedOptimisation::from_json(single).err().unwrap());
    let line = r#"{"conductor": "acsr-240-40",
            "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false},
            "spans": [{"id": "A", "length_m": -3, "tension": {"rts_percent": 18}}]}"#;
    let line = reasons(PreparedLine::from_json(line).err().unwrap());
    assert_eq!(single.len(), 1);
    assert_eq!(single[0].0, "span.length_m");
    assert_eq!(
        line,
        [("spans[0].length_m".to_string(), single[0].1.clone())]
    );
}

#[test]
fn a_csv_without_settings_needs_a_conductor_column() {
    let e = PreparedLine::from_csv("id,length_m,rts_percent\nA,300,18\n", None)
        .err()
        .unwrap();
    assert_eq!(paths(e), ["column conductor"]);
    // With one, the optimiser's defaults are the settings.
    let line = PreparedLine::from_csv(
        "id,length_m,rts_percent,conductor\nA,300,18,acsr-240-40\n",
        None,
    )
    .unwrap();
    assert_eq!(line.tasks().len(), 1);
    // An empty conductor cell with no shared conductor names its cell.
    let e = PreparedLine::from_csv(
        "id,length_m,rts_percent,conductor\nA,300,18,acsr-240-40\nB,300,18,\n",
        None,
    )
    .err()
    .unwrap();
    assert_eq!(paths(e), ["row 3, column conductor"]);
}

#[test]
fn a_csv_needs_an_id_a_length_and_exactly_one_tension() {
    let e = PreparedLine::from_csv(
        "name,span_m,tension_n,rts_percent\nA,300,18000,18\n",
        Some(SETTINGS),
    )
    .err()
    .unwrap();
    assert_eq!(
        paths(e),
        ["column id", "column length_m", "row 1, column rts_percent"]
    );
}

#[test]
fn a_line_holds_at_most_its_bound_of_spans() {
    let span = r#"{"id": "S", "length_m": 300, "tension": {"rts_percent": 18}}"#;
    let many: Vec<String> = (0..=MAX_LINE_SPANS)
        .map(|i| span.replace("\"S\"", &format!("\"S{i}\"")))
        .collect();
    let line = format!(
        r#"{{"conductor": "acsr-240-40", "spans": [{}]}}"#,
        many.join(",")
    );
    assert_eq!(
        paths(PreparedLine::from_json(&line).err().unwrap()),
        ["spans"]
    );
    let mut csv = String::from("id,length_m,rts_percent\n");
    for i in 0..=MAX_LINE_SPANS {
        csv.push_str(&format!("S{i},300,18\n"));
    }
    assert_eq!(
        paths(PreparedLine::from_csv(&csv, Some(SETTINGS)).err().unwrap()),
        ["rows"]
    );
    let empty = r#"{"conductor": "acsr-240-40", "spans": []}"#;
    assert_eq!(
        paths(PreparedLine::from_json(empty).err().unwrap()),
        ["spans"]
    );
}

/// With shared scenario tensions, a span is judged at each and at its own.
#[test]
fn a_spans_own_tension_joins_the_shared_scenario_tensions() {
    let line = r#"{
      "conductor": "acsr-240-40",
      "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false,
                 "scenarios": {"tension_rts_percent": [15, 20, 25]}},
      "spans": [
        {"id": "on", "length_m": 300, "tension": {"rts_percent": 20}},
        {"id": "off", "length_m": 300, "tension": {"rts_percent": 22}},
        {"id": "newtons", "length_m": 300, "tension": {"newtons": 17500}}
      ]
    }"#;
    let line = PreparedLine::from_json(line).unwrap();
    let listed = |k: usize| -> Vec<f64> {
        let v: serde_json::Value = serde_json::from_str(&line.tasks()[k].request).unwrap();
        v["search"]["scenarios"]["tension_rts_percent"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert_eq!(listed(0), [15.0, 20.0, 25.0]);
    assert_eq!(listed(1), [15.0, 20.0, 25.0, 22.0]);
    // 17.5 kN of an 86.4 kN RTS is 20.254… % RTS, to 0.01 %: 20.25.
    assert_eq!(listed(2), [15.0, 20.0, 25.0, 20.25]);
}

#[test]
fn one_model_for_line_gives_a_task_per_distinct_span_and_candidate() {
    let line = r#"{
      "conductor": "acsr-240-40",
      "one_model_for_line": true,
      "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false,
                 "dampers": ["thesis-4r", "rte-z5"]},
      "spans": [
        {"id": "A", "length_m": 300, "tension": {"rts_percent": 18}},
        {"id": "B", "length_m": 300, "tension": {"rts_percent": 18}},
        {"id": "C", "length_m": 250, "tension": {"rts_percent": 18}}
      ]
    }"#;
    let line = PreparedLine::from_json(line).unwrap();
    assert_eq!(line.tasks().len(), 4);
    let models: Vec<String> = line
        .tasks()
        .iter()
        .map(|t| {
            let v: serde_json::Value = serde_json::from_str(&t.request).unwrap();
            v["search"]["dampers"].to_string()
        })
        .collect();
    assert_eq!(
        models,
        [
            r#"["thesis-4r"]"#,
            r#"["rte-z5"]"#,
            r#"["thesis-4r"]"#,
            r#"["rte-z5"]"#
        ]
    );
    // A mass split has no one model to compare.
    let split = r#"{
      "conductor": "acsr-240-40",
      "one_model_for_line": true,
      "search": {"dampers": {"mass_split": {"total_kg": [1.5, 5.0], "ratio": [1.0, 3.0], "base": "thesis-4r"}}},
      "spans": [{"id": "A", "length_m": 300, "tension": {"rts_percent": 18}}]
    }"#;
    assert_eq!(
        paths(PreparedLine::from_json(split).err().unwrap()),
        ["one_model_for_line"]
    );
}

#[test]
fn a_us_line_names_its_us_fields() {
    let line = r#"{
      "units": "us",
      "conductor": "acsr-drake",
      "search": {"max_per_end": 1, "particles": 4, "iterations": 1, "verify": false},
      "spans": [
        {"id": "A", "length_ft": 900, "tension": {"lbf": 6300}},
        {"id": "B", "length_ft": 2, "tension": {"lbf": 6300}}
      ]
    }"#;
    let found = paths(PreparedLine::from_json(line).err().unwrap());
    assert_eq!(found, ["spans[1].length_ft"]);
}

#[test]
fn a_line_request_refuses_a_single_spans_fields() {
    let line = r#"{"conductor": "acsr-240-40", "span": {"length_m": 300, "tension": {"rts_percent": 18}},
                  "dampers": [], "spans": [{"id": "A", "length_m": 300, "tension": {"rts_percent": 18}}]}"#;
    assert_eq!(
        paths(PreparedLine::from_json(line).err().unwrap()),
        ["span", "dampers"]
    );
}

/// A candidate named twice in `search.dampers` is one computation per span,
/// not two tasks under one key (a shared store keys tasks uniquely).
#[test]
fn a_candidate_named_twice_is_one_task_per_span() {
    let mut v: serde_json::Value =
        serde_json::from_str(&example("line-two-sections.json")).unwrap();
    v["one_model_for_line"] = serde_json::json!(true);
    v["search"]["dampers"] = serde_json::json!(["rte-z5", "thesis-4r", "rte-z5"]);
    let line = PreparedLine::from_json(&v.to_string()).unwrap();
    let keys: std::collections::HashSet<String> =
        line.tasks().iter().map(|t| t.key.clone()).collect();
    assert_eq!(keys.len(), line.tasks().len(), "keys repeat");
    assert_eq!(
        line.tasks().len(),
        7 * 2,
        "7 distinct spans × 2 distinct models"
    );
}
