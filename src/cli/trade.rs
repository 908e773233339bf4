//! `shearband trade`: a ladder of settings for one kc, each run in its own process (or
//! re-used), then a table (Markdown) and a cost-error plot (PNG).

use std::path::PathBuf;

use anyhow::Context;
use shearband::trade::{Setting, command_line, markdown, plot_rows, reference_index, run_or_reuse};

#[derive(clap::Args)]
pub struct TradeArgs {
    /// Adhesion stiffness kc [N/m, paper units].
    #[arg(long, default_value_t = 50.0)]
    kc: f64,
    /// Settings, comma separated, each PRESET[:section.key=value...].
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "quick,teaching,teaching:time.dt_fraction=100,standard:drive.omega=0.05"
    )]
    settings: Vec<String>,
    /// Shear each setting for this many turns of the outer wall (duration = turns/Ω), so
    /// that settings with different Ω see the same strain.
    #[arg(long, default_value_t = 0.2, conflicts_with = "duration")]
    revolutions: f64,
    /// Shear each setting for this many simulated seconds instead.
    #[arg(long)]
    duration: Option<f64>,
    /// The setting the others are compared with (default: the costliest per simulated
    /// second, i.e. the finest time step and smallest particles).
    #[arg(long)]
    reference: Option<String>,
    /// Folder of the runs (one results folder per setting).
    #[arg(long, default_value = "recordings/trade")]
    out: PathBuf,
    /// Folder of the table and the plot (default: the runs folder).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Re-use finished runs found in the runs folder instead of running them again.
    #[arg(long)]
    reuse: bool,
    /// Run again the settings whose runs are already in the runs folder (without this or
    /// --reuse, finished runs are refused, not replaced).
    #[arg(long, conflicts_with = "reuse")]
    overwrite: bool,
    /// Print each setting's cost estimate and stop.
    #[arg(long)]
    dry_run: bool,
}

/// Plans, runs (or re-uses) each setting, then writes the table and the plot.
pub fn trade(a: TradeArgs) -> anyhow::Result<()> {
    let settings: Vec<Setting> = a
        .settings
        .iter()
        .map(|s| Setting::parse(s))
        .collect::<anyhow::Result<_>>()?;
    let durations = estimate(&a, &settings)?;
    if a.dry_run {
        return Ok(());
    }
    let runs = shearband::trade::runs_dir(&a.out, a.kc);
    // Runs that exist are refused before the first run, unless kept (--reuse) or run again
    // (--overwrite, passed on to the runs).
    if !a.reuse {
        let dirs: Vec<PathBuf> = settings.iter().map(|s| runs.join(s.slug())).collect();
        shearband::output::refuse_existing(
            dirs.iter().map(PathBuf::as_path),
            "--out (or --reuse to keep them)",
            a.overwrite,
        )?;
    }
    let exe = std::env::current_exe().context("locating the shearband executable")?;
    let mut rows = Vec::new();
    for (s, duration) in settings.iter().zip(durations) {
        rows.push(run_or_reuse(&exe, s, a.kc, duration, &runs, a.reuse)?);
    }
    let reference = reference_index(&rows, a.reference.as_deref())?;
    let table = markdown(&rows, reference, a.kc, &command_line());
    let report = a.report.unwrap_or(a.out);
    std::fs::create_dir_all(&report)?;
    let md = report.join(format!("trade-kc{}.md", a.kc));
    shearband::output::write_atomic(&md, &table)?;
    let png = report.join(format!("trade-kc{}.png", a.kc));
    shearband::figures::write_trade_plot(
        &png,
        &format!(
            "kc = {} N/m: error against {}",
            a.kc, rows[reference].setting.spec
        ),
        "cost [particle-steps]",
        &plot_rows(&rows, reference),
    )?;
    println!("{table}");
    println!("table: {}, plot: {}", md.display(), png.display());
    Ok(())
}

/// Each setting's duration, with its cost estimate printed.
fn estimate(a: &TradeArgs, settings: &[Setting]) -> anyhow::Result<Vec<f64>> {
    let mut durations = Vec::new();
    for s in settings {
        let p = s.params(a.kc)?;
        let d = p.derived();
        let duration = a
            .duration
            .unwrap_or(a.revolutions / p.drive.omega.abs().max(1e-12));
        let particle_steps = (duration / d.dt).ceil() * d.particle_count as f64;
        println!(
            "{:<45} {:>7} particles, dt = t_c/{}, {:.2} s of shear: ~{:.2e} particle-steps",
            s.spec, d.particle_count, p.time.dt_fraction, duration, particle_steps
        );
        durations.push(duration);
    }
    Ok(durations)
}
