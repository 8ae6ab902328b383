//! Images moved from one camera into another at the same pose: what a query camera's photo
//! would have looked like through the camera a model was trained on.

use image::RgbImage;

use super::Camera;

/// `img`, taken by `from`, as `to` would see it from the same pose: for each pixel of `to`,
/// its ray projected into `from` (distortion included) and sampled bilinearly; black where
/// the ray falls outside `img`.
pub fn reproject_image(img: &RgbImage, from: &Camera, to: &Camera) -> RgbImage {
    Reprojection::new(from, to).apply(img)
}

/// [`reproject_image`] worked out once for a pair of cameras, to move many images: where each
/// pixel of `to` samples `from`, with its bilinear weights.
pub struct Reprojection {
    from: (u32, u32),
    to: (u32, u32),
    /// Per pixel of `to`, row by row: the top-left source pixel and the weights of the
    /// pixels right of it and below it (None: the ray misses the source image).
    samples: Vec<Option<Sample>>,
}

/// The four source pixels' offsets in the image's bytes (edges clamped) and the weights of
/// the right and lower ones.
#[derive(Clone, Copy)]
struct Sample {
    at: [u32; 4],
    weight: [f64; 2],
}

impl Reprojection {
    pub fn new(from: &Camera, to: &Camera) -> Reprojection {
        let (w, h) = (from.width as i64, from.height as i64);
        let offset = |x: i64, y: i64| (3 * (y.clamp(0, h - 1) * w + x.clamp(0, w - 1))) as u32;
        let mut samples = Vec::with_capacity((to.width * to.height) as usize);
        for y in 0..to.height {
            for x in 0..to.width {
                let [u, v] = to.pixel_into(from, [x as f64, y as f64]);
                // Integer coordinates are pixel centres: the image covers [-0.5, w - 0.5).
                let inside = u >= -0.5 && v >= -0.5 && u < w as f64 - 0.5 && v < h as f64 - 0.5;
                samples.push(inside.then(|| {
                    let (x0, y0) = (u.floor(), v.floor());
                    let (xi, yi) = (x0 as i64, y0 as i64);
                    Sample {
                        at: [
                            offset(xi, yi),
                            offset(xi + 1, yi),
                            offset(xi, yi + 1),
                            offset(xi + 1, yi + 1),
                        ],
                        weight: [u - x0, v - y0],
                    }
                }));
            }
        }
        Reprojection {
            from: (from.width, from.height),
            to: (to.width, to.height),
            samples,
        }
    }

    /// `img`, taken by the `from` camera, as the `to` camera sees it.
    pub fn apply(&self, img: &RgbImage) -> RgbImage {
        assert_eq!(img.dimensions(), self.from, "an image of the source camera");
        let src = img.as_raw();
        let mut out = RgbImage::new(self.to.0, self.to.1);
        for (px, sample) in out.chunks_exact_mut(3).zip(&self.samples) {
            let Some(Sample {
                at,
                weight: [ax, ay],
            }) = *sample
            else {
                continue;
            };
            for (c, value) in px.iter_mut().enumerate() {
                let p = |k: usize| src[at[k] as usize + c] as f64;
                let top = p(0) * (1.0 - ax) + p(1) * ax;
                let bottom = p(2) * (1.0 - ax) + p(3) * ax;
                *value = (top * (1.0 - ay) + bottom * ay).round().clamp(0.0, 255.0) as u8;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth but non-constant image, so that a misplaced sample shows.
    fn textured(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            let (x, y) = (x as f64, y as f64);
            image::Rgb([
                (127.5 + 120.0 * (x * 0.21).sin() * (y * 0.13).cos()) as u8,
                (127.5 + 120.0 * (x * 0.05 + y * 0.31).sin()) as u8,
                ((x * 3.0 + y * 7.0) as u32 % 256) as u8,
            ])
        })
    }

    #[test]
    fn same_camera_is_the_same_image() {
        let cam = Camera {
            k1: -0.2,
            p1: 0.002,
            ..Camera::pinhole(80, 60, 70.0)
        };
        let img = textured(80, 60);
        assert_eq!(reproject_image(&img, &cam, &cam), img);
    }

    #[test]
    fn a_marked_pixel_lands_where_pixel_into_says() {
        let from = Camera {
            k1: -0.2,
            k2: 0.02,
            ..Camera::pinhole(120, 90, 100.0)
        };
        // Wider than `from`, so that its corners see past the source image.
        let to = Camera {
            cx: 72.0,
            ..Camera::pinhole(140, 100, 60.0)
        };
        // A 5 x 5 white block on black, centred on pixel (30, 20) of `from`.
        let mut img = RgbImage::new(120, 90);
        for y in 18..=22 {
            for x in 28..=32 {
                img.put_pixel(x, y, image::Rgb([255, 255, 255]));
            }
        }
        let out = reproject_image(&img, &from, &to);
        let (mut sx, mut sy, mut total) = (0.0, 0.0, 0.0);
        for (x, y, p) in out.enumerate_pixels() {
            let wgt = p.0[0] as f64;
            sx += wgt * x as f64;
            sy += wgt * y as f64;
            total += wgt;
        }
        assert!(total > 0.0);
        let [u, v] = from.pixel_into(&to, [30.0, 20.0]);
        let (cx, cy) = (sx / total, sy / total);
        assert!(
            (cx - u).abs() < 0.5 && (cy - v).abs() < 0.5,
            "({cx}, {cy}) vs ({u}, {v})"
        );
        // Outside the source image: black.
        let corner = to.pixel_into(&from, [0.0, 0.0]);
        assert!(corner[0] < -0.5 && corner[1] < -0.5, "{corner:?}");
        assert_eq!(out.get_pixel(0, 0).0, [0, 0, 0]);
    }
}
