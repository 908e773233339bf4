//! Numerical stability at the extremes, in short runs of the tiny scene: strong adhesion,
//! the time step at its limit, fast and slow rotation, wide and no polydispersity, no
//! plasticity; and a run that does blow up is stopped with a clear diagnosis.

use crate::common::scene;
use shearband::params::Params;
use shearband::prepare::prepare_bed;
use shearband::session::{Control, Session};

/// Prepares the bed of `params`, shears it for `duration` and checks it stayed sound.
/// Returns (max overlap / radius, kinetic energy / wall energy scale).
fn shear(params: &Params, duration: f64) -> (f64, f64) {
    let (bed, _) = prepare_bed(params);
    let n = bed.particles.len();
    let mut session = Session::new(params.clone(), bed, None, None);
    session
        .apply(Control::Run(duration))
        .unwrap_or_else(|e| panic!("{}: {e}", params.name));
    let sim = &session.sim;
    assert_eq!(sim.particles.len(), n);
    sim.check_health(1.0).unwrap();
    // Kinetic energy scale: the whole bed moving with the outer wall, ½·M·(Ω·Ro)², plus a
    // thousandth of its potential energy M·g·H (what settling leaves at rest).
    let mass: f64 = sim.particles.mass.iter().sum();
    let v_wall = sim.env.omega * sim.cell.outer_radius;
    let height = shearband::prepare::bed_height(&sim.particles);
    let scale = 0.5 * mass * v_wall * v_wall + 1e-3 * mass * params.drive.gravity * height;
    (
        sim.max_relative_overlap(),
        sim.energies().kinetic / scale.max(1e-300),
    )
}

#[test]
fn strongest_adhesion_stays_bounded() {
    let mut p = scene::tiny_params();
    p.material.kc = 200.0;
    p.drive.duration = 0.06;
    let (overlap, ke) = shear(&p, 0.06);
    // δmax^p is 6 % of the radius for two mean particles (12.5 % against a wall): at these
    // loads no overlap reaches a tenth of the radius.
    assert!(overlap < 0.1, "max overlap {overlap} radii");
    assert!(ke < 1.0, "kinetic energy {ke} x the wall's");
}

#[test]
fn time_step_at_the_stability_limit_is_stable_and_above_is_refused() {
    let mut p = scene::tiny_params();
    let d = p.derived();
    let limit_fraction = d.contact_duration / d.dt_limit;
    p.time.dt_fraction = limit_fraction * (1.0 + 1e-9);
    p.validate().unwrap();
    let (overlap, ke) = shear(&p, 0.02);
    assert!(overlap < 0.1 && ke < 1.0, "overlap {overlap}, ke {ke}");
    p.time.dt_fraction = limit_fraction * 1.01;
    p.validate().unwrap();
    shear(&p, 0.02);
    p.time.dt_fraction = limit_fraction * 0.99;
    let err = p.validate().unwrap_err().to_string();
    assert!(
        err.contains("time.dt_fraction") && err.contains("stability limit"),
        "{err}"
    );
}

#[test]
fn fast_and_slow_rotation() {
    for omega in [0.2, 0.002] {
        let mut p = scene::tiny_params();
        p.drive.omega = omega;
        let (overlap, ke) = shear(&p, 0.02);
        assert!(
            overlap < 0.1 && ke < 1.0,
            "omega {omega}: overlap {overlap}, ke {ke}"
        );
    }
}

#[test]
fn polydispersity_from_one_to_a_quarter() {
    for ratio in [1.0, 0.25] {
        let mut p = scene::tiny_params();
        p.particles.radius_ratio = ratio;
        p.validate().unwrap();
        let (overlap, ke) = shear(&p, 0.02);
        assert!(
            overlap < 0.1 && ke < 1.0,
            "a_min/a_max {ratio}: overlap {overlap}, ke {ke}"
        );
    }
}

#[test]
fn no_plasticity_and_no_cohesion() {
    let mut p = scene::tiny_params();
    p.material.kp = p.material.k1;
    p.material.kc = 0.0;
    p.validate().unwrap();
    let (overlap, ke) = shear(&p, 0.02);
    assert!(overlap < 0.1 && ke < 1.0, "overlap {overlap}, ke {ke}");
}

#[test]
fn a_blow_up_is_stopped_with_a_diagnosis() {
    let p = scene::tiny_params();
    let (bed, _) = prepare_bed(&p);
    let mut session = Session::new(p.clone(), bed, None, None);
    session.apply(Control::Run(0.002)).unwrap();
    // Bypass validation: eight times the stable step.
    session.sim.dt = 8.0 * p.derived().dt_limit;
    let mut error = None;
    for _ in 0..2000 {
        session.sim.step();
        if let Err(e) = session.sim.check_health(1.0) {
            error = Some(e);
            break;
        }
    }
    let e = error.expect("an unstable step must be detected");
    let msg = e.to_string();
    assert!(
        msg.contains("instability at step") && msg.contains("particle"),
        "{msg}"
    );
    assert!(msg.contains("likely cause"), "{msg}");
}
