//! Shared by the harmonic balance tests (docs/physics.md §7c): catalogue
//! dampers with the input layer's documented defaults, the heavier arm and
//! the worst counted ratio.

use stockbridge::aeolian::response::ResonanceResult;
use stockbridge::catalogue::Catalogue;
use stockbridge::model::{Arm, Damper};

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
