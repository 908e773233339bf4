//! `shearband bench`: the step loop timed on a settled bed, per thread count, read against
//! what one core streams from memory.

use std::path::PathBuf;

use anyhow::Context;
use shearband::bed::load_or_prepare;
use shearband::bench::BenchResult;
use shearband::params::Params;

use super::progress::{settling_bar, show_settling};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Preset name (built in, or presets/NAME.toml) or path to a TOML preset.
    #[arg(long, default_value = "standard")]
    preset: String,
    /// Adhesion stiffness for the benchmark [N/m].
    #[arg(long, default_value_t = 50.0)]
    kc: f64,
    /// Timed steps per thread count.
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Thread counts to time, comma separated.
    #[arg(long, default_value = "1,2")]
    threads: String,
    /// Timed repetitions per thread count (one trajectory): the median is reported
    /// with the range, because a shared VM varies by ±10 %.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Override a preset value, `section.key=value` (repeatable), e.g.
    /// `--set cell.opening_angle_deg=120` for a larger bed.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Time this state (a bed, final state or checkpoint, e.g. after a long shear)
    /// instead of the preset's settled bed.
    #[arg(long)]
    bed: Option<PathBuf>,
}

pub fn bench(a: BenchArgs) -> anyhow::Result<()> {
    let mut params = Params::load_with(&a.preset, &a.set)?;
    params.material.kc = a.kc;
    params.validate()?;
    let bar = settling_bar();
    let (bed, _) = load_or_prepare(&params, a.bed.as_deref(), &mut |p| show_settling(&bar, p))?;
    bar.finish_and_clear();
    println!(
        "bench: preset {}, {} particles, kc = {} N/m, dt = {:.3e} s, {} steps",
        params.name,
        bed.particles.len(),
        a.kc,
        params.derived().dt,
        a.steps
    );
    let mut state_bytes = 0;
    for t in a.threads.split(',') {
        let t: usize = t.trim().parse().context("--threads")?;
        let r = shearband::bench::run(&bed, &params, t, a.steps / 10, a.steps, a.repeat);
        state_bytes = r.memory_bytes;
        print_row(&r);
    }
    // The state's size against what one core streams in and beyond the cache.
    println!(
        "memory: one core streams {:.1} GB/s over a working set of the state's \
         {:.0} MB, {:.1} GB/s over 8 MB",
        shearband::bench::triad_bandwidth(state_bytes) / 1e9,
        state_bytes as f64 / 1e6,
        shearband::bench::triad_bandwidth(8 << 20) / 1e9
    );
    if let Some(peak) = shearband::trade::peak_memory_bytes() {
        println!(
            "peak resident memory of the process: {:.1} MB ({:.0} bytes/particle)",
            peak as f64 / 1e6,
            peak as f64 / bed.particles.len() as f64
        );
    }
    Ok(())
}

/// One thread count's line.
fn print_row(r: &BenchResult) {
    let rates = r.rates();
    println!(
        "threads {}: {:.3e} particle-steps/s (median of {}, range {:.3e}-{:.3e}; \
         {} particles x {} steps, {:.2} contacts/particle, {:.2} list \
         pairs/particle ({:.0} % across blocks), {} rebuilds of {:.1} ms each, \
         {:.0} bytes/particle of state)",
        r.threads,
        r.particle_steps_per_second(),
        rates.len(),
        rates[0],
        rates[rates.len() - 1],
        r.particles,
        r.steps,
        r.contacts_per_particle,
        r.pairs_per_particle,
        100.0 * r.cross_block,
        r.rebuilds,
        1e3 * r.rebuild_seconds,
        r.memory_bytes as f64 / r.particles as f64
    );
}
