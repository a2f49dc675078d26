//! docs/physics.md §9.10 on the damped-mode model (§7b): a vanishing damper
//! (masses, inertias and stiffnesses × 1e-4) returns the bare span's worst
//! ratio within 0.5 %. The headline case of issue 9 — `rte-z5` × 1e-4, one
//! per end at 1.5 m, 372 m ACSR 240/40 at 20 % RTS — where the old full model
//! booked 763.7 µε pp against 650.3 bare. Every catalogue damper vanishing
//! is `tests/physics/vanishing_damper.rs` (all models, 0.5 % at × 1e-5 and
//! shrinking with the scale): at × 1e-4 a damper at its own resonance still
//! takes ~5e-4 of each wave's flux, which is physics (thesis-4r on 100 m at
//! 15 % RTS: −1.45 % here, −1.9 % by the travelling-wave judge).

use crate::common::*;
use std::time::Instant;
use stockbridge::aeolian::modal::modal_response;
use stockbridge::aeolian::response::SpanResponse;
use stockbridge::fem::mesh::MeshSpec;

fn modal(span: &stockbridge::model::Span) -> SpanResponse {
    let settings = acsr_240_40_settings();
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    let numbers: Vec<usize> = (1..=span.dampers.len()).collect();
    modal_response(span, &settings, &spec, &numbers).unwrap().0
}

#[test]
fn rte_z5_vanishing_on_372m_returns_bare_span() {
    let bare = acsr_240_40_span(372.0, 0.2);
    let vanishing = with_scaled_dampers(acsr_240_40_span_with(372.0, 0.2, "rte-z5", 1.5), 1e-4);
    let t = Instant::now();
    let b = modal(&bare);
    let tb = t.elapsed();
    let t = Instant::now();
    let v = modal(&vanishing);
    let tv = t.elapsed();
    let (wb, wv) = (b.worst.unwrap(), v.worst.unwrap());
    println!(
        "bare: {} modes, worst {:.4} ({:.1} µε pp at {:.2} Hz, {}) in {tb:?}",
        b.resonances.len(),
        wb.ratio,
        wb.strain_pp_ue,
        wb.frequency_hz,
        wb.location
    );
    println!(
        "rte-z5 × 1e-4: {} modes, worst {:.4} ({:.1} µε pp at {:.2} Hz, {}) in {tv:?}, {:+.3} %",
        v.resonances.len(),
        wv.ratio,
        wv.strain_pp_ue,
        wv.frequency_hz,
        wv.location,
        100.0 * (wv.ratio - wb.ratio) / wb.ratio
    );
    assert!((wb.strain_pp_ue - 650.3).abs() < 0.5, "{}", wb.strain_pp_ue);
    assert!(rel_err(wv.ratio, wb.ratio) < 0.005);
}
