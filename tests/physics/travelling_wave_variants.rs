//! The judge over variants of each end region (`worst_over_variants`)
//! against every pairing judged whole: for each end-A variant i and end-B
//! variant j, the span with A's dampers of i and B's of j is judged, and
//! every (frequency, clamp) maximum over the pairings must equal the
//! variant judge's, which pairs each end's variant with the other end's of
//! largest |R| only (docs/physics.md §7a, "robust objective").

use crate::common::{acsr_240_40_settings, thesis_4r_damper};
use stockbridge::aeolian::travelling::{
    band_grid, judge, worst_over_variants, TravellingWaveModel,
};
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::model::{End, PlacedDamper, Span};

const LENGTH_M: f64 = 372.0;
const TENSION_N: f64 = 0.2 * 86_400.0;

fn span_with(a_m: &[f64], b_m: &[f64]) -> Span {
    let damper = thesis_4r_damper(0.05);
    let outer = usize::from(damper.arms[1].counterweight_kg > damper.arms[0].counterweight_kg);
    let mut span = crate::common::acsr_240_40_span(LENGTH_M, 0.2);
    span.tension_n = TENSION_N;
    for (end, list) in [(End::A, a_m), (End::B, b_m)] {
        for &d in list {
            span.dampers
                .push(PlacedDamper::at(damper.clone(), end, d, LENGTH_M, outer));
        }
    }
    span.dampers.sort_by(|p, q| p.x_m.total_cmp(&q.x_m));
    span
}

fn check(a_variants: &[Vec<f64>], b_variants: &[Vec<f64>]) {
    let settings = acsr_240_40_settings();
    let mesh = MeshSpec::for_frequency(settings.band_hz()[1] * 1.2);
    let grid = band_grid(&settings, 24);
    let models: Vec<TravellingWaveModel> = a_variants
        .iter()
        .zip(b_variants)
        .map(|(a, b)| TravellingWaveModel::new(&span_with(a, b), &mesh).unwrap())
        .collect();
    let rows = worst_over_variants(&models, &settings, &grid).unwrap();
    assert_eq!(rows.len(), grid.len());
    // Peaks are refined off the grid: judge every pairing where the rows are.
    let at: Vec<f64> = rows.iter().map(|r| r.frequency_hz).collect();
    let mut brute = vec![Vec::<f64>::new(); grid.len()];
    for a in a_variants {
        for b in b_variants {
            let r = judge(&span_with(a, b), &settings, &mesh, &at, &[])
                .unwrap()
                .response;
            for (k, res) in r.resonances.iter().enumerate() {
                let ratios: Vec<f64> = res.clamps.iter().map(|c| c.ratio).collect();
                if brute[k].is_empty() {
                    brute[k] = ratios;
                } else {
                    for (w, x) in brute[k].iter_mut().zip(ratios) {
                        *w = w.max(x);
                    }
                }
            }
        }
    }
    let mut worst = 0.0f64;
    for (row, expected) in rows.iter().zip(&brute) {
        assert_eq!(row.clamps.len(), expected.len());
        for (c, e) in row.clamps.iter().zip(expected) {
            worst = worst.max(*e);
            assert!(
                (c.ratio - e).abs() <= 1e-9 * e.max(1e-3),
                "{:.3} Hz {}: variants {} vs every pairing {}",
                row.frequency_hz,
                c.location,
                c.ratio,
                e
            );
        }
    }
    assert!(worst > 0.1, "the span vibrates: worst {worst}");
}

#[test]
fn mirrored_variants_equal_every_pairing_judged_whole() {
    let v = |a: f64, b: f64| vec![0.6 + a, 1.6 + b];
    let variants = vec![
        v(0.0, 0.0),
        v(0.05, 0.05),
        v(-0.05, -0.05),
        v(0.05, -0.05),
        v(-0.05, 0.05),
    ];
    check(&variants, &variants);
}

#[test]
fn independent_end_variants_equal_every_pairing_judged_whole() {
    let a = vec![vec![0.9], vec![0.95], vec![0.85]];
    let b = vec![vec![1.3], vec![1.25], vec![1.35]];
    check(&a, &b);
}
