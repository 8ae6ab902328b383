//! Procedural texture helpers: hashed value and cellular noise, colour utilities, a seeded
//! pseudo-alphabet of glyphs, and `Canvas`, a texture painted in metres that becomes a
//! `Texture`.
//!
//! A canvas covers `width_m x height_m` metres: x runs along the texture's width (the
//! surface's `u`), y along its rows (the surface's `v`), and row 0 is at y = 0. Vertical
//! surfaces in this crate put their origin at the bottom, so on a wall y is the height
//! above the wall's foot. All noise is a pure function of (seed, position), so textures are
//! identical whatever the number of threads that paint them.

mod canvas;
mod colour;
mod decor;
mod glyphs;
mod materials;
mod noise;

pub use canvas::*;
pub use colour::*;
pub use decor::*;
pub use glyphs::*;
pub use materials::*;
pub use noise::*;

/// Linear RGB.
pub type Rgb = [f32; 3];
