//! The simulation state and its one operation, [`Simulation::step`].

use glam::DVec3;
use rayon::prelude::*;

use crate::contact::Law;
use crate::forces::{self, Environment, PairForce, Reaction, compute_forces};
use crate::geometry::Cell;
use crate::integrator::{Drift, kick_drift};
use crate::neighbor::{Carry, NeighborList};
use crate::ordering::{self, RENUMBER_MIN};
use crate::particles::{Kind, Particles};
use crate::pool;

/// Particles, walls, contact law and contact history, advanced by velocity Verlet.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub cell: Cell,
    pub law: Law,
    pub particles: Particles,
    pub neighbors: NeighborList,
    /// Force evaluation of every pair in `neighbors` (same order) at step `records_at`:
    /// only measurement reads them, so [`Self::run_steps`] writes them in its last step
    /// only; [`Self::step`] and [`Self::run_steps`] leave them current.
    pub pair_forces: Vec<PairForce>,
    /// Step whose state `pair_forces` describe; None after a rebuild reordered the pairs.
    records_at: Option<u64>,
    /// Scratch space of the force pass (reactions handed to second partners).
    reactions: Vec<Reaction>,
    /// Whether each particle's wall history may be non-zero ([`forces::wall_held`]):
    /// derived from the particles at every run of steps, since they are public.
    wall_held: Vec<bool>,
    pub env: Environment,
    /// Time step \[s\].
    pub dt: f64,
    /// Simulated time \[s\].
    pub time: f64,
    pub steps: u64,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
}

/// How [`Simulation::rebuild_as`] numbers the particles.
pub(crate) enum Numbering {
    /// As they are.
    Keep,
    /// Along a Morton curve through space ([`ordering::morton_order`]).
    Space,
    /// `order[new] = old`, for tests of the renumbering itself.
    #[cfg(test)]
    Given(Vec<u32>),
}

/// A state that can no longer be trusted, found by [`Simulation::check_health`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "instability at step {step} (t = {time:.6} s): particle {particle} {what}; likely cause: {cause}"
)]
pub struct Instability {
    pub step: u64,
    pub time: f64,
    /// The particle's identity ([`Particles::id`]), not its current index.
    pub particle: usize,
    pub what: String,
    pub cause: String,
}

/// Scalar summary of the state, summed in a fixed order (deterministic).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// Translational + rotational kinetic energy of mobile particles \[J\].
    pub kinetic: f64,
    /// Elastic energy stored in pair and wall contacts \[J\].
    pub elastic: f64,
}

impl Simulation {
    /// Wraps the particles into the wedge, builds the neighbour list and evaluates the
    /// initial forces.
    pub fn new(
        cell: Cell,
        law: impl Into<Law>,
        particles: Particles,
        env: Environment,
        dt: f64,
        skin: f64,
    ) -> Self {
        let mut sim = Self::unbuilt(cell, law.into(), particles, env, dt, skin);
        sim.rebuild();
        sim.evaluate_forces(0.0, 0.0, true, false);
        sim
    }

    /// A simulation from a saved state: wraps and builds the neighbour list, restores the
    /// contact history and keeps the saved forces (nothing is re-evaluated).
    pub fn from_saved(
        cell: Cell,
        law: Law,
        particles: Particles,
        env: Environment,
        dt: f64,
        skin: f64,
        contacts: &[(crate::neighbor::Pair, crate::contact::ContactState)],
    ) -> Self {
        let mut sim = Self::unbuilt(cell, law, particles, env, dt, skin);
        // The saved history is keyed by the saved numbering, so that is kept here.
        sim.rebuild_as(Numbering::Keep);
        sim.neighbors.restore(contacts);
        sim.recompute_pair_records();
        sim
    }

    /// The state without a neighbour list yet (both constructors build it next).
    fn unbuilt(
        cell: Cell,
        law: Law,
        particles: Particles,
        env: Environment,
        dt: f64,
        skin: f64,
    ) -> Self {
        Self {
            cell,
            law,
            particles,
            neighbors: NeighborList::empty(skin),
            pair_forces: Vec::new(),
            records_at: None,
            reactions: Vec::new(),
            wall_held: Vec::new(),
            env,
            dt,
            time: 0.0,
            steps: 0,
            rebuilds: 0,
        }
    }

    /// One velocity-Verlet step, leaving the pair records current.
    pub fn step(&mut self) {
        self.run_steps(1);
    }

    /// Advances by `n` velocity-Verlet steps: half kick and drift, (rebuild), forces and
    /// half kick. Inside the run each force pass goes on with the next step's kick and
    /// drift, and only the last step writes the pair records (about a third of the pair
    /// pass's memory traffic), so the state is observable, records included, at the end.
    pub fn run_steps(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        let _awake = pool::WorkersAwake::new();
        self.wall_held = forces::wall_held(&self.particles);
        let drift = Drift::new(self.dt, self.env.omega, &self.neighbors.reference);
        let mut moved2 = kick_drift(&mut self.particles, &drift);
        for k in 0..n {
            if moved2 > 0.25 * self.neighbors.skin * self.neighbors.skin {
                self.rebuild();
            }
            self.time += self.dt;
            self.steps += 1;
            let last = k + 1 == n;
            moved2 = self.evaluate_forces(self.dt, 0.5 * self.dt, last, !last);
        }
    }

    /// Makes `pair_forces` describe the current state (recomputed only if stale, e.g.
    /// after a rebuild at a checkpoint), before measuring.
    pub fn ensure_pair_records(&mut self) {
        if self.records_at != Some(self.steps) {
            self.recompute_pair_records();
        }
    }

    /// Forces over a step of `dt` (0: history unchanged), then a half kick `h` (0: none),
    /// writing the pair records (of the state at step `steps`) if `records`, and going on
    /// with the next step's kick and drift if `drift_on` (returning the largest squared
    /// displacement; 0 otherwise).
    fn evaluate_forces(&mut self, dt: f64, h: f64, records: bool, drift_on: bool) -> f64 {
        if records {
            self.records_at = Some(self.steps);
        }
        // The drift reads the reference positions while the pass holds the list mutably.
        let reference = std::mem::take(&mut self.neighbors.reference);
        let drift = Drift::new(self.dt, self.env.omega, &reference);
        let moved2 = compute_forces(
            &mut self.particles,
            &mut self.neighbors,
            records.then_some(&mut self.pair_forces),
            &mut self.reactions,
            &mut self.wall_held,
            &self.cell,
            &self.law,
            self.env,
            dt,
            h,
            drift_on.then_some(&drift),
        );
        self.neighbors.reference = reference;
        moved2
    }

    /// Re-evaluates forces at the current state without advancing time (dt = 0 adds no
    /// tangential slip), e.g. after the contact law changed.
    pub fn refresh_forces(&mut self) {
        self.wall_held = forces::wall_held(&self.particles);
        self.evaluate_forces(0.0, 0.0, true, false);
    }

    /// Bytes held by the state and the force pass (particles, neighbour list with history,
    /// pair records, reactions): the memory a step touches.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of_val as bytes;
        let p = &self.particles;
        let n = &self.neighbors;
        bytes(&p.pos[..])
            + bytes(&p.vel[..])
            + bytes(&p.ang_vel[..])
            + bytes(&p.force[..])
            + bytes(&p.torque[..])
            + bytes(&p.radius[..])
            + bytes(&p.mass[..])
            + bytes(&p.kind[..])
            + bytes(&p.wall_contacts[..])
            + bytes(&self.wall_held[..])
            + bytes(&n.pairs[..])
            + n.states.bytes()
            + bytes(&n.d_eff[..])
            + bytes(&n.first_start[..])
            + bytes(n.second_slot())
            + bytes(&n.second_start[..])
            + bytes(&n.reference[..])
            + bytes(&self.pair_forces[..])
            + bytes(&self.reactions[..])
    }

    /// Recomputes the per-pair records (for measurement) on scratch copies of the state, so
    /// the contact history and the particles' forces stay bit-for-bit as they are.
    pub fn recompute_pair_records(&mut self) {
        let mut particles = self.particles.clone();
        let mut neighbors = self.neighbors.clone();
        self.records_at = Some(self.steps);
        let mut held = forces::wall_held(&particles);
        compute_forces(
            &mut particles,
            &mut neighbors,
            Some(&mut self.pair_forces),
            &mut self.reactions,
            &mut held,
            &self.cell,
            &self.law,
            self.env,
            0.0,
            0.0,
            None,
        );
    }

    /// Wraps particles back into the wedge (rotating their vectors), renumbers a large bed
    /// in space order ([`crate::ordering`]) and rebuilds the neighbour list, carrying the
    /// contact history over.
    pub fn rebuild(&mut self) {
        self.rebuild_as(if self.particles.len() >= RENUMBER_MIN {
            Numbering::Space
        } else {
            Numbering::Keep
        });
    }

    /// [`Self::rebuild`] with the given numbering.
    pub(crate) fn rebuild_as(&mut self, numbering: Numbering) {
        let cell = &self.cell;
        let shifts: Vec<i8> = self
            .particles
            .pos
            .par_iter()
            .map(|x| cell.wrap_shift(*x))
            .collect();
        let p = &mut self.particles;
        for (idx, &k) in shifts.iter().enumerate() {
            if k != 0 {
                let r = cell.image(k);
                p.pos[idx] = r.apply(p.pos[idx]);
                p.vel[idx] = r.apply(p.vel[idx]);
                p.ang_vel[idx] = r.apply(p.ang_vel[idx]);
                p.force[idx] = r.apply(p.force[idx]);
                p.torque[idx] = r.apply(p.torque[idx]);
                for w in p.wall_contacts[idx].iter_mut() {
                    w.xi = r.apply(w.xi);
                }
            }
        }
        let order = match numbering {
            Numbering::Keep => None,
            // Cubes of a mean diameter hold about one particle each.
            Numbering::Space => {
                let diameter = 2.0 * p.radius.iter().sum::<f64>() / p.len().max(1) as f64;
                Some(ordering::morton_order(&p.pos, diameter))
            }
            #[cfg(test)]
            Numbering::Given(order) => Some(order),
        };
        let new_index = order.map(|order| {
            p.permute(&order);
            ordering::inverse(&order)
        });
        let carry = Carry {
            old: &self.neighbors,
            shifts: &shifts,
            new_index: new_index.as_deref(),
        };
        self.neighbors = NeighborList::build(p, cell, self.neighbors.skin, Some(carry));
        self.wall_held = forces::wall_held(p);
        self.records_at = None;
        self.rebuilds += 1;
    }

    /// Kinetic and elastic energy.
    pub fn energies(&self) -> Energies {
        let p = &self.particles;
        let mut kinetic = 0.0;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Mobile {
                kinetic += 0.5 * p.mass[i] * p.vel[i].length_squared()
                    + 0.5 * p.inertia(i) * p.ang_vel[i].length_squared();
            }
        }
        let mut elastic = 0.0;
        for ((pair, state), out) in self
            .neighbors
            .pairs
            .iter()
            .zip(self.neighbors.states.iter())
            .zip(&self.pair_forces)
        {
            if out.overlap > 0.0 {
                let (ai, aj) = (p.radius[pair.i as usize], p.radius[pair.j as usize]);
                elastic += self
                    .law
                    .elastic_energy(out.overlap, 2.0 * ai * aj / (ai + aj), &state);
            }
        }
        for i in 0..p.len() {
            if p.kind[i] != Kind::Mobile {
                continue;
            }
            for (slot, wall) in crate::geometry::Wall::ALL.into_iter().enumerate() {
                if let Some((overlap, _)) = self.cell.wall_contact(wall, p.pos[i], p.radius[i]) {
                    let history = &p.wall_contacts[i][slot];
                    elastic += self.law.elastic_energy(overlap, 2.0 * p.radius[i], history);
                }
            }
        }
        Energies { kinetic, elastic }
    }

    /// Largest pair or wall overlap relative to the smaller radius involved.
    pub fn max_relative_overlap(&self) -> f64 {
        let p = &self.particles;
        let mut worst = 0.0f64;
        for (pair, out) in self.neighbors.pairs.iter().zip(&self.pair_forces) {
            if out.overlap > 0.0 {
                let a = p.radius[pair.i as usize].min(p.radius[pair.j as usize]);
                worst = worst.max(out.overlap / a);
            }
        }
        for i in 0..p.len() {
            if p.kind[i] == Kind::Mobile {
                for wall in crate::geometry::Wall::ALL {
                    if let Some((o, _)) = self.cell.wall_contact(wall, p.pos[i], p.radius[i]) {
                        worst = worst.max(o / p.radius[i]);
                    }
                }
            }
        }
        worst
    }

    /// Mean number of touching pair contacts per mobile particle (walls and glued
    /// neighbours included on the mobile side).
    pub fn coordination_number(&self) -> f64 {
        let p = &self.particles;
        let mut ends = 0usize;
        for (pair, out) in self.neighbors.pairs.iter().zip(&self.pair_forces) {
            if out.overlap > 0.0 {
                ends +=
                    p.is_mobile(pair.i as usize) as usize + p.is_mobile(pair.j as usize) as usize;
            }
        }
        ends as f64 / p.mobile_count().max(1) as f64
    }

    /// Checks that every mobile particle is finite, inside the cell (or at most a diameter
    /// beyond a wall), below ten times the bed's initial height, and that no overlap
    /// exceeds the smaller radius. `ceiling` is that height limit \[m\].
    pub fn check_health(&self, ceiling: f64) -> Result<(), Instability> {
        let p = &self.particles;
        let c = &self.cell;
        let fail = |particle: usize, what: String, cause: &str| Instability {
            step: self.steps,
            time: self.time,
            particle: p.id[particle] as usize,
            what,
            cause: cause.to_string(),
        };
        let stiff = "the time step is too large for the stiffest contact (raise time.dt_fraction) \
                     or the adhesion kc is extreme for this particle size";
        for i in (0..p.len()).filter(|&i| p.is_mobile(i)) {
            let (x, v, a) = (p.pos[i], p.vel[i], p.radius[i]);
            if !(x.is_finite() && v.is_finite() && p.ang_vel[i].is_finite()) {
                return Err(fail(
                    i,
                    format!("has a non-finite state (x = {x}, v = {v})"),
                    stiff,
                ));
            }
            let r = x.truncate().length();
            if r < c.inner_radius - 2.0 * a || r > c.outer_radius + 2.0 * a || x.z < -2.0 * a {
                return Err(fail(
                    i,
                    format!(
                        "left the cell through a wall (r = {r:.5} m, z = {:.5} m)",
                        x.z
                    ),
                    stiff,
                ));
            }
            if x.z > ceiling {
                return Err(fail(
                    i,
                    format!("flew to z = {:.4} m, above {ceiling:.4} m", x.z),
                    "energy is being injected: too large a time step, or a rotation so fast \
                     that the flow is no longer quasistatic (lower drive.omega)",
                ));
            }
        }
        for (pair, out) in self.neighbors.pairs.iter().zip(&self.pair_forces) {
            let a = p.radius[pair.i as usize].min(p.radius[pair.j as usize]);
            if out.overlap > a {
                return Err(fail(
                    pair.i as usize,
                    format!(
                        "overlaps particle {} by {:.3e} m, more than the radius {a:.3e} m",
                        pair.j, out.overlap
                    ),
                    "contacts too soft for the load (kp, k1 too small for the pressure) or an \
                     adhesion kc so strong that particles collapse onto each other",
                ));
            }
        }
        Ok(())
    }

    /// Total momentum of the mobile particles [kg m/s].
    pub fn momentum(&self) -> DVec3 {
        let p = &self.particles;
        (0..p.len())
            .filter(|&i| p.is_mobile(i))
            .map(|i| p.mass[i] * p.vel[i])
            .fold(DVec3::ZERO, |a, b| a + b)
    }
}

#[cfg(test)]
impl Simulation {
    /// `count` particles placed at random, overlapping, in a 30° wedge at heights from
    /// 1 mm to `top` \[m\], under gravity, with friction and adhesion (kc = 100 N/m): a
    /// scene for unit tests in which every branch of the step is exercised.
    pub(crate) fn random_packing(count: usize, top: f64) -> Self {
        use rand::SeedableRng;
        let cell = Cell::new(0.01, 0.02, 0.03, 30f64.to_radians());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let p = Particles::random_in_wedge(count, cell.opening, 0.011..0.029, 0.001..top, &mut rng);
        let law = crate::contact::Luding {
            k1: 100.0,
            kp: 500.0,
            kc: 100.0,
            phi_f: 0.05,
            gamma_n: 2e-3,
            kt: 28.0,
            gamma_t: 5e-4,
            mu: 0.5,
        };
        let env = Environment {
            gravity: 9.81,
            omega: 0.0,
            damping: 0.0,
        };
        Simulation::new(cell, law, p, env, 1e-6, 1e-5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall history set from outside (the particles are public) is seen by the next run
    /// of steps: a particle away from every wall forgets it at the next step, although the
    /// force pass skips the wall histories of particles it last saw away from the walls.
    #[test]
    fn a_particle_away_from_the_walls_forgets_its_wall_history() {
        use crate::contact::ContactState;
        let mut sim = Simulation::random_packing(50, 0.004);
        sim.run_steps(2);
        // A mobile particle clear of the bottom and both cylinders (radii 0.01 and 0.03 m),
        // left where it is, so that no rebuild comes between.
        let p = &mut sim.particles;
        let clear = |k: usize| {
            let (x, a, r) = (p.pos[k], p.radius[k], p.pos[k].truncate().length());
            x.z > 2.0 * a && r - 0.01 > 2.0 * a && 0.03 - r > 2.0 * a
        };
        let k = (0..p.len())
            .find(|&k| p.kind[k] == Kind::Mobile && clear(k))
            .unwrap();
        let rebuilds = sim.rebuilds;
        p.wall_contacts[k][2] = ContactState {
            delta_max: 1e-6,
            xi: DVec3::new(1e-7, 0.0, 0.0),
        };
        sim.run_steps(1);
        assert_eq!(sim.rebuilds, rebuilds, "no rebuild in between");
        assert_eq!(
            sim.particles.wall_contacts[k],
            [ContactState::default(); 3],
            "a particle away from every wall keeps no wall history"
        );
    }

    /// [`Simulation::random_packing`] of 800 particles.
    fn packing() -> Simulation {
        Simulation::random_packing(800, 0.004)
    }

    /// A run of steps (force passes fused with the next kick and drift, pair records only
    /// in the last step) gives the bits of single steps, rebuilds included, and records
    /// made stale by a rebuild are recomputed on demand for the new pair order.
    #[test]
    fn runs_of_steps_equal_single_steps_and_records_stay_consistent() {
        let mut a = packing();
        let mut b = a.clone();
        a.run_steps(60);
        for _ in 0..60 {
            b.step();
        }
        assert!(a.rebuilds > 1, "the run must cross a rebuild");
        assert_eq!(a.particles, b.particles);
        assert_eq!(a.neighbors.states, b.neighbors.states);
        assert_eq!(a.pair_forces, b.pair_forces);

        a.rebuild();
        a.ensure_pair_records();
        let p = &a.particles;
        assert_eq!(a.pair_forces.len(), a.neighbors.pairs.len());
        let mut touching = 0;
        for (pair, o) in a.neighbors.pairs.iter().zip(&a.pair_forces) {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let xj = a.cell.image(pair.image).apply(p.pos[j]);
            let overlap = p.radius[i] + p.radius[j] - (p.pos[i] - xj).length();
            assert!((o.overlap - overlap).abs() < 1e-15, "{pair:?}");
            touching += (overlap > 0.0) as usize;
        }
        assert!(touching > 100, "{touching}");
    }

    /// Force and torque of every particle, by identity.
    fn by_id(sim: &Simulation) -> Vec<(DVec3, DVec3)> {
        let p = &sim.particles;
        let index = p.index_of_id();
        index
            .iter()
            .map(|&i| (p.force[i as usize], p.torque[i as usize]))
            .collect()
    }

    /// Renumbering in reverse (which makes every pair's second partner its first) while
    /// particles wrap across the periodic plane carries every contact's history over:
    /// each particle then feels the force and torque it feels without renumbering, to
    /// rounding (its terms are summed in another order), and the elastic energy is the same.
    #[test]
    fn renumbering_carries_history_across_flips_and_wraps() {
        let mut a = packing();
        a.run_steps(40);
        // Turn the positions by −10 mrad, so that the particles nearest the lower plane lie
        // beyond it and the rebuild wraps them (the vectors keep their frame in both runs).
        let turn = crate::geometry::ZRotation::new(-1e-2);
        for x in &mut a.particles.pos {
            *x = turn.apply(*x);
        }
        let wrapping = a
            .particles
            .pos
            .iter()
            .filter(|x| a.cell.wrap_shift(**x) != 0)
            .count();
        assert!(wrapping > 5, "{wrapping}");
        let mut b = a.clone();
        a.rebuild_as(Numbering::Keep);
        let reverse: Vec<u32> = (0..b.particles.len() as u32).rev().collect();
        b.rebuild_as(Numbering::Given(reverse));
        assert_ne!(a.particles.id, b.particles.id);
        a.refresh_forces();
        b.refresh_forces();

        let contacts = a.neighbors.active_contacts().len();
        assert!(contacts > 500, "{contacts}");
        assert_eq!(b.neighbors.active_contacts().len(), contacts);
        let (fa, fb) = (by_id(&a), by_id(&b));
        let scale = fa.iter().map(|f| f.0.length()).fold(0.0, f64::max);
        let torque_scale = fa.iter().map(|f| f.1.length()).fold(0.0, f64::max);
        for (id, (x, y)) in fa.iter().zip(&fb).enumerate() {
            assert!((x.0 - y.0).length() <= 1e-12 * scale, "particle {id}");
            assert!(
                (x.1 - y.1).length() <= 1e-12 * torque_scale,
                "particle {id}"
            );
        }
        let (ea, eb) = (a.energies().elastic, b.energies().elastic);
        assert!((ea - eb).abs() <= 1e-12 * ea, "{ea} {eb}");
    }

    /// A bed of [`RENUMBER_MIN`] particles or more is renumbered in space order at a
    /// checkpoint's rebuild, and a run restored from that checkpoint continues it bit for bit.
    #[test]
    fn a_renumbered_bed_continues_exactly_from_its_checkpoint() {
        let mut a = Simulation::random_packing(RENUMBER_MIN + 100, 0.019);
        a.run_steps(20);
        let snapshot = crate::snapshot::Snapshot::take(&mut a);
        let renumbered = (0..a.particles.len()).filter(|&k| a.particles.id[k] != k as u32);
        assert!(renumbered.count() > a.particles.len() / 2);
        let (bytes, taken) = (snapshot.to_bytes(), a.rebuilds);
        let mut b = crate::snapshot::Snapshot::from_bytes(&bytes, "test")
            .unwrap()
            .into_simulation();
        a.run_steps(30);
        b.run_steps(30);
        // The continuation renumbers again at its own rebuilds.
        assert!(
            a.rebuilds > taken && a.rebuilds == b.rebuilds,
            "{taken} {}",
            a.rebuilds
        );
        assert_eq!(a.particles, b.particles);
        assert_eq!(a.neighbors.states, b.neighbors.states);
    }
}
