//! Contact-force distributions per toroidal bin, overall and along the strain-rate
//! eigendirections: what the PDFs of eq. (9) (Figs. 14-16) and the force anisotropy
//! f'_com/ten/neu (Figs. 18-20) are computed from.
//!
//! Forces are histogrammed in units of a reference force f_ref fixed at the first snapshot
//! (the mean |f| of that snapshot), so that the band and ⟨f⟩ can be chosen at the end: the
//! PDF of f* = f/⟨f⟩ only rescales the bin centres by f_ref/⟨f⟩.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::measure::fields::{Grid, StrainAxes, strain_axes};
use crate::simulation::Simulation;

/// Contact classes: every contact, and those with |n·n_i| >= [`ALIGNMENT`] for the
/// compressive, tensile and neutral eigendirection n_i.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Class {
    All = 0,
    Compressive = 1,
    Tensile = 2,
    Neutral = 3,
}

pub const CLASSES: [Class; 4] = [
    Class::All,
    Class::Compressive,
    Class::Tensile,
    Class::Neutral,
];
/// The paper's criterion for a contact along an eigendirection (section III C).
pub const ALIGNMENT: f64 = 0.9;
/// Histogram bins, spanning [`LOW`, `HIGH`) in units of f_ref.
pub const BINS: usize = 128;
pub const LOW: f64 = -4.0;
pub const HIGH: f64 = 12.0;

/// Per-bin, per-class force histograms and sums.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceHistograms {
    pub grid: Grid,
    /// Force unit of the histogram \[N\]; 0 until the first snapshot.
    pub f_ref: f64,
    /// Whether contacts with a glued particle are counted.
    pub wall_layers: bool,
    /// counts[((bin·4 + class)·BINS + h)]
    counts: Vec<f64>,
    /// Σf and number of contacts, [bin·4 + class].
    sums: Vec<f64>,
    numbers: Vec<f64>,
}

/// Aggregated distribution of some bins and one class.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Contacts counted and their mean force ⟨f⟩ \[N\].
    pub contacts: f64,
    pub mean_force: f64,
    /// Most attractive force seen (lower edge of the lowest occupied bin) \[N\]; 0 if none.
    pub most_attractive: f64,
    /// Histogram: bin centres in f* = f/⟨f_all⟩, PDF values, raw counts.
    pub f_star: Vec<f64>,
    pub pdf: Vec<f64>,
    pub counts: Vec<f64>,
}

impl ForceHistograms {
    /// `wall_layers = false` leaves out every contact with a glued particle: the glued
    /// layers are the walls' roughness, their contacts are loaded by the walls' motion and
    /// not by the band's, and near the bottom they carry a strong spurious anisotropy.
    pub fn new(grid: Grid, wall_layers: bool) -> Self {
        Self {
            grid,
            f_ref: 0.0,
            wall_layers,
            counts: vec![0.0; grid.len() * 4 * BINS],
            sums: vec![0.0; grid.len() * 4],
            numbers: vec![0.0; grid.len() * 4],
        }
    }

    /// The histograms of the snapshots added after `earlier`, an earlier state of these
    /// ([`crate::measure::fields::FieldAverage::since`]).
    pub fn since(&self, earlier: &ForceHistograms) -> Result<ForceHistograms, String> {
        if earlier.f_ref == 0.0 {
            return Ok(self.clone());
        }
        if self.grid != earlier.grid
            || self.f_ref != earlier.f_ref
            || self.wall_layers != earlier.wall_layers
        {
            return Err("the two force histograms are not of one run".into());
        }
        Ok(ForceHistograms {
            grid: self.grid,
            f_ref: self.f_ref,
            wall_layers: self.wall_layers,
            counts: minus(&self.counts, &earlier.counts),
            sums: minus(&self.sums, &earlier.sums),
            numbers: minus(&self.numbers, &earlier.numbers),
        })
    }

    /// Adds the touching contacts of `sim`; `omega` is the current ω/Ω field per bin
    /// (None where unknown), whose gradient gives the strain-rate axes.
    pub fn accumulate(&mut self, sim: &Simulation, omega: &[Option<f64>]) {
        let g = self.grid;
        let p = &sim.particles;
        if self.f_ref == 0.0 {
            let (mut s, mut n) = (0.0, 0.0);
            for out in sim.pair_forces.iter().filter(|o| o.overlap > 0.0) {
                s += out.normal_force.abs();
                n += 1.0;
            }
            if n == 0.0 || s == 0.0 {
                return;
            }
            self.f_ref = s / n;
        }
        let axes: Vec<Option<StrainAxes>> = (0..g.len()).map(|k| axes_at(&g, omega, k)).collect();
        for (pair, out) in sim.neighbors.pairs.iter().zip(&sim.pair_forces) {
            let both_mobile = p.is_mobile(pair.i as usize) && p.is_mobile(pair.j as usize);
            if out.overlap <= 0.0 || !(self.wall_layers || both_mobile) {
                continue;
            }
            let xi = p.pos[pair.i as usize];
            let xj = sim.cell.image(pair.image).apply(p.pos[pair.j as usize]);
            let mid = 0.5 * (xi + xj);
            let r = mid.truncate().length();
            let Some(k) = g.bin(r, mid.z) else { continue };
            let f = out.normal_force;
            let h = ((f / self.f_ref - LOW) / (HIGH - LOW) * BINS as f64).floor();
            let h = (h.max(0.0) as usize).min(BINS - 1);
            let mut add = |class: Class| {
                let c = k * 4 + class as usize;
                self.counts[c * BINS + h] += 1.0;
                self.sums[c] += f;
                self.numbers[c] += 1.0;
            };
            add(Class::All);
            if let Some(ax) = axes[k] {
                // Contact normal in the local basis (e_r, e_θ, e_z) of its midpoint.
                let n = (xi - xj).normalize();
                let (er, et) = (
                    DVec3::new(mid.x / r, mid.y / r, 0.0),
                    DVec3::new(-mid.y / r, mid.x / r, 0.0),
                );
                let local = DVec3::new(n.dot(er), n.dot(et), n.z);
                for (class, dir) in [
                    (Class::Compressive, ax.compressive),
                    (Class::Tensile, ax.tensile),
                    (Class::Neutral, ax.neutral),
                ] {
                    if local.dot(dir).abs() >= ALIGNMENT {
                        add(class);
                    }
                }
            }
        }
    }

    /// The distribution of `class` over `bins`, normalised by the mean force of all their
    /// contacts (f* = f/⟨f⟩ as in the paper's Fig. 14, for every class).
    pub fn distribution(&self, bins: &[usize], class: Class) -> Distribution {
        let (mut all_sum, mut all_n) = (0.0, 0.0);
        let (mut sum, mut n) = (0.0, 0.0);
        let mut counts = vec![0.0; BINS];
        for &k in bins {
            all_sum += self.sums[k * 4];
            all_n += self.numbers[k * 4];
            let c = k * 4 + class as usize;
            sum += self.sums[c];
            n += self.numbers[c];
            for (h, v) in counts.iter_mut().enumerate() {
                *v += self.counts[c * BINS + h];
            }
        }
        if n == 0.0 || all_n == 0.0 || all_sum == 0.0 {
            return Distribution::default();
        }
        let mean_all = all_sum / all_n;
        let width = (HIGH - LOW) / BINS as f64 * self.f_ref / mean_all;
        let f_star = (0..BINS)
            .map(|h| (LOW + (h as f64 + 0.5) * (HIGH - LOW) / BINS as f64) * self.f_ref / mean_all)
            .collect();
        // The edge bins also hold everything beyond the range (overflow): not a density, so
        // their PDF is 0 (their counts stay, for `most_attractive` and the totals).
        let pdf = counts
            .iter()
            .enumerate()
            .map(|(h, c)| {
                if h == 0 || h == BINS - 1 {
                    0.0
                } else {
                    c / (n * width)
                }
            })
            .collect();
        let unit = (HIGH - LOW) / BINS as f64 * self.f_ref;
        let most_attractive = counts
            .iter()
            .position(|c| *c > 0.0)
            .map_or(0.0, |h| (LOW * self.f_ref + h as f64 * unit).min(0.0));
        Distribution {
            contacts: n,
            most_attractive,
            mean_force: sum / n,
            f_star,
            pdf,
            counts,
        }
    }
}

/// Strain-rate axes of bin `k` from central differences of ω/Ω (one-sided at edges).
fn axes_at(g: &Grid, omega: &[Option<f64>], k: usize) -> Option<StrainAxes> {
    let (ir, iz) = (k % g.nr, k / g.nr);
    let at = |ir: usize, iz: usize| omega.get(iz * g.nr + ir).copied().flatten();
    let diff = |lo: Option<(f64, f64)>, hi: Option<(f64, f64)>| match (lo, hi) {
        (Some((a, xa)), Some((b, xb))) if xb > xa => Some((b - a) / (xb - xa)),
        _ => None,
    };
    let here = at(ir, iz)?;
    let left = if ir > 0 {
        at(ir - 1, iz).map(|v| (v, -1.0))
    } else {
        None
    };
    let right = at(ir + 1, iz).filter(|_| ir + 1 < g.nr).map(|v| (v, 1.0));
    let down = if iz > 0 {
        at(ir, iz - 1).map(|v| (v, -1.0))
    } else {
        None
    };
    let up = at(ir, iz + 1).filter(|_| iz + 1 < g.nz).map(|v| (v, 1.0));
    let d_r = diff(left, right)
        .or_else(|| diff(Some((here, 0.0)), right))
        .or_else(|| diff(left, Some((here, 0.0))))?;
    let d_z = diff(down, up)
        .or_else(|| diff(Some((here, 0.0)), up))
        .or_else(|| diff(down, Some((here, 0.0))))?;
    let (r, _) = g.centre(k);
    (d_r != 0.0 || d_z != 0.0).then(|| strain_axes(r, d_r / g.size, d_z / g.size))
}

/// a − b, element by element (the sums of a window between two states of one average).
pub(crate) fn minus(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}
