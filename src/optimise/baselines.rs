//! The rules of thumb engineers use today, scored on the same model as the
//! optimiser's designs so the gain is visible: the equal-effectiveness rule
//! b = D·√(T/m)/(2·St·(V_min + V_max)) with one damper per end; two per end at
//! b and 2b (the second at twice the first distance, a common manufacturer
//! practice); and the thesis's best positions for its 372 m span (one damper
//! 1.1 m from end A; one per end at 2.6 m).

use super::space::Slot;
use crate::model::placement::heavier_arm;
use crate::model::{Damper, End, Span};

/// A named rule-of-thumb design.
#[derive(Debug, Clone)]
pub struct BaselineDesign {
    pub name: String,
    pub slots: Vec<Slot>,
}

/// Distance of the equal-effectiveness rule.
pub(crate) fn equal_effectiveness_distance_m(
    span: &Span,
    strouhal: f64,
    speed_m_s: [f64; 2],
) -> Option<f64> {
    let d = span.conductor.diameter_m?;
    Some(
        d * (span.tension_n / span.conductor.mass_kg_m).sqrt()
            / (2.0 * strouhal * (speed_m_s[0] + speed_m_s[1])),
    )
}

pub fn baselines(
    span: &Span,
    damper: &Damper,
    strouhal: f64,
    speed_m_s: [f64; 2],
) -> Vec<BaselineDesign> {
    let outer = heavier_arm(damper);
    let slot = |end: End, distance_m: f64| Slot {
        end,
        distance_m,
        damper: damper.clone(),
        outer_arm: outer,
        base: None,
    };
    let mut list = Vec::new();
    if let Some(b) = equal_effectiveness_distance_m(span, strouhal, speed_m_s) {
        list.push(BaselineDesign {
            name: format!("equal-effectiveness rule, one per end at {b:.2} m"),
            slots: vec![slot(End::A, b), slot(End::B, b)],
        });
        list.push(BaselineDesign {
            name: format!("two per end at {b:.2} m and {:.2} m", 2.0 * b),
            slots: vec![
                slot(End::A, b),
                slot(End::A, 2.0 * b),
                slot(End::B, b),
                slot(End::B, 2.0 * b),
            ],
        });
    }
    list.push(BaselineDesign {
        name: "thesis best single damper: 1.1 m from end A".into(),
        slots: vec![slot(End::A, 1.1)],
    });
    list.push(BaselineDesign {
        name: "thesis best two dampers: 2.6 m from each end".into(),
        slots: vec![slot(End::A, 2.6), slot(End::B, 2.6)],
    });
    list
}

/// Dampers per end of a set of slots.
pub fn per_end(slots: &[Slot]) -> [usize; 2] {
    [
        slots.iter().filter(|s| s.end == End::A).count(),
        slots.iter().filter(|s| s.end == End::B).count(),
    ]
}
