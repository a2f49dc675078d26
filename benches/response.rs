//! One what-if response over the full band (1–7 m/s) on the 372 m ACSR 240/40
//! span at 20 % RTS with a thesis damper 1.1 m from each clamp
//! (examples/acsr-240-40-372m.json): the full-span resonance model and the
//! fast path. Budget (docs/interfaces.md "Performance budgets"): ≤ 2 ms.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stockbridge::operations;

fn what_if(c: &mut Criterion) {
    let full = include_str!("../examples/acsr-240-40-372m.json").to_string();
    let mut fast: serde_json::Value = serde_json::from_str(&full).expect("example parses");
    fast["response"] = serde_json::json!({"model": "fast"});
    let fast = fast.to_string();
    c.bench_function("response_372m_full_model", |b| {
        b.iter(|| operations::response(black_box(&full)))
    });
    c.bench_function("response_372m_fast_path", |b| {
        b.iter(|| operations::response(black_box(&fast)))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = what_if
}
criterion_main!(benches);
