//! `L` real values advanced in lockstep, lane by lane. Over a narrow profile a
//! factorisation or solve sweep is bound by the latency of its recurrence, so
//! a few independent lanes cost little more than one (four lanes about 1.7
//! times one): the eigensolver factorises K − σ_l M at one shift per lane.

use super::Scalar;
use std::ops::{
    Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign,
};

/// One real value per lane; arithmetic acts lane by lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lanes<const L: usize>(pub(crate) [f64; L]);

impl<const L: usize> Lanes<L> {
    /// The same value in every lane.
    #[inline]
    pub(crate) fn splat(x: f64) -> Self {
        Self([x; L])
    }
}

impl<const L: usize> Index<usize> for Lanes<L> {
    type Output = f64;
    #[inline]
    fn index(&self, l: usize) -> &f64 {
        &self.0[l]
    }
}

impl<const L: usize> IndexMut<usize> for Lanes<L> {
    #[inline]
    fn index_mut(&mut self, l: usize) -> &mut f64 {
        &mut self.0[l]
    }
}

macro_rules! lanewise {
    ($op:ident, $method:ident, $op_assign:ident, $method_assign:ident) => {
        impl<const L: usize> $op_assign for Lanes<L> {
            #[inline]
            fn $method_assign(&mut self, rhs: Self) {
                for l in 0..L {
                    self.0[l].$method_assign(rhs.0[l]);
                }
            }
        }
        impl<const L: usize> $op for Lanes<L> {
            type Output = Self;
            #[inline]
            fn $method(mut self, rhs: Self) -> Self {
                for l in 0..L {
                    self.0[l] = self.0[l].$method(rhs.0[l]);
                }
                self
            }
        }
    };
}

lanewise!(Add, add, AddAssign, add_assign);
lanewise!(Sub, sub, SubAssign, sub_assign);
lanewise!(Mul, mul, MulAssign, mul_assign);
lanewise!(Div, div, DivAssign, div_assign);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self(self.0.map(|x| -x))
    }
}

impl<const L: usize> Scalar for Lanes<L> {
    type Lane = f64;
    const LANES: usize = L;

    #[inline]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    #[inline]
    fn one() -> Self {
        Self::splat(1.0)
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        Self::splat(x)
    }
    /// The largest modulus of the lanes.
    fn modulus(self) -> f64 {
        self.0.iter().fold(0.0, |m, x| m.max(x.abs()))
    }
    /// Whether every lane is finite.
    fn is_finite(self) -> bool {
        self.0.iter().all(|x| x.is_finite())
    }
    #[inline]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
}
