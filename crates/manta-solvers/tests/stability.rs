mod common;

use common::{Dense, GasSprings, Pitchfork, Springs, Truss};
use manta_solvers::{newton_solve, stability_certificate, NewtonOptions, StabilityOptions};

fn truss() -> Truss {
    Truss {
        k: 1.0e4,
        half_span: 100.0,
        height: 10.0,
        p: 100.0,
        series_spring: None,
    }
}

#[test]
fn truss_stable_and_unstable_equilibria() {
    let t = truss();
    let mut p = Dense::new(t);
    // stable: loaded to half the limit load
    let (_, lam_lim) = t.first_limit();
    let mut u = vec![0.0];
    let mut lam = 0.5 * lam_lim;
    newton_solve(&mut p, &mut u, &mut lam, None, &NewtonOptions::default()).unwrap();
    let c = stability_certificate(&mut p, &u, lam, &StabilityOptions::default()).unwrap();
    assert!(c.stable && c.is_equilibrium, "{c:?}");
    assert_eq!((c.negative, c.zero, c.positive), (0, 0, 1));
    assert!((c.eigenvalues[0] - t.stiffness(u[0])).abs() < 1e-8 * t.stiffness(u[0]).abs());
    assert!(c.energy.is_some());

    // unstable: flat configuration w = H at λ = 0 (bars compressed)
    let c = stability_certificate(&mut p, &[t.height], 0.0, &StabilityOptions::default()).unwrap();
    assert!(c.is_equilibrium, "{c:?}");
    assert!(!c.stable);
    assert_eq!(c.negative, 1);
    assert!(c.eigenvalues[0] < 0.0);
    assert!((c.eigenvalues[0] - t.stiffness(t.height)).abs() < 1e-8 * t.stiffness(t.height).abs());

    // inverted configuration w = 2H: stable equilibrium at λ = 0
    let c = stability_certificate(&mut p, &[2.0 * t.height], 0.0, &StabilityOptions::default())
        .unwrap();
    assert!(c.stable && c.is_equilibrium);

    // not an equilibrium: flagged
    let c = stability_certificate(&mut p, &[3.0], 0.0, &StabilityOptions::default()).unwrap();
    assert!(!c.is_equilibrium && c.relative_residual > 1.0);
}

#[test]
fn exactly_singular_tangent_is_a_structured_error() {
    // pitchfork at the bifurcation point x = a, y = 0: K = diag(k, 0)
    let mut p = Dense::new(Pitchfork {
        k: 1.0,
        a: 1.0,
        b: 1.0,
    });
    let r = stability_certificate(&mut p, &[1.0, 0.0], 1.0, &StabilityOptions::default());
    match r {
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("singular"), "{msg}");
        }
        Ok(c) => {
            // a factorisation that reports zero pivots instead is fine too
            assert!(!c.stable && c.zero + c.negative >= 1, "{c:?}");
        }
    }
}

#[test]
fn low_rank_terms_enter_inertia_and_eigenvalues() {
    // K = [[15,-5],[-5,5]] (SPD) plus -4 e1 e1ᵀ on dof 1: full [[15,-5],[-5,1]] is indefinite.
    let mut p = Dense::new(GasSprings {
        springs: Springs {
            k1: 10.0,
            k2: 5.0,
            c: 20.0,
            f: [1.0, 2.0],
        },
        cg: -4.0,
        g: [0.0, 1.0],
    });
    let c = stability_certificate(&mut p, &[0.0, 0.0], 0.0, &StabilityOptions::default()).unwrap();
    assert!(c.is_equilibrium);
    assert_eq!(c.low_rank_terms, 1);
    assert_eq!((c.negative, c.zero, c.positive), (1, 0, 1));
    assert!(!c.stable);
    let exact_min = (16.0 - (196.0f64 + 100.0).sqrt()) / 2.0;
    let exact_max = (16.0 + (196.0f64 + 100.0).sqrt()) / 2.0;
    assert_eq!(c.eigenvalues.len(), 2);
    assert!(
        (c.eigenvalues[0] - exact_min).abs() < 1e-8,
        "{:?}",
        c.eigenvalues
    );
    assert!(
        (c.eigenvalues[1] - exact_max).abs() < 1e-8,
        "{:?}",
        c.eigenvalues
    );
    assert!(c.eigen_residuals.iter().all(|r| *r < 1e-8));
}
