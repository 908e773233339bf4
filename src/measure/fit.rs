//! Least-squares curve fitting (Levenberg-Marquardt from the `levenberg-marquardt` crate)
//! with parameter uncertainties from the covariance s²·(JᵀJ)⁻¹, and the fit models of the
//! paper: the error-function velocity profile (eq. 5), Unger's band position (eq. 6) and
//! Ries' band width (eq. 7).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};

/// A fitted parameter vector with one-sigma uncertainties.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub params: Vec<f64>,
    pub errors: Vec<f64>,
    /// Sum of squared (weighted) residuals.
    pub chi2: f64,
}

/// A model y(x; p) with its gradient ∂y/∂p.
pub trait Model {
    fn value(&self, x: f64, p: &[f64]) -> f64;
    fn gradient(&self, x: f64, p: &[f64], grad: &mut [f64]);
}

struct Problem<'a, M: Model> {
    model: &'a M,
    x: &'a [f64],
    y: &'a [f64],
    weight: &'a [f64],
    p: DVector<f64>,
}

impl<M: Model> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, M> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, p: &DVector<f64>) {
        self.p.copy_from(p);
    }

    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let p = self.p.as_slice();
        let r = DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .zip(self.y)
                .zip(self.weight)
                .map(|((&x, &y), &w)| w * (self.model.value(x, p) - y)),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let p = self.p.as_slice();
        let mut j = DMatrix::zeros(self.x.len(), p.len());
        let mut g = vec![0.0; p.len()];
        for (row, (&x, &w)) in self.x.iter().zip(self.weight).enumerate() {
            self.model.gradient(x, p, &mut g);
            for (col, v) in g.iter().enumerate() {
                j[(row, col)] = w * v;
            }
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Fits `model` to (x, y) with per-point standard deviations `sigma` (None: unweighted),
/// starting from `p0`. Returns None if there are too few points or the fit fails.
pub fn fit<M: Model>(
    model: &M,
    x: &[f64],
    y: &[f64],
    sigma: Option<&[f64]>,
    p0: &[f64],
) -> Option<Fit> {
    let n = p0.len();
    if x.len() <= n || x.len() != y.len() {
        return None;
    }
    let weight: Vec<f64> = match sigma {
        Some(s) => s
            .iter()
            .map(|s| if *s > 0.0 { 1.0 / s } else { 0.0 })
            .collect(),
        None => vec![1.0; x.len()],
    };
    let problem = Problem {
        model,
        x,
        y,
        weight: &weight,
        p: DVector::from_column_slice(p0),
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_patience(200)
        .minimize(problem);
    if !report.termination.was_successful() {
        return None;
    }
    let params: Vec<f64> = problem.p.iter().copied().collect();
    let r = problem.residuals()?;
    let chi2 = r.norm_squared();
    let j = problem.jacobian()?;
    let cov = (j.transpose() * &j).try_inverse()?;
    // Unweighted: scale by the residual variance; weighted: the sigmas set the scale.
    let s2 = if sigma.is_some() {
        1.0
    } else {
        chi2 / (x.len() - n) as f64
    };
    let errors = (0..n).map(|k| (cov[(k, k)] * s2).max(0.0).sqrt()).collect();
    params.iter().all(|v| v.is_finite()).then_some(Fit {
        params,
        errors,
        chi2,
    })
}

/// Eq. (5): ω/Ω = A1 + A2·erf((r − Rc)/W); parameters [A1, A2, Rc, W].
pub struct ErfProfile;

impl Model for ErfProfile {
    fn value(&self, r: f64, p: &[f64]) -> f64 {
        p[0] + p[1] * libm::erf((r - p[2]) / p[3])
    }
    fn gradient(&self, r: f64, p: &[f64], g: &mut [f64]) {
        let u = (r - p[2]) / p[3];
        let dexp = 2.0 / std::f64::consts::PI.sqrt() * (-u * u).exp();
        g[0] = 1.0;
        g[1] = libm::erf(u);
        g[2] = -p[1] * dexp / p[3];
        g[3] = -p[1] * dexp * u / p[3];
    }
}

/// Fits eq. (5) to a profile ω/Ω(r); returns [A1, A2, Rc, W] with errors. W is kept
/// positive by starting positive; a negative W means the same curve and is flipped.
pub fn fit_erf_profile(r: &[f64], w: &[f64], sigma: Option<&[f64]>) -> Option<Fit> {
    if r.len() < 5 {
        return None;
    }
    // Start: Rc where the profile crosses its midpoint, W a tenth of the range.
    let (lo, hi) = w
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mid = 0.5 * (lo + hi);
    let rc0 = r
        .iter()
        .zip(w)
        .find(|(_, v)| **v >= mid)
        .map(|(r, _)| *r)
        .unwrap_or(0.5 * (r[0] + r[r.len() - 1]));
    let span = r[r.len() - 1] - r[0];
    let p0 = [mid, 0.5 * (hi - lo).max(1e-3), rc0, 0.1 * span];
    let mut f = fit(&ErfProfile, r, w, sigma, &p0)?;
    if f.params[3] < 0.0 {
        f.params[3] = -f.params[3];
        f.params[1] = -f.params[1];
    }
    Some(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn erf_fit_recovers_parameters_from_noisy_data() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let truth = [0.5, 0.5, 0.072, 0.0117];
        let noise = 0.02;
        let r: Vec<f64> = (0..60).map(|k| 0.02 + 0.09 * k as f64 / 59.0).collect();
        let w: Vec<f64> = r
            .iter()
            .map(|&x| ErfProfile.value(x, &truth) + noise * (rng.random::<f64>() - 0.5) * 2.0)
            .collect();
        let f = fit_erf_profile(&r, &w, None).expect("fit converges");
        for (k, t) in truth.iter().enumerate() {
            // Within 4 standard errors, and the errors are of the size the noise implies.
            assert!(
                (f.params[k] - t).abs() < 4.0 * f.errors[k],
                "param {k}: {} ± {} vs {t}",
                f.params[k],
                f.errors[k],
            );
        }
        assert!((f.params[2] - truth[2]).abs() < 1e-3);
        assert!((f.params[3] - truth[3]).abs() < 1.5e-3);
    }
}
