//! docs/physics.md §7b, last line: for a light damper the exact dissipation
//! on the damped mode, P_d = ½ω φ_dᴴK_η φ_d, agrees with the first-order
//! estimate ½ω Im(φᵀZ_dφ) on the undamped mode within a few percent, both
//! per unit loop maximum squared. The damper is the thesis damper with its
//! masses, inertias and stiffnesses × 1e-2, on 80 m ACSR 240/40 at 20 % RTS.
//!
//! Compared only where first order applies: the damped eigenvalue within
//! `REACH` of the start's first-order eigenvalue θ₀ = λ + iφᵀK_ηφ, measured
//! in the distance from λ to the nearest other undamped eigenvalue. The
//! scaled damper keeps its own resonances (16.67 and 37.70 Hz, k/m
//! unchanged); the span modes next to them are, undamped, span–damper
//! hybrids (up to 16 % of their kinetic energy in the 1 %-size damper), and
//! the messenger loss pulls them apart again: the damped mode keeps < 0.5 %
//! in the damper, and its eigenvalue moves by 0.24–0.79 mode spacings from
//! θ₀ (16.56, 37.29 and 38.13 Hz, P_d off first order by −14.6, +11.9 and
//! +2.7 %). No expansion around that start holds there; the departure
//! grows like about 5 × the reach elsewhere (worst 3.3 % at reach 6.8e-3,
//! 17.39 Hz).

use crate::common::*;
use num_complex::Complex64;
use std::f64::consts::PI;
use stockbridge::aeolian::modal::damped_modes;
use stockbridge::fem::assembly::System;
use stockbridge::fem::damper::{clamp_dynamic_stiffness, dissipated_power_w};
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};

/// Largest |w| along the conductor, eight samples per element.
fn peak<T: stockbridge::linalg::Scalar>(system: &System, q: &[T]) -> f64 {
    let x = &system.mesh.nodes_x_m;
    let mut best: f64 = 0.0;
    for e in 0..x.len() - 1 {
        for k in 0..8 {
            let at = x[e] + (x[e + 1] - x[e]) * k as f64 / 8.0;
            best = best.max(system.deflection(q, at).0.modulus());
        }
    }
    best
}

/// Largest |λ_d − θ₀| / (distance to the nearest other undamped λ) compared.
const REACH: f64 = 1e-2;

#[test]
fn light_damper_damped_mode_power_matches_first_order() {
    let mut span = acsr_240_40_span(80.0, 0.2);
    let damper = scaled_damper(&thesis_4r_damper(0.1), 1e-2);
    span.dampers.push(place(damper, 1.1, [1.0, -1.0]));
    let spec = MeshSpec::for_frequency(60.0);
    let band = ModeRange::Interval {
        from_hz: 10.0,
        to_hz: 60.0,
    };
    let undamped = span_modes(&span, band, &spec).unwrap();
    let damped = damped_modes(&span, [10.0, 60.0], &spec).unwrap();
    let sys = &damped.system;
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for mode in &damped.modes {
        let start = undamped
            .modes
            .iter()
            .find(|m| m.index == mode.undamped_index)
            .unwrap();
        let omega = 2.0 * PI * mode.frequency_hz;
        let y = peak(sys, &mode.vector);
        let exact = dissipated_power_w(&sys.dampers[0], omega, &sys.damper_local(&mode.vector, 0))
            / (y * y);
        let phi: Vec<Complex64> = start.vector.iter().map(|&v| v.into()).collect();
        let local = sys.damper_local(&phi, 0);
        let omega_u = 2.0 * PI * start.frequency_hz;
        let z = clamp_dynamic_stiffness(&sys.dampers[0], omega_u).unwrap();
        let (w, t) = (local[0], local[1]);
        let quad = w * (z[(0, 0)] * w + z[(0, 1)] * t) + t * (z[(1, 0)] * w + z[(1, 1)] * t);
        let y_u = peak(sys, &phi);
        let first = 0.5 * omega_u * quad.im / (y_u * y_u);
        // "Light": the damper's vertical impedance small against the wave's √(Tm).
        let loading =
            (z[(0, 0)] / Complex64::new(0.0, omega_u)).norm() / (span.tension_n * 0.987).sqrt();
        let lambda_u = (2.0 * PI * start.frequency_hz).powi(2);
        let loss = sys.loss_stiffness.mul_vec(&start.vector);
        let theta0 = Complex64::new(
            lambda_u,
            start.vector.iter().zip(&loss).map(|(a, b)| a * b).sum(),
        );
        let spacing = undamped
            .modes
            .iter()
            .filter(|m| m.index != start.index)
            .map(|m| ((2.0 * PI * m.frequency_hz).powi(2) - lambda_u).abs())
            .fold(f64::INFINITY, f64::min);
        let reach = (mode.lambda - theta0).norm() / spacing;
        // A damped mode living in the damper is no span mode to compare.
        if loading < 0.05 && mode.damper_kinetic_fraction < 0.1 && reach <= REACH {
            compared += 1;
            worst = worst.max(rel_err(exact, first));
        }
    }
    println!(
        "light damper: {compared} of {} damped modes lightly loaded and within first-order reach, worst P_d against first order {:.3} %",
        damped.modes.len(),
        100.0 * worst
    );
    assert!(compared > 50, "{compared}");
    assert!(worst < 0.04, "{worst}");
}
