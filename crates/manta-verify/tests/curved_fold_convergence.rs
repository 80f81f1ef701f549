//! A rigid *curved* fold: spherical cap (base radius R = 8, rise 6.5 mm, a 78 degree kink at
//! the base circle) joined to a flat annulus out to 12 mm, uniform pressure 1 kPa, linear,
//! against the axisymmetric thin-shell solution of [`manta_verify::axisymmetric`] (conical
//! frustum elements, Richardson of two fine meshes).
//!
//! Measured (compliance `f . u` relative to the axisymmetric value, meshes h = 0.8, 0.56,
//! 0.4, 0.28 mm):
//! * outer edge hinged: -1.2e-2, -2.4e-4, +1.3e-3, +7.2e-4; the remaining ~1e-3 is the
//!   difference between the two first-order shell theories (the clamped cap alone, no fold,
//!   differs by -6.3e-4 on fine meshes);
//! * outer edge clamped: +3.3e-2, +2.1e-2, +1.3e-2, +6.1e-3 (rate 1.6 over the range, 2.1 on the
//!   last step). The same errors with rise 3.2 (a 44 degree kink) and a clamped-clamped flat
//!   annulus 8..12 alone is off by +38 % at h = 0.8 (rate 2): the clamped strip, not the fold,
//!   sets the error;
//! * smooth fits across the base circle (no crease): +140 % (a spurious hinge).
//!
//! The one-sided stencil width matters at O(h^2) only (hinged, h = 0.8 / 0.4 / 0.2): the
//! default two rings -1.2e-2 / +1.3e-3 / +7e-5; a compact stencil (first ring plus its
//! edge neighbours) +1.1e-2 / +4.3e-3 / +4.3e-4; three rings -9.2e-2 / -1.1e-2 / -1.7e-3.
//! The crease penalty beta = 1e3 -> 1e4 changes the compliance by -2e-4 (h = 0.8).
//! Measured with `stiffness_conv axi` (manta-studies example).

use manta_model::{Cavity, CavityControl, EdgeCondition, Material, ShellModel, ShellSpec};
use manta_verify::axisymmetric::{AxisymmetricLoad, AxisymmetricShell, Domain, Edge};
use manta_verify::linear::linear_compliance;
use manta_verify::meshes::CapAnnulus;

const R: f64 = 8.0;
const RISE: f64 = 6.5;
const OUTER: f64 = 12.0;
const T: f64 = 0.75;
const E: f64 = 26.0;
const NU: f64 = 0.45;
const P: f64 = 1e-3;

/// Compliance `f . u` (N mm) of the shell model on the [`CapAnnulus`] mesh of size `h`: outer
/// circle pinned, clamped or hinged, fold at the base circle (`crease`) or smooth fits across
/// it.
fn shell_compliance(rise: f64, h: f64, clamped: bool, crease: bool) -> f64 {
    let (mesh, region) = CapAnnulus::new(R, rise, OUTER, h).mesh().unwrap();
    let triangles = mesh.triangles.clone();
    let mut spec = ShellSpec::new(
        mesh,
        T,
        Material::StVenantKirchhoff {
            youngs: E,
            poisson: NU,
        },
    );
    let on_rim = |q: [f64; 3]| (q[0].hypot(q[1]) - OUTER).abs() < 1e-6 * OUTER;
    spec.fix_nodes_where(on_rim, &[0, 1, 2]);
    if clamped {
        spec.edges_where(on_rim, EdgeCondition::Clamped);
    }
    if crease {
        spec.regions = Some(region);
    }
    spec.cavities.push(Cavity {
        name: "under".into(),
        triangles,
        control: CavityControl::Pressure {
            reference_pressure: -P,
            scaled: true,
        },
    });
    linear_compliance(&mut ShellModel::new(spec).unwrap())
        .unwrap()
        .0
}

/// The cap + annulus of this file as an axisymmetric shell, outer circle clamped or hinged.
fn axisymmetric_shell(rise: f64, clamped: bool) -> AxisymmetricShell {
    AxisymmetricShell {
        base_radius: R,
        rise,
        outer_radius: OUTER,
        thickness: T,
        youngs: E,
        poisson: NU,
        edge: if clamped { Edge::Clamped } else { Edge::Hinged },
        domain: Domain::CapAndAnnulus,
    }
}

/// Axisymmetric compliance on `n` meridian segments, and the apex `U_z`.
fn axisymmetric(rise: f64, clamped: bool, n: usize) -> (f64, f64) {
    let s = axisymmetric_shell(rise, clamped)
        .solve(AxisymmetricLoad::Pressure(P), n)
        .unwrap();
    (s.work, s.first_uz)
}

/// Richardson extrapolation of the axisymmetric compliance from 250 and 500 segments.
fn reference(rise: f64, clamped: bool) -> f64 {
    axisymmetric_shell(rise, clamped)
        .solve_extrapolated(AxisymmetricLoad::Pressure(P), 250)
        .unwrap()
        .work
}

#[test]
fn axisymmetric_reference_matches_the_clamped_disk() {
    // flat disk of radius 12 clamped at its edge: w0 = q a^4 / (64 D), f . u = pi q^2 a^6 / (192 D)
    let d = E * T.powi(3) / (12.0 * (1.0 - NU * NU));
    let (c, w) = axisymmetric(0.0, true, 250);
    let w_exact = P * OUTER.powi(4) / (64.0 * d);
    let c_exact = std::f64::consts::PI * P * P * OUTER.powi(6) / (192.0 * d);
    assert!((w.abs() / w_exact - 1.0).abs() < 1e-6, "{w} {w_exact}");
    assert!((c / c_exact - 1.0).abs() < 1e-6, "{c} {c_exact}");
}

#[test]
fn curved_fold_converges_to_the_axisymmetric_solution() {
    let meshes = [0.8, 0.56, 0.4, 0.28];
    for clamped in [false, true] {
        let c_ref = reference(RISE, clamped);
        let errors: Vec<f64> = meshes
            .iter()
            .map(|&h| shell_compliance(RISE, h, clamped, true) / c_ref - 1.0)
            .collect();
        let rate = (errors[0].abs() / errors[3].abs()).ln() / (meshes[0] / meshes[3]).ln();
        let shown: Vec<String> = errors.iter().map(|e| format!("{e:+.3e}")).collect();
        println!(
            "clamped {clamped}: compliance errors {shown:?} on h = {meshes:?}, rate {rate:.2}"
        );
        if clamped {
            // measured +3.3e-2 ... +6.1e-3, rate 1.63
            assert!(errors.iter().all(|&e| e > 0.0), "{errors:?}");
            assert!(errors[3] < 8e-3, "{errors:?}");
            assert!(rate > 1.4, "{rate}");
        } else {
            // measured -1.2e-2, -2.4e-4, +1.3e-3, +7.2e-4
            assert!(errors[0].abs() < 1.5e-2, "{errors:?}");
            assert!(errors[1..].iter().all(|e| e.abs() < 2e-3), "{errors:?}");
        }
    }
}

#[test]
fn smooth_fits_across_the_curved_fold_are_a_spurious_hinge() {
    let c_ref = reference(RISE, false);
    let error = shell_compliance(RISE, 0.56, false, false) / c_ref - 1.0;
    // measured +1.42 (the fold turned into an elastic hinge of stiffness ~ D / h)
    assert!(error > 0.5, "{error}");
}
