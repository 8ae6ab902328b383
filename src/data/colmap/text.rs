//! The text model: `cameras.txt`, `images.txt` and `points3D.txt` (see the folder's front
//! door for their lines).

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use super::super::DataError;
use super::super::parse::{check_column_count, parse_number, read_text, unit_quaternion};
use super::model::{
    At, IMAGE_COLUMNS, ModelCamera, ModelImage, Point2D, Point3D, params_of, supported_model,
    to_camera,
};
use crate::geometry::Pose;

/// An integer id field of a text file.
fn parse_id<T: std::str::FromStr>(
    file: &Path,
    line: usize,
    field: &str,
    text: &str,
) -> Result<T, DataError> {
    text.parse()
        .map_err(|_| DataError::field(file, line, field, format!("not an id: {text:?}")))
}

/// The lines of a text model file that hold data (comments and blank lines skipped), with
/// their 1-based numbers.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

pub(super) fn read_cameras_txt(path: &Path) -> Result<BTreeMap<u32, ModelCamera>, DataError> {
    let text = read_text(path)?;
    let mut cameras = BTreeMap::new();
    for (n, line) in data_lines(&text) {
        let fields: Vec<&str> = line.split_whitespace().collect();
        let head = ["CAMERA_ID", "MODEL", "WIDTH", "HEIGHT"];
        if fields.len() < head.len() {
            check_column_count(path, n, &fields, &head)?;
        }
        let id: u32 = parse_id(path, n, "CAMERA_ID", fields[0])?;
        let model = supported_model(path, At::Line(n), fields[1])?;
        let width: u64 = parse_id(path, n, "WIDTH", fields[2])?;
        let height: u64 = parse_id(path, n, "HEIGHT", fields[3])?;
        let names = params_of(model).expect("supported");
        let columns: Vec<String> = head
            .iter()
            .map(|s| s.to_string())
            .chain(names.iter().map(|p| format!("PARAMS {p}")))
            .collect();
        let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
        check_column_count(path, n, &fields, &columns)?;
        let params = fields[4..]
            .iter()
            .zip(&columns[4..])
            .map(|(t, name)| parse_number(path, n, name, t))
            .collect::<Result<Vec<f64>, _>>()?;
        let camera = to_camera(path, At::Line(n), model, width, height, &params)?;
        if cameras.insert(id, ModelCamera { model, camera }).is_some() {
            return Err(DataError::field(
                path,
                n,
                "CAMERA_ID",
                format!("camera id {id} is listed twice"),
            ));
        }
    }
    Ok(cameras)
}

pub(super) fn read_images_txt(path: &Path) -> Result<Vec<ModelImage>, DataError> {
    let text = read_text(path)?;
    let lines: Vec<&str> = text.lines().collect();
    let mut images = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let (n, line) = (i + 1, lines[i].trim());
        i += 1;
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        check_column_count(path, n, &fields, &IMAGE_COLUMNS)?;
        let id: u32 = parse_id(path, n, "IMAGE_ID", fields[0])?;
        let mut v = [0.0; 7];
        for (k, value) in v.iter_mut().enumerate() {
            *value = parse_number(path, n, IMAGE_COLUMNS[k + 1], fields[k + 1])?;
        }
        let camera_id: u32 = parse_id(path, n, "CAMERA_ID", fields[8])?;
        let q = unit_quaternion(path, n, "QW,QX,QY,QZ", [v[0], v[1], v[2], v[3]])?;
        // The next line holds the 2D points, empty when there are none.
        let points_line = lines.get(i).copied().unwrap_or("");
        let m = n + 1;
        i += 1;
        let values: Vec<&str> = points_line.split_whitespace().collect();
        if !values.len().is_multiple_of(3) {
            return Err(DataError::field(
                path,
                m,
                "POINTS2D",
                format!(
                    "{} values, expected X Y POINT3D_ID triples (the 2D points of image {id} follow its line)",
                    values.len()
                ),
            ));
        }
        let mut points2d = Vec::with_capacity(values.len() / 3);
        for t in values.chunks(3) {
            let x = parse_number(path, m, "X", t[0])?;
            let y = parse_number(path, m, "Y", t[1])?;
            let id: i64 = parse_id(path, m, "POINT3D_ID", t[2])?;
            let point3d = match id {
                -1 => None,
                id if id >= 0 => Some(id as u64),
                _ => {
                    return Err(DataError::field(
                        path,
                        m,
                        "POINT3D_ID",
                        format!("{id} is no point id (-1 for none)"),
                    ));
                }
            };
            points2d.push(Point2D {
                xy: [x - 0.5, y - 0.5],
                point3d,
            });
        }
        images.push(ModelImage {
            id,
            name: fields[9].to_string(),
            camera_id,
            pose: Pose::from_visuallocalization(q, [v[4], v[5], v[6]]),
            points2d,
            at: At::Line(n),
        });
    }
    Ok(images)
}

pub(super) fn read_points_txt(path: &Path) -> Result<HashMap<u64, (Point3D, At)>, DataError> {
    let text = read_text(path)?;
    let mut points = HashMap::new();
    let head = ["POINT3D_ID", "X", "Y", "Z", "R", "G", "B", "ERROR"];
    for (n, line) in data_lines(&text) {
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() < head.len() {
            check_column_count(path, n, &fields, &head)?;
        }
        let id: u64 = parse_id(path, n, "POINT3D_ID", fields[0])?;
        let mut xyz = [0.0; 3];
        for (k, v) in xyz.iter_mut().enumerate() {
            *v = parse_number(path, n, head[k + 1], fields[k + 1])?;
        }
        let track_fields = &fields[head.len()..];
        if !track_fields.len().is_multiple_of(2) {
            return Err(DataError::field(
                path,
                n,
                "TRACK",
                format!(
                    "{} values, expected IMAGE_ID POINT2D_IDX pairs",
                    track_fields.len()
                ),
            ));
        }
        let track = track_fields
            .chunks(2)
            .map(|p| {
                Ok((
                    parse_id(path, n, "TRACK IMAGE_ID", p[0])?,
                    parse_id(path, n, "TRACK POINT2D_IDX", p[1])?,
                ))
            })
            .collect::<Result<Vec<(u32, u32)>, DataError>>()?;
        if points
            .insert(id, (Point3D { xyz, track }, At::Line(n)))
            .is_some()
        {
            return Err(DataError::field(
                path,
                n,
                "POINT3D_ID",
                format!("point id {id} is listed twice"),
            ));
        }
    }
    Ok(points)
}
