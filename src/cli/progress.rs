//! Progress on stderr: bars for settling a bed and for shearing it, and, where stderr is
//! not a terminal (a batch job's log) and the bars are hidden, plain lines.

use indicatif::{ProgressBar, ProgressStyle};
use shearband::prepare::SettleProgress;

/// A progress bar for settling a bed (hidden until settling reports).
pub fn settling_bar() -> ProgressBar {
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("settling the bed {elapsed_precise} [{bar:30}] {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

pub fn show_settling(bar: &ProgressBar, p: &SettleProgress) {
    bar.set_position((1000.0 * p.time / p.max_time.max(1e-12)).min(1000.0) as u64);
    bar.set_message(format!(
        "t = {:.3} s of at most {} s, KE/E_el = {:.1e} (done below {:.0e})",
        p.time, p.max_time, p.ke_ratio, p.target
    ));
}

/// A progress bar for shearing `steps` steps.
pub fn shear_bar(steps: u64) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {percent}% eta {eta} {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

/// Plain progress lines per run: one at every 5 %.
pub const LOG_MARKS: u64 = 20;

/// A plain progress line: how far the run is, its state, its rate and the wall time to go.
pub fn log_line(step: u64, target: u64, status: &str, rate: f64, to_go_s: f64) -> String {
    format!(
        "{:.0} % of the run ({step} of {target} steps): {status} | {rate:.2e} particle-steps/s, \
         about {} to go",
        100.0 * step as f64 / target as f64,
        wall_time(to_go_s)
    )
}

/// Seconds as a person reads them in a log: "40 s", "12 min", "2 h 05 min".
fn wall_time(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..=99 => format!("{s} s"),
        100..=5999 => format!("{} min", (s + 30) / 60),
        _ => {
            let m = (s + 30) / 60;
            format!("{} h {:02} min", m / 60, m % 60)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_times_read_as_seconds_minutes_or_hours() {
        assert_eq!(wall_time(40.4), "40 s");
        assert_eq!(wall_time(725.0), "12 min");
        assert_eq!(wall_time(7500.0), "2 h 05 min");
        assert_eq!(wall_time(-3.0), "0 s");
    }
}
