//! A facade's style (material, colours, window division, ornament) and the palettes it
//! draws from.

use rand::Rng;

use super::Material;
use crate::scene::texture::{self as tx, Rgb, lerp, pick, scale, srgb, vary};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mullion {
    Cross,
    Sash,
    Single,
    Tilt,
}

#[derive(Debug, Clone)]
pub(super) struct Style {
    pub(super) material: Material,
    pub(super) wall: Rgb,
    pub(super) trim: Rgb,
    pub(super) frame: Rgb,
    pub(super) shutter: Rgb,
    pub(super) plinth: Rgb,
    pub(super) mullion: Mullion,
    pub(super) shutters: bool,
    pub(super) surrounds: bool,
    pub(super) arches: bool,
    pub(super) balconies: bool,
}

pub(super) const PLASTERS: [u32; 8] = [
    0xd8b27a, 0xd9a08b, 0xe6dcc2, 0xe5cf86, 0xb9c4c9, 0xc47a5a, 0xe9e4da, 0xa9b89a,
];
const BRICKS: [u32; 5] = [0x9b4a35, 0x7a3b2b, 0xc2a06a, 0xb0603e, 0x8a5a48];
pub(crate) const STONES: [u32; 5] = [0xc8a97e, 0xbdb7aa, 0xa8705a, 0x9a9890, 0xd6c7a4];
const PANELS: [u32; 6] = [0x9fa3a3, 0x55595d, 0xb36a4c, 0xd8d8d2, 0x5f7f7a, 0x8c7a66];
pub(super) const FRAMES: [u32; 8] = [
    0xf2f2ee, 0x35383a, 0x5b3a22, 0x2f5a3e, 0x6a2424, 0x2e4a6e, 0xe8dcc0, 0x8a8f92,
];
pub(super) const SHUTTERS: [u32; 7] = [
    0x3d6b4a, 0x2f5577, 0x6e4a2c, 0x8b8f88, 0x9a3b2c, 0x5e7c8c, 0xc9b48a,
];
pub(super) const FABRICS: [u32; 12] = [
    0xf0ece0, 0xe8dcc0, 0xb23a3a, 0x3a5a9a, 0x4c7a4c, 0xd9b44a, 0x7a4a7a, 0xe0a0a0, 0x9aa0a8,
    0x704030, 0xf2f2f2, 0x20a0a0,
];

pub(super) fn style(material: Material, r: &mut impl Rng) -> Style {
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
pub(super) enum Glass {
    Reflect,
    Curtains,
    Blinds,
    Dark,
    Roller,
}
