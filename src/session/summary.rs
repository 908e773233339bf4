//! What a finished session reports: its cost, its recording's counts, the last band fit
//! and scalars; also the recording's summary document.

use crate::measure::profile::BandFit;
use crate::measure::stats::Stats;
use crate::simulation::Simulation;

/// What a finished session reports.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Steps of the run since the start of the shear (a resumed run's included).
    pub steps: u64,
    /// Particles × steps of this session, and its wall time: a resumed run counts from its
    /// checkpoint, so that their ratio is this session's speed.
    pub particle_steps: u64,
    pub simulated_time: f64,
    pub wall_seconds: f64,
    pub frames_sent: u64,
    pub frames_skipped: u64,
    pub band: Option<BandFit>,
    pub stats: Stats,
    pub inertial_number: Option<f64>,
    /// Neighbour-list rebuilds in this session (the start of the shear included): with the
    /// skin, what a fast shear costs beyond its steps.
    pub rebuilds: u64,
}

impl Summary {
    /// Markdown for the recording's summary document.
    pub fn to_markdown(&self, sim: &Simulation) -> String {
        let band = match self.band {
            Some(b) => format!(
                "| Rs - Rc (top) | {:.3} mm |\n| W (top) | {:.3} ± {:.3} mm |\n| A1, A2 | {:.3}, {:.3} |\n",
                (sim.cell.split_radius - b.rc) * 1e3,
                b.width * 1e3,
                b.width_error * 1e3,
                b.a1,
                b.a2
            ),
            None => "| band | no fit |\n".into(),
        };
        format!(
            "# Run summary\n\n| quantity | value |\n|---|---|\n\
             | steps | {} |\n| simulated time | {:.4} s |\n| wall time | {:.1} s |\n\
             | frames recorded / skipped | {} / {} |\n{band}\
             | global Bond number | {:.3} |\n| coordination number | {:.3} |\n\
             | inertial number | {} |\n",
            self.steps,
            self.simulated_time,
            self.wall_seconds,
            self.frames_sent,
            self.frames_skipped,
            self.stats.bond_number,
            self.stats.coordination,
            self.inertial_number
                .map_or("n/a".into(), |i| format!("{i:.2e}"))
        )
    }
}
