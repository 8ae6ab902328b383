//! Sun shadows baked into per-surface lightmaps.
//!
//! Every lightmap texel casts one ray towards the sun against all static surfaces. The
//! sun is directional, so a ray's projection onto the plane perpendicular to the sun is a
//! single point: surfaces are binned once into a 2D grid on that plane, and a ray tests only
//! the surfaces of the cell its start point falls in.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::Plane;

/// Lightmap spacing in metres, and the cap on texels per side.
const SPACING: f64 = 0.1;
const MAX_SIDE: usize = 256;
/// Start offset of shadow rays off the surface, metres.
const OFFSET: f64 = 1e-3;

/// Sun visibility (0 = shadow, 1 = lit) over a surface's sun-facing side, sampled at the
/// texel centres ((i + 0.5) / nu, (j + 0.5) / nv) in (s, t).
pub(crate) struct Lightmap {
    nu: usize,
    nv: usize,
    vis: Vec<f32>,
}

impl Lightmap {
    /// Bilinear visibility at (s, t), clamped at the borders.
    #[inline]
    pub(crate) fn sample(&self, s: f32, t: f32) -> f32 {
        let x = s * self.nu as f32 - 0.5;
        let y = t * self.nv as f32 - 0.5;
        let xf = x.floor();
        let yf = y.floor();
        let fx = x - xf;
        let fy = y - yf;
        let xm = self.nu as i32 - 1;
        let ym = self.nv as i32 - 1;
        let x0 = (xf as i32).clamp(0, xm) as usize;
        let x1 = (xf as i32 + 1).clamp(0, xm) as usize;
        let y0 = (yf as i32).clamp(0, ym) as usize;
        let y1 = (yf as i32 + 1).clamp(0, ym) as usize;
        let at = |x: usize, y: usize| self.vis[y * self.nu + x];
        let top = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * fx;
        let bottom = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * fx;
        top + (bottom - top) * fy
    }
}

/// Bakes one lightmap per plane (None where the sun grazes it, so that no side is lit).
pub(crate) fn bake(planes: &[Plane], sun: Vector3<f64>) -> Vec<Option<Lightmap>> {
    let grid = SunGrid::new(planes, sun);
    (0..planes.len())
        .into_par_iter()
        .map(|i| bake_one(&grid, planes, i, sun))
        .collect()
}

fn bake_one(grid: &SunGrid, planes: &[Plane], i: usize, sun: Vector3<f64>) -> Option<Lightmap> {
    let p = &planes[i];
    let cos = p.n.dot(&sun);
    if cos.abs() < 1e-4 {
        return None;
    }
    let lit_side = if cos > 0.0 { p.n } else { -p.n };
    let side = |len: f64| ((len / SPACING).ceil() as usize).clamp(1, MAX_SIDE);
    let nu = side(p.u.norm());
    let nv = side(p.v.norm());
    let mut vis = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        let t = (j as f64 + 0.5) / nv as f64;
        for k in 0..nu {
            let s = (k as f64 + 0.5) / nu as f64;
            let start = p.o + p.u * s + p.v * t + lit_side * OFFSET;
            vis.push(if grid.occluded(planes, &start, i) {
                0.0
            } else {
                1.0
            });
        }
    }
    Some(Lightmap { nu, nv, vis })
}

struct SunGrid {
    sun: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    min: [f64; 2],
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// Cell c holds items[starts[c]..starts[c + 1]] (CSR).
    starts: Vec<u32>,
    items: Vec<u32>,
    /// Largest coordinate of each plane along the sun direction.
    far: Vec<f64>,
}

impl SunGrid {
    fn new(planes: &[Plane], sun: Vector3<f64>) -> SunGrid {
        let helper = if sun.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = sun.cross(&helper).normalize();
        let e2 = sun.cross(&e1);
        let mut boxes = Vec::with_capacity(planes.len());
        let mut far = Vec::with_capacity(planes.len());
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        for p in planes {
            let mut bmin = [f64::INFINITY; 2];
            let mut bmax = [f64::NEG_INFINITY; 2];
            let mut f = f64::NEG_INFINITY;
            for c in p.corners() {
                let q = [c.dot(&e1), c.dot(&e2)];
                for k in 0..2 {
                    bmin[k] = bmin[k].min(q[k]);
                    bmax[k] = bmax[k].max(q[k]);
                }
                f = f.max(c.dot(&sun));
            }
            for k in 0..2 {
                min[k] = min[k].min(bmin[k]);
                max[k] = max[k].max(bmax[k]);
            }
            boxes.push((bmin, bmax));
            far.push(f);
        }
        if planes.is_empty() {
            min = [0.0; 2];
            max = [1.0; 2];
        }
        let extent = (max[0] - min[0]).max(max[1] - min[1]).max(1e-6);
        let cells = ((2.0 * (planes.len() as f64).sqrt()).ceil() as usize).clamp(8, 256);
        let cell = extent / cells as f64;
        let inv_cell = 1.0 / cell;
        let nx = (((max[0] - min[0]) * inv_cell).floor() as usize + 1).min(cells + 1);
        let ny = (((max[1] - min[1]) * inv_cell).floor() as usize + 1).min(cells + 1);
        let range = |lo: f64, hi: f64, k: usize, n: usize| {
            let a = (((lo - min[k]) * inv_cell).floor().max(0.0) as usize).min(n - 1);
            let b = (((hi - min[k]) * inv_cell).floor().max(0.0) as usize).min(n - 1);
            a..=b
        };
        let mut counts = vec![0u32; nx * ny + 1];
        for (bmin, bmax) in &boxes {
            for y in range(bmin[1], bmax[1], 1, ny) {
                for x in range(bmin[0], bmax[0], 0, nx) {
                    counts[y * nx + x + 1] += 1;
                }
            }
        }
        for c in 1..counts.len() {
            counts[c] += counts[c - 1];
        }
        let starts = counts.clone();
        let mut fill = counts;
        let mut items = vec![0u32; *starts.last().unwrap() as usize];
        for (i, (bmin, bmax)) in boxes.iter().enumerate() {
            for y in range(bmin[1], bmax[1], 1, ny) {
                for x in range(bmin[0], bmax[0], 0, nx) {
                    let c = y * nx + x;
                    items[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
        SunGrid {
            sun,
            e1,
            e2,
            min,
            inv_cell,
            nx,
            ny,
            starts,
            items,
            far,
        }
    }

    /// Whether the ray from `p` towards the sun hits any plane other than `skip`.
    fn occluded(&self, planes: &[Plane], p: &Vector3<f64>, skip: usize) -> bool {
        let gx = ((p.dot(&self.e1) - self.min[0]) * self.inv_cell).floor();
        let gy = ((p.dot(&self.e2) - self.min[1]) * self.inv_cell).floor();
        if gx < 0.0 || gy < 0.0 || gx >= self.nx as f64 || gy >= self.ny as f64 {
            return false;
        }
        let c = gy as usize * self.nx + gx as usize;
        let along = p.dot(&self.sun);
        for &j in &self.items[self.starts[c] as usize..self.starts[c + 1] as usize] {
            let j = j as usize;
            if j == skip || self.far[j] <= along {
                continue;
            }
            if planes[j].hit(p, &self.sun).is_some() {
                return true;
            }
        }
        false
    }
}
