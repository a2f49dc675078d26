//! Bending stress and strain of the outer strands near a clamp, from the
//! bending amplitude Y_b measured 89 mm out (Poffenberger–Swart, docs/physics.md §8),
//! and the limits a result is judged against. This is the quantity fatigue
//! depends on; amplitudes elsewhere in the span matter only through it.

use serde::{Deserialize, Serialize};

use super::{require_non_negative, require_positive, AeolianError};
use crate::model::standards::IEEE_STRAIN_LIMIT_PP_UE;

/// Poffenberger–Swart factor K in Pa per metre of Y_b (peak-to-peak), giving
/// σ_a (zero-to-peak) = K·Y_b:
/// K = E_a d_a p²/(4(e^(−p x_b) − 1 + p x_b)), p = √(T/EI_min).
///
/// Written as E_a d_a/(4 x_b² g(p x_b)) with g(u) = (e^(−u) − 1 + u)/u², which
/// stays accurate as T → 0 (g → 1/2, K → E_a d_a/(2 x_b²)).
pub fn ps_factor_pa_per_m(
    tension_n: f64,
    ei_min_nm2: f64,
    outer_strand_diameter_m: f64,
    outer_strand_modulus_pa: f64,
    x_b_m: f64,
) -> Result<f64, AeolianError> {
    require_non_negative("tension (N)", tension_n)?;
    require_positive("EI_min (N·m²)", ei_min_nm2)?;
    require_positive("outer strand diameter (m)", outer_strand_diameter_m)?;
    require_positive("outer strand modulus (Pa)", outer_strand_modulus_pa)?;
    require_positive("bending amplitude distance x_b (m)", x_b_m)?;
    let u = (tension_n / ei_min_nm2).sqrt() * x_b_m;
    let g = if u < 1e-3 {
        0.5 - u / 6.0 + u * u / 24.0 - u.powi(3) / 120.0
    } else {
        ((-u).exp_m1() + u) / (u * u)
    };
    Ok(outer_strand_modulus_pa * outer_strand_diameter_m / (4.0 * x_b_m * x_b_m * g))
}

/// σ_a (zero-to-peak) from K and the bending amplitude Y_b (peak-to-peak).
pub(crate) fn bending_stress_zp_pa(ps_factor_pa_per_m: f64, y_b_pp_m: f64) -> f64 {
    ps_factor_pa_per_m * y_b_pp_m.abs()
}

/// ε_zp = σ_a/E_a (dimensionless).
pub(crate) fn strain_zp(stress_zp_pa: f64, modulus_pa: f64) -> f64 {
    stress_zp_pa / modulus_pa
}

/// ε_pp = 2 ε_zp.
pub(crate) fn strain_pp(strain_zp: f64) -> f64 {
    2.0 * strain_zp
}

/// Strain → microstrain (µε).
pub(crate) fn to_microstrain(strain: f64) -> f64 {
    strain * 1e6
}

/// Bending stress and strain at one point, both ways (docs/physics.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BendingStrain {
    pub stress_zp_pa: f64,
    pub stress_pp_pa: f64,
    pub strain_zp_ue: f64,
    pub strain_pp_ue: f64,
}

impl BendingStrain {
    /// From K, Y_b (peak-to-peak) and the outer strand modulus.
    pub fn from_bending_amplitude(
        ps_factor_pa_per_m: f64,
        y_b_pp_m: f64,
        outer_strand_modulus_pa: f64,
    ) -> Self {
        let stress_zp_pa = bending_stress_zp_pa(ps_factor_pa_per_m, y_b_pp_m);
        let zp = strain_zp(stress_zp_pa, outer_strand_modulus_pa);
        Self {
            stress_zp_pa,
            stress_pp_pa: 2.0 * stress_zp_pa,
            strain_zp_ue: to_microstrain(zp),
            strain_pp_ue: to_microstrain(strain_pp(zp)),
        }
    }

    /// Ratio of this point to `limit` (1 = at the limit).
    pub fn ratio(&self, limit: &Limit) -> f64 {
        limit.ratio(self.stress_zp_pa, self.strain_pp_ue)
    }
}

/// A bending limit; every result states which one it was judged against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// Peak-to-peak strain in µε.
    StrainPpUe(f64),
    /// Zero-to-peak stress in Pa.
    StressZpPa(f64),
}

impl Limit {
    /// The IEEE 150 µε peak-to-peak guideline, the default.
    pub fn ieee() -> Self {
        Self::StrainPpUe(IEEE_STRAIN_LIMIT_PP_UE)
    }

    /// Value / limit for the quantity this limit is expressed in. A
    /// non-positive limit is exceeded by anything (∞), 0/0 included.
    pub fn ratio(&self, stress_zp_pa: f64, strain_pp_ue: f64) -> f64 {
        let (value, limit) = match *self {
            Self::StrainPpUe(limit) => (strain_pp_ue, limit),
            Self::StressZpPa(limit) => (stress_zp_pa, limit),
        };
        if limit > 0.0 {
            value.abs() / limit
        } else {
            f64::INFINITY
        }
    }

    /// The limit as a peak-to-peak strain in µε, to read beside a clamp's
    /// strain: a stress limit σ_zp is 2·σ_zp/E_a with the outer strands'
    /// modulus E_a, as a stress becomes a strain at the clamp.
    pub fn strain_pp_ue(&self, outer_strand_modulus_pa: f64) -> f64 {
        match *self {
            Self::StrainPpUe(limit) => limit,
            Self::StressZpPa(limit) => {
                to_microstrain(strain_pp(strain_zp(limit, outer_strand_modulus_pa)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::standards::EPRI_ENDURANCE_MULTI_LAYER_ZP_PA;

    #[test]
    fn zero_tension_is_the_finite_limit() {
        let e_d = 68e9 * 3.45e-3;
        let k0 = ps_factor_pa_per_m(0.0, 28.28, 3.45e-3, 68e9, 0.089).unwrap();
        assert!((k0 - e_d / (2.0 * 0.089 * 0.089)).abs() / k0 < 1e-14);
        // The series and the closed form agree where they meet.
        let t_switch = 28.28 * (1e-3 / 0.089_f64).powi(2);
        let below = ps_factor_pa_per_m(t_switch * 0.999, 28.28, 3.45e-3, 68e9, 0.089).unwrap();
        let above = ps_factor_pa_per_m(t_switch * 1.001, 28.28, 3.45e-3, 68e9, 0.089).unwrap();
        assert!((below / above - 1.0).abs() < 1e-6);
    }

    #[test]
    fn negative_tension_is_rejected() {
        assert!(ps_factor_pa_per_m(-1.0, 28.28, 3.45e-3, 68e9, 0.089).is_err());
    }

    #[test]
    fn stress_and_strain_both_ways() {
        let s = BendingStrain::from_bending_amplitude(3.0e10, 0.2e-3, 69e9);
        assert!((s.stress_zp_pa - 6.0e6).abs() < 1e-6);
        assert!((s.stress_pp_pa - 12.0e6).abs() < 1e-6);
        assert!((s.strain_zp_ue - 6.0e6 / 69e9 * 1e6).abs() < 1e-9);
        assert!((s.strain_pp_ue - 2.0 * s.strain_zp_ue).abs() < 1e-12);
        assert!((s.ratio(&Limit::ieee()) - s.strain_pp_ue / 150.0).abs() < 1e-12);
        let epri = Limit::StressZpPa(EPRI_ENDURANCE_MULTI_LAYER_ZP_PA);
        assert!((s.ratio(&epri) - 6.0 / 8.5).abs() < 1e-12);
        assert_eq!(Limit::StressZpPa(0.0).ratio(0.0, 0.0), f64::INFINITY);
    }

    #[test]
    fn a_limit_read_as_strain_gives_the_same_ratio() {
        let s = BendingStrain::from_bending_amplitude(3.0e10, 0.2e-3, 69e9);
        for limit in [
            Limit::ieee(),
            Limit::StressZpPa(EPRI_ENDURANCE_MULTI_LAYER_ZP_PA),
        ] {
            let as_strain = s.strain_pp_ue / limit.strain_pp_ue(69e9);
            assert!((as_strain - s.ratio(&limit)).abs() < 1e-12, "{limit:?}");
        }
        assert_eq!(Limit::ieee().strain_pp_ue(69e9), 150.0);
    }
}
