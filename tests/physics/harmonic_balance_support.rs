//! Shared by the harmonic balance tests (docs/physics.md §7c): the classical
//! per-metre balance, catalogue dampers with the input layer's documented
//! defaults, a damper scaled toward nothing, and the worst counted ratio.

use stockbridge::aeolian::response::ResonanceResult;
use stockbridge::aeolian::settings::AeolianSettings;
use stockbridge::catalogue::Catalogue;
use stockbridge::model::{Arm, Damper};

/// The classical bare-span amplitude at f: p_w(Y) = p_c(Y), by bisection in ln Y.
pub fn classical_y(settings: &AeolianSettings, f: f64, tension_n: f64) -> f64 {
    let net = |y: f64| {
        settings.wind.power_w_m(y, f, settings.diameter_m).power_w_m
            - settings.self_damping.power_w_m(y, f, tension_n)
    };
    let (mut lo, mut hi) = (1e-9, 10.0 * settings.diameter_m);
    assert!(net(lo) > 0.0 && net(hi) < 0.0);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if net(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// A catalogue damper with the defaults the input layer documents for null
/// values (docs/physics.md §3): loss factor 0.1, clamp height 0.05 m, J_c = 0.
pub fn catalogue_damper(id: &str) -> Damper {
    let d = Catalogue::get().damper(id).expect("catalogue damper");
    let arm = |i: usize| {
        let a = &d.arms[i];
        Arm {
            name: a.name.clone(),
            length_m: a.length_m,
            ei_nm2: a.ei_nm2,
            mass_kg_m: a.mass_kg_m,
            loss_factor: a.loss_factor.unwrap_or(0.1),
            counterweight_kg: a.counterweight_kg,
            inertia_kg_m2: a.inertia_kg_m2,
            cg_offset_m: a.cg_offset_m.unwrap_or(0.0),
        }
    };
    Damper {
        id: Some(id.into()),
        clamp_height_m: d.clamp_height_m.unwrap_or(0.05),
        clamp_mass_kg: d.clamp_mass_kg,
        clamp_inertia_kg_m2: d.clamp_inertia_kg_m2.unwrap_or(0.0),
        arms: [arm(0), arm(1)],
    }
}

/// The arm with the heavier counterweight (outer by default, §1).
pub fn heavier_arm(d: &Damper) -> usize {
    usize::from(d.arms[1].counterweight_kg > d.arms[0].counterweight_kg)
}

/// Worst counted ratio of one result.
pub fn worst_ratio(r: &ResonanceResult) -> f64 {
    r.clamps
        .iter()
        .filter(|c| c.counted)
        .map(|c| c.ratio)
        .fold(0.0, f64::max)
}
