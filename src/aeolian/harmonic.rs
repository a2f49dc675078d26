//! Self-consistent harmonic balance, the `harmonic_balance` model
//! (docs/physics.md §7c): the reference for a final design.
//!
//! Why: the judge (§7a) assumes two waves graded by the wind between exact
//! end models, and the modal model (§7b) a fixed complex mode scaled by a
//! balance. Neither lets the wind and self-damping reshape the vibration.
//! Here they act where they are, as a distributed damping on the conductor
//! whose coefficient follows the local amplitude, and the span is solved for
//! the free vibration that this damping, the dampers' losses and the
//! structure sustain together:
//!
//! [K + iK_η + iω C(E) − ω²M] q = 0, with ω real.
//!
//! C(E) = Σ_e c_e ∫NᵀN dx on the conductor elements, c_e = c_self − c_wind
//! from the per-metre laws (§5–6) at the element's amplitude E. In the
//! `energy` convention E² = (1/ℓ_e)∫(|w|² + |w′|²/k₁²) dx and c = 4p(E)/(ω²E²),
//! so a stretch of span dissipates p(E) per metre on any pair of travelling
//! waves. In the `loop_max` convention E is the maximum of |w| over the loop
//! (between minima of |w|) holding the element and every element of the loop
//! shares c = 2p(E)/(ω²⟨|w|²⟩_loop): the loop dissipates ℓ·p(E), as the judge
//! and the modal model count it. On a standing wave (⟨|w|²⟩ = E²/2) both
//! conventions give c = 4p(Y)/(ω²Y²) and the span takes L·p(Y) exactly.
//!
//! The solution: from the undamped span mode nearest the start frequency,
//! each step (1) sets the amplitude on the current shape by the power balance
//! P_w = P_c + P_d (bracketed, Illinois in ln A), which is Im λ = 0 of the
//! Hermitian Rayleigh quotient since Im λ·qᴴMq = qᴴK_ηq + ω qᴴCq; (2) builds
//! C at that amplitude and ω = √Re λ; (3) takes one complex-symmetric Rayleigh
//! quotient (shifted inverse) iteration on (K + iK_η + iωC) φ = λ M φ. It
//! stops when the amplitude and λ stop moving; then the shape is an
//! eigenvector with a real eigenvalue: wind input equals all dissipation.

use super::balance::{illinois, Balance, BalanceStatus, Illinois, Powers, Stop};
use super::response::{
    damper_bending_pp, governing_frequencies, ClampEvaluator, DamperAmplitudes, ResonanceReport,
    ResonanceResult, SpanResponse,
};
use super::settings::{AeolianSettings, WaveConvention};
use super::{require_positive, ResponseError};
use crate::fem::assembly::System;
use crate::fem::beam::{consistent_mass, gauss4, shape, shape_slope};
use crate::fem::damper::{counterweight_displacements, dissipated_power_w};
use crate::fem::mesh::MeshSpec;
use crate::fem::modes::{span_modes_with, Mode, ModeRange};
use crate::fem::waves::wavenumbers;
use crate::fem::FemError;
use crate::linalg::cancel::{never, CancelToken};
use crate::linalg::eigen::SolveControl;
use crate::linalg::skyline::{LdlFactor, SkylineMatrix};
use crate::model::standards::BENDING_POINT_M;
use crate::model::{End, Span, Support};
use num_complex::Complex64;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Most shape iterations before the answer is returned unconverged.
const MAX_ITERATIONS: usize = 80;
/// Relative change of the amplitude and of λ between iterations at which the
/// iteration has settled.
const SETTLED: f64 = 1e-10;
/// Below this antinode (in diameters) nothing vibrates: as in §7 step 5.
const FLOOR_DIAMETERS: f64 = 1e-7;
/// Doublings of the amplitude before the wind is taken to win everywhere.
const MAX_DOUBLINGS: usize = 200;
/// Widenings of the start interval while it holds no span mode.
const START_WIDENINGS: usize = 6;
/// A start mode has more than this fraction of its kinetic energy in the conductor.
const SPAN_MODE_FRACTION: f64 = 0.5;
/// Samples of |w|² per element before an antinode is polished by Newton's method.
const PEAK_SAMPLES: usize = 4;

/// Where the iteration starts: the span mode nearest `frequency_hz`, scaled
/// to an antinode of `y_max_zp_m` (e.g. the judge's state at a governing frequency).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicStart {
    pub frequency_hz: f64,
    pub y_max_zp_m: f64,
}

/// The self-sustained vibration found from one start.
#[derive(Debug, Clone)]
pub struct HarmonicSolution {
    /// √(Re λ)/2π at the answer.
    pub frequency_hz: f64,
    /// Largest |w| along the span, zero-to-peak (0: nothing sustained).
    pub y_max_zp_m: f64,
    /// Clamps, dampers and the three powers, as every response model reports them.
    pub result: ResonanceResult,
    /// Shape iterations taken (one complex factorisation each).
    pub iterations: usize,
    /// Amplitude and eigenvalue settled to 1e-10 within the iteration budget.
    pub converged: bool,
    /// Im λ / Re λ of the Hermitian Rayleigh quotient at the answer: the net
    /// damping left over (0 at the exact balance).
    pub net_damping: f64,
    /// ‖(K + iK_η + iωC − λM) q‖ / ‖(K + iK_η + iωC) q‖ at the answer.
    pub residual: f64,
    /// The assembled span the answer lives on.
    pub system: System,
    /// The response q over the global DOFs (complex amplitudes, time factor
    /// e^{iωt}), scaled to the answer; zero when nothing is sustained.
    pub response: Vec<Complex64>,
}

/// Solves the self-consistent harmonic balance near `start.frequency_hz`.
/// `damper_numbers` gives each damper of `span.dampers` its number in the
/// user's case (1-based). No self-sustained solution: status
/// `no_sustained_vibration` and every amplitude zero.
pub fn harmonic_balance(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    start: HarmonicStart,
    damper_numbers: &[usize],
) -> Result<HarmonicSolution, ResponseError> {
    harmonic_balance_with(span, settings, mesh, start, damper_numbers, never())
}

/// [`harmonic_balance`], stopping once `cancel` is set (checked by the
/// start mode's solve and at every shape iteration).
pub fn harmonic_balance_with(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    start: HarmonicStart,
    damper_numbers: &[usize],
    cancel: &CancelToken,
) -> Result<HarmonicSolution, ResponseError> {
    require_positive("harmonic start frequency_hz", start.frequency_hz)?;
    require_positive("harmonic start y_max_zp_m", start.y_max_zp_m)?;
    let (system, mode) = start_mode(span, start.frequency_hz, mesh, cancel)?;
    let evaluator = ClampEvaluator::new(settings, span.tension_n, span.conductor.ei_min_nm2)?;
    let solver = Solver {
        span,
        system: &system,
        settings,
        cancel,
    };
    let first = solver.first_iterate(&mode, start.y_max_zp_m);
    let outcome = solver.iterate(first)?;
    let answer = solver.answer(&outcome)?;
    let result = report(span, &system, &evaluator, &answer, damper_numbers);
    Ok(HarmonicSolution {
        frequency_hz: answer.omega / (2.0 * PI),
        y_max_zp_m: result.y_max_zp_m,
        result,
        iterations: outcome.iterations,
        converged: outcome.converged,
        net_damping: answer.net_damping,
        residual: answer.residual,
        response: answer.response,
        system,
    })
}

/// The undamped span mode nearest f (most of its kinetic energy in the
/// conductor, so never a damper's own), from an interval of about one mode
/// spacing each side, widened until it holds one.
fn start_mode(
    span: &Span,
    f: f64,
    mesh: &MeshSpec,
    cancel: &CancelToken,
) -> Result<(System, Mode), FemError> {
    let control = SolveControl {
        vectors: true,
        cancel,
    };
    let c = &span.conductor;
    let spacing = (span.tension_n / c.mass_kg_m).sqrt() / (2.0 * span.length_m);
    let mut half = spacing.max(1e-3 * f);
    for _ in 0..START_WIDENINGS {
        let range = ModeRange::Interval {
            from_hz: (f - half).max(0.0),
            to_hz: f + half,
        };
        let solution = span_modes_with(span, range, mesh, control)?;
        let system = solution.system;
        let nearest = solution
            .modes
            .into_iter()
            .filter(|m| conductor_fraction(&system, m) > SPAN_MODE_FRACTION)
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            });
        if let Some(mode) = nearest {
            return Ok((system, mode));
        }
        half *= 2.0;
    }
    Err(FemError::Invalid(format!(
        "no span mode within {half:.3} Hz of the harmonic start at {f} Hz"
    )))
}

/// Share of a (mass-normalised) mode's kinetic energy in the conductor.
fn conductor_fraction(system: &System, mode: &Mode) -> f64 {
    let mc = system.conductor_mass.mul_vec(&mode.vector);
    let m = system.mass.mul_vec(&mode.vector);
    dot_real(&mode.vector, &mc) / dot_real(&mode.vector, &m)
}

fn dot_real(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// One conductor element's share of a shape: its length, ∫|w|², ∫|w′|² and
/// the largest |w| inside it.
#[derive(Debug, Clone, Copy)]
struct ElementMoments {
    length_m: f64,
    w2: f64,
    slope2: f64,
    peak: f64,
}

/// What the per-metre laws see on each conductor element of a shape: the
/// amplitude E and the length ρ over which p(E) is counted (Σρ = L on a
/// standing wave), with ∫|w|² to turn ρ·p into a damping coefficient.
#[derive(Debug, Clone)]
struct LawProfile {
    amplitude_m: Vec<f64>,
    weight_m: Vec<f64>,
    w2: Vec<f64>,
}

/// Coefficients per metre of the element damping for one shape, N·s/m² per element.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDamping {
    /// c_self(E_e) of every conductor element, from end A.
    pub self_damping: Vec<f64>,
    /// c_wind(E_e) (its force feeds the motion: it enters C with a minus sign).
    pub wind: Vec<f64>,
    /// Some element lies beyond the wind curve's upper end (held there).
    pub wind_limited: bool,
    /// Wind input and self-damping over the span, W (dampers: 0 here).
    pub powers: Powers,
}

impl ElementDamping {
    /// c_self − c_wind per element: the coefficient C(E) is built from.
    pub fn net(&self) -> Vec<f64> {
        self.self_damping
            .iter()
            .zip(&self.wind)
            .map(|(s, w)| s - w)
            .collect()
    }
}

/// The distributed damping C(E) of §7c on one assembled span at one
/// angular frequency: from a frequency-domain response, or from a
/// time-domain state (for Newmark, [`crate::fem::newmark::Newmark::run_with_damping`]).
#[derive(Debug, Clone, Copy)]
pub struct DistributedDamping<'a> {
    span: &'a Span,
    system: &'a System,
    settings: &'a AeolianSettings,
    omega: f64,
}

impl<'a> DistributedDamping<'a> {
    pub fn new(
        span: &'a Span,
        system: &'a System,
        settings: &'a AeolianSettings,
        omega_rad_s: f64,
    ) -> Self {
        DistributedDamping {
            span,
            system,
            settings,
            omega: omega_rad_s,
        }
    }

    /// The element coefficients for the response q (complex amplitudes).
    pub fn coefficients(&self, q: &[Complex64]) -> ElementDamping {
        let solver = self.solver();
        let profile = solver.profile(q, self.omega);
        solver.coefficients(&profile, 1.0, self.omega)
    }

    /// The element coefficients for a time-domain state: the response read
    /// as the analytic signal q = u − i·v/ω, so that the `energy` convention
    /// sees E² = w² + (ẇ/ω)² + (w′/k₁)² + (ẇ′/(ωk₁))², equal to
    /// |w|² + |w′|²/k₁² on a harmonic motion.
    pub fn coefficients_from_state(
        &self,
        displacement: &[f64],
        velocity: &[f64],
    ) -> ElementDamping {
        let q: Vec<Complex64> = displacement
            .iter()
            .zip(velocity)
            .map(|(&u, &v)| Complex64::new(u, -v / self.omega))
            .collect();
        self.coefficients(&q)
    }

    /// Σ_e c_e ∫NᵀN dx over the conductor elements, in the system's profile.
    pub fn matrix(&self, per_element: &[f64]) -> Result<SkylineMatrix<f64>, FemError> {
        damping_matrix(self.system, per_element)
    }

    fn solver(&self) -> Solver<'a> {
        Solver {
            span: self.span,
            system: self.system,
            settings: self.settings,
            cancel: never(),
        }
    }
}

/// Σ_e c_e ∫NᵀN dx (a consistent-mass-like matrix per element).
fn damping_matrix(system: &System, per_element: &[f64]) -> Result<SkylineMatrix<f64>, FemError> {
    let mut c = SkylineMatrix::<f64>::from_profile(system.mass.first_rows().to_vec())?;
    let x = &system.mesh.nodes_x_m;
    for (e, &ce) in per_element.iter().enumerate().take(system.mesh.elements()) {
        if ce == 0.0 {
            continue;
        }
        let me = consistent_mass(ce, x[e + 1] - x[e]);
        let map = element_dofs(system, e);
        for a in 0..4 {
            for b in a..4 {
                if let (Some(i), Some(j)) = (map[a], map[b]) {
                    c.add(i, j, me[a][b]);
                }
            }
        }
    }
    Ok(c)
}

fn element_dofs(system: &System, e: usize) -> [Option<usize>; 4] {
    let (a, b) = (system.dofs.node[e], system.dofs.node[e + 1]);
    [a[0], a[1], b[0], b[1]]
}

fn element_values(system: &System, q: &[Complex64], e: usize) -> [Complex64; 4] {
    element_dofs(system, e).map(|d| d.map_or(Complex64::new(0.0, 0.0), |i| q[i]))
}

/// w and w′ of an element's Hermite field at ξ.
fn field(qe: &[Complex64; 4], xi: f64, le: f64) -> (Complex64, Complex64) {
    let (n, d) = (shape(xi, le), shape_slope(xi, le));
    let mut w = Complex64::new(0.0, 0.0);
    let mut slope = Complex64::new(0.0, 0.0);
    for a in 0..4 {
        w += n[a] * qe[a];
        slope += d[a] * qe[a];
    }
    (w, slope)
}

/// w″ of an element's Hermite field at ξ.
fn curvature(qe: &[Complex64; 4], xi: f64, le: f64) -> Complex64 {
    let s = xi / le;
    let d2 = [
        (12.0 * s - 6.0) / (le * le),
        (6.0 * s - 4.0) / le,
        (6.0 - 12.0 * s) / (le * le),
        (6.0 * s - 2.0) / le,
    ];
    (0..4).map(|a| d2[a] * qe[a]).sum()
}

/// ∫|w|², ∫|w′|² over an element by 4-point Gauss (exact for the cubic field).
fn element_integrals(qe: &[Complex64; 4], le: f64) -> (f64, f64) {
    let (points, weights) = gauss4();
    let (mut w2, mut s2) = (0.0, 0.0);
    for (g, wt) in points.iter().zip(weights) {
        let (w, slope) = field(qe, 0.5 * le * (1.0 + g), le);
        w2 += 0.5 * le * wt * w.norm_sqr();
        s2 += 0.5 * le * wt * slope.norm_sqr();
    }
    (w2, s2)
}

/// Largest |w| in an element: the best of a few samples (ends included),
/// polished by Newton's method on d|w|²/dξ and kept inside the element.
fn element_peak(qe: &[Complex64; 4], le: f64) -> f64 {
    let sample = |xi: f64| field(qe, xi, le).0.norm();
    let (mut xi, mut best) = (0.0, sample(0.0));
    for k in 1..=PEAK_SAMPLES {
        let at = le * k as f64 / PEAK_SAMPLES as f64;
        let v = sample(at);
        if v > best {
            (xi, best) = (at, v);
        }
    }
    for _ in 0..6 {
        let (w, w1) = field(qe, xi, le);
        let g = (w.conj() * w1).re;
        let h = w1.norm_sqr() + (w.conj() * curvature(qe, xi, le)).re;
        if !(h < 0.0 && h.is_finite()) {
            break;
        }
        let step = g / h;
        xi = (xi - step).clamp(0.0, le);
        best = best.max(sample(xi));
        if step.abs() < 1e-13 * le {
            break;
        }
    }
    best
}

/// Largest |w| along the span.
fn span_peak(system: &System, q: &[Complex64]) -> f64 {
    let x = &system.mesh.nodes_x_m;
    (0..system.mesh.elements())
        .map(|e| element_peak(&element_values(system, q, e), x[e + 1] - x[e]))
        .fold(0.0, f64::max)
}

/// The loops of a shape as element ranges, cut at the interior minima of
/// |w| sampled at the nodes and element midpoints (an element whose
/// midpoint is the minimum closes the loop on its left).
fn loop_ranges(system: &System, q: &[Complex64]) -> Vec<std::ops::Range<usize>> {
    let x = &system.mesh.nodes_x_m;
    let elements = system.mesh.elements();
    // Samples: node 0, mid 0, node 1, mid 1, …, node n.
    let mut samples = Vec::with_capacity(2 * elements + 1);
    for e in 0..elements {
        let qe = element_values(system, q, e);
        let le = x[e + 1] - x[e];
        samples.push(field(&qe, 0.0, le).0.norm());
        samples.push(field(&qe, 0.5 * le, le).0.norm());
    }
    let last = element_values(system, q, elements - 1);
    let le = x[elements] - x[elements - 1];
    samples.push(field(&last, le, le).0.norm());
    let mut ranges = Vec::new();
    let mut begin = 0;
    for k in 1..samples.len() - 1 {
        if samples[k] < samples[k - 1] && samples[k] <= samples[k + 1] {
            // Node j = k/2 closes after element j − 1; midpoint of e = (k−1)/2 after e.
            let end = if k % 2 == 0 { k / 2 } else { (k - 1) / 2 + 1 };
            if end > begin && end < elements {
                ranges.push(begin..end);
                begin = end;
            }
        }
    }
    ranges.push(begin..elements);
    ranges
}

/// The span, its assembly and the laws: everything one iteration reads.
#[derive(Clone, Copy)]
struct Solver<'a> {
    span: &'a Span,
    system: &'a System,
    settings: &'a AeolianSettings,
    cancel: &'a CancelToken,
}

/// One iterate: the shape (largest nodal |w| = 1), its eigenvalue estimate
/// and the amplitude scale applied to it.
#[derive(Debug, Clone)]
struct Iterate {
    shape: Vec<Complex64>,
    lambda: Complex64,
    scale: f64,
}

/// How the iteration ended.
struct Outcome {
    iterate: Iterate,
    iterations: usize,
    converged: bool,
    /// No amplitude above the floor balances: nothing is sustained.
    sustained: bool,
}

/// The answer, scaled, with everything the report needs.
struct Answer {
    omega: f64,
    response: Vec<Complex64>,
    powers: Powers,
    status: BalanceStatus,
    net_damping: f64,
    residual: f64,
}

impl<'a> Solver<'a> {
    /// Step 0: the undamped mode as complex shape at the start amplitude.
    fn first_iterate(&self, mode: &Mode, y_max_zp_m: f64) -> Iterate {
        let q: Vec<Complex64> = mode
            .vector
            .iter()
            .map(|&v| Complex64::new(v, 0.0))
            .collect();
        let shape = normalised(self.system, q);
        let peak = span_peak(self.system, &shape);
        Iterate {
            shape,
            lambda: Complex64::new((2.0 * PI * mode.frequency_hz).powi(2), 0.0),
            scale: if peak > 0.0 { y_max_zp_m / peak } else { 1.0 },
        }
    }

    fn k1(&self, omega: f64) -> f64 {
        let c = &self.span.conductor;
        wavenumbers(self.span.tension_n, c.ei_min_nm2, c.mass_kg_m, omega).0
    }

    /// Steps 1–3 repeated until the amplitude and λ settle.
    fn iterate(&self, mut it: Iterate) -> Result<Outcome, FemError> {
        let mut workspace = LdlFactor::<Complex64>::workspace(&self.system.mass);
        for n in 1..=MAX_ITERATIONS {
            if self.cancel.is_cancelled() {
                return Err(FemError::cancelled());
            }
            let omega = it.lambda.re.max(0.0).sqrt();
            let profile = self.profile(&it.shape, omega);
            let unit_damper_w = self.unit_damper_power(&it.shape, omega);
            let Some(scale) = self.balance_scale(&profile, omega, unit_damper_w, it.scale) else {
                return Ok(Outcome {
                    iterate: it,
                    iterations: n,
                    converged: true,
                    sustained: false,
                });
            };
            let c = self.coefficients(&profile, scale, omega).net();
            let cm = damping_matrix(self.system, &c)?;
            let (shape, lambda) = self.inverse_step(&mut workspace, &it, omega, &cm)?;
            let settled = (scale - it.scale).abs() <= SETTLED * scale
                && (lambda - it.lambda).norm() <= SETTLED * lambda.norm();
            it = Iterate {
                shape,
                lambda,
                scale,
            };
            if settled && n > 1 {
                return Ok(Outcome {
                    iterate: it,
                    iterations: n,
                    converged: true,
                    sustained: true,
                });
            }
        }
        Ok(Outcome {
            iterate: it,
            iterations: MAX_ITERATIONS,
            converged: false,
            sustained: true,
        })
    }

    /// The per-element amplitudes and weights of a shape (per unit scale).
    fn profile(&self, q: &[Complex64], omega: f64) -> LawProfile {
        let moments = self.moments(q);
        match self.settings.convention {
            WaveConvention::Energy => energy_profile(&moments, self.k1(omega)),
            WaveConvention::LoopMax => loop_max_profile(&moments, &loop_ranges(self.system, q)),
        }
    }

    fn moments(&self, q: &[Complex64]) -> Vec<ElementMoments> {
        let x = &self.system.mesh.nodes_x_m;
        let loop_max = self.settings.convention == WaveConvention::LoopMax;
        (0..self.system.mesh.elements())
            .map(|e| {
                let le = x[e + 1] - x[e];
                let qe = element_values(self.system, q, e);
                let (w2, slope2) = element_integrals(&qe, le);
                ElementMoments {
                    length_m: le,
                    w2,
                    slope2,
                    peak: if loop_max { element_peak(&qe, le) } else { 0.0 },
                }
            })
            .collect()
    }

    /// Messenger dissipation ½ω qᴴK_η q of the shape (W per unit scale²).
    fn unit_damper_power(&self, q: &[Complex64], omega: f64) -> f64 {
        0.5 * omega * hermitian_form(&self.system.loss_stiffness, q)
    }

    /// Wind input and self-damping over the span at scale s.
    fn law_powers(&self, profile: &LawProfile, s: f64, omega: f64) -> (Powers, bool) {
        let f = omega / (2.0 * PI);
        let (mut wind, mut selfd, mut limited) = (0.0, 0.0, false);
        for (&e, &rho) in profile.amplitude_m.iter().zip(&profile.weight_m) {
            if rho == 0.0 {
                continue;
            }
            let w = self
                .settings
                .wind
                .power_w_m(s * e, f, self.settings.diameter_m);
            wind += rho * w.power_w_m;
            limited |= w.wind_limited;
            selfd += rho
                * self
                    .settings
                    .self_damping
                    .power_w_m(s * e, f, self.span.tension_n);
        }
        let powers = Powers {
            wind,
            self_damping: selfd,
            dampers: 0.0,
        };
        (powers, limited)
    }

    /// Step 1: the amplitude scale that balances the powers on this shape,
    /// the root next to `guess` (scanning up by doublings while the wind
    /// wins, down by halvings while dissipation does). None: dissipation
    /// wins down to an antinode of 1e-7 D.
    fn balance_scale(
        &self,
        profile: &LawProfile,
        omega: f64,
        unit_damper_w: f64,
        guess: f64,
    ) -> Option<f64> {
        let net = |s: f64| {
            let (p, _) = self.law_powers(profile, s, omega);
            p.self_damping + s * s * unit_damper_w - p.wind
        };
        let e_max = profile.amplitude_m.iter().copied().fold(0.0, f64::max);
        if !(e_max > 0.0 && guess.is_finite() && guess > 0.0) {
            return None;
        }
        let floor = FLOOR_DIAMETERS * self.settings.diameter_m / e_max;
        let bracket = bracket_root(&net, guess.max(floor), floor)?;
        Some(match bracket {
            Bracket::Found(lo, hi) => illinois_in_ln(&net, lo, hi),
            Bracket::WindEverywhere(s) => s,
        })
    }

    /// Step 2: c_self and c_wind of every element at scale s.
    fn coefficients(&self, profile: &LawProfile, s: f64, omega: f64) -> ElementDamping {
        let f = omega / (2.0 * PI);
        let n = profile.w2.len();
        let (mut selfd, mut wind) = (vec![0.0; n], vec![0.0; n]);
        let mut limited = false;
        for e in 0..n {
            let denominator = 0.5 * omega * omega * s * s * profile.w2[e];
            let rho = profile.weight_m[e];
            if denominator.is_nan() || denominator <= 0.0 || rho == 0.0 {
                continue;
            }
            let amplitude = s * profile.amplitude_m[e];
            let w = self
                .settings
                .wind
                .power_w_m(amplitude, f, self.settings.diameter_m);
            limited |= w.wind_limited;
            let c = self
                .settings
                .self_damping
                .power_w_m(amplitude, f, self.span.tension_n);
            selfd[e] = rho * c / denominator;
            wind[e] = rho * w.power_w_m / denominator;
        }
        let (powers, _) = self.law_powers(profile, s, omega);
        ElementDamping {
            self_damping: selfd,
            wind,
            wind_limited: limited,
            powers,
        }
    }

    /// Step 3: one shifted inverse iteration at σ = λ (complex-symmetric
    /// Rayleigh quotient iteration): x = (K + iK_η + iωC − σM)⁻¹ M φ and
    /// λ′ = σ + xᵀMφ / xᵀMx, the unconjugated Rayleigh quotient of x.
    fn inverse_step(
        &self,
        workspace: &mut LdlFactor<Complex64>,
        it: &Iterate,
        omega: f64,
        c: &SkylineMatrix<f64>,
    ) -> Result<(Vec<Complex64>, Complex64), FemError> {
        let s = &self.system;
        let one = Complex64::new(1.0, 0.0);
        let factor = |workspace: &mut LdlFactor<Complex64>, sigma: Complex64| {
            workspace.refactor_combination_unchecked(&[
                (one, &s.stiffness),
                (Complex64::new(0.0, 1.0), &s.loss_stiffness),
                (Complex64::new(0.0, omega), c),
                (-sigma, &s.mass),
            ])
        };
        // Once the quotient has converged, σ can be an eigenvalue to the last
        // bits and the factorisation breaks down (a zero pivot): a shift 1e-9
        // away gives the same direction.
        let mut sigma = it.lambda;
        if factor(workspace, sigma).is_err() {
            sigma += it.lambda * 1e-9;
            factor(workspace, sigma)?;
        }
        let m_phi = real_mul(&s.mass, &it.shape);
        let x = workspace.solve(&m_phi);
        let mx = real_mul(&s.mass, &x);
        let lambda = sigma + bilinear(&x, &m_phi) / bilinear(&x, &mx);
        // The unconjugated quotient breaks down when xᵀMx ≈ 0 (a quasi-null
        // vector of the complex-symmetric form): use the Hermitian one there.
        let lambda = if lambda.is_finite() {
            lambda
        } else {
            let conj_dot = |a: &[Complex64], b: &[Complex64]| -> Complex64 {
                a.iter().zip(b).map(|(p, q)| p.conj() * q).sum()
            };
            sigma + conj_dot(&x, &m_phi) / conj_dot(&x, &mx)
        };
        if !lambda.is_finite() || x.iter().any(|v| !v.is_finite()) {
            return Err(FemError::Invalid(format!(
                "harmonic balance: the inverse iteration broke down near {:.3} Hz",
                sigma.re.max(0.0).sqrt() / (2.0 * PI)
            )));
        }
        Ok((normalised(s, x), lambda))
    }

    /// The final state: the balance redone on the last shape (so the powers
    /// balance to the root finder's tolerance), the report's inputs, and
    /// the checks (net damping, eigen-residual).
    fn answer(&self, outcome: &Outcome) -> Result<Answer, FemError> {
        let it = &outcome.iterate;
        let omega = it.lambda.re.max(0.0).sqrt();
        let n = self.system.dofs.count;
        let zero = || Answer {
            omega,
            response: vec![Complex64::new(0.0, 0.0); n],
            powers: Powers {
                wind: 0.0,
                self_damping: 0.0,
                dampers: 0.0,
            },
            status: BalanceStatus::NoSustainedVibration,
            net_damping: 0.0,
            residual: 0.0,
        };
        if !outcome.sustained {
            return Ok(zero());
        }
        let profile = self.profile(&it.shape, omega);
        let unit_damper_w = self.unit_damper_power(&it.shape, omega);
        let Some(scale) = self.balance_scale(&profile, omega, unit_damper_w, it.scale) else {
            return Ok(zero());
        };
        let coefficients = self.coefficients(&profile, scale, omega);
        let cm = damping_matrix(self.system, &coefficients.net())?;
        let (net_damping, residual) = self.checks(&it.shape, it.lambda, omega, &cm);
        let (mut powers, limited) = self.law_powers(&profile, scale, omega);
        powers.dampers = scale * scale * unit_damper_w;
        Ok(Answer {
            omega,
            response: it.shape.iter().map(|v| v * scale).collect(),
            powers,
            status: if limited {
                BalanceStatus::WindLimited
            } else {
                BalanceStatus::Converged
            },
            net_damping,
            residual,
        })
    }

    /// Im λ_H / Re λ_H of the Hermitian Rayleigh quotient and the relative
    /// residual of (K + iK_η + iωC − λM)φ.
    fn checks(
        &self,
        phi: &[Complex64],
        lambda: Complex64,
        omega: f64,
        c: &SkylineMatrix<f64>,
    ) -> (f64, f64) {
        let s = &self.system;
        let kq = real_mul(&s.stiffness, phi);
        let lq = real_mul(&s.loss_stiffness, phi);
        let cq = real_mul(c, phi);
        let mq = real_mul(&s.mass, phi);
        let i = Complex64::new(0.0, 1.0);
        let aq: Vec<Complex64> = (0..phi.len())
            .map(|k| kq[k] + i * lq[k] + i * omega * cq[k])
            .collect();
        let re = hermitian(phi, &kq);
        let im = hermitian(phi, &lq) + omega * hermitian(phi, &cq);
        let norm = |v: &[Complex64]| v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let r: Vec<Complex64> = aq.iter().zip(&mq).map(|(a, m)| a - lambda * m).collect();
        (im / re, norm(&r) / norm(&aq))
    }
}

/// `energy`: E_e² = (∫|w|² + ∫|w′|²/k₁²)/ℓ_e and ρ_e = 2∫|w|²/E_e², so
/// ½ω²c_e∫|w|² = ρ_e p(E_e) with c_e = 4p/(ω²E_e²).
fn energy_profile(moments: &[ElementMoments], k1: f64) -> LawProfile {
    let n = moments.len();
    let mut profile = LawProfile {
        amplitude_m: vec![0.0; n],
        weight_m: vec![0.0; n],
        w2: vec![0.0; n],
    };
    for (e, m) in moments.iter().enumerate() {
        let e2 = (m.w2 + m.slope2 / (k1 * k1)) / m.length_m;
        profile.w2[e] = m.w2;
        if e2 > 0.0 {
            profile.amplitude_m[e] = e2.sqrt();
            profile.weight_m[e] = 2.0 * m.w2 / e2;
        }
    }
    profile
}

/// `loop_max`: every element of a loop sees the loop's largest |w| and
/// carries ρ_e = ℓ_loop ∫_e|w|² / ∫_loop|w|², so the loop's elements
/// together count ℓ_loop·p(Y_loop).
fn loop_max_profile(moments: &[ElementMoments], loops: &[std::ops::Range<usize>]) -> LawProfile {
    let n = moments.len();
    let mut profile = LawProfile {
        amplitude_m: vec![0.0; n],
        weight_m: vec![0.0; n],
        w2: moments.iter().map(|m| m.w2).collect(),
    };
    for range in loops {
        let part = &moments[range.clone()];
        let length: f64 = part.iter().map(|m| m.length_m).sum();
        let w2: f64 = part.iter().map(|m| m.w2).sum();
        let peak = part.iter().map(|m| m.peak).fold(0.0, f64::max);
        if w2 <= 0.0 {
            continue;
        }
        for (e, m) in range.clone().zip(part) {
            profile.amplitude_m[e] = peak;
            profile.weight_m[e] = length * m.w2 / w2;
        }
    }
    profile
}

/// A sign change of the net dissipation, or the wind winning at every scale tried.
enum Bracket {
    Found(f64, f64),
    WindEverywhere(f64),
}

/// From `start`: while the wind wins (net < 0) double the scale, else halve
/// it until the wind wins (None below `floor`).
fn bracket_root(net: &impl Fn(f64) -> f64, start: f64, floor: f64) -> Option<Bracket> {
    let mut s = start;
    if net(s) < 0.0 {
        for _ in 0..MAX_DOUBLINGS {
            let up = 2.0 * s;
            if net(up) >= 0.0 {
                return Some(Bracket::Found(s, up));
            }
            s = up;
        }
        return Some(Bracket::WindEverywhere(s));
    }
    loop {
        let down = 0.5 * s;
        if down < floor {
            return None;
        }
        if net(down) < 0.0 {
            return Some(Bracket::Found(down, s));
        }
        s = down;
    }
}

/// The root of net in [lo, hi] (net(lo) < 0 ≤ net(hi)) by Illinois in ln s, to 1e-14.
fn illinois_in_ln(net: &impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (f_lo, f_hi) = (net(lo), net(hi));
    if f_hi == 0.0 {
        return hi;
    }
    let stop = Stop {
        x_abs: 1e-14,
        x_rel: 0.0,
        f_abs: 0.0,
        iterations: 200,
    };
    match illinois(|x| net(x.exp()), [(lo.ln(), f_lo), (hi.ln(), f_hi)], stop) {
        Illinois::Root(x) => x.exp(),
        Illinois::Bracket([(a, _), (b, _)]) => (0.5 * (a + b)).exp(),
    }
}

/// The shape scaled so its largest nodal |w| is 1 and real positive.
fn normalised(system: &System, mut q: Vec<Complex64>) -> Vec<Complex64> {
    let top = system
        .dofs
        .node
        .iter()
        .filter_map(|d| d[0])
        .max_by(|&i, &j| q[i].norm().total_cmp(&q[j].norm()));
    if let Some(i) = top {
        let v = q[i];
        if v.norm() > 0.0 {
            let factor = v.conj() / v.norm_sqr();
            q.iter_mut().for_each(|z| *z *= factor);
        }
    }
    q
}

/// A x for a real matrix and a complex vector.
fn real_mul(a: &SkylineMatrix<f64>, x: &[Complex64]) -> Vec<Complex64> {
    let re: Vec<f64> = x.iter().map(|z| z.re).collect();
    let im: Vec<f64> = x.iter().map(|z| z.im).collect();
    let (yr, yi) = (a.mul_vec(&re), a.mul_vec(&im));
    yr.into_iter()
        .zip(yi)
        .map(|(r, i)| Complex64::new(r, i))
        .collect()
}

/// xᵀy without conjugation.
fn bilinear(x: &[Complex64], y: &[Complex64]) -> Complex64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// Re(xᴴy).
fn hermitian(x: &[Complex64], y: &[Complex64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| (a.conj() * b).re).sum()
}

/// qᴴAq for a real symmetric A.
fn hermitian_form(a: &SkylineMatrix<f64>, q: &[Complex64]) -> f64 {
    hermitian(q, &real_mul(a, q))
}

/// The answer through the shared report: y_b at 89 mm from each clamped
/// suspension clamp and on both sides of each damper clamp, damper powers,
/// counterweights and the three powers.
fn report(
    span: &Span,
    system: &System,
    evaluator: &ClampEvaluator,
    answer: &Answer,
    damper_numbers: &[usize],
) -> ResonanceResult {
    let q = &answer.response;
    let mut report = ResonanceReport::new(evaluator);
    let l = span.length_m;
    for (j, end, x, x_clamp) in [
        (0, End::A, BENDING_POINT_M, 0.0),
        (1, End::B, l - BENDING_POINT_M, l),
    ] {
        if span.supports[j] == Support::Clamped {
            report.suspension(end, x_clamp, 2.0 * system.deflection(q, x).0.norm());
        }
    }
    for (d, placed) in span.dampers.iter().enumerate() {
        let [minus, plus] = damper_bending_pp(system, q, placed.x_m);
        let (inner, outer) = match End::owning(placed.x_m, l) {
            End::A => (plus, minus),
            End::B => (minus, plus),
        };
        let local = system.damper_local(q, d);
        let cw = counterweight_displacements(
            &placed.damper,
            placed.arm_sign,
            &system.dampers[d],
            &local,
        );
        report.damper(DamperAmplitudes {
            number: damper_numbers.get(d).copied().unwrap_or(d + 1),
            x_m: placed.x_m,
            y_b_pp_m: [outer, inner],
            power_w: dissipated_power_w(&system.dampers[d], answer.omega, &local),
            counterweight_zp_m: [cw[0].norm(), cw[1].norm()],
        });
    }
    let y_max = span_peak(system, q);
    let balance = Balance {
        scale: 1.0,
        status: answer.status,
        powers: answer.powers,
    };
    report.finish(answer.omega / (2.0 * PI), y_max, &balance)
}

/// The harmonic balance at a judged response's `count` governing
/// frequencies (docs/physics.md §7c), each started from the judge's state
/// there, in parallel, ordered as the judge ranks them (worst first). Each
/// start keeps its own outcome: where the iteration breaks down (e.g. at a
/// kink of the judge's curve where a damper is matched and no lightly damped
/// span mode exists), the caller says so instead of losing the others.
pub fn at_governing_frequencies(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    judged: &SpanResponse,
    count: usize,
    damper_numbers: &[usize],
) -> Vec<(f64, Result<HarmonicSolution, ResponseError>)> {
    at_governing_frequencies_with(span, settings, mesh, judged, count, damper_numbers, never())
}

/// [`at_governing_frequencies`]; once `cancel` is set every start still
/// running stops with a cancelled error.
pub fn at_governing_frequencies_with(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    judged: &SpanResponse,
    count: usize,
    damper_numbers: &[usize],
    cancel: &CancelToken,
) -> Vec<(f64, Result<HarmonicSolution, ResponseError>)> {
    governing_frequencies(judged, count)
        .into_par_iter()
        .map(|(frequency_hz, y_max_zp_m)| {
            let start = HarmonicStart {
                frequency_hz,
                y_max_zp_m,
            };
            (
                frequency_hz,
                harmonic_balance_with(span, settings, mesh, start, damper_numbers, cancel),
            )
        })
        .collect()
}
