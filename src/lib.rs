//! stockbridge: how many Stockbridge dampers, which masses and where, so that
//! aeolian vibration never bends an overhead conductor past its fatigue limit.
//!
//! Layers, lowest first; each uses only those listed before it (a test,
//! `tests/physics/layers.rs`, holds the arrows, and the physics free of the
//! input layer, JSON and files):
//! - [`model`]: the resolved span in SI units, placement geometry, and every
//!   fixed constant ([`model::standards`]).
//! - [`linalg`]: skyline LDLᵀ (real and complex) and the interval eigensolver.
//! - [`fem`]: tensioned-beam and Stockbridge damper elements, mesh, assembly,
//!   natural frequencies, damper impedance, wave terminations, time domain.
//! - [`aeolian`]: wind input, self-damping, strain, fatigue, and the energy
//!   balance on the coupled response (full span and fast end models).
//! - [`optimise`]: the damper placement optimiser and its design space, with
//!   progress and cancellation.
//! - [`catalogue`]: the built-in data files, parsed once.
//! - [`input`]: the user's request (JSON): validation with field paths,
//!   defaults and assumptions, resolution into the layers above.
//! - [`plot`]: SVG pictures of responses, impedance and designs.
//! - [`operations`]: modes, impedance, response, optimise: from request text
//!   to answer, shared by every interface.
//! - [`service`]: the HTTP API (axum) with persistent asynchronous jobs.
//! - `cli` (in the binary): the command line over the same operations.

pub mod aeolian;
pub mod catalogue;
pub mod fem;
pub mod input;
pub mod linalg;
pub mod model;
pub mod operations;
pub mod optimise;
pub mod plot;
pub mod service;
