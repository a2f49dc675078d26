//! The energy balance at one frequency (docs/physics.md §7 steps 4–5): wind power
//! in equals conductor self-damping plus damper dissipation. The response
//! shape is fixed; only its scale s is unknown. Wind and self-damping act
//! loop by loop on the scaled antinode amplitudes; the dampers dissipate
//! s²·P_d(1). The answer is the largest root, found by bracketing and
//! bisection; its status says how it was reached.

use super::settings::AeolianSettings;

/// How the scale was set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BalanceStatus {
    /// Wind input equals dissipation inside the power curve's range.
    Converged,
    /// The balance lies beyond the power curve's range (its peak, or its last
    /// tabulated point): the curve was held there, so the amplitude is the
    /// wind's, an upper estimate.
    WindLimited,
    /// Dissipation exceeds the wind input at every amplitude: no sustained vibration.
    NoSustainedVibration,
    /// Modal model: a damped mode wider than the spacing of the span's modes
    /// (a damper's own mode, Im λ > Δλ): not a resonance of the span, so not
    /// balanced (docs/physics.md §7b); its neighbours carry the response there.
    NotASpanResonance,
}

/// The three powers at the balance, in W over the whole span.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Powers {
    pub wind: f64,
    pub self_damping: f64,
    pub dampers: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Balance {
    /// Scale applied to the unit response.
    pub scale: f64,
    pub status: BalanceStatus,
    pub powers: Powers,
}

/// Loops of the unit response: their lengths and antinode amplitudes (zp).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Loops<'a> {
    pub lengths_m: &'a [f64],
    pub y_zp_m: &'a [f64],
}

/// The loop sums at scale s. A power-law self-damping is summed once at unit
/// scale and scaled by s^l; the wind curve is evaluated loop by loop.
struct Sums<'a> {
    loops: Loops<'a>,
    frequency_hz: f64,
    tension_n: f64,
    damper_power_unit_w: f64,
    settings: &'a AeolianSettings,
    /// (l, Σ ℓ_i p_c(Y_i)) when the self-damping is a power law.
    self_damping_unit: Option<(f64, f64)>,
}

impl Sums<'_> {
    fn at(&self, s: f64) -> (Powers, bool) {
        let (mut wind, mut selfd, mut limited) = (0.0, 0.0, false);
        for (l, y) in self.loops.lengths_m.iter().zip(self.loops.y_zp_m) {
            let y = s * y;
            let w = self
                .settings
                .wind
                .power_w_m(y, self.frequency_hz, self.settings.diameter_m);
            wind += l * w.power_w_m;
            limited |= w.wind_limited;
            if self.self_damping_unit.is_none() {
                selfd +=
                    l * self
                        .settings
                        .self_damping
                        .power_w_m(y, self.frequency_hz, self.tension_n);
            }
        }
        if let Some((exponent, unit)) = self.self_damping_unit {
            selfd = unit * s.powf(exponent);
        }
        let powers = Powers {
            wind,
            self_damping: selfd,
            dampers: s * s * self.damper_power_unit_w,
        };
        (powers, limited)
    }
}

fn net(p: &Powers) -> f64 {
    p.wind - p.self_damping - p.dampers
}

/// Solves P_w(s) = P_c(s) + s²·P_d(1) for the largest s > 0.
pub(crate) fn solve_balance(
    loops: Loops,
    frequency_hz: f64,
    tension_n: f64,
    damper_power_unit_w: f64,
    settings: &AeolianSettings,
) -> Balance {
    let y_ref = loops.y_zp_m.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let zero = Balance {
        scale: 0.0,
        status: BalanceStatus::NoSustainedVibration,
        powers: Powers {
            wind: 0.0,
            self_damping: 0.0,
            dampers: 0.0,
        },
    };
    if !(y_ref > 0.0 && y_ref.is_finite() && frequency_hz > 0.0) {
        return zero;
    }
    let self_damping_unit = settings.self_damping.amplitude_exponent().map(|l| {
        let unit: f64 = loops
            .lengths_m
            .iter()
            .zip(loops.y_zp_m)
            .map(|(len, y)| len * settings.self_damping.power_w_m(*y, frequency_hz, tension_n))
            .sum();
        (l, unit)
    });
    let sums = Sums {
        loops,
        frequency_hz,
        tension_n,
        damper_power_unit_w,
        settings,
        self_damping_unit,
    };
    let eval = |s: f64| sums.at(s);
    let net_at = |s: f64| net(&eval(s).0);
    let (hi, f_hi) = match bracket_above(&net_at, settings.diameter_m / y_ref) {
        Ok(bracket) => bracket,
        Err(hi) => {
            let (powers, _) = eval(hi);
            return Balance {
                scale: hi,
                status: BalanceStatus::WindLimited,
                powers,
            };
        }
    };
    let floor = 1e-7 * settings.diameter_m / y_ref;
    let Some(bracket) = scan_down(&net_at, hi, f_hi, floor) else {
        return zero;
    };
    let s = illinois_in_ln(&net_at, bracket);
    let (powers, limited) = eval(s);
    Balance {
        scale: s,
        status: if limited {
            BalanceStatus::WindLimited
        } else {
            BalanceStatus::Converged
        },
        powers,
    }
}

/// A scale where dissipation wins, with its net power: from an antinode of
/// one diameter, doubled until dissipation wins (it always does: the wind
/// input is bounded, dissipation is not). Err with the last scale tried if
/// 200 doublings never get there (the wind-limited case).
fn bracket_above(net_at: &impl Fn(f64) -> f64, start: f64) -> Result<(f64, f64), f64> {
    let mut hi = start;
    let mut f_hi = net_at(hi);
    let mut grow = 0;
    while f_hi > 0.0 {
        hi *= 2.0;
        f_hi = net_at(hi);
        grow += 1;
        if grow > 200 {
            return Err(hi);
        }
    }
    Ok((hi, f_hi))
}

/// A sign change [lo, hi] bracketing the largest root: scan down by halves
/// for the largest scale with wind winning; the upper end follows the last
/// losing point. None when wind never wins above `floor`.
fn scan_down(
    net_at: &impl Fn(f64) -> f64,
    hi: f64,
    f_hi: f64,
    floor: f64,
) -> Option<[(f64, f64); 2]> {
    let (mut lo, mut f_hi) = (hi, f_hi);
    loop {
        let next = lo * 0.5;
        if next < floor {
            return None;
        }
        let f_next = net_at(next);
        if f_next > 0.0 {
            return Some([(next, f_next), (lo, f_hi)]);
        }
        lo = next;
        f_hi = f_next;
    }
}

/// The root in the bracket [(lo, f_lo), (hi, f_hi)] by Illinois (modified
/// regula falsi) in ln s, to 1e-12 in ln s.
fn illinois_in_ln(net_at: &impl Fn(f64) -> f64, [(lo, f_lo), (hi, f_hi)]: [(f64, f64); 2]) -> f64 {
    let stop = Stop {
        x_abs: 1e-12,
        x_rel: 0.0,
        f_abs: 0.0,
        iterations: 100,
    };
    match illinois(
        |x| net_at(x.exp()),
        [(lo.ln(), f_lo), (hi.ln(), f_hi)],
        stop,
    ) {
        Illinois::Root(x) => x.exp(),
        Illinois::Bracket([(a, _), (b, _)]) => (0.5 * (a + b)).exp(),
    }
}

/// When an Illinois iteration stops: the bracket narrower than
/// x_abs + x_rel·|a|, or |f| ≤ f_abs at a point, or after `iterations`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stop {
    pub x_abs: f64,
    pub x_rel: f64,
    pub f_abs: f64,
    pub iterations: usize,
}

/// How an Illinois iteration ended: at a point where |f| ≤ f_abs, or with
/// the final bracket (each caller picks its end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Illinois {
    Root(f64),
    Bracket([(f64, f64); 2]),
}

/// Illinois (modified regula falsi) on a sign change [(a, f_a), (b, f_b)] of
/// f, the one root finder of the balances (uniform loops here, the
/// travelling waves, the harmonic balance): a falsi step kept strictly
/// inside the bracket (else bisection), the retained end's value halved when
/// the same end is kept twice.
pub(crate) fn illinois(
    f: impl Fn(f64) -> f64,
    [(mut a, mut fa), (mut b, mut fb)]: [(f64, f64); 2],
    stop: Stop,
) -> Illinois {
    let mut side = 0;
    for _ in 0..stop.iterations {
        if (b - a).abs() <= stop.x_abs + stop.x_rel * a.abs() {
            break;
        }
        let c = (a * fb - b * fa) / (fb - fa);
        let c = if c.is_finite() && c > a.min(b) && c < a.max(b) {
            c
        } else {
            0.5 * (a + b)
        };
        let fc = f(c);
        if fc.abs() <= stop.f_abs {
            return Illinois::Root(c);
        }
        if (fc > 0.0) == (fa > 0.0) {
            (a, fa) = (c, fc);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (b, fb) = (c, fc);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    Illinois::Bracket([(a, fa), (b, fb)])
}
