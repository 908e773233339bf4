//! Coarse-grained, time-averaged toroidal fields Q(r, z) (translational invariance in θ,
//! as in the paper's section III A): volume fraction, angular velocity ω/Ω, pressure from
//! the contact stress, coordination and contact-force statistics.
//!
//! Averaging: square bins Δr = Δz (one mean diameter by default) over the wedge, summed over
//! snapshots. A particle counts in the bin of its centre (volume fraction, ω), a contact's
//! stress is spread along its branch vector, and its force statistics count at its midpoint. Bins rather than a smooth kernel (Lucy, Gauss):
//! the fields are fitted (erf per height, eq. 5) or read bin by bin (forces against p), and
//! bins keep samples independent, which makes the fit errors honest. The price is a
//! resolution of one diameter, the scale at which a continuum field means anything here.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::measure::distributions::{ForceHistograms, minus};
use crate::measure::height::fill_height;
use crate::particles::Kind;
use crate::simulation::Simulation;

/// Points along a branch vector over which a contact's stress is spread.
const STRESS_SAMPLES: usize = 8;

/// The (r, z) grid of the toroidal bins.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Inner edge of the first radial bin \[m\].
    pub r0: f64,
    /// Bin size Δr = Δz \[m\].
    pub size: f64,
    pub nr: usize,
    pub nz: usize,
    /// Opening angle of the wedge \[rad\] (bin volumes).
    pub opening: f64,
}

impl Grid {
    /// Bins of `size` across the gap Ri..Ro and from the bottom up to `height`.
    pub fn new(sim: &Simulation, size: f64, height: f64) -> Self {
        let c = &sim.cell;
        Self {
            r0: c.inner_radius,
            size,
            nr: ((c.outer_radius - c.inner_radius) / size).floor().max(1.0) as usize,
            nz: (height / size).ceil().max(1.0) as usize,
            opening: c.opening,
        }
    }

    /// Flat index of the bin holding (r, z), if inside.
    pub fn bin(&self, r: f64, z: f64) -> Option<usize> {
        let ir = ((r - self.r0) / self.size).floor();
        let iz = (z / self.size).floor();
        (ir >= 0.0 && iz >= 0.0 && (ir as usize) < self.nr && (iz as usize) < self.nz)
            .then(|| iz as usize * self.nr + ir as usize)
    }

    pub fn len(&self) -> usize {
        self.nr * self.nz
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Centre (r, z) of bin `k` \[m\].
    pub fn centre(&self, k: usize) -> (f64, f64) {
        let (ir, iz) = (k % self.nr, k / self.nr);
        (
            self.r0 + (ir as f64 + 0.5) * self.size,
            (iz as f64 + 0.5) * self.size,
        )
    }

    /// Volume of bin `k` in the wedge \[m³\].
    pub fn volume(&self, k: usize) -> f64 {
        let (r, _) = self.centre(k);
        let (a, b) = (r - 0.5 * self.size, r + 0.5 * self.size);
        0.5 * self.opening * (b * b - a * a) * self.size
    }
}

/// Sums over snapshots, bin by bin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldAverage {
    pub grid: Grid,
    /// Snapshots added.
    pub snapshots: u64,
    /// Simulated times of the first and last snapshot \[s\].
    pub window: (f64, f64),
    solid_volume: Vec<f64>,
    mass: Vec<f64>,
    mass_omega: Vec<f64>,
    particles: Vec<f64>,
    /// Σ f·l over contacts (f the contact force, l the centre-to-centre vector) [N m].
    virial: Vec<f64>,
    /// Σ f_z·l_z over contacts [N m].
    virial_zz: Vec<f64>,
    contact_ends: Vec<f64>,
    contacts: Vec<f64>,
    force_sum: Vec<f64>,
    positive_sum: Vec<f64>,
    positive_count: Vec<f64>,
    negative_sum: Vec<f64>,
    negative_count: Vec<f64>,
    overlap_sum: Vec<f64>,
    /// Σ of the filling height H of every snapshot \[m\] ([`fill_height`]).
    fill_height_sum: f64,
    /// Force histograms, overall and along the strain-rate axes.
    pub forces: ForceHistograms,
}

/// Time-averaged fields of one bin.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BinFields {
    /// Bin centre \[m\].
    pub r: f64,
    pub z: f64,
    /// Solid volume fraction φ.
    pub volume_fraction: f64,
    /// Mass-weighted angular velocity over the wall's, ω/Ω (0 if Ω = 0).
    pub omega: f64,
    /// Pressure p = tr(σ)/3 from the contact stress σ = Σ f ⊗ l / V \[Pa\] (normal forces).
    pub pressure: f64,
    /// Vertical normal stress σ_zz \[Pa\], which balances the weight above.
    pub vertical_stress: f64,
    /// Contact ends per mobile particle.
    pub coordination: f64,
    /// Mean normal force of touching contacts ⟨f⟩ \[N\] (hysteretic, signed).
    pub mean_force: f64,
    pub mean_positive_force: f64,
    pub mean_negative_force: f64,
    /// Fractions of touching contacts with positive and negative normal force.
    pub positive_fraction: f64,
    pub negative_fraction: f64,
    /// Mean overlap of touching contacts \[m\].
    pub mean_overlap: f64,
    /// Particle samples (mobile particles × snapshots) in the bin.
    pub samples: f64,
    /// Touching contacts counted (contacts × snapshots) in the bin.
    pub contacts: f64,
}

impl FieldAverage {
    /// `wall_layers`: whether the force histograms (PDFs, anisotropy) count contacts with a
    /// glued particle (see [`ForceHistograms::new`]).
    pub fn new(grid: Grid, wall_layers: bool) -> Self {
        let z = vec![0.0; grid.len()];
        Self {
            grid,
            snapshots: 0,
            window: (f64::NAN, f64::NAN),
            solid_volume: z.clone(),
            mass: z.clone(),
            mass_omega: z.clone(),
            particles: z.clone(),
            virial: z.clone(),
            virial_zz: z.clone(),
            contact_ends: z.clone(),
            contacts: z.clone(),
            force_sum: z.clone(),
            positive_sum: z.clone(),
            positive_count: z.clone(),
            negative_sum: z.clone(),
            negative_count: z.clone(),
            overlap_sum: z,
            fill_height_sum: 0.0,
            forces: ForceHistograms::new(grid, wall_layers),
        }
    }

    /// Adds one snapshot of `sim` (its Ω normalises ω; the wall rotation at rest gives 0).
    pub fn accumulate(&mut self, sim: &Simulation) {
        let g = self.grid;
        let p = &sim.particles;
        let omega = sim.env.omega;
        for i in 0..p.len() {
            if p.kind[i] != Kind::Mobile {
                continue;
            }
            let x = p.pos[i];
            let r2 = x.x * x.x + x.y * x.y;
            let Some(k) = g.bin(r2.sqrt(), x.z) else {
                continue;
            };
            let v = p.vel[i];
            let m = p.mass[i];
            self.solid_volume[k] += 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3);
            self.mass[k] += m;
            if omega != 0.0 {
                self.mass_omega[k] += m * (x.x * v.y - x.y * v.x) / r2 / omega;
            }
            self.particles[k] += 1.0;
        }
        for (pair, out) in sim.neighbors.pairs.iter().zip(&sim.pair_forces) {
            if out.overlap <= 0.0 {
                continue;
            }
            let (i, j) = (pair.i as usize, pair.j as usize);
            let xi = p.pos[i];
            let xj = sim.cell.image(pair.image).apply(p.pos[j]);
            let l = xi - xj;
            let dist = l.length();
            let f = out.normal_force;
            // The stress of a contact is spread along its branch vector (the line integral
            // of the virial), sampled at STRESS_SAMPLES points: binning it at the midpoint
            // would bias thin bins by O(d/Δz).
            let share = 1.0 / STRESS_SAMPLES as f64;
            for s in 0..STRESS_SAMPLES {
                let x = xj + l * ((s as f64 + 0.5) * share);
                if let Some(k) = g.bin(x.truncate().length(), x.z) {
                    self.virial[k] += share * f * dist;
                    self.virial_zz[k] += share * f * l.z * l.z / dist;
                }
            }
            let mid = 0.5 * (xi + xj);
            let Some(k) = g.bin(mid.truncate().length(), mid.z) else {
                continue;
            };
            self.contact_ends[k] += p.is_mobile(i) as u8 as f64 + p.is_mobile(j) as u8 as f64;
            self.contacts[k] += 1.0;
            self.force_sum[k] += f;
            self.overlap_sum[k] += out.overlap;
            if f > 0.0 {
                self.positive_sum[k] += f;
                self.positive_count[k] += 1.0;
            } else if f < 0.0 {
                self.negative_sum[k] += f;
                self.negative_count[k] += 1.0;
            }
        }
        // Strain-rate axes from the ω field averaged so far (this snapshot included).
        let omega: Vec<Option<f64>> = self
            .mass
            .iter()
            .zip(&self.mass_omega)
            .map(|(m, mw)| (*m > 0.0).then(|| mw / m))
            .collect();
        self.forces.accumulate(sim, &omega);
        self.fill_height_sum += fill_height(p, &sim.cell);
        if self.snapshots == 0 {
            self.window.0 = sim.time;
        }
        self.window.1 = sim.time;
        self.snapshots += 1;
    }

    /// The average over the snapshots added after `earlier`, an earlier state of this same
    /// accumulation (a checkpoint of the same run): every sum less `earlier`'s. What a run
    /// averaged between two of its checkpoints, to see whether the fields still drift. The
    /// window starts one snapshot interval after `earlier`'s last (snapshots are evenly
    /// spaced in a run).
    pub fn since(&self, earlier: &FieldAverage) -> Result<FieldAverage, String> {
        if earlier.snapshots == 0 {
            return Ok(self.clone());
        }
        if self.grid != earlier.grid {
            return Err("the two averages have different grids (not one run)".into());
        }
        if earlier.window.0 != self.window.0 || earlier.snapshots >= self.snapshots {
            return Err(format!(
                "the earlier average ({} snapshots from t = {} s) is not an earlier state of \
                 this one ({} snapshots from t = {} s)",
                earlier.snapshots, earlier.window.0, self.snapshots, self.window.0
            ));
        }
        let added = self.snapshots - earlier.snapshots;
        let spacing = (self.window.1 - earlier.window.1) / added as f64;
        Ok(FieldAverage {
            grid: self.grid,
            snapshots: added,
            window: (earlier.window.1 + spacing, self.window.1),
            solid_volume: minus(&self.solid_volume, &earlier.solid_volume),
            mass: minus(&self.mass, &earlier.mass),
            mass_omega: minus(&self.mass_omega, &earlier.mass_omega),
            particles: minus(&self.particles, &earlier.particles),
            virial: minus(&self.virial, &earlier.virial),
            virial_zz: minus(&self.virial_zz, &earlier.virial_zz),
            contact_ends: minus(&self.contact_ends, &earlier.contact_ends),
            contacts: minus(&self.contacts, &earlier.contacts),
            force_sum: minus(&self.force_sum, &earlier.force_sum),
            positive_sum: minus(&self.positive_sum, &earlier.positive_sum),
            positive_count: minus(&self.positive_count, &earlier.positive_count),
            negative_sum: minus(&self.negative_sum, &earlier.negative_sum),
            negative_count: minus(&self.negative_count, &earlier.negative_count),
            overlap_sum: minus(&self.overlap_sum, &earlier.overlap_sum),
            fill_height_sum: self.fill_height_sum - earlier.fill_height_sum,
            forces: self.forces.since(&earlier.forces)?,
        })
    }

    /// The filling height H averaged over the snapshots \[m\] (0 before the first).
    pub fn fill_height(&self) -> f64 {
        if self.snapshots == 0 {
            0.0
        } else {
            self.fill_height_sum / self.snapshots as f64
        }
    }

    /// The averaged fields, bin by bin (row-major in z).
    pub fn fields(&self) -> Vec<BinFields> {
        let n = self.snapshots.max(1) as f64;
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        (0..self.grid.len())
            .map(|k| {
                let (r, z) = self.grid.centre(k);
                let v = self.grid.volume(k);
                BinFields {
                    r,
                    z,
                    volume_fraction: self.solid_volume[k] / (n * v),
                    omega: ratio(self.mass_omega[k], self.mass[k]),
                    pressure: self.virial[k] / (3.0 * v * n),
                    vertical_stress: self.virial_zz[k] / (v * n),
                    coordination: ratio(self.contact_ends[k], self.particles[k]),
                    mean_force: ratio(self.force_sum[k], self.contacts[k]),
                    mean_positive_force: ratio(self.positive_sum[k], self.positive_count[k]),
                    mean_negative_force: ratio(self.negative_sum[k], self.negative_count[k]),
                    positive_fraction: ratio(self.positive_count[k], self.contacts[k]),
                    negative_fraction: ratio(self.negative_count[k], self.contacts[k]),
                    mean_overlap: ratio(self.overlap_sum[k], self.contacts[k]),
                    samples: self.particles[k],
                    contacts: self.contacts[k],
                }
            })
            .collect()
    }
}

/// Eigendirections of the local strain-rate tensor of the toroidal flow v_θ = r·ω(r, z).
///
/// In the local basis (e_r, e_θ, e_z) the only non-zero components are
/// D_rθ = (r/2)·∂ω/∂r and D_zθ = (r/2)·∂ω/∂z. Directions are returned in that basis.
/// Compressive is the eigenvector of the negative eigenvalue (material shortens along it),
/// tensile that of the positive one, neutral that of the zero eigenvalue (tangent to the
/// band). The paper calls the compressive eigenvalue positive because it counts compression
/// positive; the directions are the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrainAxes {
    pub compressive: DVec3,
    pub tensile: DVec3,
    pub neutral: DVec3,
    /// Eigenvalues (compressive, neutral, tensile) [1/s].
    pub rates: [f64; 3],
}

/// Strain-rate eigendirections at radius `r` from the gradient of ω [1/(s·m)].
pub fn strain_axes(r: f64, domega_dr: f64, domega_dz: f64) -> StrainAxes {
    let (a, b) = (0.5 * r * domega_dr, 0.5 * r * domega_dz);
    let d = nalgebra::Matrix3::new(0.0, a, 0.0, a, 0.0, b, 0.0, b, 0.0);
    let eig = d.symmetric_eigen();
    let mut order: Vec<usize> = (0..3).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let vec = |k: usize| {
        let c = eig.eigenvectors.column(order[k]);
        DVec3::new(c[0], c[1], c[2])
    };
    StrainAxes {
        compressive: vec(0),
        neutral: vec(1),
        tensile: vec(2),
        rates: [
            eig.eigenvalues[order[0]],
            eig.eigenvalues[order[1]],
            eig.eigenvalues[order[2]],
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strain_axes_match_the_closed_form() {
        // ω = a·r + b·z: D = (r/2)[[0,a,0],[a,0,b],[0,b,0]], eigenvalues ±(r/2)√(a²+b²), 0;
        // compressive ∝ (−â, 1, −b̂)/√2, tensile ∝ (â, 1, b̂)/√2, neutral ∝ (b̂, 0, −â).
        for (a, b) in [(3.0, 0.0), (-2.0, 1.5), (0.5, -4.0)] {
            let r = 0.07;
            let g = f64::hypot(a, b);
            let (ah, bh) = (a / g, b / g);
            let ax = strain_axes(r, a, b);
            let s = std::f64::consts::FRAC_1_SQRT_2;
            let expect_c = DVec3::new(-ah * s, s, -bh * s);
            let expect_t = DVec3::new(ah * s, s, bh * s);
            let expect_n = DVec3::new(bh, 0.0, -ah);
            assert!(
                (ax.compressive.dot(expect_c).abs() - 1.0).abs() < 1e-12,
                "{ax:?}"
            );
            assert!(
                (ax.tensile.dot(expect_t).abs() - 1.0).abs() < 1e-12,
                "{ax:?}"
            );
            assert!(
                (ax.neutral.dot(expect_n).abs() - 1.0).abs() < 1e-12,
                "{ax:?}"
            );
            assert!((ax.rates[0] + 0.5 * r * g).abs() < 1e-12);
            assert!(ax.rates[1].abs() < 1e-12);
            assert!((ax.rates[2] - 0.5 * r * g).abs() < 1e-12);
        }
    }
}
