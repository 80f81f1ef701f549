//! The rise of the inflation protocol stopped at the first inversion of watched domes gives
//! the same events up to there as the whole rise, and no more, under volume and under pressure
//! control: a 1 x 2 strip of a 5.0 mm and a 6.5 mm paper dome on one inlet (root clamped),
//! coarse mesh.

mod common;

use common::two_height_strip;
use manta_studies::protocols::{
    first_inversion_events, inflate_and_vent, InflationOptions, RiseControl,
};

/// Checks the stopped rises of both domes against the whole rise under `control`.
fn stopped_rises_agree_with_the_whole_rise(control: RiseControl) {
    let opts = InflationOptions {
        control,
        ..InflationOptions::default()
    };
    let mut sheet = two_height_strip();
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
        let mut sheet = two_height_strip();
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
