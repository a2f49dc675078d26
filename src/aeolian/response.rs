//! What the response reports at each resonance (docs/interfaces.md "Key
//! output fields"): bending amplitude, stress, strain and ratio at every
//! clamp location, damper powers and counterweight amplitudes, the three
//! powers, and the worst case. All three response models (docs/physics.md §7)
//! build their report here, from the amplitudes they found, so they are
//! compared field by field and cannot label or judge differently.

use super::balance::{Balance, BalanceStatus, Powers};
use super::settings::AeolianSettings;
use super::strain::{ps_factor_pa_per_m, BendingStrain};
use super::AeolianError;
use crate::fem::assembly::System;
use crate::model::standards::BENDING_POINT_M;
use crate::model::End;
use num_complex::Complex64;
use serde::{Serialize, Serializer};
use std::fmt;

/// A kind of clamp where bending is checked (and a case's `limit.at` names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClampKind {
    Suspension,
    Damper,
}

/// Which side of a damper clamp: toward mid-span (inner) or the tower (outer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DamperSide {
    Inner,
    Outer,
}

/// A clamp location, serialised as its label: "suspension A",
/// "damper 2 inner" (the damper's number in the case, 1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClampId {
    Suspension(End),
    Damper { number: usize, side: DamperSide },
}

impl ClampId {
    pub fn kind(self) -> ClampKind {
        match self {
            ClampId::Suspension(_) => ClampKind::Suspension,
            ClampId::Damper { .. } => ClampKind::Damper,
        }
    }
}

impl fmt::Display for ClampId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClampId::Suspension(end) => write!(f, "suspension {end:?}"),
            ClampId::Damper { number, side } => write!(
                f,
                "damper {number} {}",
                match side {
                    DamperSide::Inner => "inner",
                    DamperSide::Outer => "outer",
                }
            ),
        }
    }
}

impl Serialize for ClampId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// One clamp location at one resonance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClampResult {
    pub location: ClampId,
    pub kind: ClampKind,
    /// Position of the clamp from end A.
    pub x_m: f64,
    /// Bending amplitude at 89 mm from the clamp, peak-to-peak.
    pub y_b_pp_m: f64,
    pub stress_zp_pa: f64,
    pub strain_zp_ue: f64,
    pub strain_pp_ue: f64,
    /// Against the chosen limit; 1 = at the limit.
    pub ratio: f64,
    /// Whether this location counts toward the worst case (`limit.at`).
    pub counted: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DamperResult {
    /// The damper's number in the case (1-based).
    pub index: usize,
    pub power_w: f64,
    /// Counterweight centre-of-gravity amplitude of each arm, zero-to-peak, in the damper's arm order.
    pub counterweight_zp_m: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceResult {
    pub frequency_hz: f64,
    pub wind_speed_m_s: f64,
    /// Largest antinode amplitude in the span, zero-to-peak.
    pub y_max_zp_m: f64,
    pub wind_limited: bool,
    pub status: BalanceStatus,
    pub clamps: Vec<ClampResult>,
    pub dampers: Vec<DamperResult>,
    pub power_w: Powers,
    /// Travelling-wave model: |R_A| and |R_B|, each end's reflection magnitude.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reflection_abs: Option<[f64; 2]>,
    /// Travelling-wave model: the envelope's largest end amplitude over its
    /// amplitude at mid-span (1 for uniform loops).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub envelope_end_mid_ratio: Option<f64>,
    /// Modal model: more than half the mode's kinetic energy is in the dampers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damper_local: Option<bool>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    pub ratio: f64,
    pub strain_pp_ue: f64,
    pub frequency_hz: f64,
    pub wind_speed_m_s: f64,
    pub location: ClampId,
}

/// The response over the band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpanResponse {
    pub resonances: Vec<ResonanceResult>,
    pub worst: Option<Worst>,
}

impl SpanResponse {
    pub fn new(resonances: Vec<ResonanceResult>) -> Self {
        let worst = worst_of(&resonances);
        SpanResponse { resonances, worst }
    }

    /// Worst counted ratio (0 when nothing vibrates).
    pub fn worst_ratio(&self) -> f64 {
        self.worst.as_ref().map_or(0.0, |w| w.ratio)
    }

    /// The row of `resonances` and the clamp that [`SpanResponse::worst`]
    /// reports, for whatever else a reader needs of them (the clamp's
    /// position, the balance's status).
    pub fn worst_clamp(&self) -> Option<(usize, &ClampResult)> {
        worst_clamp_of(&self.resonances)
    }
}

/// The first row and clamp with the largest counted ratio.
fn worst_clamp_of(resonances: &[ResonanceResult]) -> Option<(usize, &ClampResult)> {
    let mut best: Option<(usize, &ClampResult)> = None;
    for (i, r) in resonances.iter().enumerate() {
        for c in r.clamps.iter().filter(|c| c.counted) {
            if best.is_none_or(|(_, b)| c.ratio > b.ratio) {
                best = Some((i, c));
            }
        }
    }
    best
}

fn worst_of(resonances: &[ResonanceResult]) -> Option<Worst> {
    worst_clamp_of(resonances).map(|(i, c)| Worst {
        ratio: c.ratio,
        strain_pp_ue: c.strain_pp_ue,
        frequency_hz: resonances[i].frequency_hz,
        wind_speed_m_s: resonances[i].wind_speed_m_s,
        location: c.location,
    })
}

impl ResonanceResult {
    /// The counted clamp with the largest ratio at this frequency (the first
    /// of equals); None when no clamp counts.
    pub fn worst_counted_clamp(&self) -> Option<&ClampResult> {
        let mut best: Option<&ClampResult> = None;
        for c in self.clamps.iter().filter(|c| c.counted) {
            if best.is_none_or(|b| c.ratio > b.ratio) {
                best = Some(c);
            }
        }
        best
    }
}

/// The vibration amplitude along the span at one frequency: loop amplitudes
/// (zero-to-peak) at positions from end A.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    pub frequency_hz: f64,
    pub x_m: Vec<f64>,
    pub amplitude_zp_m: Vec<f64>,
}

/// The conductor's deflection amplitude |w| near one span end at one
/// frequency, against the distance from that end's suspension clamp (end B's
/// measured back from x = L). Where [`Envelope`] gives one loop maximum per
/// loop, this resolves the clamp, the dampers and the loops between them,
/// which is where the strain is decided.
#[derive(Debug, Clone, PartialEq)]
pub struct EndZone {
    pub end: End,
    pub frequency_hz: f64,
    pub distance_m: Vec<f64>,
    /// |w| zero-to-peak at each distance.
    pub deflection_zp_m: Vec<f64>,
}

/// `points` distances evenly spaced from the clamp (0) to `reach_m`, both included.
pub(crate) fn zone_distances_m(reach_m: f64, points: usize) -> Vec<f64> {
    let n = points.max(2) - 1;
    (0..=n).map(|i| reach_m * i as f64 / n as f64).collect()
}

/// Turns bending amplitudes into stresses, strains and ratios for one span tension.
#[derive(Debug, Clone)]
pub(crate) struct ClampEvaluator {
    ps_factor_pa_per_m: f64,
    settings: AeolianSettings,
}

impl ClampEvaluator {
    pub fn new(
        settings: &AeolianSettings,
        tension_n: f64,
        ei_min_nm2: f64,
    ) -> Result<Self, AeolianError> {
        let k = ps_factor_pa_per_m(
            tension_n,
            ei_min_nm2,
            settings.strand_diameter_m,
            settings.strand_modulus_pa,
            BENDING_POINT_M,
        )?;
        Ok(ClampEvaluator {
            ps_factor_pa_per_m: k,
            settings: settings.clone(),
        })
    }

    pub(crate) fn evaluate(&self, location: ClampId, x_m: f64, y_b_pp_m: f64) -> ClampResult {
        let kind = location.kind();
        let s = BendingStrain::from_bending_amplitude(
            self.ps_factor_pa_per_m,
            y_b_pp_m,
            self.settings.strand_modulus_pa,
        );
        let counted = match kind {
            ClampKind::Suspension => self.settings.at_suspension,
            ClampKind::Damper => self.settings.at_damper,
        };
        ClampResult {
            location,
            kind,
            x_m,
            y_b_pp_m,
            stress_zp_pa: s.stress_zp_pa,
            strain_zp_ue: s.strain_zp_ue,
            strain_pp_ue: s.strain_pp_ue,
            ratio: s.ratio(&self.settings.limit),
            counted,
        }
    }
}

/// Bending amplitudes a response model found at one damper, per unit of
/// the balance's scale, and its power and counterweight motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DamperAmplitudes {
    /// The damper's number in the case (1-based).
    pub number: usize,
    pub x_m: f64,
    /// y_b peak-to-peak at 89 mm on the outer and the inner side.
    pub y_b_pp_m: [f64; 2],
    pub power_w: f64,
    pub counterweight_zp_m: [f64; 2],
}

/// One resonance's report, built clamp by clamp in the order the model
/// visits them, then finished with the balance.
pub(crate) struct ResonanceReport<'a> {
    evaluator: &'a ClampEvaluator,
    clamps: Vec<ClampResult>,
    dampers: Vec<DamperResult>,
}

impl<'a> ResonanceReport<'a> {
    pub fn new(evaluator: &'a ClampEvaluator) -> Self {
        ResonanceReport {
            evaluator,
            clamps: Vec::new(),
            dampers: Vec::new(),
        }
    }

    /// The suspension clamp of `end` at `x_m` with its bending amplitude.
    pub fn suspension(&mut self, end: End, x_m: f64, y_b_pp_m: f64) {
        self.clamps.push(
            self.evaluator
                .evaluate(ClampId::Suspension(end), x_m, y_b_pp_m),
        );
    }

    /// Both sides of a damper clamp (outer first), its power and counterweights.
    pub fn damper(&mut self, d: DamperAmplitudes) {
        let number = d.number;
        for (side, y_b) in [DamperSide::Outer, DamperSide::Inner]
            .into_iter()
            .zip(d.y_b_pp_m)
        {
            self.clamps.push(
                self.evaluator
                    .evaluate(ClampId::Damper { number, side }, d.x_m, y_b),
            );
        }
        self.dampers.push(DamperResult {
            index: number,
            power_w: d.power_w,
            counterweight_zp_m: d.counterweight_zp_m,
        });
    }

    /// The result at frequency `f` with the balance found there.
    pub fn finish(self, f: f64, y_max_zp_m: f64, balance: &Balance) -> ResonanceResult {
        ResonanceResult {
            frequency_hz: f,
            wind_speed_m_s: self.evaluator.settings.speed_at(f),
            y_max_zp_m,
            wind_limited: balance.status == BalanceStatus::WindLimited,
            status: balance.status,
            clamps: self.clamps,
            dampers: self.dampers,
            power_w: balance.powers,
            reflection_abs: None,
            envelope_end_mid_ratio: None,
            damper_local: None,
        }
    }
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

/// The `count` frequencies that govern a response: the local maxima over
/// frequency of the worst counted ratio, largest first, with the largest
/// loop amplitude there (where the harmonic balance starts).
pub fn governing_frequencies(response: &SpanResponse, count: usize) -> Vec<(f64, f64)> {
    governing_rows(response, count)
        .into_iter()
        .map(|i| {
            let r = &response.resonances[i];
            (r.frequency_hz, r.y_max_zp_m)
        })
        .collect()
}

/// Indices in `response.resonances` of the `count` governing frequencies:
/// the local maxima over frequency of the worst counted ratio (a row
/// vibrates, and is at least its neighbours), largest first. When anything
/// vibrates, the first is the row [`SpanResponse::worst`] reports.
pub fn governing_rows(response: &SpanResponse, count: usize) -> Vec<usize> {
    let worst: Vec<f64> = response
        .resonances
        .iter()
        .map(|r| {
            r.clamps
                .iter()
                .filter(|c| c.counted)
                .map(|c| c.ratio)
                .fold(0.0, f64::max)
        })
        .collect();
    let n = worst.len();
    let mut peaks: Vec<usize> = (0..n)
        .filter(|&i| {
            worst[i] > 0.0
                && (i == 0 || worst[i] >= worst[i - 1])
                && (i + 1 == n || worst[i] >= worst[i + 1])
        })
        .collect();
    peaks.sort_by(|&a, &b| worst[b].total_cmp(&worst[a]));
    peaks.truncate(count);
    peaks
}
