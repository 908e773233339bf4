//! The cell list finds exactly the pairs a brute-force search over all pairs and periodic
//! images finds: random packings of every particle kind, opening angle and skin, plus the
//! cases that once failed.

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
        let angle = [30.0, 90.0, 120.0, 180.0, 360.0][rng.random_range(0..5)];
        check(&seeds, angle, rng.random_range(0.0..1e-3));
    }
}

/// Two particles at the ends of the half ring, one on its first periodic plane.
#[test]
fn pair_across_the_half_ring_plane() {
    let seeds = [
        (
            0.0909074415275336,
            0.9628058410647199,
            0.4096837987234279,
            0.22360824966487428,
            2,
        ),
        (0.0, 0.0, 0.46451857917834455, 0.8447774929008266, 0),
    ];
    check(&seeds, 180.0, 0.0008687913201502941);
}
