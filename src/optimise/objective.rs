//! The optimiser's objective: the worst strain ratio of a design over the
//! band, over every scenario and every counted clamp location, on the judge
//! (the travelling-wave model, docs/physics.md §7a). Also the whole vector of those ratios, which the minimax refinement
//! linearises as its constraints. Counts evaluations and honours cancellation.

use super::control::{CancelToken, Progress};
use super::space::{place_slots, Slot};
use crate::aeolian::harmonic;
use crate::aeolian::modal::modal_response;
use crate::aeolian::response::SpanResponse;
use crate::aeolian::settings::AeolianSettings;
use crate::aeolian::travelling::{band_grid, judge};
use crate::aeolian::ResponseError;
use crate::fem::mesh::MeshSpec;
use crate::model::standards::GOVERNING_FREQUENCIES;
use crate::model::Span;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// One scenario ready to evaluate.
#[derive(Debug, Clone)]
pub struct ScenarioModel {
    pub label: String,
    pub tension_n: f64,
    pub settings: AeolianSettings,
    pub grid_hz: Vec<f64>,
}

/// Why an evaluation gave no number.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("cancelled")]
    Cancelled,
    /// The response model failed on a design.
    #[error("{0}")]
    Response(#[from] ResponseError),
    /// The global search itself failed (argmin's error, in its words).
    #[error("the search failed: {0}")]
    Search(String),
}

/// One scenario's worst ratio on the judge, and (modal, harmonic balance)
/// when cross-checked.
type ScenarioRatios = (f64, Option<(f64, f64)>);

pub(crate) struct Objective<'a> {
    /// The span without dampers.
    pub span: Span,
    pub scenarios: Vec<ScenarioModel>,
    pub mesh: MeshSpec,
    pub cancel: &'a CancelToken,
    pub on_progress: &'a (dyn Fn(Progress) + Sync),
    evaluations: AtomicU64,
    best: Mutex<Option<f64>>,
    /// Fraction of the work done before the current stage, and the stage's share.
    stage: Mutex<(f64, f64, u64)>,
}

/// Ratios of one design: the worst and every (scenario, frequency, location) value.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    pub worst: f64,
    pub ratios: Vec<f64>,
}

impl<'a> Objective<'a> {
    pub fn new(
        span: Span,
        scenarios: Vec<ScenarioModel>,
        mesh: MeshSpec,
        cancel: &'a CancelToken,
        on_progress: &'a (dyn Fn(Progress) + Sync),
    ) -> Self {
        Objective {
            span,
            scenarios,
            mesh,
            cancel,
            on_progress,
            evaluations: AtomicU64::new(0),
            best: Mutex::new(None),
            stage: Mutex::new((0.0, 1.0, 1)),
        }
    }

    pub fn evaluations(&self) -> u64 {
        self.evaluations.load(Ordering::Relaxed)
    }

    /// Declares that the next `planned` evaluations make up `share` of the
    /// job, starting at fraction `start`.
    pub(crate) fn begin_stage(&self, start: f64, share: f64, planned: u64) {
        if let Ok(mut s) = self.stage.lock() {
            *s = (start, share, planned.max(1) + self.evaluations());
        }
    }

    /// The worst ratio and all ratios of a design on the judge.
    pub(crate) fn evaluate(&self, slots: &[Slot]) -> Result<Evaluation, EvalError> {
        if self.cancel.is_cancelled() {
            return Err(EvalError::Cancelled);
        }
        let placed = place_slots(&self.span, slots);
        let per_scenario: Result<Vec<Vec<f64>>, ResponseError> = self
            .scenarios
            .par_iter()
            .map(|sc| {
                let mut span = placed.clone();
                span.tension_n = sc.tension_n;
                let r = judge(&span, &sc.settings, &self.mesh, &sc.grid_hz, &[])?.response;
                Ok(r.resonances
                    .iter()
                    .flat_map(|res| res.clamps.iter().filter(|c| c.counted).map(|c| c.ratio))
                    .collect())
            })
            .collect();
        let ratios: Vec<f64> = per_scenario?.concat();
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        self.record(worst);
        Ok(Evaluation { worst, ratios })
    }

    fn record(&self, worst: f64) {
        let n = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        let best = match self.best.lock() {
            Ok(mut b) => {
                if b.is_none_or(|v| worst < v) {
                    *b = Some(worst);
                }
                *b
            }
            Err(_) => None,
        };
        // Report every 16 evaluations; the service throttles storage itself.
        if n.is_multiple_of(16) {
            let fraction = match self.stage.lock() {
                Ok(s) => {
                    let (start, share, until) = *s;
                    let planned = (until as f64 - n as f64).max(0.0);
                    let done = 1.0 - planned / (until as f64).max(1.0);
                    (start + share * done.clamp(0.0, 1.0)).min(0.99)
                }
                Err(_) => 0.0,
            };
            (self.on_progress)(Progress {
                fraction,
                evaluations: n,
                best_ratio: best,
            });
        }
    }

    /// A design's worst ratio over the scenarios on the judge at `points`
    /// frequencies and, with `cross_check`, on the modal model (7b, whole
    /// band) and on the harmonic balance (7c) at the judge's governing
    /// frequencies (docs/physics.md §7); scenarios in parallel, the judge run
    /// once per scenario for both. The harmonic balance counts only where it
    /// found a self-consistent state.
    pub(crate) fn report_ratios(
        &self,
        slots: &[Slot],
        points: usize,
        cross_check: bool,
    ) -> Result<(f64, Option<(f64, f64)>), EvalError> {
        if self.cancel.is_cancelled() {
            return Err(EvalError::Cancelled);
        }
        let placed = place_slots(&self.span, slots);
        let per_scenario: Result<Vec<ScenarioRatios>, ResponseError> = self
            .scenarios
            .par_iter()
            .map(|sc| {
                let mut span = placed.clone();
                span.tension_n = sc.tension_n;
                let grid = band_grid(&sc.settings, points);
                let judged = judge(&span, &sc.settings, &self.mesh, &grid, &[])?.response;
                if !cross_check {
                    return Ok((judged.worst_ratio(), None));
                }
                let (modal, _) = modal_response(&span, &sc.settings, &self.mesh, &[])?;
                let harmonic = harmonic::at_governing_frequencies(
                    &span,
                    &sc.settings,
                    &self.mesh,
                    &judged,
                    GOVERNING_FREQUENCIES,
                    &[],
                )
                .into_iter()
                .filter_map(|(_, s)| s.ok())
                .map(|s| SpanResponse::new(vec![s.result]).worst_ratio())
                .fold(0.0, f64::max);
                Ok((judged.worst_ratio(), Some((modal.worst_ratio(), harmonic))))
            })
            .collect();
        let per_scenario = per_scenario?;
        let judge_worst = per_scenario.iter().map(|p| p.0).fold(0.0, f64::max);
        let checks = cross_check.then(|| {
            per_scenario
                .iter()
                .filter_map(|p| p.1)
                .fold((0.0f64, 0.0f64), |(a, b), (m, h)| (a.max(m), b.max(h)))
        });
        Ok((judge_worst, checks))
    }
}
