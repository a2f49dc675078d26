//! docs/physics.md §7: for a light damper, the first-order estimate of its power,
//! P_d ≈ ½ω·Im(φ_cᵀ Z_d φ_c) on the undamped mode φ, agrees with the exact
//! dissipation from the coupled forced response within a few percent (both
//! per unit antinode amplitude squared). A heavy, well placed damper changes
//! the shape and the two part: that is checked too, as the reason the
//! coupled model exists.

use crate::common::*;
use num_complex::Complex64;
use stockbridge::aeolian::resonance::{forced_response, loops_of};
use stockbridge::fem::damper::{clamp_dynamic_stiffness, dissipated_power_w};
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};
use stockbridge::model::Damper;

/// (damper loading, exact, first-order) damper power per unit antinode² at each mode of 10–60 Hz.
fn powers(damper: Damper) -> Vec<(f64, f64, f64)> {
    let mut span = acsr_240_40_span(80.0, 0.2);
    span.dampers.push(place(damper, 1.1, [1.0, -1.0]));
    let range = ModeRange::Interval {
        from_hz: 10.0,
        to_hz: 60.0,
    };
    let sol = span_modes(&span, range, &MeshSpec::for_frequency(60.0)).unwrap();
    let sys = &sol.system;
    sol.modes
        .iter()
        .map(|mode| {
            let omega = 2.0 * std::f64::consts::PI * mode.frequency_hz;
            let q = forced_response(sys, mode).unwrap();
            let (_, peaks_q) = loops_of(sys, mode, &q);
            let y_q = peaks_q.iter().cloned().fold(0.0, f64::max);
            let exact =
                dissipated_power_w(&sys.dampers[0], omega, &sys.damper_local(&q, 0)) / (y_q * y_q);
            let phi: Vec<Complex64> = mode
                .vector
                .iter()
                .map(|&v| Complex64::new(v, 0.0))
                .collect();
            let (_, peaks_phi) = loops_of(sys, mode, &phi);
            let y_phi = peaks_phi.iter().cloned().fold(0.0, f64::max);
            let local = sys.damper_local(&phi, 0);
            let z = clamp_dynamic_stiffness(&sys.dampers[0], omega).unwrap();
            let (w, t) = (local[0], local[1]);
            let quad = w * (z[(0, 0)] * w + z[(0, 1)] * t) + t * (z[(1, 0)] * w + z[(1, 1)] * t);
            let first = 0.5 * omega * quad.im / (y_phi * y_phi);
            // How strongly the damper loads the wave: its vertical impedance against
            // the conductor's wave impedance √(T m) (the first-order theory needs ≪ 1).
            let loading =
                (z[(0, 0)] / Complex64::new(0.0, omega)).norm() / (span.tension_n * 0.987).sqrt();
            (loading, exact, first)
        })
        .collect()
}

#[test]
fn light_damper_power_matches_first_order_modal_estimate() {
    let mut light = thesis_4r_damper(0.1);
    for a in light.arms.iter_mut() {
        a.counterweight_kg *= 0.05;
        a.inertia_kg_m2 *= 0.05;
        a.mass_kg_m *= 0.05;
        a.ei_nm2 *= 0.05;
    }
    let p = powers(light);
    // Near its own resonance (≈ 16.5 Hz) even a light damper loads the wave
    // strongly and hybridises with the span mode; "light" means loading < 5 %.
    let light: Vec<_> = p.iter().filter(|(loading, _, _)| *loading < 0.05).collect();
    let worst = light
        .iter()
        .map(|(_, e, f)| rel_err(*f, *e))
        .fold(0.0, f64::max);
    println!(
        "light damper: {} of {} modes lightly loaded, worst first-order error {:.3} %",
        light.len(),
        p.len(),
        100.0 * worst
    );
    assert!(light.len() > 30);
    assert!(worst < 0.03, "{worst}");
}

#[test]
fn heavy_damper_departs_from_first_order_estimate() {
    let p = powers(thesis_4r_damper(0.1));
    let worst = p
        .iter()
        .map(|(_, e, f)| rel_err(*f, *e))
        .fold(0.0, f64::max);
    assert!(p.iter().any(|(loading, _, _)| *loading > 0.2));
    println!(
        "thesis damper: worst first-order error {:.1} %",
        100.0 * worst
    );
    assert!(worst > 0.1, "{worst}");
}
