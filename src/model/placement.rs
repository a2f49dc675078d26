//! Placement geometry: where a damper given by "distance from end A or B"
//! sits along x, which end owns a damper, which way its arms point, and
//! which arm faces the tower by default. The input layer (a user's case), the
//! optimiser (a decoded design) and the end models all place dampers by these
//! rules, so the three cannot disagree (docs/physics.md §1, §3).

use super::{Damper, End, PlacedDamper};

impl End {
    /// Direction along x from a damper toward this end's tower: −1 at end A
    /// (x = 0), +1 at end B (x = L).
    pub fn toward_tower(self) -> f64 {
        match self {
            End::A => -1.0,
            End::B => 1.0,
        }
    }

    /// Position from end A of a point `distance_m` from this end's clamp.
    pub(crate) fn x_from_a_m(self, distance_m: f64, span_length_m: f64) -> f64 {
        match self {
            End::A => distance_m,
            End::B => span_length_m - distance_m,
        }
    }

    /// The end that owns a damper at `x_m`: the nearer one, end A at mid-span.
    pub(crate) fn owning(x_m: f64, span_length_m: f64) -> End {
        if x_m <= 0.5 * span_length_m {
            End::A
        } else {
            End::B
        }
    }
}

/// The arm that faces the tower when nothing says otherwise: the heavier
/// counterweight (usual practice); with equal counterweights the longer arm,
/// then the first.
pub(crate) fn heavier_arm(d: &Damper) -> usize {
    let [a, b] = &d.arms;
    let second = b.counterweight_kg > a.counterweight_kg
        || (b.counterweight_kg == a.counterweight_kg && b.length_m > a.length_m);
    usize::from(second)
}

impl PlacedDamper {
    /// A damper `distance_m` from the clamp of `end`, its arm `outer_arm`
    /// pointing toward that end's tower and the other toward mid-span.
    pub fn at(
        damper: Damper,
        end: End,
        distance_m: f64,
        span_length_m: f64,
        outer_arm: usize,
    ) -> PlacedDamper {
        let toward_tower = end.toward_tower();
        let mut arm_sign = [-toward_tower; 2];
        arm_sign[outer_arm] = toward_tower;
        PlacedDamper {
            damper,
            x_m: end.x_from_a_m(distance_m, span_length_m),
            arm_sign,
        }
    }

    /// Index of the arm pointing toward mid-span (the *inner* arm).
    pub fn inner_arm(&self, span_length_m: f64) -> usize {
        let toward_mid = -End::owning(self.x_m, span_length_m).toward_tower();
        if self.arm_sign[0] == toward_mid {
            0
        } else {
            1
        }
    }

    /// The stretch of span the clamp and arms occupy, from end A:
    /// [x − ℓ(arm toward −x), x + ℓ(arm toward +x)].
    pub(crate) fn extent_m(&self) -> [f64; 2] {
        let reach = |sign: f64| {
            self.damper
                .arms
                .iter()
                .zip(self.arm_sign)
                .filter(|(_, s)| *s == sign)
                .map(|(a, _)| a.length_m)
                .fold(0.0, f64::max)
        };
        [self.x_m - reach(-1.0), self.x_m + reach(1.0)]
    }

    /// The same damper seen from end B as if it were at end A (x → L − x,
    /// arms reversed): end B's end model is built in end A's frame.
    pub fn mirrored(&self, span_length_m: f64) -> PlacedDamper {
        PlacedDamper {
            damper: self.damper.clone(),
            x_m: span_length_m - self.x_m,
            arm_sign: [-self.arm_sign[0], -self.arm_sign[1]],
        }
    }
}
