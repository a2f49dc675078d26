//! Every design the optimiser can report respects every constraint: for
//! random search spaces (counts, distance bounds, spacing, mass-split or
//! catalogue candidates, mirrored or not, orientation searched or fixed) and
//! random points of the unit cube — inside and outside it — the decoded
//! dampers lie within the distance bounds, keep the spacing, stay inside the
//! mass and ratio bounds, and are placed on the span without overlapping.

use crate::common::*;
use proptest::prelude::*;
use stockbridge::model::End;
use stockbridge::optimise::install::Installation;
use stockbridge::optimise::robust::Robustness;
use stockbridge::optimise::space::{place_slots, DesignSpace};
use stockbridge::optimise::spec::{Candidates, Orientation, SearchSpec};

fn spec(
    split: bool,
    mirror: bool,
    orientation: bool,
    spacing: f64,
    bounds: [f64; 2],
) -> SearchSpec {
    let candidates = if split {
        Candidates::MassSplit {
            base: Box::new(thesis_4r_damper(0.1)),
            total_kg: [1.0, 4.0],
            ratio: [1.0, 3.0],
        }
    } else {
        Candidates::Models(vec![thesis_4r_damper(0.1), thesis_validation_damper()])
    };
    SearchSpec {
        max_per_end: 3,
        distance_m: bounds,
        min_spacing_m: spacing,
        candidates,
        mirror_ends: mirror,
        orientation: if orientation {
            Orientation::Search
        } else {
            Orientation::HeavierOuter
        },
        margin: 0.1,
        seed: 1,
        particles: 4,
        iterations: 1,
        verify: false,
        robustness: Robustness::NOMINAL,
        installation: Installation {
            placement_step_m: 0.01,
            mass_step_kg: 0.05,
        },
        other_models: Vec::new(),
        tb273: None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn decoded_designs_respect_every_bound(
        n in 1usize..=3,
        split in any::<bool>(),
        mirror in any::<bool>(),
        orientation in any::<bool>(),
        lo in 0.3f64..1.0,
        width in 1.5f64..6.0,
        spacing in 0.45f64..0.7,
        x in proptest::collection::vec(-0.2f64..1.2, 24),
    ) {
        let bounds = [lo, lo + width];
        let s = spec(split, mirror, orientation, spacing, bounds);
        let space = DesignSpace::new(&s, [n, n]);
        prop_assume!(space.feasible());
        let slots = space.decode(&x[..space.dimension()]);
        prop_assert_eq!(slots.len(), 2 * n);
        for end in [End::A, End::B] {
            let mut d: Vec<f64> = slots.iter().filter(|s| s.end == end).map(|s| s.distance_m).collect();
            prop_assert_eq!(d.len(), n);
            d.sort_by(f64::total_cmp);
            for w in d.windows(2) {
                prop_assert!(w[1] - w[0] >= spacing - 1e-9, "spacing {:?}", w);
            }
            for v in &d {
                prop_assert!(*v >= bounds[0] - 1e-9 && *v <= bounds[1] + 1e-9, "distance {}", v);
            }
        }
        for slot in &slots {
            prop_assert!(slot.outer_arm < 2);
            if split {
                let m: Vec<f64> = slot.damper.arms.iter().map(|a| a.counterweight_kg).collect();
                let total = m[0] + m[1];
                let ratio = m[0].max(m[1]) / m[0].min(m[1]);
                prop_assert!((1.0 - 1e-9..=4.0 + 1e-9).contains(&total), "total {}", total);
                prop_assert!((1.0 - 1e-9..=3.0 + 1e-9).contains(&ratio), "ratio {}", ratio);
                prop_assert!(slot.damper.arms.iter().all(|a| a.inertia_kg_m2 > 0.0));
            }
        }
        // Placed on a span, arm extents never overlap and the outer arm faces the tower.
        let span = place_slots(&acsr_240_40_span(300.0, 0.2), &slots);
        let extent = |p: &stockbridge::model::PlacedDamper| {
            let reach = |sign: f64| p.damper.arms.iter().zip(p.arm_sign).filter(|(_, s)| *s == sign).map(|(a, _)| a.length_m).sum::<f64>();
            (p.x_m - reach(-1.0), p.x_m + reach(1.0))
        };
        for w in span.dampers.windows(2) {
            prop_assert!(extent(&w[0]).1 < extent(&w[1]).0, "overlap {:?} {:?}", extent(&w[0]), extent(&w[1]));
        }
        for p in &span.dampers {
            let toward_tower = if p.x_m < 150.0 { -1.0 } else { 1.0 };
            prop_assert!(p.arm_sign.contains(&toward_tower) && p.arm_sign.contains(&-toward_tower));
        }
    }
}
