//! Seed 002's object scene: a red cuboid on textured ground in an urban setting, seen from
//! a quadrotor camera at varying heights and angles, sometimes partly hidden by poles and
//! boxes. The static scene (`build`) holds the ground, buildings and clutter; the cuboid
//! and the occluders of one view are dynamic surfaces from `sample`.
//!
//! World axes: metres, z up. The cuboid's centre lies in [-3, 3] x [-3, 3]; cameras stand
//! within 12.5 m of the origin; static clutter stays beyond 14 m.

use std::ops::Range;

use nalgebra::{Unit, UnitQuaternion, Vector2, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::atrium::{BoxTextures, Builder, FacadeSpec, Material, facade, yawed_box};
use super::texture::{self as tx, Canvas, Glyphs, Rgb, pick, scale, srgb, vary};
use super::{Scene, Surface, Texture};
use crate::geometry::Camera;
use crate::geometry::Pose;

/// How the cuboid is painted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Cuboid {
    /// Red with a marked front end (see [`ObjectLabel::theta_deg`]), so that theta is
    /// learnable over the whole circle.
    #[default]
    Marked,
    /// Seed 002's object: plain red all over, so that theta and theta + 180 degrees look
    /// the same.
    Plain,
}

/// The cuboid: length along its long axis, width, height (metres).
pub const CUBOID: [f64; 3] = [1.0, 0.5, 0.4];
/// `Sample::dynamic` starts with the cuboid's faces, in `atrium::cuboid` order: the side
/// with outward normal -b, the front end (+a, the marked end), the side +b, the back end
/// (-a), the top (its `u` points along the long axis towards the front end).
pub const CUBOID_FACES: usize = 5;
/// Textures of the cuboid's faces (first in `Scene::textures`, in face order) and of the
/// occluders (pole, crate, cardboard, concrete block, striped barrier).
pub const CUBOID_TEXTURES: Range<usize> = 0..5;
pub const OCCLUDER_TEXTURES: Range<usize> = 5..10;
/// The cuboid's centre is drawn in [-OBJECT_AREA, OBJECT_AREA]^2.
pub const OBJECT_AREA: f64 = 3.0;
/// Horizontal field of view that `sample` composes its views for (seed 002: 640 x 360).
pub const HFOV_DEG: f64 = 70.0;

/// The camera that `sample` frames its views for: 640 x 360, 70 degrees horizontal field
/// of view. Any camera with the same aspect and field of view (any resolution) sees the
/// object's centre inside the image.
pub fn camera() -> Camera {
    Camera::from_hfov(640, 360, HFOV_DEG)
}

/// The label of one view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectLabel {
    /// The cuboid's centre in the camera frame (OpenCV axes: x right, y down, z forward),
    /// metres.
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// The cuboid's yaw relative to the camera's heading, degrees in [-180, 180): the angle
    /// about world +z (anticlockwise seen from above, so positive turns towards the
    /// camera's left) from the camera's horizontal forward direction (its optical axis
    /// projected on the ground plane) to the cuboid's long axis pointing from its centre to
    /// its marked front end. 0: the marked end points straight ahead, away from the camera.
    ///
    /// The front end is marked so that theta is learnable over the whole circle: its end
    /// face is near-black with a red rim, the last 18% of the length of both long sides and
    /// of the top is near-black, and the top carries a white arrow pointing to the front.
    pub theta_deg: f64,
}

/// One view: the camera pose, the surfaces present only in this view (the cuboid's
/// `CUBOID_FACES` faces first, then occluders) and the label.
#[derive(Debug, Clone)]
pub struct Sample {
    pub camera: Pose,
    pub dynamic: Vec<Surface>,
    pub label: ObjectLabel,
}

/// `deg` wrapped into [-180, 180).
pub fn wrap_deg(deg: f64) -> f64 {
    let w = (deg + 180.0).rem_euclid(360.0) - 180.0;
    if w >= 180.0 { -180.0 } else { w }
}

/// The yaw (radians, from world +x towards +y) of a pose's optical axis projected on the
/// ground plane.
pub fn heading(pose: &Pose) -> f64 {
    let f = pose.rotation * Vector3::z();
    f.y.atan2(f.x)
}

/// Where the camera stands relative to the cuboid's centre and how it frames it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewpoint {
    /// Horizontal distance from the centre, metres.
    pub distance: f64,
    /// Direction from the centre to the camera, radians from world +x towards +y.
    pub azimuth: f64,
    /// Camera height above the ground, metres.
    pub height: f64,
    /// Where the centre lands in the image, as fractions of its width and height.
    pub pixel: [f64; 2],
    /// Roll about the ray through that pixel, degrees.
    pub roll_deg: f64,
}

impl Viewpoint {
    /// 1.8-8 m away, 0.5-3 m high, the centre anywhere in the central 84% x 76% of the
    /// image, rolled by up to 6 degrees.
    pub fn draw(rng: &mut impl Rng) -> Self {
        Viewpoint {
            distance: rng.gen_range(1.8..8.0),
            azimuth: rng.gen_range(0.0..std::f64::consts::TAU),
            height: rng.gen_range(0.5..3.0),
            pixel: [rng.gen_range(0.08..0.92), rng.gen_range(0.12..0.88)],
            roll_deg: rng.gen_range(-6.0..6.0),
        }
    }

    /// The camera pose: aimed so that `centre` lands at `pixel` of `camera()`, then rolled
    /// about that ray.
    pub fn pose(&self, centre: &Vector3<f64>) -> Pose {
        let eye = Vector3::new(
            centre.x + self.distance * self.azimuth.cos(),
            centre.y + self.distance * self.azimuth.sin(),
            self.height,
        );
        let cam = camera();
        let (px, py) = (
            self.pixel[0] * cam.width as f64,
            self.pixel[1] * cam.height as f64,
        );
        let ray = Vector3::new((px - cam.cx) / cam.fx, (py - cam.cy) / cam.fy, 1.0).normalize();
        let base = Pose::look_at(eye, *centre, Vector3::z());
        let to_axis = UnitQuaternion::rotation_between(&ray, &Vector3::z())
            .unwrap_or_else(UnitQuaternion::identity);
        let roll =
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(ray), self.roll_deg.to_radians());
        Pose::new(eye, base.rotation * to_axis * roll)
    }

    /// The viewpoint a fraction `t` of the way from `self` to `to` (the azimuth the short
    /// way round).
    pub fn towards(&self, to: &Viewpoint, t: f64) -> Viewpoint {
        let lerp = |a: f64, b: f64| a + t * (b - a);
        let turn = (to.azimuth - self.azimuth + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        Viewpoint {
            distance: lerp(self.distance, to.distance),
            azimuth: self.azimuth + t * turn,
            height: lerp(self.height, to.height),
            pixel: [
                lerp(self.pixel[0], to.pixel[0]),
                lerp(self.pixel[1], to.pixel[1]),
            ],
            roll_deg: lerp(self.roll_deg, to.roll_deg),
        }
    }
}

fn draw_centre(rng: &mut impl Rng) -> Vector3<f64> {
    Vector3::new(
        rng.gen_range(-OBJECT_AREA..OBJECT_AREA),
        rng.gen_range(-OBJECT_AREA..OBJECT_AREA),
        0.5 * CUBOID[2],
    )
}

/// The view of the cuboid at `centre` with world yaw `yaw` (radians) from `pose`, with
/// `occluders` (surfaces) added after its faces.
fn view(pose: Pose, centre: Vector3<f64>, yaw: f64, occluders: Vec<Surface>) -> Sample {
    let [side_minus, front, side_plus, back, top] =
        std::array::from_fn(|k| CUBOID_TEXTURES.start + k);
    let t = BoxTextures {
        sides: [Some(side_minus), Some(front), Some(side_plus), Some(back)],
        top: Some(top),
        bottom: None,
    };
    let mut dynamic = yawed_box(centre.xy(), 0.0, CUBOID, yaw, &t, true);
    debug_assert_eq!(dynamic.len(), CUBOID_FACES);
    dynamic.extend(occluders);
    let c = pose.world_to_camera(&centre);
    Sample {
        camera: pose,
        dynamic,
        label: ObjectLabel {
            x: c.x,
            y: c.y,
            z: c.z,
            theta_deg: wrap_deg((yaw - heading(&pose)).to_degrees()),
        },
    }
}

/// One view of the cuboid (see the module documentation): a camera at a [`Viewpoint::draw`]
/// from the cuboid; the cuboid at yaw theta (0 when `!rotate`, uniform in [-180, 180) when
/// `rotate`); in 45% of the views one or two occluders (poles or boxes) stand partly
/// between camera and cuboid.
pub fn sample(scene: &Scene, rotate: bool, rng: &mut impl Rng) -> Sample {
    assert!(
        scene.textures.len() >= OCCLUDER_TEXTURES.end,
        "not a quadrotor scene: too few textures"
    );
    let centre = draw_centre(rng);
    let pose = Viewpoint::draw(rng).pose(&centre);
    let theta = if rotate {
        rng.gen_range(-180.0..180.0)
    } else {
        0.0
    };
    let yaw = heading(&pose) + f64::to_radians(theta);
    let occluders = occluders(pose.position, centre, rng);
    view(pose, centre, yaw, occluders)
}

/// One flight of `frames` views in video order (seed 002's "sequential format"): the cuboid
/// stays where it is, at a yaw uniform over the circle, while the camera moves steadily
/// from one [`Viewpoint::draw`] to another whose azimuth is at most 90 degrees away
/// (closer, higher, turning), as a quadrotor circling and climbing would. No occluders: a
/// pole placed for one view would stand in the flight path of the next.
pub fn flight(scene: &Scene, frames: usize, rng: &mut impl Rng) -> Vec<Sample> {
    assert!(
        scene.textures.len() >= OCCLUDER_TEXTURES.end,
        "not a quadrotor scene: too few textures"
    );
    let centre = draw_centre(rng);
    let yaw = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
    let from = Viewpoint::draw(rng);
    let mut to = Viewpoint::draw(rng);
    to.azimuth = from.azimuth + rng.gen_range(-0.5..0.5) * std::f64::consts::PI;
    (0..frames)
        .map(|k| {
            let t = k as f64 / (frames.max(2) - 1) as f64;
            view(from.towards(&to, t).pose(&centre), centre, yaw, Vec::new())
        })
        .collect()
}

/// One or two occluders (poles or boxes) partly between `eye` and `centre`, in 45% of calls.
fn occluders(eye: Vector3<f64>, centre: Vector3<f64>, rng: &mut impl Rng) -> Vec<Surface> {
    let mut dynamic = Vec::new();
    if rng.gen_bool(0.45) {
        let wanted = rng.gen_range(1..=2);
        let mut placed = 0;
        let line = centre.xy() - eye.xy();
        let across = Vector2::new(-line.y, line.x).normalize();
        let object_radius = 0.5 * CUBOID[0].hypot(CUBOID[1]);
        for _ in 0..20 {
            if placed == wanted {
                break;
            }
            let pole = rng.gen_bool(0.5);
            let size: [f64; 3] = if pole {
                let w = rng.gen_range(0.08..0.16);
                [w, w, rng.gen_range(1.2..3.2)]
            } else {
                [
                    rng.gen_range(0.3..0.7),
                    rng.gen_range(0.3..0.7),
                    rng.gen_range(0.3..1.0),
                ]
            };
            let radius = 0.5 * size[0].hypot(size[1]);
            let f = rng.gen_range(0.3..0.75);
            let at = eye.xy() + line * f + across * rng.gen_range(-0.7..0.7);
            if (at - centre.xy()).norm() < object_radius + radius + 0.05
                || (at - eye.xy()).norm() < radius + 0.5
            {
                continue;
            }
            let tex = if pole {
                OCCLUDER_TEXTURES.start
            } else {
                OCCLUDER_TEXTURES.start + rng.gen_range(1..OCCLUDER_TEXTURES.len())
            };
            let bt = BoxTextures {
                sides: [Some(tex); 4],
                top: Some(tex),
                bottom: None,
            };
            dynamic.extend(yawed_box(
                at,
                0.0,
                size,
                rng.gen_range(0.0..std::f64::consts::PI),
                &bt,
                true,
            ));
            placed += 1;
        }
    }

    dynamic
}

// ---------------------------------------------------------------------------------------
// Textures

const RED: u32 = 0xc41c1c;
const MARK: f64 = 0.18;

/// A face of the cuboid, `w` x `h` metres; `mark` is the range of s (0..1) painted dark.
fn cuboid_face(
    seed: u64,
    w: f64,
    h: f64,
    mark: Option<(f64, f64)>,
    arrow: bool,
    end: bool,
) -> Texture {
    let mut c = Canvas::with_density(w, h, 200.0);
    let red = srgb(RED);
    let dark = srgb(0x1c1a1a);
    c.shade(|x, y| {
        let s = x / w;
        let edge = (x.min(w - x).min(y).min(h - y) / 0.02).min(1.0) as f32;
        let base = if end {
            if x.min(w - x).min(y).min(h - y) < 0.05 {
                red
            } else {
                dark
            }
        } else {
            red
        };
        let base = match mark {
            Some((a, b)) if s >= a && s <= b => dark,
            _ => base,
        };
        scale(
            base,
            (0.8 + 0.2 * edge) * (0.94 + 0.12 * tx::fbm(seed, x * 8.0, y * 8.0, 3)),
        )
    });
    if arrow {
        // Pointing to +s (the front), centred on the top.
        let white = srgb(0xf0f0ea);
        let (y0, len) = (0.5 * h, 0.45 * w);
        let x0 = 0.5 * w - 0.5 * len;
        c.segment((x0, y0), (x0 + len, y0), 0.05, white, 1.0);
        c.segment(
            (x0 + len, y0),
            (x0 + len - 0.12, y0 + 0.1),
            0.05,
            white,
            1.0,
        );
        c.segment(
            (x0 + len, y0),
            (x0 + len - 0.12, y0 - 0.1),
            0.05,
            white,
            1.0,
        );
    }
    c.into_texture()
}

fn occluder_texture(kind: usize, seed: u64) -> Texture {
    let mut c = Canvas::new(64, 128, 0.5, 1.0);
    match kind {
        0 => c.shade(|x, y| {
            let band = ((y / 0.25).floor() as i64) % 4 == 0;
            if band {
                srgb(0xe8e8e0)
            } else {
                scale(
                    srgb(0x8a8e90),
                    0.85 + 0.3 * tx::fbm(seed, x * 20.0, y * 4.0, 2),
                )
            }
        }),
        1 => c.shade(|x, y| {
            let plank = (y / 0.12).fract() < 0.07 || !(0.03..=0.47).contains(&x);
            let w = tx::wood(seed, x, y, srgb(0xb08a5a));
            if plank { scale(w, 0.55) } else { w }
        }),
        2 => c.shade(|x, y| {
            let tape = (x - 0.25).abs() < 0.04;
            let base = scale(
                srgb(0xb89a6a),
                0.9 + 0.15 * tx::fbm(seed, x * 6.0, y * 6.0, 3),
            );
            if tape { scale(base, 1.2) } else { base }
        }),
        3 => c.shade(|x, y| tx::concrete(seed, x, y, srgb(0xa0a09a))),
        _ => c.shade(|x, y| {
            let stripe = (((x + y) / 0.2).floor() as i64) & 1 == 0;
            scale(
                if stripe {
                    srgb(0xd02020)
                } else {
                    srgb(0xf0f0ea)
                },
                0.9 + 0.1 * tx::value(seed, x * 20.0, y * 20.0),
            )
        }),
    }
    c.into_texture()
}

/// The central 24 x 24 m ground: a paved plaza and a car park with markings, a grass
/// strip and a sidewalk, with patches, cracks, stains and manholes.
fn centre_ground(seed: u64, glyphs: &Glyphs) -> Texture {
    let mut r = tx::rng(seed, 1);
    let half = 12.0;
    let mut c = Canvas::new(2048, 2048, 2.0 * half, 2.0 * half);
    let tile = tx::vpick(&mut r, &[0xb0aca4, 0xa89c8c, 0x9c9ca0], 0.05);
    let tile2 = tx::vpick(&mut r, &[0x8a6a5a, 0x6a6a70, 0xc0b8a8], 0.05);
    let s = seed;
    let texel = c.texel();
    c.shade(|x, y| {
        let (wx, wy) = (x - half, y - half);
        let zone = tx::fbm(s ^ 1, wx * 0.05, wy * 0.05, 2);
        if wy > 7.0 + 0.6 * (zone as f64 - 0.5) {
            return tx::grass(s ^ 2, wx, wy);
        }
        if wy > 5.0 {
            // Sidewalk of square tiles.
            let (i, j) = ((wx / 0.3).floor() as i64, (wy / 0.3).floor() as i64);
            let sd = tx::band_sd((wx / 0.3).rem_euclid(1.0) * 0.3, 0.009, 0.3).min(tx::band_sd(
                (wy / 0.3).rem_euclid(1.0) * 0.3,
                0.009,
                0.3,
            ));
            let base = if tx::hash2(s ^ 3, i, j).is_multiple_of(7) {
                tile2
            } else {
                tile
            };
            return tx::joint(
                scale(base, 0.85 + 0.3 * tx::unit(s ^ 4, i, j)),
                srgb(0x5a5856),
                sd,
                texel,
            );
        }
        if wx < -4.5 {
            // Herringbone-ish pavers.
            let j = (wy / 0.1).floor() as i64;
            let shift = if j & 1 == 0 { 0.0 } else { 0.1 };
            let i = ((wx + shift) / 0.2).floor() as i64;
            let sd = tx::band_sd(((wx + shift) / 0.2).rem_euclid(1.0) * 0.2, 0.012, 0.2)
                .min(tx::band_sd((wy / 0.1).rem_euclid(1.0) * 0.1, 0.01, 0.1));
            return tx::joint(
                scale(tile2, 0.75 + 0.45 * tx::unit(s ^ 5, i, j)),
                srgb(0x4a4642),
                sd,
                texel,
            );
        }
        let a = tx::asphalt(s ^ 6, wx, wy);
        let patch = tx::fbm(s ^ 7, wx * 0.3, wy * 0.3, 3);
        if patch > 0.66 { scale(a, 0.75) } else { a }
    });
    // Parking bays: white lines every 2.5 m along y = -9 .. -4 and 0 .. 4.5 (metres from
    // the centre), offset so that no two views see the same arrangement.
    let white = srgb(0xe8e8e0);
    for row in [(-9.5, -4.5), (-0.5, 4.5)] {
        let mut x = -4.0 + r.gen_range(0.0..1.0);
        while x < half - 0.5 {
            let fade = r.gen_range(0.5..0.95);
            c.segment(
                (x + half, row.0 + half),
                (x + half, row.1 + half),
                0.1,
                white,
                fade,
            );
            if r.gen_bool(0.25) {
                let gi = r.gen_range(0..glyphs.len());
                glyphs.draw(
                    &mut c,
                    gi,
                    x + half + 0.8,
                    row.0 + half + 0.6,
                    0.8,
                    0.12,
                    0.0,
                    white,
                );
            }
            x += r.gen_range(2.4..2.7);
        }
    }
    c.segment(
        (-4.5 + half, -2.5 + half),
        (half, -2.5 + half),
        0.12,
        srgb(0xe0b020),
        0.9,
    );
    for _ in 0..6 {
        let (mx, my) = (r.gen_range(1.0..23.0), r.gen_range(1.0..17.0));
        let rad = r.gen_range(0.3..0.36);
        tx::manhole(&mut c, &mut r, glyphs, mx, my, rad);
    }
    for _ in 0..40 {
        let (cx, cy) = (r.gen_range(0.5..23.5), r.gen_range(0.5..23.5));
        let (ax, ay) = (r.gen_range(0.2..1.4), r.gen_range(0.2..1.0));
        let k = r.gen_range(0.1..0.35);
        let s2: u64 = r.r#gen();
        c.region(cx - ax, cy - ay, cx + ax, cy + ay, |x, y, o| {
            let d = ((x - cx) / ax).powi(2) + ((y - cy) / ay).powi(2);
            if d < 0.4 + 0.8 * tx::fbm(s2, x * 2.0, y * 2.0, 4) as f64 {
                scale(o, 1.0 - k)
            } else {
                o
            }
        });
    }
    for _ in 0..70 {
        let mut p = (r.gen_range(0.5..23.5), r.gen_range(0.5..23.5));
        let mut a: f64 = r.gen_range(0.0..std::f64::consts::TAU);
        let mut pts = vec![p];
        for _ in 0..r.gen_range(3..14) {
            a += r.gen_range(-0.7..0.7);
            let l = r.gen_range(0.05..0.4);
            p = (p.0 + l * a.cos(), p.1 + l * a.sin());
            pts.push(p);
        }
        c.polyline(&pts, 0.015, srgb(0x1e1e1e), 0.8);
    }
    c.into_texture()
}

fn outer_ground(seed: u64, w: f64, h: f64, x0: f64, y0: f64) -> Texture {
    let mut c = Canvas::with_density(w, h, 9.0);
    c.shade(|x, y| {
        let (wx, wy) = (x + x0, y + y0);
        let z = tx::fbm(seed, wx * 0.03, wy * 0.03, 3);
        let road = (wx.abs() - 16.0).abs() < 3.5 || (wy.abs() - 16.0).abs() < 3.5;
        if road {
            tx::asphalt(seed ^ 1, wx, wy)
        } else if z > 0.5 {
            tx::grass(seed ^ 2, wx, wy)
        } else {
            scale(tx::soil(seed ^ 3, wx, wy), 1.3)
        }
    });
    c.into_texture()
}

fn car_texture(seed: u64, w: f64, h: f64, side: bool) -> Texture {
    let mut r = tx::rng(seed, 2);
    let paint = tx::hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.0..0.8),
        r.gen_range(0.2..0.9),
    );
    let mut c = Canvas::with_density(w, h, 60.0);
    c.shade(|x, y| scale(paint, 0.9 + 0.2 * tx::fbm(seed, x * 2.0, y * 2.0, 2)));
    let glass = srgb(0x2a3440);
    if side {
        c.fill(0.2 * w, 0.62 * h, 0.8 * w, 0.92 * h, glass);
        c.fill(0.49 * w, 0.62 * h, 0.51 * w, 0.92 * h, scale(paint, 0.6));
        for wx in [0.2 * w, 0.8 * w] {
            c.disc(wx, 0.18 * h, 0.3, srgb(0x141414));
            c.disc(wx, 0.18 * h, 0.15, srgb(0x9a9a9a));
        }
    } else {
        c.fill(0.1 * w, 0.6 * h, 0.9 * w, 0.9 * h, glass);
        c.disc(0.15 * w, 0.4 * h, 0.08, srgb(0xf0f0d0));
        c.disc(0.85 * w, 0.4 * h, 0.08, srgb(0xf0f0d0));
        c.fill(0.35 * w, 0.15 * h, 0.65 * w, 0.27 * h, srgb(0xf0f0f0));
    }
    c.into_texture()
}

/// Builds the quadrotor scene for `seed`: ground, buildings on a ring 30-50 m out, and
/// clutter (cars, crates, trees, walls) 14-28 m from the origin. The cuboid and occluders
/// are not in it (see `sample`), only their textures.
pub fn build(seed: u64, cuboid: Cuboid) -> Scene {
    let glyphs = Glyphs::new(tx::derive(seed, 0x62), 48);
    let g = &glyphs;
    let mut r = tx::rng(seed, 0x5d);
    let mut b = Builder::new(0);
    let (l, w, h) = (CUBOID[0], CUBOID[1], CUBOID[2]);
    let cs = tx::derive(seed, 1);
    let marked = cuboid == Cuboid::Marked;
    let mark = |range: (f64, f64)| marked.then_some(range);
    b.add(move || cuboid_face(cs, l, h, mark((1.0 - MARK, 1.0)), false, false));
    b.add(move || cuboid_face(cs ^ 1, w, h, None, false, marked));
    b.add(move || cuboid_face(cs ^ 2, l, h, mark((0.0, MARK)), false, false));
    b.add(move || cuboid_face(cs ^ 3, w, h, None, false, false));
    b.add(move || cuboid_face(cs ^ 4, l, w, mark((1.0 - MARK, 1.0)), marked, false));
    for k in 0..5 {
        b.add(move || occluder_texture(k, tx::derive(seed, 10 + k as u64)));
    }
    let mut surfaces = Vec::new();
    let half = 12.0;
    let ground = b.add(move || centre_ground(tx::derive(seed, 20), g));
    surfaces.push(Surface {
        origin: Vector3::new(-half, -half, 0.0),
        u: Vector3::new(2.0 * half, 0.0, 0.0),
        v: Vector3::new(0.0, 2.0 * half, 0.0),
        texture: ground,
        detail: false,
    });
    let far = 60.0;
    for (k, (x0, y0, x1, y1)) in [
        (-far, -far, far, -half),
        (-far, half, far, far),
        (-far, -half, -half, half),
        (half, -half, far, half),
    ]
    .into_iter()
    .enumerate()
    {
        let os = tx::derive(seed, 30 + k as u64);
        let t = b.add(move || outer_ground(os, x1 - x0, y1 - y0, x0, y0));
        surfaces.push(Surface {
            origin: Vector3::new(x0, y0, 0.0),
            u: Vector3::new(x1 - x0, 0.0, 0.0),
            v: Vector3::new(0.0, y1 - y0, 0.0),
            texture: t,
            detail: false,
        });
    }

    // Buildings facing the origin.
    let materials = [
        Material::Plaster,
        Material::Brick,
        Material::Stone,
        Material::Panels,
    ];
    let n_buildings = 7;
    let start: f64 = r.gen_range(0.0..std::f64::consts::TAU);
    for k in 0..n_buildings {
        let a = start
            + k as f64 * std::f64::consts::TAU / n_buildings as f64
            + r.gen_range(-0.15..0.15);
        let dist = r.gen_range(32.0..48.0);
        let (bw, bd, bh) = (
            r.gen_range(14.0..24.0),
            r.gen_range(8.0..14.0),
            r.gen_range(9.0..19.0),
        );
        let centre = Vector2::new((dist + 0.5 * bd) * a.cos(), (dist + 0.5 * bd) * a.sin());
        let yaw = a + std::f64::consts::FRAC_PI_2;
        let mut faces = [None; 4];
        for (side, width, tex_w) in [(2usize, bw, 512usize), (1, bd, 256), (3, bd, 256)] {
            let spec = FacadeSpec {
                width,
                height: bh,
                tex_w,
                tex_h: ((tex_w as f64 * bh / width).round() as usize).clamp(64, 1024),
                material: pick(&mut r, &materials),
                seed: tx::derive(seed, 100 + (k * 4 + side) as u64),
                door_at: None,
                floors: Some((((bh - 5.5) / 3.1).round() as usize).max(1)),
            };
            faces[side] = Some(b.add(move || facade(&spec, g).0));
        }
        let roof_seed = tx::derive(seed, 200 + k as u64);
        let roof = b.add(move || {
            let mut c = Canvas::new(64, 64, 1.0, 1.0);
            c.shade(|x, y| tx::concrete(roof_seed, x * 10.0, y * 10.0, srgb(0x5a5a58)));
            c.into_texture()
        });
        let t = BoxTextures {
            sides: [faces[0].or(Some(roof)), faces[1], faces[2], faces[3]],
            top: Some(roof),
            bottom: None,
        };
        surfaces.extend(yawed_box(centre, 0.0, [bw, bd, bh], yaw, &t, false));
    }

    // Clutter in a ring 14-28 m out.
    let mut spots: Vec<Vector2<f64>> = Vec::new();
    let mut tries = 0;
    while spots.len() < 22 && tries < 1000 {
        tries += 1;
        let a: f64 = r.gen_range(0.0..std::f64::consts::TAU);
        let d = r.gen_range(14.5..28.0);
        let p = Vector2::new(d * a.cos(), d * a.sin());
        if spots.iter().any(|q| (q - p).norm() < 5.0) {
            continue;
        }
        spots.push(p);
    }
    for (k, p) in spots.into_iter().enumerate() {
        let ks = tx::derive(seed, 300 + k as u64);
        let yaw = r.gen_range(0.0..std::f64::consts::PI);
        match r.gen_range(0..5) {
            0 => {
                let (cl, cw, ch) = (
                    r.gen_range(3.8..4.6),
                    r.gen_range(1.7..1.9),
                    r.gen_range(1.35..1.6),
                );
                let side = b.add(move || car_texture(ks, cl, ch, true));
                let end = b.add(move || car_texture(ks, cw, ch, false));
                let top = b.add(move || car_texture(ks ^ 1, cl, cw, false));
                let t = BoxTextures {
                    sides: [Some(side), Some(end), Some(side), Some(end)],
                    top: Some(top),
                    bottom: None,
                };
                surfaces.extend(yawed_box(p, 0.0, [cl, cw, ch], yaw, &t, true));
            }
            1 => {
                let kind = r.gen_range(1..4);
                let t = b.add(move || occluder_texture(kind, ks));
                let s = r.gen_range(0.6..1.4);
                surfaces.extend(yawed_box(
                    p,
                    0.0,
                    [s, s, s],
                    yaw,
                    &BoxTextures::all(t),
                    true,
                ));
            }
            2 => {
                let trunk = b.add(move || {
                    let mut c = Canvas::new(32, 128, 0.3, 3.0);
                    c.shade(|x, y| {
                        scale(
                            srgb(0x5a4030),
                            0.7 + 0.5 * tx::fbm(ks, x * 20.0, y * 3.0, 3),
                        )
                    });
                    c.into_texture()
                });
                let crown = b.add(move || {
                    let mut c = Canvas::new(256, 256, 4.0, 4.0);
                    c.shade(|x, y| tx::foliage(ks, x, y, 0.4));
                    c.into_texture()
                });
                surfaces.extend(yawed_box(
                    p,
                    0.0,
                    [0.3, 0.3, 3.0],
                    yaw,
                    &BoxTextures::all(trunk),
                    true,
                ));
                let cs = r.gen_range(2.5..4.0);
                surfaces.extend(yawed_box(
                    p,
                    2.5,
                    [cs, cs, r.gen_range(2.5..4.0)],
                    yaw,
                    &BoxTextures::all(crown),
                    true,
                ));
            }
            3 => {
                let len = r.gen_range(4.0..9.0);
                let wh = r.gen_range(1.0..2.2);
                let wall = b.add(move || {
                    let mut c = Canvas::with_density(len, wh, 50.0);
                    let mut rr = tx::rng(ks, 3);
                    let b = tx::Bricks {
                        length: 0.24,
                        course: 0.08,
                        joint: 0.012,
                        brick: vary(&mut rr, srgb(0x9b4a35), 0.1),
                        mortar: srgb(0xb8b0a0),
                        dark: 0.05,
                    };
                    c.shade(|x, y| tx::brick(ks, x, y, &b, 0.02));
                    if rr.gen_bool(0.6) {
                        tx::graffiti(
                            &mut c,
                            &mut rr,
                            g,
                            0.3,
                            0.2,
                            (len - 0.6).min(3.5),
                            (wh - 0.3).min(1.0),
                        );
                    }
                    tx::poster(
                        &mut c,
                        &mut rr,
                        g,
                        len - 1.2,
                        0.3,
                        0.6,
                        0.6_f64.min(wh - 0.4).max(0.2),
                    );
                    c.into_texture()
                });
                surfaces.extend(yawed_box(
                    p,
                    0.0,
                    [len, 0.3, wh],
                    yaw,
                    &BoxTextures::all(wall),
                    true,
                ));
            }
            _ => {
                let colour: Rgb =
                    tx::vpick(&mut r, &[0x2f5a3e, 0x2e4a6e, 0x8a3a2a, 0x6a6a60], 0.08);
                let cont = b.add(move || {
                    let mut c = Canvas::new(256, 64, 6.0, 2.5);
                    c.shade(|x, y| {
                        let rib = ((x / 0.3).fract() - 0.5).abs() < 0.12;
                        scale(
                            colour,
                            if rib { 0.75 } else { 0.95 }
                                * (0.9 + 0.2 * tx::fbm(ks, x * 2.0, y * 2.0, 3)),
                        )
                    });
                    let mut rr = tx::rng(ks, 4);
                    g.line(&mut c, &mut rr, 0.3, 3.0, 1.9, 0.3, 0.16, srgb(0xf0f0f0));
                    c.into_texture()
                });
                surfaces.extend(yawed_box(
                    p,
                    0.0,
                    [6.0, 2.4, 2.5],
                    yaw,
                    &BoxTextures::all(cont),
                    false,
                ));
            }
        }
    }
    let textures = b.build();
    let az = r.gen_range(0.0f64..std::f64::consts::TAU);
    let el = r.gen_range(35.0f64..60.0).to_radians();
    let sun = Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), el.sin());
    Scene {
        textures,
        surfaces,
        sun,
        sky_horizon: srgb(0xcfdbe6),
        sky_zenith: srgb(0x6a98d0),
    }
}
