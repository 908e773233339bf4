//! The histories of a neighbour list's contacts, as columns.

use glam::DVec3;

use super::{ContactState, StateLanes};
use crate::lanes::{Lanes, V3Lanes};

/// The histories of many contacts (a neighbour list's pairs) as columns: the lanes of the
/// pair pass load and store the histories of consecutive pairs with a few vector moves
/// instead of gathering them field by field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactStates {
    /// δmax of each contact \[m\].
    delta_max: Vec<f64>,
    /// ξ of each contact, component by component \[m\].
    xi: [Vec<f64>; 3],
}

impl ContactStates {
    /// `len` fresh contacts.
    pub fn new(len: usize) -> Self {
        Self {
            delta_max: vec![0.0; len],
            xi: std::array::from_fn(|_| vec![0.0; len]),
        }
    }

    pub fn len(&self) -> usize {
        self.delta_max.len()
    }

    pub fn is_empty(&self) -> bool {
        self.delta_max.is_empty()
    }

    pub fn get(&self, k: usize) -> ContactState {
        ContactState {
            delta_max: self.delta_max[k],
            xi: DVec3::new(self.xi[0][k], self.xi[1][k], self.xi[2][k]),
        }
    }

    pub fn set(&mut self, k: usize, s: ContactState) {
        self.delta_max[k] = s.delta_max;
        for (c, x) in self.xi.iter_mut().zip(s.xi.to_array()) {
            c[k] = x;
        }
    }

    pub fn iter(&self) -> impl Iterator<Item = ContactState> + '_ {
        (0..self.len()).map(|k| self.get(k))
    }

    /// Bytes held (for memory accounting).
    pub fn bytes(&self) -> usize {
        4 * self.len() * std::mem::size_of::<f64>()
    }

    /// All columns, borrowed mutably as one view.
    pub fn view_mut(&mut self) -> ContactStatesMut<'_> {
        let [x, y, z] = &mut self.xi;
        ContactStatesMut {
            delta_max: &mut self.delta_max,
            xi: [x, y, z],
        }
    }
}

/// A mutable range of [`ContactStates`], to be split among tasks.
pub struct ContactStatesMut<'a> {
    delta_max: &'a mut [f64],
    xi: [&'a mut [f64]; 3],
}

impl<'a> ContactStatesMut<'a> {
    /// The first `mid` contacts and the rest.
    pub fn split_at_mut(self, mid: usize) -> (Self, Self) {
        let (d0, d1) = self.delta_max.split_at_mut(mid);
        let [x, y, z] = self.xi.map(|c| c.split_at_mut(mid));
        (
            Self {
                delta_max: d0,
                xi: [x.0, y.0, z.0],
            },
            Self {
                delta_max: d1,
                xi: [x.1, y.1, z.1],
            },
        )
    }

    /// Contacts `k..k + count` in the first `count` lanes (fresh ones in the others).
    #[inline(always)]
    pub fn load_lanes(&self, k: usize, count: usize) -> StateLanes {
        let [x, y, z] = &self.xi;
        StateLanes {
            delta_max: Lanes::load(&self.delta_max[k..], count),
            xi: V3Lanes {
                x: Lanes::load(&x[k..], count),
                y: Lanes::load(&y[k..], count),
                z: Lanes::load(&z[k..], count),
            },
        }
    }

    /// Writes the first `count` lanes of `s` to contacts `k..k + count`.
    #[inline(always)]
    pub fn store_lanes(&mut self, k: usize, count: usize, s: &StateLanes) {
        let [x, y, z] = &mut self.xi;
        s.delta_max.store(&mut self.delta_max[k..], count);
        s.xi.x.store(&mut x[k..], count);
        s.xi.y.store(&mut y[k..], count);
        s.xi.z.store(&mut z[k..], count);
    }
}
