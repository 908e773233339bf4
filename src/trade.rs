//! The speed-accuracy trade: runs a ladder of settings (a preset plus overrides) for one
//! kc, each as its own `shearband run` process (so that its wall time and peak memory are
//! its own), and tabulates cost against the error of the paper's observables relative to
//! the most accurate setting and to the paper's Table I.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use crate::figures::TradePoint;
use crate::measure::analysis::Results;
use crate::params::Params;

/// One rung of the ladder: a preset and `section.key=value` overrides, written
/// `PRESET[:key=value[:key=value...]]`, e.g. `teaching:time.dt_fraction=100`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub spec: String,
    pub preset: String,
    pub overrides: Vec<String>,
}

impl Setting {
    pub fn parse(spec: &str) -> anyhow::Result<Self> {
        let mut parts = spec.split(':').map(str::trim);
        let preset = parts.next().unwrap_or_default().to_string();
        if preset.is_empty() {
            bail!("setting {spec:?}: expected PRESET[:section.key=value...]");
        }
        let overrides: Vec<String> = parts.map(str::to_string).collect();
        if let Some(bad) = overrides.iter().find(|o| !o.contains('=')) {
            bail!("setting {spec:?}: override {bad:?} is not section.key=value");
        }
        Ok(Self {
            spec: spec.to_string(),
            preset,
            overrides,
        })
    }

    /// A file-name-safe label: `teaching:time.dt_fraction=100` → `teaching_dt_fraction-100`.
    pub fn slug(&self) -> String {
        let mut s = self.preset.rsplit('/').next().unwrap_or("").to_string();
        s = s.trim_end_matches(".toml").to_string();
        for o in &self.overrides {
            let (k, v) = o.split_once('=').unwrap_or((o, ""));
            let k = k.rsplit('.').next().unwrap_or(k);
            s += &format!("_{k}-{v}");
        }
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }

    /// The parameters this setting runs with (validated), for a given kc.
    pub fn params(&self, kc: f64) -> anyhow::Result<Params> {
        let mut p = Params::load_with(&self.preset, &self.overrides)?;
        p.material.kc = kc;
        p.validate()?;
        Ok(p)
    }
}

/// What `shearband run` writes to `run.json` beside its results: the cost of the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunCost {
    pub preset: String,
    pub kc: f64,
    /// Rotation rate Ω [rev/s] and seed of the run.
    #[serde(default)]
    pub omega: f64,
    #[serde(default)]
    pub seed: u64,
    /// Inertial number in the band at the surface layer (see `Session::inertial_number`).
    #[serde(default)]
    pub inertial_number: Option<f64>,
    pub particles: usize,
    /// Steps since the start of the shear, a resumed run's earlier sittings included.
    pub steps: u64,
    /// Particle-steps and wall time of the last sitting (from its checkpoint, for a resumed
    /// run): their ratio is its speed.
    pub particle_steps: u64,
    pub simulated_time: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    /// Peak resident memory of the process \[bytes\] (Linux VmHWM), if known.
    pub peak_memory_bytes: Option<u64>,
}

/// Peak resident set size of this process \[bytes\], from /proc/self/status (Linux only).
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// One measured rung.
#[derive(Clone, Debug)]
pub struct Measured {
    pub setting: Setting,
    pub cost: RunCost,
    pub results: Results,
    /// The windows between the run's checkpoints, in time order, where it wrote them
    /// (`windows/`, [`crate::output::windows`]).
    pub windows: Vec<Results>,
}

/// Runs one setting with the `shearband` executable `exe` for `duration` simulated
/// seconds, results under `dir/<slug>/`; returns its cost and results.
pub fn run_setting(
    exe: &Path,
    setting: &Setting,
    kc: f64,
    duration: f64,
    dir: &Path,
) -> anyhow::Result<Measured> {
    let results_dir = dir.join(setting.slug());
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg("--preset")
        .arg(&setting.preset)
        .arg("--kc")
        .arg(kc.to_string())
        .arg("--duration")
        .arg(duration.to_string())
        .arg("--no-record")
        .arg("--results")
        .arg(&results_dir)
        // The caller chose to run this setting (again): the refusal before the first run in `cli/trade.rs`.
        .arg("--overwrite")
        .arg("--set")
        .arg(format!("name=trade-{}", setting.slug()));
    for o in &setting.overrides {
        cmd.arg("--set").arg(o);
    }
    let status = cmd
        .status()
        .with_context(|| format!("starting {}", exe.display()))?;
    if !status.success() {
        bail!("setting {} failed ({status})", setting.spec);
    }
    load_measured(setting, &results_dir)
}

/// [`run_setting`], or with `reuse` the finished run already under `dir/<slug>/`.
pub fn run_or_reuse(
    exe: &Path,
    setting: &Setting,
    kc: f64,
    duration: f64,
    dir: &Path,
    reuse: bool,
) -> anyhow::Result<Measured> {
    let results_dir = dir.join(setting.slug());
    if reuse && results_dir.join("run.json").is_file() {
        eprintln!("re-using {}", results_dir.display());
        return load_measured(setting, &results_dir);
    }
    eprintln!(
        "running {} at kc = {kc} N/m for {duration:.2} s of shear",
        setting.spec
    );
    run_setting(exe, setting, kc, duration, dir)
}

/// The command line this process was started with, for the tables' "Command:" line.
pub fn command_line() -> String {
    std::env::args()
        .skip(1)
        .fold(String::from("shearband"), |acc, x| acc + " " + &x)
}

/// Reads back a finished setting's `run.json` and `results.json`, the latter given what
/// the current schema adds where it holds what that takes ([`Results::upgrade`]).
pub fn load_measured(setting: &Setting, results_dir: &Path) -> anyhow::Result<Measured> {
    let read = |name: &str| -> anyhow::Result<String> {
        let p = results_dir.join(name);
        std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
    };
    let cost = serde_json::from_str(&read("run.json")?).context("run.json")?;
    if !results_dir.join("results.json").is_file() {
        bail!(
            "setting {} ran but measured nothing (no snapshot in its averaging window: \
             run it longer)",
            setting.spec
        );
    }
    let results = Results::load(&results_dir.join("results.json"))?;
    Ok(Measured {
        setting: setting.clone(),
        cost,
        results,
        windows: load_windows(&results_dir.join(crate::output::windows::WINDOWS)),
    })
}

/// The results of each window in `dir` (none if it does not exist), in time order; one
/// that cannot be read is a warning, since the run's own results stand without it.
fn load_windows(dir: &Path) -> Vec<Results> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut windows = Vec::new();
    for path in entries.filter_map(|e| e.ok().map(|e| e.path().join("results.json"))) {
        if !path.is_file() {
            continue;
        }
        match Results::load(&path) {
            Ok(r) => windows.push(r),
            Err(e) => eprintln!("warning: {e:#}: window left out"),
        }
    }
    windows.sort_by(|a, b| a.window.0.total_cmp(&b.window.0));
    windows
}

/// The observables compared, with how each error is formed.
pub const OBSERVABLES: [&str; 6] = ["Rs-Rc top", "W top", "Bo", "<f> bottom", "alpha", "f0"];

/// Values of [`OBSERVABLES`] of one run (SI; None where a fit failed), with ⟨f⟩ near the
/// bottom brought to the particle size `diameter` \[m\]: at a fixed filling height the
/// contact forces grow as d² (a contact carries the weight of a column of cross-section
/// ~d²), which is how scaled presets compare with the paper (and Bo is unchanged).
pub fn observables(r: &Results, diameter: f64) -> [Option<f64>; 6] {
    let size = if r.mean_diameter > 0.0 && diameter > 0.0 {
        (diameter / r.mean_diameter).powi(2)
    } else {
        1.0
    };
    [
        r.rs_minus_rc_top,
        r.top.map(|t| t.width),
        Some(r.bond_number),
        Some(r.mean_force_bottom * size),
        r.alpha_middle.map(|a| a.0),
        r.f0_middle.map(|f| f.0),
    ]
}

/// Errors of `run` against `reference`, one per observable: relative |Δx|/|x_ref|, except
/// for Rs − Rc, whose reference can be near zero: its error is |Δ(Rs − Rc)| in units of
/// the reference's band width W. Forces are compared at the reference's particle size
/// ([`observables`]). None where either value is missing (or x_ref = 0).
pub fn errors(run: &Results, reference: &Results) -> [Option<f64>; 6] {
    let d = reference.mean_diameter;
    let a = observables(run, d);
    let b = observables(reference, d);
    let width = reference.top.map(|t| t.width);
    let mut out = [None; 6];
    for k in 0..6 {
        out[k] = match (a[k], b[k]) {
            (Some(x), Some(y)) if k == 0 => width.filter(|w| *w > 0.0).map(|w| (x - y).abs() / w),
            (Some(x), Some(y)) if y != 0.0 => Some((x - y).abs() / y.abs()),
            _ => None,
        };
    }
    out
}

/// A row of the paper's Table I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperRow {
    pub bond_number: f64,
    /// A1 and A2 of eq. (5).
    pub a1: Option<f64>,
    pub a2: Option<f64>,
    /// Filling height H \[m\].
    pub height: Option<f64>,
    pub beta: Option<f64>,
    /// W_top of eq. (7) \[m\].
    pub w_top: Option<f64>,
    pub gamma: Option<f64>,
}

/// The paper's nine kc values [N/m]: the eight of Table I and [`FIG4_KC`] of Fig. 4;
/// [`table_one`] has a row for each.
pub const TABLE_ONE_KC: [f64; 9] = [0.0, 5.0, 10.0, 25.0, 33.0, 50.0, 75.0, 100.0, 200.0];

/// The one kc of [`TABLE_ONE_KC`] that Table I has no row for [N/m]: the paper's Fig. 4
/// (Bo = 4.86).
pub const FIG4_KC: f64 = 200.0;

/// The paper's Table I row for a kc (N/m). [`FIG4_KC`] is not in Table I: its Bo is that
/// of Fig. 4, and its A1 = 0.6 and A2 = 0.4 are the amplitudes the text gives for it
/// (section III A, with eq. 5).
pub fn table_one(kc: f64) -> Option<PaperRow> {
    // kc, Bo, A1, A2, H, β, W_top, γ
    const ROWS: [[f64; 8]; 8] = [
        [0.0, 0.0, 0.50, 0.500, 0.0365, 2.52, 0.0117, 0.507],
        [5.0, 0.17, 0.50, 0.499, 0.0365, 2.52, 0.0118, 0.523],
        [10.0, 0.33, 0.49, 0.500, 0.0365, 2.512, 0.0118, 0.555],
        [25.0, 0.81, 0.49, 0.500, 0.0361, 2.494, 0.0119, 0.583],
        [33.0, 1.05, 0.49, 0.501, 0.0359, 2.510, 0.0120, 0.582],
        [50.0, 1.50, 0.49, 0.501, 0.0364, 2.453, 0.0126, 0.613],
        [75.0, 2.22, 0.49, 0.501, 0.0368, 2.367, 0.0138, 0.667],
        [100.0, 2.85, 0.49, 0.502, 0.0369, 2.259, 0.0160, 0.713],
    ];
    if (kc - FIG4_KC).abs() < 1e-9 {
        return Some(PaperRow {
            bond_number: 4.86,
            a1: Some(0.6),
            a2: Some(0.4),
            height: None,
            beta: None,
            w_top: None,
            gamma: None,
        });
    }
    ROWS.iter()
        .find(|r| (r[0] - kc).abs() < 1e-9)
        .map(|r| PaperRow {
            bond_number: r[1],
            a1: Some(r[2]),
            a2: Some(r[3]),
            height: Some(r[4]),
            beta: Some(r[5]),
            w_top: Some(r[6]),
            gamma: Some(r[7]),
        })
}

/// Index of the most accurate setting: the one named `reference`, else the costliest in
/// particle-steps per simulated second (finest time step, smallest particles).
pub fn reference_index(rows: &[Measured], reference: Option<&str>) -> anyhow::Result<usize> {
    if let Some(name) = reference {
        return rows
            .iter()
            .position(|m| m.setting.spec == name)
            .with_context(|| format!("--reference {name:?} is not among the settings run"));
    }
    let rate = |m: &Measured| m.cost.particle_steps as f64 / m.cost.simulated_time.max(1e-12);
    rows.iter()
        .enumerate()
        .max_by(|a, b| rate(a.1).total_cmp(&rate(b.1)))
        .map(|(i, _)| i)
        .context("no setting was run")
}

fn cell(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or("n/a".into(), |v| format!("{:.*}", digits, v * scale))
}

fn pct(e: Option<f64>) -> String {
    e.map_or("n/a".into(), |e| format!("{:.1} %", 100.0 * e))
}

/// The trade table in Markdown: cost columns, the observables with their error against
/// the reference, and the paper's Table I values for the kc.
pub fn markdown(rows: &[Measured], reference: usize, kc: f64, command: &str) -> String {
    let r = &rows[reference];
    let mut s = format!(
        "### kc = {kc} N/m\n\nCommand: `{command}`\n\nReference (most accurate run): `{}`. \
         Errors are relative to it; for Rs − Rc the error is |Δ(Rs − Rc)| in units of the \
         reference's W at the top. ⟨f⟩ of larger particles is scaled by (⟨d⟩_ref/⟨d⟩)² (forces \
         at a given depth grow as d²), so that it compares with the reference's.\n\n",
        r.setting.spec
    );
    s += &format!(
        "| setting | particles | particle-steps | wall [s] | peak memory [MB] | Rs − Rc top [mm] | W top [mm] | Bo | ⟨f⟩ bottom at ⟨d⟩ = {:.1} mm [mN] | α | f0 |\n",
        r.results.mean_diameter * 1e3
    );
    s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for m in rows {
        let v = observables(&m.results, r.results.mean_diameter);
        let e = errors(&m.results, &r.results);
        let both = |k: usize, scale: f64, digits: usize| {
            format!("{} ({})", cell(v[k], scale, digits), pct(e[k]))
        };
        s += &format!(
            "| `{}` | {} | {:.2e} | {:.0} | {} | {} | {} | {} | {} | {} | {} |\n",
            m.setting.spec,
            m.cost.particles,
            m.cost.particle_steps as f64,
            m.cost.wall_seconds,
            m.cost
                .peak_memory_bytes
                .map_or("n/a".into(), |b| format!("{:.0}", b as f64 / 1e6)),
            both(0, 1e3, 2),
            both(1, 1e3, 2),
            both(2, 1.0, 3),
            both(3, 1e3, 3),
            both(4, 1.0, 2),
            both(5, 1.0, 2),
        );
    }
    if let Some(PaperRow {
        bond_number: bo,
        beta,
        w_top,
        gamma,
        ..
    }) = table_one(kc)
    {
        s += &format!(
            "\nPaper (Table I) for kc = {kc}: Bo = {bo}, β = {}, W_top (eq. 7) = {} mm, γ = {}. \
             This tool's eq. (6)/(7) fits of the same runs (β printed and Fenistein-consistent, \
             α and f0 per level over the middle of the band, mean ± sd):\n\n\
             | setting | inertial number | H [mm] | Bo | β printed | β consistent | W_top (eq. 7) [mm] | γ | α | f0 |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
            cell(beta, 1.0, 3),
            cell(w_top, 1e3, 1),
            cell(gamma, 1.0, 3)
        );
        for m in rows {
            let res = &m.results;
            s += &format!(
                "| `{}` | {} | {:.2} | {:.2} ({}) | {} | {} | {} | {} | {} | {} |\n",
                m.setting.spec,
                m.cost
                    .inertial_number
                    .map_or("n/a".into(), |i| format!("{i:.1e}")),
                res.fill_height * 1e3,
                res.bond_number,
                if bo > 0.0 {
                    format!("{:+.0} %", 100.0 * (res.bond_number - bo) / bo)
                } else {
                    "n/a".into()
                },
                crate::measure::analysis::format_pm(res.beta_printed, 1.0),
                crate::measure::analysis::format_pm(res.beta_consistent, 1.0),
                crate::measure::analysis::format_pm(res.ries_width_top, 1e3),
                crate::measure::analysis::format_pm(res.ries_gamma, 1.0),
                crate::measure::analysis::format_pm(res.alpha_middle, 1.0),
                crate::measure::analysis::format_pm(res.f0_middle, 1.0),
            );
        }
    }
    s
}

/// Points for [`crate::figures::write_trade_plot`]: cost = particle-steps, one error per
/// observable (the reference itself is left out: its error is zero by definition).
pub fn plot_rows(rows: &[Measured], reference: usize) -> Vec<TradePoint> {
    let r = &rows[reference];
    rows.iter()
        .enumerate()
        .filter(|(i, _)| *i != reference)
        .map(|(_, m)| {
            let e = errors(&m.results, &r.results);
            TradePoint {
                label: m.setting.slug(),
                cost: m.cost.particle_steps as f64,
                errors: OBSERVABLES
                    .iter()
                    .zip(e)
                    .filter_map(|(q, e)| e.map(|e| (q.to_string(), e)))
                    .collect(),
            }
        })
        .collect()
}

/// Where a trade for `kc` keeps its runs: `dir/kc<kc>/`.
pub fn runs_dir(dir: &Path, kc: f64) -> PathBuf {
    dir.join(format!("kc{kc}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_one_kc_has_its_row() {
        for kc in TABLE_ONE_KC {
            assert!(table_one(kc).is_some(), "kc = {kc}");
        }
    }

    #[test]
    fn settings_parse_and_slug() {
        let s = Setting::parse("teaching:time.dt_fraction=100:drive.omega=0.02").unwrap();
        assert_eq!(s.preset, "teaching");
        assert_eq!(s.overrides, ["time.dt_fraction=100", "drive.omega=0.02"]);
        assert_eq!(s.slug(), "teaching_dt_fraction-100_omega-0.02");
        assert!(Setting::parse("teaching:dt").is_err());
        assert!(Setting::parse("").is_err());
    }

    #[test]
    fn errors_are_relative_and_the_position_is_in_band_widths() {
        use crate::measure::analysis::BandAtHeight;
        let band = |width| BandAtHeight {
            z: 0.03,
            a1: 0.5,
            a2: 0.5,
            rc: 0.08,
            rc_error: 0.0,
            width,
            width_error: 0.0,
        };
        let reference = Results {
            rs_minus_rc_top: Some(0.002),
            top: Some(band(0.010)),
            bond_number: 1.5,
            mean_force_bottom: 2e-3,
            ..Results::default()
        };
        let run = Results {
            rs_minus_rc_top: Some(0.004),
            top: Some(band(0.011)),
            bond_number: 1.65,
            mean_force_bottom: 1.8e-3,
            ..Results::default()
        };
        let e = errors(&run, &reference);
        let close = |v: Option<f64>, x: f64| (v.unwrap() - x).abs() < 1e-12;
        assert!(close(e[0], 0.2), "{e:?}"); // 2 mm off in a 10 mm wide band
        assert!(
            close(e[1], 0.1) && close(e[2], 0.1) && close(e[3], 0.1),
            "{e:?}"
        );
        assert_eq!((e[4], e[5]), (None, None)); // no tail fits
        // Bo = 0 (kc = 0) has no relative error.
        let zero = Results {
            bond_number: 0.0,
            ..reference.clone()
        };
        assert_eq!(errors(&zero, &zero)[2], None);
    }

    #[test]
    fn table_one_has_the_papers_rows() {
        assert_eq!(table_one(100.0).unwrap().bond_number, 2.85);
        assert_eq!(table_one(100.0).unwrap().beta, Some(2.259));
        assert_eq!(table_one(200.0).unwrap().bond_number, 4.86);
        assert_eq!(table_one(200.0).unwrap().a1, Some(0.6));
        assert_eq!(table_one(200.0).unwrap().beta, None);
        assert!(table_one(7.0).is_none());
    }
}
