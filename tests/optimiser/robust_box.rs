//! The robust objective's sampling of the placement tolerance as every
//! reported design is judged (each damper at −5, 0 and +5 cm, each end
//! independently, docs/physics.md §10) against a fine scan of the same box:
//! every damper on a 21-point (one per end) or 11-point (two per end) grid
//! across ±5 cm. The sampled worst must be within 2 % of the scan's (it can
//! only be lower: the scan contains the samples). Measured: 0.0 % at 0.6 m
//! and 1.1 m, 1.7 % at 1.7 m, where the ratio (4.1) peaks 2–3 cm inside
//! the box; two per end 0.1 % and 0.0 %.

use serde_json::json;
use stockbridge::operations::{Prepare, PreparedOptimisation};
use stockbridge::optimise::Resolution;

fn prepared(max_per_end: usize) -> PreparedOptimisation {
    let case = json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 150, "tension": {"rts_percent": 20}},
        "wind": {"speed_m_s": [1, 7]},
        "limit": {"strain_pp_ue": 150},
        "search": {"max_per_end": max_per_end, "dampers": ["thesis-4r"], "orientation": "heavier_outer", "verify": false}
    });
    PreparedOptimisation::from_json(&case.to_string()).unwrap()
}

fn check(max_per_end: usize, distances_m: &[f64], grid: usize) {
    let p = prepared(max_per_end);
    let sampled = p.robust_ratio(distances_m, Resolution::Report).unwrap();
    let scanned = p
        .robust_ratio(distances_m, Resolution::ReportOnGrid(grid))
        .unwrap();
    println!("{distances_m:?}: 3 levels {sampled:.4}, {grid}-point scan {scanned:.4}");
    assert!(
        sampled <= scanned * (1.0 + 1e-9),
        "{sampled} above the scan {scanned}"
    );
    assert!(
        sampled >= 0.98 * scanned,
        "3 levels {sampled} miss the box's worst {scanned} by more than 2 %"
    );
}

#[test]
fn one_damper_per_end_three_levels_find_the_worst_of_the_box() {
    for d in [0.6, 1.1, 1.7] {
        check(1, &[d], 21);
    }
}

#[test]
fn two_dampers_per_end_three_levels_find_the_worst_of_the_box() {
    for d in [[0.5, 1.2], [0.8, 1.9]] {
        check(2, &d, 11);
    }
}
