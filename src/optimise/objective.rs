//! The optimiser's objectives, all on the judge (the travelling-wave model,
//! docs/physics.md §7a): the robust one (`robust`: the worst strain ratio
//! over placement tolerance, tension band and wind guard, every scenario and
//! every counted clamp, docs/physics.md §10), the global search's cheaper
//! view of it (the design as printed at the tension band's edges), and the
//! design as printed with its cross-checks (7b, 7c). Each also gives the
//! whole vector of ratios, which the minimax refinement linearises as its
//! constraints. Counts evaluations, reports progress (phase, ETA, the best
//! verified design) and honours cancellation.

use super::control::{BestSoFar, CancelToken, Progress};
use super::robust::{self, RobustCase, RobustEvaluation, Robustness, Sampling};
use super::space::{place_slots, Slot};
use crate::aeolian::harmonic;
use crate::aeolian::modal::modal_response;
use crate::aeolian::response::SpanResponse;
use crate::aeolian::settings::AeolianSettings;
use crate::aeolian::travelling::{band_grid, judge};
use crate::aeolian::ResponseError;
use crate::fem::mesh::MeshSpec;
use crate::model::standards::{GOVERNING_FREQUENCIES, REPORT_BAND_POINTS, SEARCH_BAND_POINTS};
use crate::model::Span;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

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
    pub robustness: Robustness,
    /// The global search's cases (the tension band's edges, the guarded
    /// band; the design as printed), and the robust objective's while
    /// searching and as reported.
    nominal_cases: Vec<RobustCase>,
    search_cases: Vec<RobustCase>,
    report_cases: Vec<RobustCase>,
    evaluations: AtomicU64,
    progress: Mutex<ProgressState>,
    started: Instant,
}

/// Where the job stands, for its progress reports.
#[derive(Debug, Default)]
struct ProgressState {
    phase: String,
    /// The current phase starts at `start` and makes up `share` of the job:
    /// `planned` evaluations, done when the count reaches `until`.
    start: f64,
    share: f64,
    planned: u64,
    until: u64,
    /// The last fraction reported (it never goes back).
    fraction: f64,
    best: Option<BestSoFar>,
}

/// Frequencies per band and samples of the tolerance box and tension band:
/// the search's (edges and corners, 32 frequencies) or the report's (3
/// levels per damper and the band's centre, 120 frequencies).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    Search,
    Report,
    /// The report's frequencies and tensions, each damper on a k-point grid
    /// across its tolerance: the check of the sampling.
    ReportOnGrid(usize),
}

/// Ratios of one design: the worst and every (case, frequency, clamp) value.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    pub worst: f64,
    pub ratios: Vec<f64>,
}

impl From<RobustEvaluation> for Evaluation {
    fn from(r: RobustEvaluation) -> Self {
        Evaluation {
            worst: r.worst,
            ratios: r.ratios,
        }
    }
}

impl<'a> Objective<'a> {
    pub fn new(
        span: Span,
        scenarios: Vec<ScenarioModel>,
        mesh: MeshSpec,
        robustness: Robustness,
        cancel: &'a CancelToken,
        on_progress: &'a (dyn Fn(Progress) + Sync),
    ) -> Self {
        let nominal_cases = robust::robust_cases(
            &scenarios,
            &robustness,
            SEARCH_BAND_POINTS,
            Sampling::Search,
        );
        let search_cases = robust::robust_cases(
            &scenarios,
            &robustness,
            SEARCH_BAND_POINTS,
            Sampling::Search,
        );
        let report_cases =
            robust::robust_cases(&scenarios, &robustness, REPORT_BAND_POINTS, Sampling::Full);
        Objective {
            span,
            scenarios,
            mesh,
            cancel,
            on_progress,
            robustness,
            nominal_cases,
            search_cases,
            report_cases,
            evaluations: AtomicU64::new(0),
            progress: Mutex::new(ProgressState {
                share: 1.0,
                planned: 1,
                until: 1,
                ..ProgressState::default()
            }),
            started: Instant::now(),
        }
    }

    /// The same objective with other scenarios (its own count and progress).
    pub(crate) fn with_scenarios(&self, scenarios: Vec<ScenarioModel>) -> Objective<'a> {
        Objective::new(
            self.span.clone(),
            scenarios,
            self.mesh.clone(),
            self.robustness,
            self.cancel,
            self.on_progress,
        )
    }

    pub fn evaluations(&self) -> u64 {
        self.evaluations.load(Ordering::Relaxed)
    }

    /// Declares the phase `name`: the next `planned` evaluations make up
    /// `share` of the job, starting at fraction `start`.
    pub(crate) fn begin_stage(&self, name: &str, start: f64, share: f64, planned: u64) {
        if let Ok(mut s) = self.progress.lock() {
            s.phase = name.to_string();
            s.start = start;
            s.share = share;
            s.planned = planned.max(1);
            s.until = s.planned + self.evaluations();
        }
        self.report_progress(self.evaluations());
    }

    /// A design on the robust objective (`robust`): every placement variant,
    /// every tension of every scenario's band, the band with its guard;
    /// cases in parallel.
    pub(crate) fn robust(
        &self,
        slots: &[Slot],
        resolution: Resolution,
    ) -> Result<RobustEvaluation, EvalError> {
        let (cases, sampling) = match resolution {
            Resolution::Search => (&self.search_cases, Sampling::Search),
            Resolution::Report => (&self.report_cases, Sampling::Full),
            Resolution::ReportOnGrid(k) => (&self.report_cases, Sampling::Grid(k)),
        };
        self.run_cases(
            slots,
            cases,
            self.robustness.placement_tolerance_m,
            sampling,
        )
    }

    /// The design's placement variants judged at every case, in parallel.
    fn run_cases(
        &self,
        slots: &[Slot],
        cases: &[RobustCase],
        tolerance_m: f64,
        sampling: Sampling,
    ) -> Result<RobustEvaluation, EvalError> {
        if self.cancel.is_cancelled() {
            return Err(EvalError::Cancelled);
        }
        let variants = robust::placement_variants(slots, tolerance_m, sampling);
        let per_case = cases
            .par_iter()
            .map(|case| robust::case_rows(&self.span, case, &variants, &self.mesh))
            .collect::<Result<Vec<_>, ResponseError>>()?;
        let labels: Vec<String> = self.scenarios.iter().map(|s| s.label.clone()).collect();
        let result = robust::collect(cases, &labels, &variants, per_case)?;
        self.record(result.worst);
        Ok(result)
    }

    /// The global search's objective: the design as printed at the edges of
    /// each scenario's tension band, on the band with its guard, peaks
    /// refined (the robust objective without the placement tolerance: a
    /// tension band moves every loop length as a few centimetres of
    /// placement would, at a placement variant's cost).
    pub(crate) fn evaluate(&self, slots: &[Slot]) -> Result<Evaluation, EvalError> {
        self.run_cases(slots, &self.nominal_cases, 0.0, Sampling::Full)
            .map(Evaluation::from)
    }

    /// The robust objective as the local search sees it.
    pub(crate) fn evaluate_robust(&self, slots: &[Slot]) -> Result<Evaluation, EvalError> {
        self.robust(slots, Resolution::Search).map(Evaluation::from)
    }

    fn record(&self, _worst: f64) {
        let n = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        // Report every 16 evaluations; the service throttles storage itself.
        if n.is_multiple_of(16) {
            self.report_progress(n);
        }
    }

    /// The fraction done (never going back), the phase, an ETA at the pace
    /// so far and the best verified design, to the caller.
    fn report_progress(&self, n: u64) {
        let Ok(mut state) = self.progress.lock() else {
            return;
        };
        let done = 1.0 - (state.until as f64 - n as f64).max(0.0) / (state.planned as f64).max(1.0);
        let fraction = (state.start + state.share * done.clamp(0.0, 1.0))
            .min(0.99)
            .max(state.fraction);
        state.fraction = fraction;
        let elapsed_s = self.started.elapsed().as_secs_f64();
        let eta_s = (fraction > 0.02).then(|| elapsed_s * (1.0 - fraction) / fraction);
        (self.on_progress)(Progress {
            fraction,
            evaluations: n,
            best_ratio: state.best.as_ref().map(|b| b.worst_ratio),
            phase: state.phase.clone(),
            eta_s,
            best: state.best.clone(),
            spans: None,
        });
    }

    /// A verified design (rounded, at report resolution): kept as the best
    /// so far when it is better, and reported at once.
    pub(crate) fn verified(&self, design: BestSoFar) {
        if let Ok(mut state) = self.progress.lock() {
            if state
                .best
                .as_ref()
                .is_none_or(|b| design.worst_ratio < b.worst_ratio)
            {
                state.best = Some(design);
            }
        }
        self.report_progress(self.evaluations());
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
