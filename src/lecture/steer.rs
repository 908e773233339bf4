//! The one control path of a lecture: a request is a line of the control language,
//! parsed by [`Control::parse`] and applied by [`Session::apply`] on the thread that owns
//! the session, as `interactive` applies its stdin. What HTTP adds is only when a command
//! may reach the session: one at a time (409 while one runs), `pause` through the session's
//! stop flag while a run holds it, and `status` from the published readout.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, bounded};

use crate::session::{Control, Readout, ReadoutFeed, Session};

/// The answer to one control request: an HTTP status and the line `interactive` prints.
#[derive(Clone, Debug, PartialEq)]
pub struct Reply {
    pub code: u16,
    pub text: String,
}

impl Reply {
    fn ok(text: String) -> Self {
        Self { code: 200, text }
    }

    /// A refusal, worded as `interactive` prints it (`error: …`).
    pub fn refused(code: u16, message: &str) -> Self {
        Self {
            code,
            text: format!("error: {message}"),
        }
    }
}

/// A command on its way to the session, with where its reply goes.
struct Job {
    command: Control,
    reply: Sender<Reply>,
}

/// What the request threads share: the way to the session and what they may read or set
/// without it.
pub struct Steering {
    jobs: Sender<Job>,
    /// A command holds the session (set by the request that sent it, cleared once applied).
    busy: AtomicBool,
    /// The command holding the session is a run.
    running: AtomicBool,
    /// The session's stop flag ([`Session::with_stop_flag`]): `pause`.
    pause: Arc<AtomicBool>,
    readout: ReadoutFeed,
}

/// The session's end of the channel.
pub struct Worker {
    jobs: Receiver<Job>,
}

/// A channel to `session`, whose stop flag and readout it takes over.
pub fn channel(session: Session) -> (Arc<Steering>, Worker, Session) {
    let (jobs, receiver) = bounded(1);
    let pause = Arc::new(AtomicBool::new(false));
    let readout = ReadoutFeed::default();
    let session = session
        .with_stop_flag(Arc::clone(&pause))
        .with_readout(Arc::clone(&readout));
    let steering = Steering {
        jobs,
        busy: AtomicBool::new(false),
        running: AtomicBool::new(false),
        pause,
        readout,
    };
    (Arc::new(steering), Worker { jobs: receiver }, session)
}

impl Steering {
    /// Submits one line of the control language and waits for its reply.
    pub fn submit(&self, line: &str) -> Reply {
        let command = match Control::parse(line) {
            Ok(c) => c,
            Err(e) => return Reply::refused(400, &e),
        };
        match command {
            Control::Quit => {
                return Reply::refused(
                    403,
                    "quit: a lecture ends with Ctrl-C where it was started",
                );
            }
            Control::Status => return Reply::ok(self.readout().status),
            Control::Pause if self.running() => {
                self.pause.store(true, Ordering::Relaxed);
                return Reply::ok("pausing: the run stops after its current step".into());
            }
            _ => {}
        }
        if self
            .busy
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            let what = if self.running() { "a run" } else { "a command" };
            return Reply::refused(
                409,
                &format!("{what} is in progress; one at a time (pause stops a run)"),
            );
        }
        let is_run = matches!(command, Control::Run(_));
        self.running.store(is_run, Ordering::Release);
        let (reply, answer) = bounded(1);
        let over = || Reply::refused(503, "the lecture is over");
        let outcome = match self.jobs.send(Job { command, reply }) {
            Ok(()) => answer.recv().unwrap_or_else(|_| over()),
            Err(_) => over(),
        };
        self.running.store(false, Ordering::Release);
        self.busy.store(false, Ordering::Release);
        outcome
    }

    /// Whether a run holds the session.
    pub fn running(&self) -> bool {
        self.running.load(Ordering::Acquire)
    }

    /// The session's latest readout.
    pub fn readout(&self) -> Readout {
        self.readout.lock().map(|r| r.clone()).unwrap_or_default()
    }
}

impl Worker {
    /// Applies the commands that arrive to `session` on this thread until `stop` is set
    /// (a run in progress is paused then), and hands the session back.
    pub fn serve(self, mut session: Session, steering: &Steering, stop: &AtomicBool) -> Session {
        let done = AtomicBool::new(false);
        std::thread::scope(|s| {
            // Pauses the run in progress once `stop` is set, again and again: a run that
            // began just then clears the flag as it starts.
            s.spawn(|| {
                while !done.load(Ordering::Acquire) {
                    if stop.load(Ordering::Relaxed) {
                        steering.pause.store(true, Ordering::Relaxed);
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
            });
            while !stop.load(Ordering::Relaxed) {
                let Ok(job) = self.jobs.recv_timeout(Duration::from_millis(100)) else {
                    continue;
                };
                let is_run = matches!(job.command, Control::Run(_));
                let reply = match session.apply(job.command) {
                    Ok(text) => Reply::ok(text),
                    // A run that fails is the simulation's failure, not the request's.
                    Err(e) => Reply::refused(if is_run { 500 } else { 422 }, &e),
                };
                let _ = job.reply.send(reply);
            }
            done.store(true, Ordering::Release);
        });
        for job in self.jobs.try_iter() {
            let _ = job.reply.send(Reply::refused(503, "the lecture is over"));
        }
        session
    }
}
