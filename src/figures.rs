//! PNG figures of a run's results, the paper's plots for a person to look at: ω/Ω(r) with
//! the eq. (5) fits (Fig. 5), Rc(z) and W(z) with both forms of eq. (6) and eq. (7)
//! (Fig. 7), the force PDF of each pressure level (Fig. 14) and per strain-rate axis
//! (Fig. 19), the eq. (9) α and f0 per level (Fig. 16), ⟨f⟩ against p with eq. (8)
//! (Fig. 10) and the force anisotropy f' against p (Fig. 18); the speed-accuracy plot; and,
//! in [`sweep`], the plots of a kc sweep (Figs. 6, 7, 10-13 and 16).
//!
//! Drawn with plotters into an RGB buffer and encoded with `png`; text uses DejaVu Sans from
//! the `dejavu` crate, so no system font is needed (a fresh machine or CI may have none).
//! The same PNGs go into the results folder and into the recording.

use std::path::{Path, PathBuf};
use std::sync::Once;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::measure::analysis::{Estimate, PressureLevel, Results};
use crate::measure::distributions::Distribution;
use crate::measure::fields::BinFields;
use crate::measure::fit::{
    ErfProfile, Model, RiesWidth, StretchedExpTail, UngerConsistent, UngerPrinted,
};

const SIZE: (u32, u32) = (900, 600);
const FONT: &str = "sans-serif";
/// Series colours: blue, red, green, orange, purple, brown (matplotlib's "tab10" order).
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws a chart's series labels in the upper right corner.
macro_rules! legend {
    ($chart:expr) => {
        $chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_err)
    };
}

mod sweep;

pub use sweep::{
    KcRuns, LevelPoint, LevelSeries, SweepPoint, write_alpha_f0_plot, write_band_profiles_plot,
    write_level_statistics_plot, write_sweep_plot,
};

/// Chart of two f64 axes on the bitmap.
type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The paper's value for Bo < 1, `paper` ± 0.1 (Fig. 16), as a grey band from x0 to x1.
fn paper_band(chart: &mut Chart, (x0, x1): (f64, f64), paper: f64) -> anyhow::Result<()> {
    let grey = RGBColor(190, 190, 190);
    chart
        .draw_series([Rectangle::new(
            [(x0, paper - 0.1), (x1, paper + 0.1)],
            grey.mix(0.5).filled(),
        )])
        .map_err(plot_err)?
        .label(format!("paper, Bo < 1: {paper} ± 0.1"))
        .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 20, y + 4)], grey.filled()));
    Ok(())
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are valid TrueType; registration can only fail on a malformed font.
        let _ = plotters::style::register_font(
            FONT,
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// plotters' errors carry the backend type; flatten them to text.
fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing a figure: {e}")
}

/// Range of some values padded by 5 %, or `fallback` if there are none.
fn span(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return fallback;
    }
    let pad = 0.05 * (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// One rendered figure: its file name and PNG bytes.
pub struct Figure {
    pub name: &'static str,
    pub png: Vec<u8>,
}

/// Draws with `f` on a white canvas of the figures' size and encodes the result as PNG.
fn render(f: impl Fn(&Area) -> anyhow::Result<()>) -> anyhow::Result<Vec<u8>> {
    render_at(SIZE, f)
}

/// [`render`] on a canvas of `size` pixels (figures with more panels).
fn render_at(size: (u32, u32), f: impl Fn(&Area) -> anyhow::Result<()>) -> anyhow::Result<Vec<u8>> {
    register_font();
    let (w, h) = size;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        f(&root)?;
        root.present().map_err(plot_err)?;
    }
    let mut png = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgb)?;
    }
    Ok(png)
}

/// Renders every figure the results allow (none for a run without a band fit).
pub fn render_figures(results: &Results, fields: &[BinFields]) -> anyhow::Result<Vec<Figure>> {
    let mut out = Vec::new();
    let mut add = |name: &'static str, png: Vec<u8>| out.push(Figure { name, png });
    if !results.bands.is_empty() {
        add(
            "omega_profiles.png",
            render(|a| omega_profiles(a, results, fields))?,
        );
        add(
            "band_position_width.png",
            render(|a| band_shape(a, results))?,
        );
    }
    if results.level_pdfs.iter().any(|d| d.contacts > 0.0) {
        add("force_pdfs.png", render(|a| level_force_pdfs(a, results))?);
    }
    if results.band_pdfs.all.contacts > 0.0 {
        add("force_pdfs_axes.png", render(|a| force_pdfs(a, results))?);
    }
    if results.band_levels.iter().any(|l| l.alpha.is_some()) {
        add("alpha_f0.png", render(|a| alpha_f0_levels(a, results))?);
    }
    if results.band_levels.iter().any(|l| l.contacts > 0.0) {
        add(
            "forces_vs_pressure.png",
            render(|a| forces_vs_pressure(a, results))?,
        );
        add("anisotropy.png", render(|a| anisotropy(a, results))?);
    }
    Ok(out)
}

/// Writes every figure the results allow into `dir`; returns the files written.
pub fn write_figures(
    results: &Results,
    fields: &[BinFields],
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = Vec::new();
    for fig in render_figures(results, fields)? {
        let path = dir.join(fig.name);
        crate::output::write_atomic(&path, &fig.png)
            .with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

/// Fig. 5: ω/Ω against r at four heights, with the eq. (5) fit of each.
fn omega_profiles(root: &Area, res: &Results, fields: &[BinFields]) -> anyhow::Result<()> {
    let (r0, r1) = span(fields.iter().map(|b| b.r * 1e3), (0.0, 1.0));
    let mut chart = ChartBuilder::on(root)
        .caption("angular velocity profiles, eq. (5) fits", (FONT, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(r0..r1, -0.1f64..1.1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("r [mm]")
        .y_desc("ω/Ω")
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    let n = res.bands.len();
    let picks: Vec<usize> = if n <= 4 {
        (0..n).collect()
    } else {
        vec![0, n / 3, 2 * n / 3, n - 1]
    };
    for (c, &k) in picks.iter().enumerate() {
        let band = res.bands[k];
        let color = PALETTE[c % PALETTE.len()];
        let row: Vec<&BinFields> = fields
            .iter()
            .filter(|b| (b.z - band.z).abs() < 1e-9 && b.samples >= 3.0)
            .collect();
        chart
            .draw_series(
                row.iter()
                    .map(|b| Circle::new((b.r * 1e3, b.omega), 3, color.filled())),
            )
            .map_err(plot_err)?;
        let p = [band.a1, band.a2, band.rc, band.width];
        let curve = (0..=200).map(|s| {
            let r = r0 + (r1 - r0) * s as f64 / 200.0;
            (r, ErfProfile.value(r * 1e-3, &p))
        });
        chart
            .draw_series(LineSeries::new(curve, color.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!(
                "z/H = {:.2}: Rc = {:.1} mm, W = {:.1} mm",
                band.z / res.fill_height,
                band.rc * 1e3,
                band.width * 1e3
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    legend!(chart)
}

/// Fig. 7: band centre Rc(z) with eq. (6) and width W(z) with eq. (7), side by side.
fn band_shape(root: &Area, res: &Results) -> anyhow::Result<()> {
    let panels = root.split_evenly((1, 2));
    band_centre(&panels[0], res)?;
    band_width(&panels[1], res)
}

/// Fig. 7's left panel: Rc(z) with both forms of eq. (6).
fn band_centre(area: &Area, res: &Results) -> anyhow::Result<()> {
    let h = res.fill_height;
    let zs: Vec<f64> = res.bands.iter().map(|b| b.z / h).collect();
    let (x0, x1) = span(
        res.bands
            .iter()
            .flat_map(|b| [b.rc - b.rc_error, b.rc + b.rc_error])
            .chain([res.split_radius])
            .map(|v| v * 1e3),
        (0.0, 1.0),
    );
    let mut left = ChartBuilder::on(area)
        .caption("band centre, eq. (6)", (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, 0f64..1.05)
        .map_err(plot_err)?;
    left.configure_mesh()
        .x_desc("Rc [mm]")
        .y_desc("z/H")
        .label_style((FONT, 14))
        .draw()
        .map_err(plot_err)?;
    let blue = PALETTE[0];
    left.draw_series(res.bands.iter().zip(&zs).map(|(b, &z)| {
        ErrorBar::new_horizontal(
            z,
            (b.rc - b.rc_error) * 1e3,
            b.rc * 1e3,
            (b.rc + b.rc_error) * 1e3,
            blue.filled(),
            6,
        )
    }))
    .map_err(plot_err)?
    .label("eq. (5) fits")
    .legend(move |(x, y)| Circle::new((x + 10, y), 3, blue.filled()));
    let printed = UngerPrinted {
        height: h,
        split: res.split_radius,
    };
    let consistent = UngerConsistent {
        height: h,
        split: res.split_radius,
    };
    type Form<'a> = (&'a dyn Model, Option<Estimate>, &'a str, RGBColor);
    let forms: [Form; 2] = [
        (&printed, res.beta_printed, "printed", PALETTE[1]),
        (
            &consistent,
            res.beta_consistent,
            "Fenistein-consistent",
            PALETTE[2],
        ),
    ];
    for (model, beta, name, color) in forms {
        let Some((beta, err)) = beta else { continue };
        let curve = (0..=200).filter_map(|s| {
            let x = s as f64 / 200.0;
            let rc = model.value(x * h, &[beta]) * 1e3;
            (rc.is_finite() && rc >= x0 && rc <= x1).then_some((rc, x))
        });
        left.draw_series(LineSeries::new(curve, color.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!("eq. (6) {name}, β = {beta:.2} ± {err:.2}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    legend!(left)
}

/// Fig. 7's right panel: W(z) with eq. (7).
fn band_width(area: &Area, res: &Results) -> anyhow::Result<()> {
    let zs: Vec<f64> = res.bands.iter().map(|b| b.z / res.fill_height).collect();
    let blue = PALETTE[0];
    let (_, w1) = span(
        res.bands
            .iter()
            .map(|b| b.width + b.width_error)
            .chain(res.ries_width_top.map(|w| w.0))
            .map(|v| v * 1e3),
        (0.0, 1.0),
    );
    let mut right = ChartBuilder::on(area)
        .caption("band width, eq. (7)", (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..w1, 0f64..1.05)
        .map_err(plot_err)?;
    right
        .configure_mesh()
        .x_desc("W [mm]")
        .y_desc("z/H")
        .label_style((FONT, 14))
        .draw()
        .map_err(plot_err)?;
    right
        .draw_series(res.bands.iter().zip(&zs).map(|(b, &z)| {
            ErrorBar::new_horizontal(
                z,
                (b.width - b.width_error).max(0.0) * 1e3,
                b.width * 1e3,
                (b.width + b.width_error) * 1e3,
                blue.filled(),
                6,
            )
        }))
        .map_err(plot_err)?
        .label("eq. (5) fits")
        .legend(move |(x, y)| Circle::new((x + 10, y), 3, blue.filled()));
    if let (Some((w_top, _)), Some((gamma, _))) = (res.ries_width_top, res.ries_gamma) {
        let red = PALETTE[1];
        let curve = (1..=200).map(|s| {
            let x = s as f64 / 200.0;
            (RiesWidth.value(x, &[w_top, gamma]) * 1e3, x)
        });
        right
            .draw_series(LineSeries::new(curve, red.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!(
                "eq. (7), W_top = {:.1} mm, γ = {gamma:.2}",
                w_top * 1e3
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));
    }
    legend!(right)
}

/// Up to `n` indices spread evenly over `0..len`.
fn spread(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..n).map(|k| k * (len - 1) / (n - 1)).collect();
    v.dedup();
    v
}

/// Fig. 14: the PDF of f* = f/⟨f⟩ of each pressure level inside the band (up to six levels
/// spread over the height), each normalised by its own ⟨f⟩, on a log scale.
fn level_force_pdfs(root: &Area, res: &Results) -> anyhow::Result<()> {
    let levels: Vec<usize> = (0..res.level_pdfs.len())
        .filter(|&k| res.level_pdfs[k].contacts > 0.0)
        .collect();
    let shown: Vec<usize> = spread(levels.len(), PALETTE.len())
        .into_iter()
        .map(|k| levels[k])
        .collect();
    let pts = |d: &Distribution| -> Vec<(f64, f64)> {
        d.f_star
            .iter()
            .zip(&d.pdf)
            .filter(|(_, v)| **v > 0.0)
            .map(|(f, v)| (*f, *v))
            .collect()
    };
    let all: Vec<(f64, f64)> = shown
        .iter()
        .flat_map(|&k| pts(&res.level_pdfs[k]))
        .collect();
    let (x0, x1) = span(all.iter().map(|(f, _)| *f), (-1.0, 5.0));
    let y_max = all.iter().map(|(_, v)| *v).fold(1e-3, f64::max) * 2.0;
    let y_min = (y_max * 1e-5).max(all.iter().map(|(_, v)| *v).fold(y_max, f64::min) * 0.5);
    let mut chart = ChartBuilder::on(root)
        .caption(
            "force PDF per pressure level in the band (Fig. 14)",
            (FONT, 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y_min..y_max).log_scale())
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("f* = f/⟨f⟩ of the level")
        .y_desc("P(f*)")
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    for (c, &k) in shown.iter().enumerate() {
        let color = PALETTE[c];
        let l = &res.band_levels[k];
        let p = pts(&res.level_pdfs[k]);
        chart
            .draw_series(LineSeries::new(p.clone(), color.stroke_width(1)))
            .map_err(plot_err)?;
        let alpha = l
            .alpha
            .map_or("–".into(), |(a, e)| format!("{a:.2} ± {e:.2}"));
        chart
            .draw_series(p.iter().map(|pt| Circle::new(*pt, 2, color.filled())))
            .map_err(plot_err)?
            .label(format!(
                "p = {:.0} Pa (z/H = {:.2}), α = {alpha}",
                l.pressure,
                l.z / res.fill_height
            ))
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
    }
    legend!(chart)
}

/// Fig. 16 for one run: the eq. (9) α and f0 of each pressure level against its pressure,
/// the amplitude free and fixed at 1, with the paper's values for Bo < 1 (1.6 ± 0.1,
/// 1.4 ± 0.1) as bands.
fn alpha_f0_levels(root: &Area, res: &Results) -> anyhow::Result<()> {
    let panels = root.split_evenly((1, 2));
    let (p0, p1) = span(res.band_levels.iter().map(|l| l.pressure), (0.0, 1.0));
    type LevelPick = fn(&PressureLevel) -> Option<Estimate>;
    let picks: [(&str, LevelPick, LevelPick, f64); 2] = [
        ("α", |l| l.alpha, |l| l.alpha_unit, 1.6),
        ("f0", |l| l.f0, |l| l.f0_unit, 1.4),
    ];
    for (panel, (name, pick, pick_unit, paper)) in panels.iter().zip(picks) {
        let points = |pick: LevelPick| -> Vec<(f64, f64, f64)> {
            res.band_levels
                .iter()
                .filter_map(|l| pick(l).map(|(v, e)| (l.pressure, v, e)))
                .collect()
        };
        let (pts, unit) = (points(pick), points(pick_unit));
        let (y0, y1) = span(
            pts.iter()
                .chain(&unit)
                .flat_map(|(_, v, e)| [v - e, v + e])
                .chain([paper - 0.1, paper + 0.1]),
            (0.0, 2.0),
        );
        // Headroom above the points for the legend.
        let y1 = y1 + 0.3 * (y1 - y0);
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("eq. (9) {name} per level (Fig. 16)"), (FONT, 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(p0..p1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("p [Pa]")
            .y_desc(name)
            .label_style((FONT, 14))
            .draw()
            .map_err(plot_err)?;
        paper_band(&mut chart, (p0, p1), paper)?;
        for (points, colour, fit) in [(&pts, PALETTE[0], "free"), (&unit, PALETTE[1], "1")] {
            chart
                .draw_series(points.iter().map(|&(p, v, e)| {
                    ErrorBar::new_vertical(p, v - e, v, v + e, colour.filled(), 6)
                }))
                .map_err(plot_err)?
                .label(format!("this run, amplitude {fit}"))
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
        }
        legend!(chart)?;
    }
    Ok(())
}

/// Fig. 19: PDFs of f* in the band pooled below H/2, all contacts and per strain-rate axis,
/// on a log scale, with the pooled eq. (9) tail fit.
fn force_pdfs(root: &Area, res: &Results) -> anyhow::Result<()> {
    let p = &res.band_pdfs;
    let series: [(&str, &Distribution); 4] = [
        ("all contacts", &p.all),
        ("compressive axis", &p.compressive),
        ("tensile axis", &p.tensile),
        ("neutral axis", &p.neutral),
    ];
    let positive = |d: &Distribution| -> Vec<(f64, f64)> {
        d.f_star
            .iter()
            .zip(&d.pdf)
            .filter(|(_, v)| **v > 0.0)
            .map(|(f, v)| (*f, *v))
            .collect()
    };
    let all = positive(&p.all);
    let (x0, x1) = span(all.iter().map(|(f, _)| *f), (-1.0, 5.0));
    let y_max = all.iter().map(|(_, v)| *v).fold(1e-3, f64::max) * 2.0;
    let y_min = (y_max * 1e-5).max(
        all.iter()
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min)
            .min(y_max)
            * 0.5,
    );
    let mut chart = ChartBuilder::on(root)
        .caption(
            "force PDFs in the band below H/2 per axis (Fig. 19), pooled eq. (9) fit",
            (FONT, 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y_min..y_max).log_scale())
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("f* = f/⟨f⟩")
        .y_desc("P(f*)")
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    for (c, (name, d)) in series.iter().enumerate() {
        let pts = positive(d);
        if pts.is_empty() {
            continue;
        }
        let color = PALETTE[c];
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(1)))
            .map_err(plot_err)?;
        chart
            .draw_series(pts.iter().map(|pt| Circle::new(*pt, 2, color.filled())))
            .map_err(plot_err)?
            .label(format!("{name} ({:.0} contacts)", d.contacts))
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
    }
    if let (Some((alpha, _)), Some((f0, _)), Some(c)) = (p.alpha, p.f0, p.tail_log_norm) {
        let black = BLACK;
        let curve = (0..=200).filter_map(|s| {
            let f = res.tail_from + (x1 - res.tail_from) * s as f64 / 200.0;
            let v = StretchedExpTail.value(f, &[c, f0, alpha]).exp();
            (v >= y_min).then_some((f, v))
        });
        chart
            .draw_series(LineSeries::new(curve, black.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!("eq. (9) tail: α = {alpha:.2}, f0 = {f0:.2}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], black));
    }
    legend!(chart)
}

/// A per-level quantity of the band \[N\], drawn in mN against p.
type Pick = fn(&PressureLevel) -> f64;

/// Figs. 10-12: ⟨f⟩, ⟨f_pos⟩, ⟨f_neg⟩ inside the band against p, with eq. (8).
fn forces_vs_pressure(root: &Area, res: &Results) -> anyhow::Result<()> {
    let series: [(&str, Pick); 4] = [
        ("⟨f⟩", |l| l.mean_force),
        ("eq. (8): 4π⟨a²⟩p/(φC)", |l| l.eq8_mean_force),
        ("⟨f_pos⟩", |l| l.mean_positive_force),
        ("⟨f_neg⟩", |l| l.mean_negative_force),
    ];
    against_pressure(
        root,
        res,
        "contact forces in the band against pressure",
        "force [mN]",
        &series,
    )
}

/// Fig. 18: f' = ⟨f_i⟩ − ⟨f⟩ along the compressive, tensile and neutral axes against p.
fn anisotropy(root: &Area, res: &Results) -> anyhow::Result<()> {
    let series: [(&str, Pick); 3] = [
        ("compressive", |l| l.f_prime_compressive),
        ("tensile", |l| l.f_prime_tensile),
        ("neutral", |l| l.f_prime_neutral),
    ];
    against_pressure(
        root,
        res,
        "force anisotropy along the strain-rate axes",
        "f' = ⟨f_i⟩ − ⟨f⟩ [mN]",
        &series,
    )
}

/// Lines of per-level quantities of the band (levels with contacts) against their
/// pressure; the y range always includes 0.
fn against_pressure(
    root: &Area,
    res: &Results,
    caption: &str,
    y_desc: &str,
    series: &[(&str, Pick)],
) -> anyhow::Result<()> {
    let levels: Vec<&PressureLevel> = res
        .band_levels
        .iter()
        .filter(|l| l.contacts > 0.0)
        .collect();
    let (p0, p1) = span(levels.iter().map(|l| l.pressure), (0.0, 1.0));
    let (y0, y1) = span(
        levels
            .iter()
            .flat_map(|l| series.iter().map(move |(_, pick)| pick(l) * 1e3))
            .chain([0.0]),
        (-1.0, 1.0),
    );
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(p0..p1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("p [Pa]")
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    for (c, (name, pick)) in series.iter().enumerate() {
        let color = PALETTE[c % PALETTE.len()];
        let pts: Vec<(f64, f64)> = levels.iter().map(|l| (l.pressure, pick(l) * 1e3)).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(plot_err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        chart
            .draw_series(pts.iter().map(|pt| Circle::new(*pt, 3, color.filled())))
            .map_err(plot_err)?;
    }
    legend!(chart)
}

/// One setting of the speed-accuracy plot.
#[derive(Clone, Debug, PartialEq)]
pub struct TradePoint {
    /// Setting name, written next to its first marker.
    pub label: String,
    /// Cost (e.g. particle-steps).
    pub cost: f64,
    /// (quantity, relative error) pairs.
    pub errors: Vec<(String, f64)>,
}

/// Log-log scatter of relative error against cost for the speed-accuracy table: one series
/// per quantity, points labelled by setting.
pub fn write_trade_plot(
    path: &Path,
    title: &str,
    cost_label: &str,
    rows: &[TradePoint],
) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut quantities: Vec<String> = Vec::new();
    for row in rows {
        for (q, _) in &row.errors {
            if !quantities.contains(q) {
                quantities.push(q.clone());
            }
        }
    }
    let floor = 1e-4;
    let costs = rows.iter().map(|r| r.cost).filter(|c| *c > 0.0);
    let (c0, c1) = costs.fold((f64::INFINITY, 0.0f64), |(a, b), c| (a.min(c), b.max(c)));
    let (c0, c1) = if c0.is_finite() {
        (c0 / 1.5, c1 * 1.5)
    } else {
        (1.0, 10.0)
    };
    let e1 = rows
        .iter()
        .flat_map(|r| r.errors.iter().map(|(_, e)| *e))
        .filter(|e| e.is_finite())
        .fold(0.01f64, f64::max)
        * 6.0; // room for the legend above the points
    let png = render(|root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((c0..c1).log_scale(), (floor..e1).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(cost_label)
            .y_desc("relative error against the reference")
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style((FONT, 15))
            .draw()
            .map_err(plot_err)?;
        for (c, q) in quantities.iter().enumerate() {
            let color = PALETTE[c % PALETTE.len()];
            let pts: Vec<(f64, f64, String)> = rows
                .iter()
                .filter_map(|row| {
                    row.errors
                        .iter()
                        .find(|(k, _)| k == q)
                        .filter(|(_, e)| e.is_finite())
                        .map(|(_, e)| (row.cost, e.max(floor), row.label.clone()))
                })
                .collect();
            chart
                .draw_series(pts.iter().map(|(x, y, _)| {
                    TriangleMarker::new((*x, *y), 5 + (c as i32 % 2) * 2, color.filled())
                }))
                .map_err(plot_err)?
                .label(q.as_str())
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 5, color.filled()));
            if c == 0 {
                chart
                    .draw_series(pts.iter().map(|(x, y, name)| {
                        Text::new(name.clone(), (*x, *y * 1.25), (FONT, 13).into_font())
                    }))
                    .map_err(plot_err)?;
            }
        }
        legend!(chart)
    })?;
    crate::output::write_atomic(path, png).with_context(|| format!("writing {}", path.display()))
}
