//! LAMMPS text dumps (`dump custom` layout), which OVITO opens: one file per frame,
//! `particles_NNNNNN.dump`, all particles in the order of their identities.
//!
//! ```text
//! ITEM: TIME
//! ITEM: TIMESTEP
//! ITEM: NUMBER OF ATOMS
//! ITEM: BOX BOUNDS ff ff ff
//! ITEM: ATOMS id type x y z radius vx vy vz omegax omegay omegaz
//! ```
//!
//! As LAMMPS numbers atoms and types from 1, `id` is the identity plus 1 and `type` the
//! kind plus 1 (1 mobile, 2 glued at rest, 3 glued turning). The time \[s\] comes first, as LAMMPS
//! writes it with `dump_modify time yes`; the step follows. The box holds the cell and
//! every particle ([`super::bounding_box`]); it is not periodic (`ff ff ff`) even for a
//! wedge, whose periodicity is a rotation, not a shift along an axis. SI units (LAMMPS
//! `units si`), numbers in the shortest decimal that reads back as the same f64.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{Series, bounding_box, by_identity, kind_code};
use crate::output::write_atomic;
use crate::simulation::Simulation;

/// The file of frame `frame`.
pub fn dump_file(frame: u64) -> String {
    format!("particles_{frame:06}.dump")
}

/// The dump of `sim` (see the module's text).
pub fn dump(sim: &Simulation) -> String {
    let p = &sim.particles;
    let order = by_identity(sim);
    let mut text = format!(
        "ITEM: TIME\n{:e}\nITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff ff\n",
        sim.time,
        sim.steps,
        order.len()
    );
    for (lo, hi) in bounding_box(sim) {
        let _ = writeln!(text, "{lo:e} {hi:e}");
    }
    text.push_str("ITEM: ATOMS id type x y z radius vx vy vz omegax omegay omegaz\n");
    for i in order {
        let (x, v, w) = (p.pos[i], p.vel[i], p.ang_vel[i]);
        let _ = writeln!(
            text,
            "{} {} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}",
            u64::from(p.id[i]) + 1,
            kind_code(p.kind[i]) + 1,
            x.x,
            x.y,
            x.z,
            p.radius[i],
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        );
    }
    text
}

/// Frames as dump files in one folder.
#[derive(Clone, Debug)]
pub struct DumpSeries {
    dir: PathBuf,
}

impl DumpSeries {
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
        }
    }
}

impl Series for DumpSeries {
    fn write(&mut self, sim: &Simulation, frame: u64) -> std::io::Result<Vec<PathBuf>> {
        std::fs::create_dir_all(&self.dir)?;
        let path = self.dir.join(dump_file(frame));
        write_atomic(&path, dump(sim))?;
        Ok(vec![path])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header's items in LAMMPS's order and one row per particle, whose numbers read
    /// back to the bit.
    #[test]
    fn a_dump_has_the_items_and_exact_rows() {
        let sim = Simulation::random_packing(30, 0.004);
        let text = dump(&sim);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "ITEM: TIME");
        assert_eq!(lines[2], "ITEM: TIMESTEP");
        assert_eq!(lines[3], sim.steps.to_string());
        assert_eq!(lines[5], "30");
        assert_eq!(lines[6], "ITEM: BOX BOUNDS ff ff ff");
        assert!(lines[10].starts_with("ITEM: ATOMS id type x y z radius vx"));
        assert_eq!(lines.len(), 11 + 30);
        let p = &sim.particles;
        for row in &lines[11..] {
            let v: Vec<f64> = row.split(' ').map(|w| w.parse().unwrap()).collect();
            let i =
                p.id.iter()
                    .position(|&id| f64::from(id) + 1.0 == v[0])
                    .unwrap();
            assert_eq!(v[1], f64::from(kind_code(p.kind[i]) + 1));
            assert_eq!(&v[2..5], &p.pos[i].to_array());
            assert_eq!(v[5], p.radius[i]);
            assert_eq!(&v[6..9], &p.vel[i].to_array());
            assert_eq!(&v[9..12], &p.ang_vel[i].to_array());
        }
    }
}
