//! `stockbridge line` as a user meets it: a JSON line and its CSV twin give
//! the same rows, each row is the answer `optimise` gives for that span
//! alone, the CSV and text answers carry the same rows, and a bad table
//! exits non-zero naming every bad row and column (nothing computed).
//! The search is cheap (few particles, one count, no cross-check): what is
//! tested is the line around it, not the optimiser.

use super::cli::stockbridge;
use serde_json::{json, Value};

/// The shared settings of the test line.
fn settings() -> Value {
    json!({
        "conductor": "acsr-240-40",
        "wind": {"speed_m_s": [1, 7], "strouhal": 0.185, "power_curve": "cigre"},
        "self_damping": {"law": "kraus-hagedorn-1991"},
        "limit": {"strain_pp_ue": 150},
        "search": {"max_per_end": 1, "dampers": ["rte-z5"], "particles": 4,
                   "iterations": 1, "verify": false, "seed": 1}
    })
}

/// Three spans, the first and the last equal.
const SPANS: [(&str, f64, f64); 3] = [
    ("S1", 160.0, 18.0),
    ("S2", 185.0, 18.0),
    ("S3", 160.0, 18.0),
];

fn line_json() -> String {
    let mut v = settings();
    v["spans"] = SPANS
        .iter()
        .map(|(id, l, t)| json!({"id": id, "length_m": l, "tension": {"rts_percent": t}}))
        .collect();
    v.to_string()
}

fn line_csv() -> String {
    let mut csv = String::from("id,length_m,rts_percent\n");
    for (id, l, t) in SPANS {
        csv.push_str(&format!("{id},{l},{t}\n"));
    }
    csv
}

/// A file in the temp directory, unique to this process.
fn temp_file(name: &str, text: &str) -> String {
    let path = std::env::temp_dir().join(format!("stockbridge-line-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

fn distances(row: &Value, end: &str) -> Vec<f64> {
    row["distances_m"][end]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_f64().unwrap())
        .collect()
}

#[test]
fn each_row_is_the_single_span_optimise_answer_and_the_csv_twin_agrees() {
    let json_path = temp_file("line.json", &line_json());
    let (ok, out, err) = stockbridge(&["line", &json_path], None);
    assert!(ok, "{err}");
    let line: Value = serde_json::from_str(&out).unwrap();
    let rows = line["spans"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(line["summary"]["computations"], 2);
    // Progress per span on stderr is drawn by the bar (cleared at the end);
    // the answer itself is on stdout only.
    for (k, (id, length_m, rts)) in SPANS.iter().enumerate().take(2) {
        let mut single = settings();
        single["span"] = json!({"length_m": length_m, "tension": {"rts_percent": rts}});
        let path = temp_file(&format!("span-{k}.json"), &single.to_string());
        let (ok, out, err) = stockbridge(&["optimise", &path], None);
        assert!(ok, "{err}");
        let alone: Value = serde_json::from_str(&out).unwrap();
        let row = &rows[k];
        assert_eq!(row["id"], *id);
        assert_eq!(row["verdict"], alone["verdict"]);
        let design = if alone["verdict"] == "recommended" {
            &alone["recommended"]
        } else {
            &alone["best"]
        };
        assert_eq!(row["per_end"], design["per_end"]);
        assert_eq!(row["worst_ratio"], design["worst_ratio"]);
        assert_eq!(row["governing_scenario"], design["worst"]["scenario"]);
        let mut a = Vec::new();
        let mut b = Vec::new();
        for d in design["dampers"].as_array().unwrap() {
            let x = d["distance_m"].as_f64().unwrap();
            if d["end"] == "A" {
                a.push(x)
            } else {
                b.push(x)
            }
        }
        assert_eq!(distances(row, "a"), a);
        assert_eq!(distances(row, "b"), b);
    }
    // S3 is S1: one computation, the same row.
    let mut s3 = rows[2].clone();
    s3["id"] = json!("S1");
    assert_eq!(s3, rows[0]);

    // The CSV twin with its settings file: the same rows as CSV, one per span.
    let csv_path = temp_file("line.csv", &line_csv());
    let settings_path = temp_file("settings.json", &settings().to_string());
    let (ok, out, err) = stockbridge(
        &[
            "line",
            &csv_path,
            "--settings",
            &settings_path,
            "--format",
            "csv",
        ],
        None,
    );
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "id,verdict,dampers_a,dampers_b,distances_a_m,distances_b_m,damper,worst_ratio,governing_scenario,why"
    );
    assert_eq!(lines.len(), 4, "{out}");
    let mut reader = csv::Reader::from_reader(out.as_bytes());
    for (record, row) in reader.records().zip(rows) {
        let record = record.unwrap();
        assert_eq!(&record[0], row["id"].as_str().unwrap());
        assert_eq!(&record[1], row["verdict"].as_str().unwrap());
        assert_eq!(
            record[2].parse::<u64>().unwrap(),
            row["per_end"][0].as_u64().unwrap()
        );
        assert_eq!(
            record[3].parse::<u64>().unwrap(),
            row["per_end"][1].as_u64().unwrap()
        );
        // Each end's distances in one cell, printed on the 0.01 m grid they lie on.
        let printed: Vec<String> = distances(row, "a")
            .iter()
            .map(|d| format!("{d:.2}"))
            .collect();
        assert_eq!(&record[4], printed.join(";"));
        let printed: Vec<String> = distances(row, "b")
            .iter()
            .map(|d| format!("{d:.2}"))
            .collect();
        assert_eq!(&record[5], printed.join(";"));
        // The ratio to three decimals, as every text answer prints one.
        assert_eq!(
            &record[7],
            format!("{:.3}", row["worst_ratio"].as_f64().unwrap())
        );
    }
}

#[test]
fn the_text_answer_is_the_table_and_the_summary() {
    // One span only: the table's shape, not the optimiser, is tested.
    let mut v = settings();
    v["spans"] = json!([{"id": "S1", "length_m": 160.0, "tension": {"rts_percent": 18.0}}]);
    let path = temp_file("text.json", &v.to_string());
    let (ok, out, err) = stockbridge(&["line", &path, "--format", "text"], None);
    assert!(ok, "{err}");
    assert!(out.starts_with("Line: 1 spans (1 computations)"), "{out}");
    assert!(out.contains("from clamp A (m)"), "{out}");
    assert!(out.lines().any(|l| l.starts_with("S1 ")), "{out}");
    assert!(out.contains("Dampers on the protected spans:"), "{out}");
}

#[test]
fn a_bad_table_exits_non_zero_naming_every_bad_row_before_computing() {
    let csv = "id,length_m,rts_percent\nS1,160,18\nS2,abc,18\nS3,160,150\n";
    let csv_path = temp_file("bad.csv", csv);
    let settings_path = temp_file("bad-settings.json", &settings().to_string());
    let (ok, out, err) = stockbridge(&["line", &csv_path, "--settings", &settings_path], None);
    assert!(!ok);
    assert!(out.is_empty());
    assert!(err.contains("row 3, column length_m"), "{err}");
    // The number row is read only when the table reads: fix it and the
    // next problem is named at its row and column.
    let csv_path = temp_file(
        "bad2.csv",
        "id,length_m,rts_percent\nS1,160,18\nS3,160,150\n",
    );
    let (ok, _, err) = stockbridge(&["line", &csv_path, "--settings", &settings_path], None);
    assert!(!ok);
    assert!(err.contains("row 3, column rts_percent"), "{err}");
    // No settings and no conductor column.
    let (ok, _, err) = stockbridge(&["line", &csv_path], None);
    assert!(!ok);
    assert!(err.contains("column conductor"), "{err}");
    // --settings belongs to a CSV line.
    let json_path = temp_file("bad.json", &line_json());
    let (ok, _, err) = stockbridge(&["line", &json_path, "--settings", &settings_path], None);
    assert!(!ok);
    assert!(err.contains("--settings"), "{err}");
}
