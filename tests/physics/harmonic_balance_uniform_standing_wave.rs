//! docs/physics.md §9.13, second half: on a uniform standing wave the
//! distributed damping of the harmonic balance (§7c) dissipates exactly what
//! the per-metre laws say. A bare pinned span carrying n whole loops of
//! w = Y sin(kx), k = nπ/L, at the ω its dispersion relation gives:
//! ½ω² qᴴC_self q = L·p_c(Y) and ½ω² qᴴC_wind q = L·p_w(Y) to 1e-6, in both
//! conventions (on a standing wave they coincide).

use crate::common::*;
use stockbridge::aeolian::harmonic::DistributedDamping;
use stockbridge::aeolian::settings::WaveConvention;
use stockbridge::fem::assembly::assemble;
use stockbridge::fem::mesh::{build_mesh, MeshSpec};
use stockbridge::model::Support;

const LENGTH_M: f64 = 100.0;

fn check(loops: usize, y: f64, convention: WaveConvention) -> [f64; 2] {
    let mut span = acsr_240_40_span(LENGTH_M, 0.2);
    span.supports = [Support::Pinned; 2];
    let mut settings = acsr_240_40_settings();
    settings.convention = convention;
    let (m, ei, t) = (
        span.conductor.mass_kg_m,
        span.conductor.ei_min_nm2,
        span.tension_n,
    );
    let k = loops as f64 * std::f64::consts::PI / LENGTH_M;
    let omega = ((ei * k.powi(4) + t * k * k) / m).sqrt();
    let f = omega / (2.0 * std::f64::consts::PI);
    let mut spec = MeshSpec::for_frequency(f);
    spec.elements_per_half_wave = 40;
    let sys = assemble(&span, &build_mesh(&span, &spec).unwrap()).unwrap();
    let mut q = vec![0.0; sys.dofs.count];
    for (node, x) in sys.dofs.node.iter().zip(&sys.mesh.nodes_x_m) {
        if let Some(i) = node[0] {
            q[i] = y * (k * x).sin();
        }
        if let Some(i) = node[1] {
            q[i] = y * k * (k * x).cos();
        }
    }
    let qc: Vec<num_complex::Complex64> = q
        .iter()
        .map(|&v| num_complex::Complex64::new(v, 0.0))
        .collect();
    let damping = DistributedDamping::new(&span, &sys, &settings, omega);
    let c = damping.coefficients(&qc);
    let dissipated = |per_element: &[f64]| {
        let cm = damping.matrix(per_element).unwrap();
        let cq = cm.mul_vec(&q);
        0.5 * omega * omega * q.iter().zip(&cq).map(|(a, b)| a * b).sum::<f64>()
    };
    let p_self = LENGTH_M * settings.self_damping.power_w_m(y, f, t);
    let p_wind = LENGTH_M * settings.wind.power_w_m(y, f, settings.diameter_m).power_w_m;
    let (e_self, e_wind) = (
        rel_err(dissipated(&c.self_damping), p_self),
        rel_err(dissipated(&c.wind), p_wind),
    );
    println!(
        "{convention:?}: {loops} loops at {f:.3} Hz, Y = {:.3} mm, {} elements: self-damping {:.6e} W (L·p_c {p_self:.6e}, {e_self:.1e}), wind {:.6e} W (L·p_w {p_wind:.6e}, {e_wind:.1e})",
        1e3 * y,
        sys.mesh.elements(),
        dissipated(&c.self_damping),
        dissipated(&c.wind)
    );
    assert!(e_self < 1e-6 && e_wind < 1e-6, "{e_self:e} {e_wind:e}");
    // The powers the coefficients report are the same sums.
    assert!(rel_err(c.powers.self_damping, p_self) < 1e-6);
    assert!(rel_err(c.powers.wind, p_wind) < 1e-6);
    [e_self, e_wind]
}

#[test]
fn uniform_standing_wave_dissipates_the_per_metre_laws_exactly() {
    let mut worst: f64 = 0.0;
    for convention in [WaveConvention::Energy, WaveConvention::LoopMax] {
        for (loops, y) in [(13, 0.004), (40, 0.0015), (80, 0.0008)] {
            let [a, b] = check(loops, y, convention);
            worst = worst.max(a).max(b);
        }
    }
    println!("worst relative difference {worst:.2e}");
}
