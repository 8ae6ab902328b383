//! Reading a recording back with the SDK's own decoder (`re_log_encoding`'s `DecoderApp`,
//! re-exported by `rerun::external`), for tests and for checking a file a run wrote.

use std::collections::BTreeSet;
use std::io::BufReader;
use std::path::Path;

use anyhow::{Context, Result};
use rerun::components::{LineStrip3D, Position3D, Scalar, Translation3D};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{
    Component, ComponentIdentifier, LineStrips3D, Points3D, Scalars, StoreKind, TimelineName,
    Transform3D,
};

/// The data chunks of a recording's data store (the blueprint store apart).
#[derive(Debug, Default)]
pub struct Decoded {
    pub chunks: Vec<Chunk>,
    /// Whether the file holds a blueprint store.
    pub has_blueprint: bool,
    /// Whether the blueprint is to be made active when the file is opened (not only kept as
    /// the default, which a viewer with a layout of its own for the app ignores).
    pub blueprint_active: bool,
    /// The recording's application id, if the file named one.
    pub application_id: Option<String>,
}

/// Decodes every message of an `.rrd` file.
pub fn read(path: &Path) -> Result<Decoded> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut out = Decoded::default();
    for msg in DecoderApp::decode_lazy(BufReader::new(file)) {
        let msg = msg.with_context(|| format!("decoding {}", path.display()))?;
        match msg {
            LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.kind() == StoreKind::Blueprint {
                    out.has_blueprint = true;
                } else {
                    out.application_id = Some(info.info.store_id.application_id().to_string());
                }
            }
            LogMsg::ArrowMsg(store, arrow) => {
                if store.kind() == StoreKind::Blueprint {
                    out.has_blueprint = true;
                    continue;
                }
                let chunk = Chunk::from_arrow_msg(&arrow)
                    .with_context(|| format!("decoding a chunk of {}", path.display()))?;
                out.chunks.push(chunk);
            }
            LogMsg::BlueprintActivationCommand(c) => {
                out.has_blueprint = true;
                out.blueprint_active |= c.make_active;
            }
        }
    }
    Ok(out)
}

/// A chunk's entity path as [`super::write`] names it: without the leading `/` that
/// rerun's `Display` puts first.
fn path_of(c: &Chunk) -> String {
    c.entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_string()
}

impl Decoded {
    /// Every entity path with data, sorted, less rerun's own (`/__properties`: the
    /// recording's name and start time).
    pub fn entity_paths(&self) -> BTreeSet<String> {
        self.chunks
            .iter()
            .filter(|c| c.num_rows() > 0)
            .map(path_of)
            .filter(|p| !p.starts_with("__"))
            .collect()
    }

    /// Every timeline a chunk uses.
    pub fn timelines(&self) -> BTreeSet<String> {
        self.chunks
            .iter()
            .flat_map(|c| c.timelines().keys().map(|t| t.to_string()))
            .collect()
    }

    fn at<'a>(&'a self, entity: &'a str) -> impl Iterator<Item = &'a Chunk> + 'a {
        self.chunks
            .iter()
            .filter(move |c| path_of(c) == entity.trim_start_matches('/'))
    }

    /// All Points3D positions logged at `entity`, in logging order.
    pub fn points(&self, entity: &str) -> Vec<[f32; 3]> {
        let id = Points3D::descriptor_positions().component;
        self.at(entity)
            .flat_map(|c| {
                c.iter_component::<Position3D>(id)
                    .flat_map(|row| row.iter().map(|p| p.0.0).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// All LineStrips3D strips logged at `entity`, in logging order.
    pub fn strips(&self, entity: &str) -> Vec<Vec<[f32; 3]>> {
        let id = LineStrips3D::descriptor_strips().component;
        self.at(entity)
            .flat_map(|c| {
                c.iter_component::<LineStrip3D>(id)
                    .flat_map(|row| {
                        row.iter()
                            .map(|s| s.0.iter().map(|v| v.0).collect())
                            .collect::<Vec<_>>()
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// (time on `timeline`, translation) of every Transform3D logged at `entity`, by time.
    pub fn translations(&self, entity: &str, timeline: &str) -> Vec<(i64, [f32; 3])> {
        let id = Transform3D::descriptor_translation().component;
        self.timed::<Translation3D, _>(entity, timeline, id, |t| t.0.0)
    }

    /// (time on `timeline`, value) of every scalar logged at `entity`, by time.
    pub fn scalars(&self, entity: &str, timeline: &str) -> Vec<(i64, f64)> {
        let id = Scalars::descriptor_scalars().component;
        self.timed::<Scalar, _>(entity, timeline, id, |s| s.0.0)
    }

    /// (time on `timeline`, first value of component `id`) of every row at `entity`, by time.
    fn timed<C: Component, T>(
        &self,
        entity: &str,
        timeline: &str,
        id: ComponentIdentifier,
        value: impl Fn(&C) -> T,
    ) -> Vec<(i64, T)> {
        let Ok(tl) = TimelineName::try_new(timeline) else {
            return Vec::new();
        };
        let mut out: Vec<(i64, T)> = self
            .at(entity)
            .flat_map(|c| {
                let times: Vec<i64> = c
                    .iter_component_indices(tl, id)
                    .map(|(t, _)| t.as_i64())
                    .collect();
                let values: Vec<Option<T>> = c
                    .iter_component::<C>(id)
                    .map(|row| row.first().map(&value))
                    .collect();
                times
                    .into_iter()
                    .zip(values)
                    .filter_map(|(t, v)| Some((t, v?)))
                    .collect::<Vec<_>>()
            })
            .collect();
        out.sort_by_key(|(t, _)| *t);
        out
    }

    /// How many rows at `entity` carry an encoded image on `frame`.
    pub fn image_count(&self, entity: &str) -> usize {
        let id = rerun::EncodedImage::descriptor_blob().component;
        self.at(entity)
            .map(|c| {
                c.iter_component_indices(crate::record::FRAME.into(), id)
                    .count()
            })
            .sum()
    }
}
