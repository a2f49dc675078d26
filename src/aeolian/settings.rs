//! Everything the energy balance needs besides the span itself, in the
//! aeolian layer's own types: wind band and power curve, self-damping law,
//! Poffenberger–Swart strand data, the limit and where it applies. The input
//! layer builds it from a case; nothing here knows where it came from.

use super::life::WindClimate;
use super::self_damping::SelfDamping;
use super::strain::Limit;
use super::wind::PowerCurve;
use super::AluminiumLayers;

/// Resolved aeolian settings of one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct AeolianSettings {
    pub diameter_m: f64,
    pub strouhal: f64,
    /// Wind speeds bounding the band.
    pub speed_m_s: [f64; 2],
    pub wind: PowerCurve,
    pub self_damping: SelfDamping,
    /// Outer strand diameter d_a and modulus E_a for Poffenberger–Swart.
    pub strand_diameter_m: f64,
    pub strand_modulus_pa: f64,
    pub limit: Limit,
    pub at_suspension: bool,
    pub at_damper: bool,
    /// Wind climate for fatigue life, if given.
    pub climate: Option<WindClimate>,
    pub layers: AluminiumLayers,
    /// How the per-metre laws read a partly travelling wave's amplitude.
    pub convention: WaveConvention,
}

/// The amplitude E the per-metre wind and self-damping laws see on a partly
/// travelling wave a⁺e^{-ikx} + a⁻e^{ikx} (docs/physics.md §7a step 3). On a
/// standing wave (a⁺ = a⁻) both give the antinode amplitude Y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaveConvention {
    /// E = a⁺ + a⁻, the loop's largest |w| (the default: the higher strain
    /// where |R| < 0.5).
    #[default]
    LoopMax,
    /// E = √(2(a⁺² + a⁻²)): E² = |w|² + |w′|²/k₁², the local energy amplitude.
    Energy,
}

impl WaveConvention {
    /// E from the two wave amplitudes (zero-to-peak, m).
    pub fn amplitude_m(self, forward_m: f64, backward_m: f64) -> f64 {
        match self {
            WaveConvention::LoopMax => forward_m + backward_m,
            WaveConvention::Energy => {
                (2.0 * (forward_m * forward_m + backward_m * backward_m)).sqrt()
            }
        }
    }

    /// Name as written in cases and assumptions.
    pub fn name(self) -> &'static str {
        match self {
            WaveConvention::LoopMax => "loop_max",
            WaveConvention::Energy => "energy",
        }
    }
}

impl AeolianSettings {
    /// Frequencies bounding the band, f = St·V/D.
    pub fn band_hz(&self) -> [f64; 2] {
        [
            self.strouhal * self.speed_m_s[0] / self.diameter_m,
            self.strouhal * self.speed_m_s[1] / self.diameter_m,
        ]
    }

    /// Wind speed that sheds vortices at f.
    pub(crate) fn speed_at(&self, frequency_hz: f64) -> f64 {
        frequency_hz * self.diameter_m / self.strouhal
    }
}
