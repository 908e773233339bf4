//! `shearband run`: a preset (or a checkpoint, or a plan's task) sheared to its duration,
//! its outputs written; Ctrl-C or SIGTERM checkpoints it.

use std::time::Instant;

use anyhow::Context;

use shearband::bed::BedOrigin;
use shearband::output::run::{Finished, RunOutputs};
use shearband::session::Session;

use super::args::RunArgs;
use super::open::open_session;
use super::progress::{LOG_MARKS, log_line, shear_bar};
use super::signals::Stop;

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    if let Some(dir) = &args.plan {
        return run_task(dir, args.task);
    }
    let (session, outputs) = open_session(args, true)?;
    if let Some(stop) = shear(session, &outputs)? {
        stop.exit();
    }
    Ok(())
}

/// `shearband run --plan DIR [--task N]`: one task of a plan, in its own folder.
fn run_task(dir: &std::path::Path, task: Option<usize>) -> anyhow::Result<()> {
    use shearband::task::{self, Start, TaskState};
    let plan = shearband::plan::Plan::load(dir)?;
    let entry = plan.entry(task::index(task)?)?.clone();
    let label = format!("task {} ({})", entry.task, entry.name);
    let folder = plan.task_dir(&entry);
    std::fs::create_dir_all(&folder).with_context(|| format!("creating {}", folder.display()))?;
    // Taken before the state is read, so that a run finishing meanwhile is not run again.
    let running = task::Running::start(&folder)?;
    if task::state(&plan, &entry) == TaskState::Finished {
        eprintln!("{label} has finished: {} (not run again)", folder.display());
        return Ok(());
    }
    let outcome = task::open(&plan, &entry).and_then(|(session, start)| {
        match start {
            Start::Resumed(t) => eprintln!("{label}: resuming its checkpoint at t = {t:.4} s"),
            Start::Fresh(BedOrigin::Loaded(p)) => {
                eprintln!("{label}: starting on the settled bed {}", p.display())
            }
            Start::Fresh(BedOrigin::Prepared(r, p)) => eprintln!(
                "{label}: prepared the settled bed {} ({} particles, settled {:.3} s simulated)",
                p.display(),
                session.sim.particles.len(),
                r.time
            ),
        }
        let resume = format!(
            "shearband run --plan {} --task {}",
            dir.display(),
            entry.task
        );
        shear(session, &task::outputs(&plan, &entry, resume))
    });
    if let Err(e) = &outcome {
        let _ = task::mark_failed(&plan, &entry, &format!("{e:#}"));
    }
    drop(running);
    if let Some(stop) = outcome? {
        stop.exit();
    }
    Ok(())
}

/// Shears a session to its duration and writes its outputs. The first Ctrl-C or SIGTERM
/// finishes the step, flushes the recording and writes the checkpoint; the stop is
/// returned, for the caller to exit with 128 + the signal (130, 143) once it has cleaned up.
fn shear(session: Session, out: &RunOutputs) -> anyhow::Result<Option<Stop>> {
    let stop = Stop::on_signals()?;
    let mut session = session
        .with_checkpoints(out.checkpoint.clone())
        .with_vtk(out.results.join("vtk"))
        .with_stop_flag(stop.flag.clone());
    if let Some(history) = &out.history {
        session = session.with_checkpoint_history(history.clone());
    }
    let target = (session.params.drive.duration / session.params.derived().dt).round() as u64;
    let stopped_at = shear_to(&mut session, target)?;
    // A checkpoint continues bit for bit only where the list was just rebuilt: step on to
    // the next rebuild (a few hundred steps), or to the end of the run.
    if let Some(stopped_at) = stopped_at {
        if session.run_to_rebuild(target)? {
            eprintln!("stopped within a list rebuild of the end: the run is complete");
        } else {
            interrupted(session, out, stopped_at)?;
            return Ok(Some(stop));
        }
    }
    let finished = out.write(session)?;
    say_results(&finished);
    let s = &finished.summary;
    eprintln!(
        "done: {} steps, {:.3} s simulated in {:.1} s wall ({:.2e} particle-steps/s, {} list \
         rebuilds); frames recorded {} (skipped {}); {}; inertial number {}",
        s.steps,
        s.simulated_time,
        s.wall_seconds,
        s.particle_steps as f64 / s.wall_seconds,
        s.rebuilds,
        s.frames_sent,
        s.frames_skipped,
        s.band.map_or("no band fit".into(), |b| format!(
            "band at the top: Rc = {:.2} mm, W = {:.2} mm",
            b.rc * 1e3,
            b.width * 1e3
        )),
        s.inertial_number
            .map_or("n/a".into(), |i| format!("{i:.2e}"))
    );
    say_files(&finished, out);
    serve_until_stopped(&stop);
    Ok(None)
}

/// Waits for Ctrl-C (or SIGTERM) while a web viewer still serves the finished run.
pub fn serve_until_stopped(stop: &Stop) {
    if !shearband::recording::serving_web() {
        return;
    }
    eprintln!("the run is over; the web viewer goes on serving it: Ctrl-C to stop");
    while !stop.stopped() {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    shearband::recording::stop_serving();
}

/// Runs to step `target` in chunks, showing progress; returns the step where the stop flag
/// ended the run, if it did.
fn shear_to(session: &mut Session, target: u64) -> anyhow::Result<Option<u64>> {
    let progress = shear_bar(target.saturating_sub(session.sim.steps));
    let chunk = (target / 200).max(1);
    let start_steps = session.sim.steps;
    let t0 = Instant::now();
    let mut logged = LOG_MARKS * start_steps / target.max(1);
    while session.sim.steps < target {
        let next = (session.sim.steps + chunk).min(target);
        if !session.run_until(next)? {
            progress.finish_and_clear();
            return Ok(Some(session.sim.steps));
        }
        progress.set_position(session.sim.steps - start_steps);
        let steps_per_second =
            (session.sim.steps - start_steps) as f64 / t0.elapsed().as_secs_f64();
        let rate = steps_per_second * session.sim.particles.len() as f64;
        progress.set_message(format!("{} | {rate:.2e} p-steps/s", session.status()));
        // A batch job's log has no bar: it gets a plain line at every 5 % of the run instead.
        let mark = LOG_MARKS * session.sim.steps / target;
        if progress.is_hidden() && mark > logged && session.sim.steps < target {
            logged = mark;
            let to_go = (target - session.sim.steps) as f64 / steps_per_second;
            eprintln!(
                "{}",
                log_line(session.sim.steps, target, &session.status(), rate, to_go)
            );
        }
    }
    progress.finish_and_clear();
    Ok(None)
}

/// Checkpoints an interrupted run (at the rebuild after `stopped_at`) and flushes its
/// recording.
fn interrupted(mut session: Session, out: &RunOutputs, stopped_at: u64) -> anyhow::Result<()> {
    session.checkpoint_as_is(&out.checkpoint)?;
    let time = session.sim.time;
    let ran_on = session.sim.steps - stopped_at;
    session.finish()?;
    eprintln!(
        "interrupted at t = {time:.4} s ({ran_on} steps on, to the next list rebuild): \
         recording flushed, checkpoint {} (continue with: {})",
        out.checkpoint.display(),
        out.resume
    );
    Ok(())
}

/// What the results folder holds, and the one-line analysis.
pub fn say_results(finished: &Finished) {
    if let Some((line, written)) = &finished.results {
        eprintln!("{}", written.line());
        eprintln!("{line}");
    }
}

/// The recording and the final state.
pub fn say_files(finished: &Finished, out: &RunOutputs) {
    if let Some(f) = &out.recording {
        eprintln!("recording: {}", f.display());
    }
    eprintln!(
        "final state: {} (state hash {:016x}, {} threads)",
        out.state.display(),
        finished.state_hash,
        rayon::current_num_threads()
    );
}
