//! `shearband prepare`: the settled bed of a preset, saved.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use shearband::params::Params;
use shearband::snapshot::Snapshot;

use super::progress::{settling_bar, show_settling};

#[derive(clap::Args)]
pub struct PrepareArgs {
    /// Preset name (built in, or presets/NAME.toml) or path to a TOML preset.
    #[arg(long, default_value = "teaching")]
    preset: String,
    /// Output path (default: the preset's cache file under recordings/beds/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a preset value, `section.key=value` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Replace the file named with --out if it exists.
    #[arg(long)]
    overwrite: bool,
}

pub fn prepare(a: PrepareArgs) -> anyhow::Result<()> {
    let params = Params::load_with(&a.preset, &a.set)?;
    params.validate()?;
    // The cache file holds the same bed, whereas a named file may hold another.
    if let Some(out) = &a.out {
        shearband::output::refuse_existing([out.as_path()], "--out", a.overwrite)?;
    }
    let t0 = Instant::now();
    let bar = settling_bar();
    let (sim, report) =
        shearband::prepare::prepare_bed_with(&params, &mut |p| show_settling(&bar, p));
    bar.finish_and_clear();
    let path = a
        .out
        .unwrap_or_else(|| shearband::bed::default_bed_path(&params));
    Snapshot::of(&sim)
        .save(&path)
        .with_context(|| format!("writing the bed {}", path.display()))?;
    eprintln!(
        "prepared {} particles ({} glued fixed, {} glued turning) in {:.1} s wall: \
         settled {:.3} s simulated, KE/E_el = {:.2e}{}, filling height H = {:.2} mm \
         ({:+.1} % from cell.fill_height) -> {}",
        sim.particles.len(),
        report.glued_fixed,
        report.glued_turning,
        t0.elapsed().as_secs_f64(),
        report.time,
        report.ke_ratio,
        if report.converged {
            ""
        } else {
            " (NOT converged)"
        },
        report.fill_height * 1e3,
        100.0 * (report.fill_height / params.cell.fill_height - 1.0),
        path.display()
    );
    Ok(())
}
