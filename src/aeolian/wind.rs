//! Wind power input: how much power per metre the vortex street feeds into a
//! standing wave of antinode amplitude Y (zero-to-peak) at frequency f, and the
//! Strouhal law that ties f to the wind speed. p_w = β f³ D⁴ fnc(Y/D)
//! (docs/physics.md §5), with the CIGRE polynomial, IEC 61897 Annex C and EPRI curves.

use std::sync::OnceLock;

use serde::Serialize;

use super::{require_non_negative, AeolianError};
use crate::model::standards::TURBULENCE_REFERENCE;

/// CIGRE polynomial fnc(x), x = Y_zp/D, highest power first (Foti & Martinelli 2018).
pub(crate) const CIGRE_COEFFICIENTS_HIGH_TO_LOW: [f64; 4] = [-99.73, 101.62, 0.1627, 0.2256];

/// Upper end of the CIGRE polynomial (its peak); beyond it fnc is held.
pub(crate) const CIGRE_Y_OVER_D_ZP_MAX: f64 = 0.68;

/// IEC 61897 (1998) Annex C: z = Σ aₙ (log₁₀ r)ⁿ, fnc = 10^z, r = Y_pp/D.
pub(crate) const IEC_61897_COEFFICIENTS: [f64; 9] = [
    -0.491949, -11.8029, -43.5532, -78.5876, -86.1199, -58.1808, -23.6082, -5.26705, -0.495885,
];

/// Lowest r = Y_pp/D at which the IEC 61897 polynomial is used as published
/// (its lower check point). Below it the polynomial bends down unphysically
/// (local log–log slope 16 at r = 0.002, fnc ≈ 1.5e-18 at r = 0.001), so the
/// curve is continued by its log–log tangent at this point.
pub const IEC_61897_R_MIN: f64 = 0.01;

/// Vortex-shedding frequency of a cylinder of diameter D in a wind of speed V:
/// f = St·V/D. D and St must be positive (the resolved model guarantees D).
pub fn frequency_hz(speed_m_s: f64, strouhal: f64, diameter_m: f64) -> f64 {
    strouhal * speed_m_s / diameter_m
}

/// Inverse of [`frequency_hz`]: the wind speed V = f·D/St that sheds at f.
pub fn speed_m_s(frequency_hz: f64, strouhal: f64, diameter_m: f64) -> f64 {
    frequency_hz * diameter_m / strouhal
}

/// Turbulence reduction of the wind power, β = (1 + (I_v/0.09)²)^(−1/2);
/// β = 1 in laminar flow (I_v = 0).
pub fn turbulence_factor(turbulence_intensity: f64) -> f64 {
    let ratio = turbulence_intensity / TURBULENCE_REFERENCE;
    1.0 / (1.0 + ratio * ratio).sqrt()
}

/// Reduced wind power fnc = p_w/(f³D⁴) at one amplitude, in W·s³/m⁵.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fnc {
    pub fnc_w_s3_m5: f64,
    /// The amplitude lies beyond the curve's upper end; the value is held there.
    pub wind_limited: bool,
}

/// Wind power per unit length at one amplitude and frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindPower {
    pub power_w_m: f64,
    /// The amplitude lies beyond the curve's upper end (see [`Fnc`]).
    pub wind_limited: bool,
}

/// A wind power curve, with the turbulence intensity that scales it.
///
/// β applies to every curve (a choice, docs/physics.md §5: its source states
/// β with the CIGRE form only). The curves describe smooth flow and β models how turbulence
/// degrades lock-in, whichever smooth-flow curve is used. With I_v = 0 (the
/// default) every curve is exactly as published.
#[derive(Debug, Clone, PartialEq)]
pub enum PowerCurve {
    /// CIGRE polynomial (Foti & Martinelli 2018), id `cigre`.
    ///
    /// Its constant term means fnc(0) = 0.2256 > 0: this curve feeds power
    /// into a conductor at rest (p_w → 0.2256 β f³D⁴ as Y → 0), so an energy
    /// balance against laws that vanish at Y = 0 always finds a root. This is
    /// the published polynomial, left unaltered on purpose.
    Cigre { turbulence_intensity: f64 },
    /// IEC 61897 (1998) Annex C, id `iec-61897`; evaluated at r = Y_pp/D = 2Y/D.
    /// Used as published on 0.01 ≤ r ≤ r_peak ≈ 0.533 (the polynomial's only
    /// maximum, fnc ≈ 4.83); held at the peak and flagged beyond it; continued by
    /// its log–log tangent at r = 0.01 below (see [`IEC_61897_R_MIN`]).
    Iec61897 { turbulence_intensity: f64 },
    /// Measured points (Y_zp/D, fnc), interpolated log–log. Below the first
    /// point the first segment's power law is extended toward zero (p_w → 0 as
    /// Y → 0); past the last point the last value is held and flagged: no
    /// extrapolation beyond the data (docs/physics.md §5).
    Tabulated {
        id: String,
        y_over_d: Vec<f64>,
        fnc: Vec<f64>,
        turbulence_intensity: f64,
    },
}

impl PowerCurve {
    /// A user-supplied tabulated curve: at least two points, Y_zp/D strictly
    /// increasing and positive, fnc positive (log–log interpolation needs it).
    pub fn tabulated(
        id: &str,
        y_over_d: Vec<f64>,
        fnc: Vec<f64>,
        turbulence_intensity: f64,
    ) -> Result<Self, AeolianError> {
        require_non_negative("turbulence intensity", turbulence_intensity)?;
        let invalid = |reason: &str| AeolianError::InvalidTable {
            id: id.to_string(),
            reason: reason.to_string(),
        };
        if y_over_d.len() != fnc.len() {
            return Err(invalid("y_over_d and fnc differ in length"));
        }
        if y_over_d.len() < 2 {
            return Err(invalid("fewer than two points"));
        }
        if !y_over_d
            .iter()
            .chain(&fnc)
            .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err(invalid("every value must be finite and > 0"));
        }
        if y_over_d.windows(2).any(|w| w[1] <= w[0]) {
            return Err(invalid("y_over_d must be strictly increasing"));
        }
        Ok(Self::Tabulated {
            id: id.to_string(),
            y_over_d,
            fnc,
            turbulence_intensity,
        })
    }

    pub fn id(&self) -> &str {
        match self {
            Self::Cigre { .. } => "cigre",
            Self::Iec61897 { .. } => "iec-61897",
            Self::Tabulated { id, .. } => id,
        }
    }

    pub fn turbulence_intensity(&self) -> f64 {
        match self {
            Self::Cigre {
                turbulence_intensity,
            }
            | Self::Iec61897 {
                turbulence_intensity,
            }
            | Self::Tabulated {
                turbulence_intensity,
                ..
            } => *turbulence_intensity,
        }
    }

    /// The same curve at another turbulence intensity (a scenario's).
    pub fn with_turbulence(&self, turbulence_intensity: f64) -> Result<Self, AeolianError> {
        require_non_negative("turbulence intensity", turbulence_intensity)?;
        let mut curve = self.clone();
        match &mut curve {
            Self::Cigre {
                turbulence_intensity: t,
            }
            | Self::Iec61897 {
                turbulence_intensity: t,
            }
            | Self::Tabulated {
                turbulence_intensity: t,
                ..
            } => *t = turbulence_intensity,
        }
        Ok(curve)
    }

    /// The published reduced power fnc at Y_zp/D, without the turbulence factor.
    /// A negative amplitude is read as its magnitude; NaN propagates.
    pub fn fnc(&self, y_over_d_zp: f64) -> Fnc {
        let x = y_over_d_zp.abs();
        if x.is_nan() {
            return Fnc {
                fnc_w_s3_m5: f64::NAN,
                wind_limited: false,
            };
        }
        match self {
            Self::Cigre { .. } => cigre_fnc(x),
            Self::Iec61897 { .. } => iec_fnc(2.0 * x),
            Self::Tabulated { y_over_d, fnc, .. } => tabulated_fnc(y_over_d, fnc, x),
        }
    }

    /// p_w = β f³ D⁴ fnc(Y/D) in W/m for antinode amplitude Y (zero-to-peak).
    /// A non-positive diameter carries no wind power (returns 0).
    pub fn power_w_m(&self, y_zp_m: f64, frequency_hz: f64, diameter_m: f64) -> WindPower {
        if diameter_m.is_nan() || diameter_m <= 0.0 {
            return WindPower {
                power_w_m: 0.0,
                wind_limited: false,
            };
        }
        let reduced = self.fnc(y_zp_m / diameter_m);
        let beta = turbulence_factor(self.turbulence_intensity());
        WindPower {
            power_w_m: beta * frequency_hz.powi(3) * diameter_m.powi(4) * reduced.fnc_w_s3_m5,
            wind_limited: reduced.wind_limited,
        }
    }
}

fn cigre_poly(x: f64) -> f64 {
    CIGRE_COEFFICIENTS_HIGH_TO_LOW
        .iter()
        .fold(0.0, |acc, c| acc * x + c)
}

fn cigre_fnc(x: f64) -> Fnc {
    if x > CIGRE_Y_OVER_D_ZP_MAX {
        Fnc {
            fnc_w_s3_m5: cigre_poly(CIGRE_Y_OVER_D_ZP_MAX),
            wind_limited: true,
        }
    } else {
        Fnc {
            fnc_w_s3_m5: cigre_poly(x),
            wind_limited: false,
        }
    }
}

/// z(log₁₀ r) of IEC 61897 Annex C.
fn iec_z(log_r: f64) -> f64 {
    IEC_61897_COEFFICIENTS
        .iter()
        .rev()
        .fold(0.0, |acc, a| acc * log_r + a)
}

/// dz/d(log₁₀ r): the local log–log slope of fnc.
fn iec_slope(log_r: f64) -> f64 {
    IEC_61897_COEFFICIENTS
        .iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(0.0, |acc, (n, a)| acc * log_r + n as f64 * a)
}

/// Fixed points of the IEC curve, computed once from the coefficients.
struct IecShape {
    r_peak: f64,
    fnc_peak: f64,
    fnc_at_r_min: f64,
    slope_at_r_min: f64,
}

fn iec_shape() -> &'static IecShape {
    static SHAPE: OnceLock<IecShape> = OnceLock::new();
    SHAPE.get_or_init(|| {
        // The slope is positive at r = 0.1 and negative at r = 1: bisect its zero.
        let (mut lo, mut hi) = (-1.0_f64, 0.0_f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if iec_slope(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let log_peak = 0.5 * (lo + hi);
        let log_min = IEC_61897_R_MIN.log10();
        IecShape {
            r_peak: 10f64.powf(log_peak),
            fnc_peak: 10f64.powf(iec_z(log_peak)),
            fnc_at_r_min: 10f64.powf(iec_z(log_min)),
            slope_at_r_min: iec_slope(log_min),
        }
    })
}

/// The maximum of a wind power curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePeak {
    pub y_pp_over_d: f64,
    pub fnc_w_s3_m5: f64,
}

/// Upper end of the IEC 61897 curve: its maximum, r = Y_pp/D ≈ 0.5333.
pub fn iec_61897_peak() -> CurvePeak {
    let shape = iec_shape();
    CurvePeak {
        y_pp_over_d: shape.r_peak,
        fnc_w_s3_m5: shape.fnc_peak,
    }
}

fn iec_fnc(r: f64) -> Fnc {
    let shape = iec_shape();
    let fnc_w_s3_m5 = if r == 0.0 {
        0.0
    } else if r < IEC_61897_R_MIN {
        shape.fnc_at_r_min * (r / IEC_61897_R_MIN).powf(shape.slope_at_r_min)
    } else if r <= shape.r_peak {
        10f64.powf(iec_z(r.log10()))
    } else {
        return Fnc {
            fnc_w_s3_m5: shape.fnc_peak,
            wind_limited: true,
        };
    };
    Fnc {
        fnc_w_s3_m5,
        wind_limited: false,
    }
}

fn log_log(x0: f64, f0: f64, x1: f64, f1: f64, x: f64) -> f64 {
    let slope = (f1 / f0).ln() / (x1 / x0).ln();
    f0 * (x / x0).powf(slope)
}

fn tabulated_fnc(xs: &[f64], fs: &[f64], x: f64) -> Fnc {
    let n = xs.len().min(fs.len());
    let (xs, fs) = (&xs[..n], &fs[..n]);
    let (Some(&x_last), Some(&f_last)) = (xs.last(), fs.last()) else {
        return Fnc {
            fnc_w_s3_m5: 0.0,
            wind_limited: false,
        };
    };
    let within = |fnc_w_s3_m5| Fnc {
        fnc_w_s3_m5,
        wind_limited: false,
    };
    if x > x_last {
        return Fnc {
            fnc_w_s3_m5: f_last,
            wind_limited: true,
        };
    }
    if x == 0.0 {
        return within(0.0);
    }
    if n == 1 {
        return within(f_last * x / x_last);
    }
    if x < xs[0] {
        return within(log_log(xs[0], fs[0], xs[1], fs[1], x));
    }
    for i in 0..n - 1 {
        if x < xs[i + 1] {
            return within(log_log(xs[i], fs[i], xs[i + 1], fs[i + 1], x));
        }
    }
    within(f_last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::standards::DEFAULT_STROUHAL;

    #[test]
    fn iec_peak_is_a_maximum_and_the_extension_is_continuous() {
        let CurvePeak {
            y_pp_over_d: r_peak,
            fnc_w_s3_m5: fnc_peak,
        } = iec_61897_peak();
        assert!((r_peak - 0.5333).abs() < 1e-3, "r_peak = {r_peak}");
        assert!(iec_slope(r_peak.log10()).abs() < 1e-9);
        let curve = PowerCurve::Iec61897 {
            turbulence_intensity: 0.0,
        };
        let below = curve.fnc(0.5 * IEC_61897_R_MIN * (1.0 - 1e-12)).fnc_w_s3_m5;
        let at = curve.fnc(0.5 * IEC_61897_R_MIN).fnc_w_s3_m5;
        assert!((below / at - 1.0).abs() < 1e-9);
        let beyond = curve.fnc(0.5 * r_peak * 1.5);
        assert!(beyond.wind_limited && beyond.fnc_w_s3_m5 == fnc_peak);
    }

    #[test]
    fn strouhal_round_trip() {
        let f = frequency_hz(3.0, DEFAULT_STROUHAL, 0.03105);
        assert!((f - 0.185 * 3.0 / 0.03105).abs() < 1e-12);
        assert!((speed_m_s(f, DEFAULT_STROUHAL, 0.03105) - 3.0).abs() < 1e-12);
    }
}
