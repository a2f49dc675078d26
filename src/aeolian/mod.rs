//! Aeolian layer: the per-metre laws — wind power input (`wind`), conductor
//! self-damping (`self_damping`), bending stress and strain near a clamp
//! (`strain`), fatigue (`fatigue`, `life`) — and the energy balance that
//! combines them on the structural response, in three models with one role
//! each (docs/physics.md §7): the judge `travelling` (waves graded by
//! `wave_balance` between exact end models), the damped-mode cross-check
//! `modal`, and the self-consistent reference `harmonic`; all report through
//! `response` and share `balance`. Pure functions of model types in SI
//! units: the settings arrive resolved (`settings`), and nothing here reads a
//! file or knows a JSON path; meshes, modes and end models are `fem`'s.

pub mod balance;
pub mod fatigue;
pub mod harmonic;
pub mod life;
pub mod modal;
pub mod response;
pub mod self_damping;
pub mod settings;
pub mod strain;
pub mod travelling;
pub(crate) mod wave_balance;
pub mod wind;

/// Number of aluminium layers class of a stranded conductor: the fatigue
/// curves and endurance limits differ between single- and multi-layer designs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AluminiumLayers {
    /// One layer of aluminium wires (e.g. small ACSR 6/1).
    Single,
    /// Two or more layers of aluminium wires.
    Multiple,
}

/// Errors of the aeolian layer. Messages name the offending quantity or id.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AeolianError {
    #[error(
        "self-damping law `{law}` publishes no value for exponent `{exponent}`: give it explicitly"
    )]
    MissingExponent { law: String, exponent: &'static str },
    #[error("{quantity} must be {requirement}, got {value}")]
    OutOfRange {
        quantity: &'static str,
        requirement: &'static str,
        value: f64,
    },
    #[error("tabulated wind power curve `{id}` is invalid: {reason}")]
    InvalidTable { id: String, reason: String },
}

/// Why a response over the band gave no answer: the structural model failed,
/// or a law refused its inputs (neither can come from a validated case
/// without a defect; the kinds stay apart so the caller can say which).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResponseError {
    #[error(transparent)]
    Fem(#[from] crate::fem::FemError),
    #[error(transparent)]
    Law(#[from] AeolianError),
}

impl ResponseError {
    /// Whether the computation was stopped by its cancel token, not failed.
    pub fn is_cancelled(&self) -> bool {
        matches!(self, ResponseError::Fem(e) if e.is_cancelled())
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn require_positive(quantity: &'static str, value: f64) -> Result<f64, AeolianError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(AeolianError::OutOfRange {
            quantity,
            requirement: "finite and > 0",
            value,
        })
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn require_non_negative(
    quantity: &'static str,
    value: f64,
) -> Result<f64, AeolianError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(AeolianError::OutOfRange {
            quantity,
            requirement: "finite and >= 0",
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    proptest! {
        /// Every public law returns (possibly non-finite) numbers or errors on
        /// any input, never a panic.
        #[test]
        fn no_input_panics(
            y in prop::num::f64::ANY,
            f in prop::num::f64::ANY,
            d in prop::num::f64::ANY,
            t in prop::num::f64::ANY,
        ) {
            let curves = [
                wind::PowerCurve::Cigre { turbulence_intensity: 0.1 },
                wind::PowerCurve::Iec61897 { turbulence_intensity: 0.1 },
                wind::PowerCurve::tabulated("pon-1989", vec![0.01, 0.03, 0.3], vec![0.04, 0.2, 4.5], 0.1).unwrap(),
            ];
            for curve in &curves {
                let _ = curve.fnc(y);
                let _ = curve.power_w_m(y, f, d);
            }
            let _ = curves[0].with_turbulence(y);
            let _ = wind::frequency_hz(y, f, d);
            let law = self_damping::PowerLaw { k: d, l: y, m: f, n: t };
            let _ = law.power_w_m(y, f, t);
            let fm = self_damping::FotiMartinelli {
                mass_kg_m: d,
                ei_max_nm2: t,
                slip_curvature_at_rts_per_m: y,
                rts_n: f,
            };
            let _ = fm.terms(y, f, t);
            let _ = self_damping::default_k(y, f, d);
            let _ = strain::ps_factor_pa_per_m(t, d, y, f, d);
            let _ = strain::Limit::StressZpPa(d).ratio(y, f);
            for layers in [AluminiumLayers::Single, AluminiumLayers::Multiple] {
                let _ = fatigue::cycles_to_failure(y, layers);
                let _ = fatigue::sbl_stress_zp_pa(t, layers);
            }
            let _ = fatigue::weibull_hours_per_year(y, f, d, t);
        }
    }
}
