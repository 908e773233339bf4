//! The viewer's layout (the blueprint): a plain tree of containers and views, logged as
//! blueprint archetypes and made the active and the default layout of the recording.
//!
//! Written here rather than with the SDK's blueprint builder for two reasons: the 3D views
//! open on an eye that frames the whole cell, which the builder of Rerun 0.36 cannot set
//! (`EyeControls3D`), and a tree of our own can be measured, so that a test holds every
//! view at or above [`MIN_VIEW`] on a 1600×1000 screen. The web viewer shows a recording's
//! layout only when it is sent active: a default one alone leaves it on its own heuristic
//! layout.

use rerun::RecordingStream;
use rerun::blueprint::components::{
    ColumnShare, ContainerKind, GridColumns, IncludedContent, PanelState, QueryExpression,
    RootContainer, RowShare, TimelineName, ViewClass,
};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, PanelBlueprint, TimePanelBlueprint, ViewBlueprint,
    ViewContents, ViewportBlueprint,
};

use crate::geometry::Cell;

/// Smallest view (content, without its title bar) the layout gives a plot [px].
pub const MIN_VIEW: (f32, f32) = (250.0, 150.0);
/// Height of a view's title bar or a tab bar [px].
pub const TITLE_BAR: f32 = 24.0;
/// What the viewer itself takes of the screen with the side panels collapsed: its top bar
/// and the collapsed time panel [px].
pub const VIEWER_CHROME: (f32, f32) = (0.0, 80.0);

/// A view's class, as the viewer names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    Spatial3D,
    Spatial2D,
    TimeSeries,
    BarChart,
    TextDocument,
    TextLog,
}

impl Class {
    fn identifier(self) -> &'static str {
        match self {
            Class::Spatial3D => "3D",
            Class::Spatial2D => "2D",
            Class::TimeSeries => "TimeSeries",
            Class::BarChart => "BarChart",
            Class::TextDocument => "TextDocument",
            Class::TextLog => "TextLog",
        }
    }
}

/// Where a 3D view's eye starts \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eye {
    pub position: [f32; 3],
    pub look_target: [f32; 3],
}

/// A view: its class, title, origin and the entities it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub class: Class,
    pub name: String,
    pub origin: String,
    pub contents: Vec<String>,
    pub eye: Option<Eye>,
}

impl View {
    /// A view of `class` showing `origin` and everything under it.
    pub fn new(class: Class, name: impl Into<String>, origin: impl Into<String>) -> Self {
        Self {
            class,
            name: name.into(),
            origin: origin.into(),
            contents: vec!["$origin/**".into()],
            eye: None,
        }
    }

    /// Shows these entity queries (`+ /path/**`) instead of the origin's subtree.
    pub fn with_contents(mut self, queries: impl IntoIterator<Item = impl Into<String>>) -> Self {
        self.contents = queries.into_iter().map(Into::into).collect();
        self
    }

    pub fn with_eye(mut self, eye: Option<Eye>) -> Self {
        self.eye = eye;
        self
    }
}

/// How a container places its children.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrange {
    /// Left to right.
    Horizontal,
    /// Top to bottom.
    Vertical,
    /// One at a time, behind tabs.
    Tabs,
    /// A grid of this many columns.
    Grid(u32),
}

/// A node of the layout.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    View(View),
    Container {
        arrange: Arrange,
        /// Relative sizes of the children along the container's axis (empty: equal).
        shares: Vec<f32>,
        children: Vec<Node>,
    },
}

impl From<View> for Node {
    fn from(v: View) -> Self {
        Node::View(v)
    }
}

impl Node {
    pub fn container(
        arrange: Arrange,
        children: impl IntoIterator<Item = impl Into<Node>>,
    ) -> Self {
        Node::Container {
            arrange,
            shares: Vec::new(),
            children: children.into_iter().map(Into::into).collect(),
        }
    }

    pub fn with_shares(mut self, new: impl Into<Vec<f32>>) -> Self {
        if let Node::Container { shares, .. } = &mut self {
            *shares = new.into();
        }
        self
    }

    /// Every view with the size of its content [px] when the layout fills `width`×`height`.
    pub fn view_sizes(&self, width: f32, height: f32) -> Vec<(&View, f32, f32)> {
        let mut out = Vec::new();
        self.place(width, height, &mut out);
        out
    }

    fn place<'a>(&'a self, w: f32, h: f32, out: &mut Vec<(&'a View, f32, f32)>) {
        match self {
            Node::View(v) => out.push((v, w, h - TITLE_BAR)),
            Node::Container {
                arrange,
                shares,
                children,
            } => {
                let n = children.len().max(1);
                let share = |k: usize| {
                    let total: f32 = if shares.len() == n {
                        shares.iter().sum()
                    } else {
                        n as f32
                    };
                    shares
                        .get(k)
                        .copied()
                        .filter(|_| shares.len() == n)
                        .unwrap_or(1.0)
                        / total
                };
                for (k, child) in children.iter().enumerate() {
                    match arrange {
                        Arrange::Horizontal => child.place(w * share(k), h, out),
                        Arrange::Vertical => child.place(w, h * share(k), out),
                        // A view in tabs shows the tab bar as its title; a container below it.
                        Arrange::Tabs => match child {
                            Node::View(_) => child.place(w, h, out),
                            Node::Container { .. } => child.place(w, h - TITLE_BAR, out),
                        },
                        Arrange::Grid(columns) => {
                            let c = (*columns).max(1) as usize;
                            let rows = n.div_ceil(c);
                            child.place(w / c as f32, h / rows as f32, out)
                        }
                    }
                }
            }
        }
    }
}

/// An eye outside the periodic plane φ = 0 (or in front of the ring), a little above the
/// bed, far enough for the whole cell of filling height `height` to fit the viewer's 3D
/// field of view: the band shows in the (r, z) cross-section on that plane.
pub fn eye_for(cell: &Cell, height: f64) -> Eye {
    let opening = cell.opening.min(std::f64::consts::TAU);
    let (ri, ro) = (cell.inner_radius, cell.outer_radius);
    // Bounding box of the cell (the ring's when it is whole).
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for k in 0..=64 {
        let t = opening * f64::from(k) / 64.0;
        for r in [ri, ro] {
            let p = [r * t.cos(), r * t.sin()];
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * height];
    let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.5 * height];
    let radius = (half[0].powi(2) + half[1].powi(2) + half[2].powi(2)).sqrt();
    // The viewer's vertical field of view is about 55°; 2.4 bounding radii leave a margin.
    let distance = 2.4 * radius;
    let dir = glam::DVec3::new(0.25, -1.0, 0.45).normalize();
    let position = glam::DVec3::from(centre) + distance * dir;
    Eye {
        position: position.as_vec3().to_array(),
        look_target: centre.map(|c| c as f32),
    }
}

/// Ids of the blueprint's containers and views: fixed per layout, so that two runs'
/// layouts are the same.
struct Ids(u128);

impl Ids {
    fn next(&mut self) -> [u8; 16] {
        self.0 += 1;
        self.0.to_be_bytes()
    }
}

/// The hyphenated form of a UUID, as blueprint paths write it.
fn hyphenated(b: [u8; 16]) -> String {
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// Logs `node` and its children; returns its blueprint path and id.
fn log_node(bp: &RecordingStream, node: &Node, ids: &mut Ids) -> anyhow::Result<String> {
    let id = ids.next();
    match node {
        Node::View(v) => {
            let path = format!("view/{}", hyphenated(id));
            bp.log(
                format!("{path}/ViewContents"),
                &ViewContents::new(v.contents.iter().map(|q| QueryExpression(q.clone().into()))),
            )?;
            bp.log(
                path.as_str(),
                &ViewBlueprint::new(ViewClass(v.class.identifier().into()))
                    .with_display_name(v.name.as_str())
                    .with_space_origin(v.origin.as_str()),
            )?;
            if let Some(eye) = v.eye {
                bp.log(
                    format!("{path}/EyeControls3D"),
                    &EyeControls3D::new()
                        .with_position(eye.position)
                        .with_look_target(eye.look_target)
                        .with_eye_up([0.0, 0.0, 1.0]),
                )?;
            }
            Ok(path)
        }
        Node::Container {
            arrange,
            shares,
            children,
        } => {
            let paths = children
                .iter()
                .map(|c| log_node(bp, c, ids))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let kind = match arrange {
                Arrange::Horizontal => ContainerKind::Horizontal,
                Arrange::Vertical => ContainerKind::Vertical,
                Arrange::Tabs => ContainerKind::Tabs,
                Arrange::Grid(_) => ContainerKind::Grid,
            };
            let mut arch = ContainerBlueprint::new(kind)
                .with_contents(paths.iter().map(|p| IncludedContent(p.as_str().into())));
            match arrange {
                Arrange::Horizontal if !shares.is_empty() => {
                    arch = arch.with_col_shares(shares.iter().map(|&s| ColumnShare(s.into())));
                }
                Arrange::Vertical if !shares.is_empty() => {
                    arch = arch.with_row_shares(shares.iter().map(|&s| RowShare(s.into())));
                }
                Arrange::Grid(columns) => {
                    arch = arch.with_grid_columns(GridColumns((*columns).into()))
                }
                _ => {}
            }
            let path = format!("container/{}", hyphenated(id));
            bp.log(path.as_str(), &arch)?;
            Ok(path)
        }
    }
}

/// Sends `root` to `rec` as its active and default layout, with the blueprint and selection
/// panels collapsed (the views get the screen) and the time panel on `timeline`.
pub fn send(rec: &RecordingStream, root: &Node, timeline: &str) -> anyhow::Result<()> {
    let app_id = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .ok_or_else(|| anyhow::anyhow!("the recording stream has no application id"))?;
    let recording = rec
        .store_info()
        .map(|info| info.store_id.recording_id().as_str().to_owned())
        .unwrap_or_default();
    let (bp, storage) = rerun::RecordingStreamBuilder::new(app_id)
        .recording_id(format!("{recording}-layout"))
        .blueprint()
        .memory()?;
    // The viewer recognises blueprint data by this timeline.
    bp.set_time_sequence("blueprint", 0);
    let mut ids = Ids(0x5348_4541_5242_414e_4400_0000_0000_0000);
    let root_path = log_node(&bp, root, &mut ids)?;
    let root_id = u128::from_str_radix(
        &root_path.rsplit('/').next().unwrap_or("").replace('-', ""),
        16,
    )?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(rerun::datatypes::Uuid {
                bytes: root_id.to_be_bytes(),
            }))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.log(
            panel,
            &PanelBlueprint::new().with_state(PanelState::Collapsed),
        )?;
    }
    bp.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TimelineName(timeline.into())),
    )?;
    let msgs = storage.take();
    let blueprint_id = msgs
        .iter()
        .find_map(|m| match m {
            LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
            _ => None,
        })
        .ok_or_else(|| anyhow::anyhow!("the layout stream wrote no store info"))?;
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uuids_are_hyphenated_as_blueprint_paths_write_them() {
        let b = 0x0123_4567_89ab_cdef_0011_2233_4455_6677u128.to_be_bytes();
        assert_eq!(hyphenated(b), "01234567-89ab-cdef-0011-223344556677");
    }

    #[test]
    fn shares_split_the_axis_and_tabs_keep_the_area() {
        let v = |n: &str| View::new(Class::TimeSeries, n, "/");
        let root = Node::container(
            Arrange::Vertical,
            [
                Node::container(Arrange::Horizontal, [v("a"), v("b")]).with_shares([3.0, 1.0]),
                Node::container(Arrange::Tabs, [v("c"), v("d")]),
                Node::container(Arrange::Grid(2), [v("e"), v("f"), v("g")]),
            ],
        );
        let sizes: Vec<(String, f32, f32)> = root
            .view_sizes(800.0, 900.0)
            .into_iter()
            .map(|(v, w, h)| (v.name.clone(), w, h))
            .collect();
        let t = TITLE_BAR;
        assert_eq!(
            sizes,
            vec![
                ("a".into(), 600.0, 300.0 - t),
                ("b".into(), 200.0, 300.0 - t),
                ("c".into(), 800.0, 300.0 - t),
                ("d".into(), 800.0, 300.0 - t),
                ("e".into(), 400.0, 150.0 - t),
                ("f".into(), 400.0, 150.0 - t),
                ("g".into(), 400.0, 150.0 - t),
            ]
        );
    }

    /// The eye sees the whole cell: every corner of its bounding box lies within the
    /// viewer's vertical field of view (55°, less a margin) from the eye.
    #[test]
    fn the_eye_frames_the_whole_wedge() {
        for opening in [
            30f64.to_radians(),
            90f64.to_radians(),
            std::f64::consts::TAU,
        ] {
            let cell = Cell::new(0.0147, 0.085, 0.110, opening);
            let h = 0.036;
            let eye = eye_for(&cell, h);
            let p = glam::Vec3::from(eye.position).as_dvec3();
            let look = (glam::Vec3::from(eye.look_target).as_dvec3() - p).normalize();
            for k in 0..=32 {
                let t = opening.min(std::f64::consts::TAU) * f64::from(k) / 32.0;
                for r in [cell.inner_radius, cell.outer_radius] {
                    for z in [0.0, h] {
                        let c = glam::DVec3::new(r * t.cos(), r * t.sin(), z);
                        let angle = look.angle_between(c - p).to_degrees();
                        assert!(angle < 25.0, "opening {opening}: corner at {angle}°");
                    }
                }
            }
        }
    }
}
