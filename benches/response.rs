//! One what-if response over the full band (1–7 m/s) on the 372 m ACSR 240/40
//! span at 20 % RTS with a thesis damper 1.1 m from each clamp
//! (examples/acsr-240-40-372m.json), through the whole operation (parse,
//! resolve, compute, answer): the judge (travelling waves between end models,
//! the default) and the modal model. Budgets (docs/interfaces.md "Performance
//! budgets"): judge ≤ 2 ms, modal ≤ 150 ms.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stockbridge::operations;

fn with_model(model: &str) -> String {
    let text = include_str!("../examples/acsr-240-40-372m.json");
    let mut case: serde_json::Value = serde_json::from_str(text).expect("example parses");
    case["response"] = serde_json::json!({ "model": model });
    case.to_string()
}

fn what_if(c: &mut Criterion) {
    let judge = with_model("travelling_wave");
    let modal = with_model("modal");
    c.bench_function("response_372m_travelling_wave", |b| {
        b.iter(|| operations::response(black_box(&judge)))
    });
    c.bench_function("response_372m_modal", |b| {
        b.iter(|| operations::response(black_box(&modal)))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = what_if
}
criterion_main!(benches);
