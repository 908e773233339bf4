//! Files that other tools read: VTK XML for ParaView ([`vtk`]) and LAMMPS text dumps for
//! OVITO ([`lammps`]), of saved states (`shearband export`) and of a run's frames
//! (`record.vtk_every`, written by the session).
//!
//! A format is one file of this module: a [`Series`], which writes one frame of a
//! simulation state into its folder. Particles are written in the order of their
//! identities ([`crate::particles::Particles::id`]), glued ones included, so that a row is
//! the same particle in every frame; contacts are the touching pairs of the pair records
//! ([`crate::recording::frame::touching`], as the recording's force network).

pub mod lammps;
pub mod vtk;

use std::path::{Path, PathBuf};

use anyhow::Context;
use glam::DVec3;

use crate::particles::Kind;
use crate::simulation::Simulation;
use crate::snapshot::Snapshot;

/// A series of frames written into one folder.
pub trait Series {
    /// Writes the frame of `sim` numbered `frame` (the pair records current), replacing a
    /// frame of that number; returns the files written.
    fn write(&mut self, sim: &Simulation, frame: u64) -> std::io::Result<Vec<PathBuf>>;
}

/// The formats of `shearband export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Per state a .vtu of particles and a .vtp of contacts, and a .pvd time index (ParaView).
    Vtk,
    /// One LAMMPS text dump per state (OVITO).
    LammpsDump,
}

impl Format {
    /// A fresh series of this format in `dir`.
    pub fn series(self, dir: &Path) -> Box<dyn Series> {
        match self {
            Format::Vtk => Box::new(vtk::VtkSeries::new(dir)),
            Format::LammpsDump => Box::new(lammps::DumpSeries::new(dir)),
        }
    }
}

/// `shearband export`: saved states as files other tools read.
#[derive(clap::Args, Clone, Debug)]
pub struct ExportArgs {
    /// State files (beds, final states, checkpoints), written as frames 0, 1, ... in this
    /// order.
    #[arg(required = true, value_name = "STATE")]
    pub states: Vec<PathBuf>,
    /// What to write.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Write into the folder named with --out even if it holds files (those of the same
    /// names are replaced).
    #[arg(long)]
    pub overwrite: bool,
}

/// Writes the states of `args` into its folder. Everything is checked before anything is
/// written: the folder (refused if it holds files, unless `--overwrite`) and every state
/// (read and checked as `run --bed` does), so a refusal leaves nothing behind.
pub fn export(args: &ExportArgs) -> anyhow::Result<()> {
    crate::output::refuse_existing([args.out.as_path()], "--out", args.overwrite)?;
    // Read twice rather than held: a bed of 10⁶ particles takes some 100 MB in memory.
    for path in &args.states {
        Snapshot::load(path)?;
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the folder {}", args.out.display()))?;
    let mut series = args.format.series(&args.out);
    let mut written = 0;
    for (frame, path) in args.states.iter().enumerate() {
        let sim = Snapshot::load(path)?.into_simulation();
        let files = series
            .write(&sim, frame as u64)
            .with_context(|| format!("writing frame {frame} into {}", args.out.display()))?;
        eprintln!(
            "{} (t = {:.6} s, {} particles, {} contacts) -> frame {frame}",
            path.display(),
            sim.time,
            sim.particles.len(),
            crate::recording::frame::touching(&sim).count()
        );
        written += files.len();
    }
    println!(
        "exported {} state{} into {} ({written} files)",
        args.states.len(),
        if args.states.len() == 1 { "" } else { "s" },
        args.out.display()
    );
    Ok(())
}

/// The particles of `sim` in the order of their identities.
pub(crate) fn by_identity(sim: &Simulation) -> Vec<usize> {
    sim.particles
        .index_of_id()
        .into_iter()
        .map(|i| i as usize)
        .collect()
}

/// The integer written for a particle's kind: 0 mobile, 1 glued at rest, 2 glued turning.
pub(crate) fn kind_code(kind: Kind) -> i32 {
    match kind {
        Kind::Mobile => 0,
        Kind::Fixed => 1,
        Kind::Turning => 2,
    }
}

/// Azimuthal rate ω = v_φ/r = (x·v_y − y·v_x)/r² about the cell's axis [rad/s]: the
/// quantity of the paper's ω(r)/Ω profiles.
pub(crate) fn azimuthal_rate(pos: DVec3, vel: DVec3) -> f64 {
    (pos.x * vel.y - pos.y * vel.x) / (pos.x * pos.x + pos.y * pos.y)
}

/// The box that holds the cell (the annular sector from the inner to the outer cylinder,
/// z from the bottom) and every particle whole: `[(lo, hi); 3]` \[m\].
pub(crate) fn bounding_box(sim: &Simulation) -> [(f64, f64); 3] {
    let cell = &sim.cell;
    let mut lo = DVec3::new(f64::INFINITY, f64::INFINITY, 0.0);
    let mut hi = DVec3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0);
    // The sector's extremes lie at its edges and where it crosses an axis.
    let mut angles = vec![0.0, cell.opening];
    for k in 1..4 {
        let a = k as f64 * std::f64::consts::FRAC_PI_2;
        if a < cell.opening {
            angles.push(a);
        }
    }
    for r in [cell.inner_radius, cell.outer_radius] {
        for &a in &angles {
            let p = DVec3::new(r * a.cos(), r * a.sin(), 0.0);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let p = &sim.particles;
    for (x, &a) in p.pos.iter().zip(&p.radius) {
        lo = lo.min(*x - DVec3::splat(a));
        hi = hi.max(*x + DVec3::splat(a));
    }
    [(lo.x, hi.x), (lo.y, hi.y), (lo.z, hi.z)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box holds the sector's corners and every particle; ω is v_φ/r.
    #[test]
    fn the_box_holds_cell_and_particles_and_the_rate_is_azimuthal() {
        let sim = Simulation::random_packing(200, 0.004);
        let [(x0, x1), (y0, y1), (z0, z1)] = bounding_box(&sim);
        let (ri, ro) = (sim.cell.inner_radius, sim.cell.outer_radius);
        // A 30° wedge: x from Ri·cos 30° to Ro, y from 0 to Ro·sin 30°.
        assert!(sim.cell.opening < std::f64::consts::FRAC_PI_2);
        assert!(x0 <= ri * sim.cell.opening.cos() && x1 >= ro);
        assert!(y0 <= 0.0 && y1 >= ro * sim.cell.opening.sin());
        assert!(z0 <= 0.0);
        let p = &sim.particles;
        for (x, &a) in p.pos.iter().zip(&p.radius) {
            assert!(x.x - a >= x0 && x.x + a <= x1 && x.y - a >= y0 && x.y + a <= y1);
            assert!(x.z - a >= z0 && x.z + a <= z1);
        }
        assert!(z1 <= 0.004 + 2.0 * p.radius.iter().fold(0f64, |m, &a| m.max(a)));
        // A rigid rotation at 3 rad/s has ω = 3 everywhere.
        let x = DVec3::new(0.03, 0.01, 0.002);
        let v = DVec3::new(0.0, 0.0, 3.0).cross(x);
        assert!((azimuthal_rate(x, v) - 3.0).abs() < 1e-12);
        assert_eq!(kind_code(Kind::Turning), 2);
    }
}
