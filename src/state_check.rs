//! Structural checks of a decoded state file (bed, final state, checkpoint), made before
//! anything is built from it.
//!
//! A checksum only proves that the bytes are the ones written. A file from another build,
//! edited by a script or crafted can carry a valid checksum around an inconsistent state,
//! and the simulation indexes its arrays with the state's own numbers. So every decoded
//! state is checked here: one length for all per-particle columns, pairs and identities in
//! range, finite and physical values, positions inside the cell, the contact law, cell and
//! time step valid, contact histories consistent with their pairs, and a checkpoint's
//! parameters validated as a preset is and consistent with its particles. The result lists
//! the first [`LISTED`] findings and counts the rest.
//!
//! The bounds on positions and on the skin also bound what the state makes the program
//! allocate: the cell list, the neighbour list and the fields' grid grow with the space the
//! particles span and with the reach of the list, not only with the particle count.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::fmt;

use serde::Serialize;
use serde_json::Value;

use crate::forces::Environment;
use crate::geometry::Cell;
use crate::measure::fields::{FieldAverage, Grid};
use crate::measure::profile::SurfaceProfile;
use crate::params::Params;
use crate::particles::{Kind, Particles};
use crate::simulation::Simulation;
use crate::snapshot::{SessionState, Snapshot};

/// Findings listed in an error (the rest are counted).
pub const LISTED: usize = 5;

/// Particles may lie this many of their radii beyond a wall (the run's health check stops
/// at two, [`Simulation::check_health`]; a state between two checks may have gone further).
pub const WALL_MARGIN: f64 = 4.0;

/// The gap Ro − Ri spans at most this many mean diameters (the paper's spans 86): the
/// fields and the surface profile have one bin per diameter across it.
pub const MAX_DIAMETERS_ACROSS: f64 = 1e4;

/// Square bins of one mean diameter over the gap and up to the highest particle: at most
/// this many per particle, plus [`EXTRA_BINS`]. A settled bed has fewer than two per
/// particle; the bound keeps the fields' grid (four kilobytes a bin) in proportion to the
/// state.
pub const BINS_PER_PARTICLE: f64 = 16.0;
pub const EXTRA_BINS: f64 = 4096.0;

/// The Verlet skin is at most this many of the largest radii (`time.skin_fraction` is
/// bounded alike): the list holds every pair within a_i + a_j + skin, a number that grows
/// with the cube of the skin.
pub const MAX_SKIN_RADII: f64 = 8.0;

/// Relative tolerance of values that a state and its parameters compute alike (radii in
/// the preset's range, one density, the law and time step of the parameters).
const TOLERANCE: f64 = 1e-9;

/// What is inconsistent in a state: the first [`LISTED`] findings and how many there were.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Findings {
    pub listed: Vec<String>,
    pub total: usize,
}

impl Findings {
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// Notes one finding; `what` is only formatted while the list has room.
    fn note(&mut self, what: impl FnOnce() -> String) {
        self.total += 1;
        if self.listed.len() < LISTED {
            self.listed.push(what());
        }
    }

    /// Notes `what` unless `ok`; returns `ok`.
    fn require(&mut self, ok: bool, what: impl FnOnce() -> String) -> bool {
        if !ok {
            self.note(what);
        }
        ok
    }
}

impl fmt::Display for Findings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.listed.join("; "))?;
        if self.total > self.listed.len() {
            write!(f, "; and {} more", self.total - self.listed.len())?;
        }
        Ok(())
    }
}

/// Everything a state must satisfy on its own (and, for a checkpoint, with its parameters).
pub fn check(s: &Snapshot) -> Findings {
    let mut f = Findings::default();
    scalars(s, &mut f);
    let cell_ok = cell(&s.cell, &mut f);
    law(s, &mut f);
    if columns(&s.particles, &mut f) {
        let p = &s.particles;
        identities(p, &mut f);
        if particles(p, &mut f) && cell_ok {
            let shape = Shape::of(p);
            bulk(s, &shape, &mut f);
            if f.is_empty() {
                spacing(p, shape.a_min, &mut f);
                contacts(s, &mut f);
            }
        }
    }
    if let Some(session) = &s.session {
        match session.params.validate() {
            Err(e) => f.note(|| format!("session.params: {e}")),
            Ok(()) if f.is_empty() => run_state(s, session, &mut f),
            Ok(()) => {}
        }
    }
    f
}

/// What a bed, or a state used as one, must satisfy to start a run of `params` (already
/// validated): the preset's cell, radii in its range and its density.
pub fn check_fits(s: &Snapshot, params: &Params) -> Findings {
    let mut f = Findings::default();
    fits(s, params, &mut f);
    f
}

fn scalars(s: &Snapshot, f: &mut Findings) {
    f.require(s.dt.is_finite() && s.dt > 0.0, || {
        format!("dt = {}: must be a finite number > 0", s.dt)
    });
    f.require(s.time.is_finite() && s.time >= 0.0, || {
        format!("time = {}: must be a finite number >= 0", s.time)
    });
    f.require(s.skin.is_finite() && s.skin >= 0.0, || {
        format!("skin = {}: must be a finite number >= 0", s.skin)
    });
    let Environment {
        gravity,
        omega,
        damping,
    } = s.env;
    f.require(gravity.is_finite() && gravity >= 0.0, || {
        format!("env.gravity = {gravity}: must be a finite number >= 0")
    });
    f.require(omega.is_finite(), || {
        format!("env.omega = {omega}: must be finite")
    });
    f.require(damping.is_finite() && damping >= 0.0, || {
        format!("env.damping = {damping}: must be a finite number >= 0")
    });
}

/// The cell's radii and opening as a preset allows them; true if positions can be checked.
fn cell(c: &Cell, f: &mut Findings) -> bool {
    let (ri, rs, ro, t) = (c.inner_radius, c.split_radius, c.outer_radius, c.opening);
    let radii = f.require(ri.is_finite() && ri > 0.0, || {
        format!("cell.inner_radius = {ri}: must be a finite number > 0")
    }) & f.require(rs.is_finite() && rs > ri, || {
        format!("cell.split_radius = {rs}: must be finite and > inner_radius = {ri}")
    }) & f.require(ro.is_finite() && ro > rs, || {
        format!("cell.outer_radius = {ro}: must be finite and > split_radius = {rs}")
    });
    let wedge = t > 0.0 && t <= TAU / 3.0 * (1.0 + 1e-12);
    let ring = (t - TAU).abs() <= 1e-9;
    let opening = f.require(wedge || ring, || {
        format!("cell.opening = {t} rad: must be in (0, 2π/3] or 2π")
    });
    let r = c.image_rotation;
    f.require(
        (r.cos - t.cos()).abs() <= 1e-12 && (r.sin - t.sin()).abs() <= 1e-12,
        || {
            format!(
                "cell.image_rotation = ({}, {}) is not the rotation by the opening {t} rad",
                r.cos, r.sin
            )
        },
    );
    radii && opening
}

fn law(s: &Snapshot, f: &mut Findings) {
    for (name, v) in s.law.parameters() {
        f.require(v.is_finite() && v >= 0.0, || {
            format!("law.{name} = {v}: must be a finite number >= 0")
        });
    }
    for problem in s.law.problems() {
        f.note(|| problem);
    }
}

/// One length for every per-particle column, and at least one particle; false if not
/// (nothing else about the particles can then be checked).
fn columns(p: &Particles, f: &mut Findings) -> bool {
    // Destructured, so that a new column cannot be forgotten here.
    let Particles {
        pos,
        vel,
        ang_vel,
        force,
        torque,
        radius,
        mass,
        kind,
        wall_contacts,
        id,
    } = p;
    let n = pos.len();
    let mut ok = f.require(n > 0, || "the state holds no particles".into());
    ok &= f.require(n <= u32::MAX as usize, || {
        format!("{n} particles: at most {} can be numbered", u32::MAX)
    });
    for (name, len) in [
        ("vel", vel.len()),
        ("ang_vel", ang_vel.len()),
        ("force", force.len()),
        ("torque", torque.len()),
        ("radius", radius.len()),
        ("mass", mass.len()),
        ("kind", kind.len()),
        ("wall_contacts", wall_contacts.len()),
        ("id", id.len()),
    ] {
        ok &= f.require(len == n, || {
            format!("particles.{name} has {len} entries, particles.pos {n}")
        });
    }
    ok
}

/// The identities are a permutation of 0..n.
fn identities(p: &Particles, f: &mut Findings) {
    let n = p.len();
    let mut seen = vec![false; n];
    for (k, &id) in p.id.iter().enumerate() {
        match seen.get_mut(id as usize) {
            None => f.note(|| format!("particle {k} has identity {id}, beyond the {n} particles")),
            Some(true) => f.note(|| format!("particle {k} repeats identity {id}")),
            Some(s) => *s = true,
        }
    }
}

/// Finite values, positive radii and masses, histories of the walls; true if the radii and
/// positions can be used for the checks that follow.
fn particles(p: &Particles, f: &mut Findings) -> bool {
    let mut ok = true;
    for k in 0..p.len() {
        for (name, v) in [
            ("position", p.pos[k]),
            ("velocity", p.vel[k]),
            ("angular velocity", p.ang_vel[k]),
            ("force", p.force[k]),
            ("torque", p.torque[k]),
        ] {
            let finite = f.require(v.is_finite(), || {
                format!("particle {k} has a non-finite {name} {v}")
            });
            ok &= finite || !matches!(name, "position");
        }
        let (a, m) = (p.radius[k], p.mass[k]);
        ok &= f.require(a.is_finite() && a > 0.0, || {
            format!("particle {k} has radius {a}: must be a finite number > 0")
        });
        f.require(m.is_finite() && m > 0.0, || {
            format!("particle {k} has mass {m}: must be a finite number > 0")
        });
        for (slot, w) in p.wall_contacts[k].iter().enumerate() {
            f.require(w.delta_max.is_finite() && w.delta_max >= 0.0, || {
                format!(
                    "particle {k}'s wall history {slot} has δmax = {}: must be finite and >= 0",
                    w.delta_max
                )
            });
            f.require(w.xi.is_finite(), || {
                format!(
                    "particle {k}'s wall history {slot} has a non-finite spring {}",
                    w.xi
                )
            });
        }
    }
    ok
}

/// Sizes of the particles, once their radii are known to be positive.
struct Shape {
    a_min: f64,
    a_max: f64,
    mean_diameter: f64,
}

impl Shape {
    fn of(p: &Particles) -> Self {
        let r = &p.radius;
        Self {
            a_min: r.iter().copied().fold(f64::INFINITY, f64::min),
            a_max: r.iter().copied().fold(0.0, f64::max),
            mean_diameter: 2.0 * r.iter().sum::<f64>() / r.len() as f64,
        }
    }
}

/// Density of particle `k` from its mass and radius.
fn density(p: &Particles, k: usize) -> f64 {
    p.mass[k] / (4.0 / 3.0 * PI * p.radius[k].powi(3))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOLERANCE * a.abs().max(b.abs())
}

/// Sizes against the cell, one density, positions inside the cell, the skin, the time step
/// against the stiffness, the walls' histories against the law.
fn bulk(s: &Snapshot, shape: &Shape, f: &mut Findings) {
    sizes(s, shape, f);
    one_step_reach(s, f);
    one_density(&s.particles, f);
    positions(s, shape, f);
    time_step(s, f);
}

/// The gap against the particles' sizes, and the skin.
fn sizes(s: &Snapshot, shape: &Shape, f: &mut Findings) {
    let c = &s.cell;
    let gap = c.outer_radius - c.inner_radius;
    f.require(6.0 * shape.a_max <= gap * (1.0 + TOLERANCE), || {
        format!(
            "the largest radius {:.4e} m: the gap Ro - Ri = {gap:.4e} m must hold three of \
             the largest particles",
            shape.a_max
        )
    });
    f.require(gap <= MAX_DIAMETERS_ACROSS * shape.mean_diameter, || {
        format!(
            "the mean diameter {:.4e} m: the gap Ro - Ri = {gap:.4e} m spans more than {} \
             of them",
            shape.mean_diameter, MAX_DIAMETERS_ACROSS
        )
    });
    f.require(s.skin <= MAX_SKIN_RADII * shape.a_max, || {
        format!(
            "skin = {:.4e} m: at most {MAX_SKIN_RADII} of the largest radii ({:.4e} m)",
            s.skin, shape.a_max
        )
    });
}

/// Nothing may cross its own radius in one step: not by its velocity or spin, nor by what
/// its force or torque add to them in the next kick (a run that did so would be unstable
/// already, and the state's next step would throw it out of the cell).
fn one_step_reach(s: &Snapshot, f: &mut Findings) {
    let p = &s.particles;
    if s.dt.is_finite() && s.dt > 0.0 {
        let dt = s.dt;
        for k in 0..p.len() {
            let (a, m) = (p.radius[k], p.mass[k]);
            let inertia = 0.4 * m * a * a;
            for (name, reach) in [
                ("velocity", p.vel[k].length() * dt),
                ("spin", p.ang_vel[k].length() * dt * a),
                ("force", p.force[k].length() * dt * dt / m),
                ("torque", p.torque[k].length() * dt * dt / inertia * a),
            ] {
                // A non-finite value is reported already.
                f.require(reach <= a || !reach.is_finite(), || {
                    format!(
                        "particle {k}'s {name} carries it {reach:.3e} m in one step, more than \
                         its radius {a:.3e} m"
                    )
                });
            }
        }
    }
}

fn one_density(p: &Particles, f: &mut Findings) {
    let rho = density(p, 0);
    for k in 0..p.len() {
        let r = density(p, k);
        f.require(close(r, rho), || {
            format!("particle {k} has density {r:.6e} kg/m³, particle 0 {rho:.6e}: one material")
        });
    }
}

/// Every centre inside the cell (walls, bottom, and the height the particles could span);
/// every wall history within its law's cap.
fn positions(s: &Snapshot, shape: &Shape, f: &mut Findings) {
    let (p, c) = (&s.particles, &s.cell);
    let gap = c.outer_radius - c.inner_radius;
    let d = shape.mean_diameter;
    let ceiling = d * d * (BINS_PER_PARTICLE * p.len() as f64 + EXTRA_BINS) / gap;
    for k in 0..p.len() {
        let (x, a) = (p.pos[k], p.radius[k]);
        let r = x.truncate().length();
        let margin = WALL_MARGIN * a;
        f.require(
            r >= c.inner_radius - margin && r <= c.outer_radius + margin,
            || format!("particle {k} lies at r = {r:.5} m, outside the cell's walls"),
        );
        f.require(x.z >= -margin, || {
            format!("particle {k} lies at z = {:.5} m, below the bottom", x.z)
        });
        f.require(x.z <= ceiling, || {
            format!(
                "particle {k} lies at z = {:.4e} m, above {ceiling:.4e} m (the height {} \
                 particles could span)",
                x.z,
                p.len()
            )
        });
        let ds = s.law.plastic_overlap(2.0 * a);
        for (slot, w) in p.wall_contacts[k].iter().enumerate() {
            f.require(w.delta_max <= ds * (1.0 + TOLERANCE), || {
                format!(
                    "particle {k}'s wall history {slot} has δmax = {:.4e} m beyond its cap \
                     δmax^p = {ds:.4e} m",
                    w.delta_max
                )
            });
        }
    }
}

/// The time step within the stability limit of the law and the lightest particle.
fn time_step(s: &Snapshot, f: &mut Findings) {
    let p = &s.particles;
    let m_min = p.mass.iter().copied().fold(f64::INFINITY, f64::min);
    let limit = s.law.stability_limit(m_min);
    f.require(s.dt <= limit * (1.0 + TOLERANCE), || {
        format!(
            "dt = {:.4e} s exceeds the stability limit {limit:.4e} s of its contact law and \
             lightest particle",
            s.dt
        )
    });
}

/// No two centres closer than a quarter of the smallest radius: the run's health check
/// stops at an overlap beyond the smaller radius, i.e. centres closer than the larger one,
/// so this holds in every state a run could reach, and it stops a state with particles
/// piled onto one spot from making the neighbour list quadratic.
fn spacing(p: &Particles, a_min: f64, f: &mut Findings) {
    let edge = 0.25 * a_min;
    let mut cubes: HashMap<[i64; 3], usize> = HashMap::with_capacity(p.len());
    for (k, x) in p.pos.iter().enumerate() {
        let key = (*x / edge).floor().as_i64vec3().to_array();
        if let Some(&other) = cubes.get(&key) {
            let d = (p.pos[other] - *x).length();
            f.note(|| {
                format!(
                    "particles {other} and {k} lie {d:.3e} m apart: centres closer than a \
                     quarter of the smallest radius"
                )
            });
        } else {
            cubes.insert(key, k);
        }
    }
}

/// Each saved contact: a canonical pair of the state's particles, listed once and in order,
/// between particles that interact and are within reach of each other, with a finite
/// history whose δmax is within its cap.
fn contacts(s: &Snapshot, f: &mut Findings) {
    let p = &s.particles;
    let n = p.len();
    let periodic = s.cell.is_periodic();
    let mut last = None;
    for (k, (pair, state)) in s.contacts.iter().enumerate() {
        let (i, j) = (pair.i as usize, pair.j as usize);
        let indices = f.require(i < j && j < n, || {
            format!("contact {k} pairs particles {i} and {j}: need i < j < {n}")
        });
        let image = f.require(
            pair.image == 0 || (periodic && pair.image.abs() == 1),
            || {
                format!(
                    "contact {k} has image {}: must be -1, 0 or 1 (0 in a whole ring)",
                    pair.image
                )
            },
        );
        f.require(last.is_none_or(|l| l < *pair), || {
            format!(
                "contact {k} ({i}, {j}, {}) is out of order or repeated",
                pair.image
            )
        });
        last = Some(*pair);
        f.require(
            state.delta_max.is_finite() && state.delta_max >= 0.0 && state.xi.is_finite(),
            || {
                format!(
                    "contact {k} has a non-finite or negative history (δmax = {}, spring {})",
                    state.delta_max, state.xi
                )
            },
        );
        if !(indices && image) {
            continue;
        }
        f.require(
            p.kind[i] == Kind::Mobile || p.kind[j] == Kind::Mobile,
            || format!("contact {k} joins two glued particles {i} and {j}, which never interact"),
        );
        let (ai, aj) = (p.radius[i], p.radius[j]);
        let ds = s.law.plastic_overlap(2.0 * ai * aj / (ai + aj));
        f.require(state.delta_max <= ds * (1.0 + TOLERANCE), || {
            format!(
                "contact {k} has δmax = {:.4e} m beyond its cap δmax^p = {ds:.4e} m",
                state.delta_max
            )
        });
        // Listed at the last build, and neither moved more than half the skin since.
        let xj = s.cell.image(pair.image).apply(p.pos[j]);
        let distance = (p.pos[i] - xj).length();
        let reach = (ai + aj + 2.0 * s.skin) * (1.0 + TOLERANCE);
        f.require(distance <= reach, || {
            format!(
                "contact {k} pairs particles {i} and {j} {distance:.4e} m apart, beyond \
                 their reach {reach:.4e} m"
            )
        });
    }
}

/// The radii, density and cell of the state against a preset.
fn fits(s: &Snapshot, params: &Params, f: &mut Findings) {
    let d = params.derived();
    let p = &s.particles;
    let (lo, hi) = (d.min_radius, d.max_radius);
    for (k, &a) in p.radius.iter().enumerate() {
        f.require(
            a >= lo * (1.0 - TOLERANCE) && a <= hi * (1.0 + TOLERANCE),
            || {
                format!(
                    "particle {k} has radius {a:.4e} m, outside the preset's range \
                 [{lo:.4e}, {hi:.4e}] m"
                )
            },
        );
    }
    for k in 0..p.len().min(p.mass.len()) {
        let r = density(p, k);
        f.require(close(r, d.density), || {
            format!(
                "particle {k} has density {r:.6e} kg/m³, the preset {:.6e}",
                d.density
            )
        });
    }
    let want = crate::prepare::cell_of(params);
    let c = &s.cell;
    for (name, got, want) in [
        ("inner_radius", c.inner_radius, want.inner_radius),
        ("split_radius", c.split_radius, want.split_radius),
        ("outer_radius", c.outer_radius, want.outer_radius),
        ("opening", c.opening, want.opening),
    ] {
        f.require(close(got, want), || {
            format!("cell.{name} = {got}: the preset's is {want}")
        });
    }
}

/// A checkpoint's run: its parameters made the state's law, time step, drive and skin, its
/// particles fit them, and the surface profile and fields have the shape a run makes.
fn run_state(s: &Snapshot, run: &SessionState, f: &mut Findings) {
    let params = &run.params;
    fits(s, params, f);
    let d = params.derived();
    let (got, want) = (s.law.model(), d.law.model());
    f.require(got == want, || {
        format!(
            "law is {}: the checkpoint's parameters give {}",
            got.name(),
            want.name()
        )
    });
    if got == want {
        for ((name, got), (_, want)) in s.law.parameters().into_iter().zip(d.law.parameters()) {
            f.require(close(got, want), || {
                format!("law.{name} = {got}: the checkpoint's parameters give {want}")
            });
        }
    }
    for (name, got, want) in [
        ("dt", s.dt, d.dt),
        ("env.omega", s.env.omega, d.omega_rad),
        ("env.gravity", s.env.gravity, params.drive.gravity),
        ("env.damping", s.env.damping, 0.0),
        ("skin", s.skin, params.time.skin_fraction * d.min_radius),
    ] {
        f.require(close(got, want), || {
            format!("{name} = {got}: the checkpoint's parameters give {want}")
        });
    }
    for (name, v) in [
        ("next_checkpoint", run.next_checkpoint),
        ("average_from", run.average_from),
    ] {
        f.require(v.is_finite(), || {
            format!("session.{name} = {v}: must be finite")
        });
    }
    if !f.is_empty() {
        return;
    }
    // The measurements read the cell and the drive only: an empty bed of the same cell.
    let mut env = s.env;
    env.omega = 1.0;
    let empty = Simulation::new(
        s.cell.clone(),
        s.law,
        Particles::default(),
        env,
        s.dt,
        s.skin,
    );
    profile(&run.profile, params, &empty, f);
    if let Some(fields) = &run.fields {
        field_average(fields, &s.cell, f);
    }
}

/// The surface profile is the one a run of these parameters makes, with at most a window
/// of snapshots of one bin per diameter across the gap.
fn profile(loaded: &SurfaceProfile, params: &Params, empty: &Simulation, f: &mut Findings) {
    let fresh = crate::session::surface_profile(params, empty);
    let mut cleared = loaded.clone();
    cleared.clear();
    if !f.require(cleared == fresh, || {
        "session.profile was not made for the checkpoint's parameters (bins, depth or window)"
            .into()
    }) {
        return;
    }
    // How many values that many snapshots hold, from a profile of one snapshot, before a
    // profile of the full size is made to compare with.
    let mut one = fresh.clone();
    one.accumulate(empty);
    let (none, one) = (leaves(&json(&fresh)), leaves(&json(&one)));
    let loaded_json = json(loaded);
    let have = leaves(&loaded_json);
    let need = loaded
        .len()
        .checked_mul(one - none)
        .and_then(|v| v.checked_add(none));
    if !f.require(need == Some(have), || {
        format!(
            "session.profile holds {have} values; {} snapshots of its bins hold {}",
            loaded.len(),
            need.map_or("more than can be counted".into(), |n| n.to_string())
        )
    }) {
        return;
    }
    let mut reference = fresh;
    for _ in 0..loaded.len() {
        reference.accumulate(empty);
    }
    if !f.require(reference.len() == loaded.len(), || {
        format!(
            "session.profile holds {} snapshots, more than its window of {}",
            loaded.len(),
            reference.len()
        )
    }) {
        return;
    }
    compare(
        &loaded_json,
        &json(&reference),
        &mut Path::new("session.profile"),
        f,
    );
}

/// The time-averaged fields: a grid across the cell's gap and arrays of its size.
fn field_average(loaded: &FieldAverage, cell: &Cell, f: &mut Findings) {
    let g = loaded.grid;
    let gap = cell.outer_radius - cell.inner_radius;
    let grid_ok = f.require(
        g.size.is_finite()
            && g.size > 0.0
            && g.r0 == cell.inner_radius
            && g.opening == cell.opening
            && g.nr >= 1
            && g.nz >= 1
            && (g.nr == 1 || g.nr as f64 * g.size <= gap * (1.0 + TOLERANCE)),
        || {
            format!(
                "session.fields.grid (r0 {}, size {}, {} × {} bins) does not fit the cell",
                g.r0, g.size, g.nr, g.nz
            )
        },
    ) && f.require(loaded.forces.grid == g, || {
        "session.fields.forces has another grid than the fields".into()
    });
    if !grid_ok {
        return;
    }
    // How many values a grid of this size holds, from grids of no bin and of one, before
    // an average of the full size is made to compare with.
    let wall_layers = loaded.forces.wall_layers;
    let values = |grid: Grid| leaves(&json(&FieldAverage::new(grid, wall_layers)));
    let (none, one) = (
        values(Grid { nr: 0, ..g }),
        values(Grid { nr: 1, nz: 1, ..g }),
    );
    let loaded_json = json(loaded);
    let have = leaves(&loaded_json);
    let need =
        g.nr.checked_mul(g.nz)
            .and_then(|bins| bins.checked_mul(one - none))
            .and_then(|v| v.checked_add(none));
    if !f.require(need == Some(have), || {
        format!(
            "session.fields holds {have} values; its grid of {} × {} bins needs {}",
            g.nr,
            g.nz,
            need.map_or("more than can be counted".into(), |n| n.to_string())
        )
    }) {
        return;
    }
    let reference = json(&FieldAverage::new(g, wall_layers));
    compare(
        &loaded_json,
        &reference,
        &mut Path::new("session.fields"),
        f,
    );
}

/// The serialised form (every value the type saves, private fields included).
fn json(v: &impl Serialize) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// Values at the leaves of `v`.
fn leaves(v: &Value) -> usize {
    match v {
        Value::Array(a) => a.iter().map(leaves).sum(),
        Value::Object(o) => o.values().map(leaves).sum(),
        _ => 1,
    }
}

/// Where a value lies in a serialised state, for the message about it.
struct Path<'a> {
    root: &'static str,
    steps: Vec<Step<'a>>,
}

enum Step<'a> {
    Field(&'a str),
    Entry(usize),
}

impl<'a> Path<'a> {
    fn new(root: &'static str) -> Self {
        Self {
            root,
            steps: Vec::new(),
        }
    }
}

impl fmt::Display for Path<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.root)?;
        for step in &self.steps {
            match step {
                Step::Field(name) => write!(f, ".{name}")?,
                Step::Entry(k) => write!(f, "[{k}]")?,
            }
        }
        Ok(())
    }
}

/// The loaded value has the reference's shape: the same fields, sequences of the same
/// length, and finite numbers where the reference has numbers (a non-finite number
/// serialises as null; where the reference has null, either is allowed). Comparing the
/// serialised forms covers private fields, and fields added later, without naming them.
/// Stops at the first difference.
fn compare<'a>(loaded: &'a Value, reference: &'a Value, at: &mut Path<'a>, f: &mut Findings) {
    let before = f.total;
    match (loaded, reference) {
        (Value::Object(a), Value::Object(b)) => {
            if !f.require(
                a.len() == b.len() && b.keys().all(|k| a.contains_key(k)),
                || format!("{at} has other fields than a run makes"),
            ) {
                return;
            }
            for (key, b) in b {
                at.steps.push(Step::Field(key));
                compare(&a[key], b, at, f);
                at.steps.pop();
                if f.total > before {
                    return;
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if !f.require(a.len() == b.len(), || {
                format!("{at} has {} entries, a run makes {}", a.len(), b.len())
            }) {
                return;
            }
            for (k, (a, b)) in a.iter().zip(b).enumerate() {
                at.steps.push(Step::Entry(k));
                compare(a, b, at, f);
                at.steps.pop();
                if f.total > before {
                    return;
                }
            }
        }
        (Value::Null, Value::Number(_)) => f.note(|| format!("{at} is not a finite number")),
        (Value::Number(_) | Value::Null, Value::Number(_) | Value::Null)
        | (Value::Bool(_), Value::Bool(_))
        | (Value::String(_), Value::String(_)) => {}
        _ => f.note(|| format!("{at} holds another kind of value than a run makes")),
    }
}
