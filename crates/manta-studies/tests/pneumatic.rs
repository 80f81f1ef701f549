//! Pneumatic test of the paper's dome (h = 6.5 mm): pressure and volume control agree on the
//! inversion pressure, the volume grows along the volume-controlled path, and the vented final
//! state comes with consistent certificates.

use manta_solvers::CriticalKind;
use manta_studies::dome::pneumatic::{run, PneumaticOptions, VentedState};
use manta_studies::dome::DomeCell;

#[test]
fn paper_dome_inverts_under_pressure() {
    let cell = DomeCell {
        mesh_size: 1.0,
        ..DomeCell::default()
    };
    let r = run(&cell, &PneumaticOptions::default()).expect("pneumatic test");
    println!(
        "nodes {} dofs {} newton {} wall {:.1} s",
        r.nodes, r.dofs, r.newton_iterations, r.wall_s
    );
    println!(
        "inversion {:?} kPa (first critical {:?} {:?}), p-V max {:?} kPa at {:?} mm^3, \
         min after {:?} kPa, snap back {:?} kPa",
        r.inversion_pressure_kpa,
        r.first_critical_kind,
        r.first_critical_pressure_kpa,
        r.max_pressure_on_pv_kpa,
        r.max_pressure_volume_mm3,
        r.min_pressure_after_max_kpa,
        r.snap_back_pressure_kpa
    );
    println!(
        "vented {:?}, apex {:?} mm, V {:?} mm^3\n  vented {:?}\n  sealed {:?}",
        r.vented_final_state,
        r.final_apex_displacement_mm,
        r.final_volume_mm3,
        r.vented_certificate,
        r.sealed_certificate
    );
    for s in &r.stages {
        println!("  {s:?}");
    }

    let p_inv = r.inversion_pressure_kpa.expect("an inversion pressure");
    assert!(
        p_inv.is_finite() && p_inv > 0.0,
        "inversion pressure {p_inv}"
    );
    assert!(p_inv < PneumaticOptions::default().max_pressure_kpa);

    // the volume-controlled p-V curve passes a pressure maximum that agrees with pressure control
    let pv = &r.pv_curve[..r.pv_volume_controlled];
    assert!(pv.len() > 10, "volume control made {} points", pv.len());
    let (k, pmax) = pv
        .iter()
        .enumerate()
        .map(|(k, p)| (k, p.pressure_kpa))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!(k + 1 < pv.len(), "the pressure maximum is the last point");
    assert!(
        pv[k + 1..].iter().any(|p| p.pressure_kpa < pmax),
        "pressure drops after the maximum"
    );
    // A limit point is the pressure maximum of the symmetric branch; an asymmetric
    // bifurcation must come before that maximum.
    match r.first_critical_kind {
        Some(CriticalKind::LimitPoint) => assert!(
            (pmax - p_inv).abs() <= 0.01 * p_inv,
            "p-V maximum {pmax} vs inversion pressure {p_inv}"
        ),
        kind => assert!(
            p_inv <= pmax * 1.001,
            "{kind:?} at {p_inv} kPa after the p-V maximum {pmax}"
        ),
    }
    // the snap under pressure ends inverted for this bistable dome
    assert!(
        r.stages
            .iter()
            .any(|s| s.stage == "snap" && s.outcome == "completed"),
        "{:?}",
        r.stages
    );
    assert_eq!(r.max_pressure_on_pv_kpa, Some(pmax));
    for w in pv.windows(2) {
        assert!(
            w[1].volume_mm3 > w[0].volume_mm3,
            "volume not increasing: {} -> {}",
            w[0].volume_mm3,
            w[1].volume_mm3
        );
    }

    // final vented state and its certificates: reported only when a stable inverted state was
    // reached before venting; otherwise the study must say the vent is inconclusive
    let Some(state) = r.vented_final_state else {
        assert!(
            r.stages
                .iter()
                .any(|s| s.stage == "vent" && s.outcome == "inconclusive"),
            "no vented state and no inconclusive note: {:?}",
            r.stages
        );
        println!("vent inconclusive: {:?}", r.stages);
        return;
    };
    let vented = r.vented_certificate.as_ref().expect("vented certificate");
    let sealed = r.sealed_certificate.as_ref().expect("sealed certificate");
    let d = r
        .final_apex_displacement_mm
        .expect("final apex displacement");
    match state {
        VentedState::Ground => {
            assert!(d.abs() < 1e-3, "ground state apex displacement {d}");
            assert!(vented.stable && vented.negative_pivots == 0);
        }
        VentedState::Inverted => assert!(d > cell.height, "inverted apex displacement {d}"),
    }
    assert!(vented.is_equilibrium && sealed.is_equilibrium);
    assert_eq!(
        vented.stable,
        vented.negative_pivots == 0 && vented.zero_pivots == 0
    );
    assert_eq!(
        sealed.stable,
        sealed.negative_pivots == 0 && sealed.zero_pivots == 0
    );
    // sealing adds the positive gas stiffness: it can only remove negative pivots
    assert!(sealed.negative_pivots <= vented.negative_pivots);
    assert!(r.nodes > 0 && r.dofs == 3 * r.nodes && r.newton_iterations > 0);
}
