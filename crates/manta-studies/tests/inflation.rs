//! The rise of the inflation protocol stopped at the first inversion of watched domes gives
//! the same events up to there as the whole rise, and no more, under volume and under pressure
//! control: a 1 x 2 strip of a 5.0 mm and a 6.5 mm paper dome on one inlet (root clamped),
//! coarse mesh.

use manta_geometry::{DomeSpec, SheetDesign};
use manta_model::Material;
use manta_studies::protocols::{
    first_inversion_events, inflate_and_vent, InflationOptions, RiseControl,
};
use manta_studies::sheet::{Sheet, SheetSetup};

fn strip() -> Sheet {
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

/// Checks the stopped rises of both domes against the whole rise under `control`.
fn stopped_rises_agree_with_the_whole_rise(control: RiseControl) {
    let opts = InflationOptions {
        control,
        ..InflationOptions::default()
    };
    let mut sheet = strip();
    let u0 = vec![0.0; 3 * sheet.model.num_nodes()];
    let whole = inflate_and_vent(&mut sheet, &[0], &u0, &opts)
        .unwrap()
        .events;
    println!(
        "{control:?}, whole rise: {:?}",
        whole
            .iter()
            .map(|e| (e.pressure_kpa, e.inverted.clone(), e.reverted.clone()))
            .collect::<Vec<_>>()
    );
    assert!(
        whole.len() >= 2,
        "the two heights invert one after the other"
    );
    for dome in 0..2 {
        let k = whole
            .iter()
            .position(|e| e.inverted.contains(&dome))
            .expect("every dome inverts in the whole rise");
        let mut sheet = strip();
        let first = first_inversion_events(&mut sheet, &[0], &u0, &[dome], &opts).unwrap();
        assert_eq!(
            first.len(),
            k + 1,
            "dome {dome}: events up to its inversion"
        );
        for (a, b) in first.iter().zip(&whole) {
            assert_eq!((&a.inverted, &a.reverted), (&b.inverted, &b.reverted));
            let diff = (a.pressure_kpa - b.pressure_kpa).abs();
            assert!(
                diff <= 1e-9 * b.pressure_kpa,
                "dome {dome}: {diff} kPa apart"
            );
        }
    }
}

#[test]
fn under_volume_control_the_stopped_rise_has_the_events_of_the_whole_rise_up_to_it() {
    stopped_rises_agree_with_the_whole_rise(RiseControl::Volume);
}

#[test]
fn under_pressure_control_the_stopped_rise_has_the_events_of_the_whole_rise_up_to_it() {
    stopped_rises_agree_with_the_whole_rise(RiseControl::Pressure);
}
