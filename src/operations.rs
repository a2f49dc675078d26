//! The operations every interface offers (the CLI and the HTTP service): each takes
//! the request JSON text, resolves it through `input`, computes with the
//! physics layers and returns the serialisable answer of PRODUCT.md "Key
//! output fields". One implementation, so CLI and service cannot drift.

use crate::aeolian::fast::{band_grid, FastModel};
use crate::aeolian::life::{fatigue_summary, FatigueSummary};
use crate::aeolian::resonance::{full_response_with_system, worst_envelope};
use crate::aeolian::response::SpanResponse;
use crate::aeolian::settings::{scenario_settings, AeolianSettings};
use crate::aeolian::settings::{settings_from_case, CONDUCTOR_SHAPE_LOSS_FACTOR};
use crate::fem::impedance::{frequency_grid, lab_impedance, ImpedancePoint};
use crate::fem::mesh::MeshSpec;
use crate::fem::modes::{span_modes, ModeRange};
use crate::fem::FemError;
use crate::input::{self, FieldError, InputError, MeshOptions, ModesRequest};
use crate::optimise::control::{CancelToken, Progress};
use crate::optimise::objective::{EvalError, ScenarioModel, SEARCH_BAND_POINTS};
use crate::optimise::{OptimisationResult, Problem};
use serde::Serialize;

/// Why an operation gave no answer.
#[derive(Debug, thiserror::Error)]
pub enum OperationError {
    /// The request is malformed or not a real span (400 / 422, with field paths).
    #[error("{0}")]
    Input(#[from] InputError),
    /// The computation itself failed (500): a defect or a numerical breakdown.
    #[error("computation failed: {0}")]
    Compute(FemError),
    /// Stopped on request.
    #[error("cancelled")]
    Cancelled,
}

impl OperationError {
    pub fn http_status(&self) -> u16 {
        match self {
            OperationError::Input(e) => e.http_status(),
            OperationError::Compute(_) => 500,
            OperationError::Cancelled => 409,
        }
    }

    /// A physics error caused by what the user asked for becomes a field error.
    fn from_fem(e: FemError, path: &str) -> Self {
        match e {
            FemError::MeshTooLarge { .. } | FemError::SingularDamper { .. } => {
                OperationError::Input(InputError::Invalid(vec![FieldError::new(
                    path,
                    e.to_string(),
                )]))
            }
            other => OperationError::Compute(other),
        }
    }
}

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

/// Answer of `impedance`.
#[derive(Debug, Clone, Serialize)]
pub struct ImpedanceOutput {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damper: Option<String>,
    pub points: Vec<ImpedancePoint>,
    pub assumptions: Vec<String>,
}

/// The mesh specification a case asks for, with `top_frequency_hz` as a floor.
pub fn mesh_spec(options: &MeshOptions) -> MeshSpec {
    MeshSpec {
        top_frequency_hz: options.top_frequency_hz.unwrap_or(0.0),
        elements_per_half_wave: options.elements_per_half_wave as usize,
        max_element_m: options.max_element_m,
        messenger_elements: options.messenger_elements as usize,
    }
}

/// Natural frequencies of the coupled span (PHYSICS.md §4).
pub fn modes(case_json: &str) -> Result<ModesOutput, OperationError> {
    let case = input::load_case(case_json)?;
    let range = match case.modes {
        ModesRequest::Count(n) => ModeRange::Count(n),
        ModesRequest::Band { from_hz, to_hz } => ModeRange::Interval { from_hz, to_hz },
    };
    let spec = mesh_spec(&case.mesh);
    let solution =
        span_modes(&case.span, range, &spec).map_err(|e| OperationError::from_fem(e, "modes"))?;
    let mut assumptions = case.assumptions;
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

/// Elements per messenger arm for the impedance curve (converged: see tests/physics/mesh_convergence.rs).
const IMPEDANCE_MESSENGER_ELEMENTS: usize = 8;

fn impedance_of(request: input::ImpedanceRequest) -> Result<ImpedanceOutput, OperationError> {
    let grid = frequency_grid(request.from_hz, request.to_hz, request.points);
    let points = lab_impedance(&request.damper, &grid, IMPEDANCE_MESSENGER_ELEMENTS)
        .map_err(|e| OperationError::from_fem(e, "damper"))?;
    Ok(ImpedanceOutput {
        damper: request.damper.id.clone(),
        points,
        assumptions: request.assumptions,
    })
}

/// Laboratory impedance curve of a damper from the HTTP request form
/// `{"damper": id or object, "from_hz", "to_hz", "points"}`.
pub fn impedance(request_json: &str) -> Result<ImpedanceOutput, OperationError> {
    impedance_of(input::parse_impedance_request(request_json)?)
}

/// The CLI form: a catalogue id, a damper object, or a full request.
pub fn impedance_cli(arg_or_json: &str) -> Result<ImpedanceOutput, OperationError> {
    impedance_of(input::parse_impedance_cli(arg_or_json)?)
}

/// The impedance curve as an SVG plot (magnitude, phase, power at 0.1 m/s).
pub fn impedance_svg(out: &ImpedanceOutput) -> String {
    let title = match &out.damper {
        Some(id) => format!("Laboratory impedance of damper {id}"),
        None => "Laboratory impedance of the damper".to_string(),
    };
    crate::plot::impedance_svg(&out.points, &title)
}

/// Answer of `response`.
#[derive(Debug, Clone, Serialize)]
pub struct ResponseOutput {
    /// "full": every resonance of the coupled span (PHYSICS.md §7); "fast":
    /// semi-infinite end models on a frequency grid (the optimiser's model).
    pub model: &'static str,
    #[serde(flatten)]
    pub response: SpanResponse,
    pub limit: input::LimitInput,
    pub band_hz: [f64; 2],
    pub dofs: usize,
    /// With a wind climate: Miner's damage per year and life at each clamp location.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fatigue: Option<FatigueSummary>,
    pub assumptions: Vec<String>,
}

/// The response of a resolved span with the case's chosen model.
fn span_response(
    case: &input::ResolvedCase,
    span: &crate::model::Span,
    settings: &AeolianSettings,
    assumptions: &mut Vec<String>,
) -> Result<(SpanResponse, usize, &'static str), OperationError> {
    let mut spec = mesh_spec(&case.mesh);
    spec.top_frequency_hz = spec.top_frequency_hz.max(settings.band_hz()[1]);
    let numbers: Vec<usize> = case.damper_case_indices.iter().map(|i| i + 1).collect();
    let fem = |e| OperationError::from_fem(e, "wind.speed_m_s");
    match case.response_model {
        input::ResponseModel::Full => {
            assumptions.push(format!(
                "full model: conductor structural loss factor {CONDUCTOR_SHAPE_LOSS_FACTOR:e} used only to keep the resonant shape finite; its dissipation is the self-damping law's"
            ));
            let (r, solution) =
                full_response_with_system(span, settings, &spec, &numbers).map_err(fem)?;
            Ok((r, solution.system.dofs.count, "full"))
        }
        input::ResponseModel::Fast => {
            assumptions.push(format!(
                "fast model: uniform loops over the span, end regions exact with semi-infinite terminations, {} frequencies across the band",
                case.response_points
            ));
            let model = FastModel::new(span, &spec).map_err(fem)?;
            let r = model
                .response(
                    settings,
                    &band_grid(settings, case.response_points),
                    &numbers,
                )
                .map_err(fem)?;
            Ok((r, model.dofs(), "fast"))
        }
    }
}

/// Aeolian response over the band (PRODUCT.md "response").
pub fn response(case_json: &str) -> Result<ResponseOutput, OperationError> {
    let case = input::load_case(case_json)?;
    let mut assumptions = case.assumptions.clone();
    let settings = settings_from_case(&case, &mut assumptions)?;
    let (response, dofs, model) = span_response(&case, &case.span, &settings, &mut assumptions)?;
    let fatigue = settings
        .climate
        .as_ref()
        .map(|c| fatigue_summary(&response, c, settings.speed_m_s, settings.layers));
    Ok(ResponseOutput {
        model,
        fatigue,
        response,
        limit: case.limit,
        band_hz: settings.band_hz(),
        dofs,
        assumptions,
    })
}

/// The response as an SVG plot: worst strain ratio against wind speed, for
/// the bare span and for the case's dampers, with the limit line.
pub fn response_svg(case_json: &str) -> Result<String, OperationError> {
    let case = input::load_case(case_json)?;
    let mut assumptions = Vec::new();
    let settings = settings_from_case(&case, &mut assumptions)?;
    let (damped, _, _) = span_response(&case, &case.span, &settings, &mut assumptions)?;
    let mut bare_span = case.span.clone();
    bare_span.dampers.clear();
    let (bare, _, _) = span_response(&case, &bare_span, &settings, &mut assumptions)?;
    let label = limit_label(&case.limit);
    let mut series: Vec<(&str, &SpanResponse)> = vec![("bare span", &bare)];
    if !case.span.dampers.is_empty() {
        series.push(("with the dampers given", &damped));
    }
    Ok(crate::plot::response_svg(&series, &label))
}

/// The amplitude envelope along the span at the worst resonance of the full
/// model (whatever `response.model` says: only the full model has a span shape).
pub fn envelope_svg(case_json: &str) -> Result<String, OperationError> {
    let case = input::load_case(case_json)?;
    let mut assumptions = Vec::new();
    let settings = settings_from_case(&case, &mut assumptions)?;
    let mut spec = mesh_spec(&case.mesh);
    spec.top_frequency_hz = spec.top_frequency_hz.max(settings.band_hz()[1]);
    let numbers: Vec<usize> = case.damper_case_indices.iter().map(|i| i + 1).collect();
    let fem = |e| OperationError::from_fem(e, "wind.speed_m_s");
    let (response, solution) =
        full_response_with_system(&case.span, &settings, &spec, &numbers).map_err(fem)?;
    let envelope = worst_envelope(&solution, &response).map_err(fem)?;
    Ok(match envelope {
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

fn limit_label(limit: &input::LimitInput) -> String {
    match limit.kind {
        input::LimitKind::StrainPpUe(v) => format!("{v} µε peak-to-peak"),
        input::LimitKind::StressZpPa(v) => format!("{:.1} MPa zero-to-peak", v / 1e6),
        input::LimitKind::EpriEndurance { stress_zp_pa, .. } => {
            format!("EPRI endurance {:.1} MPa zp", stress_zp_pa / 1e6)
        }
    }
}

/// Answer of `optimise`.
#[derive(Debug, Clone, Serialize)]
pub struct OptimiseOutput {
    #[serde(flatten)]
    pub result: OptimisationResult,
    pub limit: input::LimitInput,
    pub assumptions: Vec<String>,
}

/// Damper placement optimisation (PRODUCT.md "optimisation request/result").
pub fn optimise(
    request_json: &str,
    on_progress: &(dyn Fn(Progress) + Sync),
    cancel: &CancelToken,
) -> Result<OptimiseOutput, OperationError> {
    let raw = input::parse_case(request_json)?;
    let case = input::resolve_case(&raw)?;
    let mut assumptions = case.assumptions.clone();
    if !case.span.dampers.is_empty() {
        assumptions.push("dampers: the case's dampers are ignored by the optimiser (they only name default candidates)".into());
    }
    let base = settings_from_case(&case, &mut assumptions)?;
    let spec = input::resolve_search(&raw, &case, &mut assumptions)?;
    let mut scenarios = Vec::new();
    for sc in &spec.scenarios {
        let settings = scenario_settings(&base, &case, sc)?;
        scenarios.push(ScenarioModel {
            label: sc.label.clone(),
            tension_n: sc.tension_n,
            grid_hz: band_grid(&settings, SEARCH_BAND_POINTS),
            settings,
        });
    }
    let mut mesh = mesh_spec(&case.mesh);
    let top = scenarios
        .iter()
        .map(|s| s.settings.band_hz()[1])
        .fold(0.0, f64::max);
    mesh.top_frequency_hz = mesh.top_frequency_hz.max(top);
    let mut span = case.span.clone();
    span.dampers.clear();
    let problem = Problem {
        span,
        verify: spec.verify,
        spec,
        scenarios,
        mesh,
        assumptions: &mut assumptions,
    };
    let result = crate::optimise::optimise(problem, cancel, on_progress).map_err(|e| match e {
        EvalError::Cancelled => OperationError::Cancelled,
        EvalError::Fem(f) => OperationError::from_fem(f, "search"),
    })?;
    Ok(OptimiseOutput {
        result,
        limit: case.limit,
        assumptions,
    })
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
                c.verified_worst_ratio.unwrap_or(c.worst_ratio),
            )
        })
        .collect();
    items.extend(r.baselines.iter().map(|b| {
        (
            b.name.clone(),
            b.verified_worst_ratio.unwrap_or(b.worst_ratio),
        )
    }));
    crate::plot::ratio_bars_svg(
        &items,
        1.0 - r.margin,
        "Worst strain ratio over the band and the scenarios",
    )
}
