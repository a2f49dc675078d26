//! IEC 61897 (1998) Annex C wind power function: fnc(r) = 10^z,
//! z = Σ aₙ (log₁₀ r)ⁿ with r = Y_pp/D (peak-to-peak). Its check values
//! (r = 0.01 → 0.00603, r = 0.10 → 0.3709) and the range this crate uses it on.

use stockbridge::aeolian::wind::{iec_61897_peak, PowerCurve, IEC_61897_R_MIN};
use stockbridge::catalogue::Catalogue;

fn iec() -> PowerCurve {
    Catalogue::get().power_curve("iec-61897").unwrap()
}

#[test]
fn check_values_at_peak_to_peak_ratio() {
    let curve = iec();
    // fnc takes Y_zp/D; r = Y_pp/D = 2·Y_zp/D.
    let at_001 = curve.fnc(0.01 / 2.0).fnc_w_s3_m5; // computed 0.0060269
    let at_010 = curve.fnc(0.10 / 2.0).fnc_w_s3_m5; // computed 0.370865
    assert!((at_001 - 0.00603).abs() <= 0.000_005, "{at_001}");
    assert!((at_010 - 0.3709).abs() <= 0.000_05, "{at_010}");
}

#[test]
fn power_uses_peak_to_peak_amplitude() {
    let (d, f) = (0.02, 25.0);
    // Y_zp = 0.05 D is r = 0.10.
    let p = iec().power_w_m(0.05 * d, f, d);
    let hand = f.powi(3) * d.powi(4) * 0.370_865;
    assert!((p.power_w_m / hand - 1.0).abs() < 1e-5);
    assert!(!p.wind_limited);
    assert_eq!(iec().power_w_m(0.0, f, d).power_w_m, 0.0);
}

#[test]
fn held_and_flagged_beyond_the_polynomial_peak() {
    let peak = iec_61897_peak();
    let (r_peak, fnc_peak) = (peak.y_pp_over_d, peak.fnc_w_s3_m5);
    // The polynomial's only maximum: r ≈ 0.5333, fnc ≈ 4.8296.
    assert!((r_peak - 0.5333).abs() < 1e-4, "{r_peak}");
    assert!((fnc_peak - 4.8296).abs() < 1e-3, "{fnc_peak}");
    let curve = iec();
    let at = curve.fnc(r_peak / 2.0);
    assert!(!at.wind_limited);
    for r in [0.6, 1.0, 2.0] {
        let beyond = curve.fnc(r / 2.0);
        assert!(beyond.wind_limited);
        assert_eq!(beyond.fnc_w_s3_m5, fnc_peak);
    }
}

#[test]
fn continued_by_its_tangent_below_r_min() {
    let curve = iec();
    let at_min = curve.fnc(IEC_61897_R_MIN / 2.0).fnc_w_s3_m5;
    // dz/dlog10(r) at r = 0.01: Σ n aₙ (−2)^(n−1) = 1.65374.
    let slope = 1.65374;
    let below = curve.fnc(0.001 / 2.0);
    assert!(!below.wind_limited);
    let hand = at_min * 0.1_f64.powf(slope);
    assert!((below.fnc_w_s3_m5 / hand - 1.0).abs() < 1e-5);
}
