//! Contacts at once: f64 lanes, masks over them, and 3-vectors of lanes.
//!
//! The pair kernel evaluates the contacts of consecutive list pairs in the lanes of one
//! instruction stream, so each arithmetic instruction serves [`LANES`] contacts. On a host
//! with AVX-512 (the build targets the host CPU, `.cargo/config.toml`) a [`Lanes`] is eight
//! lanes in one 512-bit register and a [`Mask`] one mask register; elsewhere both are four
//! lanes in one `wide::f64x4` (one AVX2 register), which run faster there than eight in
//! two registers (docs/performance.md, Lanes).
//! Every operation here is the IEEE operation of the scalar code (`glam::DVec3`) in the
//! same order, so a lane gives the same bits as the scalar path, on any CPU.

use glam::DVec3;

pub use imp::{Lanes, Mask};

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
use portable as imp;

/// Contacts evaluated together: the f64 lanes of one register.
pub const LANES: usize = imp::WIDTH;

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
mod imp {
    use std::arch::x86_64::*;

    /// The f64 lanes of an AVX-512 register.
    pub const WIDTH: usize = 8;
    use WIDTH as LANES;

    /// An AVX-512F intrinsic. SAFETY: this module is compiled only where the whole build
    /// targets AVX-512F (`cfg(target_feature)`), so the instructions exist.
    macro_rules! avx {
        ($e:expr) => {
            unsafe { $e }
        };
    }

    /// Eight f64 lanes, one AVX-512 register.
    #[derive(Clone, Copy)]
    #[repr(transparent)]
    pub struct Lanes(__m512d);

    /// One flag per lane, one AVX-512 mask register.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Mask(__mmask8);

    impl Lanes {
        #[inline(always)]
        pub fn new(v: [f64; LANES]) -> Self {
            // SAFETY: both are 64 bytes of plain f64s, in lane order.
            Self(unsafe { std::mem::transmute::<[f64; LANES], __m512d>(v) })
        }

        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            Self(avx!(_mm512_set1_pd(x)))
        }

        #[inline(always)]
        pub fn to_array(self) -> [f64; LANES] {
            // SAFETY: as in `new`.
            unsafe { std::mem::transmute::<__m512d, [f64; LANES]>(self.0) }
        }

        #[inline(always)]
        pub fn sqrt(self) -> Self {
            Self(avx!(_mm512_sqrt_pd(self.0)))
        }

        /// As `f64::min` wherever `o` is not NaN (the instruction returns `o` if either
        /// is NaN; `f64::min` returns the other one).
        #[inline(always)]
        pub fn min(self, o: Self) -> Self {
            Self(avx!(_mm512_min_pd(self.0, o.0)))
        }

        /// As `f64::max` wherever `o` is not NaN (see [`Self::min`]).
        #[inline(always)]
        pub fn max(self, o: Self) -> Self {
            Self(avx!(_mm512_max_pd(self.0, o.0)))
        }

        #[inline(always)]
        pub fn cmp_lt(self, o: Self) -> Mask {
            Mask(avx!(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)))
        }

        #[inline(always)]
        pub fn cmp_gt(self, o: Self) -> Mask {
            Mask(avx!(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0)))
        }

        #[inline(always)]
        pub fn cmp_ge(self, o: Self) -> Mask {
            Mask(avx!(_mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0)))
        }

        /// The value where `mask` is set, +0 elsewhere.
        #[inline(always)]
        pub fn masked(self, mask: Mask) -> Self {
            Self(avx!(_mm512_maskz_mov_pd(mask.0, self.0)))
        }

        /// `s[l]` in the first `count` lanes, +0 in the others: one masked load.
        #[inline(always)]
        pub fn load(s: &[f64], count: usize) -> Self {
            assert!(count <= s.len().min(LANES));
            // SAFETY: the mask covers `count` elements, all in `s` (checked); masked-off
            // lanes are not read.
            Self(avx!(_mm512_maskz_loadu_pd(
                Mask::first(count).0,
                s.as_ptr()
            )))
        }

        /// Writes the first `count` lanes to `s[..count]`: one masked store.
        #[inline(always)]
        pub fn store(self, s: &mut [f64], count: usize) {
            assert!(count <= s.len().min(LANES));
            // SAFETY: as in `load`; masked-off lanes are not written.
            avx!(_mm512_mask_storeu_pd(
                s.as_mut_ptr(),
                Mask::first(count).0,
                self.0
            ))
        }
    }

    impl Mask {
        /// The first `count` lanes.
        #[inline(always)]
        pub fn first(count: usize) -> Self {
            Self(((1u16 << count.min(LANES)) - 1) as u8)
        }

        /// `t` in the lanes where the mask is set, `f` elsewhere.
        #[inline(always)]
        pub fn blend(self, t: Lanes, f: Lanes) -> Lanes {
            Lanes(avx!(_mm512_mask_blend_pd(self.0, f.0, t.0)))
        }

        #[inline(always)]
        pub fn and(self, o: Self) -> Self {
            Self(self.0 & o.0)
        }
    }

    macro_rules! binary {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl std::ops::$trait for Lanes {
                type Output = Self;
                #[inline(always)]
                fn $method(self, o: Self) -> Self {
                    Self(avx!($intrinsic(self.0, o.0)))
                }
            }
        };
    }
    /// −x by flipping the sign bit, as the scalar `-x` (0 − x would lose −0).
    impl std::ops::Neg for Lanes {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            Self(avx!(_mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(self.0),
                _mm512_set1_epi64(i64::MIN),
            ))))
        }
    }

    binary!(Add, add, _mm512_add_pd);
    binary!(Sub, sub, _mm512_sub_pd);
    binary!(Mul, mul, _mm512_mul_pd);
    binary!(Div, div, _mm512_div_pd);
}

/// The lanes where the build does not target AVX-512: four, one `wide::f64x4`. Compiled
/// for the tests everywhere, so that a native build checks them against the AVX-512 lanes.
#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "avx512f"))))]
mod portable {
    use wide::{CmpGe, CmpGt, CmpLt, f64x4};

    /// The f64 lanes of an `f64x4` (an AVX2 register).
    pub const WIDTH: usize = 4;
    use WIDTH as LANES;

    /// Four f64 lanes.
    #[derive(Clone, Copy)]
    pub struct Lanes(f64x4);

    /// One flag per lane: all bits set or clear, as `f64x4` comparisons give.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Mask(f64x4);

    impl Lanes {
        #[inline(always)]
        pub fn new(v: [f64; LANES]) -> Self {
            Self(f64x4::new(v))
        }

        #[inline(always)]
        pub fn splat(x: f64) -> Self {
            Self(f64x4::splat(x))
        }

        #[inline(always)]
        pub fn to_array(self) -> [f64; LANES] {
            self.0.to_array()
        }

        #[inline(always)]
        pub fn sqrt(self) -> Self {
            Self(self.0.sqrt())
        }

        #[inline(always)]
        pub fn min(self, o: Self) -> Self {
            Self(self.0.min(o.0))
        }

        #[inline(always)]
        pub fn max(self, o: Self) -> Self {
            Self(self.0.max(o.0))
        }

        #[inline(always)]
        pub fn cmp_lt(self, o: Self) -> Mask {
            Mask(self.0.cmp_lt(o.0))
        }

        #[inline(always)]
        pub fn cmp_gt(self, o: Self) -> Mask {
            Mask(self.0.cmp_gt(o.0))
        }

        #[inline(always)]
        pub fn cmp_ge(self, o: Self) -> Mask {
            Mask(self.0.cmp_ge(o.0))
        }

        /// The value where `mask` is set, +0 elsewhere (one AND).
        #[inline(always)]
        pub fn masked(self, mask: Mask) -> Self {
            Self(self.0 & mask.0)
        }

        /// `s[l]` in the first `count` lanes, +0 in the others. Only a block's last group
        /// is short, so full groups take a predictable branch to a plain load instead of a
        /// copy of variable length.
        #[inline(always)]
        pub fn load(s: &[f64], count: usize) -> Self {
            let mut v = [0.0; LANES];
            if count == LANES {
                v.copy_from_slice(&s[..LANES]);
            } else {
                v[..count].copy_from_slice(&s[..count]);
            }
            Self::new(v)
        }

        /// Writes the first `count` lanes to `s[..count]` (full groups without a copy of
        /// variable length, as in `load`).
        #[inline(always)]
        pub fn store(self, s: &mut [f64], count: usize) {
            let v = self.to_array();
            if count == LANES {
                s[..LANES].copy_from_slice(&v);
            } else {
                s[..count].copy_from_slice(&v[..count]);
            }
        }
    }

    impl Mask {
        /// The first `count` lanes.
        #[inline(always)]
        pub fn first(count: usize) -> Self {
            let lane = Lanes::new(std::array::from_fn(|l| l as f64));
            lane.cmp_lt(Lanes::splat(count as f64))
        }

        /// `t` in the lanes where the mask is set, `f` elsewhere.
        #[inline(always)]
        pub fn blend(self, t: Lanes, f: Lanes) -> Lanes {
            Lanes(self.0.blend(t.0, f.0))
        }

        #[inline(always)]
        pub fn and(self, o: Self) -> Self {
            Self(self.0 & o.0)
        }
    }

    macro_rules! binary {
        ($trait:ident, $method:ident) => {
            impl std::ops::$trait for Lanes {
                type Output = Self;
                #[inline(always)]
                fn $method(self, o: Self) -> Self {
                    Self(self.0.$method(o.0))
                }
            }
        };
    }
    /// −x by flipping the sign bit, as the scalar `-x` (`wide`'s `Neg` computes 0 − x,
    /// which loses −0).
    impl std::ops::Neg for Lanes {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            Self(self.0 ^ f64x4::splat(-0.0))
        }
    }

    binary!(Add, add);
    binary!(Sub, sub);
    binary!(Mul, mul);
    binary!(Div, div);
}

impl std::fmt::Debug for Lanes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.to_array().fmt(f)
    }
}

impl Default for Lanes {
    fn default() -> Self {
        Self::splat(0.0)
    }
}

/// `s[idx[l]]` in lane l.
#[inline(always)]
pub fn gather(s: &[f64], idx: &[usize; LANES]) -> Lanes {
    Lanes::new(idx.map(|k| s[k]))
}

/// One 3-vector per lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct V3Lanes {
    pub x: Lanes,
    pub y: Lanes,
    pub z: Lanes,
}

impl V3Lanes {
    /// The vectors of `v` in lane order.
    #[inline(always)]
    pub fn from_lanes(v: &[DVec3; LANES]) -> Self {
        Self {
            x: Lanes::new(v.map(|v| v.x)),
            y: Lanes::new(v.map(|v| v.y)),
            z: Lanes::new(v.map(|v| v.z)),
        }
    }

    /// `v[idx[l]]` in lane l.
    #[inline(always)]
    pub fn gather(v: &[DVec3], idx: &[usize; LANES]) -> Self {
        Self::from_lanes(&idx.map(|k| v[k]))
    }

    /// The components as arrays, to read lane by lane ([`Split::get`]).
    #[inline(always)]
    pub fn split(self) -> Split {
        Split {
            x: self.x.to_array(),
            y: self.y.to_array(),
            z: self.z.to_array(),
        }
    }

    /// The vectors, lane by lane.
    #[inline(always)]
    pub fn to_lanes(self) -> [DVec3; LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|l| DVec3::new(x[l], y[l], z[l]))
    }

    /// (x·x' + y·y') + z·z', as `DVec3::dot`.
    #[inline(always)]
    pub fn dot(self, o: Self) -> Lanes {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// As `DVec3::cross`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }

    /// Every component times the lane's scalar `s`.
    #[inline(always)]
    pub fn scale(self, s: Lanes) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// The vector in the lanes where `mask` is set, +0 elsewhere: `select` with zero,
    /// without a blend.
    #[inline(always)]
    pub fn masked(self, mask: Mask) -> Self {
        Self {
            x: self.x.masked(mask),
            y: self.y.masked(mask),
            z: self.z.masked(mask),
        }
    }

    /// `t` in the lanes where `mask` is set, `f` elsewhere.
    #[inline(always)]
    pub fn select(mask: Mask, t: Self, f: Self) -> Self {
        Self {
            x: mask.blend(t.x, f.x),
            y: mask.blend(t.y, f.y),
            z: mask.blend(t.z, f.z),
        }
    }
}

/// The components of a [`V3Lanes`] as arrays. Reading a lane assembles its vector from
/// three 8-byte loads: a `[DVec3; LANES]` built in memory from the registers would be
/// read back with loads that straddle its stores, which stalls store forwarding. Each
/// array fills its own 64-byte line on AVX-512 hosts: were they closer, LLVM would merge the
/// three loads into one masked 512-bit load across them, which stalls the same way.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Split {
    x: [f64; LANES],
    y: [f64; LANES],
    z: [f64; LANES],
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
const _: () = assert!(
    (LANES * 8).is_multiple_of(64),
    "Split's arrays must fill whole lines"
);

impl Split {
    #[inline(always)]
    pub fn get(&self, l: usize) -> DVec3 {
        DVec3::new(self.x[l], self.y[l], self.z[l])
    }
}

/// A rotation about z per lane, (cos, sin), as `geometry::ZRotation`.
#[derive(Clone, Copy, Debug)]
pub struct RotationLanes {
    pub cos: Lanes,
    pub sin: Lanes,
}

impl RotationLanes {
    /// As `ZRotation::apply`, lane by lane: (c·x − s·y, s·x + c·y, z).
    #[inline(always)]
    pub fn apply(&self, v: V3Lanes) -> V3Lanes {
        V3Lanes {
            x: self.cos * v.x - self.sin * v.y,
            y: self.sin * v.x + self.cos * v.y,
            z: v.z,
        }
    }
}

impl std::ops::Add for V3Lanes {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl std::ops::Neg for V3Lanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

impl std::ops::Sub for V3Lanes {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lanes(seed: f64) -> [DVec3; LANES] {
        std::array::from_fn(|l| {
            let t = seed + l as f64;
            DVec3::new(t.sin() * 1e-3, (1.7 * t).cos(), -0.3 * t)
        })
    }

    fn scalars(seed: f64) -> [f64; LANES] {
        lanes(seed).map(|v| v.x * 1e3 + v.z)
    }

    #[test]
    fn lanes_give_the_bits_of_glam() {
        let (a, b) = (lanes(0.3), lanes(1.9));
        let (va, vb) = (V3Lanes::from_lanes(&a), V3Lanes::from_lanes(&b));
        let dot = va.dot(vb).to_array();
        let cross = va.cross(vb).to_lanes();
        // The extremes first, so that four lanes have them too.
        let s: [f64; LANES] =
            std::array::from_fn(|l| [-0.0, 1e300, -1e-300, -3.0, 0.5, 1e-7, 2.0, 7.5][l]);
        let scaled = va.scale(Lanes::new(s)).to_lanes();
        let negated = (-va).to_lanes();
        for l in 0..LANES {
            assert_eq!(dot[l].to_bits(), a[l].dot(b[l]).to_bits());
            assert_eq!(cross[l], a[l].cross(b[l]));
            assert_eq!(scaled[l], s[l] * a[l]);
            assert_eq!(negated[l], -a[l]);
        }
        assert_eq!(
            (-Lanes::splat(0.0)).to_array()[0].to_bits(),
            (-0.0f64).to_bits()
        );
    }

    /// Arithmetic, square root, min and max against a NaN-free second operand, and the
    /// comparisons, lane by lane against `f64`.
    #[test]
    fn scalar_operations_give_the_bits_of_f64() {
        let (a, b) = (scalars(0.2), scalars(4.1));
        let (va, vb) = (Lanes::new(a), Lanes::new(b));
        let results = [
            (va + vb).to_array(),
            (va - vb).to_array(),
            (va * vb).to_array(),
            (va / vb).to_array(),
            (va * va).sqrt().to_array(),
            va.min(vb).to_array(),
            va.max(vb).to_array(),
        ];
        let ops: [fn(f64, f64) -> f64; 7] = [
            |x, y| x + y,
            |x, y| x - y,
            |x, y| x * y,
            |x, y| x / y,
            |x, _| (x * x).sqrt(),
            f64::min,
            f64::max,
        ];
        let flags = |m: Mask| m.blend(Lanes::splat(1.0), Lanes::splat(0.0)).to_array();
        let (lt, ge) = (flags(va.cmp_lt(vb)), flags(va.cmp_ge(vb)));
        for l in 0..LANES {
            for (got, op) in results.iter().zip(ops) {
                assert_eq!(got[l].to_bits(), op(a[l], b[l]).to_bits());
            }
            assert_eq!(lt[l] == 1.0, a[l] < b[l]);
            assert_eq!(ge[l] == 1.0, a[l] >= b[l]);
        }
    }

    /// The portable lanes give the bits of the lanes in use, four lanes at a time,
    /// operation by operation: on an AVX-512 build this checks the four lanes that other
    /// machines run.
    #[test]
    fn portable_lanes_give_the_bits_of_the_lanes_in_use() {
        use super::portable::{self, WIDTH};
        type P = portable::Lanes;
        /// An operation on four lanes of each operand, with the count cut to them.
        type Op<'a, T> = &'a dyn Fn(P, P, usize) -> T;
        let (a, b) = (scalars(0.2), scalars(4.1));
        let (va, vb) = (Lanes::new(a), Lanes::new(b));
        let bits = |v: [f64; LANES]| v.map(f64::to_bits);
        let part = |v: &[f64; LANES], k: usize| -> [f64; WIDTH] {
            std::array::from_fn(|l| v[WIDTH * k + l])
        };
        // `f` on each four lanes of `a` and `b`, and `count` cut to each four, put together.
        let in_parts = |f: Op<P>, count: usize| -> [u64; LANES] {
            let parts: Vec<[f64; WIDTH]> = (0..LANES / WIDTH)
                .map(|k| {
                    let c = count.saturating_sub(WIDTH * k).min(WIDTH);
                    f(P::new(part(&a, k)), P::new(part(&b, k)), c).to_array()
                })
                .collect();
            std::array::from_fn(|l| parts[l / WIDTH][l % WIDTH].to_bits())
        };
        let pairs: [([f64; LANES], Op<P>); 8] = [
            ((va + vb).to_array(), &|x, y, _| x + y),
            ((va - vb).to_array(), &|x, y, _| x - y),
            ((va * vb).to_array(), &|x, y, _| x * y),
            ((va / vb).to_array(), &|x, y, _| x / y),
            ((va * va).sqrt().to_array(), &|x, _, _| (x * x).sqrt()),
            (va.min(vb).to_array(), &|x, y, _| x.min(y)),
            (va.max(vb).to_array(), &|x, y, _| x.max(y)),
            ((-va).to_array(), &|x, _, _| -x),
        ];
        for (got, f) in pairs {
            assert_eq!(bits(got), in_parts(f, LANES));
        }
        let (one, zero) = (Lanes::splat(1.0), Lanes::splat(0.0));
        let (p_one, p_zero) = (P::splat(1.0), P::splat(0.0));
        let masks: [(Mask, Op<portable::Mask>); 3] = [
            (va.cmp_lt(vb), &|x, y, _| x.cmp_lt(y)),
            (va.cmp_gt(vb), &|x, y, _| x.cmp_gt(y)),
            (va.cmp_ge(vb).and(Mask::first(3)), &|x, y, c| {
                x.cmp_ge(y).and(portable::Mask::first(c))
            }),
        ];
        for (m, pm) in masks {
            let flags = |x: P, y: P, c: usize| pm(x, y, c).blend(p_one, p_zero);
            assert_eq!(bits(m.blend(one, zero).to_array()), in_parts(&flags, 3));
            let kept = |x: P, y: P, c: usize| x.masked(pm(x, y, c));
            assert_eq!(bits(va.masked(m).to_array()), in_parts(&kept, 3));
        }
        for count in 0..=LANES {
            let mut s = [7.0; LANES];
            Lanes::load(&b, count).store(&mut s, count);
            let (mut ps, mut loaded) = ([7.0; LANES], [0.0; LANES]);
            for k in 0..LANES / WIDTH {
                let c = count.saturating_sub(WIDTH * k).min(WIDTH);
                P::load(&b[WIDTH * k..], c).store(&mut ps[WIDTH * k..], c);
                loaded[WIDTH * k..][..WIDTH]
                    .copy_from_slice(&P::load(&b[WIDTH * k..], c).to_array());
            }
            assert_eq!(bits(s), bits(ps));
            assert_eq!(bits(Lanes::load(&b, count).to_array()), bits(loaded));
        }
    }

    #[test]
    fn masks_splits_and_rotations_give_the_bits_of_glam() {
        let a = lanes(0.7);
        let va = V3Lanes::from_lanes(&a);
        let even = Lanes::new(std::array::from_fn(|l| (l % 2) as f64)).cmp_lt(Lanes::splat(0.5));
        let first = Mask::first(LANES - 1);
        let (masked, split) = (va.masked(even).to_lanes(), va.split());
        let both = va.masked(even.and(first)).to_lanes();
        let angles: [f64; LANES] = std::array::from_fn(|l| 0.3 * l as f64 - 1.0);
        let rot = angles.map(crate::geometry::ZRotation::new);
        let rot_lanes = RotationLanes {
            cos: Lanes::new(rot.map(|r| r.cos)),
            sin: Lanes::new(rot.map(|r| r.sin)),
        };
        let turned = rot_lanes.apply(va).to_lanes();
        for l in 0..LANES {
            let want = if l % 2 == 0 { a[l] } else { DVec3::ZERO };
            assert_eq!(masked[l], want);
            assert_eq!(both[l], if l < LANES - 1 { want } else { DVec3::ZERO });
            assert_eq!(split.get(l), a[l]);
            assert_eq!(turned[l], rot[l].apply(a[l]));
        }
    }
}
