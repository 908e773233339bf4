//! The split-bottom ring shear cell: smooth walls and the angled periodic wedge.
//!
//! The wedge spans θ ∈ [0, Θ) about the z axis. A particle leaving it re-enters rotated by
//! ∓Θ, and a particle near θ = 0 is seen by its neighbours near θ = Θ as its image R(Θ)·x.
//! Vectors (velocities, tangential springs) rotate with it. Θ = 2π is the whole ring, with
//! no periodic planes. Lengths in m, angles in rad, rates in rad/s.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Rotation about the z axis by a fixed angle, stored as (cos, sin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZRotation {
    pub cos: f64,
    pub sin: f64,
}

impl ZRotation {
    pub fn new(angle: f64) -> Self {
        Self {
            cos: angle.cos(),
            sin: angle.sin(),
        }
    }
    pub const IDENTITY: Self = Self { cos: 1.0, sin: 0.0 };

    #[inline]
    pub fn apply(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            self.cos * v.x - self.sin * v.y,
            self.sin * v.x + self.cos * v.y,
            v.z,
        )
    }

    pub fn inverse(&self) -> Self {
        Self {
            cos: self.cos,
            sin: -self.sin,
        }
    }
}

/// The three smooth walls. Particles glued to them make them rough.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Wall {
    /// Inner cylinder r = Ri, at rest.
    Inner,
    /// Outer cylinder r = Ro, rotating with Ω.
    Outer,
    /// Bottom z = 0: at rest for r < Rs, rotating with Ω for r > Rs.
    Bottom,
}

impl Wall {
    pub const ALL: [Wall; 3] = [Wall::Inner, Wall::Outer, Wall::Bottom];
}

/// Cell geometry and the rotation of its outer part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Inner cylinder radius Ri \[m\].
    pub inner_radius: f64,
    /// Split radius Rs \[m\].
    pub split_radius: f64,
    /// Outer cylinder radius Ro \[m\].
    pub outer_radius: f64,
    /// Opening angle Θ of the wedge \[rad\].
    pub opening: f64,
    /// Rotation by +Θ (the image across the upper periodic plane).
    pub image_rotation: ZRotation,
}

impl Cell {
    pub fn new(inner_radius: f64, split_radius: f64, outer_radius: f64, opening: f64) -> Self {
        Self {
            inner_radius,
            split_radius,
            outer_radius,
            opening,
            image_rotation: ZRotation::new(opening),
        }
    }

    /// True for a wedge (Θ < 2π); the whole ring has no periodic planes.
    pub fn is_periodic(&self) -> bool {
        self.opening < std::f64::consts::TAU - 1e-12
    }

    /// Rotation R(k·Θ) for image index k ∈ {-1, 0, 1}.
    #[inline]
    pub fn image(&self, k: i8) -> ZRotation {
        match k {
            0 => ZRotation::IDENTITY,
            1 => self.image_rotation,
            -1 => self.image_rotation.inverse(),
            _ => ZRotation::new(k as f64 * self.opening),
        }
    }

    /// Azimuth in [0, 2π).
    pub fn azimuth(p: DVec3) -> f64 {
        let t = p.y.atan2(p.x);
        if t < 0.0 {
            t + std::f64::consts::TAU
        } else {
            t
        }
    }

    /// The image shift that brings `p` back into [0, Θ): -1 above the upper plane,
    /// +1 below the lower plane, 0 inside (always 0 for the whole ring).
    pub fn wrap_shift(&self, p: DVec3) -> i8 {
        if !self.is_periodic() {
            return 0;
        }
        let t = Self::azimuth(p);
        if t < self.opening {
            0
        } else if t < self.opening + 0.5 * (std::f64::consts::TAU - self.opening) {
            -1
        } else {
            1
        }
    }

    /// Distance from `p` to the half-plane θ = `angle` bounded by the z axis.
    pub fn distance_to_plane(p: DVec3, angle: f64) -> f64 {
        let q = ZRotation::new(-angle).apply(p);
        if q.x > 0.0 {
            q.y.abs()
        } else {
            q.truncate().length()
        }
    }

    /// Distance from `p` to the lower periodic plane θ = 0.
    pub fn distance_to_lower_plane(p: DVec3) -> f64 {
        if p.x > 0.0 {
            p.y.abs()
        } else {
            p.truncate().length()
        }
    }

    /// Overlap and unit normal (pointing into the cell) of a sphere at `p` with radius `a`
    /// touching `wall`, if it touches.
    #[inline]
    pub fn wall_contact(&self, wall: Wall, p: DVec3, a: f64) -> Option<(f64, DVec3)> {
        match wall {
            Wall::Bottom => {
                let overlap = a - p.z;
                (overlap > 0.0).then_some((overlap, DVec3::Z))
            }
            Wall::Inner | Wall::Outer => {
                let r = p.truncate().length();
                if r == 0.0 {
                    return None;
                }
                let radial = DVec3::new(p.x / r, p.y / r, 0.0);
                if wall == Wall::Inner {
                    let overlap = a - (r - self.inner_radius);
                    (overlap > 0.0).then_some((overlap, radial))
                } else {
                    let overlap = a - (self.outer_radius - r);
                    (overlap > 0.0).then_some((overlap, -radial))
                }
            }
        }
    }

    /// Velocity of `wall`'s surface at point `c` when the outer part turns at
    /// `omega` [rad/s].
    #[inline]
    pub fn wall_velocity(&self, wall: Wall, c: DVec3, omega: f64) -> DVec3 {
        let turning = match wall {
            Wall::Inner => false,
            Wall::Outer => true,
            Wall::Bottom => c.truncate().length() > self.split_radius,
        };
        if turning {
            DVec3::new(-omega * c.y, omega * c.x, 0.0)
        } else {
            DVec3::ZERO
        }
    }

    /// Bottom area of the simulated wedge \[m²\].
    pub fn bottom_area(&self) -> f64 {
        0.5 * self.opening * (self.outer_radius.powi(2) - self.inner_radius.powi(2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_rotation_round_trips() {
        let cell = Cell::new(0.01, 0.05, 0.1, 30f64.to_radians());
        let p = DVec3::new(0.05, 0.001, 0.02);
        let q = cell.image(-1).apply(cell.image(1).apply(p));
        assert!((p - q).length() < 1e-15);
        let t = Cell::azimuth(cell.image(1).apply(p)) - Cell::azimuth(p);
        assert!((t - 30f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn wrap_shift_brings_points_back() {
        let cell = Cell::new(0.01, 0.05, 0.1, 30f64.to_radians());
        for deg in [-10.0f64, -0.1, 0.0, 15.0, 29.9, 30.1, 45.0] {
            let p = DVec3::new(
                0.05 * deg.to_radians().cos(),
                0.05 * deg.to_radians().sin(),
                0.0,
            );
            let k = cell.wrap_shift(p);
            let t = Cell::azimuth(cell.image(k).apply(p));
            assert!(t < cell.opening + 1e-12, "{deg}° -> {}", t.to_degrees());
        }
    }

    #[test]
    fn outer_wall_and_outer_bottom_turn_rigidly() {
        let cell = Cell::new(0.01, 0.05, 0.1, 1.0);
        let c = DVec3::new(0.0, 0.08, 0.0);
        assert_eq!(
            cell.wall_velocity(Wall::Bottom, c, 2.0),
            DVec3::new(-0.16, 0.0, 0.0)
        );
        assert_eq!(
            cell.wall_velocity(Wall::Bottom, DVec3::new(0.0, 0.03, 0.0), 2.0),
            DVec3::ZERO
        );
        assert_eq!(cell.wall_velocity(Wall::Inner, c, 2.0), DVec3::ZERO);
    }
}
