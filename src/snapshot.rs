//! Saved states (settled beds now, checkpoints later): everything needed to continue a
//! simulation exactly, in a versioned, checksummed binary file written atomically.
//!
//! Layout: magic `SHEARBND`, format version (u32 LE), payload length (u64 LE), FNV-1a-64
//! checksum of the payload (u64 LE), then the postcard-encoded [`Snapshot`].

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::contact::{ContactLaw, ContactState};
use crate::forces::Environment;
use crate::geometry::Cell;
use crate::measure::fields::FieldAverage;
use crate::measure::profile::SurfaceProfile;
use crate::neighbor::Pair;
use crate::params::Params;
use crate::particles::Particles;
use crate::simulation::Simulation;

const MAGIC: &[u8; 8] = b"SHEARBND";
/// Bumped whenever [`Snapshot`] changes shape (2: particles carry their identity).
pub const FORMAT_VERSION: u32 = 2;
const HEADER: usize = 8 + 4 + 8 + 8;

/// Why a saved state could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} is not a shearband state file (bad magic bytes)")]
    NotASnapshot { path: String },
    #[error("{path} has format version {found}; this build reads version {expected}")]
    Version {
        path: String,
        found: u32,
        expected: u32,
    },
    #[error("{path} is truncated: {found} payload bytes of {expected}")]
    Truncated {
        path: String,
        found: usize,
        expected: usize,
    },
    #[error("{path} is corrupt: checksum mismatch")]
    Checksum { path: String },
    #[error("{path} could not be decoded: {message}")]
    Decode { path: String, message: String },
}

/// A complete simulation state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub cell: Cell,
    pub law: ContactLaw,
    pub env: Environment,
    pub dt: f64,
    pub time: f64,
    pub steps: u64,
    pub rebuilds: u64,
    pub skin: f64,
    pub particles: Particles,
    /// Contacts with history (pair, δmax, tangential spring).
    pub contacts: Vec<(Pair, ContactState)>,
    /// Present in checkpoints of a run: what the session needs to continue exactly.
    pub session: Option<SessionState>,
}

/// The part of a checkpoint that belongs to the run rather than to the particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionState {
    /// The run's parameters (with any command-line overrides).
    pub params: Params,
    /// The accumulated surface-profile window.
    pub profile: SurfaceProfile,
    /// Frames taken so far (the force network goes into every n-th).
    pub frames: u64,
    /// Simulated time of the next periodic checkpoint \[s\].
    pub next_checkpoint: f64,
    /// Time-averaged fields so far, and the time their window starts \[s\].
    pub fields: Option<FieldAverage>,
    pub average_from: f64,
}

impl Snapshot {
    /// Rebuilds the neighbour list (wrapping particles into the wedge) and takes the state:
    /// a run that continues from here and one restored from the snapshot then follow the
    /// same rebuild schedule and stay bit-identical.
    pub fn take(sim: &mut Simulation) -> Self {
        sim.rebuild();
        Self::of(sim)
    }

    /// The state as it is (see [`Snapshot::take`] for exact continuation).
    pub fn of(sim: &Simulation) -> Self {
        Self {
            cell: sim.cell.clone(),
            law: sim.law,
            env: sim.env,
            dt: sim.dt,
            time: sim.time,
            steps: sim.steps,
            rebuilds: sim.rebuilds,
            skin: sim.neighbors.skin,
            particles: sim.particles.clone(),
            contacts: sim.neighbors.active_contacts(),
            session: None,
        }
    }

    /// Rebuilds the simulation: a fresh neighbour list with the saved history restored.
    /// Forces and histories are taken as saved, not re-evaluated, so a run continued from
    /// a snapshot made by [`Snapshot::take`] is bit-identical to the uninterrupted run.
    pub fn into_simulation(self) -> Simulation {
        let mut sim = Simulation::from_saved(
            self.cell,
            self.law,
            self.particles,
            self.env,
            self.dt,
            self.skin,
            &self.contacts,
        );
        sim.time = self.time;
        sim.steps = self.steps;
        sim.rebuilds = self.rebuilds;
        sim
    }

    /// Hash of the physical state (particles, contact history, time): equal hashes mean
    /// identical trajectories (the determinism check of `shearband run`).
    pub fn state_hash(&self) -> u64 {
        let bytes = postcard::to_stdvec(&(&self.particles, &self.contacts, self.time, self.steps))
            .expect("state encodes");
        fnv1a(&bytes)
    }

    /// Encodes with header and checksum.
    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = postcard::to_stdvec(self).expect("snapshot encodes");
        let mut out = Vec::with_capacity(HEADER + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Decodes, checking magic, version, length and checksum; `path` labels errors.
    pub fn from_bytes(bytes: &[u8], path: &str) -> Result<Self, SnapshotError> {
        let path = path.to_string();
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err(SnapshotError::NotASnapshot { path });
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
        if version != FORMAT_VERSION {
            return Err(SnapshotError::Version {
                path,
                found: version,
                expected: FORMAT_VERSION,
            });
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
        let sum = u64::from_le_bytes(bytes[20..28].try_into().unwrap());
        let payload = &bytes[HEADER..];
        if payload.len() != len {
            return Err(SnapshotError::Truncated {
                path,
                found: payload.len(),
                expected: len,
            });
        }
        if fnv1a(payload) != sum {
            return Err(SnapshotError::Checksum { path });
        }
        postcard::from_bytes(payload).map_err(|e| SnapshotError::Decode {
            path,
            message: e.to_string(),
        })
    }

    /// Writes atomically: a temporary file beside `path`, then a rename.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = path.with_extension("tmp");
        {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&self.to_bytes())?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    }

    pub fn load(path: &Path) -> Result<Self, SnapshotError> {
        let label = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| SnapshotError::Io {
            path: label.clone(),
            source,
        })?;
        Self::from_bytes(&bytes, &label)
    }
}

/// 64-bit FNV-1a: a dependency-free checksum against truncation and bit rot.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}
