//! The resolver context every resolution step works in: it collects the
//! problems found (each with its JSON path) and the assumptions made (each a
//! sentence naming its field), so one pass over a request reports every
//! problem and a result always says what it assumed. Checks record a
//! [`FieldError`] instead of stopping and return whether the value passed,
//! for checks that depend on an earlier one.

use super::error::{FieldError, InputError, ROOT_PATH};
use super::ranges::{shown, Range};

#[derive(Debug, Default)]
pub(crate) struct Resolver {
    errors: Vec<FieldError>,
    assumptions: Vec<String>,
}

impl Resolver {
    pub fn new() -> Self {
        Self::default()
    }

    /// Record a problem with the field at `path`.
    pub fn push(&mut self, path: impl Into<String>, reason: impl Into<String>) {
        self.errors.push(FieldError::new(path, reason));
    }

    /// Record what was defaulted or derived, one sentence.
    pub(crate) fn assume(&mut self, line: impl Into<String>) {
        self.assumptions.push(line.into());
    }

    /// Problems recorded so far; a step compares counts to learn whether it
    /// found any of its own.
    pub(crate) fn error_count(&self) -> usize {
        self.errors.len()
    }

    /// Run `step`, keeping its problems but dropping its assumptions (a
    /// value resolved only to be checked, not used as stated).
    pub(crate) fn checking_only<T>(&mut self, step: impl FnOnce(&mut Self) -> T) -> T {
        let mark = self.assumptions.len();
        let value = step(self);
        self.assumptions.truncate(mark);
        value
    }

    /// Run `step` and return its assumptions instead of recording them, so
    /// the caller can place them after its own.
    pub(crate) fn deferring<T>(&mut self, step: impl FnOnce(&mut Self) -> T) -> (T, Vec<String>) {
        let mark = self.assumptions.len();
        let value = step(self);
        (value, self.assumptions.split_off(mark))
    }

    /// The value with the assumptions, or every problem found (a problem met
    /// twice, e.g. by several scenarios, is listed once). A missing value
    /// without a recorded problem is reported at the root rather than lost.
    pub fn finish<T>(
        mut self,
        value: Option<T>,
        what: &str,
    ) -> Result<(T, Vec<String>), InputError> {
        match value {
            Some(v) if self.errors.is_empty() => Ok((v, self.assumptions)),
            _ => {
                if self.errors.is_empty() {
                    self.push(ROOT_PATH, format!("{what} could not be resolved"));
                }
                Err(InputError::Invalid(dedup(self.errors)))
            }
        }
    }

    pub fn finite(&mut self, path: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.push(path, format!("must be a finite number, got {v}"));
            false
        }
    }

    /// v > 0.
    pub fn positive(&mut self, path: &str, v: f64) -> bool {
        if !self.finite(path, v) {
            return false;
        }
        if v > 0.0 {
            true
        } else {
            self.push(path, format!("must be positive, got {v}"));
            false
        }
    }

    /// v ≥ 0.
    pub(crate) fn non_negative(&mut self, path: &str, v: f64) -> bool {
        if !self.finite(path, v) {
            return false;
        }
        if v >= 0.0 {
            true
        } else {
            self.push(path, format!("must not be negative, got {v}"));
            false
        }
    }

    /// lo < v < hi.
    pub(crate) fn open_interval(&mut self, path: &str, v: f64, lo: f64, hi: f64) -> bool {
        if !self.finite(path, v) {
            return false;
        }
        if v > lo && v < hi {
            true
        } else {
            self.push(path, format!("must lie in ({lo}, {hi}), got {v}"));
            false
        }
    }

    /// lo ≤ v ≤ hi.
    pub(crate) fn in_closed(&mut self, path: &str, v: f64, lo: f64, hi: f64) -> bool {
        if !self.finite(path, v) {
            return false;
        }
        if v >= lo && v <= hi {
            true
        } else {
            self.push(path, format!("must lie in [{lo}, {hi}], got {v}"));
            false
        }
    }

    /// lo ≤ v < hi.
    pub(crate) fn half_open(&mut self, path: &str, v: f64, lo: f64, hi: f64) -> bool {
        if !self.finite(path, v) {
            return false;
        }
        if v >= lo && v < hi {
            true
        } else {
            self.push(path, format!("must lie in [{lo}, {hi}), got {v}"));
            false
        }
    }

    /// lo ≤ n ≤ hi for counts.
    pub(crate) fn count_in(&mut self, path: &str, n: u64, lo: u64, hi: u64) -> bool {
        if n >= lo && n <= hi {
            true
        } else {
            self.push(path, format!("must be between {lo} and {hi}, got {n}"));
            false
        }
    }

    /// v in `range` (finite), the range with its unit in the refusal.
    pub(crate) fn within(&mut self, path: &str, v: f64, range: &Range) -> bool {
        if !self.finite(path, v) {
            return false;
        }
        if range.contains(v) {
            return true;
        }
        let v_shown = shown(v);
        let reason = if range.min > 0.0 && v <= 0.0 {
            format!("must be positive ({range}), got {v_shown}")
        } else if range.min >= 0.0 && v < 0.0 {
            format!("must not be negative ({range}), got {v_shown}")
        } else {
            format!("must be {range}, got {v_shown}")
        };
        self.push(path, reason);
        false
    }

    /// An optional value that must be in `range` when given.
    pub(crate) fn within_opt(&mut self, path: &str, v: Option<f64>, range: &Range) -> bool {
        v.is_none_or(|v| self.within(path, v, range))
    }
}

/// `path` itself, or `name` at the root (a request that is only this part).
pub(crate) fn or_root<'a>(path: &'a str, name: &'a str) -> &'a str {
    if path.is_empty() {
        name
    } else {
        path
    }
}

/// "a, b, c" of the known ids, for "unknown id" messages.
pub(crate) fn known_list(ids: &[&str]) -> String {
    ids.join(", ")
}

/// Drop repeats (an assumption about a catalogue damper used twice, a
/// problem met by several scenarios), keeping the order, in linear time.
pub(crate) fn dedup<T: Clone + Eq + std::hash::Hash>(items: Vec<T>) -> Vec<T> {
    let mut seen = std::collections::HashSet::new();
    items
        .into_iter()
        .filter(|item| seen.insert(item.clone()))
        .collect()
}
