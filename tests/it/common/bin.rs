//! The built binary, run as a user runs it.

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Output};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// Runs `shearband ARGS` in `dir` and returns what it did (any exit status).
pub fn shearband(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// `out`, after asserting that it succeeded (its stdout and stderr in the message if not).
pub fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The stderr of a running child, read line by line on a thread of its own (so that a
/// test can wait for a line without blocking on the pipe), and every line read so far.
pub struct StderrLines {
    lines: Receiver<String>,
    pub log: Vec<String>,
}

impl StderrLines {
    /// Takes `child`'s piped stderr.
    pub fn of(child: &mut Child) -> Self {
        let (tx, lines) = std::sync::mpsc::channel();
        let stderr = child.stderr.take().expect("stderr piped");
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                let _ = tx.send(line);
            }
        });
        Self {
            lines,
            log: Vec::new(),
        }
    }

    /// Waits up to 300 s for a line that contains `what` and returns it.
    pub fn wait_for(&mut self, what: &str) -> String {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(300) {
            if let Ok(line) = self.lines.recv_timeout(Duration::from_millis(200)) {
                self.log.push(line.clone());
                if line.contains(what) {
                    return line;
                }
            }
        }
        panic!("no line with {what:?} in:\n{}", self.log.join("\n"));
    }
}
