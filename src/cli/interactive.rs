//! `shearband interactive`: one settled bed in memory, driven by the control language on
//! stdin; at `quit` (or the end of the input) it writes the outputs a run writes.

use std::io::BufRead;

use shearband::output::run::RunOutputs;
use shearband::session::{Control, Session};

use super::args::RunArgs;
use super::open::open_session;
use super::run::{say_files, say_results, serve_until_stopped};
use super::signals::Stop;

pub fn interactive(args: &RunArgs) -> anyhow::Result<()> {
    if args.plan.is_some() {
        return Err(shearband::plan::PlanError::Input(
            "--plan runs a task with `shearband run`, not interactively".into(),
        )
        .into());
    }
    let (session, outputs) = open_session(args, false)?;
    let mut session = session.with_reset_point();
    eprintln!("ready: {}", session.status());
    for line in std::io::stdin().lock().lines() {
        let line = line?;
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        match Control::parse(&line) {
            Ok(Control::Quit) => break,
            Ok(c) => match session.apply(c) {
                Ok(reply) => println!("{reply}"),
                Err(e) => println!("error: {e}"),
            },
            Err(e) => println!("error: {e}"),
        }
    }
    write_session(session, &outputs)?;
    serve_until_stopped(&Stop::on_signals()?);
    Ok(())
}

/// Writes what a run writes for a session driven by commands (`interactive`, `lecture`)
/// and says what it did and where.
pub fn write_session(session: Session, outputs: &RunOutputs) -> anyhow::Result<()> {
    let finished = outputs.write(session)?;
    say_results(&finished);
    let s = &finished.summary;
    eprintln!(
        "done: {:.3} s simulated, frames recorded {} (skipped {})",
        s.simulated_time, s.frames_sent, s.frames_skipped
    );
    say_files(&finished, outputs);
    Ok(())
}
