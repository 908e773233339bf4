//! The subcommands, one file each; option groups they share are in [`args`].

mod analyze;
mod args;
mod bench;
mod check;
mod collect;
mod contact;
mod interactive;
mod lecture;
mod open;
mod plan;
mod prepare;
mod presets;
mod progress;
mod run;
mod signals;
mod sweep;
mod trade;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "shearband",
    version,
    about = "Cohesive split-bottom ring shear cell (DEM)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a preset: prepare (or load) the settled bed, then shear it.
    Run(args::RunArgs),
    /// Keep one settled bed in memory and read commands from stdin:
    /// `set kc X`, `set omega X`, `run T`, `pause`, `reset`, `status`, `save PATH`, `quit`.
    Interactive(args::RunArgs),
    /// Keep one settled bed in memory and serve one page: Rerun's web viewer beside
    /// controls (kc, Ω, run, pause, reset) that send `interactive`'s commands. Ctrl-C ends it.
    Lecture(lecture::LectureArgs),
    /// Prepare and save the settled bed of a preset.
    Prepare(prepare::PrepareArgs),
    /// Print the force-overlap curve of one contact as CSV (Fig. 1 of the paper).
    Contact(contact::ContactArgs),
    /// Time the force + integration loop on a settled bed (particle-steps per second).
    Bench(bench::BenchArgs),
    /// Recompute the results (fields, band fits, Bond number) from saved states.
    Analyze(analyze::AnalyzeArgs),
    /// Measure the speed-accuracy trade: run a ladder of settings for one kc, each in its
    /// own process, and write a table (Markdown) and a cost-error plot (PNG).
    Trade(trade::TradeArgs),
    /// A kc sweep on this machine: the plan of `shearband plan`, its tasks run `--jobs` at a
    /// time (each its own `shearband run --plan` process, as on a cluster), then collected
    /// into a table against the paper's Table I, a CSV and the Fig. 6 and Fig. 16 plots.
    Sweep(sweep::SweepArgs),
    /// Write a study's plan (DIR/plan.toml, every entry validated) and its Slurm job array
    /// (DIR/sweep.sbatch, with the dependent collect job DIR/collect.sbatch).
    Plan(plan::PlanArgs),
    /// Tabulate the finished tasks of a plan against Table I (mean ± sd over the seeds), with
    /// a CSV and the Fig. 6 and Fig. 16 plots; list unfinished and failed tasks, and exit 1
    /// if any failed.
    Collect(collect::CollectArgs),
    /// Write saved states as files ParaView (VTK) or OVITO (LAMMPS dump) opens.
    Export(shearband::export::ExportArgs),
    /// Validate a preset and print what it derives.
    Check(check::CheckArgs),
    /// List the built-in presets, one line each with particles and cost.
    Presets,
}

/// Runs one command.
pub fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run(a) => run::run(&a),
        Command::Interactive(a) => interactive::interactive(&a),
        Command::Lecture(a) => lecture::lecture(&a),
        Command::Prepare(a) => prepare::prepare(a),
        Command::Contact(a) => contact::contact(a),
        Command::Bench(a) => bench::bench(a),
        Command::Analyze(a) => analyze::analyze_states(a),
        Command::Trade(a) => trade::trade(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Plan(a) => plan::plan(a),
        Command::Collect(a) => collect::collect(a),
        Command::Export(a) => shearband::export::export(&a),
        Command::Check(a) => check::check(a),
        Command::Presets => presets::presets(),
    }
}
