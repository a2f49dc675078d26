//! Input layer: the damper impedance request, as sent over HTTP and as the
//! CLI's `stockbridge impedance DAMPER.json|ID` argument.

use serde_json::json;
use stockbridge::catalogue::Catalogue;
use stockbridge::input::{parse_impedance_cli, parse_impedance_request, FieldError, InputError};

fn invalid(r: Result<stockbridge::input::ImpedanceRequest, InputError>) -> Vec<FieldError> {
    match r {
        Err(InputError::Invalid(e)) => {
            assert!(!e.is_empty());
            e
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
}

fn assert_error(errors: &[FieldError], path: &str, needle: &str) {
    assert!(
        errors
            .iter()
            .any(|e| e.path == path && e.reason.contains(needle)),
        "no error at {path} containing {needle:?} in {errors:#?}"
    );
}

#[test]
fn request_with_catalogue_id() {
    let r = parse_impedance_request(
        r#"{"damper": "thesis-4r", "from_hz": 5, "to_hz": 60, "points": 50}"#,
    )
    .unwrap();
    assert_eq!(r.damper.id.as_deref(), Some("thesis-4r"));
    assert_eq!((r.from_hz, r.to_hz, r.points), (5.0, 60.0, 50));
    assert_eq!(r.damper.arms[0].loss_factor, 0.1);
    assert!(r.assumptions.iter().any(|a| a.contains("loss_factor")));
}

#[test]
fn request_defaults_points_and_range() {
    let r =
        parse_impedance_request(r#"{"damper": "rte-sdm", "from_hz": 10, "to_hz": 80}"#).unwrap();
    assert_eq!(r.points, 200);
    assert!(r.assumptions.iter().any(|a| a.contains("200 frequencies")));
    let r = parse_impedance_request(r#"{"damper": "rte-sdm"}"#).unwrap();
    assert_eq!((r.from_hz, r.to_hz), (5.0, 100.0));
    assert!(r.assumptions.iter().any(|a| a.contains("5-100 Hz")));
    // rte-sdm leaves clamp height and inertia null.
    assert_eq!(r.damper.clamp_height_m, 0.05);
    assert!(r.assumptions.iter().any(|a| a.contains("clamp_height_m")));
}

#[test]
fn request_with_damper_object() {
    let mut damper = serde_json::to_value(Catalogue::get().damper("rte-z5").unwrap()).unwrap();
    damper["clamp_height_m"] = json!(0.04);
    let body = json!({"damper": damper, "from_hz": 1, "to_hz": 2, "points": 2});
    let r = parse_impedance_request(&body.to_string()).unwrap();
    assert_eq!(r.damper.clamp_height_m, 0.04);
    assert_eq!(r.damper.arms[1].cg_offset_m, 0.01);
}

#[test]
fn request_range_and_points_checks() {
    let e = invalid(parse_impedance_request(
        r#"{"damper": "thesis-4r", "from_hz": 50, "to_hz": 10, "points": 1}"#,
    ));
    assert_error(&e, "to_hz", "must exceed from_hz");
    assert_error(&e, "points", "between 2 and 10000");
    let e = invalid(parse_impedance_request(
        r#"{"damper": "nope", "from_hz": 0, "to_hz": 10, "points": 20000}"#,
    ));
    assert_error(&e, "damper", "unknown damper id \"nope\"");
    assert_error(&e, "from_hz", "must be positive");
    assert_error(&e, "points", "between 2 and 10000");
    assert_eq!(e.len(), 3);
}

#[test]
fn request_damper_record_errors_have_paths() {
    let mut damper = serde_json::to_value(Catalogue::get().damper("thesis-4r").unwrap()).unwrap();
    damper["arms"][1]["length_m"] = json!(-0.2);
    let body = json!({"damper": damper});
    let e = invalid(parse_impedance_request(&body.to_string()));
    assert_error(&e, "damper.arms[1].length_m", "must be positive");
    let e = invalid(parse_impedance_request(
        r#"{"damper": "thesis-4r", "to_hz": "high"}"#,
    ));
    assert_error(&e, "to_hz", "invalid type");
    let e = invalid(parse_impedance_request(r#"{"from_hz": 1}"#));
    assert_error(&e, "damper", "missing");
}

#[test]
fn request_malformed_is_400() {
    let err = parse_impedance_request("{\"damper\": ").unwrap_err();
    assert!(matches!(err, InputError::Malformed(_)));
}

#[test]
fn cli_bare_id() {
    let r = parse_impedance_cli("thesis-validation\n").unwrap();
    assert_eq!(r.damper.id.as_deref(), Some("thesis-validation"));
    assert_eq!((r.from_hz, r.to_hz, r.points), (5.0, 100.0, 200));
    let r = parse_impedance_cli("\"rte-z5\"").unwrap();
    assert_eq!(r.damper.id.as_deref(), Some("rte-z5"));
    let e = invalid(parse_impedance_cli("damper.json"));
    assert_error(&e, "damper", "known ids: thesis-validation");
    let e = invalid(parse_impedance_cli("   "));
    assert_error(&e, "damper", "give a damper");
}

#[test]
fn cli_bare_damper_object_paths_start_at_its_root() {
    let text = serde_json::to_string_pretty(Catalogue::get().damper("rte-sdm").unwrap()).unwrap();
    let r = parse_impedance_cli(&text).unwrap();
    assert_eq!(r.damper.id.as_deref(), Some("rte-sdm"));
    assert_eq!((r.from_hz, r.to_hz), (5.0, 100.0));

    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["arms"][0]["ei_nm2"] = json!(0);
    v["clamp_mass_kg"] = json!(-2);
    let e = invalid(parse_impedance_cli(&v.to_string()));
    assert_error(&e, "arms[0].ei_nm2", "must be positive");
    assert_error(&e, "clamp_mass_kg", "must not be negative");
    v["arms"][0]["colour"] = json!("grey");
    let e = invalid(parse_impedance_cli(&v.to_string()));
    assert_error(&e, "arms[0].colour", "unknown field");
}

#[test]
fn cli_full_request_object() {
    let r = parse_impedance_cli(r#" {"damper": "thesis-4r", "from_hz": 2, "to_hz": 3}"#).unwrap();
    assert_eq!((r.from_hz, r.to_hz), (2.0, 3.0));
}

#[test]
fn cli_malformed_json_is_malformed() {
    assert!(matches!(
        parse_impedance_cli("{\"arms\": ["),
        Err(InputError::Malformed(_))
    ));
}
