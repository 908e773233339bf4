//! The thread pool during a run of steps: its other workers poll for work instead of
//! sleeping between the step's parallel passes.
//!
//! Rayon parks a worker that found no work for a few dozen polls. A pass ends unevenly
//! (the pair pass's last block runs alone), the idle worker parks, and the next pass has
//! to wake it: about one context switch per step on this 2-vCPU virtual machine (`perf
//! stat`: 20 720 in 22 000 steps of the `teaching` bed), and the woken worker arrives late
//! in a pass that lasts tens of microseconds. Polling costs CPU time that would otherwise be
//! idle, and changes no result: the tasks and every sum's order stay the same.
//!
//! The polling loop is a rayon job that runs until the run of steps ends. Such a job must
//! never run nested inside another job's wait (a worker that picks it up while it waits
//! for half of a pass would never finish that pass: a deadlock), so the caller waits
//! until every other worker has started its loop, at its top level, before any pass
//! begins; a loop that has not started by then is cancelled instead. And only one caller
//! in the process keeps workers awake at a time: two callers in parallel jobs (runs of
//! steps inside a parallel loop) could otherwise each run the other's loop nested in a
//! pass, and wait for each other.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::time::{Duration, Instant};

/// Polls without a system call before each further poll yields the core to the OS
/// scheduler (the recorder's threads, other processes).
const SPINS: u32 = 64;
/// How long the caller waits for the other workers to start polling.
const START_WAIT: Duration = Duration::from_millis(2);

/// Whether some caller keeps workers awake now (one at a time, see the module's text).
static ACTIVE: AtomicBool = AtomicBool::new(false);

const PENDING: u8 = 0;
const RUNNING: u8 = 1;
const CANCELLED: u8 = 2;

struct Shared {
    done: AtomicBool,
    /// One state per worker of the pool ([`PENDING`], [`RUNNING`], [`CANCELLED`]).
    state: Vec<AtomicU8>,
}

/// While alive, the pool's other workers poll for work (running any they find) instead
/// of parking; dropped (also on unwinding), they return to rayon's usual idling.
pub struct WorkersAwake(Option<Arc<Shared>>);

impl WorkersAwake {
    /// Starts polling on the other workers of the current pool (nothing if the caller is
    /// not a worker, the pool has one thread, or another caller keeps workers awake).
    /// Call it before the parallel work, from outside any parallel pass.
    pub fn new() -> Self {
        let Some(me) = rayon::current_thread_index() else {
            return Self(None);
        };
        let threads = rayon::current_num_threads();
        if threads < 2 || ACTIVE.swap(true, Ordering::AcqRel) {
            return Self(None);
        }
        let shared = Arc::new(Shared {
            done: AtomicBool::new(false),
            state: (0..threads).map(|_| AtomicU8::new(PENDING)).collect(),
        });
        let job = shared.clone();
        rayon::spawn_broadcast(move |ctx| {
            let state = &job.state[ctx.index()];
            if ctx.index() == me
                || state
                    .compare_exchange(PENDING, RUNNING, Ordering::AcqRel, Ordering::Acquire)
                    .is_err()
            {
                return;
            }
            let mut idle = 0u32;
            while !job.done.load(Ordering::Acquire) {
                if rayon::yield_now() == Some(rayon::Yield::Executed) {
                    idle = 0;
                } else if idle < SPINS {
                    idle += 1;
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
        });
        // Every other worker either polls at its top level now, or never will.
        let t0 = Instant::now();
        for (k, state) in shared.state.iter().enumerate() {
            if k == me {
                continue;
            }
            while state.load(Ordering::Acquire) == PENDING && t0.elapsed() < START_WAIT {
                std::hint::spin_loop();
            }
            // Fails if the worker started meanwhile, which is as good.
            let _ = state.compare_exchange(PENDING, CANCELLED, Ordering::AcqRel, Ordering::Acquire);
        }
        Self(Some(shared))
    }
}

impl Default for WorkersAwake {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for WorkersAwake {
    fn drop(&mut self) {
        if let Some(shared) = &self.0 {
            shared.done.store(true, Ordering::Release);
            ACTIVE.store(false, Ordering::Release);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// Many short runs of parallel passes, each under its own `WorkersAwake`, also
    /// started from inside parallel jobs (where the other workers are busy and their
    /// loops must be cancelled) and from a second pool at the same time: every sum is
    /// right and nothing deadlocks (a watchdog aborts the test binary after 60 s).
    #[test]
    fn keeping_workers_awake_never_deadlocks() {
        let finished = Arc::new(AtomicBool::new(false));
        let watch = finished.clone();
        std::thread::spawn(move || {
            let t0 = Instant::now();
            while !watch.load(Ordering::Acquire) {
                if t0.elapsed() > Duration::from_secs(60) {
                    eprintln!("WorkersAwake deadlocked");
                    std::process::abort();
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        let pass = || -> u64 {
            let _awake = WorkersAwake::new();
            // Leaves of a few microseconds, like the blocks of a small bed.
            let leaf = |k: u64| (0..2000).fold(k, |a, i| a.wrapping_mul(31).wrapping_add(i)) % 7;
            let want: u64 = (0..64).map(leaf).sum();
            (0..4)
                .map(|_| (0..64u64).into_par_iter().map(leaf).sum::<u64>() - want)
                .sum()
        };
        let run = |threads: usize, passes: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                for _ in 0..passes {
                    assert_eq!(pass(), 0);
                }
                let nested: Vec<u64> = (0..64).into_par_iter().map(|_| pass()).collect();
                assert!(nested.iter().all(|&s| s == 0));
            });
        };
        // A second pool at the same time, as in concurrent tests.
        std::thread::scope(|s| {
            s.spawn(|| run(2, 1000));
            for threads in [2, 3] {
                run(threads, 3000);
            }
        });
        finished.store(true, Ordering::Release);
    }
}
