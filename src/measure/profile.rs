//! The angular velocity profile ω(r)/Ω at the top surface (the paper's eq. 5, Fig. 5), averaged
//! over the azimuth (translational invariance in θ) and over a sliding window of snapshots.
//!
//! Binning: radial bins one mean diameter wide between Ri and Ro, over the particles whose
//! centre lies within `depth` of the free surface. Bins, not a smooth kernel: the surface
//! profile is fitted by an erf anyway, and bins keep the samples of neighbouring points apart.

use std::collections::VecDeque;

use crate::measure::fit::{Fit, fit_erf_profile};
use crate::particles::Kind;
use crate::simulation::Simulation;

/// One snapshot's per-bin sums.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Sums {
    omega: Vec<f64>,
    omega2: Vec<f64>,
    count: Vec<f64>,
}

/// Sliding-window average of the surface profile.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceProfile {
    r_min: f64,
    bin_width: f64,
    /// Thickness of the surface layer \[m\].
    pub depth: f64,
    window: usize,
    snapshots: VecDeque<Sums>,
}

/// The fewest samples a bin needs, over the window, here and in the analysis' rows
/// (`measure/analysis.rs`).
pub const MIN_SAMPLES: f64 = 3.0;

/// A time-averaged profile: bin centres r \[m\], ω/Ω, its error (the pooled sample spread
/// divided by √count), sample counts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    pub r: Vec<f64>,
    pub omega: Vec<f64>,
    pub error: Vec<f64>,
    pub count: Vec<f64>,
}

/// Eq. (5) fitted to a profile: amplitudes, band centre Rc and width W (SI), with errors
/// (grown by √(χ²/dof) where the bins miss the fit by more than their errors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandFit {
    pub a1: f64,
    pub a2: f64,
    pub rc: f64,
    pub width: f64,
    pub rc_error: f64,
    pub width_error: f64,
}

impl SurfaceProfile {
    /// Bins one mean diameter wide across the gap; `window` snapshots are averaged.
    pub fn new(sim: &Simulation, mean_diameter: f64, depth: f64, window: usize) -> Self {
        Self {
            r_min: sim.cell.inner_radius,
            bin_width: mean_diameter,
            depth,
            window: window.max(1),
            snapshots: VecDeque::new(),
        }
    }

    fn bins(&self, sim: &Simulation) -> usize {
        ((sim.cell.outer_radius - self.r_min) / self.bin_width)
            .floor()
            .max(1.0) as usize
    }

    /// Adds the current state, normalised by the wall rotation Ω; no-op if Ω = 0.
    pub fn accumulate(&mut self, sim: &Simulation) {
        let omega = sim.env.omega;
        if omega == 0.0 {
            return;
        }
        let n = self.bins(sim);
        let p = &sim.particles;
        let surface = surface_height(sim);
        let mut s = Sums {
            omega: vec![0.0; n],
            omega2: vec![0.0; n],
            count: vec![0.0; n],
        };
        for i in 0..p.len() {
            if p.kind[i] != Kind::Mobile || p.pos[i].z < surface - self.depth {
                continue;
            }
            let (x, v) = (p.pos[i], p.vel[i]);
            let r2 = x.x * x.x + x.y * x.y;
            let r = r2.sqrt();
            let b = ((r - self.r_min) / self.bin_width).floor();
            if b < 0.0 || b as usize >= n {
                continue;
            }
            let w = (x.x * v.y - x.y * v.x) / r2 / omega;
            let b = b as usize;
            s.omega[b] += w;
            s.omega2[b] += w * w;
            s.count[b] += 1.0;
        }
        self.snapshots.push_back(s);
        while self.snapshots.len() > self.window {
            self.snapshots.pop_front();
        }
    }

    /// Number of snapshots in the window.
    pub fn len(&self) -> usize {
        self.snapshots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.snapshots.is_empty()
    }

    pub fn clear(&mut self) {
        self.snapshots.clear();
    }

    /// The window average. Bins with fewer than [`MIN_SAMPLES`] samples are left out: a
    /// bin that the surface layer barely reaches holds one or two particles, which say
    /// little of the bin's mean.
    ///
    /// A bin's error is the sample spread pooled over the kept bins, divided by √count:
    /// the fit of eq. (5) weights every sample alike. A bin's own spread would not do: one
    /// slow particle seen in a few snapshots has almost none, and its bin would outweigh
    /// its neighbours by orders of magnitude and pull the fit off the band.
    pub fn profile(&self) -> Profile {
        let Some(first) = self.snapshots.front() else {
            return Profile::default();
        };
        let mut out = Profile::default();
        let (mut squares, mut freedom) = (0.0, 0.0);
        for b in 0..first.count.len() {
            let (mut sw, mut sw2, mut c) = (0.0, 0.0, 0.0);
            for s in &self.snapshots {
                sw += s.omega[b];
                sw2 += s.omega2[b];
                c += s.count[b];
            }
            if c < MIN_SAMPLES {
                continue;
            }
            let mean = sw / c;
            squares += (sw2 - c * mean * mean).max(0.0);
            freedom += c - 1.0;
            out.r.push(self.r_min + (b as f64 + 0.5) * self.bin_width);
            out.omega.push(mean);
            out.count.push(c);
        }
        // The floor keeps a rigidly turning bed (no spread at all) fittable.
        let spread = (squares / freedom.max(1.0)).sqrt().max(1e-4);
        out.error = out.count.iter().map(|c| spread / c.sqrt()).collect();
        out
    }
}

impl Profile {
    /// Fits eq. (5); None if the fit fails or the band lies outside the profile.
    pub fn fit(&self) -> Option<BandFit> {
        let Fit {
            params,
            errors,
            chi2,
            dof,
        } = fit_erf_profile(&self.r, &self.omega, Some(&self.error))?;
        // Successive snapshots see the same particles, so the bins' means scatter more
        // than their counts allow: where they miss the fit by more, the errors grow by
        // √(χ²/dof).
        let scale = (chi2 / dof as f64).max(1.0).sqrt();
        let (lo, hi) = (*self.r.first()?, *self.r.last()?);
        let band = BandFit {
            a1: params[0],
            a2: params[1],
            rc: params[2],
            width: params[3],
            rc_error: errors[2] * scale,
            width_error: errors[3] * scale,
        };
        (band.rc > lo && band.rc < hi && band.width < hi - lo).then_some(band)
    }
}

/// Height of the free surface: the 95th percentile of mobile particle centres plus a mean
/// radius (robust against the odd particle bouncing on top).
pub fn surface_height(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    let mut z: Vec<f64> = (0..p.len())
        .filter(|&i| p.is_mobile(i))
        .map(|i| p.pos[i].z)
        .collect();
    if z.is_empty() {
        return 0.0;
    }
    let k = ((z.len() - 1) as f64 * 0.95) as usize;
    let (_, v, _) = z.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    let mean_radius = p.radius.iter().sum::<f64>() / p.len() as f64;
    *v + mean_radius
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A window of one snapshot: bins 2.2 mm wide from 14.7 mm, each with `count(k)` samples
    /// of mean ω/Ω = 0.5 + 0.5·erf((r − 65 mm)/20 mm) and a spread of 0.1.
    fn window(count: impl Fn(usize) -> f64) -> SurfaceProfile {
        let (r_min, width) = (0.0147, 0.0022);
        let n = 43;
        let mut s = Sums {
            omega: vec![0.0; n],
            omega2: vec![0.0; n],
            count: vec![0.0; n],
        };
        for k in 0..n {
            let r = r_min + (k as f64 + 0.5) * width;
            let mean = 0.5 + 0.5 * libm::erf((r - 0.065) / 0.020);
            let c = count(k);
            s.omega[k] = c * mean;
            s.omega2[k] = c * (mean * mean + 0.01);
            s.count[k] = c;
        }
        SurfaceProfile {
            r_min,
            bin_width: width,
            depth: 0.0044,
            window: 1,
            snapshots: VecDeque::from([s]),
        }
    }

    /// The window with its three innermost bins empty and the fourth holding `samples`
    /// samples of one particle turning backwards at ω/Ω = −0.68.
    fn slow_inner_bin(samples: f64) -> Profile {
        let mut w = window(|k| if k < 3 { 0.0 } else { 100.0 });
        let s = &mut w.snapshots[0];
        (s.omega[3], s.omega2[3], s.count[3]) = (-0.68 * samples, 0.68 * 0.68 * samples, samples);
        w.profile()
    }

    /// The eq. (5) fit finds the window's band: Rc = 65 mm and W = 20 mm within 0.2 mm.
    fn assert_on_band(p: &Profile) {
        let fit = p.fit().expect("the band is inside the profile");
        assert!((fit.rc - 0.065).abs() < 2e-4, "Rc = {}", fit.rc);
        assert!((fit.width - 0.020).abs() < 2e-4, "W = {}", fit.width);
    }

    #[test]
    fn a_bin_of_one_sample_far_off_the_band_leaves_the_fit_alone() {
        // The inner bins hold 0, 0, 0 and 1 sample; the one sample turns backwards, as at
        // the surface of a strongly cohesive bed next to the inner wall.
        let p = slow_inner_bin(1.0);
        assert_eq!(p.r.len(), 43 - 4);
        assert_on_band(&p);
    }

    #[test]
    fn a_few_samples_of_one_slow_particle_leave_the_fit_alone() {
        // One particle turning backwards next to the inner wall, seen in three snapshots
        // with the same ω: no spread of its own, but the pooled spread's weight.
        let p = slow_inner_bin(3.0);
        assert_eq!(p.r.len(), 43 - 3);
        assert_on_band(&p);
    }

    #[test]
    fn a_bins_error_is_the_pooled_spread_over_the_root_of_its_count() {
        // Spread 0.1 in every bin, 5 or 20 samples: pooled s² = Σ c·0.01 / Σ (c − 1).
        let count = |k: usize| if k.is_multiple_of(2) { 5.0 } else { 20.0 };
        let p = window(count).profile();
        assert_eq!(p.error.len(), 43);
        let (n5, n20) = (22.0, 21.0);
        let s2 = (n5 * 5.0 + n20 * 20.0) * 0.01 / (n5 * 4.0 + n20 * 19.0);
        for (k, e) in p.error.iter().enumerate() {
            let want = (s2 / count(k)).sqrt();
            assert!((e - want).abs() < 1e-12, "bin {k}: {e} against {want}");
        }
    }

    #[test]
    fn a_fit_that_misses_its_bins_carries_the_errors_of_their_scatter() {
        // Equal counts and means scattered ±0.02 about the band, 0.1/√100 = 0.01 each:
        // χ²/dof ≈ 4, and the errors are those of the unweighted fit, which takes its
        // scale from the residuals.
        let mut w = window(|_| 100.0);
        let s = &mut w.snapshots[0];
        for k in 0..43usize {
            let d = if k.is_multiple_of(2) { 0.02 } else { -0.02 };
            let mean = s.omega[k] / 100.0 + d;
            (s.omega[k], s.omega2[k]) = (100.0 * mean, 100.0 * (mean * mean + 0.01));
        }
        let p = w.profile();
        let band = p.fit().expect("the band is inside the profile");
        let plain = fit_erf_profile(&p.r, &p.omega, None).expect("fit converges");
        // The bins miss the fit by twice their errors: χ²/dof of the weighted fit ≈ 4.
        assert!(plain.chi2 / plain.dof as f64 / p.error[0].powi(2) > 3.0);
        for (got, want) in [
            (band.rc_error, plain.errors[2]),
            (band.width_error, plain.errors[3]),
        ] {
            assert!((got / want - 1.0).abs() < 1e-6, "{got} against {want}");
        }
    }

    #[test]
    fn a_fit_within_its_bins_errors_keeps_them() {
        // Exact means: χ²/dof ≈ 0, and the errors are the weighted fit's, not shrunk.
        let p = window(|_| 100.0).profile();
        let band = p.fit().expect("the band is inside the profile");
        let weighted = fit_erf_profile(&p.r, &p.omega, Some(&p.error)).expect("fit converges");
        assert!(weighted.chi2 / (weighted.dof as f64) < 1e-6);
        assert_eq!(band.rc_error, weighted.errors[2]);
        assert_eq!(band.width_error, weighted.errors[3]);
    }
}
