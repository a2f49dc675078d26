//! Poffenberger–Swart factor K for Aster 570 (docs/physics.md §8 check vector:
//! m 1.571 kg/m, D 31.05 mm, RTS 185.3 kN, EI_min 28.28 N·m², d_a 3.45 mm,
//! E_a 68 GPa): K = 31.13, 33.98, 36.54 MPa/mm at 15, 20, 25 % RTS.

use stockbridge::aeolian::strain::{ps_factor_pa_per_m, BendingStrain, Limit};
use stockbridge::model::standards::BENDING_POINT_M;

const RTS_N: f64 = 185.3e3;

fn k_mpa_per_mm(rts_fraction: f64) -> f64 {
    let k =
        ps_factor_pa_per_m(rts_fraction * RTS_N, 28.28, 3.45e-3, 68e9, BENDING_POINT_M).unwrap();
    k * 1e-9 // Pa/m → MPa/mm
}

#[test]
fn published_factors_to_four_digits() {
    // Computed: 31.1321, 33.9826, 36.5384 MPa/mm.
    for (fraction, published) in [(0.15, 31.13), (0.20, 33.98), (0.25, 36.54)] {
        let k = k_mpa_per_mm(fraction);
        assert!(
            (k - published).abs() <= 0.005,
            "{} % RTS: K = {k} MPa/mm, published {published}",
            fraction * 100.0
        );
    }
}

#[test]
fn stress_and_strain_from_a_bending_amplitude() {
    // 20 % RTS, Y_b = 0.25 mm peak-to-peak: σ_a = 33.9826·0.25 = 8.4956 MPa (zp),
    // ε_zp = 8.4956e6/68e9 = 124.94 µε, ε_pp = 249.88 µε.
    let k = ps_factor_pa_per_m(0.2 * RTS_N, 28.28, 3.45e-3, 68e9, 0.089).unwrap();
    let s = BendingStrain::from_bending_amplitude(k, 0.25e-3, 68e9);
    assert!(
        (s.stress_zp_pa - 8.495_64e6).abs() < 50.0,
        "{}",
        s.stress_zp_pa
    );
    assert!((s.strain_zp_ue - 124.936).abs() < 1e-3);
    assert!((s.strain_pp_ue - 249.872).abs() < 2e-3);
    assert!((s.ratio(&Limit::ieee()) - 249.872 / 150.0).abs() < 1e-4);
}
