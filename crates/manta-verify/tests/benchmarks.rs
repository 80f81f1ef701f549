//! The verification problems 1-11 (see the crate doc) on the test-suite meshes; every record must be within its
//! tolerance (the `manta verify` command runs the same problems on finer meshes).

use manta_verify::{run, Fidelity};

fn check(problem: u32) {
    let records = run(problem, Fidelity::Test)
        .unwrap_or_else(|e| panic!("problem {problem} failed to run: {e}"));
    assert!(!records.is_empty());
    let mut failed = Vec::new();
    for r in &records {
        println!(
            "{} | {} | reference {} | computed {:.6} | rel. error {:.2e} (tol {}) | {} | {:.2} s",
            r.problem,
            r.quantity,
            r.reference,
            r.computed,
            r.rel_error,
            r.tolerance,
            r.mesh,
            r.wall_s
        );
        if !r.passed {
            failed.push(format!(
                "{}: {} = {} vs {} (rel. error {:.3e} > {})",
                r.problem, r.quantity, r.computed, r.reference, r.rel_error, r.tolerance
            ));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn p01_scordelis_lo_roof() {
    check(1);
}
#[test]
fn p02_pinched_cylinder() {
    check(2);
}
#[test]
fn p03_pinched_hemisphere() {
    check(3);
}
#[test]
fn p04_cantilever_end_moment() {
    check(4);
}
#[test]
fn p05_cantilever_end_shear() {
    check(5);
}
#[test]
fn p06_hinged_roof_snap_through_and_snap_back() {
    check(6);
}
#[test]
fn p07_clamped_cap_axisymmetric_snap() {
    check(7);
}
#[test]
fn p08_clamped_cap_asymmetric_bifurcation() {
    check(8);
}
#[test]
fn p09_inflated_neo_hookean_sphere() {
    check(9);
}
#[test]
fn p10_sphere_external_pressure() {
    check(10);
}

#[test]
fn p11_clamped_plate_first_frequency() {
    check(11);
}

#[test]
fn unknown_problem_is_an_error() {
    assert!(run(12, Fidelity::Test).is_err());
}
