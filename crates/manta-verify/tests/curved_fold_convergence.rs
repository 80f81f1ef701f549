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

/// One shell of this file: cap of rise `rise` and annulus out to [`OUTER`] (or the annulus
/// alone, both circles supported), outer circle clamped or hinged, rigid fold at the base
/// circle (`crease`) or smooth fits across it, fold penalty `crease_penalty` (None: the
/// default).
#[derive(Clone, Copy)]
struct Case {
    rise: f64,
    domain: Domain,
    clamped: bool,
    crease: bool,
    crease_penalty: Option<f64>,
}

impl Case {
    /// Cap and annulus with the rigid fold and the default penalty.
    fn new(rise: f64, clamped: bool) -> Self {
        Case {
            rise,
            domain: Domain::CapAndAnnulus,
            clamped,
            crease: true,
            crease_penalty: None,
        }
    }

    /// Compliance `f . u` (N mm) of the shell model on the [`CapAnnulus`] mesh of size `h`.
    fn shell_compliance(&self, h: f64) -> f64 {
        let (mesh, region) = CapAnnulus {
            domain: self.domain,
            ..CapAnnulus::new(R, self.rise, OUTER, h)
        }
        .mesh()
        .unwrap();
        let triangles = mesh.triangles.clone();
        let mut spec = ShellSpec::new(
            mesh,
            T,
            Material::StVenantKirchhoff {
                youngs: E,
                poisson: NU,
            },
        );
        let annulus_only = self.domain == Domain::AnnulusOnly;
        let on_rim = move |q: [f64; 3]| {
            let r = q[0].hypot(q[1]);
            (r - OUTER).abs() < 1e-6 * OUTER || (annulus_only && (r - R).abs() < 1e-6 * R)
        };
        spec.fix_nodes_where(on_rim, &[0, 1, 2]);
        if self.clamped {
            spec.edges_where(on_rim, EdgeCondition::Clamped);
        }
        if self.crease {
            spec.regions = Some(region);
        }
        if let Some(beta) = self.crease_penalty {
            spec.crease_penalty = beta;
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

    /// The case as an axisymmetric shell.
    fn axisymmetric_shell(&self) -> AxisymmetricShell {
        AxisymmetricShell {
            base_radius: R,
            rise: self.rise,
            outer_radius: OUTER,
            thickness: T,
            youngs: E,
            poisson: NU,
            edge: if self.clamped {
                Edge::Clamped
            } else {
                Edge::Hinged
            },
            domain: self.domain,
        }
    }

    /// Axisymmetric compliance on `n` meridian segments, and the first node's `U_z`.
    fn axisymmetric(&self, n: usize) -> (f64, f64) {
        let s = self
            .axisymmetric_shell()
            .solve(AxisymmetricLoad::Pressure(P), n)
            .unwrap();
        (s.work, s.first_uz)
    }

    /// Richardson extrapolation of the axisymmetric compliance from 250 and 500 segments.
    fn reference(&self) -> f64 {
        self.axisymmetric_shell()
            .solve_extrapolated(AxisymmetricLoad::Pressure(P), 250)
            .unwrap()
            .work
    }

    /// Compliance errors relative to [`Self::reference`] on the meshes `h`.
    fn errors(&self, h: &[f64]) -> Vec<f64> {
        let c_ref = self.reference();
        h.iter()
            .map(|&h| self.shell_compliance(h) / c_ref - 1.0)
            .collect()
    }
}

/// Observed order of the error between the first and the last mesh.
fn rate(errors: &[f64], h: &[f64]) -> f64 {
    let n = h.len() - 1;
    (errors[0].abs() / errors[n].abs()).ln() / (h[0] / h[n]).ln()
}

#[test]
fn axisymmetric_reference_matches_the_clamped_disk() {
    // flat disk of radius 12 clamped at its edge: w0 = q a^4 / (64 D), f . u = pi q^2 a^6 / (192 D)
    let d = E * T.powi(3) / (12.0 * (1.0 - NU * NU));
    let (c, w) = Case::new(0.0, true).axisymmetric(250);
    let w_exact = P * OUTER.powi(4) / (64.0 * d);
    let c_exact = std::f64::consts::PI * P * P * OUTER.powi(6) / (192.0 * d);
    assert!((w.abs() / w_exact - 1.0).abs() < 1e-6, "{w} {w_exact}");
    assert!((c / c_exact - 1.0).abs() < 1e-6, "{c} {c_exact}");
}

#[test]
fn curved_fold_converges_to_the_axisymmetric_solution() {
    let meshes = [0.8, 0.56, 0.4, 0.28];
    for clamped in [false, true] {
        let errors = Case::new(RISE, clamped).errors(&meshes);
        let rate = rate(&errors, &meshes);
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
fn clamped_errors_come_from_the_clamped_strip_not_the_fold() {
    let meshes = [0.8, 0.4];
    let tall = Case::new(RISE, true).errors(&meshes);
    let low = Case::new(3.2, true).errors(&meshes);
    let annulus = Case {
        domain: Domain::AnnulusOnly,
        ..Case::new(RISE, true)
    }
    .errors(&meshes);
    let rate_annulus = rate(&annulus, &meshes);
    let shown = |e: &[f64]| e.iter().map(|e| format!("{e:+.3e}")).collect::<Vec<_>>();
    println!(
        "clamped compliance errors on h = {meshes:?}: rise {RISE} {:?}, rise 3.2 {:?}, annulus \
         alone {:?} (rate {rate_annulus:.2})",
        shown(&tall),
        shown(&low),
        shown(&annulus)
    );
    // measured: rise 6.5 +3.34e-2, +1.28e-2; rise 3.2 +3.40e-2, +1.12e-2; annulus alone
    // +0.379, +0.118 (rate 1.68). The error does not depend on the fold's angle (the rise) and
    // the clamped annulus alone has it too, converging at the clamped-edge rate.
    for (t, l) in tall.iter().zip(&low) {
        assert!(
            t > &0.0 && l > &0.0 && (t / l - 1.0).abs() < 0.2,
            "{tall:?} {low:?}"
        );
    }
    assert!(annulus.iter().all(|&e| e > 0.0), "{annulus:?}");
    assert!(rate_annulus > 1.4, "{rate_annulus}");
}

#[test]
fn smooth_fits_across_the_curved_fold_are_a_spurious_hinge() {
    let error = Case {
        crease: false,
        ..Case::new(RISE, false)
    }
    .errors(&[0.56])[0];
    // measured +1.42 (the fold turned into an elastic hinge of stiffness ~ D / h)
    assert!(error > 0.5, "{error}");
}

#[test]
fn the_fold_penalty_is_converged() {
    for clamped in [false, true] {
        let at = |beta: f64| {
            Case {
                crease_penalty: Some(beta),
                ..Case::new(RISE, clamped)
            }
            .shell_compliance(0.8)
        };
        let change = at(1e4) / at(1e3) - 1.0;
        println!("clamped {clamped}: compliance change beta 1e3 -> 1e4 on h = 0.8: {change:+.3e}");
        // measured -2.8e-4 (hinged), -1.8e-4 (clamped): far below the discretisation error
        assert!(change.abs() < 1e-3, "{change}");
    }
}
