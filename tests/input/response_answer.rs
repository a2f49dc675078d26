//! The response answer a person reads (issue 10 item 5): the summary heads
//! the JSON and agrees with every row computed, `response.detail` cuts only
//! the serialised rows (to those at the governing frequencies by default),
//! the strain plot and the fatigue summary still read every row, and a bad
//! detail is a field error at `response.detail`.

use serde_json::{json, Value};
use stockbridge::input::InputError;
use stockbridge::operations::{self, OperationError, Prepare, PreparedResponse, ResponseOutputs};

/// The shipped damped example: 372 m ACSR 240/40, a thesis damper per end.
fn damped_example() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/acsr-240-40-372m.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The example with `response` options set.
fn with_response(options: Value) -> Value {
    let mut case = damped_example();
    case["response"] = options;
    case
}

/// The JSON answer of a case, as a client reads it.
fn answer_json(case: &Value) -> Value {
    let out = operations::response(&case.to_string()).unwrap();
    serde_json::to_value(&out).unwrap()
}

fn rows(answer: &Value) -> &Vec<Value> {
    answer["resonances"].as_array().unwrap()
}

/// The largest counted ratio over the listed rows: (ratio, frequency, location, x).
fn worst_of_rows(answer: &Value) -> (f64, f64, String, f64) {
    let mut worst: Option<(f64, f64, String, f64)> = None;
    for r in rows(answer) {
        for c in r["clamps"].as_array().unwrap() {
            let ratio = c["ratio"].as_f64().unwrap();
            if c["counted"] == json!(true) && worst.as_ref().is_none_or(|w| ratio > w.0) {
                worst = Some((
                    ratio,
                    r["frequency_hz"].as_f64().unwrap(),
                    c["location"].as_str().unwrap().to_string(),
                    c["x_m"].as_f64().unwrap(),
                ));
            }
        }
    }
    worst.unwrap()
}

#[test]
fn the_summary_comes_first_and_its_worst_is_the_worst_of_every_row() {
    let case = with_response(json!({"detail": "all"}));
    let text = serde_json::to_string(&operations::response(&case.to_string()).unwrap()).unwrap();
    assert!(
        text.starts_with(r#"{"summary":{"model":"#),
        "{}",
        &text[..80]
    );
    let all: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        rows(&all).len(),
        120,
        "detail all keeps every grid frequency"
    );
    let s = &all["summary"];
    let (ratio, frequency_hz, location, x_m) = worst_of_rows(&all);
    let w = &s["worst"];
    assert_eq!(w["ratio"].as_f64().unwrap(), ratio);
    assert_eq!(w["frequency_hz"].as_f64().unwrap(), frequency_hz);
    assert_eq!(w["location"].as_str().unwrap(), location);
    assert_eq!(w["x_m"].as_f64().unwrap(), x_m);
    assert_eq!(w["ratio"], all["worst"]["ratio"]);
    assert_eq!(w["strain_pp_ue"], all["worst"]["strain_pp_ue"]);
    // The README's 1.66 at the damper clamp's outer side, 59 Hz, 7 m/s.
    assert_eq!(location, "damper 1 outer");
    assert!((x_m - 1.1).abs() < 1e-12);
    assert_eq!(s["limit_strain_pp_ue"], json!(150.0));
    assert_eq!(s["verdict"], "exceeds_limit");
    assert!((s["margin"].as_f64().unwrap() - (1.0 - ratio)).abs() < 1e-15);
    assert_eq!(s["model"], "travelling_wave");
    assert_eq!(s["band_wind_speed_m_s"], json!([1.0, 7.0]));
    assert_eq!(s["band_hz"], all["band_hz"]);
    let dampers = s["span"]["dampers"].as_array().unwrap();
    assert_eq!(dampers.len(), 2);
    assert_eq!(dampers[1]["end"], "B");
    assert_eq!(dampers[1]["distance_m"], json!(1.1));
    assert_eq!(dampers[1]["outer_arm"], "left");
    assert_eq!(s["span"]["tension_rts_percent"], json!(20.0));
}

#[test]
fn the_default_detail_lists_only_the_governing_rows() {
    let all = answer_json(&with_response(json!({"detail": "all"})));
    let default = answer_json(&damped_example());
    assert_eq!(default["detail"], "worst");
    let governing = default["summary"]["governing"].as_array().unwrap();
    assert_eq!(governing.len(), 3, "response.governing defaults to 3");
    assert_eq!(rows(&default).len(), governing.len());
    // The rows are the governing frequencies' rows of `all`, in band order.
    let frequencies = |a: &Value| -> Vec<f64> {
        rows(a)
            .iter()
            .map(|r| r["frequency_hz"].as_f64().unwrap())
            .collect()
    };
    let listed = frequencies(&default);
    assert!(listed.windows(2).all(|w| w[0] < w[1]), "{listed:?}");
    for g in governing {
        assert!(listed.contains(&g["frequency_hz"].as_f64().unwrap()), "{g}");
    }
    for row in rows(&default) {
        assert!(rows(&all).contains(row), "a listed row differs from all's");
    }
    // Largest first, the first the worst; the summary does not depend on the detail.
    assert_eq!(governing[0], default["summary"]["worst"]);
    assert_eq!(default["summary"], all["summary"]);
    assert_eq!(default["worst"], all["worst"]);
    assert_eq!(worst_of_rows(&default), worst_of_rows(&all));
    let size = |v: &Value| v.to_string().len();
    assert!(
        size(&default) * 20 < size(&all),
        "default {} bytes, all {} bytes",
        size(&default),
        size(&all)
    );
    assert!(default["assumptions"].as_array().unwrap().iter().any(|a| a
        .as_str()
        .unwrap()
        .starts_with("response.detail: not given")));
    assert!(!all["assumptions"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a.as_str().unwrap().starts_with("response.detail")));
}

#[test]
fn response_governing_sets_how_many_rows_the_default_lists() {
    let one = answer_json(&with_response(json!({"governing": 1})));
    assert_eq!(rows(&one).len(), 1);
    assert_eq!(one["summary"]["governing"].as_array().unwrap().len(), 1);
    let five = answer_json(&with_response(json!({"governing": 5, "points": 60})));
    let governing = five["summary"]["governing"].as_array().unwrap();
    assert_eq!(rows(&five).len(), governing.len());
    assert!(governing.len() <= 5 && governing.len() >= 3);
    let ratios: Vec<f64> = governing
        .iter()
        .map(|g| g["ratio"].as_f64().unwrap())
        .collect();
    assert!(ratios.windows(2).all(|w| w[0] >= w[1]), "{ratios:?}");
}

#[test]
fn a_harmonic_balance_answer_lists_every_solved_frequency() {
    let case = with_response(json!({"model": "harmonic_balance", "governing": 2}));
    let answer = answer_json(&case);
    assert_eq!(answer["summary"]["model"], "harmonic_balance");
    assert_eq!(rows(&answer).len(), 2);
    assert_eq!(answer["summary"]["governing"].as_array().unwrap().len(), 2);
    let (ratio, ..) = worst_of_rows(&answer);
    assert_eq!(answer["summary"]["worst"]["ratio"].as_f64().unwrap(), ratio);
}

#[test]
fn a_span_too_short_for_the_judge_is_summarised_as_modal() {
    let case = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 3, "tension": {"rts_percent": 20}},
        "dampers": [{"damper": "thesis-4r", "end": "A", "distance_m": 1.0}],
        "response": {"detail": "all"}
    });
    let answer = answer_json(&case);
    assert_eq!(answer["model"], "travelling_wave");
    assert_eq!(answer["summary"]["model"], "modal");
    let governing = answer["summary"]["governing"].as_array().unwrap();
    assert!(!governing.is_empty());
    assert_eq!(governing[0], answer["summary"]["worst"]);
}

#[test]
fn the_plot_and_the_fatigue_summary_read_every_row_whatever_the_detail() {
    let run = |detail: &str| {
        let mut case = with_response(json!({"detail": detail}));
        case["wind"]["distribution"] = json!({"weibull": {"shape": 2, "scale_m_s": 4}});
        PreparedResponse::from_json(&case.to_string())
            .unwrap()
            .compute(ResponseOutputs {
                strain_svg: true,
                envelope_svg: false,
            })
            .unwrap()
    };
    let (worst, all) = (run("worst"), run("all"));
    assert_eq!(worst.strain_svg(), all.strain_svg());
    assert_eq!(worst.answer().fatigue, all.answer().fatigue);
    assert!(worst.answer().fatigue.is_some());
    assert_eq!(worst.answer().response, all.answer().response);
    assert_eq!(worst.answer().response.resonances.len(), 120);
    assert_eq!(worst.answer().listed_resonances().len(), 3);
}

#[test]
fn a_bad_detail_is_an_error_at_response_detail() {
    for bad in [json!("some"), json!(3)] {
        let case = with_response(json!({ "detail": bad }));
        match PreparedResponse::from_json(&case.to_string()) {
            Err(OperationError::Input(InputError::Invalid(errors))) => {
                assert_eq!(errors.len(), 1, "{errors:?}");
                assert_eq!(errors[0].path, "response.detail", "{bad}: {errors:?}");
            }
            Err(e) => panic!("{bad}: expected a field error, got {e:?}"),
            Ok(_) => panic!("{bad} was accepted"),
        }
    }
    let case = with_response(json!({"detail": "every"}));
    let Err(e) = PreparedResponse::from_json(&case.to_string()) else {
        panic!("accepted");
    };
    let reason = &e_reasons(e)[0];
    assert!(
        reason.contains("`worst`") && reason.contains("`all`"),
        "{reason}"
    );
}

fn e_reasons(e: OperationError) -> Vec<String> {
    match e {
        OperationError::Input(i) => i.field_errors().iter().map(|f| f.reason.clone()).collect(),
        other => panic!("{other:?}"),
    }
}

/// The service's most dampers (4 per end) and a wind climate still fit one screen.
#[test]
fn the_text_of_a_crowded_span_fits_one_screen() {
    let mut case = with_response(json!({"points": 40}));
    let damper = |end: &str, d: f64| json!({"damper": "thesis-4r", "end": end, "distance_m": d});
    case["dampers"] = json!([1.1, 2.0, 3.0, 4.0]
        .iter()
        .flat_map(|&d| [damper("A", d), damper("B", d)])
        .collect::<Vec<_>>());
    case["wind"]["distribution"] = json!({"weibull": {"shape": 2, "scale_m_s": 4}});
    let out = operations::response(&case.to_string()).unwrap();
    let text = operations::text::response_text(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() <= 30, "{} lines:\n{text}", lines.len());
    for line in &lines {
        assert!(line.chars().count() <= 100, "too wide: {line:?}");
        assert!(!line.ends_with('…'), "cut: {line:?}");
    }
    for n in 1..=8 {
        assert!(
            text.contains(&format!("#{n} thesis-4r")),
            "#{n} missing:\n{text}"
        );
    }
    assert!(text.contains("Fatigue"), "{text}");
}
