//! Glyphs: a seeded pseudo-alphabet, so that signs and posters carry text-like structure
//! without being legible.

use rand::Rng;

use super::{Canvas, Rgb, rng};

/// A straight stroke of a glyph, from one point to another.
type Stroke = ((f64, f64), (f64, f64));

#[derive(Debug, Clone)]
pub struct Glyphs {
    /// Per glyph, strokes between points of a unit box (x in [0, 0.7], y in [0, 1]).
    strokes: Vec<Vec<Stroke>>,
}

impl Glyphs {
    pub fn new(seed: u64, count: usize) -> Self {
        let mut r = rng(seed, 0x91f);
        let node = |i: i32, j: i32| (i as f64 * 0.35, j as f64 * 0.25);
        let strokes = (0..count)
            .map(|_| {
                let n = r.gen_range(2..=4);
                let mut at = (r.gen_range(0..3), r.gen_range(0..5));
                let mut s = Vec::with_capacity(n);
                for _ in 0..n {
                    if r.gen_bool(0.35) {
                        at = (r.gen_range(0..3), r.gen_range(0..5));
                    }
                    let mut to = at;
                    while to == at {
                        to = (
                            (at.0 + r.gen_range(-2..=2)).clamp(0, 2),
                            (at.1 + r.gen_range(-4..=4)).clamp(0, 4),
                        );
                    }
                    s.push((node(at.0, at.1), node(to.0, to.1)));
                    at = to;
                }
                s
            })
            .collect();
        Glyphs { strokes }
    }

    pub fn len(&self) -> usize {
        self.strokes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.strokes.is_empty()
    }

    /// Draws glyph `g` with its lower-left corner at (x, y) and height `size`; `italic`
    /// slants it. Returns the advance.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &self,
        c: &mut Canvas,
        g: usize,
        x: f64,
        y: f64,
        size: f64,
        weight: f64,
        italic: f64,
        colour: Rgb,
    ) -> f64 {
        for &((ax, ay), (bx, by)) in &self.strokes[g % self.strokes.len()] {
            let p = (x + (ax + italic * ay) * size, y + ay * size);
            let q = (x + (bx + italic * by) * size, y + by * size);
            c.segment(p, q, weight * size, colour, 1.0);
        }
        0.95 * size
    }

    /// A line of random words from x0 to at most x1 at baseline y; returns the end x.
    #[allow(clippy::too_many_arguments)]
    pub fn line(
        &self,
        c: &mut Canvas,
        r: &mut impl Rng,
        x0: f64,
        x1: f64,
        y: f64,
        size: f64,
        weight: f64,
        colour: Rgb,
    ) -> f64 {
        let mut x = x0;
        loop {
            let word = r.gen_range(2..=7);
            if x + word as f64 * 0.95 * size > x1 {
                return x;
            }
            for _ in 0..word {
                x += self.draw(
                    c,
                    r.gen_range(0..self.len()),
                    x,
                    y,
                    size,
                    weight,
                    0.0,
                    colour,
                );
            }
            x += 0.6 * size;
        }
    }

    /// A word of `n` random glyphs centred on (cx, y); returns its width.
    #[allow(clippy::too_many_arguments)]
    pub fn word_centred(
        &self,
        c: &mut Canvas,
        r: &mut impl Rng,
        n: usize,
        cx: f64,
        y: f64,
        size: f64,
        weight: f64,
        colour: Rgb,
    ) -> f64 {
        let w = n as f64 * 0.95 * size;
        let mut x = cx - 0.5 * w;
        for _ in 0..n {
            x += self.draw(
                c,
                r.gen_range(0..self.len()),
                x,
                y,
                size,
                weight,
                0.0,
                colour,
            );
        }
        w
    }
}
