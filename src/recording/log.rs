//! Rerun logging of scenes, segments and frames. Called on the recorder thread only (Rerun's
//! time cursor is per thread), so these functions keep no state of their own.
//!
//! Units: lengths and positions in m (the 3D scene is in SI, Z up), rates in m/s, forces in N,
//! energies in J. The profile plots use x = r/⟨d⟩ (⟨d⟩ the mean diameter of the frame's
//! mobile particles) and y = ω/Ω; the band scalars Rc and W are in mm.
//! Timelines: `sim_time` (duration, simulated seconds) and `step` (sequence), both set on every
//! frame.

use std::f64::consts::TAU;
use std::sync::Arc;

use anyhow::Context as _;
use rerun::components::{Color, MediaType, Radius, TextLogLevel};
use rerun::external::arrow::array::{ArrayRef, Float32Array, UInt32Array};
use rerun::{
    AnyValues, BarChart, EncodedImage, Image, LineStrips2D, LineStrips3D, Points2D, Points3D,
    RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, TextDocument, TextLog,
    ViewCoordinates,
};

use super::Sink;
use super::field_images::{self, FieldSnapshot, Quantity};
use super::frame::{ForceNetwork, Frame, Scene, Segment};
use super::layout::{Arrange, Class, Eye, Node, View};
use super::style;
use crate::geometry::Cell;
use crate::measure::analysis::{Results, format_pm};
use crate::measure::fields::BinFields;
use crate::measure::profile::{BandFit, Profile};

/// Name of the simulated-time timeline (duration, s).
pub const SIM_TIME: &str = "sim_time";
/// Name of the step-counter timeline (sequence).
pub const STEP: &str = "step";

/// Entity paths of the recording.
pub mod paths {
    /// Mobile particles, Points3D with true radii (static: logged once), Fig. 4 class ids
    /// and colours, and per particle its id, azimuthal rate and speed \[m\].
    pub const PARTICLES: &str = "particles";
    /// The force network; its annotation context names the Fig. 8 classes.
    pub const FORCES: &str = "forces";
    /// Repulsive contacts (f >= 0), LineStrips3D with Fig. 8 class ids and per contact the
    /// normal force and its parts and the overlap \[m\].
    pub const FORCES_POSITIVE: &str = "forces/positive";
    /// Attractive contacts (f < 0), LineStrips3D \[m\].
    pub const FORCES_NEGATIVE: &str = "forces/negative";
    /// Surface profile as LineStrips2D: strip 0 the data, strip 1 the eq. (5) fit;
    /// x = r/⟨d⟩, y = ω/Ω.
    pub const PROFILE: &str = "profiles/omega_top";
    /// The same profile as a bar chart (a real y-up plot with axes); abscissa r/⟨d⟩.
    pub const PROFILE_BARS: &str = "profiles/bars/measured";
    /// The eq. (5) fit at the bin centres, as narrow bars over the measured ones.
    pub const PROFILE_FIT_BARS: &str = "profiles/bars/fit";
    /// Band centre Rc of the fit \[mm\].
    pub const BAND_RC: &str = "profiles/rc";
    /// Band width W of the fit \[mm\].
    pub const BAND_WIDTH: &str = "profiles/width";
    /// Stats scalars, one entity each under `stats/`.
    pub const KINETIC_ENERGY: &str = "stats/kinetic_energy";
    pub const COORDINATION: &str = "stats/coordination";
    pub const ATTRACTIVE_FRACTION: &str = "stats/attractive_fraction";
    pub const MEAN_FORCE_BOTTOM: &str = "stats/mean_force_bottom";
    pub const BOND_NUMBER: &str = "stats/bond_number";
    pub const PARTICLE_STEPS_PER_SECOND: &str = "stats/particle_steps_per_second";
    /// Inner cylinder r = Ri: arcs at z = 0 and z = height, vertical edges.
    pub const CELL_INNER: &str = "cell/inner";
    /// Outer cylinder r = Ro.
    pub const CELL_OUTER: &str = "cell/outer";
    /// The split of the bottom at r = Rs, z = 0.
    pub const CELL_SPLIT: &str = "cell/split";
    /// Outlines of the two periodic planes (wedges only).
    pub const CELL_PERIODIC: &str = "cell/periodic_planes";
    /// Glued wall particles, Points3D with true radii \[m\].
    pub const GLUED: &str = "walls/glued";
    /// The segment's parameters (Markdown), one document per segment.
    pub const PARAMETERS: &str = "run/parameters";
    /// Text log: one entry per segment (its label).
    pub const RUN_LOG: &str = "run/log";
    /// Final summary (Markdown).
    pub const SUMMARY: &str = "run/summary";
    /// Analysis of the averaging window (Markdown tables).
    pub const RESULTS: &str = "results/summary";
    /// (Rs − Rc)/⟨d⟩ against z/H (Fig. 7a), bar chart.
    pub const RESULTS_POSITION: &str = "results/band_position";
    /// W/⟨d⟩ against z/H (Fig. 7b), bar chart.
    pub const RESULTS_WIDTH: &str = "results/band_width";
    /// PDF of f* inside the band below H/2 (Fig. 14), bar chart.
    pub const RESULTS_PDF: &str = "results/force_pdf";
    /// The PNG figures of the results folder (eq. 5-9 fits drawn), one image each under
    /// `results/figures/<name>` (name without `.png`).
    pub const RESULTS_FIGURES: &str = "results/figures";
    /// The time-averaged (r, z) fields, one 2D space each under `fields/<quantity>`
    /// ([`super::Quantity::name`]): `image` (one pixel a bin, r to the right, z up, a colour
    /// bar on the right), `bar` (the bar's end values as labels) and `band` (Rc(z) and
    /// Rc ± W(z) of eq. 5 fitted to each row of ω/Ω).
    pub const FIELDS: &str = "fields";
}

/// Names of the per-instance values (shown on hover and selection) [units in the name].
pub mod values {
    pub const PARTICLE_ID: &str = "particle_id";
    pub const AZIMUTHAL_RATE: &str = "azimuthal_rate_m_per_s";
    pub const SPEED: &str = "speed_m_per_s";
    pub const NORMAL_FORCE: &str = "normal_force_N";
    pub const ELASTIC_PLASTIC: &str = "elastic_plastic_force_N";
    pub const COHESIVE: &str = "cohesive_force_N";
    pub const VISCOUS: &str = "viscous_force_N";
    pub const OVERLAP: &str = "overlap_m";
}

/// The stats scalars with their series names (units in brackets).
const STATS_SERIES: [(&str, &str); 6] = [
    (paths::KINETIC_ENERGY, "kinetic energy [J]"),
    (paths::COORDINATION, "coordination number"),
    (paths::ATTRACTIVE_FRACTION, "attractive contact fraction"),
    (paths::MEAN_FORCE_BOTTOM, "mean force near the bottom [N]"),
    (paths::BOND_NUMBER, "global Bond number"),
    (
        paths::PARTICLE_STEPS_PER_SECOND,
        "particle steps per second [1/s]",
    ),
];

/// Figures of the results (file stems of [`crate::figures`]) and their tab titles.
const FIGURE_TABS: [(&str, &str); 5] = [
    ("omega_profiles", "results: ω/Ω(r), eq. (5)"),
    ("band_position_width", "results: Rc(z), W(z), eqs. (6)-(7)"),
    ("force_pdfs", "results: force PDFs, eq. (9)"),
    ("forces_vs_pressure", "results: <f>(p), eq. (8)"),
    ("anisotropy", "results: f' along strain axes"),
];

/// Opens the recording stream on `sink`, with the default layout and the static series styles.
pub fn open(
    sinks: &[Sink],
    app_id: &str,
    identity: Option<&super::Identity>,
) -> anyhow::Result<RecordingStream> {
    let app_id = rerun::ApplicationId::try_from(app_id.to_owned())
        .map_err(|e| anyhow::anyhow!("invalid Rerun application id {app_id:?}: {e}"))?;
    let mut builder = RecordingStreamBuilder::new(app_id);
    if let Some(identity) = identity {
        builder = builder.recording_id(identity.id.clone());
    }
    let mut opened: Vec<Box<dyn rerun::sink::LogSink>> = Vec::with_capacity(sinks.len());
    for sink in sinks {
        opened.push(open_sink(sink)?);
    }
    let rec = builder
        .set_sinks(opened)
        .context("cannot start the Rerun recording stream")?;
    if let Some(identity) = identity {
        // An explicit id sends no default properties: the name and the rest go here.
        rec.send_recording_name(identity.name.clone())?;
        for (name, text) in &identity.properties {
            rec.send_property(name.as_str(), &TextDocument::new(text.as_str()))?;
        }
    }
    rec.log_static("/", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    // The Fig. 4 and Fig. 8 classes as legends: an instance's class id names its class.
    rec.log_static(
        paths::PARTICLES,
        &annotations(&style::RATE_CLASS_LABELS, &style::RATE_COLORS),
    )?;
    rec.log_static(
        paths::FORCES,
        &annotations(&style::FORCE_CLASS_LABELS, &style::FORCE_COLORS),
    )?;
    for (path, name) in STATS_SERIES {
        rec.log_static(path, &SeriesLines::new().with_names([name]))?;
    }
    rec.log_static(
        paths::BAND_RC,
        &SeriesLines::new().with_names(["band centre Rc [mm]"]),
    )?;
    rec.log_static(
        paths::BAND_WIDTH,
        &SeriesLines::new().with_names(["band width W [mm]"]),
    )?;
    rec.log_static(
        paths::PROFILE_BARS,
        &BarChart::update_fields().with_color(style::PROFILE_DATA),
    )?;
    rec.log_static(
        paths::PROFILE_FIT_BARS,
        &BarChart::update_fields().with_color(style::PROFILE_FIT),
    )?;
    Ok(rec)
}

/// One sink of a recording: a file, a viewer's gRPC address, a spawned viewer, or the web
/// viewer served from this process.
fn open_sink(sink: &Sink) -> anyhow::Result<Box<dyn rerun::sink::LogSink>> {
    Ok(match sink {
        Sink::File(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create the directory {}", dir.display()))?;
            }
            Box::new(
                rerun::sink::FileSink::new(path)
                    .with_context(|| format!("cannot write the recording to {}", path.display()))?,
            )
        }
        Sink::Connect(url) => {
            let url = url.as_deref().unwrap_or(rerun::DEFAULT_CONNECT_URL);
            let uri: rerun::external::re_uri::ProxyUri = url
                .parse()
                .with_context(|| format!("{url} is not a Rerun gRPC address"))?;
            super::reachable(&uri.origin.host.to_string(), uri.origin.port)
                .with_context(|| format!("no Rerun viewer listens at {url}"))?;
            Box::new(rerun::sink::GrpcSink::new(uri))
        }
        Sink::Spawn => {
            rerun::spawn(&rerun::SpawnOptions::default()).map_err(|e| {
                anyhow::anyhow!(
                    "cannot spawn the Rerun viewer: {e}\n\
                     Install the viewer matching the SDK (0.36.3), e.g. \
                     `cargo install rerun-cli --locked --version 0.36.3` or \
                     `pip install rerun-sdk==0.36.3`, or use --web, save to a file or connect instead."
                )
            })?;
            let uri = rerun::DEFAULT_CONNECT_URL
                .parse()
                .context("the default Rerun address")?;
            Box::new(rerun::sink::GrpcSink::new(uri))
        }
        Sink::Web(web) => {
            let loopback = web
                .bind
                .parse::<std::net::IpAddr>()
                .is_ok_and(|ip| ip.is_loopback());
            let mut options = rerun::ServerOptions::default();
            if !loopback {
                // The viewer's page comes from this host's address, not from localhost.
                options.cors_allowed_origins = vec![format!("http://*:{}", web.web_port)];
            }
            rerun::web_viewer::new_sink(
                false,
                &web.bind,
                web.web_port.into(),
                None,
                web.grpc_port,
                options,
            )
            .map_err(|e| {
                anyhow::anyhow!(
                    "cannot serve the web viewer on {}:{} (gRPC port {}): {e}",
                    web.bind,
                    web.web_port,
                    web.grpc_port
                )
            })?
        }
    })
}

/// An annotation context naming class `k` `labels[k]`, drawn in `colors[k]`.
fn annotations(labels: &[&str], colors: &[[u8; 4]]) -> rerun::AnnotationContext {
    rerun::AnnotationContext::new(labels.iter().zip(colors).enumerate().map(
        |(class, (label, &[r, g, b, a]))| {
            (
                class as u16,
                *label,
                rerun::Rgba32::from_unmultiplied_rgba(r, g, b, a),
            )
        },
    ))
}

/// The layout: on top the particles and the force network in 3D (both from `eye`) and the
/// profile and field plots; below them the band's Rc and W, the other scalars behind tabs,
/// and the text documents. At 1600×1000 no view is under [`super::layout::MIN_VIEW`].
pub fn layout(eye: Option<Eye>) -> Node {
    let particles = View::new(Class::Spatial3D, "particles (Fig. 4 classes)", "/")
        .with_contents(["+ /particles", "+ /cell/**", "+ /walls/**"])
        .with_eye(eye);
    let forces = View::new(Class::Spatial3D, "force network (Fig. 8)", "/")
        .with_contents(["+ /forces/**", "+ /cell/**"])
        .with_eye(eye);
    let mut profile_tabs: Vec<Node> = vec![
        View::new(
            Class::BarChart,
            "ω/Ω(r) at the top, x = r/<d>",
            "/profiles/bars",
        )
        .into(),
        View::new(
            Class::Spatial2D,
            "ω/Ω vs r/<d> (2D, y down)",
            "/profiles/omega_top",
        )
        .into(),
    ];
    // The end-of-run figures (empty until the results arrive).
    for (stem, title) in FIGURE_TABS {
        profile_tabs.push(
            View::new(
                Class::Spatial2D,
                title,
                format!("/{}/{stem}", paths::RESULTS_FIGURES),
            )
            .into(),
        );
    }
    let field_tabs = FIELD_TABS.map(|(q, title)| {
        View::new(
            Class::Spatial2D,
            title,
            format!("/{}/{}", paths::FIELDS, q.name()),
        )
    });
    let stats_tabs = STATS_SERIES.map(|(path, name)| {
        View::new(Class::TimeSeries, name, "/").with_contents([format!("+ /{path}")])
    });
    let texts = [
        View::new(Class::TextDocument, "parameters", "/run/parameters"),
        View::new(Class::TextLog, "segments", "/run/log"),
        View::new(Class::TextDocument, "summary", "/run/summary"),
        View::new(
            Class::TextDocument,
            "results",
            format!("/{}", paths::RESULTS),
        ),
    ];
    let band = View::new(Class::TimeSeries, "Rc, W [mm]", "/")
        .with_contents(["+ /profiles/rc", "+ /profiles/width"]);
    let plots = Node::container(
        Arrange::Vertical,
        [
            Node::container(Arrange::Tabs, profile_tabs),
            Node::container(Arrange::Tabs, field_tabs),
        ],
    );
    Node::container(
        Arrange::Vertical,
        [
            Node::container(
                Arrange::Horizontal,
                [particles.into(), forces.into(), plots],
            )
            .with_shares([1.0, 1.0, 1.0]),
            Node::container(
                Arrange::Horizontal,
                [
                    Node::from(band),
                    Node::container(Arrange::Tabs, stats_tabs),
                    Node::container(Arrange::Tabs, texts),
                ],
            ),
        ],
    )
    .with_shares([3.0, 2.0])
}

/// The field images and their tab titles.
const FIELD_TABS: [(Quantity, &str); 3] = [
    (Quantity::Omega, "ω/Ω(r, z) with Rc ± W (Figs. 5-7)"),
    (
        Quantity::VolumeFraction,
        "volume fraction φ(r, z) with Rc ± W",
    ),
    (Quantity::Pressure, "pressure p(r, z) [Pa] with Rc ± W"),
];

/// Points of an arc of radius `r` at height `z` over the wedge [0, Θ] (a closed circle for the
/// whole ring) \[m\].
fn arc(r: f64, z: f64, opening: f64) -> Vec<[f32; 3]> {
    let opening = opening.min(TAU);
    let n = ((96.0 * opening / TAU).ceil() as usize).max(8);
    (0..=n)
        .map(|k| {
            let t = opening * k as f64 / n as f64;
            [(r * t.cos()) as f32, (r * t.sin()) as f32, z as f32]
        })
        .collect()
}

/// A vertical segment at radius `r`, azimuth `t`, from z = 0 to z = `h` \[m\].
fn vertical(r: f64, t: f64, h: f64) -> Vec<[f32; 3]> {
    let (x, y) = ((r * t.cos()) as f32, (r * t.sin()) as f32);
    vec![[x, y, 0.0], [x, y, h as f32]]
}

/// Azimuths of the vertical edges of a cylinder: the periodic planes, or four for the ring.
fn edge_angles(cell: &Cell) -> Vec<f64> {
    if cell.is_periodic() {
        vec![0.0, cell.opening]
    } else {
        (0..4).map(|k| k as f64 * TAU / 4.0).collect()
    }
}

fn cylinder(cell: &Cell, r: f64, h: f64) -> LineStrips3D {
    let mut strips = vec![arc(r, 0.0, cell.opening), arc(r, h, cell.opening)];
    strips.extend(edge_angles(cell).into_iter().map(|t| vertical(r, t, h)));
    LineStrips3D::new(strips)
        .with_colors([style::CELL_LINE])
        .with_radii([Radius::new_ui_points(style::CELL_LINE_UI_RADIUS)])
}

/// Logs the static scene (cylinders, split, periodic planes, glued wall particles and the
/// mobile particles' radii) and sends the layout, whose 3D eye frames this cell.
pub fn log_scene(rec: &RecordingStream, scene: &Scene) -> anyhow::Result<()> {
    let cell = &scene.cell;
    let h = scene.height.max(0.0);
    super::layout::send(
        rec,
        &layout(Some(super::layout::eye_for(cell, h))),
        SIM_TIME,
    )?;
    rec.log_static(
        paths::PARTICLES,
        &Points3D::update_fields().with_radii(scene.mobile_radii.iter().copied()),
    )?;
    rec.log_static(paths::CELL_INNER, &cylinder(cell, cell.inner_radius, h))?;
    rec.log_static(paths::CELL_OUTER, &cylinder(cell, cell.outer_radius, h))?;
    rec.log_static(
        paths::CELL_SPLIT,
        &LineStrips3D::new([arc(cell.split_radius, 0.0, cell.opening)])
            .with_colors([style::SPLIT_LINE])
            .with_radii([Radius::new_ui_points(style::CELL_LINE_UI_RADIUS)]),
    )?;
    if cell.is_periodic() {
        let (ri, ro) = (cell.inner_radius, cell.outer_radius);
        let outlines = [0.0, cell.opening].map(|t| {
            let (c, s) = (t.cos(), t.sin());
            [(ri, 0.0), (ro, 0.0), (ro, h), (ri, h), (ri, 0.0)]
                .map(|(r, z)| [(r * c) as f32, (r * s) as f32, z as f32])
        });
        rec.log_static(
            paths::CELL_PERIODIC,
            &LineStrips3D::new(outlines)
                .with_colors([style::PERIODIC_LINE])
                .with_radii([Radius::new_ui_points(style::PERIODIC_LINE_UI_RADIUS)]),
        )?;
    }
    if !scene.glued_positions.is_empty() {
        let colors = scene.glued_turning.iter().map(|&turning| {
            Color::from(if turning {
                style::GLUED_TURNING
            } else {
                style::GLUED_FIXED
            })
        });
        rec.log_static(
            paths::GLUED,
            &Points3D::new(scene.glued_positions.iter().copied())
                .with_radii(scene.glued_radii.iter().copied())
                .with_colors(colors),
        )?;
    }
    Ok(())
}

/// Markdown legend of the Fig. 4 colour classes for `thresholds` [m/s].
fn rate_legend(thresholds: [f64; 3]) -> String {
    let mm = thresholds.map(|t| t * 1e3);
    let names = style::RATE_COLOR_NAMES;
    format!(
        "\n\n### Particle colours (|r·dφ/dt|, Fig. 4)\n\n\
         | colour | rate [mm/s] |\n|---|---|\n\
         | {} | ≤ {:.3} |\n| {} | ≤ {:.3} |\n| {} | ≤ {:.3} |\n| {} | > {:.3} |\n",
        names[0], mm[0], names[1], mm[1], names[2], mm[2], names[3], mm[2]
    )
}

/// Logs the segment's parameters and a log entry with its label, at its start time. Not
/// static, so every segment of a session keeps its own document.
pub fn log_segment(rec: &RecordingStream, segment: &Segment) -> anyhow::Result<()> {
    rec.set_duration_secs(SIM_TIME, segment.start_time);
    rec.set_time_sequence(STEP, segment.start_step as i64);
    let text = format!(
        "{}{}",
        segment.markdown,
        rate_legend(segment.rate_thresholds)
    );
    rec.log(paths::PARAMETERS, &TextDocument::from_markdown(text))?;
    rec.log(
        paths::RUN_LOG,
        &TextLog::new(format!(
            "segment at t = {:.4} s: {}",
            segment.start_time, segment.label
        ))
        .with_level(TextLogLevel::INFO),
    )?;
    Ok(())
}

/// A column of per-instance values.
fn floats(v: &[f32]) -> ArrayRef {
    Arc::new(Float32Array::from(v.to_vec()))
}

/// Logs one frame: particles, force network, profile, fields, stats. `d` is the mean
/// diameter of the scene's mobile particles \[m\] (the profile's x = r/⟨d⟩).
pub fn log_frame(
    rec: &RecordingStream,
    frame: &Frame,
    segment: &Segment,
    d: f64,
) -> anyhow::Result<()> {
    rec.set_duration_secs(SIM_TIME, frame.time);
    rec.set_time_sequence(STEP, i64::try_from(frame.step).unwrap_or(i64::MAX));

    let p = &frame.particles;
    let thresholds = segment.rate_thresholds;
    let classes: Vec<u16> = p
        .azimuthal_rate
        .iter()
        .map(|&w| style::rate_class(w, thresholds) as u16)
        .collect();
    let colors = classes
        .iter()
        .map(|&c| Color::from(style::RATE_COLORS[usize::from(c)]));
    let points = Points3D::new(p.positions.iter().copied())
        .with_colors(colors)
        .with_class_ids(classes);
    let values = AnyValues::default()
        .with_component_from_data(
            values::PARTICLE_ID,
            Arc::new(UInt32Array::from(p.ids.clone())),
        )
        .with_component_from_data(values::AZIMUTHAL_RATE, floats(&p.azimuthal_rate))
        .with_component_from_data(values::SPEED, floats(&p.speed));
    rec.log(
        paths::PARTICLES,
        &[&points as &dyn rerun::AsComponents, &values],
    )?;

    if let Some(net) = &frame.forces {
        log_forces(rec, net)?;
    }

    if let Some((profile, fit)) = &frame.profile {
        log_profile(rec, profile, fit.as_ref(), d)?;
    }

    if let Some(fields) = &frame.fields {
        log_fields(rec, fields)?;
    }

    let s = &frame.stats;
    let values = [
        s.kinetic_energy,
        s.coordination,
        s.attractive_fraction,
        s.mean_force_bottom,
        s.bond_number,
        frame.particle_steps_per_second,
    ];
    for ((path, _), v) in STATS_SERIES.iter().zip(values) {
        rec.log(*path, &Scalars::single(v))?;
    }
    Ok(())
}

/// One sign of the force network, ready to log.
#[derive(Default)]
struct ForceBatch {
    strips: Vec<[[f32; 3]; 2]>,
    radii: Vec<f32>,
    colors: Vec<Color>,
    classes: Vec<u16>,
    /// Per contact: normal force, its elastic-plastic, cohesive and viscous parts, overlap.
    values: [Vec<f32>; 5],
}

impl ForceBatch {
    fn log(self, rec: &RecordingStream, path: &str) -> anyhow::Result<()> {
        let strips = LineStrips3D::new(self.strips)
            .with_radii(self.radii)
            .with_colors(self.colors)
            .with_class_ids(self.classes);
        let names = [
            values::NORMAL_FORCE,
            values::ELASTIC_PLASTIC,
            values::COHESIVE,
            values::VISCOUS,
            values::OVERLAP,
        ];
        let mut any = AnyValues::default();
        for (name, v) in names.into_iter().zip(&self.values) {
            any = any.with_component_from_data(name, floats(v));
        }
        // Logged even when empty, so that the previous frame's network does not linger.
        rec.log(path, &[&strips as &dyn rerun::AsComponents, &any])?;
        Ok(())
    }
}

/// Logs the force network split by sign; strong and weak relative to the mean |f| of each sign.
/// f >= 0 (repulsive) goes to `forces/positive`, f < 0 to `forces/negative`; NaN is dropped.
fn log_forces(rec: &RecordingStream, net: &ForceNetwork) -> anyhow::Result<()> {
    let (mut sum, mut count) = ([0.0f64; 2], [0usize; 2]);
    for &f in &net.force {
        if f >= 0.0 {
            sum[0] += f64::from(f);
            count[0] += 1;
        } else if f < 0.0 {
            sum[1] -= f64::from(f);
            count[1] += 1;
        }
    }
    let mean = [0, 1].map(|k| {
        let m = sum[k] / count[k].max(1) as f64;
        if m > 0.0 { m as f32 } else { 1.0 }
    });
    let mut batches = [ForceBatch::default(), ForceBatch::default()];
    for (c, ((&a, &b), &f)) in net.start.iter().zip(&net.end).zip(&net.force).enumerate() {
        let k = if f >= 0.0 {
            0
        } else if f < 0.0 {
            1
        } else {
            continue;
        };
        let ratio = f.abs() / mean[k];
        let batch = &mut batches[k];
        batch.strips.push([a, b]);
        batch.radii.push(style::force_radius(ratio));
        let class = style::force_class(k == 0, ratio);
        batch.colors.push(style::FORCE_COLORS[class].into());
        batch.classes.push(class as u16);
        let parts = net.parts.get(c).copied().unwrap_or_default();
        let overlap = net.overlap.get(c).copied().unwrap_or(f32::NAN);
        for (v, x) in batch.values.iter_mut().zip([
            f,
            parts.elastic_plastic,
            parts.cohesive,
            parts.viscous,
            overlap,
        ]) {
            v.push(x);
        }
    }
    let [positive, negative] = batches;
    positive.log(rec, paths::FORCES_POSITIVE)?;
    negative.log(rec, paths::FORCES_NEGATIVE)?;
    Ok(())
}

/// Eq. (5): ω/Ω = a1 + a2·erf((r − Rc)/W), r in m.
fn band_curve(fit: &BandFit, r: f64) -> f64 {
    fit.a1 + fit.a2 * libm::erf((r - fit.rc) / fit.width.max(f64::MIN_POSITIVE))
}

/// Logs the surface profile against x = r/`d` (`d` the mean diameter \[m\]) and its fit.
fn log_profile(
    rec: &RecordingStream,
    profile: &Profile,
    fit: Option<&BandFit>,
    d: f64,
) -> anyhow::Result<()> {
    let x: Vec<f64> = profile.r.iter().map(|&r| r / d).collect();
    let data: Vec<[f32; 2]> = x
        .iter()
        .zip(&profile.omega)
        .map(|(&x, &w)| [x as f32, w as f32])
        .collect();
    let mut strips = vec![data];
    let mut colors = vec![style::PROFILE_DATA];
    let mut labels = vec!["ω/Ω (measured)"];
    if let (Some(fit), Some(&lo), Some(&hi)) = (fit, profile.r.first(), profile.r.last()) {
        // Four samples per bin so that the erf looks smooth.
        let n = (4 * profile.r.len().saturating_sub(1)).max(1);
        let curve = (0..=n)
            .map(|k| {
                let r = lo + (hi - lo) * k as f64 / n as f64;
                [(r / d) as f32, band_curve(fit, r) as f32]
            })
            .collect();
        strips.push(curve);
        colors.push(style::PROFILE_FIT);
        labels.push("eq. (5) fit");
    }
    rec.log(
        paths::PROFILE,
        &LineStrips2D::new(strips)
            .with_colors(colors)
            .with_labels(labels)
            .with_radii([Radius::new_ui_points(1.5)]),
    )?;

    // Bars 90 % (data) and 30 % (fit) of the bin spacing, one ⟨d⟩ for the usual bins.
    let spacing = match x.as_slice() {
        [a, b, ..] if b > a => (b - a) as f32,
        _ => 1.0,
    };
    rec.log(
        paths::PROFILE_BARS,
        &BarChart::new(profile.omega.clone())
            .with_abscissa(x.clone())
            .with_widths(vec![0.9 * spacing; x.len()]),
    )?;
    if let Some(fit) = fit {
        let y: Vec<f64> = profile.r.iter().map(|&r| band_curve(fit, r)).collect();
        rec.log(
            paths::PROFILE_FIT_BARS,
            &BarChart::new(y)
                .with_abscissa(x.clone())
                .with_widths(vec![0.3 * spacing; x.len()]),
        )?;
        rec.log(paths::BAND_RC, &Scalars::single(fit.rc * 1e3))?;
        rec.log(paths::BAND_WIDTH, &Scalars::single(fit.width * 1e3))?;
    } else {
        // No fit: clear the bars, so the last fit does not stay on screen next to new data.
        rec.log(paths::PROFILE_FIT_BARS, &rerun::Clear::flat())?;
    }
    Ok(())
}

/// Logs the field images of the averaging window so far, each with the band's rows drawn
/// over it and its colour bar's end values.
fn log_fields(rec: &RecordingStream, s: &FieldSnapshot) -> anyhow::Result<()> {
    let rows = field_images::band_rows(s);
    let line = |f: &dyn Fn(&crate::measure::profile::BandFit) -> f64| -> Vec<[f32; 2]> {
        rows.iter()
            .map(|(z, fit)| field_images::pixel(&s.grid, f(fit), *z))
            .collect()
    };
    let band = LineStrips2D::new([
        line(&|b| b.rc),
        line(&|b| b.rc - b.width),
        line(&|b| b.rc + b.width),
    ])
    .with_colors([style::BAND_CENTRE, style::BAND_EDGE, style::BAND_EDGE])
    .with_radii([
        Radius::new_ui_points(2.0),
        Radius::new_ui_points(1.0),
        Radius::new_ui_points(1.0),
    ]);
    for q in Quantity::ALL {
        let img = field_images::image(s, q);
        let base = format!("{}/{}", paths::FIELDS, q.name());
        rec.log(
            format!("{base}/image"),
            &Image::from_rgba32(img.rgba, [img.width as u32, img.height as u32]),
        )?;
        let x = img.bar_left as f32 + 1.0;
        let fmt = |v: f64| match q {
            Quantity::Pressure => format!("{v:.0} Pa"),
            _ => format!("{v:.2}"),
        };
        rec.log(
            format!("{base}/bar"),
            &Points2D::new([[x, 0.0], [x, img.height as f32]])
                .with_labels([fmt(img.range.1), fmt(img.range.0)])
                .with_radii([Radius::new_ui_points(1.0)])
                .with_show_labels(true),
        )?;
        rec.log(format!("{base}/band"), &band)?;
    }
    Ok(())
}

/// Logs the analysis of the averaging window, static: a Markdown table, bar charts of
/// the band position and width against z/H (Fig. 7) and the band's force PDF (Fig. 14),
/// and the figures with the fitted curves of eqs. (5)-(9) as images.
pub fn log_results(rec: &RecordingStream, r: &Results, fields: &[BinFields]) -> anyhow::Result<()> {
    match crate::figures::render_figures(r, fields) {
        Ok(figures) => {
            for f in figures {
                let stem = f.name.trim_end_matches(".png");
                rec.log_static(
                    format!("{}/{stem}", paths::RESULTS_FIGURES),
                    &EncodedImage::new(f.png).with_media_type(MediaType::png()),
                )?;
            }
        }
        // The tables and bars below still carry the numbers.
        Err(e) => eprintln!("warning: figures not logged: {e:#}"),
    }
    rec.log_static(
        paths::RESULTS,
        &TextDocument::from_markdown(results_markdown(r)),
    )?;
    let h = r.fill_height;
    let x: Vec<f64> = r.bands.iter().map(|b| b.z / h).collect();
    let width = match x.as_slice() {
        [a, b, ..] if b > a => 0.8 * (b - a) as f32,
        _ => 0.05,
    };
    let d = r.mean_diameter;
    rec.log_static(
        paths::RESULTS_POSITION,
        &BarChart::new(
            r.bands
                .iter()
                .map(|b| (r.split_radius - b.rc) / d)
                .collect::<Vec<f64>>(),
        )
        .with_abscissa(x.clone())
        .with_widths(vec![width; x.len()]),
    )?;
    rec.log_static(
        paths::RESULTS_WIDTH,
        &BarChart::new(r.bands.iter().map(|b| b.width / d).collect::<Vec<f64>>())
            .with_abscissa(x.clone())
            .with_widths(vec![width; x.len()]),
    )?;
    let pdf = &r.band_pdfs.all;
    if !pdf.pdf.is_empty() {
        let w = (pdf.f_star[1] - pdf.f_star[0]) as f32;
        rec.log_static(
            paths::RESULTS_PDF,
            &BarChart::new(pdf.pdf.clone())
                .with_abscissa(pdf.f_star.clone())
                .with_widths(vec![0.9 * w; pdf.pdf.len()]),
        )?;
    }
    Ok(())
}

/// The results as Markdown (also written beside the recording as JSON).
fn results_markdown(r: &Results) -> String {
    let pm = format_pm;
    let mm = |v: Option<f64>| v.map_or("n/a".into(), |v| format!("{:.2} mm", v * 1e3));
    let mut md = format!(
        "# Results over t = {:.2}..{:.2} s ({} snapshots)\n\n| quantity | value |\n|---|---|\n\
         | filling height H | {:.2} mm |\n\
         | Rs − Rc at the top | {} mm (eq. 6 at H: printed {}, consistent {}; Fenistein's law {:.2} mm) |\n\
         | W at the top (eq. 5) | {} mm |\n\
         | β (eq. 6 printed, z/H in {:.2}..{:.2}) | {} |\n| β (eq. 6 Fenistein-consistent) | {} |\n\
         | W_top (eq. 7) | {} mm |\n| W_top as Table I takes it | {} mm |\n| γ (eq. 7) | {} |\n\
         | ⟨f⟩ near the bottom | {:.4e} N |\n| f_m (δmax = δmax^p) | {:.4e} N |\n| Bo (eq. 4) | {:.3} |\n\
         | α, f0 (eq. 9 per level, f* ≥ {}, mean ± sd of {} levels in the middle of the band) | {}, {} |\n\
         | α, f0 (eq. 9, pooled below H/2) | {}, {} |\n\n\
         ## Inside the band, per height\n\n| z/H | p [Pa] | ⟨f⟩ [N] | eq. 8 [N] | ⟨f_pos⟩ | ⟨f_neg⟩ | neg. fraction | f'_com | f'_ten | f'_neu | α | f0 |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        r.window.0,
        r.window.1,
        r.snapshots,
        r.fill_height * 1e3,
        r.top_position_mm(),
        mm(r.top_shift_printed),
        mm(r.top_shift_consistent),
        r.top_shift_fenistein * 1e3,
        r.top_width_mm(),
        r.fit_range.0,
        r.fit_range.1,
        pm(r.beta_printed, 1.0),
        pm(r.beta_consistent, 1.0),
        pm(r.ries_width_top, 1e3),
        pm(r.width_top_table_one, 1e3),
        pm(r.ries_gamma, 1.0),
        r.mean_force_bottom,
        r.max_pull_off_force,
        r.bond_number,
        r.tail_from,
        r.middle_levels,
        pm(r.alpha_middle, 1.0),
        pm(r.f0_middle, 1.0),
        pm(r.band_pdfs.alpha, 1.0),
        pm(r.band_pdfs.f0, 1.0),
    );
    let opt = |v: Option<(f64, f64)>| v.map_or("".to_string(), |(v, e)| format!("{v:.2} ± {e:.2}"));
    for l in &r.band_levels {
        md += &format!(
            "| {:.2} | {:.0} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3} | {:.2e} | {:.2e} | {:.2e} | {} | {} |\n",
            l.z / r.fill_height,
            l.pressure,
            l.mean_force,
            l.eq8_mean_force,
            l.mean_positive_force,
            l.mean_negative_force,
            l.negative_fraction,
            l.f_prime_compressive,
            l.f_prime_tensile,
            l.f_prime_neutral,
            opt(l.alpha),
            opt(l.f0)
        );
    }
    md
}

/// Logs the final summary of the run (Markdown), static so that it shows at any time.
pub fn log_summary(rec: &RecordingStream, text: &str) -> anyhow::Result<()> {
    rec.log_static(paths::SUMMARY, &TextDocument::from_markdown(text))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every view of the layout is at least [`MIN_VIEW`] on a 1600×1000 screen and in the
    /// lecture page's viewer frame on a 1280×720 projector (950×720), less the viewer's own
    /// bars; none is left out.
    #[test]
    fn no_view_is_too_small_on_a_screen_or_the_lecture_page() {
        use super::super::layout::{MIN_VIEW, VIEWER_CHROME};
        let root = layout(None);
        for (width, height) in [(1600.0, 1000.0), (950.0, 720.0)] {
            let sizes = root.view_sizes(width - VIEWER_CHROME.0, height - VIEWER_CHROME.1);
            assert_eq!(
                sizes.len(),
                2 + 2 + FIGURE_TABS.len() + 3 + 1 + STATS_SERIES.len() + 4
            );
            for (view, w, h) in sizes {
                assert!(
                    w >= MIN_VIEW.0 && h >= MIN_VIEW.1,
                    "at {width}×{height}: {:?} is {w}×{h} px",
                    view.name
                );
            }
        }
    }

    #[test]
    fn arcs_span_the_wedge() {
        let a = arc(0.1, 0.02, std::f64::consts::FRAC_PI_2);
        let (first, last) = (a[0], a[a.len() - 1]);
        assert!((first[0] - 0.1).abs() < 1e-7 && first[1].abs() < 1e-7);
        assert!(last[0].abs() < 1e-7 && (last[1] - 0.1).abs() < 1e-7);
        assert!(a.iter().all(|p| p[2] == 0.02));
        assert!(a.len() >= 9);
    }

    #[test]
    fn band_curve_is_eq5() {
        let fit = BandFit {
            a1: 0.5,
            a2: 0.5,
            rc: 0.08,
            width: 0.01,
            rc_error: 0.0,
            width_error: 0.0,
        };
        assert!((band_curve(&fit, 0.08) - 0.5).abs() < 1e-12);
        assert!(band_curve(&fit, 1.0) > 0.999);
        assert!(band_curve(&fit, -1.0) < 0.001);
    }
}
