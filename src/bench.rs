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
    pub seconds: f64,
    pub contacts_per_particle: f64,
    /// Candidate pairs of the Verlet list per particle.
    pub pairs_per_particle: f64,
    pub rebuilds: u64,
    /// Bytes of the state and force pass ([`Simulation::memory_bytes`]).
    pub memory_bytes: usize,
}

impl BenchResult {
    pub fn particle_steps_per_second(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.seconds
    }
}

/// Times `steps` sheared steps of a copy of `bed` (with the run parameters of `params`)
/// on a pool of `threads` threads, after `warmup` untimed steps.
pub fn run(
    bed: &Simulation,
    params: &Params,
    threads: usize,
    warmup: u64,
    steps: u64,
) -> BenchResult {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut sim = bed.clone();
        start_shear(&mut sim, params);
        sim.run_steps(warmup);
        let rebuilds = sim.rebuilds;
        let t0 = Instant::now();
        sim.run_steps(steps);
        let seconds = t0.elapsed().as_secs_f64();
        BenchResult {
            threads,
            particles: sim.particles.len(),
            steps,
            seconds,
            contacts_per_particle: sim.coordination_number(),
            pairs_per_particle: sim.neighbors.pairs.len() as f64 / sim.particles.len() as f64,
            rebuilds: sim.rebuilds - rebuilds,
            memory_bytes: sim.memory_bytes(),
        }
    })
}
