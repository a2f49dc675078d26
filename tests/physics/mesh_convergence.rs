//! Mesh convergence of the band modes: refining the conductor mesh and the
//! messenger mesh changes the coupled frequencies less and less, and the
//! default (10 elements per loop, 4 per arm) is converged to 2e-5.

use crate::common::*;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};
use stockbridge::model::{Damper, Support};

fn damped_span() -> stockbridge::model::Span {
    let mut s = span(100.0, 17280.0, 0.987, 16.0, Support::Clamped);
    let d: Damper = thesis_validation_damper();
    s.dampers.push(place(d.clone(), 1.1, [1.0, -1.0]));
    s.dampers.push(place(d, 98.9, [-1.0, 1.0]));
    s
}

fn frequencies(epw: usize, messenger: usize) -> Vec<f64> {
    let spec = MeshSpec {
        top_frequency_hz: 0.0,
        elements_per_half_wave: epw,
        max_element_m: None,
        messenger_elements: messenger,
    };
    let range = ModeRange::Interval {
        from_hz: 50.0,
        to_hz: 56.0,
    };
    span_modes(&damped_span(), range, &spec)
        .unwrap()
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .collect()
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "mode counts differ");
    a.iter()
        .zip(b)
        .map(|(x, y)| rel_err(*x, *y))
        .fold(0.0, f64::max)
}

#[test]
fn conductor_mesh_refinement_converges() {
    let (coarse, default, fine) = (frequencies(5, 4), frequencies(10, 4), frequencies(20, 4));
    let (e_coarse, e_default) = (max_rel_diff(&coarse, &fine), max_rel_diff(&default, &fine));
    println!("conductor mesh: 5/loop {e_coarse:.2e}, 10/loop {e_default:.2e} against 20/loop");
    assert!(e_default < 2e-5, "{e_default}");
    assert!(e_default < e_coarse);
}

#[test]
fn messenger_mesh_refinement_converges() {
    let f: Vec<Vec<f64>> = [1, 2, 4, 8].iter().map(|&n| frequencies(10, n)).collect();
    let e: Vec<f64> = (0..3).map(|i| max_rel_diff(&f[i], &f[3])).collect();
    println!("messenger mesh: 1, 2, 4 elements against 8: {e:?}");
    assert!(e[2] < 2e-5, "{e:?}");
    assert!(e[2] <= e[1] && e[1] <= e[0]);
}
