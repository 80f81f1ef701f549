//! The overdamped snap on a 1 x 2 strip of a 5.0 mm and a 6.5 mm paper dome on one inlet
//! (root clamped, coarse mesh), inflated under pressure control: its landing converges in its
//! tolerance (0.04 and 0.01 mm give one vented state), and it inverts the domes that energy
//! minimisation inverts, at the same events (within a pressure step). (The two vented sheets are not the same state:
//! with the same dome inverted, minimisation rests at 32.60 mJ and the flow at 32.49 mJ.) A
//! bad tolerance is refused by name.

mod common;

use common::two_height_strip;
use manta_studies::protocols::{
    inflate_and_vent, Inflation, InflationOptions, RiseControl, SnapModel,
};

fn options(snap: SnapModel) -> InflationOptions {
    InflationOptions {
        control: RiseControl::Pressure,
        snap,
        ..InflationOptions::default()
    }
}

fn inflate(snap: SnapModel) -> Inflation {
    let mut sheet = two_height_strip();
    let u0 = vec![0.0; 3 * sheet.model.num_nodes()];
    let run = inflate_and_vent(&mut sheet, &[0], &u0, &options(snap)).unwrap();
    let events: Vec<_> = run
        .events
        .iter()
        .map(|e| (e.pressure_kpa, e.inverted.clone(), e.reverted.clone()))
        .collect();
    let vented = run.vented.as_ref().unwrap();
    println!(
        "{snap:?}: events {events:?}, vented {:?} {} mJ, {} iterations",
        vented.inverted, vented.strain_energy_mj, run.iterations
    );
    run
}

/// Same events (domes, pressures within one nominal pressure step) and the same domes
/// inverted after venting, certified stable. An event's pressure is the last stable point
/// before its jump: after an earlier jump the two runs start their load steps from states that
/// agree only to the solver's tolerance, and the fold is found within the path's step, not to
/// the digit (at tolerance 0.01 the second event came at 73.105 against 73.466 kPa).
fn assert_same_events(a: &Inflation, b: &Inflation) {
    let step = InflationOptions::default().step_kpa;
    assert_eq!(a.events.len(), b.events.len());
    for (x, y) in a.events.iter().zip(&b.events) {
        assert_eq!((&x.inverted, &x.reverted), (&y.inverted, &y.reverted));
        let diff = (x.pressure_kpa - y.pressure_kpa).abs();
        assert!(diff <= step, "events {diff} kPa apart");
    }
    let (x, y) = (a.vented.as_ref().unwrap(), b.vented.as_ref().unwrap());
    assert!(x.stable && y.stable);
    assert_eq!(x.inverted, y.inverted);
}

#[test]
fn the_overdamped_snap_converges_in_its_tolerance_and_inverts_what_minimisation_inverts() {
    let minimised = inflate(SnapModel::Minimize);
    let coarse = SnapModel::Overdamped { tolerance_mm: 0.04 };
    let flowed = inflate(coarse);
    let fine = inflate(SnapModel::Overdamped { tolerance_mm: 0.01 });
    assert!(minimised.events.len() >= 2, "both domes snap on the way up");
    assert_same_events(&minimised, &flowed);
    assert_same_events(&flowed, &fine);
    // the landing converges: one vented state for both tolerances
    let (x, y) = (flowed.vented.unwrap(), fine.vented.unwrap());
    let diff = (x.strain_energy_mj - y.strain_energy_mj).abs();
    assert!(diff <= 1e-6 * x.strain_energy_mj, "{diff} mJ apart");
    let moved =
        x.u.iter()
            .zip(&y.u)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
    assert!(moved < 1e-4, "the vented states are {moved} mm apart");
    // The flow, not the minimiser, decided where the sheet rests: it took iterations of its
    // own. Where the minimiser lands is not asserted: it depends on round-off (it rested at
    // 32.597 mJ with the assembly's sums in colour order, and at the flow's 32.488 mJ with
    // them in the order of the nested parts), which is why the flow exists.
    assert!(flowed.iterations > minimised.iterations);
    assert_eq!(flowed.snap, coarse);
}

#[test]
fn a_bad_snap_tolerance_is_named() {
    let mut sheet = two_height_strip();
    let u0 = vec![0.0; 3 * sheet.model.num_nodes()];
    for bad in [0.0, -1.0, f64::NAN] {
        let opts = options(SnapModel::Overdamped { tolerance_mm: bad });
        let err = inflate_and_vent(&mut sheet, &[0], &u0, &opts).unwrap_err();
        assert!(err.to_string().contains("snap tolerance"), "{err}");
    }
}
