//! The optimiser (issue 4) on cases whose answers are known independently:
//! a one-damper, position-only search against brute force on a fine grid of
//! the same objective; determinism for a seed; never worse than the rules of
//! thumb; every reported design inside its constraints; cancellation.

use serde_json::{json, Value};
use std::sync::atomic::{AtomicU64, Ordering};
use stockbridge::operations;
use stockbridge::optimise::control::{CancelToken, Progress};

fn case(search: Value) -> Value {
    json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 150, "tension": {"rts_percent": 20}},
        "wind": {"speed_m_s": [1, 7]},
        "limit": {"strain_pp_ue": 150},
        "search": search
    })
}

fn run(c: &Value) -> Value {
    let out = operations::optimise(&c.to_string(), &|_| {}, &CancelToken::new()).unwrap();
    serde_json::to_value(out).unwrap()
}

/// Worst ratio of one damper per end at `d` on the judge with the search's 48 frequencies.
fn fast_ratio(d: f64) -> f64 {
    let mut c = case(json!(null));
    c.as_object_mut().unwrap().remove("search");
    c["dampers"] = json!([
        {"damper": "thesis-4r", "end": "A", "distance_m": d, "outer_arm": "left"},
        {"damper": "thesis-4r", "end": "B", "distance_m": d, "outer_arm": "left"}
    ]);
    c["response"] = json!({"model": "travelling_wave", "points": 48});
    let r = operations::response(&c.to_string()).unwrap();
    r.response.worst.map_or(0.0, |w| w.ratio)
}

fn one_damper_search() -> Value {
    case(json!({
        "max_per_end": 1, "dampers": ["thesis-4r"], "orientation": "heavier_outer",
        "distance_m": [0.4, 2.4], "verify": false, "seed": 7
    }))
}

#[test]
fn one_damper_position_matches_brute_force_within_1_cm_and_1_percent() {
    let out = run(&one_damper_search());
    let one = out["by_count"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["per_end"] == json!([1, 1]))
        .unwrap()
        .clone();
    let d_opt = one["dampers"][0]["distance_m"].as_f64().unwrap();
    // Brute force: 5 mm grid, then 0.5 mm around the best point.
    let mut best = (f64::MAX, 0.0);
    for i in 0..=400 {
        let d = 0.4 + 0.005 * i as f64;
        let r = fast_ratio(d);
        if r < best.0 {
            best = (r, d);
        }
    }
    let centre = best.1;
    for i in -10..=10 {
        let d = (centre + 0.0005 * i as f64).clamp(0.4, 2.4);
        let r = fast_ratio(d);
        if r < best.0 {
            best = (r, d);
        }
    }
    let r_opt = fast_ratio(d_opt);
    println!(
        "optimiser {d_opt:.4} m ratio {r_opt:.5}; brute force {:.4} m ratio {:.5}",
        best.1, best.0
    );
    assert!(
        (d_opt - best.1).abs() <= 0.01,
        "position {d_opt} vs {}",
        best.1
    );
    assert!(
        (r_opt - best.0) / best.0 <= 0.01,
        "ratio {r_opt} vs {}",
        best.0
    );
}

#[test]
fn same_seed_same_answer() {
    let c = case(
        json!({"max_per_end": 1, "dampers": ["thesis-4r"], "verify": false, "seed": 3, "particles": 8, "iterations": 4}),
    );
    let (a, b) = (run(&c), run(&c));
    assert_eq!(a["by_count"], b["by_count"]);
    assert_eq!(a["evaluations"], b["evaluations"]);
}

#[test]
fn optimised_design_is_never_worse_than_a_baseline_with_its_count() {
    let out = run(&case(
        json!({"max_per_end": 2, "dampers": ["thesis-4r"], "verify": false, "particles": 10, "iterations": 6}),
    ));
    let by_count = out["by_count"].as_array().unwrap();
    for b in out["baselines"].as_array().unwrap() {
        if let Some(c) = by_count.iter().find(|c| c["per_end"] == b["per_end"]) {
            let (opt, base) = (
                c["worst_ratio"].as_f64().unwrap(),
                b["worst_ratio"].as_f64().unwrap(),
            );
            println!("{}: baseline {base:.4}, optimised {opt:.4}", b["name"]);
            assert!(
                opt <= base + 1e-9,
                "{}: optimised {opt} worse than baseline {base}",
                b["name"]
            );
        }
    }
}

#[test]
fn mass_split_designs_respect_every_bound() {
    let out = run(&case(json!({
        "max_per_end": 2, "distance_m": [0.5, 3.0], "min_spacing_m": 0.8, "verify": false,
        "particles": 8, "iterations": 3,
        "dampers": {"mass_split": {"total_kg": [1.5, 3.0], "ratio": [1.0, 2.5], "base": "thesis-4r"}}
    })));
    for c in out["by_count"].as_array().unwrap() {
        let ds = c["dampers"].as_array().unwrap();
        for end in ["A", "B"] {
            let mut at: Vec<f64> = ds
                .iter()
                .filter(|d| d["end"] == end)
                .map(|d| d["distance_m"].as_f64().unwrap())
                .collect();
            at.sort_by(f64::total_cmp);
            for w in at.windows(2) {
                assert!(w[1] - w[0] >= 0.8 - 1e-9, "spacing {w:?}");
            }
            for d in &at {
                assert!((0.5 - 1e-9..=3.0 + 1e-9).contains(d), "distance {d}");
            }
        }
        for d in ds {
            let arms = d["damper"]["arms"].as_array().unwrap();
            let m: Vec<f64> = arms
                .iter()
                .map(|a| a["counterweight_kg"].as_f64().unwrap())
                .collect();
            let total = m[0] + m[1];
            assert!((1.5 - 1e-9..=3.0 + 1e-9).contains(&total), "total {total}");
            let ratio = m[0].max(m[1]) / m[0].min(m[1]);
            assert!((1.0 - 1e-9..=2.5 + 1e-9).contains(&ratio), "ratio {ratio}");
        }
    }
}

#[test]
fn cancellation_stops_within_one_evaluation_batch() {
    let particles = 8u64;
    let c = case(
        json!({"max_per_end": 2, "dampers": ["thesis-4r"], "verify": false, "particles": particles, "iterations": 50}),
    );
    let cancel = CancelToken::new();
    let seen = AtomicU64::new(0);
    let on_progress = |p: Progress| {
        seen.store(p.evaluations, Ordering::SeqCst);
        if p.evaluations >= 32 {
            cancel.cancel();
        }
    };
    let r = operations::optimise(&c.to_string(), &on_progress, &cancel);
    assert!(
        matches!(r, Err(operations::OperationError::Cancelled)),
        "{r:?}"
    );
    // Progress is reported every 16 evaluations; after the cancel at 32 at most
    // the evaluations already running in the batch finish.
    assert!(
        seen.load(Ordering::SeqCst) <= 32 + 16,
        "{}",
        seen.load(Ordering::SeqCst)
    );
}

/// Issue 9: `api/examples/optimisation.json` with two per end at 15 and
/// 20 % RTS stopped on seeds 2 and 5 with "eigenpair … did not converge" (a
/// converged pair was rejected in the cross-check's modes). Both seeds now
/// answer, every reported design carrying all three models' ratios.
#[test]
fn seeds_that_stopped_the_eigensolver_now_answer() {
    let text = include_str!("../../api/examples/optimisation.json");
    for seed in [2, 5] {
        let mut c: Value = serde_json::from_str(text).unwrap();
        c["search"] =
            json!({"max_per_end": 2, "scenarios": {"tension_rts_percent": [15, 20]}, "seed": seed});
        let out = run(&c);
        for design in out["by_count"].as_array().unwrap() {
            let r = &design["ratios"];
            assert!(
                r["travelling_wave"].is_number()
                    && r["modal"].is_number()
                    && r["harmonic_balance"].is_number(),
                "seed {seed}: {design}"
            );
        }
        assert!(
            out["recommended"]["worst_ratio"].is_number(),
            "seed {seed}: {out}"
        );
    }
}
