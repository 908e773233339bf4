//! `shearband plan`: a study's plan and its Slurm job array written; nothing runs.

use std::path::{Path, PathBuf};

use anyhow::Context;
use shearband::plan::{Plan, PlanError};
use shearband::slurm::ArrayOptions;

use super::args::{ArrayArgs, StudyArgs};

#[derive(clap::Args)]
pub struct PlanArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Folder of the plan, its runs, logs and report.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    array: ArrayArgs,
}

pub fn plan(a: PlanArgs) -> anyhow::Result<()> {
    let (plan, script, summary) =
        write_plan(&a.study, &a.out, &a.array.options(), a.array.exe.as_deref())?;
    println!(
        "plan: {} runs in {} (every entry valid); job array {} ({summary})\n\
         submit the array and its collect job with: bash {}",
        plan.runs.len(),
        a.out.join(shearband::plan::PLAN_FILE).display(),
        script.display(),
        script.display()
    );
    Ok(())
}

/// Writes a study's plan and its job-array scripts into `out` (refusing a folder that holds
/// another plan); returns the plan, the submitting script and the array's summary.
pub fn write_plan(
    study: &StudyArgs,
    out: &Path,
    array: &ArrayOptions,
    exe: Option<&Path>,
) -> anyhow::Result<(Plan, PathBuf, String)> {
    array.validate()?;
    shearband::slurm::check_folder(&std::path::absolute(out)?)?;
    let plan = Plan::new(&study.study(), out, shearband::trade::command_line())?;
    plan.write()?;
    let exe = match exe {
        Some(e) if e.is_file() => std::path::absolute(e)?,
        Some(e) => {
            return Err(PlanError::Input(format!("--exe {}: no such file", e.display())).into());
        }
        None => std::env::current_exe().context("locating the shearband executable")?,
    };
    let dir = std::fs::canonicalize(out)?;
    let (script, summary) = shearband::slurm::write_scripts(&plan, &dir, &exe, array)?;
    Ok((plan, script, summary))
}
