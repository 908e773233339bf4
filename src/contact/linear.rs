//! The linear spring-dashpot (Cundall and Strack 1979) with the tangential spring and
//! Coulomb friction of Luding's law: no plasticity, no adhesion. The law of most DEM
//! benchmarks (LAMMPS `granular` `hooke`, docs/performance.md), and the reference the
//! restitution and contact-duration closed forms hold for exactly.

use serde::{Deserialize, Serialize};

use super::{ContactLaw, ContactState, Force, History, Kinematics, friction};
use crate::real::{Real, Vec3};

/// The linear spring-dashpot after any preset scaling, SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    /// Normal spring stiffness k [N/m].
    pub k: f64,
    /// Normal viscous damping γn [kg/s].
    pub gamma_n: f64,
    /// Tangential spring stiffness kt [N/m].
    pub kt: f64,
    /// Tangential viscous damping γt [kg/s].
    pub gamma_t: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
}

impl ContactLaw for Linear {
    /// f_n = k·δ − γn·v_n; the Coulomb limit μ·k·δ (damping left out, as in Luding's law).
    #[inline(always)]
    fn evaluate<R: Real>(
        &self,
        k: &Kinematics<R, R::V3>,
        history: &mut History<R, R::V3>,
        dt: f64,
    ) -> Force<R, R::V3> {
        let n = k.normal;
        let f_el = R::splat(self.k) * k.overlap;
        let v_n = k.relative_velocity.dot(n);
        let f_n = f_el - R::splat(self.gamma_n) * v_n;
        let v_t = k.relative_velocity - n.scale(v_n);
        let limit = R::splat(self.mu) * f_el.max(R::splat(0.0));
        let (f_t, xi) = friction::<R>(n, v_t, history.xi, (self.kt, self.gamma_t), limit, dt);
        history.xi = xi;
        Force {
            force: n.scale(f_n) + f_t,
            n_cross_ft: n.cross(f_t),
            normal_force: f_el,
        }
    }

    fn normal_stiffness(&self) -> f64 {
        self.k
    }

    fn normal_damping(&self) -> f64 {
        self.gamma_n
    }

    fn tangential_stiffness(&self) -> f64 {
        self.kt
    }

    /// ½·k·δ².
    fn elastic_energy(&self, overlap: f64, _d_eff: f64, _history: &ContactState) -> f64 {
        0.5 * self.k * overlap * overlap
    }

    fn pull_off_force(&self, _d_eff: f64, _load: f64) -> f64 {
        0.0
    }

    fn plastic_overlap(&self, _d_eff: f64) -> f64 {
        f64::INFINITY
    }

    fn without_adhesion(&self) -> Self {
        *self
    }

    fn parameters(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("k", self.k),
            ("gamma_n", self.gamma_n),
            ("kt", self.kt),
            ("gamma_t", self.gamma_t),
            ("mu", self.mu),
        ]
    }

    fn problems(&self) -> Vec<String> {
        if self.k > 0.0 {
            Vec::new()
        } else {
            vec![format!("law.k = {}: must be > 0", self.k)]
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::contact::{ContactKinematics, Law, contact_duration, restitution};

    const LAW: Linear = Linear {
        k: 100.0,
        gamma_n: 2e-3,
        kt: 2.0 / 7.0 * 100.0,
        gamma_t: 5e-4,
        mu: 0.5,
    };

    /// Integrates the normal motion of one contact of reduced mass `m` hitting at `v0`
    /// (velocity Verlet, dt = t_c/2000): returns the contact's duration and the
    /// restitution coefficient, and the largest relative error of the energy balance
    /// ½m·v² + ½k·δ² + dissipated work.
    fn collide(law: &Linear, m: f64, v0: f64) -> (f64, f64, f64) {
        let dt = contact_duration(law.k, law.gamma_n, m) / 2000.0;
        let (mut delta, mut v) = (0.0f64, v0);
        let (mut t, mut dissipated, mut worst) = (0.0, 0.0, 0.0f64);
        let mut h = ContactState::default();
        let force = |delta: f64, v: f64, h: &mut ContactState| {
            let k = ContactKinematics {
                normal: DVec3::Z,
                overlap: delta,
                d_eff: 1e-3,
                relative_velocity: DVec3::new(0.0, 0.0, -v),
            };
            law.evaluate(&k, h, dt).force.z
        };
        let mut f = force(1e-15, v, &mut h);
        let e0 = 0.5 * m * v0 * v0;
        loop {
            let v_half = v - 0.5 * dt * f / m;
            delta += v_half * dt;
            if delta <= 0.0 {
                // Left the contact within the step: interpolate the exit.
                t += dt * (delta - v_half * dt) / (-v_half * dt);
                return (t, -v_half / v0, worst);
            }
            let f_new = force(delta, v_half, &mut h);
            v = v_half - 0.5 * dt * f_new / m;
            dissipated += law.gamma_n * v_half * v_half * dt;
            f = f_new;
            t += dt;
            let e = 0.5 * m * v * v + law.elastic_energy(delta, 1e-3, &h) + dissipated;
            worst = worst.max((e / e0 - 1.0).abs());
        }
    }

    #[test]
    fn restitution_and_duration_match_the_closed_forms() {
        let m = 0.5 * 2000.0 * 4.0 / 3.0 * std::f64::consts::PI * 1.1e-3f64.powi(3);
        let (t, e, energy) = collide(&LAW, m, 0.1);
        let (t_c, e_c) = (
            contact_duration(LAW.k, LAW.gamma_n, m),
            restitution(LAW.k, LAW.gamma_n, m),
        );
        // δ(t) = v0/ω·exp(−ηt)·sin(ωt) closes at t_c exactly (the dashpot pulls at the
        // end: the linear law's known attraction), with e = exp(−η·t_c). Within the
        // step t_c/2000 and its error on the exit velocity:
        assert!((t / t_c - 1.0).abs() < 1e-3, "t = {t}, t_c = {t_c}");
        assert!((e / e_c - 1.0).abs() < 1e-3, "e = {e}, closed form {e_c}");
        assert!(energy < 1e-4, "energy balance off by {energy}");
    }

    /// Without damping the collision is elastic: e = 1, t_c = π·sqrt(m/k), energy kept.
    #[test]
    fn undamped_collision_is_elastic() {
        let law = Linear {
            gamma_n: 0.0,
            ..LAW
        };
        let m = 1e-5;
        let (t, e, energy) = collide(&law, m, 0.05);
        let t_c = std::f64::consts::PI * (m / law.k).sqrt();
        assert!((t / t_c - 1.0).abs() < 1e-3, "t = {t}, t_c = {t_c}");
        assert!((e - 1.0).abs() < 1e-6, "e = {e}");
        assert!(energy < 1e-6, "energy balance off by {energy}");
    }

    /// A sliding contact is cut to μ·k·δ, and the spring then matches the cut force.
    #[test]
    fn coulomb_limit_is_mu_k_delta() {
        let mut h = ContactState::default();
        let k = ContactKinematics {
            normal: DVec3::Z,
            overlap: 1e-5,
            d_eff: 1e-3,
            relative_velocity: DVec3::new(10.0, 0.0, 0.0),
        };
        let out = LAW.evaluate(&k, &mut h, 1e-3);
        let f_t = out.force.truncate().length();
        let limit = LAW.mu * LAW.k * 1e-5;
        assert!((f_t - limit).abs() < 1e-15, "{f_t} vs {limit}");
        assert_eq!(out.normal_force, LAW.k * 1e-5);
        // The spring gives the cut force again: −kt·ξ − γt·v_t = f_t.
        let again = -LAW.kt * h.xi - LAW.gamma_t * k.relative_velocity;
        assert!((again - out.force.with_z(0.0)).length() < 1e-12 * limit);
        assert_eq!(h.delta_max, 0.0, "no plastic history");
    }

    #[test]
    fn lanes_give_the_scalar_bits() {
        let mut sliding = 0;
        crate::contact::tests::lanes_give_the_scalar_bits(Law::from(LAW), 1e-5, |k, f| {
            let f_t = f.force - f.force.dot(k.normal) * k.normal;
            let limit = LAW.mu * f.normal_force;
            sliding += ((f_t.length() - limit).abs() <= 1e-9 * limit) as usize;
        });
        assert!(sliding > 10, "{sliding}");
    }
}
