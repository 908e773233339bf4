//! The angled periodic boundary is invisible: a pair of touching particles sliding across it
//! in a 30° wedge feels exactly what it feels in the whole ring, where nothing wraps.

use glam::DVec3;
use shearband::contact::Luding;
use shearband::forces::Environment;
use shearband::geometry::{Cell, ZRotation};
use shearband::particles::Particles;
use shearband::simulation::Simulation;

const A: f64 = 1.1e-3;

fn law() -> Luding {
    Luding {
        k1: 100.0,
        kp: 500.0,
        kc: 50.0,
        phi_f: 0.05,
        gamma_n: 0.002,
        kt: 100.0,
        gamma_t: 0.0005,
        mu: 1.0,
    }
}

/// A touching pair at r = 5 cm straddling θ = 30°, moving azimuthally, one spinning.
fn pair_across(opening_deg: f64) -> Simulation {
    let r = 0.05;
    let t0 = (30.0f64 - 0.6).to_radians();
    let t1 = t0 + (2.0 * A - 0.02 * A) / r;
    let at = |t: f64| DVec3::new(r * t.cos(), r * t.sin(), 0.05);
    let mut p = Particles::default();
    p.push(at(t0), A, 2000.0);
    p.push(at(t1), A, 2000.0);
    let tangent = |t: f64| DVec3::new(-t.sin(), t.cos(), 0.0);
    p.vel[0] = 0.05 * tangent(t0);
    p.vel[1] = 0.05 * tangent(t0) + DVec3::new(0.0, 0.0, 0.002);
    p.ang_vel[1] = DVec3::new(0.0, 0.0, 20.0);
    let cell = Cell::new(0.0147, 0.085, 0.11, opening_deg.to_radians());
    let env = Environment {
        gravity: 0.0,
        omega: 0.0,
        damping: 0.0,
    };
    Simulation::new(cell, law(), p, env, 5e-6, 0.1 * A)
}

#[test]
fn crossing_the_periodic_plane_keeps_speed_and_forces_continuous() {
    let mut wedge = pair_across(30.0);
    let mut ring = pair_across(360.0);
    assert!(wedge.cell.is_periodic() && !ring.cell.is_periodic());
    let mut wrapped = false;
    let mut max_force = 0.0f64;
    for _ in 0..6000 {
        wedge.step();
        ring.step();
        for i in 0..2 {
            let (pw, pr) = (&wedge.particles, &ring.particles);
            let scale = pr.force[i].length().max(1e-6);
            max_force = max_force.max(pr.force[i].length());
            assert!((pw.vel[i].length() - pr.vel[i].length()).abs() < 1e-12);
            assert!(
                (pw.force[i].length() - pr.force[i].length()).abs() < 1e-8 * scale,
                "force of particle {i} jumps at step {}",
                wedge.steps
            );
            assert!((pw.torque[i].length() - pr.torque[i].length()).abs() < 1e-8 * scale * A);
            // Same point of the ring, up to the wedge's rotation by a multiple of Θ.
            let back = |k: i32| ZRotation::new(k as f64 * 30f64.to_radians());
            let matched = (-1..=1).any(|k| (back(k).apply(pw.pos[i]) - pr.pos[i]).length() < 1e-12);
            assert!(matched, "particle {i} off its unwrapped path");
        }
        wrapped |= Cell::azimuth(wedge.particles.pos[0]) < 10f64.to_radians();
    }
    assert!(wrapped, "the test pair never crossed the plane");
    assert!(
        max_force > 1e-4,
        "the pair must stay in contact: max |F| = {max_force}"
    );
}
