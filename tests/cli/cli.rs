//! The command line as a user meets it: every shipped example gives modes,
//! `-` reads stdin, the impedance curve takes an id or a file, and bad input
//! exits non-zero with the field paths on stderr (never a panic).

use std::io::Write;
use std::process::{Command, Stdio};

pub(crate) fn stockbridge(args: &[&str], stdin: Option<&str>) -> (bool, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_stockbridge"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    } else {
        drop(child.stdin.take());
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_example_case_gives_modes() {
    let mut seen = 0;
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/examples")).unwrap() {
        let path = entry.unwrap().path();
        // A measured curve (`measured-*.json`) is an identify request, not a case.
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        // A line request (`line-*.json`) is tested in tests/cli/line.rs.
        if path.extension().is_some_and(|e| e == "json")
            && !name.starts_with("measured-")
            && !name.starts_with("line-")
        {
            let (ok, out, err) = stockbridge(&["modes", path.to_str().unwrap()], None);
            assert!(ok, "{}: {err}", path.display());
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            let modes = v["modes"].as_array().unwrap();
            assert!(!modes.is_empty(), "{}", path.display());
            assert!(modes[0]["frequency_hz"].as_f64().unwrap() > 0.0);
            assert!(v["dofs"].as_u64().unwrap() > 0);
            assert!(v["assumptions"].is_array());
            seen += 1;
        }
    }
    assert!(seen >= 5);
}

#[test]
fn thesis_table_4_1_example_reproduces_first_mode() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/thesis-table-4-1-13m.json"
    );
    let (ok, out, _) = stockbridge(&["modes", path], None);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f1 = v["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!((f1 - 5.2185).abs() / 5.2185 < 1e-4, "{f1}");
}

#[test]
fn stdin_dash_reads_the_case() {
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": 50, "tension": {"rts_percent": 20}}, "modes": {"count": 3}}"#;
    let (ok, out, err) = stockbridge(&["modes", "-"], Some(case));
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["modes"].as_array().unwrap().len(), 3);
}

#[test]
fn bad_case_exits_nonzero_with_field_paths() {
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": -5, "tension": {"rts_percent": 20}},
                   "dampers": [{"damper": "thesis-4r", "end": "A", "distance_m": 1.1, "outer_arm": "middle"}]}"#;
    let (ok, out, err) = stockbridge(&["modes", "-"], Some(case));
    assert!(!ok);
    assert!(out.is_empty());
    assert!(err.contains("span.length_m"), "{err}");
    assert!(err.contains("dampers[0].outer_arm"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn malformed_json_and_missing_file_fail_cleanly() {
    for (args, stdin) in [
        (vec!["modes", "-"], Some("{not json")),
        (vec!["modes", "/nonexistent/case.json"], None),
    ] {
        let (ok, _, err) = stockbridge(&args, stdin);
        assert!(!ok);
        assert!(!err.contains("panicked"), "{err}");
        assert!(err.starts_with("stockbridge:"), "{err}");
    }
}

#[test]
fn impedance_by_id_and_by_file() {
    let (ok, out, err) = stockbridge(&["impedance", "thesis-4r"], None);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let points = v["points"].as_array().unwrap();
    assert!(points.len() >= 2);
    for p in points {
        assert!(p["impedance_ns_m"]["magnitude"].as_f64().unwrap() > 0.0);
        assert!(p["power_w_at_0_1_m_s"].as_f64().unwrap() >= 0.0);
    }
    let request = r#"{"damper": "rte-z5", "from_hz": 10, "to_hz": 20, "points": 5}"#;
    let (ok, out, err) = stockbridge(&["impedance", "-"], Some(request));
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["points"].as_array().unwrap().len(), 5);
    let (ok, _, err) = stockbridge(&["impedance", "no-such-damper"], None);
    assert!(!ok);
    assert!(err.contains("damper"), "{err}");
}

#[test]
fn response_and_impedance_write_their_svg_plots() {
    let dir = std::env::temp_dir().join(format!("stockbridge-cli-svg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let imp = dir.join("impedance.svg");
    let (ok, _, err) = stockbridge(
        &["impedance", "rte-sdm", "--svg", imp.to_str().unwrap()],
        None,
    );
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&imp).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": 80, "tension": {"rts_percent": 20}},
                   "dampers": [{"damper": "thesis-4r", "end": "A", "distance_m": 1.1}], "response": {"model": "travelling_wave", "points": 20}}"#;
    let resp = dir.join("strain.svg");
    let envelope = dir.join("envelope.svg");
    let (ok, out, err) = stockbridge(
        &[
            "response",
            "-",
            "--svg",
            resp.to_str().unwrap(),
            "--envelope-svg",
            envelope.to_str().unwrap(),
        ],
        Some(case),
    );
    assert!(ok, "{err}");
    assert!(
        serde_json::from_str::<serde_json::Value>(&out).unwrap()["worst"]["ratio"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let text = std::fs::read_to_string(&resp).unwrap();
    assert!(text.contains("bare span") && text.contains("with the dampers given"));
    let text = std::fs::read_to_string(&envelope).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("worst resonance"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 10 item 5: `--format text` is one screen a line engineer reads.
#[test]
fn response_text_of_the_damped_example_fits_one_screen() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/acsr-240-40-372m.json"
    );
    let (ok, out, err) = stockbridge(&["response", path, "--format", "text"], None);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines.len() <= 30, "{} lines:\n{out}", lines.len());
    for line in &lines {
        assert!(line.chars().count() <= 100, "too wide: {line:?}");
    }
    let (ok, json, err) = stockbridge(&["response", path], None);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let s = &v["summary"];
    assert_eq!(s["verdict"], "exceeds_limit", "{s}");
    for needle in [
        "acsr-240-40",
        "372.00 m",
        "20.0 % RTS",
        "end A: #1 thesis-4r at 1.10 m, outer arm left",
        "end B: #2 thesis-4r at 1.10 m, outer arm left",
        "travelling wave",
        "1.0–7.0 m/s",
        "EXCEEDS the limit",
        "damper 1 outer, x = 1.10 m, at 59.13 Hz",
        "against 150.0 µε pp",
    ] {
        assert!(out.contains(needle), "{needle:?} missing:\n{out}");
    }
    // The three governing frequencies, each with its worst clamp.
    for g in s["governing"].as_array().unwrap() {
        let row = format!("{:.2} Hz", g["frequency_hz"].as_f64().unwrap());
        let line = lines.iter().find(|l| l.trim_start().starts_with(&row));
        let line = line.unwrap_or_else(|| panic!("{row} missing:\n{out}"));
        assert!(line.contains(g["location"].as_str().unwrap()), "{line}");
    }
    let count = v["assumptions"].as_array().unwrap().len();
    assert!(
        out.contains(&format!("{count} assumptions: see JSON")),
        "{out}"
    );
}

#[test]
fn response_format_json_is_the_default_and_other_formats_are_refused() {
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": 80, "tension": {"rts_percent": 20}}, "response": {"points": 10}}"#;
    let (ok, default, err) = stockbridge(&["response", "-"], Some(case));
    assert!(ok, "{err}");
    let (ok, json, err) = stockbridge(&["response", "-", "--format", "json"], Some(case));
    assert!(ok, "{err}");
    assert_eq!(default, json);
    // Refused before the case is read (so no stdin is offered).
    let (ok, out, err) = stockbridge(&["response", "-", "--format", "xml"], None);
    assert!(!ok && out.is_empty());
    assert!(err.contains("--format") && err.contains("text"), "{err}");
}

#[test]
fn a_bad_response_detail_names_its_field() {
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": 80, "tension": {"rts_percent": 20}}, "response": {"detail": "everything"}}"#;
    let (ok, out, err) = stockbridge(&["response", "-"], Some(case));
    assert!(!ok && out.is_empty());
    assert!(err.contains("response.detail"), "{err}");
}
