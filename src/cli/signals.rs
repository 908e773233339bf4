//! Ctrl-C and SIGTERM: the first sets a stop flag that the run (or a local sweep) answers
//! by checkpointing; the command then exits with 128 + the signal (130, 143).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};

/// The stop flag and the signal that set it.
pub struct Stop {
    pub flag: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl Stop {
    /// Registers the handlers. A second Ctrl-C exits at once; a second SIGTERM does not:
    /// under Slurm one comes from the batch shell and one from slurmd, whose SIGKILL after
    /// KillWait is the hard stop.
    pub fn on_signals() -> anyhow::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        let signal = Arc::new(AtomicUsize::new(0));
        signal_hook::flag::register_conditional_shutdown(SIGINT, 130, Arc::clone(&flag))?;
        for s in [SIGINT, SIGTERM] {
            signal_hook::flag::register_usize(s, Arc::clone(&signal), s as usize)?;
            signal_hook::flag::register(s, Arc::clone(&flag))?;
        }
        Ok(Self { flag, signal })
    }

    pub fn stopped(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// Exits as the signal asks (128 + its number; SIGINT if none was recorded).
    pub fn exit(&self) -> ! {
        std::process::exit(128 + self.signal.load(Ordering::Relaxed).max(2) as i32)
    }
}
