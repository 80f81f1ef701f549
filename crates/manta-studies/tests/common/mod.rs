//! Designs shared by the study tests (each test crate uses some of them).
#![allow(dead_code)]

use manta_geometry::{DomeSpec, SheetDesign};
use manta_model::Material;
use manta_studies::fin::FinDesign;
use manta_studies::sheet::{Sheet, SheetSetup};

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

/// A 1 x 2 strip of a 5.0 mm and a 6.5 mm paper dome on one inlet, root clamped, mesh 2.4:
/// the two heights invert one after the other.
pub fn two_height_strip() -> Sheet {
    let mut design = SheetDesign::grid(1, 2, 22.0, &[DomeSpec::paper(5.0), DomeSpec::paper(6.5)]);
    design.domes.iter_mut().for_each(|d| d.inlet = 0);
    Sheet::build(SheetSetup {
        design,
        material: Material::StVenantKirchhoff {
            youngs: 26.0,
            poisson: 0.45,
        },
        density: 1.22e-9,
        mesh_size: 2.4,
        sheet_size_factor: 1.0,
        clamped_segments: vec![3],
        gravity: None,
        liquid_density: 0.0,
    })
    .unwrap()
}
