//! docs/physics.md §7a, the judge: travelling waves between two exact end
//! models on the 372 m ACSR 240/40 span. With no damper it is the classical
//! per-metre balance (§9.6); at every frequency the wind input less the
//! self-damping equals the power the dampers dissipate inside the end models
//! (two independent computations: a quadrature along the span and the end
//! models' finite elements); refining the frequency grid moves the worst
//! ratio by less than 1 %; a span too short for two end models is answered by
//! the modal model, which says so. The end zones the envelope picture draws
//! are the report's own numbers (|w| at 89 mm is half the suspension clamp's
//! y_b) and, past the dampers, reach the envelope's loop amplitude there.

use crate::common::*;
use std::f64::consts::PI;
use stockbridge::aeolian::response::ClampId;
use stockbridge::aeolian::settings::{AeolianSettings, WaveConvention};
use stockbridge::aeolian::travelling::{band_grid, TravellingWaveModel};
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::waves::wavenumbers;
use stockbridge::model::{End, Span};

fn with_thesis_dampers(length_m: f64, rts: f64, distance_m: f64) -> Span {
    let mut span = acsr_240_40_span(length_m, rts);
    span.dampers
        .push(place(thesis_4r_damper(0.1), distance_m, [1.0, -1.0]));
    span.dampers.push(place(
        thesis_4r_damper(0.1),
        length_m - distance_m,
        [-1.0, 1.0],
    ));
    span
}

fn judge(
    span: &Span,
    settings: &AeolianSettings,
    points: usize,
) -> stockbridge::aeolian::response::SpanResponse {
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    TravellingWaveModel::new(span, &spec)
        .unwrap()
        .response(settings, &band_grid(settings, points), &[1, 2])
        .unwrap()
}

/// The optimiser's mass-split design of issue 9: thesis-4r with 0.58 and
/// 0.92 kg counterweights, one per end at 1.38 m.
fn mass_split_design(rts: f64) -> Span {
    let mut span = with_thesis_dampers(372.0, rts, 1.38);
    for d in &mut span.dampers {
        d.damper.arms[0].counterweight_kg = 0.58;
        d.damper.arms[1].counterweight_kg = 0.92;
    }
    span
}

/// §9.6: no damper, both ends reflect everything; the loops are uniform at
/// the classical per-metre amplitude p_w(Y) = p_c(Y).
#[test]
fn bare_span_is_the_classical_per_metre_balance() {
    let span = acsr_240_40_span(372.0, 0.2);
    let settings = acsr_240_40_settings();
    let r = judge(&span, &settings, 60);
    for res in &r.resonances {
        let y = classical_y(&settings, res.frequency_hz, span.tension_n);
        assert!(
            rel_err(res.y_max_zp_m, y) < 1e-6,
            "f {}: {} vs {y}",
            res.frequency_hz,
            res.y_max_zp_m
        );
        assert!(res
            .reflection_abs
            .unwrap()
            .iter()
            .all(|r| (1.0 - r).abs() < 1e-9));
        assert_eq!(res.envelope_end_mid_ratio, Some(1.0));
        let p = &res.power_w;
        assert!((p.wind - p.self_damping).abs() < 1e-6 * p.wind);
    }
}

/// Energy at every frequency: wind − self-damping (integrated along the
/// graded envelope) = Σ damper power (from the end models' solutions).
#[test]
fn wind_input_equals_dissipation_at_every_frequency() {
    for convention in [WaveConvention::LoopMax, WaveConvention::Energy] {
        let mut settings = acsr_240_40_settings();
        settings.convention = convention;
        for (rts, d) in [(0.15, 1.5), (0.2, 1.1), (0.25, 1.1)] {
            let r = judge(&with_thesis_dampers(372.0, rts, d), &settings, 80);
            let mut worst: f64 = 0.0;
            for res in &r.resonances {
                let p = &res.power_w;
                let e = (p.wind - p.self_damping - p.dampers).abs() / p.wind;
                worst = worst.max(e);
            }
            println!("{convention:?} {rts} RTS, {d} m: largest energy residual {worst:.1e}");
            assert!(worst < 1e-6, "{convention:?} {rts}: {worst:e}");
        }
    }
}

/// The grid is converged: 8 times the report's 120 frequencies move the
/// worst ratio by < 1 %, for both conventions and three tensions.
#[test]
fn refining_the_frequency_grid_moves_the_worst_ratio_below_one_percent() {
    for convention in [WaveConvention::LoopMax, WaveConvention::Energy] {
        let mut settings = acsr_240_40_settings();
        settings.convention = convention;
        for (rts, d, split) in [
            (0.15, 1.5, false),
            (0.2, 1.1, false),
            (0.25, 1.38, true),
            (0.15, 1.38, true),
        ] {
            let span = if split {
                mass_split_design(rts)
            } else {
                with_thesis_dampers(372.0, rts, d)
            };
            let coarse = judge(&span, &settings, 120).worst_ratio();
            let fine = judge(&span, &settings, 960).worst_ratio();
            println!(
                "{convention:?} {rts} RTS {d} m: 120 points {coarse:.4}, 960 points {fine:.4}"
            );
            assert!(rel_err(coarse, fine) < 0.01, "{coarse} vs {fine}");
        }
    }
}

/// Each frequency reports both ends' |R| and the envelope's end/mid ratio;
/// a nearly matched damper (15 % RTS, 1.5 m) grades the envelope toward the
/// ends, |R| and the ratio agree with the closed form (1 + |R|)/(2√|R|).
#[test]
fn matched_damper_grades_the_envelope_toward_the_ends() {
    let span = with_thesis_dampers(372.0, 0.15, 1.5);
    let mut settings = acsr_240_40_settings();
    let lm = judge(&span, &settings, 120);
    settings.convention = WaveConvention::Energy;
    let en = judge(&span, &settings, 120);
    let most = lm
        .resonances
        .iter()
        .max_by(|a, b| {
            a.envelope_end_mid_ratio
                .partial_cmp(&b.envelope_end_mid_ratio)
                .unwrap()
        })
        .unwrap();
    let r = most.reflection_abs.unwrap();
    println!(
        "largest end/mid {:.3} at {:.2} Hz, |R| {:.3} {:.3}",
        most.envelope_end_mid_ratio.unwrap(),
        most.frequency_hz,
        r[0],
        r[1]
    );
    assert!(most.envelope_end_mid_ratio.unwrap() > 1.02);
    let expected = (1.0 + r[0]) / (2.0 * r[0].sqrt());
    assert!(rel_err(most.envelope_end_mid_ratio.unwrap(), expected) < 1e-6);
    println!(
        "worst ratio: loop_max {:.4}, energy {:.4}",
        lm.worst_ratio(),
        en.worst_ratio()
    );
}

/// The end zones are the end models' fields at the balance's amplitudes:
/// 89 mm from each clamp |w| is half the suspension clamp's y_b (pp) of the
/// report at the same frequency, and over a loop past the damper the largest
/// |w| is the envelope's loop amplitude a⁺ + a⁻ at that end (measured:
/// within 1e-6; the zone holds the arriving amplitude fixed over its few
/// metres, where the envelope is graded by wind and self-damping, and its
/// peak is sampled on a grid).
#[test]
fn end_zones_are_the_clamp_report_and_the_envelope_near_each_end() {
    let span = with_thesis_dampers(372.0, 0.2, 1.1);
    let settings = acsr_240_40_settings();
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    let model = TravellingWaveModel::new(&span, &spec).unwrap();
    let c = &span.conductor;
    for f in [15.0, 35.0, 59.0] {
        let report = &model.response(&settings, &[f], &[1, 2]).unwrap().resonances[0];
        let near_clamp = model.end_zones(&settings, f, [0.89; 2], 11).unwrap();
        for (zone, end) in near_clamp.iter().zip([End::A, End::B]) {
            let clamp = report
                .clamps
                .iter()
                .find(|k| k.location == ClampId::Suspension(end))
                .unwrap();
            let w = zone.deflection_zp_m[1];
            assert!(
                rel_err(w, 0.5 * clamp.y_b_pp_m) < 1e-9,
                "{f} Hz, {end:?}: |w(89 mm)| {w} vs y_b/2 {}",
                0.5 * clamp.y_b_pp_m
            );
        }

        let (k1, _) = wavenumbers(span.tension_n, c.ei_min_nm2, c.mass_kg_m, 2.0 * PI * f);
        let loop_m = PI / k1;
        let past_damper_m = 1.1 + 0.6;
        let zones = model
            .end_zones(&settings, f, [past_damper_m + 1.5 * loop_m; 2], 2001)
            .unwrap();
        let envelope = model.envelope(&settings, f).unwrap();
        let at_end = [
            envelope.amplitude_zp_m[0],
            *envelope.amplitude_zp_m.last().unwrap(),
        ];
        assert!(
            envelope.x_m[0].abs() < 1e-6 && (envelope.x_m.last().unwrap() - 372.0).abs() < 1e-6
        );
        for (zone, loop_zp_m) in zones.iter().zip(at_end) {
            let peak = zone
                .distance_m
                .iter()
                .zip(&zone.deflection_zp_m)
                .filter(|(d, _)| **d >= past_damper_m)
                .map(|(_, w)| *w)
                .fold(0.0, f64::max);
            assert!(
                rel_err(peak, loop_zp_m) < 1e-5,
                "{f} Hz, {:?}: zone peak {peak} vs envelope {loop_zp_m}",
                zone.end
            );
        }
    }
}
