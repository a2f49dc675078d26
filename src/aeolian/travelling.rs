//! The judge (docs/physics.md §7a): travelling waves between two exact end
//! models. Each end is an [`EndModel`] terminated by the exact semi-infinite
//! conductor, giving its reflection R_j and every clamp field per unit
//! arriving wave; in the span two counter-propagating waves are graded by the
//! wind and self-damping (`wave_balance`) and reflected |R_j| at each end.
//! Every output at f scales from the end models with the amplitude of the
//! wave arriving at that end. Continuous in frequency, and one small solve
//! per end per frequency: it answers every request and judges the optimiser.

use super::balance::{Balance, Powers};
use super::modal::{modal_response, DampedModes};
use super::response::{
    zone_distances_m, ClampEvaluator, DamperAmplitudes, EndZone, Envelope, ResonanceReport,
    ResonanceResult, SpanResponse,
};
use super::settings::AeolianSettings;
use super::wave_balance::{envelope_along_span, solve_wave_balance, PerMetre, WaveBalance};
use super::ResponseError;
use crate::fem::end_model::{wave_energy_flux_w, EndModel, EndResponse};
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

/// Points of the envelope on each side of its minimum.
const ENVELOPE_POINTS_PER_HALF: usize = 60;

/// Both end models of a span, built once and reused across frequencies.
#[derive(Debug, Clone)]
pub struct TravellingWaveModel {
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

impl TravellingWaveModel {
    pub fn new(span: &Span, spec: &MeshSpec) -> Result<Self, FemError> {
        let a = EndModel::with_mesh_spec(span, End::A, spec, None)?;
        let (b_span, b_indices) = EndModel::end_span(span, End::B, spec.top_frequency_hz, None)?;
        let mirrored = same_end(&a.span, &b_span);
        let ends = if mirrored {
            vec![a]
        } else {
            vec![a, EndModel::with_mesh_spec(span, End::B, spec, None)?]
        };
        Ok(TravellingWaveModel {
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

    /// The model of end j (end B's is end A's when the two are mirror images).
    fn end_model(&self, j: usize) -> &EndModel {
        if self.mirrored {
            &self.ends[0]
        } else {
            &self.ends[j]
        }
    }

    /// Indices in the full span of end j's dampers, ordered from its clamp.
    fn damper_indices(&self, j: usize) -> &[usize] {
        match (j, self.mirrored) {
            (0, _) => &self.ends[0].damper_indices,
            (_, true) => &self.b_indices,
            (_, false) => &self.ends[1].damper_indices,
        }
    }

    /// Whether the two end models overlap: the span is too short for the
    /// travelling-wave picture (docs/physics.md §7a), and the modal model answers.
    pub fn ends_overlap(&self) -> bool {
        self.ends[0].length_m() + self.end_model(1).length_m() > self.span.length_m
    }

    /// The response at every frequency of `frequencies_hz`.
    pub fn response(
        &self,
        settings: &AeolianSettings,
        frequencies_hz: &[f64],
        damper_numbers: &[usize],
    ) -> Result<SpanResponse, ResponseError> {
        let evaluator = ClampEvaluator::new(
            settings,
            self.span.tension_n,
            self.span.conductor.ei_min_nm2,
        )?;
        let mut out = Vec::with_capacity(frequencies_hz.len());
        for &f in frequencies_hz {
            let ends = self.responses(f)?;
            let balance = self.balance_at(settings, f, &ends);
            out.push(self.report(&evaluator, f, &ends, &balance, damper_numbers));
        }
        Ok(SpanResponse::new(out))
    }

    /// The span's envelope (x from end A, loop amplitude a⁺ + a⁻ zero-to-peak)
    /// at frequency f.
    pub fn envelope(&self, settings: &AeolianSettings, f: f64) -> Result<Envelope, ResponseError> {
        let ends = self.responses(f)?;
        let balance = self.balance_at(settings, f, &ends);
        let laws = PerMetre::new(settings, f, self.span.tension_n);
        let points = envelope_along_span(
            &laws,
            settings.convention,
            self.flux_per_a2(f),
            &balance,
            ENVELOPE_POINTS_PER_HALF,
        );
        Ok(Envelope {
            frequency_hz: f,
            x_m: points.iter().map(|p| p.0).collect(),
            amplitude_zp_m: points.iter().map(|p| p.1).collect(),
        })
    }

    /// The conductor's deflection |w| near each end at frequency f, from the
    /// clamp to `reach_m[j]` (end A, end B) in `points` steps: the end
    /// model's solution for a unit arriving wave ([`EndModel::deflection`],
    /// exact past the model's length) scaled by the amplitude of the wave
    /// the balance found arriving at that end. Beyond the dampers it swings
    /// between a(1 − |R|) and a(1 + |R|), the envelope's a⁺ + a⁻ there.
    pub fn end_zones(
        &self,
        settings: &AeolianSettings,
        f: f64,
        reach_m: [f64; 2],
        points: usize,
    ) -> Result<[EndZone; 2], ResponseError> {
        let ends = self.responses(f)?;
        let balance = self.balance_at(settings, f, &ends);
        let zone = |j: usize, end: End| {
            let (model, response) = (self.end_model(j), &ends[j]);
            let arriving_m = balance.incident_m[j];
            let distance_m = zone_distances_m(reach_m[j], points);
            let deflection_zp_m = distance_m
                .iter()
                .map(|&x| arriving_m * model.deflection(response, x).0.norm())
                .collect();
            EndZone {
                end,
                frequency_hz: f,
                distance_m,
                deflection_zp_m,
            }
        };
        Ok([zone(0, End::A), zone(1, End::B)])
    }

    /// Z = ½ω k₁ (T + 2EI k₁²): a travelling wave's flux per unit amplitude squared.
    fn flux_per_a2(&self, f: f64) -> f64 {
        let c = &self.span.conductor;
        wave_energy_flux_w(self.span.tension_n, c.ei_min_nm2, c.mass_kg_m, f, 1.0)
    }

    /// The travelling-wave balance at f between the two ends' reflections.
    fn balance_at(
        &self,
        settings: &AeolianSettings,
        f: f64,
        ends: &[EndResponse; 2],
    ) -> WaveBalance {
        let laws = PerMetre::new(settings, f, self.span.tension_n);
        solve_wave_balance(
            &laws,
            settings.convention,
            self.flux_per_a2(f),
            self.span.length_m,
            [ends[0].reflection.norm(), ends[1].reflection.norm()],
        )
    }

    /// Every clamp, damper and power at f, each end's fields scaled by the
    /// amplitude of the wave arriving there.
    fn report(
        &self,
        evaluator: &ClampEvaluator,
        f: f64,
        ends: &[EndResponse; 2],
        wave: &WaveBalance,
        damper_numbers: &[usize],
    ) -> ResonanceResult {
        let span = &self.span;
        let mut report = ResonanceReport::new(evaluator);
        let mut damper_w = 0.0;
        for (j, e) in ends.iter().enumerate() {
            let a = wave.incident_m[j];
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
                let power_w = a * a * e.damper_power_w_per_a2[k];
                damper_w += power_w;
                report.damper(DamperAmplitudes {
                    number: damper_numbers.get(d).copied().unwrap_or(d + 1),
                    x_m: span.dampers[d].x_m,
                    y_b_pp_m: [a * outer, a * inner],
                    power_w,
                    counterweight_zp_m: [a * cw[0], a * cw[1]],
                });
            }
        }
        let balance = Balance {
            scale: wave.y_max_zp_m,
            status: wave.status,
            powers: Powers {
                wind: wave.wind_w,
                self_damping: wave.self_damping_w,
                dampers: damper_w,
            },
        };
        let mut result = report.finish(f, wave.y_max_zp_m, &balance);
        result.reflection_abs = Some(wave.reflection);
        result.envelope_end_mid_ratio = Some(wave.end_mid_ratio);
        // End by end, then in order along the span.
        result.clamps.sort_by(|p, q| p.x_m.total_cmp(&q.x_m));
        result.dampers.sort_by_key(|d| d.index);
        result
    }
}

/// The model that answered a judged response.
#[derive(Debug, Clone)]
pub enum Judged {
    TravellingWave(TravellingWaveModel),
    /// The span is too short for two end models (or carries no tension):
    /// the whole span on its modes.
    Modal(Box<DampedModes>),
}

/// A response as the judge gives it: the travelling-wave model on `grid_hz`,
/// or the modal model where the travelling-wave picture does not apply
/// (docs/physics.md §7a). The one place that rule lives.
#[derive(Debug, Clone)]
pub struct Judgement {
    pub response: SpanResponse,
    pub dofs: usize,
    pub by: Judged,
}

/// Judges `span` over the band (see [`Judgement`]).
pub fn judge(
    span: &Span,
    settings: &AeolianSettings,
    mesh: &MeshSpec,
    grid_hz: &[f64],
    damper_numbers: &[usize],
) -> Result<Judgement, ResponseError> {
    if span.tension_n > 0.0 {
        let model = TravellingWaveModel::new(span, mesh)?;
        if !model.ends_overlap() {
            return Ok(Judgement {
                response: model.response(settings, grid_hz, damper_numbers)?,
                dofs: model.dofs(),
                by: Judged::TravellingWave(model),
            });
        }
    }
    let (response, modes) = modal_response(span, settings, mesh, damper_numbers)?;
    Ok(Judgement {
        response,
        dofs: modes.dofs(),
        by: Judged::Modal(Box::new(modes)),
    })
}
