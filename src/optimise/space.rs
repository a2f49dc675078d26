//! The design space of one damper count: how a point of the unit cube maps to
//! damper placements. Every point decodes to a design that meets every
//! constraint (distances within bounds, spacing, mass and ratio bounds), so
//! the global search never needs penalties: positions are sorted offsets
//! above the minimum spacing, masses are interpolated inside their bounds.
//!
//! Per damper the coordinates are: position; then, for a mass split, total
//! counterweight mass and outer/inner ratio (log-interpolated); for several
//! catalogue models, the model; and, when orientation is searched, which arm
//! faces the tower (below ½: the heavier counterweight outer).

use super::spec::{Candidates, Orientation, SearchSpec};
use crate::model::placement::heavier_arm;
use crate::model::{Damper, End, PlacedDamper, Span};

/// A damper slot as decoded: which model, where, which arm outward.
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    pub end: End,
    pub distance_m: f64,
    pub damper: Damper,
    /// Index of the arm that faces the tower.
    pub outer_arm: usize,
    /// For a mass split, the catalogue model it re-masses.
    pub base: Option<Box<Damper>>,
}

/// The space for `per_end` dampers at each end.
#[derive(Debug, Clone)]
pub struct DesignSpace {
    pub per_end: [usize; 2],
    pub distance_m: [f64; 2],
    pub spacing_m: f64,
    pub candidates: Candidates,
    pub search_orientation: bool,
    pub mirror: bool,
}

impl DesignSpace {
    pub fn new(spec: &SearchSpec, per_end: [usize; 2]) -> Self {
        DesignSpace {
            per_end,
            distance_m: spec.distance_m,
            spacing_m: spec.min_spacing_m,
            candidates: spec.candidates.clone(),
            search_orientation: spec.orientation == Orientation::Search,
            mirror: spec.mirror_ends && per_end[0] == per_end[1],
        }
    }

    /// Whether `n` dampers fit between the distance bounds with the spacing.
    pub fn feasible(&self) -> bool {
        let n = self.per_end[0].max(self.per_end[1]);
        n == 0 || self.distance_m[1] - self.distance_m[0] >= (n - 1) as f64 * self.spacing_m
    }

    fn per_slot(&self) -> usize {
        let model = match &self.candidates {
            Candidates::MassSplit { .. } => 2,
            Candidates::Models(m) if m.len() > 1 => 1,
            Candidates::Models(_) => 0,
        };
        1 + model + usize::from(self.search_orientation)
    }

    /// Indices of the coordinates that vary continuously (positions, masses):
    /// the local refinement moves only these.
    pub fn continuous(&self) -> Vec<usize> {
        let per = self.per_slot();
        let cont = match &self.candidates {
            Candidates::MassSplit { .. } => 3,
            _ => 1,
        };
        (0..self.dimension()).filter(|i| i % per < cont).collect()
    }

    fn ends_searched(&self) -> Vec<usize> {
        if self.mirror {
            vec![0]
        } else {
            vec![0, 1]
        }
    }

    /// Coordinates of the unit cube.
    pub fn dimension(&self) -> usize {
        let slots: usize = self.ends_searched().iter().map(|&e| self.per_end[e]).sum();
        slots * self.per_slot()
    }

    /// The slots a point of the unit cube stands for (end A first, by distance).
    pub fn decode(&self, x: &[f64]) -> Vec<Slot> {
        let per = self.per_slot();
        let mut slots = Vec::new();
        let mut offset = 0;
        let mut decoded_ends: Vec<Vec<Slot>> = Vec::new();
        for &e in &self.ends_searched() {
            let n = self.per_end[e];
            let coords: Vec<&[f64]> = (0..n)
                .map(|k| &x[offset + k * per..offset + (k + 1) * per])
                .collect();
            offset += n * per;
            // Sorted position coordinates become distances above the spacing.
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| coords[a][0].total_cmp(&coords[b][0]));
            let room = (self.distance_m[1]
                - self.distance_m[0]
                - n.saturating_sub(1) as f64 * self.spacing_m)
                .max(0.0);
            let end = if e == 0 { End::A } else { End::B };
            let mut list = Vec::new();
            for (rank, &k) in order.iter().enumerate() {
                let c = coords[k];
                let distance_m =
                    self.distance_m[0] + rank as f64 * self.spacing_m + c[0].clamp(0.0, 1.0) * room;
                let (damper, outer_arm) = self.slot_damper(&c[1..]);
                let base = match &self.candidates {
                    Candidates::MassSplit { base, .. } => Some(base.clone()),
                    Candidates::Models(_) => None,
                };
                list.push(Slot {
                    end,
                    distance_m,
                    damper,
                    outer_arm,
                    base,
                });
            }
            decoded_ends.push(list);
        }
        if self.mirror {
            let a = decoded_ends.remove(0);
            let b: Vec<Slot> = a
                .iter()
                .map(|s| Slot {
                    end: End::B,
                    ..s.clone()
                })
                .collect();
            slots.extend(a);
            slots.extend(b);
        } else {
            for list in decoded_ends {
                slots.extend(list);
            }
        }
        slots
    }

    fn slot_damper(&self, c: &[f64]) -> (Damper, usize) {
        let mut i = 0;
        let damper = match &self.candidates {
            Candidates::MassSplit {
                base,
                total_kg,
                ratio,
            } => {
                let total = total_kg[0] + c[0].clamp(0.0, 1.0) * (total_kg[1] - total_kg[0]);
                let r = ratio[0] * (ratio[1] / ratio[0]).powf(c[1].clamp(0.0, 1.0));
                i = 2;
                // Outer/inner = r on the base's heavier-outer orientation; set below.
                let heavy = heavier_arm(base);
                let (m_out, m_in) = (total * r / (1.0 + r), total / (1.0 + r));
                let masses = if heavy == 0 {
                    [m_out, m_in]
                } else {
                    [m_in, m_out]
                };
                // Unrounded: named only once rounded for installation.
                let mut d = base.with_counterweights_kg(masses);
                d.id = None;
                d
            }
            Candidates::Models(models) if models.len() > 1 => {
                let k =
                    ((c[0].clamp(0.0, 1.0) * models.len() as f64) as usize).min(models.len() - 1);
                i = 1;
                models[k].clone()
            }
            Candidates::Models(models) => models[0].clone(),
        };
        let heavy = heavier_arm(&damper);
        let outer = if self.search_orientation && c.get(i).copied().unwrap_or(0.0) >= 0.5 {
            1 - heavy
        } else {
            heavy
        };
        (damper, outer)
    }
}

impl DesignSpace {
    /// A point of the unit cube that decodes to `slots` (as nearly as the
    /// bounds allow): used to start the local refinement from a rule-of-thumb
    /// design. The slots must hold this space's counts; models and
    /// orientation map to the first candidate and the heavier arm outward.
    pub(crate) fn encode(&self, slots: &[Slot]) -> Vec<f64> {
        let per = self.per_slot();
        let mut x = Vec::with_capacity(self.dimension());
        for &e in &self.ends_searched() {
            let end = if e == 0 { End::A } else { End::B };
            let mut mine: Vec<&Slot> = slots.iter().filter(|s| s.end == end).collect();
            mine.sort_by(|a, b| a.distance_m.total_cmp(&b.distance_m));
            let n = self.per_end[e];
            let room = (self.distance_m[1]
                - self.distance_m[0]
                - n.saturating_sub(1) as f64 * self.spacing_m)
                .max(0.0);
            for k in 0..n {
                let d = mine.get(k).map_or(self.distance_m[0], |s| s.distance_m);
                let u = if room > 0.0 {
                    (d - self.distance_m[0] - k as f64 * self.spacing_m) / room
                } else {
                    0.0
                };
                x.push(u.clamp(0.0, 1.0));
                let mut rest = vec![0.0; per - 1];
                if let (
                    Candidates::MassSplit {
                        base,
                        total_kg,
                        ratio,
                    },
                    Some(_),
                ) = (&self.candidates, mine.get(k))
                {
                    let heavy = heavier_arm(base);
                    let total: f64 = base.arms.iter().map(|a| a.counterweight_kg).sum();
                    let r = base.arms[heavy].counterweight_kg
                        / base.arms[1 - heavy].counterweight_kg.max(1e-12);
                    rest[0] = if total_kg[1] > total_kg[0] {
                        ((total - total_kg[0]) / (total_kg[1] - total_kg[0])).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    rest[1] = if ratio[1] > ratio[0] {
                        ((r / ratio[0]).ln() / (ratio[1] / ratio[0]).ln()).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                }
                x.extend(rest);
            }
        }
        x
    }
}

/// The span with these slots placed on it (replacing its dampers).
pub fn place_slots(span: &Span, slots: &[Slot]) -> Span {
    let mut s = span.clone();
    s.dampers = slots
        .iter()
        .map(|slot| {
            PlacedDamper::at(
                slot.damper.clone(),
                slot.end,
                slot.distance_m,
                span.length_m,
                slot.outer_arm,
            )
        })
        .collect();
    s.dampers.sort_by(|a, b| a.x_m.total_cmp(&b.x_m));
    s
}
