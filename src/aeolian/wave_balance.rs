//! The travelling-wave energy balance at one frequency (docs/physics.md §7a
//! steps 2–3): two counter-propagating waves a⁺(x), a⁻(x) in the span, fed by
//! the wind and drained by self-damping, each end reflecting |R_j| of the wave
//! that reaches it.
//!
//! With fluxes Π± = Z·a±² and g = p_w(E) − p_c(E) per metre shared in
//! proportion to each wave's flux, d(ln a⁺)/dx = −d(ln a⁻)/dx, so the product
//! c = a⁺a⁻ is the same all along the span and one variable, r = ln(a⁺/a⁻),
//! describes the envelope: dr/dx = g(E(r)) / (2Zc·cosh r). It runs from
//! r_A = ln|R_A| at end A to r_B = −ln|R_B| at end B through r = 0, where the
//! waves are equal and the envelope is smallest. So the span length is a
//! quadrature, L = ∫ 2Zc·cosh r / g(E(r)) dr over [r_A, r_B], and the balance
//! is one equation in the amplitude: no shooting, and continuous in |R_j|.
//! E(r) = Y_mid·φ(r), Y_mid = 2√c, φ = cosh(r/2) (`loop_max`) or √cosh r
//! (`energy`). As |R_j| → 1 the interval shrinks to a point and the balance
//! becomes the uniform-loop one (docs/physics.md §7a, last paragraph).

use super::balance::{illinois, solve_balance, BalanceStatus, Illinois, Loops, Stop};
use super::settings::{AeolianSettings, WaveConvention};

/// Smallest reflection magnitude used: a perfectly absorbing end is the limit
/// of this one (r_j = ln 1e-9 ≈ −21 keeps cosh r finite).
const MIN_REFLECTION: f64 = 1e-9;

/// Below this |r_A| + |r_B| both ends reflect everything: the loops are uniform.
const UNIFORM_SPREAD: f64 = 1e-12;

/// Nodes and weights of 8-point Gauss–Legendre on [−1, 1] (exact to degree 15).
const GAUSS_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GAUSS_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// How a half-interval [0, r_end] is cut into Gauss panels: graded toward
/// r_end, where the integrand 1/g(E) peaks, by `grading_steps` halvings of
/// the remaining length, every panel at most `max_panel` wide (cosh r grows
/// by e per unit of r).
#[derive(Debug, Clone, Copy)]
struct Quadrature {
    grading_steps: usize,
    max_panel: f64,
    /// Grade only as far as the integrand needs (`Envelope::rule_to`);
    /// false: always the full `grading_steps` (the tests' reference).
    adaptive: bool,
}

/// The rule every answer uses: a rule 16 times finer moves the amplitude by
/// less than 1e-7 (`finer_quadrature_changes_nothing`).
const QUADRATURE: Quadrature = Quadrature {
    grading_steps: 8,
    max_panel: 1.0,
    adaptive: true,
};

/// The per-metre laws at one frequency and tension: wind in, self-damping out.
pub(crate) struct PerMetre<'a> {
    settings: &'a AeolianSettings,
    frequency_hz: f64,
    tension_n: f64,
    /// A power-law self-damping as (exponent l, p_c at 1 m): p_c = unit·E^l.
    self_unit: Option<(f64, f64)>,
    /// The bare span's amplitude, found once (every balance at this
    /// frequency and tension needs it).
    bare: std::cell::OnceCell<(f64, BalanceStatus)>,
}

impl<'a> PerMetre<'a> {
    pub fn new(settings: &'a AeolianSettings, frequency_hz: f64, tension_n: f64) -> Self {
        let self_unit = settings.self_damping.amplitude_exponent().map(|l| {
            (
                l,
                settings
                    .self_damping
                    .power_w_m(1.0, frequency_hz, tension_n),
            )
        });
        PerMetre {
            settings,
            frequency_hz,
            tension_n,
            self_unit,
            bare: std::cell::OnceCell::new(),
        }
    }

    /// Wind power per metre at E, and whether the curve was held past its range.
    pub fn wind_w_m(&self, e_m: f64) -> (f64, bool) {
        let w = self
            .settings
            .wind
            .power_w_m(e_m, self.frequency_hz, self.settings.diameter_m);
        (w.power_w_m, w.wind_limited)
    }

    /// Self-damping power per metre at E.
    pub fn self_damping_w_m(&self, e_m: f64) -> f64 {
        match self.self_unit {
            Some((l, unit)) => unit * e_m.powf(l),
            None => self
                .settings
                .self_damping
                .power_w_m(e_m, self.frequency_hz, self.tension_n),
        }
    }

    fn net_w_m(&self, e_m: f64) -> f64 {
        self.wind_w_m(e_m).0 - self.self_damping_w_m(e_m)
    }

    /// The bare span's amplitude: the largest E with p_w(E) = p_c(E).
    fn bare_amplitude(&self) -> (f64, BalanceStatus) {
        *self.bare.get_or_init(|| self.solve_bare())
    }

    fn solve_bare(&self) -> (f64, BalanceStatus) {
        let b = solve_balance(
            Loops {
                lengths_m: &[1.0],
                y_zp_m: &[1.0],
            },
            self.frequency_hz,
            self.tension_n,
            0.0,
            self.settings,
        );
        (b.scale, b.status)
    }
}

/// The balance found at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WaveBalance {
    pub status: BalanceStatus,
    /// |R_A|, |R_B| as used (clamped to [1e-9, 1]).
    pub reflection: [f64; 2],
    /// Y_mid = 2√(a⁺a⁻): the loop amplitude where both waves are equal.
    pub y_mid_m: f64,
    /// Amplitude of the wave arriving at end A (a⁻(0)) and at end B (a⁺(L)).
    pub incident_m: [f64; 2],
    /// The largest loop amplitude a⁺ + a⁻ (at the end with the smaller |R|).
    pub y_max_zp_m: f64,
    /// Loop amplitude a⁺ + a⁻ at the larger end over that at mid-span.
    pub end_mid_ratio: f64,
    /// Wind input and self-damping over the span, W.
    pub wind_w: f64,
    pub self_damping_w: f64,
}

impl WaveBalance {
    fn none(reflection: [f64; 2]) -> Self {
        WaveBalance {
            status: BalanceStatus::NoSustainedVibration,
            reflection,
            y_mid_m: 0.0,
            incident_m: [0.0; 2],
            y_max_zp_m: 0.0,
            end_mid_ratio: 1.0,
            wind_w: 0.0,
            self_damping_w: 0.0,
        }
    }
}

/// The span's envelope: dx/dr and E(r) for one amplitude Y_mid.
struct Envelope<'a> {
    laws: &'a PerMetre<'a>,
    rule: Quadrature,
    /// Y₀, the bare span's amplitude, where g = 0.
    bare_m: f64,
    convention: WaveConvention,
    /// Z = ½ω k₁ (T + 2EI k₁²): flux per unit amplitude squared, W/m².
    flux_per_a2: f64,
    y_mid_m: f64,
}

impl Envelope<'_> {
    /// E(r) = Y_mid·φ(r), the amplitude the per-metre laws see.
    fn amplitude_m(&self, r: f64) -> f64 {
        self.y_mid_m * shape_factor(self.convention, r)
    }

    /// a⁺ + a⁻ at r: the loop's largest |w|, whatever the convention.
    fn loop_max_m(&self, r: f64) -> f64 {
        self.y_mid_m * (0.5 * r).cosh()
    }

    /// dx/dr = 2Zc·cosh r / g(E(r)), c = Y_mid²/4; None where g ≤ 0 (the
    /// waves cannot grade through an amplitude where dissipation wins).
    fn dx_dr(&self, r: f64) -> Option<f64> {
        let g = self.laws.net_w_m(self.amplitude_m(r));
        let c = 0.25 * self.y_mid_m * self.y_mid_m;
        (g > 0.0).then(|| 2.0 * self.flux_per_a2 * c * r.cosh() / g)
    }

    /// ∫₀^s dx/dr dr: the distance from the envelope's minimum to where the
    /// wave ratio reaches e^{±s}. None if g ≤ 0 on the way.
    fn distance_m(&self, s: f64) -> Option<f64> {
        integrate(self.rule_to(s), s, |r| self.dx_dr(r))
    }

    /// The rule for [0, s], graded only as far as the integrand needs: 1/g
    /// peaks where E(r) would reach the bare amplitude Y₀ (g = 0), a distance
    /// δ ≈ (Y₀ − E(s))/E′(s) past s; panels halve toward s until the last is
    /// about δ wide (at most the rule's grading steps).
    fn rule_to(&self, s: f64) -> Quadrature {
        if !self.rule.adaptive {
            return self.rule;
        }
        let e = self.amplitude_m(s);
        let h = 1e-6 * s.max(1e-6);
        let slope = (self.amplitude_m(s + h) - e) / h;
        let gap = (self.bare_m - e) / slope;
        let steps = if gap.is_finite() && gap > 0.0 && s > gap {
            ((s / gap).log2().ceil() as usize).min(self.rule.grading_steps)
        } else if gap.is_finite() && gap > 0.0 {
            0
        } else {
            self.rule.grading_steps
        };
        Quadrature {
            grading_steps: steps,
            ..self.rule
        }
    }

    /// ∫₀^s p(E(r)) dx/dr dr for p = wind and self-damping, in W, in one
    /// pass over the nodes (each law evaluated once per node).
    fn powers_w(&self, s: f64) -> Option<(f64, f64, bool)> {
        let mut limited = false;
        let c = 0.25 * self.y_mid_m * self.y_mid_m;
        let [wind, selfd] = integrate_pair(self.rule_to(s), s, |r| {
            let e = self.amplitude_m(r);
            let (p_w, lim) = self.laws.wind_w_m(e);
            let p_c = self.laws.self_damping_w_m(e);
            limited |= lim;
            let g = p_w - p_c;
            (g > 0.0).then(|| {
                let dx = 2.0 * self.flux_per_a2 * c * r.cosh() / g;
                [p_w * dx, p_c * dx]
            })
        })?;
        Some((wind, selfd, limited))
    }
}

/// φ(r) with E = Y_mid·φ(r): cosh(r/2) for `loop_max`, √cosh r for `energy`.
fn shape_factor(convention: WaveConvention, r: f64) -> f64 {
    match convention {
        WaveConvention::LoopMax => (0.5 * r).cosh(),
        WaveConvention::Energy => r.cosh().sqrt(),
    }
}

/// ∫₀^s f(r) dr by Gauss–Legendre on panels graded toward s; None if f is.
fn integrate(rule: Quadrature, s: f64, mut f: impl FnMut(f64) -> Option<f64>) -> Option<f64> {
    integrate_pair(rule, s, |r| f(r).map(|v| [v, 0.0])).map(|[v, _]| v)
}

/// Two integrals over the same nodes.
fn integrate_pair(
    rule: Quadrature,
    s: f64,
    mut f: impl FnMut(f64) -> Option<[f64; 2]>,
) -> Option<[f64; 2]> {
    let mut total = [0.0; 2];
    if s <= 0.0 {
        return Some(total);
    }
    for [a, b] in panels(rule, s) {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for (x, w) in GAUSS_X.iter().zip(GAUSS_W) {
            let [p, q] = [f(mid - half * x)?, f(mid + half * x)?];
            total[0] += w * half * (p[0] + q[0]);
            total[1] += w * half * (p[1] + q[1]);
        }
    }
    Some(total)
}

/// Panel bounds on [0, s] for a rule.
fn panels(rule: Quadrature, s: f64) -> impl Iterator<Item = [f64; 2]> {
    let max_panel = rule.max_panel;
    let mut bounds = vec![0.0];
    for k in 1..=rule.grading_steps {
        bounds.push(s * (1.0 - 0.5f64.powi(k as i32)));
    }
    bounds.push(s);
    let pairs: Vec<[f64; 2]> = bounds.windows(2).map(|w| [w[0], w[1]]).collect();
    pairs.into_iter().flat_map(move |[a, b]| {
        let n = ((b - a) / max_panel).ceil().max(1.0) as usize;
        (0..n).map(move |i| {
            let h = (b - a) / n as f64;
            [a + h * i as f64, a + h * (i + 1) as f64]
        })
    })
}

/// Solves the balance at one frequency for the span length `length_m`, the
/// end reflections |R_A|, |R_B| and the flux per unit amplitude squared Z.
/// The largest solution (docs/physics.md §7a step 2): the end amplitude is
/// scanned down from the bare span's (where the needed length diverges) to
/// the first that fits in the span, then refined.
pub(crate) fn solve_wave_balance(
    laws: &PerMetre,
    convention: WaveConvention,
    flux_per_a2: f64,
    length_m: f64,
    reflection: [f64; 2],
) -> WaveBalance {
    solve_with_rule(
        QUADRATURE,
        laws,
        convention,
        flux_per_a2,
        length_m,
        reflection,
        Detail::Full,
    )
}

/// The same balance with only what scales the end fields: `incident_m`,
/// `y_mid_m`, `status` and `y_max_zp_m` (the powers are zero and
/// `end_mid_ratio` is 1). For the optimiser's many variants of a design,
/// which need the clamps only.
pub(crate) fn solve_wave_incident(
    laws: &PerMetre,
    convention: WaveConvention,
    flux_per_a2: f64,
    length_m: f64,
    reflection: [f64; 2],
) -> WaveBalance {
    solve_with_rule(
        QUADRATURE,
        laws,
        convention,
        flux_per_a2,
        length_m,
        reflection,
        Detail::Incident,
    )
}

/// How much of the balance `finish` computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Detail {
    Full,
    Incident,
}

fn solve_with_rule(
    rule: Quadrature,
    laws: &PerMetre,
    convention: WaveConvention,
    flux_per_a2: f64,
    length_m: f64,
    reflection: [f64; 2],
    detail: Detail,
) -> WaveBalance {
    let rho = reflection.map(|r| r.clamp(MIN_REFLECTION, 1.0));
    let spread = rho.map(|r| -r.ln());
    let (bare, bare_status) = laws.bare_amplitude();
    if bare_status == BalanceStatus::NoSustainedVibration || bare.is_nan() || bare <= 0.0 {
        return WaveBalance::none(rho);
    }
    let widest = spread[0].max(spread[1]);
    let envelope_for = |end_amplitude_m: f64| Envelope {
        laws,
        rule,
        bare_m: bare,
        convention,
        flux_per_a2,
        y_mid_m: end_amplitude_m / shape_factor(convention, widest),
    };
    if spread[0] + spread[1] <= UNIFORM_SPREAD {
        return finish(&envelope_for(bare), spread, length_m, rho, detail);
    }
    // Needed length at end amplitude E_end = Y₀(1 − e^v), v < 0.
    let needed = |v: f64| {
        let env = envelope_for(bare * (1.0 - v.exp()));
        let a = env.distance_m(spread[0])?;
        let b = if spread[1] == spread[0] {
            a
        } else {
            env.distance_m(spread[1])?
        };
        Some(a + b)
    };
    let start = uniform_estimate(laws, flux_per_a2, length_m, rho, bare);
    match bracket_largest(&needed, length_m, start) {
        Bracket::AtBare => finish(&envelope_for(bare), spread, length_m, rho, detail),
        Bracket::None => WaveBalance::none(rho),
        Bracket::Between(hi, lo) => {
            let v = refine(&needed, length_m, hi, lo);
            finish(
                &envelope_for(bare * (1.0 - v.exp())),
                spread,
                length_m,
                rho,
                detail,
            )
        }
    }
}

/// Where the search starts, in v: the uniform-loop balance's amplitude
/// L·g(Y) = Σ_j Z·(Y/(1 + ρ_j))²(1 − ρ_j²) (exact as |R_j| → 1), clamped
/// inside (1e-7, 1 − 1e-12) of the bare amplitude.
fn uniform_estimate(laws: &PerMetre, z: f64, length_m: f64, rho: [f64; 2], bare_m: f64) -> f64 {
    let absorbed: f64 = rho
        .iter()
        .map(|r| z * (1.0 - r * r) / ((1.0 + r) * (1.0 + r)))
        .sum();
    let b = solve_balance(
        Loops {
            lengths_m: &[length_m],
            y_zp_m: &[1.0],
        },
        laws.frequency_hz,
        laws.tension_n,
        absorbed,
        laws.settings,
    );
    let t = (b.scale / bare_m).clamp(1e-7, 1.0 - 1e-12);
    (1.0 - t).ln()
}

/// Where the largest root of needed(v) = L lies, in v = ln(1 − E_end/Y₀).
enum Bracket {
    /// Even within 1e-12 of the bare amplitude the span is long enough.
    AtBare,
    /// The span is too short at every amplitude: no sustained vibration.
    None,
    /// (v, needed − L) at both ends: the first nearer the bare amplitude with
    /// needed > L, the second with needed ≤ L.
    Between((f64, f64), (f64, f64)),
}

/// v nearest the bare amplitude that is tried (E_end = Y₀(1 − 1e-12)).
const V_TOP: f64 = -27.631_021_115_928_547; // ln 1e-12

/// A bracket of the largest root, from the start v₀: step toward the bare
/// amplitude (1 − t divided by 10 each time) while the span is longer than
/// needed, else toward small amplitudes (t × 0.7) until it is; then confirm
/// that the span stays too short at two amplitudes above the bracket (the
/// needed length diverges at the bare amplitude, so a root above would show
/// there), and restart from there if not. Amplitudes below 1e-7 of the bare
/// one, or where g ≤ 0 on the way, end the search: no sustained vibration.
fn bracket_largest(needed: &impl Fn(f64) -> Option<f64>, length_m: f64, v0: f64) -> Bracket {
    let excess = |v: f64| needed(v).map(|l| l - length_m);
    let mut v = v0;
    for _ in 0..4 {
        let Some(f) = excess(v) else {
            return Bracket::None;
        };
        let bracket = if f > 0.0 {
            step_down(&excess, (v, f))
        } else {
            step_up(&excess, (v, f))
        };
        let Bracket::Between(hi, lo) = bracket else {
            return bracket;
        };
        match [1.0, 2.0]
            .iter()
            .map(|k| hi.0 - k * std::f64::consts::LN_10)
            .filter(|&u| u > V_TOP)
            .find(|&u| excess(u).is_some_and(|f| f <= 0.0))
        {
            None => return Bracket::Between(hi, lo),
            Some(higher) => v = higher,
        }
    }
    Bracket::None
}

/// From a point where the span is too short (excess > 0), toward smaller
/// amplitudes until it is long enough.
fn step_down(excess: &impl Fn(f64) -> Option<f64>, (mut v, mut f): (f64, f64)) -> Bracket {
    loop {
        let t = (1.0 - v.exp()) * 0.7;
        if t < 1e-7 {
            return Bracket::None;
        }
        let next = (1.0 - t).ln();
        match excess(next) {
            None => return Bracket::None,
            Some(fn_) if fn_ <= 0.0 => return Bracket::Between((v, f), (next, fn_)),
            Some(fn_) => (v, f) = (next, fn_),
        }
    }
}

/// From a point where the span is long enough (excess ≤ 0), toward the bare
/// amplitude until it is too short.
fn step_up(excess: &impl Fn(f64) -> Option<f64>, (mut v, mut f): (f64, f64)) -> Bracket {
    loop {
        let next = v - std::f64::consts::LN_10;
        if next < V_TOP {
            return Bracket::AtBare;
        }
        match excess(next) {
            None => return Bracket::None,
            Some(fn_) if fn_ > 0.0 => return Bracket::Between((next, fn_), (v, f)),
            Some(fn_) => (v, f) = (next, fn_),
        }
    }
}

/// The root of needed(v) = L inside the bracket, by Illinois to 1e-12 in v
/// (relative) or 1e-9 of the span in the length.
fn refine(
    needed: &impl Fn(f64) -> Option<f64>,
    length_m: f64,
    hi: (f64, f64),
    lo: (f64, f64),
) -> f64 {
    let stop = Stop {
        x_abs: 1e-12,
        x_rel: 1e-12,
        f_abs: 1e-9 * length_m,
        iterations: 100,
    };
    // g ≤ 0 inside the bracket cannot happen (both ends were evaluated); a
    // NaN there keeps the upper end.
    let excess = |v: f64| needed(v).map_or(f64::NAN, |l| l - length_m);
    match illinois(excess, [hi, lo], stop) {
        Illinois::Root(v) => v,
        // The side with needed ≥ L is the safe one (the amplitude is then
        // not below the root).
        Illinois::Bracket([(a, fa), (b, _)]) => {
            if fa >= 0.0 {
                a
            } else {
                b
            }
        }
    }
}

/// Every output of the balance for an envelope that fits the span (with
/// `Detail::Incident`, the powers and the mid-span amplitude skipped).
fn finish(
    env: &Envelope,
    spread: [f64; 2],
    length_m: f64,
    rho: [f64; 2],
    detail: Detail,
) -> WaveBalance {
    let uniform = spread[0] + spread[1] <= UNIFORM_SPREAD;
    let c_half = 0.5 * env.y_mid_m;
    let loop_end = env.loop_max_m(spread[0].max(spread[1]));
    if detail == Detail::Incident {
        return WaveBalance {
            status: BalanceStatus::Converged,
            reflection: rho,
            y_mid_m: env.y_mid_m,
            incident_m: rho.map(|r| c_half / r.sqrt()),
            y_max_zp_m: loop_end,
            end_mid_ratio: 1.0,
            wind_w: 0.0,
            self_damping_w: 0.0,
        };
    }
    let (wind_w, self_damping_w, limited) = if uniform {
        let (w, lim) = env.laws.wind_w_m(env.y_mid_m);
        (
            w * length_m,
            env.laws.self_damping_w_m(env.y_mid_m) * length_m,
            lim,
        )
    } else {
        let (wa, sa, la) = env.powers_w(spread[0]).unwrap_or((0.0, 0.0, false));
        let (wb, sb, lb) = if spread[1] == spread[0] {
            (wa, sa, la)
        } else {
            env.powers_w(spread[1]).unwrap_or((0.0, 0.0, false))
        };
        (wa + wb, sa + sb, la || lb)
    };
    WaveBalance {
        status: if limited {
            BalanceStatus::WindLimited
        } else {
            BalanceStatus::Converged
        },
        reflection: rho,
        y_mid_m: env.y_mid_m,
        incident_m: rho.map(|r| c_half / r.sqrt()),
        y_max_zp_m: loop_end,
        end_mid_ratio: if uniform {
            1.0
        } else {
            loop_end / env.loop_max_m(mid_span_spread(env, spread, length_m))
        },
        wind_w,
        self_damping_w,
    }
}

/// |r| at mid-span: the envelope's minimum lies H_A from end A; mid-span is
/// on the side of the longer half, where ∫₀^{|r|} dx/dr = |L/2 − H_A|.
/// Equal ends put the minimum at mid-span (r = 0); otherwise Newton's method
/// on the distance (its derivative is dx/dr), kept inside a bisection bracket.
fn mid_span_spread(env: &Envelope, spread: [f64; 2], length_m: f64) -> f64 {
    if spread[0] == spread[1] {
        return 0.0;
    }
    let h_a = env.distance_m(spread[0]).unwrap_or(0.5 * length_m);
    let (target, s_max) = if h_a >= 0.5 * length_m {
        (h_a - 0.5 * length_m, spread[0])
    } else {
        (0.5 * length_m - h_a, spread[1])
    };
    let (mut lo, mut hi) = (0.0, s_max);
    let mut s = 0.5 * s_max;
    for _ in 0..60 {
        let (Some(d), Some(slope)) = (env.distance_m(s), env.dx_dr(s)) else {
            hi = s;
            s = 0.5 * (lo + hi);
            continue;
        };
        let excess = d - target;
        if excess.abs() <= 1e-9 * length_m {
            break;
        }
        if excess < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let newton = s - excess / slope;
        s = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    s
}

/// The envelope along the span at a solved balance: (x from end A, loop
/// amplitude a⁺ + a⁻), `per_half` points on each side of its minimum.
pub(crate) fn envelope_along_span(
    laws: &PerMetre,
    convention: WaveConvention,
    flux_per_a2: f64,
    balance: &WaveBalance,
    per_half: usize,
) -> Vec<(f64, f64)> {
    let env = Envelope {
        laws,
        rule: QUADRATURE,
        bare_m: laws.bare_amplitude().0,
        convention,
        flux_per_a2,
        y_mid_m: balance.y_mid_m,
    };
    let spread = balance.reflection.map(|r| -r.ln());
    if balance.y_mid_m <= 0.0 {
        return Vec::new();
    }
    let h_a = env.distance_m(spread[0]).unwrap_or(0.0);
    let n = per_half.max(2);
    let mut points: Vec<(f64, f64)> = (0..=n)
        .rev()
        .map(|k| {
            let s = spread[0] * k as f64 / n as f64;
            (h_a - env.distance_m(s).unwrap_or(0.0), env.loop_max_m(s))
        })
        .collect();
    points.extend((1..=n).map(|k| {
        let s = spread[1] * k as f64 / n as f64;
        (h_a + env.distance_m(s).unwrap_or(0.0), env.loop_max_m(s))
    }));
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aeolian::self_damping::{PowerLaw, SelfDamping};
    use crate::aeolian::strain::Limit;
    use crate::aeolian::wind::PowerCurve;
    use crate::aeolian::AluminiumLayers;

    /// ACSR 240/40 at 20 % RTS, CIGRE wind, Kraus–Hagedorn self-damping.
    const TENSION_N: f64 = 17280.0;
    const LENGTH_M: f64 = 372.0;

    fn settings(convention: WaveConvention) -> AeolianSettings {
        AeolianSettings {
            diameter_m: 0.0219,
            strouhal: 0.185,
            speed_m_s: [1.0, 7.0],
            wind: PowerCurve::Cigre {
                turbulence_intensity: 0.0,
            },
            self_damping: SelfDamping::PowerLaw(PowerLaw {
                k: 21.9 / (0.987f64 * 86.4).sqrt(),
                l: 2.47,
                m: 5.38,
                n: 2.8,
            }),
            strand_diameter_m: 0.003439,
            strand_modulus_pa: 6.9e10,
            limit: Limit::StrainPpUe(150.0),
            at_suspension: true,
            at_damper: true,
            climate: None,
            layers: AluminiumLayers::Multiple,
            convention,
        }
    }

    /// Z at f for the conductor (T 17.28 kN, EI 28 N·m², m 0.987 kg/m).
    fn flux(f: f64) -> f64 {
        crate::fem::end_model::wave_energy_flux_w(TENSION_N, 28.0, 0.987, f, 1.0)
    }

    /// The uniform-loop balance of docs/physics.md §7a: L·g(Y) =
    /// Σ_j Z·(Y/(1 + ρ_j))²(1 − ρ_j²), solved by bisection.
    fn uniform_loop_y(laws: &PerMetre, z: f64, rho: [f64; 2]) -> f64 {
        let net = |y: f64| {
            LENGTH_M * laws.net_w_m(y)
                - rho
                    .iter()
                    .map(|r| z * (y / (1.0 + r)).powi(2) * (1.0 - r * r))
                    .sum::<f64>()
        };
        let (mut lo, mut hi): (f64, f64) = (1e-6, 0.1);
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if net(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    #[test]
    fn gauss_rule_is_exact_to_degree_15() {
        let one_panel = Quadrature {
            grading_steps: 0,
            max_panel: 10.0,
            adaptive: false,
        };
        for p in 0..=15 {
            let exact = 1.0 / (p as f64 + 1.0);
            let got = integrate(one_panel, 1.0, |r| Some(r.powi(p))).unwrap();
            assert!((got - exact).abs() < 1e-13, "degree {p}: {got} vs {exact}");
        }
    }

    #[test]
    fn panels_cover_the_interval_once() {
        for s in [0.01, 0.7, 3.0, 21.0] {
            let p: Vec<_> = panels(QUADRATURE, s).collect();
            assert_eq!(p[0][0], 0.0);
            assert!((p.last().unwrap()[1] - s).abs() < 1e-15 * s);
            assert!(p.windows(2).all(|w| w[0][1] == w[1][0]));
            assert!(p.iter().all(|[a, b]| b - a <= QUADRATURE.max_panel + 1e-12));
        }
    }

    /// §7a last paragraph: as both |R_j| → 1 the graded envelope becomes the
    /// uniform-loop balance with A_j = Y/(1 + |R_j|).
    #[test]
    fn nearly_reflecting_ends_give_the_uniform_loop_balance() {
        let s = settings(WaveConvention::LoopMax);
        for f in [10.0, 30.0, 55.0] {
            let laws = PerMetre::new(&s, f, TENSION_N);
            for rho in [[1.0 - 1e-6, 1.0 - 2e-6], [1.0 - 1e-4, 1.0 - 1e-4]] {
                let b = solve_wave_balance(&laws, s.convention, flux(f), LENGTH_M, rho);
                let y = uniform_loop_y(&laws, flux(f), rho);
                let gap = 1.0 - rho[0].min(rho[1]);
                let e = (b.y_max_zp_m - y).abs() / y;
                assert!(
                    e < 10.0 * gap,
                    "f {f} rho {rho:?}: {} vs {y} ({e:e})",
                    b.y_max_zp_m
                );
            }
        }
    }

    /// Energy: wind in − self-damping = the flux the two ends absorb,
    /// Σ_j Z·A_j²(1 − |R_j|²), at every reflection and both conventions.
    #[test]
    fn wind_minus_self_damping_equals_flux_absorbed_at_the_ends() {
        for convention in [WaveConvention::LoopMax, WaveConvention::Energy] {
            let s = settings(convention);
            for f in [10.0, 30.0, 55.0] {
                let laws = PerMetre::new(&s, f, TENSION_N);
                for rho in [[0.9, 0.9], [0.3, 0.95], [0.05, 0.5], [1e-6, 1.0]] {
                    let b = solve_wave_balance(&laws, convention, flux(f), LENGTH_M, rho);
                    assert_eq!(b.status, BalanceStatus::Converged, "{f} {rho:?}");
                    let absorbed: f64 = (0..2)
                        .map(|j| {
                            flux(f) * b.incident_m[j].powi(2) * (1.0 - b.reflection[j].powi(2))
                        })
                        .sum();
                    let e = (b.wind_w - b.self_damping_w - absorbed).abs() / b.wind_w;
                    assert!(e < 1e-6, "{convention:?} f {f} rho {rho:?}: {e:e}");
                }
            }
        }
    }

    /// The quadrature is converged: a rule 16 times finer, graded all the
    /// way, moves the amplitude by < 1e-6, also with one end nearly absorbing.
    #[test]
    fn finer_quadrature_changes_nothing() {
        let fine = Quadrature {
            grading_steps: 12,
            max_panel: 1.0 / 16.0,
            adaptive: false,
        };
        for convention in [WaveConvention::LoopMax, WaveConvention::Energy] {
            let s = settings(convention);
            for f in [10.0, 55.0] {
                let laws = PerMetre::new(&s, f, TENSION_N);
                for rho in [[0.9, 0.9], [0.3, 0.95], [1e-6, 0.5]] {
                    let a = solve_wave_balance(&laws, convention, flux(f), LENGTH_M, rho);
                    let b = solve_with_rule(
                        fine,
                        &laws,
                        convention,
                        flux(f),
                        LENGTH_M,
                        rho,
                        Detail::Full,
                    );
                    let e = (a.y_max_zp_m - b.y_max_zp_m).abs() / b.y_max_zp_m;
                    assert!(e < 1e-6, "{convention:?} f {f} rho {rho:?}: {e:e}");
                }
            }
        }
    }

    /// With equal ends the envelope is symmetric: mid-span is its minimum and
    /// end/mid = cosh(r_end/2) = (1 + ρ)/(2√ρ).
    #[test]
    fn symmetric_ends_put_the_minimum_at_mid_span() {
        let s = settings(WaveConvention::LoopMax);
        let laws = PerMetre::new(&s, 30.0, TENSION_N);
        let rho: f64 = 0.4;
        let b = solve_wave_balance(&laws, s.convention, flux(30.0), LENGTH_M, [rho; 2]);
        let expected = (1.0 + rho) / (2.0 * rho.sqrt());
        assert!(
            (b.end_mid_ratio - expected).abs() < 1e-9 * expected,
            "{}",
            b.end_mid_ratio
        );
        let env = envelope_along_span(&laws, s.convention, flux(30.0), &b, 20);
        let (x0, x1) = (env[0].0, env.last().unwrap().0);
        assert!(
            x0.abs() < 1e-6 * LENGTH_M && (x1 - LENGTH_M).abs() < 1e-6 * LENGTH_M,
            "{x0} {x1}"
        );
    }
}
