//! The line operation: one optimisation per distinct span of a line, and
//! the line's answer drawn from them (docs/interfaces.md "Line request").
//!
//! Each span is written into the single-span optimisation request a user
//! would give `optimise` ([`input::line::LineRequest::case`]) and prepared
//! through [`PreparedOptimisation`], so a line refuses a span for exactly
//! what `optimise` would, and a span's row is `optimise`'s answer for that
//! request. Spans whose requests are equal share one [`SpanTask`]; a task is
//! run from its request text alone ([`run_task`]), so a server may run the
//! tasks anywhere and hand their results to [`PreparedLine::assemble`].
//!
//! With `search.scenarios.tension_rts_percent` a line judges every span at
//! each listed tension *and* at its own: the span's tension, to 0.01 % RTS,
//! is added to the list when it is not on it (a span's tension is never
//! silently replaced by the shared ones).
//!
//! With `one_model_for_line`, each distinct span is optimised once per
//! candidate model of `search.dampers`; the line takes the model that
//! protects every span with the fewest dampers in total.

use super::{ComputeFailure, Cost, DamperCounts, OperationError, Prepare, PreparedOptimisation};
use crate::input::line::LineRequest;
use crate::input::{self, FieldError, InputError};
use crate::optimise::control::{CancelToken, Progress, SpanCounts};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;

/// One distinct computation of a line: a single-span optimisation request.
#[derive(Debug, Clone, PartialEq)]
pub struct SpanTask {
    /// A digest of `request`: equal requests have equal keys.
    pub key: String,
    /// The single-span optimisation request (`optimise` takes it as it is).
    pub request: String,
    /// The line's spans this computation answers, in line order.
    pub span_ids: Vec<String>,
}

/// A line request resolved into its tasks: every span checked.
pub struct PreparedLine {
    canonical: String,
    tasks: Vec<SpanTask>,
    /// The task whose model holds the most memory (on one thread), for
    /// [`Prepare::cost`]: a line runs one task at a time. Only that one is
    /// kept, so a long line does not hold every span's problem.
    largest: Option<PreparedOptimisation>,
    /// The most dampers per end any task searches.
    max_per_end: Option<usize>,
    /// Per span: its id, and its distinct span's index.
    spans: Vec<(String, usize)>,
    /// Per distinct span, the task of each candidate (one, without `one_model_for_line`).
    task_of: Vec<Vec<usize>>,
    /// The candidate models' names, with `one_model_for_line`.
    candidates: Option<Vec<String>>,
    assumptions: Vec<String>,
}

impl Prepare for PreparedLine {
    fn from_json(text: &str) -> Result<Self, OperationError> {
        PreparedLine::prepare(input::line::parse_line(text)?)
    }

    /// The largest of its tasks': a line runs one task at a time.
    fn damper_counts(&self) -> DamperCounts {
        DamperCounts {
            per_end: [0, 0],
            search_max_per_end: self.max_per_end,
        }
    }

    /// The memory of its largest task (tasks run one at a time); the time is
    /// a job's own limit.
    fn cost(&self, threads: usize) -> Result<Cost, OperationError> {
        let mut c = match &self.largest {
            Some(p) => p.cost(threads)?,
            None => return Err(compute("a line without tasks".into())),
        };
        c.drivers = format!(
            "{} computations for {} spans, one at a time; the largest: {}",
            self.tasks.len(),
            self.spans.len(),
            c.drivers
        );
        Ok(c)
    }
}

impl PreparedLine {
    /// A CSV span table with the shared settings (JSON) when given.
    pub fn from_csv(csv: &str, settings_json: Option<&str>) -> Result<Self, OperationError> {
        PreparedLine::prepare(input::line_csv::parse_line_csv(csv, settings_json)?)
    }

    /// The JSON line request this line is (a CSV line as `spans`): what a server stores and runs again.
    pub fn canonical_request(&self) -> String {
        self.canonical.clone()
    }

    /// The distinct computations, in line order: spans whose resolved inputs are equal share one task.
    pub fn tasks(&self) -> &[SpanTask] {
        &self.tasks
    }

    /// How many spans the line has.
    pub fn span_count(&self) -> usize {
        self.spans.len()
    }

    /// The line's spans and computations done when the tasks with these
    /// keys are (a server whose tasks run on several machines): a span is
    /// done once every task of its distinct span is.
    pub fn counts_done(&self, done_keys: &std::collections::HashSet<String>) -> SpanCounts {
        let task_done: Vec<bool> = self
            .tasks
            .iter()
            .map(|t| done_keys.contains(&t.key))
            .collect();
        let distinct_done: Vec<bool> = self
            .task_of
            .iter()
            .map(|of| of.iter().all(|&t| task_done[t]))
            .collect();
        SpanCounts {
            done: self.spans.iter().filter(|(_, d)| distinct_done[*d]).count(),
            total: self.spans.len(),
            tasks_done: task_done.iter().filter(|&&d| d).count(),
            tasks_total: self.tasks.len(),
            current: Vec::new(),
        }
    }

    fn prepare(line: LineRequest) -> Result<Self, OperationError> {
        let canonical = line.to_json().to_string();
        // Distinct spans by their single-span case, in line order.
        let mut distinct: Vec<(String, Vec<usize>)> = Vec::new();
        let mut index_of: HashMap<String, usize> = HashMap::new();
        let mut spans = Vec::with_capacity(line.spans.len());
        for (i, s) in line.spans.iter().enumerate() {
            let case = line.case(i).to_string();
            let d = *index_of.entry(case.clone()).or_insert_with(|| {
                distinct.push((case, Vec::new()));
                distinct.len() - 1
            });
            distinct[d].1.push(i);
            spans.push((s.id.clone(), d));
        }
        let mut errors: Vec<FieldError> = Vec::new();
        let candidates = line_candidates(&line, &mut errors);
        let mut requests: Vec<Vec<String>> = Vec::new();
        let mut notes = Vec::new();
        for (case, members) in &distinct {
            match span_request(case) {
                Ok((request, added)) => {
                    if let Some(added) = &added {
                        notes.push(format!(
                            "{}: its own tension, {} % RTS (to 0.01 % RTS), judged beside \
                             search.scenarios.tension_rts_percent",
                            names(&line, members),
                            added.percent
                        ));
                    }
                    let per_candidate = match &candidates {
                        Some(list) => list
                            .iter()
                            .map(|c| with_dampers(&request, &c.value))
                            .collect(),
                        None => vec![request.to_string()],
                    };
                    requests.push(per_candidate);
                }
                Err((e, added)) => {
                    for &i in members {
                        for f in e.field_errors() {
                            errors.push(line.locate(i, f.clone(), added));
                        }
                    }
                    if let InputError::Malformed(m) = &e {
                        errors.push(FieldError::new(line.span_name(members[0]), m.clone()));
                    }
                    requests.push(Vec::new());
                }
            }
        }
        if !errors.is_empty() {
            return Err(OperationError::Input(InputError::Invalid(dedup(errors))));
        }
        let mut tasks = Vec::new();
        let mut largest: Option<(f64, PreparedOptimisation)> = None;
        let mut max_per_end = None;
        let mut task_of = Vec::new();
        let mut keys: HashMap<String, String> = HashMap::new();
        // A request already planned (a candidate named twice in
        // `search.dampers`) is the same task: one key, one computation.
        let mut task_of_request: HashMap<String, usize> = HashMap::new();
        for ((_, members), per_candidate) in distinct.iter().zip(requests) {
            let mut of = Vec::new();
            for request in per_candidate {
                if let Some(&t) = task_of_request.get(&request) {
                    of.push(t);
                    continue;
                }
                let p = PreparedOptimisation::from_json(&request).map_err(|e| match e {
                    OperationError::Input(InputError::Invalid(list)) => {
                        OperationError::Input(InputError::Invalid(
                            list.into_iter()
                                .map(|f| line.locate(members[0], f, None))
                                .collect(),
                        ))
                    }
                    other => other,
                })?;
                let mut key = digest(&request);
                if keys.get(&key).is_some_and(|r| r != &request) {
                    key = format!("{key}-{}", tasks.len());
                }
                keys.insert(key.clone(), request.clone());
                task_of_request.insert(request.clone(), tasks.len());
                of.push(tasks.len());
                tasks.push(SpanTask {
                    key,
                    request,
                    span_ids: members.iter().map(|&i| line.spans[i].id.clone()).collect(),
                });
                max_per_end = max_per_end.max(p.damper_counts().search_max_per_end);
                let bytes = p.cost(1)?.memory_bytes;
                if largest.as_ref().is_none_or(|(b, _)| bytes > *b) {
                    largest = Some((bytes, p));
                }
            }
            task_of.push(of);
        }
        let mut assumptions = line.assumptions.clone();
        assumptions.push(format!(
            "{} spans, {} distinct (spans whose single-span requests are equal are computed once)",
            spans.len(),
            distinct.len()
        ));
        assumptions.extend(notes);
        Ok(PreparedLine {
            canonical,
            tasks,
            largest: largest.map(|(_, p)| p),
            max_per_end,
            spans,
            task_of,
            candidates: candidates.map(|c| c.into_iter().map(|c| c.name).collect()),
            assumptions,
        })
    }

    /// Every task in order (run_task), then assemble: the CLI and a one-process server.
    pub fn run(
        &self,
        on_progress: &(dyn Fn(Progress) + Sync),
        cancel: &CancelToken,
    ) -> Result<LineOutput, OperationError> {
        let tasks_total = self.tasks.len();
        let span_total = self.spans.len();
        // Spans finished once each task is done (a distinct span's spans
        // finish with its last task).
        let mut finished_after = vec![0; tasks_total];
        let mut members = vec![0usize; self.task_of.len()];
        for (_, d) in &self.spans {
            members[*d] += 1;
        }
        let mut done_spans = 0;
        for (d, of) in self.task_of.iter().enumerate() {
            for (k, &t) in of.iter().enumerate() {
                if k + 1 == of.len() {
                    done_spans += members[d];
                }
                finished_after[t] = done_spans;
            }
        }
        let started = std::time::Instant::now();
        let high = Mutex::new(0.0_f64);
        let mut results = HashMap::new();
        for (t, task) in self.tasks.iter().enumerate() {
            let spans_done = if t == 0 { 0 } else { finished_after[t - 1] };
            let counts = SpanCounts {
                done: spans_done,
                total: span_total,
                tasks_done: t,
                tasks_total,
                current: task.span_ids.clone(),
            };
            let report = |p: Progress| {
                let overall = (t as f64 + p.fraction.clamp(0.0, 1.0)) / tasks_total as f64;
                let Ok(mut high) = high.lock() else {
                    return;
                };
                *high = high.max(overall.min(0.99));
                let fraction = *high;
                let elapsed_s = started.elapsed().as_secs_f64();
                on_progress(Progress {
                    fraction,
                    eta_s: (fraction > 0.02).then(|| elapsed_s * (1.0 - fraction) / fraction),
                    phase: format!("span {}: {}", task.span_ids.join(", "), p.phase),
                    spans: Some(counts.clone()),
                    ..p
                });
            };
            report(Progress::simple(0.0, 0, None));
            let result = run_task(&task.request, &report, cancel)?;
            results.insert(task.key.clone(), result);
        }
        let out = self.assemble(&results)?;
        on_progress(Progress {
            fraction: 1.0,
            phase: "done".into(),
            spans: Some(SpanCounts {
                done: span_total,
                total: span_total,
                tasks_done: tasks_total,
                tasks_total,
                current: Vec::new(),
            }),
            ..Progress::simple(1.0, 0, None)
        });
        Ok(out)
    }

    /// The line's answer from every task's result (keyed by SpanTask::key).
    pub fn assemble(&self, results: &HashMap<String, Value>) -> Result<LineOutput, OperationError> {
        // Every task's answer, read once.
        let answers: Vec<TaskAnswer> = self
            .tasks
            .iter()
            .map(|t| {
                let v = results.get(&t.key).ok_or_else(|| {
                    compute(format!(
                        "no result for task {} (spans {})",
                        t.key,
                        t.span_ids.join(", ")
                    ))
                })?;
                TaskAnswer::read(v).map_err(|e| compute(format!("task {}: {e}", t.key)))
            })
            .collect::<Result<_, _>>()?;
        let row_of = |candidate: usize| -> Vec<SpanRow> {
            self.spans
                .iter()
                .map(|(id, d)| answers[self.task_of[*d][candidate]].row(id))
                .collect()
        };
        let (rows, one_model) = match &self.candidates {
            None => (row_of(0), None),
            Some(names) => {
                let per: Vec<Vec<SpanRow>> = (0..names.len()).map(row_of).collect();
                let (chosen, one) = one_model(names, &per);
                (per.into_iter().nth(chosen).unwrap_or_default(), Some(one))
            }
        };
        let summary = LineSummary::of(&rows, self.tasks.len());
        let mut assumptions = self.assumptions.clone();
        assumptions.extend(common_assumptions(&answers));
        Ok(LineOutput {
            spans: rows,
            summary,
            one_model,
            assumptions,
        })
    }
}

/// One task, from its `request` alone (a server on another machine runs it).
/// A span the optimiser cannot protect is an Ok result carrying that verdict;
/// only cancellation or a machine failure is an Err.
///
/// A computation that fails on the span's own numbers (a numerical
/// breakdown) is an Ok result `{"failed": "why"}`: running it again would
/// fail again, and the line reports the span as not protected with the reason.
pub fn run_task(
    request: &str,
    on_progress: &(dyn Fn(Progress) + Sync),
    cancel: &CancelToken,
) -> Result<Value, OperationError> {
    let prepared = PreparedOptimisation::from_json(request)?;
    match prepared.run(on_progress, cancel) {
        Ok(out) => serde_json::to_value(&out)
            .map_err(|e| compute(format!("serialising a span's answer: {e}"))),
        Err(OperationError::Compute(f)) => Ok(serde_json::json!({ "failed": f.to_string() })),
        Err(e) => Err(e),
    }
}

fn compute(message: String) -> OperationError {
    OperationError::Compute(ComputeFailure::Search(message))
}

/// A span's own tension added to the shared scenario tensions.
struct AddedTension {
    percent: f64,
}

/// The single-span request of a distinct span: its case, with its own
/// tension added to `search.scenarios.tension_rts_percent` when the search
/// lists tensions without it. The error carries the index of the added
/// tension (to name it as the span's tension).
fn span_request(case: &str) -> Result<(String, Option<AddedTension>), (InputError, Option<usize>)> {
    let first = PreparedOptimisation::from_json(case).map_err(|e| (input_error(e), None))?;
    let mut value: Value =
        serde_json::from_str(case).map_err(|e| (InputError::Malformed(e.to_string()), None))?;
    let Some(list) = value
        .pointer_mut("/search/scenarios/tension_rts_percent")
        .and_then(Value::as_array_mut)
    else {
        return Ok((case.to_string(), None));
    };
    let Some(rts_n) = first.case.conductor.rts_n else {
        return Ok((case.to_string(), None));
    };
    let percent = (100.0 * first.case.span.tension_n / rts_n * 100.0).round() / 100.0;
    if list
        .iter()
        .filter_map(Value::as_f64)
        .any(|p| (p - percent).abs() < 1e-9)
    {
        return Ok((case.to_string(), None));
    }
    let index = list.len();
    list.push(Value::from(percent));
    let request = value.to_string();
    PreparedOptimisation::from_json(&request).map_err(|e| (input_error(e), Some(index)))?;
    Ok((request, Some(AddedTension { percent })))
}

fn input_error(e: OperationError) -> InputError {
    match e {
        OperationError::Input(i) => i,
        other => InputError::Invalid(vec![FieldError::new("$", other.to_string())]),
    }
}

/// A candidate model of `one_model_for_line`: its `search.dampers` entry and its name.
struct Candidate {
    value: Value,
    name: String,
}

/// The candidates `one_model_for_line` compares, or None without it.
fn line_candidates(line: &LineRequest, errors: &mut Vec<FieldError>) -> Option<Vec<Candidate>> {
    if !line.one_model_for_line {
        return None;
    }
    let dampers = line.shared.get("search").and_then(|s| s.get("dampers"));
    let path = match line.origin {
        input::line::Origin::Json => "one_model_for_line",
        input::line::Origin::Csv { .. } => "settings: one_model_for_line",
    };
    match dampers {
        // The optimiser's default candidate: one model, nothing to compare.
        None => None,
        Some(Value::Array(list)) => Some(
            list.iter()
                .enumerate()
                .map(|(k, v)| Candidate {
                    value: v.clone(),
                    name: match v {
                        Value::String(id) => id.clone(),
                        other => other.get("id").and_then(Value::as_str).map_or(
                            format!("search.dampers[{k}] (given inline)"),
                            str::to_string,
                        ),
                    },
                })
                .collect(),
        ),
        Some(_) => {
            errors.push(FieldError::new(
                path,
                "needs search.dampers as a list of models: a mass split is designed span by span \
                 (each span gets its own counterweights), so there is no single split to compare",
            ));
            None
        }
    }
}

/// The request with `search.dampers` set to one candidate.
fn with_dampers(request: &str, candidate: &Value) -> String {
    let mut v: Value = match serde_json::from_str(request) {
        Ok(v) => v,
        Err(_) => return request.to_string(),
    };
    if let Some(search) = v.get_mut("search").and_then(Value::as_object_mut) {
        search.insert("dampers".into(), Value::Array(vec![candidate.clone()]));
    }
    v.to_string()
}

fn names(line: &LineRequest, members: &[usize]) -> String {
    members
        .iter()
        .map(|&i| format!("span \"{}\"", line.spans[i].id))
        .collect::<Vec<_>>()
        .join(", ")
}

fn dedup(errors: Vec<FieldError>) -> Vec<FieldError> {
    let mut seen = std::collections::HashSet::new();
    errors
        .into_iter()
        .filter(|e| seen.insert(e.clone()))
        .collect()
}

/// FNV-1a, 64 bits, as 16 hex digits: a stable digest of a task's request
/// (the same on every machine and every release of the standard library).
fn digest(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

// ---------------------------------------------------------------- the answer

/// The line's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineOutput {
    /// One row per span, in line order.
    pub spans: Vec<SpanRow>,
    pub summary: LineSummary,
    /// With `one_model_for_line`: the model chosen and what each would need.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub one_model: Option<OneModel>,
    /// The line's own assumptions, then those every span's answer shares.
    pub assumptions: Vec<String>,
}

/// One span's answer.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SpanRow {
    pub id: String,
    /// "recommended", "not_protected" or "failed" (the computation broke down).
    pub verdict: String,
    /// Dampers on end A and end B: the recommended design, else the best found.
    pub per_end: [usize; 2],
    /// Distances from end A's and end B's suspension clamp, m, as installed.
    pub distances_m: EndDistances,
    /// The damper model(s) of the design (a named mass split's id).
    pub dampers: Vec<String>,
    /// Each named mass split of the design, with its counterweights.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mass_splits: Vec<MassSplitRow>,
    /// The design's judged robust worst ratio (1 = the limit).
    pub worst_ratio: Option<f64>,
    /// The scenario of that worst.
    pub governing_scenario: Option<String>,
    /// Why a span is not protected (or failed); None when recommended.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
    /// The distances' printing step, m (the optimiser's `placement_step_m`):
    /// the CSV and text print them to it.
    #[serde(rename = "distance_step_m")]
    step_m: f64,
    /// The model of each damper of the design (for the summary's counts).
    #[serde(skip)]
    entry_models: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EndDistances {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MassSplitRow {
    pub id: String,
    pub base: String,
    pub counterweights_kg: [f64; 2],
}

/// The line at a glance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineSummary {
    pub spans: usize,
    /// Distinct computations run (equal spans share one).
    pub computations: usize,
    pub protected: usize,
    /// Dampers by model over the protected spans (their recommended designs).
    pub dampers_by_model: BTreeMap<String, usize>,
    pub dampers_total: usize,
    /// Each span without a recommendation, and why.
    pub not_protected: Vec<NotProtected>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NotProtected {
    pub id: String,
    pub why: String,
}

/// What `one_model_for_line` found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OneModel {
    /// The model that protects every span with the fewest dampers; None if none does.
    pub chosen: Option<String>,
    /// Its dampers on the whole line.
    pub total_dampers: Option<usize>,
    /// Every candidate, in the order of search.dampers.
    pub candidates: Vec<CandidateOutcome>,
    /// The same in words.
    pub words: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateOutcome {
    pub model: String,
    pub protects_every_span: bool,
    /// Dampers over the spans it protects.
    pub total_dampers: usize,
    /// The spans it cannot protect.
    pub not_protected: Vec<String>,
}

impl LineSummary {
    fn of(rows: &[SpanRow], computations: usize) -> Self {
        let mut by_model = BTreeMap::new();
        let mut not_protected = Vec::new();
        let mut protected = 0;
        for r in rows {
            if r.verdict == "recommended" {
                protected += 1;
                for m in r.damper_list() {
                    *by_model.entry(m).or_insert(0) += 1;
                }
            } else {
                not_protected.push(NotProtected {
                    id: r.id.clone(),
                    why: r.why.clone().unwrap_or_default(),
                });
            }
        }
        LineSummary {
            spans: rows.len(),
            computations,
            protected,
            dampers_total: by_model.values().sum(),
            dampers_by_model: by_model,
            not_protected,
        }
    }
}

/// The candidate that protects every span with the fewest dampers (the
/// first listed on a tie); with none, the one leaving fewest spans
/// unprotected, then with fewest dampers, supplies the rows.
fn one_model(names: &[String], per: &[Vec<SpanRow>]) -> (usize, OneModel) {
    let outcomes: Vec<CandidateOutcome> = names
        .iter()
        .zip(per)
        .map(|(name, rows)| {
            let not: Vec<String> = rows
                .iter()
                .filter(|r| r.verdict != "recommended")
                .map(|r| r.id.clone())
                .collect();
            CandidateOutcome {
                model: name.clone(),
                protects_every_span: not.is_empty(),
                total_dampers: rows
                    .iter()
                    .filter(|r| r.verdict == "recommended")
                    .map(|r| r.per_end[0] + r.per_end[1])
                    .sum(),
                not_protected: not,
            }
        })
        .collect();
    let chosen = (0..outcomes.len())
        .filter(|&k| outcomes[k].protects_every_span)
        .min_by_key(|&k| (outcomes[k].total_dampers, k));
    let rows_from = chosen.unwrap_or_else(|| {
        (0..outcomes.len())
            .min_by_key(|&k| {
                (
                    outcomes[k].not_protected.len(),
                    outcomes[k].total_dampers,
                    k,
                )
            })
            .unwrap_or(0)
    });
    let mut words = match chosen {
        Some(k) => format!(
            "{} protects every span with {} dampers in total",
            outcomes[k].model, outcomes[k].total_dampers
        ),
        None => format!(
            "no single candidate protects every span; the rows are {}'s ({} spans not protected)",
            outcomes[rows_from].model,
            outcomes[rows_from].not_protected.len()
        ),
    };
    for (k, o) in outcomes.iter().enumerate() {
        if Some(k) == chosen {
            continue;
        }
        if o.protects_every_span {
            words.push_str(&format!("; {} would need {}", o.model, o.total_dampers));
        } else {
            words.push_str(&format!(
                "; {} cannot protect {}",
                o.model,
                o.not_protected.join(", ")
            ));
        }
    }
    let one = OneModel {
        chosen: chosen.map(|k| outcomes[k].model.clone()),
        total_dampers: chosen.map(|k| outcomes[k].total_dampers),
        candidates: outcomes,
        words,
    };
    (rows_from, one)
}

/// What every task's answer says (each task's own stay in its answer).
fn common_assumptions(answers: &[TaskAnswer]) -> Vec<String> {
    let mut lists = answers.iter().filter_map(|a| match a {
        TaskAnswer::Answer(o) => Some(&o.assumptions),
        TaskAnswer::Failed { .. } => None,
    });
    let Some(first) = lists.next() else {
        return Vec::new();
    };
    let rest: Vec<&Vec<String>> = lists.collect();
    first
        .iter()
        .filter(|a| rest.iter().all(|l| l.contains(a)))
        .cloned()
        .collect()
}

// ------------------------------------------------- a task's answer, read back

/// The fields of an optimisation answer a line row needs.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum TaskAnswer {
    Failed { failed: String },
    Answer(Box<OptimiseView>),
}

#[derive(Debug, Deserialize)]
struct OptimiseView {
    verdict: String,
    recommended: Option<DesignView>,
    best: DesignView,
    #[serde(default)]
    alternatives: Vec<AlternativeView>,
    #[serde(default)]
    by_count: Vec<DesignView>,
    #[serde(default)]
    designs: Vec<MassSplitRow>,
    margin: f64,
    robustness: RobustnessView,
    #[serde(default)]
    assumptions: Vec<String>,
}

#[derive(Debug, Deserialize)]
struct RobustnessView {
    placement_step_m: f64,
}

#[derive(Debug, Deserialize)]
struct DesignView {
    per_end: [usize; 2],
    dampers: Vec<EntryView>,
    worst_ratio: f64,
    worst: Option<WorstView>,
    #[serde(default)]
    meets_margin: bool,
}

#[derive(Debug, Deserialize)]
struct AlternativeView {
    change: String,
    #[serde(flatten)]
    design: DesignView,
}

#[derive(Debug, Deserialize)]
struct EntryView {
    damper: Value,
    end: String,
    distance_m: f64,
}

#[derive(Debug, Deserialize)]
struct WorstView {
    scenario: String,
}

impl TaskAnswer {
    fn read(v: &Value) -> Result<Self, String> {
        TaskAnswer::deserialize(v)
            .map_err(|_| "the result is neither an optimisation answer nor a failure".to_string())
    }

    fn row(&self, id: &str) -> SpanRow {
        let o = match self {
            TaskAnswer::Failed { failed } => {
                return SpanRow {
                    id: id.to_string(),
                    verdict: "failed".into(),
                    why: Some(format!("the computation failed: {failed}")),
                    step_m: 0.01,
                    ..SpanRow::default()
                }
            }
            TaskAnswer::Answer(o) => o,
        };
        let design = o.recommended.as_ref().unwrap_or(&o.best);
        let mut distances = EndDistances::default();
        let mut models: Vec<String> = Vec::new();
        let mut entry_models = Vec::new();
        for e in &design.dampers {
            match e.end.as_str() {
                "B" => distances.b.push(e.distance_m),
                _ => distances.a.push(e.distance_m),
            }
            let name = match &e.damper {
                Value::String(id) => id.clone(),
                _ => "damper given inline".to_string(),
            };
            if !models.contains(&name) {
                models.push(name.clone());
            }
            entry_models.push(name);
        }
        let mass_splits = o
            .designs
            .iter()
            .filter(|d| models.contains(&d.id))
            .cloned()
            .collect();
        let why = (o.verdict != "recommended").then(|| o.why_not());
        SpanRow {
            id: id.to_string(),
            verdict: o.verdict.clone(),
            per_end: design.per_end,
            distances_m: distances,
            dampers: models,
            mass_splits,
            worst_ratio: Some(design.worst_ratio),
            governing_scenario: design.worst.as_ref().map(|w| w.scenario.clone()),
            why,
            step_m: o.robustness.placement_step_m,
            entry_models,
        }
    }
}

impl OptimiseView {
    /// The best found against the margin, and the first alternative that would meet it.
    fn why_not(&self) -> String {
        let most = self
            .by_count
            .iter()
            .map(|d| d.per_end[0].max(d.per_end[1]))
            .max()
            .unwrap_or(self.best.per_end[0]);
        let mut words = format!(
            "no design of up to {most} per end meets the limit with the margin (worst ratio at \
             most {:.2}); the best found, {} + {} dampers, reaches {:.3}",
            1.0 - self.margin,
            self.best.per_end[0],
            self.best.per_end[1],
            self.best.worst_ratio
        );
        if let Some(a) = self.alternatives.iter().find(|a| a.design.meets_margin) {
            words.push_str(&format!(
                "; {} would: {:.3}",
                a.change, a.design.worst_ratio
            ));
        }
        words
    }
}

impl SpanRow {
    /// One damper per entry, by model (for the summary's counts).
    fn damper_list(&self) -> Vec<String> {
        self.entry_models.clone()
    }

    fn distances(&self, list: &[f64]) -> String {
        let decimals = step_decimals(self.step_m);
        list.iter()
            .map(|d| format!("{d:.decimals$}"))
            .collect::<Vec<_>>()
            .join(";")
    }
}

/// Decimals that print a value on a grid of `step` exactly (0.01 → 2).
fn step_decimals(step: f64) -> usize {
    let mut d = 0;
    while d < 6
        && ((step * 10f64.powi(d as i32)).round() - step * 10f64.powi(d as i32)).abs() > 1e-9
    {
        d += 1;
    }
    d
}

/// The CSV answer's header (docs/interfaces.md "Line answer").
pub const CSV_COLUMNS: &[&str] = &[
    "id",
    "verdict",
    "dampers_a",
    "dampers_b",
    "distances_a_m",
    "distances_b_m",
    "damper",
    "worst_ratio",
    "governing_scenario",
    "why",
];

/// A stored line answer (a job's result) as the CSV table; `None` if it is
/// not one.
pub fn stored_line_csv(result: &Value) -> Option<String> {
    LineOutput::deserialize(result).ok().map(|out| out.to_csv())
}

/// A stored line answer as its one-screen text.
pub fn stored_line_text(result: &Value) -> Option<String> {
    LineOutput::deserialize(result)
        .ok()
        .map(|out| out.to_text())
}

impl LineOutput {
    /// The header and one row per span; distances of one end in one cell,
    /// `;`-separated, from that end's clamp; models `+`-joined.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut ok = w.write_record(CSV_COLUMNS).is_ok();
        for r in &self.spans {
            let record = [
                r.id.clone(),
                r.verdict.clone(),
                r.per_end[0].to_string(),
                r.per_end[1].to_string(),
                r.distances(&r.distances_m.a),
                r.distances(&r.distances_m.b),
                r.dampers.join("+"),
                // Three decimals, as the text answers print a ratio; the
                // JSON answer keeps every digit.
                r.worst_ratio.map_or(String::new(), |x| format!("{x:.3}")),
                r.governing_scenario.clone().unwrap_or_default(),
                r.why.clone().unwrap_or_default(),
            ];
            ok &= w.write_record(&record).is_ok();
        }
        match (ok, w.into_inner()) {
            (true, Ok(bytes)) => String::from_utf8_lossy(&bytes).into_owned(),
            _ => String::new(),
        }
    }

    /// One screen for a person: the table, the dampers, the spans not protected.
    pub fn to_text(&self) -> String {
        let s = &self.summary;
        let mut out = format!(
            "Line: {} spans ({} computations), {} protected, {} not protected\n\n",
            s.spans,
            s.computations,
            s.protected,
            s.not_protected.len()
        );
        let mut table = vec![[
            "id".to_string(),
            "verdict".into(),
            "per end".into(),
            "from clamp A (m)".into(),
            "from clamp B (m)".into(),
            "damper".into(),
            "worst".into(),
            "governing scenario".into(),
        ]];
        for r in &self.spans {
            table.push([
                r.id.clone(),
                r.verdict.replace('_', " "),
                format!("{} + {}", r.per_end[0], r.per_end[1]),
                r.distances(&r.distances_m.a).replace(';', ", "),
                r.distances(&r.distances_m.b).replace(';', ", "),
                r.dampers.join(" + "),
                r.worst_ratio.map_or("-".into(), |x| format!("{x:.3}")),
                r.governing_scenario.clone().unwrap_or_else(|| "-".into()),
            ]);
        }
        let widths: Vec<usize> = (0..8)
            .map(|c| {
                table
                    .iter()
                    .map(|row| row[c].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for row in &table {
            let cells: Vec<String> = row
                .iter()
                .zip(&widths)
                .map(|(cell, w)| format!("{cell:<w$}"))
                .collect();
            out.push_str(cells.join("  ").trim_end());
            out.push('\n');
        }
        out.push('\n');
        let models: Vec<String> = s
            .dampers_by_model
            .iter()
            .map(|(m, n)| format!("{m} {n}"))
            .collect();
        out.push_str(&format!(
            "Dampers on the protected spans: {} (total {})\n",
            if models.is_empty() {
                "none".to_string()
            } else {
                models.join(", ")
            },
            s.dampers_total
        ));
        for n in &s.not_protected {
            out.push_str(&format!("Not protected: {}: {}\n", n.id, n.why));
        }
        if let Some(one) = &self.one_model {
            out.push_str(&format!("One model for the line: {}\n", one.words));
        }
        out
    }
}
