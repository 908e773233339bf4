//! Neighbour search: a Verlet list with skin, built from the candidate pairs of a cell list
//! over the particles and the images of those near the lower periodic plane
//! ([`crate::cell_list`]).
//!
//! Every candidate pair is stored once, canonically as (i, j, k) with i < j, meaning
//! particle i against the image R(k·Θ)·x_j. Contact history lives beside the pair and is
//! carried over, re-keyed and rotated, when the list is rebuilt and particles wrap.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cell_list::candidate_pairs;
use crate::contact::{ContactState, ContactStates, ContactStatesMut};
use crate::geometry::Cell;
use crate::particles::{Kind, Particles};

/// Particle `i` against the image R(image·Θ)·x_j of particle `j`, with i < j.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Pair {
    pub i: u32,
    pub j: u32,
    pub image: i8,
}

impl Pair {
    /// Canonical form of "particle a against R(k·Θ)·x_b".
    pub fn canonical(a: u32, b: u32, k: i8) -> Self {
        if a < b {
            Pair {
                i: a,
                j: b,
                image: k,
            }
        } else {
            Pair {
                i: b,
                j: a,
                image: -k,
            }
        }
    }
}

/// Candidate pairs within reach (a_i + a_j + skin), their contact history, and the
/// reaction slots through which each pair hands its reaction to the second partner.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Sorted by (i, j, image).
    pub pairs: Vec<Pair>,
    /// History of each pair, parallel to `pairs`.
    pub states: ContactStates,
    /// Effective diameter 2·a_i·a_j/(a_i + a_j) of each pair \[m\], parallel to `pairs`.
    pub d_eff: Vec<f64>,
    /// Pairs with first particle p are `pairs[first_start[p]..first_start[p+1]]`.
    pub first_start: Vec<u32>,
    /// Particles per block of the pair pass ([`block_size`]): a pair whose partners share
    /// a block hands its reaction over inside the block's task. Private, like the slots
    /// it classifies.
    block: usize,
    /// Reaction slots of the pairs whose partners lie in different blocks: the reactions
    /// on particle p are `second_start[p]..second_start[p+1]` (in pair order), and such a
    /// pair k writes slot `second_slot[k]`; a pair within one block has [`IN_BLOCK`].
    /// Private: that the slots are a permutation of `0..cross_pairs` is what makes the
    /// force pass's parallel writes sound, and only [`Self::build`] makes them.
    second_slot: Vec<u32>,
    pub second_start: Vec<u32>,
    /// Positions at the last build; a rebuild is due once any particle moved skin/2.
    pub reference: Vec<DVec3>,
    /// Skin \[m\].
    pub skin: f64,
}

/// An old list and how the particles moved since it was built: what
/// [`NeighborList::build`] needs to carry the contact history over.
pub struct Carry<'a> {
    pub old: &'a NeighborList,
    /// `shifts[p]`: the image shift by which particle p (old numbering) was wrapped since
    /// `old` was built (x_new = R(shift·Θ)·x_old); zeros if nothing wrapped.
    pub shifts: &'a [i8],
    /// `new_index[p]`: the new number of particle p if the particles were renumbered
    /// ([`crate::particles::Particles::permute`]).
    pub new_index: Option<&'a [u32]>,
}

/// `second_slot` of a pair whose partners lie in one block (no slot).
pub const IN_BLOCK: u32 = u32::MAX;

/// Particles per block of the pair pass for a bed of `n`: about 16 blocks, at least 64 and
/// at most 1024, a power of two. It depends on the bed only, never on the thread count, so
/// sums keep their order for any number of threads. Larger blocks keep more pairs inside
/// one block (84 % at 1024 particles in a bed renumbered in space order, 41-49 % at 64),
/// whose reactions then skip the slot array: 16 blocks instead of 32 gave +3-10 % on two
/// threads at 10 999 particles, and, once the pool's workers poll instead of parking
/// ([`crate::pool`]), +4-14 % on two threads and +4-6 % on one for the 1375-particle
/// `teaching` bed (blocks of 128 instead of 64; docs/performance.md). Before the polling,
/// 11 blocks instead of 22 had made that bed 40 % slower on two threads.
pub fn block_size(n: usize) -> usize {
    let per_block = n / 16;
    per_block.clamp(64, 1024).next_power_of_two().min(1024)
}

/// The neighbour list as the pair pass sees it ([`NeighborList::pair_pass_view`]).
pub struct PairPassView<'a> {
    pub pairs: &'a [Pair],
    pub states: ContactStatesMut<'a>,
    pub d_eff: &'a [f64],
    pub first_start: &'a [u32],
    pub second_slot: &'a [u32],
}

impl NeighborList {
    /// An empty list with a skin \[m\] (built by the first [`Self::build`]).
    pub fn empty(skin: f64) -> Self {
        Self {
            skin,
            ..Self::default()
        }
    }

    /// Builds the list for the current positions, carrying over the history of an old
    /// list if given.
    pub fn build(particles: &Particles, cell: &Cell, skin: f64, carry: Option<Carry>) -> Self {
        let (pairs, first_start) = candidate_pairs(particles, cell, skin);
        let n = particles.len();
        let radius = &particles.radius;
        let d_eff = pairs
            .par_iter()
            .map(|p| {
                let (a, b) = (radius[p.i as usize], radius[p.j as usize]);
                2.0 * a * b / (a + b)
            })
            .collect();
        let block = block_size(n);
        let crosses = |p: &Pair| p.i as usize / block != p.j as usize / block;
        let mut second_count = vec![0u32; n + 1];
        for p in pairs.iter().filter(|p| crosses(p)) {
            second_count[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            second_count[k + 1] += second_count[k];
        }
        let mut states = ContactStates::new(pairs.len());
        if let Some(carry) = carry {
            carry_history(&carry, cell, &pairs, &first_start, &mut states);
        }
        let second_start = second_count.clone();
        let mut fill = second_count;
        let mut second_slot = vec![IN_BLOCK; pairs.len()];
        for (idx, p) in pairs.iter().enumerate().filter(|(_, p)| crosses(p)) {
            let slot = &mut fill[p.j as usize];
            second_slot[idx] = *slot;
            *slot += 1;
        }
        // Each slot once: after the counting sort every fill pointer ends at the next start.
        debug_assert!((0..n).all(|p| fill[p] == second_start[p + 1]));
        Self {
            pairs,
            states,
            d_eff,
            first_start,
            block,
            second_slot,
            second_start,
            reference: particles.pos.clone(),
            skin,
        }
    }

    /// The reaction slot of every pair ([`IN_BLOCK`] for pairs within one block); the
    /// other slots are a permutation of `0..cross_pairs()`.
    pub fn second_slot(&self) -> &[u32] {
        &self.second_slot
    }

    /// Particles per block of the pair pass, as the slots were made for.
    pub fn block(&self) -> usize {
        self.block
    }

    /// Pairs whose partners lie in different blocks: the length of the reaction array.
    pub fn cross_pairs(&self) -> usize {
        *self.second_start.last().unwrap_or(&0) as usize
    }

    /// What the pair pass reads and writes, borrowed apart: pairs, their history
    /// (mutable), effective diameters, `first_start` and the reaction slots.
    pub fn pair_pass_view(&mut self) -> PairPassView<'_> {
        PairPassView {
            pairs: &self.pairs,
            states: self.states.view_mut(),
            d_eff: &self.d_eff,
            first_start: &self.first_start,
            second_slot: &self.second_slot,
        }
    }

    /// Active contacts (pair and history), e.g. for a checkpoint.
    pub fn active_contacts(&self) -> Vec<(Pair, ContactState)> {
        self.pairs
            .iter()
            .zip(self.states.iter())
            .filter(|(_, s)| s.is_active())
            .map(|(p, s)| (*p, s))
            .collect()
    }

    /// Puts saved history back onto a freshly built list (pairs absent from it are dropped).
    pub fn restore(&mut self, contacts: &[(Pair, ContactState)]) {
        for (pair, state) in contacts {
            if let Ok(idx) = self.pairs.binary_search(pair) {
                self.states.set(idx, *state);
            }
        }
    }
}

/// Whether a pair can interact at all: two glued particles never do (the cell list makes
/// the same test with each point's mobility copied beside it, [`crate::cell_list`]).
fn interacts(kind: &[Kind], a: usize, b: usize) -> bool {
    kind[a] == Kind::Mobile || kind[b] == Kind::Mobile
}

/// Moves the history of the old list's active contacts onto `pairs` (sorted, the pairs of
/// particle p at `first_start[p]..first_start[p + 1]`).
///
/// A wrap of particle i by shift u_i turns the contact i–R(kΘ)j into i–R((k+u_i−u_j)Θ)j, and
/// rotates i's frame (in which the tangential spring is stored) by R(u_i·Θ). A renumbering
/// that puts j before i makes the same contact j–R(−kΘ)i, whose spring, seen from j and
/// in j's frame, is −R(−kΘ)·ξ (the tangential force on j is minus the one on i).
fn carry_history(
    carry: &Carry,
    cell: &Cell,
    pairs: &[Pair],
    first_start: &[u32],
    states: &mut ContactStates,
) {
    let Carry {
        old,
        shifts,
        new_index,
    } = *carry;
    let moved: Vec<(usize, ContactState)> = (0..old.pairs.len())
        .into_par_iter()
        .with_min_len(1024)
        .filter_map(|k| {
            let (p, mut s) = (old.pairs[k], old.states.get(k));
            if !s.is_active() {
                return None;
            }
            let (ui, uj) = (shifts[p.i as usize], shifts[p.j as usize]);
            let image = p.image + ui - uj;
            if ui != 0 {
                s.xi = cell.image(ui).apply(s.xi);
            }
            let (a, b) = new_index.map_or((p.i, p.j), |n| (n[p.i as usize], n[p.j as usize]));
            let key = if a < b {
                Pair { i: a, j: b, image }
            } else {
                s.xi = -cell.image(-image).apply(s.xi);
                Pair {
                    i: b,
                    j: a,
                    image: -image,
                }
            };
            // A contact whose pair left the list (beyond reach) has ended.
            let from = first_start[key.i as usize] as usize;
            let to = first_start[key.i as usize + 1] as usize;
            let k = pairs[from..to].iter().position(|p| *p == key)?;
            Some((from + k, s))
        })
        .collect();
    for (k, s) in moved {
        states.set(k, s);
    }
}

/// All interacting pairs within reach by testing every pair and image: the oracle for tests.
pub fn brute_force_pairs(particles: &Particles, cell: &Cell, skin: f64) -> Vec<Pair> {
    let n = particles.len();
    let images: &[i8] = if cell.is_periodic() {
        &[-1, 0, 1]
    } else {
        &[0]
    };
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if !interacts(&particles.kind, i, j) {
                continue;
            }
            let cut = particles.radius[i] + particles.radius[j] + skin;
            for &k in images {
                let xj = cell.image(k).apply(particles.pos[j]);
                if (xj - particles.pos[i]).length_squared() <= cut * cut {
                    out.push(Pair {
                        i: i as u32,
                        j: j as u32,
                        image: k,
                    });
                }
            }
        }
    }
    out.sort_unstable();
    out
}
