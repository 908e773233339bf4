//! Four contacts at once: `f64x4` lanes (the `wide` crate) and 3-vectors of them.
//!
//! Each contact is one long chain of square roots and divisions: four independent contacts
//! in the lanes of one instruction stream keep four chains in flight. Built for the host
//! CPU (`.cargo/config.toml`), an `f64x4` is one 256-bit register. Every operation here is
//! the IEEE operation of the scalar code (`glam::DVec3`) in the same order, so a lane gives
//! the same bits as the scalar path, on any CPU.

use glam::DVec3;
use wide::f64x4;

/// Contacts evaluated together.
pub const LANES: usize = 4;

/// Four f64 lanes.
pub type F4 = f64x4;

/// −x by flipping the sign bit (`wide`'s `Neg` computes 0 − x, which loses −0).
#[inline(always)]
pub fn neg(x: F4) -> F4 {
    x ^ F4::splat(-0.0)
}

/// Four 3-vectors, one per lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct V3x4 {
    pub x: F4,
    pub y: F4,
    pub z: F4,
}

impl V3x4 {
    /// The vectors of `v` in lane order.
    #[inline(always)]
    pub fn from_lanes(v: &[DVec3; LANES]) -> Self {
        Self {
            x: F4::new([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: F4::new([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: F4::new([v[0].z, v[1].z, v[2].z, v[3].z]),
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
            _x: [0.0; LANES],
            y: self.y.to_array(),
            _y: [0.0; LANES],
            z: self.z.to_array(),
        }
    }

    /// The four vectors, lane by lane.
    #[inline(always)]
    pub fn to_lanes(self) -> [DVec3; LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|l| DVec3::new(x[l], y[l], z[l]))
    }

    /// (x·x' + y·y') + z·z', as `DVec3::dot`.
    #[inline(always)]
    pub fn dot(self, o: Self) -> F4 {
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
    pub fn scale(self, s: F4) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// The vector in the lanes where `mask` is set, +0 elsewhere: `select` with zero,
    /// in one AND per component instead of a blend.
    #[inline(always)]
    pub fn masked(self, mask: F4) -> Self {
        Self {
            x: self.x & mask,
            y: self.y & mask,
            z: self.z & mask,
        }
    }

    /// `t` in the lanes where `mask` is set, `f` elsewhere.
    #[inline(always)]
    pub fn select(mask: F4, t: Self, f: Self) -> Self {
        Self {
            x: mask.blend(t.x, f.x),
            y: mask.blend(t.y, f.y),
            z: mask.blend(t.z, f.z),
        }
    }
}

/// The components of a [`V3x4`] as arrays. Reading a lane assembles its vector from
/// three 8-byte loads: a `[DVec3; 4]` built in memory from the registers would be read
/// back with loads that straddle its stores, which stalls store forwarding. The arrays lie
/// 64 bytes apart: closer, LLVM merges the three loads into one masked 512-bit load across
/// them (on AVX-512 hosts), which stalls the same way.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Split {
    x: [f64; LANES],
    _x: [f64; LANES],
    y: [f64; LANES],
    _y: [f64; LANES],
    z: [f64; LANES],
}

impl Split {
    #[inline(always)]
    pub fn get(&self, l: usize) -> DVec3 {
        DVec3::new(self.x[l], self.y[l], self.z[l])
    }
}

/// `s[idx[l]]` in lane l.
#[inline(always)]
pub fn gather(s: &[f64], idx: &[usize; LANES]) -> F4 {
    F4::new(idx.map(|k| s[k]))
}

/// A rotation about z per lane, (cos, sin), as `geometry::ZRotation`.
#[derive(Clone, Copy, Debug)]
pub struct ZRotation4 {
    pub cos: F4,
    pub sin: F4,
}

impl ZRotation4 {
    /// As `ZRotation::apply`, lane by lane: (c·x − s·y, s·x + c·y, z).
    #[inline(always)]
    pub fn apply(&self, v: V3x4) -> V3x4 {
        V3x4 {
            x: self.cos * v.x - self.sin * v.y,
            y: self.sin * v.x + self.cos * v.y,
            z: v.z,
        }
    }
}

impl std::ops::Add for V3x4 {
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

impl std::ops::Neg for V3x4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            x: neg(self.x),
            y: neg(self.y),
            z: neg(self.z),
        }
    }
}

impl std::ops::Sub for V3x4 {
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
    use wide::CmpGt;

    fn lanes(seed: f64) -> [DVec3; LANES] {
        std::array::from_fn(|l| {
            let t = seed + l as f64;
            DVec3::new(t.sin() * 1e-3, (1.7 * t).cos(), -0.3 * t)
        })
    }

    #[test]
    fn lanes_give_the_bits_of_glam() {
        let (a, b) = (lanes(0.3), lanes(1.9));
        let (va, vb) = (V3x4::from_lanes(&a), V3x4::from_lanes(&b));
        let dot = va.dot(vb).to_array();
        let cross = va.cross(vb).to_lanes();
        let s = F4::new([0.5, -3.0, 1e-7, 2.0]).to_array();
        let scaled = va.scale(F4::new(s)).to_lanes();
        let negated = (-va).to_lanes();
        for l in 0..LANES {
            assert_eq!(dot[l].to_bits(), a[l].dot(b[l]).to_bits());
            assert_eq!(cross[l], a[l].cross(b[l]));
            assert_eq!(scaled[l], s[l] * a[l]);
            assert_eq!(negated[l], -a[l]);
        }
        assert_eq!(neg_zero_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn masks_splits_and_rotations_give_the_bits_of_glam() {
        let a = lanes(0.7);
        let va = V3x4::from_lanes(&a);
        let mask = F4::new([1.0, 0.0, 3.0, 0.0]).cmp_gt(F4::splat(0.5));
        let (masked, split) = (va.masked(mask).to_lanes(), va.split());
        let angles = [0.3, -0.3, 0.0, 2.0];
        let rot = angles.map(crate::geometry::ZRotation::new);
        let rot4 = ZRotation4 {
            cos: F4::new(rot.map(|r| r.cos)),
            sin: F4::new(rot.map(|r| r.sin)),
        };
        let turned = rot4.apply(va).to_lanes();
        for l in 0..LANES {
            let want = if l % 2 == 0 { a[l] } else { DVec3::ZERO };
            assert_eq!(masked[l], want);
            assert_eq!(split.get(l), a[l]);
            assert_eq!(turned[l], rot[l].apply(a[l]));
        }
    }

    fn neg_zero_bits() -> u64 {
        neg(F4::splat(0.0)).to_array()[0].to_bits()
    }
}
