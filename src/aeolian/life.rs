//! Fatigue life from the response (docs/physics.md §8): each resonance stands for
//! the wind speeds nearer to it than to its neighbours; the hours a year the
//! wind spends there, times its frequency, give its cycles; the CIGRE Safe
//! Border Line gives the cycles to failure at its stress; Miner's sum over
//! the band gives the damage per year at every clamp location.

use super::fatigue::{life_years, miner_damage_per_year, weibull_hours_per_year, StressBin};
use super::response::{ClampId, ResonanceResult, SpanResponse};
use super::AluminiumLayers;
use serde::Serialize;

/// Hours per year of steady cross-wind at each speed.
#[derive(Debug, Clone, PartialEq)]
pub enum WindClimate {
    Weibull {
        shape: f64,
        scale_m_s: f64,
        fraction: f64,
    },
    /// (from, to, hours per year); hours spread evenly over each bin.
    Bins(Vec<(f64, f64, f64)>),
}

impl WindClimate {
    /// Hours per year with the wind speed in [v1, v2].
    pub fn hours_between(&self, v1_m_s: f64, v2_m_s: f64) -> f64 {
        match self {
            WindClimate::Weibull {
                shape,
                scale_m_s,
                fraction,
            } => {
                fraction
                    * weibull_hours_per_year(
                        v1_m_s.max(0.0),
                        v2_m_s.max(v1_m_s.max(0.0)),
                        *shape,
                        *scale_m_s,
                    )
                    .unwrap_or(0.0)
            }
            WindClimate::Bins(bins) => bins
                .iter()
                .map(|&(a, b, h)| {
                    let overlap = (b.min(v2_m_s) - a.max(v1_m_s)).max(0.0);
                    if b > a {
                        h * overlap / (b - a)
                    } else {
                        0.0
                    }
                })
                .sum(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocationLife {
    pub location: ClampId,
    pub damage_per_year: f64,
    /// None: the stresses stay under the endurance (infinite life).
    pub life_years: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FatigueSummary {
    pub curve: &'static str,
    pub locations: Vec<LocationLife>,
    /// The location with the largest damage.
    pub worst: Option<LocationLife>,
}

/// Miner's damage per year at every clamp location of the response.
pub fn fatigue_summary(
    response: &SpanResponse,
    climate: &WindClimate,
    speed_band_m_s: [f64; 2],
    layers: AluminiumLayers,
) -> FatigueSummary {
    let locations: Vec<LocationLife> = stress_bins(response, climate, speed_band_m_s)
        .into_iter()
        .map(|(location, bins)| {
            let damage_per_year = miner_damage_per_year(&bins, layers);
            LocationLife {
                location,
                damage_per_year,
                life_years: life_years(damage_per_year),
            }
        })
        .collect();
    let worst = locations
        .iter()
        .max_by(|a, b| a.damage_per_year.total_cmp(&b.damage_per_year))
        .cloned();
    FatigueSummary {
        curve: match layers {
            AluminiumLayers::Single => "CIGRE Safe Border Line, single aluminium layer",
            AluminiumLayers::Multiple => "CIGRE Safe Border Line, multi-layer",
        },
        locations,
        worst,
    }
}

/// Each clamp location's year of vibration: every resonance stands for the
/// wind speeds nearer to it than to its neighbours (the band's ends bound
/// the first and last), for the hours the climate gives them.
fn stress_bins(
    response: &SpanResponse,
    climate: &WindClimate,
    speed_band_m_s: [f64; 2],
) -> Vec<(ClampId, Vec<StressBin>)> {
    let mut points: Vec<&ResonanceResult> = response.resonances.iter().collect();
    points.sort_by(|a, b| a.wind_speed_m_s.total_cmp(&b.wind_speed_m_s));
    let mut locations: Vec<(ClampId, Vec<StressBin>)> = Vec::new();
    for (i, r) in points.iter().enumerate() {
        let lo = if i == 0 {
            speed_band_m_s[0]
        } else {
            0.5 * (points[i - 1].wind_speed_m_s + r.wind_speed_m_s)
        };
        let hi = if i + 1 == points.len() {
            speed_band_m_s[1]
        } else {
            0.5 * (r.wind_speed_m_s + points[i + 1].wind_speed_m_s)
        };
        let hours_per_year = climate.hours_between(lo, hi);
        for c in &r.clamps {
            let bin = StressBin {
                stress_zp_pa: c.stress_zp_pa,
                frequency_hz: r.frequency_hz,
                hours_per_year,
            };
            match locations.iter_mut().find(|(l, _)| *l == c.location) {
                Some((_, bins)) => bins.push(bin),
                None => locations.push((c.location, vec![bin])),
            }
        }
    }
    locations
}
