//! Force evaluation: every pair of the Verlet list, then every particle's walls, gravity
//! and the sum of its pair forces.
//!
//! Pairs are evaluated independently in parallel and written to their own slot; each
//! particle then sums its slots in a fixed order. No atomics, no locks, and the result is
//! bit-identical for any number of threads.

use glam::DVec3;
use rayon::prelude::*;

use crate::contact::{
    ContactKinematics, ContactLaw, ContactState, ContactStatesMut, KinematicsLanes, Law, with_law,
};
use crate::geometry::{Cell, Wall};
use crate::integrator::{Drift, half_kick};
use crate::lanes::{self, LANES, Lanes, Mask, RotationLanes, V3Lanes};
use crate::neighbor::{IN_BLOCK, NeighborList, Pair, PairPassView};
use crate::particles::{Kind, Particles};

/// What one pair contributes, in the frame of particle i. Kept small (64 bytes): it is
/// written and read once per pair and step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Force on particle i \[N\]; particle j gets −R(−kΘ)·force.
    pub force: DVec3,
    /// n × f_t \[N\]; the torque on either partner is −arm·(n × f_t) ([`crate::contact::ContactForce::torque`]).
    pub n_cross_ft: DVec3,
    /// Signed hysteretic normal force (positive repulsive, no damping) \[N\]; 0 when not
    /// touching.
    pub normal_force: f64,
    /// Overlap \[m\]; <= 0 when not touching.
    pub overlap: f64,
}

/// What a pair hands to its second partner j, already in j's frame: force and torque on j.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reaction {
    /// Force on j \[N\].
    pub force: DVec3,
    /// Torque on j [N m].
    pub torque: DVec3,
}

/// The reaction slots, written by the pair-pass tasks at scattered places.
///
/// Sound because the slots of `NeighborList::second_slot` are a permutation of the pairs
/// that cross blocks: every such pair writes one slot that no other pair writes, and the
/// slots are read only after the pair pass has joined. A scattered write (buffered by the
/// CPU) replaces the scattered read the gather pass would otherwise stall on.
#[derive(Clone, Copy)]
struct ReactionSlots(*mut Reaction, usize);
// SAFETY: see the type's documentation; tasks write disjoint slots.
unsafe impl Send for ReactionSlots {}
unsafe impl Sync for ReactionSlots {}

impl ReactionSlots {
    /// Writes slot `slot` (bounds checked).
    ///
    /// # Safety
    /// No other write to `slot` may happen during the pass and nothing may read the slots
    /// until the pass has joined: the caller writes only slot `second_slot[g]` of its own
    /// pair g, and those slots are a permutation (`NeighborList::build` makes them so).
    #[inline]
    unsafe fn write(&self, slot: usize, r: Reaction) {
        assert!(slot < self.1);
        // SAFETY: in bounds (checked); exclusive by the caller's contract.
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
#[cfg(test)]
type Body = (DVec3, DVec3, DVec3, f64);
/// The particle arrays a pair reads its partner from.
type Bodies<'a> = (&'a [DVec3], &'a [DVec3], &'a [DVec3], &'a [f64]);

/// Evaluates one pair: particle i (its data in `body_i`) against R(k·Θ)·x_j;
/// `d_eff` is the pair's effective diameter. The scalar statement of what the lanes of
/// [`PairPass`] compute, kept as their test oracle.
#[cfg(test)]
#[allow(clippy::too_many_arguments)]
fn pair_force(
    body_i: Body,
    bodies: Bodies,
    cell: &Cell,
    law: &Law,
    pair: Pair,
    d_eff: f64,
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
        d_eff,
        relative_velocity,
    };
    let crate::contact::ContactForce {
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
/// as a particle of infinite radius: d_eff = 2a. `held` says whether `states` may hold a
/// history (false: all three are fresh, every bit zero), so that the ~90 % of particles
/// away from every wall never touch their 96 bytes of wall history.
#[allow(clippy::too_many_arguments)]
#[inline]
fn wall_forces<L: ContactLaw>(
    x: DVec3,
    v: DVec3,
    w: DVec3,
    a: f64,
    states: &mut [ContactState; 3],
    held: &mut bool,
    cell: &Cell,
    law: &L,
    omega: f64,
    dt: f64,
) -> (DVec3, DVec3) {
    let mut force = DVec3::ZERO;
    let mut torque = DVec3::ZERO;
    // Most particles touch no wall: one square root decides that for all three.
    let r = x.truncate().length();
    if x.z >= a && r - cell.inner_radius >= a && cell.outer_radius - r >= a {
        if *held {
            *states = [ContactState::default(); 3];
            *held = false;
        }
        return (force, torque);
    }
    *held = true;
    let d_eff = 2.0 * a;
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
            d_eff,
            relative_velocity,
        };
        let out = law.evaluate(&kin, state, dt);
        force += out.force;
        torque += out.torque(arm);
    }
    (force, torque)
}

/// What every block of the pair pass reads, and where it writes reactions.
struct PairPass<'a, L> {
    bodies: Bodies<'a>,
    cell: &'a Cell,
    /// A copy, so that the law's constants are plainly invariant in the block's loop.
    law: L,
    pairs: &'a [Pair],
    d_eff: &'a [f64],
    first_start: &'a [u32],
    second_slot: &'a [u32],
    slots: ReactionSlots,
    dt: f64,
}

impl<L: ContactLaw> PairPass<'_, L> {
    /// The pairs of the block in groups of [`LANES`]: gather the partners (rotated into
    /// i's frame), load the group's history (consecutive pairs, so a few vector loads),
    /// evaluate geometry and law in lanes, store the history back, then hand out, pair by
    /// pair in list order, record, own force and reaction. The lanes compute exactly what
    /// `pair_force` (the scalar test oracle) computes for one pair.
    fn run_block(
        &self,
        lo: usize,
        fc: &mut [DVec3],
        tc: &mut [DVec3],
        mut s_block: ContactStatesMut,
        mut o_block: Option<&mut [PairForce]>,
    ) {
        let (pos, vel, ang_vel, radius) = self.bodies;
        let pairs = self.pairs;
        let base = self.first_start[lo] as usize;
        let end = self.first_start[lo + fc.len()] as usize;
        fc.fill(DVec3::ZERO);
        tc.fill(DVec3::ZERO);
        for g0 in (base..end).step_by(LANES) {
            let count = LANES.min(end - g0);
            // Lanes past the block's last pair repeat it and are masked out.
            let g: [usize; LANES] = std::array::from_fn(|l| g0 + l.min(count - 1));
            let pair = g.map(|g| pairs[g]);
            let (i, j) = (pair.map(|p| p.i as usize), pair.map(|p| p.j as usize));
            let (xi, vi, wi) = (
                V3Lanes::gather(pos, &i),
                V3Lanes::gather(vel, &i),
                V3Lanes::gather(ang_vel, &i),
            );
            let (mut xj, mut vj, mut wj) = (
                V3Lanes::gather(pos, &j),
                V3Lanes::gather(vel, &j),
                V3Lanes::gather(ang_vel, &j),
            );
            let (ai, aj) = (lanes::gather(radius, &i), lanes::gather(radius, &j));
            // Partners across the periodic plane, rotated into i's frame, R(kΘ). Few
            // groups have one, so this branch is predictable; within such a group the
            // other lanes turn by the identity (c = 1, s = 0), which leaves them unchanged.
            let periodic = pair.iter().any(|p| p.image != 0);
            if periodic {
                let rot = self.rotations(pair.map(|p| p.image));
                (xj, vj, wj) = (rot.apply(xj), rot.apply(vj), rot.apply(wj));
            }
            let d = xi - xj;
            let dist2 = d.dot(d);
            let reach = ai + aj;
            let touching = dist2.cmp_lt(reach * reach).and(Mask::first(count));
            let dist = dist2.sqrt();
            let overlap = reach - dist;
            let applied = touching.and(overlap.cmp_gt(Lanes::splat(0.0)));
            let n = d.scale(Lanes::splat(1.0) / dist);
            let half = Lanes::splat(0.5);
            let arm_i = ai - half * overlap;
            let arm_j = aj - half * overlap;
            let relative_velocity = vi - wi.cross(n).scale(arm_i) - (vj + wj.cross(n).scale(arm_j));
            let kin = KinematicsLanes {
                normal: n,
                overlap,
                d_eff: Lanes::load(&self.d_eff[g0..], count),
                relative_velocity,
            };
            let mut state = s_block.load_lanes(g0 - base, count);
            let out = self.law.evaluate(&kin, &mut state, self.dt);
            // History: the law's update where touching, a fresh start elsewhere.
            state.delta_max = state.delta_max.masked(touching);
            state.xi = state.xi.masked(touching);
            s_block.store_lanes(g0 - base, count, &state);
            // Contributions, zero where nothing acts: adding a zero leaves a sum's bits
            // alone (no sum of forces is ever −0), so the lanes need no branch.
            let f_i = out.force.masked(applied);
            let ncf = out.n_cross_ft.masked(applied);
            let (t_i, t_j) = (ncf.scale(arm_i), ncf.scale(arm_j));
            // The reaction on j, back from i's frame to j's: R(−kΘ).
            let (r_f, r_t) = if periodic {
                let back = self.rotations(pair.map(|p| -p.image));
                (-back.apply(f_i), -back.apply(t_j))
            } else {
                (-f_i, -t_j)
            };
            let (f_i, t_i, r_f, r_t) = (f_i.split(), t_i.split(), r_f.split(), r_t.split());
            if let Some(records) = o_block.as_deref_mut() {
                let force = out.force.masked(touching).to_lanes();
                let n_cross_ft = out.n_cross_ft.masked(touching).to_lanes();
                let normal_force = out.normal_force.masked(touching).to_array();
                let overlap = overlap.to_array();
                for l in 0..count {
                    records[g0 + l - base] = PairForce {
                        force: force[l],
                        n_cross_ft: n_cross_ft[l],
                        normal_force: normal_force[l],
                        overlap: overlap[l],
                    };
                }
            }
            // Hand out, pair by pair in list order: own force, reaction.
            let mut hand_out = |l: usize| {
                let q = i[l] - lo;
                fc[q] += f_i.get(l);
                tc[q] -= t_i.get(l);
                match self.second_slot[g0 + l] {
                    // The partner is in this block: hand the reaction over at once.
                    IN_BLOCK => {
                        let q = j[l] - lo;
                        fc[q] += r_f.get(l);
                        tc[q] += r_t.get(l);
                    }
                    // Every slot is written, with zero where nothing touches.
                    // SAFETY: this pair's own slot, of a permutation (the list's build),
                    // and read only by the gather pass after this pass has joined.
                    slot => unsafe {
                        self.slots.write(
                            slot as usize,
                            Reaction {
                                force: r_f.get(l),
                                torque: r_t.get(l),
                            },
                        )
                    },
                }
            };
            // Full groups with a constant trip count, which the compiler unrolls.
            if count == LANES {
                (0..LANES).for_each(&mut hand_out);
            } else {
                (0..count).for_each(&mut hand_out);
            }
        }
    }

    /// The rotations R(kΘ) of a group's image numbers, in lanes.
    #[inline(always)]
    fn rotations(&self, images: [i8; LANES]) -> RotationLanes {
        let rot = images.map(|k| self.cell.image(k));
        RotationLanes {
            cos: Lanes::new(rot.map(|r| r.cos)),
            sin: Lanes::new(rot.map(|r| r.sin)),
        }
    }
}

/// Evaluates all pairs, writing their records into `records` if given (resized to the
/// list; measurement needs them, a plain step does not), then sets every particle's force
/// and torque and, if `kick` > 0, applies the half kick v += F/m·kick to mobile particles.
/// Glued particles get the force the mobile ones exert on them (for measuring wall
/// stresses) but no wall forces or gravity.
///
/// Two passes. The pair pass runs over blocks of particles i and evaluates the pairs
/// (i, j) that i owns (pairs are sorted by i), adding their forces to i at once and the
/// reaction to j, if j is in the same block, or else writing it into j's reaction slot.
/// The gather pass adds, per particle, its reaction slots (contiguous), then walls,
/// gravity and the kick. Every particle sums its terms in the same fixed order (the
/// block's pairs in list order, then the slots in pair order, then walls), and the blocks
/// depend on the bed only, so results are identical for any thread count. `reactions` is
/// scratch space; `wall_held[p]` says whether particle p's wall history may be non-zero
/// (see [`wall_held`]), and is kept so.
///
/// With `next`, the gather goes on, particle by particle, with the next step's half kick
/// and drift ([`Drift::particle`]; nothing else reads a particle's position or velocity
/// once the pair pass has joined) and returns the largest squared displacement, as
/// [`crate::integrator::kick_drift`] would; without, it returns 0.
#[allow(clippy::too_many_arguments)]
pub fn compute_forces(
    particles: &mut Particles,
    neighbors: &mut NeighborList,
    records: Option<&mut Vec<PairForce>>,
    reactions: &mut Vec<Reaction>,
    wall_held: &mut [bool],
    cell: &Cell,
    law: &Law,
    env: Environment,
    dt: f64,
    kick: f64,
    next: Option<&Drift>,
) -> f64 {
    with_law!(law, l => forces_of(
        particles, neighbors, records, reactions, wall_held, cell, l, env, dt, kick, next
    ))
}

/// [`compute_forces`] for one law, compiled once per law.
#[allow(clippy::too_many_arguments)]
fn forces_of<L: ContactLaw>(
    particles: &mut Particles,
    neighbors: &mut NeighborList,
    records: Option<&mut Vec<PairForce>>,
    reactions: &mut Vec<Reaction>,
    wall_held: &mut [bool],
    cell: &Cell,
    law: &L,
    env: Environment,
    dt: f64,
    kick: f64,
    next: Option<&Drift>,
) -> f64 {
    assert_eq!(wall_held.len(), particles.len(), "a wall flag per particle");
    let mut records = records.map(|r| {
        r.resize(neighbors.pairs.len(), PairForce::default());
        &mut r[..]
    });
    reactions.resize(neighbors.cross_pairs(), Reaction::default());
    // A block owns its particles' first pairs and the reactions between its particles.
    let block = neighbors.block().max(1);
    let slots = ReactionSlots(reactions.as_mut_ptr(), reactions.len());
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
        ..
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
        let mut jobs = Vec::with_capacity(force.len().div_ceil(block));
        let mut st = states;
        for (b, (fc, tc)) in force
            .chunks_mut(block)
            .zip(torque.chunks_mut(block))
            .enumerate()
        {
            let lo = b * block;
            let hi = lo + fc.len();
            let len = (first_start[hi] - first_start[lo]) as usize;
            let (s_head, s_tail) = st.split_at_mut(len);
            st = s_tail;
            let o_head = records.as_mut().map(|r| {
                let (head, tail) = std::mem::take(r).split_at_mut(len);
                *r = tail;
                head
            });
            jobs.push((lo, fc, tc, s_head, o_head));
        }
        let pass = PairPass {
            bodies: (pos, vel, ang_vel, radius),
            cell,
            law: *law,
            pairs,
            d_eff,
            first_start,
            second_slot,
            slots,
            dt,
        };
        jobs.into_par_iter()
            .for_each(|(lo, fc, tc, s_block, o_block)| {
                pass.run_block(lo, fc, tc, s_block, o_block)
            });
    }

    let second_start = &neighbors.second_start[..];
    let reactions: &[Reaction] = reactions;
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .zip(wall_contacts.par_iter_mut().zip(wall_held.par_iter_mut()))
        .zip(pos.par_iter_mut())
        .zip(vel.par_iter_mut().zip(ang_vel.par_iter_mut()))
        .enumerate()
        .with_min_len(64)
        .map(|(p, ((((f, t), (wall_states, held)), x), (v, w)))| {
            let a = radius[p];
            let m = mass[p];
            let mut fp = *f;
            let mut tp = *t;
            for r in &reactions[second_start[p] as usize..second_start[p + 1] as usize] {
                fp += r.force;
                tp += r.torque;
            }
            if kind[p] == Kind::Mobile {
                let (fw, tw) =
                    wall_forces(*x, *v, *w, a, wall_states, held, cell, law, env.omega, dt);
                fp += fw - DVec3::new(0.0, 0.0, m * env.gravity) - env.damping * m * *v;
                tp += tw - env.damping * 0.4 * m * a * a * *w;
                if kick > 0.0 {
                    half_kick(v, w, fp, tp, m, a, kick);
                }
            }
            *f = fp;
            *t = tp;
            next.map_or(0.0, |d| d.particle(p, kind[p], x, v, w, fp, tp, m, a))
        })
        .reduce(|| 0.0, f64::max)
}

/// For every particle, whether any of its wall histories has a bit set: the flags that
/// [`compute_forces`] keeps, for a state whose histories were set elsewhere (loaded,
/// renumbered, edited).
pub fn wall_held(particles: &Particles) -> Vec<bool> {
    let fresh = |s: &ContactState| {
        s.delta_max.to_bits() == 0 && s.xi.to_array().iter().all(|c| c.to_bits() == 0)
    };
    particles
        .wall_contacts
        .par_iter()
        .map(|states| !states.iter().all(fresh))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Linear, Luding};
    use rand::{Rng, SeedableRng};

    /// A dense random packing of a 30° wedge (overlaps of every depth, pairs across the
    /// periodic plane), random motion and history: the lane kernel writes exactly the
    /// records and history the scalar [`pair_force`] gives, pair by pair, and every
    /// particle the sum of its pairs.
    #[test]
    fn lane_kernel_matches_the_scalar_pair_bits() {
        let cell = Cell::new(0.01, 0.02, 0.03, 30f64.to_radians());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut p =
            Particles::random_in_wedge(1500, cell.opening, 0.0115..0.0285, 0.001..0.005, &mut rng);
        let v = |rng: &mut rand_chacha::ChaCha8Rng| {
            DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5
        };
        for i in 0..p.len() {
            p.vel[i] = 0.1 * v(&mut rng);
            p.ang_vel[i] = 50.0 * v(&mut rng);
        }
        let luding = Luding {
            k1: 100.0,
            kp: 500.0,
            kc: 200.0,
            phi_f: 0.05,
            gamma_n: 2e-3,
            kt: 28.0,
            gamma_t: 5e-4,
            mu: 0.5,
        };
        let linear = Linear {
            k: 300.0,
            gamma_n: 2e-3,
            kt: 28.0,
            gamma_t: 5e-4,
            mu: 0.5,
        };
        for law in [Law::from(luding), Law::from(linear)] {
            kernel_matches_scalar(&p, &cell, &law, luding.delta_star_per_diameter(), &mut rng);
        }
    }

    fn kernel_matches_scalar(
        p: &Particles,
        cell: &Cell,
        law: &Law,
        ds_per_d: f64,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) {
        let v = |rng: &mut rand_chacha::ChaCha8Rng| {
            DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5
        };
        let mut list = NeighborList::build(p, cell, 1e-4, None);
        for k in 0..list.pairs.len() {
            let s = ContactState {
                delta_max: list.d_eff[k] * ds_per_d * rng.random_range(0.0..1.0),
                xi: 1e-5 * v(rng),
            };
            list.states.set(k, s);
        }
        let before = list.states.clone();
        let env = Environment {
            gravity: 0.0,
            omega: 0.0,
            damping: 0.0,
        };
        let (mut out, mut reactions) = (Vec::new(), Vec::new());
        let mut q = p.clone();
        compute_forces(
            &mut q,
            &mut list,
            Some(&mut out),
            &mut reactions,
            &mut wall_held(p),
            cell,
            law,
            env,
            1e-5,
            0.0,
            None,
        );
        let bodies = (&p.pos[..], &p.vel[..], &p.ang_vel[..], &p.radius[..]);
        let (mut touching, mut periodic) = (0, 0);
        for (k, pair) in list.pairs.iter().enumerate() {
            let i = pair.i as usize;
            let mut state = before.get(k);
            let want = pair_force(
                (p.pos[i], p.vel[i], p.ang_vel[i], p.radius[i]),
                bodies,
                cell,
                law,
                *pair,
                list.d_eff[k],
                &mut state,
                1e-5,
            );
            assert_eq!(out[k], want, "pair {k}: {pair:?}");
            assert_eq!(list.states.get(k), state, "pair {k}: {pair:?}");
            touching += (want.overlap > 0.0) as usize;
            periodic += (want.overlap > 0.0 && pair.image != 0) as usize;
        }
        assert!(touching > 1000 && periodic > 10, "{touching} {periodic}");

        // Every particle got its own pairs' forces and the reactions of the others, in
        // its frame, whether handed over inside a block or through a slot (no particle
        // reaches a wall: they are 1.5 mm from the cylinders and 1 mm above the bottom,
        // and at most 0.8 mm in radius).
        let mut want = vec![(DVec3::ZERO, DVec3::ZERO); p.len()];
        for (pair, o) in list.pairs.iter().zip(&out) {
            if o.overlap <= 0.0 {
                continue;
            }
            let (i, j) = (pair.i as usize, pair.j as usize);
            let back = cell.image(-pair.image);
            want[i].0 += o.force;
            want[i].1 -= (p.radius[i] - 0.5 * o.overlap) * o.n_cross_ft;
            want[j].0 -= back.apply(o.force);
            want[j].1 -= back.apply((p.radius[j] - 0.5 * o.overlap) * o.n_cross_ft);
        }
        let scale = want.iter().map(|w| w.0.length()).fold(0.0, f64::max);
        let torque_scale = want.iter().map(|w| w.1.length()).fold(0.0, f64::max);
        for (k, (f, t)) in want.iter().enumerate() {
            assert!((q.force[k] - *f).length() <= 1e-12 * scale, "particle {k}");
            assert!(
                (q.torque[k] - *t).length() <= 1e-12 * torque_scale,
                "particle {k}"
            );
        }
        let crossing = list.cross_pairs();
        assert!(
            crossing > 100 && crossing < list.pairs.len(),
            "both kinds of hand-over: {crossing}"
        );
    }
}
