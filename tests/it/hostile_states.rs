//! Damaged, inconsistent and crafted state files are refused with a typed error naming what
//! is wrong, never with a panic or an unbounded allocation, and the command line turns the
//! refusal into exit code 2 before it writes anything.
//!
//! The fuzz test mutates the payload of a bed and of a checkpoint (random bytes, runs of
//! 0xFF or 0x00 over the length fields and elsewhere, swapped columns and sections, cut or
//! doubled sections) and recomputes the checksum, so that every case reaches the decoder
//! and the state checks. `SHEARBAND_FUZZ_CASES` sets the number of cases (2 000 by
//! default; docs/architecture.md gives the long run).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;
use std::time::Instant;

use crate::common::scene;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use shearband::measure::fields::{FieldAverage, Grid};
use shearband::params::Params;
use shearband::prepare::{bed_height, prepare_bed};
use shearband::session::Session;
use shearband::snapshot::{FORMAT_VERSION, Snapshot, SnapshotError, fnv1a};

/// Counts the bytes this thread holds, and their peak since [`reset_peak`]: the decoder and
/// the checks run on the test's thread, so the count is theirs.
struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn track(delta: isize) {
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            track(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        track(-(layout.size() as isize));
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            track(layout.size() as isize);
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            track(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Starts a new peak at what the thread holds now; returns that.
fn reset_peak() -> isize {
    let live = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(live));
    live
}

fn peak() -> isize {
    PEAK.with(Cell::get)
}

/// The tiny scene in a narrower wedge (about 250 particles), averaging from the start and
/// with a frame every few steps, so that a checkpoint of a short run holds a surface
/// profile and fields.
fn fuzz_params() -> Params {
    let mut p = scene::tiny_params();
    p.name = "fuzz".into();
    p.cell.opening_angle_deg = 24.0;
    p.cell.fill_height = 0.008;
    p.record.average_after = 0.0;
    p.record.frames_per_second = 5000.0;
    // Bins of four diameters: a checkpoint's fields hold a few thousand values, so that
    // the cases stay fast.
    p.record.field_bin = 4.0;
    p.validate().expect("fuzz preset is valid");
    p
}

struct States {
    params: Params,
    bed: Vec<u8>,
    checkpoint: Vec<u8>,
}

/// A settled bed and a checkpoint of a short run on it, encoded.
fn states() -> &'static States {
    static STATES: OnceLock<States> = OnceLock::new();
    STATES.get_or_init(|| {
        let params = fuzz_params();
        let (bed, _) = prepare_bed(&params);
        let bed_bytes = Snapshot::of(&bed).to_bytes();
        let mut session = Session::new(params.clone(), bed, None, None);
        assert!(session.run_for(0.004).unwrap());
        let dir = scene::scratch("fuzz-checkpoint");
        let path = dir.join("run.ckpt");
        session.checkpoint_to(&path).unwrap();
        let checkpoint = std::fs::read(&path).unwrap();
        let snap = Snapshot::from_bytes(&checkpoint, "run.ckpt").unwrap();
        let run = snap.session.as_ref().unwrap();
        assert!(run.profile.len() > 2, "the profile holds snapshots");
        assert!(run.fields.as_ref().is_some_and(|f| f.snapshots > 2));
        States {
            params,
            bed: bed_bytes,
            checkpoint,
        }
    })
}

const HEADER: usize = 28;

/// A state file around `payload`, with its length and checksum (the layout of
/// `shearband::snapshot`).
fn framed(payload: &[u8]) -> Vec<u8> {
    let mut out = b"SHEARBND".to_vec();
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

fn encoded_len<T: Serialize + ?Sized>(v: &T) -> usize {
    postcard::to_stdvec(v).unwrap().len()
}

/// Where the payload's sequences start (each with its length, a varint): the particle
/// columns, the contacts and, in a checkpoint, the preset name and the profile's
/// snapshots. Also the columns' extents, for swapping whole columns.
struct Sections {
    lengths: Vec<usize>,
    columns: Vec<(usize, usize)>,
}

fn layout(s: &Snapshot) -> Sections {
    let p = &s.particles;
    let mut at = encoded_len(&(
        &s.cell, &s.law, &s.env, s.dt, s.time, s.steps, s.rebuilds, s.skin,
    ));
    let prefix = encoded_len(&(p.len() as u64)); // the varint of n, as postcard writes usize
    let columns = [
        encoded_len(&p.pos),
        encoded_len(&p.vel),
        encoded_len(&p.ang_vel),
        encoded_len(&p.force),
        encoded_len(&p.torque),
        encoded_len(&p.radius),
        encoded_len(&p.mass),
        encoded_len(&p.kind),
        encoded_len(&p.wall_contacts),
        encoded_len(&p.id),
    ];
    let (mut lengths, mut extents) = (Vec::new(), Vec::new());
    for len in columns {
        lengths.push(at);
        extents.push((at + prefix, len - prefix));
        at += len;
    }
    lengths.push(at);
    at += encoded_len(&s.contacts);
    if let Some(run) = &s.session {
        at += 1; // Some
        lengths.push(at);
        at += encoded_len(&run.params);
        let mut cleared = run.profile.clone();
        cleared.clear();
        lengths.push(at + encoded_len(&cleared) - 1);
    }
    Sections {
        lengths,
        columns: extents,
    }
}

/// Mutates `payload` one of seven ways; says how, for the failure message.
fn mutate(payload: &mut Vec<u8>, layout: &Sections, rng: &mut impl Rng) -> String {
    let n = payload.len();
    match rng.random_range(0..7) {
        0 => {
            let count = rng.random_range(1..=8);
            for _ in 0..count {
                let k = rng.random_range(0..n);
                payload[k] = rng.random();
            }
            format!("{count} random bytes")
        }
        1 => {
            let at = layout.lengths[rng.random_range(0..layout.lengths.len())];
            let byte = if rng.random_bool(0.8) { 0xFF } else { 0x00 };
            let len = rng.random_range(1..=12).min(n - at);
            payload[at..at + len].fill(byte);
            format!("{len} bytes of {byte:#04x} over the length field at {at}")
        }
        2 => {
            let at = rng.random_range(0..n);
            let byte = if rng.random_bool(0.8) { 0xFF } else { 0x00 };
            let len = rng.random_range(1..=16).min(n - at);
            payload[at..at + len].fill(byte);
            format!("{len} bytes of {byte:#04x} at {at}")
        }
        3 => {
            let len = rng.random_range(1..=64).min(n / 2);
            let a = rng.random_range(0..=n - 2 * len);
            let b = rng.random_range(a + len..=n - len);
            let (left, right) = payload.split_at_mut(b);
            left[a..a + len].swap_with_slice(&mut right[..len]);
            format!("{len} bytes at {a} and {b} swapped")
        }
        4 => {
            // Columns of the same size: the five vectors, or radius and mass.
            let (i, j) = if rng.random_bool(0.7) {
                let i = rng.random_range(0..5);
                (i, (i + rng.random_range(1..5)) % 5)
            } else {
                (5, 6)
            };
            let ((a, len), (b, _)) = (layout.columns[i], layout.columns[j]);
            let (lo, hi) = (a.min(b), a.max(b));
            let (left, right) = payload.split_at_mut(hi);
            left[lo..lo + len].swap_with_slice(&mut right[..len]);
            format!("particle columns {i} and {j} swapped")
        }
        5 => {
            let at = rng.random_range(0..n);
            let len = rng.random_range(1..=32).min(n - at);
            payload.drain(at..at + len);
            format!("{len} bytes at {at} cut")
        }
        _ => {
            let at = rng.random_range(0..n);
            let len = rng.random_range(1..=32).min(n - at);
            let copy: Vec<u8> = payload[at..at + len].to_vec();
            payload.splice(at..at, copy);
            format!("{len} bytes at {at} doubled")
        }
    }
}

/// Uses an accepted state as `analyze` and `run --resume` would: builds the simulation,
/// averages fields over it and steps it; a checkpoint is resumed up to its next frame
/// (which may stop the run with a typed instability).
fn use_state(snap: Snapshot) {
    if snap.session.is_some() {
        let mut session = Session::resume(snap, None, None).expect("a checkpoint resumes");
        // Up to the next frame, or 20 steps if frames are further apart.
        let fps = session.params.record.frames_per_second;
        let every = ((1.0 / fps) / session.sim.dt).round().clamp(1.0, 1e9) as u64;
        let steps = session.sim.steps;
        let _ = session.run_until(steps + (every - steps % every).min(20));
        let _ = session.results();
        return;
    }
    // As `analyze` does, then a few steps (which the health check of a run would watch).
    let mut sim = snap.into_simulation();
    let a0 = sim.particles.radius.iter().sum::<f64>() / sim.particles.len() as f64;
    let grid = Grid::new(&sim, 2.0 * a0, bed_height(&sim.particles));
    let mut avg = FieldAverage::new(grid, false);
    avg.accumulate(&sim);
    let _ = avg.fields();
    sim.run_steps(3);
    let _ = sim.energies();
}

#[derive(Debug, Default)]
struct Tally {
    accepted: usize,
    decode: usize,
    inconsistent: usize,
    /// Largest allocation peak of a load over its file's size.
    worst_ratio: f64,
    /// Wall time of the loads, and of using the accepted states \[s\].
    loading: f64,
    using: f64,
    /// Refusals by what the decoder said or by the first finding, numbers left out.
    reasons: std::collections::BTreeMap<String, usize>,
}

/// A message without its numbers and what follows its first colon: its kind.
fn kind_of(message: &str) -> String {
    let head = message.split(':').next().unwrap_or(message);
    let mut kind = String::new();
    for word in head.split_whitespace() {
        let numeric = word.chars().any(|c| c.is_ascii_digit());
        kind.push_str(if numeric { "#" } else { word });
        kind.push(' ');
    }
    kind.trim_end().to_string()
}

#[test]
fn mutated_payloads_load_as_valid_states_or_typed_errors() {
    let cases: usize = std::env::var("SHEARBAND_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    let base = states();
    let bases: Vec<(&str, &[u8], Sections)> =
        [("bed", &base.bed), ("checkpoint", &base.checkpoint)]
            .into_iter()
            .map(|(name, bytes)| {
                let snap = Snapshot::from_bytes(bytes, name).unwrap();
                let l = layout(&snap);
                // The layout is the encoder's: each particle column starts with the count.
                let n = postcard::to_stdvec(&(snap.particles.len() as u64)).unwrap();
                for &at in &l.lengths[..10] {
                    assert_eq!(&bytes[HEADER + at..HEADER + at + n.len()], &n[..], "{name}");
                }
                (name, &bytes[HEADER..], l)
            })
            .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let mut tally = Tally::default();
    let t0 = Instant::now();
    for case in 0..cases {
        let (name, payload, l) = &bases[case % 2];
        let mut mutated = payload.to_vec();
        let mutation = mutate(&mut mutated, l, &mut rng);
        let file = framed(&mutated);
        let label = format!("{name} case {case} ({mutation})");
        let t = Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let start = reset_peak();
            let loaded = Snapshot::from_bytes(&file, "fuzz.state");
            let used = (peak() - start).max(0) as f64;
            (loaded, used)
        }));
        let (loaded, used) = outcome.unwrap_or_else(|_| panic!("{label}: loading panicked"));
        tally.loading += t.elapsed().as_secs_f64();
        // Decoding, the checks and their scratch stay within a small multiple of the file.
        let ratio = used / file.len() as f64;
        tally.worst_ratio = tally.worst_ratio.max(ratio);
        assert!(
            used <= 32.0 * file.len() as f64 + 4e6,
            "{label}: loading a {} byte file held {used} bytes",
            file.len()
        );
        match loaded {
            Ok(snap) => {
                assert_eq!(snap.check(), Ok(()), "{label}");
                tally.accepted += 1;
                let t = Instant::now();
                let usable = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    use_state(snap);
                }));
                tally.using += t.elapsed().as_secs_f64();
                assert!(usable.is_ok(), "{label}: an accepted state panicked in use");
            }
            Err(SnapshotError::Decode { message, .. }) => {
                tally.decode += 1;
                *tally
                    .reasons
                    .entry(format!("decode: {}", kind_of(&message)))
                    .or_default() += 1;
            }
            Err(SnapshotError::Inconsistent { findings, .. }) => {
                assert!(findings.total >= 1 && !findings.listed.is_empty());
                tally.inconsistent += 1;
                *tally
                    .reasons
                    .entry(format!("inconsistent: {}", kind_of(&findings.listed[0])))
                    .or_default() += 1;
            }
            Err(e) => panic!("{label}: unexpected error {e}"),
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    eprintln!(
        "{cases} cases in {seconds:.2} s ({:.2} s loading, {:.2} s using the accepted): {} \
         accepted (valid), {} refused by the decoder, {} refused as inconsistent; largest \
         allocation peak of a load {:.1}x its file",
        tally.loading,
        tally.using,
        tally.accepted,
        tally.decode,
        tally.inconsistent,
        tally.worst_ratio
    );
    let mut reasons: Vec<_> = tally.reasons.iter().collect();
    reasons.sort_by_key(|(_, n)| std::cmp::Reverse(**n));
    for (reason, n) in reasons.iter().take(25) {
        eprintln!("{n:>7}  {reason}");
    }
    assert_eq!(tally.accepted + tally.decode + tally.inconsistent, cases);
    // Every kind of outcome occurs: the mutations reach the decoder and the checks.
    if cases >= 200 {
        assert!(tally.accepted > cases / 20, "{tally:?}");
        assert!(tally.decode > cases / 20, "{tally:?}");
        assert!(tally.inconsistent > cases / 20, "{tally:?}");
    }
}

/// A checkpoint's decoded state, changed by `edit` and encoded again (a valid checksum).
fn edited(edit: impl FnOnce(&mut Snapshot)) -> Vec<u8> {
    let mut snap = Snapshot::from_bytes(&states().checkpoint, "run.ckpt").unwrap();
    edit(&mut snap);
    snap.to_bytes()
}

/// The error of loading `bytes`, which must be an inconsistency; its message.
fn inconsistency(bytes: &[u8]) -> String {
    match Snapshot::from_bytes(bytes, "edited.ckpt") {
        Err(e @ SnapshotError::Inconsistent { .. }) => e.to_string(),
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

/// Each kind of inconsistency is named, with the item it concerns.
#[test]
fn inconsistent_states_are_refused_naming_what_is_wrong() {
    let n = Snapshot::from_bytes(&states().checkpoint, "run.ckpt")
        .unwrap()
        .particles
        .len();
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        (
            "a short column",
            edited(|s| {
                s.particles.vel.pop();
            }),
            format!("particles.vel has {} entries, particles.pos {n}", n - 1),
        ),
        (
            "a contact beyond the particles",
            edited(|s| s.contacts[0].0.j = n as u32 + 5),
            format!("contact 0 pairs particles {} and {}", s_i(), n + 5),
        ),
        (
            "a repeated identity",
            edited(|s| s.particles.id[1] = s.particles.id[0]),
            "particle 1 repeats identity".into(),
        ),
        (
            "a non-finite position",
            edited(|s| s.particles.pos[3].x = f64::NAN),
            "particle 3 has a non-finite position".into(),
        ),
        (
            "a particle high above the bed",
            edited(|s| s.particles.pos[4].z = 1e6),
            "particle 4 lies at z = 1.0000e6 m".into(),
        ),
        (
            "two particles on one spot",
            edited(|s| s.particles.pos[6] = s.particles.pos[5]),
            "particles 5 and 6 lie 0.000e0 m apart".into(),
        ),
        (
            "a radius outside the preset's range",
            edited(|s| {
                let p = &mut s.particles;
                p.radius[2] *= 2.5;
                p.mass[2] *= 2.5f64.powi(3);
            }),
            "particle 2 has radius".into(),
        ),
        (
            "invalid embedded parameters",
            edited(|s| s.session.as_mut().unwrap().params.material.kp = 1.0),
            "session.params: material.kp = 1: must be >= material.k1".into(),
        ),
        (
            "a history beyond its cap",
            edited(|s| s.contacts[0].1.delta_max = 1.0),
            "contact 0 has δmax = 1.0000e0 m beyond its cap".into(),
        ),
        (
            "a time step the law cannot take",
            edited(|s| s.dt *= 100.0),
            "exceeds the stability limit".into(),
        ),
        (
            "fields of another grid",
            edited(|s| {
                let run = s.session.as_mut().unwrap();
                // One bin short in the first per-bin array, whatever it is called.
                let mut v = serde_json::to_value(run.fields.as_ref().unwrap()).unwrap();
                let per_bin = v
                    .as_object_mut()
                    .unwrap()
                    .values_mut()
                    .find_map(|x| x.as_array_mut().filter(|a| a.len() > 2))
                    .unwrap();
                per_bin.pop();
                run.fields = Some(serde_json::from_value(v).unwrap());
            }),
            "session.fields holds".into(),
        ),
    ];
    for (what, bytes, expected) in cases {
        let message = inconsistency(&bytes);
        assert!(
            message.contains("edited.ckpt is inconsistent") && message.contains(&expected),
            "{what}: {message}"
        );
    }
    // Many findings: the first few are listed and the rest counted.
    let message = inconsistency(&edited(|s| {
        for v in &mut s.particles.vel[..12] {
            v.y = f64::INFINITY;
        }
    }));
    assert!(
        message.contains("(12 findings)") && message.contains("and 7 more"),
        "{message}"
    );
}

/// The first particle of the checkpoint's first contact.
fn s_i() -> u32 {
    Snapshot::from_bytes(&states().checkpoint, "run.ckpt")
        .unwrap()
        .contacts[0]
        .0
        .i
}

/// A length field of all ones declares more elements than memory holds: the decoder
/// refuses it without trying to allocate them.
#[test]
fn a_huge_declared_length_is_refused_without_allocating_it() {
    let bytes = &states().bed;
    let snap = Snapshot::from_bytes(bytes, "bed").unwrap();
    let at = layout(&snap).lengths[0];
    let count = encoded_len(&(snap.particles.len() as u64));
    let mut payload = bytes[HEADER..].to_vec();
    // u64::MAX as a varint: nine bytes of 0xFF and a final 0x01.
    let huge = postcard::to_stdvec(&u64::MAX).unwrap();
    payload.splice(at..at + count, huge);
    let file = framed(&payload);
    let start = reset_peak();
    let e = Snapshot::from_bytes(&file, "huge.bed").unwrap_err();
    let used = peak() - start;
    assert!(matches!(e, SnapshotError::Decode { .. }), "{e}");
    assert!(
        used < 4 * file.len() as isize + (1 << 21),
        "held {used} bytes"
    );
}

/// A state from another preset does not start a run of this one: the bed check names the
/// radii and the cell.
#[test]
fn a_bed_of_another_preset_is_refused_for_a_run() {
    let s = states();
    let snap = Snapshot::from_bytes(&s.bed, "bed").unwrap();
    assert!(snap.check_fits(&s.params, Path::new("fuzz.bed")).is_ok());
    let mut other = s.params.clone();
    other.particles.particle_scale = 1.0;
    other.cell.opening_angle_deg = 30.0;
    let e = snap.check_fits(&other, Path::new("fuzz.bed")).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("outside the preset's range"), "{text}");
    let mut wider = s.params.clone();
    wider.cell.opening_angle_deg = 30.0;
    let text = snap
        .check_fits(&wider, Path::new("fuzz.bed"))
        .unwrap_err()
        .to_string();
    assert!(text.contains("cell.opening"), "{text}");
}

/// `analyze` and `run --resume` refuse a crafted checkpoint with exit code 2 and write
/// nothing; `run --duration` refuses a negative duration of a resumed run alike.
#[test]
fn the_command_line_refuses_a_crafted_state_with_exit_code_2() {
    let dir = scene::scratch("crafted");
    let crafted = dir.join("crafted.ckpt");
    std::fs::write(&crafted, edited(|s| s.contacts[0].0.j = u32::MAX)).unwrap();
    let shearband = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_shearband"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = shearband(&["analyze", "crafted.ckpt", "--out", "analysis"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("crafted.ckpt is inconsistent") && stderr.contains("contact 0 pairs"),
        "{stderr}"
    );
    assert!(!dir.join("analysis").exists(), "nothing is written");

    let out = shearband(&["run", "--resume", "crafted.ckpt", "--no-record"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("contact 0 pairs"), "{stderr}");
    assert!(!dir.join("recordings").exists(), "nothing is written");

    let good = dir.join("good.ckpt");
    std::fs::write(&good, &states().checkpoint).unwrap();
    let out = shearband(&[
        "run",
        "--resume",
        "good.ckpt",
        "--no-record",
        "--duration=-1",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("drive.duration"), "{stderr}");
}
