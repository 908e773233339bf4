//! A session: one settled bed in memory, sheared in one or more segments whose parameters
//! (kc, Ω) may change in between, with frames streamed to a recorder.
//!
//! `shearband run` is a session with one segment; `shearband interactive` reads
//! [`Control`] lines from stdin; tests drive [`Session::apply`] directly.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Context;

use crate::export::Series;
use crate::export::vtk::VtkSeries;
use crate::measure::analysis::{Results, analyze, radius_moments};
use crate::measure::fields::{BinFields, FieldAverage, Grid};
use crate::measure::profile::{BandFit, SurfaceProfile, surface_height};
use crate::measure::stats::{Stats, stats};
use crate::params::Params;
use crate::prepare::{bed_height, start_shear};
use crate::recording::frame::{
    ForceOptions, Frame, FrameCapture, Segment, force_network, rate_thresholds, scene,
};
use crate::recording::{Message, Recorder};
use crate::simulation::Simulation;
use crate::snapshot::{SessionState, Snapshot};

/// Most steps between two looks at the stop flag (Ctrl-C answers within this many steps).
const STOP_POLL: u64 = 256;

/// A command of the control channel.
#[derive(Clone, Debug, PartialEq)]
pub enum Control {
    /// `set kc X`: adhesion stiffness [N/m, paper units] for the following runs.
    SetKc(f64),
    /// `set omega X`: rotation rate [rev/s] for the following runs.
    SetOmega(f64),
    /// `run T`: shear for T simulated seconds.
    Run(f64),
    /// `status`: one line about the state.
    Status,
    /// `save PATH`: write the current state.
    Save(PathBuf),
    /// `quit`.
    Quit,
}

impl Control {
    /// Parses one line of the control language; the error is one line for the user.
    pub fn parse(line: &str) -> Result<Self, String> {
        let words: Vec<&str> = line.split_whitespace().collect();
        let number = |w: Option<&&str>, what: &str| -> Result<f64, String> {
            let w = w.ok_or_else(|| format!("{what}: missing value"))?;
            let v: f64 = w
                .parse()
                .map_err(|_| format!("{what}: {w:?} is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what}: {w} is not finite"))
            }
        };
        match words.as_slice() {
            ["set", "kc", rest @ ..] if rest.len() <= 1 => {
                let v = number(rest.first(), "set kc")?;
                if v < 0.0 {
                    return Err(format!("set kc: {v} must be >= 0 N/m"));
                }
                Ok(Control::SetKc(v))
            }
            ["set", "omega", rest @ ..] if rest.len() <= 1 => {
                let v = number(rest.first(), "set omega")?;
                if v < 0.0 {
                    return Err(format!("set omega: {v} must be >= 0 rev/s"));
                }
                Ok(Control::SetOmega(v))
            }
            ["run", rest @ ..] if rest.len() <= 1 => {
                let v = number(rest.first(), "run")?;
                if v <= 0.0 {
                    return Err(format!("run: {v} must be > 0 simulated seconds"));
                }
                Ok(Control::Run(v))
            }
            ["status"] => Ok(Control::Status),
            ["save", path] => Ok(Control::Save(PathBuf::from(path))),
            ["quit"] | ["exit"] => Ok(Control::Quit),
            [] => Err("empty command".into()),
            _ => Err(format!(
                "unknown command {line:?}; expected: set kc X | set omega X | run T | status | save PATH | quit"
            )),
        }
    }
}

/// The empty surface profile of a run of `params` on `bed` (a checkpoint's must be one of
/// these, [`crate::state_check`]).
pub(crate) fn surface_profile(params: &Params, bed: &Simulation) -> SurfaceProfile {
    let mean_d = 2.0 * params.derived().mean_radius;
    let frame_dt = 1.0 / params.record.frames_per_second;
    let window = (params.record.profile_window / frame_dt).round().max(1.0) as usize;
    SurfaceProfile::new(bed, mean_d, params.record.surface_depth * mean_d, window)
}

/// What a finished session reports.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub steps: u64,
    /// Particles × steps of this session.
    pub particle_steps: u64,
    pub simulated_time: f64,
    pub wall_seconds: f64,
    pub frames_sent: u64,
    pub frames_skipped: u64,
    pub band: Option<BandFit>,
    pub stats: Stats,
    pub inertial_number: Option<f64>,
    /// Neighbour-list rebuilds in this session (the start of the shear included): with the
    /// skin, what a fast shear costs beyond its steps.
    pub rebuilds: u64,
}

/// One bed, its parameters and its recording.
pub struct Session {
    pub params: Params,
    pub sim: Simulation,
    recorder: Option<Recorder>,
    capture: FrameCapture,
    profile: SurfaceProfile,
    force: ForceOptions,
    segment: Option<Segment>,
    /// A new segment starts with the next run (parameters changed, or a fresh recording).
    new_segment: bool,
    /// The contact law and drive must be (re)applied to the bed before the next run.
    params_changed: bool,
    frames: u64,
    checkpoint: Option<PathBuf>,
    next_checkpoint: f64,
    stop: Option<Arc<AtomicBool>>,
    /// Time-averaged fields (created once `average_from` is reached).
    fields: Option<FieldAverage>,
    /// Start of the averaging window \[s\].
    average_from: f64,
    /// A mobile particle above this height means the run blew up \[m\].
    ceiling: f64,
    started: Instant,
    /// The simulation's rebuild count when the session took it (a saved state carries its
    /// count, settling included).
    rebuilds_at_start: u64,
    last_frame: (Instant, u64),
    last_band: Option<BandFit>,
    last_stats: Stats,
    /// Every `record.vtk_every`-th frame also goes here ([`Session::with_vtk`]).
    vtk: Option<VtkSeries>,
}

impl Session {
    /// Takes a settled bed; sends the static scene to the recorder.
    pub fn new(
        params: Params,
        bed: Simulation,
        recorder: Option<Recorder>,
        slab: Option<(f64, f64)>,
    ) -> Self {
        let profile = surface_profile(&params, &bed);
        let next_checkpoint = bed.time + params.record.checkpoint_every;
        let average_from = bed.time + params.record.average_after * params.drive.duration;
        let mut session = Self::assemble(
            params,
            bed,
            recorder,
            slab,
            profile,
            0,
            next_checkpoint,
            true,
        );
        session.average_from = average_from;
        session
    }

    /// Continues from a checkpoint written by [`Session::checkpoint_to`], bit for bit.
    pub fn resume(
        checkpoint: Snapshot,
        recorder: Option<Recorder>,
        slab: Option<(f64, f64)>,
    ) -> anyhow::Result<Self> {
        let mut checkpoint = checkpoint;
        let state = checkpoint
            .session
            .take()
            .context("this state file is a bed or final state, not a run checkpoint")?;
        let sim = checkpoint.into_simulation();
        let mut s = Self::assemble(
            state.params,
            sim,
            recorder,
            slab,
            state.profile,
            state.frames,
            state.next_checkpoint,
            false,
        );
        s.fields = state.fields;
        s.average_from = state.average_from;
        Ok(s)
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        params: Params,
        sim: Simulation,
        recorder: Option<Recorder>,
        slab: Option<(f64, f64)>,
        profile: SurfaceProfile,
        frames: u64,
        next_checkpoint: f64,
        params_changed: bool,
    ) -> Self {
        if let Some(r) = &recorder {
            r.send(Message::Scene(Box::new(scene(
                &sim,
                bed_height(&sim.particles),
            ))));
        }
        let force = ForceOptions {
            slab,
            max_segments: params.record.max_force_segments,
        };
        let ceiling = 10.0 * bed_height(&sim.particles).max(1e-3);
        let rebuilds_at_start = sim.rebuilds;
        Self {
            params,
            sim,
            recorder,
            capture: FrameCapture::default(),
            profile,
            force,
            segment: None,
            new_segment: true,
            params_changed,
            frames,
            checkpoint: None,
            next_checkpoint,
            stop: None,
            fields: None,
            average_from: 0.0,
            ceiling,
            started: Instant::now(),
            rebuilds_at_start,
            last_frame: (Instant::now(), 0),
            last_band: None,
            last_stats: Stats::default(),
            vtk: None,
        }
    }

    /// Writes periodic checkpoints (every `record.checkpoint_every` simulated seconds) to
    /// `path`, replacing the previous one atomically.
    pub fn with_checkpoints(mut self, path: PathBuf) -> Self {
        self.checkpoint = Some(path);
        self
    }

    /// Writes every `record.vtk_every`-th frame as VTK files into `dir` (nothing if 0). A
    /// resumed run goes on with the index there, keeping the frames up to its checkpoint.
    pub fn with_vtk(mut self, dir: PathBuf) -> Self {
        self.vtk = (self.params.record.vtk_every > 0).then(|| {
            if self.frames > 0 {
                VtkSeries::continuing(&dir, self.sim.time)
            } else {
                VtkSeries::new(&dir)
            }
        });
        self
    }

    /// Stops a run after the current step once `flag` is set (by a signal handler).
    pub fn with_stop_flag(mut self, flag: Arc<AtomicBool>) -> Self {
        self.stop = Some(flag);
        self
    }

    /// Writes a checkpoint to `path` (see [`Snapshot::take`] for why it rebuilds first).
    pub fn checkpoint_to(&mut self, path: &Path) -> anyhow::Result<()> {
        let snap = Snapshot::take(&mut self.sim);
        self.save_checkpoint(snap, path)
    }

    /// After the stop flag: runs on, at most to step `target`, to the end of the next step
    /// that rebuilt the neighbour list (every few hundred steps of a sheared bed), and says
    /// whether it reached `target`. There the state is that of a fresh list, so
    /// [`Session::checkpoint_as_is`] saves it without the rebuild of a checkpoint, which the
    /// uninterrupted run does not do at that step (it would wrap particles and re-sort the
    /// pair sums early): the run resumed from it is the uninterrupted run, bit for bit.
    pub fn run_to_rebuild(&mut self, target: u64) -> anyhow::Result<bool> {
        let stop = self.stop.take();
        let rebuilds = self.sim.rebuilds;
        let mut outcome = Ok(());
        while self.sim.steps < target && self.sim.rebuilds == rebuilds {
            outcome = self.run_until(self.sim.steps + 1).map(|_| ());
            if outcome.is_err() {
                break;
            }
        }
        self.stop = stop;
        outcome.map(|()| self.sim.steps >= target)
    }

    /// Writes a checkpoint of the state as it is, without a rebuild: right after one
    /// (see [`Session::run_to_rebuild`]).
    pub fn checkpoint_as_is(&mut self, path: &Path) -> anyhow::Result<()> {
        let snap = Snapshot::of(&self.sim);
        self.save_checkpoint(snap, path)
    }

    fn save_checkpoint(&self, mut snap: Snapshot, path: &Path) -> anyhow::Result<()> {
        snap.session = Some(SessionState {
            params: self.params.clone(),
            profile: self.profile.clone(),
            frames: self.frames,
            next_checkpoint: self.next_checkpoint,
            fields: self.fields.clone(),
            average_from: self.average_from,
        });
        snap.save(path)
            .with_context(|| format!("writing checkpoint {}", path.display()))
    }

    /// Path of the periodic checkpoints, if any.
    pub fn checkpoint_path(&self) -> Option<&Path> {
        self.checkpoint.as_deref()
    }

    /// Edits the parameters for the next run; an edit that fails validation changes nothing.
    fn change_params(&mut self, edit: impl FnOnce(&mut Params)) -> Result<(), String> {
        let mut p = self.params.clone();
        edit(&mut p);
        p.validate().map_err(|e| e.to_string())?;
        self.params = p;
        self.params_changed = true;
        self.new_segment = true;
        Ok(())
    }

    /// Applies one control command; Ok carries the one-line reply. Errors change nothing.
    pub fn apply(&mut self, command: Control) -> Result<String, String> {
        match command {
            Control::SetKc(kc) => {
                self.change_params(|p| p.material.kc = kc)?;
                Ok(format!("kc = {kc} N/m from the next run"))
            }
            Control::SetOmega(omega) => {
                self.change_params(|p| p.drive.omega = omega)?;
                Ok(format!("omega = {omega} rev/s from the next run"))
            }
            Control::Run(t) => {
                self.run_for(t).map_err(|e| format!("{e:#}"))?;
                Ok(self.status())
            }
            Control::Status => Ok(self.status()),
            Control::Save(path) => {
                if crate::output::holds_output(&path) {
                    return Err(format!(
                        "save {}: the file exists; a state is never written over another, \
                         choose a new name",
                        path.display()
                    ));
                }
                Snapshot::take(&mut self.sim)
                    .save(&path)
                    .map_err(|e| format!("save {}: {e}", path.display()))?;
                Ok(format!(
                    "saved state at t = {:.4} s to {}",
                    self.sim.time,
                    path.display()
                ))
            }
            Control::Quit => Ok("bye".into()),
        }
    }

    /// One line: time, parameters, band and Bond number.
    pub fn status(&self) -> String {
        let band = match self.last_band {
            Some(b) => format!(
                "Rs-Rc = {:.2} mm, W = {:.2} mm",
                (self.sim.cell.split_radius - b.rc) * 1e3,
                b.width * 1e3
            ),
            None => "no band fit yet".into(),
        };
        format!(
            "t = {:.3} s, kc = {} N/m, omega = {} rev/s, {band}, Bo = {:.2}, Z = {:.2}",
            self.sim.time,
            self.params.material.kc,
            self.params.drive.omega,
            self.last_stats.bond_number,
            self.last_stats.coordination
        )
    }

    fn begin_segment(&mut self) {
        if self.params_changed {
            if self.segment.is_some() {
                // A new segment of an interactive session: average it on its own.
                self.fields = None;
                self.average_from = self.sim.time;
            }
            start_shear(&mut self.sim, &self.params);
            self.profile.clear();
            self.params_changed = false;
        }
        self.capture = FrameCapture::default();
        let p = &self.params;
        let d = p.derived();
        let label = format!("kc={} N/m, omega={} rev/s", p.material.kc, p.drive.omega);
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
            self.sim.particles.mobile_count(),
            self.sim.time
        );
        let segment = Segment {
            label,
            markdown,
            rate_thresholds: rate_thresholds(p.drive.omega),
            start_time: self.sim.time,
            start_step: self.sim.steps,
        };
        if let Some(r) = &self.recorder {
            r.send(Message::Segment(Box::new(segment.clone())));
        }
        self.segment = Some(segment);
        self.new_segment = false;
    }

    /// Shears for `duration` simulated seconds; see [`Session::run_until`].
    pub fn run_for(&mut self, duration: f64) -> anyhow::Result<bool> {
        let dt = self.params.derived().dt;
        let target = self.sim.steps + (duration / dt).round().max(1.0) as u64;
        self.run_until(target)
    }

    /// Shears up to step `target` (steps count from the start of shear), logging a frame
    /// every 1/frames_per_second and writing the periodic checkpoints. Returns false if the
    /// stop flag ended the run early (after a complete step).
    pub fn run_until(&mut self, target: u64) -> anyhow::Result<bool> {
        if self.new_segment || self.params_changed {
            self.begin_segment();
        }
        let dt = self.sim.dt;
        let every = ((1.0 / self.params.record.frames_per_second) / dt)
            .round()
            .max(1.0) as u64;
        let checkpoint_every = self.params.record.checkpoint_every;
        while self.sim.steps < target {
            if self
                .stop
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed))
            {
                return Ok(false);
            }
            // Run up to the next frame, checkpoint or the target in one stretch (the
            // steps in between fuse their passes), polling the stop flag at least every
            // STOP_POLL steps.
            let mut stretch = (every - self.sim.steps % every)
                .min(target - self.sim.steps)
                .min(STOP_POLL);
            if checkpoint_every > 0.0 {
                // Steps until the checkpoint test below first holds, on the same sums of dt.
                let threshold = self.next_checkpoint - 0.5 * dt;
                let (mut time, mut k) = (self.sim.time, 0);
                while k < stretch {
                    time += dt;
                    k += 1;
                    if time >= threshold {
                        break;
                    }
                }
                stretch = k;
            }
            self.sim.run_steps(stretch);
            if self.sim.steps.is_multiple_of(every) {
                self.sim.ensure_pair_records();
                self.sim.check_health(self.ceiling)?;
                self.frame()?;
            }
            if checkpoint_every > 0.0 && self.sim.time >= self.next_checkpoint - 0.5 * dt {
                self.next_checkpoint += checkpoint_every;
                // The rebuild happens with or without a file, so that writing checkpoints
                // never changes a trajectory.
                match self.checkpoint.clone() {
                    Some(path) => self.checkpoint_to(&path)?,
                    None => self.sim.rebuild(),
                }
            }
        }
        Ok(true)
    }

    /// Measures, writes the VTK files of every `record.vtk_every`-th frame and, if
    /// recording, sends a frame (the caller has made the pair records current).
    fn frame(&mut self) -> anyhow::Result<()> {
        let mean_radius = self.params.derived().mean_radius;
        self.profile.accumulate(&self.sim);
        let profile = self.profile.profile();
        let band = profile.fit();
        self.last_band = band.or(self.last_band);
        self.last_stats = stats(&self.sim, mean_radius);
        if self.sim.time >= self.average_from {
            let sim = &self.sim;
            let params = &self.params;
            self.fields
                .get_or_insert_with(|| {
                    let size = params.record.field_bin * 2.0 * mean_radius;
                    FieldAverage::new(
                        Grid::new(sim, size, bed_height(&sim.particles)),
                        params.record.wall_layers,
                    )
                })
                .accumulate(sim);
        }
        if let Some(vtk) = &mut self.vtk
            && self.frames.is_multiple_of(self.params.record.vtk_every)
        {
            vtk.write(&self.sim, self.frames)
                .with_context(|| format!("writing VTK frame {}", self.frames))?;
        }
        let Some(recorder) = self.recorder.as_mut() else {
            self.frames += 1;
            return Ok(());
        };
        let now = Instant::now();
        let (t0, s0) = self.last_frame;
        let rate = self.sim.particles.len() as f64 * (self.sim.steps - s0) as f64
            / now.duration_since(t0).as_secs_f64().max(1e-9);
        self.last_frame = (now, self.sim.steps);
        let (positions, radii, azimuthal_rate) = self.capture.particles(&self.sim);
        let forces = (self.frames.is_multiple_of(self.params.record.force_every))
            .then(|| force_network(&self.sim, self.force));
        let frame = Frame {
            time: self.sim.time,
            step: self.sim.steps,
            positions,
            radii,
            azimuthal_rate,
            forces,
            profile: Some((profile, band)),
            stats: self.last_stats,
            particle_steps_per_second: rate,
        };
        recorder.offer(frame);
        self.frames += 1;
        Ok(())
    }

    /// Analyzes the time-averaged fields of the window so far (None before it starts).
    pub fn results(&self) -> Option<(Results, Vec<BinFields>)> {
        let fields = self.fields.as_ref()?;
        let p = &self.params;
        let results = analyze(
            fields,
            &self.sim.law,
            radius_moments(&self.sim.particles),
            self.sim.cell.split_radius,
            surface_height(&self.sim),
            p.record.analysis_options(),
        );
        Some((results, fields.fields()))
    }

    /// The latest band fit of the surface profile.
    pub fn band(&self) -> Option<BandFit> {
        self.last_band
    }

    /// Inertial number I = γ̇·d/√(p/ρ) in the band at the surface layer's depth, with γ̇ the
    /// largest strain rate of the fitted eq. (5) profile.
    pub fn inertial_number(&self) -> Option<f64> {
        let b = self.last_band?;
        let d = self.params.derived();
        let omega = d.omega_rad;
        let strain_rate = b.rc * omega * 2.0 * b.a2.abs() / (std::f64::consts::PI.sqrt() * b.width);
        let depth = self.params.record.surface_depth * 2.0 * d.mean_radius;
        let p =
            d.density * self.params.prepare.packing_fraction * self.params.drive.gravity * depth;
        Some(strain_rate * 2.0 * d.mean_radius / (p / d.density).sqrt())
    }

    /// Sends the summary, flushes the recording and reports.
    pub fn finish(mut self) -> anyhow::Result<Summary> {
        let summary = Summary {
            steps: self.sim.steps,
            particle_steps: self.sim.steps * self.sim.particles.len() as u64,
            simulated_time: self.sim.time,
            wall_seconds: self.started.elapsed().as_secs_f64(),
            frames_sent: self.recorder.as_ref().map_or(0, |r| r.sent()),
            frames_skipped: self.recorder.as_ref().map_or(0, |r| r.skipped()),
            band: self.last_band,
            stats: self.last_stats,
            inertial_number: self.inertial_number(),
            rebuilds: self.sim.rebuilds - self.rebuilds_at_start,
        };
        let results = self.results();
        if let Some(mut r) = self.recorder.take() {
            if let Some(results) = results {
                r.send(Message::Results(Box::new(results)));
            }
            r.send(Message::Summary(summary.to_markdown(&self.sim)));
            r.finish()?;
        }
        Ok(summary)
    }
}

impl Summary {
    /// Markdown for the recording's summary document.
    pub fn to_markdown(&self, sim: &Simulation) -> String {
        let band = match self.band {
            Some(b) => format!(
                "| Rs - Rc (top) | {:.3} mm |\n| W (top) | {:.3} ± {:.3} mm |\n| A1, A2 | {:.3}, {:.3} |\n",
                (sim.cell.split_radius - b.rc) * 1e3,
                b.width * 1e3,
                b.width_error * 1e3,
                b.a1,
                b.a2
            ),
            None => "| band | no fit |\n".into(),
        };
        format!(
            "# Run summary\n\n| quantity | value |\n|---|---|\n\
             | steps | {} |\n| simulated time | {:.4} s |\n| wall time | {:.1} s |\n\
             | frames recorded / skipped | {} / {} |\n{band}\
             | global Bond number | {:.3} |\n| coordination number | {:.3} |\n\
             | inertial number | {} |\n",
            self.steps,
            self.simulated_time,
            self.wall_seconds,
            self.frames_sent,
            self.frames_skipped,
            self.stats.bond_number,
            self.stats.coordination,
            self.inertial_number
                .map_or("n/a".into(), |i| format!("{i:.2e}"))
        )
    }
}
