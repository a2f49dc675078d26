//! The eigensolver where issue 9's optimisation stopped (seeds 2 and 5 of
//! 1–8, two dampers per end at 15/20 % RTS): the span being verified, a
//! mirror-symmetric design, has a mode at 45.65 Hz where the unpivoted LDLᵀ
//! of K − σM at shifts next to the eigenvalue leaves Rayleigh-quotient
//! iteration at a true residual of ~1e-9. And the acceptance test itself: the
//! same eigenvalues when K and M are rescaled, and repeated or nearly repeated
//! eigenvalues returned with an M-orthonormal basis.

use crate::common::*;
use std::f64::consts::PI;
use stockbridge::fem::assembly::System;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{natural_modes, span_modes, Mode, ModeRange};
use stockbridge::linalg::eigen::lowest_eigenpairs;
use stockbridge::linalg::skyline::{combine, SkylineMatrix};
use stockbridge::model::Span;

/// The span being verified when seed 2 stopped (dumped from the optimiser):
/// 372 m of ACSR 240/40 at 15 % RTS, thesis-4r 1.7343… m from each end,
/// mirrored.
fn seed_2_span() -> Span {
    let mut s = acsr_240_40_span(372.0, 0.15);
    let x = 1.7343477166363128;
    s.dampers.push(place(thesis_4r_damper(0.1), x, [-1.0, 1.0]));
    s.dampers
        .push(place(thesis_4r_damper(0.1), 372.0 - x, [1.0, -1.0]));
    s
}

/// The verification's band (the wind's 1–7 m/s at St 0.185) and mesh.
const BAND_HZ: [f64; 2] = [8.447488584474886, 59.1324200913242];

fn band() -> ModeRange {
    ModeRange::Interval {
        from_hz: BAND_HZ[0],
        to_hz: BAND_HZ[1],
    }
}

fn band_mesh() -> MeshSpec {
    MeshSpec {
        top_frequency_hz: BAND_HZ[1],
        elements_per_half_wave: 10,
        max_element_m: None,
        messenger_elements: 4,
    }
}

fn lambda(mode: &Mode) -> f64 {
    (2.0 * PI * mode.frequency_hz).powi(2)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// ‖Kx − λMx‖ / ‖Kx‖.
fn relative_residual(k: &SkylineMatrix<f64>, m: &SkylineMatrix<f64>, l: f64, x: &[f64]) -> f64 {
    let (kx, mx) = (k.mul_vec(x), m.mul_vec(x));
    let r: Vec<f64> = kx.iter().zip(&mx).map(|(a, b)| a - l * b).collect();
    norm(&r) / norm(&kx)
}

/// Largest |xᵢᵀ M xⱼ − δᵢⱼ|.
fn m_orthonormality_error(m: &SkylineMatrix<f64>, xs: &[&[f64]]) -> f64 {
    let mxs: Vec<Vec<f64>> = xs.iter().map(|x| m.mul_vec(x)).collect();
    let mut worst = 0.0f64;
    for (i, x) in xs.iter().enumerate() {
        for (j, mx) in mxs.iter().enumerate().skip(i) {
            let want = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((dot(x, mx) - want).abs());
        }
    }
    worst
}

#[test]
fn seed_2_mirror_symmetric_span_band_modes_converge() {
    let sol = span_modes(&seed_2_span(), band(), &band_mesh()).unwrap();
    let (k, m) = (&sol.system.stiffness, &sol.system.mass);
    assert_eq!(sol.modes.len(), 331);
    // The mode that was refused: number 303, alone (its neighbours ~560 away in λ).
    let at = sol.modes.iter().position(|md| md.index == 303).unwrap();
    let (below, mode, above) = (&sol.modes[at - 1], &sol.modes[at], &sol.modes[at + 1]);
    println!(
        "λ302..304 = {:.10} {:.10} {:.10}",
        lambda(below),
        lambda(mode),
        lambda(above)
    );
    assert!(
        rel_err(lambda(mode), 82280.25957) < 1e-10,
        "{}",
        lambda(mode)
    );
    assert!(lambda(mode) - lambda(below) > 500.0 && lambda(above) - lambda(mode) > 500.0);
    let worst_residual = sol
        .modes
        .iter()
        .map(|md| relative_residual(k, m, lambda(md), &md.vector))
        .fold(0.0, f64::max);
    let residual_303 = relative_residual(k, m, lambda(mode), &mode.vector);
    let vectors: Vec<&[f64]> = sol.modes.iter().map(|md| md.vector.as_slice()).collect();
    let orthonormality = m_orthonormality_error(m, &vectors);
    println!(
        "mode 303 residual {residual_303:.2e}, worst {worst_residual:.2e}, M-orthonormality {orthonormality:.2e}"
    );
    assert!(residual_303 < 1e-12, "{residual_303:e}");
    assert!(worst_residual < 1e-11, "{worst_residual:e}");
    assert!(orthonormality < 1e-8, "{orthonormality:e}");
}

/// The system with K → αK and M → βM.
fn rescaled(system: &System, alpha: f64, beta: f64) -> System {
    let mut s = system.clone();
    s.stiffness = combine(&[(alpha, &system.stiffness)]).unwrap();
    s.mass = combine(&[(beta, &system.mass)]).unwrap();
    s
}

#[test]
fn seed_2_span_modes_unchanged_by_scaling_k_up_and_m_down_by_1e6() {
    let sol = span_modes(&seed_2_span(), band(), &band_mesh()).unwrap();
    let scaled = rescaled(&sol.system, 1e6, 1e-6);
    // λ → 1e12 λ, so f → 1e6 f.
    let range = ModeRange::Interval {
        from_hz: 1e6 * BAND_HZ[0],
        to_hz: 1e6 * BAND_HZ[1],
    };
    let modes = natural_modes(&scaled, range).unwrap();
    assert_eq!(modes.len(), sol.modes.len());
    let worst = modes
        .iter()
        .zip(&sol.modes)
        .map(|(s, o)| {
            assert_eq!(s.index, o.index);
            rel_err(lambda(s) * 1e-12, lambda(o))
        })
        .fold(0.0, f64::max);
    println!("largest relative change of λ: {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

/// Two fixed–fixed chains of `n` masses (K = tridiag(−1, 2, −1), consistent
/// M = tridiag(1, 4, 1)/6), the second one's K times 1 + `split`, with
/// their DOFs interleaved so that one banded profile holds both; and the
/// chain's eigenvalues 6(1 − cos θ)/(2 + cos θ), θ = iπ/(n + 1).
fn interleaved_chains(n: usize, split: f64) -> (SkylineMatrix<f64>, SkylineMatrix<f64>, Vec<f64>) {
    let profile: Vec<usize> = (0..2 * n).map(|j| j.saturating_sub(2)).collect();
    let mut k = SkylineMatrix::from_profile(profile.clone()).unwrap();
    let mut m = SkylineMatrix::from_profile(profile).unwrap();
    for (copy, factor) in [(0, 1.0), (1, 1.0 + split)] {
        for i in 0..n {
            let d = 2 * i + copy;
            k.add(d, d, 2.0 * factor);
            m.add(d, d, 4.0 / 6.0);
            if i + 1 < n {
                k.add(d, d + 2, -factor);
                m.add(d, d + 2, 1.0 / 6.0);
            }
        }
    }
    let exact = (1..=n)
        .map(|i| {
            let c = (i as f64 * PI / (n as f64 + 1.0)).cos();
            6.0 * (1.0 - c) / (2.0 + c)
        })
        .collect();
    (k, m, exact)
}

#[test]
fn repeated_and_1e12_split_eigenvalues_come_back_as_orthonormal_pairs() {
    let (n, pairs) = (12, 5);
    for split in [0.0, 1e-12, 1e-9] {
        let (k, m, exact) = interleaved_chains(n, split);
        let found = lowest_eigenpairs(&k, &m, 2 * pairs).unwrap();
        assert_eq!(found.len(), 2 * pairs);
        for (i, two) in found.chunks(2).enumerate() {
            let (lo, hi) = (two[0].lambda, two[1].lambda);
            assert!(
                rel_err(lo, exact[i]) < 1e-13,
                "split {split}: {lo} vs {}",
                exact[i]
            );
            let measured = (hi - lo) / lo;
            println!("split {split:e}, pair {i}: measured {measured:.4e}");
            assert!(
                (measured - split).abs() < 1e-14,
                "split {split}: {measured:e}"
            );
        }
        for p in &found {
            let res = relative_residual(&k, &m, p.lambda, &p.vector);
            assert!(
                res < 1e-11,
                "split {split}: residual {res:e} at {}",
                p.lambda
            );
        }
        let vectors: Vec<&[f64]> = found.iter().map(|p| p.vector.as_slice()).collect();
        let orthonormality = m_orthonormality_error(&m, &vectors);
        assert!(orthonormality < 1e-12, "split {split}: {orthonormality:e}");
    }
}
