//! What a job computes, as tasks: [`Work`] plans a job's tasks from its
//! stored request, runs one task, and assembles the job's answer from every
//! task's result.
//!
//! An optimisation is one task (its own request) and its answer is that
//! task's result; a line is one task per distinct span. Planning is
//! deterministic from the request, so any replica that reads the stored
//! request plans the same tasks, and a task re-run after its replica died
//! gives the same result. The embedded (SQLite) server runs a whole job in
//! one worker ([`run_whole`]); the shared (PostgreSQL) store fans the tasks
//! out to the workers of every replica.

use super::problem::operation_status;
use super::store::{JobError, JobKind};
use crate::operations::{OperationError, Prepare, PreparedOptimisation};
use crate::optimise::control::{CancelToken, Progress};
use std::collections::HashMap;

/// What jobs compute (the real operations in the server, a stand-in in tests).
pub(crate) trait Work: Send + Sync {
    /// The job's tasks (key, task request), deterministic from the request.
    fn plan(&self, kind: JobKind, request: &str) -> Result<Vec<(String, String)>, JobError>;
    /// Run one task of a job of `kind`.
    fn run_task(
        &self,
        kind: JobKind,
        task_request: &str,
        progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<serde_json::Value, JobError>;
    /// The job's answer from every task's result.
    fn assemble(
        &self,
        kind: JobKind,
        request: &str,
        results: &HashMap<String, serde_json::Value>,
    ) -> Result<serde_json::Value, JobError>;
    /// The whole job in this thread (the embedded server): [`run_whole`] by
    /// default; an implementation may report richer progress.
    fn run_whole(
        &self,
        kind: JobKind,
        request: &str,
        progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<serde_json::Value, JobError> {
        run_whole(self, kind, request, progress, cancel)
    }
}

/// The key of an optimisation's one task.
pub(crate) const OPTIMISATION_TASK: &str = "optimisation";

/// The operations of [`crate::operations`], as jobs run them.
pub(crate) struct Operations;

impl Work for Operations {
    fn plan(&self, kind: JobKind, request: &str) -> Result<Vec<(String, String)>, JobError> {
        match kind {
            JobKind::Optimisation => Ok(vec![(OPTIMISATION_TASK.into(), request.into())]),
            JobKind::Line => line::plan(request),
        }
    }

    fn run_task(
        &self,
        kind: JobKind,
        task_request: &str,
        progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<serde_json::Value, JobError> {
        match kind {
            JobKind::Optimisation => {
                let answer = PreparedOptimisation::from_json(task_request)
                    .and_then(|p| p.run(progress, cancel))
                    .map_err(|e| operation_error(&e))?;
                serde_json::to_value(&answer).map_err(|e| {
                    JobError::message(format!("the optimiser's answer is not JSON: {e}"))
                })
            }
            JobKind::Line => line::run_task(task_request, progress, cancel),
        }
    }

    fn assemble(
        &self,
        kind: JobKind,
        request: &str,
        results: &HashMap<String, serde_json::Value>,
    ) -> Result<serde_json::Value, JobError> {
        match kind {
            JobKind::Optimisation => single_result(results),
            JobKind::Line => line::assemble(request, results),
        }
    }

    /// A line reports its spans done (the line operation's own run, which
    /// is plan, every task, assemble as [`run_whole`] is).
    fn run_whole(
        &self,
        kind: JobKind,
        request: &str,
        progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<serde_json::Value, JobError> {
        match kind {
            JobKind::Line => line::run_whole(request, progress, cancel),
            JobKind::Optimisation => run_whole(self, kind, request, progress, cancel),
        }
    }
}

/// The answer of a one-task job: its task's result.
pub(crate) fn single_result(
    results: &HashMap<String, serde_json::Value>,
) -> Result<serde_json::Value, JobError> {
    match results.get(OPTIMISATION_TASK) {
        Some(v) if results.len() == 1 => Ok(v.clone()),
        _ => Err(JobError::message(format!(
            "an optimisation job has one task `{OPTIMISATION_TASK}`, found {:?}",
            results.keys().collect::<Vec<_>>()
        ))),
    }
}

/// Line jobs, through the line operation (`crate::operations::line`): each
/// task is one distinct span (or span × candidate, with one model for the
/// line), its request the single-span optimisation `optimise` would take.
mod line {
    use super::*;
    use crate::operations::line::{self as op, PreparedLine};

    fn prepared(request: &str) -> Result<PreparedLine, JobError> {
        PreparedLine::from_json(request).map_err(|e| operation_error(&e))
    }

    fn to_json(out: &op::LineOutput) -> Result<serde_json::Value, JobError> {
        serde_json::to_value(out)
            .map_err(|e| JobError::message(format!("the line's answer is not JSON: {e}")))
    }

    pub(super) fn plan(request: &str) -> Result<Vec<(String, String)>, JobError> {
        Ok(prepared(request)?
            .tasks()
            .iter()
            .map(|t| (t.key.clone(), t.request.clone()))
            .collect())
    }

    pub(super) fn run_task(
        task_request: &str,
        progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<serde_json::Value, JobError> {
        op::run_task(task_request, progress, cancel).map_err(|e| operation_error(&e))
    }

    pub(super) fn assemble(
        request: &str,
        results: &HashMap<String, serde_json::Value>,
    ) -> Result<serde_json::Value, JobError> {
        let out = prepared(request)?
            .assemble(results)
            .map_err(|e| operation_error(&e))?;
        to_json(&out)
    }

    /// The whole line in one worker, with the line's own progress (spans
    /// done of total, the spans being computed).
    pub(super) fn run_whole(
        request: &str,
        progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<serde_json::Value, JobError> {
        let out = prepared(request)?
            .run(progress, cancel)
            .map_err(|e| operation_error(&e))?;
        to_json(&out)
    }
}

/// Run a whole job in this thread: plan, every task in turn, assemble.
/// Progress is the task's own for a one-task job, tasks done over tasks
/// planned otherwise.
pub(crate) fn run_whole<W: Work + ?Sized>(
    work: &W,
    kind: JobKind,
    request: &str,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &CancelToken,
) -> Result<serde_json::Value, JobError> {
    let tasks = work.plan(kind, request)?;
    let total = tasks.len();
    let mut results = HashMap::with_capacity(total);
    for (done, (key, task_request)) in tasks.into_iter().enumerate() {
        if cancel.is_cancelled() && total > 1 {
            return Err(JobError::message("the job was stopped"));
        }
        let result = if total == 1 {
            work.run_task(kind, &task_request, progress, cancel)?
        } else {
            let result = work.run_task(kind, &task_request, &|_| {}, cancel)?;
            progress(tasks_progress(done + 1, total));
            result
        };
        results.insert(key, result);
    }
    work.assemble(kind, request, &results)
}

/// The progress of a job whose tasks run anywhere (the shared store), once
/// the tasks `done_keys` are done: a line's spans done of total; another
/// job's tasks done.
pub(crate) fn shared_progress(
    kind: JobKind,
    request: &str,
    done_keys: &std::collections::HashSet<String>,
    total: usize,
) -> Progress {
    let mut p = tasks_progress(done_keys.len(), total);
    if kind == JobKind::Line {
        if let Ok(line) = crate::operations::line::PreparedLine::from_json(request) {
            let counts = line.counts_done(done_keys);
            p.phase = format!(
                "{} of {} spans done ({} of {} computations)",
                counts.done, counts.total, counts.tasks_done, counts.tasks_total
            );
            p.spans = Some(counts);
        }
    }
    p
}

/// The progress of a job of several tasks: how many are done.
pub(crate) fn tasks_progress(done: usize, total: usize) -> Progress {
    let mut p = Progress::simple(done as f64 / total.max(1) as f64, done as u64, None);
    p.phase = format!("{done} of {total} tasks done");
    p
}

/// A failed operation as stored in the job's `error`, with the status the
/// same failure gets as a synchronous answer.
pub(crate) fn operation_error(e: &OperationError) -> JobError {
    JobError {
        errors: match e {
            OperationError::Input(input) => input.field_errors().to_vec(),
            _ => Vec::new(),
        },
        message: e.to_string(),
        status: Some(operation_status(e).as_u16()),
    }
}

#[cfg(test)]
pub(crate) mod stand_in {
    //! A stand-in [`Work`] for the job machinery's tests.
    //!
    //! An optimisation request `{"panic": true}` panics, `{"spin": true}`
    //! runs until cancelled, `{"sleep_ms": t}` waits t ms first,
    //! `{"progress": n}` reports n times over about 300 ms; its answer says
    //! how long it ran. A line request `{"spans": [{"id", "x"}…]}` is one
    //! task per distinct `x` (key `x<value>`), whose result is `x²`, and
    //! the answer lists each span's result in order.

    use super::*;
    use std::time::{Duration, Instant};

    pub(crate) struct StandIn;

    impl Work for StandIn {
        fn plan(&self, kind: JobKind, request: &str) -> Result<Vec<(String, String)>, JobError> {
            match kind {
                JobKind::Optimisation => Ok(vec![(OPTIMISATION_TASK.into(), request.into())]),
                JobKind::Line => {
                    let v: serde_json::Value = serde_json::from_str(request)
                        .map_err(|e| JobError::message(e.to_string()))?;
                    let mut tasks: Vec<(String, String)> = Vec::new();
                    for span in v["spans"].as_array().into_iter().flatten() {
                        let x = &span["x"];
                        let key = format!("x{x}");
                        if !tasks.iter().any(|(k, _)| *k == key) {
                            tasks.push((key, serde_json::json!({"x": x}).to_string()));
                        }
                    }
                    Ok(tasks)
                }
            }
        }

        fn run_task(
            &self,
            kind: JobKind,
            task_request: &str,
            progress: &(dyn Fn(Progress) + Sync),
            cancel: &CancelToken,
        ) -> Result<serde_json::Value, JobError> {
            let started = Instant::now();
            let v: serde_json::Value = serde_json::from_str(task_request).unwrap();
            if kind == JobKind::Line {
                let x = v["x"].as_f64().unwrap_or(0.0);
                return Ok(serde_json::json!(x * x));
            }
            std::thread::sleep(Duration::from_millis(v["sleep_ms"].as_u64().unwrap_or(0)));
            if v["panic"] == true {
                panic!("stand-in optimiser panics on purpose");
            }
            if v["spin"] == true {
                while !cancel.is_cancelled() {
                    std::thread::sleep(Duration::from_millis(5));
                }
                return Ok(serde_json::json!({"partial": true}));
            }
            let n = v["progress"].as_u64().unwrap_or(0);
            for i in 0..n {
                progress(Progress::simple(i as f64 / n as f64, i, Some(1.0)));
                std::thread::sleep(Duration::from_micros(300_000 / n));
            }
            let run_ms = started.elapsed().as_millis() as u64;
            Ok(serde_json::json!({"done": task_request, "run_ms": run_ms}))
        }

        fn assemble(
            &self,
            kind: JobKind,
            request: &str,
            results: &HashMap<String, serde_json::Value>,
        ) -> Result<serde_json::Value, JobError> {
            match kind {
                JobKind::Optimisation => single_result(results),
                JobKind::Line => {
                    let v: serde_json::Value = serde_json::from_str(request).unwrap();
                    let rows: Vec<serde_json::Value> = v["spans"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .map(|s| {
                            let r = &results[&format!("x{}", s["x"])];
                            serde_json::json!({"id": s["id"], "result": r})
                        })
                        .collect();
                    Ok(serde_json::json!({ "spans": rows }))
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::stand_in::StandIn;
    use super::*;

    /// A line of five spans with three distinct values is three tasks, and
    /// the answer gives every span its value's result.
    #[test]
    fn a_whole_line_runs_each_distinct_task_once() {
        let request = serde_json::json!({"spans": [
            {"id": "a", "x": 2}, {"id": "b", "x": 3}, {"id": "c", "x": 2},
            {"id": "d", "x": 5}, {"id": "e", "x": 3}
        ]})
        .to_string();
        let tasks = StandIn.plan(JobKind::Line, &request).unwrap();
        assert_eq!(tasks.len(), 3);
        let seen = std::sync::Mutex::new(Vec::new());
        let answer = run_whole(
            &StandIn,
            JobKind::Line,
            &request,
            &|p| seen.lock().unwrap().push(p.fraction),
            &CancelToken::new(),
        )
        .unwrap();
        let results: Vec<f64> = answer["spans"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["result"].as_f64().unwrap())
            .collect();
        assert_eq!(results, vec![4.0, 9.0, 4.0, 25.0, 9.0]);
        assert_eq!(*seen.lock().unwrap(), vec![1.0 / 3.0, 2.0 / 3.0, 1.0]);
    }

    #[test]
    fn an_optimisation_is_one_task_and_its_answer_is_that_result() {
        let tasks = Operations.plan(JobKind::Optimisation, "{\"a\":1}").unwrap();
        assert_eq!(
            tasks,
            vec![(OPTIMISATION_TASK.to_string(), "{\"a\":1}".to_string())]
        );
        let mut results = HashMap::new();
        results.insert(OPTIMISATION_TASK.to_string(), serde_json::json!({"x": 1}));
        assert_eq!(
            Operations
                .assemble(JobKind::Optimisation, "{}", &results)
                .unwrap(),
            serde_json::json!({"x": 1})
        );
        results.insert("other".into(), serde_json::json!(2));
        assert!(single_result(&results).is_err());
    }
}
