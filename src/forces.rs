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
use crate::neighbor::{NeighborList, Pair, PairPassView};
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

/// What a pair hands to its second partner j, already in j's frame: force and torque on j.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reaction {
    /// Force on j [N].
    pub force: DVec3,
    /// Torque on j [N m].
    pub torque: DVec3,
}

/// The reaction slots, written by the pair-pass tasks at scattered places.
///
/// Sound because `NeighborList::second_slot` is a permutation of the pairs: every pair
/// writes one slot that no other pair writes, and the slots are read only after the pair
/// pass has joined. A scattered write (buffered by the CPU) replaces the scattered read
/// the gather pass would otherwise stall on.
#[derive(Clone, Copy)]
struct ReactionSlots(*mut Reaction, usize);
// SAFETY: see the type's documentation; tasks write disjoint slots.
unsafe impl Send for ReactionSlots {}
unsafe impl Sync for ReactionSlots {}

impl ReactionSlots {
    #[inline]
    fn write(&self, slot: usize, r: Reaction) {
        assert!(slot < self.1);
        // SAFETY: in bounds (checked) and written by this pair only (a permutation).
        unsafe { self.0.add(slot).write(r) }
    }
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

/// Particle data of one side of a pair: position, velocity, angular velocity, radius.
type Body = (DVec3, DVec3, DVec3, f64);
/// The particle arrays a pair reads its partner from.
type Bodies<'a> = (&'a [DVec3], &'a [DVec3], &'a [DVec3], &'a [f64]);

/// Evaluates one pair: particle i (its data in `body_i`) against R(k·Θ)·x_j;
/// `delta_star` is the pair's δmax^p.
#[allow(clippy::too_many_arguments)]
#[inline]
fn pair_force(
    body_i: Body,
    bodies: Bodies,
    cell: &Cell,
    law: &ContactLaw,
    pair: Pair,
    delta_star: f64,
    state: &mut ContactState,
    dt: f64,
) -> PairForce {
    let (xi, vi, wi, ai) = body_i;
    let (pos, vel, ang_vel, radius) = bodies;
    let j = pair.j as usize;
    let rot = cell.image(pair.image);
    let periodic = pair.image != 0;
    let xj = if periodic { rot.apply(pos[j]) } else { pos[j] };
    let d = xi - xj;
    let aj = radius[j];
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
    let (vj, wj) = if periodic {
        (rot.apply(vel[j]), rot.apply(ang_vel[j]))
    } else {
        (vel[j], ang_vel[j])
    };
    let relative_velocity = vi - arm_i * wi.cross(n) - (vj + arm_j * wj.cross(n));
    let kin = ContactKinematics {
        normal: n,
        overlap,
        delta_star,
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
    // Most particles touch no wall: one square root decides that for all three.
    let r = x.truncate().length();
    if x.z >= a && r - cell.inner_radius >= a && cell.outer_radius - r >= a {
        *states = [ContactState::default(); 3];
        return (force, torque);
    }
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

/// Particles per task of the pair pass: a block owns its particles' first-pair slots.
const BLOCK: usize = 64;

/// Evaluates all pairs into `out` (resized to the list), then sets every particle's force
/// and torque and, if `kick` > 0, applies the half kick v += F/m·kick to mobile particles.
/// Glued particles get the force the mobile ones exert on them (for measuring wall
/// stresses) but no wall forces or gravity.
///
/// Two passes. The pair pass runs over blocks of particles i and evaluates the pairs
/// (i, j) that i owns (pairs are sorted by i), summing their forces on i at once and
/// writing the reaction on j into j's reaction slot. The gather pass adds, per particle,
/// its reaction slots (contiguous), then walls, gravity and the kick. Every particle sums
/// its terms in the same fixed order (own pairs, then reactions in pair order, then
/// walls), so results are identical for any thread count. `reactions` is scratch space.
#[allow(clippy::too_many_arguments)]
pub fn compute_forces(
    particles: &mut Particles,
    neighbors: &mut NeighborList,
    out: &mut Vec<PairForce>,
    reactions: &mut Vec<Reaction>,
    cell: &Cell,
    law: &ContactLaw,
    env: Environment,
    dt: f64,
    kick: f64,
) {
    out.resize(neighbors.pairs.len(), PairForce::default());
    reactions.resize(neighbors.pairs.len(), Reaction::default());
    let slots = ReactionSlots(reactions.as_mut_ptr(), reactions.len());
    let ds_per_d = law.delta_star_per_diameter();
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
    {
        let (pos, vel, ang_vel, radius) = (&pos[..], &vel[..], &ang_vel[..], &radius[..]);
        let PairPassView {
            pairs,
            states,
            d_eff,
            first_start,
            second_slot,
        } = neighbors.pair_pass_view();
        // Split the pair arrays at block boundaries, so that each block gets its own
        // mutable slices of history and records.
        let mut jobs = Vec::with_capacity(force.len().div_ceil(BLOCK));
        let (mut st, mut ou): (&mut [ContactState], &mut [PairForce]) = (states, out);
        for (b, (fc, tc)) in force
            .chunks_mut(BLOCK)
            .zip(torque.chunks_mut(BLOCK))
            .enumerate()
        {
            let lo = b * BLOCK;
            let hi = lo + fc.len();
            let len = (first_start[hi] - first_start[lo]) as usize;
            let (s_head, s_tail) = std::mem::take(&mut st).split_at_mut(len);
            let (o_head, o_tail) = std::mem::take(&mut ou).split_at_mut(len);
            st = s_tail;
            ou = o_tail;
            jobs.push((lo, fc, tc, s_head, o_head));
        }
        jobs.into_par_iter()
            .for_each(|(lo, fc, tc, s_block, o_block)| {
                let base = first_start[lo] as usize;
                for (q, (f, t)) in fc.iter_mut().zip(tc.iter_mut()).enumerate() {
                    let i = lo + q;
                    let range = first_start[i] as usize - base..first_start[i + 1] as usize - base;
                    let (xi, vi, wi, ai) = (pos[i], vel[i], ang_vel[i], radius[i]);
                    let mut fp = DVec3::ZERO;
                    let mut tp = DVec3::ZERO;
                    for k in range {
                        let g = base + k;
                        let o = pair_force(
                            (xi, vi, wi, ai),
                            (pos, vel, ang_vel, radius),
                            cell,
                            law,
                            pairs[g],
                            d_eff[g] * ds_per_d,
                            &mut s_block[k],
                            dt,
                        );
                        let mut reaction = Reaction::default();
                        if o.overlap > 0.0 {
                            fp += o.force;
                            tp -= (ai - 0.5 * o.overlap) * o.n_cross_ft;
                            let pair = pairs[g];
                            let arm_j = radius[pair.j as usize] - 0.5 * o.overlap;
                            reaction = match pair.image {
                                0 => Reaction {
                                    force: -o.force,
                                    torque: -(arm_j * o.n_cross_ft),
                                },
                                image => {
                                    // Back from i's frame to j's: R(−kΘ).
                                    let back = cell.image(-image);
                                    Reaction {
                                        force: -back.apply(o.force),
                                        torque: -back.apply(arm_j * o.n_cross_ft),
                                    }
                                }
                            };
                        }
                        slots.write(second_slot[g] as usize, reaction);
                        o_block[k] = o;
                    }
                    *f = fp;
                    *t = tp;
                }
            });
    }

    let second_start = &neighbors.second_start[..];
    let reactions: &[Reaction] = reactions;
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .zip(wall_contacts.par_iter_mut())
        .zip(vel.par_iter_mut().zip(ang_vel.par_iter_mut()))
        .enumerate()
        .with_min_len(64)
        .for_each(|(p, (((f, t), wall_states), (v, w)))| {
            let a = radius[p];
            let mut fp = *f;
            let mut tp = *t;
            for r in &reactions[second_start[p] as usize..second_start[p + 1] as usize] {
                fp += r.force;
                tp += r.torque;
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
