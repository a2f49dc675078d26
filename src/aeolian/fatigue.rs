//! Fatigue life of the outer strands: the CIGRE Safe Border Line (stress
//! amplitude against cycles), Miner's rule over a year of vibration, and the
//! Weibull wind-speed distribution that says how many hours each state lasts
//! (docs/physics.md §8). Stresses are zero-to-peak σ_a, in Pa at the interface.

use serde::{Deserialize, Serialize};

use super::{require_non_negative, require_positive, AeolianError, AluminiumLayers};
use crate::model::standards::HOURS_PER_YEAR;

/// A two-branch S–N curve σ_a = A·N^(−b) (σ_a in MPa, zero-to-peak).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SafeBorderLine {
    pub coefficient_upper_mpa: f64,
    pub exponent_upper: f64,
    /// Cycles at which the curve switches to the lower branch.
    pub knee_cycles: f64,
    pub coefficient_lower_mpa: f64,
    pub exponent_lower: f64,
}

impl SafeBorderLine {
    /// CIGRE Safe Border Line: single layer 730 N^−0.2 (N ≤ 2·10⁷), 430 N^−0.17
    /// beyond; multi-layer 450 N^−0.2 (N ≤ 1.56·10⁷), 263 N^−0.17 beyond.
    pub fn cigre(layers: AluminiumLayers) -> Self {
        match layers {
            AluminiumLayers::Single => Self {
                coefficient_upper_mpa: 730.0,
                exponent_upper: 0.2,
                knee_cycles: 2e7,
                coefficient_lower_mpa: 430.0,
                exponent_lower: 0.17,
            },
            AluminiumLayers::Multiple => Self {
                coefficient_upper_mpa: 450.0,
                exponent_upper: 0.2,
                knee_cycles: 1.56e7,
                coefficient_lower_mpa: 263.0,
                exponent_lower: 0.17,
            },
        }
    }

    /// The upper branch evaluated at the knee, in Pa.
    pub fn knee_stress_upper_pa(&self) -> f64 {
        1e6 * self.coefficient_upper_mpa * self.knee_cycles.powf(-self.exponent_upper)
    }

    /// The lower branch evaluated at the knee, in Pa.
    pub fn knee_stress_lower_pa(&self) -> f64 {
        1e6 * self.coefficient_lower_mpa * self.knee_cycles.powf(-self.exponent_lower)
    }

    /// Allowed σ_a (zero-to-peak, Pa) for N cycles; N ≤ 0 allows anything (∞).
    pub fn stress_zp_pa(&self, cycles: f64) -> f64 {
        if cycles.is_nan() {
            return f64::NAN;
        }
        if cycles <= 0.0 {
            return f64::INFINITY;
        }
        let (a, b) = if cycles <= self.knee_cycles {
            (self.coefficient_upper_mpa, self.exponent_upper)
        } else {
            (self.coefficient_lower_mpa, self.exponent_lower)
        };
        1e6 * a * cycles.powf(-b)
    }

    /// Cycles to failure at σ_a (zero-to-peak, Pa; its magnitude is used).
    /// `None` means infinite life (σ_a = 0). The published constants leave a
    /// small step at the knee (the lower branch starts about 2.5 % (single) or
    /// 4 % (multi) below the upper one); a stress inside that step fails at
    /// the knee, which keeps N(σ) monotone.
    pub fn cycles_to_failure(&self, stress_zp_pa: f64) -> Option<f64> {
        let s = stress_zp_pa.abs();
        if s.is_nan() {
            return Some(f64::NAN);
        }
        if s == 0.0 {
            return None;
        }
        // The clamps only absorb rounding at the knee itself.
        if s >= self.knee_stress_upper_pa() {
            let n = (1e6 * self.coefficient_upper_mpa / s).powf(1.0 / self.exponent_upper);
            Some(n.min(self.knee_cycles))
        } else if s <= self.knee_stress_lower_pa() {
            let n = (1e6 * self.coefficient_lower_mpa / s).powf(1.0 / self.exponent_lower);
            Some(n.max(self.knee_cycles))
        } else {
            Some(self.knee_cycles)
        }
    }
}

/// Cycles to failure on the CIGRE Safe Border Line; `None` is infinite life.
pub fn cycles_to_failure(stress_zp_pa: f64, layers: AluminiumLayers) -> Option<f64> {
    SafeBorderLine::cigre(layers).cycles_to_failure(stress_zp_pa)
}

/// Allowed σ_a (zero-to-peak, Pa) for N cycles on the CIGRE Safe Border Line.
pub fn sbl_stress_zp_pa(cycles: f64, layers: AluminiumLayers) -> f64 {
    SafeBorderLine::cigre(layers).stress_zp_pa(cycles)
}

/// One vibration state of a year: its stress, frequency and duration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StressBin {
    pub stress_zp_pa: f64,
    pub frequency_hz: f64,
    pub hours_per_year: f64,
}

impl StressBin {
    pub(crate) fn cycles_per_year(&self) -> f64 {
        self.frequency_hz * 3600.0 * self.hours_per_year
    }
}

/// Miner's sum per year, Σ nᵢ/Nᵢ with nᵢ = fᵢ·3600·hᵢ; 1 means failure in a year.
pub fn miner_damage_per_year(bins: &[StressBin], layers: AluminiumLayers) -> f64 {
    let curve = SafeBorderLine::cigre(layers);
    bins.iter()
        .map(|bin| match curve.cycles_to_failure(bin.stress_zp_pa) {
            Some(n) if n > 0.0 => bin.cycles_per_year() / n,
            _ => 0.0,
        })
        .sum()
}

/// Expected life in years from a yearly damage; `None` when nothing is damaged.
pub fn life_years(damage_per_year: f64) -> Option<f64> {
    (damage_per_year > 0.0).then(|| 1.0 / damage_per_year)
}

/// Hours per year the wind speed lies in [v1, v2] for a Weibull distribution
/// of shape k and scale c: 8766·(e^(−(v1/c)^k) − e^(−(v2/c)^k)). v2 may be ∞.
pub fn weibull_hours_per_year(
    v1_m_s: f64,
    v2_m_s: f64,
    shape_k: f64,
    scale_c_m_s: f64,
) -> Result<f64, AeolianError> {
    require_non_negative("lower wind speed (m/s)", v1_m_s)?;
    require_positive("Weibull shape k", shape_k)?;
    require_positive("Weibull scale c (m/s)", scale_c_m_s)?;
    if v2_m_s.is_nan() || v2_m_s < v1_m_s {
        return Err(AeolianError::OutOfRange {
            quantity: "upper wind speed (m/s)",
            requirement: ">= the lower wind speed",
            value: v2_m_s,
        });
    }
    let survival = |v: f64| (-(v / scale_c_m_s).powf(shape_k)).exp();
    Ok(HOURS_PER_YEAR * (survival(v1_m_s) - survival(v2_m_s)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weibull_covers_the_year() {
        let all = weibull_hours_per_year(0.0, f64::INFINITY, 2.0, 5.0).unwrap();
        assert!((all - HOURS_PER_YEAR).abs() < 1e-9);
        // Rayleigh (k = 2), c = 5 m/s, bin [1, 7] m/s, by hand.
        let bin = weibull_hours_per_year(1.0, 7.0, 2.0, 5.0).unwrap();
        let hand = 8766.0 * ((-0.04_f64).exp() - (-1.96_f64).exp());
        assert!((bin - hand).abs() < 1e-9);
        assert!(weibull_hours_per_year(7.0, 1.0, 2.0, 5.0).is_err());
        assert!(weibull_hours_per_year(1.0, 7.0, 0.0, 5.0).is_err());
    }

    #[test]
    fn sbl_is_monotone_through_the_knee() {
        for layers in [AluminiumLayers::Single, AluminiumLayers::Multiple] {
            let curve = SafeBorderLine::cigre(layers);
            let mut previous = 0.0;
            for i in 0..400 {
                let s = curve.knee_stress_upper_pa() * (1.2 - 0.001 * i as f64);
                let n = curve.cycles_to_failure(s).unwrap();
                assert!(n >= previous, "{layers:?}: N not monotone at {s} Pa");
                previous = n;
            }
        }
        assert_eq!(cycles_to_failure(0.0, AluminiumLayers::Single), None);
        assert_eq!(life_years(0.0), None);
    }
}
