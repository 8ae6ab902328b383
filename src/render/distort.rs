//! Lens distortion for the renderer: an ideal pinhole image of a larger canvas, warped into
//! the distorted camera's pixels before the camera effects, as a lens comes before the sensor.

use crate::geometry::Camera;

/// Extra canvas pixels around the undistorted footprint, for the bilinear neighbours.
const MARGIN: f64 = 2.0;
/// The canvas never grows past this many times the image on a side (a distortion strong
/// enough to fold would otherwise ask for an unbounded one).
const MAX_SCALE: f64 = 4.0;

/// Undistorted ideal pixel (same K) of output pixel (u, v).
fn source(camera: &Camera, u: f64, v: f64) -> [f64; 2] {
    let [x, y] = camera.pixel_to_normalized([u, v]);
    [camera.fx * x + camera.cx, camera.fy * y + camera.cy]
}

/// An ideal camera with `camera`'s focal lengths whose image holds the undistorted source of
/// every output pixel, with the same pixel grid (the offset between the two is whole pixels).
pub(crate) fn canvas(camera: &Camera) -> Camera {
    let (w, h) = (camera.width as f64, camera.height as f64);
    let (mut lo, mut hi) = ([0.0f64, 0.0], [w - 1.0, h - 1.0]);
    // Distortion maps the image's border onto the border of its footprint, so the border
    // pixels bound it.
    let mut include = |u: f64, v: f64| {
        for ((l, h), p) in lo.iter_mut().zip(hi.iter_mut()).zip(source(camera, u, v)) {
            if p.is_finite() {
                *l = l.min(p);
                *h = h.max(p);
            }
        }
    };
    for x in 0..camera.width {
        include(x as f64, 0.0);
        include(x as f64, h - 1.0);
    }
    for y in 0..camera.height {
        include(0.0, y as f64);
        include(w - 1.0, y as f64);
    }
    let size = [w, h];
    let x0: [f64; 2] = std::array::from_fn(|k| (lo[k] - MARGIN).floor().max(-MAX_SCALE * size[k]));
    let x1: [f64; 2] =
        std::array::from_fn(|k| (hi[k] + MARGIN).ceil().min((MAX_SCALE + 1.0) * size[k]));
    Camera {
        width: (x1[0] - x0[0]) as u32 + 1,
        height: (x1[1] - x0[1]) as u32 + 1,
        cx: camera.cx - x0[0],
        cy: camera.cy - x0[1],
        ..camera.ideal()
    }
}

/// A distorted camera's canvas and, per output pixel, where it samples the canvas: built once
/// per camera (undistorting a pixel iterates), used by every image of that camera.
pub(crate) struct Lens {
    pub(crate) camera: Camera,
    pub(crate) canvas: Camera,
    /// Canvas coordinates of each output pixel's source, row-major.
    sources: Vec<[f64; 2]>,
}

impl Lens {
    pub(crate) fn new(camera: &Camera) -> Lens {
        let canvas = canvas(camera);
        let (dx, dy) = (canvas.cx - camera.cx, canvas.cy - camera.cy);
        let sources = (0..camera.height)
            .flat_map(|y| (0..camera.width).map(move |x| (x, y)))
            .map(|(x, y)| {
                let [u, v] = source(camera, x as f64, y as f64);
                [u + dx, v + dy]
            })
            .collect();
        Lens {
            camera: camera.clone(),
            canvas,
            sources,
        }
    }
}

/// The distorted image of `lens.camera` from the linear colour and depth of its canvas:
/// colour bilinear, depth from the nearest canvas pixel (the z-depth of a surface actually
/// seen, never a blend across an edge). Pixels whose source falls off the canvas are black,
/// depth 0.
pub(crate) fn warp(lens: &Lens, linear: &[[f32; 3]], depth: &[f32]) -> (Vec<[f32; 3]>, Vec<f32>) {
    let (camera, canvas) = (&lens.camera, &lens.canvas);
    let (cw, ch) = (canvas.width as i64, canvas.height as i64);
    let n = camera.width as usize * camera.height as usize;
    let mut out = vec![[0.0f32; 3]; n];
    let mut out_depth = vec![0.0f32; n];
    let at = |x: i64, y: i64| (y.clamp(0, ch - 1) * cw + x.clamp(0, cw - 1)) as usize;
    for y in 0..camera.height {
        for x in 0..camera.width {
            let [u, v] = lens.sources[y as usize * camera.width as usize + x as usize];
            if !(u >= -0.5 && v >= -0.5 && u < cw as f64 - 0.5 && v < ch as f64 - 0.5) {
                continue;
            }
            let i = y as usize * camera.width as usize + x as usize;
            let (fx, fy) = (u.floor(), v.floor());
            let (ax, ay) = ((u - fx) as f32, (v - fy) as f32);
            let (x0, y0) = (fx as i64, fy as i64);
            let (p00, p10) = (linear[at(x0, y0)], linear[at(x0 + 1, y0)]);
            let (p01, p11) = (linear[at(x0, y0 + 1)], linear[at(x0 + 1, y0 + 1)]);
            out[i] = std::array::from_fn(|c| {
                let top = p00[c] + (p10[c] - p00[c]) * ax;
                let bottom = p01[c] + (p11[c] - p01[c]) * ax;
                top + (bottom - top) * ay
            });
            out_depth[i] = depth[at(u.round() as i64, v.round() as i64)];
        }
    }
    (out, out_depth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canvas_holds_every_source_pixel() {
        for (k1, k2) in [(-0.2, 0.0), (0.15, 0.02)] {
            let camera = Camera {
                k1,
                k2,
                p1: 0.001,
                ..Camera::pinhole(64, 48, 50.0)
            };
            let c = canvas(&camera);
            assert!(!c.has_distortion());
            let (dx, dy) = (c.cx - camera.cx, c.cy - camera.cy);
            assert_eq!((dx.fract(), dy.fract()), (0.0, 0.0));
            for y in 0..48 {
                for x in 0..64 {
                    let [u, v] = source(&camera, x as f64, y as f64);
                    let (u, v) = (u + dx, v + dy);
                    assert!(u >= 0.0 && v >= 0.0, "{k1}: ({x}, {y}) -> ({u}, {v})");
                    assert!(u <= c.width as f64 - 1.0 && v <= c.height as f64 - 1.0);
                }
            }
            // Barrel distortion needs a larger canvas.
            if k1 < 0.0 {
                assert!(c.width > 64 && c.height > 48, "{} x {}", c.width, c.height);
            }
        }
    }

    #[test]
    fn warp_samples_the_undistorted_source() {
        let camera = Camera {
            k1: -0.2,
            ..Camera::pinhole(32, 24, 30.0)
        };
        let c = canvas(&camera);
        // Canvas colour = its own pixel coordinates: the warp must return the source point.
        let (cw, ch) = (c.width as usize, c.height as usize);
        let linear: Vec<[f32; 3]> = (0..cw * ch)
            .map(|i| [(i % cw) as f32, (i / cw) as f32, 1.0])
            .collect();
        let depth: Vec<f32> = (0..cw * ch).map(|i| i as f32).collect();
        let (out, out_depth) = warp(&Lens::new(&camera), &linear, &depth);
        for (x, y) in [(0, 0), (31, 23), (16, 12), (5, 19)] {
            let [u, v] = source(&camera, x as f64, y as f64);
            let (u, v) = (u + c.cx - camera.cx, v + c.cy - camera.cy);
            let p = out[y * 32 + x];
            assert!((p[0] as f64 - u).abs() < 1e-3 && (p[1] as f64 - v).abs() < 1e-3);
            let nearest = (v.round() as usize * cw + u.round() as usize) as f32;
            assert_eq!(out_depth[y * 32 + x], nearest);
        }
    }
}
