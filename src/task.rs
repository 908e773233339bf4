//! One task of a plan on disk: its folder `runs/<task>-<name>/`, what is there (finished,
//! failed, interrupted), and the session it runs: its own checkpoint resumed bit for bit
//! (a requeued or preempted task goes on), or a fresh run on the plan's shared bed.

use std::path::Path;

use anyhow::Context;

use crate::bed::{BedOrigin, load_or_prepare};
use crate::output::run::RunOutputs;
use crate::params::Params;
use crate::plan::{Entry, Plan, PlanError};
use crate::session::Session;
use crate::simulation::Simulation;
use crate::snapshot::Snapshot;
use crate::trade::RunCost;

/// Files of a task's folder: the periodic checkpoint, the final state, the cost (written
/// last: its presence means finished) and the error of a failed run. The results
/// (`results.json`, the CSV tables, the figures) are written beside them.
pub const CHECKPOINT: &str = "run.ckpt";
pub const STATE: &str = "run.state";
pub const COST: &str = crate::output::run::COST_FILE;
pub const FAILED: &str = "failed.txt";
/// Held locked by the run of the task while it runs (see [`Running`]).
pub const RUNNING: &str = "running.lock";

/// Where a task stands.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskState {
    Finished,
    /// The error it stopped with.
    Failed(String),
    /// Not (yet) finished: not started, started, running, or interrupted at some time.
    Unfinished(String),
}

/// What the task's folder says about it.
pub fn state(plan: &Plan, entry: &Entry) -> TaskState {
    let dir = plan.task_dir(entry);
    let cost = dir.join(COST);
    if cost.is_file() {
        let parsed = std::fs::read_to_string(&cost)
            .ok()
            .and_then(|t| serde_json::from_str::<RunCost>(&t).ok());
        return match parsed {
            Some(_) => TaskState::Finished,
            None => TaskState::Unfinished(format!("{COST} is unreadable: run the task again")),
        };
    }
    if let Ok(message) = std::fs::read_to_string(dir.join(FAILED)) {
        return TaskState::Failed(message.trim().to_string());
    }
    let run = Running::probe(&dir);
    let checkpoint = dir.join(CHECKPOINT);
    if checkpoint.is_file() {
        let snap = match Snapshot::load(&checkpoint) {
            Ok(s) => s,
            Err(e) => return TaskState::Unfinished(format!("its checkpoint is unreadable: {e}")),
        };
        let at = format!("t = {:.4} s of {} s", snap.time, entry.duration);
        return TaskState::Unfinished(match run {
            Some(Holder::Live(who)) => format!("running ({who}), its checkpoint at {at}"),
            Some(Holder::Gone) => format!(
                "interrupted at {at} (checkpoint {CHECKPOINT}; its run ended without stopping \
                 cleanly, so it may have gone on past it)"
            ),
            None => format!("interrupted at {at} (checkpoint {CHECKPOINT})"),
        });
    }
    TaskState::Unfinished(match run {
        Some(Holder::Live(who)) => format!("running ({who}), no checkpoint yet"),
        _ if dir.exists() => "started, no checkpoint yet".into(),
        _ => "not started".into(),
    })
}

/// What a task's [`RUNNING`] file says of its run.
#[derive(Clone, Debug, PartialEq)]
pub enum Holder {
    /// A process holds its lock; what the file says of it (pid, host).
    Live(String),
    /// Nobody holds it: the run died (killed, a second Ctrl-C) before it could remove it.
    Gone,
}

/// The lock a task's run holds on [`RUNNING`] in the task's folder while it runs: `collect`
/// tells a running task from an interrupted one by it (from another node too, where the
/// shared file system passes locks between nodes: NFS, Lustre mounted with `flock`), and a
/// second run of the same task is refused while the first holds it. The operating system
/// releases the lock of a run that dies; a run that ends by itself, or on the first Ctrl-C
/// or SIGTERM, removes the file.
pub struct Running {
    path: std::path::PathBuf,
    /// None where the file system offers no lock: the run goes on without one.
    locked: Option<std::fs::File>,
}

impl Running {
    /// Takes the lock for the task in `dir`, or refuses ([`PlanError::Conflict`]) while
    /// another run holds it. A `collect` probing the lock holds it for an instant, so a
    /// held lock is tried for half a second before the task is refused.
    pub fn start(dir: &Path) -> Result<Self, PlanError> {
        use std::io::Write;
        let path = dir.join(RUNNING);
        let mut tries = 0;
        let file = loop {
            let file = match std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .read(true)
                .write(true)
                .open(&path)
            {
                Ok(f) => f,
                Err(e) => {
                    eprintln!("warning: cannot write {} ({e})", path.display());
                    return Ok(Self { path, locked: None });
                }
            };
            match file.try_lock() {
                // The holder before may have removed the file between our open and our
                // lock: then this lock is on a file nobody else can see, and is taken again.
                Ok(()) if same_file(&file, &path) => break file,
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) if tries < 10 => {
                    std::thread::sleep(std::time::Duration::from_millis(50))
                }
                Err(std::fs::TryLockError::WouldBlock) => {
                    let who = holder_text(&file);
                    return Err(PlanError::Conflict {
                        dir: dir.to_path_buf(),
                        message: format!(
                            "the task is running already ({who}): not started twice (if that \
                             process is gone, remove {RUNNING} to start it anyway)"
                        ),
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => {
                    eprintln!("warning: cannot lock {} ({e})", path.display());
                    return Ok(Self { path, locked: None });
                }
            }
            tries += 1;
        };
        // The UTS host name, what `hostname` prints (the crate is Unix-only already).
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map_or_else(|_| "an unknown host".into(), |h| h.trim().to_string());
        let who = format!("pid {} on {host}", std::process::id());
        if let Err(e) = file
            .set_len(0)
            .and_then(|()| (&file).write_all(who.as_bytes()))
            .and_then(|()| file.sync_data())
        {
            eprintln!("warning: cannot write {} ({e})", path.display());
        }
        Ok(Self {
            path,
            locked: Some(file),
        })
    }

    /// Whether a run holds the lock in `dir`; None where there is no [`RUNNING`] file or
    /// the file system cannot say.
    pub fn probe(dir: &Path) -> Option<Holder> {
        let file = std::fs::File::open(dir.join(RUNNING)).ok()?;
        match file.try_lock_shared() {
            Ok(()) => Some(Holder::Gone),
            Err(std::fs::TryLockError::WouldBlock) => Some(Holder::Live(holder_text(&file))),
            Err(std::fs::TryLockError::Error(_)) => None,
        }
    }
}

impl Drop for Running {
    /// Removes the file while still holding its lock, so that it is never seen unlocked. A
    /// panicking run leaves it, so that `collect` says it died.
    fn drop(&mut self) {
        if self.locked.is_some() && !std::thread::panicking() {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Whether the open `file` is still the one at `path`.
fn same_file(file: &std::fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

/// What the holder wrote of itself, or "pid unknown" before it has written.
fn holder_text(file: &std::fs::File) -> String {
    let mut text = String::new();
    let _ = std::io::Read::read_to_string(&mut &*file, &mut text);
    match text.trim() {
        "" => "pid unknown".into(),
        t => t.to_string(),
    }
}

/// Whether the task's folder holds anything (a run of this plan, finished or not) besides
/// the [`RUNNING`] file a dead run left.
pub fn has_output(plan: &Plan, entry: &Entry) -> bool {
    let dir = plan.task_dir(entry);
    let left = |name: &std::ffi::OsStr| {
        name == RUNNING && !matches!(Running::probe(&dir), Some(Holder::Live(_)))
    };
    std::fs::read_dir(&dir).is_ok_and(|d| d.flatten().any(|f| !left(&f.file_name())))
}

/// The task number: `task`, else `SLURM_ARRAY_TASK_ID`.
pub fn index(task: Option<usize>) -> Result<usize, PlanError> {
    if let Some(t) = task {
        return Ok(t);
    }
    match std::env::var("SLURM_ARRAY_TASK_ID") {
        Ok(v) => v.trim().parse().map_err(|_| {
            PlanError::Input(format!("SLURM_ARRAY_TASK_ID = {v:?} is not a task number"))
        }),
        Err(_) => Err(PlanError::Input(
            "--task N is needed outside a Slurm job array (SLURM_ARRAY_TASK_ID is not set)".into(),
        )),
    }
}

/// Records why a task failed, for `collect` (a later run of the task removes it).
pub fn mark_failed(plan: &Plan, entry: &Entry, message: &str) -> std::io::Result<()> {
    let dir = plan.task_dir(entry);
    std::fs::create_dir_all(&dir)?;
    crate::plan::write_atomically(&dir.join(FAILED), &format!("{message}\n"))
}

/// The outputs of a task, all in its folder and unrecorded, its periodic checkpoints kept
/// in `checkpoints/` for its windows; `resume` is the command that continues it.
pub fn outputs(plan: &Plan, entry: &Entry, resume: String) -> RunOutputs {
    let folder = plan.task_dir(entry);
    RunOutputs {
        recording: None,
        checkpoint: folder.join(CHECKPOINT),
        state: folder.join(STATE),
        history: Some(folder.join(crate::output::windows::HISTORY)),
        results: folder,
        resume,
    }
}

/// How a task's session began.
pub enum Start {
    /// From its own checkpoint, at this simulated time \[s\].
    Resumed(f64),
    /// On a settled bed, loaded or prepared.
    Fresh(BedOrigin),
}

/// The session of a task: its checkpoint resumed if it has one, else a fresh run on the
/// plan's bed. A checkpoint written for other parameters than the entry's is refused.
pub fn open(plan: &Plan, entry: &Entry) -> anyhow::Result<(Session, Start)> {
    let params = plan.params(entry)?;
    let dir = plan.task_dir(entry);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let _ = std::fs::remove_file(dir.join(FAILED));
    let checkpoint = dir.join(CHECKPOINT);
    if checkpoint.is_file() {
        let snap = Snapshot::load(&checkpoint)?;
        if snap.session.as_ref().map(|s| &s.params) != Some(&params) {
            return Err(PlanError::Conflict {
                dir,
                message: format!(
                    "{CHECKPOINT} was not written for plan entry {} ({}): move it away to \
                     run the entry afresh",
                    entry.task, entry.name
                ),
            }
            .into());
        }
        let time = snap.time;
        return Ok((Session::resume(snap, None, None)?, Start::Resumed(time)));
    }
    let (bed, origin) = shared_bed(plan, &params, &dir)?;
    Ok((Session::new(params, bed, None, None), Start::Fresh(origin)))
}

/// The plan's bed for these parameters, prepared by the first task that needs it while the
/// others with the same bed wait on its lock (a kc sweep prepares once per seed). Where the
/// file system offers no lock, the task prepares a bed of its own.
fn shared_bed(
    plan: &Plan,
    params: &Params,
    task_dir: &Path,
) -> anyhow::Result<(Simulation, BedOrigin)> {
    let path = plan.bed_path(params);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)?;
    }
    let lock_path = path.with_extension("lock");
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .with_context(|| format!("opening {}", lock_path.display()))?;
    match lock.lock() {
        // Released when `lock` is dropped, after the bed is saved.
        Ok(()) => load_or_prepare(params, Some(&path), &mut |_| {}),
        Err(e) => {
            eprintln!(
                "warning: cannot lock {} ({e}): this task prepares a bed of its own",
                lock_path.display()
            );
            load_or_prepare(params, Some(&task_dir.join("own.bed")), &mut |_| {})
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("shearband-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_held_lock_is_a_running_task_and_a_left_file_an_ended_one() {
        let dir = folder("running");
        assert_eq!(Running::probe(&dir), None, "no file, no run");
        let run = Running::start(&dir).unwrap();
        let who = format!("pid {} on ", std::process::id());
        assert!(
            matches!(Running::probe(&dir), Some(Holder::Live(w)) if w.starts_with(&who)),
            "{:?}",
            Running::probe(&dir)
        );
        let twice = Running::start(&dir).err().map(|e| e.to_string());
        assert!(
            twice
                .as_deref()
                .is_some_and(|e| e.contains(&format!("running already ({who}"))
                    && e.contains(&format!("remove {RUNNING}"))),
            "{twice:?}"
        );
        drop(run);
        assert!(
            !dir.join(RUNNING).exists(),
            "a run that ends removes the file"
        );
        // A killed run leaves the file, unlocked.
        std::fs::write(dir.join(RUNNING), "pid 1 on elsewhere").unwrap();
        assert_eq!(Running::probe(&dir), Some(Holder::Gone));
        let again = Running::start(&dir).unwrap();
        assert!(matches!(Running::probe(&dir), Some(Holder::Live(w)) if w.starts_with(&who)));
        drop(again);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
