//! CIGRE Safe Border Line (σ_a zero-to-peak in MPa, N cycles): single layer
//! 730 N^−0.2 to 2·10⁷ then 430 N^−0.17; multi-layer 450 N^−0.2 to 1.56·10⁷
//! then 263 N^−0.17. Continuity at the knee and a hand-computed Miner sum.

use stockbridge::aeolian::fatigue::{
    cycles_to_failure, miner_damage_per_year, sbl_stress_zp_pa, weibull_hours_per_year,
    SafeBorderLine, StressBin,
};
use stockbridge::aeolian::AluminiumLayers;

#[test]
fn branches_meet_at_the_knee_within_the_rounding_of_the_constants() {
    // Single: 730·(2e7)^−0.2 = 25.2998 MPa, 430·(2e7)^−0.17 = 24.6771 MPa (2.46 % apart).
    // Multi: 450·(1.56e7)^−0.2 = 16.3903 MPa, 263·(1.56e7)^−0.17 = 15.7443 MPa (3.94 %).
    // The exponent 0.17 is printed to two decimals: ±0.005 moves the lower
    // branch by a factor e^(±0.005 ln N) = ±8.4 % (single) / ±8.3 % (multi)
    // at the knee, so the step is inside the rounding of the published constants
    // (the unrounded branches would cross at N = 4.6e7 and 6.0e7).
    for (layers, upper_mpa, lower_mpa) in [
        (AluminiumLayers::Single, 25.2998, 24.6771),
        (AluminiumLayers::Multiple, 16.3903, 15.7443),
    ] {
        let curve = SafeBorderLine::cigre(layers);
        let upper = curve.knee_stress_upper_pa() * 1e-6;
        let lower = curve.knee_stress_lower_pa() * 1e-6;
        assert!((upper - upper_mpa).abs() < 1e-4, "{layers:?}: {upper}");
        assert!((lower - lower_mpa).abs() < 1e-4, "{layers:?}: {lower}");
        let step = (upper - lower) / upper;
        let exponent_rounding = 0.005 * curve.knee_cycles.ln();
        assert!(
            step > 0.0 && step < exponent_rounding,
            "{layers:?}: step {step}"
        );
        // The curve is the upper branch up to the knee, the lower one after.
        let at_knee = sbl_stress_zp_pa(curve.knee_cycles, layers) * 1e-6;
        assert!((at_knee - upper_mpa).abs() < 1e-4);
        let after = sbl_stress_zp_pa(curve.knee_cycles * 1.000_001, layers) * 1e-6;
        assert!((after - lower_mpa).abs() < 1e-4);
    }
}

#[test]
fn cycles_to_failure_inverts_the_curve() {
    for layers in [AluminiumLayers::Single, AluminiumLayers::Multiple] {
        for n in [1e5, 1e6, 1e7, 1e8, 1e9] {
            let s = sbl_stress_zp_pa(n, layers);
            let back = cycles_to_failure(s, layers).unwrap();
            assert!((back / n - 1.0).abs() < 1e-9, "{layers:?} N = {n}: {back}");
        }
    }
    assert_eq!(cycles_to_failure(0.0, AluminiumLayers::Multiple), None);
    // Inside the knee step the conductor fails at the knee.
    let inside = 0.5 * (25.2998e6 + 24.6771e6);
    assert_eq!(
        cycles_to_failure(inside, AluminiumLayers::Single),
        Some(2e7)
    );
}

#[test]
fn miner_sum_of_two_bins_by_hand() {
    // Single layer. Bin 1: 30 MPa, 20 Hz, 10 h/yr → n = 720 000,
    // N = (730/30)^5 = 8.531159e6 (upper branch, above the knee stress).
    // Bin 2: 10 MPa, 30 Hz, 500 h/yr → n = 5.4e7,
    // N = (430/10)^(1/0.17) = 4.061047e9 (lower branch).
    // D = 0.0843975 + 0.0132971 = 0.0976936 per year.
    let bins = [
        StressBin {
            stress_zp_pa: 30e6,
            frequency_hz: 20.0,
            hours_per_year: 10.0,
        },
        StressBin {
            stress_zp_pa: 10e6,
            frequency_hz: 30.0,
            hours_per_year: 500.0,
        },
    ];
    let n1 = (730.0_f64 / 30.0).powi(5);
    let n2 = 43.0_f64.powf(1.0 / 0.17);
    let hand = 720_000.0 / n1 + 5.4e7 / n2;
    let damage = miner_damage_per_year(&bins, AluminiumLayers::Single);
    assert!((damage / hand - 1.0).abs() < 1e-12);
    assert!((damage - 0.097_693_571).abs() < 1e-8, "{damage}");
    // A bin with no stress does no damage.
    let silent = [StressBin {
        stress_zp_pa: 0.0,
        frequency_hz: 30.0,
        hours_per_year: 8766.0,
    }];
    assert_eq!(miner_damage_per_year(&silent, AluminiumLayers::Single), 0.0);
}

#[test]
fn weibull_hours_feed_the_miner_sum() {
    // Rayleigh wind, c = 5 m/s: the [1, 7] m/s band lasts
    // 8766·(e^−0.04 − e^−1.96) = 7187.52 h/yr. At 12 MPa and 20 Hz on a
    // multi-layer conductor (lower branch, N = (263/12)^(1/0.17) = 7.71e7)
    // that is 20·3600·7187.52/N = 6.71 of damage per year.
    let hours = weibull_hours_per_year(1.0, 7.0, 2.0, 5.0).unwrap();
    assert!((hours - 8766.0 * ((-0.04_f64).exp() - (-1.96_f64).exp())).abs() < 1e-9);
    assert!((hours - 7187.515).abs() < 1e-3, "{hours}");
    let bin = StressBin {
        stress_zp_pa: 12e6,
        frequency_hz: 20.0,
        hours_per_year: hours,
    };
    let n = (263.0_f64 / 12.0).powf(1.0 / 0.17);
    let damage = miner_damage_per_year(&[bin], AluminiumLayers::Multiple);
    assert!((damage / (72_000.0 * hours / n) - 1.0).abs() < 1e-12);
}
