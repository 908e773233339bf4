//! The cell list finds exactly the pairs a brute-force search over all pairs and periodic
//! images finds.

use glam::DVec3;
use proptest::prelude::*;
use shearband::geometry::Cell;
use shearband::neighbor::{NeighborList, brute_force_pairs};
use shearband::particles::{Kind, Particles};

fn packing(seeds: &[(f64, f64, f64, f64, u8)], cell: &Cell) -> Particles {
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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn cell_list_equals_brute_force(
        seeds in prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64, 0u8..4), 2..400),
        angle in prop::sample::select(vec![30.0f64, 90.0, 120.0, 360.0]),
        skin in 0.0..1e-3f64,
    ) {
        let cell = Cell::new(0.0147, 0.03, 0.04, angle.to_radians());
        let p = packing(&seeds, &cell);
        let list = NeighborList::build(&p, &cell, skin, None);
        let expected = brute_force_pairs(&p, &cell, skin);
        prop_assert_eq!(list.pairs, expected);
    }
}
