//! Designs shared by the study tests.

use manta_studies::fin::FinDesign;

/// A one-dome fin: the default outline at span and root chord 40 mm, one bistable row, mesh
/// 2.4 (a solve of its all-active state takes about 5 s).
pub fn one_dome_fin() -> FinDesign {
    FinDesign {
        span: 40.0,
        root_chord: 40.0,
        rows: 1,
        bistable_rows: 1,
        mesh_size: 2.4,
        ..FinDesign::default()
    }
}

/// A two-dome fin: a 46 x 25 mm rectangle, one bistable dome at the leading edge and one
/// metastable dome behind it (UC 20 mm), mesh 2.6: the smallest fin a burst can pulse.
#[allow(dead_code)] // not every test file that shares this module bursts
pub fn two_dome_fin() -> FinDesign {
    FinDesign {
        outline: vec![[0.0, 0.0], [46.0, 0.0], [46.0, 25.0], [0.0, 25.0]],
        cell: 20.0,
        rows: 2,
        bistable_rows: 1,
        mesh_size: 2.6,
        ..FinDesign::default()
    }
}
