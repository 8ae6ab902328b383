//! The fixed layout of pillars, beams, the roof and objects, and `is_free`, which keeps
//! cameras out of them.

use std::sync::OnceLock;

use nalgebra::Vector3;

use super::{RELIEF_DEPTH, RELIEF_FROM_Z, SIZE};

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    WestPillar,
    WestBeam,
    EastPillar,
    Roof,
    Basin,
    Plinth,
    Sculpture,
    Kiosk,
    /// Some(true): a backrest on the south edge, Some(false): on the north edge.
    Bench {
        back_south: Option<bool>,
    },
    Planter,
    Lamp,
    Bin,
    Board,
    Bollard,
}

/// A fixed piece of the layout with the box that `is_free` keeps cameras out of.
#[derive(Debug, Clone, Copy)]
pub(super) struct Item {
    pub(super) kind: Kind,
    pub(super) min: [f64; 3],
    pub(super) max: [f64; 3],
}

const WEST_PILLARS_Y: [f64; 6] = [6.0, 11.0, 16.0, 21.0, 26.0, 31.0];
pub(super) const FOUNTAIN: [f64; 2] = [17.0, 17.5];
pub(super) const KIOSK: [f64; 6] = [20.3, 32.6, 0.0, 23.5, 35.2, 2.8];
pub(super) const LAWN: [f64; 4] = [3.4, 11.5, 9.2, 23.5];
pub(super) const GRAVEL: [f64; 4] = [29.8, 7.5, 33.3, 15.0];
pub(super) const ROOF_X: f64 = 33.8;
pub(super) const PLAZA_RADIUS: f64 = 6.2;

pub(super) fn layout() -> &'static [Item] {
    static LAYOUT: OnceLock<Vec<Item>> = OnceLock::new();
    LAYOUT.get_or_init(|| {
        let mut v = Vec::new();
        let mut add = |kind, min: [f64; 3], max: [f64; 3]| v.push(Item { kind, min, max });
        for y in WEST_PILLARS_Y {
            add(
                Kind::WestPillar,
                [2.35, y - 0.25, 0.0],
                [2.85, y + 0.25, 4.2],
            );
        }
        add(Kind::WestBeam, [2.35, 5.75, 4.2], [2.85, 31.25, 4.6]);
        for i in 0..9 {
            let y = 3.0 + i as f64 * 3.75;
            add(Kind::EastPillar, [33.9, y - 0.3, 0.0], [34.5, y + 0.3, 4.4]);
        }
        add(Kind::Roof, [ROOF_X, 0.0, 4.4], [39.0, 36.0, 5.0]);
        let [fx, fy] = FOUNTAIN;
        add(
            Kind::Basin,
            [fx - 2.0, fy - 2.0, 0.0],
            [fx + 2.0, fy + 2.0, 0.5],
        );
        add(
            Kind::Plinth,
            [fx - 0.35, fy - 0.35, 0.5],
            [fx + 0.35, fy + 0.35, 1.9],
        );
        add(
            Kind::Sculpture,
            [fx - 0.45, fy - 0.45, 1.9],
            [fx + 0.45, fy + 0.45, 2.8],
        );
        // The kiosk with its overhanging roof.
        add(
            Kind::Kiosk,
            [KIOSK[0] - 0.3, KIOSK[1] - 0.3, 0.0],
            [KIOSK[3] + 0.3, KIOSK[4] + 0.3, KIOSK[5] + 0.25],
        );
        for (x, y, south) in [
            (8.0, 1.3, true),
            (16.0, 1.3, true),
            (24.0, 1.3, true),
            (10.0, 34.6, false),
            (28.0, 34.6, false),
        ] {
            add(
                Kind::Bench {
                    back_south: Some(south),
                },
                [x - 0.9, y - 0.3, 0.0],
                [x + 0.9, y + 0.3, 0.9],
            );
        }
        for (x, y) in [(17.0, 12.9), (17.0, 22.1)] {
            add(
                Kind::Bench { back_south: None },
                [x - 0.9, y - 0.25, 0.0],
                [x + 0.9, y + 0.25, 0.45],
            );
        }
        for (x, y) in [
            (12.0, 1.3),
            (20.0, 1.3),
            (28.0, 1.3),
            (15.5, 34.3),
            (31.5, 34.3),
            (5.0, 34.3),
        ] {
            add(
                Kind::Planter,
                [x - 0.55, y - 0.55, 0.0],
                [x + 0.55, y + 0.55, 0.7],
            );
        }
        for (x, y) in [
            (14.0, 13.0),
            (20.0, 13.0),
            (14.0, 22.0),
            (19.6, 22.0),
            (31.5, 6.0),
            (31.5, 29.0),
            (4.5, 3.0),
        ] {
            add(
                Kind::Lamp,
                [x - 0.25, y - 0.25, 0.0],
                [x + 0.25, y + 0.25, 4.3],
            );
        }
        for (x, y) in [(5.0, 4.5), (31.0, 31.5), (13.6, 17.5), (26.0, 33.0)] {
            add(
                Kind::Bin,
                [x - 0.25, y - 0.25, 0.0],
                [x + 0.25, y + 0.25, 0.95],
            );
        }
        add(Kind::Board, [31.0, 16.0, 0.0], [31.15, 17.8, 2.3]);
        for x in [16.0, 17.3, 18.6] {
            add(Kind::Bollard, [x - 0.1, 32.6, 0.0], [x + 0.1, 32.8, 0.9]);
        }
        v
    })
}

/// Where cameras may stand: true when `p` is inside the courtyard (0 < z < 18), at least
/// `margin` from every facade and outside every pillar, beam, roof and object box grown by
/// `margin` (at ground level: outside their footprints). Facade relief (sills, balconies,
/// canopies, signs) stands out at most `RELIEF_DEPTH` above `RELIEF_FROM_Z`, so from that
/// height (less the margin) up a point must be `RELIEF_DEPTH + margin` from the facades.
/// The layout is fixed, so this holds for every seed.
pub fn is_free(p: &Vector3<f64>, margin: f64) -> bool {
    if !(p.z > 0.0 && p.z < SIZE[2]) {
        return false;
    }
    let wall = if p.z >= RELIEF_FROM_Z - margin {
        RELIEF_DEPTH + margin
    } else {
        margin
    };
    if p.x < wall || p.x > SIZE[0] - wall || p.y < wall || p.y > SIZE[1] - wall {
        return false;
    }
    !layout()
        .iter()
        .any(|it| (0..3).all(|k| p[k] > it.min[k] - margin && p[k] < it.max[k] + margin))
}
