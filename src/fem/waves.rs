//! Free waves of the tensioned beam: the dispersion relation EI k⁴ + T k² = m ω²
//! (docs/physics.md §2). Used to size the mesh (loop length at the top frequency)
//! and by the end models' exact semi-infinite terminations.

/// Propagating and evanescent wavenumbers (k₁, k₂) in rad/m at ω.
/// Written without cancellation: k₁² = 2mω² / (T + √(T² + 4EImω²)).
pub fn wavenumbers(tension_n: f64, ei_nm2: f64, mass_kg_m: f64, omega_rad_s: f64) -> (f64, f64) {
    let root =
        (tension_n * tension_n + 4.0 * ei_nm2 * mass_kg_m * omega_rad_s * omega_rad_s).sqrt();
    let k1_sq = 2.0 * mass_kg_m * omega_rad_s * omega_rad_s / (tension_n + root);
    let k2_sq = (tension_n + root) / (2.0 * ei_nm2);
    (k1_sq.sqrt(), k2_sq.sqrt())
}

/// Loop length λ/2 = π/k₁ at frequency f.
pub(crate) fn loop_length_m(tension_n: f64, ei_nm2: f64, mass_kg_m: f64, frequency_hz: f64) -> f64 {
    let (k1, _) = wavenumbers(
        tension_n,
        ei_nm2,
        mass_kg_m,
        2.0 * std::f64::consts::PI * frequency_hz,
    );
    std::f64::consts::PI / k1
}

/// Natural frequency of mode n of a pinned–pinned tensioned beam (thesis eq. 3.14).
pub fn pinned_frequency_hz(
    n: usize,
    length_m: f64,
    tension_n: f64,
    ei_nm2: f64,
    mass_kg_m: f64,
) -> f64 {
    let kn = n as f64 * std::f64::consts::PI / length_m;
    let omega = kn * (tension_n / mass_kg_m + kn * kn * ei_nm2 / mass_kg_m).sqrt();
    omega / (2.0 * std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both roots satisfy the dispersion relation EI k⁴ ∓ … : k₁ propagating, k₂ evanescent.
    #[test]
    fn wavenumbers_satisfy_dispersion_relation() {
        let (t, ei, m) = (17280.0, 16.0, 0.987);
        for f in [0.1, 9.0, 60.0, 200.0] {
            let w = 2.0 * std::f64::consts::PI * f;
            let (k1, k2) = wavenumbers(t, ei, m, w);
            let r1 = ei * k1.powi(4) + t * k1 * k1 - m * w * w;
            let r2 = ei * k2.powi(4) - t * k2 * k2 - m * w * w;
            // Residuals against the size of the terms that cancel in them.
            let s1 = ei * k1.powi(4) + t * k1 * k1 + m * w * w;
            let s2 = ei * k2.powi(4) + t * k2 * k2 + m * w * w;
            assert!(r1.abs() < 1e-12 * s1, "{f}: {r1}");
            assert!(r2.abs() < 1e-12 * s2, "{f}: {r2}");
        }
    }

    #[test]
    fn taut_string_limit_of_loop_length() {
        // EI → 0: λ/2 = √(T/m)/(2f).
        let l = loop_length_m(17280.0, 1e-9, 0.987, 20.0);
        let string = (17280.0f64 / 0.987).sqrt() / 40.0;
        assert!((l - string).abs() < 1e-9 * string);
    }
}
