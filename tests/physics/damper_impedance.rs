//! The laboratory impedance (IEC 61897: clamp shaken vertically, θ = 0)
//! against independent solutions: (1) massless messengers with point
//! counterweights, where each arm is a 2-DOF cantilever on a moving base whose
//! clamp force is −ω² m (w + v_tip), solved here by hand with the complex
//! stiffness EI(1 + iη); (2) the rigid-body limit ω → 0, where Z_lab → iω·(total mass).

use crate::common::*;
use num_complex::Complex64;
use stockbridge::fem::impedance::lab_impedance;
use stockbridge::model::standards::LAB_VELOCITY_M_S;

#[test]
fn massless_messenger_impedance_equals_two_dof_base_excited_cantilevers() {
    let mut d = thesis_validation_damper();
    for a in d.arms.iter_mut() {
        a.mass_kg_m = 0.0;
        a.loss_factor = 0.08;
    }
    d.arms[1].length_m = 0.13;
    let freqs = [3.0, 7.5, 11.0, 19.0, 33.0, 60.0];
    let points = lab_impedance(&d, &freqs, 3).unwrap();
    for (p, &f) in points.iter().zip(&freqs) {
        let w = 2.0 * std::f64::consts::PI * f;
        let mut z_ww = Complex64::new(0.0, 0.0);
        for arm in &d.arms {
            let (l, m, j) = (arm.length_m, arm.counterweight_kg, arm.inertia_kg_m2);
            let c = Complex64::new(arm.ei_nm2, arm.ei_nm2 * arm.loss_factor) / l.powi(3);
            // (K − ω²M) q = ω² M [1, 0]ᵀ per unit base displacement, q = (v_tip, v'_tip).
            let (a11, a12, a22) = (
                c * 12.0 - w * w * m,
                c * (-6.0 * l),
                c * (4.0 * l * l) - w * w * j,
            );
            let det = a11 * a22 - a12 * a12;
            let v_tip = a22 * (w * w * m) / det;
            z_ww += -w * w * m * (Complex64::new(1.0, 0.0) + v_tip);
        }
        let z_lab = z_ww / Complex64::new(0.0, w);
        let got = p.impedance_ns_m.magnitude;
        assert!(
            rel_err(got, z_lab.norm()) < 1e-9,
            "{f} Hz: |Z| {got} vs {}",
            z_lab.norm()
        );
        let dphase = (p.impedance_ns_m.phase_deg - z_lab.arg().to_degrees()).abs();
        assert!(
            dphase < 1e-7,
            "{f} Hz: phase {} vs {}",
            p.impedance_ns_m.phase_deg,
            z_lab.arg().to_degrees()
        );
        let power = 0.5 * LAB_VELOCITY_M_S.powi(2) * z_lab.re;
        assert!(rel_err(p.power_w_at_0_1_m_s, power) < 1e-8, "{f} Hz");
        assert!(p.power_w_at_0_1_m_s > 0.0);
    }
}

#[test]
fn low_frequency_impedance_is_the_total_mass() {
    let mut d = thesis_validation_damper();
    d.clamp_mass_kg = 0.35;
    for a in d.arms.iter_mut() {
        a.loss_factor = 0.1;
    }
    let total: f64 = d.clamp_mass_kg
        + d.arms
            .iter()
            .map(|a| a.counterweight_kg + a.mass_kg_m * a.length_m)
            .sum::<f64>();
    // Far below the first arm resonance (≈ 2.7 Hz) the dynamic correction (f/f₁)² is ~1e-7.
    let f = 0.001;
    let p = &lab_impedance(&d, &[f], 4).unwrap()[0];
    let mass_line = 2.0 * std::f64::consts::PI * f * total;
    assert!(
        rel_err(p.impedance_ns_m.magnitude, mass_line) < 1e-5,
        "{} vs {mass_line}",
        p.impedance_ns_m.magnitude
    );
    assert!((p.impedance_ns_m.phase_deg - 90.0).abs() < 0.01);
}
