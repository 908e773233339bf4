//! Whole-cell scalars: energies, coordination, attractive contacts, the mean force near the
//! bottom and the global Bond number (the paper's eq. 4).

use crate::contact::Law;
use crate::simulation::Simulation;

/// Scalars of one snapshot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Kinetic energy of the mobile particles \[J\].
    pub kinetic_energy: f64,
    /// Touching contacts per mobile particle.
    pub coordination: f64,
    /// Fraction of touching contacts with a negative (attractive) normal force.
    pub attractive_fraction: f64,
    /// Mean normal force per contact between mobile particles within two mean diameters
    /// of the bottom \[N\] (a contact with the glued floor is a wall contact).
    pub mean_force_bottom: f64,
    /// f_m / ⟨f⟩ with ⟨f⟩ = `mean_force_bottom` (eq. 4).
    pub bond_number: f64,
}

/// Global Bond number, eq. (4): the largest pull-off force of the law (δmax = δmax^p) for two
/// particles of the mean radius, over the mean contact force `mean_force` \[N\].
pub fn global_bond_number(law: &Law, mean_radius: f64, mean_force: f64) -> f64 {
    // d_eff = 2·a·a/(a + a) = a for two mean particles.
    law.max_pull_off_force(mean_radius) / mean_force
}

/// Scalars of the current state; `mean_radius` \[m\] sets the bottom layer and f_m.
pub fn stats(sim: &Simulation, mean_radius: f64) -> Stats {
    let p = &sim.particles;
    let layer = 4.0 * mean_radius;
    let (mut touching, mut attractive) = (0usize, 0usize);
    let (mut bottom_sum, mut bottom_n) = (0.0, 0usize);
    for (pair, out) in sim.neighbors.pairs.iter().zip(&sim.pair_forces) {
        if out.overlap <= 0.0 {
            continue;
        }
        let (i, j) = (pair.i as usize, pair.j as usize);
        touching += 1;
        if out.normal_force < 0.0 {
            attractive += 1;
        }
        if 0.5 * (p.pos[i].z + p.pos[j].z) < layer && p.is_mobile(i) && p.is_mobile(j) {
            bottom_sum += out.normal_force;
            bottom_n += 1;
        }
    }
    let mean_force_bottom = if bottom_n > 0 {
        bottom_sum / bottom_n as f64
    } else {
        0.0
    };
    Stats {
        kinetic_energy: sim.energies().kinetic,
        coordination: sim.coordination_number(),
        attractive_fraction: attractive as f64 / touching.max(1) as f64,
        mean_force_bottom,
        bond_number: if mean_force_bottom > 0.0 {
            global_bond_number(&sim.law, mean_radius, mean_force_bottom)
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bond_number_of_table_one() {
        // kc = 100 N/m with the paper's law and ⟨f⟩ = 1.608 mN gives Bo = 2.85 (Table I).
        let law = crate::contact::Luding {
            k1: 100.0,
            kp: 500.0,
            kc: 100.0,
            phi_f: 0.05,
            gamma_n: 0.002,
            kt: 0.0,
            gamma_t: 0.0,
            mu: 0.01,
        };
        let bo = global_bond_number(&law.into(), 1.1e-3, 1.608e-3);
        assert!((bo - 2.85).abs() < 0.005, "Bo = {bo}");
        for (kc, expected) in [(5.0, 0.17), (10.0, 0.33), (25.0, 0.81), (200.0, 4.86)] {
            let bo = global_bond_number(
                &Law::from(crate::contact::Luding { kc, ..law }),
                1.1e-3,
                1.608e-3,
            );
            // Table I's ⟨f⟩ varies slightly with kc; two digits agree.
            assert!(
                (bo - expected).abs() < 0.03,
                "kc {kc}: Bo = {bo} vs {expected}"
            );
        }
    }
}
