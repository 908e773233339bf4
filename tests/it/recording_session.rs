//! End-to-end recordings of real (tiny) runs, read back with Rerun's own decoder.

use std::io::Write;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::rrd::read_rrd;
use crate::common::scene;
use shearband::prepare::prepare_bed;
use shearband::recording::{Recorder, Sink};
use shearband::session::{Control, Session};

/// Runs the tiny scene for `duration` with adhesion `kc`, recording to `name`.rrd in a
/// scratch folder (returned first: it lives as long as the caller keeps it).
fn record(kc: f64, duration: f64, name: &str) -> (scene::Scratch, std::path::PathBuf, usize, f64) {
    let mut params = scene::tiny_params();
    params.material.kc = kc;
    let dir = scene::scratch(name);
    let path = dir.join(format!("{name}.rrd"));
    let (bed, _) = prepare_bed(&params);
    let mobile = bed.particles.mobile_count();
    let outer = bed.cell.outer_radius;
    let session_dt = params.derived().dt;
    let recorder = Recorder::start(Sink::File(path.clone()), "shearband-test").unwrap();
    let mut session = Session::new(params, bed, Some(recorder), None);
    session.apply(Control::Run(duration)).unwrap();
    let summary = session.finish().unwrap();
    let dt = session_dt;
    let every = (0.002 / dt).round() as u64;
    let steps = (duration / dt).round() as u64;
    assert_eq!(summary.frames_skipped + summary.frames_sent, steps / every);
    (dir, path, mobile, outer)
}

#[test]
fn recording_of_a_cohesionless_run() {
    let (_dir, path, mobile, outer) = record(0.0, 0.03, "kc0");
    let rrd = read_rrd(&path).unwrap();
    assert!(rrd.complete(), "the finished recording decodes to its end");
    for p in [
        "particles",
        "forces/positive",
        "forces/negative",
        "profiles/omega_top",
        "profiles/rc",
        "profiles/width",
        "stats/kinetic_energy",
        "stats/bond_number",
        "cell/inner",
        "cell/outer",
        "cell/split",
        "walls/glued",
        "run/parameters",
        "run/summary",
        "results/summary",
        "results/band_width",
    ] {
        assert!(rrd.has(p), "missing {p}; have {:?}", rrd.paths());
    }
    // One point per mobile particle in every frame, on increasing timelines.
    let rows: Vec<_> = rrd.entity("particles").temporal().collect();
    assert!(rows.len() >= 10, "{} particle frames", rows.len());
    // The radii, which never change, once.
    let radii: Vec<_> = rrd
        .entity("particles")
        .static_rows()
        .filter_map(|r| r.radii.clone())
        .collect();
    assert_eq!(radii.len(), 1);
    assert_eq!(radii[0].len(), mobile);
    let mut last = (f64::NEG_INFINITY, i64::MIN);
    for row in &rows {
        assert_eq!(row.positions3d.as_ref().unwrap().len(), mobile);
        assert_eq!(row.colors.as_ref().unwrap().len(), mobile);
        // Hover values: distinct ids, speeds >= 0, one per point.
        let mut ids = row.values["particle_id"].clone();
        ids.sort_by(f64::total_cmp);
        ids.dedup();
        assert_eq!(ids.len(), mobile);
        assert_eq!(row.values["azimuthal_rate_m_per_s"].len(), mobile);
        assert!(row.values["speed_m_per_s"].iter().all(|&v| v >= 0.0));
        let (t, s) = (row.sim_time.unwrap(), row.step.unwrap());
        assert!(
            t > last.0 && s > last.1,
            "timelines must increase: {t} after {}",
            last.0
        );
        last = (t, s);
    }
    // The (r, z) fields: images of the bins (and the colour bar) from the start of the
    // averaging window, every frame after it; the band's rows drawn over ω/Ω.
    for q in ["omega", "volume_fraction", "pressure"] {
        let images: Vec<_> = rrd
            .entity(&format!("fields/{q}/image"))
            .temporal()
            .filter_map(|r| r.image_size)
            .collect();
        assert!(images.len() >= 4, "{q}: {} images", images.len());
        assert!(
            images
                .iter()
                .all(|&s| s == images[0] && s[0] > 3 && s[1] > 1)
        );
        let bar = rrd
            .entity(&format!("fields/{q}/bar"))
            .temporal()
            .last()
            .unwrap();
        assert_eq!(bar.labels.as_ref().unwrap().len(), 2);
        let band = rrd
            .entity(&format!("fields/{q}/band"))
            .temporal()
            .last()
            .unwrap();
        assert_eq!(
            band.strips2d.as_ref().unwrap().len(),
            3,
            "Rc, Rc − W, Rc + W"
        );
    }
    // The layout: the 3D views open on an eye outside the cell, looking at its middle.
    let eyes: Vec<_> = rrd
        .blueprint
        .iter()
        .filter(|(p, _)| p.ends_with("EyeControls3D"))
        .flat_map(|(_, e)| {
            e.rows
                .iter()
                .filter_map(|r| Some((r.positions3d.clone()?, r.look_target?)))
        })
        .collect();
    assert_eq!(eyes.len(), 2, "two 3D views with an eye");
    for (eye, target) in eyes {
        let [x, y, z] = eye[0];
        assert!(
            y < 0.0 && z > target[2],
            "eye at {eye:?}, looking at {target:?}"
        );
        // Looking at the middle of the wedge's gap from further away than the cell is large.
        let r = (target[0] * target[0] + target[1] * target[1]).sqrt() as f64;
        assert!(r > 0.2 * outer && r < outer, "target {target:?}");
        let d =
            ((x - target[0]).powi(2) + (y - target[1]).powi(2) + (z - target[2]).powi(2)).sqrt();
        assert!(f64::from(d) > outer, "eye {d} m from its target");
    }
    let views: Vec<String> = rrd
        .blueprint
        .values()
        .flat_map(|e| e.rows.iter().filter_map(|r| r.text.clone()))
        .collect();
    for name in [
        "particles (Fig. 4 classes)",
        "force network (Fig. 8)",
        "ω/Ω(r, z) with Rc ± W (Figs. 5-7)",
    ] {
        assert!(
            views.iter().any(|v| v == name),
            "no view {name:?} in {views:?}"
        );
    }
    // No adhesion, no attractive contact: the negative network stays empty.
    let negative: usize = rrd
        .entity("forces/negative")
        .temporal()
        .map(|r| r.strips3d.as_ref().map_or(0, Vec::len))
        .sum();
    let positive: usize = rrd
        .entity("forces/positive")
        .temporal()
        .map(|r| r.strips3d.as_ref().map_or(0, Vec::len))
        .sum();
    assert_eq!(negative, 0);
    assert!(positive > 1000, "positive network has {positive} segments");
    // The surface profile is a fraction of the wall rotation.
    let profile = rrd.entity("profiles/omega_top").temporal().last().unwrap();
    let measured = &profile.strips2d.as_ref().unwrap()[0];
    assert!(measured.len() > 5);
    // Values are fractions of Ω up to the noise of a shallow 450-particle bed after 0.03 s
    // (a few particles per bin, start-up transients): the inner part rests, the outer
    // part turns with the wall.
    for [_, w] in measured {
        assert!((-0.3f32..=1.3).contains(w), "omega/Omega = {w}");
    }
    let n = measured.len();
    let inner: f32 = measured[..n / 3].iter().map(|p| p[1]).sum::<f32>() / (n / 3) as f32;
    let edge: f32 = measured[n - 2..].iter().map(|p| p[1]).sum::<f32>() / 2.0;
    assert!(inner < 0.2, "inner third turns at {inner} Omega");
    assert!(edge > 0.7, "outer edge turns at {edge} Omega");
    // The fitted band centre lies inside the cell (profiles/rc is in mm).
    let rc = rrd.entity("profiles/rc").scalar_series();
    let (_, _, rc_mm) = *rc.last().expect("a band fit");
    assert!(rc_mm > 0.0147e3 && rc_mm < outer * 1e3, "Rc = {rc_mm} mm");
}

#[test]
fn cohesion_fills_both_networks() {
    let (_dir, path, _, _) = record(100.0, 0.03, "kc100");
    let rrd = read_rrd(&path).unwrap();
    for sign in ["forces/positive", "forces/negative"] {
        let segments: usize = rrd
            .entity(sign)
            .temporal()
            .map(|r| r.strips3d.as_ref().map_or(0, Vec::len))
            .sum();
        assert!(segments > 0, "{sign} is empty with kc = 100");
        // The parts of each contact's normal force: elastic-plastic >= 0 and cohesive <= 0
        // add up to the hysteretic force f; f < 0 only where cohesive.
        for row in rrd.entity(sign).temporal() {
            let v = &row.values;
            let f = &v["normal_force_N"];
            assert_eq!(f.len(), row.strips3d.as_ref().unwrap().len());
            for k in 0..f.len() {
                let (ep, coh) = (v["elastic_plastic_force_N"][k], v["cohesive_force_N"][k]);
                assert!(ep >= 0.0 && coh <= 0.0);
                assert_eq!(ep + coh, f[k]);
                assert!(v["overlap_m"][k] > 0.0);
            }
        }
    }
    let attractive = rrd.entity("stats/attractive_fraction").scalar_series();
    assert!(attractive.iter().any(|(_, _, f)| *f > 0.0));
}

#[test]
fn interactive_session_records_both_segments() {
    let mut params = scene::tiny_params();
    params.material.kc = 0.0;
    let dir = scene::scratch("interactive");
    let preset = scene::write_preset(&params, &dir);
    let out = dir.join("live.rrd");
    let mut child = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "interactive",
            "--preset",
            preset.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(&dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let script = "run 0.01\nset kc abc\nfly away\nset kc 100\nrun 0.01\nstatus\nquit\n";
    child
        .stdin
        .take()
        .unwrap()
        .write_all(script.as_bytes())
        .unwrap();
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    // run, error, error, set, run, status
    assert_eq!(lines.len(), 6, "{stdout}");
    assert!(
        lines[1].starts_with("error: set kc") && lines[2].starts_with("error: unknown command")
    );
    assert!(lines[5].contains("kc = 100 N/m"), "{}", lines[5]);

    let rrd = read_rrd(&out).unwrap();
    let docs: Vec<String> = rrd
        .entity("run/parameters")
        .temporal()
        .filter_map(|r| r.text.clone())
        .collect();
    assert_eq!(docs.len(), 2, "two segments: {docs:?}");
    // Each document sits at its segment's first step: 0, then the step where `run` resumed.
    let steps: Vec<i64> = rrd
        .entity("run/parameters")
        .temporal()
        .filter_map(|r| r.step)
        .collect();
    let dt = params.derived().dt;
    assert_eq!(steps, vec![0, (0.01 / dt).round() as i64], "segment steps");
    assert!(
        docs[0].contains("kc=0 N/m") && docs[1].contains("kc=100 N/m"),
        "{docs:?}"
    );
    let bo = rrd.entity("stats/bond_number").scalar_series();
    let (first, last) = (bo.first().unwrap().2, bo.last().unwrap().2);
    assert_eq!(first, 0.0);
    assert!(last > 1.0, "Bo after kc = 100: {last}");

    // `quit` writes the outputs a run writes, beside the recording: the final state and
    // the results folder with the last segment's parameters.
    let results = dir.join("live.results");
    for file in ["results.json", "run.json", "provenance.json", "params.toml"] {
        assert!(results.join(file).is_file(), "{file} missing");
    }
    let cost: shearband::trade::RunCost =
        serde_json::from_str(&std::fs::read_to_string(results.join("run.json")).unwrap()).unwrap();
    assert_eq!(
        (cost.kc, cost.steps),
        (100.0, 2 * (0.01 / dt).round() as u64)
    );
    let state = shearband::snapshot::Snapshot::load(&dir.join("live.state")).unwrap();
    assert_eq!(state.steps, cost.steps);
    assert!(String::from_utf8_lossy(&output.stderr).contains("final state: "));
}

/// Starts a long run of the tiny scene and waits until its recording holds some frames.
/// Returns the scratch folder (kept while the caller holds it), the child, the recording
/// and the checkpoint.
fn start_long_run(
    name: &str,
) -> (
    scene::Scratch,
    std::process::Child,
    std::path::PathBuf,
    std::path::PathBuf,
) {
    let mut params = scene::tiny_params();
    params.drive.duration = 100.0;
    let dir = scene::scratch(name);
    let preset = scene::write_preset(&params, &dir);
    let out = dir.join("long.rrd");
    let child = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "run",
            "--preset",
            preset.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let ckpt = out.with_extension("ckpt");
    let t0 = Instant::now();
    while !(ckpt.exists() && std::fs::metadata(&out).map_or(0, |m| m.len()) > 400_000) {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run never got going"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_millis(500));
    (dir, child, out, ckpt)
}

fn signal(child: &std::process::Child, name: &str) {
    let status = Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn ctrl_c_flushes_checkpoints_and_exits_130() {
    let (_dir, mut child, out, ckpt) = start_long_run("sigint");
    signal(&child, "-INT");
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    let rrd = read_rrd(&out).unwrap();
    assert!(rrd.complete(), "a flushed recording decodes to its end");
    assert!(rrd.has("run/summary"));
    let resumed = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "run",
            "--resume",
            ckpt.to_str().unwrap(),
            "--duration",
            "0.05",
            "--no-record",
        ])
        .current_dir(out.parent().unwrap())
        .output()
        .unwrap();
    // The checkpoint is past 0.05 s? Then there is nothing left to run; either way it loads.
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
}

#[test]
fn a_killed_run_leaves_a_readable_recording_and_a_checkpoint() {
    let (_dir, mut child, out, ckpt) = start_long_run("sigkill");
    signal(&child, "-KILL");
    child.wait().unwrap();
    let rrd = read_rrd(&out).unwrap();
    let frames = rrd.entity("particles").temporal().count();
    assert!(frames >= 5, "only {frames} frames survived");
    let snap = shearband::snapshot::Snapshot::load(&ckpt).unwrap();
    let t = snap.time;
    let resumed = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "run",
            "--resume",
            ckpt.to_str().unwrap(),
            "--duration",
            &format!("{}", t + 0.004),
            "--out",
            "resumed.rrd",
        ])
        .current_dir(out.parent().unwrap())
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    // Both files are one recording in the viewer: the same id, named after the run.
    let again = read_rrd(&out.with_file_name("resumed.rrd")).unwrap();
    assert!(rrd.recording_id.is_some());
    assert_eq!(again.recording_id, rrd.recording_id);
    let id = rrd.recording_id.clone().unwrap();
    assert!(id.starts_with("tiny-kc50-omega"), "{id}");
    assert!(rrd.has("__properties"), "{:?}", rrd.paths());
}

/// A run without a recording writes its state, results and checkpoint under its own name,
/// so a check run (`--no-record`) after a recorded run leaves the recorded run's outputs
/// as they were.
#[test]
fn an_unrecorded_run_leaves_the_recorded_runs_outputs_alone() {
    let params = scene::tiny_params();
    let dir = scene::scratch("unrecorded");
    let preset = scene::write_preset(&params, &dir);
    let run = |extra: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_shearband"))
            .args(["run", "--preset", preset.to_str().unwrap()])
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{stderr}");
        stderr
    };
    let stem = dir.join(format!("recordings/tiny-kc{}", params.material.kc));
    let file = |suffix: &str| std::path::PathBuf::from(format!("{}{suffix}", stem.display()));
    let outputs = [".rrd", ".state", ".ckpt", ".results/run.json"];
    run(&["--duration", "0.01"]);
    let recorded = outputs.map(|s| std::fs::read(file(s)).unwrap_or_else(|e| panic!("{s}: {e}")));
    let stderr = run(&["--duration", "0.02", "--no-record"]);
    for (s, before) in outputs.iter().zip(&recorded) {
        assert_eq!(
            &std::fs::read(file(s)).unwrap(),
            before,
            "{s} was overwritten"
        );
    }
    // The unrecorded run's own outputs: a state 0.02 s in, not the recorded run's 0.01 s.
    let state = file("-unrecorded.state");
    let name = state.file_name().unwrap().to_str().unwrap();
    assert!(
        stderr.contains(name),
        "the run names its state file: {stderr}"
    );
    let later = shearband::snapshot::Snapshot::load(&state).unwrap();
    let earlier = shearband::snapshot::Snapshot::load(&file(".state")).unwrap();
    let dt = params.derived().dt;
    assert!(
        (later.time - earlier.time - 0.01).abs() < 1.5 * dt,
        "{} {}",
        later.time,
        earlier.time
    );
    assert!(file("-unrecorded.results/run.json").exists());
    assert!(!file("-unrecorded.rrd").exists());
}

/// `run --web`: the page is served while the tiny run shears, the same stream is saved to
/// `<preset>-kc<kc>-live.rrd`, and after the run the viewer goes on serving it until Ctrl-C,
/// which then ends the process normally.
#[test]
fn a_web_run_serves_the_viewer_saves_the_stream_and_serves_on_until_ctrl_c() {
    use crate::common::http::{free_port, http_get};
    let mut params = scene::tiny_params();
    params.drive.duration = 0.05;
    let dir = scene::scratch("web-run");
    let preset = scene::write_preset(&params, &dir);
    let (web_port, grpc_port) = (free_port(), free_port());
    let mut child = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args(["run", "--preset", preset.to_str().unwrap(), "--web"])
        .args(["--web-port", &web_port.to_string()])
        .args(["--grpc-port", &grpc_port.to_string()])
        .current_dir(&dir)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = crate::common::bin::StderrLines::of(&mut child);
    let opened = stderr.wait_for("web viewer: open");
    assert!(
        opened.contains(&format!(
            "http://127.0.0.1:{web_port}/?url=rerun%2Bhttp://127.0.0.1:{grpc_port}/proxy"
        )),
        "{opened}"
    );
    assert!(http_get(web_port, "/").starts_with(b"HTTP/1.1 200"));
    stderr.wait_for("goes on serving it");
    let page = http_get(web_port, "/");
    assert!(page.starts_with(b"HTTP/1.1 200"), "served after the run");
    let saved = dir.join(format!(
        "recordings/{}-kc{}-live.rrd",
        params.name, params.material.kc
    ));
    let rrd = read_rrd(&saved).unwrap();
    assert!(rrd.complete(), "{:?}", rrd.error);
    assert!(
        rrd.entity("particles").temporal().count() > 0,
        "frames saved"
    );
    stream_delivers_the_saved_frames(grpc_port, &dir, &rrd);
    signal(&child, "-INT");
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
}

/// The gRPC stream that the web page reads delivers the run's frames: Rerun's own client
/// (`rerun download`, the binary of the Python SDK `rerun-sdk`) pulls it into a file, whose
/// last particle frame equals the saved recording's. Skipped (said) without that binary,
/// unless `SHEARBAND_REQUIRE_PY=1`.
fn stream_delivers_the_saved_frames(
    grpc_port: u16,
    dir: &std::path::Path,
    saved: &crate::common::rrd::Rrd,
) {
    let out = dir.join("downloaded");
    let url = format!("rerun+http://127.0.0.1:{grpc_port}/proxy");
    // The SDK's own binary (so that killing it ends the client, not a wrapper), else PATH's.
    let bundled = Command::new("python3")
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .filter(|p| std::path::Path::new(p).exists());
    let spawned = Command::new(bundled.as_deref().unwrap_or("rerun"))
        .args(["download", &url, "-o", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn();
    let mut client = match spawned {
        Ok(c) => c,
        Err(e) => {
            assert!(
                std::env::var("SHEARBAND_REQUIRE_PY").as_deref() != Ok("1"),
                "SHEARBAND_REQUIRE_PY=1, but the `rerun` command cannot start: {e}"
            );
            eprintln!("skipped: no `rerun` command to read the gRPC stream ({e})");
            return;
        }
    };
    let last = |rrd: &crate::common::rrd::Rrd| {
        rrd.entity("particles")
            .temporal()
            .filter_map(|r| Some((r.step?, r.positions3d.clone()?)))
            .last()
    };
    let want = last(saved).expect("a saved frame");
    let t0 = Instant::now();
    let mut got = None;
    // The stream goes on (the viewer serves on): read the file as it grows.
    while t0.elapsed() < Duration::from_secs(120) && got.as_ref() != Some(&want) {
        std::thread::sleep(Duration::from_millis(500));
        let file = std::fs::read_dir(&out)
            .ok()
            .and_then(|mut d| d.find_map(|e| e.ok().map(|e| e.path())));
        if let Some(rrd) = file.and_then(|f| read_rrd(&f).ok()) {
            got = last(&rrd);
        }
    }
    let _ = client.kill();
    let _ = client.wait();
    let got = got.expect("the stream delivered no particle frame");
    assert_eq!(got.0, want.0, "last step streamed");
    assert_eq!(got.1, want.1, "last frame's positions");
}
