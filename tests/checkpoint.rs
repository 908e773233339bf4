//! Checkpoints: a resumed run continues bit for bit; damaged files are refused clearly.

mod common;

use common::scene;

use shearband::prepare::prepare_bed;
use shearband::session::Session;
use shearband::snapshot::{Snapshot, SnapshotError};

#[test]
fn resumed_run_matches_the_uninterrupted_run_bit_for_bit() {
    let params = scene::tiny_params();
    let dir = scene::scratch("resume");
    let (bed, _) = prepare_bed(&params);
    let dt = params.derived().dt;
    let mid = (0.01 / dt).round() as u64;
    let end = (0.02 / dt).round() as u64;

    let ckpt = dir.join("a.ckpt");
    let mut a = Session::new(params.clone(), bed, None, None).with_checkpoints(ckpt.clone());
    assert!(a.run_until(mid).unwrap());
    let saved = dir.join("mid.ckpt");
    std::fs::copy(&ckpt, &saved).unwrap();
    assert!(a.run_until(end).unwrap());

    let snap = Snapshot::load(&saved).unwrap();
    assert_eq!(
        snap.steps, mid,
        "the periodic checkpoint lands on the 0.01 s step"
    );
    let mut b = Session::resume(snap, None, None)
        .unwrap()
        .with_checkpoints(dir.join("b.ckpt"));
    assert!(b.run_until(end).unwrap());

    let (pa, pb) = (&a.sim.particles, &b.sim.particles);
    assert_eq!(a.sim.steps, b.sim.steps);
    assert_eq!(a.sim.time.to_bits(), b.sim.time.to_bits());
    assert_eq!(pa.pos, pb.pos, "positions differ");
    assert_eq!(pa.vel, pb.vel, "velocities differ");
    assert_eq!(pa.ang_vel, pb.ang_vel, "angular velocities differ");
    assert_eq!(pa.wall_contacts, pb.wall_contacts, "wall histories differ");
    assert_eq!(
        a.sim.neighbors.active_contacts(),
        b.sim.neighbors.active_contacts(),
        "contact histories differ"
    );
    // Something happened in between: the run is not trivially at rest.
    assert!(a.sim.neighbors.active_contacts().len() > 100);
}

#[test]
fn damaged_state_files_are_refused_with_a_clear_error() {
    let params = scene::tiny_params();
    let (bed, _) = prepare_bed(&params);
    let bytes = Snapshot::of(&bed).to_bytes();
    assert!(Snapshot::from_bytes(&bytes, "ok.bed").is_ok());

    let mut flipped = bytes.clone();
    let k = flipped.len() / 2;
    flipped[k] ^= 0x40;
    let e = Snapshot::from_bytes(&flipped, "flipped.bed").unwrap_err();
    assert!(matches!(e, SnapshotError::Checksum { .. }), "{e}");
    assert!(e.to_string().contains("flipped.bed") && e.to_string().contains("checksum"));

    let e = Snapshot::from_bytes(&bytes[..bytes.len() - 100], "short.bed").unwrap_err();
    assert!(matches!(e, SnapshotError::Truncated { .. }), "{e}");
    assert!(e.to_string().contains("truncated"));

    let mut version = bytes.clone();
    version[8] = 99;
    let e = Snapshot::from_bytes(&version, "old.bed").unwrap_err();
    assert!(matches!(e, SnapshotError::Version { found: 99, .. }), "{e}");
    assert!(e.to_string().contains("format version 99"));

    for garbage in [&b""[..], b"hello world, not a state", &bytes[..10]] {
        let e = Snapshot::from_bytes(garbage, "junk.bed").unwrap_err();
        assert!(matches!(e, SnapshotError::NotASnapshot { .. }), "{e}");
    }

    // A bed is not a run checkpoint: resuming from it says so.
    let err = Session::resume(Snapshot::of(&bed), None, None)
        .err()
        .expect("refused");
    assert!(err.to_string().contains("not a run checkpoint"), "{err}");
}
