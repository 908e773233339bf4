//! From time-averaged fields to the numbers the paper reports: the band at every height
//! (eq. 5), Unger's β (eq. 6), Ries' W_top and γ (eq. 7), the global Bond number (eq. 4) and
//! the contact statistics inside the band against pressure (eq. 8, Figs. 10-13).

use serde::{Deserialize, Serialize};

use crate::contact::ContactLaw;
use crate::measure::distributions::{Class, Distribution};
use crate::measure::fields::{BinFields, FieldAverage};
use crate::measure::fit::{RiesWidth, UngerPosition, fit, fit_erf_profile, fit_stretched_tail};
use crate::measure::stats::global_bond_number;
use crate::particles::Particles;

/// Eq. (5) fitted at one height.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BandAtHeight {
    /// Height of the bin row \[m\].
    pub z: f64,
    pub a1: f64,
    pub a2: f64,
    /// Band centre Rc and width W with one-sigma errors \[m\].
    pub rc: f64,
    pub rc_error: f64,
    pub width: f64,
    pub width_error: f64,
}

/// Contact statistics of the band bins of one height (one pressure level).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PressureLevel {
    pub z: f64,
    /// Pressure from the contact stress \[Pa\].
    pub pressure: f64,
    /// ⟨f⟩, ⟨f_pos⟩, ⟨f_neg⟩ \[N\].
    pub mean_force: f64,
    pub mean_positive_force: f64,
    pub mean_negative_force: f64,
    /// Eq. (8) with the measured φ and C, g2 = 1: 4π⟨a²⟩p/(φ·C) \[N\].
    pub eq8_mean_force: f64,
    pub positive_fraction: f64,
    pub negative_fraction: f64,
    /// ⟨δ⟩ \[m\] and ⟨δ⟩/δmax^p of two mean particles.
    pub mean_overlap: f64,
    pub mean_overlap_over_delta_star: f64,
    pub coordination: f64,
    pub volume_fraction: f64,
    /// Touching contacts counted (over all snapshots).
    pub contacts: f64,
    /// f' = ⟨f_i⟩ − ⟨f⟩ along the compressive, tensile and neutral axes \[N\] (Fig. 18).
    pub f_prime_compressive: f64,
    pub f_prime_tensile: f64,
    pub f_prime_neutral: f64,
    /// Eq. (9) fitted to the tail (f* >= 1) of this level's PDF: α, f0 (Fig. 16).
    pub alpha: Option<f64>,
    pub f0: Option<f64>,
    /// Local Bond numbers (Fig. 3): Bo_l^s = |most attractive force seen|/⟨f⟩, and Bo_l^a
    /// from eq. (A3) with p_max the largest band pressure, over ⟨f⟩.
    pub local_bond_simulated: f64,
    pub local_bond_analytic: f64,
}

/// PDFs of f* = f/⟨f⟩ inside the band at high pressure (z < H/2), per class (Figs. 19-20).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BandPdfs {
    pub all: Distribution,
    pub compressive: Distribution,
    pub tensile: Distribution,
    pub neutral: Distribution,
    /// Eq. (9) tail fit of `all`: (α, error), (f0, error).
    pub alpha: Option<(f64, f64)>,
    pub f0: Option<(f64, f64)>,
    /// The fit's log-normalisation c of ln P = c − (f*/f0)^α (to draw the curve).
    #[serde(default)]
    pub tail_log_norm: Option<f64>,
}

/// Everything [`analyze`] derives, SI units.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// Averaging window \[s\] and snapshots in it.
    pub window: (f64, f64),
    pub snapshots: u64,
    /// Filling height H used for z/H \[m\], mean diameter ⟨d⟩ \[m\], split radius Rs \[m\].
    pub fill_height: f64,
    pub mean_diameter: f64,
    pub split_radius: f64,
    /// Eq. (5) at every height with a fit.
    pub bands: Vec<BandAtHeight>,
    /// The highest of them (the top surface, Fig. 6) and Rs − Rc there \[m\].
    pub top: Option<BandAtHeight>,
    pub rs_minus_rc_top: Option<f64>,
    /// z/H range of the eq. (6) and (7) fits.
    pub fit_range: (f64, f64),
    /// Eq. (6): β ± error.
    pub beta: Option<(f64, f64)>,
    /// Eq. (7): W_top ± error \[m\], γ ± error.
    pub ries_width_top: Option<(f64, f64)>,
    pub ries_gamma: Option<(f64, f64)>,
    /// ⟨f⟩ within two mean diameters of the bottom \[N\], f_m at δmax^p \[N\], Bo (eq. 4).
    pub mean_force_bottom: f64,
    pub max_pull_off_force: f64,
    pub bond_number: f64,
    /// Statistics inside the band (|r − Rc(z)| <= W(z)) per height.
    pub band_levels: Vec<PressureLevel>,
    /// Force PDFs inside the band below half the filling height.
    pub band_pdfs: BandPdfs,
    /// PDF of f* (all contacts) of each pressure level, parallel to `band_levels`
    /// (Figs. 14-15).
    #[serde(default)]
    pub level_pdfs: Vec<Distribution>,
}

/// Mean radius ⟨a⟩ and mean squared radius ⟨a²⟩ of the mobile particles [m, m²].
pub fn radius_moments(p: &Particles) -> (f64, f64) {
    let (mut n, mut a, mut a2) = (0.0f64, 0.0, 0.0);
    for i in (0..p.len()).filter(|&i| p.is_mobile(i)) {
        n += 1.0;
        a += p.radius[i];
        a2 += p.radius[i] * p.radius[i];
    }
    (a / n.max(1.0), a2 / n.max(1.0))
}

/// Analyzes averaged fields. `height` is the filling height H \[m\], `radii` the moments
/// (⟨a⟩, ⟨a²⟩) of [`radius_moments`], `law` the contact law (for f_m), `fit_range` the
/// z/H range of the eq. (6)-(7) fits.
pub fn analyze(
    avg: &FieldAverage,
    law: &ContactLaw,
    radii: (f64, f64),
    split_radius: f64,
    height: f64,
    fit_range: (f64, f64),
) -> Results {
    let (mean_radius, a2_mean) = radii;
    let g = avg.grid;
    let fields = avg.fields();
    let row = |iz: usize| &fields[iz * g.nr..(iz + 1) * g.nr];
    let d = 2.0 * mean_radius;
    // Rows whose centre lies inside the bed: eq. (5) per height.
    let mut bands = Vec::new();
    for iz in 0..g.nz {
        let bins: Vec<&BinFields> = row(iz).iter().filter(|b| b.samples >= 3.0).collect();
        let z = (iz as f64 + 0.5) * g.size;
        if bins.len() < g.nr / 2 || z > height - 0.5 * d {
            continue;
        }
        let r: Vec<f64> = bins.iter().map(|b| b.r).collect();
        let w: Vec<f64> = bins.iter().map(|b| b.omega).collect();
        if let Some(f) = fit_erf_profile(&r, &w, None) {
            let (lo, hi) = (r[0], r[r.len() - 1]);
            if f.params[2] > lo && f.params[2] < hi && f.params[3] < hi - lo {
                bands.push(BandAtHeight {
                    z,
                    a1: f.params[0],
                    a2: f.params[1],
                    rc: f.params[2],
                    rc_error: f.errors[2],
                    width: f.params[3],
                    width_error: f.errors[3],
                });
            }
        }
    }
    let top = bands.last().copied();
    let in_range: Vec<&BandAtHeight> = bands
        .iter()
        .filter(|b| {
            let x = b.z / height;
            x >= fit_range.0 && x <= fit_range.1
        })
        .collect();
    let beta = {
        let model = UngerPosition {
            height,
            split: split_radius,
        };
        let rc: Vec<f64> = in_range.iter().map(|b| b.rc).collect();
        let z: Vec<f64> = in_range.iter().map(|b| b.z).collect();
        fit(&model, &rc, &z, None, &[2.5]).map(|f| (f.params[0], f.errors[0]))
    };
    let ries = {
        let x: Vec<f64> = in_range.iter().map(|b| b.z / height).collect();
        let w: Vec<f64> = in_range.iter().map(|b| b.width).collect();
        let w0 = top.map_or(0.01, |t| t.width);
        fit(&RiesWidth, &x, &w, None, &[w0, 0.5])
    };

    // Global Bond number: ⟨f⟩ of the contacts within two mean diameters of the bottom.
    let (mut fsum, mut fcount) = (0.0, 0.0);
    for b in &fields {
        if b.z < 2.0 * d {
            fsum += b.mean_force * b.contacts;
            fcount += b.contacts;
        }
    }
    let mean_force_bottom = if fcount > 0.0 { fsum / fcount } else { 0.0 };
    let max_pull_off_force = law.max_pull_off_force(mean_radius);
    let bond_number = if mean_force_bottom > 0.0 {
        global_bond_number(law, mean_radius, mean_force_bottom)
    } else {
        0.0
    };

    // Statistics inside the band, height by height.
    let delta_star = law.delta_star(mean_radius);
    let band_bins = |band: &BandAtHeight| -> Vec<usize> {
        let iz = (band.z / g.size) as usize;
        (iz * g.nr..(iz + 1) * g.nr)
            .filter(|&k| (fields[k].r - band.rc).abs() <= band.width && fields[k].contacts > 0.0)
            .collect()
    };
    let hist = &avg.forces;
    let mut level_pdfs = Vec::new();
    let band_levels = bands
        .iter()
        .map(|band| {
            let iz = (band.z / g.size) as usize;
            let keys = band_bins(band);
            let bins: Vec<&BinFields> = keys.iter().map(|&k| &fields[k]).collect();
            let mut l = level(band.z, &bins, a2_mean, delta_star, &g, iz);
            let all = hist.distribution(&keys, Class::All);
            let prime = |c: Class| {
                let d = hist.distribution(&keys, c);
                if d.contacts > 0.0 {
                    d.mean_force - all.mean_force
                } else {
                    0.0
                }
            };
            l.f_prime_compressive = prime(Class::Compressive);
            l.f_prime_tensile = prime(Class::Tensile);
            l.f_prime_neutral = prime(Class::Neutral);
            if let Some(f) = fit_stretched_tail(&all.f_star, &all.pdf, &all.counts, 1.0) {
                l.alpha = Some(f.params[2]);
                l.f0 = Some(f.params[1]);
            }
            if l.mean_force > 0.0 {
                l.local_bond_simulated = -all.most_attractive / l.mean_force;
            }
            level_pdfs.push(all);
            l
        })
        .collect::<Vec<PressureLevel>>();
    // Bo_l^a, eq. (A3): the pull-off force of a contact loaded to δmax = (p/p_max)·δmax^p,
    // i.e. f_m = kc·(k2 − k1)/(k2 + kc)·δmax with k2 from eq. (A1).
    let mut band_levels = band_levels;
    let p_max = band_levels.iter().map(|l| l.pressure).fold(0.0, f64::max);
    for l in &mut band_levels {
        if p_max > 0.0 && l.mean_force > 0.0 && delta_star.is_finite() {
            let dmax = (l.pressure / p_max).clamp(0.0, 1.0) * delta_star;
            l.local_bond_analytic = law.pull_off_force(dmax, delta_star) / l.mean_force;
        }
    }
    let deep: Vec<usize> = bands
        .iter()
        .filter(|b| b.z < 0.5 * height)
        .flat_map(band_bins)
        .collect();
    let all = hist.distribution(&deep, Class::All);
    let tail = fit_stretched_tail(&all.f_star, &all.pdf, &all.counts, 1.0);
    let band_pdfs = BandPdfs {
        compressive: hist.distribution(&deep, Class::Compressive),
        tensile: hist.distribution(&deep, Class::Tensile),
        neutral: hist.distribution(&deep, Class::Neutral),
        alpha: tail.as_ref().map(|f| (f.params[2], f.errors[2])),
        f0: tail.as_ref().map(|f| (f.params[1], f.errors[1])),
        tail_log_norm: tail.as_ref().map(|f| f.params[0]),
        all,
    };

    Results {
        window: avg.window,
        snapshots: avg.snapshots,
        fill_height: height,
        mean_diameter: d,
        split_radius,
        rs_minus_rc_top: top.map(|t| split_radius - t.rc),
        top,
        bands,
        fit_range,
        beta,
        ries_width_top: ries.as_ref().map(|f| (f.params[0], f.errors[0])),
        ries_gamma: ries.as_ref().map(|f| (f.params[1], f.errors[1])),
        mean_force_bottom,
        max_pull_off_force,
        bond_number,
        band_levels,
        band_pdfs,
        level_pdfs,
    }
}

/// Contact-weighted averages over some bins of one row.
fn level(
    z: f64,
    bins: &[&BinFields],
    a2_mean: f64,
    delta_star: f64,
    grid: &crate::measure::fields::Grid,
    iz: usize,
) -> PressureLevel {
    let contacts: f64 = bins.iter().map(|b| b.contacts).sum();
    if contacts == 0.0 {
        return PressureLevel {
            z,
            ..PressureLevel::default()
        };
    }
    let by_contacts =
        |f: fn(&BinFields) -> f64| bins.iter().map(|b| f(b) * b.contacts).sum::<f64>() / contacts;
    let volumes: Vec<f64> = bins
        .iter()
        .map(|b| grid.volume(iz * grid.nr + ((b.r - grid.r0) / grid.size) as usize))
        .collect();
    let vsum: f64 = volumes.iter().sum();
    let by_volume = |f: fn(&BinFields) -> f64| {
        bins.iter()
            .zip(&volumes)
            .map(|(b, v)| f(b) * v)
            .sum::<f64>()
            / vsum
    };
    let positive = bins
        .iter()
        .map(|b| b.positive_fraction * b.contacts)
        .sum::<f64>();
    let negative = bins
        .iter()
        .map(|b| b.negative_fraction * b.contacts)
        .sum::<f64>();
    let weighted_sign = |f: fn(&BinFields) -> f64, frac: fn(&BinFields) -> f64, total: f64| {
        if total > 0.0 {
            bins.iter()
                .map(|b| f(b) * frac(b) * b.contacts)
                .sum::<f64>()
                / total
        } else {
            0.0
        }
    };
    let pressure = by_volume(|b| b.pressure);
    let phi = by_volume(|b| b.volume_fraction);
    let coordination = by_contacts(|b| b.coordination);
    let mean_overlap = by_contacts(|b| b.mean_overlap);
    PressureLevel {
        z,
        pressure,
        mean_force: by_contacts(|b| b.mean_force),
        mean_positive_force: weighted_sign(
            |b| b.mean_positive_force,
            |b| b.positive_fraction,
            positive,
        ),
        mean_negative_force: weighted_sign(
            |b| b.mean_negative_force,
            |b| b.negative_fraction,
            negative,
        ),
        eq8_mean_force: if phi > 0.0 && coordination > 0.0 {
            4.0 * std::f64::consts::PI * a2_mean * pressure / (phi * coordination)
        } else {
            0.0
        },
        positive_fraction: positive / contacts,
        negative_fraction: negative / contacts,
        mean_overlap,
        mean_overlap_over_delta_star: mean_overlap / delta_star,
        coordination,
        volume_fraction: phi,
        contacts,
        ..PressureLevel::default()
    }
}

/// "x ± e" scaled by `scale` (e.g. 1e3 for mm), or "n/a".
pub fn format_pm(v: Option<(f64, f64)>, scale: f64) -> String {
    v.map_or("n/a".into(), |(x, e)| {
        format!("{:.3} ± {:.3}", x * scale, e * scale)
    })
}

impl Results {
    /// Rs − Rc at the top \[mm\], as text.
    pub fn top_position_mm(&self) -> String {
        self.rs_minus_rc_top
            .map_or("n/a".into(), |v| format!("{:.2}", v * 1e3))
    }

    /// W at the top with its error \[mm\], as text.
    pub fn top_width_mm(&self) -> String {
        self.top.map_or("n/a".into(), |t| {
            format!("{:.2} ± {:.2}", t.width * 1e3, t.width_error * 1e3)
        })
    }

    /// The main numbers in one line (for the terminal).
    pub fn one_line(&self) -> String {
        format!(
            "averaged {} snapshots over t = {:.2}..{:.2} s: Rs - Rc (top) = {} mm, W (top) = {} mm, \
             beta = {}, W_top (eq. 7) = {} mm, gamma = {}, Bo = {:.3} (<f> near the bottom {:.3e} N)",
            self.snapshots,
            self.window.0,
            self.window.1,
            self.top_position_mm(),
            self.top_width_mm(),
            format_pm(self.beta, 1.0),
            format_pm(self.ries_width_top, 1e3),
            format_pm(self.ries_gamma, 1.0),
            self.bond_number,
            self.mean_force_bottom
        )
    }

    /// Writes `results.json` and CSV tables (`bands.csv`, `band_levels.csv`, `pdfs.csv`,
    /// `level_pdfs.csv`, `fields.csv`) into `dir`.
    pub fn write(&self, dir: &std::path::Path, fields: &[BinFields]) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let json = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(dir.join("results.json"), json)?;
        let mut bands = String::from(
            "# eq. (5) per height; SI units (m)\nz_m,z_over_H,rc_m,rc_err_m,w_m,w_err_m,a1,a2\n",
        );
        for b in &self.bands {
            bands += &format!(
                "{},{},{},{},{},{},{},{}\n",
                b.z,
                b.z / self.fill_height,
                b.rc,
                b.rc_error,
                b.width,
                b.width_error,
                b.a1,
                b.a2
            );
        }
        std::fs::write(dir.join("bands.csv"), bands)?;
        let mut levels = String::from(
            "# inside the band |r - Rc(z)| <= W(z); forces N, pressure Pa, overlap m\n\
             z_m,pressure_pa,mean_force_n,eq8_mean_force_n,mean_positive_force_n,mean_negative_force_n,\
             positive_fraction,negative_fraction,mean_overlap_m,mean_overlap_over_delta_star,coordination,volume_fraction,contacts,\
             f_prime_compressive_n,f_prime_tensile_n,f_prime_neutral_n,alpha,f0,local_bond_simulated,local_bond_analytic\n",
        );
        for l in &self.band_levels {
            let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
            levels += &format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                l.z,
                l.pressure,
                l.mean_force,
                l.eq8_mean_force,
                l.mean_positive_force,
                l.mean_negative_force,
                l.positive_fraction,
                l.negative_fraction,
                l.mean_overlap,
                l.mean_overlap_over_delta_star,
                l.coordination,
                l.volume_fraction,
                l.contacts,
                l.f_prime_compressive,
                l.f_prime_tensile,
                l.f_prime_neutral,
                opt(l.alpha),
                opt(l.f0),
                l.local_bond_simulated,
                l.local_bond_analytic
            );
        }
        std::fs::write(dir.join("band_levels.csv"), levels)?;
        let p = &self.band_pdfs;
        let mut pdfs = String::from(
            "# PDFs of f* = f/<f> inside the band below H/2 (all contacts, and along the\n\
             # compressive, tensile, neutral strain-rate axes)\nf_star,pdf_all,pdf_compressive,pdf_tensile,pdf_neutral\n",
        );
        let at = |d: &Distribution, h: usize| d.pdf.get(h).copied().unwrap_or(0.0);
        for (h, f) in p.all.f_star.iter().enumerate() {
            pdfs += &format!(
                "{f},{},{},{},{}\n",
                at(&p.all, h),
                at(&p.compressive, h),
                at(&p.tensile, h),
                at(&p.neutral, h)
            );
        }
        std::fs::write(dir.join("pdfs.csv"), pdfs)?;
        let mut per_level = String::from(
            "# PDF of f* = f/<f> of all contacts inside the band, per height (pressure level);\n\
             # pressure in Pa\nz_m,pressure_pa,f_star,pdf,counts\n",
        );
        for (l, d) in self.band_levels.iter().zip(&self.level_pdfs) {
            for ((f, v), c) in d.f_star.iter().zip(&d.pdf).zip(&d.counts) {
                per_level += &format!("{},{},{f},{v},{c}\n", l.z, l.pressure);
            }
        }
        std::fs::write(dir.join("level_pdfs.csv"), per_level)?;
        let mut table = String::from(
            "# time-averaged toroidal fields; SI units\n\
             r_m,z_m,volume_fraction,omega_over_Omega,pressure_pa,coordination,mean_force_n,samples\n",
        );
        for b in fields {
            table += &format!(
                "{},{},{},{},{},{},{},{}\n",
                b.r,
                b.z,
                b.volume_fraction,
                b.omega,
                b.pressure,
                b.coordination,
                b.mean_force,
                b.samples
            );
        }
        std::fs::write(dir.join("fields.csv"), table)
    }
}

/// Fig. 9: overlap and force of every touching contact in two radial ranges of the last
/// state, inside the band ([Rs − 10 mm, Rs]) and outside it ([Rs − 30 mm, Rs − 20 mm]), the
/// paper's ranges for its cell. CSV: region, r_m, z_m, overlap_m, force_n.
pub fn overlap_force_scatter(sim: &crate::simulation::Simulation) -> String {
    let rs = sim.cell.split_radius;
    let p = &sim.particles;
    let mut out = String::from("# Fig. 9 scatter; SI units\nregion,r_m,z_m,overlap_m,force_n\n");
    for (pair, o) in sim.neighbors.pairs.iter().zip(&sim.pair_forces) {
        if o.overlap <= 0.0 {
            continue;
        }
        let xi = p.pos[pair.i as usize];
        let xj = sim.cell.image(pair.image).apply(p.pos[pair.j as usize]);
        let mid = 0.5 * (xi + xj);
        let r = mid.truncate().length();
        let region = if r >= rs - 0.010 && r <= rs {
            "inside"
        } else if r >= rs - 0.030 && r <= rs - 0.020 {
            "outside"
        } else {
            continue;
        };
        out += &format!("{region},{r},{},{},{}\n", mid.z, o.overlap, o.normal_force);
    }
    out
}
