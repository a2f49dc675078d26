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
//! - [`PreparedImpedance`] → [`ImpedanceOutput`] (and [`impedance_svg`]);
//! - [`PreparedIdentify`] → [`IdentifyOutput`] (and [`identify_svg`]), in [`identify`].
//!
//! Every prepared request also tells what it will cost before it runs
//! ([`Prepare::cost`], estimated in [`budget`]), so an interface can hold it
//! against a [`Budget`] and pick where to run it; and every computation
//! takes a cancel token (`compute_with`), checked by the physics' long loops.
//!
//! [`modes`], [`response`] and [`impedance`] prepare, hold the request to
//! [`Budget::default`] and compute in one call; [`optimise`] prepares and
//! runs. A finished optimisation job is drawn again from its stored request
//! and result by [`stored_optimisation_svg`].
//!
//! Every picture carries a caption naming its case (conductor, span,
//! tension, dampers, limit), built here by one function from the resolved
//! case ([`case_caption`]), so that every plot of a case says the same.
//!
//! The text renderings a person reads on one screen live in [`text`]; the
//! catalogue listings (CLI table and JSON, HTTP JSON) in [`catalog`].
//!
//! Requests are resolved by the input layer's loaders ([`input::load_case`],
//! [`input::load_response`], [`input::load_optimisation`]); nothing here
//! reads a JSON path. A stored optimisation result is read back only through
//! a typed view of the fields its bar chart needs (`DesignBars`).

use crate::aeolian::harmonic;
use crate::aeolian::life::{fatigue_summary, FatigueSummary};
use crate::aeolian::modal::{modal_response_with, worst_end_zones, worst_envelope};
use crate::aeolian::response::{EndZone, Envelope, ResonanceResult, SpanResponse, Worst};
use crate::aeolian::settings::AeolianSettings;
use crate::aeolian::travelling::{band_grid, judge_with, uses_travelling_waves, Judged, Judgement};
use crate::aeolian::ResponseError;
use crate::fem::impedance::{frequency_grid, lab_impedance_with, ImpedancePoint};
use crate::fem::mesh::MeshSpec;
use crate::fem::modes::{span_modes_with, ModeRange};
use crate::fem::waves::loop_length_m;
use crate::fem::FemError;
use crate::input::{self, FieldError, InputError, ModesRequest, ResponseDetail, ResponseModel};
use crate::linalg::cancel::never;
use crate::linalg::eigen::SolveControl;
use crate::model::standards::IMPEDANCE_MESSENGER_ELEMENTS;
use crate::model::{End, Span, Support};
use crate::optimise::control::{CancelToken, Progress};
use crate::optimise::objective::EvalError;
use crate::optimise::{OptimisationResult, Problem};
use crate::plot::{EndZonePlot, EnvelopePlot, Mark, MarkKind};
use screening::{DampedAnswer, Tb273Screening};
use serde::{Deserialize, Serialize, Serializer};

pub mod budget;
pub mod catalog;
pub mod identify;
pub mod line;
pub mod screening;
mod summary;
pub mod text;

pub use budget::{Budget, Cost};
pub use identify::{identify, identify_svg, IdentifyOutput, PreparedIdentify};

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
            e if e.is_cancelled() => OperationError::Cancelled,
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
    /// What computing it will cost on a pool of `threads`, told before
    /// anything large is allocated ([`budget`]); a model too large to build
    /// is refused here as the computation would refuse it.
    fn cost(&self, threads: usize) -> Result<Cost, OperationError>;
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
        input::refuse_measured(&case, "a natural-frequency analysis")?;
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

    fn cost(&self, threads: usize) -> Result<Cost, OperationError> {
        budget::modes_cost(&self.span, self.range, &self.mesh, threads)
            .map_err(|e| OperationError::from_compute(e, "modes"))
    }
}

impl PreparedModes {
    /// Natural frequencies of the coupled span.
    pub fn compute(self) -> Result<ModesOutput, OperationError> {
        self.compute_with(never())
    }

    /// [`compute`](Self::compute), stopped with [`OperationError::Cancelled`]
    /// once `cancel` is set. The answer lists frequencies only, so no mode
    /// shape is kept.
    pub fn compute_with(self, cancel: &CancelToken) -> Result<ModesOutput, OperationError> {
        let control = SolveControl {
            vectors: false,
            cancel,
        };
        let solution = span_modes_with(&self.span, self.range, &self.mesh, control)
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

/// Natural frequencies of the coupled span: prepare, check the default
/// budget, then compute.
pub fn modes(case_json: &str) -> Result<ModesOutput, OperationError> {
    within_default_budget(PreparedModes::from_json(case_json)?)?.compute()
}

/// `prepared`, if its cost is within [`Budget::default`] on this machine's cores.
fn within_default_budget<P: Prepare>(prepared: P) -> Result<P, OperationError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    Budget::default().check(&prepared.cost(threads)?)?;
    Ok(prepared)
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
        self.compute_with(never())
    }

    /// [`compute`](Self::compute), stopped with [`OperationError::Cancelled`]
    /// once `cancel` is set.
    pub fn compute_with(self, cancel: &CancelToken) -> Result<ImpedanceOutput, OperationError> {
        let request = self.request;
        let grid = frequency_grid(request.from_hz, request.to_hz, request.points);
        let points =
            lab_impedance_with(&request.damper, &grid, IMPEDANCE_MESSENGER_ELEMENTS, cancel)
                .map_err(|e| OperationError::from_compute(e, "damper"))?;
        Ok(ImpedanceOutput {
            damper: request.damper.id.clone(),
            points,
            assumptions: request.assumptions,
        })
    }
}

impl Prepare for PreparedImpedance {
    fn from_json(text: &str) -> Result<Self, OperationError> {
        PreparedImpedance::from_json(text)
    }

    /// A damper on its own: no span, no damper on an end.
    fn damper_counts(&self) -> DamperCounts {
        DamperCounts::default()
    }

    fn cost(&self, _threads: usize) -> Result<Cost, OperationError> {
        Ok(budget::impedance_cost(self.request.points))
    }
}

/// Laboratory impedance curve of a damper from the HTTP request form.
pub fn impedance(request_json: &str) -> Result<ImpedanceOutput, OperationError> {
    within_default_budget(PreparedImpedance::from_json(request_json)?)?.compute()
}

/// The impedance curve as an SVG plot (magnitude, phase, power at 0.1 m/s).
pub fn impedance_svg(out: &ImpedanceOutput) -> String {
    let title = match &out.damper {
        Some(id) => format!("Laboratory impedance of damper {id}"),
        None => "Laboratory impedance of the damper".to_string(),
    };
    crate::plot::impedance_svg(&out.points, &title, &impedance_caption(out))
}

/// An impedance has no span: its caption names the damper and the sweep.
fn impedance_caption(out: &ImpedanceOutput) -> String {
    let damper = match &out.damper {
        Some(id) => format!("damper {id}"),
        None => "damper given as an object".to_string(),
    };
    let sweep = match (out.points.first(), out.points.last()) {
        (Some(lo), Some(hi)) => format!(
            "{} frequencies from {} to {} Hz",
            out.points.len(),
            number(lo.frequency_hz, 2),
            number(hi.frequency_hz, 2)
        ),
        _ => "no frequencies".to_string(),
    };
    format!("{damper}; laboratory impedance, clamp shaken vertically with θ = 0; {sweep}")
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
    /// CIGRE TB 273's rule on the span undamped, beside this answer.
    pub tb273: Tb273Screening,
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
    tb273: &'a Tb273Screening,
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
            tb273: &self.tb273,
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
        refuse_measured_without_end_models(&case, &mesh)?;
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

    fn cost(&self, threads: usize) -> Result<Cost, OperationError> {
        budget::response_cost(
            &self.case.span,
            &self.settings,
            &self.mesh,
            self.case.response_model,
            self.case.response_points,
            self.case.governing_frequencies,
            threads,
        )
        .map_err(|e| OperationError::from_compute(e, "wind.speed_m_s"))
    }
}

/// A span with measured dampers too short (or slack) for the judge's two
/// end models would fall back to the modal model, which cannot take them:
/// refused at the span length.
fn refuse_measured_without_end_models(
    case: &input::ResolvedCase,
    mesh: &MeshSpec,
) -> Result<(), OperationError> {
    if case.span.measured.is_empty()
        || uses_travelling_waves(&case.span, mesh)
            .map_err(|e| OperationError::from_compute(e, "span.length_m"))?
    {
        return Ok(());
    }
    Err(OperationError::Input(InputError::Invalid(vec![
        FieldError::new(
            "span.length_m",
            format!(
                "{} is a measured damper, which only the travelling-wave judge's end models take, \
             and this {} m span is too short for two of them (the modal model would answer, \
             and it needs the whole damper): identify a structural damper from the curve with \
             `stockbridge identify`",
                case.measured_path(0),
                case.span.length_m
            ),
        ),
    ])))
}

/// The response of one span with the case's model.
struct ModelResponse {
    response: SpanResponse,
    /// The model that answered (the modal one for a span too short for two end models).
    answered_by: ResponseModel,
    dofs: usize,
    /// What draws the envelope: the model that answered, with its solution
    /// (None once dropped: the envelope is drawn).
    shape: Option<Judged>,
}

/// The bare span's response, for the strain plot.
#[derive(Debug, Clone)]
enum BareSpan {
    NotAsked,
    /// The case has no dampers: the bare span is the case's span.
    SameAsCase,
    Computed(SpanResponse),
}

/// What the envelope picture draws, at the worst frequency: the span's loop
/// envelope and the deflection in each end zone with the marks there.
#[derive(Debug, Clone)]
struct EnvelopeData {
    span: Envelope,
    /// End A's and end B's zone (None: the model gave no zones).
    zones: Option<[EndZone; 2]>,
    /// Per end: the clamp and the dampers the end owns.
    marks: [Vec<Mark>; 2],
}

/// Points of |w| across each end zone.
const END_ZONE_POINTS: usize = 400;

/// One computed response: the JSON answer and the pictures asked for, from
/// the same solutions.
#[derive(Debug, Clone)]
pub struct ResponseRun {
    answer: ResponseOutput,
    bare: BareSpan,
    /// The worst resonance's envelope, when asked for (None inside: no
    /// counted clamp vibrates).
    envelope: Option<Option<EnvelopeData>>,
    /// The case, as every picture names it (empty when no picture is asked
    /// for: the what-if answer stays as fast as it was).
    caption: String,
}

impl PreparedResponse {
    /// Compute the response once, and what `wanted` asks for beside it: the
    /// bare span only for the strain plot, the envelope from the model that
    /// answered.
    pub fn compute(self, wanted: ResponseOutputs) -> Result<ResponseRun, OperationError> {
        self.compute_with(wanted, never())
    }

    /// [`compute`](Self::compute), stopped with [`OperationError::Cancelled`]
    /// once `cancel` is set. The envelope is drawn before the bare span is
    /// computed, and the damped span's solution dropped, so the strain plot
    /// never holds two spans' modes at once.
    pub fn compute_with(
        self,
        wanted: ResponseOutputs,
        cancel: &CancelToken,
    ) -> Result<ResponseRun, OperationError> {
        let mut assumptions = self.assumptions.clone();
        let mut damped = self.model_response(&self.case.span, &mut assumptions, cancel)?;
        let envelope = if wanted.envelope_svg {
            Some(self.envelope(&damped)?)
        } else {
            None
        };
        damped.shape = None;
        let bare = if !wanted.strain_svg {
            BareSpan::NotAsked
        } else if self.case.span.dampers.is_empty() && self.case.span.measured.is_empty() {
            BareSpan::SameAsCase
        } else {
            let mut bare_span = self.case.span.clone();
            bare_span.dampers.clear();
            bare_span.measured.clear();
            BareSpan::Computed(
                self.model_response(&bare_span, &mut Vec::new(), cancel)?
                    .response,
            )
        };
        let pictures = wanted.strain_svg || wanted.envelope_svg;
        Ok(ResponseRun {
            caption: if pictures {
                case_caption(&self.case, CaptionScope::Case)
            } else {
                String::new()
            },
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
        cancel: &CancelToken,
    ) -> Result<ModelResponse, OperationError> {
        let compute = |e: ResponseError| OperationError::from_compute(e, "wind.speed_m_s");
        let settings = &self.settings;
        let judged = match self.case.response_model {
            ResponseModel::TravellingWave => {
                let grid = band_grid(settings, self.case.response_points);
                judge_with(span, settings, &self.mesh, &grid, &self.numbers, cancel)
                    .map_err(compute)?
            }
            ResponseModel::HarmonicBalance => {
                let grid = band_grid(settings, self.case.response_points);
                let judged = judge_with(span, settings, &self.mesh, &grid, &self.numbers, cancel)
                    .map_err(compute)?;
                return self.harmonic(span, judged, assumptions, cancel);
            }
            ResponseModel::Modal => {
                let (response, modes) =
                    modal_response_with(span, settings, &self.mesh, &self.numbers, cancel)
                        .map_err(compute)?;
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
            shape: Some(judged.by),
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
        cancel: &CancelToken,
    ) -> Result<ModelResponse, OperationError> {
        let outcomes = harmonic::at_governing_frequencies_with(
            span,
            &self.settings,
            &self.mesh,
            &judged.response,
            self.case.governing_frequencies,
            &self.numbers,
            cancel,
        );
        if cancel.is_cancelled() {
            return Err(OperationError::Cancelled);
        }
        let mut solutions = Vec::new();
        let mut failures = Vec::new();
        for (start_hz, outcome) in outcomes {
            match outcome {
                Ok(s) => solutions.push(s),
                Err(e) => failures.push((start_hz, e)),
            }
        }
        if solutions.is_empty() {
            // Not a defect: the case has no self-consistent state there (nothing
            // vibrates at the judge's frequencies, or no lightly damped span mode).
            return Err(OperationError::Input(InputError::Invalid(vec![
                FieldError::new(
                    "response.model",
                    format!(
                    "the harmonic balance found no self-consistent state at any of the judge's \
                     governing frequencies ({}): ask for the travelling-wave or the modal model",
                    failures
                        .iter()
                        .map(|(f, e)| format!("{f:.2} Hz: {e}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
                ),
            ])));
        }
        for (start_hz, e) in failures {
            assumptions.push(format!(
                "harmonic balance from the judge's {start_hz:.2} Hz found no self-consistent state ({e}); that frequency is not reported"
            ));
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
            shape: Some(judged.by),
        })
    }

    /// The envelope and the end zones at the worst counted clamp's
    /// frequency, from the model that answered: the travelling-wave model's
    /// end models scaled by the waves arriving at each end, or the worst
    /// damped mode read point by point near each end.
    fn envelope(&self, damped: &ModelResponse) -> Result<Option<EnvelopeData>, OperationError> {
        let compute = |e: ResponseError| OperationError::from_compute(e, "wind.speed_m_s");
        let span = &self.case.span;
        let Some(shape) = &damped.shape else {
            return Ok(None);
        };
        let (envelope, zones) = match shape {
            Judged::Modal(modes) => {
                let found =
                    worst_envelope(span, modes, &damped.response).map_err(|e| compute(e.into()))?;
                let Some(envelope) = found else {
                    return Ok(None);
                };
                let reach_m = end_zone_reach_m(span, envelope.frequency_hz);
                let zones =
                    worst_end_zones(span, modes, &damped.response, reach_m, END_ZONE_POINTS);
                (envelope, zones)
            }
            Judged::TravellingWave(model) => {
                let Some(worst) = &damped.response.worst else {
                    return Ok(None);
                };
                let f = worst.frequency_hz;
                let envelope = model.envelope(&self.settings, f).map_err(compute)?;
                let reach_m = end_zone_reach_m(span, f);
                let zones = model
                    .end_zones(&self.settings, f, reach_m, END_ZONE_POINTS)
                    .map_err(compute)?;
                (envelope, Some(zones))
            }
        };
        Ok(Some(EnvelopeData {
            span: envelope,
            zones,
            marks: [End::A, End::B].map(|end| end_marks(&self.case, end)),
        }))
    }

    /// The answer from every row computed: its summary, and the fatigue
    /// summary with a wind climate.
    fn answer(&self, damped: ModelResponse, mut assumptions: Vec<String>) -> ResponseOutput {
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
        let tb273 = Tb273Screening::of(
            &self.case,
            &[self.case.span.tension_n],
            DampedAnswer::new(
                summary.verdict,
                summary.worst.as_ref().map_or(0.0, |w| w.ratio),
                self.case.span.dampers.len() + self.case.span.measured.len(),
            ),
            &mut assumptions,
        );
        ResponseOutput {
            summary,
            tb273,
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
            &self.caption,
        ))
    }

    /// The amplitude envelope along the span at the worst frequency, from the
    /// model that answered, with a panel for each end zone. None unless asked for.
    pub fn envelope_svg(&self) -> Option<String> {
        let Some(data) = self.envelope.as_ref()? else {
            return Some(crate::plot::envelope_svg(&EnvelopePlot {
                title: "No counted clamp vibrates",
                caption: &self.caption,
                span_x_m: &[],
                span_amplitude_zp_m: &[],
                ends: &[],
            }));
        };
        let title = format!(
            "Amplitude along the span at the worst resonance, {:.2} Hz",
            data.span.frequency_hz
        );
        let ends: Vec<EndZonePlot> = match &data.zones {
            Some(zones) => zones
                .iter()
                .zip(&data.marks)
                .map(|(zone, marks)| EndZonePlot {
                    end: end_name(zone.end),
                    distance_m: &zone.distance_m,
                    deflection_zp_m: &zone.deflection_zp_m,
                    marks,
                })
                .collect(),
            None => Vec::new(),
        };
        Some(crate::plot::envelope_svg(&EnvelopePlot {
            title: &title,
            caption: &self.caption,
            span_x_m: &data.span.x_m,
            span_amplitude_zp_m: &data.span.amplitude_zp_m,
            ends: &ends,
        }))
    }
}

fn end_name(end: End) -> &'static str {
    match end {
        End::A => "end A",
        End::B => "end B",
    }
}

/// How far from each end's clamp its end-zone panel reaches at frequency f:
/// one loop past the last damper the end owns, or two loops on an end
/// without dampers; never past mid-span.
fn end_zone_reach_m(span: &Span, frequency_hz: f64) -> [f64; 2] {
    let c = &span.conductor;
    let loop_m = loop_length_m(span.tension_n, c.ei_min_nm2, c.mass_kg_m, frequency_hz);
    [End::A, End::B].map(|end| {
        let last_damper_m = span
            .dampers
            .iter()
            .filter(|d| End::owning(d.x_m, span.length_m) == end)
            .map(|d| distance_from_clamp_m(end, d.x_m, span.length_m))
            .reduce(f64::max);
        let reach_m = match last_damper_m {
            Some(d) => d + loop_m,
            None => 2.0 * loop_m,
        };
        reach_m.min(0.5 * span.length_m)
    })
}

/// Distance of a point `x_m` from end A to the clamp of `end`.
fn distance_from_clamp_m(end: End, x_m: f64, span_length_m: f64) -> f64 {
    match end {
        End::A => x_m,
        End::B => span_length_m - x_m,
    }
}

/// The marks of one end zone: the suspension clamp (or the pinned end) at
/// 0, then every damper the end owns, labelled with its number in the case
/// and its distance ("D1 0.57 m").
fn end_marks(case: &input::ResolvedCase, end: End) -> Vec<Mark> {
    let span = &case.span;
    let j = usize::from(end == End::B);
    let clamp = Mark {
        distance_m: 0.0,
        label: match span.supports[j] {
            Support::Clamped => "suspension clamp".to_string(),
            Support::Pinned => "pinned end".to_string(),
        },
        kind: MarkKind::SuspensionClamp,
    };
    let dampers = placed_dampers(case)
        .into_iter()
        .filter(|d| d.end == end)
        .map(|d| Mark {
            distance_m: d.distance_m,
            label: format!("D{} {:.2} m", d.number, d.distance_m),
            kind: MarkKind::Damper,
        });
    std::iter::once(clamp).chain(dampers).collect()
}

/// The limit as the strain plot's legend names it: "150 µε pp", "20 MPa zp",
/// "EPRI 8.5 MPa zp".
fn limit_label(limit: &input::LimitInput) -> String {
    match limit.kind {
        input::LimitKind::StrainPpUe(v) => format!("{} µε pp", number(v, 1)),
        input::LimitKind::StressZpPa(v) => format!("{} MPa zp", number(v / 1e6, 2)),
        input::LimitKind::EpriEndurance { stress_zp_pa, .. } => {
            format!("EPRI {} MPa zp", number(stress_zp_pa / 1e6, 2))
        }
    }
}

// ---------------------------------------------------------------- captions

/// Which tensions and dampers a caption names.
#[derive(Debug, Clone, Copy)]
enum CaptionScope<'a> {
    /// The case as given: its tension and its dampers.
    Case,
    /// An optimisation: the scenarios' tensions; the dampers are each bar's design.
    Optimisation { tensions_n: &'a [f64] },
}

/// The caption of every plot of a case: the conductor, the span length, the
/// tension (N, and % RTS where the conductor's RTS is known), the dampers
/// (number in the case, model, end, distance from that end's clamp; or "no
/// dampers") and the limit with the clamps it counts at, "; " between them.
fn case_caption(case: &input::ResolvedCase, scope: CaptionScope) -> String {
    let tensions_n = match scope {
        CaptionScope::Case => std::slice::from_ref(&case.span.tension_n),
        CaptionScope::Optimisation { tensions_n } => tensions_n,
    };
    let dampers = match scope {
        CaptionScope::Case => dampers_words(case),
        CaptionScope::Optimisation { .. } => "dampers: each bar's own design".to_string(),
    };
    [
        conductor_words(&case.conductor),
        format!("span {} m", number(case.span.length_m, 2)),
        tension_words(tensions_n, case.conductor.rts_n),
        dampers,
        limit_words(&case.limit),
    ]
    .join("; ")
}

/// "conductor acsr-240-40 (ACSR 240/40 sq.mm (26/7))", or the data of one given inline.
fn conductor_words(c: &crate::catalogue::records::ConductorData) -> String {
    match (&c.id, &c.name) {
        (Some(id), Some(name)) => format!("conductor {id} ({name})"),
        (Some(id), None) => format!("conductor {id}"),
        (None, Some(name)) => format!("conductor {name}"),
        (None, None) => format!(
            "conductor given inline ({} kg/m, EI_min {} N·m²)",
            number(c.mass_kg_m, 4),
            number(c.ei_min_nm2, 2)
        ),
    }
}

/// "tension 17280 N (20 % RTS)"; several (an optimisation's scenarios) in a list.
fn tension_words(tensions_n: &[f64], rts_n: Option<f64>) -> String {
    let one = |t: f64| match rts_n.filter(|r| *r > 0.0) {
        Some(rts) => format!("{:.0} N ({} % RTS)", t, number(100.0 * t / rts, 1)),
        None => format!("{t:.0} N"),
    };
    let listed: Vec<String> = tensions_n.iter().map(|&t| one(t)).collect();
    match listed.len() {
        1 => format!("tension {}", listed[0]),
        _ => format!("tensions {}", listed.join(", ")),
    }
}

/// "dampers D1 thesis-4r end A 1.10 m, D2 thesis-4r end B 1.10 m", or "no dampers".
fn dampers_words(case: &input::ResolvedCase) -> String {
    let listed: Vec<String> = placed_dampers(case)
        .iter()
        .map(|d| {
            format!(
                "D{} {} {} {:.2} m",
                d.number,
                d.model,
                end_name(d.end),
                d.distance_m
            )
        })
        .collect();
    if listed.is_empty() {
        "no dampers".to_string()
    } else {
        format!("dampers {}", listed.join(", "))
    }
}

/// "limit 150 µε pp at suspension and damper clamps".
fn limit_words(limit: &input::LimitInput) -> String {
    let at = match (limit.at_suspension, limit.at_damper) {
        (true, true) => "suspension and damper clamps",
        (true, false) => "suspension clamps",
        (false, true) => "damper clamps",
        (false, false) => "no clamp",
    };
    format!("limit {} at {at}", limit_label(limit))
}

/// A damper of the case as captions and marks name it.
struct CaseDamper {
    /// Its number in the case, from 1.
    number: usize,
    /// Catalogue id, or "custom damper".
    model: String,
    /// The end that owns it and its distance from that end's clamp.
    end: End,
    distance_m: f64,
}

/// The case's dampers in case order, measured ones included.
fn placed_dampers(case: &input::ResolvedCase) -> Vec<CaseDamper> {
    let l = case.span.length_m;
    let mut dampers: Vec<CaseDamper> = case
        .span
        .dampers
        .iter()
        .zip(case.damper_numbers())
        .map(|(d, number)| {
            let end = End::owning(d.x_m, l);
            CaseDamper {
                number,
                model: d
                    .damper
                    .id
                    .clone()
                    .unwrap_or_else(|| "custom damper".to_string()),
                end,
                distance_m: distance_from_clamp_m(end, d.x_m, l),
            }
        })
        .collect();
    let measured_numbers = case
        .damper_numbers()
        .into_iter()
        .skip(case.span.dampers.len());
    dampers.extend(
        case.span
            .measured
            .iter()
            .zip(measured_numbers)
            .map(|(d, number)| {
                let end = End::owning(d.x_m, l);
                CaseDamper {
                    number,
                    model: d
                        .damper
                        .id
                        .clone()
                        .unwrap_or_else(|| "measured damper".to_string()),
                    end,
                    distance_m: distance_from_clamp_m(end, d.x_m, l),
                }
            }),
    );
    dampers.sort_by_key(|d| d.number);
    dampers
}

/// `v` with at most `decimals` decimals and no trailing zeros: 372, 1.1, 0.57.
fn number(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Aeolian response over the band: prepare, check the default budget, then
/// compute the JSON answer.
pub fn response(case_json: &str) -> Result<ResponseOutput, OperationError> {
    let prepared = within_default_budget(PreparedResponse::from_json(case_json)?)?;
    let run = prepared.compute(ResponseOutputs::default())?;
    Ok(run.into_answer())
}

// ---------------------------------------------------------------- optimise

/// Answer of `optimise`.
#[derive(Debug, Clone, Serialize)]
pub struct OptimiseOutput {
    #[serde(flatten)]
    pub result: OptimisationResult,
    pub limit: input::LimitInput,
    /// CIGRE TB 273's rule on the span undamped, beside the optimiser's answer.
    pub tb273: Tb273Screening,
    pub assumptions: Vec<String>,
    /// The case, as the bar chart names it (not part of the answer).
    #[serde(skip)]
    caption: String,
}

/// An optimisation request resolved into the optimiser's problem: the case,
/// its search space and the aeolian settings of every scenario.
#[derive(Debug, Clone)]
pub struct PreparedOptimisation {
    problem: Problem,
    /// The resolved case, for the TB 273 screening of the answer.
    case: input::ResolvedCase,
    limit: input::LimitInput,
    per_end: [usize; 2],
    assumptions: Vec<String>,
    caption: String,
}

impl Prepare for PreparedOptimisation {
    fn from_json(text: &str) -> Result<Self, OperationError> {
        let input::OptimisationCase {
            case,
            problem,
            assumptions,
        } = input::load_optimisation(text)?;
        let caption = optimisation_caption(&case, &problem);
        Ok(PreparedOptimisation {
            problem,
            limit: case.limit,
            per_end: case.dampers_per_end,
            case,
            assumptions,
            caption,
        })
    }

    fn damper_counts(&self) -> DamperCounts {
        DamperCounts {
            per_end: self.per_end,
            search_max_per_end: Some(self.problem.spec.max_per_end),
        }
    }

    /// Its memory only: a job has its own time limit.
    fn cost(&self, threads: usize) -> Result<Cost, OperationError> {
        budget::optimisation_cost(&self.problem, threads)
            .map_err(|e| OperationError::from_compute(e, "search"))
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
        let tensions_n = scenario_tensions_n(&self.problem);
        let result =
            crate::optimise::optimise(self.problem, cancel, on_progress).map_err(search_failure)?;
        assumptions.extend(result.notes.iter().cloned());
        let tb273 = Tb273Screening::of(
            &self.case,
            &tensions_n,
            DampedAnswer::new(
                result.verdict,
                result.best.worst_ratio,
                result.best.dampers.len(),
            ),
            &mut assumptions,
        );
        Ok(OptimiseOutput {
            result,
            tb273,
            limit: self.limit,
            assumptions,
            caption: self.caption,
        })
    }
}

impl PreparedOptimisation {
    /// A mirrored design of the first candidate at `distances_m` from each
    /// clamp on the optimiser's robust objective: its worst ratio.
    pub fn robust_ratio(
        &self,
        distances_m: &[f64],
        resolution: crate::optimise::Resolution,
    ) -> Result<f64, OperationError> {
        crate::optimise::judge_mirrored(&self.problem, distances_m, resolution)
            .map(|(worst, _)| worst)
            .map_err(search_failure)
    }
}

/// The optimiser's failure as the operation's.
fn search_failure(e: EvalError) -> OperationError {
    match e {
        EvalError::Cancelled => OperationError::Cancelled,
        EvalError::Response(f) => OperationError::from_compute(f, "search"),
        EvalError::Search(s) => OperationError::Compute(ComputeFailure::Search(s)),
    }
}

/// The case caption of an optimisation: the scenarios' distinct tensions,
/// in order, and no dampers of the case (the bars are the designs).
fn optimisation_caption(case: &input::ResolvedCase, problem: &Problem) -> String {
    let tensions_n = scenario_tensions_n(problem);
    case_caption(
        case,
        CaptionScope::Optimisation {
            tensions_n: &tensions_n,
        },
    )
}

/// The scenarios' distinct tensions, in increasing order.
fn scenario_tensions_n(problem: &Problem) -> Vec<f64> {
    let mut tensions_n: Vec<f64> = Vec::new();
    for t in problem.scenarios.iter().map(|s| s.tension_n) {
        if !tensions_n.iter().any(|u| (u - t).abs() <= 1e-9 * t.abs()) {
            tensions_n.push(t);
        }
    }
    tensions_n.sort_by(f64::total_cmp);
    tensions_n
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
    DesignBars::of(&out.result).svg(&out.caption)
}

/// The bar chart of a finished optimisation job from what the job store
/// keeps: the request (for the caption, resolved again as at submission)
/// and the result as stored. Only the fields the chart reads are taken from
/// the result, so it still draws as the result gains fields. A stored
/// result without them is an error (a defect: every succeeded job has them).
pub fn stored_optimisation_svg(
    request_json: &str,
    result: &serde_json::Value,
) -> Result<String, serde_json::Error> {
    let bars = DesignBars::deserialize(result)?;
    let caption = match PreparedOptimisation::from_json(request_json) {
        Ok(prepared) => prepared.caption,
        Err(e) => format!("the stored request no longer resolves ({e})"),
    };
    Ok(bars.svg(&caption))
}

/// What the bar chart reads of an optimisation result: each count's best
/// design and each rule of thumb with its judged worst ratio, and the margin.
#[derive(Debug, Clone, Deserialize)]
struct DesignBars {
    by_count: Vec<CountBar>,
    baselines: Vec<BaselineBar>,
    margin: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct CountBar {
    per_end: [usize; 2],
    worst_ratio: f64,
}

#[derive(Debug, Clone, Deserialize)]
struct BaselineBar {
    name: String,
    worst_ratio: f64,
}

impl DesignBars {
    fn of(r: &OptimisationResult) -> Self {
        DesignBars {
            by_count: r
                .by_count
                .iter()
                .map(|c| CountBar {
                    per_end: c.per_end,
                    worst_ratio: c.worst_ratio,
                })
                .collect(),
            baselines: r
                .baselines
                .iter()
                .map(|b| BaselineBar {
                    name: b.name.clone(),
                    worst_ratio: b.design.worst_ratio,
                })
                .collect(),
            margin: r.margin,
        }
    }

    /// One bar per count ("optimised, 1 + 1 dampers"), then per rule of thumb.
    fn svg(&self, caption: &str) -> String {
        let counts = self.by_count.iter().map(|c| {
            (
                format!("optimised, {} + {} dampers", c.per_end[0], c.per_end[1]),
                c.worst_ratio,
            )
        });
        let rules = self
            .baselines
            .iter()
            .map(|b| (b.name.clone(), b.worst_ratio));
        let items: Vec<(String, f64)> = counts.chain(rules).collect();
        crate::plot::ratio_bars_svg(
            &items,
            1.0 - self.margin,
            "Worst strain ratio over the band and the scenarios",
            caption,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::cancel::CancelToken;
    use std::time::{Duration, Instant};

    fn case(extra: serde_json::Value) -> String {
        let mut case = serde_json::json!({
            "conductor": "acsr-240-40",
            "span": {"length_m": 372, "tension": {"rts_percent": 20}},
            "dampers": [
                {"damper": "thesis-4r", "end": "A", "distance_m": 1.1},
                {"damper": "thesis-4r", "end": "B", "distance_m": 1.1}
            ]
        });
        for (k, v) in extra.as_object().unwrap() {
            case[k] = v.clone();
        }
        case.to_string()
    }

    /// Runs `work` with a token set `after` it starts: it must stop with
    /// `Cancelled` (so it was still running then) within `within` of the cancel.
    fn stops_mid_flight<T: std::fmt::Debug>(
        what: &str,
        after: Duration,
        within: Duration,
        work: impl FnOnce(&CancelToken) -> Result<T, OperationError>,
    ) {
        let token = CancelToken::new();
        let setter = token.clone();
        let started = Instant::now();
        let canceller = std::thread::spawn(move || {
            std::thread::sleep(after);
            setter.cancel();
        });
        let outcome = work(&token);
        let took = started.elapsed();
        canceller.join().unwrap();
        assert!(
            matches!(outcome, Err(OperationError::Cancelled)),
            "{what}: {outcome:?} after {took:?}"
        );
        assert!(took < after + within, "{what}: stopped only after {took:?}");
    }

    #[test]
    fn a_cancel_stops_every_computation_mid_flight() {
        let quick = Duration::from_millis(60);
        let within = Duration::from_millis(600);
        let modes = PreparedModes::from_json(&case(
            serde_json::json!({"modes": {"from_hz": 0, "to_hz": 150}}),
        ))
        .unwrap();
        stops_mid_flight("modes 0-150 Hz", quick, within, |c| modes.compute_with(c));
        let counted =
            PreparedModes::from_json(&case(serde_json::json!({"modes": {"count": 900}}))).unwrap();
        stops_mid_flight("900 modes", quick, within, |c| counted.compute_with(c));
        let wind = serde_json::json!({"speed_m_s": [1, 15]});
        for (what, response) in [
            ("modal", serde_json::json!({"model": "modal"})),
            ("travelling wave", serde_json::json!({"points": 5000})),
        ] {
            let prepared = PreparedResponse::from_json(&case(
                serde_json::json!({"wind": wind, "response": response}),
            ))
            .unwrap();
            stops_mid_flight(what, Duration::from_millis(30), within, |c| {
                prepared.compute_with(ResponseOutputs::default(), c)
            });
        }
        let harmonic = PreparedResponse::from_json(&case(serde_json::json!({
            "wind": wind, "response": {"model": "harmonic_balance", "points": 16, "governing": 20}
        })))
        .unwrap();
        stops_mid_flight("harmonic balance", quick, within, |c| {
            harmonic.compute_with(ResponseOutputs::default(), c)
        });
        let sweep =
            serde_json::json!({"damper": "thesis-4r", "from_hz": 5, "to_hz": 100, "points": 10000});
        let impedance = PreparedImpedance::from_json(&sweep.to_string()).unwrap();
        stops_mid_flight("impedance", Duration::from_millis(30), within, |c| {
            impedance.compute_with(c)
        });
    }
}
