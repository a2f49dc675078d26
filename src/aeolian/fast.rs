//! The optimiser's fast path (docs/physics.md §7 "Fast path"). Spans are long
//! against loops, so the end regions decide everything: each end is an
//! [`EndModel`] terminated by the exact semi-infinite conductor, giving its
//! reflection R_j and clamp fields per unit incoming wave. In the span the
//! loops are taken uniform with antinode Y; the wave arriving at end j has
//! amplitude A_j = Y/(1 + |R_j|) and the end absorbs its dampers' power at
//! A_j. The balance L·p_w(Y) = L·p_c(Y) + Σ_j P_j(Y) is continuous in f and
//! costs one small solve per end per frequency.

use super::balance::{solve_balance, Loops};
use super::response::{ClampEvaluator, DamperAmplitudes, ResonanceReport, SpanResponse};
use super::settings::AeolianSettings;
use super::ResponseError;
use crate::fem::end_model::{EndModel, EndResponse};
use crate::fem::mesh::MeshSpec;
use crate::fem::FemError;
use crate::model::{End, Span, Support};

/// `points` frequencies spaced geometrically across the band.
pub fn band_grid(settings: &AeolianSettings, points: usize) -> Vec<f64> {
    let [lo, hi] = settings.band_hz();
    let n = points.max(2);
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// Both end models of a span, built once and reused across frequencies.
#[derive(Debug, Clone)]
pub struct FastModel {
    span: Span,
    ends: Vec<EndModel>,
    /// When end B is the mirror image of end A (to 1 µm), its response is
    /// A's and only its dampers' indices (`b_indices`) differ.
    mirrored: bool,
    b_indices: Vec<usize>,
}

/// Whether two end regions are the same to 1 µm.
fn same_end(a: &Span, b: &Span) -> bool {
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-6;
    close(a.length_m, b.length_m)
        && a.supports == b.supports
        && a.dampers.len() == b.dampers.len()
        && a.dampers
            .iter()
            .zip(&b.dampers)
            .all(|(p, q)| close(p.x_m, q.x_m) && p.arm_sign == q.arm_sign && p.damper == q.damper)
}

impl FastModel {
    pub fn new(span: &Span, spec: &MeshSpec) -> Result<Self, FemError> {
        let a = EndModel::with_mesh_spec(span, End::A, spec, None)?;
        let (b_span, b_indices) = EndModel::end_span(span, End::B, spec.top_frequency_hz, None)?;
        let mirrored = same_end(&a.span, &b_span);
        let ends = if mirrored {
            vec![a]
        } else {
            vec![a, EndModel::with_mesh_spec(span, End::B, spec, None)?]
        };
        Ok(FastModel {
            span: span.clone(),
            ends,
            mirrored,
            b_indices,
        })
    }

    /// Unknowns of the end models together.
    pub fn dofs(&self) -> usize {
        self.ends.iter().map(|e| e.dofs()).sum()
    }

    fn responses(&self, f: f64) -> Result<[EndResponse; 2], FemError> {
        let a = self.ends[0].respond(f)?;
        let b = if self.mirrored {
            a.clone()
        } else {
            self.ends[1].respond(f)?
        };
        Ok([a, b])
    }

    /// Indices in the full span of end j's dampers, ordered from its clamp.
    fn damper_indices(&self, j: usize) -> &[usize] {
        match (j, self.mirrored) {
            (0, _) => &self.ends[0].damper_indices,
            (_, true) => &self.b_indices,
            (_, false) => &self.ends[1].damper_indices,
        }
    }

    /// The response at every frequency of `frequencies_hz`.
    pub fn response(
        &self,
        settings: &AeolianSettings,
        frequencies_hz: &[f64],
        damper_numbers: &[usize],
    ) -> Result<SpanResponse, ResponseError> {
        let span = &self.span;
        let evaluator = ClampEvaluator::new(settings, span.tension_n, span.conductor.ei_min_nm2)?;
        let lengths = [span.length_m];
        let unit = [1.0];
        let mut out = Vec::with_capacity(frequencies_hz.len());
        for &f in frequencies_hz {
            let ends = self.responses(f)?;
            // Damper power per Y²: each end's dampers at A_j = Y/(1 + |R_j|).
            let per_y2: Vec<f64> = ends
                .iter()
                .map(|e| 1.0 / (1.0 + e.reflection.norm()).powi(2))
                .collect();
            let damper_unit: f64 = ends
                .iter()
                .zip(&per_y2)
                .map(|(e, w)| w * e.damper_power_w_per_a2.iter().sum::<f64>())
                .sum();
            let balance = solve_balance(
                Loops {
                    lengths_m: &lengths,
                    y_zp_m: &unit,
                },
                f,
                span.tension_n,
                damper_unit,
                settings,
            );
            let y = balance.scale;
            let mut report = ResonanceReport::new(&evaluator);
            for (j, (e, w)) in ends.iter().zip(&per_y2).enumerate() {
                let a = y * w.sqrt();
                let (end, x_clamp) = if j == 0 {
                    (End::A, 0.0)
                } else {
                    (End::B, span.length_m)
                };
                if span.supports[j] == Support::Clamped {
                    report.suspension(end, x_clamp, a * e.suspension_y_b_pp_per_a);
                }
                for (k, &d) in self.damper_indices(j).iter().enumerate() {
                    let [outer, inner] = e.damper_y_b_pp_per_a[k];
                    let cw = e.counterweight_zp_per_a[k];
                    report.damper(DamperAmplitudes {
                        number: damper_numbers.get(d).copied().unwrap_or(d + 1),
                        x_m: span.dampers[d].x_m,
                        y_b_pp_m: [a * outer, a * inner],
                        power_w: a * a * e.damper_power_w_per_a2[k],
                        counterweight_zp_m: [a * cw[0], a * cw[1]],
                    });
                }
            }
            let mut result = report.finish(f, y, &balance);
            // End by end, then in order along the span.
            result.clamps.sort_by(|p, q| p.x_m.total_cmp(&q.x_m));
            result.dampers.sort_by_key(|d| d.index);
            out.push(result);
        }
        Ok(SpanResponse::new(out))
    }
}
