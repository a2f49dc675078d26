//! The full span on its damped modes (docs/physics.md §7b, `"model": "modal"`).
//!
//! Why: v1's full-span model drove the *undamped* coupled
//! modes. A damper whose own resonance lies in the band hybridises with span
//! modes there, and driving such a hybrid gave envelopes (and strains) that
//! no damped system has: a vanishing damper did not return the bare span.
//! Here the messengers' loss is part of the eigenproblem,
//! (K + iK_η)φ = λMφ (complex symmetric, the conductor lossless), so a
//! damper's own resonance becomes one heavily damped mode and the span modes
//! keep their own damped shapes.
//!
//! Steps, one function each:
//! 1. [`damped_modes`]: every undamped mode of the band (Sturm-count solver,
//!    `fem::modes`) starts a complex shift-invert iteration on the skyline
//!    LDLᵀ, shifted at the start's Rayleigh quotient (the undamped λ plus its
//!    first-order loss term); slow convergence switches to Rayleigh-quotient
//!    shifts. Two starts that reach the same mode: the later one is rerun with
//!    the found modes projected out (unconjugated M-bilinear form), so every
//!    undamped mode maps to a distinct damped one. Unconverged is an error.
//! 2. Per mode, loops between the minima of the conductor's |φ| (a damped
//!    mode has no zero crossings), each loop's maximum Y_i, and the exact
//!    messenger dissipation ½ω φ_dᴴK_η,d φ_d; the energy balance
//!    (`balance::solve_balance`) scales the shape. A stretch with no minimum
//!    (a travelling wave) is cut into half-wave loops; a mode wider than the
//!    span's mode spacing (a damper's own resonance) is no span resonance and
//!    is reported not sustained ([`bandwidth_over_spacing`]).
//! 3. The report of every mode through `response::ResonanceReport`, labelled
//!    `damper_local` when more than half its kinetic energy is in the dampers.

use super::balance::{solve_balance, Balance, BalanceStatus, Loops, Powers};
use super::response::{
    zone_distances_m, ClampEvaluator, DamperAmplitudes, EndZone, Envelope, ResonanceReport,
    ResonanceResult, SpanResponse,
};
use super::settings::AeolianSettings;
use super::ResponseError;
use crate::fem::assembly::System;
use crate::fem::beam::{shape, shape_slope};
use crate::fem::damper::{counterweight_displacements, dissipated_power_w};
use crate::fem::mesh::MeshSpec;
use crate::fem::modes::{span_modes_with, Mode, ModeRange};
use crate::fem::waves::{loop_length_m, wavenumbers};
use crate::fem::FemError;
use crate::linalg::cancel::{never, CancelToken};
use crate::linalg::eigen::SolveControl;
use crate::linalg::skyline::{combine, LdlFactor, LinalgError, SkylineMatrix};
use crate::model::standards::BENDING_POINT_M;
use crate::model::{End, Span, Support};
use num_complex::Complex64;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Scale-invariant backward error a damped mode must reach:
/// ‖(K+iK_η)φ − λMφ‖ / (‖|K+iK_η||φ|‖ + |λ|‖|M||φ|‖), the matrices' entries
/// and φ's taken in modulus. Entrywise moduli because the graded conductor
/// mesh makes (K+iK_η)φ cancel by up to ~10⁷ on a damper's own mode: the
/// rounding of the product alone then exceeds 1e-10 of ‖(K+iK_η)φ‖.
pub const BACKWARD_ERROR_TOL: f64 = 1e-10;
/// Inverse iterations at the fixed shift before a mode counts as slow.
const FIXED_SHIFT_ITERATIONS: usize = 2;
/// A fixed-shift step that shrinks the backward error by less than this
/// factor is slow: the shift then follows the Rayleigh quotient.
const SLOW_REDUCTION: f64 = 0.05;
/// Steps of the cheap fixed-shift path before the guarded one takes over.
const FAST_ITERATIONS: usize = 6;
/// The cheap path's residual estimate must be this far under the tolerance
/// before the iterate is evaluated in full.
const FAST_ESTIMATE_MARGIN: f64 = 0.5;
/// Iterations (of both kinds) before a mode is refused.
const MAX_ITERATIONS: usize = 40;
/// Two results are one mode when their eigenvalues agree to this (relative)…
const SAME_LAMBDA_REL: f64 = 1e-6;
/// …and their shapes are this parallel (squared Hermitian M-cosine).
const SAME_SHAPE_COS2: f64 = 0.5;
/// Deflation radius of a rerun, in units of the distance from its shift to
/// the mode it found twice; doubled while it keeps finding found modes.
const DEFLATION_RADIUS_START: f64 = 3.0;
const DEFLATION_ATTEMPTS: usize = 12;
/// A mode whose half-power bandwidth exceeds this many of the span's mode
/// spacings is no resonance of the span ([`bandwidth_over_spacing`]).
pub const SPAN_RESONANCE_LIMIT: f64 = 1.0;
/// Samples of |w| per element when looking for loop minima and maxima.
const SAMPLES_PER_ELEMENT: usize = 2;
/// Two loop minima closer than this fraction of the loop length λ/2 are one.
const MIN_LOOP_FRACTION: f64 = 0.5;
/// A stretch between loop cuts longer than this many half-waves holds no
/// standing wave (a travelling one): it is cut into half-wave loops.
const TRAVELLING_LOOPS: f64 = 2.0;

/// One complex mode of (K + iK_η)φ = λMφ.
#[derive(Debug, Clone)]
pub struct DampedMode {
    /// Global index (1 = lowest) of the undamped mode it started from.
    pub undamped_index: usize,
    pub lambda: Complex64,
    /// f_n = √(Re λ)/2π.
    pub frequency_hz: f64,
    /// 2ζ_n = Im λ / Re λ.
    pub two_zeta: f64,
    /// φᴴ(M − M_c)φ / φᴴMφ: the share of kinetic energy in the dampers.
    pub damper_kinetic_fraction: f64,
    /// The backward error it converged to.
    pub backward_error: f64,
    /// Shape over the global DOFs, normalised φᵀMφ = 1 (unconjugated).
    pub vector: Vec<Complex64>,
}

/// A span's damped modes in the band, on the system they solve.
#[derive(Debug, Clone)]
pub struct DampedModes {
    pub system: System,
    /// The mesh the system was built on (raised to the band's top).
    pub mesh: MeshSpec,
    /// Modes with f_n in the band, in the order of their undamped starts.
    pub modes: Vec<DampedMode>,
}

impl DampedModes {
    /// Degrees of freedom of the system.
    pub fn dofs(&self) -> usize {
        self.system.dofs.count
    }
}

/// Response of a span over the band, damped mode by damped mode (§7b).
/// `damper_numbers` gives each damper of `span.dampers` its number in the
/// user's case (1-based). The resonances are in the order of the modes.
pub fn modal_response(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    damper_numbers: &[usize],
) -> Result<(SpanResponse, DampedModes), ResponseError> {
    modal_response_with(span, settings, mesh, damper_numbers, never())
}

/// [`modal_response`], stopping once `cancel` is set (checked by the
/// undamped solve's sweeps and before each damped mode).
pub fn modal_response_with(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    damper_numbers: &[usize],
    cancel: &CancelToken,
) -> Result<(SpanResponse, DampedModes), ResponseError> {
    let modes = damped_modes_with(span, settings.band_hz(), mesh, cancel)?;
    let evaluator = ClampEvaluator::new(settings, span.tension_n, span.conductor.ei_min_nm2)?;
    let results: Vec<ResonanceResult> = modes
        .modes
        .par_iter()
        .map(|mode| {
            mode_result(
                span,
                &modes.system,
                mode,
                settings,
                &evaluator,
                damper_numbers,
            )
        })
        .collect();
    Ok((SpanResponse::new(results), modes))
}

/// The damped modes with f_n in `band_hz` = [f_lo, f_hi), one per undamped
/// mode of the band.
pub fn damped_modes(
    span: &Span,
    band_hz: [f64; 2],
    mesh: &MeshSpec,
) -> Result<DampedModes, FemError> {
    damped_modes_with(span, band_hz, mesh, never())
}

/// [`damped_modes`], stopping once `cancel` is set.
pub fn damped_modes_with(
    span: &Span,
    band_hz: [f64; 2],
    mesh: &MeshSpec,
    cancel: &CancelToken,
) -> Result<DampedModes, FemError> {
    let [from_hz, to_hz] = band_hz;
    let control = SolveControl {
        vectors: true,
        cancel,
    };
    let undamped = span_modes_with(span, ModeRange::Interval { from_hz, to_hz }, mesh, control)?;
    let system = undamped.system;
    let pencil = Pencil::new(&system)?;
    let found: Result<Vec<DampedMode>, FemError> = undamped
        .modes
        .par_iter()
        .map(|start| {
            if cancel.is_cancelled() {
                return Err(FemError::cancelled());
            }
            pencil.refine(start, &[])
        })
        .collect();
    let mut found = found?;
    rerun_duplicates(&pencil, &undamped.modes, &mut found)?;
    found.retain(|m| m.frequency_hz >= from_hz && m.frequency_hz < to_hz);
    Ok(DampedModes {
        system,
        mesh: undamped.mesh,
        modes: found,
    })
}

/// A found mode projected out of later iterates: φ and Mφ.
struct Deflated<'a> {
    vector: &'a [Complex64],
    mass_vector: Vec<Complex64>,
}

/// Reruns, in order, every start whose mode an earlier start already found:
/// a two-vector block (the found mode and the start) is iterated at the
/// start's shift and split by Rayleigh–Ritz, the other found modes near the
/// shift projected out. The pair may be nearly degenerate (one damper's own
/// mode at each end), which a single vector cannot separate.
fn rerun_duplicates(
    pencil: &Pencil,
    starts: &[Mode],
    found: &mut [DampedMode],
) -> Result<(), FemError> {
    for i in 0..found.len() {
        let Some(j) = (0..i).find(|&j| pencil.same_mode(&found[j], &found[i])) else {
            continue;
        };
        let shift = pencil.start(&starts[i]).theta;
        let mut radius = DEFLATION_RADIUS_START * (found[j].lambda - shift).norm();
        let mut attempt = 0;
        let [kept, new] = loop {
            let near: Vec<Deflated> = found
                .iter()
                .enumerate()
                .filter(|&(k, m)| k != i && k != j && (m.lambda - shift).norm() <= radius)
                .map(|(_, m)| Deflated {
                    vector: &m.vector,
                    mass_vector: pencil.mass_times(&m.vector),
                })
                .collect();
            let all = near.len() + 2 == found.len();
            let pair = pencil.refine_pair(&found[j], &starts[i], shift, &near)?;
            let again = found
                .iter()
                .enumerate()
                .find(|&(k, m)| k != i && k != j && pencil.same_mode(m, &pair[1]));
            match again {
                None => break pair,
                Some(_) if all || attempt >= DEFLATION_ATTEMPTS => {
                    return Err(not_converged(&pair[1]));
                }
                Some((_, m)) => radius = 2.0 * radius.max((m.lambda - shift).norm()),
            }
            attempt += 1;
        };
        found[j] = kept;
        found[i] = new;
    }
    Ok(())
}

/// The two Ritz pairs of the pencil on span{Y₁, Y₂} at shift σ, Y = A⁻¹MX:
/// G = YᵀMX (≈ Yᵀ(K+iK_η−σM)Y) and H = YᵀMY, det(G − κH) = 0, λ = σ + κ.
/// Returns the coefficient vectors of the two roots.
fn ritz_pair(g: [[Complex64; 2]; 2], h: [[Complex64; 2]; 2]) -> [[Complex64; 2]; 2] {
    let c2 = h[0][0] * h[1][1] - h[0][1] * h[0][1];
    let c1 = -(g[0][0] * h[1][1] + g[1][1] * h[0][0] - 2.0 * g[0][1] * h[0][1]);
    let c0 = g[0][0] * g[1][1] - g[0][1] * g[0][1];
    let mut root = (c1 * c1 - 4.0 * c2 * c0).sqrt();
    if (c1.conj() * root).re < 0.0 {
        root = -root;
    }
    let q = -0.5 * (c1 + root);
    let kappas = [q / c2, c0 / q];
    kappas.map(|k| {
        let row = |a: usize| [g[a][0] - k * h[a][0], g[a][1] - k * h[a][1]];
        let (r0, r1) = (row(0), row(1));
        let r = if r0[0].norm() + r0[1].norm() >= r1[0].norm() + r1[1].norm() {
            r0
        } else {
            r1
        };
        [r[1], -r[0]]
    })
}

fn not_converged(mode: &DampedMode) -> FemError {
    FemError::Linalg(LinalgError::NotConverged {
        lambda: mode.lambda.re,
        residual: mode.backward_error,
    })
}

/// The damped pencil (K + iK_η, M) on complex vectors.
struct Pencil<'a> {
    system: &'a System,
    /// K + iK_η.
    stiffness: SkylineMatrix<Complex64>,
    /// M and M_c over the complex numbers (one pass per product).
    mass: SkylineMatrix<Complex64>,
    conductor_mass: SkylineMatrix<Complex64>,
    /// |K| + |K_η| entrywise, the rounding scale of (K + iK_η)x.
    stiffness_abs: SkylineMatrix<f64>,
}

/// An iterate with its products and Rayleigh quotient.
struct Iterate {
    x: Vec<Complex64>,
    mx: Vec<Complex64>,
    theta: Complex64,
    error: f64,
    /// The error's scale ‖|K+iK_η||x|‖ + |θ|‖|M||x|‖.
    scale: f64,
}

impl<'a> Pencil<'a> {
    fn new(system: &'a System) -> Result<Self, FemError> {
        let stiffness = combine(&[
            (Complex64::new(1.0, 0.0), &system.stiffness),
            (Complex64::new(0.0, 1.0), &system.loss_stiffness),
        ])?;
        let one = Complex64::new(1.0, 0.0);
        let mass = combine(&[(one, &system.mass)])?;
        let conductor_mass = combine(&[(one, &system.conductor_mass)])?;
        let (k, k_eta) = (&system.stiffness, &system.loss_stiffness);
        let mut stiffness_abs = SkylineMatrix::from_profile(k.first_rows().to_vec())?;
        for (j, &first) in k.first_rows().iter().enumerate() {
            for (t, (a, b)) in k.column(j).iter().zip(k_eta.column(j)).enumerate() {
                stiffness_abs.add(first + t, j, a.abs() + b.abs());
            }
        }
        Ok(Pencil {
            system,
            stiffness,
            mass,
            conductor_mass,
            stiffness_abs,
        })
    }

    fn mass_times(&self, x: &[Complex64]) -> Vec<Complex64> {
        self.mass.mul_vec(x)
    }

    /// The start's iterate: the undamped mode, whose Rayleigh quotient is the
    /// undamped λ plus i·φᵀK_ηφ (first-order perturbation).
    fn start(&self, mode: &Mode) -> Iterate {
        let x: Vec<Complex64> = mode.vector.iter().map(|&v| v.into()).collect();
        self.iterate(x)
    }

    /// Normalises x (Hermitian 2-norm) and evaluates its Rayleigh quotient
    /// xᵀ(K+iK_η)x / xᵀMx and backward error.
    fn iterate(&self, mut x: Vec<Complex64>) -> Iterate {
        let norm = hermitian_norm(&x);
        if norm > 0.0 {
            x.iter_mut().for_each(|v| *v /= norm);
        }
        let mx = self.mass_times(&x);
        self.evaluate(x, mx)
    }

    /// The iterate of a normalised x whose Mx is known.
    fn evaluate(&self, x: Vec<Complex64>, mx: Vec<Complex64>) -> Iterate {
        let kx = self.stiffness.mul_vec(&x);
        let theta = bilinear(&x, &kx) / bilinear(&x, &mx);
        let residual: Vec<Complex64> = kx.iter().zip(&mx).map(|(k, m)| k - theta * m).collect();
        let [k_abs, m_abs] = self.magnitudes(&x);
        let scale = k_abs + theta.norm() * m_abs;
        let error = hermitian_norm(&residual) / scale;
        Iterate {
            x,
            mx,
            theta,
            scale,
            error: if error.is_finite() {
                error
            } else {
                f64::INFINITY
            },
        }
    }

    /// ‖(|K| + |K_η|)|x|‖ and ‖|M||x|‖: the scale of the rounding errors in
    /// (K + iK_η)x and Mx, entry by entry.
    fn magnitudes(&self, x: &[Complex64]) -> [f64; 2] {
        let ax: Vec<f64> = x.iter().map(|v| v.norm_sqr().sqrt()).collect();
        let mut k = vec![0.0; ax.len()];
        let mut m = vec![0.0; ax.len()];
        self.stiffness_abs.abs_mul_vec_into(&ax, &mut k);
        self.system.mass.abs_mul_vec_into(&ax, &mut m);
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        [norm(&k), norm(&m)]
    }

    /// (K + iK_η − σM)⁻¹b by the factor, with one step of iterative
    /// refinement (the LDLᵀ is not pivoted).
    fn solve_refined(
        &self,
        factor: &LdlFactor<Complex64>,
        sigma: Complex64,
        b: &[Complex64],
    ) -> Vec<Complex64> {
        let mut y = factor.solve(b);
        let (ky, my) = (self.stiffness.mul_vec(&y), self.mass_times(&y));
        let mut r: Vec<Complex64> = b
            .iter()
            .zip(ky.iter().zip(&my))
            .map(|(b, (k, m))| b - (k - sigma * m))
            .collect();
        factor.solve_in_place(&mut r);
        y.iter_mut().zip(&r).for_each(|(a, d)| *a += d);
        y
    }

    /// LDLᵀ of K + iK_η − σM, nudging σ off an exactly singular pivot.
    fn factor_at(&self, sigma: Complex64) -> Result<LdlFactor<Complex64>, FemError> {
        let s = &self.system;
        let mut factor = LdlFactor::<Complex64>::workspace(&s.stiffness);
        let mut shift = sigma;
        let mut last = None;
        for _ in 0..4 {
            let terms = [
                (Complex64::new(1.0, 0.0), &s.stiffness),
                (Complex64::new(0.0, 1.0), &s.loss_stiffness),
                (-shift, &s.mass),
            ];
            match factor.refactor_combination_unchecked(&terms) {
                Ok(()) => return Ok(factor),
                Err(e @ LinalgError::ZeroPivot { .. }) => {
                    last = Some(e);
                    shift *= 1.0 + 1e-12;
                }
                Err(e) => return Err(e.into()),
            }
        }
        Err(last.map_or(FemError::Invalid("no factorisation".into()), Into::into))
    }

    /// Complex shift-invert from an undamped mode, the modes of `deflated`
    /// projected out after every solve. Without deflation the cheap path
    /// ([`Pencil::fixed_shift`]) runs first; what it leaves unconverged (or a
    /// deflated rerun) continues on the guarded path: refined solves, the
    /// shift at the start's Rayleigh quotient until convergence is slow, then
    /// following it.
    fn refine(&self, start: &Mode, deflated: &[Deflated]) -> Result<DampedMode, FemError> {
        let mut x: Vec<Complex64> = start.vector.iter().map(|&v| v.into()).collect();
        project_out(&mut x, deflated);
        let mut it = self.iterate(x);
        let mut factor = None;
        if deflated.is_empty() && it.error > BACKWARD_ERROR_TOL {
            let (next, solver) = self.fixed_shift(it)?;
            it = next;
            factor = solver;
        }
        let mut following = false;
        for step in 0..MAX_ITERATIONS {
            if it.error <= BACKWARD_ERROR_TOL {
                break;
            }
            let (solver, shift) = match factor.take() {
                Some(f) => f,
                None => (self.factor_at(it.theta)?, it.theta),
            };
            let mut y = self.solve_refined(&solver, shift, &it.mx);
            project_out(&mut y, deflated);
            let next = self.iterate(y);
            let slow = next.error > SLOW_REDUCTION * it.error;
            following |= slow && step + 1 >= FIXED_SHIFT_ITERATIONS;
            it = next;
            if !following {
                factor = Some((solver, shift));
            }
        }
        let mode = self.finish(start.index, it);
        if mode.backward_error <= BACKWARD_ERROR_TOL {
            Ok(mode)
        } else {
            Err(not_converged(&mode))
        }
    }

    /// Plain inverse iteration at σ = the start's Rayleigh quotient, one
    /// factorisation, each step one solve and one product with M: with
    /// y = A⁻¹w, A = K + iK_η − σM, w = Mx, the identity (K + iK_η)y = σMy + w
    /// gives the Rayleigh quotient σ + yᵀw / yᵀMy and the residual
    /// w + (σ − θ)My without a product with the stiffness. The residual so
    /// estimated (against the start's error scale) only says when to look:
    /// the returned iterate is always evaluated in full ([`Pencil::iterate`]),
    /// and it comes with the factor when the estimate had stopped improving
    /// (the guarded path then carries on from there).
    #[allow(clippy::type_complexity)]
    fn fixed_shift(
        &self,
        start: Iterate,
    ) -> Result<(Iterate, Option<(LdlFactor<Complex64>, Complex64)>), FemError> {
        let sigma = start.theta;
        let solver = self.factor_at(sigma)?;
        let scale = start.scale;
        let n = start.x.len();
        let mut w = start.mx;
        let mut my = vec![Complex64::new(0.0, 0.0); n];
        let mut last = start.error;
        let mut y = Vec::new();
        for _ in 0..FAST_ITERATIONS {
            y.clone_from(&w);
            solver.solve_in_place(&mut y);
            let norm = hermitian_norm(&y);
            if !(norm.is_finite() && norm > 0.0) {
                break;
            }
            let inv = 1.0 / norm;
            y.iter_mut().for_each(|v| *v *= inv);
            w.iter_mut().for_each(|v| *v *= inv);
            self.mass.mul_vec_into(&y, &mut my);
            let theta = sigma + bilinear(&y, &w) / bilinear(&y, &my);
            let d = sigma - theta;
            let r2: f64 = w.iter().zip(&my).map(|(a, b)| (a + d * b).norm_sqr()).sum();
            let estimate = r2.sqrt() / scale;
            std::mem::swap(&mut w, &mut my);
            if estimate <= FAST_ESTIMATE_MARGIN * BACKWARD_ERROR_TOL {
                let it = self.iterate(std::mem::take(&mut y));
                if it.error <= BACKWARD_ERROR_TOL {
                    return Ok((it, None));
                }
                return Ok((it, Some((solver, sigma))));
            }
            // Slow, or not a number: the guarded path takes over.
            let improving = estimate < SLOW_REDUCTION * last;
            if !improving {
                break;
            }
            last = estimate;
        }
        Ok((self.iterate(y), Some((solver, sigma))))
    }

    /// Block inverse iteration at σ on [the found mode, the start], split by
    /// Rayleigh–Ritz each step, `deflated` projected out: returns [the found
    /// mode refined, the other mode of the pair].
    fn refine_pair(
        &self,
        found: &DampedMode,
        start: &Mode,
        sigma: Complex64,
        deflated: &[Deflated],
    ) -> Result<[DampedMode; 2], FemError> {
        let mut x: Vec<Complex64> = start.vector.iter().map(|&v| v.into()).collect();
        project_out(&mut x, deflated);
        let mut block = [self.iterate(found.vector.clone()), self.iterate(x)];
        let mut sigma = sigma;
        for step in 0..MAX_ITERATIONS {
            if block.iter().all(|it| it.error <= BACKWARD_ERROR_TOL) {
                break;
            }
            // The start's shift first, then each Ritz value in turn.
            if step >= FIXED_SHIFT_ITERATIONS {
                sigma = block[step % 2].theta;
            }
            let factor = self.factor_at(sigma)?;
            let y = block.each_ref().map(|it| {
                let mut y = self.solve_refined(&factor, sigma, &it.mx);
                project_out(&mut y, deflated);
                y
            });
            let my = y.each_ref().map(|v| self.mass_times(v));
            let g01 = 0.5 * (bilinear(&y[0], &block[1].mx) + bilinear(&y[1], &block[0].mx));
            let g = [
                [bilinear(&y[0], &block[0].mx), g01],
                [g01, bilinear(&y[1], &block[1].mx)],
            ];
            let h01 = 0.5 * (bilinear(&y[0], &my[1]) + bilinear(&y[1], &my[0]));
            let h = [
                [bilinear(&y[0], &my[0]), h01],
                [h01, bilinear(&y[1], &my[1])],
            ];
            block = ritz_pair(g, h).map(|c| {
                let v: Vec<Complex64> = y[0]
                    .iter()
                    .zip(&y[1])
                    .map(|(a, b)| c[0] * a + c[1] * b)
                    .collect();
                self.iterate(v)
            });
        }
        let cos2 = |it: &Iterate| {
            let m = self.mass_times(&found.vector);
            hermitian(&it.x, &m).norm_sqr() / hermitian(&it.x, &it.mx).re
        };
        if cos2(&block[1]) > cos2(&block[0]) {
            block.swap(0, 1);
        }
        let [a, b] = block;
        let pair = [
            self.finish(found.undamped_index, a),
            self.finish(start.index, b),
        ];
        match pair.iter().find(|m| m.backward_error > BACKWARD_ERROR_TOL) {
            Some(m) => Err(not_converged(m)),
            None => Ok(pair),
        }
    }

    /// The converged iterate as a mode: φᵀMφ = 1, f_n, 2ζ_n and the
    /// dampers' share of the kinetic energy.
    fn finish(&self, undamped_index: usize, it: Iterate) -> DampedMode {
        let lambda = it.theta;
        let scale = bilinear(&it.x, &it.mx).sqrt();
        let vector: Vec<Complex64> = it.x.iter().map(|v| v / scale).collect();
        let total = hermitian(&it.x, &it.mx).re;
        let conductor = hermitian(&it.x, &self.conductor_mass.mul_vec(&it.x)).re;
        DampedMode {
            undamped_index,
            lambda,
            frequency_hz: lambda.re.max(0.0).sqrt() / (2.0 * PI),
            two_zeta: lambda.im / lambda.re,
            damper_kinetic_fraction: if total > 0.0 {
                (total - conductor) / total
            } else {
                0.0
            },
            backward_error: it.error,
            vector,
        }
    }

    /// Whether two results are one mode: eigenvalues equal to
    /// `SAME_LAMBDA_REL` and shapes parallel in the Hermitian M-product.
    fn same_mode(&self, a: &DampedMode, b: &DampedMode) -> bool {
        if (a.lambda - b.lambda).norm() > SAME_LAMBDA_REL * b.lambda.norm() {
            return false;
        }
        let (ma, mb) = (self.mass_times(&a.vector), self.mass_times(&b.vector));
        let ab = hermitian(&a.vector, &mb).norm_sqr();
        let aa = hermitian(&a.vector, &ma).re;
        let bb = hermitian(&b.vector, &mb).re;
        ab > SAME_SHAPE_COS2 * aa * bb
    }
}

/// x ← x − Σ φ_j (φ_jᵀ M x): the oblique projection that removes found
/// modes of a complex-symmetric pencil (their φᵀMφ = 1).
fn project_out(x: &mut [Complex64], deflated: &[Deflated]) {
    for d in deflated {
        let c = bilinear(&d.mass_vector, x);
        for (xi, &p) in x.iter_mut().zip(d.vector) {
            *xi -= c * p;
        }
    }
}

/// xᵀy, unconjugated.
fn bilinear(x: &[Complex64], y: &[Complex64]) -> Complex64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// xᴴy.
fn hermitian(x: &[Complex64], y: &[Complex64]) -> Complex64 {
    x.iter().zip(y).map(|(a, b)| a.conj() * b).sum()
}

fn hermitian_norm(x: &[Complex64]) -> f64 {
    x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt()
}

/// Im λ_n over the span's mode spacing Δλ = 2ω·πc_g/L (c_g the group
/// velocity of the conductor's propagating wave at f_n): the mode's
/// half-power bandwidth ζω in units of the spacing Δω = πc_g/L, and
/// equivalently ζωL/(πc_g), the e-folds (over π) by which its envelope
/// falls across the span.
///
/// Why: the balance of §7b.2 holds the mode's shape and asks the wind to
/// cancel its damping, which makes λ real at that shape: a perturbation, good
/// while the shift Im λ stays inside the spacing to the neighbouring modes.
/// A damper's own resonance (thesis-4r near 37–39 Hz, η = 0.1) is a damped
/// mode with 2ζ ≈ 0.05–0.065, 5–7 spacings wide on 372 m: a wave running
/// into its damper, |w| falling as e^(−ζωx/c_g) (10⁻⁵ by mid-span), which no
/// real-ω steady state has: at real ω the lossless conductor between the
/// ends only changes amplitude by the wind's and self-damping's g per metre,
/// and the end reflects |R| ≈ 0.99 there (§7a), so the steady state is the
/// standing wave of the span modes beside it, each balanced in its own
/// right. Balanced on its own shape, such a mode booked the CIGRE curve's
/// power at vanishing amplitude (fnc(0) > 0) over the whole span into its
/// damper: 3.6× the worst span mode's ratio on thesis-4r 1.5 m from each
/// clamp, 15 % RTS (1.9× before its loops were cut at half-waves, when the
/// clamp-to-damper loop's maximum stood for 211 m of span). The span modes
/// stay far below the limit (≤ 0.3 with the thesis damper; |R| ≥ 0.04 at
/// each end keeps a span mode under 1).
pub fn bandwidth_over_spacing(span: &Span, mode: &DampedMode) -> f64 {
    let c = &span.conductor;
    let omega = 2.0 * PI * mode.frequency_hz;
    let (k1, _) = wavenumbers(span.tension_n, c.ei_min_nm2, c.mass_kg_m, omega);
    let group = k1 * (span.tension_n + 2.0 * c.ei_min_nm2 * k1 * k1) / (c.mass_kg_m * omega);
    let spacing = 2.0 * omega * PI * group / span.length_m;
    mode.lambda.im / spacing
}

/// The balance and report of one damped mode; a mode wider than
/// `SPAN_RESONANCE_LIMIT` spacings ([`bandwidth_over_spacing`]) is reported
/// `not_a_span_resonance`, at zero amplitude.
fn mode_result(
    span: &Span,
    system: &System,
    mode: &DampedMode,
    settings: &AeolianSettings,
    evaluator: &ClampEvaluator,
    damper_numbers: &[usize],
) -> ResonanceResult {
    let f = mode.frequency_hz;
    let omega = 2.0 * PI * f;
    let q = &mode.vector;
    let (lengths, peaks) = loops_of(span, system, q, f);
    let locals: Vec<Vec<Complex64>> = (0..span.dampers.len())
        .map(|d| system.damper_local(q, d))
        .collect();
    let unit_damper_w: Vec<f64> = locals
        .iter()
        .zip(&system.dampers)
        .map(|(local, m)| dissipated_power_w(m, omega, local))
        .collect();
    let balance = if bandwidth_over_spacing(span, mode) > SPAN_RESONANCE_LIMIT {
        Balance {
            scale: 0.0,
            status: BalanceStatus::NotASpanResonance,
            powers: Powers {
                wind: 0.0,
                self_damping: 0.0,
                dampers: 0.0,
            },
        }
    } else {
        solve_balance(
            Loops {
                lengths_m: &lengths,
                y_zp_m: &peaks,
            },
            f,
            span.tension_n,
            unit_damper_w.iter().sum(),
            settings,
        )
    };
    let mut report = ResonanceReport::new(evaluator);
    report_suspensions(&mut report, span, system, q, balance.scale);
    report_dampers(
        &mut report,
        span,
        system,
        q,
        &locals,
        &unit_damper_w,
        damper_numbers,
        balance.scale,
    );
    finish_result(report, mode, &peaks, &balance)
}

fn finish_result(
    report: ResonanceReport,
    mode: &DampedMode,
    peaks: &[f64],
    balance: &Balance,
) -> ResonanceResult {
    let y_max_zp_m = balance.scale * peaks.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut result = report.finish(mode.frequency_hz, y_max_zp_m, balance);
    result.damper_local = Some(mode.damper_kinetic_fraction > 0.5);
    result
}

/// y_b at 89 mm from each clamped span end.
fn report_suspensions(
    report: &mut ResonanceReport,
    span: &Span,
    system: &System,
    q: &[Complex64],
    s: f64,
) {
    let l = span.length_m;
    for (j, end, x, x_clamp) in [
        (0, End::A, BENDING_POINT_M, 0.0),
        (1, End::B, l - BENDING_POINT_M, l),
    ] {
        if span.supports[j] == Support::Clamped {
            let y_b = 2.0 * s * system.deflection(q, x).0.norm();
            report.suspension(end, x_clamp, y_b);
        }
    }
}

/// Both sides of every damper clamp, its power and counterweights.
#[allow(clippy::too_many_arguments)]
fn report_dampers(
    report: &mut ResonanceReport,
    span: &Span,
    system: &System,
    q: &[Complex64],
    locals: &[Vec<Complex64>],
    unit_damper_w: &[f64],
    damper_numbers: &[usize],
    s: f64,
) {
    let l = span.length_m;
    for (d, placed) in span.dampers.iter().enumerate() {
        let [minus, plus] = bending_either_side_pp(system, q, placed.x_m);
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
}

/// 2|w(x_d ∓ a) − w(x_d) ± aθ(x_d)| at a = 89 mm, [toward −x, toward +x]:
/// bending relative to the clamp's rigid motion.
fn bending_either_side_pp(system: &System, q: &[Complex64], x_d: f64) -> [f64; 2] {
    let a = BENDING_POINT_M;
    let (w0, t0) = system.deflection(q, x_d);
    let side = |sign: f64| {
        let w = system.deflection(q, x_d + sign * a).0;
        2.0 * (w - w0 - t0 * (sign * a)).norm()
    };
    [side(-1.0), side(1.0)]
}

/// A sample of |w|² along the span: position, value, element.
#[derive(Debug, Clone, Copy)]
struct Sample {
    x: f64,
    w2: f64,
    element: usize,
}

/// The loops the balance of `mode` uses: their lengths and maxima of |w|
/// (unit shape), as [`loops_of`] cuts them.
pub fn mode_loops(span: &Span, modes: &DampedModes, mode: &DampedMode) -> (Vec<f64>, Vec<f64>) {
    loops_of(span, &modes.system, &mode.vector, mode.frequency_hz)
}

/// Loop lengths and maxima of |w| of the complex shape q: the span is cut
/// at the local minima of |w| (polished), minima closer than half a loop
/// merged, stretches without a minimum cut into half-wave loops
/// ([`split_travelling`]), and each loop's largest |w| polished.
fn loops_of(span: &Span, system: &System, q: &[Complex64], f: f64) -> (Vec<f64>, Vec<f64>) {
    let samples = sample_w2(system, q);
    let c = &span.conductor;
    let half_wave = loop_length_m(span.tension_n, c.ei_min_nm2, c.mass_kg_m, f);
    let cuts = loop_cuts(system, q, &samples, MIN_LOOP_FRACTION * half_wave);
    let cuts = split_travelling(&cuts, half_wave);
    let lengths: Vec<f64> = cuts.windows(2).map(|c| c[1] - c[0]).collect();
    let peaks = loop_peaks(system, q, &samples, &cuts);
    (lengths, peaks)
}

/// |w|² at every node and `SAMPLES_PER_ELEMENT` points inside each element.
fn sample_w2(system: &System, q: &[Complex64]) -> Vec<Sample> {
    let x = &system.mesh.nodes_x_m;
    let per = SAMPLES_PER_ELEMENT + 1;
    let mut out = Vec::with_capacity(system.mesh.elements() * per + 1);
    for e in 0..system.mesh.elements() {
        let le = x[e + 1] - x[e];
        let qe = element_values(system, q, e);
        for k in 0..per {
            let xi = le * k as f64 / per as f64;
            let w = field(&qe, xi, le)[0];
            out.push(Sample {
                x: x[e] + xi,
                w2: w.norm_sqr(),
                element: e,
            });
        }
    }
    let last = system.mesh.elements() - 1;
    let le = x[last + 1] - x[last];
    let w = field(&element_values(system, q, last), le, le)[0];
    out.push(Sample {
        x: x[last + 1],
        w2: w.norm_sqr(),
        element: last,
    });
    out
}

/// Cut positions from x = 0 to x = L: both ends and every interior local
/// minimum of |w|², polished, kept only `min_gap` from the previous cut (of
/// two close minima the lower stays) and from the far end.
fn loop_cuts(system: &System, q: &[Complex64], samples: &[Sample], min_gap: f64) -> Vec<f64> {
    let x = &system.mesh.nodes_x_m;
    let (start, end) = (x[0], x[x.len() - 1]);
    let mut cuts: Vec<(f64, f64)> = vec![(start, 0.0)];
    for j in 1..samples.len() - 1 {
        let (a, b, c) = (samples[j - 1].w2, samples[j].w2, samples[j + 1].w2);
        if !(b < a && b <= c) {
            continue;
        }
        let (at, depth) = polish_minimum(system, q, samples[j]);
        let previous = cuts.len() - 1;
        if at - cuts[previous].0 >= min_gap {
            cuts.push((at, depth));
        } else if previous > 0 && depth < cuts[previous].1 {
            cuts[previous] = (at, depth);
        }
    }
    while cuts.len() > 1 && end - cuts[cuts.len() - 1].0 < min_gap {
        cuts.pop();
    }
    let mut positions: Vec<f64> = cuts.into_iter().map(|(x, _)| x).collect();
    positions.push(end);
    positions
}

/// Every stretch between cuts longer than `TRAVELLING_LOOPS` half-waves cut
/// into ⌈length / half-wave⌉ equal loops.
///
/// Why: on a standing wave the minima of |w| are half a wave apart (across a
/// damper, with the merging of close minima, at most 1.5). A strongly damped
/// mode (a damper's own, 2ζ ≈ 0.06 at η = 0.1) carries a wave whose
/// amplitude decays as e^(−ζk₁x) away from its damper, and |w| has no
/// minimum along it: uncut, the clamp-to-damper loop's maximum was booked
/// over ~210 m of span where the wave is 10⁻¹…10⁻⁵ of it, and the balance
/// sustained that mode at 1.9× the span modes' strain. Cut into half-wave
/// loops, each sees its own largest |w| (a⁺ + a⁻, the `loop_max` amplitude
/// of §7a on a travelling wave).
fn split_travelling(cuts: &[f64], half_wave: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(cuts.len());
    for pair in cuts.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        out.push(a);
        let length = b - a;
        if half_wave > 0.0 && length > TRAVELLING_LOOPS * half_wave {
            let n = (length / half_wave).ceil() as usize;
            out.extend((1..n).map(|k| a + length * k as f64 / n as f64));
        }
    }
    out.extend(cuts.last());
    out
}

/// The largest |w| between consecutive cuts, polished.
fn loop_peaks(system: &System, q: &[Complex64], samples: &[Sample], cuts: &[f64]) -> Vec<f64> {
    let mut best: Vec<Option<Sample>> = vec![None; cuts.len() - 1];
    let mut i = 0;
    for s in samples {
        while i + 1 < best.len() && s.x > cuts[i + 1] {
            i += 1;
        }
        if best[i].is_none_or(|b| s.w2 > b.w2) {
            best[i] = Some(*s);
        }
    }
    best.into_iter()
        .map(|b| b.map_or(0.0, |s| polish_maximum(system, q, s)))
        .collect()
}

/// The element's (w₁, θ₁, w₂, θ₂) of q (constrained DOFs zero).
fn element_values(system: &System, q: &[Complex64], e: usize) -> [Complex64; 4] {
    let (a, b) = (system.dofs.node[e], system.dofs.node[e + 1]);
    [a[0], a[1], b[0], b[1]].map(|d| d.map_or(Complex64::new(0.0, 0.0), |i| q[i]))
}

/// w, w′, w″ of the element's Hermite field at ξ.
fn field(qe: &[Complex64; 4], xi: f64, le: f64) -> [Complex64; 3] {
    let n = shape(xi, le);
    let n1 = shape_slope(xi, le);
    let s = xi / le;
    let n2 = [
        (12.0 * s - 6.0) / (le * le),
        (6.0 * s - 4.0) / le,
        (6.0 - 12.0 * s) / (le * le),
        (6.0 * s - 2.0) / le,
    ];
    let mut out = [Complex64::new(0.0, 0.0); 3];
    for (a, v) in qe.iter().enumerate() {
        out[0] += n[a] * v;
        out[1] += n1[a] * v;
        out[2] += n2[a] * v;
    }
    out
}

/// Newton steps on g(ξ) = d|w|²/dξ / 2 = Re(w̄w′) from a sample, inside its
/// element; `maximum` picks the kind of stationary point sought. Returns
/// (x, |w|²) of the best point seen.
fn polish_stationary(system: &System, q: &[Complex64], s: Sample, maximum: bool) -> (f64, f64) {
    let x = &system.mesh.nodes_x_m;
    let e = s.element;
    let le = x[e + 1] - x[e];
    let qe = element_values(system, q, e);
    let better = |a: f64, b: f64| if maximum { a > b } else { a < b };
    let mut xi = s.x - x[e];
    let mut best = (s.x, s.w2);
    for _ in 0..8 {
        let [w, w1, w2] = field(&qe, xi, le);
        let g = (w.conj() * w1).re;
        let h = w1.norm_sqr() + (w.conj() * w2).re;
        if !h.is_finite() || (maximum && h >= 0.0) || (!maximum && h <= 0.0) {
            break;
        }
        let step = g / h;
        xi = (xi - step).clamp(0.0, le);
        let v = field(&qe, xi, le)[0].norm_sqr();
        if better(v, best.1) {
            best = (x[e] + xi, v);
        }
        if step.abs() < 1e-12 * le {
            break;
        }
    }
    best
}

/// The polished stationary point from a sample; a sample on a node is
/// polished in both elements that share it (the point may lie in either).
fn polish_either_side(system: &System, q: &[Complex64], s: Sample, maximum: bool) -> (f64, f64) {
    let here = polish_stationary(system, q, s, maximum);
    let e = s.element;
    if e == 0 || s.x != system.mesh.nodes_x_m[e] {
        return here;
    }
    let before = polish_stationary(
        system,
        q,
        Sample {
            element: e - 1,
            ..s
        },
        maximum,
    );
    if (before.1 > here.1) == maximum {
        before
    } else {
        here
    }
}

fn polish_minimum(system: &System, q: &[Complex64], s: Sample) -> (f64, f64) {
    polish_either_side(system, q, s, false)
}

fn polish_maximum(system: &System, q: &[Complex64], s: Sample) -> f64 {
    polish_either_side(system, q, s, true).1.sqrt()
}

/// The loop envelope at the mode holding the worst counted clamp: loop
/// centres and loop maxima of that damped mode, scaled as its balance found.
pub(crate) fn worst_envelope(
    span: &Span,
    modes: &DampedModes,
    response: &SpanResponse,
) -> Result<Option<Envelope>, FemError> {
    let Some(worst) = WorstMode::find(span, modes, response) else {
        return Ok(None);
    };
    let mut start = 0.0;
    let x_m = worst
        .loop_lengths_m
        .iter()
        .map(|l| {
            let centre = start + 0.5 * l;
            start += l;
            centre
        })
        .collect();
    Ok(Some(Envelope {
        frequency_hz: worst.frequency_hz,
        x_m,
        amplitude_zp_m: worst.loop_peaks.iter().map(|p| worst.scale * p).collect(),
    }))
}

/// The conductor's deflection |w| near each end at the mode holding the
/// worst counted clamp, from the clamp to `reach_m[j]` (end A, end B) in
/// `points` steps: the damped shape read at every point (not only at the
/// loop maxima of [`worst_envelope`]), scaled as its balance found.
pub(crate) fn worst_end_zones(
    span: &Span,
    modes: &DampedModes,
    response: &SpanResponse,
    reach_m: [f64; 2],
    points: usize,
) -> Option<[EndZone; 2]> {
    let worst = WorstMode::find(span, modes, response)?;
    let l = span.length_m;
    let zone = |end: End, reach: f64| {
        let distance_m = zone_distances_m(reach.min(l), points);
        let deflection_zp_m = distance_m
            .iter()
            .map(|&d| {
                let x = end.x_from_a_m(d, l);
                worst.scale * modes.system.deflection(worst.shape, x).0.norm()
            })
            .collect();
        EndZone {
            end,
            frequency_hz: worst.frequency_hz,
            distance_m,
            deflection_zp_m,
        }
    };
    Some([zone(End::A, reach_m[0]), zone(End::B, reach_m[1])])
}

/// The damped mode holding the worst counted clamp, with the scale its
/// balance gave its unit shape.
struct WorstMode<'a> {
    frequency_hz: f64,
    shape: &'a [Complex64],
    loop_lengths_m: Vec<f64>,
    /// Loop maxima of the unit shape.
    loop_peaks: Vec<f64>,
    /// Metres of |w| per unit of the shape: y_max over the largest loop maximum.
    scale: f64,
}

impl<'a> WorstMode<'a> {
    fn find(span: &Span, modes: &'a DampedModes, response: &SpanResponse) -> Option<Self> {
        let (i, _) = response
            .resonances
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let ratio = r
                    .clamps
                    .iter()
                    .filter(|c| c.counted)
                    .map(|c| c.ratio)
                    .fold(0.0, f64::max);
                (i, ratio)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        let (mode, res) = (&modes.modes[i], &response.resonances[i]);
        let (loop_lengths_m, loop_peaks) =
            loops_of(span, &modes.system, &mode.vector, mode.frequency_hz);
        let peak = loop_peaks.iter().copied().fold(0.0, f64::max);
        let scale = if peak > 0.0 {
            res.y_max_zp_m / peak
        } else {
            0.0
        };
        Some(WorstMode {
            frequency_hz: res.frequency_hz,
            shape: &mode.vector,
            loop_lengths_m,
            loop_peaks,
            scale,
        })
    }
}
