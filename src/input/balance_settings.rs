//! The energy balance's settings resolved from a case: wind band and power
//! curve, self-damping law, Poffenberger–Swart strand data, the limit and
//! where it applies, the wind climate. Missing conductor data the physics
//! cannot do without is a field error here (a modes-only case does not need
//! it, so [`super::resolve_case`] does not ask for it).

use super::case::WindDistribution;
use super::resolve::ResolvedCase;
use super::resolver::Resolver;
use super::settings::{LimitKind, SelfDampingInput};
use crate::aeolian::life::WindClimate;
use crate::aeolian::self_damping::{FotiMartinelli, PowerLaw, SelfDamping};
use crate::aeolian::settings::AeolianSettings;
use crate::aeolian::strain::Limit;
use crate::aeolian::AluminiumLayers;
use crate::model::standards::ALUMINIUM_MODULUS_PA;

/// The settings of a resolved case, or the fields the physics lacks.
pub(crate) fn aeolian_settings(case: &ResolvedCase, p: &mut Resolver) -> Option<AeolianSettings> {
    let c = &case.conductor;
    if c.diameter_m.is_none() {
        p.push(
            "conductor.diameter_m",
            "the aeolian response needs the conductor diameter (Strouhal frequency and wind power)",
        );
    }
    if c.outer_strand_diameter_m.is_none() {
        p.push(
            "conductor.outer_strand_diameter_m",
            "the bending strain (Poffenberger–Swart) needs the outer strand diameter",
        );
    }
    let strand_modulus_pa = c.outer_strand_modulus_pa.unwrap_or_else(|| {
        p.assume(format!(
            "conductor.outer_strand_modulus_pa: not given, aluminium {:.0} GPa assumed",
            ALUMINIUM_MODULUS_PA / 1e9
        ));
        ALUMINIUM_MODULUS_PA
    });
    let self_damping = self_damping_law(&case.self_damping, c.mass_kg_m, "self_damping", p);
    let climate = case.wind.distribution.as_ref().map(wind_climate);
    let layers = aluminium_layers(c.aluminium_layers, climate.is_some(), p);
    Some(AeolianSettings {
        diameter_m: c.diameter_m?,
        strouhal: case.wind.strouhal,
        speed_m_s: case.wind.speed_m_s,
        wind: case.wind.power_curve.clone(),
        self_damping: self_damping?,
        strand_diameter_m: c.outer_strand_diameter_m?,
        strand_modulus_pa,
        limit: limit(case.limit.kind),
        at_suspension: case.limit.at_suspension,
        at_damper: case.limit.at_damper,
        climate,
        layers,
        convention: case.wind.convention,
    })
}

/// The limit as the strain model applies it (EPRI's endurance is a stress).
fn limit(kind: LimitKind) -> Limit {
    match kind {
        LimitKind::StrainPpUe(v) => Limit::StrainPpUe(v),
        LimitKind::StressZpPa(v) => Limit::StressZpPa(v),
        LimitKind::EpriEndurance { stress_zp_pa, .. } => Limit::StressZpPa(stress_zp_pa),
    }
}

fn wind_climate(d: &WindDistribution) -> WindClimate {
    match d {
        WindDistribution::Weibull {
            shape,
            scale_m_s,
            fraction,
        } => WindClimate::Weibull {
            shape: *shape,
            scale_m_s: *scale_m_s,
            fraction: fraction.unwrap_or(1.0),
        },
        WindDistribution::Bins(bins) => WindClimate::Bins(
            bins.iter()
                .map(|b| (b.from_m_s, b.to_m_s, b.hours_per_year))
                .collect(),
        ),
    }
}

/// The Safe Border Line class: single layer only when the record says so.
fn aluminium_layers(given: Option<u32>, for_fatigue: bool, p: &mut Resolver) -> AluminiumLayers {
    match given {
        Some(1) => AluminiumLayers::Single,
        Some(_) => AluminiumLayers::Multiple,
        None => {
            if for_fatigue {
                p.assume(
                    "conductor.aluminium_layers: not given, multi-layer assumed for fatigue (the lower Safe Border Line)",
                );
            }
            AluminiumLayers::Multiple
        }
    }
}

/// The self-damping law of a resolved choice; a problem is recorded at `path`.
pub(crate) fn self_damping_law(
    law: &SelfDampingInput,
    mass_kg_m: f64,
    path: &str,
    p: &mut Resolver,
) -> Option<SelfDamping> {
    match law {
        SelfDampingInput::PowerLaw { k, l, m, n, .. } => match k {
            Some(k) => Some(SelfDamping::PowerLaw(PowerLaw {
                k: *k,
                l: *l,
                m: *m,
                n: *n,
            })),
            None => {
                p.push(
                    format!("{path}.k"),
                    "k cannot be defaulted (D/√(m·RTS)) without the conductor's diameter and RTS: give k",
                );
                None
            }
        },
        SelfDampingInput::FotiMartinelli2018 {
            ei_max_nm2,
            slip_curvature_alpha_per_m,
            rts_n,
        } => FotiMartinelli::new(mass_kg_m, *ei_max_nm2, *slip_curvature_alpha_per_m, *rts_n)
            .map(SelfDamping::FotiMartinelli)
            .map_err(|e| p.push(format!("{path}.law"), e.to_string()))
            .ok(),
    }
}
