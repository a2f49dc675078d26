//! docs/physics.md §9.5: a damper alone on a fixed clamp (w = θ = 0) with massless
//! messengers. Each arm is then a cantilever with a tip mass and rotary
//! inertia: condensing the interior messenger nodes must give exactly
//! K = EI/ℓ³[12, −6ℓ; −6ℓ, 4ℓ²] and M = diag(m, J) on the tip (v, v'), to 1e-6,
//! for any number of messenger elements; and the damper's frequencies are the
//! 2-DOF cantilever's.

use crate::common::*;
use nalgebra::{DMatrix, Matrix2};
use stockbridge::fem::damper::damper_matrices;
use stockbridge::linalg::eigen::lowest_eigenpairs;
use stockbridge::linalg::skyline::SkylineMatrix;
use stockbridge::model::Damper;

fn massless_damper() -> Damper {
    let mut d = thesis_validation_damper();
    for a in d.arms.iter_mut() {
        a.mass_kg_m = 0.0;
    }
    d.arms[1].length_m = 0.15;
    d.arms[1].ei_nm2 = 4.9;
    d
}

/// Static condensation onto the tip DOFs of arm `arm` (exact here: the interior nodes carry no mass).
fn tip_matrices(d: &Damper, n: usize, arm: usize) -> (Matrix2<f64>, Matrix2<f64>) {
    let m = damper_matrices(d, [1.0, -1.0], n);
    let tip = [m.arm_dof(arm, n, 0), m.arm_dof(arm, n, 1)];
    let interior: Vec<usize> = (1..n)
        .flat_map(|k| [m.arm_dof(arm, k, 0), m.arm_dof(arm, k, 1)])
        .collect();
    let sub = |a: &DMatrix<f64>, r: &[usize], c: &[usize]| {
        DMatrix::from_fn(r.len(), c.len(), |i, j| a[(r[i], c[j])])
    };
    let mut k_tip = sub(&m.stiffness, &tip, &tip);
    if !interior.is_empty() {
        let k_ii = sub(&m.stiffness, &interior, &interior);
        let k_it = sub(&m.stiffness, &interior, &tip);
        let x = k_ii.lu().solve(&k_it).unwrap();
        k_tip -= sub(&m.stiffness, &tip, &interior) * x;
        // The interior is massless and couples to no mass.
        for &i in &interior {
            for j in 0..m.size() {
                assert_eq!(m.mass[(i, j)], 0.0);
            }
        }
    }
    let m_tip = sub(&m.mass, &tip, &tip);
    (
        Matrix2::new(k_tip[(0, 0)], k_tip[(0, 1)], k_tip[(1, 0)], k_tip[(1, 1)]),
        Matrix2::new(m_tip[(0, 0)], m_tip[(0, 1)], m_tip[(1, 0)], m_tip[(1, 1)]),
    )
}

#[test]
fn each_arm_is_the_analytic_cantilever_with_tip_mass() {
    let d = massless_damper();
    for n in [1, 2, 3, 6] {
        for (j, arm) in d.arms.iter().enumerate() {
            let (k, m) = tip_matrices(&d, n, j);
            let l = arm.length_m;
            let c = arm.ei_nm2 / l.powi(3);
            let k_ref = Matrix2::new(12.0 * c, -6.0 * l * c, -6.0 * l * c, 4.0 * l * l * c);
            let m_ref = Matrix2::new(arm.counterweight_kg, 0.0, 0.0, arm.inertia_kg_m2);
            for i in 0..4 {
                assert!(
                    (k[i] - k_ref[i]).abs() <= 1e-6 * k_ref.amax(),
                    "n {n} arm {j} K {k} vs {k_ref}"
                );
                assert!(
                    (m[i] - m_ref[i]).abs() <= 1e-6 * m_ref.amax(),
                    "n {n} arm {j} M {m} vs {m_ref}"
                );
            }
        }
    }
}

#[test]
fn damper_frequencies_on_fixed_clamp_equal_two_dof_cantilevers() {
    // The full damper (interior messenger nodes massless, so M is singular) solved by
    // the skyline eigensolver, against the closed-form 2-DOF cantilever of each arm.
    let d = massless_damper();
    let n = 3;
    let m = damper_matrices(&d, [1.0, -1.0], n);
    let size = m.size() - 2;
    let mut k_sky = SkylineMatrix::<f64>::from_profile(vec![0; size]).unwrap();
    let mut m_sky = k_sky.clone();
    for i in 0..size {
        for j in i..size {
            k_sky.add(i, j, m.stiffness[(i + 2, j + 2)]);
            m_sky.add(i, j, m.mass[(i + 2, j + 2)]);
        }
    }
    let found: Vec<f64> = lowest_eigenpairs(&k_sky, &m_sky, 4)
        .unwrap()
        .iter()
        .map(|p| p.lambda)
        .collect();
    let mut expected = Vec::new();
    for arm in &d.arms {
        let (l, ei, mt, jt) = (
            arm.length_m,
            arm.ei_nm2,
            arm.counterweight_kg,
            arm.inertia_kg_m2,
        );
        let (k11, k12, k22) = (12.0 * ei / l.powi(3), -6.0 * ei / l.powi(2), 4.0 * ei / l);
        // det(K − λ diag(m, J)) = 0.
        let a = mt * jt;
        let b = -(k11 * jt + k22 * mt);
        let c = k11 * k22 - k12 * k12;
        let disc = (b * b - 4.0 * a * c).sqrt();
        expected.push((-b - disc) / (2.0 * a));
        expected.push((-b + disc) / (2.0 * a));
    }
    expected.sort_by(f64::total_cmp);
    assert_eq!(found.len(), 4);
    for (f, e) in found.iter().zip(&expected) {
        assert!(rel_err(*f, *e) < 1e-6, "{f} vs {e}");
    }
}
