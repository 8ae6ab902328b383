//! Pinhole camera intrinsics, shared by the renderer, the importers and the pipelines.

use serde::{Deserialize, Serialize};

/// Pinhole intrinsics in pixels, with optional OpenCV radial/tangential distortion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub k1: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub k2: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub p1: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub p2: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Camera {
    /// An ideal pinhole with the principal point at the image centre and square pixels,
    /// focal length from the horizontal field of view.
    pub fn from_hfov(width: u32, height: u32, hfov_deg: f64) -> Self {
        let f = 0.5 * width as f64 / (0.5 * hfov_deg.to_radians()).tan();
        Camera::pinhole(width, height, f)
    }

    pub fn pinhole(width: u32, height: u32, focal: f64) -> Self {
        Camera {
            width,
            height,
            fx: focal,
            fy: focal,
            cx: 0.5 * width as f64,
            cy: 0.5 * height as f64,
            k1: 0.0,
            k2: 0.0,
            p1: 0.0,
            p2: 0.0,
        }
    }

    /// Pixel coordinates of a camera-frame point (no distortion), None behind the camera.
    pub fn project(&self, p: &nalgebra::Vector3<f64>) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// The camera-frame point at pixel (u, v) with z-depth `depth`.
    pub fn back_project(&self, u: f64, v: f64, depth: f64) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(
            (u - self.cx) / self.fx * depth,
            (v - self.cy) / self.fy * depth,
            depth,
        )
    }
}
