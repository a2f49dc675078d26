//! The damper impedance request (`POST /v1/dampers/impedance` and
//! `stockbridge impedance DAMPER.json|ID`): one damper and a frequency
//! range, checked and resolved to a [`model::Damper`] with its assumptions.

use super::case::{DamperData, DamperRef};
use super::damper::resolve_damper;
use super::error::{from_value, parse_object_as, parse_value, FieldError, InputError};
use super::ranges;
use super::resolver::{dedup, Resolver};
use crate::model;
use serde::{Deserialize, Serialize};

use crate::model::standards::{
    IMPEDANCE_FROM_HZ as DEFAULT_IMPEDANCE_FROM_HZ, IMPEDANCE_POINTS as DEFAULT_IMPEDANCE_POINTS,
    IMPEDANCE_TO_HZ as DEFAULT_IMPEDANCE_TO_HZ,
};
pub(crate) const MIN_IMPEDANCE_POINTS: usize = 2;
pub(crate) const MAX_IMPEDANCE_POINTS: usize = 10_000;

/// The request as the user writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ImpedanceInput {
    pub damper: DamperRef,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_hz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_hz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
}

/// A checked impedance request.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpedanceRequest {
    pub damper: model::Damper,
    /// 0 < from_hz < to_hz.
    pub from_hz: f64,
    pub to_hz: f64,
    /// Number of frequencies, from_hz and to_hz included.
    pub points: usize,
    pub assumptions: Vec<String>,
}

/// Parse and resolve `{"damper": id or object, "from_hz", "to_hz", "points"}`.
pub fn parse_impedance_request(json: &str) -> Result<ImpedanceRequest, InputError> {
    resolve_impedance(&parse_object_as::<ImpedanceInput>(
        json,
        "an impedance request",
    )?)
}

/// Check and resolve an impedance request, reporting every problem.
pub(crate) fn resolve_impedance(input: &ImpedanceInput) -> Result<ImpedanceRequest, InputError> {
    resolve_impedance_at(input, "damper")
}

fn resolve_impedance_at(
    input: &ImpedanceInput,
    damper_path: &str,
) -> Result<ImpedanceRequest, InputError> {
    let mut p = Resolver::new();
    let damper = resolve_damper(&input.damper, damper_path, &mut p);
    let from_hz = input.from_hz.unwrap_or(DEFAULT_IMPEDANCE_FROM_HZ);
    let to_hz = input.to_hz.unwrap_or(DEFAULT_IMPEDANCE_TO_HZ);
    if input.from_hz.is_none() || input.to_hz.is_none() {
        p.assume(format!(
            "frequency range: {from_hz}-{to_hz} Hz ({} defaulted)",
            match (input.from_hz, input.to_hz) {
                (None, None) => "from_hz and to_hz",
                (None, Some(_)) => "from_hz",
                _ => "to_hz",
            }
        ));
    }
    let a = p.within("from_hz", from_hz, &ranges::IMPEDANCE_FROM_HZ);
    let b = p.within("to_hz", to_hz, &ranges::FREQUENCY_HZ);
    if a && b && from_hz >= to_hz {
        p.push(
            "to_hz",
            format!("must exceed from_hz ({from_hz} Hz), got {to_hz}"),
        );
    }
    let points = match input.points {
        Some(n) => {
            p.count_in(
                "points",
                n as u64,
                MIN_IMPEDANCE_POINTS as u64,
                MAX_IMPEDANCE_POINTS as u64,
            );
            n
        }
        None => {
            p.assume(format!(
                "points: not given, {DEFAULT_IMPEDANCE_POINTS} frequencies"
            ));
            DEFAULT_IMPEDANCE_POINTS
        }
    };
    let (damper, assumptions) = p.finish(damper, "the request")?;
    Ok(ImpedanceRequest {
        damper,
        from_hz,
        to_hz,
        points,
        assumptions: dedup(assumptions),
    })
}

/// The CLI's argument (or the contents of the file it names): a full
/// impedance request object (it has a `damper` key), a bare damper object
/// like a `data/dampers.json` entry, a JSON string id, or a bare catalogue
/// id such as `thesis-4r`. Without a range, 5–100 Hz.
/// Paths inside a bare damper object start at its root (`arms[0].length_m`).
pub fn parse_impedance_cli(arg_or_json: &str) -> Result<ImpedanceRequest, InputError> {
    let text = arg_or_json.trim();
    if text.is_empty() {
        return Err(InputError::Invalid(vec![FieldError::new(
            "damper",
            "give a damper catalogue id or a damper JSON object",
        )]));
    }
    if !(text.starts_with('{') || text.starts_with('"')) {
        return resolve_impedance(&ImpedanceInput {
            damper: DamperRef::Id(text.to_string()),
            from_hz: None,
            to_hz: None,
            points: None,
        });
    }
    let value = parse_value(text)?;
    match &value {
        serde_json::Value::Object(map) if map.contains_key("damper") => {
            resolve_impedance(&from_value::<ImpedanceInput>(value)?)
        }
        serde_json::Value::Object(_) => {
            let data: DamperData = from_value(value)?;
            resolve_impedance_at(
                &ImpedanceInput {
                    damper: DamperRef::Data(Box::new(data)),
                    from_hz: None,
                    to_hz: None,
                    points: None,
                },
                "",
            )
        }
        _ => {
            let id: String = from_value(value)?;
            resolve_impedance(&ImpedanceInput {
                damper: DamperRef::Id(id),
                from_hz: None,
                to_hz: None,
                points: None,
            })
        }
    }
}
