//! The damper's own resonance in the damped-mode model (docs/physics.md
//! §7b): thesis-4r one per end at 1.5 m on 372 m ACSR 240/40.
//! - The pair of damped modes at the damper's resonance (37.26 Hz at 15 %
//!   RTS, 38.89 Hz at 20 %) is resolved, one per end, with Im λ equal to the
//!   Hermitian φᴴK_ηφ/φᴴMφ; it is 5–8 of the span's mode spacings wide and its
//!   |w| falls by > 10³ from beside its damper to mid-span, while every span mode is
//!   under 0.3 spacings: the limit of 1 separates them.
//! - Its loops are at most two half-waves long (the stretch without a minimum
//!   of |w| is cut), where one 211 m loop stood before.
//! - With that pair reported `not_a_span_resonance`, 7b's worst ratio is within 2 % of
//!   the judge's (7a): it read 1.242 against 0.672 at 15 % and 1.644 against
//!   1.211 at 20 %.

use crate::common::*;
use num_complex::Complex64;
use stockbridge::aeolian::balance::BalanceStatus;
use stockbridge::aeolian::modal::{
    bandwidth_over_spacing, damped_modes, mode_loops, SPAN_RESONANCE_LIMIT,
};
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::linalg::skyline::SkylineMatrix;
use stockbridge::operations;

fn case(rts: f64, model: &str) -> String {
    serde_json::json!({
        "conductor": "acsr-240-40",
        "span": {"length_m": 372.0, "tension": {"rts_percent": rts}, "supports": "clamped"},
        "dampers": [
            {"damper": "thesis-4r", "end": "A", "distance_m": 1.5, "outer_arm": "left"},
            {"damper": "thesis-4r", "end": "B", "distance_m": 1.5, "outer_arm": "left"}
        ],
        "wind": {"speed_m_s": [1, 7], "strouhal": 0.185, "turbulence_intensity": 0, "power_curve": "cigre"},
        "self_damping": {"law": "kraus-hagedorn-1991"},
        "limit": {"strain_pp_ue": 150},
        "response": {"model": model}
    })
    .to_string()
}

fn times(m: &SkylineMatrix<f64>, x: &[Complex64]) -> Vec<Complex64> {
    let re: Vec<f64> = x.iter().map(|v| v.re).collect();
    let im: Vec<f64> = x.iter().map(|v| v.im).collect();
    m.mul_vec(&re)
        .into_iter()
        .zip(m.mul_vec(&im))
        .map(|(a, b)| Complex64::new(a, b))
        .collect()
}

fn hermitian(a: &[Complex64], b: &[Complex64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.conj() * y)
        .sum::<Complex64>()
        .re
}

#[test]
fn damper_own_pair_is_wider_than_the_mode_spacing_and_localised() {
    let settings = acsr_240_40_settings();
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    for (rts, f_own) in [(15.0, 37.258), (20.0, 38.887)] {
        let span = stockbridge::input::load_case(&case(rts, "modal"))
            .unwrap()
            .span;
        let modes = damped_modes(&span, settings.band_hz(), &spec).unwrap();
        let s = &modes.system;
        let l = span.length_m;
        let (mut own, mut widest_span_mode) = (Vec::new(), 0.0f64);
        for m in &modes.modes {
            let q = bandwidth_over_spacing(&span, m);
            if q <= SPAN_RESONANCE_LIMIT {
                widest_span_mode = widest_span_mode.max(q);
                continue;
            }
            own.push(m);
            assert!(
                (m.frequency_hz - f_own).abs() < 0.01,
                "{rts} %: {}",
                m.frequency_hz
            );
            assert!(q > 5.0 && m.two_zeta > 0.045, "{rts} %: {q} {}", m.two_zeta);
            // Im λ = φᴴK_ηφ / φᴴMφ exactly (φᴴ times the eigen-equation).
            let x = &m.vector;
            let xm = hermitian(x, &times(&s.mass, x));
            let im = hermitian(x, &times(&s.loss_stiffness, x)) / xm;
            assert!(
                (im - m.lambda.im).abs() < 1e-6 * m.lambda.im,
                "{im} {}",
                m.lambda
            );
            // Localised at one end: the largest |w| within 5 m of one clamp
            // is ≥ 30× that within 5 m of the other (1.3e3 at 15 % RTS, 80 at
            // 20 %, where the pair is 1.7e-4 Hz apart and the backward error
            // allows that much of the twin in each vector; Im λ, which the
            // limit reads, is the pair's either way), and |w| 1.75 m from the
            // near clamp (just past its damper) ≥ 10³ × |w| at mid-span.
            let end_max = |from: f64| {
                (0..=100)
                    .map(|k| s.deflection(x, from + 0.05 * k as f64).0.norm())
                    .fold(0.0, f64::max)
            };
            let (a, b) = (end_max(0.0), end_max(l - 5.0));
            let near_a = a > b;
            let localised = a.max(b) / a.min(b);
            assert!(localised > 30.0, "{a} {b}");
            let beside = s
                .deflection(x, if near_a { 1.75 } else { l - 1.75 })
                .0
                .norm();
            let mid = s.deflection(x, 0.5 * l).0.norm();
            assert!(beside > 1e3 * mid, "{beside} {mid}");
            let (lengths, _) = mode_loops(&span, &modes, m);
            let half_wave = (span.tension_n / span.conductor.mass_kg_m).sqrt() / (2.0 * f_own);
            let longest = lengths.iter().copied().fold(0.0, f64::max);
            assert!(longest <= 2.0 * half_wave, "{longest} m, λ/2 {half_wave} m");
            println!(
                "{rts} % RTS: own mode {:.4} Hz, 2ζ {:.4}, {q:.2} spacings, damper KE {:.3}, \
                 ends {localised:.1e}:1, |w| 1.75 m from its clamp / mid-span {:.1e}, longest loop {longest:.2} m",
                m.frequency_hz,
                m.two_zeta,
                m.damper_kinetic_fraction,
                beside / mid
            );
        }
        println!("{rts} % RTS: widest span mode {widest_span_mode:.3} spacings");
        assert_eq!(own.len(), 2, "{rts} %: one damper mode per end");
        assert!(widest_span_mode < 0.3, "{widest_span_mode}");
    }
}

#[test]
fn damped_modes_agree_with_the_judge_beside_the_damper_own_mode() {
    for rts in [15.0, 20.0] {
        let run = |model: &str| operations::response(&case(rts, model)).unwrap().response;
        let (a, b) = (run("travelling_wave"), run("modal"));
        let (ra, rb) = (a.worst_ratio(), b.worst_ratio());
        let not_sustained = b
            .resonances
            .iter()
            .filter(|r| r.status == BalanceStatus::NotASpanResonance)
            .count();
        println!(
            "{rts} % RTS: 7a {ra:.4}, 7b {rb:.4} ({:+.2} %), {not_sustained} modes not a span resonance",
            100.0 * (rb - ra) / ra
        );
        assert!((rb - ra).abs() < 0.02 * ra, "{rts} %: 7a {ra} 7b {rb}");
        assert_eq!(not_sustained, 2, "{rts} %");
    }
}
