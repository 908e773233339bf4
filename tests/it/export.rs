//! `shearband export` and `record.vtk_every`: the files are read back by independent
//! readers, Kitware's VTK Python package (the XML readers ParaView uses) and OVITO's Python
//! module, and their counts and values compared with the states they were made from.
//! Where Python lacks `vtk` or `ovito`, the tests that need them say so and skip, unless
//! `SHEARBAND_REQUIRE_PY=1` (CI, `.ci/run`), where they fail.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use serde_json::Value;

use crate::common::scene;

use shearband::params::Params;
use shearband::particles::Kind;
use shearband::prepare::prepare_bed;
use shearband::session::Session;
use shearband::simulation::Simulation;
use shearband::snapshot::Snapshot;

/// Reads the `.pvd` (Python's xml module), then every file it lists (VTK's XML readers):
/// counts, cells, arrays and reader errors as JSON.
const VTK_READER: &str = r#"
import json, os, sys, xml.etree.ElementTree as ET
import vtk
from vtk.util.numpy_support import vtk_to_numpy

folder = sys.argv[1]
root = ET.parse(os.path.join(folder, "frames.pvd")).getroot()
assert root.get("type") == "Collection", root.get("type")

def arrays(data):
    return {data.GetArray(k).GetName(): vtk_to_numpy(data.GetArray(k)).tolist()
            for k in range(data.GetNumberOfArrays())}

out = []
for ds in root.iter("DataSet"):
    path = os.path.join(folder, ds.get("file"))
    reader = (vtk.vtkXMLUnstructuredGridReader() if path.endswith(".vtu")
              else vtk.vtkXMLPolyDataReader())
    errors = []
    reader.AddObserver("ErrorEvent", lambda obj, event: errors.append(event))
    reader.AddObserver("WarningEvent", lambda obj, event: errors.append(event))
    reader.SetFileName(path)
    reader.Update()
    g = reader.GetOutput()
    cells = [[g.GetCell(k).GetPointId(m) for m in range(g.GetCell(k).GetNumberOfPoints())]
             for k in range(g.GetNumberOfCells())]
    out.append({
        "timestep": float(ds.get("timestep")),
        "part": int(ds.get("part")),
        "file": ds.get("file"),
        "errors": errors,
        "points": vtk_to_numpy(g.GetPoints().GetData()).tolist() if g.GetPoints() else [],
        "cells": cells,
        "cell_types": sorted({g.GetCellType(k) for k in range(g.GetNumberOfCells())}),
        "point_data": arrays(g.GetPointData()),
        "cell_data": arrays(g.GetCellData()),
        "field_data": arrays(g.GetFieldData()),
    })
print(json.dumps(out))
"#;

/// Reads every `.dump` of a folder with OVITO (`ovito.io.import_file`).
const OVITO_READER: &str = r#"
import glob, json, os, sys
from ovito.io import import_file

out = []
for path in sorted(glob.glob(os.path.join(sys.argv[1], "*.dump"))):
    data = import_file(path).compute()
    p = data.particles
    out.append({
        "file": os.path.basename(path),
        "count": p.count,
        "id": p["Particle Identifier"][...].tolist(),
        "type": p["Particle Type"][...].tolist(),
        "position": p.positions[...].tolist(),
        "radius": p["Radius"][...].tolist(),
        "velocity": p["Velocity"][...].tolist(),
        "angular_velocity": p["Angular Velocity"][...].tolist(),
        "cell": data.cell[...].tolist(),
        "pbc": list(data.cell.pbc),
        "timestep": data.attributes["Timestep"],
        "time": data.attributes["Time"],
    })
print(json.dumps(out))
"#;

/// A settled tiny bed and a checkpoint of a short shear on it, encoded.
struct States {
    params: Params,
    bed: Vec<u8>,
    checkpoint: Vec<u8>,
}

fn states() -> &'static States {
    static STATES: OnceLock<States> = OnceLock::new();
    STATES.get_or_init(|| {
        let params = scene::tiny_params();
        let (bed, _) = prepare_bed(&params);
        let bed_bytes = Snapshot::of(&bed).to_bytes();
        let mut session = Session::new(params.clone(), bed, None, None);
        assert!(session.run_for(0.004).unwrap());
        let dir = scene::scratch("export-states");
        let path = dir.join("run.ckpt");
        session.checkpoint_to(&path).unwrap();
        States {
            params,
            bed: bed_bytes,
            checkpoint: std::fs::read(&path).unwrap(),
        }
    })
}

/// The bed and the checkpoint as files in `dir`.
fn write_states(dir: &Path) -> Vec<PathBuf> {
    let s = states();
    let paths = vec![dir.join("bed.state"), dir.join("run.ckpt")];
    std::fs::write(&paths[0], &s.bed).unwrap();
    std::fs::write(&paths[1], &s.checkpoint).unwrap();
    paths
}

/// The simulation `shearband export` makes of a state file.
fn loaded(path: &Path) -> Simulation {
    Snapshot::load(path).unwrap().into_simulation()
}

fn export(states: &[PathBuf], format: &str, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shearband"))
        .arg("export")
        .args(states)
        .args(["--format", format, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `script` on `folder` with python3 if `module` imports, and parses what it prints.
/// None (said) where the module is missing, unless `SHEARBAND_REQUIRE_PY=1`.
fn python(module: &str, script: &str, folder: &Path) -> Option<Value> {
    let probe = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var("SHEARBAND_REQUIRE_PY").as_deref() != Ok("1"),
            "SHEARBAND_REQUIRE_PY=1, but python3 cannot import {module}"
        );
        eprintln!("skipped: python3 with the {module} module is not installed here");
        return None;
    }
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(folder)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    Some(serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&out))))
}

/// |a - b| within `rel` of |b| (exactly equal where b is 0).
fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs(),
        "{what}: read {a}, state {b}"
    );
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .flat_map(|x| match x {
            Value::Array(inner) => inner.iter().map(|y| y.as_f64().unwrap()).collect(),
            _ => vec![x.as_f64().unwrap()],
        })
        .collect()
}

fn close_all(read: &Value, want: impl IntoIterator<Item = f64>, rel: f64, what: &str) {
    let read = floats(read);
    let want: Vec<f64> = want.into_iter().collect();
    assert_eq!(read.len(), want.len(), "{what}: length");
    for (k, (a, b)) in read.iter().zip(&want).enumerate() {
        close(*a, *b, rel, &format!("{what}[{k}]"));
    }
}

fn kind_code(k: Kind) -> f64 {
    match k {
        Kind::Mobile => 0.0,
        Kind::Fixed => 1.0,
        Kind::Turning => 2.0,
    }
}

/// Binary arrays keep every bit; 1e-12 leaves room for the JSON round trip.
const REL: f64 = 1e-12;

/// The particles' `.vtu` against `sim`: one vertex per particle, in identity order.
fn check_particles(ds: &Value, sim: &Simulation) {
    let p = &sim.particles;
    let n = p.len();
    let order: Vec<usize> = p.index_of_id().iter().map(|&i| i as usize).collect();
    assert_eq!(ds["errors"], Value::Array(vec![]), "{}", ds["file"]);
    assert_eq!(ds["cells"].as_array().unwrap().len(), n);
    for (k, c) in ds["cells"].as_array().unwrap().iter().enumerate() {
        assert_eq!(c, &serde_json::json!([k]));
    }
    assert_eq!(ds["cell_types"], serde_json::json!([1]), "VTK_VERTEX");
    let pd = &ds["point_data"];
    close_all(&pd["id"], (0..n).map(|k| k as f64), 0.0, "id");
    close_all(
        &ds["points"],
        order.iter().flat_map(|&i| p.pos[i].to_array()),
        REL,
        "position",
    );
    close_all(
        &pd["radius"],
        order.iter().map(|&i| p.radius[i]),
        REL,
        "radius",
    );
    close_all(
        &pd["velocity"],
        order.iter().flat_map(|&i| p.vel[i].to_array()),
        REL,
        "velocity",
    );
    close_all(
        &pd["angular_velocity"],
        order.iter().flat_map(|&i| p.ang_vel[i].to_array()),
        REL,
        "angular velocity",
    );
    close_all(
        &pd["azimuthal_rate"],
        order.iter().map(|&i| {
            let (x, v) = (p.pos[i], p.vel[i]);
            (x.x * v.y - x.y * v.x) / (x.x * x.x + x.y * x.y)
        }),
        REL,
        "azimuthal rate",
    );
    close_all(
        &pd["kind"],
        order.iter().map(|&i| kind_code(p.kind[i])),
        0.0,
        "kind",
    );
    close_all(&ds["field_data"]["TimeValue"], [sim.time], 0.0, "time");
}

/// The contacts' `.vtp` against the touching pairs of `sim`'s pair records (list order);
/// returns how many are attractive.
fn check_contacts(ds: &Value, sim: &Simulation) -> usize {
    let p = &sim.particles;
    let touching: Vec<_> = sim
        .neighbors
        .pairs
        .iter()
        .zip(&sim.pair_forces)
        .filter(|(_, f)| f.overlap > 0.0)
        .collect();
    let m = touching.len();
    assert!(m > 100, "{m} contacts");
    assert_eq!(ds["errors"], Value::Array(vec![]), "{}", ds["file"]);
    let cells = ds["cells"].as_array().unwrap();
    assert_eq!(cells.len(), m);
    for (k, c) in cells.iter().enumerate() {
        assert_eq!(c, &serde_json::json!([2 * k, 2 * k + 1]));
    }
    assert_eq!(ds["cell_types"], serde_json::json!([3]), "VTK_LINE");
    close_all(
        &ds["points"],
        touching.iter().flat_map(|(pair, _)| {
            let a = p.pos[pair.i as usize];
            let b = sim.cell.image(pair.image).apply(p.pos[pair.j as usize]);
            [a.to_array(), b.to_array()].concat()
        }),
        REL,
        "contact end",
    );
    let cd = &ds["cell_data"];
    close_all(
        &cd["normal_force"],
        touching.iter().map(|(_, f)| f.normal_force),
        REL,
        "normal force",
    );
    close_all(
        &cd["tangential_force"],
        touching.iter().map(|(_, f)| f.n_cross_ft.length()),
        REL,
        "tangential force",
    );
    close_all(
        &cd["overlap"],
        touching.iter().map(|(_, f)| f.overlap),
        REL,
        "overlap",
    );
    close_all(
        &cd["sign"],
        touching
            .iter()
            .map(|(_, f)| if f.normal_force < 0.0 { -1.0 } else { 1.0 }),
        0.0,
        "sign",
    );
    close_all(
        &cd["ids"],
        touching
            .iter()
            .flat_map(|(pair, _)| [p.id[pair.i as usize] as f64, p.id[pair.j as usize] as f64]),
        0.0,
        "ids",
    );
    close_all(&ds["field_data"]["TimeValue"], [sim.time], 0.0, "time");
    touching
        .iter()
        .filter(|(_, f)| f.normal_force < 0.0)
        .count()
}

/// A bed and a checkpoint exported as VTK: the index lists both with their times, and
/// VTK's readers find every particle and contact with the state's values.
#[test]
fn vtk_export_reads_back_in_vtk_as_the_states_hold_them() {
    let dir = scene::scratch("export-vtk");
    let paths = write_states(&dir);
    let out = dir.join("vtk");
    let run = export(&paths, "vtk", &out, &[]);
    assert!(run.status.success(), "{}", text(&run));
    let Some(read) = python("vtk", VTK_READER, &out) else {
        return;
    };
    let read = read.as_array().unwrap();
    assert_eq!(read.len(), 4, "two parts per state");
    let mut attractive = 0;
    for (k, path) in paths.iter().enumerate() {
        let sim = loaded(path);
        let (particles, contacts) = (&read[2 * k], &read[2 * k + 1]);
        assert_eq!(particles["file"], format!("particles_{k:06}.vtu"));
        assert_eq!(contacts["file"], format!("contacts_{k:06}.vtp"));
        assert_eq!(
            (particles["part"].as_u64(), contacts["part"].as_u64()),
            (Some(0), Some(1))
        );
        for ds in [particles, contacts] {
            close(ds["timestep"].as_f64().unwrap(), sim.time, 0.0, "timestep");
        }
        check_particles(particles, &sim);
        attractive += check_contacts(contacts, &sim);
    }
    assert!(attractive > 0, "the sheared state has attractive contacts");
    let sizes: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            format!(
                "{} {} B",
                e.file_name().to_string_lossy(),
                e.metadata().unwrap().len()
            )
        })
        .collect();
    eprintln!("exported: {}", sizes.join(", "));
}

/// The same states as LAMMPS dumps, read by OVITO: counts, identities, types, values, the
/// step and time, and a box that holds every particle.
#[test]
fn lammps_dumps_read_back_in_ovito_as_the_states_hold_them() {
    let dir = scene::scratch("export-dump");
    let paths = write_states(&dir);
    let out = dir.join("dump");
    let run = export(&paths, "lammps-dump", &out, &[]);
    assert!(run.status.success(), "{}", text(&run));
    let Some(read) = python("ovito", OVITO_READER, &out) else {
        return;
    };
    let read = read.as_array().unwrap();
    assert_eq!(read.len(), 2, "one dump per state");
    for (k, path) in paths.iter().enumerate() {
        let sim = loaded(path);
        let p = &sim.particles;
        let n = p.len();
        let order: Vec<usize> = p.index_of_id().iter().map(|&i| i as usize).collect();
        let d = &read[k];
        assert_eq!(d["file"], format!("particles_{k:06}.dump"));
        assert_eq!(d["count"].as_u64(), Some(n as u64));
        assert_eq!(d["timestep"].as_u64(), Some(sim.steps));
        close(d["time"].as_f64().unwrap(), sim.time, REL, "time");
        close_all(&d["id"], (1..=n).map(|k| k as f64), 0.0, "id");
        close_all(
            &d["type"],
            order.iter().map(|&i| kind_code(p.kind[i]) + 1.0),
            0.0,
            "type",
        );
        close_all(
            &d["position"],
            order.iter().flat_map(|&i| p.pos[i].to_array()),
            REL,
            "position",
        );
        // OVITO holds radii in single precision.
        close_all(
            &d["radius"],
            order.iter().map(|&i| p.radius[i]),
            f64::from(f32::EPSILON),
            "radius",
        );
        close_all(
            &d["velocity"],
            order.iter().flat_map(|&i| p.vel[i].to_array()),
            REL,
            "velocity",
        );
        close_all(
            &d["angular_velocity"],
            order.iter().flat_map(|&i| p.ang_vel[i].to_array()),
            REL,
            "angular velocity",
        );
        assert_eq!(d["pbc"], serde_json::json!([false, false, false]));
        // The cell matrix: three edge vectors (columns 0-2) and the origin (column 3).
        let cell: Vec<Vec<f64>> = serde_json::from_value(d["cell"].clone()).unwrap();
        for (axis, row) in cell.iter().enumerate() {
            let (lo, len) = (row[3], row[axis]);
            for &i in &order {
                let (x, a) = (p.pos[i].to_array()[axis], p.radius[i]);
                assert!(
                    x - a >= lo && x + a <= lo + len * (1.0 + REL),
                    "axis {axis}"
                );
            }
        }
        // The sector reaches the outer wall along x = Ro at θ = 0 (particles pressed
        // into the wall by their overlap a little beyond).
        let x_max = cell[0][3] + cell[0][0];
        let ro = sim.cell.outer_radius;
        assert!(
            x_max >= ro * (1.0 - REL) && x_max <= ro * (1.0 + 1e-3),
            "{x_max} against Ro = {ro}"
        );
    }
}

/// Every frame of the index of a run's `vtk/` folder, as (time, file of the particles).
fn index(dir: &Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(dir.join("frames.pvd")).unwrap();
    let attr = |line: &str, name: &str| -> String {
        let start = line.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        line[start..].split('"').next().unwrap().to_string()
    };
    text.lines()
        .filter(|l| l.contains("<DataSet") && l.contains("part=\"0\""))
        .map(|l| (attr(l, "timestep").parse().unwrap(), attr(l, "file")))
        .collect()
}

/// `record.vtk_every = 3` in a run: every third frame is in the results folder's `vtk/`,
/// the index lists them with their times, and VTK reads each.
#[test]
fn a_run_writes_every_nth_frame_as_vtk() {
    let dir = scene::scratch("export-run");
    let mut params = states().params.clone();
    params.record.vtk_every = 3;
    let preset = scene::write_preset(&params, &dir);
    let bed = write_states(&dir).remove(0);
    let run = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args(["run", "--no-record", "--preset"])
        .arg(&preset)
        .arg("--bed")
        .arg(&bed)
        .args(["--results", "res"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run));
    // Frames every `every` steps of the `target` (the bed starts at step 0).
    let dt = params.derived().dt;
    let every = ((1.0 / params.record.frames_per_second) / dt).round() as u64;
    let target = (params.drive.duration / dt).round() as u64;
    let frames = target / every;
    let want: Vec<u64> = (0..frames).step_by(3).collect();
    assert!(want.len() >= 3, "{frames} frames");
    let vtk = dir.join("res/vtk");
    let listed = index(&vtk);
    assert_eq!(listed.len(), want.len(), "{listed:?}");
    for ((time, file), &j) in listed.iter().zip(&want) {
        assert_eq!(file, &format!("particles_{j:06}.vtu"));
        close(*time, ((j + 1) * every) as f64 * dt, 1e-9, "frame time");
    }
    let Some(read) = python("vtk", VTK_READER, &vtk) else {
        return;
    };
    let read = read.as_array().unwrap();
    assert_eq!(read.len(), 2 * want.len());
    let n = Snapshot::load(&bed).unwrap().particles.len();
    for ds in read {
        assert_eq!(ds["errors"], Value::Array(vec![]), "{}", ds["file"]);
        close_all(
            &ds["field_data"]["TimeValue"],
            [ds["timestep"].as_f64().unwrap()],
            0.0,
            "time",
        );
        let cells = ds["cells"].as_array().unwrap().len();
        match ds["part"].as_u64() {
            Some(0) => assert_eq!(cells, n),
            _ => assert!(cells > 100, "{cells} contacts"),
        }
    }
}

/// A run resumed from its checkpoint into the folder of the interrupted run (a plan's
/// task): the index keeps the frames up to the checkpoint, and the folder ends up as the
/// uninterrupted run's, file for file and byte for byte; the index lists only files that
/// are there at every stop.
#[test]
fn a_resumed_run_continues_the_vtk_series_of_its_folder() {
    let dir = scene::scratch("export-resume");
    let s = states();
    let mut params = s.params.clone();
    params.record.vtk_every = 2;
    let bed = Snapshot::from_bytes(&s.bed, "bed")
        .unwrap()
        .into_simulation();
    let dt = params.derived().dt;
    let steps = |t: f64| (t / dt).round() as u64;
    let (a_dir, b_dir) = (dir.join("a"), dir.join("b"));
    let ckpt = dir.join("a.ckpt");
    let mut a = Session::new(params, bed, None, None)
        .with_checkpoints(ckpt.clone())
        .with_vtk(a_dir.clone());
    assert!(a.run_until(steps(0.01)).unwrap());
    let saved = dir.join("mid.ckpt");
    std::fs::copy(&ckpt, &saved).unwrap();
    // Frames beyond the checkpoint, as a killed run leaves them.
    assert!(a.run_until(steps(0.016)).unwrap());
    std::fs::create_dir_all(&b_dir).unwrap();
    for e in std::fs::read_dir(&a_dir).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), b_dir.join(e.file_name())).unwrap();
    }
    let before = index(&b_dir);
    assert!(before.iter().all(|(_, f)| b_dir.join(f).is_file()));
    assert!(a.run_until(steps(0.02)).unwrap());

    let snap = Snapshot::load(&saved).unwrap();
    let resumed_at = snap.time;
    assert!(before.iter().any(|(t, _)| *t > resumed_at));
    let mut b = Session::resume(snap, None, None)
        .unwrap()
        .with_checkpoints(dir.join("b.ckpt"))
        .with_vtk(b_dir.clone());
    assert!(b.run_until(steps(0.012)).unwrap());
    let partway = index(&b_dir);
    assert!(
        partway
            .iter()
            .all(|(t, f)| *t <= b.sim.time && b_dir.join(f).is_file())
    );
    assert!(b.run_until(steps(0.02)).unwrap());

    let full = index(&a_dir);
    assert!(full.len() >= 4, "{full:?}");
    assert_eq!(index(&b_dir), full);
    let mut names: Vec<_> = std::fs::read_dir(&a_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 2 * full.len() + 1);
    for name in names {
        assert_eq!(
            std::fs::read(a_dir.join(&name)).unwrap(),
            std::fs::read(b_dir.join(&name)).unwrap(),
            "{name:?}"
        );
    }
}

/// Refused exports exit 2, name what is wrong and write nothing: an unknown format, a
/// state that is not there (also after a good one: every state is read before anything
/// is written), an output folder that holds files; `record.vtk_every` takes counts only.
#[test]
fn refused_exports_exit_2_and_write_nothing() {
    let dir = scene::scratch("export-refused");
    let paths = write_states(&dir);
    let out = dir.join("out");
    let missing = dir.join("missing.state");
    let cases: [(Vec<PathBuf>, &str, &str); 3] = [
        (vec![paths[0].clone()], "vtu", "--format"),
        (vec![missing.clone()], "vtk", "missing.state"),
        (
            vec![paths[0].clone(), missing.clone()],
            "lammps-dump",
            "missing.state",
        ),
    ];
    for (states, format, named) in cases {
        let o = export(&states, format, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(named), "{}", text(&o));
        assert!(!out.exists(), "{format}: nothing written");
    }
    // A folder with files is kept, unless --overwrite.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    let o = export(&paths[..1], "vtk", &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--overwrite"), "{}", text(&o));
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    let o = export(&paths[..1], "vtk", &out, &["--overwrite"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("frames.pvd").is_file() && out.join("notes.txt").is_file());

    let preset = scene::write_preset(&states().params, &dir);
    for bad in ["-1", "1.5"] {
        let o = Command::new(env!("CARGO_BIN_EXE_shearband"))
            .args(["run", "--no-record", "--preset"])
            .arg(&preset)
            .args(["--set", &format!("record.vtk_every={bad}")])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("vtk_every"), "{}", text(&o));
    }
    assert!(
        !dir.join("recordings").exists(),
        "a refused run writes nothing"
    );
}
