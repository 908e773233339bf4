//! A results folder: `results.json`, the CSV tables, the Fig. 9 scatter and the PNG
//! figures of a run's (or an analysis's) time-averaged fields.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::measure::analysis::{Results, overlap_force_scatter};
use crate::measure::fields::BinFields;
use crate::measure::tables::to_csv;
use crate::simulation::Simulation;

/// What [`write_results`] wrote.
pub struct ResultsWritten {
    pub dir: PathBuf,
    /// The number of figures drawn, or why none were: a figure that cannot be drawn is
    /// reported, not fatal, since the numbers are written.
    pub figures: Result<usize, anyhow::Error>,
}

impl ResultsWritten {
    /// The line that tells the user what was written.
    pub fn line(&self) -> String {
        match &self.figures {
            Ok(n) => format!(
                "results: {}/results.json, CSV tables and {n} figures",
                self.dir.display()
            ),
            Err(e) => format!("warning: figures not drawn: {e:#}"),
        }
    }
}

/// Writes the results, the tables and the figures of `fields` (the pair records of `sim`
/// are current) into `dir`.
pub fn write_results(
    results: &Results,
    fields: &[BinFields],
    sim: &Simulation,
    dir: &Path,
) -> anyhow::Result<ResultsWritten> {
    results
        .write(dir, fields)
        .with_context(|| format!("writing results to {}", dir.display()))?;
    super::write_atomic(
        dir.join("overlap_force.csv"),
        to_csv(overlap_force_scatter(sim))?,
    )?;
    let figures = crate::figures::write_figures(results, fields, dir).map(|files| files.len());
    Ok(ResultsWritten {
        dir: dir.to_path_buf(),
        figures,
    })
}
