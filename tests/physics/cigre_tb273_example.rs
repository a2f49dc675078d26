//! CIGRE TB 273 (2005) safe design tension example (PHYSICS.md §9 item 9):
//! L 300 m, D 0.02 m, m 0.65 kg/m → LD/m = 9.23 m³/kg, and in terrain
//! category 2 the H/w limit 2780/9.23^0.12 ≈ 2130 m.

use stockbridge::aeolian::terrain::{
    catenary_parameter_m, safe_catenary_parameter_m, safe_design_tension, span_parameter_m3_kg,
    TerrainCategory,
};
use stockbridge::aeolian::AeolianError;

#[test]
fn span_parameter() {
    let ld_over_m = span_parameter_m3_kg(300.0, 0.02, 0.65).unwrap();
    assert!((ld_over_m - 9.230_769).abs() < 1e-6, "{ld_over_m}");
    assert!((ld_over_m - 9.23).abs() < 0.005);
}

#[test]
fn category_2_limit() {
    let ld_over_m = span_parameter_m3_kg(300.0, 0.02, 0.65).unwrap();
    let h_over_w = safe_catenary_parameter_m(TerrainCategory::Category2, ld_over_m).unwrap();
    // 2780/9.230769^0.12 = 2780/1.305649 = 2129.20 m.
    assert!((h_over_w - 2129.199).abs() < 1e-2, "{h_over_w}");
    assert!((h_over_w - 2130.0).abs() < 1.0);
    let screen = safe_design_tension(TerrainCategory::Category2, 300.0, 0.02, 0.65).unwrap();
    // T = 2129.20·0.65·9.80665 = 13 572.2 N.
    assert!((screen.tension_limit_n - 13_572.2).abs() < 0.1);
    assert!((catenary_parameter_m(screen.tension_limit_n, 0.65) - h_over_w).abs() < 1e-9);
}

#[test]
fn unverified_categories_are_refused() {
    for (category, number) in [
        (TerrainCategory::Category1, 1),
        (TerrainCategory::Category3, 3),
        (TerrainCategory::Category4, 4),
    ] {
        let err = safe_catenary_parameter_m(category, 9.23).unwrap_err();
        assert_eq!(err, AeolianError::TerrainNotVerified { category: number });
        assert!(err.to_string().contains("not verified"));
        assert_eq!(TerrainCategory::from_number(number).unwrap(), category);
    }
    assert!(TerrainCategory::from_number(5).is_err());
    assert!(span_parameter_m3_kg(300.0, 0.0, 0.65).is_err());
}
