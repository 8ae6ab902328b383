//! locbench manifest v1, the simplest way to bring any data and the format generated data
//! sets are stored in:
//!
//! - `<root>/poses.csv`: header `image,split,x,y,z,qw,qx,qy,qz` with an optional trailing
//!   column `depth`; one row per image, camera-to-world, paths relative to the root;
//! - `<root>/camera.toml`: `width, height, fx, fy, cx, cy` and optional `k1, k2, p1, p2`,
//!   then optional tables `[splits.<name>]` with the same keys for splits taken with another
//!   camera.

use std::collections::BTreeMap;
use std::io;
use std::path::{Component, Path};

use anyhow::{Context, bail};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::parse::{
    UniqueImages, check_column_count, dataset_name, parse_number, read_text, relative_path,
    unit_quaternion,
};
use super::{DataError, Dataset, Frame, check_files_exist};
use crate::geometry::Camera;
use crate::geometry::Pose;

pub const POSES_FILE: &str = "poses.csv";
pub const CAMERA_FILE: &str = "camera.toml";

/// The columns of `poses.csv`, without the optional trailing `depth`.
pub const COLUMNS: [&str; 9] = ["image", "split", "x", "y", "z", "qw", "qx", "qy", "qz"];
const DEPTH_COLUMN: &str = "depth";

/// Reads and validates the manifest at `root`; the data set is named after the folder.
pub fn read(root: &Path) -> Result<Dataset, DataError> {
    let poses_path = root.join(POSES_FILE);
    let camera_path = root.join(CAMERA_FILE);
    let (camera, split_cameras) = read_cameras(&camera_path)?;
    let frames = read_poses(&poses_path)?;
    if let Some(split) = split_cameras
        .keys()
        .find(|s| !frames.iter().any(|f| &f.split == *s))
    {
        let text = read_text(&camera_path)?;
        return Err(DataError::field(
            &camera_path,
            header_line(&text, &format!("splits.{split}")),
            &format!("splits.{split}"),
            format!("{POSES_FILE} has no split {split:?}"),
        ));
    }
    check_files_exist(root, &poses_path, &frames)?;
    Ok(Dataset {
        name: dataset_name(root),
        root: root.to_path_buf(),
        camera,
        split_cameras,
        frames,
    })
}

/// `camera.toml` as written: the main camera's keys, then the split cameras.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    width: u32,
    height: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    #[serde(default)]
    k1: f64,
    #[serde(default)]
    k2: f64,
    #[serde(default)]
    p1: f64,
    #[serde(default)]
    p2: f64,
    #[serde(default)]
    splits: BTreeMap<String, Camera>,
}

/// Reads the main camera of `camera.toml` (split tables are allowed and checked, not
/// returned).
pub fn read_camera(path: &Path) -> Result<Camera, DataError> {
    read_cameras(path).map(|(camera, _)| camera)
}

/// Reads `camera.toml`: unknown keys, wrong types and missing keys are errors naming the
/// line and the key (`splits.<name>.<key>` in a split's table), and so are values that are
/// no camera (zero size, non-positive or non-finite focal lengths, non-finite centre or
/// distortion). Returns the main camera and the split cameras.
pub fn read_cameras(path: &Path) -> Result<(Camera, BTreeMap<String, Camera>), DataError> {
    let text = read_text(path)?;
    let file: CameraFile = toml::from_str(&text).map_err(|e| toml_error(path, &text, &e))?;
    let camera = Camera {
        width: file.width,
        height: file.height,
        fx: file.fx,
        fy: file.fy,
        cx: file.cx,
        cy: file.cy,
        k1: file.k1,
        k2: file.k2,
        p1: file.p1,
        p2: file.p2,
    };
    check_camera(&camera, |key, message| {
        DataError::field(path, key_line(&text, None, key), key, message)
    })?;
    for (split, c) in &file.splits {
        let table = format!("splits.{split}");
        check_camera(c, |key, message| {
            let line = key_line(&text, Some(&table), key);
            DataError::field(path, line, &format!("{table}.{key}"), message)
        })?;
    }
    Ok((camera, file.splits))
}

/// The values that make no camera, reported through `at(key, message)`.
fn check_camera(camera: &Camera, at: impl Fn(&str, String) -> DataError) -> Result<(), DataError> {
    if camera.width == 0 {
        return Err(at("width", "must be at least 1 pixel".into()));
    }
    if camera.height == 0 {
        return Err(at("height", "must be at least 1 pixel".into()));
    }
    for (key, value) in [("fx", camera.fx), ("fy", camera.fy)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(at(
                key,
                format!("focal length must be a positive number of pixels, found {value}"),
            ));
        }
    }
    let others = [
        ("cx", camera.cx),
        ("cy", camera.cy),
        ("k1", camera.k1),
        ("k2", camera.k2),
        ("p1", camera.p1),
        ("p2", camera.p2),
    ];
    for (key, value) in others {
        if !value.is_finite() {
            return Err(at(key, format!("must be finite, found {value}")));
        }
    }
    Ok(())
}

/// A toml error as a [`DataError`] at the line its span starts on, naming the key.
fn toml_error(path: &Path, text: &str, error: &toml::de::Error) -> DataError {
    let message = error.message().trim().replace('\n', "; ");
    let line = error
        .span()
        .map(|span| text[..span.start.min(text.len())].matches('\n').count() + 1)
        .unwrap_or(1);
    // "unknown field `foo`, expected ...", "missing field `fx`" and "duplicate key `fx`" name
    // the key themselves; a wrong type or value is the key on the line the span points at;
    // a syntax error names no key.
    let field = if ["unknown field", "missing field", "duplicate key"]
        .iter()
        .any(|p| message.starts_with(p))
    {
        message.split('`').nth(1).map(str::to_string)
    } else if !(message.starts_with("invalid type") || message.starts_with("invalid value")) {
        None
    } else {
        text.lines()
            .nth(line - 1)
            .and_then(|l| l.split_once('='))
            .map(|(key, _)| key.trim().to_string())
            .filter(|key| !key.is_empty() && !key.starts_with('['))
    };
    // A key of a split's table is named with its table: `splits.test.fx`.
    let field = field.map(|key| match table_at(text, line) {
        Some(table) => format!("{table}.{key}"),
        None => key,
    });
    match field {
        Some(field) => DataError::field(path, line, &field, message),
        None => DataError::line(path, line, message),
    }
}

/// A table header's name without quotes and the spaces around its parts
/// (`[ splits."my set" ]` is `splits.my set`), None for a line that is no header.
fn header_name(line: &str) -> Option<String> {
    let inner = line.trim().strip_prefix('[')?.trim_start_matches('[');
    let mut name = String::new();
    let mut quote = None;
    for c in inner.chars() {
        match (quote, c) {
            (None, ']') => return Some(name),
            (None, '"' | '\'') => quote = Some(c),
            (None, ' ' | '\t') => {}
            (Some(q), c) if c == q => quote = None,
            (_, c) => name.push(c),
        }
    }
    None
}

/// The table that line `line` (1-based) belongs to, None for the top level.
fn table_at(text: &str, line: usize) -> Option<String> {
    text.lines().take(line).filter_map(header_name).last()
}

/// The 1-based line of the header `[table]` (1 when not found).
fn header_line(text: &str, table: &str) -> usize {
    text.lines()
        .position(|l| header_name(l).as_deref() == Some(table))
        .map_or(1, |i| i + 1)
}

/// The 1-based line on which `key` is assigned in `table` (None: the top level), else the
/// table's header, else 1.
fn key_line(text: &str, table: Option<&str>, key: &str) -> usize {
    let mut current: Option<String> = None;
    for (i, l) in text.lines().enumerate() {
        if let Some(name) = header_name(l) {
            current = Some(name);
            continue;
        }
        let assigns = l
            .trim_start()
            .strip_prefix(key)
            .is_some_and(|rest| rest.trim_start().starts_with('='));
        if assigns && current.as_deref() == table {
            return i + 1;
        }
    }
    table.map_or(1, |t| header_line(text, t))
}

/// Reads and validates `poses.csv` (files are not checked here).
pub fn read_poses(path: &Path) -> Result<Vec<Frame>, DataError> {
    let text = read_text(path)?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut record = csv::StringRecord::new();
    let header_text = format!(
        "{} (optionally followed by ,{DEPTH_COLUMN})",
        COLUMNS.join(",")
    );

    let read_next = |reader: &mut csv::Reader<&[u8]>,
                     record: &mut csv::StringRecord|
     -> Result<Option<usize>, DataError> {
        match reader.read_record(record) {
            Ok(false) => Ok(None),
            Ok(true) => Ok(Some(record.position().map_or(1, |p| record_line(text, p)))),
            Err(e) => {
                let line = e.position().map_or(1, |p| record_line(text, p));
                Err(DataError::line(path, line, format!("not valid CSV: {e}")))
            }
        }
    };

    match read_next(&mut reader, &mut record)? {
        Some(1) => {}
        found => {
            let what = if found.is_some() {
                "an empty line"
            } else {
                "an empty file"
            };
            return Err(DataError::line(
                path,
                1,
                format!("expected the header {header_text}, found {what}"),
            ));
        }
    }
    let header: Vec<&str> = record.iter().collect();
    let has_depth = if header == COLUMNS {
        false
    } else if header.len() == COLUMNS.len() + 1
        && header[..COLUMNS.len()] == COLUMNS
        && header[COLUMNS.len()] == DEPTH_COLUMN
    {
        true
    } else {
        return Err(DataError::line(
            path,
            1,
            format!(
                "expected the header {header_text}, found {:?}",
                header.join(",")
            ),
        ));
    };
    let mut names: Vec<&str> = COLUMNS.to_vec();
    if has_depth {
        names.push(DEPTH_COLUMN);
    }

    let mut frames = Vec::new();
    let mut unique = UniqueImages::new();
    while let Some(line) = read_next(&mut reader, &mut record)? {
        let fields: Vec<&str> = record.iter().collect();
        check_column_count(path, line, &fields, &names)?;
        let image = relative_path(path, line, "image", fields[0])?;
        let split = fields[1].to_string();
        if split.is_empty() {
            return Err(DataError::field(path, line, "split", "empty split name"));
        }
        let mut numbers = [0.0; 7];
        for (i, value) in numbers.iter_mut().enumerate() {
            *value = parse_number(path, line, names[2 + i], fields[2 + i])?;
        }
        let [x, y, z, qw, qx, qy, qz] = numbers;
        let [qw, qx, qy, qz] = unit_quaternion(path, line, "qw,qx,qy,qz", [qw, qx, qy, qz])?;
        let depth = match fields.get(COLUMNS.len()) {
            Some(d) if !d.is_empty() => Some(relative_path(path, line, DEPTH_COLUMN, d)?),
            _ => None,
        };
        unique.insert(&image, path, line)?;
        let rotation = UnitQuaternion::new_unchecked(Quaternion::new(qw, qx, qy, qz));
        frames.push(Frame {
            image,
            split,
            pose: Pose::new(Vector3::new(x, y, z), rotation),
            depth,
        });
    }
    if frames.is_empty() {
        return Err(DataError::file(
            path,
            "no frames: the file has a header but no rows",
        ));
    }
    Ok(frames)
}

/// The line a record starts on: csv reports the position before the blank lines it skips.
fn record_line(text: &str, position: &csv::Position) -> usize {
    let start = (position.byte() as usize).min(text.len());
    let skipped = text.as_bytes()[start..]
        .iter()
        .take_while(|b| matches!(b, b'\n' | b'\r'));
    position.line() as usize + skipped.filter(|b| **b == b'\n').count()
}

/// Writes `dataset` as a manifest into `out`: its images and depth maps at the same relative
/// paths (hard-linked when possible, else copied; skipped when `out` is the data set's own
/// root), then `poses.csv` and `camera.toml`.
pub fn write(dataset: &Dataset, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    if !same_folder(&dataset.root, out) {
        for frame in &dataset.frames {
            for relative in std::iter::once(&frame.image).chain(frame.depth.as_ref()) {
                if relative
                    .components()
                    .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
                {
                    bail!(
                        "{} is not a path relative to the data set root",
                        relative.display()
                    );
                }
                let (from, to) = (dataset.root.join(relative), out.join(relative));
                link_or_copy(&from, &to)
                    .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
            }
        }
    }
    write_index(dataset, out)
        .with_context(|| format!("writing the manifest into {}", out.display()))
}

/// Writes only `poses.csv` and `camera.toml` into `out` (each through a temporary file, so
/// that neither is ever seen half-written).
pub fn write_index(dataset: &Dataset, out: &Path) -> io::Result<()> {
    std::fs::create_dir_all(out)?;
    let has_depth = dataset.frames.iter().any(|f| f.depth.is_some());
    let mut csv = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let mut header: Vec<&str> = COLUMNS.to_vec();
    if has_depth {
        header.push(DEPTH_COLUMN);
    }
    csv.write_record(&header).map_err(io::Error::other)?;
    for frame in &dataset.frames {
        let p = frame.pose.position;
        let mut q = frame.pose.wxyz();
        if q[0] < 0.0 {
            q = q.map(|v| -v);
        }
        // `{}` of an f64 is the shortest text that reads back as the same number.
        let mut row = vec![path_text(&frame.image)?, frame.split.clone()];
        row.extend(
            [p.x, p.y, p.z, q[0] + 0.0, q[1], q[2], q[3]]
                .iter()
                .map(|v| format!("{v}")),
        );
        if has_depth {
            row.push(
                frame
                    .depth
                    .as_deref()
                    .map(path_text)
                    .transpose()?
                    .unwrap_or_default(),
            );
        }
        csv.write_record(&row).map_err(io::Error::other)?;
    }
    let poses = csv
        .into_inner()
        .map_err(|e| io::Error::other(e.to_string()))?;
    let mut camera = toml::to_string(&dataset.camera).map_err(io::Error::other)?;
    if !dataset.split_cameras.is_empty() {
        // Top-level keys must come before any table, so the splits follow as their own text.
        #[derive(Serialize)]
        struct Splits<'a> {
            splits: &'a BTreeMap<String, Camera>,
        }
        camera.push('\n');
        camera += &toml::to_string(&Splits {
            splits: &dataset.split_cameras,
        })
        .map_err(io::Error::other)?;
    }
    write_file(&out.join(POSES_FILE), &poses)?;
    write_file(&out.join(CAMERA_FILE), camera.as_bytes())
}

/// A relative path as manifest text: components joined by `/`, UTF-8 only.
fn path_text(path: &Path) -> io::Result<String> {
    let parts: Option<Vec<&str>> = path
        .components()
        .filter(|c| !matches!(c, Component::CurDir))
        .map(|c| c.as_os_str().to_str())
        .collect();
    parts.map(|p| p.join("/")).ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{} is not valid UTF-8", path.display()),
        )
    })
}

fn write_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

fn same_folder(a: &Path, b: &Path) -> bool {
    a == b
        || match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        }
}

/// Hard-links `from` to `to` (creating folders), else copies it. An existing `to` is
/// replaced, unless it already is `from`.
fn link_or_copy(from: &Path, to: &Path) -> io::Result<()> {
    if let Some(parent) = to.parent() {
        std::fs::create_dir_all(parent)?;
    }
    if to.exists() {
        if same_folder(from, to) {
            return Ok(());
        }
        std::fs::remove_file(to)?;
    }
    if std::fs::hard_link(from, to).is_ok() {
        return Ok(());
    }
    std::fs::copy(from, to).map(|_| ())
}
