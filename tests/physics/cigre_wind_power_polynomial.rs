//! CIGRE wind power polynomial (Foti & Martinelli 2018, J. Wind Eng. Ind.
//! Aerodyn.): fnc(x) = −99.73x³ + 101.62x² + 0.1627x + 0.2256, its printed
//! check values, the hold at its peak x = 0.68 and the turbulence factor.

use stockbridge::aeolian::wind::{turbulence_factor, PowerCurve};
use stockbridge::catalogue::Catalogue;

fn laminar() -> PowerCurve {
    Catalogue::get().power_curve("cigre").unwrap()
}

/// `value` rounds to `printed` at `decimals` decimals.
fn rounds_to(value: f64, printed: f64, decimals: i32) -> bool {
    (value - printed).abs() <= 0.5 * 10f64.powi(-decimals) + 1e-12
}

#[test]
fn printed_check_values() {
    let curve = laminar();
    // Computed: 1.15834, 3.5251, 6.7275, 13.2457.
    for (x, printed, decimals) in [
        (0.1, 1.16, 2),
        (0.2, 3.53, 2),
        (0.3, 6.73, 2),
        (0.5, 13.2, 1),
    ] {
        let fnc = curve.fnc(x);
        assert!(
            rounds_to(fnc.fnc_w_s3_m5, printed, decimals),
            "fnc({x}) = {} does not print as {printed}",
            fnc.fnc_w_s3_m5
        );
        assert!(!fnc.wind_limited);
    }
}

#[test]
fn held_at_the_peak_and_flagged_beyond_it() {
    let curve = laminar();
    let at_peak = curve.fnc(0.68);
    assert!(!at_peak.wind_limited);
    // −99.73·0.68³ + 101.62·0.68² + 0.1627·0.68 + 0.2256 = 15.96702064
    assert!((at_peak.fnc_w_s3_m5 - 15.967_020_64).abs() < 1e-9);
    for x in [0.680_001, 0.8, 1.5, 10.0] {
        let beyond = curve.fnc(x);
        assert!(beyond.wind_limited, "x = {x} must be wind-limited");
        assert_eq!(beyond.fnc_w_s3_m5, at_peak.fnc_w_s3_m5);
    }
    let (d, f) = (0.03105, 20.0);
    let p = curve.power_w_m(2.0 * d, f, d);
    assert!(p.wind_limited);
    assert!((p.power_w_m - 15.967_020_64 * f.powi(3) * d.powi(4)).abs() < 1e-12);
}

#[test]
fn power_per_metre_is_f3_d4_fnc() {
    let (d, f) = (0.03105, 20.0);
    let p = laminar().power_w_m(0.2 * d, f, d);
    let hand = 8000.0 * 0.03105_f64.powi(4) * 3.5251;
    assert!((p.power_w_m / hand - 1.0).abs() < 1e-12);
}

#[test]
fn the_polynomial_feeds_power_at_zero_amplitude() {
    // Its constant term: p_w(Y → 0) = 0.2256 f³ D⁴ > 0, exposed as published.
    let (d, f) = (0.02, 15.0);
    let p = laminar().power_w_m(0.0, f, d);
    assert!((p.power_w_m - 0.2256 * 3375.0 * 1.6e-7).abs() < 1e-15);
    assert!(p.power_w_m > 0.0);
}

#[test]
fn turbulence_factor_at_the_reference_intensity() {
    assert!((turbulence_factor(0.09) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    assert_eq!(turbulence_factor(0.0), 1.0);
    let (d, f, y) = (0.02, 15.0, 0.004);
    let laminar_p = laminar().power_w_m(y, f, d).power_w_m;
    let turbulent = laminar().with_turbulence(0.09).unwrap();
    let turbulent_p = turbulent.power_w_m(y, f, d).power_w_m;
    assert!((turbulent_p / laminar_p - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-14);
    // fnc itself is the published curve, without β.
    assert_eq!(turbulent.fnc(0.2), laminar().fnc(0.2));
}

#[test]
fn unknown_curve_lists_the_known_ones() {
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": 100, "tension": {"rts_percent": 20}},
                   "wind": {"power_curve": "no-such-curve"}}"#;
    let message = stockbridge::input::load_case(case).unwrap_err().to_string();
    for id in ["cigre", "iec-61897", "rawlins-1983", "pon-1989"] {
        assert!(message.contains(id), "{message}");
    }
    assert!(laminar().with_turbulence(-0.1).is_err());
}
