//! VTK XML files that ParaView opens: per frame an UnstructuredGrid of the particles
//! (`particles_NNNNNN.vtu`, one vertex cell each) and a PolyData of the touching contacts
//! (`contacts_NNNNNN.vtp`, a line from centre to centre), and a Collection [`INDEX`] that
//! lists every frame with its simulated time (part 0 the particles, part 1 the contacts).
//!
//! Arrays are inline binary (`format="binary"`): the base64 of the array's byte count as a
//! UInt64 (`header_type="UInt64"`), then, encoded on its own as VTK's writer does, the
//! base64 of the little-endian values, so positions and forces keep every bit.
//!
//! Point data of the particles (SI units): `radius` \[m\], `id` (the identity),
//! `velocity` [m/s], `angular_velocity` [rad/s], `azimuthal_rate` ω = v_φ/r [rad/s] and
//! `kind` (0 mobile, 1 glued at rest, 2 glued turning). Cell data of the contacts:
//! `normal_force` (signed, hysteretic, no damping) \[N\], `tangential_force` (magnitude)
//! \[N\], `overlap` \[m\], `sign` (+1 repulsive, −1 attractive) and `ids` (the two
//! particles' identities). Both carry the simulated time as field data `TimeValue` \[s\].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;

use super::{Series, azimuthal_rate, by_identity, kind_code};
use crate::output::write_atomic;
use crate::recording::frame::touching;
use crate::simulation::Simulation;

/// The time index of a series' folder.
pub const INDEX: &str = "frames.pvd";

const VTK_VERTEX: u8 = 1;

/// The file of frame `frame`'s particles.
pub fn particles_file(frame: u64) -> String {
    format!("particles_{frame:06}.vtu")
}

/// The file of frame `frame`'s contacts.
pub fn contacts_file(frame: u64) -> String {
    format!("contacts_{frame:06}.vtp")
}

/// A value type of VTK's XML arrays, written little-endian.
trait Scalar: Copy {
    const NAME: &'static str;
    fn put(self, out: &mut Vec<u8>);
}

macro_rules! scalar {
    ($t:ty, $name:literal) => {
        impl Scalar for $t {
            const NAME: &'static str = $name;
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    };
}
scalar!(f64, "Float64");
scalar!(u32, "UInt32");
scalar!(i32, "Int32");
scalar!(i64, "Int64");
scalar!(u8, "UInt8");

/// Appends a `<DataArray>` of `components` values per tuple, indented by `indent` spaces.
fn array<T: Scalar>(
    xml: &mut String,
    indent: usize,
    name: &str,
    components: usize,
    values: impl IntoIterator<Item = T>,
) {
    let mut bytes = Vec::new();
    for v in values {
        v.put(&mut bytes);
    }
    // The tuple count is what field data (the time) is read by.
    let tuples = bytes.len() / (components * size_of::<T>());
    let _ = write!(
        xml,
        "{:indent$}<DataArray type=\"{}\" Name=\"{name}\" NumberOfComponents=\"{components}\" \
         NumberOfTuples=\"{tuples}\" format=\"binary\">",
        "",
        T::NAME
    );
    STANDARD.encode_string((bytes.len() as u64).to_le_bytes(), xml);
    STANDARD.encode_string(&bytes, xml);
    xml.push_str("</DataArray>\n");
}

fn vectors(v: impl IntoIterator<Item = glam::DVec3>) -> impl Iterator<Item = f64> {
    v.into_iter().flat_map(|v| v.to_array())
}

/// The file's start, through the time as field data.
fn open(kind: &str, time: f64) -> String {
    let mut xml = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <{kind}>\n    <FieldData>\n"
    );
    array(&mut xml, 6, "TimeValue", 1, [time]);
    xml.push_str("    </FieldData>\n");
    xml
}

fn close(xml: &mut String, kind: &str) {
    let _ = write!(xml, "    </Piece>\n  </{kind}>\n</VTKFile>\n");
}

/// The particles of `sim` as an UnstructuredGrid of vertices (see the module's text).
pub fn particles_vtu(sim: &Simulation) -> String {
    let p = &sim.particles;
    let order = by_identity(sim);
    let n = order.len();
    let mut xml = open("UnstructuredGrid", sim.time);
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n      <PointData \
         Scalars=\"radius\" Vectors=\"velocity\">"
    );
    array(&mut xml, 8, "radius", 1, order.iter().map(|&i| p.radius[i]));
    array(&mut xml, 8, "id", 1, order.iter().map(|&i| p.id[i]));
    array(
        &mut xml,
        8,
        "velocity",
        3,
        vectors(order.iter().map(|&i| p.vel[i])),
    );
    array(
        &mut xml,
        8,
        "angular_velocity",
        3,
        vectors(order.iter().map(|&i| p.ang_vel[i])),
    );
    array(
        &mut xml,
        8,
        "azimuthal_rate",
        1,
        order.iter().map(|&i| azimuthal_rate(p.pos[i], p.vel[i])),
    );
    array(
        &mut xml,
        8,
        "kind",
        1,
        order.iter().map(|&i| kind_code(p.kind[i])),
    );
    xml.push_str("      </PointData>\n      <Points>\n");
    array(
        &mut xml,
        8,
        "Points",
        3,
        vectors(order.iter().map(|&i| p.pos[i])),
    );
    xml.push_str("      </Points>\n      <Cells>\n");
    array(&mut xml, 8, "connectivity", 1, 0..n as i64);
    array(&mut xml, 8, "offsets", 1, 1..=n as i64);
    array(&mut xml, 8, "types", 1, std::iter::repeat_n(VTK_VERTEX, n));
    xml.push_str("      </Cells>\n");
    close(&mut xml, "UnstructuredGrid");
    xml
}

/// The touching contacts of `sim` (pair records current) as PolyData lines from the
/// centre of i to that of j's image (see the module's text).
pub fn contacts_vtp(sim: &Simulation) -> String {
    let contacts: Vec<_> = touching(sim).collect();
    let m = contacts.len();
    let id = &sim.particles.id;
    let mut xml = open("PolyData", sim.time);
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{m}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <CellData Scalars=\"normal_force\">",
        2 * m
    );
    array(
        &mut xml,
        8,
        "normal_force",
        1,
        contacts.iter().map(|c| c.record.normal_force),
    );
    array(
        &mut xml,
        8,
        "tangential_force",
        1,
        // |n × f_t| = |f_t|: the tangential force is normal to n.
        contacts.iter().map(|c| c.record.n_cross_ft.length()),
    );
    array(
        &mut xml,
        8,
        "overlap",
        1,
        contacts.iter().map(|c| c.record.overlap),
    );
    array(
        &mut xml,
        8,
        "sign",
        1,
        contacts.iter().map(|c| {
            if c.record.normal_force < 0.0 {
                -1i32
            } else {
                1
            }
        }),
    );
    array(
        &mut xml,
        8,
        "ids",
        2,
        contacts
            .iter()
            .flat_map(|c| [id[c.pair.i as usize], id[c.pair.j as usize]]),
    );
    xml.push_str("      </CellData>\n      <Points>\n");
    array(
        &mut xml,
        8,
        "Points",
        3,
        vectors(contacts.iter().flat_map(|c| [c.a, c.b])),
    );
    xml.push_str("      </Points>\n      <Lines>\n");
    array(&mut xml, 8, "connectivity", 1, 0..2 * m as i64);
    array(&mut xml, 8, "offsets", 1, (1..=m as i64).map(|k| 2 * k));
    xml.push_str("      </Lines>\n");
    close(&mut xml, "PolyData");
    xml
}

/// One dataset of the index.
#[derive(Clone, Debug, PartialEq)]
struct Entry {
    time: f64,
    part: u8,
    file: String,
}

/// The `.pvd` Collection listing `entries`.
fn collection(entries: &[Entry]) -> String {
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <Collection>\n",
    );
    for e in entries {
        // Rust writes the shortest decimal that reads back as the same f64.
        let _ = writeln!(
            xml,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>",
            e.time, e.part, e.file
        );
    }
    xml.push_str("  </Collection>\n</VTKFile>\n");
    xml
}

/// The value of attribute `name` in one line of [`collection`]'s output.
fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let start = line.find(&format!(" {name}=\""))? + name.len() + 3;
    let len = line[start..].find('"')?;
    Some(&line[start..start + len])
}

/// The entries of an index written by [`collection`]; lines of another shape are skipped.
fn parse_collection(text: &str) -> Vec<Entry> {
    text.lines()
        .filter(|l| l.trim_start().starts_with("<DataSet "))
        .filter_map(|l| {
            Some(Entry {
                time: attribute(l, "timestep")?.parse().ok()?,
                part: attribute(l, "part")?.parse().ok()?,
                file: attribute(l, "file")?.to_string(),
            })
        })
        .collect()
}

/// Frames as `.vtu` and `.vtp` files, with the index rewritten after each frame (last, so
/// that it lists only files that are there): a run's folder can be opened at any time.
#[derive(Clone, Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    entries: Vec<Entry>,
}

impl VtkSeries {
    /// A series whose index starts empty (an index in `dir` is replaced at the first frame).
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// A series that goes on with the index in `dir` (a run resumed from its checkpoint at
    /// `time`): the frames it lists up to `time` are kept, later ones are dropped (the
    /// resumed run writes them again).
    pub fn continuing(dir: &Path, time: f64) -> Self {
        let mut series = Self::new(dir);
        if let Ok(text) = std::fs::read_to_string(dir.join(INDEX)) {
            series.entries = parse_collection(&text)
                .into_iter()
                .filter(|e| e.time <= time && dir.join(&e.file).is_file())
                .collect();
        }
        series
    }

    /// The simulated times the index lists, one per frame.
    pub fn times(&self) -> Vec<f64> {
        self.entries
            .iter()
            .filter(|e| e.part == 0)
            .map(|e| e.time)
            .collect()
    }
}

impl Series for VtkSeries {
    fn write(&mut self, sim: &Simulation, frame: u64) -> std::io::Result<Vec<PathBuf>> {
        std::fs::create_dir_all(&self.dir)?;
        let names = [particles_file(frame), contacts_file(frame)];
        let particles = self.dir.join(&names[0]);
        let contacts = self.dir.join(&names[1]);
        write_atomic(&particles, particles_vtu(sim))?;
        write_atomic(&contacts, contacts_vtp(sim))?;
        self.entries.retain(|e| !names.contains(&e.file));
        for (part, file) in names.into_iter().enumerate() {
            self.entries.push(Entry {
                time: sim.time,
                part: part as u8,
                file,
            });
        }
        // Stable: the two parts of a frame stay in order.
        self.entries.sort_by(|a, b| a.time.total_cmp(&b.time));
        let index = self.dir.join(INDEX);
        write_atomic(&index, collection(&self.entries))?;
        Ok(vec![particles, contacts, index])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An array is the base64 of its byte count (UInt64), then that of its values.
    #[test]
    fn arrays_are_a_byte_count_then_the_values_each_in_base64() {
        let mut xml = String::new();
        array(&mut xml, 0, "a", 1, [1.5f64, -2.0]);
        let text = xml
            .split('>')
            .nth(1)
            .unwrap()
            .strip_suffix("</DataArray")
            .unwrap();
        // 8 header bytes take 12 characters (with padding), 16 data bytes 24.
        let (head, data) = text.split_at(12);
        assert_eq!(STANDARD.decode(head).unwrap(), 16u64.to_le_bytes());
        let bytes = STANDARD.decode(data).unwrap();
        let values: Vec<f64> = bytes
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(values, [1.5, -2.0]);
        assert!(xml.starts_with(
            "<DataArray type=\"Float64\" Name=\"a\" NumberOfComponents=\"1\" \
             NumberOfTuples=\"2\" format=\"binary\">"
        ));
    }

    /// The index reads back as written, times to the bit.
    #[test]
    fn the_index_reads_back() {
        let entries = vec![
            Entry {
                time: 0.1 + 0.2,
                part: 0,
                file: particles_file(3),
            },
            Entry {
                time: 0.1 + 0.2,
                part: 1,
                file: contacts_file(3),
            },
            Entry {
                time: 1e-7 / 3.0,
                part: 0,
                file: particles_file(12),
            },
        ];
        assert_eq!(parse_collection(&collection(&entries)), entries);
    }
}
