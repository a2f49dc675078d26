//! The damper's condensed 2×2 dynamic stiffness Z(ω) (a Schur complement of its
//! own DOFs) is exactly the force the fully assembled damper exerts on the
//! conductor: solve the whole span (conductor + damper DOFs) under a point
//! load, then compare D_local·q_local at the clamp with Z·(w, θ).

use crate::common::*;
use num_complex::Complex64;
use stockbridge::fem::assembly::assemble;
use stockbridge::fem::damper::{clamp_dynamic_stiffness, dynamic_matrix};
use stockbridge::fem::mesh::{build_mesh, MeshSpec};
use stockbridge::linalg::skyline::{combine, LdlFactor};
use stockbridge::model::Support;

#[test]
fn condensed_damper_equals_full_assembly_at_clamp() {
    let mut s = span(30.0, 17280.0, 0.987, 16.0, Support::Clamped);
    let mut d = thesis_validation_damper();
    for a in d.arms.iter_mut() {
        a.loss_factor = 0.1;
    }
    d.clamp_mass_kg = 0.4;
    d.arms[1].cg_offset_m = 0.015;
    s.dampers.push(place(d, 1.1, [1.0, -1.0]));
    let mesh = build_mesh(&s, &MeshSpec::for_frequency(60.0)).unwrap();
    let sys = assemble(&s, &mesh).unwrap();
    let load_node = mesh.locate(7.3).0;
    for f in [8.0, 23.0, 41.0, 57.0] {
        let omega = 2.0 * std::f64::consts::PI * f;
        let dyn_global = combine(&[
            (Complex64::new(1.0, 0.0), &sys.stiffness),
            (Complex64::new(0.0, 1.0), &sys.loss_stiffness),
            (Complex64::new(-omega * omega, 0.0), &sys.mass),
        ])
        .unwrap();
        let mut rhs = vec![Complex64::new(0.0, 0.0); sys.dofs.count];
        rhs[sys.dofs.node[load_node][0].unwrap()] = Complex64::new(1.0, 0.0);
        let q = LdlFactor::factor(&dyn_global).unwrap().solve(&rhs);
        let local = sys.damper_local(&q, 0);
        let d_local = dynamic_matrix(&sys.dampers[0], omega);
        let force: Vec<Complex64> = (0..local.len())
            .map(|a| (0..local.len()).map(|b| d_local[(a, b)] * local[b]).sum())
            .collect();
        let scale = force[0].norm() + force[1].norm();
        // Internal DOFs carry no external load.
        for (a, r) in force.iter().enumerate().skip(2) {
            assert!(
                r.norm() < 1e-8 * scale,
                "f {f}: internal row {a} residual {r}"
            );
        }
        let z = clamp_dynamic_stiffness(&sys.dampers[0], omega).unwrap();
        for a in 0..2 {
            let zq = z[(a, 0)] * local[0] + z[(a, 1)] * local[1];
            assert!(
                (zq - force[a]).norm() < 1e-8 * scale,
                "f {f}: Z·q {zq} vs full {}",
                force[a]
            );
        }
    }
}
