//! Velocity Verlet for translation and rotation (spheres need no orientation), and the
//! prescribed rigid motion of glued particles.
//!
//! A step is two passes over the particles: [`kick_drift`] (half kick, drift, and the
//! largest displacement since the last neighbour-list build), then the force gather, which
//! ends with the second half kick ([`half_kick`]) while the particle's force is at hand.

use glam::DVec3;
use rayon::prelude::*;

use crate::geometry::ZRotation;
use crate::particles::{Kind, Particles};

/// v += F/m·h, ω += τ/I·h for a solid sphere of mass `m` and radius `a`.
#[inline]
pub fn half_kick(v: &mut DVec3, w: &mut DVec3, f: DVec3, t: DVec3, m: f64, a: f64, h: f64) {
    *v += f * (h / m);
    *w += t * (h / (0.4 * m * a * a));
}

/// Half kick and drift of mobile particles (x += v·dt); turning glued particles rotate
/// rigidly by `turn` (Ω·dt about z) with v = Ω ẑ × x, ω = Ω ẑ. Returns the largest squared
/// displacement from `reference` (positions at the last neighbour-list build).
pub fn kick_drift(
    particles: &mut Particles,
    h: f64,
    dt: f64,
    turn: ZRotation,
    omega: f64,
    reference: &[DVec3],
) -> f64 {
    let Particles {
        pos,
        vel,
        ang_vel,
        force,
        torque,
        radius,
        mass,
        kind,
        ..
    } = particles;
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(ang_vel.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .map(|(p, ((x, v), w))| {
            match kind[p] {
                Kind::Mobile => {
                    half_kick(v, w, force[p], torque[p], mass[p], radius[p], h);
                    *x += *v * dt;
                }
                Kind::Fixed => {}
                Kind::Turning => {
                    *x = turn.apply(*x);
                    *v = DVec3::new(-omega * x.y, omega * x.x, 0.0);
                    *w = DVec3::new(0.0, 0.0, omega);
                }
            }
            reference
                .get(p)
                .map_or(f64::INFINITY, |r| (*x - *r).length_squared())
        })
        .reduce(|| 0.0, f64::max)
}
