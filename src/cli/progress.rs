//! Progress bars on stderr (hidden when stderr is not a terminal): settling a bed, and
//! shearing it.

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
