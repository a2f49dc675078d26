//! Generalised symmetric eigenproblem K φ = λ M φ on skyline matrices, for the
//! natural frequencies of the conductor in a band (λ = ω²). Sturm counts (the
//! inertia of K − σM) isolate every eigenvalue of an interval, shifted inverse /
//! Rayleigh-quotient iteration refines each one inside its isolating interval,
//! and block inverse iteration with Rayleigh–Ritz resolves clusters;
//! massless DOFs (singular M) only add infinite eigenvalues, which no finite
//! interval counts.
//!
//! A pair (ρ, x) is accepted on its backward error
//! η = ‖Kx − ρMx‖ / ‖(|K| + |ρ||M|)|x|‖, the residual against the rounding
//! level of computing it, from the true K x (never an estimate that assumes
//! exact solves): η must be a small multiple of ε, and ρ must lie in the
//! pair's Sturm interval, so that the counts prove which eigenvalue it is. η
//! is unchanged by K → αK, M → βM; the absolute 1e-10 floor on a relative
//! residual used before (issue 9) was not tied to the arithmetic, and the
//! error it raised reported the estimate, not the true residual.
//!
//! The unpivoted LDLᵀ of K − σM can grow pivots when σ is within ~1e-10
//! (relative) of an eigenvalue: on issue 9's mirror-symmetric span the
//! solves at such shifts carry errors that leave Rayleigh-quotient iteration
//! at a true residual of ~1e-9 (η ~ 2e4 ε) while its estimate, which assumes
//! exact solves, reads 1e-20, and the Sturm counts there place the eigenvalue
//! 1e-12 (relative) off. So a single whose iterate settles without reaching
//! the accepted η (or that runs out of passes) is solved again at a shift a
//! − δ/8 with no other eigenvalue within δ of [a, b) (δ from 1e-6 |λ| down,
//! checked by Sturm counts at a − δ and b + δ, where the factorisation is
//! sound), where η is back at ε in two or three steps; the counts at
//! those separated shifts are the interval it must lie in.
//!
//! Eigenvalues closer than `NEAR_REL_GAP` (relative) are resolved together, as
//! one cluster, in the same way: no single vector can be told apart from its
//! neighbour's there, so block inverse iteration and Rayleigh–Ritz give an
//! M-orthonormal basis, each Ritz pair accepted by the same test. Singles that
//! turn out this close to each other are solved again as a cluster. A pair
//! that still fails is an error carrying its true backward error (the
//! tolerance is the fixed 256 ε), never a result.
//!
//! Factorisation and solve sweeps over a narrow profile are bound by the
//! latency of their recurrences, so the refinement advances four modes at
//! once, one shift per lane, in a single sweep (an `LdlFactor` over `Lanes`).
//!
//! A caller that wants only the eigenvalues says so ([`SolveControl`]): the
//! accepted vectors are then dropped as they are accepted, so a solve of m
//! pairs on n unknowns holds O(n) memory instead of O(n·m) (a 0–2000 Hz band
//! of a 372 m span is 6 069 pairs on 121 392 unknowns, 5.9 GB of vectors).
//! The same control carries a cancel token, checked once per factorisation
//! sweep, per isolation level and per block iteration.

use super::cancel::{never, CancelToken};
use super::skyline::{check_same_profile, LdlFactor, LinalgError, SkylineMatrix};
use super::splitmix::SplitMix64;
use super::Lanes;
use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

/// One eigenpair: λ = ω² and φ with φᵀ M φ = 1, its sign fixed so that the
/// component of largest modulus (the first one, among equal moduli) is positive.
#[derive(Debug, Clone)]
pub struct EigenPair {
    pub lambda: f64,
    /// Empty when the solve was asked for eigenvalues only ([`SolveControl::vectors`]).
    pub vector: Vec<f64>,
}

/// What a solve keeps and when it stops.
#[derive(Debug, Clone, Copy)]
pub struct SolveControl<'a> {
    /// Keep every pair's vector; false: `EigenPair::vector` comes back empty
    /// (the caller wants the eigenvalues only) and no vector outlives its
    /// acceptance.
    pub vectors: bool,
    /// Checked once per factorisation sweep; set, the solve stops with
    /// [`LinalgError::Cancelled`].
    pub cancel: &'a CancelToken,
}

impl SolveControl<'static> {
    /// Vectors kept, never cancelled.
    pub fn full() -> Self {
        SolveControl {
            vectors: true,
            cancel: never(),
        }
    }
}

impl SolveControl<'_> {
    fn check(&self) -> Result<(), LinalgError> {
        if self.cancel.is_cancelled() {
            Err(LinalgError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// Modes refined together in one factorisation / solve sweep.
const LANES: usize = 4;
/// Eigenvalues closer than this (relative) are resolved as one cluster: an
/// interval this narrow with several eigenvalues is not split, and singles
/// found this close together are solved again as a cluster.
const NEAR_REL_GAP: f64 = 1e-8;
/// Convergence: relative change of the eigenvalue between two iterates...
const EIG_REL_TOL: f64 = 1e-12;
/// ...unless the rounding level of xᵀKx (this many ulps of |x|ᵀ(|K| + |λ||M|)|x|)
/// is larger; that level is also the slack of the Sturm-interval test.
const EIG_NOISE_ULPS: f64 = 8.0;
/// Acceptance: the backward error η = ‖Kx − λMx‖ / ‖(|K| + |λ||M|)|x|‖ is at
/// most this many ulps.
const BACKWARD_ULPS: f64 = 256.0;
/// A cluster is iterated at a − δ/8 for the largest δ = SEPARATION_REL·|λ|/8ᵏ
/// (k < SEPARATION_TRIES) with no other eigenvalue within δ of it.
const SEPARATION_REL: f64 = 1e-6;
const SEPARATION_TRIES: usize = 4;
/// The residual and rounding estimates are computed once the eigenvalue
/// changes by less than this, or after this many passes.
const PREFILTER_REL: f64 = 1e-8;
const PREFILTER_PASSES: usize = 8;
/// Factorisations allowed for one eigenpair.
const MAX_PASSES: usize = 100;
/// A single whose estimate has settled but whose true backward error fails
/// this many checks has stalled: more passes at its shift cannot help.
const STALL_CHECKS: usize = 4;
const MAX_BLOCK_ITERATIONS: usize = 50;
const MAX_DEPTH: u32 = 300;
/// Relative nudge of a shift that hits an exact zero pivot, and its retries.
const NUDGE_REL: f64 = 1e-13;
const NUDGE_TRIES: usize = 8;

/// Number of eigenvalues strictly below `sigma`: the negative pivots of the LDLᵀ
/// factorisation of K − σM (Sylvester). On an exact zero pivot σ is nudged
/// down by a tiny relative amount, which keeps an eigenvalue at σ uncounted.
pub(crate) fn count_below(
    k: &SkylineMatrix<f64>,
    m: &SkylineMatrix<f64>,
    sigma: f64,
) -> Result<usize, LinalgError> {
    let solver = Solver::new(k, m, SolveControl::full())?;
    if !sigma.is_finite() {
        return Err(LinalgError::InvalidShift { sigma });
    }
    Ok(solver.count(sigma)?.1)
}

/// [`eigenpairs_in_interval_with`], vectors kept, never cancelled (the tests' form).
#[cfg(test)]
pub(crate) fn eigenpairs_in_interval(
    k: &SkylineMatrix<f64>,
    m: &SkylineMatrix<f64>,
    lo: f64,
    hi: f64,
) -> Result<Vec<EigenPair>, LinalgError> {
    eigenpairs_in_interval_with(k, m, lo, hi, SolveControl::full())
}

/// All eigenpairs with `lo <= lambda < hi`, ascending (as counted by Sturm
/// sequences at `lo` and `hi`), under `control` (vectors kept or not,
/// cancel). An empty interval gives an empty list.
pub(crate) fn eigenpairs_in_interval_with(
    k: &SkylineMatrix<f64>,
    m: &SkylineMatrix<f64>,
    lo: f64,
    hi: f64,
    control: SolveControl,
) -> Result<Vec<EigenPair>, LinalgError> {
    let mut solver = Solver::new(k, m, control)?;
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return Err(LinalgError::InvalidInterval { lo, hi });
    }
    if lo == hi {
        return Ok(Vec::new());
    }
    solver.width_floor = width_floor(lo, hi);
    let (at_lo, at_hi) = rayon::join(|| solver.count(lo), || solver.count(hi));
    let ((lo, c_lo), (hi, c_hi)) = (at_lo?, at_hi?);
    solver.solve(Node {
        a: lo,
        ca: c_lo,
        b: hi,
        cb: c_hi.max(c_lo),
        depth: 0,
    })
}

/// The `count` smallest eigenpairs, ascending: an upper bound is found by
/// growing σ until `count_below(σ) >= count`, then the interval routine runs
/// on [lower bound, σ) computing only the first `count`.
pub fn lowest_eigenpairs(
    k: &SkylineMatrix<f64>,
    m: &SkylineMatrix<f64>,
    count: usize,
) -> Result<Vec<EigenPair>, LinalgError> {
    lowest_eigenpairs_with(k, m, count, SolveControl::full())
}

/// [`lowest_eigenpairs`] under `control` (vectors kept or not, cancel).
pub fn lowest_eigenpairs_with(
    k: &SkylineMatrix<f64>,
    m: &SkylineMatrix<f64>,
    count: usize,
    control: SolveControl,
) -> Result<Vec<EigenPair>, LinalgError> {
    let mut solver = Solver::new(k, m, control)?;
    if count == 0 {
        return Ok(Vec::new());
    }
    if solver.n == 0 {
        return Err(LinalgError::TooFewEigenvalues {
            requested: count,
            found: 0,
        });
    }
    let (lo, c_lo) = solver.lower_bound()?;
    let (hi, c_hi) = solver.upper_bound(count, lo)?;
    solver.width_floor = width_floor(lo, hi);
    solver.limit = count;
    let mut pairs = solver.solve(Node {
        a: lo,
        ca: c_lo,
        b: hi,
        cb: c_hi,
        depth: 0,
    })?;
    pairs.truncate(count);
    Ok(pairs)
}

fn width_floor(lo: f64, hi: f64) -> f64 {
    1e-14 * lo.abs().max(hi.abs())
}

/// Point splitting [a, b]: the midpoint in frequency √λ when a ≥ 0 (string
/// modes are about evenly spaced there), otherwise in λ; None if none fits.
fn split_point(a: f64, b: f64) -> Option<f64> {
    if a >= 0.0 {
        let r = 0.5 * (a.sqrt() + b.sqrt());
        let s = r * r;
        if a < s && s < b {
            return Some(s);
        }
    }
    let s = 0.5 * a + 0.5 * b;
    (a < s && s < b).then_some(s)
}

fn middle(a: f64, b: f64) -> f64 {
    split_point(a, b).unwrap_or(0.5 * a + 0.5 * b)
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Deterministic pseudo-random start vector in [-1, 1)ⁿ (splitmix64).
fn start_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ 0x5DEE_CE66_D1CE_4E5B);
    (0..n).map(|_| rng.uniform()).collect()
}

/// Makes the first component of (nearly) largest modulus positive.
fn fix_sign(v: &mut [f64]) {
    let big = v.iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
    if let Some(first) = v.iter().position(|x| x.abs() >= big * (1.0 - 1e-9)) {
        if v[first] < 0.0 {
            v.iter_mut().for_each(|x| *x = -*x);
        }
    }
}

/// Narrows the isolating interval [a, b) of eigenvalue number `index` with the
/// Sturm count at `s`.
fn narrow(count: usize, index: usize, s: f64, a: &mut f64, b: &mut f64) {
    if *a < s && s < *b {
        if count <= index {
            *a = s;
        } else {
            *b = s;
        }
    }
}

/// Eigenvalues number ca..cb, known to lie in [a, b).
#[derive(Debug, Clone, Copy)]
struct Node {
    a: f64,
    ca: usize,
    b: f64,
    cb: usize,
    depth: u32,
}

/// Refinement state of the mode in one lane.
struct LaneJob {
    index: usize,
    a: f64,
    b: f64,
    shift: f64,
    rho_prev: f64,
    passes: usize,
    /// Checks on the true backward error failed since the estimate settled.
    failed_checks: usize,
}

impl LaneJob {
    fn stall(&self, rho: f64, eta: f64) -> Stall {
        Stall {
            index: self.index,
            a: self.a,
            b: self.b,
            rho,
            eta,
        }
    }
}

/// Takes the shifts of the lanes with a job (the others copy the first one's),
/// and which lanes those are; None when no lane has a job.
fn lane_shifts(lanes: &[Option<LaneJob>; LANES]) -> Option<([f64; LANES], [bool; LANES])> {
    let first = lanes.iter().flatten().next()?;
    let mut shifts = [first.shift; LANES];
    let mut active = [false; LANES];
    for (l, job) in lanes.iter().enumerate() {
        if let Some(job) = job {
            shifts[l] = job.shift;
            active[l] = true;
        }
    }
    Some((shifts, active))
}

/// Records the shifts actually used (after nudges) and narrows each job's
/// isolating interval with the Sturm count of its lane.
fn narrow_lanes(
    lanes: &mut [Option<LaneJob>; LANES],
    shifts: &[f64; LANES],
    negative: &[usize; LANES],
) {
    for (l, job) in lanes.iter_mut().enumerate() {
        if let Some(job) = job {
            job.shift = shifts[l];
            narrow(negative[l], job.index, job.shift, &mut job.a, &mut job.b);
        }
    }
}

/// The lanes' vectors in a refinement sweep. Lane l of the right-hand side
/// b = M x (x the lane's current, M-normalised vector) is kept as
/// b = scale_b[l] · mb[·][l]; the sweep solves (K − σ_l M) y = b.
struct Iterates {
    mb: Vec<Lanes<LANES>>,
    scale_b: [f64; LANES],
    y: Vec<Lanes<LANES>>,
    /// M y, the next sweep's mb.
    my: Vec<Lanes<LANES>>,
    /// The next sweep's scale_b: 1/‖y‖_M, or 1 after a restart.
    scale: [f64; LANES],
    /// yᵀ M y, and yᵀ mb (b without its scale).
    ymy: Lanes<LANES>,
    ymb: Lanes<LANES>,
    /// One lane's x, and K x.
    x: Vec<f64>,
    kx: Vec<f64>,
}

impl Iterates {
    fn new(n: usize) -> Self {
        let zero = Lanes::splat(0.0);
        Self {
            mb: vec![zero; n],
            scale_b: [0.0; LANES],
            y: vec![zero; n],
            my: vec![zero; n],
            scale: [0.0; LANES],
            ymy: zero,
            ymb: zero,
            x: vec![0.0; n],
            kx: vec![0.0; n],
        }
    }

    /// Gives every idle lane the next job from `jobs`, starting from b = `start`.
    fn take_jobs(
        &mut self,
        lanes: &mut [Option<LaneJob>; LANES],
        jobs: &[Node],
        next: &AtomicUsize,
        start: &[f64],
    ) {
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.is_some() {
                continue;
            }
            let Some(node) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) else {
                continue;
            };
            for (r, &v) in self.mb.iter_mut().zip(start) {
                r[l] = v;
            }
            self.scale_b[l] = 1.0;
            *lane = Some(LaneJob {
                index: node.ca,
                a: node.a,
                b: node.b,
                shift: middle(node.a, node.b),
                rho_prev: f64::NAN,
                passes: 0,
                failed_checks: 0,
            });
        }
    }

    /// y = (K − σ_l M)⁻¹ b in every lane with `ws` factorised at the shifts,
    /// My, and the products yᵀMy and yᵀb.
    fn inverse_iteration(&mut self, ws: &LaneFactor, m: &SkylineMatrix<f64>) {
        let scale_b = Lanes(self.scale_b);
        for (yi, bi) in self.y.iter_mut().zip(&self.mb) {
            *yi = *bi * scale_b;
        }
        ws.solve_in_place(&mut self.y);
        m.mul_lanes_into(&self.y, &mut self.my);
        let (mut ymy, mut ymb) = (Lanes::splat(0.0), Lanes::splat(0.0));
        for ((&yi, &mi), &bi) in self.y.iter().zip(&self.my).zip(&self.mb) {
            ymy += yi * mi;
            ymb += yi * bi;
        }
        (self.ymy, self.ymb) = (ymy, ymb);
        self.scale = [0.0; LANES];
    }

    /// M y becomes the next right-hand side.
    fn next_right_hand_sides(&mut self) {
        std::mem::swap(&mut self.mb, &mut self.my);
        self.scale_b = self.scale;
    }
}

/// A lane's estimated residual ‖Kx − ρMx‖ (exact solves assumed), the
/// estimated rounding level ‖w ∘ x‖ of Kx − ρMx, and the tolerances.
struct Estimate {
    residual: f64,
    noise: f64,
    tol: Tolerances,
}

impl Estimate {
    /// Worth confirming on the true residual: ρ settled, and the estimate at
    /// the accepted level.
    fn settled(&self, change: f64) -> bool {
        change <= self.tol.change && self.residual <= BACKWARD_ULPS * f64::EPSILON * self.noise
    }
}

/// M-orthonormal Ritz vectors of a block step and their values, ascending.
struct Ritz {
    xs: Vec<Vec<f64>>,
    thetas: Vec<f64>,
}

/// Thresholds on ρ at the rounding level of the data, for x M-normalised:
/// with w = |K|·1 + |ρ| |M|·1 (row sums), |x|ᵀ(|K| + |ρ||M|)|x| ≤ Σ wᵢ xᵢ² =
/// `quad`. `change` bounds ρ's change between iterates, `slack` how far
/// outside its Sturm interval rounding may put it.
struct Tolerances {
    change: f64,
    slack: f64,
}

fn tolerances(rho: f64, quad: f64) -> Tolerances {
    let slack = EIG_NOISE_ULPS * f64::EPSILON * quad;
    Tolerances {
        change: (EIG_REL_TOL * rho.abs()).max(slack),
        slack,
    }
}

/// The acceptance level of the backward error.
fn small_backward_error(eta: f64) -> bool {
    eta <= BACKWARD_ULPS * f64::EPSILON
}

/// ρ in the Sturm interval [a, b], up to rounding.
fn inside(rho: f64, a: f64, b: f64, slack: f64) -> bool {
    a - slack <= rho && rho <= b + slack
}

/// A single that did not converge in its passes: its index, isolating
/// interval, last Rayleigh quotient and true backward error.
struct Stall {
    index: usize,
    a: f64,
    b: f64,
    rho: f64,
    eta: f64,
}

/// What a pass leaves a lane with.
enum Step {
    Pending,
    Done(usize, EigenPair),
    Stalled(Stall),
}

/// An accepted pair by its index, with the solve it came from (a single's
/// index, a cluster's first): pairs of one solve are orthogonal by
/// construction, those of two near ones are not.
struct Solved {
    group: usize,
    pair: EigenPair,
}

type Found = BTreeMap<usize, Solved>;

/// Intervals to solve again as clusters: (a − w, b + w), w = NEAR_REL_GAP·|λ|,
/// around each stall and around each two consecutive eigenvalues of different
/// solves closer than NEAR_REL_GAP; overlapping ones merged.
fn near_neighbourhoods(found: &Found, stalls: &[Stall]) -> Vec<(f64, f64)> {
    let widen = |a: f64, b: f64| {
        let w = NEAR_REL_GAP * a.abs().max(b.abs());
        (a - w, b + w)
    };
    let mut out: Vec<(f64, f64)> = stalls.iter().map(|s| widen(s.a, s.b)).collect();
    for ((&i, p), (&j, q)) in found.iter().zip(found.iter().skip(1)) {
        let (lp, lq) = (p.pair.lambda, q.pair.lambda);
        let near = lq - lp <= NEAR_REL_GAP * lp.abs().max(lq.abs());
        if j == i + 1 && p.group != q.group && near {
            out.push(widen(lp.min(lq), lp.max(lq)));
        }
    }
    merge_overlapping(out)
}

/// The union of intervals, as disjoint intervals in ascending order.
fn merge_overlapping(mut intervals: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    intervals.sort_by(|p, q| p.0.total_cmp(&q.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, b) in intervals {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// K − σ_l M factorised at one shift per lane.
type LaneFactor = LdlFactor<Lanes<LANES>>;

struct Solver<'a> {
    k: &'a SkylineMatrix<f64>,
    m: &'a SkylineMatrix<f64>,
    n: usize,
    /// Row sums of |K| and |M|, for rounding-level estimates (made on first use).
    row_sums: OnceLock<(Vec<f64>, Vec<f64>)>,
    /// Factor storage reused across shifts and threads.
    pool: Mutex<Vec<LdlFactor<f64>>>,
    lane_pool: Mutex<Vec<LaneFactor>>,
    /// Σ|K_ii| / Σ|M_ii|, the scale of the spectrum.
    typical: f64,
    /// Intervals narrower than this are never split.
    width_floor: f64,
    /// Eigenvalues with index >= limit are not wanted.
    limit: usize,
    control: SolveControl<'a>,
}

fn take<W>(pool: &Mutex<Vec<W>>) -> Option<W> {
    pool.lock().unwrap_or_else(|e| e.into_inner()).pop()
}

fn give<W>(pool: &Mutex<Vec<W>>, w: W) {
    pool.lock().unwrap_or_else(|e| e.into_inner()).push(w);
}

impl<'a> Solver<'a> {
    fn new(
        k: &'a SkylineMatrix<f64>,
        m: &'a SkylineMatrix<f64>,
        control: SolveControl<'a>,
    ) -> Result<Self, LinalgError> {
        check_same_profile(k.first_rows(), m.first_rows())?;
        let n = k.n();
        let ksum: f64 = (0..n).map(|j| k.diag(j).abs()).sum();
        let msum: f64 = (0..n).map(|j| m.diag(j).abs()).sum();
        let ratio = ksum / msum;
        let typical = if ratio.is_finite() && ratio > 0.0 {
            ratio
        } else {
            1.0
        };
        Ok(Self {
            k,
            m,
            n,
            row_sums: OnceLock::new(),
            pool: Mutex::new(Vec::new()),
            lane_pool: Mutex::new(Vec::new()),
            typical,
            width_floor: 0.0,
            limit: usize::MAX,
            control,
        })
    }

    /// Row sums of |K| and of |M|.
    fn row_sums(&self) -> (&[f64], &[f64]) {
        let (rk, rm) = self.row_sums.get_or_init(|| {
            let ones = vec![1.0; self.n];
            let mut rk = vec![0.0; self.n];
            let mut rm = vec![0.0; self.n];
            self.k.abs_mul_vec_into(&ones, &mut rk);
            self.m.abs_mul_vec_into(&ones, &mut rm);
            (rk, rm)
        });
        (rk, rm)
    }

    fn with_workspace<R>(&self, f: impl FnOnce(&mut LdlFactor<f64>) -> R) -> R {
        let mut ws = take(&self.pool).unwrap_or_else(|| LdlFactor::workspace(self.k));
        let r = f(&mut ws);
        give(&self.pool, ws);
        r
    }

    fn with_lanes<R>(&self, f: impl FnOnce(&mut LaneFactor) -> R) -> R {
        let mut ws = take(&self.lane_pool).unwrap_or_else(|| LaneFactor::workspace(self.k));
        let r = f(&mut ws);
        give(&self.lane_pool, ws);
        r
    }

    fn nudge_step(&self, sigma: f64) -> f64 {
        NUDGE_REL * sigma.abs().max(1e-6 * self.typical)
    }

    /// Factorises K − σM into `ws`, nudging σ down on a zero or non-finite
    /// pivot; returns the σ actually used.
    fn factor_at(&self, ws: &mut LdlFactor<f64>, sigma: f64) -> Result<f64, LinalgError> {
        let mut s = sigma;
        let mut step = self.nudge_step(sigma);
        let mut tries = 0;
        loop {
            match ws.refactor_combination_unchecked(&[(1.0, self.k), (-s, self.m)]) {
                Ok(()) => return Ok(s),
                Err(e @ (LinalgError::ZeroPivot { .. } | LinalgError::NonFinite { .. })) => {
                    tries += 1;
                    if tries >= NUDGE_TRIES {
                        return Err(e);
                    }
                    s = sigma - step;
                    step *= 16.0;
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// Factorises K − shifts[l] M in every lane, nudging the shifts of active
    /// lanes that hit a zero or non-finite pivot (inactive lanes are ignored).
    fn factor_lanes(
        &self,
        ws: &mut LaneFactor,
        shifts: &mut [f64; LANES],
        active: &[bool; LANES],
    ) -> Result<(), LinalgError> {
        let wanted = *shifts;
        let mut step: [f64; LANES] = std::array::from_fn(|l| self.nudge_step(wanted[l]));
        for attempt in 1.. {
            let errors = ws.factor_shifts(self.k, self.m, shifts);
            let mut retry = false;
            for l in 0..LANES {
                if let (true, Some(e)) = (active[l], &errors[l]) {
                    if attempt >= NUDGE_TRIES {
                        return Err(e.clone());
                    }
                    shifts[l] = wanted[l] - step[l];
                    step[l] *= 16.0;
                    retry = true;
                }
            }
            if !retry {
                break;
            }
        }
        Ok(())
    }

    /// A shift with no eigenvalue below it, and its count (zero): 0 for K
    /// positive semi-definite, unless rounding makes some eigenvalue slightly
    /// negative.
    fn lower_bound(&self) -> Result<(f64, usize), LinalgError> {
        let (mut lo, mut c_lo) = self.count(0.0)?;
        let mut step = self.typical * 1e-6;
        while c_lo > 0 {
            if step.is_nan() || step >= f64::MAX / 16.0 {
                return Err(LinalgError::NotConverged {
                    lambda: -step,
                    residual: f64::NAN,
                });
            }
            (lo, c_lo) = self.count(-step)?;
            step *= 16.0;
        }
        Ok((lo, c_lo))
    }

    /// A shift above `lo` with at least `count` eigenvalues below it, and its
    /// count: the smallest K_ii / M_ii bounds λ_min from above; grown from there.
    fn upper_bound(&self, count: usize, lo: f64) -> Result<(f64, usize), LinalgError> {
        let (k, m) = (self.k, self.m);
        let mut hi = (0..self.n)
            .filter(|&j| m.diag(j) > 0.0)
            .map(|j| k.diag(j) / m.diag(j))
            .filter(|r| *r > 0.0 && r.is_finite())
            .fold(f64::INFINITY, f64::min);
        if !hi.is_finite() {
            hi = self.typical;
        }
        hi = hi.max(lo.abs() * 2.0);
        let mut c_hi;
        let mut steps = 0;
        loop {
            self.control.check()?;
            (hi, c_hi) = self.count(hi)?;
            if c_hi >= count {
                return Ok((hi, c_hi));
            }
            steps += 1;
            if steps > 80 || hi.is_nan() || hi >= f64::MAX / 64.0 {
                return Err(LinalgError::TooFewEigenvalues {
                    requested: count,
                    found: c_hi,
                });
            }
            // Extrapolate as if λ grew like the square of its index (a string),
            // between a doubling and a factor 64.
            let guess = if c_hi == 0 {
                4.0
            } else {
                1.1 * (count as f64 / c_hi as f64).powi(2)
            };
            hi *= guess.clamp(2.0, 64.0);
        }
    }

    /// (σ used, number of eigenvalues below it).
    fn count(&self, sigma: f64) -> Result<(f64, usize), LinalgError> {
        self.with_workspace(|ws| {
            let s = self.factor_at(ws, sigma)?;
            Ok((s, ws.negative_pivots()))
        })
    }

    /// Sturm counts at up to LANES shifts in one sweep.
    fn count_lanes(&self, sigmas: &[f64]) -> Result<Vec<(f64, usize)>, LinalgError> {
        self.with_lanes(|ws| {
            let mut shifts = [sigmas[0]; LANES];
            let mut active = [false; LANES];
            for (l, &s) in sigmas.iter().enumerate() {
                shifts[l] = s;
                active[l] = true;
            }
            self.factor_lanes(ws, &mut shifts, &active)?;
            let neg = ws.negative_pivots();
            Ok((0..sigmas.len()).map(|l| (shifts[l], neg[l])).collect())
        })
    }

    /// Isolates, then refines, the eigenpairs of `root`, ascending; near
    /// pairs and stalled singles are solved again as clusters, and a stall
    /// that remains is an error with its true backward error.
    fn solve(&self, root: Node) -> Result<Vec<EigenPair>, LinalgError> {
        let (singles, clusters) = self.isolate(root)?;
        let (mut found, mut stalls) = self.refine(&singles, &clusters)?;
        let wanted = root.ca..root.cb.min(self.limit);
        let again = near_neighbourhoods(&found, &stalls);
        self.solve_again(&mut found, &mut stalls, &again, &wanted)?;
        if let Some(s) = stalls.first() {
            return Err(LinalgError::NotConverged {
                lambda: s.rho,
                residual: s.eta,
            });
        }
        Ok(found.into_values().map(|s| s.pair).collect())
    }

    /// Singles in lanes and clusters in blocks, concurrently: the accepted
    /// pairs by index, and the singles that stalled.
    fn refine(
        &self,
        singles: &[Node],
        clusters: &[Node],
    ) -> Result<(Found, Vec<Stall>), LinalgError> {
        let workers = singles
            .len()
            .div_ceil(LANES)
            .min(rayon::current_num_threads().max(1));
        let next = AtomicUsize::new(0);
        let (from_singles, from_clusters) = rayon::join(
            || {
                (0..workers)
                    .into_par_iter()
                    .map(|_| self.refine_worker(singles, &next))
                    .collect::<Result<Vec<_>, _>>()
            },
            || {
                clusters
                    .par_iter()
                    .map(|c| {
                        self.with_workspace(|ws| self.cluster(ws, c))
                            .map(|p| (c.ca, p))
                    })
                    .collect::<Result<Vec<_>, _>>()
            },
        );
        let mut found = Found::new();
        let mut stalls = Vec::new();
        for (done, stalled) in from_singles? {
            for (index, pair) in done {
                found.insert(index, Solved { group: index, pair });
            }
            stalls.extend(stalled);
        }
        for (first, pairs) in from_clusters? {
            insert_cluster(&mut found, first, pairs, &(first..usize::MAX));
        }
        Ok((found, stalls))
    }

    /// Solves each interval of `again` as one cluster (its Sturm counts give
    /// the indices) in place of what was found there, and drops the stalls it
    /// covers; only indices in `wanted` are kept.
    fn solve_again(
        &self,
        found: &mut Found,
        stalls: &mut Vec<Stall>,
        again: &[(f64, f64)],
        wanted: &Range<usize>,
    ) -> Result<(), LinalgError> {
        for &(a, b) in again {
            self.control.check()?;
            let counted = self.count_lanes(&[a, b])?;
            let ((a, ca), (b, cb)) = (counted[0], counted[1]);
            if cb <= ca {
                continue;
            }
            let node = Node {
                a,
                ca,
                b,
                cb,
                depth: 0,
            };
            let pairs = self.with_workspace(|ws| self.cluster(ws, &node))?;
            found.retain(|i, _| !(ca..cb).contains(i));
            stalls.retain(|s| !(ca..cb).contains(&s.index));
            insert_cluster(found, ca, pairs, wanted);
        }
        Ok(())
    }

    /// Splits `root` on Sturm counts, a level at a time with the counts of a
    /// level batched into lanes, until each piece holds one eigenvalue or is a
    /// cluster too narrow to split. Returns (single pieces, clusters).
    fn isolate(&self, root: Node) -> Result<(Vec<Node>, Vec<Node>), LinalgError> {
        let mut singles = Vec::new();
        let mut clusters = Vec::new();
        let mut level = vec![root];
        while !level.is_empty() {
            self.control.check()?;
            let mut splits: Vec<(Node, f64)> = Vec::new();
            for node in level.drain(..) {
                if node.cb <= node.ca || node.ca >= self.limit {
                    continue;
                }
                if node.cb - node.ca == 1 {
                    singles.push(node);
                    continue;
                }
                let (a, b) = (node.a, node.b);
                let too_narrow = b - a <= NEAR_REL_GAP * a.abs().max(b.abs())
                    || b - a <= self.width_floor
                    || node.depth >= MAX_DEPTH;
                match split_point(a, b) {
                    Some(s) if !too_narrow => splits.push((node, s)),
                    _ => clusters.push(node),
                }
            }
            let sigmas: Vec<f64> = splits.iter().map(|&(_, s)| s).collect();
            let counted: Vec<Vec<(f64, usize)>> = sigmas
                .par_chunks(LANES)
                .map(|chunk| self.count_lanes(chunk))
                .collect::<Result<_, _>>()?;
            for ((node, _), (s, cs)) in splits.into_iter().zip(counted.into_iter().flatten()) {
                if !(node.a < s && s < node.b) {
                    clusters.push(node);
                    continue;
                }
                let cs = cs.clamp(node.ca, node.cb);
                let depth = node.depth + 1;
                level.push(Node {
                    b: s,
                    cb: cs,
                    depth,
                    ..node
                });
                level.push(Node {
                    a: s,
                    ca: cs,
                    depth,
                    ..node
                });
            }
        }
        Ok((singles, clusters))
    }

    /// Refines isolated eigenvalues taken from `jobs` (shared through `next`),
    /// LANES at a time: per sweep each lane factorises at its own shift — the
    /// Rayleigh quotient while it stays inside the lane's isolating interval,
    /// which the Sturm count of each factorisation narrows, else the middle of
    /// that interval — and does one inverse-iteration solve. A lane whose mode
    /// has converged, or stalled, takes the next job.
    fn refine_worker(&self, jobs: &[Node], next: &AtomicUsize) -> Result<SinglesOut, LinalgError> {
        // Every mode starts from b = M x₀ for one random x₀ (M weights it
        // towards the low modes); the lanes' own shifts tell the modes apart.
        let start = &self.m.mul_vec(&start_vector(self.n, 0x5EED));
        self.with_lanes(|ws| {
            let mut it = Iterates::new(self.n);
            let mut lanes: [Option<LaneJob>; LANES] = std::array::from_fn(|_| None);
            let (mut done, mut stalls) = (Vec::new(), Vec::new());
            loop {
                self.control.check()?;
                it.take_jobs(&mut lanes, jobs, next, start);
                let Some((mut shifts, active)) = lane_shifts(&lanes) else {
                    break;
                };
                self.factor_lanes(ws, &mut shifts, &active)?;
                narrow_lanes(&mut lanes, &shifts, &ws.negative_pivots());
                it.inverse_iteration(ws, self.m);
                for (l, lane) in lanes.iter_mut().enumerate() {
                    let Some(job) = lane else {
                        continue;
                    };
                    match self.advance(job, l, &mut it) {
                        Step::Pending => continue,
                        Step::Done(index, pair) => done.push((index, pair)),
                        Step::Stalled(stall) => stalls.push(stall),
                    }
                    *lane = None;
                }
                it.next_right_hand_sides();
            }
            Ok((done, stalls))
        })
    }

    /// One pass of the mode in lane `l` after its solve: the Rayleigh quotient,
    /// the convergence test, and the next shift.
    fn advance(&self, job: &mut LaneJob, l: usize, it: &mut Iterates) -> Step {
        job.passes += 1;
        let ymy = it.ymy[l];
        if !(ymy > 0.0 && ymy.is_finite()) {
            if job.passes >= MAX_PASSES {
                return Step::Stalled(job.stall(job.shift, f64::NAN));
            }
            self.restart(job, l, it);
            return Step::Pending;
        }
        // ρ(y) = σ + yᵀb / yᵀMy since (K − σM) y = b.
        let delta = it.ymb[l] * it.scale_b[l] / ymy;
        let rho = job.shift + delta;
        it.scale[l] = 1.0 / ymy.sqrt();
        let change = (rho - job.rho_prev).abs();
        job.rho_prev = rho;
        if change <= PREFILTER_REL * rho.abs() || job.passes >= PREFILTER_PASSES {
            if let Some(step) = self.converged(job, l, it, delta, rho, change) {
                return step;
            }
        }
        // Rayleigh quotient inside the isolating interval, else bisect.
        job.shift = if job.a < rho && rho < job.b {
            rho
        } else {
            middle(job.a, job.b)
        };
        Step::Pending
    }

    /// A degenerate iterate in lane `l`: restarts it from another random vector.
    fn restart(&self, job: &mut LaneJob, l: usize, it: &mut Iterates) {
        let seed = (job.index as u64) ^ ((job.passes as u64) << 40);
        self.m.mul_vec_into(&start_vector(self.n, seed), &mut it.x);
        for (r, &v) in it.my.iter_mut().zip(&it.x) {
            r[l] = v;
        }
        it.scale[l] = 1.0;
        job.shift = middle(job.a, job.b);
        job.rho_prev = f64::NAN;
    }

    /// Convergence of lane `l` at ρ (its eigenvalue changed by `change`): once
    /// the estimate has settled, the true backward error must be small and ρ
    /// inside the lane's Sturm interval. A stall once the passes are spent or
    /// the settled iterate keeps failing.
    fn converged(
        &self,
        job: &mut LaneJob,
        l: usize,
        it: &mut Iterates,
        delta: f64,
        rho: f64,
        change: f64,
    ) -> Option<Step> {
        let estimate = self.estimated_residual(it, l, delta, rho);
        let settled = estimate.settled(change);
        let last = job.passes >= MAX_PASSES;
        if !(settled || last) {
            return None;
        }
        // Confirm with the true residual (the estimate assumes exact solves).
        let eta = self.true_backward_error(it, l, rho);
        if settled && small_backward_error(eta) && inside(rho, job.a, job.b, estimate.tol.slack) {
            let vector = if self.control.vectors {
                let mut vector = it.x.clone();
                fix_sign(&mut vector);
                vector
            } else {
                Vec::new()
            };
            return Some(Step::Done(
                job.index,
                EigenPair {
                    lambda: rho,
                    vector,
                },
            ));
        }
        job.failed_checks += usize::from(settled);
        (last || job.failed_checks >= STALL_CHECKS).then(|| Step::Stalled(job.stall(rho, eta)))
    }

    /// ‖Kx − ρMx‖ for lane `l`'s x = y/‖y‖_M, from Kx − ρMx = (b − δ My)/‖y‖_M
    /// (exact solves), its rounding level ‖w ∘ x‖ and the tolerances.
    fn estimated_residual(&self, it: &Iterates, l: usize, delta: f64, rho: f64) -> Estimate {
        let (row_k, row_m) = self.row_sums();
        let (sb, sy) = (it.scale_b[l], it.scale[l]);
        let (mut res2, mut quad, mut noise2) = (0.0, 0.0, 0.0);
        for (((yi, mi), bi), (&wk, &wm)) in
            it.y.iter()
                .zip(&it.my)
                .zip(&it.mb)
                .zip(row_k.iter().zip(row_m))
        {
            let xv = yi[l] * sy;
            let r = (bi[l] * sb - delta * mi[l]) * sy;
            let wx = (wk + rho.abs() * wm) * xv;
            res2 += r * r;
            quad += wx * xv;
            noise2 += wx * wx;
        }
        Estimate {
            residual: res2.sqrt(),
            noise: noise2.sqrt(),
            tol: tolerances(rho, quad),
        }
    }

    /// The backward error of lane `l`'s x = y/‖y‖_M at ρ, x left in `it.x`.
    fn true_backward_error(&self, it: &mut Iterates, l: usize, rho: f64) -> f64 {
        let sy = it.scale[l];
        for (xi, yi) in it.x.iter_mut().zip(&it.y) {
            *xi = yi[l] * sy;
        }
        self.k.mul_vec_into(&it.x, &mut it.kx);
        let mx: Vec<f64> = it.my.iter().map(|v| v[l] * sy).collect();
        self.backward_error(&it.x, &it.kx, &mx, rho)
    }

    /// η = ‖Kx − ρMx‖ / ‖(|K| + |ρ||M|)|x|‖ for x with K x and M x given:
    /// the residual in units of the rounding level of computing it.
    fn backward_error(&self, x: &[f64], kx: &[f64], mx: &[f64], rho: f64) -> f64 {
        let (mut akx, mut amx) = (vec![0.0; self.n], vec![0.0; self.n]);
        self.k.abs_mul_vec_into(x, &mut akx);
        self.m.abs_mul_vec_into(x, &mut amx);
        let (mut r2, mut w2) = (0.0, 0.0);
        for i in 0..self.n {
            let r = kx[i] - rho * mx[i];
            let w = akx[i] + rho.abs() * amx[i];
            r2 += r * r;
            w2 += w * w;
        }
        if r2 == 0.0 {
            0.0
        } else {
            (r2 / w2).sqrt()
        }
    }

    /// The eigenvalues of `node`, all in its narrow [a, b) (one, for a stalled
    /// single's neighbourhood): block inverse
    /// iteration at a shift separated from every eigenvalue, M-orthonormal-
    /// isation and Rayleigh–Ritz, until every Ritz pair is accepted; else an
    /// error with the smallest worst backward error reached.
    fn cluster(&self, ws: &mut LdlFactor<f64>, node: &Node) -> Result<Vec<EigenPair>, LinalgError> {
        let (index, c) = (node.ca, node.cb - node.ca);
        let sigma = self.separated_shift(node)?;
        self.factor_at(ws, sigma)?;
        let mut xs: Vec<Vec<f64>> = (0..c)
            .map(|i| start_vector(self.n, (index + i) as u64))
            .collect();
        let mut theta_prev = vec![f64::NAN; c];
        let mut best = f64::INFINITY;
        for iteration in 0..MAX_BLOCK_ITERATIONS {
            self.control.check()?;
            let ritz = self.ritz_step(ws, &xs, (index + iteration * c) as u64);
            let mut done = true;
            let mut worst = 0.0f64;
            for (i, &prev) in theta_prev.iter().enumerate() {
                let (accepted, eta) = self.ritz_check(&ritz, i, prev, node);
                done &= accepted;
                worst = worst.max(eta);
            }
            best = best.min(worst);
            if done {
                return Ok(signed_pairs(ritz, self.control.vectors));
            }
            (xs, theta_prev) = (ritz.xs, ritz.thetas);
        }
        Err(LinalgError::NotConverged {
            lambda: middle(node.a, node.b),
            residual: best,
        })
    }

    /// The shift for the cluster `node` = [a, b): a − δ/8 for the largest δ
    /// tried with no other eigenvalue in [a − δ, a) or [b, b + δ), so that the
    /// cluster is at least 7 times nearer than any other eigenvalue (block
    /// inverse iteration converges fast) and the factorisation stays far from
    /// singular; the middle of [a, b) if no δ well above b − a qualifies.
    fn separated_shift(&self, node: &Node) -> Result<f64, LinalgError> {
        let (a, b) = (node.a, node.b);
        let mut delta = SEPARATION_REL * a.abs().max(b.abs());
        for _ in 0..SEPARATION_TRIES {
            if delta.is_nan() || delta <= 4.0 * (b - a) {
                break;
            }
            let counted = self.count_lanes(&[a - delta, b + delta])?;
            if counted[0].1 == node.ca && counted[1].1 == node.cb {
                return Ok(a - delta / 8.0);
            }
            delta /= 8.0;
        }
        Ok(middle(a, b))
    }

    /// One block step from `xs`: y = (K − σM)⁻¹ M x with `ws` factorised at σ,
    /// M-orthonormalised, then the Ritz pairs of K in their span, ascending.
    fn ritz_step(&self, ws: &LdlFactor<f64>, xs: &[Vec<f64>], seed: u64) -> Ritz {
        let (k, m) = (self.k, self.m);
        let c = xs.len();
        let mut ys: Vec<Vec<f64>> = xs
            .iter()
            .map(|x| {
                let mut y = m.mul_vec(x);
                ws.solve_in_place(&mut y);
                y
            })
            .collect();
        m_orthonormalise(m, &mut ys, seed);
        let kys: Vec<Vec<f64>> = ys.iter().map(|y| k.mul_vec(y)).collect();
        let h = DMatrix::from_fn(c, c, |i, j| {
            0.5 * (dot(&ys[i], &kys[j]) + dot(&ys[j], &kys[i]))
        });
        let eig = SymmetricEigen::new(h);
        let mut order: Vec<usize> = (0..c).collect();
        order.sort_by(|&p, &q| eig.eigenvalues[p].total_cmp(&eig.eigenvalues[q]));
        Ritz {
            xs: order
                .iter()
                .map(|&col| combine_vectors(&ys, eig.eigenvectors.column(col).iter()))
                .collect(),
            thetas: order.iter().map(|&col| eig.eigenvalues[col]).collect(),
        }
    }

    /// Ritz pair `i`: whether it is accepted — θ settled since `prev`, its
    /// backward error (from K x and M x computed afresh) small, θ inside the
    /// cluster's Sturm interval — and that backward error.
    fn ritz_check(&self, ritz: &Ritz, i: usize, prev: f64, node: &Node) -> (bool, f64) {
        let (x, theta) = (&ritz.xs[i], ritz.thetas[i]);
        let (kx, mx) = (self.k.mul_vec(x), self.m.mul_vec(x));
        let eta = self.backward_error(x, &kx, &mx, theta);
        let tol = tolerances(theta, self.quad(x, theta));
        let accepted = (theta - prev).abs() <= tol.change
            && small_backward_error(eta)
            && inside(theta, node.a, node.b, tol.slack);
        (accepted, eta)
    }

    /// Σ wᵢ xᵢ² with w = |K|·1 + |ρ| |M|·1, a bound on |x|ᵀ(|K| + |ρ||M|)|x|.
    fn quad(&self, x: &[f64], rho: f64) -> f64 {
        let (row_k, row_m) = self.row_sums();
        x.iter()
            .zip(row_k.iter().zip(row_m))
            .map(|(&xi, (&wk, &wm))| (wk + rho.abs() * wm) * xi * xi)
            .sum()
    }
}

/// Pairs accepted by the lanes of one worker, and its stalls.
type SinglesOut = (Vec<(usize, EigenPair)>, Vec<Stall>);

/// The Ritz pairs as eigenpairs, each with its sign fixed (or without
/// their vectors when `vectors` is false).
fn signed_pairs(ritz: Ritz, vectors: bool) -> Vec<EigenPair> {
    ritz.xs
        .into_iter()
        .zip(ritz.thetas)
        .map(|(mut vector, lambda)| {
            if vectors {
                fix_sign(&mut vector);
            } else {
                vector = Vec::new();
            }
            EigenPair { lambda, vector }
        })
        .collect()
}

/// Enters a cluster's pairs, numbered from `first`, those in `wanted` only.
fn insert_cluster(found: &mut Found, first: usize, pairs: Vec<EigenPair>, wanted: &Range<usize>) {
    for (index, pair) in (first..).zip(pairs) {
        if wanted.contains(&index) {
            found.insert(index, Solved { group: first, pair });
        }
    }
}

/// Σ_i q_i v_i.
fn combine_vectors<'a>(vs: &[Vec<f64>], q: impl Iterator<Item = &'a f64>) -> Vec<f64> {
    let mut out = vec![0.0; vs.first().map_or(0, Vec::len)];
    for (v, &qi) in vs.iter().zip(q) {
        for (o, &vi) in out.iter_mut().zip(v) {
            *o += qi * vi;
        }
    }
    out
}

/// Modified Gram–Schmidt (twice) in the M inner product; a vector that
/// collapses is replaced by a fresh random one. Returns the M vᵢ.
fn m_orthonormalise(m: &SkylineMatrix<f64>, vs: &mut [Vec<f64>], seed: u64) -> Vec<Vec<f64>> {
    let n = m.n();
    let mut mvs: Vec<Vec<f64>> = Vec::with_capacity(vs.len());
    for j in 0..vs.len() {
        let (done, rest) = vs.split_at_mut(j);
        let v = &mut rest[0];
        let mut mv = Vec::new();
        for attempt in 0..4u64 {
            if attempt > 0 {
                *v = start_vector(n, seed ^ (0xA5A5_0000 + 131 * j as u64 + attempt));
            }
            mv = m.mul_vec(v);
            let before = dot(v, &mv).max(0.0).sqrt();
            for _pass in 0..2 {
                for (u, mu) in done.iter().zip(&mvs) {
                    let c = dot(mu, v);
                    for ((vi, mvi), (&ui, &mui)) in
                        v.iter_mut().zip(mv.iter_mut()).zip(u.iter().zip(mu))
                    {
                        *vi -= c * ui;
                        *mvi -= c * mui;
                    }
                }
            }
            let after = dot(v, &mv).max(0.0).sqrt();
            if after > 1e-8 * before && after > 0.0 && after.is_finite() {
                let s = 1.0 / after;
                v.iter_mut().for_each(|x| *x *= s);
                mv.iter_mut().for_each(|x| *x *= s);
                break;
            }
        }
        mvs.push(mv);
    }
    mvs
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    use crate::linalg::splitmix::SplitMix64 as Rng;

    fn norm(a: &[f64]) -> f64 {
        dot(a, a).sqrt()
    }

    const MASS: f64 = 0.987;
    const EI: f64 = 16.0;
    const TENSION: f64 = 17280.0;

    /// Extra DOFs hung on one conductor node, numbered right after it.
    enum Extra {
        /// `count` DOFs with random SPD stiffness coupling them to the node
        /// and a random SPD mass block.
        Damper {
            node: usize,
            count: usize,
            seed: u64,
        },
        /// One massless DOF joined by springs to `node` and to a node three
        /// further on, and to the ground.
        Massless { node: usize },
    }

    /// Clamped–clamped tensioned Hermite beam, `elements` of length `l`.
    fn beam(
        elements: usize,
        l: f64,
        extra: Option<Extra>,
    ) -> (SkylineMatrix<f64>, SkylineMatrix<f64>) {
        let dofs = BeamDofs::new(elements, extra.as_ref());
        let profile = dofs.profile(elements, extra.as_ref());
        let mut k = SkylineMatrix::from_profile(profile.clone()).unwrap();
        let mut m = SkylineMatrix::from_profile(profile).unwrap();
        add_beam_elements(&mut k, &mut m, &dofs, elements, l);
        match extra {
            Some(Extra::Damper { node, count, seed }) => {
                add_damper_block(&mut k, &mut m, &dofs, node, count, seed)
            }
            Some(Extra::Massless { node }) => add_massless_springs(&mut k, &dofs, node),
            None => {}
        }
        (k, m)
    }

    /// DOF numbers: interior nodes get (w, θ); extras follow their node.
    struct BeamDofs {
        node: Vec<[Option<usize>; 2]>,
        extras: Vec<usize>,
        n: usize,
    }

    impl BeamDofs {
        fn new(elements: usize, extra: Option<&Extra>) -> Self {
            let mut node: Vec<[Option<usize>; 2]> = vec![[None, None]; elements + 1];
            let mut extras: Vec<usize> = Vec::new();
            let mut next = 0;
            for (p, d) in node.iter_mut().enumerate() {
                if p == 0 || p == elements {
                    continue;
                }
                *d = [Some(next), Some(next + 1)];
                next += 2;
                let hang = match extra {
                    Some(&Extra::Damper { node, count, .. }) if node == p => count,
                    Some(&Extra::Massless { node }) if node == p => 1,
                    _ => 0,
                };
                for _ in 0..hang {
                    extras.push(next);
                    next += 1;
                }
            }
            Self {
                node,
                extras,
                n: next,
            }
        }

        fn element(&self, e: usize) -> [Option<usize>; 4] {
            let d = &self.node;
            [d[e][0], d[e][1], d[e + 1][0], d[e + 1][1]]
        }

        /// (w, θ) of `node` and then the extras.
        fn damper_group(&self, node: usize) -> Vec<usize> {
            let mut g = vec![self.node[node][0].unwrap(), self.node[node][1].unwrap()];
            g.extend(&self.extras);
            g
        }

        /// The node three further on that a massless DOF at `node` is tied to.
        fn far_end(&self, node: usize) -> usize {
            self.node[node + 3][0].unwrap()
        }

        fn profile(&self, elements: usize, extra: Option<&Extra>) -> Vec<usize> {
            let mut groups: Vec<Vec<usize>> = (0..elements)
                .map(|e| self.element(e).iter().flatten().copied().collect())
                .collect();
            match extra {
                Some(&Extra::Damper { node, .. }) => groups.push(self.damper_group(node)),
                Some(&Extra::Massless { node }) => groups.push(vec![
                    self.node[node][0].unwrap(),
                    self.extras[0],
                    self.far_end(node),
                ]),
                None => {}
            }
            super::super::skyline::profile_from_elements(
                self.n,
                groups.iter().map(|g| g.as_slice()),
            )
        }
    }

    /// Bending and tension stiffness and consistent mass of every element.
    fn add_beam_elements(
        k: &mut SkylineMatrix<f64>,
        m: &mut SkylineMatrix<f64>,
        dofs: &BeamDofs,
        elements: usize,
        l: f64,
    ) {
        let (l2, l3) = (l * l, l * l * l);
        let kb = [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, 4.0 * l2, -6.0 * l, 2.0 * l2],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, 2.0 * l2, -6.0 * l, 4.0 * l2],
        ];
        let kg = [
            [36.0, 3.0 * l, -36.0, 3.0 * l],
            [3.0 * l, 4.0 * l2, -3.0 * l, -l2],
            [-36.0, -3.0 * l, 36.0, -3.0 * l],
            [3.0 * l, -l2, -3.0 * l, 4.0 * l2],
        ];
        let mc = [
            [156.0, 22.0 * l, 54.0, -13.0 * l],
            [22.0 * l, 4.0 * l2, 13.0 * l, -3.0 * l2],
            [54.0, 13.0 * l, 156.0, -22.0 * l],
            [-13.0 * l, -3.0 * l2, -22.0 * l, 4.0 * l2],
        ];
        for e in 0..elements {
            let d = dofs.element(e);
            for a in 0..4 {
                for b in a..4 {
                    if let (Some(i), Some(j)) = (d[a], d[b]) {
                        k.add(i, j, EI / l3 * kb[a][b] + TENSION / (30.0 * l) * kg[a][b]);
                        m.add(i, j, MASS * l / 420.0 * mc[a][b]);
                    }
                }
            }
        }
    }

    /// Random SPD stiffness coupling `count` extras to `node`, and a random
    /// SPD mass block on the extras.
    fn add_damper_block(
        k: &mut SkylineMatrix<f64>,
        m: &mut SkylineMatrix<f64>,
        dofs: &BeamDofs,
        node: usize,
        count: usize,
        seed: u64,
    ) {
        let mut rng = Rng(seed);
        let g = dofs.damper_group(node);
        let s = g.len();
        let spd = |rng: &mut Rng, size: usize, diag: f64| {
            let b = DMatrix::from_fn(size, size, |_, _| rng.uniform());
            &b * b.transpose() / size as f64 + DMatrix::identity(size, size) * diag
        };
        let kd = spd(&mut rng, s, 0.2) * 1e4;
        let md = spd(&mut rng, count, 0.5) * 0.5;
        for a in 0..s {
            for b in a..s {
                k.add(g[a], g[b], kd[(a, b)]);
            }
        }
        let extras = &dofs.extras;
        for a in 0..count {
            for b in a..count {
                m.add(extras[a], extras[b], md[(a, b)]);
            }
        }
    }

    /// Springs from `node` to the massless DOF, from it to the far node, and
    /// from it to the ground.
    fn add_massless_springs(k: &mut SkylineMatrix<f64>, dofs: &BeamDofs, node: usize) {
        let (w, x, far) = (
            dofs.node[node][0].unwrap(),
            dofs.extras[0],
            dofs.far_end(node),
        );
        for (p, q, ks) in [(w, x, 3e4), (x, far, 5e4)] {
            k.add(p, p, ks);
            k.add(q, q, ks);
            k.add(p, q, -ks);
        }
        k.add(x, x, 1e3);
    }

    fn dense(a: &SkylineMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(a.n(), a.n(), |i, j| a.get(i, j))
    }

    /// Dense reference through the Cholesky factor of M: ascending (λ, φ), φ M-normalised.
    fn dense_eigen(k: &SkylineMatrix<f64>, m: &SkylineMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
        let l = dense(m).cholesky().expect("M is SPD").l();
        let linv = l.clone().try_inverse().unwrap();
        let a = &linv * dense(k) * linv.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let eig = SymmetricEigen::new(a);
        let phi = linv.transpose() * &eig.eigenvectors;
        let mut order: Vec<usize> = (0..k.n()).collect();
        order.sort_by(|&p, &q| eig.eigenvalues[p].total_cmp(&eig.eigenvalues[q]));
        let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
        let vectors = DMatrix::from_fn(k.n(), k.n(), |r, c| phi[(r, order[c])]);
        (values, vectors)
    }

    /// Dense reference for singular M: μ = 1/λ from the Cholesky factor of K;
    /// only the finite λ (μ > 0), ascending.
    fn dense_finite_eigenvalues(k: &SkylineMatrix<f64>, m: &SkylineMatrix<f64>) -> Vec<f64> {
        let l = dense(k).cholesky().expect("K is SPD").l();
        let linv = l.clone().try_inverse().unwrap();
        let a = &linv * dense(m) * linv.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let mu = SymmetricEigen::new(a).eigenvalues;
        let top = mu.amax();
        let mut lambda: Vec<f64> = mu
            .iter()
            .filter(|&&x| x > 1e-12 * top)
            .map(|x| 1.0 / x)
            .collect();
        lambda.sort_by(f64::total_cmp);
        lambda
    }

    fn midpoint(values: &[f64], i: usize) -> f64 {
        0.5 * (values[i - 1] + values[i])
    }

    /// Checks values against `want`, M-orthonormality and residuals.
    fn check_pairs(
        k: &SkylineMatrix<f64>,
        m: &SkylineMatrix<f64>,
        pairs: &[EigenPair],
        want: &[f64],
    ) {
        assert_eq!(pairs.len(), want.len(), "number of eigenpairs");
        for (p, &w) in pairs.iter().zip(want) {
            assert!(
                (p.lambda - w).abs() <= 1e-10 * w.abs(),
                "λ = {} vs dense {w}: rel {:e}",
                p.lambda,
                (p.lambda - w).abs() / w.abs()
            );
        }
        for w in pairs.windows(2) {
            assert!(w[0].lambda <= w[1].lambda, "not ascending");
        }
        let mvs: Vec<Vec<f64>> = pairs.iter().map(|p| m.mul_vec(&p.vector)).collect();
        let mut worst_orth = 0.0f64;
        for (i, p) in pairs.iter().enumerate() {
            for (j, mv) in mvs.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                worst_orth = worst_orth.max((dot(&p.vector, mv) - want).abs());
            }
            let kx = k.mul_vec(&p.vector);
            let r: Vec<f64> = kx
                .iter()
                .zip(&mvs[i])
                .map(|(a, b)| a - p.lambda * b)
                .collect();
            let res = norm(&r) / norm(&kx);
            assert!(res < 1e-9, "residual {res:e} at λ = {}", p.lambda);
            let big = p.vector.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let first = p
                .vector
                .iter()
                .find(|x| x.abs() >= big * (1.0 - 1e-9))
                .unwrap();
            assert!(*first > 0.0, "sign convention");
        }
        assert!(worst_orth < 1e-10, "M-orthonormality off by {worst_orth:e}");
    }

    /// Simple eigenvalues: the vectors span the dense ones (|φᵀ M φ_dense| = 1).
    fn check_vectors_against_dense(
        m: &SkylineMatrix<f64>,
        pairs: &[EigenPair],
        dense_vectors: &DMatrix<f64>,
        first: usize,
    ) {
        for (i, p) in pairs.iter().enumerate() {
            let mv = m.mul_vec(&p.vector);
            let col = dense_vectors.column(first + i);
            let c: f64 = mv.iter().zip(col.iter()).map(|(a, b)| a * b).sum();
            assert!(
                (c.abs() - 1.0).abs() < 1e-8,
                "mode {i}: |φᵀMφ_dense| = {}",
                c.abs()
            );
        }
    }

    /// Eigenpairs number `first..last`, asked for between the midpoints of
    /// the dense eigenvalues around them, against the dense ones.
    fn check_interval_against_dense(
        k: &SkylineMatrix<f64>,
        m: &SkylineMatrix<f64>,
        first: usize,
        last: usize,
    ) {
        let (values, vectors) = dense_eigen(k, m);
        let pairs = eigenpairs_in_interval(k, m, midpoint(&values, first), midpoint(&values, last))
            .unwrap();
        check_pairs(k, m, &pairs, &values[first..last]);
        check_vectors_against_dense(m, &pairs, &vectors, first);
    }

    #[test]
    fn count_below_matches_dense_eigenvalue_count() {
        let (k, m) = beam(
            40,
            0.5,
            Some(Extra::Damper {
                node: 13,
                count: 3,
                seed: 7,
            }),
        );
        let (values, _) = dense_eigen(&k, &m);
        for i in [1usize, 5, 17, 40, 77] {
            let sigma = midpoint(&values, i);
            assert_eq!(count_below(&k, &m, sigma).unwrap(), i);
        }
        assert_eq!(count_below(&k, &m, 0.0).unwrap(), 0);
        assert_eq!(
            count_below(&k, &m, 2.0 * values[values.len() - 1]).unwrap(),
            k.n()
        );
        assert!(matches!(
            count_below(&k, &m, f64::NAN),
            Err(LinalgError::InvalidShift { .. })
        ));
    }

    #[test]
    fn interval_eigenpairs_match_dense_tensioned_beam() {
        let (k, m) = beam(150, 0.5, None);
        check_interval_against_dense(&k, &m, 10, 70);
    }

    #[test]
    fn interval_eigenpairs_match_dense_with_wider_profile_damper_block() {
        let (k, m) = beam(
            150,
            0.5,
            Some(Extra::Damper {
                node: 47,
                count: 5,
                seed: 11,
            }),
        );
        // The damper widens the profile locally.
        let heights: Vec<usize> = (0..k.n()).map(|j| j - k.first_row(j) + 1).collect();
        assert!(heights.iter().max().unwrap() > &6);
        check_interval_against_dense(&k, &m, 3, 60);
    }

    #[test]
    fn interval_eigenpairs_skip_infinite_eigenvalues_of_massless_dof() {
        let (k, m) = beam(150, 0.5, Some(Extra::Massless { node: 60 }));
        let massless = (0..m.n())
            .filter(|&j| m.column(j).iter().all(|&v| v == 0.0))
            .count();
        assert_eq!(massless, 1);
        let values = dense_finite_eigenvalues(&k, &m);
        assert_eq!(values.len(), k.n() - 1);
        let (first, last) = (0, 50);
        let pairs = eigenpairs_in_interval(&k, &m, 0.0, midpoint(&values, last)).unwrap();
        check_pairs(&k, &m, &pairs, &values[first..last]);
        // Everything finite is counted below a huge shift, the infinite one never.
        let top = 4.0 * values[values.len() - 1];
        assert_eq!(count_below(&k, &m, top).unwrap(), k.n() - 1);
        let high =
            eigenpairs_in_interval(&k, &m, midpoint(&values, values.len() - 5), top).unwrap();
        check_pairs(&k, &m, &high, &values[values.len() - 5..]);
    }

    #[test]
    fn double_eigenvalues_of_identical_blocks_come_with_multiplicity_two() {
        let (k1, m1) = beam(
            25,
            0.5,
            Some(Extra::Damper {
                node: 9,
                count: 2,
                seed: 3,
            }),
        );
        let n1 = k1.n();
        let profile: Vec<usize> = (0..2 * n1)
            .map(|j| {
                if j < n1 {
                    k1.first_row(j)
                } else {
                    k1.first_row(j - n1) + n1
                }
            })
            .collect();
        let mut k = SkylineMatrix::from_profile(profile.clone()).unwrap();
        let mut m = SkylineMatrix::from_profile(profile).unwrap();
        for j in 0..n1 {
            for i in k1.first_row(j)..=j {
                for off in [0, n1] {
                    k.add(i + off, j + off, k1.get(i, j));
                    m.add(i + off, j + off, m1.get(i, j));
                }
            }
        }
        let (single, _) = dense_eigen(&k1, &m1);
        let doubled: Vec<f64> = single.iter().flat_map(|&v| [v, v]).collect();
        let (first, last) = (2, 14);
        let pairs =
            eigenpairs_in_interval(&k, &m, midpoint(&single, first), midpoint(&single, last))
                .unwrap();
        check_pairs(&k, &m, &pairs, &doubled[2 * first..2 * last]);
        // An odd count cuts a double eigenvalue in half: exactly that many come back.
        let lowest = lowest_eigenpairs(&k, &m, 7).unwrap();
        check_pairs(&k, &m, &lowest, &doubled[..7]);
    }

    #[test]
    fn lowest_eigenpairs_returns_exactly_count_ascending_matching_dense() {
        let (k, m) = beam(
            150,
            0.5,
            Some(Extra::Damper {
                node: 100,
                count: 4,
                seed: 5,
            }),
        );
        let (values, vectors) = dense_eigen(&k, &m);
        for count in [1usize, 2, 25, 64] {
            let pairs = lowest_eigenpairs(&k, &m, count).unwrap();
            check_pairs(&k, &m, &pairs, &values[..count]);
            check_vectors_against_dense(&m, &pairs, &vectors, 0);
        }
        assert!(lowest_eigenpairs(&k, &m, 0).unwrap().is_empty());
        assert_eq!(
            lowest_eigenpairs(&k, &m, k.n() + 1).unwrap_err(),
            LinalgError::TooFewEigenvalues {
                requested: k.n() + 1,
                found: k.n()
            }
        );
    }

    #[test]
    fn shift_on_an_eigenvalue_is_nudged_not_an_error() {
        // K = diag(1, 2, 3, 4) in a tridiagonal profile, M = I: K − 2M has an
        // exact zero pivot; 2 itself must not count as below 2.
        let mut k = SkylineMatrix::<f64>::from_profile(vec![0, 0, 1, 2]).unwrap();
        let mut m = SkylineMatrix::<f64>::from_profile(vec![0, 0, 1, 2]).unwrap();
        for j in 0..4 {
            k.add(j, j, (j + 1) as f64);
            m.add(j, j, 1.0);
        }
        assert_eq!(count_below(&k, &m, 2.0).unwrap(), 1);
        let pairs = eigenpairs_in_interval(&k, &m, 2.0, 4.0).unwrap();
        let lambdas: Vec<f64> = pairs.iter().map(|p| p.lambda).collect();
        assert_eq!(lambdas.len(), 2);
        assert!((lambdas[0] - 2.0).abs() < 1e-12 && (lambdas[1] - 3.0).abs() < 1e-12);
        let e1 = [0.0, 1.0, 0.0, 0.0];
        assert!(pairs[0]
            .vector
            .iter()
            .zip(e1)
            .all(|(v, w)| (v - w).abs() < 1e-12));
        let all = lowest_eigenpairs(&k, &m, 4).unwrap();
        assert_eq!(all.len(), 4);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let (k, m) = beam(10, 0.5, None);
        let (k2, _) = beam(
            10,
            0.5,
            Some(Extra::Damper {
                node: 3,
                count: 1,
                seed: 1,
            }),
        );
        assert!(matches!(
            eigenpairs_in_interval(&k, &k2, 0.0, 1.0),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        let other = SkylineMatrix::<f64>::from_profile((0..k.n()).collect()).unwrap();
        assert_eq!(
            count_below(&k, &other, 1.0).unwrap_err(),
            LinalgError::ProfileMismatch
        );
        assert_eq!(
            eigenpairs_in_interval(&k, &m, 2.0, 1.0).unwrap_err(),
            LinalgError::InvalidInterval { lo: 2.0, hi: 1.0 }
        );
        assert!(eigenpairs_in_interval(&k, &m, 5.0, 5.0).unwrap().is_empty());
        assert!(matches!(
            eigenpairs_in_interval(&k, &m, 0.0, f64::INFINITY),
            Err(LinalgError::InvalidInterval { .. })
        ));
    }

    #[test]
    fn eigenvalues_only_gives_the_same_values_and_no_vectors() {
        let (k, m) = beam(
            150,
            0.5,
            Some(Extra::Damper {
                node: 47,
                count: 5,
                seed: 11,
            }),
        );
        let full = eigenpairs_in_interval(&k, &m, 0.0, 1e5).unwrap();
        let bare = SolveControl {
            vectors: false,
            cancel: never(),
        };
        let values = eigenpairs_in_interval_with(&k, &m, 0.0, 1e5, bare).unwrap();
        assert!(full.len() > 20, "{} pairs", full.len());
        assert_eq!(values.len(), full.len());
        for (v, f) in values.iter().zip(&full) {
            assert!(v.vector.is_empty());
            assert_eq!(f.vector.len(), k.n());
            assert!((v.lambda - f.lambda).abs() <= 1e-12 * f.lambda.abs());
        }
        let lowest = lowest_eigenpairs_with(&k, &m, 7, bare).unwrap();
        assert_eq!(lowest.len(), 7);
        assert!(lowest.iter().all(|p| p.vector.is_empty()));
    }

    #[test]
    fn a_set_cancel_token_stops_both_solves() {
        let (k, m) = beam(150, 0.5, None);
        let token = CancelToken::new();
        token.cancel();
        let control = SolveControl {
            vectors: true,
            cancel: &token,
        };
        assert_eq!(
            eigenpairs_in_interval_with(&k, &m, 0.0, 4e6, control).unwrap_err(),
            LinalgError::Cancelled
        );
        assert_eq!(
            lowest_eigenpairs_with(&k, &m, 5, control).unwrap_err(),
            LinalgError::Cancelled
        );
    }
}
