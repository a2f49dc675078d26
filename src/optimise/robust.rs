//! The robust objective (docs/physics.md §10, "robust objective"): a design
//! is judged on its worst ratio over what varies in the field, not at the
//! one point printed on the drawing:
//! - every damper anywhere within ±`placement_tolerance_m` of its distance
//!   (installers place dampers to a few centimetres);
//! - each scenario's tension anywhere in ±`tension_band_n` (it moves with
//!   temperature and creep);
//! - the wind band's top raised by `guard_m_s` (the band's edge is a
//!   convention, not a wall), the guard's worst reported on its own.
//!
//! Sampling. Tension: the band's two edges and the scenario's own. Placement:
//! per end, every damper at −, 0 and + its tolerance (the 3ⁿ points of the
//! box: corners, edge midpoints, centre; above two per end its corners,
//! centre and each damper alone at ±), each end independently of the
//! other (the judge pairs every end variant with the other end's most
//! reflecting one, `worst_over_variants`). While the search runs, the band's
//! edges and the box's corners only ([`Sampling::Search`]): the worst of a
//! smooth function over a small box or band is on its boundary unless it
//! peaks inside, and every design reported is judged on the full set. Over ±5 cm
//! the clamp fields are smooth in each damper's position (a loop in the
//! band is ≥ 1 m), so the worst of the box sits at its corners except where
//! a field peaks inside it, and the midpoints catch those peaks;
//! tests/optimiser/robust_box.rs compares the sampled worst with a fine
//! scan of the box.

use super::objective::{EvalError, ScenarioModel};
use super::space::{place_slots, Slot};
use crate::aeolian::response::ClampId;
use crate::aeolian::settings::AeolianSettings;
use crate::aeolian::travelling::{band_grid, judge, worst_over_variants, TravellingWaveModel};
use crate::aeolian::ResponseError;
use crate::fem::mesh::MeshSpec;
use crate::model::{End, Span};
use serde::Serialize;

/// What varies in the field, as the search was asked to survive it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robustness {
    /// Every damper anywhere within ± this of its distance, m.
    pub placement_tolerance_m: f64,
    /// Each scenario's tension anywhere within ± this, N.
    pub tension_band_n: f64,
    /// The wind band's top raised by this, m/s.
    pub guard_m_s: f64,
}

impl Robustness {
    /// No tolerance, no band, no guard: the nominal design.
    pub const NOMINAL: Robustness = Robustness {
        placement_tolerance_m: 0.0,
        tension_band_n: 0.0,
        guard_m_s: 0.0,
    };
}

/// Within this fraction of a band edge, a design's worst is flagged.
pub const BAND_EDGE_FRACTION: f64 = 0.02;

/// One tension of one scenario, on the band with its guard.
#[derive(Debug, Clone)]
pub(crate) struct RobustCase {
    pub scenario: usize,
    pub tension_n: f64,
    /// The scenario's settings with the guard added to the band's top.
    pub settings: AeolianSettings,
    pub grid_hz: Vec<f64>,
    /// The band as asked, m/s (the guard lies above `[1]`).
    pub band_m_s: [f64; 2],
}

/// Which samples of the tolerance box and the tension band are judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sampling {
    /// The corners of the box and the edges of the band (the search).
    Search,
    /// Every damper at −, 0 and + its tolerance (3ⁿ per end, the corners,
    /// edge midpoints and centre of the box; above two per end the corners,
    /// the centre and each damper alone at ±) and the band's centre too:
    /// every design reported.
    Full,
    /// A k-point grid across ±tolerance on each damper of an end (k^n
    /// variants): the fine scan that checks the other two
    /// (tests/optimiser/robust_box.rs).
    Grid(usize),
}

/// Every (scenario, tension) the robust objective visits, on `points`
/// frequencies across the band as asked and as many more, at the same
/// spacing, across the guard.
pub(crate) fn robust_cases(
    scenarios: &[ScenarioModel],
    robustness: &Robustness,
    points: usize,
    sampling: Sampling,
) -> Vec<RobustCase> {
    let mut cases = Vec::new();
    for (i, sc) in scenarios.iter().enumerate() {
        let band_m_s = sc.settings.speed_m_s;
        let mut settings = sc.settings.clone();
        settings.speed_m_s[1] += robustness.guard_m_s.max(0.0);
        let widened = (settings.speed_m_s[1] / band_m_s[0]).ln() / (band_m_s[1] / band_m_s[0]).ln();
        let grid_hz = band_grid(&settings, (points as f64 * widened).ceil() as usize);
        for tension_n in tension_samples(sc.tension_n, robustness.tension_band_n, sampling) {
            cases.push(RobustCase {
                scenario: i,
                tension_n,
                settings: settings.clone(),
                grid_hz: grid_hz.clone(),
                band_m_s,
            });
        }
    }
    cases
}

/// The scenario's tension (with `Sampling::Full`) and the edges of its
/// band (those above zero).
fn tension_samples(tension_n: f64, band_n: f64, sampling: Sampling) -> Vec<f64> {
    if band_n <= 0.0 {
        return vec![tension_n];
    }
    let centre = (sampling == Sampling::Full).then_some(tension_n);
    centre
        .into_iter()
        .chain([tension_n - band_n, tension_n + band_n])
        .filter(|t| *t > 0.0)
        .collect()
}

/// Offsets of n dampers of one end, m: the 2ⁿ corners of the box
/// ±tolerance (`Search`), every point of the 3ⁿ grid (`Full`), or of a
/// finer one (`Grid`).
pub(crate) fn placement_offsets(n: usize, tolerance_m: f64, sampling: Sampling) -> Vec<Vec<f64>> {
    let centre = vec![vec![0.0; n]];
    if tolerance_m <= 0.0 || n == 0 {
        return centre;
    }
    match sampling {
        Sampling::Grid(k) => return grid_offsets(n, k.max(2), tolerance_m),
        Sampling::Full if n <= FULL_GRID_UP_TO => return grid_offsets(n, 3, tolerance_m),
        Sampling::Full => return corners_centre_and_axes(n, tolerance_m),
        Sampling::Search => {}
    }
    corners(n, tolerance_m)
}

/// Dampers per end up to which a reported design is judged on the whole
/// 3ⁿ grid; above, on its corners, centre and each damper alone at ±
/// (2ⁿ + 2n + 1 points: 15 for three, 25 for four, against 27 and 81).
const FULL_GRID_UP_TO: usize = 2;

fn corners_centre_and_axes(n: usize, tolerance_m: f64) -> Vec<Vec<f64>> {
    let mut list = vec![vec![0.0; n]];
    for k in 0..n {
        for sign in [-1.0, 1.0] {
            let mut o = vec![0.0; n];
            o[k] = sign * tolerance_m;
            list.push(o);
        }
    }
    list.extend(corners(n, tolerance_m));
    list
}

/// The 2ⁿ corners of the box ±tolerance.
fn corners(n: usize, tolerance_m: f64) -> Vec<Vec<f64>> {
    let mut list = Vec::new();
    for corner in 0..(1usize << n) {
        list.push(
            (0..n)
                .map(|k| {
                    if corner >> k & 1 == 1 {
                        tolerance_m
                    } else {
                        -tolerance_m
                    }
                })
                .collect(),
        );
    }
    list
}

/// Every point of a k-point grid across ±tolerance on each of n dampers.
fn grid_offsets(n: usize, k: usize, tolerance_m: f64) -> Vec<Vec<f64>> {
    let level = |i: usize| -tolerance_m + 2.0 * tolerance_m * i as f64 / (k - 1) as f64;
    (0..k.pow(n as u32))
        .map(|mut code| {
            (0..n)
                .map(|_| {
                    let i = code % k;
                    code /= k;
                    level(i)
                })
                .collect()
        })
        .collect()
}

/// The design's placement variants: variant k moves end A's dampers by its
/// k-th offset and end B's by its own k-th (cycling the shorter list), each
/// toward mid-span when positive. The judge takes the ends independently,
/// so pairing k with k loses no combination.
pub(crate) fn placement_variants(
    slots: &[Slot],
    tolerance_m: f64,
    sampling: Sampling,
) -> Vec<(Vec<Slot>, Vec<f64>)> {
    let per_end = |end: End| -> Vec<usize> {
        let mut idx: Vec<usize> = (0..slots.len()).filter(|&i| slots[i].end == end).collect();
        idx.sort_by(|&a, &b| slots[a].distance_m.total_cmp(&slots[b].distance_m));
        idx
    };
    let ends = [per_end(End::A), per_end(End::B)];
    let offsets = ends
        .clone()
        .map(|e| placement_offsets(e.len(), tolerance_m, sampling));
    let count = offsets[0].len().max(offsets[1].len());
    (0..count)
        .map(|k| {
            let mut moved = slots.to_vec();
            let mut shifts = vec![0.0; slots.len()];
            for (j, idx) in ends.iter().enumerate() {
                let o = &offsets[j][k % offsets[j].len()];
                for (rank, &i) in idx.iter().enumerate() {
                    moved[i].distance_m += o[rank];
                    shifts[i] = o[rank];
                }
            }
            (moved, shifts)
        })
        .collect()
}

/// Where and when a design is worst.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstCase {
    pub ratio: f64,
    /// The scenario's label.
    pub scenario: String,
    pub tension_n: f64,
    pub frequency_hz: f64,
    pub wind_speed_m_s: f64,
    /// The clamp, as the response names it ("damper 3 outer": the dampers
    /// numbered along the span from end A).
    pub clamp: ClampId,
    /// Each damper's offset from its printed distance in that case, m
    /// (positive toward mid-span), in the order of the design's dampers.
    pub offsets_m: Vec<f64>,
    /// Above the band's top, inside the guard.
    pub in_guard: bool,
}

/// A design on the robust objective: the worst and every ratio (the local
/// refinement's constraints), and where the worst is.
#[derive(Debug, Clone)]
pub(crate) struct RobustEvaluation {
    pub worst: f64,
    pub ratios: Vec<f64>,
    pub at: Option<WorstCase>,
    /// The worst above the band's top (inside the guard).
    pub guard: Option<WorstCase>,
}

/// One case's clamp rows: per frequency, per clamp, (ratio, variant).
type CaseRows = Vec<(f64, f64, Vec<(ClampId, f64, usize)>)>;

/// The design's worst over the variants at one case: the judge over end
/// variants, or (a span too short for end models) each variant judged whole.
pub(crate) fn case_rows(
    span: &Span,
    case: &RobustCase,
    variants: &[(Vec<Slot>, Vec<f64>)],
    mesh: &MeshSpec,
) -> Result<CaseRows, ResponseError> {
    let spans: Vec<Span> = variants
        .iter()
        .map(|(slots, _)| {
            let mut s = place_slots(span, slots);
            s.tension_n = case.tension_n;
            s
        })
        .collect();
    if case.tension_n > 0.0 {
        let models = spans
            .iter()
            .map(|s| TravellingWaveModel::new(s, mesh))
            .collect::<Result<Vec<_>, _>>()?;
        if !models.iter().any(TravellingWaveModel::ends_overlap) {
            let rows = worst_over_variants(&models, &case.settings, &case.grid_hz)?;
            return Ok(rows
                .into_iter()
                .map(|r| {
                    let clamps = r
                        .clamps
                        .iter()
                        .filter(|c| c.counted)
                        .map(|c| (c.location, c.ratio, c.variant))
                        .collect();
                    (r.frequency_hz, r.wind_speed_m_s, clamps)
                })
                .collect());
        }
    }
    whole_variants(&spans, case, mesh)
}

/// Each variant judged whole (the modal model on a short span), the worst
/// kept per frequency and clamp.
fn whole_variants(
    spans: &[Span],
    case: &RobustCase,
    mesh: &MeshSpec,
) -> Result<CaseRows, ResponseError> {
    let mut rows: CaseRows = Vec::new();
    for (k, s) in spans.iter().enumerate() {
        let r = judge(s, &case.settings, mesh, &case.grid_hz, &[])?.response;
        for (i, res) in r.resonances.iter().enumerate() {
            let clamps: Vec<(ClampId, f64, usize)> = res
                .clamps
                .iter()
                .filter(|c| c.counted)
                .map(|c| (c.location, c.ratio, k))
                .collect();
            match rows.get_mut(i) {
                Some(row) if row.0 == res.frequency_hz => {
                    for (w, c) in row.2.iter_mut().zip(clamps) {
                        if c.1 > w.1 {
                            *w = c;
                        }
                    }
                }
                _ => rows.push((res.frequency_hz, res.wind_speed_m_s, clamps)),
            }
        }
    }
    Ok(rows)
}

/// Folds every case's rows into the robust evaluation.
pub(crate) fn collect(
    cases: &[RobustCase],
    labels: &[String],
    variants: &[(Vec<Slot>, Vec<f64>)],
    per_case: Vec<CaseRows>,
) -> Result<RobustEvaluation, EvalError> {
    let mut ratios = Vec::new();
    let mut at: Option<WorstCase> = None;
    let mut guard: Option<WorstCase> = None;
    for (case, rows) in cases.iter().zip(per_case) {
        for (f, v, clamps) in rows {
            let in_guard = v > case.band_m_s[1] * (1.0 + 1e-12);
            for (clamp, ratio, k) in clamps {
                ratios.push(ratio);
                let better = |w: &Option<WorstCase>| w.as_ref().is_none_or(|w| ratio > w.ratio);
                let make = || WorstCase {
                    ratio,
                    scenario: labels.get(case.scenario).cloned().unwrap_or_default(),
                    tension_n: case.tension_n,
                    frequency_hz: f,
                    wind_speed_m_s: v,
                    clamp,
                    offsets_m: variants.get(k).map(|v| v.1.clone()).unwrap_or_default(),
                    in_guard,
                };
                if better(&at) {
                    at = Some(make());
                }
                if in_guard && better(&guard) {
                    guard = Some(make());
                }
            }
        }
    }
    let worst = ratios.iter().copied().fold(0.0, f64::max);
    Ok(RobustEvaluation {
        worst,
        ratios,
        at,
        guard,
    })
}

/// Whether the worst sits in the guard or within 2 % of a band edge.
pub fn near_band_edge(worst: &WorstCase, band_m_s: [f64; 2]) -> bool {
    worst.in_guard
        || worst.wind_speed_m_s >= band_m_s[1] * (1.0 - BAND_EDGE_FRACTION)
        || worst.wind_speed_m_s <= band_m_s[0] * (1.0 + BAND_EDGE_FRACTION)
}
