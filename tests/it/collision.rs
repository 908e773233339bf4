//! Two-particle head-on collisions against the closed forms of a linear spring-dashpot,
//! through the whole step (neighbour list, pair pass, integrator).

use glam::DVec3;
use shearband::contact::{Law, Linear, Luding, contact_duration, restitution};
use shearband::forces::Environment;
use shearband::geometry::Cell;
use shearband::particles::Particles;
use shearband::simulation::Simulation;

const A: f64 = 1.1e-3;
const RHO: f64 = 2000.0;

/// Two equal particles far from every wall, approaching head-on along x at ±v/2: the
/// restitution, the kinetic energy after over before, and the closed form's restitution;
/// and the simulation, run through the collision.
fn collide(law: Linear, dt_fraction: f64) -> (f64, f64, f64, Simulation) {
    collide_with(law.into(), law, dt_fraction)
}

/// [`collide`] with `law`, timed and judged by the linear law `linear`.
fn collide_with(law: Law, linear: Linear, dt_fraction: f64) -> (f64, f64, f64, Simulation) {
    let cell = Cell::new(0.01, 0.05, 0.1, std::f64::consts::TAU);
    let mut p = Particles::default();
    let gap = 0.2 * A;
    let c = DVec3::new(0.05, 0.0, 0.05);
    p.push(c - DVec3::X * (A + 0.5 * gap), A, RHO);
    p.push(c + DVec3::X * (A + 0.5 * gap), A, RHO);
    let v = 0.05;
    p.vel[0] = DVec3::X * (0.5 * v);
    p.vel[1] = -DVec3::X * (0.5 * v);
    let m_red = 0.5 * p.mass[0];
    let t_c = contact_duration(linear.k, linear.gamma_n, m_red);
    let env = Environment {
        gravity: 0.0,
        omega: 0.0,
        damping: 0.0,
    };
    let mut sim = Simulation::new(cell, law, p, env, t_c / dt_fraction, 0.1 * A);
    let ke0 = 0.25 * sim.particles.mass[0] * v * v;
    let steps = ((gap / v + 2.0 * t_c) / sim.dt) as u64;
    sim.run_steps(steps);
    let v_after = (sim.particles.vel[1] - sim.particles.vel[0]).x;
    let ke1 = sim.energies().kinetic;
    (
        v_after / v,
        ke1 / ke0,
        restitution(linear.k, linear.gamma_n, m_red),
        sim,
    )
}

fn linear(gamma_n: f64) -> Linear {
    Linear {
        k: 500.0,
        gamma_n,
        kt: 0.0,
        gamma_t: 0.0,
        mu: 0.0,
    }
}

/// Luding's law without plasticity (kp = k1) or adhesion is the linear law, bit for bit.
#[test]
fn luding_without_plasticity_is_the_linear_law() {
    let lin = Linear {
        kt: 2.0 / 7.0 * 500.0,
        gamma_t: 5e-4,
        mu: 0.3,
        ..linear(0.02)
    };
    let luding = Luding {
        k1: lin.k,
        kp: lin.k,
        kc: 0.0,
        phi_f: 0.05,
        gamma_n: lin.gamma_n,
        kt: lin.kt,
        gamma_t: lin.gamma_t,
        mu: lin.mu,
    };
    let (_, _, _, a) = collide(lin, 200.0);
    let (_, _, _, b) = collide_with(luding.into(), lin, 200.0);
    assert_eq!(a.particles.pos, b.particles.pos);
    assert_eq!(a.particles.vel, b.particles.vel);
}

#[test]
fn restitution_matches_linear_spring_dashpot() {
    // e = exp(-η t_c); velocity Verlet's error in e is O(dt/t_c), < 1e-3 at t_c/2000.
    for gamma_n in [0.002, 0.02] {
        let (e, _, expected, _) = collide(linear(gamma_n), 2000.0);
        assert!(
            (e - expected).abs() < 1e-3,
            "gamma_n {gamma_n}: e = {e}, closed form {expected}"
        );
        assert!(expected < 1.0);
    }
}

#[test]
fn undamped_frictionless_collision_conserves_energy() {
    let (e, ke_ratio, _, _) = collide(linear(0.0), 2000.0);
    assert!(
        (ke_ratio - 1.0).abs() < 1e-6,
        "KE after / before = {ke_ratio}"
    );
    assert!((e - 1.0).abs() < 1e-6);
}

#[test]
fn momentum_is_conserved_with_plasticity_and_cohesion() {
    // Newton's third law holds pair by pair, whatever the branch of the law.
    let law = Luding {
        k1: 100.0,
        kp: 500.0,
        kc: 100.0,
        phi_f: 0.05,
        gamma_n: 0.002,
        kt: 2.0 / 7.0 * 100.0,
        gamma_t: 0.0005,
        mu: 0.01,
    };
    let cell = Cell::new(0.01, 0.05, 0.1, std::f64::consts::TAU);
    let mut p = Particles::default();
    let c = DVec3::new(0.05, 0.0, 0.05);
    p.push(c - DVec3::new(A, 0.3 * A, 0.0), A, RHO);
    p.push(c + DVec3::new(A * 0.9, 0.0, 0.0), 0.8 * A, RHO);
    p.vel[0] = DVec3::new(0.03, 0.01, 0.0);
    p.vel[1] = DVec3::new(-0.02, 0.0, 0.005);
    p.ang_vel[0] = DVec3::new(0.0, 0.0, 30.0);
    let env = Environment {
        gravity: 0.0,
        omega: 0.0,
        damping: 0.0,
    };
    let mut sim = Simulation::new(cell, law, p, env, 2e-6, 0.1 * A);
    let p0 = sim.momentum();
    sim.run_steps(2000);
    let p1 = sim.momentum();
    assert!((p1 - p0).length() < 1e-12 * p0.length(), "{p0} -> {p1}");
}

#[test]
fn pair_records_carry_the_signed_overlap() {
    // Regression: pairs of the Verlet list that do not touch once reported their gap as a
    // positive overlap, which counted them as contacts in every measurement.
    let params = shearband::params::Params::load("teaching").unwrap();
    let mut params = params;
    params.cell.fill_height = 0.012;
    let (sim, _) = shearband::prepare::prepare_bed(&params);
    let p = &sim.particles;
    let mut separated = 0;
    for (pair, out) in sim.neighbors.pairs.iter().zip(&sim.pair_forces) {
        let (i, j) = (pair.i as usize, pair.j as usize);
        let xj = sim.cell.image(pair.image).apply(p.pos[j]);
        let overlap = p.radius[i] + p.radius[j] - (p.pos[i] - xj).length();
        assert!(
            (out.overlap - overlap).abs() < 1e-15,
            "{} vs {overlap}",
            out.overlap
        );
        if overlap <= 0.0 {
            separated += 1;
            assert_eq!(out.normal_force, 0.0);
        }
    }
    assert!(
        separated > 0,
        "the list holds pairs within the skin that do not touch"
    );
}
