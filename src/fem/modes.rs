//! Natural frequencies and mode shapes of the coupled system (docs/physics.md §4):
//! Kφ = ω²Mφ with η = 0, solved on the skyline matrices by Sturm counts and
//! inverse iteration. The mesh is chosen for the highest frequency asked and
//! refined if the modes found go past it. A caller that needs only the
//! frequencies asks for no shapes ([`SolveControl::vectors`]): a wide band's
//! shapes are most of the memory (modes × DOFs × 8 bytes).

use super::assembly::{assemble, System};
use super::mesh::{build_mesh, MeshSpec};
use super::waves::pinned_frequency_hz;
use super::FemError;
use crate::linalg::eigen::{eigenpairs_in_interval_with, lowest_eigenpairs_with, SolveControl};
use crate::model::Span;
use std::f64::consts::PI;

/// Which modes to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeRange {
    /// The lowest N.
    Count(usize),
    /// Every mode with from_hz ≤ f < to_hz.
    Interval { from_hz: f64, to_hz: f64 },
}

/// One natural mode. `index` is its global number (1 = lowest), also for an interval.
#[derive(Debug, Clone)]
pub struct Mode {
    pub index: usize,
    pub frequency_hz: f64,
    /// M-normalised shape over the global DOFs (empty when the solve kept no shapes).
    pub vector: Vec<f64>,
}

/// Modes of an assembled system.
pub fn natural_modes(system: &System, range: ModeRange) -> Result<Vec<Mode>, FemError> {
    natural_modes_with(system, range, SolveControl::full())
}

/// [`natural_modes`] under `control`: shapes kept or not, and a cancel token.
pub fn natural_modes_with(
    system: &System,
    range: ModeRange,
    control: SolveControl,
) -> Result<Vec<Mode>, FemError> {
    let (k, m) = (&system.stiffness, &system.mass);
    let to_lambda = |f: f64| (2.0 * PI * f).powi(2);
    let (pairs, first_index) = match range {
        ModeRange::Count(n) => (lowest_eigenpairs_with(k, m, n, control)?, 1),
        ModeRange::Interval { from_hz, to_hz } => {
            let below = crate::linalg::eigen::count_below(k, m, to_lambda(from_hz))?;
            (
                eigenpairs_in_interval_with(k, m, to_lambda(from_hz), to_lambda(to_hz), control)?,
                below + 1,
            )
        }
    };
    Ok(pairs
        .into_iter()
        .enumerate()
        .map(|(i, p)| Mode {
            index: first_index + i,
            frequency_hz: p.lambda.max(0.0).sqrt() / (2.0 * PI),
            vector: p.vector,
        })
        .collect())
}

/// A span's modes on a mesh fitted to them.
#[derive(Debug, Clone)]
pub struct ModalSolution {
    pub system: System,
    pub modes: Vec<Mode>,
    pub mesh: MeshSpec,
}

/// Meshes the span for `range` and solves. `spec.top_frequency_hz` is taken as
/// a floor; a count request starts from the bare pinned span's estimate and
/// remeshes if the modes found reach past the mesh's top frequency.
pub fn span_modes(
    span: &Span,
    range: ModeRange,
    spec: &MeshSpec,
) -> Result<ModalSolution, FemError> {
    span_modes_with(span, range, spec, SolveControl::full())
}

/// The mesh [`span_modes`] starts from: `spec` with its top frequency raised
/// to the band's top, or for a count to 1.2 times the bare pinned span's
/// frequency of the next mode.
pub fn starting_spec(span: &Span, range: ModeRange, spec: &MeshSpec) -> MeshSpec {
    let c = &span.conductor;
    let wanted_top = match range {
        ModeRange::Count(n) => {
            1.2 * pinned_frequency_hz(
                n + 1,
                span.length_m,
                span.tension_n,
                c.ei_min_nm2,
                c.mass_kg_m,
            )
        }
        ModeRange::Interval { to_hz, .. } => to_hz,
    };
    spec.reaching(wanted_top)
}

/// [`span_modes`] under `control`: shapes kept or not, and a cancel token.
pub fn span_modes_with(
    span: &Span,
    range: ModeRange,
    spec: &MeshSpec,
    control: SolveControl,
) -> Result<ModalSolution, FemError> {
    let mut spec = starting_spec(span, range, spec);
    for _ in 0..4 {
        let mesh = build_mesh(span, &spec)?;
        let system = assemble(span, &mesh)?;
        let modes = natural_modes_with(&system, range, control)?;
        let highest = modes.last().map_or(0.0, |m| m.frequency_hz);
        if highest <= spec.top_frequency_hz {
            return Ok(ModalSolution {
                system,
                modes,
                mesh: spec,
            });
        }
        spec.top_frequency_hz = 1.25 * highest;
    }
    Err(FemError::MeshDidNotSettle)
}
