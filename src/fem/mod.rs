//! Finite element model of the conductor coupled two-way with every
//! Stockbridge damper on it (docs/physics.md §2–4): element kernels (`beam`,
//! `damper`), the automatic `mesh`, global `assembly` on skyline storage,
//! natural frequencies (`modes`), each damper's own `impedance`, free waves
//! (`waves`), one span end closed by the exact semi-infinite conductor
//! (`end_model`), and the time domain (`newmark`). Structural dynamics only:
//! no wind, no self-damping law, no strain limit.

pub mod assembly;
pub mod beam;
pub mod damper;
pub mod end_model;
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
    #[error("the mesh did not settle: modes kept exceeding the mesh's top frequency")]
    MeshDidNotSettle,
    /// A model that cannot be built as asked (an end model too short, a
    /// time step out of range), in words naming what and why.
    #[error("{0}")]
    Invalid(String),
}

impl FemError {
    /// The error of a computation stopped by its cancel token.
    pub fn cancelled() -> Self {
        FemError::Linalg(LinalgError::Cancelled)
    }

    /// Whether the computation was stopped by its cancel token, not failed.
    pub fn is_cancelled(&self) -> bool {
        matches!(self, FemError::Linalg(LinalgError::Cancelled))
    }
}
