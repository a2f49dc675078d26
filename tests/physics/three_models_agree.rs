//! docs/physics.md §9.11–12: the three response models agree where their
//! assumptions overlap, on the 372 m ACSR 240/40 span.
//! - 7a (travelling waves, the judge) against 7b (damped modes) on ordinary
//!   designs, the thesis damper 1.1 m from each clamp at 20 and 25 % RTS:
//!   within 2 % on the worst ratio. (At 15 % RTS the same damper is nearly
//!   matched at 41.3 Hz, |R| = 0.09, and 7b reads 2.8 % above 7a while 7c
//!   agrees with 7a to 0.4 %: not an ordinary design; see docs/physics.md §12.)
//! - 7a against 7c (the self-consistent harmonic balance) at the judge's
//!   governing frequencies on the optimiser's mass-split design of issue 9
//!   (thesis-4r with 0.58/0.92 kg counterweights, 1.38 m from each clamp) at
//!   15, 20 and 25 % RTS with both travelling-wave conventions: within 5 %.

use serde_json::{json, Value};
use stockbridge::catalogue::Catalogue;
use stockbridge::operations;

fn thesis_damper(counterweights_kg: Option<[f64; 2]>) -> Value {
    let mut d = serde_json::to_value(Catalogue::get().damper("thesis-4r").unwrap()).unwrap();
    if let Some([a, b]) = counterweights_kg {
        d["arms"][0]["counterweight_kg"] = json!(a);
        d["arms"][1]["counterweight_kg"] = json!(b);
    }
    d.as_object_mut().unwrap().remove("id");
    d
}

fn case(rts: f64, damper: &Value, distance_m: f64, model: &str, convention: &str) -> String {
    json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 372, "tension": {"rts_percent": rts}, "supports": "clamped"},
        "dampers": [
            {"damper": damper, "end": "A", "distance_m": distance_m},
            {"damper": damper, "end": "B", "distance_m": distance_m}
        ],
        "wind": {"speed_m_s": [1, 7], "power_curve": "cigre", "travelling_wave_convention": convention},
        "self_damping": {"law": "kraus-hagedorn-1991"},
        "limit": {"strain_pp_ue": 150},
        "response": {"model": model}
    })
    .to_string()
}

fn worst(text: &str) -> f64 {
    operations::response(text)
        .unwrap_or_else(|e| panic!("{e}"))
        .response
        .worst_ratio()
}

#[test]
fn travelling_wave_matches_damped_modes_on_the_thesis_damper_at_1_1_m() {
    let d = thesis_damper(None);
    for rts in [20.0, 25.0] {
        let a = worst(&case(rts, &d, 1.1, "travelling_wave", "loop_max"));
        let b = worst(&case(rts, &d, 1.1, "modal", "loop_max"));
        println!(
            "{rts} % RTS: 7a {a:.4}, 7b {b:.4} ({:+.2} %)",
            100.0 * (b - a) / a
        );
        assert!((a - b).abs() < 0.02 * a, "{rts} %: 7a {a} 7b {b}");
    }
}

#[test]
fn travelling_wave_matches_harmonic_balance_on_the_mass_split_design() {
    let d = thesis_damper(Some([0.58, 0.92]));
    for convention in ["loop_max", "energy"] {
        for rts in [15.0, 20.0, 25.0] {
            let a = worst(&case(rts, &d, 1.38, "travelling_wave", convention));
            let c = worst(&case(rts, &d, 1.38, "harmonic_balance", convention));
            println!(
                "{convention} {rts} % RTS: 7a {a:.4}, 7c {c:.4} ({:+.2} %)",
                100.0 * (c - a) / a
            );
            assert!(
                (a - c).abs() < 0.05 * a,
                "{convention} {rts} %: 7a {a} 7c {c}"
            );
        }
    }
}
