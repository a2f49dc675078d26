//! docs/physics.md §9.10: a vanishing damper gives the bare span. Every
//! catalogue damper with its masses, inertias and stiffnesses scaled by s
//! (its own resonances stay where they were, so they still lie in the band),
//! one per end at 1.5 m, on 100 m and 372 m of ACSR 240/40 at 15, 20 and 25 %
//! RTS, in each of the three response models. v1's undamped-mode model
//! failed this (rte-z5 × 1e-4, 372 m, 20 % RTS: 763.7 µε against 650.3 bare).
//!
//! At s = 1e-4 a damper is not yet negligible everywhere: at its own
//! resonance it still absorbs a fraction ∝ s of every wave that reaches it
//! (thesis-4r on 100 m at 15 % RTS, 8.45 Hz: |R| = 0.99974, which lowers the
//! worst ratio by 1.9 %; 0.19 % at 1e-5, 0.019 % at 1e-6). So the test asserts
//! what continuity means: within 0.5 % of the bare span at s = 1e-5, and a
//! departure that shrinks with s (from 1e-4 to 1e-5 at least 4 times where it
//! was over 1 %, i.e. well above the models' own discretisation, ~1e-3 for
//! 7b and 7c; measured 8–10 times: first order): the damper's own absorption
//! and nothing else.

use serde_json::{json, Value};
use stockbridge::catalogue::Catalogue;
use stockbridge::operations;

/// The catalogue damper `id` as a damper object with every mass, inertia and
/// stiffness scaled by `factor` (lengths, offsets and loss factors kept).
fn scaled_damper(id: &str, factor: f64) -> Value {
    let mut d = serde_json::to_value(Catalogue::get().damper(id).unwrap()).unwrap();
    let obj = d.as_object_mut().unwrap();
    for key in ["id", "source", "note"] {
        obj.remove(key);
    }
    for key in ["clamp_mass_kg", "clamp_inertia_kg_m2"] {
        if let Some(v) = obj.get(key).and_then(Value::as_f64) {
            obj.insert(key.into(), json!(v * factor));
        }
    }
    for arm in obj["arms"].as_array_mut().unwrap() {
        for key in ["ei_nm2", "mass_kg_m", "counterweight_kg", "inertia_kg_m2"] {
            let v = arm[key].as_f64().unwrap();
            arm[key] = json!(v * factor);
        }
    }
    d
}

fn case(length_m: f64, rts_percent: f64, damper: Option<&Value>, model: &str) -> String {
    let dampers: Vec<Value> = damper
        .map(|d| {
            ["A", "B"]
                .iter()
                .map(|end| json!({"damper": d, "end": end, "distance_m": 1.5}))
                .collect()
        })
        .unwrap_or_default();
    json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": length_m, "tension": {"rts_percent": rts_percent}, "supports": "clamped"},
        "dampers": dampers,
        "wind": {"speed_m_s": [1, 7], "power_curve": "cigre"},
        "self_damping": {"law": "kraus-hagedorn-1991"},
        "limit": {"strain_pp_ue": 150},
        "response": {"model": model, "governing": 1}
    })
    .to_string()
}

fn worst(text: &str) -> f64 {
    operations::response(text)
        .unwrap_or_else(|e| panic!("{e}"))
        .response
        .worst_ratio()
}

/// Relative departure from the bare span's worst ratio at scale `s`.
fn departure(bare: f64, id: &str, s: f64, length_m: f64, rts: f64, model: &str) -> f64 {
    let got = worst(&case(length_m, rts, Some(&scaled_damper(id, s)), model));
    (got - bare) / bare
}

fn check(model: &str) {
    let ids = Catalogue::get().damper_ids();
    let (mut largest_4, mut largest_5): (f64, f64) = (0.0, 0.0);
    for length_m in [100.0, 372.0] {
        for rts in [15.0, 20.0, 25.0] {
            let bare = worst(&case(length_m, rts, None, model));
            for id in &ids {
                let d5 = departure(bare, id, 1e-5, length_m, rts, model);
                let d4 = departure(bare, id, 1e-4, length_m, rts, model);
                println!("{model} {id} {length_m} m {rts} %: departure {d4:+.2e} at 1e-4, {d5:+.2e} at 1e-5");
                largest_4 = largest_4.max(d4.abs());
                largest_5 = largest_5.max(d5.abs());
                assert!(
                    d5.abs() < 0.005,
                    "{model} {id} {length_m} m {rts} %: {d5:e} at 1e-5"
                );
                assert!(
                    d4.abs() < 1e-2 || d5.abs() <= 0.25 * d4.abs(),
                    "{model} {id} {length_m} m {rts} %: does not shrink with the damper, {d4:e} then {d5:e}"
                );
            }
        }
    }
    println!("{model}: largest departure {largest_4:.2e} at 1e-4, {largest_5:.2e} at 1e-5");
}

#[test]
fn vanishing_damper_gives_the_bare_span_travelling_wave() {
    check("travelling_wave");
}

#[test]
fn vanishing_damper_gives_the_bare_span_modal() {
    check("modal");
}

#[test]
fn vanishing_damper_gives_the_bare_span_harmonic_balance() {
    check("harmonic_balance");
}
