//! A damper's own dynamic behaviour: its 2×2 complex dynamic stiffness on the
//! clamp's (w, θ) by exact condensation, and the IEC 61897 / IEEE 664
//! laboratory curve (clamp shaken vertically with θ = 0), which is what
//! manufacturers publish and engineers compare.

use super::damper::{clamp_dynamic_stiffness, damper_matrices};
use super::FemError;
use crate::linalg::cancel::{never, CancelToken};
use crate::model::standards::LAB_VELOCITY_M_S;
use crate::model::Damper;
use num_complex::Complex64;
use std::f64::consts::PI;

/// One point of the laboratory impedance curve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImpedancePoint {
    pub frequency_hz: f64,
    /// Z_lab = Z_ww/(iω) in N·s/m (force over clamp velocity).
    pub impedance_ns_m: Impedance,
    /// ½ V₀² Re(Z_lab) at V₀ = 0.1 m/s.
    pub power_w_at_0_1_m_s: f64,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Impedance {
    pub magnitude: f64,
    pub phase_deg: f64,
}

/// `points` frequencies spaced geometrically from `from_hz` to `to_hz`
/// (the damper's resonances are narrow at the low end).
pub(crate) fn frequency_grid(from_hz: f64, to_hz: f64, points: usize) -> Vec<f64> {
    if points < 2 {
        return vec![from_hz];
    }
    let ratio = (to_hz / from_hz).ln() / (points - 1) as f64;
    (0..points)
        .map(|i| from_hz * (ratio * i as f64).exp())
        .collect()
}

/// The laboratory impedance of a damper at each frequency.
pub fn lab_impedance(
    damper: &Damper,
    frequencies_hz: &[f64],
    messenger_elements: usize,
) -> Result<Vec<ImpedancePoint>, FemError> {
    lab_impedance_with(damper, frequencies_hz, messenger_elements, never())
}

/// Frequencies of the sweep between two checks of the cancel token.
const CANCEL_CHECK_POINTS: usize = 64;

/// [`lab_impedance`], stopping with a cancelled error once `cancel` is set
/// (checked every [`CANCEL_CHECK_POINTS`] frequencies).
pub fn lab_impedance_with(
    damper: &Damper,
    frequencies_hz: &[f64],
    messenger_elements: usize,
    cancel: &CancelToken,
) -> Result<Vec<ImpedancePoint>, FemError> {
    // Orientation does not matter with θ = 0: Z_ww is symmetric in the arm signs.
    let matrices = damper_matrices(damper, [1.0, -1.0], messenger_elements);
    let mut points = Vec::with_capacity(frequencies_hz.len());
    for chunk in frequencies_hz.chunks(CANCEL_CHECK_POINTS) {
        if cancel.is_cancelled() {
            return Err(FemError::cancelled());
        }
        for &f in chunk {
            let omega = 2.0 * PI * f;
            let z = clamp_dynamic_stiffness(&matrices, omega)
                .ok_or(FemError::SingularDamper { frequency_hz: f })?;
            let z_lab = z[(0, 0)] / Complex64::new(0.0, omega);
            points.push(ImpedancePoint {
                frequency_hz: f,
                impedance_ns_m: Impedance {
                    magnitude: z_lab.norm(),
                    phase_deg: z_lab.arg().to_degrees(),
                },
                power_w_at_0_1_m_s: 0.5 * LAB_VELOCITY_M_S * LAB_VELOCITY_M_S * z_lab.re,
            });
        }
    }
    Ok(points)
}
