//! What an optimisation searches: how many dampers per end, where, which
//! models or which counterweight mass split, which way round, and how hard
//! to search. The optimiser's own types; the input layer fills them from a
//! request (with its defaults and their assumptions).

use super::install::Installation;
use super::robust::Robustness;
use crate::model::Damper;
use serde::{Deserialize, Serialize};

/// What each damper slot may be.
#[derive(Debug, Clone, PartialEq)]
pub enum Candidates {
    /// One of these models.
    Models(Vec<Damper>),
    /// The base damper with its two counterweights re-split: total mass in
    /// `total_kg`, heavier/lighter ratio in `ratio`.
    MassSplit {
        base: Box<Damper>,
        total_kg: [f64; 2],
        ratio: [f64; 2],
    },
}

impl Candidates {
    /// The dampers the candidates are made from: the models, or the base.
    pub(crate) fn dampers(&self) -> impl Iterator<Item = &Damper> {
        let (models, base): (&[Damper], Option<&Damper>) = match self {
            Candidates::Models(m) => (m, None),
            Candidates::MassSplit { base, .. } => (&[], Some(&**base)),
        };
        models.iter().chain(base)
    }

    /// The longest messenger arm of any candidate, in m.
    pub(crate) fn longest_arm_m(&self) -> f64 {
        self.dampers()
            .flat_map(|d| d.arms.iter().map(|a| a.length_m))
            .fold(0.0, f64::max)
    }
}

/// Which arm faces the tower.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// The optimiser chooses, per damper.
    Search,
    /// The heavier counterweight toward the tower (usual practice).
    HeavierOuter,
}

/// The search, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpec {
    pub max_per_end: usize,
    /// Clamp-to-clamp distances from the suspension clamp, [min, max] m.
    pub distance_m: [f64; 2],
    pub min_spacing_m: f64,
    pub candidates: Candidates,
    pub mirror_ends: bool,
    pub orientation: Orientation,
    pub margin: f64,
    pub seed: u64,
    pub particles: usize,
    pub iterations: usize,
    /// Cross-check the recommended design on the modal model (7b) and the
    /// harmonic balance (7c).
    pub verify: bool,
    /// What varies in the field: the robust objective.
    pub robustness: Robustness,
    /// How finely the answer is printed (and judged once rounded).
    pub installation: Installation,
    /// Catalogue models other than the candidates, tried when no design protects the span.
    pub other_models: Vec<Damper>,
    /// The tension CIGRE TB 273 accepts undamped, tried likewise.
    pub tb273: Option<Tb273Tension>,
}

/// The tension CIGRE TB 273 accepts for the span undamped (resolved by the
/// input layer from the span's terrain, diameter and mass).
#[derive(Debug, Clone, PartialEq)]
pub struct Tb273Tension {
    pub tension_n: f64,
    /// How it was found, for the answer: "20.9 kN, 24.2 % RTS, H/w 2158 m".
    pub label: String,
}
