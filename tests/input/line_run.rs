//! A line computed: its progress never goes back and counts spans done of
//! total; the tasks run one by one from their requests alone (as a server
//! fans them out) and assembled give the answer `run` gives; and
//! `one_model_for_line` takes the candidate that protects every span with
//! the fewest dampers. A cheap search (few particles, one count, no
//! cross-check): the line around the optimiser is tested, not the optimiser.

use std::collections::HashMap;
use std::sync::Mutex;
use stockbridge::operations::line::{run_task, PreparedLine};
use stockbridge::operations::Prepare;
use stockbridge::optimise::control::{CancelToken, Progress};

const LINE: &str = r#"{
  "conductor": "acsr-240-40",
  "wind": {"speed_m_s": [1, 7], "strouhal": 0.185, "power_curve": "cigre"},
  "self_damping": {"law": "kraus-hagedorn-1991"},
  "limit": {"strain_pp_ue": 150},
  "one_model_for_line": true,
  "search": {"max_per_end": 1, "dampers": ["rte-z5", "thesis-4r"], "particles": 4,
             "iterations": 1, "verify": false, "seed": 1},
  "spans": [
    {"id": "A", "length_m": 150, "tension": {"rts_percent": 18}},
    {"id": "B", "length_m": 175, "tension": {"rts_percent": 18}},
    {"id": "C", "length_m": 150, "tension": {"rts_percent": 18}}
  ]
}"#;

#[test]
fn a_line_runs_with_monotone_progress_and_its_fanned_out_tasks_assemble_to_the_same_answer() {
    let line = PreparedLine::from_json(LINE).unwrap();
    assert_eq!(line.tasks().len(), 4, "2 distinct spans × 2 candidates");
    let seen: Mutex<Vec<Progress>> = Mutex::new(Vec::new());
    let out = line
        .run(&|p| seen.lock().unwrap().push(p), &CancelToken::new())
        .unwrap();
    let seen = seen.into_inner().unwrap();
    assert!(seen.len() > 4);
    for w in seen.windows(2) {
        assert!(
            w[1].fraction >= w[0].fraction,
            "{} then {}",
            w[0].fraction,
            w[1].fraction
        );
        let (a, b) = (w[0].spans.as_ref().unwrap(), w[1].spans.as_ref().unwrap());
        assert!(b.done >= a.done && b.tasks_done >= a.tasks_done);
        assert_eq!((a.total, a.tasks_total), (3, 4));
    }
    let last = seen.last().unwrap();
    assert_eq!(last.fraction, 1.0);
    let counts = last.spans.as_ref().unwrap();
    assert_eq!((counts.done, counts.total), (3, 3));

    // A server runs each task from its request alone, anywhere, then assembles.
    let mut results = HashMap::new();
    for t in line.tasks() {
        results.insert(
            t.key.clone(),
            run_task(&t.request, &|_| {}, &CancelToken::new()).unwrap(),
        );
    }
    let assembled = line.assemble(&results).unwrap();
    assert_eq!(assembled, out);

    // The one model: every candidate's outcome, the chosen one protecting
    // every span with the fewest dampers, and the rows its designs.
    let one = out.one_model.as_ref().unwrap();
    assert_eq!(one.candidates.len(), 2);
    let best = one
        .candidates
        .iter()
        .filter(|c| c.protects_every_span)
        .min_by_key(|c| c.total_dampers);
    assert_eq!(one.chosen.as_deref(), best.map(|c| c.model.as_str()));
    if let Some(best) = best {
        assert_eq!(one.total_dampers, Some(best.total_dampers));
        assert_eq!(out.summary.dampers_total, best.total_dampers);
        for row in &out.spans {
            assert_eq!(row.verdict, "recommended");
            assert!(row.dampers.iter().all(|d| d == &best.model) || row.dampers.is_empty());
        }
    }
    // C is A: the same row under its own id.
    let mut c = out.spans[2].clone();
    c.id = "A".into();
    assert_eq!(c, out.spans[0]);
    assert_eq!(out.summary.spans, 3);
    assert_eq!(out.summary.computations, 4);

    // A missing result is refused, not guessed.
    results.remove(&line.tasks()[0].key);
    assert!(line.assemble(&results).is_err());
}

#[test]
fn a_cancelled_line_stops_with_cancelled() {
    let line = PreparedLine::from_json(LINE).unwrap();
    let cancel = CancelToken::new();
    cancel.cancel();
    let e = line.run(&|_| {}, &cancel).err().unwrap();
    assert!(
        matches!(e, stockbridge::operations::OperationError::Cancelled),
        "{e}"
    );
}

/// A server whose tasks finish on several machines counts spans done from
/// the tasks done: a span is done once every task of its distinct span is
/// (here two candidates each), and a repeated span with it.
#[test]
fn spans_done_follow_the_tasks_done_wherever_they_ran() {
    let line = PreparedLine::from_json(LINE).unwrap();
    let keys: Vec<String> = line.tasks().iter().map(|t| t.key.clone()).collect();
    // Tasks in line order: span A's two candidates, then span B's.
    let done =
        |n: usize| -> std::collections::HashSet<String> { keys[..n].iter().cloned().collect() };
    let counts = |n| {
        let c = line.counts_done(&done(n));
        (c.done, c.total, c.tasks_done, c.tasks_total)
    };
    assert_eq!(counts(0), (0, 3, 0, 4));
    assert_eq!(counts(1), (0, 3, 1, 4), "A waits for its second candidate");
    assert_eq!(counts(2), (2, 3, 2, 4), "A and its repeat C are done");
    assert_eq!(counts(4), (3, 3, 4, 4));
}
