//! Logging of synthetic scenes and frames through the recorder, read back from the `.rrd`.

use crate::common;

use std::path::PathBuf;

use crate::common::rrd::{Rrd, read_rrd};
use shearband::geometry::Cell;
use shearband::measure::profile::{BandFit, Profile};
use shearband::measure::stats::Stats;
use shearband::recording::frame::{
    ForceNetwork, ForceParts, Frame, ParticleFrame, Scene, Segment, rate_thresholds,
};
use shearband::recording::log::{paths, values};
use shearband::recording::style::{
    FORCE_STRONG_NEGATIVE, FORCE_STRONG_POSITIVE, FORCE_WEAK, GLUED_FIXED, GLUED_TURNING,
    RATE_COLORS, rate_class,
};
use shearband::recording::{Message, Recorder, Sink};

/// A path in Cargo's scratch directory for integration tests (under `target/`), one per test
/// name, overwritten by the next run.
fn temp_rrd(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("recording_log-{name}.rrd"))
}

fn cell() -> Cell {
    Cell::new(0.0147, 0.085, 0.110, std::f64::consts::FRAC_PI_2)
}

fn scene() -> Scene {
    Scene {
        cell: cell(),
        height: 0.04,
        glued_positions: vec![
            [0.015, 0.001, 0.001],
            [0.015, 0.004, 0.001],
            [0.05, 0.01, 0.0005],
            [0.109, 0.002, 0.01],
            [0.09, 0.01, 0.0005],
        ],
        glued_radii: vec![1e-3, 1.1e-3, 0.9e-3, 1e-3, 1.2e-3],
        glued_turning: vec![false, false, false, true, true],
        mobile_radii: vec![1.1e-3; RATES.len()],
    }
}

fn segment(label: &str, start_time: f64, omega: f64) -> Segment {
    Segment {
        label: label.into(),
        markdown: format!("## {label}\n\n| kc | 50 N/m |\n|---|---|\n"),
        rate_thresholds: rate_thresholds(omega),
        start_time,
        start_step: (start_time * 1e4) as u64,
    }
}

/// Rates just below and above each Fig. 4 limit (0.5, 2, 4 mm/s), with signs.
const RATES: [f32; 8] = [
    0.45e-3, 0.55e-3, 1.9e-3, 2.1e-3, 3.9e-3, 4.1e-3, -0.45e-3, -4.5e-3,
];
const EXPECTED_CLASSES: [usize; 8] = [0, 1, 1, 2, 2, 3, 0, 3];

/// Forces: repulsive 1, 2, 3, 10, 0 (mean 3.2) and attractive −1, −5 (mean |f| 3) [N·1e-3].
const FORCES: [f32; 7] = [1e-3, 2e-3, 3e-3, 10e-3, 0.0, -1e-3, -5e-3];

fn profile() -> (Profile, Option<BandFit>) {
    let r: Vec<f64> = (0..10).map(|k| 0.016 + 0.0022 * k as f64).collect();
    let omega: Vec<f64> = r
        .iter()
        .map(|&r| 0.5 + 0.5 * libm::erf((r - 0.03) / 0.005))
        .collect();
    let n = r.len();
    let fit = BandFit {
        a1: 0.5,
        a2: 0.5,
        rc: 0.03,
        width: 0.005,
        rc_error: 1e-4,
        width_error: 2e-4,
    };
    (
        Profile {
            r,
            omega,
            error: vec![0.01; n],
            count: vec![20.0; n],
        },
        Some(fit),
    )
}

fn frame(k: u64, with_forces: bool, with_profile: bool) -> Frame {
    let n = RATES.len();
    let positions = (0..n)
        .map(|i| [0.02 + 0.01 * i as f32, 0.005, 0.001 * (k as f32 + 1.0)])
        .collect();
    let forces = with_forces.then(|| ForceNetwork {
        start: (0..FORCES.len())
            .map(|i| [0.02, 0.001 * i as f32, 0.001])
            .collect(),
        end: (0..FORCES.len())
            .map(|i| [0.022, 0.001 * i as f32, 0.001])
            .collect(),
        force: FORCES.to_vec(),
        parts: FORCES
            .iter()
            .map(|&f| ForceParts::split(f64::from(f), f64::from(f) - 1e-4))
            .collect(),
        overlap: (0..FORCES.len()).map(|i| 1e-6 * (i + 1) as f32).collect(),
        decimated: 0,
    });
    Frame {
        time: 0.1 * (k + 1) as f64,
        step: 1000 * (k + 1),
        particles: ParticleFrame {
            positions,
            ids: (0..n as u32).map(|i| 100 + i).collect(),
            azimuthal_rate: RATES.to_vec(),
            speed: (0..n).map(|i| 1e-3 * i as f32).collect(),
        },
        forces,
        profile: with_profile.then(profile),
        fields: None,
        stats: Stats {
            kinetic_energy: 1e-6 * (k + 1) as f64,
            coordination: 4.5,
            attractive_fraction: 0.25,
            mean_force_bottom: 1.6e-3,
            bond_number: 2.85,
        },
        particle_steps_per_second: 1e6,
    }
}

/// Records `messages` to a fresh file and reads it back.
fn record(name: &str, messages: Vec<Message>) -> (PathBuf, Rrd) {
    let path = temp_rrd(name);
    let _ = std::fs::remove_file(&path);
    let mut rec = Recorder::start(Sink::File(path.clone()), "shearband_test").unwrap();
    for m in messages {
        rec.send(m);
    }
    rec.finish().unwrap();
    let rrd = read_rrd(&path).unwrap();
    assert!(
        rrd.complete(),
        "error {:?}, {} of {} bytes decoded",
        rrd.error,
        rrd.bytes_decoded,
        rrd.file_bytes
    );
    (path, rrd)
}

fn standard_run(name: &str) -> (PathBuf, Rrd) {
    let mut messages = vec![
        Message::Scene(Box::new(scene())),
        Message::Segment(Box::new(segment("kc=50 N/m, omega=0.01 rev/s", 0.0, 0.01))),
    ];
    for k in 0..3 {
        messages.push(Message::Frame(Box::new(frame(k, k != 1, k == 2))));
    }
    messages.push(Message::Segment(Box::new(segment(
        "kc=100 N/m",
        0.35,
        0.01,
    ))));
    messages.push(Message::Frame(Box::new(frame(3, true, false))));
    messages.push(Message::Summary("# Summary\n\nRc = 30 mm".into()));
    record(name, messages)
}

#[test]
fn entity_paths_are_present() {
    let (_, rrd) = standard_run("paths");
    for p in [
        paths::PARTICLES,
        paths::FORCES_POSITIVE,
        paths::FORCES_NEGATIVE,
        paths::PROFILE,
        paths::PROFILE_BARS,
        paths::PROFILE_FIT_BARS,
        paths::BAND_RC,
        paths::BAND_WIDTH,
        paths::KINETIC_ENERGY,
        paths::COORDINATION,
        paths::ATTRACTIVE_FRACTION,
        paths::MEAN_FORCE_BOTTOM,
        paths::BOND_NUMBER,
        paths::PARTICLE_STEPS_PER_SECOND,
        paths::CELL_INNER,
        paths::CELL_OUTER,
        paths::CELL_SPLIT,
        paths::CELL_PERIODIC,
        paths::GLUED,
        paths::PARAMETERS,
        paths::RUN_LOG,
        paths::SUMMARY,
    ] {
        assert!(rrd.has(p), "missing {p}; have {:?}", rrd.paths());
    }
    assert_eq!(rrd.application_id.as_deref(), Some("shearband_test"));
    assert!(rrd.blueprint_chunks > 0, "no default blueprint sent");
}

#[test]
fn particles_carry_fig4_colours_and_true_radii() {
    let (_, rrd) = standard_run("particles");
    let rows: Vec<_> = rrd
        .entity(paths::PARTICLES)
        .with("Points3D:positions")
        .collect();
    assert_eq!(rows.len(), 4);
    let thresholds = rate_thresholds(0.01);
    for row in rows {
        assert_eq!(row.positions3d.as_ref().unwrap().len(), RATES.len());
        assert_eq!(row.radii, None, "radii are logged once, static");
        // Hover values: the particle's id, azimuthal rate and speed.
        assert_eq!(
            row.values[values::PARTICLE_ID],
            (100..108).map(f64::from).collect::<Vec<_>>()
        );
        for (i, (&got, &rate)) in row.values[values::AZIMUTHAL_RATE]
            .iter()
            .zip(&RATES)
            .enumerate()
        {
            assert_eq!(got, f64::from(rate), "rate of particle {i}");
        }
        assert_eq!(row.values[values::SPEED][3], f64::from(3e-3f32));
        let colors = row.colors.as_ref().unwrap();
        let classes = row.class_ids.as_ref().unwrap();
        for (i, (&rate, &class)) in RATES.iter().zip(&EXPECTED_CLASSES).enumerate() {
            assert_eq!(rate_class(rate, thresholds), class, "rate {rate}");
            assert_eq!(colors[i], RATE_COLORS[class], "particle {i}, rate {rate}");
            assert_eq!(usize::from(classes[i]), class, "class id of particle {i}");
        }
    }
    let radii = rrd
        .entity(paths::PARTICLES)
        .static_rows()
        .find_map(|r| r.radii.clone())
        .expect("static radii");
    assert_eq!(radii, vec![1.1e-3f32; 8]);
    // The legend: each class id named, in the viewer's annotation context of the particles.
    let legend = rrd
        .entity(paths::PARTICLES)
        .static_rows()
        .find_map(|r| r.annotations.clone())
        .expect("an annotation context");
    let want: Vec<(u16, String)> = shearband::recording::style::RATE_CLASS_LABELS
        .iter()
        .enumerate()
        .map(|(c, l)| (c as u16, l.to_string()))
        .collect();
    assert_eq!(legend, want);
}

#[test]
fn timelines_increase_across_frames() {
    let (_, rrd) = standard_run("timelines");
    let rows: Vec<_> = rrd.entity(paths::PARTICLES).temporal().collect();
    let times: Vec<f64> = rows.iter().map(|r| r.sim_time.unwrap()).collect();
    let steps: Vec<i64> = rows.iter().map(|r| r.step.unwrap()).collect();
    assert_eq!(steps, vec![1000, 2000, 3000, 4000]);
    for (t, expected) in times.iter().zip([0.1, 0.2, 0.3, 0.4]) {
        assert!((t - expected).abs() < 1e-9, "{times:?}");
    }
    let ke = rrd.entity(paths::KINETIC_ENERGY).scalar_series();
    assert_eq!(ke.len(), 4);
    for w in ke.windows(2) {
        assert!(
            w[1].0 > w[0].0 && w[1].1 > w[0].1 && w[1].2 > w[0].2,
            "{ke:?}"
        );
    }
}

#[test]
fn stats_scalars_read_back() {
    let (_, rrd) = standard_run("stats");
    let last = |p: &str| rrd.entity(p).scalar_series().last().unwrap().2;
    assert_eq!(last(paths::KINETIC_ENERGY), 4e-6);
    assert_eq!(last(paths::COORDINATION), 4.5);
    assert_eq!(last(paths::ATTRACTIVE_FRACTION), 0.25);
    assert_eq!(last(paths::MEAN_FORCE_BOTTOM), 1.6e-3);
    assert_eq!(last(paths::BOND_NUMBER), 2.85);
    assert_eq!(last(paths::PARTICLE_STEPS_PER_SECOND), 1e6);
}

#[test]
fn forces_are_split_by_sign_and_strength() {
    let (_, rrd) = standard_run("forces");
    // Frames 0, 2 and 3 carry forces.
    let pos: Vec<_> = rrd
        .entity(paths::FORCES_POSITIVE)
        .with("LineStrips3D:strips")
        .collect();
    let neg: Vec<_> = rrd
        .entity(paths::FORCES_NEGATIVE)
        .with("LineStrips3D:strips")
        .collect();
    assert_eq!(pos.len(), 3);
    assert_eq!(neg.len(), 3);
    assert_eq!(pos[1].step, Some(3000));

    let strips = pos[0].strips3d.as_ref().unwrap();
    assert_eq!(strips.len(), 5, "f >= 0, zero included");
    assert!(strips.iter().all(|s| s.len() == 2));
    assert_eq!(strips[0][0], [0.02, 0.0, 0.001]);
    assert_eq!(strips[0][1], [0.022, 0.0, 0.001]);
    // Mean of the repulsive ones is 3.2e-3: only 10e-3 is strong.
    let colors = pos[0].colors.as_ref().unwrap();
    assert_eq!(
        colors,
        &vec![
            FORCE_WEAK,
            FORCE_WEAK,
            FORCE_WEAK,
            FORCE_STRONG_POSITIVE,
            FORCE_WEAK
        ]
    );
    // The Fig. 8 classes as class ids, named by the annotation context of `forces`.
    assert_eq!(pos[0].class_ids.as_deref(), Some(&[0, 0, 0, 1, 0][..]));
    // Mean |f| of the attractive ones is 3e-3: only −5e-3 is strong.
    assert_eq!(neg[0].class_ids.as_deref(), Some(&[0, 2][..]));
    let legend = rrd
        .entity(paths::FORCES)
        .static_rows()
        .find_map(|r| r.annotations.clone())
        .expect("an annotation context on forces");
    assert_eq!(legend.len(), 3);
    assert_eq!(
        legend[2].1,
        shearband::recording::style::FORCE_CLASS_LABELS[2]
    );
    // Per contact: the normal force, its parts (summing to the normal component of the
    // contact force, here f − 1e-4 N), the overlap.
    let v = &neg[0].values;
    assert_eq!(
        v[values::NORMAL_FORCE],
        vec![f64::from(-1e-3f32), f64::from(-5e-3f32)]
    );
    assert_eq!(v[values::ELASTIC_PLASTIC], vec![0.0, 0.0]);
    assert_eq!(v[values::COHESIVE], v[values::NORMAL_FORCE]);
    for &visc in &v[values::VISCOUS] {
        assert!((visc + 1e-4).abs() < 1e-9, "viscous {visc}");
    }
    assert_eq!(
        v[values::OVERLAP],
        vec![f64::from(6e-6f32), f64::from(7e-6f32)]
    );
    let p = &pos[0].values;
    assert_eq!(p[values::ELASTIC_PLASTIC], p[values::NORMAL_FORCE]);
    assert!(p[values::COHESIVE].iter().all(|&c| c == 0.0));
    let radii = pos[0].radii.as_ref().unwrap();
    assert!(radii[3] > radii[2] && radii[2] > radii[1] && radii[1] >= radii[0]);
    assert!(
        radii.iter().all(|&r| (0.05e-3..=0.5e-3).contains(&r)),
        "{radii:?}"
    );

    let strips = neg[0].strips3d.as_ref().unwrap();
    assert_eq!(strips.len(), 2);
    // Mean |f| of the attractive ones is 3e-3: −5e-3 is strong.
    assert_eq!(
        neg[0].colors.as_deref(),
        Some(&[FORCE_WEAK, FORCE_STRONG_NEGATIVE][..])
    );
    assert_eq!(strips[1][0], [0.02, 0.006, 0.001]);
}

#[test]
fn profile_and_fit_read_back() {
    let (_, rrd) = standard_run("profile");
    let rows: Vec<_> = rrd
        .entity(paths::PROFILE)
        .with("LineStrips2D:strips")
        .collect();
    assert_eq!(rows.len(), 1, "only frame 2 carries a profile");
    let row = rows[0];
    assert_eq!(row.step, Some(3000));
    let strips = row.strips2d.as_ref().unwrap();
    assert_eq!(strips.len(), 2);
    let (p, fit) = profile();
    let fit = fit.unwrap();
    let d = 2.0 * 1.1e-3_f32 as f64;
    assert_eq!(strips[0].len(), p.r.len());
    for (pt, (&r, &w)) in strips[0].iter().zip(p.r.iter().zip(&p.omega)) {
        assert!(
            (pt[0] as f64 - r / d).abs() < 1e-4,
            "x {pt:?} vs r/d {}",
            r / d
        );
        assert!((pt[1] as f64 - w).abs() < 1e-6, "y {pt:?} vs {w}");
    }
    // The fit curve: 4 samples per bin, from the first to the last bin, eq. (5).
    assert_eq!(strips[1].len(), 4 * (p.r.len() - 1) + 1);
    for pt in &strips[1] {
        let r = pt[0] as f64 * d;
        let y = fit.a1 + fit.a2 * libm::erf((r - fit.rc) / fit.width);
        assert!((pt[1] as f64 - y).abs() < 1e-5);
    }
    assert_eq!(row.labels.as_ref().unwrap().len(), 2);

    let rc = rrd.entity(paths::BAND_RC).scalar_series();
    let w = rrd.entity(paths::BAND_WIDTH).scalar_series();
    assert_eq!(rc.len(), 1);
    assert!((rc[0].2 - 30.0).abs() < 1e-9, "Rc in mm");
    assert!((w[0].2 - 5.0).abs() < 1e-9, "W in mm");
    assert_eq!(rc[0].1, Some(3000));
    assert!(
        rrd.entity(paths::PROFILE_BARS)
            .with("BarChart:values")
            .count()
            == 1
    );
}

#[test]
fn static_scene_is_drawn() {
    let (_, rrd) = standard_run("scene");
    let glued = rrd.entity(paths::GLUED).static_rows().last().unwrap();
    let s = scene();
    assert_eq!(glued.positions3d.as_ref().unwrap(), &s.glued_positions);
    assert_eq!(glued.radii.as_ref().unwrap(), &s.glued_radii);
    assert_eq!(
        glued.colors.as_deref(),
        Some(
            &[
                GLUED_FIXED,
                GLUED_FIXED,
                GLUED_FIXED,
                GLUED_TURNING,
                GLUED_TURNING
            ][..]
        )
    );
    let c = cell();
    for (path, radius) in [
        (paths::CELL_INNER, c.inner_radius),
        (paths::CELL_OUTER, c.outer_radius),
    ] {
        let row = rrd.entity(path).static_rows().last().unwrap();
        let strips = row.strips3d.as_ref().unwrap();
        // Bottom and top arcs plus the two edges at the periodic planes.
        assert_eq!(strips.len(), 4, "{path}");
        for strip in strips {
            for p in strip {
                let r = (p[0] as f64).hypot(p[1] as f64);
                assert!((r - radius).abs() < 1e-6, "{path}: r = {r}");
            }
        }
        let zs: Vec<f32> = strips[1].iter().map(|p| p[2]).collect();
        assert!(
            zs.iter().all(|&z| (z - 0.04).abs() < 1e-7),
            "top arc at the height"
        );
    }
    let planes = rrd
        .entity(paths::CELL_PERIODIC)
        .static_rows()
        .last()
        .unwrap();
    assert_eq!(planes.strips3d.as_ref().unwrap().len(), 2);
}

#[test]
fn full_ring_has_no_periodic_planes() {
    let mut s = scene();
    s.cell = Cell::new(0.0147, 0.085, 0.110, std::f64::consts::TAU);
    let (_, rrd) = record(
        "ring",
        vec![
            Message::Scene(Box::new(s)),
            Message::Segment(Box::new(segment("ring", 0.0, 0.01))),
            Message::Frame(Box::new(frame(0, false, false))),
        ],
    );
    assert!(!rrd.has(paths::CELL_PERIODIC));
    assert!(
        !rrd.has(paths::FORCES_POSITIVE),
        "no forces logged without a network"
    );
    let outer = rrd.entity(paths::CELL_OUTER).static_rows().last().unwrap();
    assert_eq!(outer.strips3d.as_ref().unwrap().len(), 2 + 4);
}

#[test]
fn segments_and_summary_are_documents() {
    let (_, rrd) = standard_run("documents");
    let docs: Vec<_> = rrd
        .entity(paths::PARAMETERS)
        .with("TextDocument:text")
        .collect();
    assert_eq!(docs.len(), 2, "one per segment");
    assert!(docs[0].text.as_ref().unwrap().contains("kc=50 N/m"));
    assert!(
        docs[0].text.as_ref().unwrap().contains("orange"),
        "colour legend"
    );
    assert!(docs[1].text.as_ref().unwrap().contains("kc=100 N/m"));
    assert_eq!(docs[0].sim_time, Some(0.0));
    assert_eq!(docs[0].step, Some(0));
    assert!((docs[1].sim_time.unwrap() - 0.35).abs() < 1e-9);

    let log: Vec<_> = rrd.entity(paths::RUN_LOG).with("TextLog:text").collect();
    assert_eq!(log.len(), 2);
    assert!(log[1].text.as_ref().unwrap().contains("kc=100 N/m"));

    let summary = rrd.entity(paths::SUMMARY).static_rows().last().unwrap();
    assert!(summary.text.as_ref().unwrap().contains("Rc = 30 mm"));
}

/// Pseudo-random numbers in [0, 1) (a fixed LCG, so sizes are reproducible).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A frame of `n` particles at random places in the wedge and `m` random force segments.
fn big_frame(k: u64, n: usize, m: usize, rng: &mut Lcg) -> Frame {
    let point = |rng: &mut Lcg| {
        let r = 0.015 + 0.095 * rng.next();
        let t = std::f32::consts::FRAC_PI_2 * rng.next();
        [r * t.cos(), r * t.sin(), 0.04 * rng.next()]
    };
    let positions: Vec<[f32; 3]> = (0..n).map(|_| point(rng)).collect();
    let speed = (0..n).map(|_| 1e-2 * rng.next()).collect();
    let azimuthal_rate = (0..n).map(|_| 6e-3 * rng.next()).collect();
    let forces = (m > 0).then(|| {
        let start: Vec<[f32; 3]> = (0..m).map(|_| point(rng)).collect();
        let end = start
            .iter()
            .map(|p| [p[0] + 2e-3 * rng.next(), p[1], p[2]])
            .collect();
        let force: Vec<f32> = (0..m).map(|_| 4e-3 * rng.next() - 1e-3).collect();
        ForceNetwork {
            start,
            end,
            parts: force
                .iter()
                .map(|&f| ForceParts::split(f64::from(f), f64::from(f)))
                .collect(),
            overlap: vec![1e-6; m],
            force,
            decimated: 0,
        }
    });
    Frame {
        time: 0.01 * (k + 1) as f64,
        step: 100 * (k + 1),
        particles: ParticleFrame {
            ids: (0..n as u32).collect(),
            positions,
            azimuthal_rate,
            speed,
        },
        forces,
        profile: None,
        fields: None,
        stats: Stats::default(),
        particle_steps_per_second: 0.0,
    }
}

#[test]
fn truncated_file_reads_its_intact_prefix() {
    let path = temp_rrd("truncated");
    let _ = std::fs::remove_file(&path);
    let mut rec = Recorder::start(Sink::File(path.clone()), "shearband_test").unwrap();
    rec.send(Message::Scene(Box::new(scene())));
    rec.send(Message::Segment(Box::new(segment("truncated", 0.0, 0.01))));
    // As in a real run, the scene goes out before the frames: the batcher flushes every 200 ms.
    std::thread::sleep(std::time::Duration::from_millis(500));
    // 16k particles (~320 kB a frame): the batcher also flushes every 2 MiB, so the frames
    // land in several chunks and a cut file keeps some of them.
    let (n, frames) = (16_000, 30u64);
    let mut rng = Lcg(7);
    for k in 0..frames {
        rec.send(Message::Frame(Box::new(big_frame(k, n, 0, &mut rng))));
    }
    rec.finish().unwrap();
    let full = read_rrd(&path).unwrap();
    assert!(full.complete());
    assert_eq!(
        full.entity(paths::PARTICLES).temporal().count(),
        frames as usize
    );

    // Cut the file at twenty places. Where the chunks end depends on the batcher's clock
    // (and so on the machine's load); what must hold at every cut is that the scene is
    // there and what decodes is an intact prefix of the frames, and some cut must keep a
    // strict, non-empty prefix.
    let bytes = std::fs::read(&path).unwrap();
    let mut strict_prefix_seen = false;
    for k in 6..20 {
        let fraction = k as f64 / 20.0;
        let cut = (bytes.len() as f64 * fraction) as usize;
        let cut_path = temp_rrd(&format!("truncated-{k}"));
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let part = read_rrd(&cut_path).unwrap();
        assert!(
            part.has(paths::CELL_OUTER),
            "cut at {fraction}: the scene comes first"
        );
        let rows: Vec<_> = if part.has(paths::PARTICLES) {
            part.entity(paths::PARTICLES).temporal().collect()
        } else {
            Vec::new()
        };
        strict_prefix_seen |= !rows.is_empty() && (rows.len() as u64) < frames;
        // What was decoded is intact: the first frames, complete.
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(row.step, Some(100 * (i as i64 + 1)), "cut at {fraction}");
            assert_eq!(row.positions3d.as_ref().unwrap().len(), n);
            assert_eq!(row.colors.as_ref().unwrap().len(), n);
        }
    }
    assert!(
        strict_prefix_seen,
        "no cut kept part of the frames: the frames went out in one chunk"
    );
    // Nothing but part of the stream header left: no panic, nothing decoded.
    let cut_path = temp_rrd("truncated-header");
    std::fs::write(&cut_path, &bytes[..10]).unwrap();
    assert!(read_rrd(&cut_path).unwrap().entities.is_empty());
}

/// Bytes per particle and per force segment in the `.rrd` (LZ4-compressed), printed with
/// `--nocapture`; also a sanity bound against accidental bloat.
#[test]
fn recording_size_per_particle_and_force() {
    let (n, m, frames) = (10_000, 50_000, 4u64);
    let run = |name: &str, with_forces: bool| {
        let mut rng = Lcg(11);
        let mut messages = vec![Message::Segment(Box::new(segment("size", 0.0, 0.01)))];
        for k in 0..frames {
            messages.push(Message::Frame(Box::new(big_frame(
                k,
                n,
                if with_forces { m } else { 0 },
                &mut rng,
            ))));
        }
        let (_, rrd) = record(name, messages);
        rrd.file_bytes as f64
    };
    let empty = {
        let (_, rrd) = record(
            "size-empty",
            vec![Message::Segment(Box::new(segment("size", 0.0, 0.01)))],
        );
        rrd.file_bytes as f64
    };
    let particles = run("size-particles", false);
    let with_forces = run("size-forces", true);
    let per_particle = (particles - empty) / (frames as f64 * n as f64);
    let per_force = (with_forces - particles) / (frames as f64 * m as f64);
    println!(
        "rrd size: {per_particle:.1} B per particle per frame, {per_force:.1} B per force segment"
    );
    // Raw payload: 20 B per particle (position, radius, colour), ~36 B per segment.
    assert!(per_particle < 30.0, "{per_particle} B per particle");
    assert!(per_force < 50.0, "{per_force} B per force segment");
}

#[test]
fn results_carry_tables_bars_and_the_figures() {
    let (results, fields) = common::results::synthetic();
    let (_, rrd) = record(
        "results",
        vec![
            Message::Scene(Box::new(scene())),
            Message::Results(Box::new((results.clone(), fields))),
        ],
    );
    let summary = rrd.entity("results/summary").static_rows().next().unwrap();
    let text = summary.text.as_ref().unwrap();
    assert!(text.contains("β (eq. 6 printed"), "{text}");
    assert!(
        text.contains("β (eq. 6 Fenistein-consistent) | 2.500 ± 0.100"),
        "{text}"
    );
    // One bar per height: (Rs − Rc)/⟨d⟩.
    let bars = rrd.entity("results/band_position");
    assert!(bars.static_rows().next().unwrap().has("BarChart:values"));
    for name in [
        "omega_profiles",
        "band_position_width",
        "force_pdfs",
        "force_pdfs_axes",
        "alpha_f0",
        "forces_vs_pressure",
        "anisotropy",
    ] {
        let path = format!("results/figures/{name}");
        assert!(rrd.has(&path), "missing {path}; have {:?}", rrd.paths());
        let row = rrd.entity(&path).static_rows().next().unwrap();
        assert!(
            row.has("EncodedImage:blob") && row.has("EncodedImage:media_type"),
            "{path}: {:?}",
            row.components
        );
    }
}

/// `Sink::Web` beside `Sink::File`: the page and the viewer's wasm are served over HTTP
/// from this process while frames are logged and after the run, the stream's port accepts
/// connections, and the file holds every frame.
#[test]
fn the_web_viewer_is_served_beside_the_saved_recording() {
    use crate::common::http::{free_port, http_get};
    use shearband::recording::WebSink;
    let web = WebSink {
        bind: "127.0.0.1".into(),
        web_port: free_port(),
        grpc_port: free_port(),
    };
    let path = temp_rrd("web");
    let _ = std::fs::remove_file(&path);
    let identity = shearband::recording::Identity {
        name: "tiny kc=50 N/m omega=0.05 rev/s".into(),
        id: "tiny-kc50-omega0.05-seed1-0123".into(),
        properties: vec![("parameters".into(), "[material]\nkc = 50.0\n".into())],
    };
    let mut rec = Recorder::start_all(
        vec![Sink::Web(web.clone()), Sink::File(path.clone())],
        "shearband_test",
        Some(&identity),
    )
    .unwrap();
    assert!(rec.serves_web());
    rec.send(Message::Scene(Box::new(scene())));
    rec.send(Message::Segment(Box::new(segment("kc=50 N/m", 0.0, 0.05))));
    for k in 0..3 {
        rec.send(Message::Frame(Box::new(frame(k, true, k == 2))));
    }
    let page = String::from_utf8_lossy(&http_get(web.web_port, "/")).to_string();
    assert!(
        page.starts_with("HTTP/1.1 200"),
        "{}",
        &page[..page.len().min(200)]
    );
    assert!(page.contains("re_viewer"), "the viewer's page");
    let wasm = http_get(web.web_port, "/re_viewer_bg.wasm");
    let body = wasm.windows(4).position(|w| w == b"\r\n\r\n").unwrap() + 4;
    // The body may come in chunks, each after its length line.
    let head = &wasm[body..body + 64];
    assert!(
        head.windows(4).any(|w| w == b"\0asm"),
        "a WebAssembly module: {head:?}"
    );
    assert!(
        wasm.len() - body > 10_000_000,
        "{} bytes",
        wasm.len() - body
    );
    shearband::recording::reachable("127.0.0.1", web.grpc_port).unwrap();
    rec.finish().unwrap();
    drop(rec);
    // The run is over; the page is still served, until told to stop.
    assert!(shearband::recording::serving_web());
    assert!(http_get(web.web_port, "/").starts_with(b"HTTP/1.1 200"));
    let rrd = read_rrd(&path).unwrap();
    assert!(rrd.complete(), "{:?}", rrd.error);
    assert_eq!(rrd.entity(paths::PARTICLES).temporal().count(), 3);
    assert!(web.url().contains(&format!(
        ":{}/?url=rerun%2Bhttp://127.0.0.1:{}/proxy",
        web.web_port, web.grpc_port
    )));
}
