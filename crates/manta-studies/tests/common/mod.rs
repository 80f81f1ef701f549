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
