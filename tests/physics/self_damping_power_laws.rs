//! Conductor self-damping laws of `data/self_damping_laws.json` (EPRI 2009 /
//! CIGRE exponents; k = D_mm/√(m·RTS_kN) by default) and the Foti & Martinelli
//! (2018) micro/gross-slip model, against hand calculations.

use std::f64::consts::PI;

use stockbridge::aeolian::self_damping::{
    default_k, ExponentOverrides, FotiMartinelli, PowerLaw, SelfDamping, SelfDampingPreset,
};
use stockbridge::aeolian::AeolianError;
use stockbridge::catalogue::Catalogue;

/// A preset of `data/self_damping_laws.json`, as the catalogue gives it.
fn preset(id: &str) -> &'static SelfDampingPreset {
    Catalogue::get().self_damping_preset(id).unwrap()
}

#[test]
fn ranges_resolve_to_their_midpoints() {
    let tompkins =
        PowerLaw::from_preset(preset("tompkins-1956"), 1.0, ExponentOverrides::default()).unwrap();
    assert!((tompkins.l - 2.45).abs() < 1e-12);
    assert!((tompkins.m - 5.5).abs() < 1e-12);
    assert!((tompkins.n - 1.9).abs() < 1e-12);
    let claren = PowerLaw::from_preset(
        preset("claren-diana-1969"),
        1.0,
        ExponentOverrides::default(),
    )
    .unwrap();
    assert_eq!((claren.l, claren.m), (2.0, 4.0));
    assert!((claren.n - 2.25).abs() < 1e-12);
}

#[test]
fn an_unpublished_exponent_must_be_given() {
    let err = PowerLaw::from_preset(preset("tavano-1988"), 1.0, ExponentOverrides::default())
        .unwrap_err();
    assert_eq!(
        err,
        AeolianError::MissingExponent {
            law: "tavano-1988".into(),
            exponent: "n"
        }
    );
    assert!(err.to_string().contains("`n`"));
    let given = ExponentOverrides {
        n: Some(2.0),
        ..Default::default()
    };
    let tavano = PowerLaw::from_preset(preset("tavano-1988"), 1.0, given).unwrap();
    assert!((tavano.l - 2.1).abs() < 1e-12);
    assert!((tavano.m - 4.0).abs() < 1e-12);
    assert_eq!(tavano.n, 2.0);
    let case = r#"{"conductor": "acsr-240-40", "span": {"length_m": 100, "tension": {"rts_percent": 20}},
                   "self_damping": {"law": "no-such-law"}}"#;
    let message = stockbridge::input::load_case(case).unwrap_err().to_string();
    assert!(message.contains("noiseux-1991") && message.contains("polimi-2000"));
}

#[test]
fn default_k_for_acsr_240_40() {
    // D 21.9 mm, m 0.987 kg/m, RTS 86.4 kN: 21.9/√(0.987·86.4) = 21.9/9.23459 = 2.371530
    let k = default_k(0.0219, 0.987, 86_400.0).unwrap();
    assert!((k - 2.371_530_24).abs() < 1e-8, "{k}");
    assert!(default_k(0.0219, 0.0, 86_400.0).is_err());
}

#[test]
fn power_law_against_a_hand_calculation() {
    // Noiseux 1991 (l 2.44, m 5.63, n 2.76), default k of ACSR 240/40,
    // Y = 5 mm, f = 20 Hz, T = 25 kN:
    // ln p = ln 2.37153 + 2.44 ln 0.005 + 5.63 ln 20 − 2.76 ln 25 → p = 0.0168655 W/m.
    let k = default_k(0.0219, 0.987, 86_400.0).unwrap();
    let law =
        PowerLaw::from_preset(preset("noiseux-1991"), k, ExponentOverrides::default()).unwrap();
    let p = SelfDamping::PowerLaw(law).power_w_m(0.005, 20.0, 25e3);
    assert!((p / 0.016_865_527_5 - 1.0).abs() < 1e-8, "{p}");
}

fn aster_like() -> FotiMartinelli {
    // m 1.571 kg/m, EI_max 1500 N·m², α 0.05 1/m, RTS 185.3 kN.
    FotiMartinelli::new(1.571, 1500.0, 0.05, 185.3e3).unwrap()
}

#[test]
fn foti_martinelli_below_slip_everywhere() {
    // T = 20 % RTS = 37 060 N, f = 10 Hz: χ₀ = 0.05·0.2 = 0.01 1/m,
    // λ = √(37060/1.571)/10 = 15.35906 m; Y = 10 mm gives
    // λ²χ₀/(4π²Y) = 5.975 ≥ 1, so k = 1/4 and
    // G1 = 1/3 − 0.375 cos(π/2) + cos(3π/2)/24 = 1/3, G2 = π − π + sin π = 0.
    let (y, f, t) = (0.01, 10.0, 0.2 * 185.3e3);
    let terms = aster_like().terms(y, f, t);
    assert!((terms.slip_curvature_per_m - 0.01).abs() < 1e-15);
    assert!((terms.wavelength_m - 15.359_059_22).abs() < 1e-7);
    assert_eq!(terms.k_fraction_of_wavelength, 0.25);
    assert!((terms.g1 - 1.0 / 3.0).abs() < 1e-15);
    assert!(terms.g2.abs() < 1e-15);
    // P_ms = 128π⁵·1.571³·1500/0.01·0.01³·10⁷/37060³ = 4.4757199e-3 W/m.
    let p_ms =
        128.0 * PI.powi(5) * 1.571_f64.powi(3) * 1500.0 / 0.01 * 1e-6 * 1e7 / 37_060.0_f64.powi(3);
    assert!((terms.micro_slip_w_m / p_ms - 1.0).abs() < 1e-12);
    assert!((p_ms - 4.475_719_93e-3).abs() < 1e-11);
    assert!((terms.power_w_m - p_ms / 3.0).abs() < 1e-15);
}

#[test]
fn foti_martinelli_with_partial_gross_slip() {
    // Same state, Y = 100 mm: sine = 0.5975435, k = asin(0.5975435)/(2π) = 0.1019282,
    // G1 = 0.01833744, G2 = 2.818989, P_ms = 4.475720, P_gs = 0.3343046,
    // P = 1.024474 W/m.
    let (y, f, t) = (0.1, 10.0, 0.2 * 185.3e3);
    let terms = aster_like().terms(y, f, t);
    assert!((terms.k_fraction_of_wavelength - 0.101_928_228_8).abs() < 1e-9);
    assert!((terms.g1 - 0.018_337_441_5).abs() < 1e-9);
    assert!((terms.g2 - 2.818_989_094).abs() < 1e-8);
    assert!((terms.gross_slip_w_m - 0.334_304_643_2).abs() < 1e-9);
    let p = SelfDamping::FotiMartinelli(aster_like()).power_w_m(y, f, t);
    assert!((p - 1.024_474_395).abs() < 1e-8, "{p}");
}
