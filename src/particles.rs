//! Particle state as a struct of arrays (SI units): the data the hot loop streams through.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::contact::ContactState;
use crate::geometry::Wall;

/// How a particle moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// Free: integrated under contact forces and gravity.
    Mobile,
    /// Glued to a wall at rest (inner cylinder, bottom at r < Rs).
    Fixed,
    /// Glued to a turning wall (outer cylinder, bottom at r > Rs): rigid rotation with Ω.
    Turning,
}

/// All particles, mobile and glued, as parallel arrays indexed by particle.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Centre \[m\].
    pub pos: Vec<DVec3>,
    /// Velocity [m/s].
    pub vel: Vec<DVec3>,
    /// Angular velocity [rad/s].
    pub ang_vel: Vec<DVec3>,
    /// Force of the last evaluation \[N\].
    pub force: Vec<DVec3>,
    /// Torque of the last evaluation [N m].
    pub torque: Vec<DVec3>,
    /// Radius \[m\].
    pub radius: Vec<f64>,
    /// Mass \[kg\].
    pub mass: Vec<f64>,
    pub kind: Vec<Kind>,
    /// History of the contact with each wall, in [`Wall::ALL`] order.
    pub wall_contacts: Vec<[ContactState; 3]>,
    /// Each particle's number at insertion: its identity, kept when large beds are
    /// renumbered in space order ([`Particles::permute`]), e.g. for the recording.
    pub id: Vec<u32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Adds a particle at rest.
    pub fn push(&mut self, pos: DVec3, radius: f64, density: f64) {
        self.pos.push(pos);
        self.vel.push(DVec3::ZERO);
        self.ang_vel.push(DVec3::ZERO);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.radius.push(radius);
        self.mass
            .push(density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3));
        self.kind.push(Kind::Mobile);
        self.wall_contacts.push([ContactState::default(); 3]);
        self.id.push(self.id.len() as u32);
    }

    /// Renumbers the particles: particle `order[k]` becomes particle k.
    pub fn permute(&mut self, order: &[u32]) {
        fn gather<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32]) {
            *v = order.par_iter().map(|&o| v[o as usize]).collect();
        }
        assert_eq!(order.len(), self.len(), "a permutation of all particles");
        // Destructured, so that a new field cannot be forgotten here.
        let Particles {
            pos,
            vel,
            ang_vel,
            force,
            torque,
            radius,
            mass,
            kind,
            wall_contacts,
            id,
        } = self;
        gather(pos, order);
        gather(vel, order);
        gather(ang_vel, order);
        gather(force, order);
        gather(torque, order);
        gather(radius, order);
        gather(mass, order);
        gather(kind, order);
        gather(wall_contacts, order);
        gather(id, order);
    }

    /// The current index of each identity: `index_of_id()[id] = particle`.
    pub fn index_of_id(&self) -> Vec<u32> {
        crate::ordering::inverse(&self.id)
    }

    /// Moment of inertia of a solid sphere, 2/5·m·a² [kg m²].
    #[inline]
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass[i] * self.radius[i] * self.radius[i]
    }

    pub fn is_mobile(&self, i: usize) -> bool {
        self.kind[i] == Kind::Mobile
    }

    /// Number of mobile particles.
    pub fn mobile_count(&self) -> usize {
        self.kind.iter().filter(|&&k| k == Kind::Mobile).count()
    }

    /// Index of `wall` in [`Particles::wall_contacts`].
    pub fn wall_slot(wall: Wall) -> usize {
        match wall {
            Wall::Inner => 0,
            Wall::Outer => 1,
            Wall::Bottom => 2,
        }
    }
}

#[cfg(test)]
impl Particles {
    /// `count` mobile particles of radius 0.4-0.8 mm (2000 kg/m³) at random places of a
    /// wedge of `opening` \[rad\], radii in `r` and heights in `z` \[m\], overlapping freely:
    /// the random packings of unit tests.
    pub fn random_in_wedge(
        count: usize,
        opening: f64,
        r: std::ops::Range<f64>,
        z: std::ops::Range<f64>,
        rng: &mut impl rand::Rng,
    ) -> Self {
        let mut p = Self::default();
        for _ in 0..count {
            let (r, t) = (rng.random_range(r.clone()), rng.random_range(0.0..opening));
            let x = DVec3::new(r * t.cos(), r * t.sin(), rng.random_range(z.clone()));
            p.push(x, rng.random_range(4e-4..8e-4), 2000.0);
        }
        p
    }
}
