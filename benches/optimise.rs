//! An optimisation with up to 3 dampers per end, positions and counterweight
//! mass split, 3 scenarios (15/20/25 % RTS), the full band, on the 372 m ACSR
//! 240/40 span (examples/optimise-mass-split-372m.json), on the robust
//! objective (placement tolerance, tension band, wind guard), rounded,
//! verified, with the cross-checks of the chosen design and, as the span is
//! not protected, the alternatives. Budget (docs/interfaces.md "Performance
//! budgets"): ≤ 10 s.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stockbridge::operations;
use stockbridge::optimise::control::CancelToken;

fn optimisation(c: &mut Criterion) {
    let case = include_str!("../examples/optimise-mass-split-372m.json");
    c.bench_function("optimise_372m_3_per_end_mass_split_3_scenarios", |b| {
        b.iter(|| operations::optimise(black_box(case), &|_| {}, &CancelToken::new()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = optimisation
}
criterion_main!(benches);
