//! `shearband analyze`: the results (fields, band fits, Bond number) recomputed from saved
//! states.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use shearband::measure::analysis::{AnalysisOptions, analyze, radius_moments};
use shearband::measure::fields::{FieldAverage, Grid};
use shearband::measure::profile::surface_height;
use shearband::snapshot::Snapshot;

use super::args::parse_slab;

#[derive(clap::Args)]
pub struct AnalyzeArgs {
    /// State files (final states, checkpoints or beds), averaged together.
    #[arg(required = true)]
    states: Vec<PathBuf>,
    /// Output folder for results.json and the CSV tables (default recordings/analysis,
    /// replaced by each analysis).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the folder named with --out if it holds files.
    #[arg(long)]
    overwrite: bool,
    /// z/H range of the eq. (6) and (7) fits (default: Table I's range for the measured
    /// Bo: 0.1-1 below Bo = 1.2, 0.1-0.8 below 1.8, 0.1-0.6 above).
    #[arg(long, value_parser = parse_slab)]
    fit_range: Option<(f64, f64)>,
    /// Count contacts with glued particles and the levels below two mean diameters in
    /// the band statistics (left out by default).
    #[arg(long)]
    wall_layers: bool,
}

/// Fields averaged over the saved states, then the fits. A folder named with `--out` that
/// holds files is refused unless `--overwrite`; the default folder is replaced.
pub fn analyze_states(a: AnalyzeArgs) -> anyhow::Result<()> {
    let options = AnalysisOptions {
        fit_range: a.fit_range,
        wall_layers: a.wall_layers,
        ..Default::default()
    };
    let t0 = Instant::now();
    if let Some(out) = &a.out {
        shearband::output::refuse_existing([out.as_path()], "--out", a.overwrite)?;
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("recordings/analysis"));
    let mut avg: Option<FieldAverage> = None;
    let mut last = None;
    let mut params = None;
    for path in &a.states {
        let snapshot = Snapshot::load(path)?;
        if let Some(session) = &snapshot.session {
            params = Some(session.params.clone());
        }
        let sim = snapshot.into_simulation();
        let (a0, _) = radius_moments(&sim.particles);
        avg.get_or_insert_with(|| {
            FieldAverage::new(
                Grid::new(
                    &sim,
                    2.0 * a0,
                    shearband::prepare::bed_height(&sim.particles),
                ),
                options.wall_layers,
            )
        })
        .accumulate(&sim);
        last = Some(sim);
    }
    let (Some(avg), Some(sim)) = (avg, last) else {
        bail!("analyze needs at least one state file");
    };
    let results = analyze(
        &avg,
        &sim.law,
        radius_moments(&sim.particles),
        sim.cell.split_radius,
        surface_height(&sim),
        options,
    );
    let written = shearband::output::results::write_results(&results, &avg.fields(), &sim, &out)?;
    eprintln!("{}", written.line());
    shearband::provenance::write(&out, params.as_ref(), t0.elapsed().as_secs_f64())?;
    println!("{}", results.one_line());
    Ok(())
}
