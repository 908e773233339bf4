//! A session's link to its recorder: the static scene, a document per run segment, and the
//! frames, copied from the state and offered to the recorder thread (which never sees the
//! simulation).

use std::time::Instant;

use crate::measure::analysis::Results;
use crate::measure::fields::BinFields;
use crate::measure::profile::{BandFit, Profile};
use crate::measure::stats::Stats;
use crate::params::Params;
use crate::prepare::bed_height;
use crate::recording::field_images::FieldSnapshot;
use crate::recording::frame::{
    ForceOptions, Frame, FrameCapture, Segment, force_network, rate_thresholds, scene,
};
use crate::recording::{Message, Recorder};
use crate::simulation::Simulation;

/// The recorder of a session, if it records, and what its frames need.
pub(super) struct Link {
    recorder: Option<Recorder>,
    capture: FrameCapture,
    force: ForceOptions,
    /// The segment being recorded (none before the first run).
    segment: Option<Segment>,
    /// Time and step of the previous frame, for its throughput.
    last_frame: (Instant, u64),
}

/// What one frame shows beside the particles.
pub(super) struct Measured {
    pub profile: (Profile, Option<BandFit>),
    /// The averaged fields so far (None before the window).
    pub fields: Option<FieldSnapshot>,
    pub stats: Stats,
    /// The frame's number: the force network goes into every `record.force_every`-th.
    pub frame: u64,
}

impl Link {
    /// Sends the static scene of `sim` to `recorder`.
    pub fn new(
        recorder: Option<Recorder>,
        slab: Option<(f64, f64)>,
        params: &Params,
        sim: &Simulation,
    ) -> Self {
        if let Some(r) = &recorder {
            r.send(Message::Scene(Box::new(scene(
                sim,
                bed_height(&sim.particles),
            ))));
        }
        Self {
            recorder,
            capture: FrameCapture::default(),
            force: ForceOptions {
                slab,
                max_segments: params.record.max_force_segments,
            },
            segment: None,
            last_frame: (Instant::now(), 0),
        }
    }

    /// Whether a segment began before (the session then averages a new one on its own).
    pub fn has_segment(&self) -> bool {
        self.segment.is_some()
    }

    pub fn is_recording(&self) -> bool {
        self.recorder.is_some()
    }

    /// Starts the segment that begins at the state of `sim` under `params`.
    pub fn begin_segment(&mut self, params: &Params, sim: &Simulation) {
        self.capture = FrameCapture::default();
        let segment = segment(params, sim);
        if let Some(r) = &self.recorder {
            r.send(Message::Segment(Box::new(segment.clone())));
        }
        self.segment = Some(segment);
    }

    /// Copies and offers a frame, if recording (the pair records are current).
    pub fn frame(&mut self, sim: &Simulation, params: &Params, measured: Measured) {
        let Some(recorder) = self.recorder.as_mut() else {
            return;
        };
        let now = Instant::now();
        let (t0, s0) = self.last_frame;
        let rate = sim.particles.len() as f64 * (sim.steps - s0) as f64
            / now.duration_since(t0).as_secs_f64().max(1e-9);
        self.last_frame = (now, sim.steps);
        let particles = self.capture.particles(sim);
        let forces = (measured.frame.is_multiple_of(params.record.force_every))
            .then(|| force_network(sim, self.force));
        recorder.offer(Frame {
            time: sim.time,
            step: sim.steps,
            particles,
            forces,
            profile: Some(measured.profile),
            fields: measured.fields,
            stats: measured.stats,
            particle_steps_per_second: rate,
        });
    }

    /// Frames sent and skipped (a full channel skips a frame).
    pub fn counts(&self) -> (u64, u64) {
        self.recorder
            .as_ref()
            .map_or((0, 0), |r| (r.sent(), r.skipped()))
    }

    /// Sends the results and the summary document and flushes the recording.
    pub fn finish(
        &mut self,
        results: Option<(Results, Vec<BinFields>)>,
        summary: String,
    ) -> anyhow::Result<()> {
        let Some(mut r) = self.recorder.take() else {
            return Ok(());
        };
        if let Some(results) = results {
            r.send(Message::Results(Box::new(results)));
        }
        r.send(Message::Summary(summary));
        r.finish()
    }
}

/// The label of a segment run under `p`, in the recording and on a control page.
pub(super) fn segment_label(p: &Params) -> String {
    format!("kc={} N/m, omega={} rev/s", p.material.kc, p.drive.omega)
}

/// The recording's document of a segment: its parameters and where it starts.
fn segment(p: &Params, sim: &Simulation) -> Segment {
    let d = p.derived();
    let label = segment_label(p);
    let markdown = format!(
        "# Run segment: {label}\n\n\
         | parameter | value |\n|---|---|\n\
         | preset | {} |\n| seed | {} |\n| kc (paper units) | {} N/m |\n\
         | contact law (simulated, x{} scale, SI) | {} |\n\
         | Omega | {} rev/s |\n| time step | {:.4e} s = t_c/{} |\n\
         | stability limit | {:.4e} s |\n| mean radius | {:.4e} m |\n\
         | mobile particles | {} |\n| segment starts at | {:.4} s |\n",
        p.name,
        p.seed,
        p.material.kc,
        p.particles.particle_scale,
        d.law.describe(),
        p.drive.omega,
        d.dt,
        p.time.dt_fraction,
        d.dt_limit,
        d.mean_radius,
        sim.particles.mobile_count(),
        sim.time
    );
    Segment {
        label,
        markdown,
        rate_thresholds: rate_thresholds(p.drive.omega),
        start_time: sim.time,
        start_step: sim.steps,
    }
}
