//! The time-averaged (r, z) fields as colour-mapped images with a colour bar, and the band
//! centre Rc(z) and edges Rc ± W(z) of eq. (5) fitted to every row of ω/Ω: the paper's
//! Figs. 5-7 in the viewer, sent as the average accumulates.
//!
//! One pixel is one toroidal bin: pixel column i is radial bin i (r grows to the right),
//! pixel row j is height bin nz − 1 − j (z grows upwards). Bins without particles (above
//! the surface) are transparent.

use crate::measure::fields::{BinFields, Grid};
use crate::measure::profile::{BandFit, Profile};

use super::style;

/// The averaged fields of the window so far, copied out for the recorder.
#[derive(Clone, Debug)]
pub struct FieldSnapshot {
    pub grid: Grid,
    /// Row-major in z ([`crate::measure::fields::FieldAverage::fields`]).
    pub fields: Vec<BinFields>,
    /// Snapshots averaged so far.
    pub snapshots: u64,
}

/// A field shown as an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// ω/Ω, on [0, 1].
    Omega,
    /// Solid volume fraction φ, on [`PHI_RANGE`].
    VolumeFraction,
    /// Pressure p \[Pa\], from 0 to the largest of the field.
    Pressure,
}

/// The colour range of φ: loose packings to the random close packing.
pub const PHI_RANGE: (f64, f64) = (0.45, 0.70);
/// Pixel columns between the field and its colour bar, and the bar's width.
const BAR_GAP: usize = 1;
const BAR_WIDTH: usize = 2;

impl Quantity {
    pub const ALL: [Quantity; 3] = [
        Quantity::Omega,
        Quantity::VolumeFraction,
        Quantity::Pressure,
    ];

    /// Entity name under `fields/`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Omega => "omega",
            Quantity::VolumeFraction => "volume_fraction",
            Quantity::Pressure => "pressure",
        }
    }

    pub fn value(self, b: &BinFields) -> f64 {
        match self {
            Quantity::Omega => b.omega,
            Quantity::VolumeFraction => b.volume_fraction,
            Quantity::Pressure => b.pressure,
        }
    }

    /// The colour bar's range for `fields`.
    pub fn range(self, fields: &[BinFields]) -> (f64, f64) {
        match self {
            Quantity::Omega => (0.0, 1.0),
            Quantity::VolumeFraction => PHI_RANGE,
            Quantity::Pressure => {
                let max = fields
                    .iter()
                    .filter(|b| b.samples > 0.0)
                    .map(|b| b.pressure)
                    .fold(0.0, f64::max);
                (0.0, if max > 0.0 { max } else { 1.0 })
            }
        }
    }
}

/// An RGBA image of one field with its colour bar on the right.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldImage {
    pub width: usize,
    pub height: usize,
    pub rgba: Vec<u8>,
    /// The values at the bottom and the top of the colour bar.
    pub range: (f64, f64),
    /// Pixel column of the colour bar's left edge.
    pub bar_left: usize,
}

/// The image of `quantity` over the snapshot's grid.
pub fn image(s: &FieldSnapshot, quantity: Quantity) -> FieldImage {
    let (nr, nz) = (s.grid.nr, s.grid.nz);
    let range = quantity.range(&s.fields);
    let scaled = |v: f64| ((v - range.0) / (range.1 - range.0)) as f32;
    let bar_left = nr + BAR_GAP;
    let width = bar_left + BAR_WIDTH;
    let mut rgba = vec![0u8; width * nz * 4];
    for j in 0..nz {
        let iz = nz - 1 - j;
        for i in 0..width {
            let colour = if i < nr {
                let b = &s.fields[iz * nr + i];
                (b.samples > 0.0).then(|| style::colormap(scaled(quantity.value(b))))
            } else if i >= bar_left {
                Some(style::colormap(1.0 - (j as f32 + 0.5) / nz as f32))
            } else {
                None
            };
            if let Some([r, g, b]) = colour {
                let k = 4 * (j * width + i);
                rgba[k..k + 4].copy_from_slice(&[r, g, b, 255]);
            }
        }
    }
    FieldImage {
        width,
        height: nz,
        rgba,
        range,
        bar_left,
    }
}

/// Image coordinates of the point (r, z) \[m\] of the grid.
pub fn pixel(grid: &Grid, r: f64, z: f64) -> [f32; 2] {
    [
        ((r - grid.r0) / grid.size) as f32,
        (grid.nz as f64 - z / grid.size) as f32,
    ]
}

/// Eq. (5) fitted to each row of ω/Ω that has particles in at least five bins: (z, fit),
/// bottom to top.
pub fn band_rows(s: &FieldSnapshot) -> Vec<(f64, BandFit)> {
    let nr = s.grid.nr;
    s.fields
        .chunks(nr)
        .filter_map(|row| {
            let filled: Vec<&BinFields> = row.iter().filter(|b| b.samples > 0.0).collect();
            if filled.len() < 5 {
                return None;
            }
            let profile = Profile {
                r: filled.iter().map(|b| b.r).collect(),
                omega: filled.iter().map(|b| b.omega).collect(),
                // The rows' fits give the band's line only: their errors are not used.
                error: vec![1.0; filled.len()],
                count: filled.iter().map(|b| b.samples).collect(),
            };
            Some((row[0].z, profile.fit()?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 × 4 grid of bins 1 mm wide from r = 10 mm, ω/Ω an eq. (5) step at 15 mm with
    /// W = 1.5 mm, φ = 0.6 and p growing with depth; the top row empty.
    fn snapshot() -> FieldSnapshot {
        let grid = Grid {
            r0: 0.010,
            size: 0.001,
            nr: 10,
            nz: 4,
            opening: 0.5,
        };
        let fields = (0..grid.len())
            .map(|k| {
                let (r, z) = grid.centre(k);
                let filled = k / grid.nr < 3;
                BinFields {
                    r,
                    z,
                    omega: 0.5 + 0.5 * libm::erf((r - 0.015) / 0.0015),
                    volume_fraction: 0.6,
                    pressure: 100.0 * (0.003 - z),
                    samples: if filled { 10.0 } else { 0.0 },
                    ..BinFields::default()
                }
            })
            .collect();
        FieldSnapshot {
            grid,
            fields,
            snapshots: 5,
        }
    }

    #[test]
    fn pixels_put_r_right_and_z_up_with_the_empty_bins_transparent() {
        let s = snapshot();
        let img = image(&s, Quantity::Omega);
        assert_eq!((img.width, img.height), (10 + BAR_GAP + BAR_WIDTH, 4));
        let px =
            |i: usize, j: usize| &img.rgba[4 * (j * img.width + i)..4 * (j * img.width + i) + 4];
        // The top row (j = 0) is the empty bin row: transparent, but for the colour bar.
        assert_eq!(px(0, 0)[3], 0);
        assert_eq!(px(img.bar_left, 0)[3], 255);
        // The bottom row: slow at the inner wall, fast at the outer.
        assert_eq!(px(0, 3)[..3], style::colormap(0.0)[..]);
        assert_eq!(px(9, 3)[..3], style::colormap(1.0)[..]);
        // The gap column is transparent; the bar runs from the top value down.
        assert_eq!(px(10, 2)[3], 0);
        assert_eq!(
            px(img.bar_left, 0)[..3],
            style::colormap(1.0 - 0.5 / 4.0)[..]
        );
        assert_eq!(img.range, (0.0, 1.0));
        let p = image(&s, Quantity::Pressure);
        assert!((p.range.1 - 100.0 * 0.0025).abs() < 1e-12, "{:?}", p.range);
        // A bin's centre maps to the centre of its pixel.
        let (r, z) = s.grid.centre(0);
        assert_eq!(pixel(&s.grid, r, z), [0.5, 3.5]);
    }

    #[test]
    fn every_filled_row_recovers_the_band_it_was_made_with() {
        let rows = band_rows(&snapshot());
        assert_eq!(rows.len(), 3);
        for (z, fit) in rows {
            assert!(z < 0.003);
            assert!((fit.rc - 0.015).abs() < 1e-5, "Rc {}", fit.rc);
            assert!((fit.width - 0.0015).abs() < 1e-5, "W {}", fit.width);
        }
    }
}
