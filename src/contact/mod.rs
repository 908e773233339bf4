//! Contact laws: the force between two touching spheres, or a sphere and a wall (a sphere
//! of infinite radius), from their overlap, relative velocity and history.
//!
//! The seam is the [`ContactLaw`] trait: the pair pass, the wall forces, the time step
//! (t_c and the stability limit), the energies, the Bond number, the settling switch and
//! the `contact` command ask it, and no other module reads a law's parameters. A law is
//! written once, generic over [`Real`], so its lanes equal its scalar form by construction;
//! [`Law`] names the laws a preset can select (`[contact] model`), and the force pass is
//! compiled once per law ([`with_law!`]: one `match` per step, none per pair).
//!
//! Adding a law: a new file with a struct that implements [`ContactLaw`], a variant of
//! [`Law`] and of [`Model`], an arm in [`with_law!`], and its conversion from the preset's
//! `[material]` in `Params::law`.
//!
//! All quantities SI: N/m, m, kg/s, m/s, N.

mod history;
mod linear;
mod luding;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use history::{ContactStates, ContactStatesMut};
pub use linear::Linear;
pub use luding::Luding;

use crate::lanes::{Lanes, V3Lanes};
use crate::real::{Real, Vec3};

/// What a law is told about one contact (or one per lane), seen from particle `i`.
#[derive(Clone, Copy)]
pub struct Kinematics<R, V> {
    /// Unit normal pointing from the partner to particle `i`.
    pub normal: V,
    /// Overlap δ > 0 \[m\].
    pub overlap: R,
    /// Effective diameter 2·a1·a2/(a1+a2), 2·a against a wall \[m\].
    pub d_eff: R,
    /// Velocity of `i`'s surface relative to the partner's at the contact point [m/s].
    pub relative_velocity: V,
}

/// The history of a contact; a new contact starts from `Default` (all zero). Every law
/// keeps the tangential spring; Luding's law also keeps the largest overlap, which other
/// laws leave at zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct History<R, V> {
    /// Largest overlap reached so far, capped at δmax^p \[m\].
    pub delta_max: R,
    /// Tangential spring: accumulated tangential displacement \[m\], kept in the tangent plane.
    pub xi: V,
}

/// What a law returns for one contact (or one per lane).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force<R, V> {
    /// Total force on `i` \[N\] (the partner gets minus this).
    pub force: V,
    /// n × f_t \[N\]: a body whose centre lies `arm` from the contact point along ∓n feels
    /// the torque −arm·(n × f_t) (the same sign for both partners), see [`ContactForce::torque`].
    pub n_cross_ft: V,
    /// Signed normal force without damping \[N\], positive repulsive: the force of the
    /// branch the contact is on (Fig. 1), which measurements and force networks use
    /// (damping would make separating contacts look attractive even without adhesion).
    pub normal_force: R,
}

pub type ContactKinematics = Kinematics<f64, DVec3>;
pub type ContactState = History<f64, DVec3>;
pub type ContactForce = Force<f64, DVec3>;
pub type KinematicsLanes = Kinematics<Lanes, V3Lanes>;
pub type StateLanes = History<Lanes, V3Lanes>;
pub type ForceLanes = Force<Lanes, V3Lanes>;

impl ContactState {
    /// True while the contact carries history worth keeping across a neighbour-list rebuild.
    pub fn is_active(&self) -> bool {
        self.delta_max > 0.0 || self.xi != DVec3::ZERO
    }
}

impl ContactForce {
    /// Torque about the centre of a partner at distance `arm` from the contact point [N m].
    #[inline]
    pub fn torque(&self, arm: f64) -> DVec3 {
        -arm * self.n_cross_ft
    }
}

/// A contact law: its force, written once for one contact and for lanes, and what the
/// rest of the program needs to know of it.
pub trait ContactLaw: Copy + std::fmt::Debug + Send + Sync {
    /// The force on `i` over a time step `dt` \[s\], updating the history. Computes every
    /// branch and selects each contact's own ([`Real::select`]).
    fn evaluate<R: Real>(
        &self,
        k: &Kinematics<R, R::V3>,
        history: &mut History<R, R::V3>,
        dt: f64,
    ) -> Force<R, R::V3>;
    /// The stiffest normal spring on any branch [N/m]: sets t_c and the stability limit.
    fn normal_stiffness(&self) -> f64;
    /// Normal viscous damping [kg/s].
    fn normal_damping(&self) -> f64;
    /// Tangential spring stiffness [N/m].
    fn tangential_stiffness(&self) -> f64;
    /// Elastic energy stored in a contact of overlap δ and this history \[J\] (used to
    /// judge when a bed has settled).
    fn elastic_energy(&self, overlap: f64, d_eff: f64, history: &ContactState) -> f64;
    /// Pull-off force after loading to the fraction `load` ∈ [0, 1] of the deepest
    /// history the law keeps \[N\]; 0 for a law without adhesion.
    fn pull_off_force(&self, d_eff: f64, load: f64) -> f64;
    /// The overlap scale of the law's history, δmax^p \[m\]: Fig. 13 divides ⟨δ⟩ by it,
    /// and no history may exceed it. Infinite for a law without one.
    fn plastic_overlap(&self, d_eff: f64) -> f64;
    /// The same law without adhesion: beds settle with it.
    fn without_adhesion(&self) -> Self;
    /// The law's parameters by name, SI, every one finite and >= 0 in a valid law.
    fn parameters(&self) -> Vec<(&'static str, f64)>;
    /// What else is wrong with the parameters (each message names its field).
    fn problems(&self) -> Vec<String>;
}

/// The laws a preset selects with `[contact] model`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Luding's adhesive elasto-plastic law, the paper's eqs. (1)-(2).
    #[default]
    Luding,
    /// The linear spring-dashpot with the same tangential spring and Coulomb friction.
    Linear,
}

impl Model {
    pub const ALL: [Model; 2] = [Model::Luding, Model::Linear];

    pub fn name(self) -> &'static str {
        match self {
            Model::Luding => "luding",
            Model::Linear => "linear",
        }
    }
}

impl std::str::FromStr for Model {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Model::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown contact model `{s}`: expected luding or linear"))
    }
}

/// One law with its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Law {
    Luding(Luding),
    Linear(Linear),
}

/// `$body` with `$l` bound to the law inside `$law` (a [`Law`] or `&Law`), compiled once
/// per law: the dispatch of generic code, outside its loops.
#[macro_export]
macro_rules! with_law {
    ($law:expr, $l:ident => $body:expr) => {
        match $law {
            $crate::contact::Law::Luding($l) => $body,
            $crate::contact::Law::Linear($l) => $body,
        }
    };
}
pub use with_law;

impl From<Luding> for Law {
    fn from(l: Luding) -> Self {
        Law::Luding(l)
    }
}

impl From<Linear> for Law {
    fn from(l: Linear) -> Self {
        Law::Linear(l)
    }
}

impl Law {
    pub fn model(&self) -> Model {
        match self {
            Law::Luding(_) => Model::Luding,
            Law::Linear(_) => Model::Linear,
        }
    }

    /// One scalar contact (walls, tests, the `contact` command).
    pub fn evaluate(
        &self,
        k: &ContactKinematics,
        history: &mut ContactState,
        dt: f64,
    ) -> ContactForce {
        with_law!(self, l => l.evaluate(k, history, dt))
    }

    /// Contact duration of the stiffest normal spring for reduced mass `m_red` \[s\].
    pub fn contact_duration(&self, m_red: f64) -> f64 {
        with_law!(self, l => contact_duration(l.normal_stiffness(), l.normal_damping(), m_red))
    }

    /// Largest stable velocity-Verlet step for any contact network of at most
    /// [`MAX_CONTACTS`] contacts per particle, the lightest of mass `min_mass` \[s\].
    ///
    /// Gershgorin's bound on the mass-weighted stiffness matrix gives
    /// ω_max² <= 2·Z·k_eff/m_min, with k_eff = k_n + 7/2·kt (a tangential spring also
    /// turns the sphere: its effective mass is 2m/7). Verlet is stable for ω_max·dt < 2.
    /// Rigorous for undamped linear branches no stiffer than k_n; about t_c/6 for the
    /// paper's parameters.
    pub fn stability_limit(&self, min_mass: f64) -> f64 {
        let k_eff = with_law!(self, l => l.normal_stiffness() + 3.5 * l.tangential_stiffness());
        2.0 / (2.0 * MAX_CONTACTS * k_eff / min_mass).sqrt()
    }

    pub fn elastic_energy(&self, overlap: f64, d_eff: f64, history: &ContactState) -> f64 {
        with_law!(self, l => l.elastic_energy(overlap, d_eff, history))
    }

    pub fn pull_off_force(&self, d_eff: f64, load: f64) -> f64 {
        with_law!(self, l => l.pull_off_force(d_eff, load))
    }

    /// Largest attractive force the law allows (numerator of eq. 4) \[N\].
    pub fn max_pull_off_force(&self, d_eff: f64) -> f64 {
        self.pull_off_force(d_eff, 1.0)
    }

    pub fn plastic_overlap(&self, d_eff: f64) -> f64 {
        with_law!(self, l => l.plastic_overlap(d_eff))
    }

    pub fn without_adhesion(&self) -> Self {
        with_law!(self, l => Law::from(l.without_adhesion()))
    }

    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        with_law!(self, l => l.parameters())
    }

    pub fn problems(&self) -> Vec<String> {
        with_law!(self, l => l.problems())
    }

    /// "luding: k1 = 100 N/m, ...": the run header and `shearband check`.
    pub fn describe(&self) -> String {
        let parameters: Vec<String> = self
            .parameters()
            .iter()
            .map(|(name, v)| format!("{name} = {v}"))
            .collect();
        format!("{}: {}", self.model().name(), parameters.join(", "))
    }
}

/// Contacts per particle assumed by the stability bound (densest sphere packing).
pub const MAX_CONTACTS: f64 = 12.0;

/// The tangential spring and Coulomb friction that every law shares: the spring ξ is
/// projected into the current tangent plane (the contact turns by a tiny angle per step,
/// so the length lost is second order), the slip is added, and where the spring force
/// exceeds `limit` the force is cut to it and the spring reset to match. Returns the
/// tangential force and the new spring.
#[inline(always)]
fn friction<R: Real>(
    n: R::V3,
    v_t: R::V3,
    xi: R::V3,
    (kt, gamma_t): (f64, f64),
    limit: R,
    dt: f64,
) -> (R::V3, R::V3) {
    let mut xi = xi - n.scale(xi.dot(n));
    xi = xi + v_t.scale(R::splat(dt));
    let gamma_t = R::splat(gamma_t);
    let f_t = xi.scale(R::splat(-kt)) - v_t.scale(gamma_t);
    let f_t_len2 = f_t.dot(f_t);
    let sliding = f_t_len2.gt(limit * limit);
    // Always computed, then selected: whether any lane slides is data-dependent and
    // mispredicts often, which costs more than the square root and division.
    let slid = f_t.scale(limit / f_t_len2.sqrt());
    let slid_xi = if kt > 0.0 {
        (-(slid + v_t.scale(gamma_t))).scale(R::splat(1.0 / kt))
    } else {
        R::V3::default()
    };
    (
        R::V3::select(sliding, slid, f_t),
        R::V3::select(sliding, slid_xi, xi),
    )
}

/// Contact duration of a linear spring-dashpot of stiffness `k` [N/m], damping `gamma`
/// [kg/s] and reduced mass `m_red` \[kg\]: t_c = π / sqrt(k/m − (γ/2m)²).
pub fn contact_duration(k: f64, gamma: f64, m_red: f64) -> f64 {
    let w0sq = k / m_red;
    let eta = gamma / (2.0 * m_red);
    std::f64::consts::PI / (w0sq - eta * eta).sqrt()
}

/// Restitution coefficient of the same linear spring-dashpot: e = exp(−η·t_c).
pub fn restitution(k: f64, gamma: f64, m_red: f64) -> f64 {
    (-gamma / (2.0 * m_red) * contact_duration(k, gamma, m_red)).exp()
}

/// Normal force without damping along a path of overlap turning points, `samples` points
/// per leg, for a contact of two equal particles of radius `radius` at rest: the paper's
/// Fig. 1. The turning points are in units of the law's δmax^p (a twentieth of the
/// effective diameter for a law without one). Returns (δ \[m\], f \[N\]) pairs; negative
/// overlaps mean separation (zero force, history reset).
pub fn force_overlap_curve(
    law: &Law,
    radius: f64,
    turning_points: &[f64],
    samples: usize,
) -> Vec<(f64, f64)> {
    let d_eff = radius; // 2·a·a/(a+a)
    let ds = law.plastic_overlap(d_eff);
    let scale = if ds.is_finite() { ds } else { 0.05 * d_eff };
    let mut state = ContactState::default();
    let mut out = Vec::new();
    let mut push = |x: f64, out: &mut Vec<(f64, f64)>| {
        let delta = x * scale;
        let f = if delta > 0.0 {
            let k = ContactKinematics {
                normal: DVec3::Z,
                overlap: delta,
                d_eff,
                relative_velocity: DVec3::ZERO,
            };
            law.evaluate(&k, &mut state, 0.0).normal_force
        } else {
            state = ContactState::default();
            0.0
        };
        out.push((delta, f));
    };
    if let Some(&first) = turning_points.first() {
        push(first, &mut out);
    }
    for leg in turning_points.windows(2) {
        for s in 1..=samples {
            let x = leg[0] + (leg[1] - leg[0]) * s as f64 / samples as f64;
            push(x, &mut out);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::lanes::LANES;

    /// Random contacts, overlaps up to 1.3·`ds`, in lanes and one by one: the lanes give
    /// the scalar bits. `visit` sees each scalar contact and its force, to count branches.
    pub(crate) fn lanes_give_the_scalar_bits(
        law: Law,
        ds: f64,
        mut visit: impl FnMut(&ContactKinematics, &ContactForce),
    ) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let unit = |rng: &mut rand_chacha::ChaCha8Rng| {
            DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - DVec3::ONE
        };
        for _ in 0..500 {
            let kin: [ContactKinematics; LANES] = std::array::from_fn(|_| ContactKinematics {
                normal: unit(&mut rng).normalize(),
                overlap: ds * rng.random_range(0.0..1.3),
                d_eff: 1.1e-3 * rng.random_range(0.9..1.1),
                relative_velocity: unit(&mut rng) * rng.random_range(0.0..0.5),
            });
            let states: [ContactState; LANES] = std::array::from_fn(|_| ContactState {
                delta_max: ds * rng.random_range(0.0..1.2f64).min(1.0),
                xi: unit(&mut rng) * ds * rng.random_range(0.0..0.5),
            });
            let kin_lanes = KinematicsLanes {
                normal: V3Lanes::from_lanes(&kin.map(|k| k.normal)),
                overlap: Lanes::new(kin.map(|k| k.overlap)),
                d_eff: Lanes::new(kin.map(|k| k.d_eff)),
                relative_velocity: V3Lanes::from_lanes(&kin.map(|k| k.relative_velocity)),
            };
            let mut state_lanes = StateLanes {
                delta_max: Lanes::new(states.map(|s| s.delta_max)),
                xi: V3Lanes::from_lanes(&states.map(|s| s.xi)),
            };
            let out = with_law!(law, l => l.evaluate(&kin_lanes, &mut state_lanes, 1e-5));
            let (force, torque) = (out.force.to_lanes(), out.n_cross_ft.to_lanes());
            let (normal, dm, xi) = (
                out.normal_force.to_array(),
                state_lanes.delta_max.to_array(),
                state_lanes.xi.to_lanes(),
            );
            for l in 0..LANES {
                let mut state = states[l];
                let want = law.evaluate(&kin[l], &mut state, 1e-5);
                assert_eq!(force[l], want.force);
                assert_eq!(torque[l], want.n_cross_ft);
                assert_eq!(normal[l].to_bits(), want.normal_force.to_bits());
                assert_eq!(dm[l].to_bits(), state.delta_max.to_bits());
                assert_eq!(xi[l], state.xi);
                visit(&kin[l], &want);
            }
        }
    }
}
