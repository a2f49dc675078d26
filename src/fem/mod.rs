//! Finite element model of the conductor coupled two-way with every
//! Stockbridge damper on it (docs/physics.md §2–4): element kernels (`beam`,
//! `damper`), the automatic `mesh`, global `assembly` on skyline storage,
//! natural frequencies (`modes`) and each damper's own `impedance`.

pub mod assembly;
pub mod beam;
pub mod damper;
pub mod impedance;
pub mod mesh;
pub mod modes;
pub mod newmark;
pub mod waves;

use crate::linalg::skyline::LinalgError;

/// Failures of the finite element layer; none is a panic.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum FemError {
    #[error("the mesh would have {dofs} degrees of freedom, above the limit of {limit}: lower the top frequency or shorten the span")]
    MeshTooLarge { dofs: usize, limit: usize },
    #[error("linear algebra failed: {0}")]
    Linalg(#[from] LinalgError),
    #[error("the damper's arms are exactly at an undamped internal resonance at {frequency_hz} Hz; give them a loss factor")]
    SingularDamper { frequency_hz: f64 },
    #[error("{0}")]
    Invalid(String),
}
