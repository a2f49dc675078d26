//! docs/physics.md §7c on a bare span: the self-consistent harmonic balance
//! returns the classical per-metre energy balance p_w(Y) = p_c(Y) at its own
//! frequency (§9.6), amplitude and strain ratio, on 100 m and 372 m of ACSR
//! 240/40 at 20 % RTS, in both conventions (on a standing wave they
//! coincide), within 0.5 %; and the answer does not depend on the start.
//! The ratio is checked against the full-span model on the bare span (equal
//! to the classical balance to 1e-6, §9.6) at the same mode, on the same mesh.

use super::harmonic_balance_support::*;
use crate::common::*;
use stockbridge::aeolian::harmonic::{harmonic_balance, HarmonicStart};
use stockbridge::aeolian::modal::modal_response;
use stockbridge::aeolian::settings::WaveConvention;
use stockbridge::fem::mesh::MeshSpec;

fn check(length_m: f64, frequencies_hz: &[f64]) {
    let span = acsr_240_40_span(length_m, 0.2);
    let mut settings = acsr_240_40_settings();
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    let (full, _) = modal_response(&span, &settings, &spec, &[]).unwrap();
    let spacing = (span.tension_n / span.conductor.mass_kg_m).sqrt() / (2.0 * length_m);
    for &f in frequencies_hz {
        let full_at = full
            .resonances
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .unwrap();
        for convention in [WaveConvention::Energy, WaveConvention::LoopMax] {
            settings.convention = convention;
            let y_start = classical_y(&settings, f, span.tension_n);
            let mut answers = Vec::new();
            for (df, scale) in [(0.0, 1.0), (0.4 * spacing, 0.3), (-0.4 * spacing, 3.0)] {
                let start = HarmonicStart {
                    frequency_hz: full_at.frequency_hz + df,
                    y_max_zp_m: scale * y_start,
                };
                let t0 = std::time::Instant::now();
                let hb = harmonic_balance(&span, &settings, &spec, start, &[]).unwrap();
                let y = classical_y(&settings, hb.frequency_hz, span.tension_n);
                let (ratio, ratio_full) = (worst_ratio(&hb.result), worst_ratio(full_at));
                let p = &hb.result.power_w;
                println!(
                    "{length_m} m {convention:?} start {:.4} Hz × {scale}: {:.4} Hz, Y {:.5} mm (classical {:.5} mm, {:+.2e}), ratio {ratio:.5} (full {ratio_full:.5}, {:+.2e}); {} iterations, net damping {:.1e}, residual {:.1e}, wind {:.4e} self {:.4e} W; {:.0} ms",
                    start.frequency_hz,
                    hb.frequency_hz,
                    1e3 * hb.y_max_zp_m,
                    1e3 * y,
                    hb.y_max_zp_m / y - 1.0,
                    ratio / ratio_full - 1.0,
                    hb.iterations,
                    hb.net_damping,
                    hb.residual,
                    p.wind,
                    p.self_damping,
                    1e3 * t0.elapsed().as_secs_f64()
                );
                assert!(hb.converged);
                assert!(rel_err(hb.frequency_hz, full_at.frequency_hz) < 1e-6);
                assert!(rel_err(hb.y_max_zp_m, y) < 0.005);
                assert!(rel_err(ratio, ratio_full) < 0.005);
                assert!((p.wind - p.self_damping - p.dampers).abs() < 1e-8 * p.wind);
                answers.push((hb.frequency_hz, hb.y_max_zp_m, ratio));
            }
            for a in &answers[1..] {
                assert!(
                    rel_err(a.0, answers[0].0) < 1e-9,
                    "{a:?} vs {:?}",
                    answers[0]
                );
                assert!(
                    rel_err(a.1, answers[0].1) < 1e-6,
                    "{a:?} vs {:?}",
                    answers[0]
                );
                assert!(
                    rel_err(a.2, answers[0].2) < 1e-6,
                    "{a:?} vs {:?}",
                    answers[0]
                );
            }
        }
    }
}

#[test]
fn bare_100m_span_equals_classical_balance() {
    check(100.0, &[10.0, 35.0, 58.0]);
}

#[test]
fn bare_372m_span_equals_classical_balance() {
    check(372.0, &[8.6, 40.0]);
}
