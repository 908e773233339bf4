//! `shearband collect`: a plan's finished tasks tabulated against Table I; the unfinished
//! and failed ones listed.

use std::path::{Path, PathBuf};

use anyhow::bail;
use shearband::collect::Collected;
use shearband::plan::Plan;

#[derive(clap::Args)]
pub struct CollectArgs {
    /// The plan's folder; several plans are reported together (more seeds added as a
    /// second plan, or another setting, which gets its own tables, figures and section,
    /// naming the commands that planned it and its own missing tasks), the first plan's
    /// folder leading.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Folder of the table, CSV and plots (default: the first plan's folder).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Also write the validation report (every column of Table I beside this tool's
    /// value, Fig. 6 in diameters, Figs. 11-13 and 16 per pressure level, a verdict per
    /// observable) to this Markdown file, e.g. docs/table1.md.
    #[arg(long)]
    table1: Option<PathBuf>,
}

pub fn collect(a: CollectArgs) -> anyhow::Result<()> {
    let dirs = &a.dirs;
    let mut lead = Plan::load(&dirs[0])?;
    let mut collected = shearband::collect::read(&lead);
    // Further plans join the first one's report, each setting in its own tables.
    for dir in &dirs[1..] {
        let other = Plan::load(dir)?;
        collected.extend(shearband::collect::read(&other));
        lead.runs.extend(other.runs);
    }
    collect_plan(
        &lead,
        collected,
        a.report.as_deref().unwrap_or(&dirs[0]),
        a.table1.as_deref(),
    )
}

/// The report of a plan's finished tasks into `report`; the others listed; an error (exit
/// 1) if any failed, after the report is written.
pub fn collect_plan(
    plan: &Plan,
    c: Collected,
    report: &Path,
    table1: Option<&Path>,
) -> anyhow::Result<()> {
    for (e, m) in &c.finished {
        eprintln!("{}", shearband::sweep::run_line(e.kc, m));
    }
    if c.finished.is_empty() {
        eprintln!("no task of {} has finished yet", plan.dir.display());
    } else {
        let r = shearband::collect::write(plan, &c, report, table1)?;
        for t in &r.tables {
            println!("{t}");
        }
        let files: Vec<String> = r.files.iter().map(|f| f.display().to_string()).collect();
        println!("report: {}", files.join(", "));
    }
    for line in c.missing() {
        eprintln!("{line}");
    }
    if !c.failed.is_empty() {
        bail!(
            "{} of the {} tasks failed (listed above; each one's error is in its plan's \
             runs/<task>-<name>/{})",
            c.failed.len(),
            plan.runs.len(),
            shearband::task::FAILED
        );
    }
    Ok(())
}
