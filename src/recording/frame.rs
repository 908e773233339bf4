//! What the simulation thread hands to the recorder: plain data copied out of the state
//! every `log_every` steps, so that the recorder never touches the simulation.

use glam::DVec3;

use crate::forces::PairForce;
use crate::geometry::Cell;
use crate::measure::profile::{BandFit, Profile};
use crate::measure::stats::Stats;
use crate::neighbor::Pair;
use crate::particles::Kind;
use crate::simulation::Simulation;

/// Azimuthal displacement rates r·dφ/dt separating the colour classes of the paper's Fig. 4
/// (0.5, 2 and 4 mm/s at the paper's Ω = 0.01 rev/s) [m/s].
pub const FIG4_RATES: [f64; 3] = [0.5e-3, 2e-3, 4e-3];
/// The rotation rate Fig. 4's classes were drawn for [rev/s].
pub const FIG4_OMEGA: f64 = 0.01;

/// Sent once per run: the static scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub cell: Cell,
    /// Filling height \[m\] (for drawing the cylinders).
    pub height: f64,
    /// Glued wall particles: centres \[m\], radii \[m\], turning with the outer wall or not.
    pub glued_positions: Vec<[f32; 3]>,
    pub glued_radii: Vec<f32>,
    pub glued_turning: Vec<bool>,
    /// Radii of the mobile particles in the order of the frames' points \[m\]: they never
    /// change, so they are logged once.
    pub mobile_radii: Vec<f32>,
}

impl Scene {
    /// Mean diameter of the mobile particles \[m\]; 1 mm if there are none (then x = r/⟨d⟩
    /// reads as r in mm).
    pub fn mean_diameter(&self) -> f64 {
        let n = self.mobile_radii.len() as f64;
        let d = 2.0 * self.mobile_radii.iter().map(|&a| f64::from(a)).sum::<f64>() / n;
        if d.is_finite() && d > 0.0 { d } else { 1e-3 }
    }
}

/// Sent at the start of every run segment (a `run` of the interactive session).
#[derive(Clone, Debug)]
pub struct Segment {
    /// Short label, e.g. "kc=50 N/m, omega=0.05 rev/s".
    pub label: String,
    /// The run's parameters as Markdown (kc, Ω, preset, seed, time step...).
    pub markdown: String,
    /// Colour-class limits of Fig. 4, scaled to this segment's Ω [m/s].
    pub rate_thresholds: [f64; 3],
    /// Simulated time \[s\] and step at which the segment starts.
    pub start_time: f64,
    pub start_step: u64,
}

/// Normal forces of touching contacts, as segments between particle centres.
#[derive(Clone, Debug, Default)]
pub struct ForceNetwork {
    pub start: Vec<[f32; 3]>,
    pub end: Vec<[f32; 3]>,
    /// Signed hysteretic normal force \[N\], positive repulsive (the paper's f).
    pub force: Vec<f32>,
    /// Its parts, per contact \[N\]: elastic-plastic (the repulsive part of the hysteretic
    /// force), cohesive (its attractive part) and viscous (−γn·v_n); they sum to the normal
    /// component of the contact force.
    pub parts: Vec<ForceParts>,
    /// Overlap δ \[m\].
    pub overlap: Vec<f32>,
    /// Contacts that were left out to keep the frame small.
    pub decimated: usize,
}

/// The normal force of a contact in its parts \[N\] (see [`ForceNetwork::parts`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceParts {
    pub elastic_plastic: f32,
    pub cohesive: f32,
    pub viscous: f32,
}

impl ForceParts {
    /// Splits a contact's hysteretic normal force `hysteretic` and the normal component
    /// `normal` of its total force (both positive repulsive) \[N\].
    pub fn split(hysteretic: f64, normal: f64) -> Self {
        Self {
            elastic_plastic: hysteretic.max(0.0) as f32,
            cohesive: hysteretic.min(0.0) as f32,
            viscous: (normal - hysteretic) as f32,
        }
    }
}

/// The mobile particles of a frame, in the order of their identities.
#[derive(Clone, Debug, Default)]
pub struct ParticleFrame {
    /// Centres \[m\].
    pub positions: Vec<[f32; 3]>,
    /// Identities ([`crate::particles::Particles::id`]).
    pub ids: Vec<u32>,
    /// Azimuthal displacement rate r·dφ/dt [m/s].
    pub azimuthal_rate: Vec<f32>,
    /// Speed |v| [m/s].
    pub speed: Vec<f32>,
}

/// One snapshot of the run.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Simulated time \[s\].
    pub time: f64,
    pub step: u64,
    /// Mobile particles (their radii are the scene's).
    pub particles: ParticleFrame,
    /// Present on frames that carry the force network.
    pub forces: Option<ForceNetwork>,
    /// Time-averaged surface profile ω/Ω(r) and its eq. (5) fit.
    pub profile: Option<(Profile, Option<BandFit>)>,
    /// The time-averaged (r, z) fields so far, once the averaging window has begun.
    pub fields: Option<super::field_images::FieldSnapshot>,
    pub stats: Stats,
    /// Throughput since the previous frame.
    pub particle_steps_per_second: f64,
}

/// What the force network of a frame should hold.
#[derive(Clone, Copy, Debug)]
pub struct ForceOptions {
    /// Keep only contacts whose midpoint height lies in [zmin, zmax] \[m\].
    pub slab: Option<(f64, f64)>,
    /// At most this many segments (every k-th contact is kept beyond it).
    pub max_segments: usize,
}

fn f32x3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Builds frames, remembering the previous azimuths to turn displacements into rates.
#[derive(Clone, Debug, Default)]
pub struct FrameCapture {
    last: Option<(f64, Vec<f64>)>,
}

impl FrameCapture {
    /// Copies the mobile particles out of `sim`, in the order of their identities
    /// ([`crate::particles::Particles::id`]), so that a point of the cloud is the same
    /// particle in every frame even when a large bed has been renumbered. The azimuthal
    /// rate is r·Δφ/Δt since the previous capture (wraps across the periodic plane
    /// undone), or r·ω for the first.
    pub fn particles(&mut self, sim: &Simulation) -> ParticleFrame {
        let p = &sim.particles;
        let opening = sim.cell.opening;
        let mobile: Vec<usize> = p
            .index_of_id()
            .into_iter()
            .map(|i| i as usize)
            .filter(|&i| p.kind[i] == Kind::Mobile)
            .collect();
        let phi: Vec<f64> = mobile.iter().map(|&i| Cell::azimuth(p.pos[i])).collect();
        let rates: Vec<f32> = match &self.last {
            Some((t0, phi0)) if phi0.len() == phi.len() && sim.time > *t0 => {
                let dt = sim.time - t0;
                mobile
                    .iter()
                    .zip(phi.iter().zip(phi0))
                    .map(|(&i, (&a, &b))| {
                        let mut d = a - b;
                        let period = if sim.cell.is_periodic() {
                            opening
                        } else {
                            std::f64::consts::TAU
                        };
                        while d > 0.5 * period {
                            d -= period;
                        }
                        while d < -0.5 * period {
                            d += period;
                        }
                        (p.pos[i].truncate().length() * d / dt) as f32
                    })
                    .collect()
            }
            _ => mobile
                .iter()
                .map(|&i| {
                    let (x, v) = (p.pos[i], p.vel[i]);
                    let r = x.truncate().length();
                    ((x.x * v.y - x.y * v.x) / r) as f32
                })
                .collect(),
        };
        self.last = Some((sim.time, phi));
        ParticleFrame {
            positions: mobile.iter().map(|&i| f32x3(p.pos[i])).collect(),
            ids: mobile.iter().map(|&i| p.id[i]).collect(),
            azimuthal_rate: rates,
            speed: mobile.iter().map(|&i| p.vel[i].length() as f32).collect(),
        }
    }
}

/// A touching contact of the pair records: the centres it joins and its evaluation.
#[derive(Clone, Copy, Debug)]
pub struct Touching<'a> {
    pub pair: Pair,
    /// Centre of particle i \[m\].
    pub a: DVec3,
    /// Centre of particle j's image R(kΘ)·x_j, the partner i touches \[m\].
    pub b: DVec3,
    pub record: &'a PairForce,
}

/// The contacts with overlap > 0 in list order (pairs with at least one mobile particle;
/// two glued particles never interact), read from the pair records, which the caller has
/// made current ([`Simulation::ensure_pair_records`]).
pub fn touching(sim: &Simulation) -> impl Iterator<Item = Touching<'_>> {
    let p = &sim.particles;
    sim.neighbors
        .pairs
        .iter()
        .zip(&sim.pair_forces)
        .filter(|(_, out)| out.overlap > 0.0)
        .map(|(&pair, record)| Touching {
            pair,
            a: p.pos[pair.i as usize],
            b: sim.cell.image(pair.image).apply(p.pos[pair.j as usize]),
            record,
        })
}

/// The network of touching contacts ([`touching`]).
pub fn force_network(sim: &Simulation, options: ForceOptions) -> ForceNetwork {
    let mut chosen: Vec<Touching> = Vec::new();
    for t in touching(sim) {
        if let Some((lo, hi)) = options.slab {
            let z = 0.5 * (t.a.z + t.b.z);
            if z < lo || z > hi {
                continue;
            }
        }
        chosen.push(t);
    }
    let total = chosen.len();
    let stride = total.div_ceil(options.max_segments.max(1)).max(1);
    let mut net = ForceNetwork::default();
    for Touching { a, b, record, .. } in chosen.into_iter().step_by(stride) {
        // The pair's normal points from j to i, so the force on i along it is repulsive.
        let normal = record.force.dot((a - b).normalize_or_zero());
        net.start.push(f32x3(a));
        net.end.push(f32x3(b));
        net.force.push(record.normal_force as f32);
        net.parts
            .push(ForceParts::split(record.normal_force, normal));
        net.overlap.push(record.overlap as f32);
    }
    net.decimated = total - net.force.len();
    net
}

/// The static scene of a simulation.
pub fn scene(sim: &Simulation, height: f64) -> Scene {
    let p = &sim.particles;
    let glued: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] != Kind::Mobile)
        .collect();
    let mobile_radii = p
        .index_of_id()
        .into_iter()
        .map(|i| i as usize)
        .filter(|&i| p.kind[i] == Kind::Mobile)
        .map(|i| p.radius[i] as f32)
        .collect();
    Scene {
        cell: sim.cell.clone(),
        height,
        glued_positions: glued.iter().map(|&i| f32x3(p.pos[i])).collect(),
        glued_radii: glued.iter().map(|&i| p.radius[i] as f32).collect(),
        glued_turning: glued.iter().map(|&i| p.kind[i] == Kind::Turning).collect(),
        mobile_radii,
    }
}

/// Fig. 4 class limits for rotation rate `omega` [rev/s]: the paper's limits scaled by
/// Ω/0.01 rev/s, so the classes mark the same fractions of the wall speed.
pub fn rate_thresholds(omega: f64) -> [f64; 3] {
    let s = if omega > 0.0 { omega / FIG4_OMEGA } else { 1.0 };
    FIG4_RATES.map(|r| r * s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Numbering;

    /// The parts of a contact's normal force add up to the normal component of the pair's
    /// force, and the viscous part is −γn·v_n with v_n the normal relative velocity.
    #[test]
    fn force_parts_sum_to_the_normal_force_and_damping_is_viscous() {
        let mut sim = Simulation::random_packing(400, 0.004);
        sim.run_steps(50);
        // Records of the velocities now (a step's records see those of its force pass, half
        // a kick earlier).
        sim.recompute_pair_records();
        let gamma = sim
            .law
            .parameters()
            .into_iter()
            .find_map(|(name, v)| (name == "gamma_n").then_some(v))
            .unwrap();
        assert!(gamma > 0.0);
        let options = ForceOptions {
            slab: None,
            max_segments: usize::MAX,
        };
        let net = force_network(&sim, options);
        let contacts: Vec<Touching> = touching(&sim).collect();
        assert!(contacts.len() > 100, "{} contacts", contacts.len());
        assert_eq!(net.parts.len(), contacts.len());
        let p = &sim.particles;
        let mut scale = 0f64;
        for (t, parts) in contacts.iter().zip(&net.parts) {
            let n = (t.a - t.b).normalize();
            let (i, j) = (t.pair.i as usize, t.pair.j as usize);
            let vj = sim.cell.image(t.pair.image).apply(p.vel[j]);
            let v_n = (p.vel[i] - vj).dot(n);
            let normal = t.record.force.dot(n);
            let sum = f64::from(parts.elastic_plastic + parts.cohesive + parts.viscous);
            scale = scale.max(normal.abs());
            assert!(
                (sum - normal).abs() <= 1e-5 * normal.abs().max(1e-9),
                "{sum} vs {normal}"
            );
            let viscous = -gamma * v_n;
            assert!(
                (f64::from(parts.viscous) - viscous).abs() <= 1e-5 * scale.max(viscous.abs()),
                "viscous {} vs {viscous}",
                parts.viscous
            );
        }
    }

    /// The cloud lists particles by identity: renumbering between two captures changes
    /// neither the points of a frame nor the rates (to rounding) of the next.
    #[test]
    fn frames_follow_particles_through_a_renumbering() {
        let mut a = Simulation::random_packing(400, 0.004);
        a.run_steps(20);
        let mut b = a.clone();
        let reverse: Vec<u32> = (0..b.particles.len() as u32).rev().collect();
        b.rebuild_as(Numbering::Given(reverse));
        a.rebuild_as(Numbering::Keep);
        let (mut ca, mut cb) = (FrameCapture::default(), FrameCapture::default());
        let (fa, fb) = (ca.particles(&a), cb.particles(&b));
        assert_eq!((&fa.positions, &fa.ids), (&fb.positions, &fb.ids));
        assert_eq!(scene(&a, 0.0).mobile_radii, scene(&b, 0.0).mobile_radii);
        a.run_steps(200);
        b.run_steps(200);
        let (wa, wb) = (
            ca.particles(&a).azimuthal_rate,
            cb.particles(&b).azimuthal_rate,
        );
        let scale = wa.iter().fold(0f32, |m, w| m.max(w.abs()));
        assert!(scale > 0.0);
        for (k, (x, y)) in wa.iter().zip(&wb).enumerate() {
            assert!((x - y).abs() <= 1e-4 * scale, "point {k}: {x} {y}");
        }
    }
}
