//! The generalised Stockbridge damper element (docs/physics.md §3): rigid clamp of
//! height h, two messenger arms of several Hermite elements each, counterweights
//! with mass, rotary inertia and centre-of-gravity offset, hysteretic loss.
//! Its matrices are on local DOFs [w, θ, arm 0 nodes…, arm 1 nodes…], where
//! (w, θ) are the conductor's at the clamp and the arm DOFs are the messenger
//! deflection (v, dv/dξ) *relative to the rigid clamp*, at nodes 1..n of each
//! arm (node 0 is built into the clamp). Derived from the kinetic and strain
//! energies, not transcribed from the thesis code (which has slips).

use super::beam::{bending_stiffness, gauss4, shape};
use crate::model::Damper;
use nalgebra::{DMatrix, Matrix2};
use num_complex::Complex64;

/// Local matrices of one damper. `loss_stiffness` is Σⱼ ηⱼ Kⱼ, so the complex
/// dynamic stiffness is K + i·K_loss − ω² M.
#[derive(Debug, Clone)]
pub struct DamperMatrices {
    pub mass: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    pub loss_stiffness: DMatrix<f64>,
    /// Messenger elements per arm.
    pub elements_per_arm: usize,
}

impl DamperMatrices {
    /// Number of local DOFs (2 clamp DOFs plus the arms').
    pub fn size(&self) -> usize {
        self.mass.nrows()
    }

    /// Local index of DOF `which` (0: v, 1: dv/dξ) at node `node` (1..=n) of arm `arm`.
    pub fn arm_dof(&self, arm: usize, node: usize, which: usize) -> usize {
        arm_dof(self.elements_per_arm, arm, node, which)
    }
}

fn arm_dof(n: usize, arm: usize, node: usize, which: usize) -> usize {
    2 + arm * 2 * n + 2 * (node - 1) + which
}

/// Builds the damper's local matrices. `arm_sign[j]` is +1 when arm j points
/// toward +x along the span, −1 otherwise; `elements_per_arm` ≥ 1.
pub fn damper_matrices(
    damper: &Damper,
    arm_sign: [f64; 2],
    elements_per_arm: usize,
) -> DamperMatrices {
    let n = elements_per_arm.max(1);
    let size = 2 + 4 * n;
    let mut mass = DMatrix::<f64>::zeros(size, size);
    let mut stiffness = DMatrix::<f64>::zeros(size, size);
    let mut loss = DMatrix::<f64>::zeros(size, size);
    let h = damper.clamp_height_m;
    let (gp, gw) = gauss4();

    // Clamp: ½ m_c ẇ² + ½ J_c θ̇².
    mass[(0, 0)] += damper.clamp_mass_kg;
    mass[(1, 1)] += damper.clamp_inertia_kg_m2;

    for (j, arm) in damper.arms.iter().enumerate() {
        let s = arm_sign[j];
        let le = arm.length_m / n as f64;
        for e in 0..n {
            // Local DOFs of this messenger element (None for the root node, fixed in the clamp).
            let nodes = [e, e + 1];
            let dofs: Vec<Option<usize>> = nodes
                .iter()
                .flat_map(|&k| {
                    (0..2).map(move |w| {
                        if k == 0 {
                            None
                        } else {
                            Some(arm_dof(n, j, k, w))
                        }
                    })
                })
                .collect();
            // Messenger mass: ½∫ρA (Ẇ² + U̇²) dξ with W = w + sξθ + v(ξ), U = hθ.
            for (g, wq) in gp.iter().zip(gw.iter()) {
                let xi_local = 0.5 * le * (1.0 + g);
                let xi = e as f64 * le + xi_local;
                let weight = 0.5 * le * wq * arm.mass_kg_m;
                let nv = shape(xi_local, le);
                let mut field: Vec<(usize, f64)> = vec![(0, 1.0), (1, s * xi)];
                for (a, dof) in dofs.iter().enumerate() {
                    if let Some(d) = dof {
                        field.push((*d, nv[a]));
                    }
                }
                add_outer(&mut mass, &field, weight);
            }
            mass[(1, 1)] += arm.mass_kg_m * le * h * h;
            // Messenger strain energy ½∫EI(1 + iη) v''² dξ on the relative deflection.
            let ke = bending_stiffness(arm.ei_nm2, le);
            for a in 0..4 {
                for b in 0..4 {
                    if let (Some(da), Some(db)) = (dofs[a], dofs[b]) {
                        stiffness[(da, db)] += ke[a][b];
                        loss[(da, db)] += arm.loss_factor * ke[a][b];
                    }
                }
            }
        }
        // Counterweight: W_cw = w + s(ℓ−e)θ + v(ℓ) − e v'(ℓ), U = hθ, ψ = θ + s v'(ℓ).
        let (tip_v, tip_slope) = (arm_dof(n, j, n, 0), arm_dof(n, j, n, 1));
        let ecg = arm.cg_offset_m;
        let translation = [
            (0, 1.0),
            (1, s * (arm.length_m - ecg)),
            (tip_v, 1.0),
            (tip_slope, -ecg),
        ];
        add_outer(&mut mass, &translation, arm.counterweight_kg);
        mass[(1, 1)] += arm.counterweight_kg * h * h;
        add_outer(&mut mass, &[(1, 1.0), (tip_slope, s)], arm.inertia_kg_m2);
    }
    DamperMatrices {
        mass,
        stiffness,
        loss_stiffness: loss,
        elements_per_arm: n,
    }
}

/// a += weight · g gᵀ for a sparse field vector g given as (index, value) pairs.
fn add_outer(a: &mut DMatrix<f64>, field: &[(usize, f64)], weight: f64) {
    for &(i, gi) in field {
        for &(j, gj) in field {
            a[(i, j)] += weight * gi * gj;
        }
    }
}

/// Complex dynamic stiffness K + iK_loss − ω²M of the damper's local DOFs.
pub fn dynamic_matrix(m: &DamperMatrices, omega_rad_s: f64) -> DMatrix<Complex64> {
    let size = m.size();
    DMatrix::from_fn(size, size, |i, j| {
        Complex64::new(
            m.stiffness[(i, j)] - omega_rad_s * omega_rad_s * m.mass[(i, j)],
            m.loss_stiffness[(i, j)],
        )
    })
}

/// The damper condensed onto the clamp's (w, θ) at angular frequency ω: the
/// exact Schur complement Z = D_cc − D_ci D_ii⁻¹ D_ic. `None` when the arms
/// are exactly at an undamped internal resonance (D_ii singular).
pub fn clamp_dynamic_stiffness(m: &DamperMatrices, omega_rad_s: f64) -> Option<Matrix2<Complex64>> {
    let d = dynamic_matrix(m, omega_rad_s);
    let size = m.size();
    let ni = size - 2;
    let d_ii = d.view((2, 2), (ni, ni)).into_owned();
    let d_ic = d.view((2, 0), (ni, 2)).into_owned();
    let d_ci = d.view((0, 2), (2, ni)).into_owned();
    let x = d_ii.lu().solve(&d_ic)?;
    let schur = d.view((0, 0), (2, 2)).into_owned() - d_ci * x;
    if schur.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
        Some(Matrix2::new(
            schur[(0, 0)],
            schur[(0, 1)],
            schur[(1, 0)],
            schur[(1, 1)],
        ))
    } else {
        None
    }
}

/// Vertical displacement of each counterweight's centre of gravity,
/// W_cw = w + s(ℓ − e)θ + v(ℓ) − e v'(ℓ), from the damper's local DOF values.
pub(crate) fn counterweight_displacements<T: crate::linalg::Scalar>(
    damper: &Damper,
    arm_sign: [f64; 2],
    m: &DamperMatrices,
    local: &[T],
) -> [T; 2] {
    let n = m.elements_per_arm;
    let one = |j: usize| {
        let arm = &damper.arms[j];
        let e = arm.cg_offset_m;
        local[0]
            + T::from_f64(arm_sign[j] * (arm.length_m - e)) * local[1]
            + local[m.arm_dof(j, n, 0)]
            - T::from_f64(e) * local[m.arm_dof(j, n, 1)]
    };
    [one(0), one(1)]
}

/// Power dissipated in the messengers, ½ω·qᴴ K_loss q, for local DOF
/// amplitudes q at angular frequency ω (equal to ½ω·Im(q_cᴴ Z q_c) on the
/// clamp DOFs when the arms are in equilibrium).
pub fn dissipated_power_w(m: &DamperMatrices, omega_rad_s: f64, local: &[Complex64]) -> f64 {
    let size = m.size();
    let mut sum = 0.0;
    for i in 0..size {
        for j in 0..size {
            let k = m.loss_stiffness[(i, j)];
            if k != 0.0 {
                sum += k * (local[i].conj() * local[j]).re;
            }
        }
    }
    0.5 * omega_rad_s * sum
}
