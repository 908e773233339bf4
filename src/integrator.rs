//! Velocity Verlet for translation and rotation (spheres need no orientation), and the
//! prescribed rigid motion of glued particles.

use glam::DVec3;
use rayon::prelude::*;

use crate::geometry::ZRotation;
use crate::particles::{Kind, Particles};

/// Half kick: v += F/m·h, ω += τ/I·h for mobile particles.
pub fn kick(particles: &mut Particles, h: f64) {
    let Particles {
        vel,
        ang_vel,
        force,
        torque,
        radius,
        mass,
        kind,
        ..
    } = particles;
    vel.par_iter_mut()
        .zip(ang_vel.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(p, (v, w))| {
            if kind[p] == Kind::Mobile {
                let m = mass[p];
                *v += force[p] * (h / m);
                *w += torque[p] * (h / (0.4 * m * radius[p] * radius[p]));
            }
        });
}

/// Drift: x += v·dt for mobile particles; turning glued particles rotate rigidly by Ω·dt
/// about the z axis (`turn` is that rotation) with v = Ω ẑ × x and ω = Ω ẑ.
pub fn drift(particles: &mut Particles, dt: f64, turn: ZRotation, omega: f64) {
    let Particles {
        pos,
        vel,
        ang_vel,
        kind,
        ..
    } = particles;
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(ang_vel.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(p, ((x, v), w))| match kind[p] {
            Kind::Mobile => *x += *v * dt,
            Kind::Fixed => {}
            Kind::Turning => {
                *x = turn.apply(*x);
                *v = DVec3::new(-omega * x.y, omega * x.x, 0.0);
                *w = DVec3::new(0.0, 0.0, omega);
            }
        });
}
