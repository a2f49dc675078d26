//! Thesis Table 5.2: conductor with one Stockbridge damper, T = 0, both ends
//! clamped, L = 13.375 m, damper at 4.1 m (right arm 4 kg, left 2.75 kg,
//! messengers 0.2 m, EI 3.19, ρA 0.2 kg/m, clamp height 0.05 m). Modes 1–6 and
//! 10 within 3 % of the thesis's ANSYS model. The counterweight inertias are
//! not stated for this case; the thesis code's values are used. The right
//! (heavier) arm points toward +x, i.e. toward mid-span.

use crate::common::*;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};
use stockbridge::model::Support;

const MODES: [usize; 7] = [1, 2, 3, 4, 5, 6, 10];
const ANSYS: [f64; 7] = [0.0531, 0.153, 0.373, 0.621, 0.845, 1.247, 2.84];
/// Without the damper (the thesis's MATLAB column; its mode 10 is a misprint, so not used).
const BARE: [f64; 6] = [0.07335, 0.202, 0.397, 0.657, 0.984, 1.381];

#[test]
fn damped_span_matches_ansys_within_3_percent() {
    let mut s = span(13.375, 0.0, 0.8127, 11.07, Support::Clamped);
    s.dampers
        .push(place(thesis_validation_damper(), 4.1, [1.0, -1.0]));
    let sol = span_modes(&s, ModeRange::Count(10), &MeshSpec::for_frequency(0.0)).unwrap();
    for (k, &n) in MODES.iter().enumerate() {
        let f = sol.modes[n - 1].frequency_hz;
        let e = rel_err(f, ANSYS[k]);
        println!(
            "mode {n}: FE {f:.4} Hz, ANSYS {} Hz, error {:.2} %",
            ANSYS[k],
            100.0 * e
        );
        assert!(e <= 0.03, "mode {n}: {f} vs ANSYS {} ({e})", ANSYS[k]);
    }
}

/// Without the damper the clamped T = 0 beam has the exact f_n = (β_nL)²/(2πL²)·√(EI/m);
/// the thesis's MATLAB column drifts up to 0.9 % from it (mode 6: 1.381 against
/// the exact 1.3692), a discretisation error of its coarse mesh, so the exact
/// roots are the reference here and the thesis values are only bounded.
#[test]
fn bare_span_matches_exact_clamped_beam_and_thesis_matlab_within_1_percent() {
    const BETA_L: [f64; 6] = [
        4.730040745,
        7.853204624,
        10.995607838,
        14.137165491,
        17.278759657,
        20.420352245,
    ];
    let (l, ei, m) = (13.375, 11.07, 0.8127);
    let s = span(l, 0.0, m, ei, Support::Clamped);
    let sol = span_modes(&s, ModeRange::Count(6), &MeshSpec::for_frequency(0.0)).unwrap();
    for (k, f_thesis) in BARE.iter().enumerate() {
        let exact = BETA_L[k].powi(2) / (2.0 * std::f64::consts::PI * l * l) * (ei / m).sqrt();
        let f = sol.modes[k].frequency_hz;
        println!(
            "bare mode {}: FE {f:.5}, exact {exact:.5}, thesis MATLAB {f_thesis}",
            k + 1
        );
        assert!(
            rel_err(f, exact) < 1e-4,
            "bare mode {}: {f} vs exact {exact}",
            k + 1
        );
        assert!(
            rel_err(*f_thesis, exact) < 0.01,
            "thesis bare mode {}: {f_thesis} vs {exact}",
            k + 1
        );
    }
}
