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

use std::ops::Range;
use std::sync::OnceLock;

use nalgebra::{Vector2, Vector3};
use rand::Rng;
use rayon::prelude::*;

use super::texture::{
    self as tx, Ashlar, Bricks, Canvas, Glyphs, Rgb, lerp, pick, scale, srgb, vary,
};
use super::{Scene, Surface, Texture};
use crate::geometry::Pose;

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

// ---------------------------------------------------------------------------------------
// The fixed layout

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    WestPillar,
    WestBeam,
    EastPillar,
    Roof,
    Basin,
    Plinth,
    Sculpture,
    Kiosk,
    /// Some(true): a backrest on the south edge, Some(false): on the north edge.
    Bench {
        back_south: Option<bool>,
    },
    Planter,
    Lamp,
    Bin,
    Board,
    Bollard,
}

/// A fixed piece of the layout with the box that `is_free` keeps cameras out of.
#[derive(Debug, Clone, Copy)]
struct Item {
    kind: Kind,
    min: [f64; 3],
    max: [f64; 3],
}

const WEST_PILLARS_Y: [f64; 6] = [6.0, 11.0, 16.0, 21.0, 26.0, 31.0];
const FOUNTAIN: [f64; 2] = [17.0, 17.5];
const KIOSK: [f64; 6] = [20.3, 32.6, 0.0, 23.5, 35.2, 2.8];
const LAWN: [f64; 4] = [3.4, 11.5, 9.2, 23.5];
const GRAVEL: [f64; 4] = [29.8, 7.5, 33.3, 15.0];
const ROOF_X: f64 = 33.8;
const PLAZA_RADIUS: f64 = 6.2;

fn layout() -> &'static [Item] {
    static LAYOUT: OnceLock<Vec<Item>> = OnceLock::new();
    LAYOUT.get_or_init(|| {
        let mut v = Vec::new();
        let mut add = |kind, min: [f64; 3], max: [f64; 3]| v.push(Item { kind, min, max });
        for y in WEST_PILLARS_Y {
            add(
                Kind::WestPillar,
                [2.35, y - 0.25, 0.0],
                [2.85, y + 0.25, 4.2],
            );
        }
        add(Kind::WestBeam, [2.35, 5.75, 4.2], [2.85, 31.25, 4.6]);
        for i in 0..9 {
            let y = 3.0 + i as f64 * 3.75;
            add(Kind::EastPillar, [33.9, y - 0.3, 0.0], [34.5, y + 0.3, 4.4]);
        }
        add(Kind::Roof, [ROOF_X, 0.0, 4.4], [39.0, 36.0, 5.0]);
        let [fx, fy] = FOUNTAIN;
        add(
            Kind::Basin,
            [fx - 2.0, fy - 2.0, 0.0],
            [fx + 2.0, fy + 2.0, 0.5],
        );
        add(
            Kind::Plinth,
            [fx - 0.35, fy - 0.35, 0.5],
            [fx + 0.35, fy + 0.35, 1.9],
        );
        add(
            Kind::Sculpture,
            [fx - 0.45, fy - 0.45, 1.9],
            [fx + 0.45, fy + 0.45, 2.8],
        );
        // The kiosk with its overhanging roof.
        add(
            Kind::Kiosk,
            [KIOSK[0] - 0.3, KIOSK[1] - 0.3, 0.0],
            [KIOSK[3] + 0.3, KIOSK[4] + 0.3, KIOSK[5] + 0.25],
        );
        for (x, y, south) in [
            (8.0, 1.3, true),
            (16.0, 1.3, true),
            (24.0, 1.3, true),
            (10.0, 34.6, false),
            (28.0, 34.6, false),
        ] {
            add(
                Kind::Bench {
                    back_south: Some(south),
                },
                [x - 0.9, y - 0.3, 0.0],
                [x + 0.9, y + 0.3, 0.9],
            );
        }
        for (x, y) in [(17.0, 12.9), (17.0, 22.1)] {
            add(
                Kind::Bench { back_south: None },
                [x - 0.9, y - 0.25, 0.0],
                [x + 0.9, y + 0.25, 0.45],
            );
        }
        for (x, y) in [
            (12.0, 1.3),
            (20.0, 1.3),
            (28.0, 1.3),
            (15.5, 34.3),
            (31.5, 34.3),
            (5.0, 34.3),
        ] {
            add(
                Kind::Planter,
                [x - 0.55, y - 0.55, 0.0],
                [x + 0.55, y + 0.55, 0.7],
            );
        }
        for (x, y) in [
            (14.0, 13.0),
            (20.0, 13.0),
            (14.0, 22.0),
            (19.6, 22.0),
            (31.5, 6.0),
            (31.5, 29.0),
            (4.5, 3.0),
        ] {
            add(
                Kind::Lamp,
                [x - 0.25, y - 0.25, 0.0],
                [x + 0.25, y + 0.25, 4.3],
            );
        }
        for (x, y) in [(5.0, 4.5), (31.0, 31.5), (13.6, 17.5), (26.0, 33.0)] {
            add(
                Kind::Bin,
                [x - 0.25, y - 0.25, 0.0],
                [x + 0.25, y + 0.25, 0.95],
            );
        }
        add(Kind::Board, [31.0, 16.0, 0.0], [31.15, 17.8, 2.3]);
        for x in [16.0, 17.3, 18.6] {
            add(Kind::Bollard, [x - 0.1, 32.6, 0.0], [x + 0.1, 32.8, 0.9]);
        }
        v
    })
}

/// Where cameras may stand: true when `p` is inside the courtyard (0 < z < 18), at least
/// `margin` from every facade and outside every pillar, beam, roof and object box grown by
/// `margin` (at ground level: outside their footprints). Facade relief (sills, balconies,
/// canopies, signs) stands out at most `RELIEF_DEPTH` above `RELIEF_FROM_Z`, so from that
/// height (less the margin) up a point must be `RELIEF_DEPTH + margin` from the facades.
/// The layout is fixed, so this holds for every seed.
pub fn is_free(p: &Vector3<f64>, margin: f64) -> bool {
    if !(p.z > 0.0 && p.z < SIZE[2]) {
        return false;
    }
    let wall = if p.z >= RELIEF_FROM_Z - margin {
        RELIEF_DEPTH + margin
    } else {
        margin
    };
    if p.x < wall || p.x > SIZE[0] - wall || p.y < wall || p.y > SIZE[1] - wall {
        return false;
    }
    !layout()
        .iter()
        .any(|it| (0..3).all(|k| p[k] > it.min[k] - margin && p[k] < it.max[k] + margin))
}

// ---------------------------------------------------------------------------------------
// Facades

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Material {
    Plaster,
    Brick,
    Stone,
    Panels,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mullion {
    Cross,
    Sash,
    Single,
    Tilt,
}

#[derive(Debug, Clone)]
struct Style {
    material: Material,
    wall: Rgb,
    trim: Rgb,
    frame: Rgb,
    shutter: Rgb,
    plinth: Rgb,
    mullion: Mullion,
    shutters: bool,
    surrounds: bool,
    arches: bool,
    balconies: bool,
}

/// What a facade generator needs.
pub(crate) struct FacadeSpec {
    pub width: f64,
    pub height: f64,
    pub tex_w: usize,
    pub tex_h: usize,
    pub material: Material,
    pub seed: u64,
    /// Where the main door should be (metres from the facade's left edge).
    pub door_at: Option<f64>,
    /// Floors above the ground floor (None: the style decides).
    pub floors: Option<usize>,
}

/// Relief to build as geometry, in facade coordinates (x from the left edge, y up).
#[derive(Debug, Clone, Default)]
pub(crate) struct FacadeRelief {
    /// Window sills: x0, x1, top y.
    pub sills: Vec<(f64, f64, f64)>,
    /// Balconies: x0, x1, floor y, depth.
    pub balconies: Vec<(f64, f64, f64, f64)>,
    /// Canopies over doors: x0, x1, y.
    pub canopies: Vec<(f64, f64, f64)>,
    /// Blade signs: x, bottom y.
    pub blades: Vec<(f64, f64)>,
    /// Cornice: bottom y, height.
    pub cornice: (f64, f64),
    pub wall: Rgb,
    pub trim: Rgb,
    pub frame: Rgb,
}

const PLASTERS: [u32; 8] = [
    0xd8b27a, 0xd9a08b, 0xe6dcc2, 0xe5cf86, 0xb9c4c9, 0xc47a5a, 0xe9e4da, 0xa9b89a,
];
const BRICKS: [u32; 5] = [0x9b4a35, 0x7a3b2b, 0xc2a06a, 0xb0603e, 0x8a5a48];
const STONES: [u32; 5] = [0xc8a97e, 0xbdb7aa, 0xa8705a, 0x9a9890, 0xd6c7a4];
const PANELS: [u32; 6] = [0x9fa3a3, 0x55595d, 0xb36a4c, 0xd8d8d2, 0x5f7f7a, 0x8c7a66];
const FRAMES: [u32; 8] = [
    0xf2f2ee, 0x35383a, 0x5b3a22, 0x2f5a3e, 0x6a2424, 0x2e4a6e, 0xe8dcc0, 0x8a8f92,
];
const SHUTTERS: [u32; 7] = [
    0x3d6b4a, 0x2f5577, 0x6e4a2c, 0x8b8f88, 0x9a3b2c, 0x5e7c8c, 0xc9b48a,
];
const FABRICS: [u32; 12] = [
    0xf0ece0, 0xe8dcc0, 0xb23a3a, 0x3a5a9a, 0x4c7a4c, 0xd9b44a, 0x7a4a7a, 0xe0a0a0, 0x9aa0a8,
    0x704030, 0xf2f2f2, 0x20a0a0,
];

fn style(material: Material, r: &mut impl Rng) -> Style {
    let frame = tx::vpick(r, &FRAMES, 0.08);
    let shutter = tx::vpick(r, &SHUTTERS, 0.1);
    let mullion = pick(
        r,
        &[
            Mullion::Cross,
            Mullion::Sash,
            Mullion::Single,
            Mullion::Tilt,
        ],
    );
    match material {
        Material::Plaster => {
            let wall = tx::vpick(r, &PLASTERS, 0.06);
            Style {
                material,
                wall,
                trim: lerp(wall, srgb(0xf4f0e6), 0.65),
                frame,
                shutter,
                plinth: vary(r, srgb(0x8d877c), 0.1),
                mullion,
                shutters: r.gen_bool(0.6),
                surrounds: true,
                arches: r.gen_bool(0.5),
                balconies: r.gen_bool(0.6),
            }
        }
        Material::Brick => Style {
            material,
            wall: tx::vpick(r, &BRICKS, 0.06),
            trim: vary(r, srgb(0xd9d1bd), 0.06),
            frame,
            shutter,
            plinth: vary(r, srgb(0x77736b), 0.1),
            mullion: if r.gen_bool(0.5) {
                Mullion::Sash
            } else {
                mullion
            },
            shutters: false,
            surrounds: true,
            arches: r.gen_bool(0.65),
            balconies: r.gen_bool(0.35),
        },
        Material::Stone => {
            let wall = tx::vpick(r, &STONES, 0.06);
            Style {
                material,
                wall,
                trim: lerp(wall, srgb(0xefe9dc), 0.3),
                frame: tx::vpick(r, &[0x2f5a3e, 0x5b3a22, 0x222222, 0xf2f2ee], 0.08),
                shutter,
                plinth: scale(wall, 0.7),
                mullion: if r.gen_bool(0.6) {
                    Mullion::Sash
                } else {
                    Mullion::Cross
                },
                shutters: r.gen_bool(0.25),
                surrounds: true,
                arches: r.gen_bool(0.8),
                balconies: r.gen_bool(0.6),
            }
        }
        Material::Panels => Style {
            material,
            wall: tx::vpick(r, &PANELS, 0.05),
            trim: vary(r, srgb(0x9a9ea2), 0.1),
            frame: tx::vpick(r, &[0x35383a, 0x8a8f92, 0xd0d0cc, 0x202020], 0.05),
            shutter,
            plinth: vary(r, srgb(0x5a5c5e), 0.1),
            mullion: if r.gen_bool(0.5) {
                Mullion::Single
            } else {
                Mullion::Tilt
            },
            shutters: false,
            surrounds: false,
            arches: false,
            balconies: r.gen_bool(0.45),
        },
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Glass {
    Reflect,
    Curtains,
    Blinds,
    Dark,
    Roller,
}

struct Painter<'a, R: Rng> {
    c: Canvas,
    r: R,
    g: &'a Glyphs,
    st: Style,
    seed: u64,
    /// Ground-floor rectangles taken by openings and signs: x0, y0, x1, y1.
    taken: Vec<[f64; 4]>,
}

fn overlaps(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

impl<R: Rng> Painter<'_, R> {
    fn free(&self, rect: &[f64; 4]) -> bool {
        !self.taken.iter().any(|t| overlaps(t, rect))
    }

    /// The base material over the whole canvas.
    fn base(&mut self, floors: &[f64], bays: &[f64]) {
        let seed = self.seed;
        let st = self.st.clone();
        match st.material {
            Material::Plaster => self.c.shade(|x, y| tx::plaster(seed, x, y, st.wall)),
            Material::Brick => {
                let b = Bricks {
                    length: self.r.gen_range(0.22..0.26),
                    course: self.r.gen_range(0.075..0.09),
                    joint: 0.012,
                    brick: st.wall,
                    mortar: tx::vpick(&mut self.r, &[0xbdb5a6, 0x8e877a, 0xd6d0c4], 0.05),
                    dark: self.r.gen_range(0.02..0.1),
                };
                let texel = self.c.texel();
                self.c.shade(|x, y| {
                    let c = tx::brick(seed, x, y, &b, texel);
                    scale(
                        c,
                        1.0 + 0.12 * (tx::fbm(seed ^ 77, x * 0.15, y * 0.15, 3) - 0.5),
                    )
                });
            }
            Material::Stone => {
                let (w, h) = (self.c.width_m(), self.c.height_m());
                let ash = Ashlar::new(
                    &mut self.r,
                    w,
                    h,
                    (0.32, 0.55),
                    (0.5, 1.3),
                    st.wall,
                    scale(st.wall, 0.6),
                );
                let texel = self.c.texel();
                self.c.shade(|x, y| ash.at(seed, x, y, texel));
            }
            Material::Panels => {
                // Panels two per bay and two per floor, each with its own tint.
                let fl = floors.to_vec();
                let bx = bays.to_vec();
                let joint_c = scale(st.wall, 0.45);
                let texel = self.c.texel();
                self.c.shade(|x, y| {
                    let fi = fl.partition_point(|&f| f <= y);
                    let (f0, f1) = (
                        if fi == 0 { 0.0 } else { fl[fi - 1] },
                        *fl.get(fi).unwrap_or(&18.0),
                    );
                    let bi = bx.partition_point(|&b| b <= x);
                    let (b0, b1) = (
                        if bi == 0 { 0.0 } else { bx[bi - 1] },
                        *bx.get(bi).unwrap_or(&(bx.last().unwrap() + 1.0)),
                    );
                    let (pw, ph) = ((b1 - b0) * 0.5, (f1 - f0) * 0.5);
                    let (px, py) = ((x - b0) / pw.max(0.1), (y - f0) / ph.max(0.1));
                    let (ix, iy) = (px.floor(), py.floor());
                    let (fx, fy) = ((px - ix) * pw, (py - iy) * ph);
                    let sd = tx::band_sd(fx, 0.014, pw).min(tx::band_sd(fy, 0.014, ph));
                    if sd < -texel {
                        return joint_c;
                    }
                    let h = tx::hash2(seed, bi as i64 * 2 + ix as i64, fi as i64 * 2 + iy as i64);
                    let k = 0.9 + 0.2 * ((h & 0xFFFF) as f32 / 65536.0);
                    let mut c = scale(tx::concrete(seed, x, y, st.wall), k);
                    // Fixings near the corners.
                    let (dx, dy) = (fx.min(pw - fx), fy.min(ph - fy));
                    if (dx - 0.06).abs() < 0.012 && (dy - 0.06).abs() < 0.012 {
                        c = scale(c, 0.5);
                    }
                    tx::joint(c, joint_c, sd, texel)
                });
            }
        }
    }

    fn band(&mut self, y0: f64, y1: f64, colour: Rgb, bevel: bool) {
        let w = self.c.width_m();
        let seed = self.seed ^ 0xb4;
        self.c
            .region(0.0, y0, w, y1, |x, y, _| tx::plaster(seed, x, y, colour));
        if bevel {
            let e = ((y1 - y0) * 0.25).min(0.05);
            self.c.bevel(-1.0, y0, w + 1.0, y1, e, true);
            // Shadow under the projecting band.
            self.c.region(0.0, y0 - 0.12, w, y0, |_, y, o| {
                scale(o, 0.7 + 0.3 * ((y0 - y) / 0.12) as f32)
            });
        }
    }

    fn glass(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, state: Glass) {
        let r = &mut self.r;
        let seed: u64 = r.r#gen();
        let (w, h) = (x1 - x0, y1 - y0);
        let sky_lo = srgb(0xdfe5ea);
        let sky_hi = vary(r, srgb(0x9ab8d8), 0.1);
        let interior = vary(r, srgb(0x1e1a16), 0.3);
        let reflect_building = tx::vpick(r, &PLASTERS, 0.15);
        let skyline = y0 + h * r.gen_range(0.25..0.95);
        let tilt: f64 = r.gen_range(-0.6..0.6);
        let hl_pos: f64 = r.gen_range(0.0..1.0);
        let wx: f64 = r.gen_range(0.3..0.6);
        let reflection = move |x: f64, y: f64| -> Rgb {
            let t = ((y - y0) / h) as f32;
            let sl =
                skyline + 0.3 * ((tx::value(seed, x * 1.5, 0.0) * 4.0).floor() as f64 / 4.0 - 0.5);
            let base = if y < sl {
                let (fx, fy) = (((x + 7.0 * tilt) / wx).fract(), ((y + 3.0) / 0.55).fract());
                let win = if fx > 0.35 && fy > 0.3 { 0.35 } else { 1.0 };
                scale(reflect_building, 0.8 * win)
            } else {
                let cloud = tx::fbm(seed ^ 3, x * 0.8, y * 1.6, 3);
                lerp(
                    lerp(sky_lo, sky_hi, t),
                    [0.95, 0.95, 0.95],
                    ((cloud - 0.5) * 2.0).clamp(0.0, 1.0),
                )
            };
            let d = (((x - x0) / w + (y - y0) / h * tilt) - hl_pos).abs();
            let highlight = if d < 0.08 {
                0.35 * (1.0 - (d / 0.08) as f32)
            } else {
                0.0
            };
            lerp(lerp(interior, base, 0.55), [1.0, 1.0, 1.0], highlight)
        };
        let sheen = move |x: f64, y: f64, o: Rgb| -> Rgb { lerp(o, reflection(x, y), 0.2) };
        match state {
            Glass::Reflect => self.c.region(x0, y0, x1, y1, |x, y, _| reflection(x, y)),
            Glass::Curtains => {
                let cc = tx::vpick(r, &FABRICS, 0.12);
                let (a, b) = if r.gen_bool(0.2) {
                    (0.5, 0.5)
                } else {
                    (r.gen_range(0.1..0.45), r.gen_range(0.1..0.45))
                };
                let fold = r.gen_range(0.06..0.12);
                let net = r.gen_bool(0.45);
                let stripes = r.gen_bool(0.2);
                let c2 = tx::vpick(r, &FABRICS, 0.1);
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    let lx = (x - x0) / w;
                    let o = if lx < a || lx > 1.0 - b {
                        let n = tx::value(seed ^ 5, x * 6.0, y * 2.0) as f64;
                        let f = (0.72
                            + 0.28 * ((x - x0) / fold * std::f64::consts::TAU + 2.0 * n).cos())
                            as f32;
                        let col = if stripes && (((y - y0) / 0.12).floor() as i64) & 1 == 0 {
                            c2
                        } else {
                            cc
                        };
                        scale(col, f)
                    } else if net {
                        let weave = 0.9 + 0.1 * ((x * 150.0).sin() * (y * 150.0).sin()) as f32;
                        scale(lerp(interior, srgb(0xe8e4dc), 0.55), weave)
                    } else {
                        scale(interior, 0.7 + 0.6 * tx::fbm(seed, x * 3.0, y * 3.0, 2))
                    };
                    sheen(x, y, o)
                });
            }
            Glass::Blinds => {
                let bc = tx::vpick(r, &[0xf0f0ea, 0xd9ccb0, 0xb8bcc0, 0x9a7048, 0x6a7078], 0.06);
                let slat = r.gen_range(0.05..0.075);
                let lowered = r.gen_range(0.25..1.0);
                let y_end = y1 - lowered * h;
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    let o = if y > y_end {
                        let t = (((y1 - y) / slat).fract()) as f32;
                        if y - y_end < 0.03 {
                            scale(bc, 0.55)
                        } else {
                            scale(bc, 0.62 + 0.45 * t)
                        }
                    } else {
                        scale(interior, 0.8 + 0.4 * tx::fbm(seed, x * 3.0, y * 3.0, 2))
                    };
                    sheen(x, y, o)
                });
            }
            Glass::Dark => {
                let lamp = r.gen_bool(0.3).then(|| {
                    (
                        x0 + r.gen_range(0.2..0.8) * w,
                        y0 + r.gen_range(0.5..0.9) * h,
                    )
                });
                let warm = vary(r, srgb(0xffd890), 0.1);
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    let mut o = scale(interior, 0.6 + 0.8 * tx::fbm(seed, x * 2.0, y * 2.0, 3));
                    if let Some((lx, ly)) = lamp {
                        let d = ((x - lx).powi(2) + (y - ly).powi(2)).sqrt();
                        o = lerp(o, warm, (1.0 - d / (0.35 * w)).clamp(0.0, 1.0) as f32 * 0.8);
                    }
                    sheen(x, y, o)
                });
                if r.gen_bool(0.35) {
                    // A picture or a shelf inside.
                    let (px, py) = (
                        x0 + r.gen_range(0.1..0.5) * w,
                        y0 + r.gen_range(0.3..0.6) * h,
                    );
                    let c = scale(tx::bright(r), 0.25);
                    self.c.fill(px, py, px + 0.3 * w, py + 0.25 * h, c);
                }
                if r.gen_bool(0.25) {
                    for _ in 0..r.gen_range(3..8) {
                        let (px, py) = (
                            x0 + r.gen_range(0.1..0.9) * w,
                            y0 + r.gen_range(0.0..0.2) * h,
                        );
                        let c = scale(tx::hsv(0.3, 0.6, 0.5), r.gen_range(0.5..1.0));
                        self.c.ellipse(px, py, 0.08, 0.1, c, 1.0);
                    }
                }
            }
            Glass::Roller => {
                let sc = tx::vpick(r, &[0xd8d8d0, 0xa8aaa8, 0x8a8070, 0xe8e0c8], 0.06);
                let lowered = r.gen_range(0.3..1.0);
                let y_end = y1 - lowered * h;
                self.c.region(x0, y0, x1, y1, |x, y, _| {
                    if y > y_end {
                        let t = (((y1 - y) / 0.045).fract()) as f32;
                        scale(sc, 0.7 + 0.35 * t) // slats
                    } else {
                        reflection(x, y)
                    }
                });
            }
        }
    }

    /// Mullions and the frame.
    fn frame(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, kind: Mullion, colour: Rgb) {
        let f = 0.055;
        let bar = 0.04;
        let (w, h) = (x1 - x0, y1 - y0);
        let mut bars: Vec<[f64; 4]> = Vec::new();
        match kind {
            Mullion::Cross => {
                bars.push([x0 + 0.5 * w - bar / 2.0, y0, x0 + 0.5 * w + bar / 2.0, y1]);
                bars.push([x0, y0 + 0.7 * h - bar / 2.0, x1, y0 + 0.7 * h + bar / 2.0]);
            }
            Mullion::Sash => {
                bars.push([x0 + 0.5 * w - bar / 2.0, y0, x0 + 0.5 * w + bar / 2.0, y1]);
                for k in [1.0 / 3.0, 0.5, 2.0 / 3.0] {
                    let t = if k == 0.5 { bar * 1.5 } else { bar * 0.7 };
                    bars.push([x0, y0 + k * h - t / 2.0, x1, y0 + k * h + t / 2.0]);
                }
            }
            Mullion::Single => {}
            Mullion::Tilt => {
                bars.push([
                    x0 + 0.5 * w - bar / 2.0,
                    y0,
                    x0 + 0.5 * w + bar / 2.0,
                    y0 + 0.78 * h,
                ]);
                bars.push([x0, y0 + 0.78 * h - bar / 2.0, x1, y0 + 0.78 * h + bar / 2.0]);
            }
        }
        for b in bars {
            self.c.fill(b[0], b[1], b[2], b[3], colour);
        }
        self.c.fill(x0, y0, x1, y0 + f, colour);
        self.c.fill(x0, y1 - f, x1, y1, colour);
        self.c.fill(x0, y0, x0 + f, y1, colour);
        self.c.fill(x1 - f, y0, x1, y1, colour);
        self.c.bevel(x0, y0, x1, y1, 0.015, true);
    }

    /// One window with its surround, glass, frame, shutters and sill band.
    #[allow(clippy::too_many_arguments)]
    fn window(
        &mut self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        floor: usize,
        relief: &mut FacadeRelief,
        french: bool,
    ) {
        let st = self.st.clone();
        let w = x1 - x0;
        let r = &mut self.r;
        // Surround.
        if st.surrounds {
            match st.material {
                Material::Brick => {
                    // A lintel: mostly a soldier course, some segmental arches or stone.
                    let lintel = vary(r, st.wall, 0.08);
                    let seed = self.seed ^ 0x11;
                    match r.gen_range(0..10) {
                        0..=6 => self.c.region(x0 - 0.1, y1, x1 + 0.1, y1 + 0.23, |x, y, _| {
                            let j = ((x / 0.08).fract() < 0.15) || (y - y1) < 0.012;
                            if j {
                                srgb(0xb0a898)
                            } else {
                                scale(lintel, 0.85 + 0.3 * tx::unit(seed, (x / 0.08) as i64, 0))
                            }
                        }),
                        7 | 8 => {
                            let (cx, rad) = (0.5 * (x0 + x1), 0.5 * w + 0.12);
                            let cy = y1 - 1.2 * rad;
                            self.c
                                .region(x0 - 0.12, y1 - 0.05, x1 + 0.12, y1 + 0.35, |x, y, o| {
                                    let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
                                    if d > 1.2 * rad + 0.02 && d < 1.2 * rad + 0.24 && y > y1 - 0.04
                                    {
                                        let a = (y - cy).atan2(x - cx) * 1.2 * rad / 0.08;
                                        if a.fract() < 0.15 {
                                            srgb(0xb0a898)
                                        } else {
                                            scale(lintel, 0.8 + 0.3 * tx::unit(seed, a as i64, 1))
                                        }
                                    } else {
                                        o
                                    }
                                });
                        }
                        _ => {
                            let trim = st.trim;
                            self.c
                                .region(x0 - 0.12, y1, x1 + 0.12, y1 + 0.2, |x, y, _| {
                                    tx::plaster(seed, x, y, trim)
                                });
                            self.c.bevel(x0 - 0.12, y1, x1 + 0.12, y1 + 0.2, 0.02, true);
                        }
                    }
                }
                _ => {
                    let b = if st.material == Material::Stone {
                        0.16
                    } else {
                        0.11
                    };
                    let trim = st.trim;
                    let seed = self.seed ^ 0x12;
                    let trim = if r.gen_bool(0.15) {
                        vary(r, trim, 0.12)
                    } else {
                        trim
                    };
                    self.c.region(x0 - b, y0 - 0.02, x1 + b, y1 + b, |x, y, _| {
                        tx::plaster(seed, x, y, trim)
                    });
                    self.c.bevel(x0 - b, y0 - 0.02, x1 + b, y1 + b, 0.025, true);
                    if r.gen_bool(0.3) {
                        // A keystone.
                        let cx = 0.5 * (x0 + x1);
                        self.c.fill(
                            cx - 0.09,
                            y1 - 0.02,
                            cx + 0.09,
                            y1 + b + 0.06,
                            scale(trim, 1.08),
                        );
                        self.c
                            .bevel(cx - 0.09, y1 - 0.02, cx + 0.09, y1 + b + 0.06, 0.02, true);
                    }
                    if floor == 1 || (floor == 2 && r.gen_bool(0.5)) {
                        // A cornice head over the window, sometimes a pediment.
                        let top = y1 + b;
                        self.c.fill(
                            x0 - b - 0.08,
                            top,
                            x1 + b + 0.08,
                            top + 0.14,
                            scale(trim, 1.05),
                        );
                        self.c
                            .bevel(x0 - b - 0.08, top, x1 + b + 0.08, top + 0.14, 0.03, true);
                        if st.material == Material::Stone && floor == 1 {
                            let (cx, hw) = (0.5 * (x0 + x1), 0.5 * w + b + 0.08);
                            let peak = 0.35;
                            self.c.region(
                                cx - hw,
                                top + 0.14,
                                cx + hw,
                                top + 0.14 + peak,
                                |x, y, o| {
                                    if (y - top - 0.14) < peak * (1.0 - (x - cx).abs() / hw) {
                                        scale(trim, 0.95)
                                    } else {
                                        o
                                    }
                                },
                            );
                        }
                    }
                }
            }
        }
        // Reveal (the shadowed depth of the opening).
        self.c.fill(x0, y0, x1, y1, scale(st.wall, 0.35));
        let (gx0, gy0, gx1, gy1) = (x0 + 0.05, y0 + 0.03, x1 - 0.03, y1 - 0.06);
        let state = if st.material == Material::Panels {
            pick(
                r,
                &[
                    Glass::Reflect,
                    Glass::Reflect,
                    Glass::Blinds,
                    Glass::Blinds,
                    Glass::Dark,
                    Glass::Roller,
                    Glass::Curtains,
                ],
            )
        } else {
            pick(
                r,
                &[
                    Glass::Reflect,
                    Glass::Reflect,
                    Glass::Curtains,
                    Glass::Curtains,
                    Glass::Blinds,
                    Glass::Dark,
                    Glass::Dark,
                    Glass::Roller,
                ],
            )
        };
        let state = if st.shutters && state == Glass::Roller {
            Glass::Curtains
        } else {
            state
        };
        self.glass(gx0, gy0, gx1, gy1, state);
        // Some windows were replaced: another frame colour, another division.
        let frame = if self.r.gen_bool(0.2) {
            tx::vpick(&mut self.r, &FRAMES, 0.05)
        } else {
            vary(&mut self.r, st.frame, 0.04)
        };
        let mullion = if french {
            Mullion::Cross
        } else if self.r.gen_bool(0.25) {
            pick(
                &mut self.r,
                &[
                    Mullion::Cross,
                    Mullion::Sash,
                    Mullion::Single,
                    Mullion::Tilt,
                ],
            )
        } else {
            st.mullion
        };
        self.frame(gx0, gy0, gx1, gy1, mullion, frame);
        let r = &mut self.r;
        if r.gen_bool(0.12) {
            // An open casement: a dark gap and the leaf seen edge-on.
            let gw = gx1 - gx0;
            let left = r.gen_bool(0.5);
            let (a, b) = if left {
                (gx0 + 0.05, gx0 + 0.5 * gw)
            } else {
                (gx0 + 0.5 * gw, gx1 - 0.05)
            };
            let dark = scale(st.wall, 0.12);
            self.c.fill(a, gy0 + 0.06, b, gy1 - 0.06, dark);
            let leaf = if left {
                (a, a + 0.12 * gw)
            } else {
                (b - 0.12 * gw, b)
            };
            self.c
                .fill(leaf.0, gy0 + 0.03, leaf.1, gy1 - 0.03, scale(frame, 0.85));
            let seed: u64 = r.r#gen();
            self.c.region(
                leaf.0 + 0.02,
                gy0 + 0.08,
                leaf.1 - 0.02,
                gy1 - 0.08,
                |x, y, _| {
                    scale(
                        srgb(0x8a9aaa),
                        0.7 + 0.4 * tx::value(seed, x * 9.0, y * 3.0),
                    )
                },
            );
        }
        // Shutters.
        if st.shutters && r.gen_bool(0.8) {
            let sc = if r.gen_bool(0.1) {
                tx::vpick(r, &SHUTTERS, 0.1)
            } else {
                vary(r, st.shutter, 0.04)
            };
            let closed = r.gen_range(0..10);
            let sw = 0.5 * w;
            let seed = self.seed ^ 0x13;
            let leaf = |c: &mut Canvas, a: f64, b: f64| {
                c.region(a, y0, b, y1, |x, y, _| {
                    let t = ((y / 0.06).fract()) as f32;
                    let e = (x - a).min(b - x).min(y - y0).min(y1 - y) < 0.04;
                    let k = if e { 0.85 } else { 0.7 + 0.4 * t };
                    scale(sc, k * (0.9 + 0.2 * tx::value(seed, x * 30.0, y * 2.0)))
                });
            };
            match closed {
                0 => leaf(&mut self.c, x0, x0 + sw),
                1 => leaf(&mut self.c, x0 + sw, x1),
                2 => {
                    leaf(&mut self.c, x0, x0 + sw);
                    leaf(&mut self.c, x0 + sw, x1);
                }
                _ => {}
            }
            if closed != 0 && closed != 2 {
                leaf(&mut self.c, x0 - sw - 0.02, x0 - 0.02);
            }
            if closed != 1 && closed != 2 {
                leaf(&mut self.c, x1 + 0.02, x1 + sw + 0.02);
            }
        }
        let r = &mut self.r;
        // Sill band in the texture (the sill itself is relief geometry).
        if !french {
            let sill = if st.material == Material::Panels {
                scale(st.frame, 0.9)
            } else {
                st.trim
            };
            self.c
                .fill(x0 - 0.06, y0 - 0.07, x1 + 0.06, y0, scale(sill, 0.9));
            relief.sills.push((x0 - 0.06, x1 + 0.06, y0));
            tx::streaks(
                &mut self.c,
                r.r#gen(),
                x0,
                x1,
                y0 - 0.07,
                r.gen_range(0.4..1.6),
                r.gen_range(0.1..0.35),
            );
            if r.gen_bool(0.1) {
                // A flower box.
                let seed: u64 = r.r#gen();
                self.c.region(x0, y0, x1, y0 + 0.22, |x, y, _| {
                    let f = tx::foliage(seed, x, y, 0.5);
                    let flower = tx::unit(seed, (x * 25.0) as i64, (y * 25.0) as i64) > 0.8;
                    if flower {
                        tx::hsv(tx::unit(seed ^ 1, (x * 25.0) as i64, 0), 0.8, 0.9)
                    } else {
                        f
                    }
                });
                self.c
                    .fill(x0, y0, x1, y0 + 0.08, vary(r, srgb(0x8a4a30), 0.1));
            } else if r.gen_bool(0.08) {
                // An air-conditioning unit below the sill.
                let (ax, ay) = (0.5 * (x0 + x1) - 0.4 + r.gen_range(-0.2..0.2), y0 - 0.75);
                self.c.fill(ax, ay, ax + 0.8, ay + 0.55, srgb(0xc8c8c4));
                self.c
                    .ring(ax + 0.52, ay + 0.275, 0.1, 0.2, srgb(0x4a4a4a), 1.0);
                for k in 0..6 {
                    let yy = ay + 0.08 + k as f64 * 0.075;
                    self.c
                        .fill(ax + 0.05, yy, ax + 0.28, yy + 0.02, srgb(0x5a5a5a));
                }
                tx::streaks(&mut self.c, r.r#gen(), ax, ax + 0.8, ay, 1.2, 0.3);
            } else if r.gen_bool(0.1) {
                // Pots on the sill.
                let mut x = x0 + r.gen_range(0.05..0.3);
                while x < x1 - 0.15 {
                    let pw = r.gen_range(0.1..0.18);
                    let pot = tx::vpick(r, &[0xb8603a, 0xe8e4dc, 0x3a5a7a, 0x6a6a66], 0.08);
                    self.c.fill(x, y0, x + pw, y0 + 0.14, pot);
                    let leaf = scale(
                        tx::hsv(r.gen_range(0.2..0.35), 0.6, 0.5),
                        r.gen_range(0.5..1.0),
                    );
                    self.c
                        .ellipse(x + 0.5 * pw, y0 + 0.22, 0.6 * pw, 0.1, leaf, 1.0);
                    x += pw + r.gen_range(0.05..0.3);
                }
            }
        }
        let r = &mut self.r;
        if r.gen_bool(0.08) {
            // A notice stuck inside the glass.
            let (nw, nh) = (r.gen_range(0.2..0.4), r.gen_range(0.25..0.4));
            let (nx, ny) = (
                r.gen_range(gx0 + 0.06..(gx1 - nw - 0.06).max(gx0 + 0.07)),
                r.gen_range(gy0 + 0.06..(gy1 - nh - 0.06).max(gy0 + 0.07)),
            );
            let (bg, fg) = (tx::bright(r), srgb(0x141414));
            tx::sign(&mut self.c, r, self.g, nx, ny, nw, nh, bg, fg);
        }
        if r.gen_bool(0.1) {
            // A cable running down the wall from the window.
            let cx = if r.gen_bool(0.5) {
                x0 - 0.08
            } else {
                x1 + 0.08
            };
            let len = r.gen_range(1.0..4.0);
            let sway = r.gen_range(-0.2..0.2);
            self.c.curve(
                &[(cx, y1), (cx + sway, y1 - 0.5 * len), (cx, y1 - len)],
                0.012,
                srgb(0x1a1a1a),
                1.0,
            );
        }
        if r.gen_bool(0.04) {
            // A satellite dish beside the window.
            let (cx, cy) = (
                if r.gen_bool(0.5) {
                    x0 - 0.35
                } else {
                    x1 + 0.35
                },
                y0 + r.gen_range(0.2..0.9) * (y1 - y0),
            );
            self.c.ellipse(cx, cy, 0.25, 0.28, srgb(0xd8d8d4), 1.0);
            self.c
                .ellipse(cx + 0.04, cy - 0.03, 0.2, 0.22, srgb(0xb8b8b4), 1.0);
            self.c
                .segment((cx, cy), (cx + 0.2, cy - 0.25), 0.02, srgb(0x606060), 1.0);
        }
        if r.gen_bool(0.1) {
            // Bird droppings under the sill.
            let seed: u64 = r.r#gen();
            let cx = r.gen_range(x0..x1);
            self.c
                .region(cx - 0.15, y0 - 0.6, cx + 0.15, y0 - 0.07, |x, y, o| {
                    let k = tx::fbm(seed, x * 40.0, y * 6.0, 2);
                    if k > 0.62 {
                        lerp(o, srgb(0xe8e8e0), 0.7)
                    } else {
                        o
                    }
                });
        }
    }

    fn shop_window(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let r = &mut self.r;
        if r.gen_bool(0.2) {
            // Closed with a roller shutter, often with graffiti on it.
            let sc = vary(r, srgb(0xa8aaa8), 0.1);
            self.c.region(x0, y0, x1, y1, |_, y, _| {
                scale(sc, 0.75 + 0.3 * ((y / 0.08).fract()) as f32)
            });
            if r.gen_bool(0.7) {
                let (gw, gh) = ((x1 - x0) * 0.85, (y1 - y0) * 0.5);
                tx::graffiti(
                    &mut self.c,
                    r,
                    self.g,
                    x0 + 0.05 * (x1 - x0),
                    y0 + 0.2,
                    gw,
                    gh,
                );
            }
            return;
        }
        let interior = vary(r, srgb(0x2a2622), 0.3);
        self.c.fill(x0, y0, x1, y1, interior);
        let kind = r.gen_range(0..4);
        if kind == 1 {
            // A café: a lit counter, tables and chairs, a menu board.
            let warm = vary(r, srgb(0x6a4a30), 0.1);
            self.c.region(x0, y0, x1, y1, |_, y, _| {
                lerp(warm, srgb(0x201810), ((y - y0) / (y1 - y0)) as f32)
            });
            self.c.fill(
                x0,
                y0 + 0.2,
                x1,
                y0 + 1.0,
                scale(vary(r, srgb(0x8a5a3a), 0.1), 0.8),
            );
            for _ in 0..r.gen_range(2..5) {
                let cx = r.gen_range(x0 + 0.2..(x1 - 0.2).max(x0 + 0.21));
                self.c
                    .fill(cx - 0.3, y0 + 0.75, cx + 0.3, y0 + 0.8, srgb(0xd8d0c0));
                self.c
                    .fill(cx - 0.03, y0, cx + 0.03, y0 + 0.75, srgb(0x303030));
            }
            let (mx, my) = (r.gen_range(x0 + 0.1..(x1 - 0.7).max(x0 + 0.11)), y1 - 0.8);
            self.c.fill(mx, my, mx + 0.6, my + 0.6, srgb(0x1a2a1a));
            for l in 0..4 {
                self.g.line(
                    &mut self.c,
                    r,
                    mx + 0.05,
                    mx + 0.55,
                    my + 0.45 - l as f64 * 0.12,
                    0.07,
                    0.2,
                    srgb(0xf0f0e0),
                );
            }
        } else if kind == 2 {
            // Blinds down inside, a poster taped to the glass.
            let bc = tx::vpick(r, &[0xe8e4d8, 0xc8b898, 0x9aa0a6], 0.05);
            self.c.region(x0, y0, x1, y1, |_, y, _| {
                scale(bc, 0.7 + 0.35 * ((y / 0.07).fract()) as f32)
            });
            let (pw, ph) = (r.gen_range(0.4..0.7), r.gen_range(0.5..0.9));
            let px = r.gen_range(x0 + 0.05..(x1 - pw - 0.05).max(x0 + 0.06));
            tx::poster(&mut self.c, r, self.g, px, y0 + 0.6, pw, ph);
        }
        // Shelves with goods.
        let shelves = if kind == 0 || kind == 3 {
            r.gen_range(2..5)
        } else {
            0
        };
        for s in 0..shelves {
            let y = y0 + 0.2 + s as f64 * (y1 - y0 - 0.3) / shelves as f64;
            self.c.fill(x0, y, x1, y + 0.03, srgb(0x8a8580));
            let mut x = x0 + 0.05;
            while x < x1 - 0.1 {
                let gw = r.gen_range(0.05..0.2);
                let gh = r.gen_range(0.08..0.3);
                if r.gen_bool(0.8) {
                    let c = scale(tx::bright(r), r.gen_range(0.4..0.9));
                    self.c.fill(x, y + 0.03, (x + gw).min(x1), y + 0.03 + gh, c);
                }
                x += gw + r.gen_range(0.01..0.08);
            }
        }
        if kind == 3 {
            // A mannequin.
            let cx = r.gen_range(x0 + 0.3..(x1 - 0.3).max(x0 + 0.31));
            let c = tx::bright(r);
            self.c.ellipse(cx, y0 + 1.0, 0.18, 0.45, c, 1.0);
            self.c.ellipse(cx, y0 + 1.6, 0.1, 0.12, srgb(0xd8c8b8), 1.0);
        }
        // Decal lettering and the reflection of the courtyard.
        let ink = if r.gen_bool(0.5) {
            srgb(0xf2f2f2)
        } else {
            tx::bright(r)
        };
        let yy = y0 + (y1 - y0) * r.gen_range(0.55..0.75);
        self.g
            .line(&mut self.c, r, x0 + 0.15, x1 - 0.15, yy, 0.11, 0.15, ink);
        let seed: u64 = r.r#gen();
        self.c.region(x0, y0, x1, y1, |x, y, o| {
            let t = ((y - y0) / (y1 - y0)) as f32;
            let refl = lerp(
                srgb(0x6a6a66),
                srgb(0xc8d4e0),
                t * (0.6 + 0.8 * tx::fbm(seed, x * 0.6, y * 2.0, 3)),
            );
            lerp(o, refl, 0.3)
        });
        let frame = scale(self.st.frame, 0.9);
        self.frame(x0, y0, x1, y1, Mullion::Single, frame);
    }

    fn door(&mut self, x0: f64, x1: f64, h: f64, relief: &mut FacadeRelief) {
        let r = &mut self.r;
        let (w, y0, y1) = (x1 - x0, 0.0, h);
        // Surround.
        let trim = self.st.trim;
        self.c.fill(x0 - 0.15, 0.0, x1 + 0.15, y1 + 0.18, trim);
        self.c
            .bevel(x0 - 0.15, 0.0, x1 + 0.15, y1 + 0.18, 0.03, true);
        let kind = r.gen_range(0..3);
        match kind {
            0 => {
                // Wooden double door with raised panels.
                let wood = tx::vpick(r, &[0x5b3a22, 0x7a4e2c, 0x2f4a3a, 0x4a2a22, 0x2e3e5e], 0.08);
                let seed: u64 = r.r#gen();
                self.c
                    .region(x0, y0, x1, y1, |x, y, _| tx::wood(seed, y, x, wood));
                let half = 0.5 * w;
                for leaf in 0..2 {
                    let lx = x0 + leaf as f64 * half;
                    for (a, b) in [(0.15, 0.45), (0.52, 0.92)] {
                        let (px0, py0, px1, py1) =
                            (lx + 0.1, y0 + a * h, lx + half - 0.1, y0 + b * h);
                        self.c.bevel(px0, py0, px1, py1, 0.03, true);
                    }
                    self.c.fill(
                        lx + half - 0.004,
                        y0,
                        lx + half + 0.004,
                        y1,
                        scale(wood, 0.4),
                    );
                }
                self.c
                    .disc(x0 + half - 0.08, y0 + 1.05, 0.025, srgb(0xc8a040));
                self.c
                    .disc(x0 + half + 0.08, y0 + 1.05, 0.025, srgb(0xc8a040));
            }
            1 => {
                // Glass door in a metal frame.
                self.glass(x0, y0, x1, y1, Glass::Reflect);
                let f = scale(self.st.frame, 0.8);
                self.frame(x0, y0, x1, y1, Mullion::Cross, f);
                self.c
                    .fill(x0 + 0.1, y0 + 0.95, x1 - 0.1, y0 + 1.0, srgb(0xb8b8b8));
            }
            _ => {
                // A roll-up door.
                let sc = tx::vpick(r, &[0x8a8f92, 0x4a6a8a, 0x9a4a3a, 0xc8c8c0], 0.08);
                self.c.region(x0, y0, x1, y1, |_, y, _| {
                    scale(sc, 0.75 + 0.3 * ((y / 0.1).fract()) as f32)
                });
                if r.gen_bool(0.6) {
                    tx::graffiti(&mut self.c, r, self.g, x0 + 0.1, 0.3, w - 0.2, 1.2);
                }
            }
        }
        // Transom sign, number plaque, lamps, canopy.
        let r = &mut self.r;
        if r.gen_bool(0.6) {
            let (bg, fg) = (
                tx::bright(r),
                if r.gen_bool(0.5) {
                    srgb(0xf8f8f4)
                } else {
                    srgb(0x181818)
                },
            );
            let sw = (w + 0.6).min(3.0);
            let cx = 0.5 * (x0 + x1);
            tx::sign(
                &mut self.c,
                r,
                self.g,
                cx - 0.5 * sw,
                y1 + 0.3,
                sw,
                0.5,
                bg,
                fg,
            );
            self.taken
                .push([cx - 0.5 * sw, y1 + 0.3, cx + 0.5 * sw, y1 + 0.8]);
        }
        let plaque = [x1 + 0.3, 1.5, x1 + 0.6, 1.75];
        self.c
            .fill(plaque[0], plaque[1], plaque[2], plaque[3], srgb(0x20408a));
        self.g.word_centred(
            &mut self.c,
            r,
            2,
            0.5 * (plaque[0] + plaque[2]),
            1.54,
            0.15,
            0.18,
            srgb(0xf0f0f0),
        );
        for lx in [x0 - 0.45, x1 + 0.3] {
            self.c
                .fill(lx, y1 - 0.2, lx + 0.15, y1 + 0.15, srgb(0x202020));
            self.c
                .fill(lx + 0.03, y1 - 0.15, lx + 0.12, y1 + 0.1, srgb(0xf0e0b0));
        }
        if r.gen_bool(0.5) {
            relief.canopies.push((x0 - 0.3, x1 + 0.3, y1 + 0.25));
        }
        if r.gen_bool(0.4) {
            relief.blades.push((x1 + 0.9, y1 + 0.5));
        }
        self.taken.push([x0 - 0.5, 0.0, x1 + 0.65, y1 + 0.25]);
    }
}

/// Paints one facade (see `FacadeSpec`) and says where its relief goes.
pub(crate) fn facade(spec: &FacadeSpec, glyphs: &Glyphs) -> (Texture, FacadeRelief) {
    let mut r = tx::rng(spec.seed, 0xfa);
    let st = style(spec.material, &mut r);
    let (w, h) = (spec.width, spec.height);
    let ground_h = r.gen_range(4.2..5.0);
    let parapet = r.gen_range(1.0..1.6);
    let floors = spec.floors.unwrap_or(if spec.material == Material::Stone {
        3
    } else {
        4
    });
    let floor_h = (h - ground_h - parapet) / floors as f64;
    let margin = r.gen_range(0.6..1.4);
    let pitch = match spec.material {
        Material::Stone => r.gen_range(3.4..4.0),
        Material::Panels => r.gen_range(2.4..3.0),
        _ => r.gen_range(2.9..3.5),
    };
    let nb = ((w - 2.0 * margin) / pitch).round().max(1.0) as usize;
    let bw = (w - 2.0 * margin) / nb as f64;
    let bay_edges: Vec<f64> = (0..=nb).map(|i| margin + i as f64 * bw).collect();
    let floor_lines: Vec<f64> = (0..=floors)
        .map(|f| ground_h + f as f64 * floor_h)
        .collect();
    let ww = bw
        * if spec.material == Material::Panels {
            r.gen_range(0.72..0.85)
        } else {
            r.gen_range(0.4..0.52)
        };
    let wh = floor_h
        * if spec.material == Material::Stone {
            r.gen_range(0.55..0.62)
        } else {
            r.gen_range(0.48..0.58)
        };
    let sill = if spec.material == Material::Panels {
        0.75
    } else {
        r.gen_range(0.85..1.0)
    };
    // Special bays: a stair tower (staggered small windows) and a blank bay with a mural
    // or a banner.
    let door_bay = spec
        .door_at
        .map(|d| (((d - margin) / bw).floor().clamp(0.0, nb as f64 - 1.0)) as usize);
    let inner =
        |r: &mut rand_xoshiro::Xoshiro256PlusPlus| if nb > 2 { r.gen_range(1..nb - 1) } else { 0 };
    let stair = r
        .gen_bool(0.6)
        .then(|| inner(&mut r))
        .filter(|b| Some(*b) != door_bay);
    let blank = r
        .gen_bool(0.6)
        .then(|| inner(&mut r))
        .filter(|b| Some(*b) != stair);
    let balcony_floor = st.balconies.then(|| r.gen_range(1..=floors.min(2)));
    let balcony_all = r.gen_bool(0.5);

    let canvas = Canvas::new(spec.tex_w, spec.tex_h, w, h);
    let mut p = Painter {
        c: canvas,
        r,
        g: glyphs,
        st: st.clone(),
        seed: spec.seed,
        taken: Vec::new(),
    };
    let mut relief = FacadeRelief {
        cornice: (h - parapet, 0.35),
        wall: st.wall,
        trim: st.trim,
        frame: st.frame,
        ..Default::default()
    };
    p.base(&floor_lines, &bay_edges);

    // Plaster: rusticated ground floor, repaint patches, plaster fallen off.
    if st.material == Material::Plaster {
        let seed = spec.seed ^ 0x21;
        let rust = scale(st.wall, 0.92);
        p.c.region(0.0, 0.0, w, ground_h, |x, y, _| {
            let groove = (y / 0.42).fract() < 0.06;
            if groove {
                scale(rust, 0.7)
            } else {
                tx::plaster(seed, x, y, rust)
            }
        });
        for _ in 0..p.r.gen_range(1..4) {
            let (x0, y0) = (p.r.gen_range(0.0..w - 3.0), p.r.gen_range(0.5..h - 4.0));
            let (pw, ph) = (p.r.gen_range(1.0..4.0), p.r.gen_range(1.0..3.5));
            let k = p.r.gen_range(0.9..1.1);
            p.c.darken(x0, y0, x0 + pw, y0 + ph, k);
        }
        let b = Bricks {
            length: 0.24,
            course: 0.08,
            joint: 0.012,
            brick: srgb(0x9b4a35),
            mortar: srgb(0xb8b0a0),
            dark: 0.05,
        };
        for _ in 0..p.r.gen_range(2..5) {
            let (cx, cy) = (p.r.gen_range(1.0..w - 1.0), p.r.gen_range(0.5..h - 2.0));
            let (rx, ry) = (p.r.gen_range(0.3..1.0), p.r.gen_range(0.2..0.7));
            let s: u64 = p.r.r#gen();
            p.c.region(cx - rx, cy - ry, cx + rx, cy + ry, |x, y, o| {
                let d = ((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2);
                let n = tx::fbm(s, x * 3.0, y * 3.0, 3) as f64;
                if d < 0.5 + 0.6 * n {
                    tx::brick(s, x, y, &b, 0.02)
                } else {
                    o
                }
            });
        }
    }
    // Cracks, everywhere but on panels (windows drawn later cover some).
    if st.material != Material::Panels {
        let crack_c = scale(st.wall, 0.45);
        for _ in 0..p.r.gen_range(15..35) {
            let (x, y) = (p.r.gen_range(0.2..w - 0.2), p.r.gen_range(0.3..h - 2.0));
            let len = p.r.gen_range(0.3..2.0);
            tx::crack(&mut p.c, &mut p.r, x, y, len, crack_c);
        }
    }
    // Plinth.
    let plinth_h = if st.material == Material::Panels {
        0.3
    } else {
        p.r.gen_range(0.35..0.6)
    };
    let plinth = st.plinth;
    let ps = spec.seed ^ 0x22;
    p.c.region(0.0, 0.0, w, plinth_h, |x, y, _| {
        tx::concrete(ps, x, y, plinth)
    });
    p.c.bevel(-1.0, 0.0, w + 1.0, plinth_h, 0.03, true);
    // String courses at the floor lines.
    if st.material != Material::Panels {
        let course_h = p.r.gen_range(0.12..0.25);
        for &fy in &floor_lines[..floors] {
            p.band(fy - 0.5 * course_h, fy + 0.5 * course_h, st.trim, true);
        }
    } else {
        // A dark ribbon between floors.
        for &fy in &floor_lines[..floors] {
            p.c.fill(0.0, fy - 0.04, w, fy + 0.04, scale(st.wall, 0.4));
        }
    }

    // Ground floor.
    let extra_doors: Vec<usize> = (0..p.r.gen_range(0..3))
        .map(|_| p.r.gen_range(0..nb))
        .collect();
    for b in 0..nb {
        let cx = margin + (b as f64 + 0.5) * bw;
        let is_door = Some(b) == door_bay || extra_doors.contains(&b);
        if Some(b) == blank {
            continue;
        }
        if is_door {
            let dw = p.r.gen_range(1.3f64..1.9).min(bw - 0.6);
            let dh = p.r.gen_range(2.4f64..2.9).min(ground_h - 1.0);
            p.door(cx - 0.5 * dw, cx + 0.5 * dw, dh, &mut relief);
            continue;
        }
        if st.arches {
            let aw = bw * p.r.gen_range(0.55..0.68);
            let rad = 0.5 * aw;
            let spring = ground_h - 0.55 - rad;
            let bottom = p.r.gen_range(0.4..0.7);
            let ring = 0.26;
            let voussoir = if st.material == Material::Brick {
                st.wall
            } else {
                st.trim
            };
            let seed = spec.seed ^ b as u64;
            p.c.region(
                cx - rad - ring,
                spring,
                cx + rad + ring,
                spring + rad + ring,
                |x, y, o| {
                    let d = ((x - cx).powi(2) + (y - spring).powi(2)).sqrt();
                    if d > rad && d < rad + ring {
                        let a = (y - spring).atan2(x - cx);
                        let seg = a * (rad + 0.13) / 0.22;
                        let joint = (seg.fract() < 0.08) || (d - rad) > ring - 0.02;
                        if joint {
                            scale(voussoir, 0.6)
                        } else {
                            scale(
                                tx::plaster(seed, x, y, voussoir),
                                0.95 + 0.1 * tx::unit(seed, seg as i64, 0),
                            )
                        }
                    } else {
                        o
                    }
                },
            );
            p.c.fill(
                cx - 0.14,
                spring + rad - 0.02,
                cx + 0.14,
                spring + rad + ring + 0.06,
                scale(voussoir, 1.1),
            );
            p.c.bevel(
                cx - 0.14,
                spring + rad - 0.02,
                cx + 0.14,
                spring + rad + ring + 0.06,
                0.02,
                true,
            );
            // The opening: shop window below, fanlight above.
            p.shop_window(cx - rad, bottom, cx + rad, spring);
            let frame = st.frame;
            let fan: u64 = p.r.r#gen();
            p.c.region(cx - rad, spring, cx + rad, spring + rad, |x, y, o| {
                let d = ((x - cx).powi(2) + (y - spring).powi(2)).sqrt();
                if d >= rad {
                    return o;
                }
                let a = (y - spring).atan2(x - cx);
                let spoke = ((a / (std::f64::consts::PI / 6.0)).fract() - 0.5).abs() * d < 0.025;
                if spoke || d < 0.3 * rad && d > 0.3 * rad - 0.04 || d > rad - 0.05 {
                    frame
                } else {
                    let t = (y - spring) / rad;
                    scale(
                        lerp(
                            srgb(0x303438),
                            srgb(0x98aabb),
                            (t as f32) * tx::fbm(fan, x, y, 2) * 1.5,
                        ),
                        0.8,
                    )
                }
            });
            p.taken
                .push([cx - rad - ring, 0.0, cx + rad + ring, spring + rad + ring]);
        } else {
            let sw = bw * p.r.gen_range(0.7..0.86);
            let (sy0, sy1) = (0.45, ground_h - 1.25);
            p.shop_window(cx - 0.5 * sw, sy0, cx + 0.5 * sw, sy1);
            // Fascia sign over the shop.
            let (bg, fg) = (
                tx::bright(&mut p.r),
                if p.r.gen_bool(0.5) {
                    srgb(0xf8f8f4)
                } else {
                    srgb(0x141414)
                },
            );
            if p.r.gen_bool(0.75) {
                tx::sign(
                    &mut p.c,
                    &mut p.r,
                    glyphs,
                    cx - 0.5 * bw + 0.1,
                    ground_h - 1.05,
                    bw - 0.2,
                    0.6,
                    bg,
                    fg,
                );
            }
            p.taken
                .push([cx - 0.5 * bw, 0.0, cx + 0.5 * bw, ground_h - 0.4]);
        }
    }
    // The blank bay: a mural, a banner or a big sign down the upper floors.
    if let Some(b) = blank {
        let (x0, x1) = (
            margin + b as f64 * bw + 0.2,
            margin + (b + 1) as f64 * bw - 0.2,
        );
        let (y0, y1) = (
            ground_h + 0.3,
            (ground_h + floor_h * floors.min(3) as f64) - 0.3,
        );
        if p.r.gen_bool(0.5) {
            let (a, c, d) = (
                tx::bright(&mut p.r),
                tx::bright(&mut p.r),
                tx::bright(&mut p.r),
            );
            let s: u64 = p.r.r#gen();
            p.c.region(x0, y0, x1, y1, |x, y, _| {
                let n = tx::fbm(s, x * 0.6, y * 0.6, 4);
                let m = tx::fbm(s ^ 1, x * 2.0, y * 2.0, 3);
                if n < 0.45 {
                    lerp(a, c, m)
                } else if n < 0.55 {
                    d
                } else {
                    lerp(c, scale(d, 0.5), m)
                }
            });
            for _ in 0..4 {
                let (cx, cy) = (p.r.gen_range(x0..x1), p.r.gen_range(y0..y1));
                let rad = p.r.gen_range(0.2..0.6) * (x1 - x0);
                let col = tx::bright(&mut p.r);
                p.c.ellipse(cx, cy, rad, rad * 0.8, col, 0.8);
            }
        } else {
            let bg = tx::bright(&mut p.r);
            let fg = srgb(0xf8f8f4);
            p.c.fill(x0, y0, x1, y1, bg);
            let size = (x1 - x0) * 0.6;
            let mut y = y1 - size - 0.3;
            while y > y0 + 0.2 {
                let gi = p.r.gen_range(0..glyphs.len());
                glyphs.draw(
                    &mut p.c,
                    gi,
                    0.5 * (x0 + x1) - 0.35 * size,
                    y,
                    size,
                    0.17,
                    0.0,
                    fg,
                );
                y -= size * 1.2;
            }
        }
        // Its ground floor: a wall with a plaque and posters (left to the poster pass).
        let cx = 0.5 * (x0 + x1);
        p.c.fill(cx - 0.35, 2.0, cx + 0.35, 2.5, srgb(0xb89a50));
        glyphs.line(
            &mut p.c,
            &mut p.r,
            cx - 0.3,
            cx + 0.3,
            2.1,
            0.08,
            0.2,
            srgb(0x302810),
        );
    }

    // Upper floors.
    for (f, &fy) in floor_lines[..floors].iter().enumerate() {
        for b in 0..nb {
            if Some(b) == blank && f < 3 {
                continue;
            }
            let cx = margin + (b as f64 + 0.5) * bw + p.r.gen_range(-0.07..0.07);
            if Some(b) == stair {
                let (sw, sh) = (0.6 * ww, 0.5 * wh);
                let y0 = fy + 0.5 * floor_h + 0.2;
                p.window(
                    cx - 0.5 * sw,
                    y0,
                    cx + 0.5 * sw,
                    y0 + sh,
                    f + 1,
                    &mut relief,
                    false,
                );
                continue;
            }
            let roll: f64 = p.r.gen_range(0.0..1.0);
            if roll < 0.03 {
                // A blind window, painted on.
                let (x0, y0) = (cx - 0.5 * ww, fy + sill);
                let c = scale(st.wall, 0.8);
                p.c.fill(x0, y0, x0 + ww, y0 + wh, c);
                p.c.bevel(x0, y0, x0 + ww, y0 + wh, 0.04, false);
                continue;
            }
            let french = balcony_floor == Some(f + 1) && (balcony_all || p.r.gen_bool(0.35));
            let w_i = ww * (1.0 + p.r.gen_range(-0.1..0.1));
            let h_i = wh * (1.0 + p.r.gen_range(-0.06..0.06));
            if french {
                let (x0, x1) = (cx - 0.5 * w_i, cx + 0.5 * w_i);
                let y1 = fy + sill + h_i;
                p.window(x0, fy + 0.12, x1, y1, f + 1, &mut relief, true);
                relief
                    .balconies
                    .push((x0 - 0.35, x1 + 0.35, fy, p.r.gen_range(0.7..0.95)));
            } else {
                let small = roll > 0.95;
                let (ww2, wh2) = if small {
                    (0.6 * w_i, 0.6 * h_i)
                } else {
                    (w_i, h_i)
                };
                let y0 = fy + sill + p.r.gen_range(-0.02..0.02) + if small { 0.3 } else { 0.0 };
                p.window(
                    cx - 0.5 * ww2,
                    y0,
                    cx + 0.5 * ww2,
                    y0 + wh2,
                    f + 1,
                    &mut relief,
                    false,
                );
            }
        }
    }

    // Cornice and parapet.
    let (cy, ch) = (h - parapet, parapet);
    let trim = st.trim;
    let cs = spec.seed ^ 0x31;
    p.c.region(0.0, cy, w, h, |x, y, _| tx::plaster(cs, x, y, trim));
    p.c.bevel(-1.0, cy, w + 1.0, cy + 0.3, 0.05, true);
    p.c.region(0.0, cy - 0.2, w, cy, |_, y, o| {
        scale(o, 0.55 + 0.45 * ((cy - y) / 0.2) as f32)
    });
    if st.material != Material::Panels {
        // Dentils.
        let dy = cy + 0.35;
        let mut x = 0.05;
        while x < w {
            p.c.fill(x, dy, x + 0.1, dy + 0.12, scale(trim, 1.05));
            p.c.fill(x + 0.1, dy, x + 0.2, dy + 0.12, scale(trim, 0.6));
            x += 0.2;
        }
    }
    p.c.bevel(-1.0, h - 0.12, w + 1.0, h, 0.03, true);
    if p.r.gen_bool(0.5) && ch > 1.1 {
        // An inscription in the frieze: the building's name.
        let n = ((w * 0.5) / (0.95 * 0.4)).floor() as usize;
        let n = p.r.gen_range(6..n.max(7));
        let ink = scale(trim, 0.45);
        let cx = 0.5 * w + p.r.gen_range(-3.0..3.0);
        glyphs.word_centred(&mut p.c, &mut p.r, n, cx, cy + 0.55, 0.42, 0.14, ink);
    }
    // Rain streaks from the cornice.
    let mut x = 0.0;
    while x < w {
        let sw = p.r.gen_range(0.3..2.5);
        let len = p.r.gen_range(0.3..3.0);
        let k = p.r.gen_range(0.05..0.3);
        tx::streaks(&mut p.c, p.r.r#gen(), x, x + sw, cy - 0.2, len, k);
        x += sw + p.r.gen_range(0.0..2.0);
    }

    // Drainpipes at some bay edges.
    let pipe = tx::vpick(&mut p.r, &[0x6a6e70, 0x3a3a3a, 0x8a5a3a, 0xb8b8b0], 0.05);
    for _ in 0..p.r.gen_range(2..4) {
        let e = p.r.gen_range(0..=nb);
        let px = (bay_edges[e]
            + if e == 0 {
                -0.3
            } else if e == nb {
                0.3
            } else {
                0.0
            })
        .clamp(0.2, w - 0.2);
        let top = cy;
        let seed: u64 = p.r.r#gen();
        p.c.region(px - 0.05, 0.0, px + 0.05, top, |x, y, _| {
            let t = ((x - px) / 0.05) as f32;
            let shade = 1.15 - 0.5 * (t + 0.3).powi(2);
            scale(
                pipe,
                shade * (0.9 + 0.15 * tx::fbm(seed, x * 10.0, y * 0.5, 2)),
            )
        });
        p.c.fill(px - 0.13, top - 0.35, px + 0.13, top, scale(pipe, 0.9));
        let mut y = 1.0;
        while y < top - 0.5 {
            p.c.fill(px - 0.07, y, px + 0.07, y + 0.04, scale(pipe, 0.6));
            y += p.r.gen_range(1.6..2.2);
        }
        p.c.fill(px - 0.09, 0.0, px + 0.09, 0.25, scale(pipe, 0.8));
        tx::streaks(
            &mut p.c,
            seed ^ 1,
            px - 0.35,
            px + 0.35,
            top - 0.35,
            p.r.gen_range(1.0..4.0),
            0.18,
        );
        p.taken.push([px - 0.15, 0.0, px + 0.15, top]);
    }

    // Posters, graffiti and small fixtures on the ground floor.
    let mut placed = 0;
    let want = p.r.gen_range(4..11);
    for _ in 0..200 {
        if placed >= want {
            break;
        }
        let big = p.r.gen_bool(0.15);
        let (pw, ph) = if big {
            (p.r.gen_range(1.4..2.4), p.r.gen_range(1.0..1.6))
        } else {
            (p.r.gen_range(0.42..0.85), p.r.gen_range(0.6..1.2))
        };
        let (x0, y0) = (
            p.r.gen_range(0.1..w - pw - 0.1),
            p.r.gen_range(0.7..(ground_h - ph - 0.6).max(0.71)),
        );
        let rect = [x0, y0, x0 + pw, y0 + ph];
        if p.free(&rect) {
            tx::poster(&mut p.c, &mut p.r, glyphs, x0, y0, pw, ph);
            placed += 1;
            if p.r.gen_bool(0.7) {
                p.taken.push(rect);
            }
        }
    }
    let mut tags = p.r.gen_range(1..4);
    for _ in 0..200 {
        if tags == 0 {
            break;
        }
        let (gw, gh) = (p.r.gen_range(1.2..4.0), p.r.gen_range(0.5..1.3));
        let (x0, y0) = (p.r.gen_range(0.1..w - gw - 0.1), p.r.gen_range(0.2..0.8));
        if p.free(&[x0, y0, x0 + gw, y0 + gh]) {
            tx::graffiti(&mut p.c, &mut p.r, glyphs, x0, y0, gw, gh);
            tags -= 1;
        }
    }
    for _ in 0..p.r.gen_range(2..6) {
        // Vents, meter boxes, CCTV.
        let (bw2, bh2) = (p.r.gen_range(0.2..0.6), p.r.gen_range(0.2..0.7));
        let (x0, y0) = (
            p.r.gen_range(0.1..w - bw2 - 0.1),
            p.r.gen_range(0.4..ground_h - bh2 - 0.3),
        );
        if p.free(&[x0, y0, x0 + bw2, y0 + bh2]) {
            let col = tx::vpick(&mut p.r, &[0xb8b8b0, 0x707478, 0xd8d0b8, 0x404448], 0.05);
            p.c.fill(x0, y0, x0 + bw2, y0 + bh2, col);
            p.c.bevel(x0, y0, x0 + bw2, y0 + bh2, 0.015, true);
            if p.r.gen_bool(0.5) {
                let mut yy = y0 + 0.04;
                while yy < y0 + bh2 - 0.04 {
                    p.c.fill(x0 + 0.03, yy, x0 + bw2 - 0.03, yy + 0.015, scale(col, 0.4));
                    yy += 0.04;
                }
            }
            p.taken.push([x0, y0, x0 + bw2, y0 + bh2]);
        }
    }
    if p.r.gen_bool(0.35) {
        // A clock high on the facade.
        let pier = bay_edges[p.r.gen_range(1..nb.max(2))];
        let (cx, cyy) = (pier, floor_lines[floors.min(2)] + 0.5 * floor_h);
        p.c.disc(cx, cyy, 0.55, srgb(0x202020));
        p.c.disc(cx, cyy, 0.5, srgb(0xf0ece0));
        for k in 0..12 {
            let a = k as f64 * std::f64::consts::TAU / 12.0;
            p.c.segment(
                (cx + 0.4 * a.cos(), cyy + 0.4 * a.sin()),
                (cx + 0.47 * a.cos(), cyy + 0.47 * a.sin()),
                0.03,
                srgb(0x202020),
                1.0,
            );
        }
        let (ha, ma) = (
            p.r.gen_range(0.0..std::f64::consts::TAU),
            p.r.gen_range(0.0..std::f64::consts::TAU),
        );
        p.c.segment(
            (cx, cyy),
            (cx + 0.25 * ha.cos(), cyy + 0.25 * ha.sin()),
            0.04,
            srgb(0x101010),
            1.0,
        );
        p.c.segment(
            (cx, cyy),
            (cx + 0.4 * ma.cos(), cyy + 0.4 * ma.sin()),
            0.025,
            srgb(0x101010),
            1.0,
        );
    }

    // Weathering: dirt and splashes at the foot, damp patches, moss on stone, grain.
    let seed = spec.seed ^ 0x41;
    let moss = st.material == Material::Stone;
    p.c.map(|x, y, o| {
        let mut o = o;
        if y < 0.8 {
            let t = (1.0 - y / 0.8) as f32;
            let n = tx::fbm(seed, x * 3.0, y * 6.0, 3);
            o = scale(o, 1.0 - 0.35 * t * t * (0.5 + n));
            if moss {
                o = lerp(
                    o,
                    srgb(0x4a5a30),
                    0.3 * t * ((n - 0.4) * 3.0).clamp(0.0, 1.0),
                );
            }
        }
        let damp = tx::fbm(seed ^ 2, x * 0.25, y * 0.4, 4);
        if damp > 0.62 {
            o = scale(o, 1.0 - 0.6 * (damp - 0.62));
        }
        let large = tx::fbm(seed ^ 3, x * 0.07, y * 0.07, 2) - 0.5;
        let g = tx::unit(seed ^ 4, (x * 70.0) as i64, (y * 70.0) as i64) - 0.5;
        scale(o, (1.0 + 0.16 * large) * (1.0 + 0.06 * g))
    });
    (p.c.into_texture(), relief)
}

// ---------------------------------------------------------------------------------------
// The ground

fn ground(seed: u64, glyphs: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 0x6d);
    let mut c = Canvas::new(2048, 2048, SIZE[0], SIZE[1]);
    // Palettes.
    let slab_tones: Vec<Rgb> = (0..3)
        .map(|_| {
            tx::vpick(
                &mut r,
                &[0xb8b4aa, 0xc9bfa8, 0xa8a49c, 0xc4b4a4, 0xb0a898],
                0.05,
            )
        })
        .collect();
    let accent = tx::vpick(&mut r, &[0x6e6a66, 0x8a5a4a, 0x5a6470], 0.05);
    let accent_rows: Vec<i64> = {
        let mut v = Vec::new();
        let mut k = r.gen_range(3..8);
        while k < 100 {
            v.push(k);
            k += r.gen_range(6..14);
        }
        v
    };
    let sett = vary(&mut r, srgb(0x5a5856), 0.1);
    let brick_path = tx::vpick(&mut r, &[0x9a5040, 0x8a6a5a, 0xa07050], 0.06);
    let (tile_a, tile_b) = if r.gen_bool(0.5) {
        (srgb(0xa8704e), srgb(0xd0c4ac))
    } else {
        (srgb(0x7a7a76), srgb(0xc8c6c0))
    };
    let tile_c = tx::vpick(&mut r, &[0x5a6a7a, 0x8a5a3a, 0xe8e0d0], 0.05);
    let plaza_dark = vary(&mut r, srgb(0x4a4a4c), 0.05);
    let plaza_light = vary(&mut r, srgb(0xbab4a8), 0.05);
    let plaza_red = vary(&mut r, srgb(0x8a4a3e), 0.05);
    let s = seed;
    let [fx, fy] = FOUNTAIN;
    let texel = c.texel();
    let zone = move |x: f64, y: f64| -> Rgb {
        let in_rect = |rc: [f64; 4]| x >= rc[0] && x < rc[2] && y >= rc[1] && y < rc[3];
        // Under the east arcade: a chequer of tiles.
        if x >= ROOF_X - 0.3 {
            let (i, j) = ((x / 0.5).floor() as i64, (y / 0.5).floor() as i64);
            let (u, v) = ((x / 0.5).fract() * 0.5, (y / 0.5).fract() * 0.5);
            let sd = tx::band_sd(u, 0.006, 0.5).min(tx::band_sd(v, 0.006, 0.5));
            let h = tx::hash2(s ^ 1, i, j);
            let base = if (i + j) & 1 == 0 { tile_a } else { tile_b };
            // A few tiles replaced by odd ones, some cracked.
            let base = if h.is_multiple_of(41) { tile_c } else { base };
            let k = 0.82 + 0.3 * ((h >> 8 & 0xFFFF) as f32 / 65536.0);
            let wear = 1.0 - 0.15 * tx::fbm(s ^ 2, x * 0.4, y * 0.4, 3);
            let c = scale(
                base,
                k * wear * (0.92 + 0.16 * tx::value(s ^ 3, x * 30.0, y * 30.0)),
            );
            return tx::joint(c, srgb(0x8a8680), sd, texel);
        }
        // Basketweave brick paths to the north, south and west doors.
        let path = in_rect([16.0, fy + PLAZA_RADIUS - 0.3, 18.0, 34.8])
            || in_rect([16.0, 1.2, 18.0, fy - PLAZA_RADIUS + 0.3])
            || in_rect([1.2, 16.5, fx - PLAZA_RADIUS + 0.3, 18.5]);
        let dx = x - fx;
        let dy = y - fy;
        let d = (dx * dx + dy * dy).sqrt();
        if d < PLAZA_RADIUS {
            // Rings of setts around the fountain with a rose of darker and red wedges.
            if d > PLAZA_RADIUS - 0.3 {
                let a = dy.atan2(dx);
                let q = a * PLAZA_RADIUS / 0.5;
                let seg = q.floor() as i64;
                let sd = tx::band_sd(q.fract() * 0.5, 0.01, 0.5);
                let c = scale(srgb(0x9c9a94), 0.9 + 0.2 * tx::unit(s ^ 4, seg, 0));
                return tx::joint(c, srgb(0x606060), sd, texel);
            }
            let ring = (d / 0.14).floor() as i64;
            let a = dy.atan2(dx) + std::f64::consts::PI;
            let circ = d * 0.14f64.recip();
            let q = a * circ / (0.16 / 0.14) + ring as f64 * 0.37;
            let seg = q.floor() as i64;
            let sd = tx::band_sd((d / 0.14).fract() * 0.14, 0.011, 0.14).min(tx::band_sd(
                q.fract() * 0.16,
                0.012,
                0.16,
            ));
            let wedge = ((a / (std::f64::consts::PI / 8.0)).floor() as i64) & 1;
            let band = ring % 9;
            let base = if band < 2 {
                plaza_dark
            } else if wedge == 0 && ring % 18 > 10 {
                plaza_red
            } else {
                plaza_light
            };
            let k = 0.82 + 0.3 * tx::unit(s ^ 5, seg, ring);
            let c = scale(
                base,
                k * (0.92 + 0.16 * tx::value(s ^ 6, x * 20.0, y * 20.0)),
            );
            return tx::joint(c, srgb(0x4a4844), sd, texel);
        }
        if path {
            let (i, j) = ((x / 0.2).floor() as i64, (y / 0.2).floor() as i64);
            let (u, v) = ((x / 0.2).fract(), (y / 0.2).fract());
            let (along, across) = if (i + j) & 1 == 0 { (u, v) } else { (v, u) };
            let half = (across * 2.0).floor() as i64;
            let sd = tx::band_sd((across * 2.0).fract() * 0.1, 0.007, 0.1).min(tx::band_sd(
                along * 0.2,
                0.007,
                0.2,
            ));
            let k = 0.78 + 0.4 * tx::unit(s ^ 7, i * 2 + half, j);
            let c = scale(
                brick_path,
                k * (0.92 + 0.16 * tx::value(s ^ 8, x * 25.0, y * 25.0)),
            );
            return tx::joint(c, srgb(0x6a645c), sd, texel);
        }
        if in_rect(LAWN) {
            let e = (x - LAWN[0])
                .min(LAWN[2] - x)
                .min(y - LAWN[1])
                .min(LAWN[3] - y);
            if e < 0.12 {
                return tx::concrete(s ^ 9, x, y, srgb(0xa8a6a0));
            }
            return tx::grass(s ^ 10, x, y);
        }
        if in_rect(GRAVEL) {
            let e = (x - GRAVEL[0])
                .min(GRAVEL[2] - x)
                .min(y - GRAVEL[1])
                .min(GRAVEL[3] - y);
            if e < 0.03 {
                return srgb(0x3a3430);
            }
            return tx::gravel(s ^ 11, x, y);
        }
        // A band of small setts along the walls.
        let wall_d = x.min(y).min(SIZE[1] - y);
        if wall_d < 1.2 {
            let (i, j) = ((x / 0.1).floor() as i64, (y / 0.1).floor() as i64);
            let (u, v) = ((x / 0.1).fract() * 0.1, (y / 0.1).fract() * 0.1);
            let sd = tx::band_sd(u, 0.01, 0.1).min(tx::band_sd(v, 0.01, 0.1));
            let k = 0.7 + 0.6 * tx::unit(s ^ 12, i, j);
            let c = scale(
                sett,
                k * (0.9 + 0.2 * tx::value(s ^ 13, x * 30.0, y * 30.0)),
            );
            return tx::joint(c, srgb(0x3c3a38), sd, texel);
        }
        // Large slabs in running bond.
        let row = (y / 0.4).floor() as i64;
        let off = if row & 1 == 0 { 0.0 } else { 0.3 };
        let col = ((x + off) / 0.6).floor() as i64;
        let (u, v) = (((x + off) / 0.6).fract() * 0.6, (y / 0.4).fract() * 0.4);
        let sd = tx::band_sd(u, 0.008, 0.6).min(tx::band_sd(v, 0.008, 0.4));
        let h = tx::hash2(s ^ 14, col, row);
        let mut base = slab_tones[(h % 3) as usize];
        if accent_rows.contains(&row) || (h >> 8).is_multiple_of(53) {
            base = accent;
        }
        if (h >> 16).is_multiple_of(61) {
            base = scale(base, 1.25); // a replaced, newer slab
        }
        let k = 0.88 + 0.24 * (((h >> 24) & 0xFFFF) as f32 / 65536.0);
        let grain = tx::fbm(s ^ h, x * 5.0, y * 5.0, 3) - 0.5;
        let speck = tx::unit(s ^ 15, (x * 60.0) as i64, (y * 60.0) as i64);
        let sp = if speck > 0.97 {
            0.8
        } else if speck < 0.03 {
            1.15
        } else {
            1.0
        };
        tx::joint(
            scale(base, k * (1.0 + 0.2 * grain) * sp),
            srgb(0x6e6a64),
            sd,
            texel,
        )
    };
    c.shade(zone);

    // Linear drains along the south and west setts, and square gullies.
    for (a, b) in [((1.2, 1.2), (ROOF_X - 0.3, 1.2)), ((1.2, 1.2), (1.2, 34.8))] {
        let (x0, y0, x1, y1) = (a.0 - 0.07, a.1 - 0.07, b.0 + 0.07, b.1 + 0.07);
        c.region(x0, y0, x1, y1, |x, y, _| {
            let along = if x1 - x0 > y1 - y0 { x } else { y };
            if (along / 0.05).fract() < 0.45 {
                srgb(0x1a1a1a)
            } else {
                srgb(0x6a6864)
            }
        });
    }
    for (gx, gy) in [
        (10.0, 10.0),
        (24.5, 24.5),
        (26.0, 10.5),
        (9.5, 26.0),
        (29.0, 20.0),
    ] {
        c.region(gx - 0.2, gy - 0.2, gx + 0.2, gy + 0.2, |x, y, _| {
            let e = (x - gx).abs().max((y - gy).abs());
            if e > 0.17 {
                srgb(0x5a5854)
            } else if ((x - gx + 0.2) / 0.04).fract() < 0.5 {
                srgb(0x141414)
            } else {
                srgb(0x4a4846)
            }
        });
    }
    for (mx, my) in [
        (6.5, 6.5),
        (24.5, 8.0),
        (26.0, 27.5),
        (12.5, 31.0),
        (31.5, 20.0),
        (36.5, 12.0),
    ] {
        let rad = r.gen_range(0.3..0.36);
        let (mx, my) = (mx + r.gen_range(-0.2..0.2), my + r.gen_range(-0.2..0.2));
        tx::manhole(&mut c, &mut r, glyphs, mx, my, rad);
    }
    // A yellow hatched no-parking box by the kiosk and painted glyphs in it.
    let yellow = srgb(0xe0b020);
    let (hx0, hy0, hx1, hy1) = (24.5, 31.6, 29.5, 34.4);
    c.region(hx0, hy0, hx1, hy1, |x, y, o| {
        let e = (x - hx0).min(hx1 - x).min(y - hy0).min(hy1 - y);
        if e < 0.1 || ((x + y) / 0.5).fract() < 0.25 {
            lerp(o, yellow, 0.85)
        } else {
            o
        }
    });
    // Tactile paving along the arcade's edge.
    c.region(ROOF_X - 0.7, 1.2, ROOF_X - 0.4, 34.8, |x, y, _| {
        let (u, v) = ((x / 0.05).fract() - 0.5, (y / 0.05).fract() - 0.5);
        let dot = u * u + v * v < 0.09;
        scale(srgb(0xd8b030), if dot { 1.2 } else { 0.85 })
    });
    // A white arrow and a painted word on the south path, a hopscotch by the lawn.
    let white = srgb(0xe8e8e2);
    c.segment((16.4, 8.0), (16.4, 10.0), 0.08, white, 0.9);
    c.segment((16.4, 10.0), (16.1, 9.6), 0.08, white, 0.9);
    c.segment((16.4, 10.0), (16.7, 9.6), 0.08, white, 0.9);
    glyphs.line(&mut c, &mut r, 26.0, 29.0, 31.7, 0.5, 0.14, white);
    for k in 0..8 {
        let (x0, y0) = (
            4.2 + if k % 3 == 1 { 0.45 } else { 0.0 },
            25.0 + k as f64 * 0.5,
        );
        for (a, b) in [
            ((x0, y0), (x0 + 0.45, y0)),
            ((x0, y0), (x0, y0 + 0.45)),
            ((x0 + 0.45, y0), (x0 + 0.45, y0 + 0.45)),
            ((x0, y0 + 0.45), (x0 + 0.45, y0 + 0.45)),
        ] {
            c.segment(a, b, 0.03, white, 0.7);
        }
        let gi = r.gen_range(0..glyphs.len());
        glyphs.draw(&mut c, gi, x0 + 0.12, y0 + 0.1, 0.25, 0.12, 0.0, white);
    }
    // A bronze compass rose inlay.
    let (rx, ry) = (26.5, 4.5);
    c.ring(rx, ry, 0.95, 1.05, srgb(0x8a6a30), 1.0);
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        let len = if k % 2 == 0 { 0.95 } else { 0.55 };
        c.segment(
            (rx, ry),
            (rx + len * a.cos(), ry + len * a.sin()),
            if k % 2 == 0 { 0.12 } else { 0.07 },
            srgb(0xa07c3c),
            1.0,
        );
    }
    // Stains, leaves, cracks and gum.
    for _ in 0..45 {
        let (cx, cy) = (r.gen_range(1.0..38.0), r.gen_range(1.0..35.0));
        let (ax, ay) = (r.gen_range(0.2..1.5), r.gen_range(0.2..1.2));
        let k = r.gen_range(0.1..0.35);
        let s2: u64 = r.r#gen();
        c.region(cx - ax, cy - ay, cx + ax, cy + ay, |x, y, o| {
            let d = ((x - cx) / ax).powi(2) + ((y - cy) / ay).powi(2);
            let n = tx::fbm(s2, x * 2.0, y * 2.0, 4) as f64;
            if d < 0.4 + 0.8 * n {
                scale(o, 1.0 - k)
            } else {
                o
            }
        });
    }
    for _ in 0..400 {
        let (cx, cy) = (
            r.gen_range(LAWN[0] - 2.5..LAWN[2] + 2.5),
            r.gen_range(LAWN[1] - 2.5..LAWN[3] + 2.5),
        );
        let col = tx::hsv(
            r.gen_range(0.04..0.14),
            r.gen_range(0.5..0.9),
            r.gen_range(0.35..0.8),
        );
        let a: f64 = r.gen_range(0.0..std::f64::consts::PI);
        let l = r.gen_range(0.03..0.07);
        c.segment(
            (cx, cy),
            (cx + l * a.cos(), cy + l * a.sin()),
            0.035,
            col,
            1.0,
        );
    }
    for _ in 0..60 {
        let mut p = (r.gen_range(1.0..38.0), r.gen_range(1.0..35.0));
        let mut a: f64 = r.gen_range(0.0..std::f64::consts::TAU);
        let mut pts = vec![p];
        for _ in 0..r.gen_range(3..12) {
            a += r.gen_range(-0.7..0.7);
            let l = r.gen_range(0.05..0.3);
            p = (p.0 + l * a.cos(), p.1 + l * a.sin());
            pts.push(p);
        }
        c.polyline(&pts, 0.012, srgb(0x2a2826), 0.7);
    }
    let gs = seed ^ 0x77;
    c.map(|x, y, o| {
        let g = tx::unit(gs, (x * 30.0) as i64, (y * 30.0) as i64);
        let o = if g > 0.9992 {
            srgb(0x9a9a96)
        } else if g < 0.0006 {
            srgb(0x2a2a2a)
        } else {
            o
        };
        scale(o, 1.0 + 0.14 * (tx::fbm(gs ^ 1, x * 0.1, y * 0.1, 3) - 0.5))
    });
    c.into_texture()
}

// ---------------------------------------------------------------------------------------
// Pillars, beams, objects

fn pillar_face(
    seed: u64,
    glyphs: &Glyphs,
    w: f64,
    h: f64,
    stone: Rgb,
    number: Option<usize>,
) -> Texture {
    let mut r = tx::rng(seed, 0x9a);
    let mut c = Canvas::new(64, (64.0 * h / w).round() as usize, w, h);
    let ash = Ashlar {
        courses: courses_for(&mut r, h, w),
        stone,
        joint_colour: scale(stone, 0.55),
        joint: 0.01,
    };
    c.shade(|x, y| ash.at(seed, x, y, 0.01));
    // Base and capital.
    let base_h = 0.35;
    c.region(0.0, 0.0, w, base_h, |x, y, _| {
        tx::concrete(seed ^ 1, x, y, scale(stone, 0.75))
    });
    c.bevel(0.0, 0.0, w, base_h, 0.03, true);
    c.region(0.0, h - 0.35, w, h, |x, y, _| {
        tx::plaster(seed ^ 2, x, y, lerp(stone, srgb(0xf0ece0), 0.3))
    });
    c.bevel(0.0, h - 0.35, w, h - 0.2, 0.02, true);
    c.bevel(0.0, h - 0.2, w, h, 0.02, true);
    if let Some(n) = number {
        c.fill(0.1 * w, 2.3, 0.9 * w, 2.3 + 0.7 * w, srgb(0x1e3a6a));
        glyphs.draw(
            &mut c,
            n,
            0.25 * w,
            2.3 + 0.12 * w,
            0.5 * w,
            0.16,
            0.0,
            srgb(0xf0f0f0),
        );
    }
    match r.gen_range(0..6) {
        0 => tx::poster(
            &mut c,
            &mut r,
            glyphs,
            0.06 * w,
            1.2,
            0.88 * w,
            1.1 * w * 1.4,
        ),
        1 => tx::graffiti(&mut c, &mut r, glyphs, 0.0, 0.4, w, 0.9),
        2 => {
            for _ in 0..r.gen_range(3..9) {
                let (sx, sy) = (r.gen_range(0.0..w - 0.1), r.gen_range(0.8..2.2));
                let col = tx::bright(&mut r);
                c.fill(
                    sx,
                    sy,
                    sx + r.gen_range(0.05..0.12),
                    sy + r.gen_range(0.04..0.1),
                    col,
                );
            }
        }
        3 => {
            c.fill(0.2 * w, 1.6, 0.8 * w, 1.6 + 0.6 * w, srgb(0xc02020));
            let gi = r.gen_range(0..glyphs.len());
            glyphs.draw(
                &mut c,
                gi,
                0.32 * w,
                1.6 + 0.1 * w,
                0.4 * w,
                0.18,
                0.0,
                srgb(0xf8f8f8),
            );
        }
        _ => {}
    }
    tx::streaks(
        &mut c,
        seed ^ 3,
        0.0,
        w,
        h - 0.35,
        r.gen_range(0.3..1.5),
        0.25,
    );
    c.map(|x, y, o| {
        let t = (1.0 - y / 0.6).max(0.0) as f32;
        scale(
            o,
            (1.0 - 0.3 * t * tx::fbm(seed ^ 4, x * 5.0, y * 5.0, 2))
                * (1.0 + 0.08 * (tx::value(seed ^ 5, x * 50.0, y * 50.0) - 0.5)),
        )
    });
    c.into_texture()
}

fn courses_for(r: &mut impl Rng, h: f64, w: f64) -> Vec<(f64, f64, Vec<f64>)> {
    let mut v = Vec::new();
    let mut y = 0.0;
    while y < h {
        let ch = r.gen_range(0.35..0.55);
        let split = if r.gen_bool(0.3) {
            vec![-0.01, r.gen_range(0.3..0.7) * w, w + 0.01]
        } else {
            vec![-0.01, w + 0.01]
        };
        v.push((y, y + ch, split));
        y += ch;
    }
    v
}

/// A plain material texture of the given size in metres.
fn material(
    seed: u64,
    w: f64,
    h: f64,
    density: f64,
    f: impl Fn(u64, f64, f64) -> Rgb + Sync,
) -> Texture {
    let mut c = Canvas::with_density(w, h, density);
    c.shade(|x, y| f(seed, x, y));
    c.into_texture()
}

// ---------------------------------------------------------------------------------------
// Pedestrian textures

fn torso_texture(seed: u64, glyphs: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 0x70);
    let (w, h) = (0.44, 0.62);
    let mut c = Canvas::new(48, 64, w, h);
    let shirt = tx::hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.1..0.85),
        r.gen_range(0.2..0.95),
    );
    let second = tx::hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.1..0.85),
        r.gen_range(0.2..0.95),
    );
    let pattern = r.gen_range(0..5);
    let s = seed;
    c.shade(|x, y| {
        let base = match pattern {
            0 if ((y / 0.06).floor() as i64) & 1 == 0 => second,
            1 if (((x / 0.05).floor() as i64) + ((y / 0.05).floor() as i64)) & 1 == 0 => {
                lerp(shirt, second, 0.5)
            }
            _ => shirt,
        };
        let fold = 0.85 + 0.15 * tx::fbm(s, x * 12.0, y * 6.0, 2);
        scale(base, fold)
    });
    // Arms: darker strips at the sides; a collar and sometimes a print.
    c.darken(0.0, 0.05, 0.07, h, 0.75);
    c.darken(w - 0.07, 0.05, w, h, 0.75);
    c.fill(0.16, h - 0.05, 0.28, h, srgb(0xd0a080));
    if pattern == 2 {
        let col = tx::bright(&mut r);
        glyphs.word_centred(&mut c, &mut r, 3, 0.5 * w, 0.32, 0.08, 0.2, col);
    }
    if r.gen_bool(0.3) {
        // A bag strap.
        c.segment((0.05, h), (w - 0.05, 0.1), 0.04, srgb(0x2a2420), 1.0);
    }
    c.into_texture()
}

fn legs_texture(seed: u64) -> Texture {
    let mut r = tx::rng(seed, 0x71);
    let (w, h) = (0.34, 0.82);
    let mut c = Canvas::new(32, 80, w, h);
    let cloth = pick(
        &mut r,
        &[
            0x2a3a5a, 0x1a1a1a, 0x5a5048, 0x3a4a3a, 0x8a7a60, 0x6a6a70, 0x2a4a7a, 0x7a2a2a,
        ],
    );
    let cloth = vary(&mut r, srgb(cloth), 0.1);
    let skirt = r.gen_bool(0.2);
    let s = seed;
    c.shade(|x, y| {
        let gap = !skirt && (x - 0.5 * w).abs() < 0.025 && y < 0.62 * h;
        let shoe = y < 0.08;
        let base = if shoe {
            srgb(0x1a1816)
        } else if skirt && y < 0.5 * h {
            srgb(0xc09070)
        } else {
            scale(cloth, 0.85 + 0.2 * tx::fbm(s, x * 10.0, y * 10.0, 2))
        };
        if gap { scale(base, 0.4) } else { base }
    });
    c.into_texture()
}

fn head_texture(seed: u64) -> Texture {
    let mut r = tx::rng(seed, 0x72);
    let mut c = Canvas::new(24, 32, 0.2, 0.26);
    let skin = tx::vpick(
        &mut r,
        &[0xe8c0a0, 0xc89870, 0x8a5a3a, 0x5a3a2a, 0xf0d0b8],
        0.05,
    );
    let hair = tx::vpick(
        &mut r,
        &[0x1a1410, 0x4a3020, 0x8a6a40, 0xc8b890, 0x6a6a6a],
        0.1,
    );
    let hat = r.gen_bool(0.15).then(|| tx::bright(&mut r));
    let line = r.gen_range(0.6..0.85) * 0.26;
    c.shade(|_, y| if y > line { hat.unwrap_or(hair) } else { skin });
    c.into_texture()
}

// ---------------------------------------------------------------------------------------
// Building the scene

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

/// A facade's placement: the bottom-left corner as seen from inside the courtyard, the
/// direction along it (left to right) and the inward normal.
struct Placement {
    origin: Vector3<f64>,
    along: Vector3<f64>,
    inward: Vector3<f64>,
    width: f64,
}

impl Placement {
    fn at(&self, s: f64, z: f64, d: f64) -> Vector3<f64> {
        self.origin + self.along * s + Vector3::z() * z + self.inward * d
    }

    /// A detail box on the facade: s in [s0, s1], z in [z0, z1], depth (distance out of
    /// the wall) in [d0, d1]. Side order as in `cuboid`: front, right end, back, left end.
    #[allow(clippy::too_many_arguments)]
    fn relief(
        &self,
        s0: f64,
        s1: f64,
        z0: f64,
        z1: f64,
        d0: f64,
        d1: f64,
        t: &BoxTextures,
    ) -> Vec<Surface> {
        let o = self.at(s0, z0, d1);
        cuboid(
            o,
            self.along * (s1 - s0),
            -self.inward * (d1 - d0),
            z1 - z0,
            t,
            true,
        )
    }
}

fn placements() -> [Placement; 4] {
    let (w, d) = (SIZE[0], SIZE[1]);
    [
        // South (y = 0), seen looking south: left is east.
        Placement {
            origin: Vector3::new(w, 0.0, 0.0),
            along: -Vector3::x(),
            inward: Vector3::y(),
            width: w,
        },
        // East (x = 39), seen looking east: left is north.
        Placement {
            origin: Vector3::new(w, d, 0.0),
            along: -Vector3::y(),
            inward: -Vector3::x(),
            width: d,
        },
        // North (y = 36), seen looking north: left is west.
        Placement {
            origin: Vector3::new(0.0, d, 0.0),
            along: Vector3::x(),
            inward: -Vector3::y(),
            width: w,
        },
        // West (x = 0), seen looking west: left is south.
        Placement {
            origin: Vector3::new(0.0, 0.0, 0.0),
            along: Vector3::y(),
            inward: Vector3::x(),
            width: d,
        },
    ]
}

/// Builds the atrium for `seed` (deterministic: the same seed gives the same surfaces and
/// texels on any number of threads). Textures: pedestrians' first (`TORSO_TEXTURES`,
/// `LEG_TEXTURES`, `HEAD_TEXTURES`), then the four facades (south, east, north, west), the
/// ground, and the rest. Surfaces: the four facades, the ground, then relief and objects.
pub fn build(seed: u64) -> Scene {
    let glyphs = Glyphs::new(tx::derive(seed, 0x61), 48);
    let g = &glyphs;
    let mut r = tx::rng(seed, 0x5c);

    // Phase 1: pedestrians' textures, the facades (which also decide their relief) and the
    // ground.
    let mut materials = [
        Material::Plaster,
        Material::Brick,
        Material::Stone,
        Material::Panels,
    ];
    for i in (1..4).rev() {
        materials.swap(i, r.gen_range(0..=i));
    }
    let places = placements();
    // Where the paths meet the facades: south and north at x = 17, east y = 18, west y = 17.5.
    let doors = [SIZE[0] - 17.0, SIZE[1] - 18.0, 17.0, 17.5];
    let specs: Vec<FacadeSpec> = (0..4)
        .map(|i| FacadeSpec {
            width: places[i].width,
            height: SIZE[2],
            tex_w: 2048,
            tex_h: 1024,
            material: materials[i],
            seed: tx::derive(seed, 0x2000 + i as u64),
            door_at: Some(doors[i]),
            floors: None,
        })
        .collect();
    let reliefs: Vec<std::sync::Mutex<FacadeRelief>> = (0..4).map(|_| Default::default()).collect();
    let mut b = Builder::new(0);
    for i in TORSO_TEXTURES {
        b.add(move || torso_texture(tx::derive(seed, 0x1000 + i as u64), g));
    }
    for i in LEG_TEXTURES {
        b.add(move || legs_texture(tx::derive(seed, 0x1000 + i as u64)));
    }
    for i in HEAD_TEXTURES {
        b.add(move || head_texture(tx::derive(seed, 0x1000 + i as u64)));
    }
    let facade_tex: Vec<usize> = (0..4)
        .map(|i| {
            let (spec, slot) = (&specs[i], &reliefs[i]);
            b.add(move || {
                let (t, rel) = facade(spec, g);
                *slot.lock().unwrap() = rel;
                t
            })
        })
        .collect();
    let ground_tex = b.add(move || ground(tx::derive(seed, 0x3000), g));
    let mut textures = b.build();
    let reliefs: Vec<FacadeRelief> = reliefs
        .into_iter()
        .map(|m| m.into_inner().unwrap())
        .collect();

    let mut surfaces = Vec::new();
    for (i, p) in places.iter().enumerate() {
        surfaces.push(Surface {
            origin: p.origin,
            u: p.along * p.width,
            v: Vector3::new(0.0, 0.0, SIZE[2]),
            texture: facade_tex[i],
            detail: false,
        });
    }
    surfaces.push(Surface {
        origin: Vector3::zeros(),
        u: Vector3::new(SIZE[0], 0.0, 0.0),
        v: Vector3::new(0.0, SIZE[1], 0.0),
        texture: ground_tex,
        detail: false,
    });

    // Phase 2: facade relief, pillars and objects.
    let mut b = Builder::new(textures.len());
    for (i, rel) in reliefs.iter().enumerate() {
        let p = &places[i];
        let fs = tx::derive(seed, 0x4000 + i as u64);
        let (trim, wall, frame) = (rel.trim, rel.wall, rel.frame);
        let sill_front =
            b.add(move || material(fs, 1.4, 0.06, 60.0, |s, x, y| tx::concrete(s, x, y, trim)));
        let sill_top = b.add(move || {
            material(fs ^ 1, 1.4, 0.1, 60.0, |s, x, y| {
                scale(tx::concrete(s, x, y, trim), 1.08)
            })
        });
        let sill_t = BoxTextures {
            sides: [Some(sill_front), Some(sill_front), None, Some(sill_front)],
            top: Some(sill_top),
            bottom: Some(sill_front),
        };
        for &(s0, s1, y) in &rel.sills {
            surfaces.extend(p.relief(s0, s1, y - 0.06, y, 0.0, 0.1, &sill_t));
        }
        let slab = b.add(move || {
            material(fs ^ 2, 2.0, 0.18, 60.0, |s, x, y| {
                tx::concrete(s, x, y, trim)
            })
        });
        let floor = b.add(move || {
            material(fs ^ 3, 2.0, 1.0, 40.0, |s, x, y| {
                scale(tx::concrete(s, x, y, trim), 0.85)
            })
        });
        let kind = r.gen_range(0..3);
        for (k, &(s0, s1, y, depth)) in rel.balconies.iter().enumerate() {
            let ps = tx::derive(fs, 0x100 + k as u64);
            let w = s1 - s0;
            let front = b.add(move || balcony_front(ps, w, kind, wall, frame));
            let side = b.add(move || balcony_front(ps ^ 1, depth, kind, wall, frame));
            let t = BoxTextures {
                sides: [Some(slab), Some(slab), None, Some(slab)],
                top: Some(floor),
                bottom: Some(floor),
            };
            surfaces.extend(p.relief(s0, s1, y - 0.18, y, 0.0, depth, &t));
            // The parapet: a thin front panel and two thin side panels, 1 m tall.
            let ft = BoxTextures {
                sides: [Some(front), None, None, None],
                top: Some(slab),
                bottom: None,
            };
            surfaces.extend(p.relief(s0, s1, y, y + 1.0, depth - 0.05, depth, &ft));
            let lt = BoxTextures {
                sides: [None, None, None, Some(side)],
                top: Some(slab),
                bottom: None,
            };
            surfaces.extend(p.relief(s0, s0 + 0.05, y, y + 1.0, 0.0, depth - 0.05, &lt));
            let rt = BoxTextures {
                sides: [None, Some(side), None, None],
                top: Some(slab),
                bottom: None,
            };
            surfaces.extend(p.relief(s1 - 0.05, s1, y, y + 1.0, 0.0, depth - 0.05, &rt));
        }
        let canopy = b.add(move || {
            material(fs ^ 4, 2.5, 0.8, 50.0, |s, x, y| {
                scale(tx::concrete(s, x, y, frame), 0.9)
            })
        });
        for &(s0, s1, y) in &rel.canopies {
            let t = BoxTextures {
                sides: [Some(canopy), Some(canopy), None, Some(canopy)],
                top: Some(canopy),
                bottom: Some(canopy),
            };
            surfaces.extend(p.relief(s0, s1, y, y + 0.12, 0.0, 0.7, &t));
        }
        for (k, &(s, y)) in rel.blades.iter().enumerate() {
            let bs = tx::derive(fs, 0x200 + k as u64);
            let tex = b.add(move || blade_sign(bs, g));
            // Perpendicular to the facade, from 0.1 to 0.8 m out.
            surfaces.push(Surface {
                origin: p.at(s, y, 0.1),
                u: p.inward * 0.7,
                v: Vector3::new(0.0, 0.0, 0.9),
                texture: tex,
                detail: true,
            });
        }
        let (cy, ch) = rel.cornice;
        let width = p.width;
        let cornice_front = b.add(move || cornice_texture(fs ^ 5, width, ch, trim));
        let cornice_under = b.add(move || {
            material(fs ^ 6, width, 0.35, 30.0, |s, x, y| {
                scale(tx::concrete(s, x, y, trim), 0.8)
            })
        });
        let t = BoxTextures {
            sides: [
                Some(cornice_front),
                Some(cornice_under),
                None,
                Some(cornice_under),
            ],
            top: Some(cornice_under),
            bottom: Some(cornice_under),
        };
        surfaces.extend(p.relief(0.0, p.width, cy, cy + ch, 0.0, 0.35, &t));
    }

    // Pillars, beams and objects.
    let west_stone = tx::vpick(&mut r, &STONES, 0.05);
    let east_stone = tx::vpick(&mut r, &STONES, 0.05);
    let pillar_top = b.add(move || {
        material(tx::derive(seed, 0x5000), 0.6, 0.6, 60.0, |s, x, y| {
            tx::concrete(s, x, y, west_stone)
        })
    });
    let mut west_i = 0;
    let mut east_i = 0;
    for (index, it) in layout().iter().enumerate() {
        let size = [
            it.max[0] - it.min[0],
            it.max[1] - it.min[1],
            it.max[2] - it.min[2],
        ];
        let ts = tx::derive(seed, 0x6000 + index as u64);
        match it.kind {
            Kind::WestPillar | Kind::EastPillar => {
                let (stone, n) = if it.kind == Kind::WestPillar {
                    west_i += 1;
                    (west_stone, west_i)
                } else {
                    east_i += 1;
                    (east_stone, 20 + east_i)
                };
                let sides: [Option<usize>; 4] = std::array::from_fn(|k| {
                    let w = if k % 2 == 0 { size[0] } else { size[1] };
                    let (hh, num) = (size[2], (k % 2 == 1).then_some(n));
                    Some(b.add(move || pillar_face(tx::derive(ts, k as u64), g, w, hh, stone, num)))
                });
                surfaces.extend(aabb(
                    it.min,
                    it.max,
                    &BoxTextures {
                        sides,
                        top: Some(pillar_top),
                        bottom: None,
                    },
                    false,
                ));
            }
            Kind::WestBeam => {
                let long = b.add(move || beam_texture(ts, size[1], size[2], west_stone, g, false));
                let long2 =
                    b.add(move || beam_texture(ts ^ 1, size[1], size[2], west_stone, g, false));
                let under = b.add(move || {
                    material(ts ^ 2, size[0], size[1], 40.0, |s, x, y| {
                        tx::concrete(s, x, y, west_stone)
                    })
                });
                let t = BoxTextures {
                    sides: [Some(pillar_top), Some(long), Some(pillar_top), Some(long2)],
                    top: Some(under),
                    bottom: Some(under),
                };
                surfaces.extend(aabb(it.min, it.max, &t, false));
            }
            Kind::Roof => {
                let front = b.add(move || beam_texture(ts, size[1], size[2], east_stone, g, true));
                let top = b.add(move || roof_top(ts ^ 1, size[0], size[1]));
                let under = b.add(move || ceiling(ts ^ 2, size[0], size[1], east_stone));
                let t = BoxTextures {
                    sides: [None, None, None, Some(front)],
                    top: Some(top),
                    bottom: Some(under),
                };
                surfaces.extend(aabb(it.min, it.max, &t, false));
            }
            Kind::Basin => {
                let stone = vary(&mut r, srgb(0xc8c0b0), 0.05);
                let sides: [Option<usize>; 4] = std::array::from_fn(|k| {
                    Some(b.add(move || {
                        let mut c = Canvas::new(256, 32, size[0], size[2]);
                        let blocks = (0..10).map(|i| i as f64 * 0.5 - 0.1).collect();
                        let ash = Ashlar {
                            courses: vec![(0.0, size[2] + 0.01, blocks)],
                            stone,
                            joint_colour: scale(stone, 0.6),
                            joint: 0.01,
                        };
                        let s = tx::derive(ts, k as u64);
                        c.shade(|x, y| ash.at(s, x, y, 0.016));
                        c.bevel(0.0, size[2] - 0.08, size[0], size[2], 0.02, true);
                        if k == 0 {
                            let mut rr = tx::rng(s, 1);
                            g.line(
                                &mut c,
                                &mut rr,
                                0.6,
                                size[0] - 0.6,
                                0.15,
                                0.16,
                                0.15,
                                scale(stone, 0.5),
                            );
                        }
                        c.into_texture()
                    }))
                });
                let water = b.add(move || water_texture(ts ^ 9, size[0], size[1], stone));
                surfaces.extend(aabb(
                    it.min,
                    it.max,
                    &BoxTextures {
                        sides,
                        top: Some(water),
                        bottom: None,
                    },
                    false,
                ));
            }
            Kind::Plinth => {
                let stone = vary(&mut r, srgb(0x9a9890), 0.05);
                let sides: [Option<usize>; 4] = std::array::from_fn(|k| {
                    Some(b.add(move || {
                        let mut c = Canvas::new(64, 128, size[0], size[2]);
                        let s = tx::derive(ts, k as u64);
                        c.shade(|x, y| tx::concrete(s, x, y, stone));
                        c.bevel(0.0, size[2] - 0.12, size[0], size[2], 0.02, true);
                        c.bevel(0.0, 0.0, size[0], 0.15, 0.02, true);
                        if k == 0 {
                            let mut rr = tx::rng(s, 1);
                            c.fill(0.1, 0.6, 0.6, 1.0, srgb(0x8a6a30));
                            for l in 0..3 {
                                g.line(
                                    &mut c,
                                    &mut rr,
                                    0.13,
                                    0.57,
                                    0.65 + l as f64 * 0.11,
                                    0.06,
                                    0.2,
                                    srgb(0x2a2010),
                                );
                            }
                        }
                        c.into_texture()
                    }))
                });
                surfaces.extend(aabb(
                    it.min,
                    it.max,
                    &BoxTextures {
                        sides,
                        top: Some(pillar_top),
                        bottom: None,
                    },
                    false,
                ));
            }
            Kind::Sculpture => {
                let bronze = b.add(move || {
                    material(ts, 0.6, 0.9, 120.0, |s, x, y| {
                        let p = tx::fbm(s, x * 4.0, y * 4.0, 4);
                        let relief = ((x * 9.0 + (y * 5.0).sin() * 2.0).sin() * 0.5 + 0.5) as f32;
                        scale(
                            lerp(
                                srgb(0x6a4a2a),
                                srgb(0x4a8a70),
                                ((p - 0.45) * 3.0).clamp(0.0, 1.0),
                            ),
                            0.7 + 0.5 * relief,
                        )
                    })
                });
                let bronze2 = b.add(move || {
                    material(ts ^ 1, 0.6, 0.9, 120.0, |s, x, y| {
                        let p = tx::fbm(s, x * 3.0, y * 6.0, 4);
                        let ring = (((x - 0.3).powi(2) + (y - 0.5).powi(2)).sqrt() * 30.0).sin()
                            as f32
                            * 0.5
                            + 0.5;
                        scale(
                            lerp(
                                srgb(0x7a5a34),
                                srgb(0x3a7a60),
                                ((p - 0.4) * 2.5).clamp(0.0, 1.0),
                            ),
                            0.7 + 0.4 * ring,
                        )
                    })
                });
                let c = Vector2::new(FOUNTAIN[0], FOUNTAIN[1]);
                let t = BoxTextures {
                    sides: [Some(bronze), Some(bronze2), Some(bronze), Some(bronze2)],
                    top: Some(bronze2),
                    bottom: None,
                };
                surfaces.extend(yawed_box(
                    c,
                    it.min[2],
                    [0.6, 0.6, 0.9],
                    30f64.to_radians(),
                    &t,
                    false,
                ));
            }
            Kind::Kiosk => {
                let body_min = [KIOSK[0], KIOSK[1], KIOSK[2]];
                let body_max = [KIOSK[3], KIOSK[4], KIOSK[5]];
                let sides: [Option<usize>; 4] = std::array::from_fn(|k| {
                    let w = if k % 2 == 0 {
                        body_max[0] - body_min[0]
                    } else {
                        body_max[1] - body_min[1]
                    };
                    Some(b.add(move || {
                        kiosk_side(tx::derive(ts, k as u64), g, w, body_max[2], k == 0)
                    }))
                });
                surfaces.extend(aabb(
                    body_min,
                    body_max,
                    &BoxTextures {
                        sides,
                        top: None,
                        bottom: None,
                    },
                    false,
                ));
                let fascia: [Option<usize>; 4] = std::array::from_fn(|k| {
                    let w = if k % 2 == 0 { size[0] } else { size[1] };
                    Some(b.add(move || {
                        let mut c = Canvas::new(256, 24, w, 0.25);
                        let mut rr = tx::rng(ts ^ 0x33, k as u64);
                        let (bg, fg) = (tx::bright(&mut rr), srgb(0xf8f8f0));
                        tx::sign(&mut c, &mut rr, g, 0.0, 0.0, w, 0.25, bg, fg);
                        c.into_texture()
                    }))
                });
                let roof = b.add(move || {
                    material(ts ^ 5, size[0], size[1], 60.0, |s, x, y| {
                        scale(tx::concrete(s, x, y, srgb(0x6a6a68)), 0.9)
                    })
                });
                surfaces.extend(aabb(
                    [it.min[0], it.min[1], KIOSK[5]],
                    it.max,
                    &BoxTextures {
                        sides: fascia,
                        top: Some(roof),
                        bottom: Some(roof),
                    },
                    false,
                ));
            }
            Kind::Bench { back_south } => {
                let concrete = b.add(move || {
                    material(ts, 1.8, 0.45, 100.0, |s, x, y| {
                        tx::concrete(s, x, y, srgb(0xa8a49c))
                    })
                });
                let slats = b.add(move || {
                    material(ts ^ 1, 1.8, 0.5, 100.0, |s, x, y| {
                        let gap = (y / 0.1).fract() < 0.12;
                        if gap {
                            srgb(0x202020)
                        } else {
                            tx::wood(s, x, y, srgb(0x9a6a3a))
                        }
                    })
                });
                let seat_h = 0.45;
                let (y0, y1) = if back_south.is_some() {
                    (it.min[1] + 0.05, it.max[1] - 0.05)
                } else {
                    (it.min[1], it.max[1])
                };
                let seat = BoxTextures {
                    sides: [Some(concrete); 4],
                    top: Some(slats),
                    bottom: None,
                };
                surfaces.extend(aabb(
                    [it.min[0], y0, 0.0],
                    [it.max[0], y1, seat_h],
                    &seat,
                    true,
                ));
                if let Some(south) = back_south {
                    let (by0, by1) = if south {
                        (y0, y0 + 0.08)
                    } else {
                        (y1 - 0.08, y1)
                    };
                    let back = BoxTextures {
                        sides: [Some(slats); 4],
                        top: Some(slats),
                        bottom: None,
                    };
                    surfaces.extend(aabb(
                        [it.min[0], by0, seat_h],
                        [it.max[0], by1, it.max[2]],
                        &back,
                        true,
                    ));
                }
            }
            Kind::Planter => {
                let colour = tx::vpick(&mut r, &[0xb86a48, 0x9a9890, 0x5a5a5a, 0xc8b890], 0.05);
                let side = b.add(move || {
                    material(ts, 1.1, 0.7, 100.0, |s, x, y| {
                        let c = tx::concrete(s, x, y, colour);
                        if y > 0.62 { scale(c, 1.1) } else { c }
                    })
                });
                let top = b.add(move || {
                    material(ts ^ 1, 1.1, 1.1, 100.0, |s, x, y| {
                        let e = x.min(1.1 - x).min(y).min(1.1 - y);
                        if e < 0.06 {
                            return tx::concrete(s, x, y, colour);
                        }
                        let f = tx::fbm(s ^ 2, x * 3.0, y * 3.0, 3);
                        if f > 0.45 {
                            let flower =
                                tx::unit(s ^ 3, (x * 30.0) as i64, (y * 30.0) as i64) > 0.93;
                            if flower {
                                tx::hsv(tx::unit(s ^ 4, (x * 30.0) as i64, 1), 0.8, 0.9)
                            } else {
                                tx::foliage(s, x, y, 0.3)
                            }
                        } else {
                            tx::soil(s, x, y)
                        }
                    })
                });
                surfaces.extend(aabb(
                    it.min,
                    it.max,
                    &BoxTextures {
                        sides: [Some(side); 4],
                        top: Some(top),
                        bottom: None,
                    },
                    true,
                ));
            }
            Kind::Lamp => {
                let metal = b.add(move || {
                    material(ts, 0.14, 4.0, 100.0, |s, x, y| {
                        let c = scale(srgb(0x2a3a32), 0.8 + 0.4 * tx::fbm(s, x * 20.0, y * 3.0, 2));
                        if (y - 0.5).abs() < 0.03 || (y - 2.5).abs() < 0.02 {
                            scale(c, 1.6)
                        } else {
                            c
                        }
                    })
                });
                let head = b.add(move || {
                    material(ts ^ 1, 0.5, 0.3, 100.0, |_, x, y| {
                        let e = x.min(0.5 - x).min(y).min(0.3 - y);
                        if e < 0.03 {
                            srgb(0x2a3a32)
                        } else {
                            srgb(0xe8e4d0)
                        }
                    })
                });
                let light = b.add(|| Texture::filled(4, 4, [1.0, 0.95, 0.8]));
                let [cx, cy] = [0.5 * (it.min[0] + it.max[0]), 0.5 * (it.min[1] + it.max[1])];
                let pole = BoxTextures {
                    sides: [Some(metal); 4],
                    top: None,
                    bottom: None,
                };
                surfaces.extend(aabb(
                    [cx - 0.07, cy - 0.07, 0.0],
                    [cx + 0.07, cy + 0.07, 4.0],
                    &pole,
                    true,
                ));
                let lamp = BoxTextures {
                    sides: [Some(head); 4],
                    top: Some(metal),
                    bottom: Some(light),
                };
                surfaces.extend(aabb(
                    [cx - 0.25, cy - 0.25, 4.0],
                    [cx + 0.25, cy + 0.25, 4.3],
                    &lamp,
                    true,
                ));
            }
            Kind::Bin => {
                let colour = tx::vpick(&mut r, &[0x2f5a3e, 0x5a5e62, 0x2e4a6e, 0x8a6a3a], 0.05);
                let side = b.add(move || {
                    let mut c = Canvas::new(48, 96, 0.5, 0.95);
                    c.shade(|x, y| scale(colour, 0.85 + 0.3 * tx::fbm(ts, x * 10.0, y * 10.0, 2)));
                    c.fill(0.1, 0.5, 0.4, 0.75, srgb(0xe8e8e0));
                    let mut rr = tx::rng(ts, 2);
                    g.word_centred(&mut c, &mut rr, 2, 0.25, 0.55, 0.12, 0.2, colour);
                    c.bevel(0.0, 0.85, 0.5, 0.95, 0.02, true);
                    c.into_texture()
                });
                let top = b.add(move || {
                    material(ts ^ 1, 0.5, 0.5, 100.0, |_, x, y| {
                        let e = x.min(0.5 - x).min(y).min(0.5 - y);
                        if e < 0.08 { colour } else { srgb(0x101010) }
                    })
                });
                surfaces.extend(aabb(
                    it.min,
                    it.max,
                    &BoxTextures {
                        sides: [Some(side); 4],
                        top: Some(top),
                        bottom: None,
                    },
                    true,
                ));
            }
            Kind::Board => {
                let front = b.add(move || info_board(ts, g, size[1], size[2], true));
                let back = b.add(move || info_board(ts ^ 1, g, size[1], size[2], false));
                let edge = b.add(|| Texture::filled(4, 4, [0.05, 0.06, 0.07]));
                // -a faces the courtyard (west).
                let t = BoxTextures {
                    sides: [Some(edge), Some(back), Some(edge), Some(front)],
                    top: Some(edge),
                    bottom: None,
                };
                surfaces.extend(aabb(it.min, it.max, &t, true));
            }
            Kind::Bollard => {
                let tex = b.add(move || {
                    material(ts, 0.2, 0.9, 100.0, |s, x, y| {
                        let band = (y - 0.7).abs() < 0.05;
                        if band {
                            srgb(0xe8e8e0)
                        } else {
                            scale(
                                srgb(0x4a4c4e),
                                0.85 + 0.3 * tx::fbm(s, x * 20.0, y * 5.0, 2),
                            )
                        }
                    })
                });
                surfaces.extend(aabb(
                    it.min,
                    it.max,
                    &BoxTextures {
                        sides: [Some(tex); 4],
                        top: Some(tex),
                        bottom: None,
                    },
                    true,
                ));
            }
        }
    }
    textures.extend(b.build());

    // Late-morning sun from the south-east.
    let az = r.gen_range(125.0f64..155.0).to_radians();
    let el = r.gen_range(45.0f64..55.0).to_radians();
    let sun = Vector3::new(az.sin() * el.cos(), az.cos() * el.cos(), el.sin()).normalize();
    Scene {
        textures,
        surfaces,
        sun,
        sky_horizon: srgb(0xc9d9ea),
        sky_zenith: srgb(0x5d8fd0),
    }
}

fn balcony_front(seed: u64, w: f64, kind: u32, wall: Rgb, frame: Rgb) -> Texture {
    let mut c = Canvas::with_density(w, 1.0, 60.0);
    match kind {
        0 => {
            // Solid masonry parapet.
            c.shade(|x, y| tx::plaster(seed, x, y, lerp(wall, srgb(0xf0ece4), 0.3)));
            c.bevel(0.0, 0.88, w, 1.0, 0.03, true);
            tx::streaks(&mut c, seed ^ 1, 0.0, w, 0.88, 0.6, 0.3);
        }
        1 => {
            // Frosted glass in a metal frame.
            c.shade(|x, y| {
                scale(
                    lerp(srgb(0x8aa0b0), srgb(0xd0dce4), y as f32),
                    0.8 + 0.3 * tx::fbm(seed, x * 2.0, y * 2.0, 2),
                )
            });
            c.fill(0.0, 0.92, w, 1.0, frame);
            c.fill(0.0, 0.0, w, 0.05, frame);
            let mut x = 0.0;
            while x <= w {
                c.fill(x - 0.02, 0.0, x + 0.02, 1.0, frame);
                x += 0.9;
            }
        }
        _ => {
            // Painted metal sheet with perforations.
            let col = scale(frame, 0.9);
            c.shade(|x, y| {
                let hole =
                    ((x / 0.04).fract() - 0.5).powi(2) + ((y / 0.04).fract() - 0.5).powi(2) < 0.06;
                if hole {
                    scale(col, 0.3)
                } else {
                    scale(col, 0.9 + 0.2 * tx::value(seed, x * 20.0, y * 20.0))
                }
            });
            c.fill(0.0, 0.94, w, 1.0, scale(col, 0.7));
        }
    }
    c.into_texture()
}

fn blade_sign(seed: u64, g: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 1);
    let mut c = Canvas::new(64, 80, 0.7, 0.9);
    let (bg, fg) = (
        tx::bright(&mut r),
        if r.gen_bool(0.5) {
            srgb(0xf8f8f4)
        } else {
            srgb(0x181818)
        },
    );
    c.fill(0.0, 0.0, 0.7, 0.9, bg);
    c.ring(0.35, 0.5, 0.22, 0.27, fg, 1.0);
    let gi = r.gen_range(0..g.len());
    g.draw(&mut c, gi, 0.26, 0.38, 0.24, 0.18, 0.0, fg);
    g.word_centred(&mut c, &mut r, 3, 0.35, 0.08, 0.12, 0.18, fg);
    c.into_texture()
}

fn cornice_texture(seed: u64, w: f64, h: f64, trim: Rgb) -> Texture {
    let mut c = Canvas::new(1024, 16, w, h);
    c.shade(|x, y| tx::plaster(seed, x, y, trim));
    c.bevel(0.0, 0.0, w, h, 0.05, true);
    c.region(0.0, 0.0, w, 0.3, |x, y, o| {
        scale(o, 1.0 - 0.2 * tx::fbm(seed ^ 1, x * 0.5, y, 3))
    });
    c.into_texture()
}

fn beam_texture(seed: u64, w: f64, h: f64, stone: Rgb, g: &Glyphs, inscription: bool) -> Texture {
    let mut r = tx::rng(seed, 2);
    let mut c = Canvas::new(2048, ((2048.0 * h / w).round() as usize).max(8), w, h);
    let ash = Ashlar::new(&mut r, w, h, (h, h), (1.2, 2.5), stone, scale(stone, 0.6));
    c.shade(|x, y| ash.at(seed, x, y, 0.01));
    c.bevel(0.0, 0.0, w, h, 0.03, true);
    if inscription {
        let ink = scale(stone, 0.4);
        let mut x = 1.0;
        while x < w - 6.0 {
            let n = r.gen_range(4..12);
            let width =
                g.word_centred(&mut c, &mut r, n, x + n as f64 * 0.2, 0.17, 0.28, 0.14, ink);
            x += width + r.gen_range(1.0..5.0);
        }
    }
    tx::streaks(&mut c, seed ^ 1, 0.0, w, h, 0.3, 0.2);
    c.into_texture()
}

fn roof_top(seed: u64, w: f64, h: f64) -> Texture {
    let mut r = tx::rng(seed, 3);
    let mut c = Canvas::new(128, 1024, w, h);
    c.shade(|x, y| scale(tx::gravel(seed, x * 0.5, y * 0.5), 0.8));
    let mut y = 2.0;
    while y < h - 3.0 {
        let (x0, x1) = (r.gen_range(0.8..1.5), r.gen_range(3.5..4.4));
        c.fill(x0, y, x1, y + 1.4, srgb(0x2a3440));
        c.bevel(x0, y, x1, y + 1.4, 0.06, true);
        y += r.gen_range(4.0..7.0);
    }
    c.fill(0.0, 0.0, 0.15, h, srgb(0x8a8a86));
    c.into_texture()
}

fn ceiling(seed: u64, w: f64, h: f64, stone: Rgb) -> Texture {
    let mut c = Canvas::new(160, 1024, w, h);
    let plaster = lerp(stone, srgb(0xf0ece4), 0.6);
    c.shade(|x, y| tx::plaster(seed, x, y, plaster));
    // Beams over the pillars, lamps between them.
    for i in 0..=9 {
        let y = 3.0 + i as f64 * 3.75 - 3.75;
        c.region(0.0, y - 0.3, w, y + 0.3, |xx, yy, _| {
            scale(tx::concrete(seed ^ 1, xx, yy, stone), 0.8)
        });
        if i < 9 {
            let ly = y + 3.75 * 0.5 + 0.3;
            c.disc(2.6, ly, 0.22, srgb(0x303030));
            c.disc(2.6, ly, 0.17, [1.0, 0.97, 0.85]);
        }
    }
    c.map(|x, y, o| {
        scale(
            o,
            1.0 - 0.25 * ((tx::fbm(seed ^ 2, x * 0.6, y * 0.6, 3) - 0.6) * 3.0).clamp(0.0, 1.0),
        )
    });
    c.into_texture()
}

fn water_texture(seed: u64, w: f64, h: f64, stone: Rgb) -> Texture {
    let mut c = Canvas::new(256, 256, w, h);
    let (cx, cy) = (0.5 * w, 0.5 * h);
    c.shade(|x, y| {
        let rim = x.min(w - x).min(y).min(h - y);
        if rim < 0.25 {
            return tx::concrete(seed, x, y, stone);
        }
        let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
        let ripple = ((d * 14.0 - tx::fbm(seed ^ 1, x * 1.5, y * 1.5, 3) as f64 * 8.0).sin() * 0.5
            + 0.5) as f32;
        let deep = lerp(
            srgb(0x1a4a5a),
            srgb(0x4a8a9a),
            ripple * 0.6 + 0.4 * tx::fbm(seed ^ 2, x * 3.0, y * 3.0, 3),
        );
        let coin = tx::unit(seed ^ 3, (x * 40.0) as i64, (y * 40.0) as i64) > 0.995;
        if coin { srgb(0xb08a30) } else { deep }
    });
    c.into_texture()
}

fn kiosk_side(seed: u64, g: &Glyphs, w: f64, h: f64, front: bool) -> Texture {
    let mut r = tx::rng(seed, 4);
    let mut c = Canvas::new(256, ((256.0 * h / w).round() as usize).max(8), w, h);
    let paint = tx::vpick(&mut r, &[0x2f5a3e, 0x6a2424, 0x2e4a6e, 0xd8c8a0], 0.05);
    c.shade(|x, y| {
        let plank = (x / 0.12).fract() < 0.06;
        scale(
            paint,
            if plank {
                0.6
            } else {
                0.9 + 0.2 * tx::fbm(seed, x * 4.0, y * 0.5, 2)
            },
        )
    });
    if front {
        // Serving hatch with goods and an awning stripe.
        let (x0, x1, y0, y1) = (0.4, w - 0.4, 1.0, 2.2);
        c.fill(x0, y0, x1, y1, srgb(0x2a2420));
        for s in 0..3 {
            let y = y0 + 0.1 + s as f64 * 0.38;
            let mut x = x0 + 0.05;
            while x < x1 - 0.12 {
                let gw = r.gen_range(0.06..0.15);
                let col = tx::bright(&mut r);
                c.fill(x, y, x + gw, y + r.gen_range(0.1..0.3), col);
                x += gw + 0.03;
            }
        }
        c.fill(x0 - 0.05, y0 - 0.1, x1 + 0.05, y0, srgb(0xc0c0b8));
        let (a, bcol) = (tx::bright(&mut r), srgb(0xf4f4f0));
        c.region(0.0, y1, w, y1 + 0.35, |x, _, _| {
            if ((x / 0.25).floor() as i64) & 1 == 0 {
                a
            } else {
                bcol
            }
        });
    } else if r.gen_bool(0.5) {
        tx::poster(&mut c, &mut r, g, 0.3, 0.6, w - 0.6, (w - 0.6) * 0.7);
    } else {
        c.fill(0.5, 0.0, 1.3, 2.1, scale(paint, 0.7));
        c.bevel(0.5, 0.0, 1.3, 2.1, 0.03, true);
        tx::graffiti(&mut c, &mut r, g, 1.4, 0.3, (w - 1.5).max(0.3), 1.0);
    }
    c.into_texture()
}

fn info_board(seed: u64, g: &Glyphs, w: f64, h: f64, map: bool) -> Texture {
    let mut r = tx::rng(seed, 5);
    let mut c = Canvas::new(128, 160, w, h);
    c.shade(|x, y| {
        scale(
            srgb(0x1e2a36),
            0.9 + 0.2 * tx::value(seed, x * 10.0, y * 10.0),
        )
    });
    if map {
        let (x0, y0, x1, y1) = (0.1, 0.7, w - 0.1, 2.1);
        c.fill(x0, y0, x1, y1, srgb(0xf0ece0));
        for _ in 0..14 {
            let (bx, by) = (r.gen_range(x0..x1 - 0.2), r.gen_range(y0..y1 - 0.2));
            let col = tx::vpick(&mut r, &[0xd8c8a8, 0xa8c898, 0x98b8d8, 0xe8b8a8], 0.05);
            c.fill(
                bx,
                by,
                bx + r.gen_range(0.1..0.4),
                by + r.gen_range(0.1..0.3),
                col,
            );
        }
        for _ in 0..5 {
            let pts: Vec<(f64, f64)> = (0..4)
                .map(|_| (r.gen_range(x0..x1), r.gen_range(y0..y1)))
                .collect();
            c.polyline(&pts, 0.015, srgb(0xc03030), 1.0);
        }
        c.disc(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.04, srgb(0xe02020));
        g.line(&mut c, &mut r, x0, x1, y1 + 0.05, 0.1, 0.18, srgb(0xf0f0f0));
    } else {
        tx::poster(&mut c, &mut r, g, 0.1, 0.8, 0.75, 1.1);
        tx::poster(&mut c, &mut r, g, 0.95, 0.9, 0.75, 1.0);
    }
    c.into_texture()
}

// ---------------------------------------------------------------------------------------
// Pedestrians

/// A few pedestrians (0-4) for one capture image: standing on the ground inside the
/// courtyard, clear of pillars and objects, mostly in front of the camera at 2-25 m
/// (horizontal distance), never closer than 1.5 m to the camera position. Each is three
/// boxes (legs, torso, head) textured from `TORSO_TEXTURES`, `LEG_TEXTURES` and
/// `HEAD_TEXTURES` of a scene from `build`, marked `detail = true`.
pub fn pedestrians(scene: &Scene, camera: &Pose, rng: &mut impl Rng) -> Vec<Surface> {
    assert!(
        scene.textures.len() >= HEAD_TEXTURES.end,
        "not an atrium scene: too few textures"
    );
    let forward = camera.rotation * Vector3::z();
    let heading = if forward.x.hypot(forward.y) > 1e-6 {
        forward.y.atan2(forward.x)
    } else {
        rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)
    };
    let count = rng.gen_range(0..=4);
    let mut out = Vec::new();
    let mut placed: Vec<Vector2<f64>> = Vec::new();
    for _ in 0..count {
        for _try in 0..20 {
            let ahead = rng.gen_bool(0.85);
            let a = heading
                + if ahead {
                    rng.gen_range(-0.55..0.55)
                } else {
                    rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)
                };
            let d = rng.gen_range(2.0..25.0);
            let p = Vector2::new(
                camera.position.x + d * a.cos(),
                camera.position.y + d * a.sin(),
            );
            let foot = Vector3::new(p.x, p.y, 1.0);
            if !is_free(&foot, 0.35)
                || (foot.xy() - camera.position.xy()).norm() < 1.5
                || (Vector3::new(p.x, p.y, 0.0) - camera.position).norm() < 1.5
            {
                continue;
            }
            if placed.iter().any(|q| (q - p).norm() < 0.7) {
                continue;
            }
            placed.push(p);
            let height = rng.gen_range(1.55..1.92);
            let yaw = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let torso = TORSO_TEXTURES.start + rng.gen_range(0..TORSO_TEXTURES.len());
            let legs = LEG_TEXTURES.start + rng.gen_range(0..LEG_TEXTURES.len());
            let head = HEAD_TEXTURES.start + rng.gen_range(0..HEAD_TEXTURES.len());
            let (lh, th, hh) = (0.47 * height, 0.37 * height, 0.16 * height);
            let girth = rng.gen_range(0.9..1.15);
            let bt = |t: usize| BoxTextures {
                sides: [Some(t); 4],
                top: Some(t),
                bottom: None,
            };
            out.extend(yawed_box(
                p,
                0.0,
                [0.22 * girth, 0.34 * girth, lh],
                yaw,
                &bt(legs),
                true,
            ));
            out.extend(yawed_box(
                p,
                lh,
                [0.26 * girth, 0.44 * girth, th],
                yaw,
                &bt(torso),
                true,
            ));
            out.extend(yawed_box(
                p,
                lh + th,
                [0.21, 0.19, hh],
                yaw,
                &bt(head),
                true,
            ));
            break;
        }
    }
    out
}
