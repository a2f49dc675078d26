//! With e = m_c = J_c = 0 and one messenger element per arm, the generalised
//! damper's mass matrix is the thesis's: ½ q̇ᵀ M q̇ equals the kinetic energy of
//! thesis eqs. 3.31–3.34, evaluated here term by term with the messenger
//! integrals done by Simpson's rule. One slip of the thesis is corrected: in
//! eqs. 3.33–3.34 the θ̇² term of the rigidly carried messenger reads
//! (2/3)ρA L³ (and with a minus sign on the left), while ½∫ρA(ξθ̇)²dξ gives
//! (1/3)ρA L³ on both sides; a negative kinetic energy is impossible.

use crate::common::*;
use stockbridge::fem::beam::shape;
use stockbridge::fem::damper::damper_matrices;

/// ∫₀ᴸ g(ξ) dξ by composite Simpson.
fn simpson(l: f64, g: impl Fn(f64) -> f64) -> f64 {
    let n = 2000;
    let h = l / n as f64;
    let mut s = g(0.0) + g(l);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(i as f64 * h);
    }
    s * h / 3.0
}

/// Thesis kinetic energy; `v` = (v̇_tip, v̇'_tip) per arm, right arm toward +x.
fn thesis_kinetic_energy(w: f64, th: f64, vr: (f64, f64), vl: (f64, f64)) -> f64 {
    let d = thesis_validation_damper();
    let h = d.clamp_height_m;
    let (r, l) = (&d.arms[0], &d.arms[1]);
    let (lr, ll) = (r.length_m, l.length_m);
    // Messenger velocity relative to the clamp from the tip DOFs of one Hermite element.
    let field = |len: f64, v: (f64, f64)| {
        move |xi: f64| {
            let n = shape(xi, len);
            n[2] * v.0 + n[3] * v.1
        }
    };
    let (fr, fl) = (field(lr, vr), field(ll, vl));
    // eq. 3.31 and 3.32 (θ₂ = v'_r(L); θ₃ = −v'_l(L): the left arm's ξ runs toward −x).
    let t_mr = 0.5
        * r.counterweight_kg
        * (w * w
            + 2.0 * w * (th * lr + vr.0)
            + th * th * (h * h + lr * lr)
            + 2.0 * lr * vr.0 * th
            + vr.0 * vr.0)
        + 0.5 * r.inertia_kg_m2 * (th + vr.1).powi(2);
    let t_ml = 0.5
        * l.counterweight_kg
        * (w * w + 2.0 * w * (-th * ll + vl.0) + th * th * (h * h + ll * ll)
            - 2.0 * ll * vl.0 * th
            + vl.0 * vl.0)
        + 0.5 * l.inertia_kg_m2 * (th - vl.1).powi(2);
    // eq. 3.33 and 3.34 with the θ̇² slip corrected (1/3, same sign both sides).
    let (ra, la) = (r.mass_kg_m, l.mass_kg_m);
    let t_mmr = 0.5 * ra * lr * (w * w + (th * h).powi(2))
        + 0.5
            * ra
            * simpson(lr, |x| {
                2.0 * w * fr(x) + 2.0 * x * th * fr(x) + fr(x).powi(2)
            })
        + 0.5 * ra * (w * th * lr * lr + th * th * lr.powi(3) / 3.0);
    let t_mml = 0.5 * la * ll * (w * w + (th * h).powi(2))
        + 0.5
            * la
            * simpson(ll, |x| {
                2.0 * w * fl(x) - 2.0 * x * th * fl(x) + fl(x).powi(2)
            })
        + 0.5 * la * (-w * th * ll * ll + th * th * ll.powi(3) / 3.0);
    t_mr + t_ml + t_mmr + t_mml
}

#[test]
fn mass_matrix_reproduces_thesis_kinetic_energy() {
    let d = thesis_validation_damper();
    let m = damper_matrices(&d, [1.0, -1.0], 1);
    assert_eq!(m.size(), 6);
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..20 {
        let q: Vec<f64> = (0..6).map(|_| rnd()).collect();
        // Local DOFs: [w, θ, v_r, v'_r, v_l, v'_l].
        let mut ke = 0.0;
        for i in 0..6 {
            for j in 0..6 {
                ke += 0.5 * q[i] * m.mass[(i, j)] * q[j];
            }
        }
        let thesis = thesis_kinetic_energy(q[0], q[1], (q[2], q[3]), (q[4], q[5]));
        assert!(rel_err(ke, thesis) < 1e-10, "FE {ke} thesis {thesis}");
    }
}

#[test]
fn damper_mass_matrix_is_symmetric_positive_definite() {
    let mut d = thesis_validation_damper();
    d.clamp_mass_kg = 0.3;
    d.clamp_inertia_kg_m2 = 1e-4;
    d.arms[0].cg_offset_m = 0.02;
    let m = damper_matrices(&d, [-1.0, 1.0], 4);
    assert!((m.mass.clone() - m.mass.transpose()).amax() < 1e-14);
    assert!(m.mass.clone().cholesky().is_some());
}
