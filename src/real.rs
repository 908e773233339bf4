//! The arithmetic a contact law is written in, once for one contact (`f64`, `DVec3`) and
//! for [`LANES`](crate::lanes::LANES) contacts at once ([`Lanes`], [`V3Lanes`]).
//!
//! A law computes every branch and selects each contact's own with [`Real::select`]: the
//! lanes need that, and the scalar instance then performs the same IEEE operations in the
//! same order, so a lane gives the scalar law's bits by construction.

use std::ops::{Add, Div, Mul, Neg, Sub};

use glam::DVec3;

use crate::lanes::{Lanes, Mask, V3Lanes};

/// A number of one contact or of several in lanes.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// One flag per contact.
    type Mask: Copy;
    /// A 3-vector per contact.
    type V3: Vec3<Self>;

    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    /// `t` where `mask` is set, `f` elsewhere.
    fn select(mask: Self::Mask, t: Self, f: Self) -> Self;
}

/// A 3-vector of one contact or of several in lanes, with the operations of `glam::DVec3`
/// in its order.
pub trait Vec3<R: Real>:
    Copy + Default + Add<Output = Self> + Sub<Output = Self> + Neg<Output = Self>
{
    fn dot(self, o: Self) -> R;
    fn cross(self, o: Self) -> Self;
    /// Every component times `s`.
    fn scale(self, s: R) -> Self;
    /// `t` where `mask` is set, `f` elsewhere.
    fn select(mask: R::Mask, t: Self, f: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    type V3 = DVec3;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn select(mask: bool, t: Self, f: Self) -> Self {
        if mask { t } else { f }
    }
}

impl Vec3<f64> for DVec3 {
    #[inline(always)]
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: Self) -> Self {
        DVec3::cross(self, o)
    }
    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        self * s
    }
    #[inline(always)]
    fn select(mask: bool, t: Self, f: Self) -> Self {
        if mask { t } else { f }
    }
}

impl Real for Lanes {
    type Mask = Mask;
    type V3 = V3Lanes;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes::sqrt(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Lanes::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Lanes::max(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Mask {
        self.cmp_gt(o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Mask {
        self.cmp_ge(o)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Mask {
        self.cmp_lt(o)
    }
    #[inline(always)]
    fn select(mask: Mask, t: Self, f: Self) -> Self {
        mask.blend(t, f)
    }
}

impl Vec3<Lanes> for V3Lanes {
    #[inline(always)]
    fn dot(self, o: Self) -> Lanes {
        V3Lanes::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: Self) -> Self {
        V3Lanes::cross(self, o)
    }
    #[inline(always)]
    fn scale(self, s: Lanes) -> Self {
        V3Lanes::scale(self, s)
    }
    #[inline(always)]
    fn select(mask: Mask, t: Self, f: Self) -> Self {
        V3Lanes::select(mask, t, f)
    }
}
