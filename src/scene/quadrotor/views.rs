//! Views of the cuboid: `Viewpoint`, `sample` (one view with occluders) and `flight` (views
//! in video order).

use nalgebra::{Unit, UnitQuaternion, Vector2, Vector3};
use rand::Rng;

use super::{
    CUBOID, CUBOID_FACES, CUBOID_TEXTURES, OBJECT_AREA, OCCLUDER_TEXTURES, ObjectLabel, Sample,
    camera, heading, wrap_deg,
};
use crate::geometry::Pose;
use crate::scene::atrium::{BoxTextures, yawed_box};
use crate::scene::{Scene, Surface};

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
