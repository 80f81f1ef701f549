mod common;

use common::{Dense, Pitchfork, Springs, Tanh, Toy, Truss};
use manta_solvers::{
    trace_path, ArcLengthKind, CriticalKind, CustomStep, Detection, FoldAnticipation,
    HyperplaneConstraint, PathControl, PathOptions, PathPoint, StepConstraint, StepDecision,
    Termination,
};

fn truss() -> Truss {
    Truss {
        k: 1.0e4,
        half_span: 100.0,
        height: 10.0,
        p: 100.0,
        series_spring: None,
    }
}

fn go(_: &PathPoint) -> StepDecision {
    StepDecision::Continue
}

#[test]
fn truss_load_control_stops_at_limit_point() {
    let t = truss();
    let (w_lim, lam_lim) = t.first_limit();
    let mut p = Dense::new(t);
    let opts = PathOptions {
        stop_on_critical: true,
        ..Default::default()
    };
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Load {
            step: lam_lim / 6.3,
        },
        &opts,
        &mut go,
    );
    let Termination::CriticalPoint { index } = res.termination else {
        panic!("unexpected termination {:?}", res.termination);
    };
    let cp = &res.critical_points[index];
    assert_eq!(cp.kind, CriticalKind::LimitPoint, "{cp:?}");
    assert_eq!(cp.detected_by, Detection::ProbeAfterFailure);
    assert_eq!((cp.negative_before, cp.negative_after), (0, 1));
    assert!(
        (cp.lambda_estimate - lam_lim).abs() < 0.01 * lam_lim,
        "λ {} vs {lam_lim}",
        cp.lambda_estimate
    );
    assert!((cp.u_estimate[0] - w_lim).abs() < 0.01 * w_lim);
    assert!(cp.null_vector_load_projection.unwrap() > 0.99);
    // all converged points below the limit, on the analytic curve, stable
    assert!(res.points.len() >= 6);
    for pt in &res.points {
        assert!(pt.lambda <= lam_lim * (1.0 + 1e-12));
        assert!((pt.lambda - t.lambda_of_w(pt.u[0])).abs() < 1e-6 * lam_lim);
        assert_eq!(pt.negative_pivots, Some(0));
    }
    // load steps never exceed the nominal step
    assert!(res
        .points
        .windows(2)
        .all(|w| w[1].lambda - w[0].lambda <= lam_lim / 6.3 * (1.0 + 1e-12)));
}

#[test]
fn truss_load_control_without_probe_reports_not_converged_keeping_points() {
    let t = truss();
    let (_, lam_lim) = t.first_limit();
    let mut p = Dense::new(t);
    let opts = PathOptions {
        probe_limit_points: false,
        ..Default::default()
    };
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Load {
            step: lam_lim / 4.0,
        },
        &opts,
        &mut go,
    );
    match &res.termination {
        Termination::NotConverged {
            step,
            reason,
            lambda,
            ..
        } => {
            assert!(*step >= 4, "step {step}");
            assert!(!reason.is_empty());
            assert!(lambda.is_finite());
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(res.critical_points.is_empty());
    let last = res.points.last().unwrap();
    assert!(last.lambda > 0.95 * lam_lim && last.lambda <= lam_lim);
    assert!((last.lambda - t.lambda_of_w(last.u[0])).abs() < 1e-6 * lam_lim);
    assert!(res.step_cuts >= opts.max_cuts);
}

#[test]
fn impossible_load_without_limit_point_is_not_converged() {
    // tanh spring: no equilibrium for λ ≥ k, no limit point either (K > 0 everywhere)
    let mut p = Dense::new(Tanh { k: 2.0 });
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Load { step: 0.35 },
        &PathOptions::default(),
        &mut go,
    );
    assert!(
        matches!(res.termination, Termination::NotConverged { .. }),
        "{:?}",
        res.termination
    );
    assert!(res.critical_points.is_empty());
    let last = res.points.last().unwrap();
    assert!(last.lambda < 2.0 && last.lambda >= 1.5, "{}", last.lambda);
    assert!((2.0 * last.u[0].tanh() - last.lambda).abs() < 1e-8);
}

fn check_arc_length_truss(kind: ArcLengthKind) {
    let t = truss();
    let (w1, lam1) = t.first_limit();
    let (w2, lam2) = t.second_limit();
    let mut p = Dense::new(t);
    let opts = PathOptions {
        max_steps: 400,
        ..Default::default()
    };
    let h = t.height;
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::ArcLength {
            initial_step: 0.5,
            min_step: 1e-4,
            max_step: 1.0,
            kind,
        },
        &opts,
        &mut |pt: &PathPoint| {
            if pt.u[0] > 2.6 * h {
                StepDecision::Stop
            } else {
                StepDecision::Continue
            }
        },
    );
    if std::env::var("DEBUG_PATH").is_ok() {
        for pt in &res.points {
            eprintln!(
                "{:4} w {:10.5} λ {:10.6} neg {:?} it {} ds {:.4}",
                pt.step, pt.u[0], pt.lambda, pt.negative_pivots, pt.iterations, pt.arc_length_step
            );
        }
        eprintln!("{:#?}\n{:?}", res.critical_points, res.warnings);
    }
    assert_eq!(res.termination, Termination::ObserverStopped, "{kind:?}");
    // analytic curve at every point
    for pt in &res.points {
        let lam = t.lambda_of_w(pt.u[0]);
        assert!(
            (pt.lambda - lam).abs() < 1e-6 * lam1,
            "{kind:?}: w {} λ {} analytic {lam}",
            pt.u[0],
            pt.lambda
        );
        // stability along the path: negative count 1 exactly between the limit points
        let expect = if pt.u[0] < w1 - 1e-6 || pt.u[0] > w2 + 1e-6 {
            Some(0)
        } else if pt.u[0] > w1 + 1e-6 && pt.u[0] < w2 - 1e-6 {
            Some(1)
        } else {
            pt.negative_pivots
        };
        assert_eq!(pt.negative_pivots, expect, "{kind:?} w {}", pt.u[0]);
    }
    // monotone in w (no doubling back), passing through the inverted symmetric state
    assert!(res.points.windows(2).all(|w| w[1].u[0] > w[0].u[0]));
    assert!(res.points.iter().any(|pt| (pt.u[0] - 2.0 * h).abs() < 1.0));
    assert!(res.points.iter().any(|pt| pt.lambda < 0.9 * lam2));
    // both limit points found and located
    assert_eq!(
        res.critical_points.len(),
        2,
        "{kind:?}: {:?}",
        res.critical_points
    );
    let c1 = &res.critical_points[0];
    let c2 = &res.critical_points[1];
    for (c, lam, w, nb, na) in [(c1, lam1, w1, 0, 1), (c2, lam2, w2, 1, 0)] {
        assert_eq!(c.kind, CriticalKind::LimitPoint, "{kind:?}");
        assert_eq!((c.negative_before, c.negative_after), (nb, na));
        assert!(c.located);
        assert!(
            (c.lambda_estimate - lam).abs() < 1e-3 * lam.abs(),
            "{kind:?} {} vs {lam}",
            c.lambda_estimate
        );
        assert!((c.u_estimate[0] - w).abs() < 1e-2 * w);
        assert!(c.null_vector_load_projection.unwrap() > 0.99);
    }
}

#[test]
fn truss_cylindrical_arc_length_passes_both_limit_points() {
    check_arc_length_truss(ArcLengthKind::Cylindrical);
}

#[test]
fn truss_spherical_arc_length_passes_both_limit_points() {
    check_arc_length_truss(ArcLengthKind::Spherical { psi: 0.002 });
}

#[test]
fn truss_riks_arc_length_passes_both_limit_points() {
    check_arc_length_truss(ArcLengthKind::Riks);
}

#[test]
fn truss_arc_length_backwards_with_initial_direction() {
    let t = truss();
    let mut p = Dense::new(t);
    let opts = PathOptions {
        initial_direction: -1.0,
        max_steps: 5,
        ..Default::default()
    };
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::ArcLength {
            initial_step: 0.2,
            min_step: 1e-4,
            max_step: 1.0,
            kind: ArcLengthKind::Cylindrical,
        },
        &opts,
        &mut go,
    );
    assert_eq!(res.termination, Termination::MaxSteps);
    assert!(res
        .points
        .iter()
        .skip(1)
        .all(|p| p.lambda < 0.0 && p.u[0] < 0.0));
}

fn snap_back_truss() -> Truss {
    Truss {
        series_spring: Some(50.0),
        ..truss()
    }
}

#[test]
fn snap_back_traced_by_arc_length_not_by_displacement_control() {
    let t = snap_back_truss();
    let ks = t.series_spring.unwrap();
    let v_of_w = |w: f64| w + t.force(w) / ks;
    let h = t.height;
    // displacement control of the load point v (dof 1)
    let mut p = Dense::new(t);
    let res_dof = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::Dof { dof: 1, step: 0.5 },
        &PathOptions {
            max_steps: 200,
            ..Default::default()
        },
        &mut |pt: &PathPoint| {
            if pt.u[0] > 2.5 * h {
                StepDecision::Stop
            } else {
                StepDecision::Continue
            }
        },
    );
    // it either fails at the snap-back or jumps across it (a large increment of w at once)
    let max_dw = res_dof
        .points
        .windows(2)
        .map(|w| w[1].u[0] - w[0].u[0])
        .fold(0.0, f64::max);
    let failed = matches!(res_dof.termination, Termination::NotConverged { .. });
    assert!(
        failed || max_dw > 5.0,
        "{:?} max dw {max_dw}",
        res_dof.termination
    );
    // no displacement-controlled point on the snap-back segment (dv/dw < 0)
    let on_snap_back = res_dof
        .points
        .iter()
        .filter(|pt| 1.0 + t.stiffness(pt.u[0]) / ks < 0.0)
        .count();
    assert_eq!(on_snap_back, 0);

    // arc-length
    let mut p = Dense::new(t);
    let res = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::ArcLength {
            initial_step: 0.5,
            min_step: 1e-4,
            max_step: 1.0,
            kind: ArcLengthKind::Cylindrical,
        },
        &PathOptions {
            max_steps: 400,
            ..Default::default()
        },
        &mut |pt: &PathPoint| {
            if pt.u[0] > 2.5 * h {
                StepDecision::Stop
            } else {
                StepDecision::Continue
            }
        },
    );
    assert_eq!(res.termination, Termination::ObserverStopped);
    let lam1 = t.first_limit().1;
    let mut snap_back_points = 0;
    for pt in &res.points {
        let w = pt.u[0];
        assert!((pt.lambda - t.lambda_of_w(w)).abs() < 1e-6 * lam1, "w {w}");
        assert!((pt.u[1] - v_of_w(w)).abs() < 1e-6 * h, "w {w}");
        if 1.0 + t.stiffness(w) / ks < 0.0 {
            snap_back_points += 1;
        }
    }
    assert!(snap_back_points >= 3, "{snap_back_points}");
    // v really goes back: max v before the snap back exceeds v at a later point
    assert!(res.points.windows(2).any(|w| w[1].u[1] < w[0].u[1] - 1e-3));
    // limit points of the load found (series spring does not change λ extrema)
    assert!(res
        .critical_points
        .iter()
        .any(|c| c.kind == CriticalKind::LimitPoint
            && (c.lambda_estimate - lam1).abs() < 1e-3 * lam1));
}

fn pitchfork() -> Pitchfork {
    Pitchfork {
        k: 1.0,
        a: 1.0,
        b: 1.0,
    }
}

#[test]
fn pitchfork_detected_and_classified_as_bifurcation() {
    let mut p = Dense::new(pitchfork());
    let res = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::Load { step: 0.15 },
        &PathOptions {
            max_steps: 12,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(res.termination, Termination::MaxSteps);
    assert_eq!(res.critical_points.len(), 1);
    let c = &res.critical_points[0];
    assert_eq!(c.kind, CriticalKind::Bifurcation, "{c:?}");
    assert_eq!(c.detected_by, Detection::InertiaChange);
    assert_eq!((c.negative_before, c.negative_after), (0, 1));
    assert!(
        (c.lambda_estimate - 1.0).abs() < 0.01,
        "{}",
        c.lambda_estimate
    );
    assert!(c.null_vector_load_projection.unwrap() < 1e-8);
    let phi = &c.null_vectors[0];
    assert!(phi[1].abs() > 0.999 * (phi[0].hypot(phi[1])));
    // fundamental path continues unstable, symmetric
    for pt in &res.points {
        assert!(pt.u[1].abs() < 1e-12);
        assert_eq!(pt.negative_pivots, Some(usize::from(pt.lambda > 1.0)));
    }
}

#[test]
fn pitchfork_branch_switching_follows_bifurcated_branch() {
    let pf = pitchfork();
    let mut p = Dense::new(Pitchfork { ..pf });
    let res = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::Load { step: 0.15 },
        &PathOptions {
            max_steps: 14,
            branch_switch: true,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(res.termination, Termination::MaxSteps, "{:?}", res.warnings);
    assert_eq!(res.critical_points.len(), 1);
    assert_eq!(res.critical_points[0].kind, CriticalKind::Bifurcation);
    let on_branch: Vec<&PathPoint> = res.points.iter().filter(|p| p.branch == 1).collect();
    assert!(on_branch.len() >= 5, "{}", on_branch.len());
    for pt in &on_branch {
        let (x, y) = (pt.u[0], pt.u[1]);
        assert!(y > 1e-3, "y {y}");
        // x = a + b y², λ = k a + (k b - ½) y²
        assert!((x - (pf.a + pf.b * y * y)).abs() < 1e-6);
        assert!((pt.lambda - (pf.k * pf.a + (pf.k * pf.b - 0.5) * y * y)).abs() < 1e-6);
        assert_eq!(pt.negative_pivots, Some(0));
    }
    assert!(on_branch.last().unwrap().lambda > 1.5);
    // no spurious critical point on the new branch
    assert!(res.critical_points.len() == 1);
}

#[test]
fn pitchfork_arc_length_also_detects_bifurcation() {
    let mut p = Dense::new(pitchfork());
    let res = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::ArcLength {
            initial_step: 0.2,
            min_step: 1e-4,
            max_step: 0.3,
            kind: ArcLengthKind::Spherical { psi: 1.0 },
        },
        &PathOptions {
            max_steps: 10,
            lambda_max: 1.8,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(res.termination, Termination::LambdaBound);
    assert_eq!(res.critical_points.len(), 1);
    let c = &res.critical_points[0];
    assert_eq!(c.kind, CriticalKind::Bifurcation);
    assert!((c.lambda_estimate - 1.0).abs() < 0.01);
}

#[test]
fn dof_and_custom_path_control() {
    let s = Springs {
        k1: 10.0,
        k2: 5.0,
        c: 20.0,
        f: [1.0, 2.0],
    };
    let mut p = Dense::new(s);
    let res = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::Dof { dof: 1, step: 0.1 },
        &PathOptions {
            max_steps: 5,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(res.termination, Termination::MaxSteps);
    assert_eq!(res.points.len(), 6);
    for (i, pt) in res.points.iter().enumerate() {
        assert!((pt.u[1] - 0.1 * i as f64).abs() < 1e-10, "{i}: {:?}", pt);
        let (r, _, _) = p.toy.eval(&pt.u, pt.lambda).unwrap();
        assert!(r.iter().all(|x| x.abs() < 1e-8));
    }
    // custom: x0 + x1 = 0.15 * step
    let mut p = Dense::new(Springs { ..s });
    let factory = Box::new(|cs: &CustomStep<'_>| {
        let target = cs.u0[0] + cs.u0[1] + 0.15 * cs.scale;
        Box::new(HyperplaneConstraint {
            normal_u: vec![1.0, 1.0],
            normal_lambda: 0.0,
            offset: target,
        }) as Box<dyn StepConstraint<Dense<Springs>>>
    });
    let res = trace_path(
        &mut p,
        &[0.0, 0.0],
        0.0,
        PathControl::Custom(factory),
        &PathOptions {
            max_steps: 4,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(res.termination, Termination::MaxSteps);
    for (i, pt) in res.points.iter().enumerate() {
        assert!((pt.u[0] + pt.u[1] - 0.15 * i as f64).abs() < 1e-10);
        let (r, _, _) = p.toy.eval(&pt.u, pt.lambda).unwrap();
        assert!(r.iter().all(|x| x.abs() < 1e-8));
        assert!(pt.energy.is_some());
    }
}

#[test]
fn lambda_bound_and_observer_stop() {
    let mut p = Dense::new(Tanh { k: 2.0 });
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Load { step: 0.3 },
        &PathOptions {
            lambda_max: 1.0,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(res.termination, Termination::LambdaBound);
    assert!((res.points.last().unwrap().lambda - 1.0).abs() < 1e-14);
    let mut seen = 0;
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Load { step: 0.1 },
        &PathOptions::default(),
        &mut |_pt: &PathPoint| {
            seen += 1;
            if seen == 3 {
                StepDecision::Stop
            } else {
                StepDecision::Continue
            }
        },
    );
    assert_eq!(res.termination, Termination::ObserverStopped);
    assert_eq!(res.points.len(), 3);
}

/// "Volume" V(w) = w + 0.02 w², gradient 1 + 0.04 w (a nonlinear custom constraint, like a
/// syringe-controlled cavity volume).
struct VolumeControl {
    target: f64,
}

impl<P: manta_solvers::Problem + ?Sized> StepConstraint<P> for VolumeControl {
    fn evaluate(
        &mut self,
        _problem: &mut P,
        u: &[f64],
        _lambda: f64,
        _u0: &[f64],
        _lambda0: f64,
    ) -> Result<manta_solvers::ConstraintValue, manta_solvers::ProblemError> {
        let w = u[0];
        Ok(manta_solvers::ConstraintValue {
            value: w + 0.02 * w * w - self.target,
            d_du: vec![1.0 + 0.04 * w],
            d_dlambda: 0.0,
        })
    }
}

#[test]
fn volume_control_passes_the_load_limit_point() {
    let t = truss();
    let (w1, lam1) = t.first_limit();
    let mut p = Dense::new(t);
    let factory = Box::new(|cs: &CustomStep<'_>| {
        let w = cs.u0[0];
        Box::new(VolumeControl {
            target: w + 0.02 * w * w + 1.0 * cs.scale,
        }) as Box<dyn StepConstraint<Dense<Truss>>>
    });
    let res = trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Custom(factory),
        &PathOptions {
            max_steps: 12,
            ..Default::default()
        },
        &mut go,
    );
    assert_eq!(
        res.termination,
        Termination::MaxSteps,
        "{:?}",
        res.termination
    );
    for pt in &res.points {
        assert!((pt.lambda - t.lambda_of_w(pt.u[0])).abs() < 1e-6 * lam1);
    }
    assert!(res.points.last().unwrap().u[0] > w1);
    assert_eq!(res.critical_points.len(), 1);
    let c = &res.critical_points[0];
    assert_eq!(c.kind, CriticalKind::LimitPoint);
    assert!((c.lambda_estimate - lam1).abs() < 1e-3 * lam1);
}

/// A long arc-length step passes the first limit point of the truss and the bracket is not
/// bisected (`locate_critical: false`): the load factor at the limit point comes from a
/// parabola through the bracket ends, not from a straight line (which lies below the
/// maximum). Step 2.5 puts the eigenvalue crossing at t* = 0.69 of the bracket (parabola
/// with its vertex there); step 3.0 at t* = 0.48, where the slope `dλ/dt` from the null
/// vector fixes the parabola instead.
#[test]
fn limit_point_load_from_a_wide_bracket_is_the_vertex_of_the_parabola() {
    let t = truss();
    let (_, lam1) = t.first_limit();
    for step in [2.5, 3.0] {
        let mut p = Dense::new(t);
        let opts = PathOptions {
            stop_on_critical: true,
            locate_critical: false,
            ..Default::default()
        };
        let res = trace_path(
            &mut p,
            &[0.0],
            0.0,
            PathControl::ArcLength {
                initial_step: step,
                min_step: 1e-3,
                max_step: step,
                kind: ArcLengthKind::Cylindrical,
            },
            &opts,
            &mut go,
        );
        let Termination::CriticalPoint { index } = res.termination else {
            panic!("step {step}: unexpected termination {:?}", res.termination);
        };
        let c = &res.critical_points[index];
        assert_eq!(c.kind, CriticalKind::LimitPoint, "{c:?}");
        assert!(!c.located && c.bisections == 0);
        let (l_lo, l_hi) = c.bracket_lambda;
        // the bracket is wide: both ends well below the maximum
        let below = lam1 - l_lo.max(l_hi);
        assert!(below > 0.02 * lam1, "bracket {l_lo} {l_hi} vs {lam1}");
        let err = (c.lambda_estimate - lam1).abs();
        let linear_err = lam1 - (l_lo + 0.5 * (l_hi - l_lo));
        eprintln!(
            "step {step}: ends {l_lo:.4} {l_hi:.4}, estimate {:.5} vs {lam1:.5}: error {:.2e} \
             (ends {:.2e} below)",
            c.lambda_estimate,
            err / lam1,
            below / lam1
        );
        assert!(
            err < 0.3 * below && err < 0.2 * linear_err,
            "step {step}: {c:?}"
        );
        assert!(c.lambda_estimate > l_lo.max(l_hi));
    }
}

/// Load control into the truss's limit point, from a fixed start, with or without fold
/// anticipation.
fn into_the_limit(folds: Option<FoldAnticipation>) -> manta_solvers::PathResult {
    let t = truss();
    let (_, lam_lim) = t.first_limit();
    let mut p = Dense::new(t);
    let opts = PathOptions {
        probe_limit_points: false,
        max_cuts: 3,
        anticipate_folds: folds,
        ..Default::default()
    };
    trace_path(
        &mut p,
        &[0.0],
        0.0,
        PathControl::Load {
            step: lam_lim / 4.3,
        },
        &opts,
        &mut go,
    )
}

#[test]
fn anticipated_folds_end_the_branch_closer_to_the_limit_with_fewer_failed_steps() {
    let t = truss();
    let (_, lam_lim) = t.first_limit();
    let step = lam_lim / 4.3;
    let plain = into_the_limit(None);
    let anticipated = into_the_limit(Some(FoldAnticipation::default()));
    for res in [&plain, &anticipated] {
        assert!(
            matches!(res.termination, Termination::NotConverged { .. }),
            "{:?}",
            res.termination
        );
        for pt in &res.points {
            assert!((pt.lambda - t.lambda_of_w(pt.u[0])).abs() < 1e-6 * lam_lim);
            assert_eq!(pt.negative_pivots, Some(0));
        }
    }
    let gap = |res: &manta_solvers::PathResult| lam_lim - res.points.last().unwrap().lambda;
    println!(
        "plain: gap {:.3e}, {} cuts, {} iterations; anticipated: gap {:.3e}, {} cuts, {} iterations",
        gap(&plain),
        plain.step_cuts,
        plain.total_iterations,
        gap(&anticipated),
        anticipated.step_cuts,
        anticipated.total_iterations
    );
    // halving finds the limit to within 2^-3 of a step; the anticipation to within its
    // resolution (1/16 of a step), and it fails only the one deciding step
    assert!(
        gap(&plain) > 0.0 && gap(&plain) < step / 8.0,
        "{}",
        gap(&plain)
    );
    assert!(
        gap(&anticipated) > 0.0 && gap(&anticipated) < step / 16.0,
        "gap {} (step {step})",
        gap(&anticipated)
    );
    assert!(plain.step_cuts >= 3, "plain cuts {}", plain.step_cuts);
    assert_eq!(anticipated.step_cuts, 0, "anticipated cuts");
    assert!(anticipated.total_iterations < plain.total_iterations);
}
