//! The synthetic atrium, the embedded default scene standing in for seed 001's Atrium: an
//! enclosed courtyard of 39 x 36 x 18 m, open to the sky, with four facades of their own
//! style (plaster, brick, stone, panels in a seeded order), a paved ground with a lawn,
//! gravel, paths, markings and manholes, a roofed colonnade along the east side, a
//! pergola of pillars along the west side, a fountain, a kiosk and street furniture.
//!
//! World axes: x east in [0, 39], y north in [0, 36], z up in [0, 18]. The layout of
//! pillars and objects is fixed (so that `is_free` does not depend on the seed) and keeps
//! clear of the camera paths of `data::generate::atrium`; every texture, the facades'
//! window grids, doors, signs and relief, and the sun depend on the seed.

mod build;
mod day;
mod facades;
mod furniture;
mod ground;
mod layout;
mod people;

use std::ops::Range;

use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;

use super::{Surface, Texture};

pub use build::build;
pub use day::{another_day, light_windows};
pub(crate) use facades::{FacadeSpec, Material, facade};
pub use layout::is_free;
pub use people::pedestrians;

/// Courtyard extent: x in [0, 39], y in [0, 36], z in [0, 18] (metres).
pub const SIZE: [f64; 3] = [39.0, 36.0, 18.0];

/// Textures of pedestrians' torsos, legs and heads: `build` puts them first in
/// `Scene::textures`, in this order.
pub const TORSO_TEXTURES: Range<usize> = 0..16;
pub const LEG_TEXTURES: Range<usize> = 16..24;
pub const HEAD_TEXTURES: Range<usize> = 24..30;

/// Facade relief (window sills, balconies, canopies, blade signs, cornices) stands at most
/// this far out of a facade, and only above `RELIEF_FROM_Z`.
pub const RELIEF_DEPTH: f64 = 1.0;
pub const RELIEF_FROM_Z: f64 = 2.4;

// ---------------------------------------------------------------------------------------
// Geometry helpers

/// Textures of a box's faces: the four sides anticlockwise seen from above, starting with
/// the face whose outward normal is -b (see `cuboid`), then top and bottom. `None` leaves a
/// face out.
#[derive(Debug, Clone, Copy, Default)]
pub struct BoxTextures {
    pub sides: [Option<usize>; 4],
    pub top: Option<usize>,
    pub bottom: Option<usize>,
}

impl BoxTextures {
    /// The same texture on every face (top and bottom included).
    pub fn all(t: usize) -> Self {
        BoxTextures {
            sides: [Some(t); 4],
            top: Some(t),
            bottom: Some(t),
        }
    }
}

/// The faces of the box `o + i a + j b + k h z` (i, j, k in [0, 1]), with a and b
/// horizontal, orthogonal and a x b pointing up. Every face's `u x v` points outwards;
/// side faces have `v` = up (texture row 0 at the bottom), `u` running left to right as
/// seen from outside. Faces in order: -b, +a, +b, -a, top (u = a, v = b), bottom (u = a,
/// v = -b: the same texture orientation as the top, seen from below).
pub fn cuboid(
    o: Vector3<f64>,
    a: Vector3<f64>,
    b: Vector3<f64>,
    h: f64,
    t: &BoxTextures,
    detail: bool,
) -> Vec<Surface> {
    let up = Vector3::new(0.0, 0.0, h);
    let faces = [
        (t.sides[0], o, a, up),
        (t.sides[1], o + a, b, up),
        (t.sides[2], o + a + b, -a, up),
        (t.sides[3], o + b, -b, up),
        (t.top, o + up, a, b),
        (t.bottom, o + b, a, -b),
    ];
    faces
        .into_iter()
        .filter_map(|(tex, origin, u, v)| {
            tex.map(|texture| Surface {
                origin,
                u,
                v,
                texture,
                detail,
            })
        })
        .collect()
}

/// An axis-aligned box from `min` to `max`.
pub fn aabb(min: [f64; 3], max: [f64; 3], t: &BoxTextures, detail: bool) -> Vec<Surface> {
    cuboid(
        Vector3::from(min),
        Vector3::new(max[0] - min[0], 0.0, 0.0),
        Vector3::new(0.0, max[1] - min[1], 0.0),
        max[2] - min[2],
        t,
        detail,
    )
}

/// An upright box centred on (c.x, c.y) standing at height z0, its length `size[0]` along
/// the horizontal direction `yaw` (radians from +x towards +y).
pub fn yawed_box(
    c: Vector2<f64>,
    z0: f64,
    size: [f64; 3],
    yaw: f64,
    t: &BoxTextures,
    detail: bool,
) -> Vec<Surface> {
    let ex = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let ey = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let o = Vector3::new(c.x, c.y, z0) - ex * (0.5 * size[0]) - ey * (0.5 * size[1]);
    cuboid(o, ex * size[0], ey * size[1], size[2], t, detail)
}

/// A texture job: built in parallel, kept in order.
type Job<'a> = Box<dyn Fn() -> Texture + Send + Sync + 'a>;

/// Collects texture jobs; `add` returns the index the texture will have in the scene.
pub(crate) struct Builder<'a> {
    offset: usize,
    jobs: Vec<Job<'a>>,
}

impl<'a> Builder<'a> {
    pub(crate) fn new(offset: usize) -> Self {
        Builder {
            offset,
            jobs: Vec::new(),
        }
    }

    pub(crate) fn add(&mut self, f: impl Fn() -> Texture + Send + Sync + 'a) -> usize {
        self.jobs.push(Box::new(f));
        self.offset + self.jobs.len() - 1
    }

    pub(crate) fn build(self) -> Vec<Texture> {
        self.jobs.into_par_iter().map(|f| f()).collect()
    }
}
