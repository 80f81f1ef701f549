//! The quasi-static dynamic protocol against the static pneumatic (arc-length) path on a coarse
//! h = 3.2 mm cell: the dissipative run jumps after the static limit point (the ramp is finite,
//! so it overshoots a little) and, vented, lands in the same zero-pressure state.

use manta_studies::dome::dynamic::{self, DynamicDomeOptions, Protocol};
use manta_studies::dome::pneumatic::{self, PneumaticOptions, VentedState};
use manta_studies::dome::DomeCell;

#[test]
fn quasi_static_jump_follows_the_arc_length_limit_point_and_lands_in_the_static_state() {
    let cell = DomeCell {
        height: 3.2,
        mesh_size: 2.0,
        ..DomeCell::default()
    };
    let stat = pneumatic::run(&cell, &PneumaticOptions::default()).expect("pneumatic test");
    let p_inv = stat.inversion_pressure_kpa.expect("a limit point");
    let opts = DynamicDomeOptions {
        protocol: Protocol::QuasiStatic,
        pulse_pressure_kpa: Some(1.5 * p_inv),
        quasi_static_periods: 20.0,
        ..DynamicDomeOptions::default()
    };
    let q = dynamic::run(&cell, &opts).unwrap();
    println!(
        "static: limit point {p_inv:.3} kPa, vented {:?} at apex {:?} mm; quasi-static: apex \
         passes the sheet at {:?} kPa, final {} at apex {:.4} mm, {} steps, {:.1} s",
        stat.vented_final_state,
        stat.final_apex_displacement_mm,
        q.snap_pressure_kpa,
        q.final_state,
        q.final_apex_displacement_mm,
        q.steps,
        q.wall_s
    );
    assert!(q.failure.is_none(), "{:?}", q.failure);
    let jump = q.snap_pressure_kpa.expect("the quasi-static run jumps");
    // the apex passes the sheet after the static limit point, late: the heavy mass damping
    // (3 x critical) makes the response lag the ramp, most near the fold (43 % at 20 periods
    // on this mesh, 23 % at 60 periods on mesh 1.0, see `manta dome dynamic --quasi-static`)
    assert!(
        jump > p_inv && jump < 1.6 * p_inv,
        "jump at {jump} kPa vs {p_inv}"
    );
    let vented = stat.vented_final_state.expect("a vented state");
    let want = match vented {
        VentedState::Inverted => "inverted",
        VentedState::Ground => "ground",
    };
    assert_eq!(q.final_state, want);
    if vented == VentedState::Inverted {
        let a = stat.final_apex_displacement_mm.unwrap();
        assert!(
            (q.final_apex_displacement_mm - a).abs() < 1e-3 * a,
            "{} vs {a}",
            q.final_apex_displacement_mm
        );
    }
}
