//! `shearband sweep`: a study's plan, its tasks run on this machine `--jobs` at a time, then
//! collected.

use std::path::PathBuf;

use anyhow::Context;
use shearband::plan::{Plan, PlanError};
use shearband::task::{self, TaskState};

use super::args::StudyArgs;
use super::collect::collect_plan;
use super::plan::write_plan;
use super::signals::Stop;

#[derive(clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Folder of the plan and its runs (`runs/<task>-<name>/`).
    #[arg(long, default_value = "recordings/sweep")]
    out: PathBuf,
    /// Folder of the table and the plots (default: the plan's folder).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Keep the runs a previous sweep left in the folder: finished ones are not run
    /// again, interrupted ones resume from their checkpoints.
    #[arg(long)]
    reuse: bool,
    /// Tasks run at once (each gets an equal share of the cores).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

pub fn sweep(a: SweepArgs) -> anyhow::Result<()> {
    if a.jobs == 0 {
        return Err(PlanError::Input("--jobs 0: must be >= 1".into()).into());
    }
    let (plan, _, _) = write_plan(&a.study, &a.out, &Default::default(), None)?;
    if !a.reuse {
        refuse_kept(&plan)?;
    }
    let mut todo = Vec::new();
    for e in &plan.runs {
        match task::state(&plan, e) {
            TaskState::Finished => eprintln!("re-using {}", plan.task_dir(e).display()),
            _ => todo.push(e.task),
        }
    }
    // Ctrl-C reaches the tasks too: they checkpoint, and no further task starts.
    let stop = Stop::on_signals()?;
    let exe = std::env::current_exe().context("locating the shearband executable")?;
    shearband::local::run(&exe, &plan, &todo, a.jobs, &stop.flag);
    if stop.stopped() {
        eprintln!(
            "stopped: the interrupted tasks have checkpoints (continue with the same command \
             and --reuse)"
        );
        stop.exit();
    }
    collect_plan(
        &plan,
        shearband::collect::read(&plan),
        a.report.as_deref().unwrap_or(&a.out),
        None,
    )
}

/// Refuses a plan whose runs have output already (a previous sweep's, kept with --reuse).
fn refuse_kept(plan: &Plan) -> Result<(), PlanError> {
    let kept: Vec<String> = plan
        .runs
        .iter()
        .filter(|e| task::has_output(plan, e))
        .map(|e| plan.task_dir(e).display().to_string())
        .collect();
    if kept.is_empty() {
        return Ok(());
    }
    Err(PlanError::Conflict {
        dir: plan.dir.clone(),
        message: format!(
            "{} of the plan's {} runs have output already ({}{}): pass --reuse to keep \
             them and run the rest, or choose another --out",
            kept.len(),
            plan.runs.len(),
            kept[0],
            if kept.len() > 1 { ", ..." } else { "" }
        ),
    })
}
