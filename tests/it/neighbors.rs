//! The cell list finds exactly the pairs a brute-force search over all pairs and periodic
//! images finds: seeded random packings of every particle kind, opening angle and skin.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shearband::geometry::Cell;
use shearband::neighbor::{NeighborList, brute_force_pairs};
use shearband::particles::{Kind, Particles};

/// One particle in unit coordinates: radial, angular and vertical position in the cell,
/// radius between 1 and 2 mm, kind (0 fixed, 1 turning, else mobile).
type Seed = (f64, f64, f64, f64, u8);

fn packing(seeds: &[Seed], cell: &Cell) -> Particles {
    let mut p = Particles::default();
    for &(r, t, z, a, k) in seeds {
        let r = cell.inner_radius + r * (cell.outer_radius - cell.inner_radius);
        let t = t * cell.opening;
        p.push(
            DVec3::new(r * t.cos(), r * t.sin(), z * 0.02),
            1e-3 + a * 1e-3,
            2000.0,
        );
        let last = p.len() - 1;
        p.kind[last] = match k % 4 {
            0 => Kind::Fixed,
            1 => Kind::Turning,
            _ => Kind::Mobile,
        };
    }
    p
}

fn check(seeds: &[Seed], angle_deg: f64, skin: f64) {
    let cell = Cell::new(0.0147, 0.03, 0.04, angle_deg.to_radians());
    let p = packing(seeds, &cell);
    let list = NeighborList::build(&p, &cell, skin, None);
    let expected = brute_force_pairs(&p, &cell, skin);
    assert_eq!(
        list.pairs,
        expected,
        "{} particles, {angle_deg}°, skin {skin}",
        seeds.len()
    );
}

#[test]
fn cell_list_equals_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    for _ in 0..48 {
        let n = rng.random_range(2..400);
        let seeds: Vec<Seed> = (0..n)
            .map(|_| {
                (
                    rng.random(),
                    rng.random(),
                    rng.random(),
                    rng.random(),
                    rng.random_range(0..4),
                )
            })
            .collect();
        // Not 180°: its images ±1 coincide, and the cell list keeps a pair once.
        let angle = [30.0, 90.0, 120.0, 360.0][rng.random_range(0..4)];
        check(&seeds, angle, rng.random_range(0.0..1e-3));
    }
}
