//! Nothing a user can send makes an operation panic: random but well-formed
//! cases (lengths, tensions, damper positions and masses, mode requests, from
//! ordinary to extreme) go through `modes` and the fast `response` end to
//! end; each answers or returns field errors, never a panic.

use proptest::prelude::*;
use serde_json::json;
use stockbridge::operations;

fn case(
    length: f64,
    rts: f64,
    d1: f64,
    d2: f64,
    cw: f64,
    count: u64,
    end_b: bool,
) -> serde_json::Value {
    json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": length, "tension": {"rts_percent": rts}},
        "dampers": [
            {"damper": "thesis-4r", "end": "A", "distance_m": d1},
            {"damper": {"clamp_height_m": 0.05, "clamp_mass_kg": 0.3, "clamp_inertia_kg_m2": 0.0,
                        "arms": [
                            {"name": "a", "length_m": 0.15, "ei_nm2": 3.0, "mass_kg_m": 0.5, "loss_factor": 0.1, "counterweight_kg": cw, "inertia_kg_m2": 0.002, "cg_offset_m": 0.01},
                            {"name": "b", "length_m": 0.2, "ei_nm2": 3.0, "mass_kg_m": 0.5, "loss_factor": 0.1, "counterweight_kg": 1.0, "inertia_kg_m2": 0.005, "cg_offset_m": 0.0}]},
             "end": if end_b { "B" } else { "A" }, "distance_m": d2}
        ],
        "modes": {"count": count},
        "response": {"model": "travelling_wave", "points": 16}
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn modes_and_response_never_panic(
        // Mostly valid values (so the physics runs), sometimes extreme or invalid ones.
        length in prop_oneof![1 => Just(-1.0), 1 => Just(0.0), 1 => Just(0.5), 12 => 20.0f64..400.0],
        rts in prop_oneof![1 => Just(0.0), 1 => Just(1e-6), 1 => Just(99.9), 1 => Just(150.0), 12 => 5.0f64..40.0],
        d1 in prop_oneof![1 => Just(0.0), 1 => Just(1e-9), 12 => 0.25f64..5.0],
        d2 in prop_oneof![1 => Just(-2.0), 12 => 0.3f64..10.0],
        cw in prop_oneof![1 => Just(0.0), 1 => Just(1e4), 12 => 0.1f64..5.0],
        count in prop_oneof![1 => Just(0u64), 12 => 1u64..30],
        end_b in any::<bool>(),
    ) {
        let text = case(length, rts, d1, d2, cw, count, end_b).to_string();
        match operations::modes(&text) {
            Ok(out) => prop_assert!(out.modes.iter().all(|m| m.frequency_hz.is_finite() && m.frequency_hz >= 0.0)),
            Err(operations::OperationError::Input(e)) => prop_assert!(!e.field_errors().is_empty()),
            Err(other) => prop_assert!(false, "unexpected failure {other}"),
        }
        match operations::response(&text) {
            Ok(out) => prop_assert!(out.response.resonances.iter().all(|r| r.y_max_zp_m.is_finite())),
            Err(operations::OperationError::Input(e)) => prop_assert!(!e.field_errors().is_empty()),
            Err(other) => prop_assert!(false, "unexpected failure {other}"),
        }
    }
}
