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
use crate::integrator::half_kick;
use crate::neighbor::{NeighborList, Pair};
use crate::particles::{Kind, Particles};

/// What one pair contributes, in the frame of particle i. Kept small (64 bytes): it is
/// written and read once per pair and step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Force on particle i [N]; particle j gets −R(−kΘ)·force.
    pub force: DVec3,
    /// n × f_t [N]; the torque on either partner is −arm·(n × f_t) ([`ContactForce::torque`]).
    pub n_cross_ft: DVec3,
    /// Signed hysteretic normal force (positive repulsive, no damping) [N]; 0 when not
    /// touching.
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

/// Evaluates one pair: particle i against R(k·Θ)·x_j; `ds_per_d` is δmax^p per unit
/// effective diameter and `d_eff` the pair's effective diameter.
#[allow(clippy::too_many_arguments)]
#[inline]
fn pair_force(
    particles: &Particles,
    cell: &Cell,
    law: &ContactLaw,
    pair: Pair,
    d_eff: f64,
    ds_per_d: f64,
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
            overlap: reach - dist2.sqrt(),
            ..PairForce::default()
        };
    }
    let dist = dist2.sqrt();
    let overlap = reach - dist;
    let n = d * (1.0 / dist);
    let arm_i = ai - 0.5 * overlap;
    let arm_j = aj - 0.5 * overlap;
    let vj = rot.apply(particles.vel[j]);
    let wj = rot.apply(particles.ang_vel[j]);
    let relative_velocity =
        particles.vel[i] - arm_i * particles.ang_vel[i].cross(n) - (vj + arm_j * wj.cross(n));
    let kin = ContactKinematics {
        normal: n,
        overlap,
        delta_star: ds_per_d * d_eff,
        relative_velocity,
    };
    let ContactForce {
        force,
        n_cross_ft,
        normal_force,
    } = law.evaluate(&kin, state, dt);
    PairForce {
        force,
        n_cross_ft,
        normal_force,
        overlap,
    }
}

/// Force and torque of the three smooth walls on a mobile particle at `x` with velocity
/// `v`, angular velocity `w` and radius `a`, updating its wall contact history. A wall acts
/// as a particle of infinite radius: d_eff = 2a.
#[allow(clippy::too_many_arguments)]
#[inline]
fn wall_forces(
    x: DVec3,
    v: DVec3,
    w: DVec3,
    a: f64,
    states: &mut [ContactState; 3],
    cell: &Cell,
    law: &ContactLaw,
    omega: f64,
    dt: f64,
) -> (DVec3, DVec3) {
    let mut force = DVec3::ZERO;
    let mut torque = DVec3::ZERO;
    let delta_star = law.delta_star(2.0 * a);
    for (slot, wall) in Wall::ALL.into_iter().enumerate() {
        let state = &mut states[slot];
        let Some((overlap, n)) = cell.wall_contact(wall, x, a) else {
            *state = ContactState::default();
            continue;
        };
        let arm = a - 0.5 * overlap;
        let contact_point = x - arm * n;
        let relative_velocity =
            v - arm * w.cross(n) - cell.wall_velocity(wall, contact_point, omega);
        let kin = ContactKinematics {
            normal: n,
            overlap,
            delta_star,
            relative_velocity,
        };
        let out = law.evaluate(&kin, state, dt);
        force += out.force;
        torque += out.torque(arm);
    }
    (force, torque)
}

/// Evaluates all pairs into `out` (resized to the list), then sets every particle's force
/// and torque and, if `kick` > 0, applies the half kick v += F/m·kick to mobile particles.
/// Glued particles get the force the mobile ones exert on them (for measuring wall
/// stresses) but no wall forces or gravity.
#[allow(clippy::too_many_arguments)]
pub fn compute_forces(
    particles: &mut Particles,
    neighbors: &mut NeighborList,
    out: &mut Vec<PairForce>,
    cell: &Cell,
    law: &ContactLaw,
    env: Environment,
    dt: f64,
    kick: f64,
) {
    out.resize(neighbors.pairs.len(), PairForce::default());
    {
        let parts: &Particles = particles;
        let ds_per_d = law.delta_star_per_diameter();
        neighbors
            .pairs
            .par_iter()
            .zip(neighbors.d_eff.par_iter())
            .zip(neighbors.states.par_iter_mut())
            .zip(out.par_iter_mut())
            .with_min_len(256)
            .for_each(|(((pair, d_eff), state), slot)| {
                *slot = pair_force(parts, cell, law, *pair, *d_eff, ds_per_d, state, dt);
            });
    }

    let list: &NeighborList = neighbors;
    let pair_out: &[PairForce] = out;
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
    } = particles;
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .zip(wall_contacts.par_iter_mut())
        .zip(vel.par_iter_mut().zip(ang_vel.par_iter_mut()))
        .enumerate()
        .with_min_len(64)
        .for_each(|(p, (((f, t), wall_states), (v, w)))| {
            let a = radius[p];
            let mut fp = DVec3::ZERO;
            let mut tp = DVec3::ZERO;
            for o in &pair_out[list.first_start[p] as usize..list.first_start[p + 1] as usize] {
                if o.overlap > 0.0 {
                    fp += o.force;
                    tp -= (a - 0.5 * o.overlap) * o.n_cross_ft;
                }
            }
            let second =
                &list.by_second[list.second_start[p] as usize..list.second_start[p + 1] as usize];
            for &k in second {
                let o = &pair_out[k as usize];
                if o.overlap > 0.0 {
                    // Back from i's frame to j's: R(−kΘ).
                    let back = cell.image(-list.pairs[k as usize].image);
                    fp -= back.apply(o.force);
                    tp -= back.apply((a - 0.5 * o.overlap) * o.n_cross_ft);
                }
            }
            if kind[p] == Kind::Mobile {
                let m = mass[p];
                let (fw, tw) =
                    wall_forces(pos[p], *v, *w, a, wall_states, cell, law, env.omega, dt);
                fp += fw - DVec3::new(0.0, 0.0, m * env.gravity) - env.damping * m * *v;
                tp += tw - env.damping * 0.4 * m * a * a * *w;
                if kick > 0.0 {
                    half_kick(v, w, fp, tp, m, a, kick);
                }
            }
            *f = fp;
            *t = tp;
        });
}
