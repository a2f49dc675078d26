//! Progress reporting and cancellation of an optimisation: the CLI draws a
//! progress bar from it, the service stores it in the job row and sets the
//! token on `DELETE`. The token itself is [`crate::linalg::cancel`]'s, the
//! one every long loop checks.

use serde::{Deserialize, Serialize};

/// A snapshot of a running optimisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Fraction of the planned work done, 0..=1; it never goes back.
    pub fraction: f64,
    /// Objective evaluations so far.
    pub evaluations: u64,
    /// The best verified design's robust worst ratio so far (rounded as it
    /// would be installed, at the report's resolution): the figure the
    /// answer will show for it. It only improves.
    pub best_ratio: Option<f64>,
    /// What the optimiser is doing ("search 2 per end", "verification"…).
    #[serde(default)]
    pub phase: String,
    /// Seconds left at the pace so far, once there is a pace to go by.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_s: Option<f64>,
    /// The best verified design so far, as an engineer reads it: kept by a
    /// cancelled job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best: Option<BestSoFar>,
    /// A line's spans done of its total (`stockbridge line`, line jobs);
    /// None for one optimisation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spans: Option<SpanCounts>,
}

/// How far a line is: spans and distinct computations done of their totals.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpanCounts {
    /// Spans whose every computation has finished.
    pub done: usize,
    pub total: usize,
    /// Distinct computations (spans with equal inputs share one) finished, of all.
    pub tasks_done: usize,
    pub tasks_total: usize,
    /// The ids of the spans being computed now.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub current: Vec<String>,
}

impl Progress {
    /// A snapshot with no phase, ETA or design (stand-ins and tests).
    pub fn simple(fraction: f64, evaluations: u64, best_ratio: Option<f64>) -> Self {
        Progress {
            fraction,
            evaluations,
            best_ratio,
            phase: String::new(),
            eta_s: None,
            best: None,
            spans: None,
        }
    }
}

/// The best verified design while the optimiser runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestSoFar {
    pub per_end: [usize; 2],
    /// One line per damper: model, end, distance, orientation.
    pub dampers: Vec<String>,
    pub worst_ratio: f64,
}

/// The cancel flag, shared with the physics' own long loops.
pub use crate::linalg::cancel::CancelToken;
