//! Velocity Verlet for translation and rotation (spheres need no orientation), and the
//! prescribed rigid motion of glued particles.
//!
//! A step is two passes over the particles: [`kick_drift`] (half kick, drift, and the
//! largest displacement since the last neighbour-list build), then the force gather, which
//! ends with the second half kick ([`half_kick`]) while the particle's force is at hand.
//! Between steps nobody looks at, the gather goes on with the next step's kick and drift
//! ([`Drift`]), so a run of steps needs one pass over the particles per step, not two.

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

/// The first half of a velocity-Verlet step, as the particles see it: half kick `h`,
/// drift over `dt`, and the rigid turn of glued turning walls.
#[derive(Clone, Copy, Debug)]
pub struct Drift<'a> {
    /// Half kick \[s\].
    pub h: f64,
    /// Time step \[s\].
    pub dt: f64,
    /// Rotation of the turning walls over the step (Ω·dt about z).
    pub turn: ZRotation,
    /// Ω [rad/s].
    pub omega: f64,
    /// Positions at the last neighbour-list build \[m\].
    pub reference: &'a [DVec3],
}

impl<'a> Drift<'a> {
    /// The first half of a step of `dt` with the walls turning at `omega`.
    pub fn new(dt: f64, omega: f64, reference: &'a [DVec3]) -> Self {
        Self {
            h: 0.5 * dt,
            dt,
            turn: ZRotation::new(omega * dt),
            omega,
            reference,
        }
    }

    /// Half kick and drift of particle `p` if mobile (force `f`, torque `t`); a turning
    /// glued particle rotates rigidly by `turn` with v = Ω ẑ × x, ω = Ω ẑ. Returns its
    /// squared displacement from the reference.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn particle(
        &self,
        p: usize,
        kind: Kind,
        x: &mut DVec3,
        v: &mut DVec3,
        w: &mut DVec3,
        f: DVec3,
        t: DVec3,
        m: f64,
        a: f64,
    ) -> f64 {
        match kind {
            Kind::Mobile => {
                half_kick(v, w, f, t, m, a, self.h);
                *x += *v * self.dt;
            }
            Kind::Fixed => {}
            Kind::Turning => {
                *x = self.turn.apply(*x);
                *v = DVec3::new(-self.omega * x.y, self.omega * x.x, 0.0);
                *w = DVec3::new(0.0, 0.0, self.omega);
            }
        }
        self.reference
            .get(p)
            .map_or(f64::INFINITY, |r| (*x - *r).length_squared())
    }
}

/// [`Drift::particle`] for every particle; returns the largest squared displacement from
/// the reference (positions at the last neighbour-list build). The force pass does the
/// same for the next step while it holds each particle ([`crate::forces::compute_forces`]).
pub fn kick_drift(particles: &mut Particles, drift: &Drift) -> f64 {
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
            drift.particle(p, kind[p], x, v, w, force[p], torque[p], mass[p], radius[p])
        })
        .reduce(|| 0.0, f64::max)
}
