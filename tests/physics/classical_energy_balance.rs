//! docs/physics.md §9.6: with no damper, the full-span resonance model reduces to
//! the classical per-metre energy balance p_w(Y) = p_c(Y): every loop has the
//! same antinode, so the loop-weighted sums balance at the same Y. The
//! classical Y is solved here independently by bisection on the per-metre
//! laws; the two agree to 1e-6 at every resonance of the band (on a mesh fine
//! enough that the FE interpolation error itself stays below that).

use crate::common::*;
use stockbridge::aeolian::resonance::full_response;
use stockbridge::aeolian::settings::AeolianSettings;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::model::Support;

fn classical_y(settings: &AeolianSettings, f: f64, tension_n: f64) -> f64 {
    let net = |y: f64| {
        settings.wind.power_w_m(y, f, settings.diameter_m).power_w_m
            - settings.self_damping.power_w_m(y, f, tension_n)
    };
    let (mut lo, mut hi) = (1e-9, 10.0 * settings.diameter_m);
    assert!(net(lo) > 0.0 && net(hi) < 0.0);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if net(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

fn check(support: Support, length_m: f64) {
    let mut span = acsr_240_40_span(length_m, 0.2);
    span.supports = [support; 2];
    let settings = acsr_240_40_settings();
    let mut spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    // The Hermite interpolant of a loop errs by about (hk)⁴/384 between nodes, which
    // sets how equal the loops' antinodes come out: 30 elements per loop keep it < 1e-7.
    spec.elements_per_half_wave = 30;
    let r = full_response(&span, &settings, &spec, &[]).unwrap();
    assert!(r.resonances.len() > 20);
    let mut worst: f64 = 0.0;
    for res in &r.resonances {
        let y = classical_y(&settings, res.frequency_hz, span.tension_n);
        let e = rel_err(res.y_max_zp_m, y);
        worst = worst.max(e);
        assert!(
            e < 1e-6,
            "{support:?} f {}: FE balance {} classical {y} ({e:e})",
            res.frequency_hz,
            res.y_max_zp_m
        );
        let p = &res.power_w;
        assert!((p.wind - p.self_damping).abs() < 1e-8 * p.wind);
        assert_eq!(p.dampers, 0.0);
    }
    println!(
        "{support:?} {length_m} m: {} resonances, worst relative difference {worst:.2e}",
        r.resonances.len()
    );
}

#[test]
fn bare_clamped_span_equals_classical_balance() {
    check(Support::Clamped, 60.0);
}

#[test]
fn bare_pinned_span_equals_classical_balance() {
    check(Support::Pinned, 45.0);
}
