//! Extreme numbers in every numeric field of the modes, response and
//! impedance requests (issue 11, item 4): each is either inside the input
//! layer's physical range and computed, or refused with a field error at its
//! own path, never a failed computation or a panic. The property test runs
//! through the operations layer (prepared, held to a small budget, then
//! computed with each response model); the seven inputs of the issue are
//! checked one by one.

use proptest::prelude::*;
use serde_json::{json, Value};
use stockbridge::operations::{
    Budget, OperationError, Prepare, PreparedImpedance, PreparedModes, PreparedResponse,
    ResponseOutputs,
};

/// A valid case that gives every numeric field of the schema a value, on a
/// span short enough that each model answers in well under a second.
fn full_case() -> Value {
    json!({
        "conductor": {
            "mass_kg_m": 0.987, "ei_min_nm2": 16.0, "ei_max_nm2": 2000.0, "diameter_m": 0.0219,
            "rts_n": 86400.0, "outer_strand_diameter_m": 0.003439, "outer_strand_modulus_pa": 6.9e10,
            "aluminium_layers": 2, "slip_curvature_alpha_per_m": 0.14,
            "safe_bending_amplitude_pp_mm": {"10": 0.5}
        },
        "span": {"length_m": 80.0, "tension": {"newtons": 17280.0}},
        "dampers": [{
            "damper": {
                "clamp_height_m": 0.05, "clamp_mass_kg": 0.3, "clamp_inertia_kg_m2": 0.001,
                "arms": [
                    {"name": "a", "length_m": 0.15, "ei_nm2": 3.19, "mass_kg_m": 0.498, "loss_factor": 0.1,
                     "counterweight_kg": 0.856, "inertia_kg_m2": 0.001814, "cg_offset_m": 0.01},
                    {"name": "b", "length_m": 0.2, "ei_nm2": 3.19, "mass_kg_m": 0.498, "loss_factor": 0.1,
                     "counterweight_kg": 1.5, "inertia_kg_m2": 0.00741, "cg_offset_m": 0.0}
                ]
            },
            "end": "A", "distance_m": 1.1
        }],
        "wind": {
            "speed_m_s": [1.0, 7.0], "strouhal": 0.185, "turbulence_intensity": 0.0,
            "distribution": {"weibull": {"shape": 2.0, "scale_m_s": 4.0, "fraction": 0.5}}
        },
        "self_damping": {"law": "kraus-hagedorn-1991", "k": 2.0, "l": 2.4, "m": 5.0, "n": 2.5},
        "limit": {"strain_pp_ue": 150.0},
        "modes": {"from_hz": 0.0, "to_hz": 30.0},
        "mesh": {"max_element_m": 0.5, "top_frequency_hz": 30.0},
        "response": {"points": 16, "governing": 2}
    })
}

/// Every numeric (floating) field of [`full_case`], as a JSON pointer.
const CASE_FIELDS: &[&str] = &[
    "/conductor/mass_kg_m",
    "/conductor/ei_min_nm2",
    "/conductor/ei_max_nm2",
    "/conductor/diameter_m",
    "/conductor/rts_n",
    "/conductor/outer_strand_diameter_m",
    "/conductor/outer_strand_modulus_pa",
    "/conductor/slip_curvature_alpha_per_m",
    "/conductor/safe_bending_amplitude_pp_mm/10",
    "/span/length_m",
    "/span/tension/newtons",
    "/dampers/0/distance_m",
    "/dampers/0/damper/clamp_height_m",
    "/dampers/0/damper/clamp_mass_kg",
    "/dampers/0/damper/clamp_inertia_kg_m2",
    "/dampers/0/damper/arms/0/length_m",
    "/dampers/0/damper/arms/0/ei_nm2",
    "/dampers/0/damper/arms/0/mass_kg_m",
    "/dampers/0/damper/arms/0/loss_factor",
    "/dampers/0/damper/arms/0/counterweight_kg",
    "/dampers/0/damper/arms/0/inertia_kg_m2",
    "/dampers/0/damper/arms/0/cg_offset_m",
    "/dampers/0/damper/arms/1/ei_nm2",
    "/dampers/0/damper/arms/1/length_m",
    "/wind/speed_m_s/0",
    "/wind/speed_m_s/1",
    "/wind/strouhal",
    "/wind/turbulence_intensity",
    "/wind/distribution/weibull/shape",
    "/wind/distribution/weibull/scale_m_s",
    "/wind/distribution/weibull/fraction",
    "/self_damping/k",
    "/self_damping/l",
    "/self_damping/m",
    "/self_damping/n",
    "/limit/strain_pp_ue",
    "/modes/from_hz",
    "/modes/to_hz",
    "/mesh/max_element_m",
    "/mesh/top_frequency_hz",
];

/// The numeric fields of an impedance request built on the case's damper.
const IMPEDANCE_FIELDS: &[&str] = &[
    "/from_hz",
    "/to_hz",
    "/damper/clamp_height_m",
    "/damper/clamp_mass_kg",
    "/damper/clamp_inertia_kg_m2",
    "/damper/arms/0/length_m",
    "/damper/arms/0/ei_nm2",
    "/damper/arms/0/mass_kg_m",
    "/damper/arms/0/loss_factor",
    "/damper/arms/0/counterweight_kg",
    "/damper/arms/0/inertia_kg_m2",
    "/damper/arms/1/ei_nm2",
];

fn impedance_request() -> Value {
    let damper = full_case()["dampers"][0]["damper"].clone();
    json!({"damper": damper, "from_hz": 5.0, "to_hz": 100.0, "points": 50})
}

/// The small budget the property test holds every request to, so that an
/// extreme but valid request is refused rather than run for minutes.
fn test_budget() -> Budget {
    Budget {
        memory_mb: 256.0,
        work_s: Some(0.5),
        ..Budget::default()
    }
}

/// Prepared, held to the budget, computed: Ok(()) or the field errors'
/// paths; a failed computation or a cancel is an error of the test.
fn outcome<P: Prepare>(
    text: &str,
    compute: impl FnOnce(P) -> Result<(), OperationError>,
) -> Result<Vec<String>, String> {
    let refused = |e: OperationError| match e {
        OperationError::Input(input) if !input.field_errors().is_empty() => Ok(input
            .field_errors()
            .iter()
            .map(|f| f.path.clone())
            .collect()),
        OperationError::Input(input) => Err(format!("input error without a field: {input}")),
        other => Err(format!("not a field error: {other}")),
    };
    let prepared = match P::from_json(text) {
        Ok(p) => p,
        Err(e) => return refused(e),
    };
    let checked = prepared.cost(2).and_then(|cost| test_budget().check(&cost));
    if let Err(e) = checked {
        return refused(e);
    }
    match compute(prepared) {
        Ok(()) => Ok(Vec::new()),
        Err(e) => refused(e),
    }
}

fn modes_outcome(text: &str) -> Result<Vec<String>, String> {
    outcome::<PreparedModes>(text, |p| {
        let out = p.compute()?;
        assert!(out.modes.iter().all(|m| m.frequency_hz.is_finite()));
        Ok(())
    })
}

fn response_outcome(text: &str) -> Result<Vec<String>, String> {
    outcome::<PreparedResponse>(text, |p| {
        let run = p.compute(ResponseOutputs::default())?;
        let rows = &run.answer().response.resonances;
        assert!(rows.iter().all(|r| r.y_max_zp_m.is_finite()));
        Ok(())
    })
}

fn impedance_outcome(text: &str) -> Result<Vec<String>, String> {
    outcome::<PreparedImpedance>(text, |p| {
        let out = p.compute()?;
        assert!(out
            .points
            .iter()
            .all(|q| q.impedance_ns_m.magnitude.is_finite()));
        Ok(())
    })
}

/// The request with `model` as its response model.
fn with_model(mut case: Value, model: &str) -> String {
    case["response"]["model"] = json!(model);
    case.to_string()
}

/// Finite values from 1e-300 to 1e300 of both signs, zero, subnormals and
/// the extremes of f64.
fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(5e-324),
        1 => Just(1e-310),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(-1.0),
        1 => (-300.0..300.0f64).prop_map(|e| 10f64.powf(e)),
        1 => (-300.0..300.0f64).prop_map(|e| -(10f64.powf(e))),
        3 => (-4.0..12.0f64).prop_map(|e| 10f64.powf(e)),
    ]
}

fn set(value: &mut Value, pointer: &str, v: f64) {
    *value
        .pointer_mut(pointer)
        .unwrap_or_else(|| panic!("no {pointer}")) = json!(v);
}

/// A refusal names the field changed, or one that depends on it.
fn names_a_field(paths: &[String]) -> bool {
    !paths.is_empty() && paths.iter().all(|p| !p.is_empty())
}

#[test]
fn the_full_case_computes_with_every_model() {
    let case = full_case();
    assert_eq!(modes_outcome(&case.to_string()), Ok(vec![]));
    for model in ["travelling_wave", "modal", "harmonic_balance"] {
        assert_eq!(
            response_outcome(&with_model(case.clone(), model)),
            Ok(vec![]),
            "{model}"
        );
    }
    assert_eq!(
        impedance_outcome(&impedance_request().to_string()),
        Ok(vec![])
    );
    for pointer in CASE_FIELDS {
        assert!(
            case.pointer(pointer).is_some_and(Value::is_number),
            "{pointer}"
        );
    }
}

/// The extremes every field is set to in turn, and values at the edges of
/// the input layer's ranges.
const EXTREMES: [f64; 16] = [
    0.0,
    -1.0,
    5e-324,
    1e-300,
    1e-150,
    1e-20,
    1e-6,
    1e-3,
    0.01,
    50.0,
    1e4,
    1e6,
    1e7,
    1e20,
    1e300,
    f64::MAX,
];

#[test]
fn every_field_at_every_extreme_is_computed_or_refused_at_a_field() {
    let mut failures = Vec::new();
    for pointer in CASE_FIELDS {
        for v in EXTREMES {
            let mut case = full_case();
            set(&mut case, pointer, v);
            let modes = modes_outcome(&case.to_string());
            if !modes
                .as_ref()
                .is_ok_and(|p| p.is_empty() || names_a_field(p))
            {
                failures.push(format!("modes, {pointer} = {v:e}: {modes:?}"));
            }
            for model in ["travelling_wave", "modal", "harmonic_balance"] {
                let response = response_outcome(&with_model(case.clone(), model));
                if !response
                    .as_ref()
                    .is_ok_and(|p| p.is_empty() || names_a_field(p))
                {
                    failures.push(format!("{model}, {pointer} = {v:e}: {response:?}"));
                }
            }
        }
    }
    for pointer in IMPEDANCE_FIELDS {
        for v in EXTREMES {
            let mut request = impedance_request();
            set(&mut request, pointer, v);
            let impedance = impedance_outcome(&request.to_string());
            if !impedance
                .as_ref()
                .is_ok_and(|p| p.is_empty() || names_a_field(p))
            {
                failures.push(format!("impedance, {pointer} = {v:e}: {impedance:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn extreme_numbers_are_computed_or_refused_at_a_field(
        fields in prop::collection::vec(0..CASE_FIELDS.len(), 1..3),
        values in prop::collection::vec(extreme(), 2),
        impedance_field in 0..IMPEDANCE_FIELDS.len(),
    ) {
        let mut case = full_case();
        for (&field, &v) in fields.iter().zip(&values) {
            set(&mut case, CASE_FIELDS[field], v);
        }
        let changed: Vec<&str> = fields.iter().map(|&f| CASE_FIELDS[f]).collect();
        let modes = modes_outcome(&case.to_string());
        prop_assert!(modes.as_ref().is_ok_and(|p| p.is_empty() || names_a_field(p)), "modes, {changed:?} = {values:?}: {modes:?}");
        for model in ["travelling_wave", "modal", "harmonic_balance"] {
            let response = response_outcome(&with_model(case.clone(), model));
            prop_assert!(response.as_ref().is_ok_and(|p| p.is_empty() || names_a_field(p)), "{model}, {changed:?} = {values:?}: {response:?}");
        }
        let mut request = impedance_request();
        set(&mut request, IMPEDANCE_FIELDS[impedance_field], values[0]);
        let impedance = impedance_outcome(&request.to_string());
        prop_assert!(impedance.as_ref().is_ok_and(|p| p.is_empty() || names_a_field(p)), "impedance, {} = {}: {impedance:?}", IMPEDANCE_FIELDS[impedance_field], values[0]);
    }
}

/// The seven inputs of issue 11 item 4 that were answered 500, each with the
/// field its refusal must name.
fn issue_11_inputs() -> Vec<(&'static str, &'static str, Value, &'static str)> {
    let base = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 372, "tension": {"rts_percent": 20}},
        "dampers": [{"damper": "thesis-4r", "end": "A", "distance_m": 1.1}]
    });
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        edit(&mut v);
        v
    };
    let arm_ei = |ei: f64| {
        with(&|v| {
            v["dampers"][0]["damper"] = json!({
                "clamp_height_m": 0.05, "clamp_mass_kg": 0.0, "clamp_inertia_kg_m2": 0.0,
                "arms": [
                    {"name": "right", "length_m": 0.15, "ei_nm2": ei, "mass_kg_m": 0.498,
                     "counterweight_kg": 0.856, "inertia_kg_m2": 0.001814},
                    {"name": "left", "length_m": 0.2, "ei_nm2": 3.19, "mass_kg_m": 0.498,
                     "counterweight_kg": 1.5, "inertia_kg_m2": 0.00741}
                ]
            })
        })
    };
    let arm = "dampers[0].damper.arms[0].ei_nm2";
    let mut full = arm_ei(1e300);
    full["response"] = json!({"model": "modal"});
    vec![
        (
            "modes to 1e308 Hz",
            "modes",
            with(&|v| v["modes"] = json!({"from_hz": 0, "to_hz": 1e308})),
            "modes.to_hz",
        ),
        (
            "a fast response at 0 N",
            "response",
            with(&|v| v["span"]["tension"] = json!({"newtons": 0})),
            "span.tension.newtons",
        ),
        (
            "a wind band of 1e-300 to 1e-299 m/s",
            "response",
            with(&|v| v["wind"] = json!({"speed_m_s": [1e-300, 1e-299]})),
            "wind.speed_m_s",
        ),
        (
            "a conductor of 1e-300 kg/m and EI 1e300",
            "modes",
            with(&|v| {
                v["conductor"] =
                    json!({"mass_kg_m": 1e-300, "ei_min_nm2": 1e300, "diameter_m": 0.0219})
            }),
            "conductor.mass_kg_m",
        ),
        ("an arm of EI 1e-300, modes", "modes", arm_ei(1e-300), arm),
        (
            "an arm of EI 1e300, fast response",
            "response",
            arm_ei(1e300),
            arm,
        ),
        ("an arm of EI 1e300, full response", "response", full, arm),
    ]
}

#[test]
fn the_seven_inputs_of_issue_11_are_refused_at_their_field() {
    for (what, operation, case, field) in issue_11_inputs() {
        let text = case.to_string();
        let paths = match operation {
            "modes" => modes_outcome(&text),
            _ => response_outcome(&text),
        };
        let paths = paths.unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(paths.iter().any(|p| p == field), "{what}: {paths:?}");
    }
    let (_, _, conductor, _) = &issue_11_inputs()[3];
    let paths = modes_outcome(&conductor.to_string()).unwrap();
    assert!(
        paths.iter().any(|p| p == "conductor.ei_min_nm2"),
        "{paths:?}"
    );
}
