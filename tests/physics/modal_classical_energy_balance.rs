//! docs/physics.md §9.6 on the damped-mode model (§7b): with no damper the
//! damped modes are the undamped ones, every loop has the same maximum, and
//! each mode's balance is the classical per-metre one, p_w(Y) = p_c(Y),
//! solved here on its own by bisection in ln Y, to 1e-6 on the amplitude and
//! on the strain ratio (which is proportional to it).

use crate::common::*;
use stockbridge::aeolian::modal::modal_response;
use stockbridge::aeolian::settings::AeolianSettings;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::model::Support;

/// The antinode at which the wind's power per metre equals self-damping's.
fn per_metre_balance(settings: &AeolianSettings, f: f64, tension_n: f64) -> f64 {
    let surplus = |y: f64| {
        let wind = settings.wind.power_w_m(y, f, settings.diameter_m).power_w_m;
        wind - settings.self_damping.power_w_m(y, f, tension_n)
    };
    let (mut lo, mut hi) = (1e-9f64.ln(), (10.0 * settings.diameter_m).ln());
    assert!(surplus(lo.exp()) > 0.0 && surplus(hi.exp()) < 0.0);
    while hi - lo > 1e-14 {
        let mid = 0.5 * (lo + hi);
        if surplus(mid.exp()) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

fn check(support: Support, length_m: f64) {
    let mut span = acsr_240_40_span(length_m, 0.2);
    span.supports = [support; 2];
    let settings = acsr_240_40_settings();
    let mut spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    // Loops equal to ~1e-7 need ~30 elements per loop (Hermite error ∝ (hk)⁴).
    spec.elements_per_half_wave = 30;
    let (r, modes) = modal_response(&span, &settings, &spec, &[]).unwrap();
    assert!(r.resonances.len() > 20);
    let mut worst: f64 = 0.0;
    for (res, mode) in r.resonances.iter().zip(&modes.modes) {
        assert_eq!(mode.two_zeta, 0.0);
        assert_eq!(res.damper_local, Some(false));
        let y = per_metre_balance(&settings, res.frequency_hz, span.tension_n);
        let e = rel_err(res.y_max_zp_m, y);
        worst = worst.max(e);
        assert!(
            e < 1e-6,
            "{support:?} {} Hz: 7b {} classical {y}",
            res.frequency_hz,
            res.y_max_zp_m
        );
        let p = &res.power_w;
        assert!((p.wind - p.self_damping).abs() < 1e-8 * p.wind);
        assert_eq!(p.dampers, 0.0);
    }
    println!(
        "{support:?} {length_m} m: {} modes, worst relative difference {worst:.2e}",
        r.resonances.len()
    );
}

#[test]
fn bare_clamped_span_damped_modes_equal_classical_balance() {
    check(Support::Clamped, 60.0);
}

#[test]
fn bare_pinned_span_damped_modes_equal_classical_balance() {
    check(Support::Pinned, 45.0);
}
