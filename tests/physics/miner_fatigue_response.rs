//! Fatigue life from a response (docs/physics.md §8): each resonance takes the
//! wind speeds nearer to it than to its neighbours; cycles = f·3600·hours;
//! N from the CIGRE Safe Border Line (multi-layer: σ = 450·N^−0.2 MPa below
//! 1.56e7 cycles); Miner's sum. Checked against a hand calculation.

use stockbridge::aeolian::balance::{BalanceStatus, Powers};
use stockbridge::aeolian::life::{fatigue_summary, WindClimate};
use stockbridge::aeolian::response::{
    ClampId, ClampKind, ClampResult, ResonanceResult, SpanResponse,
};
use stockbridge::aeolian::AluminiumLayers;
use stockbridge::model::End;

fn resonance(f: f64, v: f64, stress_mpa: f64) -> ResonanceResult {
    ResonanceResult {
        frequency_hz: f,
        wind_speed_m_s: v,
        y_max_zp_m: 1e-3,
        wind_limited: false,
        status: BalanceStatus::Converged,
        clamps: vec![ClampResult {
            location: ClampId::Suspension(End::A),
            kind: ClampKind::Suspension,
            x_m: 0.0,
            y_b_pp_m: 1e-4,
            stress_zp_pa: stress_mpa * 1e6,
            strain_zp_ue: 0.0,
            strain_pp_ue: 0.0,
            ratio: 0.5,
            counted: true,
        }],
        dampers: vec![],
        power_w: Powers {
            wind: 1.0,
            self_damping: 0.5,
            dampers: 0.5,
        },
        reflection_abs: None,
        envelope_end_mid_ratio: None,
        damper_local: None,
    }
}

#[test]
fn two_resonance_miner_sum_by_hand() {
    let response = SpanResponse::new(vec![resonance(20.0, 2.0, 30.0), resonance(40.0, 4.0, 25.0)]);
    // Bins: 1–3 m/s 1000 h, 3–7 m/s 2000 h. Resonance 1 covers [1, 3] m/s, resonance 2 [3, 7].
    let climate = WindClimate::Bins(vec![(1.0, 3.0, 1000.0), (3.0, 7.0, 2000.0)]);
    let s = fatigue_summary(&response, &climate, [1.0, 7.0], AluminiumLayers::Multiple);
    let n = |sigma: f64| (450.0f64 / sigma).powf(5.0); // both stresses put N below the knee
    assert!(n(25.0) < 1.56e7);
    let hand = 20.0 * 3600.0 * 1000.0 / n(30.0) + 40.0 * 3600.0 * 2000.0 / n(25.0);
    let got = s.worst.unwrap();
    assert!(
        (got.damage_per_year - hand).abs() < 1e-9 * hand,
        "{} vs {hand}",
        got.damage_per_year
    );
    assert!((got.life_years.unwrap() - 1.0 / hand).abs() < 1e-9 / hand);
}

#[test]
fn weibull_climate_counts_each_resonance_once() {
    let climate = WindClimate::Weibull {
        shape: 2.0,
        scale_m_s: 5.0,
        fraction: 0.5,
    };
    // Adjacent intervals add up to the whole band.
    let whole = climate.hours_between(1.0, 7.0);
    let parts = climate.hours_between(1.0, 2.5) + climate.hours_between(2.5, 7.0);
    assert!((whole - parts).abs() < 1e-9 * whole);
    let hand = 0.5 * 8766.0 * ((-0.04f64).exp() - (-1.96f64).exp());
    assert!((whole - hand).abs() < 1e-9 * hand);
}
