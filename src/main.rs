//! Command-line interface of shearband: parses the command line, runs the command (in
//! `cli/`, one file per subcommand) and maps its error to an exit code.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    // Run the command on a worker of the thread pool rather than beside it: each step has
    // three short parallel passes, and a caller outside the pool sleeps and is woken for
    // every one of them (a fifth of a small bed's run went to the scheduler).
    // Inside a Slurm allocation, the cores it gave (a node's other cores are other jobs').
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = shearband::slurm::threads_from_env() {
        pool = pool.num_threads(n);
    }
    let outcome = match pool.build() {
        Ok(pool) => pool.install(|| cli::dispatch(cli.command)),
        Err(e) => Err(anyhow::Error::new(e).context("starting the thread pool")),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(if is_bad_input(&e) { 2 } else { 1 })
        }
    }
}

/// Bad input (a preset, a value, a state file, an output that exists, a plan): exit code
/// 2; anything else fails with 1.
fn is_bad_input(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<shearband::params::PresetError>().is_some()
            || c.downcast_ref::<shearband::params::InvalidField>()
                .is_some()
            || c.downcast_ref::<shearband::snapshot::SnapshotError>()
                .is_some()
            || c.downcast_ref::<shearband::output::OutputError>().is_some()
            || c.downcast_ref::<shearband::plan::PlanError>().is_some()
    })
}
