//! The validation report's comparison of settings (`shearband collect --table1`): at each
//! kc (and Ω) that more than one setting has run, every setting's observables beside those
//! of the first setting collected there, with the difference. It answers what the plans
//! ask of a setting: what the quarter ring changes against the 30° wedge (`paper` against
//! `standard`), what the paper's sparse wall roughness changes against the complete layer.

use crate::figures::KcRuns;
use crate::measure::analysis::{Estimate, Results};
use crate::sweep::{Group, over_seeds, pm};

/// One compared observable: its header, the factor to the unit in the header, and digits.
struct Column {
    name: &'static str,
    scale: f64,
    digits: usize,
    pick: fn(&Results) -> Option<Estimate>,
}

/// The observables the goals judge, plus eq. (4)'s ⟨f⟩ (Bo is 0 without cohesion) and
/// eq. (9)'s α and f0 over the middle levels both ways.
const COLUMNS: [Column; 12] = [
    column("Bo", 1.0, 3, |r| floor_apart(r, r.bond_number)),
    column("⟨f⟩ bottom [mN]", 1e3, 3, |r| {
        floor_apart(r, r.mean_force_bottom)
    }),
    column("H [mm]", 1e3, 2, |r| Some((r.fill_height, 0.0))),
    column("β consistent", 1.0, 2, |r| r.beta_consistent),
    column("β printed", 1.0, 2, |r| r.beta_printed),
    column(
        "Rs − Rc top [mm]",
        1e3,
        2,
        Results::rs_minus_rc_top_estimate,
    ),
    column("W_top [mm]", 1e3, 2, |r| r.width_top_table_one),
    column("γ", 1.0, 2, |r| r.ries_gamma),
    column("α middle", 1.0, 2, |r| r.alpha_middle),
    column("f0 middle", 1.0, 2, |r| r.f0_middle),
    column("α middle, amplitude 1", 1.0, 2, |r| r.alpha_middle_unit),
    column("f0 middle, amplitude 1", 1.0, 2, |r| r.f0_middle_unit),
];

impl Column {
    /// `v` (SI) in the header's unit, rounded as printed.
    fn printed(&self, v: f64) -> f64 {
        let shown = format!("{:.*}", self.digits, v * self.scale);
        shown.parse::<f64>().unwrap_or(v * self.scale)
    }
}

/// A [`Column`] on one line, so that the table above reads as one.
const fn column(
    name: &'static str,
    scale: f64,
    digits: usize,
    pick: fn(&Results) -> Option<Estimate>,
) -> Column {
    Column {
        name,
        scale,
        digits,
        pick,
    }
}

/// A kc (and Ω) that more than one setting has run: those settings' names and groups, in
/// the order they were collected.
pub struct Shared<'a> {
    pub kc: f64,
    pub omega: Option<f64>,
    pub settings: Vec<(&'a str, &'a Group)>,
}

impl Shared<'_> {
    /// The stem of its figures: `compare-kc<kc>` (with `-omega<Ω>` where the plans vary Ω).
    pub fn stem(&self) -> String {
        match self.omega {
            Some(w) => format!("compare-kc{}-omega{w}", self.kc),
            None => format!("compare-kc{}", self.kc),
        }
    }

    /// The settings as the figures' legend, one colour each.
    pub fn legend(&self) -> Vec<KcRuns<'_>> {
        self.settings
            .iter()
            .map(|(name, g)| KcRuns {
                label: (*name).to_string(),
                runs: g.runs.iter().map(|m| &m.results).collect(),
            })
            .collect()
    }
}

/// The kc (and Ω) that more than one of `settings` (names with their groups, in the order
/// collected) has run, by kc.
pub fn shared(settings: &[(String, Vec<Group>)]) -> Vec<Shared<'_>> {
    let mut points: Vec<Shared> = Vec::new();
    for (name, groups) in settings {
        for g in groups {
            match points
                .iter_mut()
                .find(|p| p.kc == g.kc && p.omega == g.omega)
            {
                Some(p) => p.settings.push((name, g)),
                None => points.push(Shared {
                    kc: g.kc,
                    omega: g.omega,
                    settings: vec![(name, g)],
                }),
            }
        }
    }
    points.retain(|p| p.settings.len() > 1);
    let omega = |p: &Shared| p.omega.unwrap_or(f64::NEG_INFINITY);
    points.sort_by(|a, b| a.kc.total_cmp(&b.kc).then(omega(a).total_cmp(&omega(b))));
    points
}

/// The section, or nothing where no kc has more than one setting; `figures` (paths
/// relative to the report) are shown under it.
pub fn markdown(points: &[Shared], figures: &[String]) -> String {
    if points.is_empty() {
        return String::new();
    }
    let several_omega = points.iter().any(|p| p.omega.is_some());
    let mut s = String::from(
        "\n## Settings side by side\n\n\
         At each kc (and Ω) that more than one setting has run, each setting's values \
         (mean ± standard deviation over the seeds; one seed: ± the fit error) and, for \
         each setting after the first collected there, its difference from the first's in \
         brackets, taken between the values as printed (none where the first lacks the \
         value). A difference counts only where it exceeds the spread between seeds, which \
         a single seed's fit error understates; that spread is the first setting's ± where \
         it has two or more seeds, and each setting's Has the band settled? shows how far a \
         single run wanders between its windows. Rs − Rc at the top is in mm; α and f0 \
         middle are eq. (9)'s over the middle pressure levels, with its amplitude free and \
         fixed at 1. A value that only some of a setting's seeds have is marked (k of n \
         seeds).",
    );
    let runs = || {
        points
            .iter()
            .flat_map(|p| &p.settings)
            .flat_map(|(_, g)| &g.runs)
    };
    if runs().any(|m| m.results.counts_floor_in_bottom_force()) {
        s += " Bo and ⟨f⟩ bottom leave out results of schema 2, which counted the glued \
              floor's contacts in ⟨f⟩ (docs/validation.md, Bond numbers).";
    }
    s += "\n\n";
    let omega_header = if several_omega { " Ω [rev/s] |" } else { "" };
    s += &format!("| kc [N/m] |{omega_header} setting | seeds | particles |");
    for c in &COLUMNS {
        s += &format!(" {} |", c.name);
    }
    s += &format!(
        "\n|---|{}---|---|---|{}\n",
        if several_omega { "---|" } else { "" },
        "---|".repeat(COLUMNS.len())
    );
    for p in points {
        let (_, first) = p.settings[0];
        for (i, (name, g)) in p.settings.iter().enumerate() {
            let mut particles: Vec<usize> = g.runs.iter().map(|m| m.cost.particles).collect();
            particles.sort_unstable();
            particles.dedup();
            let particles: Vec<String> = particles.iter().map(usize::to_string).collect();
            s += &format!("| {} |", p.kc);
            if several_omega {
                s += &format!(" {} |", p.omega.map_or("–".into(), |w| w.to_string()));
            }
            s += &format!(" `{name}` | {} | {} |", g.runs.len(), particles.join(", "));
            for c in &COLUMNS {
                s += &format!(" {} |", cell(g, (i > 0).then_some(first), c));
            }
            s += "\n";
        }
    }
    s += &against_windows(points);
    if !figures.is_empty() {
        s += "\nThe band's position and width against z/H (Fig. 7) and the statistics per \
              pressure level (Figs. 10-13), one colour per setting:\n\n";
        for f in figures {
            s += &format!("![{f}]({f})\n\n");
        }
    }
    s
}

/// One cell: mean ± spread over the runs that have the value, "(k of n seeds)" where not
/// all have it, and after the first setting the difference from the first's in brackets,
/// taken between the values as printed so that a reader's subtraction gives it.
fn cell(g: &Group, first: Option<&Group>, c: &Column) -> String {
    let value = over_seeds(&g.runs, c.pick);
    let mut s = pm(value, c.scale, c.digits) + &partial(g, c);
    let first = first.and_then(|f| over_seeds(&f.runs, c.pick));
    if let (Some((x, _)), Some((x0, _))) = (value, first) {
        let delta = c.printed(x) - c.printed(x0);
        // Equal printed values differ by +0, never -0.
        let delta = if delta == 0.0 { 0.0 } else { delta };
        s += &format!(" ({delta:+.*})", c.digits);
    }
    s
}

/// " (k of n seeds)" where only k of the group's n runs have the column's value, else "".
fn partial(g: &Group, c: &Column) -> String {
    let have = g
        .runs
        .iter()
        .filter(|m| (c.pick)(&m.results).is_some())
        .count();
    if have > 0 && have < g.runs.len() {
        format!(" ({have} of {} seeds)", g.runs.len())
    } else {
        String::new()
    }
}

/// Each later setting's values against the span of the first setting's runs and their
/// windows: how far one run of the first wanders while its band should stay put. The runs'
/// own averages belong to the span because a fit to a longer average can lie beyond all
/// its pieces' fits (eq. (9)'s tail is better sampled). A value outside the span counts as
/// the setting's effect; one inside is not resolved by one run. Values are compared as
/// printed. Empty where no first setting has windows.
fn against_windows(points: &[Shared]) -> String {
    let mut lines = String::new();
    for p in points {
        let (first_name, first) = p.settings[0];
        let windows = first.runs.iter().map(|m| m.windows.len()).sum::<usize>();
        if windows == 0 {
            continue;
        }
        let span_of: Vec<&Results> = first
            .runs
            .iter()
            .flat_map(|m| std::iter::once(&m.results).chain(&m.windows))
            .collect();
        for (name, g) in &p.settings[1..] {
            let (mut outside, mut within) = (Vec::new(), Vec::new());
            for c in &COLUMNS {
                let picked = span_of
                    .iter()
                    .filter_map(|w| (c.pick)(w).map(|e| c.printed(e.0)))
                    .filter(|v| v.is_finite());
                let Some((lo, hi)) = picked.fold(None, |span: Option<(f64, f64)>, v| {
                    Some(span.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
                }) else {
                    continue;
                };
                let Some((x, _)) = over_seeds(&g.runs, c.pick).filter(|e| e.0.is_finite()) else {
                    continue;
                };
                let x = c.printed(x);
                let d = c.digits;
                let text = format!("{} {x:.d$}{} ({lo:.d$}–{hi:.d$}", c.name, partial(g, c));
                let beyond = if x < lo { x - lo } else { (x - hi).max(0.0) };
                if beyond != 0.0 {
                    outside.push(format!("{text}, {beyond:+.d$} beyond)"));
                } else {
                    within.push(text + ")");
                }
            }
            let list = |v: &[String]| {
                if v.is_empty() {
                    "none".to_string()
                } else {
                    v.join(", ")
                }
            };
            let count = |n: usize, what: &str| match n {
                1 => format!("1 {what}"),
                n => format!("{n} {what}s"),
            };
            lines += &format!(
                "- kc = {}{}, `{name}` against `{first_name}`'s {} and {}: outside their \
                 span, {}; within it, {}\n",
                p.kc,
                p.omega
                    .map_or(String::new(), |w| format!(", Ω = {w} rev/s")),
                count(first.runs.len(), "run"),
                count(windows, "window"),
                list(&outside),
                list(&within),
            );
        }
    }
    if lines.is_empty() {
        return lines;
    }
    "\nAgainst the first setting's runs and windows (the runs' averaging windows cut at \
     their checkpoints, as in Has the band settled?): each value of the table, then in \
     brackets the span of the first setting's runs and their windows over all its seeds (Bo \
     and ⟨f⟩ bottom without results of schema 2), and how far beyond it the value lies. A \
     value outside the span counts as the setting's effect; one inside is not resolved by \
     one run.\n\n"
        .to_string()
        + &lines
}

/// Eq. (4)'s ⟨f⟩ or Bo, which results of schema 2 took with the glued floor's contacts.
fn floor_apart(r: &Results, v: f64) -> Option<Estimate> {
    (!r.counts_floor_in_bottom_force()).then_some((v, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trade::{Measured, RunCost, Setting};

    /// One run per β printed, with H and ⟨f⟩ at the bottom, of results schema 5.
    fn group(kc: f64, betas: &[f64], height: f64, force: f64, particles: usize) -> Group {
        Group {
            kc,
            omega: None,
            runs: betas
                .iter()
                .map(|&b| Measured {
                    setting: Setting::parse("standard").unwrap(),
                    cost: RunCost {
                        particles,
                        ..Default::default()
                    },
                    results: Results {
                        schema_version: 5,
                        fill_height: height,
                        mean_force_bottom: force,
                        beta_printed: Some((b, 0.01)),
                        ..Default::default()
                    },
                    windows: Vec::new(),
                })
                .collect(),
        }
    }

    #[test]
    fn a_kc_of_several_settings_gives_each_setting_against_the_first() {
        let mut wedge = vec![
            group(0.0, &[2.8, 3.2], 0.0365, 1.6e-3, 12_007),
            group(100.0, &[2.4], 0.0365, 1.6e-3, 12_007),
        ];
        // A seed of results schema 2: its ⟨f⟩ at the bottom counted the floor.
        wedge[0].runs[1].results.schema_version = 2;
        // H 1 µm lower: printed alike, so the difference is +0, not -0.
        let ring = vec![group(0.0, &[2.6], 0.036499, 1.65e-3, 36_021)];
        let settings = [("standard".into(), wedge), ("paper".into(), ring)];
        let points = shared(&settings);
        assert_eq!(points.len(), 1, "kc = 100 has one setting");
        assert_eq!(points[0].stem(), "compare-kc0");
        let legend: Vec<String> = points[0].legend().into_iter().map(|k| k.label).collect();
        assert_eq!(legend, ["standard", "paper"]);
        let s = markdown(&points, &["compare-kc0-band.png".into()]);
        assert!(
            s.contains("![compare-kc0-band.png](compare-kc0-band.png)"),
            "{s}"
        );
        assert!(s.contains("leave out results of schema 2"), "{s}");
        let rows: Vec<&str> = s.lines().filter(|l| l.starts_with("| 0 |")).collect();
        assert_eq!(rows.len(), 2, "{s}");
        // The first: mean ± sd over its two seeds, ⟨f⟩ of the one of schema 5 only.
        assert!(rows[0].contains("`standard` | 2 | 12007 |"), "{}", rows[0]);
        assert!(rows[0].contains(" 3.00 ± 0.28 |"), "{}", rows[0]);
        assert!(rows[0].contains(" 1.600 (1 of 2 seeds) |"), "{}", rows[0]);
        assert!(rows[0].contains(" 36.50 |"), "{}", rows[0]);
        // The other: its value with its own ± and its difference from the first's.
        assert!(rows[1].contains("`paper` | 1 | 36021 |"), "{}", rows[1]);
        assert!(rows[1].contains(" 2.60 ± 0.01 (-0.40) |"), "{}", rows[1]);
        assert!(rows[1].contains(" 1.650 (+0.050) |"), "{}", rows[1]);
        assert!(rows[1].contains(" 36.50 (+0.00) |"), "{}", rows[1]);
        // α, which no run has: –.
        assert!(rows[1].ends_with(" – | – | – | – |"), "{}", rows[1]);
    }

    #[test]
    fn a_later_setting_is_judged_against_the_span_of_the_first_settings_runs_and_windows() {
        let window = |beta: f64, height: f64| Results {
            schema_version: 5,
            fill_height: height,
            mean_force_bottom: 1.6e-3,
            beta_printed: Some((beta, 0.01)),
            ..Default::default()
        };
        let mut wedge = group(0.0, &[2.9, 3.3], 0.0365, 1.6e-3, 12_007);
        wedge.runs[0].windows = vec![window(2.8, 0.0365), window(3.0, 0.0365)];
        wedge.runs[1].windows = vec![window(3.2, 0.0366), window(3.4, 0.0366)];
        let ring = group(0.0, &[3.6], 0.03655, 1.65e-3, 36_021);
        let settings = [
            ("standard".into(), vec![wedge.clone()]),
            ("paper".into(), vec![ring.clone()]),
        ];
        let s = markdown(&shared(&settings), &[]);
        let line = s
            .lines()
            .find(|l| l.starts_with("- kc = 0, `paper`"))
            .unwrap_or_else(|| panic!("{s}"));
        // β printed beyond the windows' 2.80-3.40, ⟨f⟩ off an edge they all share; H
        // inside; the observables no window has are left out.
        assert_eq!(
            line,
            "- kc = 0, `paper` against `standard`'s 2 runs and 4 windows: outside their \
             span, ⟨f⟩ bottom [mN] 1.650 (1.600–1.600, +0.050 beyond), β printed 3.60 \
             (2.80–3.40, +0.20 beyond); within it, Bo 0.000 (0.000–0.000), H [mm] 36.55 \
             (36.50–36.60)"
        );
        // A run's own average widens the span beyond its windows'.
        wedge.runs[0].results.beta_printed = Some((3.7, 0.01));
        let settings = [
            ("standard".into(), vec![wedge.clone()]),
            ("paper".into(), vec![ring]),
        ];
        let s = markdown(&shared(&settings), &[]);
        assert!(s.contains("within it, Bo 0.000 (0.000–0.000), H [mm] 36.55 (36.50–36.60), β printed 3.60 (2.80–3.70)"), "{s}");
        // A value that only some of the later setting's seeds have is marked so.
        let mut rings = group(0.0, &[3.6, 3.6], 0.03655, 1.65e-3, 36_021);
        rings.runs[1].results.beta_printed = None;
        let settings = [
            ("standard".into(), vec![wedge.clone()]),
            ("paper".into(), vec![rings]),
        ];
        let s = markdown(&shared(&settings), &[]);
        assert!(
            s.contains("β printed 3.60 (1 of 2 seeds) (2.80–3.70)"),
            "{s}"
        );
        // Without windows of the first setting, no judgement.
        let plain = [
            (
                "standard".into(),
                vec![group(0.0, &[2.9], 0.0365, 1.6e-3, 12_007)],
            ),
            (
                "paper".into(),
                vec![group(0.0, &[3.6], 0.0365, 1.6e-3, 36_021)],
            ),
        ];
        assert!(!markdown(&shared(&plain), &[]).contains("Against the first setting"));
    }

    #[test]
    fn shared_kc_are_in_order_and_settings_without_one_give_no_section() {
        let settings = [
            (
                "standard".into(),
                vec![group(50.0, &[2.7], 0.0365, 1.6e-3, 12_007)],
            ),
            (
                "sparse".into(),
                vec![
                    group(50.0, &[2.8], 0.0365, 1.6e-3, 12_007),
                    group(0.0, &[2.9], 0.0365, 1.6e-3, 12_007),
                ],
            ),
            (
                "paper".into(),
                vec![group(0.0, &[3.0], 0.0365, 1.6e-3, 36_021)],
            ),
        ];
        let kcs: Vec<(f64, Vec<&str>)> = shared(&settings)
            .iter()
            .map(|p| (p.kc, p.settings.iter().map(|(n, _)| *n).collect()))
            .collect();
        assert_eq!(
            kcs,
            [
                (0.0, vec!["sparse", "paper"]),
                (50.0, vec!["standard", "sparse"])
            ]
        );
        let apart = [
            (
                "standard".into(),
                vec![group(0.0, &[2.8], 0.0365, 1.6e-3, 12_007)],
            ),
            (
                "paper".into(),
                vec![group(100.0, &[2.4], 0.0365, 1.6e-3, 36_021)],
            ),
        ];
        assert!(shared(&apart).is_empty());
        assert_eq!(markdown(&[], &[]), "");
    }
}
