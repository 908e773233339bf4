//! Checkpoints: a resumed run continues bit for bit; damaged files are refused clearly.

use crate::common::scene;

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

#[test]
fn a_run_stopped_between_checkpoints_resumes_bit_for_bit_from_its_next_rebuild() {
    let params = scene::tiny_params();
    let dir = scene::scratch("stop-anywhere");
    let (bed, _) = prepare_bed(&params);
    let dt = params.derived().dt;
    let end = (0.02 / dt).round() as u64;
    let mut a = Session::new(params.clone(), bed.clone(), None, None);
    assert!(a.run_until(end).unwrap());
    let uninterrupted = Snapshot::take(&mut a.sim).state_hash();
    // Stops before the first rebuild, at a periodic checkpoint and between two.
    let ckpt = (params.record.checkpoint_every / dt).round() as u64;
    for stop in [ckpt / 3, 2 * ckpt, 2 * ckpt + ckpt / 3] {
        let path = dir.join("stop.ckpt");
        let mut b = Session::new(params.clone(), bed.clone(), None, None);
        assert!(b.run_until(stop).unwrap());
        assert!(!b.run_to_rebuild(end).unwrap());
        assert!(b.sim.steps > stop, "at least one step on, to the rebuild");
        b.checkpoint_as_is(&path).unwrap();
        let mut c = Session::resume(Snapshot::load(&path).unwrap(), None, None).unwrap();
        assert!(c.run_until(end).unwrap());
        assert_eq!(
            Snapshot::take(&mut c.sim).state_hash(),
            uninterrupted,
            "stopped at step {stop}, saved at {}",
            b.sim.steps
        );
        // A checkpoint that rebuilds where the uninterrupted run did not is another
        // trajectory (the reason for run_to_rebuild).
        if stop == 2 * ckpt + ckpt / 3 {
            let mut d = Session::new(params.clone(), bed.clone(), None, None);
            assert!(d.run_until(stop).unwrap());
            d.checkpoint_to(&path).unwrap();
            assert!(d.run_until(end).unwrap());
            assert_ne!(Snapshot::take(&mut d.sim).state_hash(), uninterrupted);
        }
    }
}
