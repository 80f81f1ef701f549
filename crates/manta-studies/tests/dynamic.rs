//! Dome snap dynamics on a coarse mesh and a short protocol (the full studies are run from
//! `manta dome dynamic`).

use manta_studies::dome::dynamic::{self, DynamicDomeOptions};
use manta_studies::dome::DomeCell;

#[test]
fn pulse_snaps_the_dome_through_and_the_energy_audit_closes() {
    let cell = DomeCell {
        height: 6.5,
        mesh_size: 2.0,
        ..DomeCell::default()
    };
    let opts = DynamicDomeOptions {
        pulse_pressure_kpa: Some(140.0),
        rise_s: 0.5e-3,
        vent_s: 0.5e-3,
        settle_periods: 1.0,
        ring_periods: 1.0,
        adaptive_tolerance_mm: Some(1e-2),
        ..DynamicDomeOptions::default()
    };
    let r = dynamic::run(&cell, &opts).unwrap();
    println!(
        "final {} apex {:.3} mm, snap {:?} s, f1 {:.1} Hz, ringing {:?} Hz, balance {:.2e}, {} steps, {:.1} s",
        r.final_state,
        r.final_apex_displacement_mm,
        r.snap_time_s,
        r.first_frequency_hz,
        r.ringing_frequency_hz,
        r.energy_balance_error,
        r.steps,
        r.wall_s
    );
    assert!(r.failure.is_none(), "{:?}", r.failure);
    // the coarse test mesh is too stiff to stay inverted (the final states of the paper's
    // cells need the default mesh, see `manta dome dynamic`): check the snap and the audit
    assert!(r.final_state == "inverted" || r.final_state == "ground");
    let snap = r.snap_time_s.expect("the apex passes the sheet plane");
    assert!(snap > 0.0 && snap < 2e-3, "snap at {snap} s");
    assert!(r.snap_pressure_kpa.unwrap() > 0.0);
    assert!(r.energy_balance_error < 1e-6);
    assert!(r.external_work_mj > 0.0 && r.dissipated_mj > 0.0);
    assert!(r.peak_apex_velocity_mm_s > 0.0);
}

#[test]
fn invalid_options_name_the_field() {
    let opts = DynamicDomeOptions {
        rise_s: -1.0,
        ..DynamicDomeOptions::default()
    };
    let e = dynamic::run(&DomeCell::default(), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rise"), "{e}");
}
