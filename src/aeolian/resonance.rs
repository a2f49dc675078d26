//! The full-span resonance model (docs/physics.md §7): at every natural frequency
//! of the coupled conductor + damper system inside the wind band, the complex
//! forced response to a wind load that follows the mode, the loops cut at the
//! mode's zero crossings, exact damper dissipation from the FE solution, and
//! the energy balance that scales it. The reference the fast path is judged by.

use super::balance::{solve_balance, Loops};
use super::response::{
    ClampEvaluator, DamperAmplitudes, Envelope, ResonanceReport, ResonanceResult, SpanResponse,
};
use super::settings::{AeolianSettings, CONDUCTOR_SHAPE_LOSS_FACTOR};
use super::ResponseError;
use crate::fem::assembly::System;
use crate::fem::beam::shape;
use crate::fem::damper::{counterweight_displacements, dissipated_power_w};
use crate::fem::mesh::MeshSpec;
use crate::fem::modes::{span_modes, ModalSolution, Mode, ModeRange};
use crate::fem::FemError;
use crate::linalg::skyline::{combine, LdlFactor};
use crate::model::standards::BENDING_POINT_M;
use crate::model::{End, Span, Support};
use num_complex::Complex64;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Samples per element when searching a loop's antinode, before Newton polishing.
const SAMPLES_PER_ELEMENT: usize = 2;

/// Response of a span over the band, resonance by resonance. `damper_numbers`
/// gives each damper of `span.dampers` its number in the user's case (1-based).
pub fn full_response(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    damper_numbers: &[usize],
) -> Result<SpanResponse, ResponseError> {
    full_response_with_system(span, settings, mesh, damper_numbers).map(|(r, _)| r)
}

/// [`full_response`] and the modal solution it ran on (its resonances are
/// in the order of the solution's modes).
pub(crate) fn full_response_with_system(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    damper_numbers: &[usize],
) -> Result<(SpanResponse, ModalSolution), ResponseError> {
    let [f_lo, f_hi] = settings.band_hz();
    let solution = span_modes(
        span,
        ModeRange::Interval {
            from_hz: f_lo,
            to_hz: f_hi,
        },
        mesh,
    )?;
    let evaluator = ClampEvaluator::new(settings, span.tension_n, span.conductor.ei_min_nm2)?;
    let results: Result<Vec<ResonanceResult>, ResponseError> = solution
        .modes
        .par_iter()
        .map(|mode| {
            resonance(
                span,
                &solution.system,
                mode,
                settings,
                &evaluator,
                damper_numbers,
            )
        })
        .collect();
    Ok((SpanResponse::new(results?), solution))
}

/// The envelope at the resonance holding the worst counted clamp: the forced
/// response of that mode scaled as its energy balance found it.
pub(crate) fn worst_envelope(
    solution: &ModalSolution,
    response: &SpanResponse,
) -> Result<Option<Envelope>, FemError> {
    let worst = response
        .resonances
        .iter()
        .enumerate()
        .map(|(i, r)| {
            (
                i,
                r.clamps
                    .iter()
                    .filter(|c| c.counted)
                    .map(|c| c.ratio)
                    .fold(0.0, f64::max),
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let Some((i, _)) = worst else { return Ok(None) };
    let (mode, res) = (&solution.modes[i], &response.resonances[i]);
    let system = &solution.system;
    let q = forced_response(system, mode)?;
    let (lengths, peaks) = loops_of(system, mode, &q);
    let peak = peaks.iter().copied().fold(0.0, f64::max);
    let scale = if peak > 0.0 {
        res.y_max_zp_m / peak
    } else {
        0.0
    };
    let mut start = 0.0;
    let x_m = lengths
        .iter()
        .map(|l| {
            let centre = start + 0.5 * l;
            start += l;
            centre
        })
        .collect();
    Ok(Some(Envelope {
        frequency_hz: res.frequency_hz,
        x_m,
        amplitude_zp_m: peaks.iter().map(|p| scale * p).collect(),
    }))
}

/// The complex response to the modal wind load M_c φ at the mode's frequency.
pub fn forced_response(system: &System, mode: &Mode) -> Result<Vec<Complex64>, FemError> {
    let omega = 2.0 * PI * mode.frequency_hz;
    let d = combine(&[
        (Complex64::new(1.0, 0.0), &system.stiffness),
        (Complex64::new(0.0, 1.0), &system.loss_stiffness),
        (
            Complex64::new(0.0, CONDUCTOR_SHAPE_LOSS_FACTOR),
            &system.conductor_stiffness,
        ),
        (Complex64::new(-omega * omega, 0.0), &system.mass),
    ])?;
    let load: Vec<Complex64> = system
        .conductor_mass
        .mul_vec(&mode.vector)
        .into_iter()
        .map(|v| Complex64::new(v, 0.0))
        .collect();
    Ok(LdlFactor::factor(&d)?.solve(&load))
}

/// Loop lengths and antinode amplitudes |w| of the response q, with loops cut
/// at the zero crossings of the mode φ.
pub fn loops_of(system: &System, mode: &Mode, q: &[Complex64]) -> (Vec<f64>, Vec<f64>) {
    let x = &system.mesh.nodes_x_m;
    let phi = system.nodal_w(&mode.vector);
    let mut cuts = vec![x[0]];
    for i in 0..x.len() - 1 {
        let (a, b) = (phi[i], phi[i + 1]);
        if a != 0.0 && b != 0.0 && (a > 0.0) != (b > 0.0) {
            cuts.push(x[i] + (x[i + 1] - x[i]) * a / (a - b));
        } else if b == 0.0 && i + 1 < x.len() - 1 {
            cuts.push(x[i + 1]);
        }
    }
    cuts.push(x[x.len() - 1]);
    let lengths: Vec<f64> = cuts.windows(2).map(|c| c[1] - c[0]).collect();
    // Sample |w| on every element, then polish each loop's largest sample by
    // Newton's method on d|w|²/dξ with the element's own Hermite field.
    let element_dofs = |e: usize| {
        let (a, b) = (system.dofs.node[e], system.dofs.node[e + 1]);
        [a[0], a[1], b[0], b[1]]
    };
    let values = |e: usize| element_dofs(e).map(|d| d.map_or(Complex64::new(0.0, 0.0), |i| q[i]));
    let mut samples: Vec<(f64, f64, usize)> =
        Vec::with_capacity(system.mesh.elements() * SAMPLES_PER_ELEMENT);
    for e in 0..system.mesh.elements() {
        let le = x[e + 1] - x[e];
        let qe = values(e);
        for k in 0..SAMPLES_PER_ELEMENT {
            let xi = le * (k as f64 + 0.5) / SAMPLES_PER_ELEMENT as f64;
            let n = shape(xi, le);
            let w = n[0] * qe[0] + n[1] * qe[1] + n[2] * qe[2] + n[3] * qe[3];
            samples.push((x[e] + xi, w.norm_sqr(), e));
        }
    }
    let mut best: Vec<Option<usize>> = vec![None; lengths.len()];
    let mut loop_index = 0;
    for (j, &(at, v, _)) in samples.iter().enumerate() {
        while loop_index + 1 < lengths.len() && at > cuts[loop_index + 1] {
            loop_index += 1;
        }
        if best[loop_index].is_none_or(|b| v > samples[b].1) {
            best[loop_index] = Some(j);
        }
    }
    let peaks = best
        .iter()
        .map(|b| match *b {
            Some(j) => {
                let (at, v, e) = samples[j];
                let le = x[e + 1] - x[e];
                polish_peak(&values(e), at - x[e], le).max(v.sqrt())
            }
            None => 0.0,
        })
        .collect();
    (lengths, peaks)
}

/// w, w', w'' of an element's Hermite field at ξ.
fn hermite(qe: &[Complex64; 4], xi: f64, le: f64) -> [Complex64; 3] {
    let n = shape(xi, le);
    let s = xi / le;
    let d1 = crate::fem::beam::shape_slope(xi, le);
    let d2 = [
        (-6.0 + 12.0 * s) / (le * le),
        (-4.0 + 6.0 * s) / le,
        (6.0 - 12.0 * s) / (le * le),
        (-2.0 + 6.0 * s) / le,
    ];
    let mut out = [Complex64::new(0.0, 0.0); 3];
    for a in 0..4 {
        out[0] += n[a] * qe[a];
        out[1] += d1[a] * qe[a];
        out[2] += d2[a] * qe[a];
    }
    out
}

/// Local maximum of |w| near ξ₀ in the element (Newton on d|w|²/dξ, kept inside).
fn polish_peak(qe: &[Complex64; 4], xi0: f64, le: f64) -> f64 {
    let mut xi = xi0;
    let mut best = hermite(qe, xi, le)[0].norm();
    for _ in 0..8 {
        let [w, w1, w2] = hermite(qe, xi, le);
        let g = (w.conj() * w1).re;
        let h = w1.norm_sqr() + (w.conj() * w2).re;
        if h >= 0.0 || !h.is_finite() {
            break;
        }
        xi = (xi - g / h).clamp(0.0, le);
        best = best.max(hermite(qe, xi, le)[0].norm());
        if (g / h).abs() < 1e-12 * le {
            break;
        }
    }
    best
}

/// Bending amplitude (peak-to-peak) at 89 mm each side of a damper clamp at x_d,
/// relative to the clamp's rigid motion: 2|w(x_d ± a) − w(x_d) ∓ aθ(x_d)|.
pub(crate) fn damper_bending_pp(system: &System, q: &[Complex64], x_d: f64) -> [f64; 2] {
    let a = BENDING_POINT_M;
    let (w0, t0) = system.deflection(q, x_d);
    let minus = system.deflection(q, x_d - a).0 - w0 + t0 * a;
    let plus = system.deflection(q, x_d + a).0 - w0 - t0 * a;
    [2.0 * minus.norm(), 2.0 * plus.norm()]
}

fn resonance(
    span: &Span,
    system: &System,
    mode: &Mode,
    settings: &AeolianSettings,
    evaluator: &ClampEvaluator,
    damper_numbers: &[usize],
) -> Result<ResonanceResult, ResponseError> {
    let f = mode.frequency_hz;
    let omega = 2.0 * PI * f;
    let q = forced_response(system, mode)?;
    let (lengths, peaks) = loops_of(system, mode, &q);
    let locals: Vec<Vec<Complex64>> = (0..span.dampers.len())
        .map(|d| system.damper_local(&q, d))
        .collect();
    let unit_damper_w: Vec<f64> = locals
        .iter()
        .zip(&system.dampers)
        .map(|(local, m)| dissipated_power_w(m, omega, local))
        .collect();
    let balance = solve_balance(
        Loops {
            lengths_m: &lengths,
            y_zp_m: &peaks,
        },
        f,
        span.tension_n,
        unit_damper_w.iter().sum(),
        settings,
    );
    let s = balance.scale;
    let mut report = ResonanceReport::new(evaluator);
    let l = span.length_m;
    for (j, end, x, x_clamp) in [
        (0, End::A, BENDING_POINT_M, 0.0),
        (1, End::B, l - BENDING_POINT_M, l),
    ] {
        if span.supports[j] == Support::Clamped {
            let y_b = 2.0 * s * system.deflection(&q, x).0.norm();
            report.suspension(end, x_clamp, y_b);
        }
    }
    for (d, placed) in span.dampers.iter().enumerate() {
        let [minus, plus] = damper_bending_pp(system, &q, placed.x_m);
        let (inner, outer) = match End::owning(placed.x_m, l) {
            End::A => (plus, minus),
            End::B => (minus, plus),
        };
        let cw = counterweight_displacements(
            &placed.damper,
            placed.arm_sign,
            &system.dampers[d],
            &locals[d],
        );
        report.damper(DamperAmplitudes {
            number: damper_numbers.get(d).copied().unwrap_or(d + 1),
            x_m: placed.x_m,
            y_b_pp_m: [s * outer, s * inner],
            power_w: s * s * unit_damper_w[d],
            counterweight_zp_m: [s * cw[0].norm(), s * cw[1].norm()],
        });
    }
    let y_max_zp_m = s * peaks.iter().fold(0.0f64, |a, &b| a.max(b));
    Ok(report.finish(f, y_max_zp_m, &balance))
}
