//! The operations every interface offers (the CLI and the HTTP service).
//!
//! Each operation is *prepared* once: the request text is parsed, resolved
//! through `input` and checked up to the computation. Preparation is the one
//! validation path: the CLI, the synchronous routes and the job submission
//! all call it, so a request one of them refuses is refused by all, with the
//! same field paths. The prepared value then computes once, and the JSON
//! answer and every picture are drawn from that one result:
//!
//! - [`PreparedModes`] → [`ModesOutput`];
//! - [`PreparedResponse`] → [`ResponseRun`]: the [`ResponseOutput`] (headed
//!   by its [`ResponseSummary`], built in [`summary`]; as text by
//!   [`text::response_text`]), and the strain-ratio and envelope SVGs when
//!   [`ResponseOutputs`] asks for them;
//! - [`PreparedOptimisation`] → [`OptimiseOutput`] (and [`optimisation_svg`]);
//! - [`PreparedImpedance`] → [`ImpedanceOutput`] (and [`impedance_svg`]).
//!
//! [`modes`], [`response`], [`optimise`] and [`impedance`] prepare and
//! compute in one call.
//!
//! The text renderings a person reads on one screen live in [`text`].
//!
//! Requests are resolved by the input layer's loaders ([`input::load_case`],
//! [`input::load_response`], [`input::load_optimisation`]); nothing here
//! reads a JSON path.

use crate::aeolian::harmonic;
use crate::aeolian::life::{fatigue_summary, FatigueSummary};
use crate::aeolian::modal::{modal_response, worst_envelope};
use crate::aeolian::response::{Envelope, ResonanceResult, SpanResponse, Worst};
use crate::aeolian::settings::AeolianSettings;
use crate::aeolian::travelling::{band_grid, judge, Judged, Judgement};
use crate::aeolian::ResponseError;
use crate::fem::impedance::{frequency_grid, lab_impedance, ImpedancePoint};
use crate::fem::mesh::MeshSpec;
use crate::fem::modes::{span_modes, ModeRange};
use crate::fem::FemError;
use crate::input::{self, FieldError, InputError, ModesRequest, ResponseDetail, ResponseModel};
use crate::model::standards::IMPEDANCE_MESSENGER_ELEMENTS;
use crate::model::Span;
use crate::optimise::control::{CancelToken, Progress};
use crate::optimise::objective::EvalError;
use crate::optimise::{OptimisationResult, Problem};
use serde::{Serialize, Serializer};

mod summary;
pub mod text;

pub use summary::{ClampAt, DamperSummary, ResponseSummary, SpanSummary, Verdict};

/// Most dampers on one span end an optimiser search may ask for: the input
/// layer's limit, which the service's `--max-dampers-per-end` defaults to.
pub(crate) const MAX_DAMPERS_PER_END: usize = input::MAX_PER_END;

/// Why an operation gave no answer. The interfaces map the kinds to their
/// own signals (the service to HTTP statuses, the CLI to its exit status).
#[derive(Debug, thiserror::Error)]
pub enum OperationError {
    /// The request is malformed, or not a real span (with field paths).
    #[error("{0}")]
    Input(#[from] InputError),
    /// The computation itself failed: a defect or a numerical breakdown.
    #[error("computation failed: {0}")]
    Compute(ComputeFailure),
    /// Stopped on request.
    #[error("cancelled")]
    Cancelled,
}

/// What failed inside a computation.
#[derive(Debug, thiserror::Error)]
pub enum ComputeFailure {
    /// The structural model or an aeolian law failed.
    #[error(transparent)]
    Model(#[from] ResponseError),
    /// The optimiser's global search failed.
    #[error("{0}")]
    Search(String),
}

impl OperationError {
    /// A physics error caused by what the user asked for becomes a field
    /// error at `path`; anything else is a failed computation.
    fn from_compute(e: impl Into<ResponseError>, path: &str) -> Self {
        match e.into() {
            ResponseError::Fem(
                e @ (FemError::MeshTooLarge { .. } | FemError::SingularDamper { .. }),
            ) => OperationError::Input(InputError::Invalid(vec![FieldError::new(
                path,
                e.to_string(),
            )])),
            other => OperationError::Compute(ComputeFailure::Model(other)),
        }
    }
}

/// How many dampers a request puts on each end, for an interface's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DamperCounts {
    /// The case's dampers on end A and on end B.
    pub per_end: [usize; 2],
    /// The optimiser's dampers per end (given or defaulted); None outside an optimisation.
    pub search_max_per_end: Option<usize>,
}

/// A case operation prepared from its request text: everything up to the
/// computation has been checked.
pub trait Prepare: Sized {
    /// Parse, resolve and check the request.
    fn from_json(text: &str) -> Result<Self, OperationError>;
    /// What the request asks of the model's size.
    fn damper_counts(&self) -> DamperCounts;
}

// ---------------------------------------------------------------- modes

#[derive(Debug, Clone, Serialize)]
pub struct ModeOut {
    pub index: usize,
    pub frequency_hz: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct MeshOut {
    pub elements: usize,
    pub top_frequency_hz: f64,
    pub elements_per_half_wave: usize,
    pub messenger_elements: usize,
}

/// Answer of `modes`.
#[derive(Debug, Clone, Serialize)]
pub struct ModesOutput {
    pub modes: Vec<ModeOut>,
    pub dofs: usize,
    pub mesh: MeshOut,
    pub assumptions: Vec<String>,
}

/// A modes request, resolved.
#[derive(Debug, Clone)]
pub struct PreparedModes {
    span: Span,
    range: ModeRange,
    mesh: MeshSpec,
    per_end: [usize; 2],
    assumptions: Vec<String>,
}

impl Prepare for PreparedModes {
    fn from_json(text: &str) -> Result<Self, OperationError> {
        let case = input::load_case(text)?;
        let per_end = case.dampers_per_end;
        let range = match case.modes {
            ModesRequest::Count(n) => ModeRange::Count(n),
            ModesRequest::Band { from_hz, to_hz } => ModeRange::Interval { from_hz, to_hz },
        };
        Ok(PreparedModes {
            mesh: case.mesh,
            span: case.span,
            range,
            per_end,
            assumptions: case.assumptions,
        })
    }

    fn damper_counts(&self) -> DamperCounts {
        DamperCounts {
            per_end: self.per_end,
            search_max_per_end: None,
        }
    }
}

impl PreparedModes {
    /// Natural frequencies of the coupled span.
    pub fn compute(self) -> Result<ModesOutput, OperationError> {
        let solution = span_modes(&self.span, self.range, &self.mesh)
            .map_err(|e| OperationError::from_compute(e, "modes"))?;
        let mut assumptions = self.assumptions;
        assumptions.push(format!(
            "mesh used: {} conductor elements ({} per loop at {:.3} Hz, graded at clamps), {} elements per messenger arm",
            solution.system.mesh.elements(),
            solution.mesh.elements_per_half_wave,
            solution.mesh.top_frequency_hz,
            solution.mesh.messenger_elements
        ));
        Ok(ModesOutput {
            modes: solution
                .modes
                .iter()
                .map(|m| ModeOut {
                    index: m.index,
                    frequency_hz: m.frequency_hz,
                })
                .collect(),
            dofs: solution.system.dofs.count,
            mesh: MeshOut {
                elements: solution.system.mesh.elements(),
                top_frequency_hz: solution.mesh.top_frequency_hz,
                elements_per_half_wave: solution.mesh.elements_per_half_wave,
                messenger_elements: solution.mesh.messenger_elements,
            },
            assumptions,
        })
    }
}

/// Natural frequencies of the coupled span: prepare, then compute.
pub fn modes(case_json: &str) -> Result<ModesOutput, OperationError> {
    PreparedModes::from_json(case_json)?.compute()
}

// ---------------------------------------------------------------- impedance

/// Answer of `impedance`.
#[derive(Debug, Clone, Serialize)]
pub struct ImpedanceOutput {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damper: Option<String>,
    pub points: Vec<ImpedancePoint>,
    pub assumptions: Vec<String>,
}

/// An impedance request, resolved.
#[derive(Debug, Clone)]
pub struct PreparedImpedance {
    request: input::ImpedanceRequest,
}

impl PreparedImpedance {
    /// The HTTP request form `{"damper": id or object, "from_hz", "to_hz", "points"}`.
    pub fn from_json(request_json: &str) -> Result<Self, OperationError> {
        let request = input::parse_impedance_request(request_json)?;
        Ok(PreparedImpedance { request })
    }

    /// The CLI form: a catalogue id, a damper object, or a full request.
    pub fn from_cli(arg_or_json: &str) -> Result<Self, OperationError> {
        let request = input::parse_impedance_cli(arg_or_json)?;
        Ok(PreparedImpedance { request })
    }

    /// The laboratory impedance curve of the damper.
    pub fn compute(self) -> Result<ImpedanceOutput, OperationError> {
        let request = self.request;
        let grid = frequency_grid(request.from_hz, request.to_hz, request.points);
        let points = lab_impedance(&request.damper, &grid, IMPEDANCE_MESSENGER_ELEMENTS)
            .map_err(|e| OperationError::from_compute(e, "damper"))?;
        Ok(ImpedanceOutput {
            damper: request.damper.id.clone(),
            points,
            assumptions: request.assumptions,
        })
    }
}

/// Laboratory impedance curve of a damper from the HTTP request form.
pub fn impedance(request_json: &str) -> Result<ImpedanceOutput, OperationError> {
    PreparedImpedance::from_json(request_json)?.compute()
}

/// The impedance curve as an SVG plot (magnitude, phase, power at 0.1 m/s).
pub fn impedance_svg(out: &ImpedanceOutput) -> String {
    let title = match &out.damper {
        Some(id) => format!("Laboratory impedance of damper {id}"),
        None => "Laboratory impedance of the damper".to_string(),
    };
    crate::plot::impedance_svg(&out.points, &title)
}

// ---------------------------------------------------------------- response

/// Answer of `response`. It holds every row the model computed; its JSON
/// (see [`ResponseOutput::listed_resonances`]) lists those `detail` asks
/// for, after the summary.
#[derive(Debug, Clone)]
pub struct ResponseOutput {
    /// What a person reads first: verdict, worst clamp, governing frequencies.
    pub summary: ResponseSummary,
    /// The model asked for (`summary.model` is the one that answered).
    pub model: ResponseModel,
    /// Which rows the JSON answer lists.
    pub detail: ResponseDetail,
    /// Every row computed: the strain plot and the fatigue summary read them all.
    pub response: SpanResponse,
    pub limit: input::LimitInput,
    pub band_hz: [f64; 2],
    pub dofs: usize,
    /// With a wind climate: Miner's damage per year and life at each clamp location.
    pub fatigue: Option<FatigueSummary>,
    pub assumptions: Vec<String>,
}

impl ResponseOutput {
    /// The rows the JSON answer lists: every one for `all`; for `worst`
    /// those at the summary's governing frequencies, in the band's order.
    pub fn listed_resonances(&self) -> Vec<&ResonanceResult> {
        match self.detail {
            ResponseDetail::All => self.response.resonances.iter().collect(),
            ResponseDetail::Worst => {
                let mut rows: Vec<usize> = self.summary.governing.iter().map(|g| g.row).collect();
                rows.sort_unstable();
                rows.dedup();
                rows.iter().map(|&i| &self.response.resonances[i]).collect()
            }
        }
    }
}

/// The response answer as serialised: the summary first, then the rows
/// `detail` lists, then the rest as before.
#[derive(Serialize)]
struct ResponseAnswer<'a> {
    summary: &'a ResponseSummary,
    model: ResponseModel,
    detail: ResponseDetail,
    resonances: Vec<&'a ResonanceResult>,
    worst: &'a Option<Worst>,
    limit: &'a input::LimitInput,
    band_hz: [f64; 2],
    dofs: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    fatigue: Option<&'a FatigueSummary>,
    assumptions: &'a [String],
}

impl Serialize for ResponseOutput {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ResponseAnswer {
            summary: &self.summary,
            model: self.model,
            detail: self.detail,
            resonances: self.listed_resonances(),
            worst: &self.response.worst,
            limit: &self.limit,
            band_hz: self.band_hz,
            dofs: self.dofs,
            fatigue: self.fatigue.as_ref(),
            assumptions: &self.assumptions,
        }
        .serialize(s)
    }
}

/// The pictures a response run draws besides its JSON answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ResponseOutputs {
    /// Worst strain ratio against wind speed, bare span and with the dampers.
    pub strain_svg: bool,
    /// Amplitude along the span at the worst frequency, from the model that answered.
    pub envelope_svg: bool,
}

/// A response case, resolved with its aeolian settings.
#[derive(Debug, Clone)]
pub struct PreparedResponse {
    case: input::ResolvedCase,
    settings: AeolianSettings,
    mesh: MeshSpec,
    detail: ResponseDetail,
    /// The damper numbers the answer names (1-based case order).
    numbers: Vec<usize>,
    assumptions: Vec<String>,
}

impl Prepare for PreparedResponse {
    fn from_json(text: &str) -> Result<Self, OperationError> {
        let input::ResponseCase {
            case,
            settings,
            mesh,
            detail,
            assumptions,
        } = input::load_response(text)?;
        let numbers = case.damper_numbers();
        Ok(PreparedResponse {
            case,
            settings,
            mesh,
            detail,
            numbers,
            assumptions,
        })
    }

    fn damper_counts(&self) -> DamperCounts {
        DamperCounts {
            per_end: self.case.dampers_per_end,
            search_max_per_end: None,
        }
    }
}

/// The response of one span with the case's model.
struct ModelResponse {
    response: SpanResponse,
    /// The model that answered (the modal one for a span too short for two end models).
    answered_by: ResponseModel,
    dofs: usize,
    /// What draws the envelope: the model that answered, with its solution.
    shape: Judged,
}

/// The bare span's response, for the strain plot.
#[derive(Debug, Clone)]
enum BareSpan {
    NotAsked,
    /// The case has no dampers: the bare span is the case's span.
    SameAsCase,
    Computed(SpanResponse),
}

/// One computed response: the JSON answer and the pictures asked for, from
/// the same solutions.
#[derive(Debug, Clone)]
pub struct ResponseRun {
    answer: ResponseOutput,
    bare: BareSpan,
    /// The worst resonance's envelope, when asked for (None inside: no
    /// counted clamp vibrates).
    envelope: Option<Option<Envelope>>,
}

impl PreparedResponse {
    /// Compute the response once, and what `wanted` asks for beside it: the
    /// bare span only for the strain plot, the envelope from the model that
    /// answered.
    pub fn compute(self, wanted: ResponseOutputs) -> Result<ResponseRun, OperationError> {
        let mut assumptions = self.assumptions.clone();
        let damped = self.model_response(&self.case.span, &mut assumptions)?;
        let bare = if !wanted.strain_svg {
            BareSpan::NotAsked
        } else if self.case.span.dampers.is_empty() {
            BareSpan::SameAsCase
        } else {
            let mut bare_span = self.case.span.clone();
            bare_span.dampers.clear();
            BareSpan::Computed(self.model_response(&bare_span, &mut Vec::new())?.response)
        };
        let envelope = if wanted.envelope_svg {
            Some(self.envelope(&damped)?)
        } else {
            None
        };
        Ok(ResponseRun {
            answer: self.answer(damped, assumptions),
            bare,
            envelope,
        })
    }

    /// The response of `span` with the case's chosen model; the model's
    /// assumption is appended. The travelling-wave model hands a span too
    /// short for its two end models to the modal model, and says so.
    fn model_response(
        &self,
        span: &Span,
        assumptions: &mut Vec<String>,
    ) -> Result<ModelResponse, OperationError> {
        let compute = |e: ResponseError| OperationError::from_compute(e, "wind.speed_m_s");
        let settings = &self.settings;
        let judged = match self.case.response_model {
            ResponseModel::TravellingWave => {
                let grid = band_grid(settings, self.case.response_points);
                judge(span, settings, &self.mesh, &grid, &self.numbers).map_err(compute)?
            }
            ResponseModel::HarmonicBalance => {
                let grid = band_grid(settings, self.case.response_points);
                let judged =
                    judge(span, settings, &self.mesh, &grid, &self.numbers).map_err(compute)?;
                return self.harmonic(span, judged, assumptions);
            }
            ResponseModel::Modal => {
                let (response, modes) =
                    modal_response(span, settings, &self.mesh, &self.numbers).map_err(compute)?;
                Judgement {
                    response,
                    dofs: modes.dofs(),
                    by: Judged::Modal(Box::new(modes)),
                }
            }
        };
        assumptions.push(match (&judged.by, self.case.response_model) {
            (Judged::TravellingWave(_), _) => format!(
                "travelling-wave model: exact end models with semi-infinite terminations, waves graded along the span by wind and self-damping ({} convention), {} frequencies across the band",
                settings.convention.name(),
                self.case.response_points
            ),
            (Judged::Modal(_), ResponseModel::Modal) => {
                "modal model: damped modes of the whole span".to_string()
            }
            (Judged::Modal(_), _) => format!(
                "travelling-wave model: the {:.1} m span is too short for two end models (or carries no tension); the modal model answered",
                span.length_m
            ),
        });
        let answered_by = match judged.by {
            Judged::TravellingWave(_) => ResponseModel::TravellingWave,
            Judged::Modal(_) => ResponseModel::Modal,
        };
        Ok(ModelResponse {
            response: judged.response,
            answered_by,
            dofs: judged.dofs,
            shape: judged.by,
        })
    }

    /// The harmonic balance at the judge's governing frequencies, each
    /// started from the judge's state there; the envelope picture is the
    /// judge's at the worst of them.
    fn harmonic(
        &self,
        span: &Span,
        judged: Judgement,
        assumptions: &mut Vec<String>,
    ) -> Result<ModelResponse, OperationError> {
        let compute = |e: ResponseError| OperationError::from_compute(e, "wind.speed_m_s");
        let outcomes = harmonic::at_governing_frequencies(
            span,
            &self.settings,
            &self.mesh,
            &judged.response,
            self.case.governing_frequencies,
            &self.numbers,
        );
        let mut solutions = Vec::new();
        for (start_hz, outcome) in outcomes {
            match outcome {
                Ok(s) => solutions.push(s),
                Err(e) => assumptions.push(format!(
                    "harmonic balance from the judge's {start_hz:.2} Hz found no self-consistent state ({e}); that frequency is not reported"
                )),
            }
        }
        if solutions.is_empty() {
            return Err(compute(ResponseError::Fem(FemError::Invalid(
                "the harmonic balance settled at none of the judge's governing frequencies".into(),
            ))));
        }
        assumptions.push(format!(
            "harmonic balance: the self-consistent distributed model ({} convention) at {} of the judge's governing frequencies ({}), judge's worst ratio {:.4}",
            self.settings.convention.name(),
            solutions.len(),
            solutions
                .iter()
                .map(|s| format!("{:.2} Hz", s.frequency_hz))
                .collect::<Vec<_>>()
                .join(", "),
            judged.response.worst_ratio()
        ));
        for s in solutions.iter().filter(|s| !s.converged) {
            assumptions.push(format!(
                "harmonic balance at {:.2} Hz did not settle to 1e-10 in its iteration budget (net damping left {:.1e}, residual {:.1e}): the amplitude is approximate",
                s.frequency_hz, s.net_damping, s.residual
            ));
        }
        let dofs = solutions
            .first()
            .map_or(judged.dofs, |s| s.system.dofs.count);
        Ok(ModelResponse {
            response: SpanResponse::new(solutions.into_iter().map(|s| s.result).collect()),
            answered_by: ResponseModel::HarmonicBalance,
            dofs,
            shape: judged.by,
        })
    }

    /// The envelope at the worst counted clamp's frequency, from the model
    /// that answered.
    fn envelope(&self, damped: &ModelResponse) -> Result<Option<Envelope>, OperationError> {
        let compute = |e: ResponseError| OperationError::from_compute(e, "wind.speed_m_s");
        match &damped.shape {
            Judged::Modal(modes) => worst_envelope(&self.case.span, modes, &damped.response)
                .map_err(|e| compute(e.into())),
            Judged::TravellingWave(model) => match &damped.response.worst {
                Some(w) => model
                    .envelope(&self.settings, w.frequency_hz)
                    .map(Some)
                    .map_err(compute),
                None => Ok(None),
            },
        }
    }

    /// The answer from every row computed: its summary, and the fatigue
    /// summary with a wind climate.
    fn answer(&self, damped: ModelResponse, assumptions: Vec<String>) -> ResponseOutput {
        let settings = &self.settings;
        let fatigue = settings
            .climate
            .as_ref()
            .map(|c| fatigue_summary(&damped.response, c, settings.speed_m_s, settings.layers));
        let summary = ResponseSummary::of(&summary::SummarySource {
            case: &self.case,
            settings,
            response: &damped.response,
            answered_by: damped.answered_by,
        });
        ResponseOutput {
            summary,
            model: self.case.response_model,
            detail: self.detail,
            fatigue,
            response: damped.response,
            limit: self.case.limit,
            band_hz: settings.band_hz(),
            dofs: damped.dofs,
            assumptions,
        }
    }
}

impl ResponseRun {
    /// The JSON answer.
    pub fn answer(&self) -> &ResponseOutput {
        &self.answer
    }

    pub(crate) fn into_answer(self) -> ResponseOutput {
        self.answer
    }

    /// The strain-ratio plot: worst ratio against wind speed for the bare
    /// span and for the case's dampers, with the limit line. None unless asked for.
    pub fn strain_svg(&self) -> Option<String> {
        let damped = &self.answer.response;
        let bare = match &self.bare {
            BareSpan::NotAsked => return None,
            BareSpan::SameAsCase => damped,
            BareSpan::Computed(bare) => bare,
        };
        let mut series: Vec<(&str, &SpanResponse)> = vec![("bare span", bare)];
        if matches!(self.bare, BareSpan::Computed(_)) {
            series.push(("with the dampers given", damped));
        }
        Some(crate::plot::response_svg(
            &series,
            &limit_label(&self.answer.limit),
        ))
    }

    /// The amplitude envelope along the span at the worst frequency, from the
    /// model that answered. None unless asked for.
    pub fn envelope_svg(&self) -> Option<String> {
        Some(match self.envelope.as_ref()? {
            Some(e) => crate::plot::envelope_svg(
                &e.x_m,
                &e.amplitude_zp_m,
                &format!(
                    "Amplitude along the span at the worst resonance, {:.2} Hz",
                    e.frequency_hz
                ),
            ),
            None => crate::plot::envelope_svg(&[], &[], "No counted clamp vibrates"),
        })
    }
}

fn limit_label(limit: &input::LimitInput) -> String {
    match limit.kind {
        input::LimitKind::StrainPpUe(v) => format!("{v} µε peak-to-peak"),
        input::LimitKind::StressZpPa(v) => format!("{:.1} MPa zero-to-peak", v / 1e6),
        input::LimitKind::EpriEndurance { stress_zp_pa, .. } => {
            format!("EPRI endurance {:.1} MPa zp", stress_zp_pa / 1e6)
        }
    }
}

/// Aeolian response over the band: prepare, then compute the JSON answer.
pub fn response(case_json: &str) -> Result<ResponseOutput, OperationError> {
    let run = PreparedResponse::from_json(case_json)?.compute(ResponseOutputs::default())?;
    Ok(run.into_answer())
}

// ---------------------------------------------------------------- optimise

/// Answer of `optimise`.
#[derive(Debug, Clone, Serialize)]
pub struct OptimiseOutput {
    #[serde(flatten)]
    pub result: OptimisationResult,
    pub limit: input::LimitInput,
    pub assumptions: Vec<String>,
}

/// An optimisation request resolved into the optimiser's problem: the case,
/// its search space and the aeolian settings of every scenario.
#[derive(Debug, Clone)]
pub struct PreparedOptimisation {
    problem: Problem,
    limit: input::LimitInput,
    per_end: [usize; 2],
    assumptions: Vec<String>,
}

impl Prepare for PreparedOptimisation {
    fn from_json(text: &str) -> Result<Self, OperationError> {
        let input::OptimisationCase {
            case,
            problem,
            assumptions,
        } = input::load_optimisation(text)?;
        Ok(PreparedOptimisation {
            problem,
            limit: case.limit,
            per_end: case.dampers_per_end,
            assumptions,
        })
    }

    fn damper_counts(&self) -> DamperCounts {
        DamperCounts {
            per_end: self.per_end,
            search_max_per_end: Some(self.problem.spec.max_per_end),
        }
    }
}

impl PreparedOptimisation {
    /// Run the optimiser, reporting progress and stopping when `cancel` is set.
    pub fn run(
        self,
        on_progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<OptimiseOutput, OperationError> {
        let mut assumptions = self.assumptions;
        let result =
            crate::optimise::optimise(self.problem, cancel, on_progress).map_err(|e| match e {
                EvalError::Cancelled => OperationError::Cancelled,
                EvalError::Response(f) => OperationError::from_compute(f, "search"),
                EvalError::Search(s) => OperationError::Compute(ComputeFailure::Search(s)),
            })?;
        assumptions.extend(result.notes.iter().cloned());
        Ok(OptimiseOutput {
            result,
            limit: self.limit,
            assumptions,
        })
    }
}

/// Damper placement optimisation: prepare, then run.
pub fn optimise(
    request_json: &str,
    on_progress: &(dyn Fn(Progress) + Sync),
    cancel: &CancelToken,
) -> Result<OptimiseOutput, OperationError> {
    PreparedOptimisation::from_json(request_json)?.run(on_progress, cancel)
}

/// Bar chart of the worst ratio of each design (by count, then the rules of
/// thumb) with the margin and limit lines.
pub fn optimisation_svg(out: &OptimiseOutput) -> String {
    let r = &out.result;
    let mut items: Vec<(String, f64)> = r
        .by_count
        .iter()
        .map(|c| {
            (
                format!("optimised, {} + {} dampers", c.per_end[0], c.per_end[1]),
                c.worst_ratio,
            )
        })
        .collect();
    items.extend(r.baselines.iter().map(|b| (b.name.clone(), b.worst_ratio)));
    crate::plot::ratio_bars_svg(
        &items,
        1.0 - r.margin,
        "Worst strain ratio over the band and the scenarios",
    )
}
