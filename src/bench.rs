//! `shearband bench`: throughput of the force + integration loop on a settled bed.

use std::time::Instant;

use crate::params::Params;
use crate::prepare::start_shear;
use crate::simulation::Simulation;

/// One benchmark measurement.
#[derive(Clone, Debug)]
pub struct BenchResult {
    pub threads: usize,
    pub particles: usize,
    pub steps: u64,
    /// Wall time of each repetition of the timed steps \[s\].
    pub seconds: Vec<f64>,
    pub contacts_per_particle: f64,
    /// Candidate pairs of the Verlet list per particle.
    pub pairs_per_particle: f64,
    /// Fraction of the list pairs whose partners lie in different blocks of the pair
    /// pass: what the numbering's locality costs (these reactions go through slots).
    pub cross_block: f64,
    /// Neighbour-list rebuilds within one repetition.
    pub rebuilds: u64,
    /// Wall time of one neighbour-list rebuild, timed alone (median of fifteen) \[s\].
    pub rebuild_seconds: f64,
    /// Bytes of the state and force pass ([`Simulation::memory_bytes`]).
    pub memory_bytes: usize,
}

impl BenchResult {
    /// Particle-steps per second of every repetition, sorted.
    pub fn rates(&self) -> Vec<f64> {
        let work = self.particles as f64 * self.steps as f64;
        let mut r: Vec<f64> = self.seconds.iter().map(|s| work / s).collect();
        r.sort_by(f64::total_cmp);
        r
    }

    /// Median particle-steps per second over the repetitions.
    pub fn particle_steps_per_second(&self) -> f64 {
        median(&self.rates())
    }
}

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// Times `steps` sheared steps of a copy of `bed` (with the run parameters of `params`)
/// on a pool of `threads` threads, `repeat` times in a row after `warmup` untimed steps.
/// The repetitions continue one trajectory, so the VM's noise shows as their spread.
pub fn run(
    bed: &Simulation,
    params: &Params,
    threads: usize,
    warmup: u64,
    steps: u64,
    repeat: usize,
) -> BenchResult {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut sim = bed.clone();
        start_shear(&mut sim, params);
        // A fresh list, numbered as every rebuild of the run numbers it.
        sim.rebuild();
        sim.run_steps(warmup);
        let mut seconds = Vec::with_capacity(repeat);
        let mut rebuilds = 0;
        for _ in 0..repeat.max(1) {
            let before = sim.rebuilds;
            let t0 = Instant::now();
            sim.run_steps(steps);
            seconds.push(t0.elapsed().as_secs_f64());
            rebuilds = sim.rebuilds - before;
        }
        let mut rebuild = [0.0; 15];
        for t in &mut rebuild {
            let mut copy = sim.clone();
            let t0 = Instant::now();
            copy.rebuild();
            *t = t0.elapsed().as_secs_f64();
        }
        rebuild.sort_by(f64::total_cmp);
        BenchResult {
            threads,
            particles: sim.particles.len(),
            steps,
            seconds,
            contacts_per_particle: sim.coordination_number(),
            pairs_per_particle: sim.neighbors.pairs.len() as f64 / sim.particles.len() as f64,
            cross_block: sim.neighbors.cross_pairs() as f64 / sim.neighbors.pairs.len() as f64,
            rebuilds,
            rebuild_seconds: rebuild[rebuild.len() / 2],
            memory_bytes: sim.memory_bytes(),
        }
    })
}

/// Streaming bandwidth of one core over a working set of `bytes` \[B/s\]: the triad
/// b\[i\] += s·a\[i\] over two arrays of half the size each, best of three timings, counting
/// 24 bytes per element (two reads, one write). A step touches its state about once, so a
/// bed whose state is beyond this machine's share of the last-level cache steps at the
/// lower figure (docs/performance.md, "Scaling").
pub fn triad_bandwidth(bytes: usize) -> f64 {
    let n = (bytes / 16).max(1024);
    let a = vec![1.0f64; n];
    let mut b = vec![0.5f64; n];
    // At least 10⁸ elements (2.4 GB) per timing, whatever the size.
    let reps = (1e8 / n as f64).ceil() as usize;
    let mut best = 0.0f64;
    for _ in 0..3 {
        let t0 = Instant::now();
        for _ in 0..reps {
            for (y, x) in b.iter_mut().zip(&a) {
                *y += 1e-9 * x;
            }
            std::hint::black_box(&mut b);
        }
        best = best.max((24 * n * reps) as f64 / t0.elapsed().as_secs_f64());
    }
    best
}
