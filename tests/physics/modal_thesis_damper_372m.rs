//! The damped-mode model (docs/physics.md §7b) on the thesis damper
//! (`thesis-4r`), one per end at 1.1 m and at 1.5 m on 372 m ACSR 240/40 at
//! 15, 20 and 25 % RTS, beside the bare span (issue 9: the old full model gave
//! 235 µε pp at 1.5 m, 15 % RTS, against 101 on the fast path).

use crate::common::*;
use std::time::Instant;
use stockbridge::aeolian::modal::modal_response;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::model::Span;

fn report(label: &str, span: &Span) -> f64 {
    let settings = acsr_240_40_settings();
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    let numbers: Vec<usize> = (1..=span.dampers.len()).collect();
    let t = Instant::now();
    let (r, modes) = modal_response(span, &settings, &spec, &numbers).unwrap();
    let w = r.worst.clone().unwrap();
    let local = r
        .resonances
        .iter()
        .filter(|m| m.damper_local == Some(true))
        .count();
    println!(
        "{label}: worst ratio {:.4}, {:.1} µε pp at {:.2} Hz ({}); {} modes ({local} damper-local), {} DOFs, {:?}",
        w.ratio,
        w.strain_pp_ue,
        w.frequency_hz,
        w.location,
        r.resonances.len(),
        modes.dofs(),
        t.elapsed()
    );
    w.ratio
}

#[test]
fn thesis_damper_on_372m_at_three_tensions() {
    for rts in [0.15, 0.2, 0.25] {
        let bare = report(
            &format!("bare {:.0} % RTS", 100.0 * rts),
            &acsr_240_40_span(372.0, rts),
        );
        for x in [1.1, 1.5] {
            let span = acsr_240_40_span_with(372.0, rts, "thesis-4r", x);
            let damped = report(
                &format!("thesis-4r at {x} m, {:.0} % RTS", 100.0 * rts),
                &span,
            );
            assert!(damped < bare, "{damped} {bare}");
        }
    }
}
