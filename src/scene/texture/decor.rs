//! Decorations painted onto canvases: posters, signs, graffiti, streaks, cracks and
//! manholes.

use rand::Rng;

use super::{Canvas, Glyphs, Rgb, fbm, hsv, lerp, luma, scale, srgb, value};

/// A bright palette for signs, posters and graffiti.
pub fn bright(r: &mut impl Rng) -> Rgb {
    hsv(
        r.gen_range(0.0..1.0),
        r.gen_range(0.55..0.95),
        r.gen_range(0.6..0.98),
    )
}

/// A poster: coloured background, a picture (shapes), a title and lines of small text;
/// sometimes faded, torn or stuck over.
#[allow(clippy::too_many_arguments)]
pub fn poster(c: &mut Canvas, r: &mut impl Rng, glyphs: &Glyphs, x0: f64, y0: f64, w: f64, h: f64) {
    let bg = if r.gen_bool(0.4) {
        srgb(0xf0ede4)
    } else {
        bright(r)
    };
    let seed = r.r#gen::<u64>();
    c.region(x0, y0, x0 + w, y0 + h, |x, y, _| {
        scale(bg, 0.92 + 0.16 * fbm(seed, x * 3.0, y * 3.0, 2))
    });
    // Picture.
    let (px0, py0, px1, py1) = (x0 + 0.08 * w, y0 + 0.3 * h, x0 + 0.92 * w, y0 + 0.78 * h);
    match r.gen_range(0..4) {
        0 => {
            let (a, b) = (bright(r), bright(r));
            let s2 = r.r#gen::<u64>();
            c.region(px0, py0, px1, py1, |x, y, _| {
                lerp(a, b, fbm(s2, x * 2.5, y * 2.5, 4))
            });
        }
        1 => {
            c.fill(px0, py0, px1, py1, bright(r));
            for _ in 0..r.gen_range(2..6) {
                let rad = r.gen_range(0.08..0.3) * w;
                let (cx, cy) = (r.gen_range(px0..px1), r.gen_range(py0..py1));
                c.ellipse(cx, cy, rad, rad, bright(r), 1.0);
            }
            c.region(px1, py0, px1 + 0.09 * w, py1, |_, _, _| bg);
            c.region(px0 - 0.09 * w, py0, px0, py1, |_, _, _| bg);
        }
        2 => {
            let n = r.gen_range(3..8);
            let cols: Vec<Rgb> = (0..n).map(|_| bright(r)).collect();
            let ang: f64 = r.gen_range(-1.0..1.0);
            c.region(px0, py0, px1, py1, |x, y, _| {
                let k = (((x + ang * y) / (0.06 * w)).floor() as i64).rem_euclid(n as i64) as usize;
                cols[k]
            });
        }
        _ => {
            // A face-like or figure-like silhouette on a gradient.
            let (a, b, s) = (bright(r), bright(r), scale(bright(r), 0.3));
            c.region(px0, py0, px1, py1, |_, y, _| {
                lerp(a, b, ((y - py0) / (py1 - py0)) as f32)
            });
            let cx = 0.5 * (px0 + px1) + r.gen_range(-0.15..0.15) * w;
            c.ellipse(
                cx,
                py0 + 0.62 * (py1 - py0),
                0.13 * w,
                0.13 * w * 1.2,
                s,
                1.0,
            );
            c.ellipse(
                cx,
                py0 + 0.12 * (py1 - py0),
                0.3 * w,
                0.35 * (py1 - py0),
                s,
                1.0,
            );
            c.region(px0, py0 - 0.01, px1, py0, |_, _, _| bg);
        }
    }
    let ink = if luma(bg) > 0.3 {
        srgb(0x1a1a1a)
    } else {
        srgb(0xf4f4f0)
    };
    let title = 0.09 * h;
    let n = ((0.84 * w) / (0.95 * title)).floor().clamp(2.0, 9.0) as usize;
    let n = r.gen_range(2..=n);
    glyphs.word_centred(c, r, n, x0 + 0.5 * w, y0 + 0.82 * h, title, 0.16, ink);
    let small = 0.028 * h;
    let mut y = y0 + 0.2 * h;
    while y > y0 + 0.04 * h {
        glyphs.line(c, r, x0 + 0.08 * w, x0 + 0.92 * w, y, small, 0.18, ink);
        y -= 2.0 * small;
    }
    if r.gen_bool(0.3) {
        // Faded by the sun.
        c.region(x0, y0, x0 + w, y0 + h, |_, _, o| {
            lerp(o, [0.75, 0.75, 0.72], 0.35)
        });
    }
    if r.gen_bool(0.35) {
        // A torn corner showing what is beneath (darkened paper).
        let t = r.gen_range(0.15..0.4) * w.min(h);
        let (cx, cy) = (
            if r.gen_bool(0.5) { x0 } else { x0 + w },
            if r.gen_bool(0.5) { y0 } else { y0 + h },
        );
        let paper = srgb(0xd8d2c0);
        c.region(cx - t, cy - t, cx + t, cy + t, |x, y, o| {
            if (x - cx).abs() + (y - cy).abs()
                < t * (0.8 + 0.4 * value(seed, x * 40.0, y * 40.0) as f64)
            {
                paper
            } else {
                o
            }
        });
    }
}

/// A sign board: background, a border and one or two lines of large glyphs.
#[allow(clippy::too_many_arguments)]
pub fn sign(
    c: &mut Canvas,
    r: &mut impl Rng,
    glyphs: &Glyphs,
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    bg: Rgb,
    fg: Rgb,
) {
    c.fill(x0, y0, x0 + w, y0 + h, bg);
    let b = 0.06 * h.min(w);
    c.fill(x0, y0, x0 + w, y0 + b, fg);
    c.fill(x0, y0 + h - b, x0 + w, y0 + h, fg);
    c.fill(x0, y0, x0 + b, y0 + h, fg);
    c.fill(x0 + w - b, y0, x0 + w, y0 + h, fg);
    let lines = if h > 0.35 * w && r.gen_bool(0.6) {
        2
    } else {
        1
    };
    let size = (0.62 * h / lines as f64).min(0.9 * w / 3.0);
    for l in 0..lines {
        let max = ((w - 4.0 * b) / (0.95 * size)).floor().max(1.0) as usize;
        let n = r.gen_range(max.clamp(1, 2)..=max.max(1));
        let y = y0 + h - (l as f64 + 1.0) * h / lines as f64 + 0.5 * (h / lines as f64 - size);
        glyphs.word_centred(c, r, n, x0 + 0.5 * w, y, size, 0.17, fg);
    }
    // A little logo disc on some signs.
    if r.gen_bool(0.4) && w > 3.0 * h {
        c.disc(x0 + 0.6 * h, y0 + 0.5 * h, 0.3 * h, bright(r));
    }
}

/// Graffiti: a couple of fat outlined tags and some thin scribbles.
pub fn graffiti(
    c: &mut Canvas,
    r: &mut impl Rng,
    glyphs: &Glyphs,
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
) {
    let fill = bright(r);
    let outline = if r.gen_bool(0.5) {
        srgb(0x101010)
    } else {
        bright(r)
    };
    let size = r.gen_range(0.45..0.85) * h;
    let mut x = x0;
    let italic = r.gen_range(-0.2..0.35);
    let y = y0 + r.gen_range(0.0..(h - size).max(0.01));
    let ids: Vec<usize> = (0..r.gen_range(3..7))
        .map(|_| r.gen_range(0..glyphs.len()))
        .collect();
    for &g in &ids {
        if x + size > x0 + w {
            break;
        }
        glyphs.draw(c, g, x, y, size, 0.3, italic, outline);
        x += 0.8 * size;
    }
    x = x0;
    for &g in &ids {
        if x + size > x0 + w {
            break;
        }
        glyphs.draw(c, g, x, y, size, 0.2, italic, fill);
        x += 0.8 * size;
    }
    for _ in 0..r.gen_range(1..4) {
        let col = bright(r);
        let pts: Vec<(f64, f64)> = (0..r.gen_range(3..7))
            .map(|_| (x0 + r.gen_range(0.0..w), y0 + r.gen_range(0.0..h)))
            .collect();
        c.curve(&pts, r.gen_range(0.01..0.03), col, 0.9);
    }
}

/// Dark streaks running down from y_top (rain washing dirt from a sill or cornice).
pub fn streaks(
    c: &mut Canvas,
    seed: u64,
    x0: f64,
    x1: f64,
    y_top: f64,
    length: f64,
    strength: f32,
) {
    c.region(x0, y_top - length, x1, y_top, |x, y, o| {
        let along = ((y_top - y) / length) as f32;
        let s = fbm(seed, x * 18.0, y * 0.8, 3);
        let edge = (((x - x0).min(x1 - x) / (0.15 * (x1 - x0)).max(1e-3)) as f32).min(1.0);
        let k = strength * ((s - 0.35) * 2.5).clamp(0.0, 1.0) * (1.0 - along).powf(1.5) * edge;
        scale(o, 1.0 - k)
    });
}

/// A crack: a jagged dark line wandering from (x, y) for about `length` metres, with a
/// branch or two.
pub fn crack(c: &mut Canvas, r: &mut impl Rng, x: f64, y: f64, length: f64, colour: Rgb) {
    let mut stack = vec![(x, y, r.gen_range(0.0..std::f64::consts::TAU), length, 0.012)];
    while let Some((mut px, mut py, mut a, len, width)) = stack.pop() {
        let mut pts = vec![(px, py)];
        let mut done = 0.0;
        while done < len {
            let step = r.gen_range(0.03..0.12);
            a += r.gen_range(-0.6..0.6);
            px += step * a.cos();
            py += step * a.sin();
            pts.push((px, py));
            done += step;
            if r.gen_bool(0.04) && stack.len() < 4 {
                stack.push((
                    px,
                    py,
                    a + r.gen_range(-1.2..1.2),
                    (len - done) * 0.5,
                    width * 0.7,
                ));
            }
        }
        c.polyline(&pts, width, colour, 0.75);
    }
}

/// A cast-iron manhole cover of radius `rad` centred at (cx, cy), with a rim, a pattern
/// and a ring of glyphs.
pub fn manhole(c: &mut Canvas, r: &mut impl Rng, glyphs: &Glyphs, cx: f64, cy: f64, rad: f64) {
    let iron = srgb(0x3c3a38);
    let seed = r.r#gen::<u64>();
    let pattern = r.gen_range(0..3);
    c.region(cx - rad, cy - rad, cx + rad, cy + rad, |x, y, o| {
        let (dx, dy) = (x - cx, y - cy);
        let d = (dx * dx + dy * dy).sqrt();
        if d > rad {
            return o;
        }
        let rust = fbm(seed, x * 8.0, y * 8.0, 3);
        let mut col = lerp(iron, srgb(0x6b4a32), ((rust - 0.55) * 3.0).clamp(0.0, 1.0));
        let raised = match pattern {
            0 => ((dx / 0.04).floor() as i64 + (dy / 0.04).floor() as i64) & 1 == 0,
            1 => ((d / 0.035).floor() as i64) & 1 == 0,
            _ => {
                let a = dy.atan2(dx);
                ((a * 8.0 / std::f64::consts::PI).floor() as i64 + (d / 0.06).floor() as i64) & 1
                    == 0
            }
        };
        if raised {
            col = scale(col, 1.35);
        }
        if d > rad - 0.03 {
            col = scale(srgb(0x5a5854), 1.0 + 0.4 * (rust - 0.5));
        }
        col
    });
    let n = 6;
    let size = 0.12 * rad;
    let ink = srgb(0x77736d);
    for i in 0..n {
        let a = std::f64::consts::PI * (0.3 + 0.4 * i as f64 / (n - 1) as f64);
        let (x, y) = (cx + 0.72 * rad * a.cos(), cy + 0.72 * rad * a.sin());
        glyphs.draw(
            c,
            r.gen_range(0..glyphs.len()),
            x - 0.35 * size,
            y - 0.5 * size,
            size,
            0.2,
            0.0,
            ink,
        );
    }
}
