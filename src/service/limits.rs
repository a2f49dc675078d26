//! Service limits on what one request may ask for, beyond what the physics
//! already refuses (the mesh refuses more than its DOF limit with a 422).
//!
//! The number of dampers on a span end drives both the model size and the
//! optimiser's search space, so the operator caps it (`--max-dampers-per-end`,
//! by default the input layer's own limit on a search). The check reads the
//! request as the operation prepared it ([`Prepare::damper_counts`]): a
//! request the operation refuses is refused with the operation's own, more
//! precise, message, and the search is checked with its resolved count.
//!
//! Every request's estimated cost ([`Prepare::cost`]) is then held against
//! the operator's budget: its peak memory against `--max-request-memory-mb`
//! (a synchronous request and a job alike) and a synchronous request's
//! estimated work against `--max-request-work-s`, so what cannot be answered
//! is refused at once with a 422 naming the field that drives the cost.

use super::config::Limits;
use super::problem::Problem;
use crate::input::FieldError;
use crate::operations::{Budget, Cost, DamperCounts, Prepare};

/// Prepare a request and check it against the service's limits: the one
/// validation path of the synchronous routes and of job submission.
pub(crate) fn admit<P: Prepare>(body: &str, limits: &Limits) -> Result<P, Problem> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    admit_with_cost(body, limits, threads).map(|(prepared, _)| prepared)
}

/// [`admit`], with the estimated cost of computing the request on a pool of
/// `threads`.
pub(crate) fn admit_with_cost<P: Prepare>(
    body: &str,
    limits: &Limits,
    threads: usize,
) -> Result<(P, Cost), Problem> {
    let prepared = P::from_json(body)?;
    check_prepared(prepared, limits, threads)
}

/// [`admit`] of a request already prepared (a line from its CSV table).
pub(crate) fn admit_prepared<P: Prepare>(prepared: P, limits: &Limits) -> Result<P, Problem> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    check_prepared(prepared, limits, threads).map(|(prepared, _)| prepared)
}

fn check_prepared<P: Prepare>(
    prepared: P,
    limits: &Limits,
    threads: usize,
) -> Result<(P, Cost), Problem> {
    check_dampers_per_end(&prepared.damper_counts(), limits.max_dampers_per_end)?;
    let cost = prepared.cost(threads)?;
    budget(limits).check(&cost)?;
    Ok((prepared, cost))
}

/// The operator's budget of one request.
pub(crate) fn budget(limits: &Limits) -> Budget {
    Budget {
        memory_mb: limits.max_request_memory_mb as f64,
        work_s: Some(limits.max_request_work_s),
        memory_limit: "--max-request-memory-mb",
        work_limit: "--max-request-work-s",
    }
}

/// 422 if the case places, or the search asks for, more than `max_per_end`
/// dampers on one end.
pub(crate) fn check_dampers_per_end(
    counts: &DamperCounts,
    max_per_end: usize,
) -> Result<(), Problem> {
    let mut errors = Vec::new();
    for (end, n) in ["A", "B"].into_iter().zip(counts.per_end) {
        if n > max_per_end {
            errors.push(FieldError::new(
                "dampers",
                format!(
                    "{n} dampers on end {end}; this service allows at most {max_per_end} per end"
                ),
            ));
        }
    }
    if let Some(n) = counts.search_max_per_end.filter(|&n| n > max_per_end) {
        errors.push(FieldError::new(
            "search.max_per_end",
            format!("{n} dampers per end asked for; this service allows at most {max_per_end}"),
        ));
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(Problem::invalid(errors))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_end_and_the_search() {
        let ok = DamperCounts {
            per_end: [1, 1],
            search_max_per_end: Some(2),
        };
        assert!(check_dampers_per_end(&ok, 2).is_ok());
        let many = DamperCounts {
            per_end: [3, 0],
            search_max_per_end: Some(9),
        };
        let p = check_dampers_per_end(&many, 2).unwrap_err();
        assert_eq!(p.status, 422);
        let paths: Vec<&str> = p.errors.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(paths, ["dampers", "search.max_per_end"]);
        assert!(check_dampers_per_end(&DamperCounts::default(), 0).is_ok());
    }
}
