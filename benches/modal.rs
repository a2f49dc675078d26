//! The damped-mode full-span model (docs/physics.md §7b) over the full band
//! (1–7 m/s) on the 372 m ACSR 240/40 span at 20 % RTS with a thesis damper
//! 1.1 m from each clamp, as examples/acsr-240-40-372m.json resolves it.
//! Target ≤ 150 ms. The second benchmark times the undamped modes alone
//! (`span_modes`, the starts of the complex pass) on the same case, so the
//! complex pass is the difference.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stockbridge::aeolian::modal::modal_response;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};

#[path = "../tests/common/mod.rs"]
mod common;

fn modal(c: &mut Criterion) {
    let span = common::acsr_240_40_span_with(372.0, 0.2, "thesis-4r", 1.1);
    let settings = common::acsr_240_40_settings();
    let mesh = MeshSpec::for_frequency(settings.band_hz()[1]);
    c.bench_function("modal_372m_thesis_damper_1_1m", |b| {
        b.iter(|| modal_response(black_box(&span), &settings, &mesh, &[1, 2]).unwrap())
    });
    let [from_hz, to_hz] = settings.band_hz();
    c.bench_function("modal_372m_undamped_starts_only", |b| {
        b.iter(|| {
            span_modes(
                black_box(&span),
                ModeRange::Interval { from_hz, to_hz },
                &mesh,
            )
            .unwrap()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = modal
}
criterion_main!(benches);
