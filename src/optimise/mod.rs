//! Damper placement optimiser: for every damper count per end, the design
//! (positions, masses or models, orientation) with the lowest worst strain
//! ratio over the band, every scenario and every counted clamp; then the
//! recommendation — the fewest dampers meeting 1 − margin — beside the rules
//! of thumb scored on the same model. Search on the judge (the travelling-wave
//! model, docs/physics.md §7a); every reported design also carries its ratio
//! on the modal model (7b) and on the harmonic balance at the judge's
//! governing frequencies (7c), and is judged on the worse of 7a and 7c when
//! 7c is more than 5 % above (docs/physics.md §10).

pub mod baselines;
pub mod control;
pub mod objective;
pub mod search;
pub mod space;
pub mod spec;

use crate::fem::mesh::MeshSpec;
use crate::fem::waves::loop_length_m;
use crate::model::standards::REPORT_BAND_POINTS;
use crate::model::{Damper, End, Span};
use baselines::{baselines, per_end, BaselineDesign};
use control::Progress;
use objective::{EvalError, Objective, ScenarioModel};
use rayon::prelude::*;
use serde::Serialize;
use space::{DesignSpace, Slot};
use spec::{Candidates, SearchSpec};

/// Trust-region SLP iterations from each starting design.
const SLP_ITERATIONS: usize = 12;

/// Runners-up of the swarm kept per count, in case the harmonic balance
/// flags the leader.
const ALTERNATES: usize = 2;

/// The damper of an entry: a catalogue id, or the whole damper (a mass split).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DamperModel {
    Catalogue(String),
    Custom(Damper),
}

/// A damper as a case entry (docs/interfaces.md "optimisation request/result"),
/// ready to paste into a case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DamperEntry {
    pub damper: DamperModel,
    pub end: End,
    pub distance_m: f64,
    pub outer_arm: String,
}

/// Above this ratio of 7c to 7a a design is flagged and judged on 7c
/// (docs/physics.md §7c, issue 9).
const HARMONIC_FLAG_RATIO: f64 = 1.05;

/// A design's worst ratio in each response model (docs/physics.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModelRatios {
    /// The judge, at the report's frequency resolution.
    pub travelling_wave: f64,
    /// Damped modes of the whole span (with `search.verify`).
    pub modal: Option<f64>,
    /// The harmonic balance at the judge's governing frequencies (with `search.verify`).
    pub harmonic_balance: Option<f64>,
    /// 7c is more than 5 % above 7a: the design is judged on 7c.
    pub harmonic_above_judge: bool,
}

impl ModelRatios {
    /// The ratio the design is judged on: 7a, or 7c where it flags 7a.
    pub fn judged(&self) -> f64 {
        match self.harmonic_balance {
            Some(h) if self.harmonic_above_judge => h.max(self.travelling_wave),
            _ => self.travelling_wave,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CountResult {
    pub per_end: [usize; 2],
    pub dampers: Vec<DamperEntry>,
    /// The judged worst ratio (`ratios.judged()`).
    pub worst_ratio: f64,
    pub ratios: ModelRatios,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineResult {
    pub name: String,
    pub per_end: [usize; 2],
    pub dampers: Vec<DamperEntry>,
    /// The judged worst ratio (`ratios.judged()`).
    pub worst_ratio: f64,
    pub ratios: ModelRatios,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recommended {
    pub per_end: [usize; 2],
    pub dampers: Vec<DamperEntry>,
    /// The judged worst ratio: 7a, or 7c where it flags 7a.
    pub worst_ratio: f64,
    pub ratios: ModelRatios,
    /// Whether it meets 1 − margin; false means no count searched did, and
    /// this is the best found.
    pub meets_margin: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimisationResult {
    pub recommended: Option<Recommended>,
    pub by_count: Vec<CountResult>,
    pub baselines: Vec<BaselineResult>,
    pub scenarios: Vec<String>,
    pub margin: f64,
    pub distance_m: [f64; 2],
    pub min_spacing_m: f64,
    pub seed: u64,
    pub evaluations: u64,
    /// What the search could not do (a count that does not fit), one
    /// sentence each, for the answer's assumptions.
    #[serde(skip)]
    pub notes: Vec<String>,
}

/// Everything the optimiser needs, resolved.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The span without dampers.
    pub span: Span,
    pub spec: SearchSpec,
    pub scenarios: Vec<ScenarioModel>,
    pub mesh: MeshSpec,
}

/// The default distance range: from past the longest arm to one loop at the
/// lowest band frequency (capped at a quarter of the span).
pub(crate) fn default_distance_m(span: &Span, candidates: &Candidates, lowest_hz: f64) -> [f64; 2] {
    let longest = candidates.longest_arm_m();
    let c = &span.conductor;
    let lo = (longest + 0.05).max(0.3);
    let loop_m = loop_length_m(span.tension_n, c.ei_min_nm2, c.mass_kg_m, lowest_hz);
    let hi = if loop_m.is_finite() {
        loop_m.min(0.25 * span.length_m)
    } else {
        0.25 * span.length_m
    };
    [lo, hi.max(lo + 0.1)]
}

fn entries(slots: &[Slot]) -> Vec<DamperEntry> {
    slots
        .iter()
        .map(|s| DamperEntry {
            damper: match &s.damper.id {
                Some(id) => DamperModel::Catalogue(id.clone()),
                None => DamperModel::Custom(s.damper.clone()),
            },
            end: s.end,
            distance_m: s.distance_m,
            outer_arm: s.damper.arms[s.outer_arm].name.clone(),
        })
        .collect()
}

/// Runs the optimisation. Stops with `EvalError::Cancelled` when the token is set.
pub fn optimise(
    problem: Problem,
    cancel: &control::CancelToken,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<OptimisationResult, EvalError> {
    let Problem {
        span,
        spec,
        scenarios,
        mesh,
    } = problem;
    let scenario_labels: Vec<String> = scenarios.iter().map(|s| s.label.clone()).collect();
    let rules = rules_of_thumb(&span, &spec, &scenarios[0]);
    let objective = Objective::new(span, scenarios, mesh, cancel, on_progress);
    let mut notes = Vec::new();
    let found = search_every_count(&objective, &spec, &rules, &mut notes)?;

    // Report: each count's design and the rules of thumb, on the judge at
    // report resolution and, if asked, the cross-checks.
    objective.begin_stage(0.8, 0.2, 1);
    let target = 1.0 - spec.margin;
    // Designs in parallel as well as their scenarios: the cross-checks are
    // most of the report's cost, and 3 scenarios alone leave a core idle.
    let by_count = found
        .par_iter()
        .map(|(space, candidates)| report_count(&objective, &spec, space, candidates, target))
        .collect::<Result<Vec<_>, _>>()?;
    let baseline_results = rules
        .par_iter()
        .map(|rule| {
            let ratios = score(&objective, spec.verify, &rule.slots)?;
            Ok(BaselineResult {
                name: rule.name.clone(),
                per_end: per_end(&rule.slots),
                dampers: entries(&rule.slots),
                worst_ratio: ratios.judged(),
                ratios,
            })
        })
        .collect::<Result<Vec<_>, EvalError>>()?;
    let recommended = recommend(&by_count, target);
    on_progress(Progress {
        fraction: 1.0,
        evaluations: objective.evaluations(),
        best_ratio: recommended.as_ref().map(|r| r.worst_ratio),
    });
    Ok(OptimisationResult {
        recommended,
        by_count,
        baselines: baseline_results,
        scenarios: scenario_labels,
        margin: spec.margin,
        distance_m: spec.distance_m,
        min_spacing_m: spec.min_spacing_m,
        seed: spec.seed,
        evaluations: objective.evaluations(),
        notes,
    })
}

/// The rules of thumb with the first candidate, at the first scenario's
/// tension and wind.
fn rules_of_thumb(span: &Span, spec: &SearchSpec, base: &ScenarioModel) -> Vec<BaselineDesign> {
    // The first candidate model, or the mass split's base.
    spec.candidates
        .dampers()
        .next()
        .map(|d| {
            let mut s = span.clone();
            s.tension_n = base.tension_n;
            baselines(&s, d, base.settings.strouhal, base.settings.speed_m_s)
        })
        .unwrap_or_default()
}

/// Every count 0 (bare) ..= max per end that fits: its design space and its
/// refined designs, best first on the judge, then the swarm's runners-up.
#[allow(clippy::type_complexity)]
fn search_every_count(
    objective: &Objective,
    spec: &SearchSpec,
    rules: &[BaselineDesign],
    notes: &mut Vec<String>,
) -> Result<Vec<(DesignSpace, Vec<Vec<Slot>>)>, EvalError> {
    let counts: Vec<usize> = (0..=spec.max_per_end).collect();
    let share = 0.8 / counts.len() as f64;
    let mut found = Vec::new();
    for (i, &n) in counts.iter().enumerate() {
        let space = DesignSpace::new(spec, [n, n]);
        if !space.feasible() {
            notes.push(format!(
                "{n} dampers per end do not fit in [{:.2}, {:.2}] m at {:.2} m spacing: not searched",
                spec.distance_m[0], spec.distance_m[1], spec.min_spacing_m
            ));
            continue;
        }
        let d = space.dimension() as u64;
        let planned = (spec.particles as u64) * (spec.iterations as u64 + 1)
            + SLP_ITERATIONS as u64 * (d + 2) * 2;
        objective.begin_stage(i as f64 * share, share, planned);
        if n == 0 {
            found.push((space, vec![Vec::new()]));
            continue;
        }
        let slots = search_count(objective, spec, &space, n, rules)?;
        found.push((space, slots));
    }
    Ok(found)
}

/// One count: a swarm, then SLP refinement from its leader and from each
/// rule of thumb with this count (so the result is never worse than them).
fn search_count(
    objective: &Objective,
    spec: &SearchSpec,
    space: &DesignSpace,
    n: usize,
    rules: &[BaselineDesign],
) -> Result<Vec<Vec<Slot>>, EvalError> {
    let swarm = search::global_search(
        objective,
        space,
        spec.seed.wrapping_add(n as u64),
        spec.particles,
        spec.iterations,
        ALTERNATES,
    )?;
    let mut designs = vec![search::refine(
        objective,
        space,
        &swarm[0].0,
        SLP_ITERATIONS,
    )?];
    for rule in rules.iter().filter(|r| per_end(&r.slots) == [n, n]) {
        designs.push(search::refine(
            objective,
            space,
            &space.encode(&rule.slots),
            SLP_ITERATIONS,
        )?);
    }
    designs.sort_by(|a, b| a.1.worst.total_cmp(&b.1.worst));
    let mut slots: Vec<Vec<Slot>> = designs.iter().map(|(x, _)| space.decode(x)).collect();
    // Distinct runners-up of the swarm, kept unrefined in case the
    // harmonic balance flags the leader.
    slots.extend(swarm.iter().skip(1).map(|(x, _)| space.decode(x)));
    Ok(slots)
}

/// A design's ratios: the judge at report resolution and, when verifying,
/// the modal model and the harmonic balance.
fn score(objective: &Objective, verify: bool, slots: &[Slot]) -> Result<ModelRatios, EvalError> {
    let (travelling_wave, checks) = objective.report_ratios(slots, REPORT_BAND_POINTS, verify)?;
    let (modal, harmonic_balance) = (checks.map(|c| c.0), checks.map(|c| c.1));
    Ok(ModelRatios {
        travelling_wave,
        modal,
        harmonic_balance,
        harmonic_above_judge: harmonic_balance
            .is_some_and(|h| h > HARMONIC_FLAG_RATIO * travelling_wave),
    })
}

/// The reported design of one count. When the judge says the leader meets
/// the target but the harmonic balance flags it, the other candidates are
/// scored too and the best judged one kept: this count could be the
/// recommendation.
fn report_count(
    objective: &Objective,
    spec: &SearchSpec,
    space: &DesignSpace,
    candidates: &[Vec<Slot>],
    target: f64,
) -> Result<CountResult, EvalError> {
    let mut ratios = score(objective, spec.verify, &candidates[0])?;
    let mut pick = 0;
    if ratios.harmonic_above_judge && ratios.travelling_wave <= target && ratios.judged() > target {
        for (k, c) in candidates.iter().enumerate().skip(1) {
            let other = score(objective, spec.verify, c)?;
            if other.judged() < ratios.judged() {
                (ratios, pick) = (other, k);
            }
        }
    }
    Ok(CountResult {
        per_end: space.per_end,
        dampers: entries(&candidates[pick]),
        worst_ratio: ratios.judged(),
        ratios,
    })
}

/// The fewest dampers meeting the target on the judged ratio, else the
/// best found (flagged as not meeting the margin).
fn recommend(by_count: &[CountResult], target: f64) -> Option<Recommended> {
    let judged = |c: &CountResult| c.worst_ratio;
    let meeting = by_count.iter().find(|c| judged(c) <= target);
    match meeting {
        Some(c) => Some((c, true)),
        None => by_count
            .iter()
            .min_by(|a, b| judged(a).total_cmp(&judged(b)))
            .map(|c| (c, false)),
    }
    .map(|(c, meets)| Recommended {
        per_end: c.per_end,
        dampers: c.dampers.clone(),
        worst_ratio: judged(c),
        ratios: c.ratios,
        meets_margin: meets,
    })
}
