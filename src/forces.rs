//! Force evaluation: every pair of the Verlet list, then every particle's walls, gravity
//! and the sum of its pair forces.
//!
//! Pairs are evaluated independently in parallel and written to their own slot; each
//! particle then sums its slots in a fixed order. No atomics, no locks, and the result is
//! bit-identical for any number of threads.

use glam::DVec3;
use rayon::prelude::*;

use crate::contact::{ContactForce, ContactKinematics, ContactLaw, ContactState};
use crate::geometry::{Cell, Wall};
use crate::neighbor::{NeighborList, Pair};
use crate::particles::{Kind, Particles};

/// What one pair contributes, with its scalar normal force and overlap kept for measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Force on particle i [N].
    pub force_i: DVec3,
    /// Torque on particle i [N m].
    pub torque_i: DVec3,
    /// Force on particle j in j's own frame [N].
    pub force_j: DVec3,
    /// Torque on particle j in j's own frame [N m].
    pub torque_j: DVec3,
    /// Signed normal force (positive repulsive) [N]; 0 when not touching.
    pub normal_force: f64,
    /// Overlap [m]; <= 0 when not touching.
    pub overlap: f64,
}

/// External fields acting on every mobile particle.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Environment {
    /// Gravitational acceleration along −z [m/s²].
    pub gravity: f64,
    /// Rotation rate of the turning walls [rad/s].
    pub omega: f64,
    /// Background (settling) damping rate [1/s]; 0 in a sheared run.
    pub damping: f64,
}

/// Evaluates one pair: particle i against R(k·Θ)·x_j.
#[inline]
fn pair_force(
    particles: &Particles,
    cell: &Cell,
    law: &ContactLaw,
    pair: Pair,
    state: &mut ContactState,
    dt: f64,
) -> PairForce {
    let (i, j) = (pair.i as usize, pair.j as usize);
    let rot = cell.image(pair.image);
    let xj = rot.apply(particles.pos[j]);
    let d = particles.pos[i] - xj;
    let (ai, aj) = (particles.radius[i], particles.radius[j]);
    let dist2 = d.length_squared();
    let reach = ai + aj;
    if dist2 >= reach * reach {
        *state = ContactState::default();
        return PairForce {
            overlap: dist2.sqrt() - reach,
            ..PairForce::default()
        };
    }
    let dist = dist2.sqrt();
    let overlap = reach - dist;
    let n = d / dist;
    let arm_i = ai - 0.5 * overlap;
    let arm_j = aj - 0.5 * overlap;
    let vj = rot.apply(particles.vel[j]);
    let wj = rot.apply(particles.ang_vel[j]);
    let relative_velocity = particles.vel[i] - arm_i * particles.ang_vel[i].cross(n)
        - (vj + arm_j * wj.cross(n));
    let kin = ContactKinematics {
        normal: n,
        overlap,
        d_eff: 2.0 * ai * aj / (ai + aj),
        arm_i,
        arm_j,
        relative_velocity,
    };
    let ContactForce {
        force,
        torque_i,
        torque_j,
        normal_force,
    } = law.evaluate(&kin, state, dt);
    let back = rot.inverse();
    PairForce {
        force_i: force,
        torque_i,
        force_j: back.apply(-force),
        torque_j: back.apply(torque_j),
        normal_force,
        overlap,
    }
}

/// Force and torque of the three smooth walls on mobile particle `p`, updating its wall
/// contact history. A wall acts as a particle of infinite radius: d_eff = 2a.
#[inline]
fn wall_forces(
    particles: &Particles,
    p: usize,
    states: &mut [ContactState; 3],
    cell: &Cell,
    law: &ContactLaw,
    omega: f64,
    dt: f64,
) -> (DVec3, DVec3) {
    let x = particles.pos[p];
    let a = particles.radius[p];
    let mut force = DVec3::ZERO;
    let mut torque = DVec3::ZERO;
    for (slot, wall) in Wall::ALL.into_iter().enumerate() {
        let state = &mut states[slot];
        let Some((overlap, n)) = cell.wall_contact(wall, x, a) else {
            *state = ContactState::default();
            continue;
        };
        let arm = a - 0.5 * overlap;
        let contact_point = x - arm * n;
        let relative_velocity = particles.vel[p]
            - arm * particles.ang_vel[p].cross(n)
            - cell.wall_velocity(wall, contact_point, omega);
        let kin = ContactKinematics {
            normal: n,
            overlap,
            d_eff: 2.0 * a,
            arm_i: arm,
            arm_j: 0.0,
            relative_velocity,
        };
        let out = law.evaluate(&kin, state, dt);
        force += out.force;
        torque += out.torque_i;
    }
    (force, torque)
}

/// Evaluates all pairs into `out` (resized to the list), then sets every particle's force
/// and torque. Glued particles get the force the mobile ones exert on them (for measuring
/// wall stresses) but no wall forces or gravity.
pub fn compute_forces(
    particles: &mut Particles,
    neighbors: &mut NeighborList,
    out: &mut Vec<PairForce>,
    cell: &Cell,
    law: &ContactLaw,
    env: Environment,
    dt: f64,
) {
    out.resize(neighbors.pairs.len(), PairForce::default());
    {
        let parts: &Particles = particles;
        neighbors
            .pairs
            .par_iter()
            .zip(neighbors.states.par_iter_mut())
            .zip(out.par_iter_mut())
            .with_min_len(256)
            .for_each(|((pair, state), slot)| {
                *slot = pair_force(parts, cell, law, *pair, state, dt);
            });
    }

    let mut force = std::mem::take(&mut particles.force);
    let mut torque = std::mem::take(&mut particles.torque);
    let mut walls = std::mem::take(&mut particles.wall_contacts);
    let parts: &Particles = particles;
    let list: &NeighborList = neighbors;
    let pair_out: &[PairForce] = out;
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .zip(walls.par_iter_mut())
        .enumerate()
        .with_min_len(64)
        .for_each(|(p, ((f, t), wall_states))| {
            let mut fp = DVec3::ZERO;
            let mut tp = DVec3::ZERO;
            for k in list.first_start[p]..list.first_start[p + 1] {
                let o = &pair_out[k as usize];
                fp += o.force_i;
                tp += o.torque_i;
            }
            for &k in &list.by_second[list.second_start[p] as usize..list.second_start[p + 1] as usize] {
                let o = &pair_out[k as usize];
                fp += o.force_j;
                tp += o.torque_j;
            }
            if parts.kind[p] == Kind::Mobile {
                let (fw, tw) = wall_forces(parts, p, wall_states, cell, law, env.omega, dt);
                let m = parts.mass[p];
                fp += fw - DVec3::new(0.0, 0.0, m * env.gravity) - env.damping * m * parts.vel[p];
                tp += tw - env.damping * parts.inertia(p) * parts.ang_vel[p];
            }
            *f = fp;
            *t = tp;
        });
    particles.force = force;
    particles.torque = torque;
    particles.wall_contacts = walls;
}
