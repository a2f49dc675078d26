//! The optimiser on cases whose answers are known independently: one and two
//! dampers per end against scans of the same robust objective (issue 10);
//! determinism for a seed; never worse than the rules of thumb; every
//! reported design inside its constraints and installable as printed;
//! cancellation keeping the best verified design.

use serde_json::{json, Value};
use std::sync::atomic::{AtomicU64, Ordering};
use stockbridge::operations::{self, Prepare, PreparedOptimisation};
use stockbridge::optimise::control::{CancelToken, Progress};
use stockbridge::optimise::Resolution;

/// The 150 m ACSR 240/40 span at 20 % RTS with this search.
pub(crate) fn case(search: Value) -> Value {
    json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 150, "tension": {"rts_percent": 20}},
        "wind": {"speed_m_s": [1, 7]},
        "limit": {"strain_pp_ue": 150},
        "search": search
    })
}

/// The optimisation's JSON answer.
pub(crate) fn run(c: &Value) -> Value {
    let out = operations::optimise(&c.to_string(), &|_| {}, &CancelToken::new()).unwrap();
    serde_json::to_value(out).unwrap()
}

/// The optimiser's robust objective as the search sees it, for a mirrored
/// design at these distances from each clamp.
fn robust(c: &Value, distances_m: &[f64]) -> f64 {
    PreparedOptimisation::from_json(&c.to_string())
        .unwrap()
        .robust_ratio(distances_m, Resolution::Search)
        .unwrap()
}

/// The distances of the reported design with `n` per end, end A's.
fn distances_of(out: &Value, n: usize) -> Vec<f64> {
    let design = out["by_count"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["per_end"] == json!([n, n]))
        .unwrap();
    design["dampers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["end"] == "A")
        .map(|d| d["distance_m"].as_f64().unwrap())
        .collect()
}

/// Issue 10: never worse than a 1 cm scan of one damper per end, mirrored,
/// on the same robust objective (the answer is printed to 1 cm, so it lies
/// on the scan's grid).
#[test]
fn one_per_end_is_never_worse_than_a_1_cm_scan() {
    let c = case(json!({
        "max_per_end": 1, "dampers": ["thesis-4r"], "orientation": "heavier_outer",
        "distance_m": [0.4, 2.4], "verify": false, "seed": 7
    }));
    let out = run(&c);
    let d_opt = distances_of(&out, 1);
    let r_opt = robust(&c, &d_opt);
    let scan = (0..=200)
        .map(|i| {
            let d = 0.4 + 0.01 * i as f64;
            (robust(&c, &[d]), d)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    println!(
        "optimiser {d_opt:?} ratio {r_opt:.5}; 1 cm scan {:.2} m ratio {:.5}",
        scan.1, scan.0
    );
    assert!(
        r_opt <= scan.0 * (1.0 + SCAN_SLACK),
        "optimiser {r_opt} worse than the scan's {} at {} m",
        scan.0,
        scan.1
    );
}

/// Issue 10: never worse than a 5 cm grid of two dampers per end, mirrored,
/// on the same robust objective.
#[test]
fn two_per_end_is_never_worse_than_a_5_cm_grid() {
    let c = case(json!({
        "max_per_end": 2, "dampers": ["thesis-4r"], "orientation": "heavier_outer",
        "distance_m": [0.4, 2.4], "min_spacing_m": 0.5, "verify": false, "seed": 7
    }));
    let out = run(&c);
    let d_opt = distances_of(&out, 2);
    let r_opt = robust(&c, &d_opt);
    let mut best = (f64::MAX, [0.0, 0.0]);
    for i in 0..=40 {
        for j in (i + 10)..=40 {
            let d = [0.4 + 0.05 * i as f64, 0.4 + 0.05 * j as f64];
            let r = robust(&c, &d);
            if r < best.0 {
                best = (r, d);
            }
        }
    }
    println!(
        "optimiser {d_opt:?} ratio {r_opt:.5}; 5 cm grid {:?} ratio {:.5}",
        best.1, best.0
    );
    assert!(
        r_opt <= best.0 * (1.0 + SCAN_SLACK),
        "optimiser {r_opt} worse than the grid's {} at {:?}",
        best.0,
        best.1
    );
}

/// How much worse than a scan's best the optimiser may be: none.
const SCAN_SLACK: f64 = 0.0;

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
            let id = d["damper"].as_str().unwrap();
            let named = out["designs"]
                .as_array()
                .unwrap()
                .iter()
                .find(|n| n["id"] == id)
                .unwrap_or_else(|| panic!("{id} is not among the named designs"));
            assert_eq!(named["base"], "thesis-4r");
            let m: Vec<f64> = named["counterweights_kg"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            for x in &m {
                let steps = x / 0.05;
                assert!(
                    (steps - steps.round()).abs() < 1e-9,
                    "{x} kg is not on the 0.05 kg step"
                );
            }
            // Rounding to 0.05 kg may step just past the searched bounds.
            let total = m[0] + m[1];
            assert!((1.5 - 0.05..=3.0 + 0.05).contains(&total), "total {total}");
            let ratio = m[0].max(m[1]) / m[0].min(m[1]);
            assert!((1.0 - 1e-9..=2.5 * 1.05).contains(&ratio), "ratio {ratio}");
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
/// answer, the best design carrying all three models' ratios (only the
/// chosen design is cross-checked since issue 10).
#[test]
fn seeds_that_stopped_the_eigensolver_now_answer() {
    let text = include_str!("../../api/examples/optimisation.json");
    for seed in [2, 5] {
        let mut c: Value = serde_json::from_str(text).unwrap();
        c["search"] =
            json!({"max_per_end": 2, "scenarios": {"tension_rts_percent": [15, 20]}, "seed": seed});
        let out = run(&c);
        let r = &out["best"]["ratios"];
        assert!(
            r["travelling_wave"].is_number()
                && r["modal"].is_number()
                && r["harmonic_balance"].is_number(),
            "seed {seed}: {}",
            out["best"]
        );
        assert!(out["best"]["worst_ratio"].is_number(), "seed {seed}: {out}");
    }
}
