//! Clamped–clamped tensioned beam: FE frequencies against the roots of the
//! exact characteristic equation 2αβ(1 − cosh αL cos βL) + (α² − β²) sinh αL sin βL = 0
//! (α evanescent, β propagating wavenumber), found here by bisection, to 1e-4.
//! Written with sech/tanh so αL of several thousand does not overflow.

use crate::common::*;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};
use stockbridge::fem::waves::wavenumbers;
use stockbridge::model::Support;

fn characteristic(l: f64, t: f64, ei: f64, m: f64, f_hz: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    let (beta, alpha) = wavenumbers(t, ei, m, omega);
    let al = alpha * l;
    let sech = if al > 700.0 { 0.0 } else { 1.0 / al.cosh() };
    let value = 2.0 * alpha * beta * (sech - (beta * l).cos())
        + (alpha * alpha - beta * beta) * al.tanh() * (beta * l).sin();
    value / (alpha * alpha + beta * beta)
}

/// The exact root nearest `guess_hz`, bracketed within ±2 %.
fn exact_root(l: f64, t: f64, ei: f64, m: f64, guess_hz: f64) -> f64 {
    let n = 400;
    let (lo, hi) = (0.98 * guess_hz, 1.02 * guess_hz);
    let mut best: Option<f64> = None;
    let mut prev = (lo, characteristic(l, t, ei, m, lo));
    for i in 1..=n {
        let f = lo + (hi - lo) * i as f64 / n as f64;
        let v = characteristic(l, t, ei, m, f);
        if v.signum() != prev.1.signum() {
            let (mut a, mut b) = (prev.0, f);
            for _ in 0..200 {
                let c = 0.5 * (a + b);
                if characteristic(l, t, ei, m, c).signum()
                    == characteristic(l, t, ei, m, a).signum()
                {
                    a = c;
                } else {
                    b = c;
                }
            }
            let root = 0.5 * (a + b);
            if best.is_none_or(|r| (r - guess_hz).abs() > (root - guess_hz).abs()) {
                best = Some(root);
            }
        }
        prev = (f, v);
    }
    best.expect("no root bracketed")
}

fn check(l: f64, t: f64, ei: f64, m: f64, range: ModeRange) -> usize {
    let s = span(l, t, m, ei, Support::Clamped);
    let sol = span_modes(&s, range, &MeshSpec::for_frequency(0.0)).unwrap();
    for mode in &sol.modes {
        let exact = exact_root(l, t, ei, m, mode.frequency_hz);
        let e = rel_err(mode.frequency_hz, exact);
        assert!(
            e < 1e-4,
            "L {l} mode {}: FE {} exact {exact} err {e}",
            mode.index,
            mode.frequency_hz
        );
    }
    sol.modes.len()
}

#[test]
fn acsr_240_40_50m_span_lowest_modes() {
    assert_eq!(check(50.0, 17280.0, 16.0, 0.987, ModeRange::Count(12)), 12);
}

#[test]
fn stiff_short_beam_where_bending_dominates() {
    // EI/T·(π/L)² ≈ 0.4: bending matters as much as tension.
    assert_eq!(check(3.0, 250.0, 11.07, 0.8127, ModeRange::Count(8)), 8);
}

#[test]
fn acsr_240_40_372m_span_top_of_aeolian_band() {
    let n = check(
        372.0,
        17280.0,
        16.0,
        0.987,
        ModeRange::Interval {
            from_hz: 58.0,
            to_hz: 60.0,
        },
    );
    // Modes are ≈ 0.178 Hz apart here: 2 Hz holds 11 or 12 of them.
    assert!((10..=13).contains(&n), "{n} modes");
}
