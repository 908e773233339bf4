//! Synthetic analysis results with known curves, for the figure and recording tests.

use shearband::measure::analysis::{BandAtHeight, BandPdfs, PressureLevel, Results};
use shearband::measure::distributions::Distribution;
use shearband::measure::fields::BinFields;

/// A band that follows eq. (5) at every height, with Rc(z) on the Fenistein-consistent
/// eq. (6) (β = 2.5) and W(z) on eq. (7) (W_top = 12 mm, γ = 0.5); levels and a PDF with an
/// eq. (9) tail.
pub fn synthetic() -> (Results, Vec<BinFields>) {
    use shearband::measure::fit::{Model, RiesWidth, UngerConsistent};
    let (h, rs, d) = (0.0365, 0.085, 0.0044);
    let unger = UngerConsistent {
        height: h,
        split: rs,
    };
    let mut bands = Vec::new();
    let mut fields = Vec::new();
    for k in 0..8 {
        let z = h * (0.15 + 0.11 * k as f64);
        let rc = unger.value(z, &[2.5]);
        let w = RiesWidth.value(z / h, &[0.012, 0.5]);
        bands.push(BandAtHeight {
            z,
            a1: 0.5,
            a2: 0.5,
            rc,
            rc_error: 2e-4,
            width: w,
            width_error: 3e-4,
        });
        for ir in 0..22 {
            let r = 0.0147 + (ir as f64 + 0.5) * d;
            fields.push(BinFields {
                r,
                z,
                omega: 0.5 + 0.5 * libm::erf((r - rc) / w),
                samples: 100.0,
                ..Default::default()
            });
        }
    }
    let f_star: Vec<f64> = (0..64).map(|k| -1.0 + 0.1 * k as f64).collect();
    let pdf: Vec<f64> = f_star
        .iter()
        .map(|f| {
            if *f > 0.0 {
                (-(f / 0.9f64).powf(1.5)).exp()
            } else {
                0.01
            }
        })
        .collect();
    let all = Distribution {
        contacts: 1e4,
        mean_force: 1e-3,
        most_attractive: -1e-3,
        counts: pdf.iter().map(|p| p * 1e4).collect(),
        f_star,
        pdf,
    };
    let levels = (0..8)
        .map(|k| PressureLevel {
            z: bands[k].z,
            pressure: 300.0 - 30.0 * k as f64,
            mean_force: 5e-3 - 5e-4 * k as f64,
            eq8_mean_force: 5.2e-3 - 5e-4 * k as f64,
            mean_positive_force: 6e-3 - 5e-4 * k as f64,
            mean_negative_force: -1e-3,
            contacts: 1000.0,
            f_prime_compressive: 1e-3,
            f_prime_tensile: -1e-3,
            alpha: Some((1.5 + 0.02 * k as f64, 0.05)),
            f0: Some((1.3 + 0.01 * k as f64, 0.04)),
            ..Default::default()
        })
        .collect();
    // Each level's PDF shifted up a little, so that every curve shows.
    let level_pdfs = (0..8).map(|k| scaled(&all, 1.0 + 0.4 * k as f64)).collect();
    let results = Results {
        fill_height: h,
        mean_diameter: d,
        split_radius: rs,
        top: bands.last().copied(),
        bands,
        beta_printed: Some((3.1, 0.1)),
        beta_consistent: Some((2.5, 0.1)),
        tail_from: 1.0,
        ries_width_top: Some((0.012, 0.001)),
        ries_gamma: Some((0.5, 0.05)),
        band_levels: levels,
        band_pdfs: BandPdfs {
            compressive: scaled(&all, 0.5),
            tensile: scaled(&all, 0.25),
            neutral: scaled(&all, 0.125),
            all,
            alpha: Some((1.5, 0.05)),
            f0: Some((0.9, 0.02)),
            tail_log_norm: Some(0.0),
        },
        level_pdfs,
        ..Default::default()
    };
    (results, fields)
}

/// `d` with its PDF multiplied by `factor` (a class with fewer contacts).
fn scaled(d: &Distribution, factor: f64) -> Distribution {
    Distribution {
        pdf: d.pdf.iter().map(|p| p * factor).collect(),
        ..d.clone()
    }
}
