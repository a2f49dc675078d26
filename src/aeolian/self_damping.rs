//! Conductor self-damping: the power per metre the strands dissipate by
//! interstrand friction, which the wind must overcome before vibration grows
//! (docs/physics.md §6). Empirical power laws p_c = k Y^l f^m/(T/1000)^n with the
//! published exponent presets, and the physics-based Foti & Martinelli (2018) model.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::{require_positive, AeolianError};

/// p_c = k·Y^l·f^m/(T/1000)^n in W/m, with Y the antinode amplitude
/// (zero-to-peak) in m, f in Hz and T in N (so T/1000 in kN). The unit of k
/// follows from the exponents: W·m^(−1−l)·s^m·kN^n.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLaw {
    pub k: f64,
    pub l: f64,
    pub m: f64,
    pub n: f64,
}

/// Exponents a caller sets explicitly; each replaces the preset's value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExponentOverrides {
    pub l: Option<f64>,
    pub m: Option<f64>,
    pub n: Option<f64>,
}

/// An exponent as a source publishes it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Exponent {
    Published(f64),
    /// The source gives a range; the preset uses its midpoint.
    Range {
        low: f64,
        high: f64,
    },
    /// The source leaves it to the user (it depends on the conductor tested).
    Unpublished,
}

impl Exponent {
    /// The value a preset uses: a published value, or a range's midpoint.
    pub(crate) fn preset_value(self) -> Option<f64> {
        match self {
            Self::Published(v) => Some(v),
            Self::Range { low, high } => Some(0.5 * (low + high)),
            Self::Unpublished => None,
        }
    }
}

/// A named set of published exponents (the catalogue's presets).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfDampingPreset {
    pub id: String,
    pub l: Exponent,
    pub m: Exponent,
    pub n: Exponent,
}

impl SelfDampingPreset {
    /// Each exponent [l, m, n]: the one given in `overrides`, else the
    /// published value or the midpoint of the published range; an error for
    /// one the source leaves open and the caller did not give.
    pub fn exponents(&self, overrides: ExponentOverrides) -> [Result<f64, AeolianError>; 3] {
        [
            resolve_exponent(self, "l", self.l, overrides.l),
            resolve_exponent(self, "m", self.m, overrides.m),
            resolve_exponent(self, "n", self.n, overrides.n),
        ]
    }
}

impl PowerLaw {
    /// A preset with coefficient k (measured, or [`default_k`]). A range
    /// resolves to its midpoint and an unpublished exponent must be given in
    /// `overrides`, else the error names it.
    pub fn from_preset(
        preset: &SelfDampingPreset,
        k: f64,
        overrides: ExponentOverrides,
    ) -> Result<Self, AeolianError> {
        require_positive("self-damping coefficient k", k)?;
        let [l, m, n] = preset.exponents(overrides);
        Ok(Self {
            k,
            l: l?,
            m: m?,
            n: n?,
        })
    }

    /// Dissipated power in W/m. Y = 0 dissipates nothing; T must be > 0.
    pub fn power_w_m(&self, y_zp_m: f64, frequency_hz: f64, tension_n: f64) -> f64 {
        let y = y_zp_m.abs();
        if y == 0.0 {
            return 0.0;
        }
        self.k * y.powf(self.l) * frequency_hz.powf(self.m) / (tension_n / 1000.0).powf(self.n)
    }
}

fn resolve_exponent(
    preset: &SelfDampingPreset,
    name: &'static str,
    published: Exponent,
    given: Option<f64>,
) -> Result<f64, AeolianError> {
    match given.or(published.preset_value()) {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(AeolianError::OutOfRange {
            quantity: name,
            requirement: "finite",
            value: v,
        }),
        None => Err(AeolianError::MissingExponent {
            law: preset.id.clone(),
            exponent: name,
        }),
    }
}

/// k = D_mm/√(m·RTS_kN), the normalisation RTE's open-source tools use when no
/// measured k exists, from D in m, m in kg/m and the RTS in N. The caller
/// must report that k was defaulted.
pub fn default_k(diameter_m: f64, mass_kg_m: f64, rts_n: f64) -> Result<f64, AeolianError> {
    let d = require_positive("conductor diameter (m)", diameter_m)?;
    let m = require_positive("conductor mass (kg/m)", mass_kg_m)?;
    let rts = require_positive("rated tensile strength (N)", rts_n)?;
    require_positive("the default k", d * 1000.0 / (m * rts / 1000.0).sqrt())
}

/// Foti & Martinelli (2018) self-damping: micro-slip where the curvature stays
/// below the slip curvature χ₀, gross slip where it exceeds it.
/// χ₀ = α·T/RTS, with α the slip curvature at full RTS: interlayer friction
/// grows with tension, so the strands lock up to a larger curvature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FotiMartinelli {
    pub mass_kg_m: f64,
    pub ei_max_nm2: f64,
    /// α of χ₀ = α·T/RTS.
    pub slip_curvature_at_rts_per_m: f64,
    pub rts_n: f64,
}

/// The intermediate quantities of the Foti & Martinelli model at one state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FotiMartinelliTerms {
    /// χ₀ = α·T/RTS.
    pub slip_curvature_per_m: f64,
    /// λ = √(T/m)/f (string wavelength).
    pub wavelength_m: f64,
    /// k = asin(min(1, λ²χ₀/(4π²Y)))/(2π): where, as a fraction of λ from a
    /// node, the curvature reaches χ₀; k = 1/4 means no gross slip anywhere.
    pub k_fraction_of_wavelength: f64,
    pub g1: f64,
    pub g2: f64,
    /// P_ms = 128π⁵ m³ EI_max/χ₀ · Y³ f⁷/T³ (∞ when χ₀ ≤ 0, where G1 = 0
    /// and the micro-slip share vanishes in the limit).
    pub micro_slip_w_m: f64,
    /// P_gs = 4π³ m² EI_max Y² f⁵/T².
    pub gross_slip_w_m: f64,
    /// P = G1·P_ms + G2·P_gs.
    pub power_w_m: f64,
}

impl FotiMartinelli {
    pub fn new(
        mass_kg_m: f64,
        ei_max_nm2: f64,
        slip_curvature_at_rts_per_m: f64,
        rts_n: f64,
    ) -> Result<Self, AeolianError> {
        Ok(Self {
            mass_kg_m: require_positive("conductor mass (kg/m)", mass_kg_m)?,
            ei_max_nm2: require_positive("EI_max (N·m²)", ei_max_nm2)?,
            slip_curvature_at_rts_per_m: require_positive(
                "slip curvature at RTS (1/m)",
                slip_curvature_at_rts_per_m,
            )?,
            rts_n: require_positive("rated tensile strength (N)", rts_n)?,
        })
    }

    /// Every term of the model, exactly as `data/self_damping_laws.json` states it.
    /// Y = 0 gives zero power; χ₀ ≤ 0 (no friction) is read as its limit,
    /// gross slip everywhere (k = 0, P = π·P_gs). T and f must be > 0.
    pub fn terms(&self, y_zp_m: f64, frequency_hz: f64, tension_n: f64) -> FotiMartinelliTerms {
        let y = y_zp_m.abs();
        let (m, ei, f, t) = (self.mass_kg_m, self.ei_max_nm2, frequency_hz, tension_n);
        let chi0 = self.slip_curvature_at_rts_per_m * t / self.rts_n;
        let lambda = (t / m).sqrt() / f;
        let gross_slip_w_m = 4.0 * PI.powi(3) * m * m * ei * y * y * f.powi(5) / (t * t);
        if y == 0.0 {
            return FotiMartinelliTerms {
                slip_curvature_per_m: chi0,
                wavelength_m: lambda,
                k_fraction_of_wavelength: 0.25,
                g1: 1.0 / 3.0,
                g2: 0.0,
                micro_slip_w_m: 0.0,
                gross_slip_w_m,
                power_w_m: 0.0,
            };
        }
        if chi0.is_nan() || chi0 <= 0.0 {
            // G1·P_ms vanishes like χ₀³ as χ₀ → 0 (it is ∝ r³·P_gs, r the sine argument).
            return FotiMartinelliTerms {
                slip_curvature_per_m: chi0,
                wavelength_m: lambda,
                k_fraction_of_wavelength: 0.0,
                g1: 0.0,
                g2: PI,
                micro_slip_w_m: f64::INFINITY,
                gross_slip_w_m,
                power_w_m: PI * gross_slip_w_m,
            };
        }
        let micro_slip_w_m =
            128.0 * PI.powi(5) * m.powi(3) * ei / chi0 * y.powi(3) * f.powi(7) / t.powi(3);
        let sine = (lambda * lambda * chi0 / (4.0 * PI * PI * y)).min(1.0);
        let k = sine.asin() / (2.0 * PI);
        let g1 = 1.0 / 3.0 - 0.375 * (2.0 * PI * k).cos() + (6.0 * PI * k).cos() / 24.0;
        let g2 = PI - 4.0 * PI * k + (4.0 * PI * k).sin();
        FotiMartinelliTerms {
            slip_curvature_per_m: chi0,
            wavelength_m: lambda,
            k_fraction_of_wavelength: k,
            g1,
            g2,
            micro_slip_w_m,
            gross_slip_w_m,
            power_w_m: g1 * micro_slip_w_m + g2 * gross_slip_w_m,
        }
    }

    pub fn power_w_m(&self, y_zp_m: f64, frequency_hz: f64, tension_n: f64) -> f64 {
        self.terms(y_zp_m, frequency_hz, tension_n).power_w_m
    }
}

/// The self-damping law an energy balance uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SelfDamping {
    PowerLaw(PowerLaw),
    FotiMartinelli(FotiMartinelli),
}

impl SelfDamping {
    /// The exponent l when the power scales exactly as Y^l at fixed f and T
    /// (a power law): the energy balance then sums the loops once.
    pub(crate) fn amplitude_exponent(&self) -> Option<f64> {
        match self {
            Self::PowerLaw(law) => Some(law.l),
            Self::FotiMartinelli(_) => None,
        }
    }

    /// Dissipated power in W/m at antinode amplitude Y (zero-to-peak).
    pub fn power_w_m(&self, y_zp_m: f64, frequency_hz: f64, tension_n: f64) -> f64 {
        match self {
            Self::PowerLaw(law) => law.power_w_m(y_zp_m, frequency_hz, tension_n),
            Self::FotiMartinelli(model) => model.power_w_m(y_zp_m, frequency_hz, tension_n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_amplitude_dissipates_nothing() {
        let law = PowerLaw {
            k: 2.0,
            l: 2.4,
            m: 5.4,
            n: 2.4,
        };
        assert_eq!(law.power_w_m(0.0, 20.0, 30e3), 0.0);
        let fm = FotiMartinelli::new(1.571, 2000.0, 0.05, 185.3e3).unwrap();
        assert_eq!(fm.power_w_m(0.0, 20.0, 30e3), 0.0);
    }

    #[test]
    fn foti_martinelli_tends_to_gross_slip_without_friction() {
        let (y, f, t) = (0.01, 15.0, 30e3);
        let tiny = FotiMartinelli {
            mass_kg_m: 1.571,
            ei_max_nm2: 2000.0,
            slip_curvature_at_rts_per_m: 1e-9,
            rts_n: 185.3e3,
        };
        let none = FotiMartinelli {
            slip_curvature_at_rts_per_m: 0.0,
            ..tiny
        };
        let a = tiny.power_w_m(y, f, t);
        let b = none.power_w_m(y, f, t);
        assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
    }
}
