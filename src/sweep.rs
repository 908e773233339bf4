//! A kc sweep (the paper's Table I and Fig. 6): one setting run for several kc, each as its
//! own `shearband run` process, tabulated against Table I.

use crate::figures::SweepPoint;
use crate::measure::analysis::format_pm;
use crate::trade::{Measured, table_one};

/// The paper's kc values [N/m] (Table I).
pub const PAPER_KC: [f64; 9] = [0.0, 5.0, 10.0, 25.0, 33.0, 50.0, 75.0, 100.0, 200.0];

fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{:.*}", digits, v * scale))
}

/// The sweep table: per kc, this tool's Bo, band at the top, eq. (6)-(7) fits, PDF tail and
/// anisotropy, each next to Table I where the paper gives it.
pub fn markdown(rows: &[(f64, Measured)], command: &str) -> String {
    let mut s = format!(
        "Command: `{command}`\n\n\
         | kc [N/m] | Bo (Table I) | Bo | Rs − Rc top [mm] | W top [mm] | β (Table I) | β | \
         W_top eq. 7 (Table I) [mm] | W_top [mm] | γ (Table I) | γ | α | f0 | \
         f'_com / f'_ten / f'_neu, deepest level [mN] | attractive fraction | wall [s] |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for (kc, m) in rows {
        let r = &m.results;
        let paper = table_one(*kc);
        let deepest = r.band_levels.iter().find(|l| l.contacts > 0.0);
        let prime = deepest.map_or("–".into(), |l| {
            format!(
                "{:+.2} / {:+.2} / {:+.2}",
                l.f_prime_compressive * 1e3,
                l.f_prime_tensile * 1e3,
                l.f_prime_neutral * 1e3
            )
        });
        let attractive = deepest.map_or("–".into(), |l| format!("{:.2}", l.negative_fraction));
        s += &format!(
            "| {kc} | {} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {prime} | {attractive} | {:.0} |\n",
            opt(paper.map(|p| p.bond_number), 1.0, 2),
            r.bond_number,
            opt(r.rs_minus_rc_top, 1e3, 2),
            r.top_width_mm(),
            opt(paper.and_then(|p| p.beta), 1.0, 3),
            format_pm(r.beta, 1.0),
            opt(paper.and_then(|p| p.w_top), 1e3, 1),
            format_pm(r.ries_width_top, 1e3),
            opt(paper.and_then(|p| p.gamma), 1.0, 3),
            format_pm(r.ries_gamma, 1.0),
            format_pm(r.band_pdfs.alpha, 1.0),
            format_pm(r.band_pdfs.f0, 1.0),
            m.cost.wall_seconds,
        );
    }
    s
}

/// Points of the Fig. 6 plot: Bo, position and width at the top in mean diameters.
pub fn plot_points(rows: &[(f64, Measured)]) -> Vec<SweepPoint> {
    rows.iter()
        .map(|(kc, m)| {
            let r = &m.results;
            let d = r.mean_diameter.max(f64::MIN_POSITIVE);
            SweepPoint {
                paper_bond_number: table_one(*kc).map(|p| p.bond_number),
                bond_number: r.bond_number,
                position: r.rs_minus_rc_top.map(|x| x / d),
                width: r.top.map(|t| (t.width / d, t.width_error / d)),
            }
        })
        .collect()
}
