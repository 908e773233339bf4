//! The adhesive elasto-plastic contact law of Luding (Granular Matter 10, 235, 2008),
//! the paper's eqs. (1)-(2), with viscous damping and Coulomb sliding friction.

use serde::{Deserialize, Serialize};

use super::{ContactLaw, ContactState, Force, History, Kinematics, friction};
use crate::real::{Real, Vec3};

/// Luding's law after any preset scaling, SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Luding {
    /// Loading (plastic) stiffness k1 [N/m].
    pub k1: f64,
    /// Limit unloading stiffness kp [N/m], kp >= k1.
    pub kp: f64,
    /// Adhesion ("cohesion") stiffness kc [N/m].
    pub kc: f64,
    /// Plasticity depth φf: δmax^p is φf of the effective diameter, scaled by kp/(kp-k1).
    pub phi_f: f64,
    /// Normal viscous damping γn [kg/s].
    pub gamma_n: f64,
    /// Tangential spring stiffness kt [N/m].
    pub kt: f64,
    /// Tangential viscous damping γt [kg/s].
    pub gamma_t: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
}

impl Luding {
    /// δmax^p = kp/(kp-k1)·φf·d_eff, the overlap at which the limit branch starts (eq. 2),
    /// for the effective diameter d_eff. Infinite for kp = k1 (no plasticity).
    pub fn delta_star(&self, d_eff: f64) -> f64 {
        self.delta_star_per_diameter() * d_eff
    }

    /// δmax^p per unit effective diameter, kp/(kp-k1)·φf.
    pub fn delta_star_per_diameter(&self) -> f64 {
        if self.kp > self.k1 {
            self.kp / (self.kp - self.k1) * self.phi_f
        } else {
            f64::INFINITY
        }
    }

    /// Unloading stiffness k2(δmax), eq. (2): linear from k1 to kp, then kp. Through
    /// 1/δmax^p, which depends on the pair alone: the pair pass computes it while the
    /// overlap is still being computed, so no division waits on the overlap.
    #[inline(always)]
    fn k2<R: Real>(&self, delta_max: R, delta_star: R) -> R {
        R::select(
            delta_max.ge(delta_star),
            R::splat(self.kp),
            R::splat(self.k1)
                + R::splat(self.kp - self.k1) * (delta_max * (R::splat(1.0) / delta_star)),
        )
    }

    /// Pull-off force magnitude after loading to `delta_max`, eq. (1):
    /// f_m = kc·(k2-k1)/(k2+kc)·δmax.
    fn pull_off(&self, delta_max: f64, delta_star: f64) -> f64 {
        let dm = delta_max.min(delta_star);
        let k2 = self.k2(dm, delta_star);
        if k2 + self.kc == 0.0 {
            return 0.0;
        }
        self.kc * (k2 - self.k1) / (k2 + self.kc) * dm
    }
}

impl ContactLaw for Luding {
    /// Loading on k1, unloading/reloading on k2(δmax) through δ0 = (1-k1/k2)·δmax, i.e.
    /// f = k2·(δ − δ0) = k2·δ − (k2 − k1)·δmax (the form computed: no division), the
    /// adhesive limit −kc·δ, and the reversible limit branch once δmax = δmax^p. Hitting
    /// the adhesive limit lowers δmax so that reloading starts on a new branch through the
    /// current point (MercuryDPM's `LinearPlasticViscoelastic`).
    ///
    /// The Coulomb limit uses the adhesion-shifted normal force μ·(f_hys + kc·δ), as Luding
    /// (2008) proposes: a contact held together by adhesion still resists sliding, and the
    /// limit is never negative (f_hys >= −kc·δ). Damping is left out of the limit so that
    /// friction does not flicker with the normal velocity.
    #[inline(always)]
    fn evaluate<R: Real>(
        &self,
        k: &Kinematics<R, R::V3>,
        history: &mut History<R, R::V3>,
        dt: f64,
    ) -> Force<R, R::V3> {
        let (n, overlap) = (k.normal, k.overlap);
        let ds = k.d_eff * R::splat(self.delta_star_per_diameter());
        let (k1, kc) = (R::splat(self.k1), R::splat(self.kc));
        let mut dm = R::select(
            overlap.gt(history.delta_max),
            overlap.min(ds),
            history.delta_max,
        );
        let k2 = self.k2(dm, ds);
        let force = k2 * overlap - (k2 - k1) * dm;
        let adhesive_limit = R::splat(-self.kc) * overlap;
        let adhesive = force.lt(adhesive_limit);
        // Where adhesive, k2 > k1: with k2 = k1 the force k1·δ is never below −kc·δ.
        dm = R::select(adhesive, (k2 + kc) / (k2 - k1) * overlap, dm);
        let f_hys = R::select(adhesive, adhesive_limit, force);
        history.delta_max = dm;

        let v_n = k.relative_velocity.dot(n);
        let f_n = f_hys - R::splat(self.gamma_n) * v_n;
        let v_t = k.relative_velocity - n.scale(v_n);
        let limit = R::splat(self.mu) * (f_hys + kc * overlap).max(R::splat(0.0));
        let (f_t, xi) = friction::<R>(n, v_t, history.xi, (self.kt, self.gamma_t), limit, dt);
        history.xi = xi;
        Force {
            force: n.scale(f_n) + f_t,
            n_cross_ft: n.cross(f_t),
            normal_force: f_hys,
        }
    }

    fn normal_stiffness(&self) -> f64 {
        self.kp.max(self.k1)
    }

    fn normal_damping(&self) -> f64 {
        self.gamma_n
    }

    fn tangential_stiffness(&self) -> f64 {
        self.kt
    }

    /// ½·k2·(δ-δ0)² on the current branch (the repulsive part plus the adhesive branch).
    fn elastic_energy(&self, overlap: f64, d_eff: f64, history: &ContactState) -> f64 {
        let k2 = self.k2(history.delta_max, self.delta_star(d_eff));
        let delta0 = (k2 - self.k1) / k2 * history.delta_max;
        let s = overlap - delta0;
        0.5 * k2 * s * s
    }

    /// Eq. (1) at δmax = `load`·δmax^p; at `load` = 1 the numerator of eq. (4).
    fn pull_off_force(&self, d_eff: f64, load: f64) -> f64 {
        let ds = self.delta_star(d_eff);
        if ds.is_finite() {
            self.pull_off(load * ds, ds)
        } else {
            0.0
        }
    }

    fn plastic_overlap(&self, d_eff: f64) -> f64 {
        self.delta_star(d_eff)
    }

    fn without_adhesion(&self) -> Self {
        Self { kc: 0.0, ..*self }
    }

    fn parameters(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("k1", self.k1),
            ("kp", self.kp),
            ("kc", self.kc),
            ("phi_f", self.phi_f),
            ("gamma_n", self.gamma_n),
            ("kt", self.kt),
            ("gamma_t", self.gamma_t),
            ("mu", self.mu),
        ]
    }

    fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.k1 <= 0.0 {
            out.push(format!("law.k1 = {}: must be > 0", self.k1));
        }
        if self.kp < self.k1 {
            out.push(format!("law.kp = {}: must be >= k1 = {}", self.kp, self.k1));
        }
        if !(self.phi_f > 0.0 && self.phi_f <= 1.0) {
            out.push(format!("law.phi_f = {}: must be in (0, 1]", self.phi_f));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::contact::{ContactKinematics, force_overlap_curve};

    fn paper(kc: f64) -> Luding {
        Luding {
            k1: 100.0,
            kp: 500.0,
            kc,
            phi_f: 0.05,
            gamma_n: 0.0,
            kt: 0.0,
            gamma_t: 0.0,
            mu: 0.0,
        }
    }

    const D: f64 = 1.1e-3;

    /// The normal force without damping at `overlap` for d_eff = [`D`], updating δmax.
    fn hys(law: &Luding, overlap: f64, delta_max: &mut f64) -> f64 {
        let k = ContactKinematics {
            normal: DVec3::Z,
            overlap,
            d_eff: D,
            relative_velocity: DVec3::ZERO,
        };
        let mut h = ContactState {
            delta_max: *delta_max,
            xi: DVec3::ZERO,
        };
        let f = law.evaluate(&k, &mut h, 0.0).normal_force;
        *delta_max = h.delta_max;
        f
    }

    #[test]
    fn loading_follows_k1() {
        let law = paper(50.0);
        let ds = law.delta_star(D);
        let mut dm = 0.0;
        for i in 1..=10 {
            let d = ds * i as f64 / 10.0;
            let f = hys(&law, d, &mut dm);
            assert!(
                (f - 100.0 * d).abs() < 1e-12,
                "f = {f}, k1 δ = {}",
                100.0 * d
            );
            assert_eq!(dm, d);
        }
    }

    #[test]
    fn unloading_follows_k2_and_vanishes_at_delta0() {
        let law = paper(50.0);
        let ds = law.delta_star(D);
        let dmax = 0.6 * ds;
        let mut dm = 0.0;
        hys(&law, dmax, &mut dm);
        let k2 = 100.0 + 400.0 * 0.6;
        let delta0 = (1.0 - 100.0 / k2) * dmax;
        for frac in [0.95, 0.8, 0.7] {
            let d = frac * dmax;
            let f = hys(&law, d, &mut dm);
            assert!((f - k2 * (d - delta0)).abs() < 1e-12);
        }
        let f0 = hys(&law, delta0, &mut dm);
        assert!(f0.abs() < 1e-15, "force at δ0 = {f0}");
    }

    #[test]
    fn pull_off_force_matches_eq1() {
        for kc in [5.0, 50.0, 200.0] {
            let law = paper(kc);
            let ds = law.delta_star(D);
            let dmax = 0.8 * ds;
            let mut dm = 0.0;
            hys(&law, dmax, &mut dm);
            // Unload in fine steps; the most negative force is the pull-off force.
            let mut fmin = 0.0f64;
            let n = 200_000;
            for i in (1..n).rev() {
                let d = dmax * i as f64 / n as f64;
                fmin = fmin.min(hys(&law, d, &mut dm));
            }
            let k2 = law.k2(dmax, ds);
            let expected = kc * (k2 - 100.0) / (k2 + kc) * dmax;
            assert!(
                (-fmin - expected).abs() < 1e-4 * expected,
                "kc {kc}: {fmin} vs {expected}"
            );
            assert!((law.pull_off(dmax, ds) - expected).abs() < 1e-15);
            assert!((law.pull_off_force(D, 0.8) - expected).abs() < 1e-15);
        }
    }

    #[test]
    fn reloading_returns_on_k2_then_k1() {
        let law = paper(50.0);
        let ds = law.delta_star(D);
        let dmax = 0.5 * ds;
        let mut dm = 0.0;
        hys(&law, dmax, &mut dm);
        let k2 = law.k2(dmax, ds);
        let delta0 = (1.0 - 100.0 / k2) * dmax;
        hys(&law, 0.9 * dmax, &mut dm);
        // Reload: back on the same k2 branch up to δmax ...
        let f = hys(&law, 0.95 * dmax, &mut dm);
        assert!((f - k2 * (0.95 * dmax - delta0)).abs() < 1e-12);
        let f = hys(&law, dmax, &mut dm);
        assert!((f - 100.0 * dmax).abs() < 1e-12);
        // ... and beyond it on k1 again (virgin loading).
        let f = hys(&law, 0.7 * ds, &mut dm);
        assert!((f - 100.0 * 0.7 * ds).abs() < 1e-12);
    }

    #[test]
    fn limit_branch_is_reversible_with_kp() {
        let law = paper(50.0);
        let ds = law.delta_star(D);
        let mut dm = 0.0;
        let f1 = hys(&law, 1.5 * ds, &mut dm);
        assert_eq!(dm, ds);
        // f = kp (δ − δ0) with δ0 = (1 − k1/kp) δ*; continuous with k1·δ* at δ*.
        let delta0 = (1.0 - 100.0 / 500.0) * ds;
        assert!((f1 - 500.0 * (1.5 * ds - delta0)).abs() < 1e-12);
        let f2 = hys(&law, 1.2 * ds, &mut dm);
        let f3 = hys(&law, 1.5 * ds, &mut dm);
        assert!((f2 - 500.0 * (1.2 * ds - delta0)).abs() < 1e-12);
        assert_eq!(f1, f3);
        let f4 = hys(&law, ds, &mut dm);
        assert!((f4 - 100.0 * ds).abs() < 1e-12);
    }

    #[test]
    fn no_attraction_without_cohesion() {
        let law = paper(0.0);
        let curve = force_overlap_curve(&law.into(), D, &[0.0, 1.2, 0.1, 0.9, 0.0, 0.5, 0.0], 400);
        assert!(curve.iter().all(|&(_, f)| f >= 0.0));
    }

    #[test]
    fn force_is_continuous_along_any_path() {
        // |Δf| <= (kp + kc)·|Δδ| between neighbouring samples: no jumps on any branch switch.
        for kc in [0.0, 33.0, 200.0] {
            let law = paper(kc);
            let path = [0.0, 0.7, 0.2, 1.3, 0.05, 0.9, -0.1, 0.6, 0.3, 0.8];
            let curve = force_overlap_curve(&law.into(), D, &path, 2000);
            for w in curve.windows(2) {
                let (d0, f0) = w[0];
                let (d1, f1) = w[1];
                if d0 <= 0.0 || d1 <= 0.0 {
                    continue;
                }
                let bound = (500.0 + kc) * (d1 - d0).abs() * (1.0 + 1e-9) + 1e-15;
                assert!(
                    (f1 - f0).abs() <= bound,
                    "kc {kc}: jump {} at δ={d0}",
                    f1 - f0
                );
            }
        }
    }

    #[test]
    fn coulomb_limit_uses_adhesion_shifted_force() {
        let law = Luding {
            mu: 0.5,
            kt: 1000.0,
            ..paper(50.0)
        };
        let ds = law.delta_star(D);
        let mut state = ContactState {
            delta_max: 0.5 * ds,
            xi: DVec3::ZERO,
        };
        let kin = ContactKinematics {
            normal: DVec3::Z,
            overlap: 0.3 * ds,
            d_eff: D,
            relative_velocity: DVec3::new(10.0, 0.0, 0.0),
        };
        let out = law.evaluate(&kin, &mut state, 1e-3);
        let mut dm = 0.5 * ds;
        let f_hys = hys(&law, 0.3 * ds, &mut dm);
        let limit = 0.5 * (f_hys + 50.0 * 0.3 * ds);
        let ft = out.force - out.force.dot(DVec3::Z) * DVec3::Z;
        assert!((ft.length() - limit).abs() < 1e-12);
        assert!(ft.x < 0.0, "friction opposes sliding");
        // Spring reset to match the limit: kt·|ξ| = limit.
        assert!((law.kt * state.xi.length() - limit).abs() < 1e-12);
    }

    /// Every branch of the law (loading, unloading, adhesive limit, limit branch, sticking,
    /// sliding) in random lanes: the law in lanes gives the scalar law's bits.
    #[test]
    fn lanes_give_the_scalar_bits() {
        let law = Luding {
            mu: 0.5,
            kt: 2.0 / 7.0 * 100.0,
            gamma_n: 2e-3,
            gamma_t: 5e-4,
            ..paper(200.0)
        };
        let (mut adhesive, mut sliding) = (0, 0);
        super::super::tests::lanes_give_the_scalar_bits(law.into(), law.delta_star(D), |k, f| {
            adhesive += (f.normal_force == -law.kc * k.overlap) as usize;
            let n = k.normal;
            let f_t = f.force - f.force.dot(n) * n;
            let limit = law.mu * (f.normal_force + law.kc * k.overlap).max(0.0);
            sliding += ((f_t.length() - limit).abs() <= 1e-9 * limit) as usize;
        });
        assert!(adhesive > 10 && sliding > 10, "{adhesive} {sliding}");
    }
}
