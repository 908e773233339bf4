//! Command-line interface of shearband.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use signal_hook::consts::{SIGINT, SIGTERM};

use shearband::bed::{BedOrigin, load_or_prepare};
use shearband::contact::force_overlap_curve;
use shearband::params::Params;
use shearband::recording::{Recorder, Sink};
use shearband::session::{Control, Session};
use shearband::snapshot::Snapshot;

#[derive(Parser)]
#[command(
    name = "shearband",
    version,
    about = "Cohesive split-bottom ring shear cell (DEM)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct RunArgs {
    /// Preset name (a file in presets/) or path to a TOML preset.
    #[arg(long, default_value = "teaching")]
    preset: String,
    /// Adhesion stiffness kc [N/m, paper units]; overrides the preset.
    #[arg(long, allow_negative_numbers = true)]
    kc: Option<f64>,
    /// Rotation rate Ω [revolutions/s]; overrides the preset.
    #[arg(long, allow_negative_numbers = true)]
    omega: Option<f64>,
    /// Sheared simulated time \[s\]; overrides the preset.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Settled bed to start from (prepared and cached under recordings/beds/ if absent).
    #[arg(long)]
    bed: Option<PathBuf>,
    /// Recording file (default recordings/<preset>-kc<kc>.rrd).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Stream to a running Rerun viewer instead of a file (optionally its gRPC URL).
    #[arg(long, num_args = 0..=1, default_missing_value = "")]
    connect: Option<String>,
    /// Spawn a Rerun viewer (must be installed) and stream to it.
    #[arg(long, conflicts_with = "connect")]
    spawn: bool,
    /// Record nothing (no .rrd, no viewer).
    #[arg(long, conflicts_with_all = ["connect", "spawn"])]
    no_record: bool,
    /// Restrict the force network to the height slab zmin,zmax \[m\] (as the paper's Fig. 8).
    #[arg(long, value_parser = parse_slab, allow_hyphen_values = true)]
    force_slab: Option<(f64, f64)>,
    /// Continue a run from its checkpoint (parameters come from the checkpoint).
    #[arg(long, conflicts_with_all = ["bed", "kc", "omega", "preset", "set"])]
    resume: Option<PathBuf>,
    /// Override a preset value, `section.key=value` (repeatable), e.g.
    /// `--set time.dt_fraction=100 --set drive.omega=0.02`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Folder for results.json, the CSV tables and the figures (default: beside the
    /// recording, `<recording>.results/`).
    #[arg(long)]
    results: Option<PathBuf>,
    /// Replace outputs named with --out or --results that exist (outputs under default
    /// names are replaced anyway; a resumed run never writes over the recording it
    /// continues).
    #[arg(long)]
    overwrite: bool,
    /// Run one task of a plan written by `shearband plan` into DIR/runs/<task>-<name>/,
    /// unrecorded: resumed from its checkpoint if it has one, not run again once finished.
    #[arg(long, value_name = "DIR", conflicts_with_all = [
        "preset", "kc", "omega", "duration", "bed", "out", "connect", "spawn",
        "force_slab", "resume", "set", "results",
    ])]
    plan: Option<PathBuf>,
    /// The plan's task (default: $SLURM_ARRAY_TASK_ID).
    #[arg(long, requires = "plan")]
    task: Option<usize>,
}

/// What a study varies (`plan` and `sweep`).
#[derive(clap::Args, Clone)]
struct StudyArgs {
    /// Preset name or path.
    #[arg(long, default_value = "quick")]
    preset: String,
    /// kc values [N/m, paper units], comma separated (default: the paper's nine).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,5,10,25,33,50,75,100,200"
    )]
    kc: Vec<f64>,
    /// Override a preset value, `section.key=value` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Seeds, comma separated: each kc is run once per seed (each seed prepares its own
    /// bed) and the table gives mean ± standard deviation (default: the preset's seed).
    #[arg(long, value_delimiter = ',')]
    seeds: Vec<u64>,
    /// Rotation rates Ω [rev/s], comma separated: each kc and seed is run at each, and the
    /// table has a row per kc and Ω (default: the preset's).
    #[arg(long, value_delimiter = ',')]
    omega: Vec<f64>,
    /// Sheared simulated time per run \[s\] (default: the preset's).
    #[arg(long)]
    duration: Option<f64>,
}

impl StudyArgs {
    fn study(&self) -> shearband::plan::Study {
        shearband::plan::Study {
            preset: self.preset.clone(),
            kcs: self.kc.clone(),
            seeds: self.seeds.clone(),
            omegas: self.omega.clone(),
            duration: self.duration,
            overrides: self.set.clone(),
        }
    }
}

/// How the Slurm job array is asked for.
#[derive(clap::Args, Clone)]
struct ArrayArgs {
    /// Cores per task (`--cpus-per-task`); a task runs that many threads.
    #[arg(long, default_value_t = 2)]
    cpus_per_task: usize,
    /// At most this many tasks at once (the `%K` of `--array`; default: all).
    #[arg(long)]
    max_running: Option<usize>,
    /// Slurm partition (`--partition`).
    #[arg(long)]
    partition: Option<String>,
    /// Slurm account (`--account`).
    #[arg(long)]
    account: Option<String>,
    /// The time limit is the costliest task's estimate times this.
    #[arg(long, default_value_t = 1.5)]
    time_margin: f64,
    /// Assumed throughput of a task [particle-steps/s per core], for the time limit.
    #[arg(long, default_value_t = 5e6)]
    throughput: f64,
    /// The shearband executable the tasks run (default: this one).
    #[arg(long)]
    exe: Option<PathBuf>,
}

impl ArrayArgs {
    fn options(&self) -> shearband::slurm::ArrayOptions {
        shearband::slurm::ArrayOptions {
            cpus_per_task: self.cpus_per_task,
            max_running: self.max_running,
            partition: self.partition.clone(),
            account: self.account.clone(),
            time_margin: self.time_margin,
            throughput: self.throughput,
        }
    }
}

fn parse_slab(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("{s:?}: expected zmin,zmax in metres"));
    };
    let a: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("{a:?} is not a number"))?;
    let b: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("{b:?} is not a number"))?;
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(format!("{s:?}: need finite zmin < zmax"));
    }
    Ok((a, b))
}

#[derive(Subcommand)]
enum Command {
    /// Run a preset: prepare (or load) the settled bed, then shear it.
    Run {
        #[command(flatten)]
        args: RunArgs,
    },
    /// Keep one settled bed in memory and read commands from stdin:
    /// `set kc X`, `set omega X`, `run T`, `status`, `save PATH`, `quit`.
    Interactive {
        #[command(flatten)]
        args: RunArgs,
    },
    /// Prepare and save the settled bed of a preset.
    Prepare {
        /// Preset name (built in, or presets/NAME.toml) or path to a TOML preset.
        #[arg(long, default_value = "teaching")]
        preset: String,
        /// Output path (default: the preset's cache file under recordings/beds/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a preset value, `section.key=value` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Replace the file named with --out if it exists.
        #[arg(long)]
        overwrite: bool,
    },
    /// Print the force-overlap curve of one contact as CSV (Fig. 1 of the paper).
    Contact {
        /// Loading stiffness k1 [N/m].
        #[arg(long, default_value_t = 100.0)]
        k1: f64,
        /// Limit unloading stiffness kp [N/m].
        #[arg(long, default_value_t = 500.0)]
        kp: f64,
        /// Adhesion stiffness kc [N/m].
        #[arg(long, default_value_t = 50.0)]
        kc: f64,
        /// Plasticity depth φf (δmax^p = kp/(kp − k1)·φf·d_eff).
        #[arg(long = "phi-f", default_value_t = 0.05)]
        phi_f: f64,
        /// Contact law: `luding` (Fig. 1 of the paper) or `linear` (spring-dashpot of
        /// stiffness k1; kp, kc and φf unused).
        #[arg(long, default_value = "luding")]
        model: shearband::contact::Model,
        /// Radius of both particles \[m\].
        #[arg(long, default_value_t = 1.1e-3)]
        radius: f64,
        /// Overlap turning points in units of δmax^p, comma separated.
        #[arg(long, default_value = "0,1,0.3,0.8,-0.1", allow_hyphen_values = true)]
        path: String,
        /// Samples per leg.
        #[arg(long, default_value_t = 200)]
        samples: usize,
    },
    /// Time the force + integration loop on a settled bed (particle-steps per second).
    Bench {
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
    },
    /// Recompute the results (fields, band fits, Bond number) from saved states.
    Analyze {
        /// State files (final states, checkpoints or beds), averaged together.
        #[arg(required = true)]
        states: Vec<PathBuf>,
        /// Output folder for results.json and the CSV tables (default recordings/analysis,
        /// replaced by each analysis).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the folder named with --out if it holds files.
        #[arg(long)]
        overwrite: bool,
        /// z/H range of the eq. (6) and (7) fits (default: Table I's range for the measured
        /// Bo: 0.1-1 below Bo = 1.2, 0.1-0.8 below 1.8, 0.1-0.6 above).
        #[arg(long, value_parser = parse_slab)]
        fit_range: Option<(f64, f64)>,
        /// Count contacts with glued particles and the levels below two mean diameters in
        /// the band statistics (left out by default).
        #[arg(long)]
        wall_layers: bool,
    },
    /// Measure the speed-accuracy trade: run a ladder of settings for one kc, each in its
    /// own process, and write a table (Markdown) and a cost-error plot (PNG).
    Trade(TradeArgs),
    /// A kc sweep on this machine: the plan of `shearband plan`, its tasks run `--jobs` at a
    /// time (each its own `shearband run --plan` process, as on a cluster), then collected
    /// into a table against the paper's Table I, a CSV and the Fig. 6 and Fig. 16 plots.
    Sweep {
        #[command(flatten)]
        study: StudyArgs,
        /// Folder of the plan and its runs (`runs/<task>-<name>/`).
        #[arg(long, default_value = "recordings/sweep")]
        out: PathBuf,
        /// Folder of the table and the plots (default: the plan's folder).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Keep the runs a previous sweep left in the folder: finished ones are not run
        /// again, interrupted ones resume from their checkpoints.
        #[arg(long)]
        reuse: bool,
        /// Tasks run at once (each gets an equal share of the cores).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
    },
    /// Write a study's plan (DIR/plan.toml, every entry validated) and its Slurm job array
    /// (DIR/sweep.sbatch, with the dependent collect job DIR/collect.sbatch).
    Plan {
        #[command(flatten)]
        study: StudyArgs,
        /// Folder of the plan, its runs, logs and report.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        array: ArrayArgs,
    },
    /// Tabulate the finished tasks of a plan against Table I (mean ± sd over the seeds), with
    /// a CSV and the Fig. 6 and Fig. 16 plots; list unfinished and failed tasks, and exit 1
    /// if any failed.
    Collect {
        /// The plan's folder; several plans of the same setting (e.g. more seeds added as a
        /// second plan) are tabulated together, the first plan's folder and command leading.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Folder of the table, CSV and plots (default: the first plan's folder).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Also write the validation report (every column of Table I beside this tool's
        /// value, Fig. 6 in diameters, Figs. 11-13 and 16 per pressure level, a verdict per
        /// observable) to this Markdown file, e.g. docs/table1.md.
        #[arg(long)]
        table1: Option<PathBuf>,
    },
    /// Validate a preset and print what it derives.
    Check {
        /// Preset name (built in, or presets/NAME.toml) or path to a TOML preset.
        #[arg(default_value = "teaching")]
        preset: String,
        /// Print the resolved preset as TOML instead (a file `run --preset` accepts).
        #[arg(long)]
        print: bool,
    },
    /// List the built-in presets, one line each with particles and cost.
    Presets,
    /// Write saved states as files ParaView (VTK) or OVITO (LAMMPS dump) opens.
    Export(shearband::export::ExportArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Run the command on a worker of the thread pool rather than beside it: each step has
    // three short parallel passes, and a caller outside the pool sleeps and is woken for
    // every one of them (a fifth of a small bed's run went to the scheduler).
    // Inside a Slurm allocation, the cores it gave (a node's other cores are other jobs').
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = shearband::slurm::threads_from_env() {
        pool = pool.num_threads(n);
    }
    let outcome = match pool.build() {
        Ok(pool) => pool.install(|| dispatch(cli.command)),
        Err(e) => Err(anyhow::Error::new(e).context("starting the thread pool")),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let bad_input = e.chain().any(|c| {
                c.downcast_ref::<shearband::params::PresetError>().is_some()
                    || c.downcast_ref::<shearband::params::InvalidField>()
                        .is_some()
                    || c.downcast_ref::<shearband::snapshot::SnapshotError>()
                        .is_some()
                    || c.downcast_ref::<shearband::output::OutputError>().is_some()
                    || c.downcast_ref::<shearband::plan::PlanError>().is_some()
            });
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

fn load_params(args: &RunArgs) -> anyhow::Result<Params> {
    let mut params = Params::load_with(&args.preset, &args.set)?;
    if let Some(kc) = args.kc {
        params.material.kc = kc;
    }
    if let Some(omega) = args.omega {
        params.drive.omega = omega;
    }
    if let Some(duration) = args.duration {
        params.drive.duration = duration;
    }
    params.validate()?;
    for w in params.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(params)
}

/// A progress bar for settling a bed (hidden until settling reports, and when stderr is
/// not a terminal).
fn settling_bar() -> ProgressBar {
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("settling the bed {elapsed_precise} [{bar:30}] {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

fn show_settling(bar: &ProgressBar, p: &shearband::prepare::SettleProgress) {
    bar.set_position((1000.0 * p.time / p.max_time.max(1e-12)).min(1000.0) as u64);
    bar.set_message(format!(
        "t = {:.3} s of at most {} s, KE/E_el = {:.1e} (done below {:.0e})",
        p.time, p.max_time, p.ke_ratio, p.target
    ));
}

fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run { args } => run(&args),
        Command::Interactive { args } => interactive(&args),
        Command::Prepare {
            preset,
            out,
            set,
            overwrite,
        } => {
            let params = Params::load_with(&preset, &set)?;
            params.validate()?;
            // The cache file holds the same bed, whereas a named file may hold another.
            if let Some(out) = &out {
                shearband::output::refuse_existing([out.as_path()], "--out", overwrite)?;
            }
            let t0 = Instant::now();
            let bar = settling_bar();
            let (sim, report) =
                shearband::prepare::prepare_bed_with(&params, &mut |p| show_settling(&bar, p));
            bar.finish_and_clear();
            let path = out.unwrap_or_else(|| shearband::bed::default_bed_path(&params));
            Snapshot::of(&sim)
                .save(&path)
                .with_context(|| format!("writing the bed {}", path.display()))?;
            eprintln!(
                "prepared {} particles ({} glued fixed, {} glued turning) in {:.1} s wall: \
                 settled {:.3} s simulated, KE/E_el = {:.2e}{}, filling height H = {:.2} mm \
                 ({:+.1} % from cell.fill_height) -> {}",
                sim.particles.len(),
                report.glued_fixed,
                report.glued_turning,
                t0.elapsed().as_secs_f64(),
                report.time,
                report.ke_ratio,
                if report.converged {
                    ""
                } else {
                    " (NOT converged)"
                },
                report.fill_height * 1e3,
                100.0 * (report.fill_height / params.cell.fill_height - 1.0),
                path.display()
            );
            Ok(())
        }
        Command::Contact {
            k1,
            kp,
            kc,
            phi_f,
            model,
            radius,
            path,
            samples,
        } => {
            let points: Vec<f64> = path
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--path {path:?}: expected comma-separated numbers"))?;
            if points.len() < 2 {
                bail!("--path needs at least two turning points");
            }
            if !(k1 > 0.0 && kp >= k1 && kc >= 0.0 && phi_f > 0.0 && phi_f <= 1.0 && radius > 0.0) {
                bail!(
                    "need k1 > 0, kp >= k1, kc >= 0, 0 < phi-f <= 1, radius > 0 \
                     (got k1={k1}, kp={kp}, kc={kc}, phi-f={phi_f}, radius={radius})"
                );
            }
            use shearband::contact::{Law, Linear, Luding, Model};
            let law = match model {
                Model::Luding => Law::from(Luding {
                    k1,
                    kp,
                    kc,
                    phi_f,
                    gamma_n: 0.0,
                    kt: 0.0,
                    gamma_t: 0.0,
                    mu: 0.0,
                }),
                Model::Linear => Law::from(Linear {
                    k: k1,
                    gamma_n: 0.0,
                    kt: 0.0,
                    gamma_t: 0.0,
                    mu: 0.0,
                }),
            };
            println!("delta_m,force_n");
            for (d, f) in force_overlap_curve(&law, radius, &points, samples) {
                println!("{d:.9e},{f:.9e}");
            }
            Ok(())
        }
        Command::Bench {
            preset,
            kc,
            steps,
            threads,
            repeat,
            set,
            bed,
        } => {
            let mut params = Params::load_with(&preset, &set)?;
            params.material.kc = kc;
            params.validate()?;
            let bar = settling_bar();
            let (bed, _) =
                load_or_prepare(&params, bed.as_deref(), &mut |p| show_settling(&bar, p))?;
            bar.finish_and_clear();
            println!(
                "bench: preset {}, {} particles, kc = {kc} N/m, dt = {:.3e} s, {steps} steps",
                params.name,
                bed.particles.len(),
                params.derived().dt
            );
            let mut state_bytes = 0;
            for t in threads.split(',') {
                let t: usize = t.trim().parse().context("--threads")?;
                let r = shearband::bench::run(&bed, &params, t, steps / 10, steps, repeat);
                state_bytes = r.memory_bytes;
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
        Command::Analyze {
            states,
            out,
            overwrite,
            fit_range,
            wall_layers,
        } => analyze_states(
            &states,
            out,
            overwrite,
            shearband::measure::analysis::AnalysisOptions {
                fit_range,
                wall_layers,
                ..Default::default()
            },
        ),
        Command::Sweep {
            study,
            out,
            report,
            reuse,
            jobs,
        } => sweep(&study, &out, report, reuse, jobs),
        Command::Plan { study, out, array } => plan(&study, &out, &array).map(|_| ()),
        Command::Collect {
            dirs,
            report,
            table1,
        } => collect(&dirs, report.as_deref(), table1.as_deref()),
        Command::Trade(args) => trade(args),
        Command::Export(args) => shearband::export::export(&args),
        Command::Presets => {
            for (name, _) in shearband::presets::BUILT_IN {
                println!("{}", shearband::presets::summary(&Params::load(name)?));
            }
            Ok(())
        }
        Command::Check {
            preset,
            print: true,
        } => {
            print!("{}", Params::load(&preset)?.to_toml());
            Ok(())
        }
        Command::Check { preset, .. } => {
            let params = Params::load(&preset)?;
            let d = params.derived();
            println!("preset {} is valid", params.name);
            println!("particles (estimated): {}", d.particle_count);
            println!(
                "radii: a0 = {:.3e} m, a_min = {:.3e} m, a_max = {:.3e} m",
                d.mean_radius, d.min_radius, d.max_radius
            );
            println!("contact law (scaled, SI): {}", d.law.describe());
            println!(
                "time step: dt = {:.3e} s = t_c/{}, t_c = {:.3e} s, stability limit {:.3e} s = t_c/{:.2}",
                d.dt,
                params.time.dt_fraction,
                d.contact_duration,
                d.dt_limit,
                d.contact_duration / d.dt_limit
            );
            let steps = (params.drive.duration / d.dt).ceil();
            println!(
                "cost: {:.3e} steps, {:.3e} particle-steps for {} s of shear",
                steps,
                steps * d.particle_count as f64,
                params.drive.duration
            );
            let (mean_force, inertial) = params.estimates();
            println!(
                "estimates: mean contact force near the bottom {mean_force:.3e} N, \
                 inertial number at the top of the band {inertial:.1e}"
            );
            let bo: Vec<String> = [0.0, 5.0, 10.0, 25.0, 33.0, 50.0, 75.0, 100.0, 200.0]
                .iter()
                .map(|&kc| {
                    let mut p = params.clone();
                    p.material.kc = kc;
                    let law = p.law();
                    format!(
                        "{kc}:{:.2}",
                        shearband::measure::stats::global_bond_number(
                            &law,
                            d.mean_radius,
                            mean_force
                        )
                    )
                })
                .collect();
            println!("Bond number estimate per kc (eq. 4): {}", bo.join(" "));
            for w in params.warnings() {
                println!("warning: {w}");
            }
            Ok(())
        }
    }
}

/// Where a run's outputs go: the recording, if it goes to a file, and what lies beside it.
/// A run without a recording file names its outputs `recordings/<preset>-kc<kc>-unrecorded.*`
/// (`--no-record`) or `-live.*` (streamed to a viewer), so that it never overwrites the
/// state, results and checkpoint of a recorded run of the same preset and kc.
struct Outputs {
    recording: Option<PathBuf>,
    checkpoint: PathBuf,
    state: PathBuf,
    results: PathBuf,
    /// The command that continues the run after an interruption.
    resume: String,
}

impl Outputs {
    /// The outputs of a run of `params`; `resumed_at` is the time of the checkpoint a
    /// resumed run continues.
    fn of(args: &RunArgs, params: &Params, resumed_at: Option<f64>) -> Self {
        let stem = format!("recordings/{}-kc{}", params.name, params.material.kc);
        let recording = (!(args.no_record || args.spawn || args.connect.is_some())).then(|| {
            args.out
                .clone()
                .unwrap_or_else(|| default_recording(&stem, resumed_at))
        });
        let sibling = |extension: &str| match &recording {
            Some(f) => f.with_extension(extension),
            None => PathBuf::from(format!(
                "{stem}-{}.{extension}",
                if args.no_record { "unrecorded" } else { "live" }
            )),
        };
        let checkpoint = sibling("ckpt");
        Self {
            resume: format!("shearband run --resume {}", checkpoint.display()),
            checkpoint,
            state: sibling("state"),
            results: args.results.clone().unwrap_or_else(|| sibling("results")),
            recording,
        }
    }
}

/// The recording of a run when `--out` is not given: a resumed run never writes over the
/// recording made before the interruption.
fn default_recording(stem: &str, resumed_at: Option<f64>) -> PathBuf {
    match resumed_at {
        Some(t) => PathBuf::from(format!("{stem}-from-t{t:.3}.rrd")),
        None => PathBuf::from(format!("{stem}.rrd")),
    }
}

/// Refuses outputs that would replace others before anything is written: a resumed run's
/// recording may not be the one it continues (even with --overwrite), and outputs named by
/// `--out` or `--results` may not exist unless --overwrite. Default names are replaced
/// (a rerun of a preset and kc is routine), which is said. `written` lists the outputs
/// the command writes beside the recording.
fn check_outputs(
    args: &RunArgs,
    params: &Params,
    resumed_at: Option<f64>,
    outputs: &Outputs,
    written: &[&std::path::Path],
) -> anyhow::Result<()> {
    use shearband::output::{OutputError, existing, refuse_existing, same_file};
    if let (Some(ckpt), Some(rec)) = (&args.resume, &outputs.recording)
        && same_file(rec, &ckpt.with_extension("rrd"))
    {
        let stem = format!("recordings/{}-kc{}", params.name, params.material.kc);
        return Err(OutputError::ResumeOverRecording {
            recording: rec.clone(),
            checkpoint: ckpt.clone(),
            suggestion: default_recording(&stem, resumed_at),
        }
        .into());
    }
    let explicit_out = args.out.is_some() && outputs.recording.is_some();
    let results = args.results.as_deref();
    let (mut named, mut defaults) = (Vec::new(), Vec::new());
    for path in outputs
        .recording
        .as_deref()
        .into_iter()
        .chain(written.iter().copied())
    {
        if Some(path) == results {
            continue;
        }
        if explicit_out {
            &mut named
        } else {
            &mut defaults
        }
        .push(path);
    }
    refuse_existing(named, "--out", args.overwrite)?;
    refuse_existing(results, "--results", args.overwrite)?;
    let replaced = existing(defaults);
    if !replaced.is_empty() {
        let names: Vec<String> = replaced.iter().map(|p| p.display().to_string()).collect();
        eprintln!(
            "note: replacing {} (an earlier run's; --out keeps both)",
            names.join(", ")
        );
    }
    Ok(())
}

/// Loads the bed (or checkpoint), checks the outputs and opens the recording of a run or
/// interactive session. The outputs are checked before a bed is prepared, so that a
/// refusal costs no settling; `interactive` sessions write only their recording.
fn open_session(args: &RunArgs, interactive: bool) -> anyhow::Result<(Session, Outputs)> {
    let (params, checkpoint) = match &args.resume {
        Some(path) => {
            let mut snap = Snapshot::load(path)?;
            let Some(state) = snap.session.as_mut() else {
                bail!(
                    "{} is a bed or final state, not a run checkpoint",
                    path.display()
                );
            };
            if let Some(d) = args.duration {
                state.params.drive.duration = d;
                state.params.validate()?;
            }
            let params = state.params.clone();
            eprintln!("resuming {} at t = {:.4} s", path.display(), snap.time);
            (params, Some(snap))
        }
        None => (load_params(args)?, None),
    };
    let resumed_at = checkpoint.as_ref().map(|c| c.time);
    let outputs = Outputs::of(args, &params, resumed_at);
    let beside: Vec<&std::path::Path> = if interactive {
        Vec::new()
    } else {
        vec![&outputs.checkpoint, &outputs.state, &outputs.results]
    };
    check_outputs(args, &params, resumed_at, &outputs, &beside)?;
    let bed = match &checkpoint {
        Some(_) => None,
        None => {
            let bar = settling_bar();
            let (sim, origin) = load_or_prepare(&params, args.bed.as_deref(), &mut |p| {
                show_settling(&bar, p)
            })?;
            bar.finish_and_clear();
            match &origin {
                BedOrigin::Loaded(p) => eprintln!("loaded settled bed {}", p.display()),
                BedOrigin::Prepared(r, p) => eprintln!(
                    "prepared bed: {} particles, settled {:.3} s simulated (KE/E_el {:.1e}), \
                     {} fixed + {} turning glued, saved to {}",
                    sim.particles.len(),
                    r.time,
                    r.ke_ratio,
                    r.glued_fixed,
                    r.glued_turning,
                    p.display()
                ),
            }
            Some(sim)
        }
    };
    let sink = match (&outputs.recording, &args.connect) {
        (Some(path), _) => Some(Sink::File(path.clone())),
        _ if args.spawn => Some(Sink::Spawn),
        (None, Some(url)) => Some(Sink::Connect((!url.is_empty()).then(|| url.clone()))),
        (None, None) => None,
    };
    let recorder = sink.map(|s| Recorder::start(s, "shearband")).transpose()?;
    let session = match (bed, checkpoint) {
        (Some(sim), _) => Session::new(params, sim, recorder, args.force_slab),
        (None, Some(c)) => Session::resume(c, recorder, args.force_slab)?,
        (None, None) => unreachable!("either a bed or a checkpoint"),
    };
    Ok((session, outputs))
}

fn run(args: &RunArgs) -> anyhow::Result<()> {
    if let Some(dir) = &args.plan {
        return run_task(dir, args.task);
    }
    let (session, outputs) = open_session(args, false)?;
    shear(session, &outputs)
}
/// `shearband run --plan DIR [--task N]`: one task of a plan, in its own folder.
fn run_task(dir: &std::path::Path, task: Option<usize>) -> anyhow::Result<()> {
    use shearband::task::{self, Start, TaskState};
    let plan = shearband::plan::Plan::load(dir)?;
    let entry = plan.entry(task::index(task)?)?.clone();
    let folder = plan.task_dir(&entry);
    let label = format!("task {} ({})", entry.task, entry.name);
    if task::state(&plan, &entry) == TaskState::Finished {
        eprintln!("{label} has finished: {} (not run again)", folder.display());
        return Ok(());
    }
    let outcome = task::open(&plan, &entry).and_then(|(session, start)| {
        match start {
            Start::Resumed(t) => eprintln!("{label}: resuming its checkpoint at t = {t:.4} s"),
            Start::Fresh(BedOrigin::Loaded(p)) => {
                eprintln!("{label}: starting on the settled bed {}", p.display())
            }
            Start::Fresh(BedOrigin::Prepared(r, p)) => eprintln!(
                "{label}: prepared the settled bed {} ({} particles, settled {:.3} s simulated)",
                p.display(),
                session.sim.particles.len(),
                r.time
            ),
        }
        let outputs = Outputs {
            checkpoint: folder.join(task::CHECKPOINT),
            results: folder.clone(),
            state: folder.join(task::STATE),
            recording: None,
            resume: format!(
                "shearband run --plan {} --task {}",
                dir.display(),
                entry.task
            ),
        };
        shear(session, &outputs)
    });
    if let Err(e) = &outcome {
        let _ = task::mark_failed(&plan, &entry, &format!("{e:#}"));
    }
    outcome
}

/// Shears a session to its duration and writes its results, final state and cost
/// (`run.json`, last). The first Ctrl-C or SIGTERM finishes the step, flushes the
/// recording, writes the checkpoint and exits with 128 + the signal (130, 143).
fn shear(session: Session, out: &Outputs) -> anyhow::Result<()> {
    // A second Ctrl-C exits at once; a second SIGTERM does not: under Slurm one comes from
    // the batch shell and one from slurmd, whose SIGKILL after KillWait is the hard stop.
    let stop = Arc::new(AtomicBool::new(false));
    let signal = Arc::new(AtomicUsize::new(0));
    signal_hook::flag::register_conditional_shutdown(SIGINT, 130, Arc::clone(&stop))?;
    for s in [SIGINT, SIGTERM] {
        signal_hook::flag::register_usize(s, Arc::clone(&signal), s as usize)?;
        signal_hook::flag::register(s, Arc::clone(&stop))?;
    }
    let checkpoint = out.checkpoint.clone();
    let mut session = session
        .with_checkpoints(checkpoint.clone())
        .with_vtk(out.results.join("vtk"))
        .with_stop_flag(Arc::clone(&stop));
    let target = (session.params.drive.duration / session.params.derived().dt).round() as u64;
    let progress = ProgressBar::new(target.saturating_sub(session.sim.steps));
    progress.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {percent}% eta {eta} {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let chunk = (target / 200).max(1);
    let start_steps = session.sim.steps;
    let t0 = Instant::now();
    let mut completed = true;
    while session.sim.steps < target {
        let next = (session.sim.steps + chunk).min(target);
        if !session.run_until(next)? {
            completed = false;
            break;
        }
        progress.set_position(session.sim.steps - start_steps);
        let rate = (session.sim.steps - start_steps) as f64 * session.sim.particles.len() as f64
            / t0.elapsed().as_secs_f64();
        progress.set_message(format!("{} | {rate:.2e} p-steps/s", session.status()));
    }
    progress.finish_and_clear();
    // A checkpoint continues bit for bit only where the list was just rebuilt: step on to
    // the next rebuild (a few hundred steps), or to the end of the run.
    let stopped_at = session.sim.steps;
    if !completed && session.run_to_rebuild(target)? {
        eprintln!("stopped within a list rebuild of the end: the run is complete");
        completed = true;
    }
    if !completed {
        session.checkpoint_as_is(&checkpoint)?;
        let session_time = session.sim.time;
        let ran_on = session.sim.steps - stopped_at;
        session.finish()?;
        eprintln!(
            "interrupted at t = {:.4} s ({ran_on} steps on, to the next list rebuild): \
             recording flushed, checkpoint {} (continue with: {})",
            session_time,
            checkpoint.display(),
            out.resume
        );
        std::process::exit(128 + signal.load(Ordering::Relaxed).max(2) as i32);
    }
    let results_dir = out.results.clone();
    if let Some((results, fields)) = session.results() {
        session.sim.ensure_pair_records();
        write_results(&results, &fields, &session.sim, &results_dir)?;
        eprintln!("{}", results.one_line());
    }
    let state = out.state.clone();
    let (session_name, session_kc) = (session.params.name.clone(), session.params.material.kc);
    let (session_omega, session_seed) = (session.params.drive.omega, session.params.seed);
    let params_used = session.params.clone();
    let snapshot = Snapshot::take(&mut session.sim);
    snapshot
        .save(&state)
        .with_context(|| format!("writing the final state {}", state.display()))?;
    let hash = snapshot.state_hash();
    let particles = session.sim.particles.len();
    let summary = session.finish()?;
    let cost = shearband::trade::RunCost {
        preset: session_name,
        kc: session_kc,
        omega: session_omega,
        seed: session_seed,
        inertial_number: summary.inertial_number,
        particles,
        steps: summary.steps,
        particle_steps: summary.particle_steps,
        simulated_time: summary.simulated_time,
        wall_seconds: summary.wall_seconds,
        threads: rayon::current_num_threads(),
        peak_memory_bytes: shearband::trade::peak_memory_bytes(),
    };
    std::fs::create_dir_all(&results_dir)?;
    shearband::output::write_atomic(
        results_dir.join("run.json"),
        serde_json::to_string_pretty(&cost)?,
    )?;
    shearband::provenance::write(&results_dir, Some(&params_used), summary.wall_seconds)?;
    eprintln!(
        "done: {} steps, {:.3} s simulated in {:.1} s wall ({:.2e} particle-steps/s, {} list \
         rebuilds); frames recorded {} (skipped {}); {}; inertial number {}",
        summary.steps,
        summary.simulated_time,
        summary.wall_seconds,
        summary.particle_steps as f64 / summary.wall_seconds,
        summary.rebuilds,
        summary.frames_sent,
        summary.frames_skipped,
        summary.band.map_or("no band fit".into(), |b| format!(
            "band at the top: Rc = {:.2} mm, W = {:.2} mm",
            b.rc * 1e3,
            b.width * 1e3
        )),
        summary
            .inertial_number
            .map_or("n/a".into(), |i| format!("{i:.2e}"))
    );
    if let Some(f) = &out.recording {
        eprintln!("recording: {}", f.display());
    }
    eprintln!(
        "final state: {} (state hash {hash:016x}, {} threads)",
        state.display(),
        rayon::current_num_threads()
    );
    Ok(())
}

/// `shearband analyze`: fields averaged over saved states, then the fits.
/// A folder named with `--out` that holds files is refused unless `overwrite`; the default
/// folder is replaced.
fn analyze_states(
    states: &[PathBuf],
    out: Option<PathBuf>,
    overwrite: bool,
    options: shearband::measure::analysis::AnalysisOptions,
) -> anyhow::Result<()> {
    use shearband::measure::analysis::{analyze, radius_moments};
    use shearband::measure::fields::{FieldAverage, Grid};
    use shearband::measure::profile::surface_height;
    let t0 = Instant::now();
    if let Some(out) = &out {
        shearband::output::refuse_existing([out.as_path()], "--out", overwrite)?;
    }
    let out = out.unwrap_or_else(|| PathBuf::from("recordings/analysis"));
    let mut avg: Option<FieldAverage> = None;
    let mut last = None;
    let mut params = None;
    for path in states {
        let snapshot = Snapshot::load(path)?;
        if let Some(session) = &snapshot.session {
            params = Some(session.params.clone());
        }
        let sim = snapshot.into_simulation();
        let (a0, _) = radius_moments(&sim.particles);
        avg.get_or_insert_with(|| {
            FieldAverage::new(
                Grid::new(
                    &sim,
                    2.0 * a0,
                    shearband::prepare::bed_height(&sim.particles),
                ),
                options.wall_layers,
            )
        })
        .accumulate(&sim);
        last = Some(sim);
    }
    let (Some(avg), Some(sim)) = (avg, last) else {
        bail!("analyze needs at least one state file");
    };
    let results = analyze(
        &avg,
        &sim.law,
        radius_moments(&sim.particles),
        sim.cell.split_radius,
        surface_height(&sim),
        options,
    );
    write_results(&results, &avg.fields(), &sim, &out)?;
    shearband::provenance::write(&out, params.as_ref(), t0.elapsed().as_secs_f64())?;
    println!("{}", results.one_line());
    Ok(())
}

/// results.json, the CSV tables, the Fig. 9 scatter and the PNG figures into `dir`. A
/// figure that cannot be drawn is reported, not fatal: the numbers are already written.
fn write_results(
    results: &shearband::measure::analysis::Results,
    fields: &[shearband::measure::fields::BinFields],
    sim: &shearband::simulation::Simulation,
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    results
        .write(dir, fields)
        .with_context(|| format!("writing results to {}", dir.display()))?;
    shearband::output::write_atomic(
        dir.join("overlap_force.csv"),
        shearband::measure::tables::to_csv(shearband::measure::analysis::overlap_force_scatter(
            sim,
        ))?,
    )?;
    match shearband::figures::write_figures(results, fields, dir) {
        Ok(files) => eprintln!(
            "results: {}/results.json, CSV tables and {} figures",
            dir.display(),
            files.len()
        ),
        Err(e) => eprintln!("warning: figures not drawn: {e:#}"),
    }
    Ok(())
}

/// Writes a study's plan and its job-array scripts into `out` (refusing a folder that holds
/// another plan) and returns the plan.
fn write_plan(
    study: &StudyArgs,
    out: &std::path::Path,
    array: &shearband::slurm::ArrayOptions,
    exe: Option<&std::path::Path>,
) -> anyhow::Result<(shearband::plan::Plan, PathBuf, String)> {
    use shearband::plan::{Plan, PlanError};
    array.validate()?;
    shearband::slurm::check_folder(&std::path::absolute(out)?)?;
    let plan = Plan::new(&study.study(), out, shearband::trade::command_line())?;
    plan.write()?;
    let exe = match exe {
        Some(e) if e.is_file() => std::path::absolute(e)?,
        Some(e) => {
            return Err(PlanError::Input(format!("--exe {}: no such file", e.display())).into());
        }
        None => std::env::current_exe().context("locating the shearband executable")?,
    };
    let dir = std::fs::canonicalize(out)?;
    let (script, summary) = shearband::slurm::write_scripts(&plan, &dir, &exe, array)?;
    Ok((plan, script, summary))
}

/// `shearband plan`: the plan and its Slurm job array; nothing runs.
fn plan(study: &StudyArgs, out: &std::path::Path, array: &ArrayArgs) -> anyhow::Result<()> {
    let (plan, script, summary) = write_plan(study, out, &array.options(), array.exe.as_deref())?;
    println!(
        "plan: {} runs in {} (every entry valid); job array {} ({summary})\n\
         submit the array and its collect job with: bash {}",
        plan.runs.len(),
        out.join(shearband::plan::PLAN_FILE).display(),
        script.display(),
        script.display()
    );
    Ok(())
}

/// `shearband sweep`: the plan, its tasks on this machine `jobs` at a time, then collected.
fn sweep(
    study: &StudyArgs,
    out: &std::path::Path,
    report: Option<PathBuf>,
    reuse: bool,
    jobs: usize,
) -> anyhow::Result<()> {
    use shearband::plan::PlanError;
    use shearband::task::{self, TaskState};
    if jobs == 0 {
        return Err(PlanError::Input("--jobs 0: must be >= 1".into()).into());
    }
    let (plan, _, _) = write_plan(study, out, &Default::default(), None)?;
    let kept: Vec<String> = plan
        .runs
        .iter()
        .filter(|e| task::has_output(&plan, e))
        .map(|e| plan.task_dir(e).display().to_string())
        .collect();
    if !reuse && !kept.is_empty() {
        return Err(PlanError::Conflict {
            dir: out.to_path_buf(),
            message: format!(
                "{} of the plan's {} runs have output already ({}{}): pass --reuse to keep \
                 them and run the rest, or choose another --out",
                kept.len(),
                plan.runs.len(),
                kept[0],
                if kept.len() > 1 { ", ..." } else { "" }
            ),
        }
        .into());
    }
    let mut todo = Vec::new();
    for e in &plan.runs {
        match task::state(&plan, e) {
            TaskState::Finished => eprintln!("re-using {}", plan.task_dir(e).display()),
            _ => todo.push(e.task),
        }
    }
    // Ctrl-C reaches the tasks too: they checkpoint, and no further task starts.
    let stop = Arc::new(AtomicBool::new(false));
    let signal = Arc::new(AtomicUsize::new(0));
    signal_hook::flag::register_conditional_shutdown(SIGINT, 130, Arc::clone(&stop))?;
    for s in [SIGINT, SIGTERM] {
        signal_hook::flag::register_usize(s, Arc::clone(&signal), s as usize)?;
        signal_hook::flag::register(s, Arc::clone(&stop))?;
    }
    let exe = std::env::current_exe().context("locating the shearband executable")?;
    shearband::local::run(&exe, &plan, &todo, jobs, &stop);
    if stop.load(Ordering::Relaxed) {
        eprintln!(
            "stopped: the interrupted tasks have checkpoints (continue with the same command \
             and --reuse)"
        );
        std::process::exit(128 + signal.load(Ordering::Relaxed).max(2) as i32);
    }
    collect_plan(
        &plan,
        shearband::collect::read(&plan),
        report.as_deref().unwrap_or(out),
        None,
    )
}

/// `shearband collect DIR`.
fn collect(
    dirs: &[PathBuf],
    report: Option<&std::path::Path>,
    table1: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let mut lead = shearband::plan::Plan::load(&dirs[0])?;
    let mut collected = shearband::collect::read(&lead);
    // Further plans of the same setting join the first one's table.
    for dir in &dirs[1..] {
        let other = shearband::plan::Plan::load(dir)?;
        let c = shearband::collect::read(&other);
        collected.finished.extend(c.finished);
        collected.unfinished.extend(c.unfinished);
        collected.failed.extend(c.failed);
        lead.command = format!("{}; {}", lead.command, other.command);
        lead.runs.extend(other.runs);
    }
    collect_plan(&lead, collected, report.unwrap_or(&dirs[0]), table1)
}

/// The report of a plan's finished tasks into `report`; the others listed; an error (exit
/// 1) if any failed, after the report is written.
fn collect_plan(
    plan: &shearband::plan::Plan,
    c: shearband::collect::Collected,
    report: &std::path::Path,
    table1: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    for (e, m) in &c.finished {
        eprintln!("{}", shearband::sweep::run_line(e.kc, m));
    }
    if c.finished.is_empty() {
        eprintln!("no task of {} has finished yet", plan.dir.display());
    } else {
        let r = shearband::collect::write(plan, &c, report, table1)?;
        for t in &r.tables {
            println!("{t}");
        }
        let files: Vec<String> = r.files.iter().map(|f| f.display().to_string()).collect();
        println!("report: {}", files.join(", "));
    }
    for line in c.missing() {
        eprintln!("{line}");
    }
    if !c.failed.is_empty() {
        bail!(
            "{} of the plan's {} tasks failed (listed above; their errors are in \
             runs/<task>-<name>/{})",
            c.failed.len(),
            plan.runs.len(),
            shearband::task::FAILED
        );
    }
    Ok(())
}

/// Refuses, before the first run, the results folders of planned runs that hold a run,
/// unless `reuse` keeps them or `overwrite` runs them again (the runs themselves are then
/// started with --overwrite).
fn check_runs(
    dirs: impl Iterator<Item = PathBuf>,
    reuse: bool,
    overwrite: bool,
) -> anyhow::Result<()> {
    if reuse {
        return Ok(());
    }
    let dirs: Vec<PathBuf> = dirs.collect();
    shearband::output::refuse_existing(
        dirs.iter().map(PathBuf::as_path),
        "--out (or --reuse to keep them)",
        overwrite,
    )?;
    Ok(())
}

#[derive(clap::Args)]
struct TradeArgs {
    /// Adhesion stiffness kc [N/m, paper units].
    #[arg(long, default_value_t = 50.0)]
    kc: f64,
    /// Settings, comma separated, each PRESET[:section.key=value...].
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "quick,teaching,teaching:time.dt_fraction=100,standard:drive.omega=0.05"
    )]
    settings: Vec<String>,
    /// Shear each setting for this many turns of the outer wall (duration = turns/Ω), so
    /// that settings with different Ω see the same strain.
    #[arg(long, default_value_t = 0.2, conflicts_with = "duration")]
    revolutions: f64,
    /// Shear each setting for this many simulated seconds instead.
    #[arg(long)]
    duration: Option<f64>,
    /// The setting the others are compared with (default: the costliest per simulated
    /// second, i.e. the finest time step and smallest particles).
    #[arg(long)]
    reference: Option<String>,
    /// Folder of the runs (one results folder per setting).
    #[arg(long, default_value = "recordings/trade")]
    out: PathBuf,
    /// Folder of the table and the plot (default: the runs folder).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Re-use finished runs found in the runs folder instead of running them again.
    #[arg(long)]
    reuse: bool,
    /// Run again the settings whose runs are already in the runs folder (without this or
    /// --reuse, finished runs are refused, not replaced).
    #[arg(long, conflicts_with = "reuse")]
    overwrite: bool,
    /// Print each setting's cost estimate and stop.
    #[arg(long)]
    dry_run: bool,
}

/// `shearband trade`: plan, run (or re-use) each setting, then the table and the plot.
fn trade(a: TradeArgs) -> anyhow::Result<()> {
    use shearband::trade::{
        Setting, command_line, markdown, plot_rows, reference_index, run_or_reuse,
    };
    let settings: Vec<Setting> = a
        .settings
        .iter()
        .map(|s| Setting::parse(s))
        .collect::<anyhow::Result<_>>()?;
    let runs = shearband::trade::runs_dir(&a.out, a.kc);
    let mut plan = Vec::new();
    for s in &settings {
        let p = s.params(a.kc)?;
        let d = p.derived();
        let duration = a
            .duration
            .unwrap_or(a.revolutions / p.drive.omega.abs().max(1e-12));
        let particle_steps = (duration / d.dt).ceil() * d.particle_count as f64;
        println!(
            "{:<45} {:>7} particles, dt = t_c/{}, {:.2} s of shear: ~{:.2e} particle-steps",
            s.spec, d.particle_count, p.time.dt_fraction, duration, particle_steps
        );
        plan.push(duration);
    }
    if a.dry_run {
        return Ok(());
    }
    check_runs(
        settings.iter().map(|s| runs.join(s.slug())),
        a.reuse,
        a.overwrite,
    )?;
    let exe = std::env::current_exe().context("locating the shearband executable")?;
    let mut rows = Vec::new();
    for (s, duration) in settings.iter().zip(plan) {
        rows.push(run_or_reuse(&exe, s, a.kc, duration, &runs, a.reuse)?);
    }
    let reference = reference_index(&rows, a.reference.as_deref())?;
    let table = markdown(&rows, reference, a.kc, &command_line());
    let report = a.report.unwrap_or(a.out);
    std::fs::create_dir_all(&report)?;
    let md = report.join(format!("trade-kc{}.md", a.kc));
    shearband::output::write_atomic(&md, &table)?;
    let png = report.join(format!("trade-kc{}.png", a.kc));
    shearband::figures::write_trade_plot(
        &png,
        &format!(
            "kc = {} N/m: error against {}",
            a.kc, rows[reference].setting.spec
        ),
        "cost [particle-steps]",
        &plot_rows(&rows, reference),
    )?;
    println!("{table}");
    println!("table: {}, plot: {}", md.display(), png.display());
    Ok(())
}

fn interactive(args: &RunArgs) -> anyhow::Result<()> {
    use std::io::BufRead;
    if args.plan.is_some() {
        return Err(shearband::plan::PlanError::Input(
            "--plan runs a task with `shearband run`, not interactively".into(),
        )
        .into());
    }
    let (mut session, outputs) = open_session(args, true)?;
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
    let summary = session.finish()?;
    eprintln!(
        "done: {:.3} s simulated, frames recorded {} (skipped {})",
        summary.simulated_time, summary.frames_sent, summary.frames_skipped
    );
    if let Some(f) = &outputs.recording {
        eprintln!("recording: {}", f.display());
    }
    Ok(())
}
