//! docs/physics.md §9.10 for the harmonic balance (§7c): a vanishing damper
//! (masses, inertias and stiffnesses × 1e-4, loss factors kept, so its own
//! resonances stay where they were) returns the bare span. 372 m of ACSR
//! 240/40, one damper per end at 1.5 m (heavier counterweight outer), the
//! thesis damper (`thesis-4r`) and `rte-z5`, at 15, 20 and 25 % RTS. The
//! frequencies: the band's bottom (where the bare span governs) and every
//! resonance of the full-size damper inside the band (the peaks of Re Z_lab,
//! where the old full-span model invented V-shaped envelopes, §7 "why the
//! first design changed"). At each, 7c's worst ratio with the vanishing
//! dampers is compared with the bare span's from the same start.
//!
//! Measured: × 1e-4 is within 0.5 % away from the dampers' own resonances
//! but not at them (up to 0.85 %: rte-z5 at 25 % RTS, 18.5 Hz). There a
//! damper scaled by 1e-4 is not yet gone: at the bare span's amplitude it
//! still takes up to 0.74 % of the wind's power, and the ratio moves by
//! about that. The difference shrinks with the factor (× 1e-5: about a tenth;
//! × 1e-6: ≤ 0.01 %, the two meshes' own difference): a real damper effect,
//! not an artefact like the old full-span model's +17 %. Asserted: × 1e-5
//! within 0.1 % everywhere, × 1e-4 within 1 %.

use super::harmonic_balance_support::*;
use crate::common::*;
use num_complex::Complex64;
use std::f64::consts::PI;
use stockbridge::aeolian::harmonic::{harmonic_balance, HarmonicStart};
use stockbridge::aeolian::settings::{AeolianSettings, WaveConvention};
use stockbridge::fem::damper::{clamp_dynamic_stiffness, damper_matrices};
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::model::{Damper, End, PlacedDamper, Span};

const LENGTH_M: f64 = 372.0;
const DISTANCE_M: f64 = 1.5;
const FACTORS: [f64; 2] = [1e-4, 1e-5];

/// Frequencies of the local maxima of Re Z_lab = Im Z_ww / ω of the damper
/// on a 0.05 Hz grid across [f_lo, f_hi].
fn damper_resonances_hz(d: &Damper, [f_lo, f_hi]: [f64; 2]) -> Vec<f64> {
    let m = damper_matrices(d, [1.0, -1.0], 4);
    let n = ((f_hi - f_lo) / 0.05).ceil() as usize;
    let grid: Vec<f64> = (0..=n)
        .map(|k| f_lo + (f_hi - f_lo) * k as f64 / n as f64)
        .collect();
    let re_lab: Vec<f64> = grid
        .iter()
        .map(|&f| {
            let w = 2.0 * PI * f;
            let z = clamp_dynamic_stiffness(&m, w).unwrap()[(0, 0)];
            (z / Complex64::new(0.0, w)).re
        })
        .collect();
    (1..n)
        .filter(|&k| re_lab[k] > re_lab[k - 1] && re_lab[k] >= re_lab[k + 1])
        .map(|k| grid[k])
        .collect()
}

fn with_dampers(rts: f64, d: &Damper) -> Span {
    let mut span = acsr_240_40_span(LENGTH_M, rts);
    let outer = heavier_arm(d);
    for end in [End::A, End::B] {
        span.dampers.push(PlacedDamper::at(
            d.clone(),
            end,
            DISTANCE_M,
            LENGTH_M,
            outer,
        ));
    }
    span
}

/// 7c's frequency and worst ratio from the bare span's classical amplitude at f.
fn solve(span: &Span, settings: &AeolianSettings, f: f64) -> (f64, f64, f64, usize) {
    let start = HarmonicStart {
        frequency_hz: f,
        y_max_zp_m: classical_y(settings, f, span.tension_n),
    };
    let numbers: Vec<usize> = (1..=span.dampers.len()).collect();
    let hb =
        harmonic_balance(span, settings, &MeshSpec::for_frequency(f), start, &numbers).unwrap();
    assert!(hb.converged, "{f} Hz did not converge");
    let p = &hb.result.power_w;
    assert!((p.wind - p.self_damping - p.dampers).abs() < 1e-8 * p.wind);
    (
        hb.frequency_hz,
        worst_ratio(&hb.result),
        p.dampers / p.wind,
        hb.iterations,
    )
}

#[test]
fn vanishing_damper_returns_the_bare_span() {
    let mut worst = [0.0f64; 2];
    for id in ["thesis-4r", "rte-z5"] {
        let full_size = catalogue_damper(id);
        let vanishing = FACTORS.map(|k| scaled_damper(&full_size, k));
        for rts in [0.15, 0.2, 0.25] {
            let mut settings = acsr_240_40_settings();
            let band = settings.band_hz();
            let mut frequencies = vec![band[0] * 1.001];
            frequencies.extend(damper_resonances_hz(&full_size, band));
            let bare = acsr_240_40_span(LENGTH_M, rts);
            let damped = vanishing.clone().map(|d| with_dampers(rts, &d));
            for convention in [WaveConvention::LoopMax, WaveConvention::Energy] {
                settings.convention = convention;
                for &f in &frequencies {
                    let (fb, rb, _, _) = solve(&bare, &settings, f);
                    let mut diff = [0.0; 2];
                    for (k, span) in damped.iter().enumerate() {
                        let (fv, rv, share, iterations) = solve(span, &settings, f);
                        diff[k] = rv / rb - 1.0;
                        println!(
                            "{id} × {:.0e}, {:.0} % RTS, {convention:?}, start {f:.2} Hz: bare {fb:.4} Hz ratio {rb:.5}; vanishing {fv:.4} Hz ratio {rv:.5} ({:+.3} %, damper power {share:.1e} of the wind's, {iterations} iterations)",
                            FACTORS[k],
                            100.0 * rts,
                            100.0 * diff[k]
                        );
                        assert!(rel_err(fv, fb) < 1e-4, "{fv} vs {fb}");
                    }
                    worst = [worst[0].max(diff[0].abs()), worst[1].max(diff[1].abs())];
                    assert!(diff[1].abs() < 0.001, "{id} {rts} {f}: {diff:?}");
                    assert!(diff[0].abs() < 0.01, "{id} {rts} {f}: {diff:?}");
                }
            }
        }
    }
    println!(
        "worst relative difference: × 1e-4 {:.3} %, × 1e-5 {:.3} %",
        100.0 * worst[0],
        100.0 * worst[1]
    );
}
