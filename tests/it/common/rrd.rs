//! Reads an `.rrd` back with Rerun's own decoder into plain values tests can assert on.
//!
//! The recording store is decoded into [`Rrd::entities`], the blueprint store (the layout)
//! into [`Rrd::blueprint`]. Components without a type (Rerun's `AnyValues`: the per-instance
//! values) are read as numbers into [`Row::values`]. Rows of an
//! entity are sorted by row id, i.e. in logging order. Decoding stops at the first error (a
//! writer killed mid-run leaves a truncated file): what was decoded up to there is returned,
//! the error (if any) is kept in [`Rrd::error`] and [`Rrd::complete`] is false. A file cut
//! mid-message is not an error for Rerun's decoder, it just ends.

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::Path;

use anyhow::Context as _;
use re_log_encoding::DecoderApp;
use rerun::components::{
    AnnotationContext, ClassId, Color, LineStrip2D, LineStrip3D, Position2D, Position3D, Radius,
    Scalar, Text,
};
use rerun::external::arrow::array::{Array as _, ArrayRef, AsArray as _};
use rerun::external::arrow::datatypes::{DataType, Float32Type, Float64Type, UInt32Type};
use rerun::log::{Chunk, LogMsg, RowId};
use rerun::{Loggable, StoreKind};

/// One logged row of an entity: its time and the components the tests look at. Each field is
/// `None` when the row has no such component.
#[derive(Clone, Debug, Default)]
pub struct Row {
    pub row_id: Option<RowId>,
    /// Logged with `log_static`.
    pub is_static: bool,
    /// `sim_time` timeline [s].
    pub sim_time: Option<f64>,
    /// `step` timeline.
    pub step: Option<i64>,
    /// Component identifiers present in the row, e.g. `"Points3D:positions"`.
    pub components: Vec<String>,
    pub positions3d: Option<Vec<[f32; 3]>>,
    pub positions2d: Option<Vec<[f32; 2]>>,
    /// Raw radii: positive in scene units [m], negative in UI points.
    pub radii: Option<Vec<f32>>,
    /// RGBA, unmultiplied.
    pub colors: Option<Vec<[u8; 4]>>,
    pub strips3d: Option<Vec<Vec<[f32; 3]>>>,
    pub strips2d: Option<Vec<Vec<[f32; 2]>>>,
    pub scalars: Option<Vec<f64>>,
    /// `*:text` (TextDocument, TextLog).
    pub text: Option<String>,
    /// `*:labels`.
    pub labels: Option<Vec<String>>,
    /// `*:class_ids`.
    pub class_ids: Option<Vec<u16>>,
    /// An annotation context's classes: (class id, label).
    pub annotations: Option<Vec<(u16, String)>>,
    /// Untyped components (f32, f64 or u32 columns) by name, as f64.
    pub values: BTreeMap<String, Vec<f64>>,
    /// Where a 3D eye looks (`EyeControls3D:look_target`; its position is in `positions3d`).
    pub look_target: Option<[f32; 3]>,
    /// Width and height of an image (`Image:format`).
    pub image_size: Option<[u32; 2]>,
}

impl Row {
    /// True if the row carries the component `identifier` (e.g. `"BarChart:values"`).
    pub fn has(&self, identifier: &str) -> bool {
        self.components.iter().any(|c| c == identifier)
    }
}

/// All rows logged to one entity path.
#[derive(Clone, Debug, Default)]
pub struct EntityData {
    pub rows: Vec<Row>,
}

impl EntityData {
    /// Rows logged on the timelines (not static).
    pub fn temporal(&self) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(|r| !r.is_static)
    }

    /// Rows logged with `log_static`.
    pub fn static_rows(&self) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(|r| r.is_static)
    }

    /// The temporal rows that carry `identifier`.
    pub fn with<'a>(&'a self, identifier: &'a str) -> impl Iterator<Item = &'a Row> + 'a {
        self.temporal().filter(move |r| r.has(identifier))
    }

    /// Values of the `Scalars` rows, in order: (sim_time [s], step, value).
    pub fn scalar_series(&self) -> Vec<(Option<f64>, Option<i64>, f64)> {
        self.temporal()
            .filter_map(|r| {
                let v = *r.scalars.as_ref()?.first()?;
                Some((r.sim_time, r.step, v))
            })
            .collect()
    }
}

/// A decoded recording.
#[derive(Clone, Debug, Default)]
pub struct Rrd {
    /// Entity path without the leading slash (`"particles"`, `"forces/positive"`) → rows.
    pub entities: BTreeMap<String, EntityData>,
    /// Chunks of the blueprint store (the default layout), not decoded.
    pub blueprint_chunks: usize,
    /// The blueprint store's entities (views, containers, panels), decoded as the recording's.
    pub blueprint: BTreeMap<String, EntityData>,
    /// Application id of the recording store, if its store info was read.
    pub application_id: Option<String>,
    /// Recording id of the recording store, if its store info was read.
    pub recording_id: Option<String>,
    /// Why decoding stopped early on bad data, if it did.
    pub error: Option<String>,
    /// Bytes the decoder consumed; less than `file_bytes` when the file ends mid-message.
    pub bytes_decoded: u64,
    /// Size of the file [bytes].
    pub file_bytes: u64,
}

impl Rrd {
    /// Entity paths present.
    pub fn paths(&self) -> Vec<&str> {
        self.entities.keys().map(String::as_str).collect()
    }

    /// The entity at `path`; panics with the list of paths if it is missing.
    pub fn entity(&self, path: &str) -> &EntityData {
        self.entities.get(path).unwrap_or_else(|| {
            panic!(
                "no entity {path:?} in the recording; have {:?}",
                self.paths()
            )
        })
    }

    pub fn has(&self, path: &str) -> bool {
        self.entities.contains_key(path)
    }

    /// True if the whole file decoded: no error and no partial message left at the end (a
    /// writer killed mid-run leaves `false`).
    pub fn complete(&self) -> bool {
        self.error.is_none() && self.bytes_decoded == self.file_bytes
    }
}

/// Decodes the `.rrd` at `path`. Errors only if the file cannot be opened; a truncated or
/// corrupt tail ends decoding with [`Rrd::error`] set.
pub fn read_rrd(path: &Path) -> anyhow::Result<Rrd> {
    let file = std::fs::File::open(path).with_context(|| format!("open {}", path.display()))?;
    let file_bytes = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut out = Rrd {
        file_bytes,
        ..Rrd::default()
    };
    let mut messages = DecoderApp::decode_lazy(BufReader::new(file));
    for msg in messages.by_ref() {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => {
                out.error = Some(e.to_string());
                break;
            }
        };
        match msg {
            LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.kind() == StoreKind::Recording {
                    out.application_id =
                        Some(info.info.store_id.application_id().as_str().to_owned());
                    out.recording_id = Some(info.info.store_id.recording_id().as_str().to_owned());
                }
            }
            LogMsg::ArrowMsg(store_id, arrow) => {
                let chunk = match Chunk::from_arrow_msg(&arrow) {
                    Ok(c) => c,
                    Err(e) => {
                        out.error = Some(format!("chunk: {e}"));
                        break;
                    }
                };
                if store_id.kind() == StoreKind::Recording {
                    add_chunk(&mut out.entities, &chunk);
                } else {
                    out.blueprint_chunks += 1;
                    add_chunk(&mut out.blueprint, &chunk);
                }
            }
            LogMsg::BlueprintActivationCommand(_) => {}
        }
    }
    out.bytes_decoded = messages.num_bytes_processed();
    for e in out.entities.values_mut() {
        e.rows.sort_by_key(|r| r.row_id);
    }
    Ok(out)
}

fn decode<C: Loggable>(array: &ArrayRef) -> Vec<C> {
    C::from_arrow(array.as_ref())
        .unwrap_or_else(|e| panic!("cannot decode {}: {e}", std::any::type_name::<C>()))
}

fn add_chunk(entities: &mut BTreeMap<String, EntityData>, chunk: &Chunk) {
    let path = chunk.entity_path().to_string();
    let path = path.trim_start_matches('/').to_owned();
    let n = chunk.num_rows();
    let mut rows: Vec<Row> = chunk
        .row_ids()
        .map(|id| Row {
            row_id: Some(id),
            is_static: chunk.is_static(),
            ..Row::default()
        })
        .collect();
    for (name, column) in chunk.timelines() {
        let times = column.times_raw();
        for (row, &t) in rows.iter_mut().zip(times) {
            match name.as_str() {
                // Duration timelines are stored in nanoseconds.
                "sim_time" => row.sim_time = Some(t as f64 * 1e-9),
                "step" => row.step = Some(t),
                _ => {}
            }
        }
    }
    for column in chunk.components().0.values() {
        let identifier = column.descriptor.component.as_str().to_owned();
        let field = identifier.rsplit(':').next().unwrap_or("").to_owned();
        let ty = column
            .descriptor
            .component_type
            .map(|t| t.short_name().to_owned())
            .unwrap_or_default();
        let list = &column.list_array;
        for (i, row) in rows.iter_mut().enumerate().take(n) {
            if list.is_null(i) {
                continue;
            }
            row.components.push(identifier.clone());
            let values = list.value(i);
            match (ty.as_str(), field.as_str()) {
                ("Position3D", "look_target") => {
                    row.look_target = decode::<Position3D>(&values).first().map(|p| p.0.0)
                }
                ("Position3D", _) => {
                    row.positions3d = Some(
                        decode::<Position3D>(&values)
                            .iter()
                            .map(|p| p.0.0)
                            .collect(),
                    )
                }
                ("Position2D", _) => {
                    row.positions2d = Some(
                        decode::<Position2D>(&values)
                            .iter()
                            .map(|p| p.0.0)
                            .collect(),
                    )
                }
                ("Radius", _) => {
                    row.radii = Some(decode::<Radius>(&values).iter().map(|r| r.0.0).collect())
                }
                ("Color", _) => {
                    row.colors = Some(
                        decode::<Color>(&values)
                            .iter()
                            .map(|c| c.to_array())
                            .collect(),
                    )
                }
                ("LineStrip3D", _) => {
                    row.strips3d = Some(
                        decode::<LineStrip3D>(&values)
                            .iter()
                            .map(|s| s.0.iter().map(|v| v.0).collect())
                            .collect(),
                    )
                }
                ("LineStrip2D", _) => {
                    row.strips2d = Some(
                        decode::<LineStrip2D>(&values)
                            .iter()
                            .map(|s| s.0.iter().map(|v| v.0).collect())
                            .collect(),
                    )
                }
                ("ClassId", _) => {
                    row.class_ids = Some(decode::<ClassId>(&values).iter().map(|c| c.0.0).collect())
                }
                ("AnnotationContext", _) => {
                    row.annotations = Some(
                        decode::<AnnotationContext>(&values)
                            .iter()
                            .flat_map(|a| a.0.iter())
                            .map(|e| {
                                let info = &e.class_description.info;
                                let label = info.label.as_ref().map_or("", |l| l.as_str());
                                (e.class_id.0, label.to_owned())
                            })
                            .collect(),
                    )
                }
                ("Scalar", _) => {
                    row.scalars = Some(decode::<Scalar>(&values).iter().map(|s| s.0.0).collect())
                }
                ("Text", "text") => {
                    row.text = decode::<Text>(&values)
                        .first()
                        .map(|t| t.as_str().to_owned())
                }
                ("Name", _) => {
                    row.text = decode::<Text>(&values)
                        .first()
                        .map(|t| t.as_str().to_owned())
                }
                ("ImageFormat", _) => {
                    row.image_size = decode::<rerun::components::ImageFormat>(&values)
                        .first()
                        .map(|f| [f.0.width, f.0.height])
                }
                ("", _) => {
                    let numbers: Option<Vec<f64>> = match values.data_type() {
                        DataType::Float32 => Some(
                            values
                                .as_primitive::<Float32Type>()
                                .values()
                                .iter()
                                .map(|&v| f64::from(v))
                                .collect(),
                        ),
                        DataType::Float64 => {
                            Some(values.as_primitive::<Float64Type>().values().to_vec())
                        }
                        DataType::UInt32 => Some(
                            values
                                .as_primitive::<UInt32Type>()
                                .values()
                                .iter()
                                .map(|&v| f64::from(v))
                                .collect(),
                        ),
                        _ => None,
                    };
                    if let Some(v) = numbers {
                        row.values.insert(identifier.clone(), v);
                    }
                }
                ("Text", "labels") => {
                    row.labels = Some(
                        decode::<Text>(&values)
                            .iter()
                            .map(|t| t.as_str().to_owned())
                            .collect(),
                    )
                }
                _ => {}
            }
        }
    }
    entities.entry(path).or_default().rows.extend(rows);
}
