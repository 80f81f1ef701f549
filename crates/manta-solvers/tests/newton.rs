mod common;

use common::{Dense, GasSprings, Springs, Toy, Truss};
use manta_solvers::{
    newton_corrector, newton_solve, ConstraintValue, DofControl, HyperplaneConstraint,
    NewtonOptions, Problem, ProblemError, SolveError, StepConstraint,
};

fn springs() -> Dense<Springs> {
    Dense::new(Springs {
        k1: 10.0,
        k2: 5.0,
        c: 20.0,
        f: [1.0, 2.0],
    })
}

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
fn newton_converges_quadratically_on_nonlinear_springs() {
    let mut p = springs();
    let mut u = vec![0.0, 0.0];
    let mut lambda = 3.0;
    let mut opts = NewtonOptions {
        tangent_reuse: None,
        ..NewtonOptions::default()
    };
    opts.line_search.enabled = false;
    let rep = newton_solve(&mut p, &mut u, &mut lambda, None, &opts).expect("converges");
    let (r, _, _) = p.toy.eval(&u, lambda).unwrap();
    assert!(r.iter().all(|x| x.abs() < 1e-8), "residual {r:?}");
    assert_eq!(lambda, 3.0);
    let h = &rep.residual_history;
    assert!(h.len() >= 4, "history {h:?}");
    // quadratic convergence: r_{k+1} <= C r_k^2 in the asymptotic range
    let mut checked = 0;
    for w in h.windows(2) {
        if w[0] < 1.0 && w[1] > 1e-13 {
            let c = w[1] / (w[0] * w[0]);
            assert!(c < 10.0, "not quadratic: {h:?}");
            checked += 1;
        }
    }
    assert!(
        checked >= 2,
        "too few asymptotic iterations to check: {h:?}"
    );
    // ratios shrink
    let ratios: Vec<f64> = h.windows(2).map(|w| w[1] / w[0]).collect();
    let n = ratios.len();
    assert!(ratios[n - 1] < ratios[n - 3], "ratios {ratios:?}");
    let inertia = rep.inertia.expect("inertia");
    assert_eq!(inertia.negative, 0);
    assert!(!rep.line_search_used);
}

#[test]
fn dof_control_in_bordered_newton() {
    let mut p = springs();
    let mut u = vec![0.0, 0.0];
    let mut lambda = 0.0;
    let mut c = DofControl {
        dof: 1,
        target: 0.7,
    };
    let rep = newton_solve(
        &mut p,
        &mut u,
        &mut lambda,
        Some(&mut c),
        &NewtonOptions::default(),
    )
    .expect("converges");
    assert!((u[1] - 0.7).abs() < 1e-10, "u = {u:?}");
    let (r, _, _) = p.toy.eval(&u, lambda).unwrap();
    assert!(r.iter().all(|x| x.abs() < 1e-8), "residual {r:?}");
    assert!(lambda > 0.0);
    assert!((rep.lambda - lambda).abs() < 1e-15);
}

/// A user constraint written against the trait: x0 + x1 = target (lambda free).
struct SumConstraint {
    target: f64,
}

impl<P: Problem + ?Sized> StepConstraint<P> for SumConstraint {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        u: &[f64],
        _lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        Ok(ConstraintValue {
            value: u[0] + u[1] - self.target,
            d_du: vec![1.0, 1.0],
            d_dlambda: 0.0,
        })
    }
}

/// Nonlinear user constraint x0² + x1² = R² (like a volume constraint).
struct CircleConstraint {
    radius: f64,
}

impl<P: Problem + ?Sized> StepConstraint<P> for CircleConstraint {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        u: &[f64],
        _lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<ConstraintValue, ProblemError> {
        Ok(ConstraintValue {
            value: u[0] * u[0] + u[1] * u[1] - self.radius * self.radius,
            d_du: vec![2.0 * u[0], 2.0 * u[1]],
            d_dlambda: 0.0,
        })
    }
}

#[test]
fn custom_constraints_in_bordered_newton() {
    let mut p = springs();
    let mut u = vec![0.0, 0.0];
    let mut lambda = 0.0;
    let mut c = SumConstraint { target: 1.1 };
    newton_solve(
        &mut p,
        &mut u,
        &mut lambda,
        Some(&mut c),
        &NewtonOptions::default(),
    )
    .expect("converges");
    assert!((u[0] + u[1] - 1.1).abs() < 1e-10);
    let (r, _, _) = p.toy.eval(&u, lambda).unwrap();
    assert!(r.iter().all(|x| x.abs() < 1e-8), "residual {r:?}");

    // same through the built-in hyperplane
    let mut u2 = vec![0.0, 0.0];
    let mut l2 = 0.0;
    let mut h = HyperplaneConstraint {
        normal_u: vec![1.0, 1.0],
        normal_lambda: 0.0,
        offset: 1.1,
    };
    newton_solve(
        &mut p,
        &mut u2,
        &mut l2,
        Some(&mut h),
        &NewtonOptions::default(),
    )
    .unwrap();
    assert!((l2 - lambda).abs() < 1e-9 && (u2[0] - u[0]).abs() < 1e-9);

    // nonlinear constraint (needs several bordered iterations)
    let mut u3 = vec![0.1, 0.2];
    let mut l3 = 0.0;
    let mut cc = CircleConstraint { radius: 0.8 };
    let rep = newton_corrector(
        &mut p,
        &[0.0, 0.0],
        0.0,
        &mut u3,
        &mut l3,
        Some(&mut cc),
        &NewtonOptions::default(),
    )
    .unwrap();
    assert!((u3[0].hypot(u3[1]) - 0.8).abs() < 1e-9, "{u3:?}");
    let (r, _, _) = p.toy.eval(&u3, l3).unwrap();
    assert!(r.iter().all(|x| x.abs() < 1e-8), "residual {r:?}");
    assert!(rep.iterations >= 2);
}

#[test]
fn newton_beyond_limit_load_reports_not_converged_and_keeps_state() {
    let t = truss();
    let (_, lam_lim) = t.first_limit();
    let mut p = Dense::new(t);
    let mut u = vec![0.0];
    let mut lambda = 1.3 * lam_lim;
    // With the classical directional line search full Newton cannot jump to the far inverted
    // branch (which undamped Newton may find), so it must fail and keep the state.
    let mut opts = NewtonOptions {
        tangent_reuse: None,
        ..NewtonOptions::default()
    };
    opts.line_search.ratio = 0.8;
    let err = newton_solve(&mut p, &mut u, &mut lambda, None, &opts)
        .expect_err("no equilibrium near the start");
    match &err {
        SolveError::NotConverged {
            iteration,
            residual_norm,
            reason,
            ..
        } => {
            assert!(*iteration > 0);
            assert!(residual_norm.is_finite() || residual_norm.is_nan());
            assert!(!reason.is_empty());
        }
        other => panic!("unexpected error {other}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("did not converge"), "{msg}");
    assert_eq!(u, vec![0.0]);
    assert_eq!(lambda, 1.3 * lam_lim);
}

#[test]
fn line_search_rescues_failed_evaluation() {
    // Residual cannot be evaluated for |u| > 2 ("element inverted"); a plain Newton step
    // from u = 0 on r = atan(u) - 1.2 ... overshoots. Line search must backtrack.
    struct Atan;
    impl Toy for Atan {
        fn n(&self) -> usize {
            1
        }
        fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
            if u[0].abs() > 3.0 {
                return Err(ProblemError::Message(
                    "element inverted at element 0".into(),
                ));
            }
            Ok((vec![u[0].atan() - l], vec![1.0], 0.0))
        }
        fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
            vec![vec![1.0 / (1.0 + u[0] * u[0])]]
        }
    }
    let mut p = Dense::new(Atan);
    let mut u = vec![2.5];
    let mut lambda = 0.3; // root u = tan(0.3); the full first step lands at u < -3
    let rep = newton_solve(&mut p, &mut u, &mut lambda, None, &NewtonOptions::default())
        .expect("line search makes it converge");
    assert!((u[0] - 0.3f64.tan()).abs() < 1e-8);
    assert!(rep.line_search_used);

    // without line search: Newton diverges / cannot evaluate -> structured error, no panic
    let mut opts = NewtonOptions::default();
    opts.line_search.enabled = false;
    let mut u = vec![2.5];
    let r = newton_solve(&mut p, &mut u, &mut lambda, None, &opts);
    assert!(matches!(r, Err(SolveError::NotConverged { .. })), "{r:?}");
    assert_eq!(u, vec![2.5]);
}

#[test]
fn low_rank_tangent_terms_keep_quadratic_convergence() {
    let s = 0.5f64.sqrt();
    let mut p = Dense::new(GasSprings {
        springs: Springs {
            k1: 10.0,
            k2: 5.0,
            c: 20.0,
            f: [1.0, 2.0],
        },
        cg: 30.0,
        g: [s, s],
    });
    let mut u = vec![0.0, 0.0];
    let mut lambda = 3.0;
    let mut opts = NewtonOptions {
        tangent_reuse: None,
        ..NewtonOptions::default()
    };
    opts.line_search.enabled = false;
    let rep = newton_solve(&mut p, &mut u, &mut lambda, None, &opts).expect("converges");
    let (r, _, _) = p.toy.eval(&u, lambda).unwrap();
    assert!(r.iter().all(|x| x.abs() < 1e-8), "residual {r:?}");
    let h = &rep.residual_history;
    // without the Woodbury correction convergence would be linear with ratio ~0.8
    assert!(rep.iterations <= 8, "{h:?}");
    for w in h.windows(2) {
        if w[0] < 1.0 && w[1] > 1e-13 {
            assert!(w[1] / (w[0] * w[0]) < 10.0, "not quadratic: {h:?}");
        }
    }
}

/// Modified Newton with the held factorisation: the same equilibrium as full Newton, fewer
/// factorisations, each kept correction contracting the residual, and every correction that
/// does not contract it redone with a fresh tangent.
#[test]
fn a_reused_tangent_reaches_the_same_equilibrium_with_fewer_factorisations() {
    let solve = |reuse: Option<f64>| {
        let mut p = springs();
        let (mut u, mut lambda) = (vec![0.0, 0.0], 3.0);
        let mut opts = NewtonOptions {
            tangent_reuse: reuse,
            ..NewtonOptions::default()
        };
        opts.line_search.enabled = false;
        let rep = newton_solve(&mut p, &mut u, &mut lambda, None, &opts).expect("converges");
        (u, rep)
    };
    let (u_full, full) = solve(None);
    let (u_reuse, reused) = solve(Some(0.25));
    println!("full: {full:?}\nreused: {reused:?}");
    for (a, b) in u_full.iter().zip(&u_reuse) {
        assert!((a - b).abs() < 1e-9, "{u_full:?} {u_reuse:?}");
    }
    assert_eq!(full.factorizations, full.iterations);
    assert!(
        reused.factorizations < full.factorizations,
        "{} factorisations with reuse, {} without",
        reused.factorizations,
        full.factorizations
    );
    assert_eq!(reused.inertia.map(|i| i.negative), Some(0));
}

/// A correction with the held tangent that does not reduce the residual is discarded and
/// redone with a fresh tangent: on the stiffening spring `r = u + u³ − λ` from `u = 0` the
/// first (fresh) step overshoots to `u = λ`, where the held tangent of `u = 0` is a thousand
/// times too soft; full Newton recovers from there, and so must the reusing solve.
#[test]
fn a_correction_with_a_stale_tangent_that_does_not_contract_is_redone() {
    struct Stiffening;
    impl Toy for Stiffening {
        fn n(&self) -> usize {
            1
        }
        fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
            let x = u[0];
            Ok((
                vec![x + x.powi(3) - l],
                vec![1.0],
                0.5 * x * x + 0.25 * x.powi(4) - l * x,
            ))
        }
        fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
            vec![vec![1.0 + 3.0 * u[0] * u[0]]]
        }
    }
    let mut p = Dense::new(Stiffening);
    let (mut u, mut lambda) = (vec![0.0], 10.0);
    let mut opts = NewtonOptions {
        tangent_reuse: Some(0.25),
        ..NewtonOptions::default()
    };
    opts.line_search.enabled = false;
    let rep = newton_solve(&mut p, &mut u, &mut lambda, None, &opts).expect("converges");
    let root = 2.0; // 2 + 8 = 10
                    // converged to rtol 1e-8 of the load 10, the stiffness at the root is 13
    assert!((u[0] - root).abs() < 1e-8, "{u:?} {rep:?}");
    // The overshoot to u = 10 is the first kept correction; every later kept one contracts.
    let h = &rep.residual_history;
    assert!((h[1] - 1000.0).abs() < 1e-9, "{h:?}");
    for w in h[1..].windows(2) {
        assert!(w[1] < w[0], "{h:?}");
    }
    // Discarded corrections are iterations without a history entry.
    assert!(rep.iterations > h.len() - 1, "{rep:?}");
}

/// The secant (Broyden) correction of a held factorisation: on a two-unknown system whose
/// tangent leaves out the coupling term (as a stale factorisation misses a change of
/// stiffness), modified Newton contracts only by the spectral radius of `I - M⁻¹K` (about
/// 0.6) per correction, and the corrected one converges within a few corrections on one
/// factorisation, to the same root.
#[test]
fn the_secant_correction_repairs_a_tangent_that_misses_a_coupling() {
    struct Uncoupled;
    impl Toy for Uncoupled {
        fn n(&self) -> usize {
            2
        }
        fn eval(&self, u: &[f64], l: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
            let (x, y) = (u[0], u[1]);
            Ok((
                vec![
                    3.0 * x + 1.5 * y + x.powi(3) - l,
                    1.5 * x + 2.0 * y - 0.5 * l,
                ],
                vec![1.0, 0.5],
                1.5 * x * x + 1.5 * x * y + y * y + 0.25 * x.powi(4) - l * (x + 0.5 * y),
            ))
        }
        fn hessian(&self, u: &[f64], _l: f64) -> Vec<Vec<f64>> {
            vec![vec![3.0 + 3.0 * u[0] * u[0], 0.0], vec![0.0, 2.0]]
        }
    }
    let solve = |pairs: usize| {
        let mut p = Dense::new(Uncoupled);
        let (mut u, mut lambda) = (vec![0.0, 0.0], 2.0);
        let mut opts = NewtonOptions {
            max_iter: 30,
            tangent_reuse: Some(0.9),
            secant_memory: pairs,
            ..NewtonOptions::default()
        };
        opts.line_search.enabled = false;
        newton_solve(&mut p, &mut u, &mut lambda, None, &opts).map(|rep| (u, rep))
    };
    // 30 corrections at a rate of about 0.6 to 0.8 leave the residual above 1e-8
    let plain = solve(0);
    assert!(plain.is_err(), "{plain:?}");
    let (u, secant) = solve(8).expect("converges");
    println!("secant: {secant:?}");
    let r = Uncoupled.eval(&u, 2.0).unwrap().0;
    assert!(r.iter().all(|v| v.abs() < 1e-7), "{r:?}");
    assert!(
        secant.iterations <= 10,
        "secant: {} corrections",
        secant.iterations
    );
    assert_eq!(secant.factorizations, 1);
}
