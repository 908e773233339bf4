//! PNG figures: each figure the results allow is written, has the requested size, and
//! shows its fit curve (the fit's colour is present where the curve must run).

use shearband::figures::{TradePoint, write_figures, write_trade_plot};
use shearband::measure::analysis::{BandAtHeight, BandPdfs, PressureLevel, Results};
use shearband::measure::distributions::Distribution;
use shearband::measure::fields::BinFields;

mod common;

/// RGB pixels of a PNG, with its size.
fn read_png(path: &std::path::Path) -> (u32, u32, Vec<[u8; 3]>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let step = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks(step)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// A band that follows eq. (5) at every height, with Rc(z) on eq. (6) (β = 2.5) and W(z)
/// on eq. (7) (W_top = 12 mm, γ = 0.5); levels and a PDF with an eq. (9) tail.
fn synthetic() -> (Results, Vec<BinFields>) {
    use shearband::measure::fit::{Model, RiesWidth, UngerPosition};
    let (h, rs, d) = (0.0365, 0.085, 0.0044);
    let unger = UngerPosition {
        height: h,
        split: rs,
    };
    let mut bands = Vec::new();
    let mut fields = Vec::new();
    for k in 0..8 {
        let rc = rs - 0.001 - 0.0012 * k as f64;
        let z = unger.value(rc, &[2.5]);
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
            ..Default::default()
        })
        .collect();
    let results = Results {
        fill_height: h,
        mean_diameter: d,
        split_radius: rs,
        top: bands.last().copied(),
        bands,
        beta: Some((2.5, 0.1)),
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

/// Share of pixels within 40 levels of `c` per channel.
fn share_of(px: &[[u8; 3]], c: [u8; 3]) -> f64 {
    let near = |a: u8, b: u8| (a as i32 - b as i32).abs() < 40;
    px.iter()
        .filter(|p| near(p[0], c[0]) && near(p[1], c[1]) && near(p[2], c[2]))
        .count() as f64
        / px.len() as f64
}

#[test]
fn every_results_figure_is_drawn_with_its_fit_curves() {
    let dir = common::scene::scratch("figures");
    let (results, fields) = synthetic();
    let files = write_figures(&results, &fields, &dir).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "omega_profiles.png",
            "band_position_width.png",
            "force_pdfs.png",
            "forces_vs_pressure.png",
            "anisotropy.png"
        ]
    );
    let blue = [31, 119, 180];
    let red = [214, 39, 40];
    for f in &files {
        let (w, h, px) = read_png(f);
        assert_eq!((w, h), (900, 600), "{}", f.display());
        let white = share_of(&px, [255, 255, 255]);
        // A plot, not a blank canvas and not a flood of colour.
        assert!(
            white > 0.5 && white < 0.995,
            "{}: white {white}",
            f.display()
        );
        assert!(
            share_of(&px, blue) > 1e-4,
            "{}: no first series",
            f.display()
        );
    }
    // The eq. (6) and (7) curves are drawn in the second colour.
    let (_, _, px) = read_png(&dir.join("band_position_width.png"));
    assert!(share_of(&px, red) > 5e-4);
    // The eq. (9) tail fit is drawn in black over the PDFs.
    let (_, _, px) = read_png(&dir.join("force_pdfs.png"));
    assert!(share_of(&px, [0, 0, 0]) > 5e-3);
}

#[test]
fn results_without_a_band_draw_no_band_figures() {
    let dir = common::scene::scratch("figures-empty");
    let files = write_figures(&Results::default(), &[], &dir).unwrap();
    assert!(files.is_empty(), "{files:?}");
}

#[test]
fn the_trade_plot_is_a_log_log_scatter() {
    let dir = common::scene::scratch("trade-plot");
    let path = dir.join("trade.png");
    let point = |label: &str, cost: f64, w: f64, bo: f64| TradePoint {
        label: label.into(),
        cost,
        errors: vec![("W top".into(), w), ("Bo".into(), bo)],
    };
    let rows = vec![
        point("coarse", 1e8, 0.2, 0.05),
        point("fine", 1e9, 0.02, 0.005),
    ];
    write_trade_plot(&path, "cost against error", "particle-steps", &rows).unwrap();
    let (w, h, px) = read_png(&path);
    assert_eq!((w, h), (900, 600));
    assert!(share_of(&px, [31, 119, 180]) > 1e-4);
    assert!(share_of(&px, [214, 39, 40]) > 1e-4);
}
