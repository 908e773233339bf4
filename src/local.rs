//! The local executor of a plan: its tasks on this machine, `jobs` at a time, each as its
//! own `shearband run --plan DIR --task N` process. That is the command a Slurm array task
//! runs, so a sweep on one machine and one on a cluster share the code path and the bits.

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::plan::{Entry, Plan};
use crate::task;

/// How a task's process ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ended {
    Finished,
    /// Stopped by Ctrl-C or SIGTERM after writing its checkpoint (or before it had one).
    Stopped,
    /// With its error, also left in the task's folder for `collect`.
    Failed(String),
}

/// Runs `tasks` (indices into the plan), `jobs` processes at a time, and returns how each
/// ended, in the order they ended. Each process gets an equal share of the cores unless
/// `RAYON_NUM_THREADS` is set; with more than one job its output goes to
/// `logs/local-<task>-<name>.log` instead of the terminal. Once `stop` is set no further
/// task starts (the running ones see the same Ctrl-C and checkpoint).
pub fn run(
    exe: &Path,
    plan: &Plan,
    tasks: &[usize],
    jobs: usize,
    stop: &AtomicBool,
) -> Vec<(usize, Ended)> {
    let jobs = jobs.clamp(1, tasks.len().max(1));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs).max(1);
    let next = AtomicUsize::new(0);
    let ended = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                while !stop.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&t) = tasks.get(k) else { break };
                    let entry = &plan.runs[t];
                    let how = run_one(exe, plan, entry, jobs > 1, threads);
                    eprintln!(
                        "task {} ({}): {}",
                        entry.task,
                        entry.name,
                        match &how {
                            Ended::Finished => "finished".to_string(),
                            Ended::Stopped => "stopped".to_string(),
                            Ended::Failed(why) => format!("failed: {why}"),
                        }
                    );
                    ended.lock().expect("no panics while held").push((t, how));
                }
            });
        }
    });
    ended.into_inner().expect("no panics while held")
}

fn run_one(exe: &Path, plan: &Plan, entry: &Entry, logged: bool, threads: usize) -> Ended {
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg("--plan")
        .arg(&plan.dir)
        .arg("--task")
        .arg(entry.task.to_string())
        .env_remove("SLURM_ARRAY_TASK_ID");
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        cmd.env("RAYON_NUM_THREADS", threads.to_string());
    }
    let log = plan
        .dir
        .join("logs")
        .join(format!("local-{}.log", entry.folder()));
    if logged {
        let file = std::fs::create_dir_all(plan.dir.join("logs")).and_then(|()| {
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&log)
        });
        match file.and_then(|f| Ok((f.try_clone()?, f))) {
            Ok((out, err)) => {
                cmd.stdout(out).stderr(err);
            }
            Err(e) => return Ended::Failed(format!("cannot open {}: {e}", log.display())),
        }
        eprintln!(
            "task {} ({}): running, output in {}",
            entry.task,
            entry.name,
            log.display()
        );
    } else {
        eprintln!("task {} ({}): running", entry.task, entry.name);
    }
    let status = match cmd.status() {
        Ok(s) => s,
        Err(e) => return Ended::Failed(format!("cannot start {}: {e}", exe.display())),
    };
    if status.success() {
        return Ended::Finished;
    }
    // 130 and 143: Ctrl-C and SIGTERM after the checkpoint; killed by them before the
    // handlers were set (while the bed settles): no checkpoint, nothing lost either.
    if matches!(status.code(), Some(130 | 143)) || matches!(status.signal(), Some(2 | 15)) {
        return Ended::Stopped;
    }
    // The task records its own errors; a crash (a signal, the memory limit) is recorded here,
    // but not in the folder of a run that holds the task (this one was refused).
    if let task::TaskState::Failed(why) = task::state(plan, entry) {
        return Ended::Failed(why);
    }
    let dir = plan.task_dir(entry);
    if let Some(task::Holder::Live(who)) = task::Running::probe(&dir) {
        return Ended::Failed(format!("refused: the task is running already ({who})"));
    }
    let why = format!("exited with {status}");
    let _ = task::mark_failed(plan, entry, &why);
    Ended::Failed(why)
}
