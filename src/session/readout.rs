//! What a control page shows of a session: its values as data rather than the status line,
//! published at every frame so that a reader sees a run progress while the run holds the
//! session.

use std::sync::{Arc, Mutex};

use serde::Serialize;

/// A run segment as the recording labels it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentInfo {
    /// Its label in the recording (`kc=… N/m, omega=… rev/s`).
    pub label: String,
    pub kc: f64,
    pub omega: f64,
    /// Simulated time where it starts \[s\].
    pub start_time: f64,
}

/// The session's state in numbers, with the status line of `interactive`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Readout {
    /// Simulated time \[s\].
    pub time: f64,
    /// kc of the next (or current) run [N/m, paper units].
    pub kc: f64,
    /// Ω of the next (or current) run [rev/s].
    pub omega: f64,
    /// Bond number of the latest frame.
    pub bond_number: f64,
    /// Band position at the surface, Rs − Rc \[mm\] (None before a fit).
    pub band_position_mm: Option<f64>,
    /// Band width W at the surface \[mm\] (None before a fit).
    pub band_width_mm: Option<f64>,
    /// The segments recorded so far, the latest last.
    pub segments: Vec<SegmentInfo>,
    /// The one-line status of `interactive`'s `status`.
    pub status: String,
}

/// Where a session publishes its [`Readout`].
pub type ReadoutFeed = Arc<Mutex<Readout>>;
