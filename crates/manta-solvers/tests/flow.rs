//! The overdamped snap: the flow lands where the gradient flow of its metric goes (checked
//! against a fine fourth-order Runge–Kutta integration of the same flow), a different metric
//! from the same start lands elsewhere, and the ghost of a fold is not taken for rest.

mod common;

use common::{Dense, Toy};
use manta_solvers::{flow_to_rest, minimize_energy, FlowOptions, MinimizeOptions, ProblemError};

/// `Π = (x² − 1)² + (y² − 1)² + c x y`: four minima near `(±1, ±1)`, coupled so that which
/// one the flow reaches from near the maximum at the origin depends on the metric.
struct FourWells {
    c: f64,
}

impl FourWells {
    fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        [
            4.0 * x * (x * x - 1.0) + self.c * y,
            4.0 * y * (y * y - 1.0) + self.c * x,
        ]
    }
}

impl Toy for FourWells {
    fn n(&self) -> usize {
        2
    }
    fn eval(&self, u: &[f64], _lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (x, y) = (u[0], u[1]);
        let e = (x * x - 1.0).powi(2) + (y * y - 1.0).powi(2) + self.c * x * y;
        Ok((self.gradient(x, y).to_vec(), vec![0.0; 2], e))
    }
    fn hessian(&self, u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        let (x, y) = (u[0], u[1]);
        vec![
            vec![12.0 * x * x - 4.0, self.c],
            vec![self.c, 12.0 * y * y - 4.0],
        ]
    }
}

/// The end of `M u̇ = −∇Π` from `u0`, by RK4 with a fixed small step over a long time.
fn rk4_landing(toy: &FourWells, u0: [f64; 2], m: [f64; 2]) -> [f64; 2] {
    let rate = |u: [f64; 2]| {
        let g = toy.gradient(u[0], u[1]);
        [-g[0] / m[0], -g[1] / m[1]]
    };
    let axpy = |u: [f64; 2], a: f64, k: [f64; 2]| [u[0] + a * k[0], u[1] + a * k[1]];
    let (dt, mut u) = (1e-3, u0);
    for _ in 0..100_000 {
        let k1 = rate(u);
        let k2 = rate(axpy(u, dt / 2.0, k1));
        let k3 = rate(axpy(u, dt / 2.0, k2));
        let k4 = rate(axpy(u, dt, k3));
        for i in 0..2 {
            u[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    u
}

fn flow_landing(start: [f64; 2], m: [f64; 2], tolerance: f64) -> Vec<f64> {
    let mut p = Dense::new(FourWells { c: 0.5 });
    let mut u = start.to_vec();
    let opts = FlowOptions::new(m.to_vec(), tolerance);
    let report = flow_to_rest(&mut p, &mut u, 0.0, &opts).unwrap();
    println!("metric {m:?}, tolerance {tolerance}: {u:?}, {report:?}");
    assert!(report.steps > 3 && report.travel > 0.5, "{report:?}");
    minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
    u
}

#[test]
fn the_flow_lands_where_its_metric_leads() {
    let toy = FourWells { c: 0.5 };
    let start = [0.1, 0.12];
    let mut landings = Vec::new();
    for m in [[1.0, 1.0], [10.0, 1.0], [1.0, 10.0]] {
        let reference = rk4_landing(&toy, start, m);
        for tolerance in [1e-2, 1e-3] {
            let u = flow_landing(start, m, tolerance);
            let error = (u[0] - reference[0]).hypot(u[1] - reference[1]);
            assert!(
                error < 1e-6,
                "metric {m:?}: {u:?} against RK4 {reference:?}"
            );
        }
        landings.push(reference);
    }
    // the metrics reach two different minima from one start: the test is not trivial
    let sign = |u: [f64; 2]| (u[0] > 0.0, u[1] > 0.0);
    assert_eq!(sign(landings[0]), (true, true));
    assert_eq!(sign(landings[1]), (false, true));
}

/// `Π = x⁴/4 − x²/2 − λ x`: a fold at `λ = 2/(3√3) ≈ 0.385`; past it the left minimum is
/// gone, and only the right one, near `x = 1.16` at `λ = 0.4`, remains.
struct Fold;

impl Toy for Fold {
    fn n(&self) -> usize {
        1
    }
    fn eval(&self, u: &[f64], lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let x = u[0];
        let e = x.powi(4) / 4.0 - x * x / 2.0 - lambda * x;
        Ok((vec![x.powi(3) - x - lambda], vec![1.0], e))
    }
    fn hessian(&self, u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        vec![vec![3.0 * u[0] * u[0] - 1.0]]
    }
}

#[test]
fn the_ghost_of_a_fold_is_not_rest() {
    let mut p = Dense::new(Fold);
    // near the old minimum: a small residual and a positive tangent, but a long Newton step
    let mut u = vec![-0.62];
    let opts = FlowOptions {
        rest_rtol: 1.0,
        ..FlowOptions::new(vec![1.0], 1e-3)
    };
    let report = flow_to_rest(&mut p, &mut u, 0.4, &opts).unwrap();
    let x = u[0];
    assert!(
        (x.powi(3) - x - 0.4).abs() < 1e-2 && x > 1.1,
        "rested at {x}, {report:?}"
    );
    assert!(report.factorizations < 200, "{report:?}");
}

/// The left equilibrium of [`Fold`] at `lambda` (below the fold), by Newton from `x = -1`.
fn left_equilibrium(lambda: f64) -> f64 {
    let mut x: f64 = -1.0;
    for _ in 0..50 {
        x -= (x.powi(3) - x - lambda) / (3.0 * x * x - 1.0);
    }
    x
}

#[test]
fn just_past_the_fold_the_flow_crawls_through_its_ghost_and_rests_beyond() {
    // the equilibrium a little below the fold, loaded a hair past it: on the way to the ghost
    // the residual falls and the Newton step shortens below the tolerance, and only the
    // contraction of that step tells the ghost from a minimum
    let fold = 2.0 / (3.0 * 3.0_f64.sqrt());
    let mut p = Dense::new(Fold);
    let mut u = vec![left_equilibrium(fold - 1e-3)];
    let lambda = fold + 1e-7;
    let report = flow_to_rest(&mut p, &mut u, lambda, &FlowOptions::new(vec![1.0], 1e-3)).unwrap();
    let x = u[0];
    assert!(
        x > 1.1 && (x.powi(3) - x - lambda).abs() < 1e-2,
        "rested at {x}, {report:?}"
    );
}

#[test]
fn a_bad_metric_is_named() {
    let mut p = Dense::new(Fold);
    let mut u = vec![0.5];
    for (metric, text) in [
        (vec![1.0, 1.0], "the metric has 2 entries for 1 unknowns"),
        (vec![-1.0], "metric entry 0 is -1"),
        (vec![f64::NAN], "metric entry 0 is NaN"),
    ] {
        let err = flow_to_rest(&mut p, &mut u, 0.4, &FlowOptions::new(metric, 1e-3)).unwrap_err();
        assert!(err.to_string().contains(text), "{err}");
    }
    let err = flow_to_rest(&mut p, &mut u, 0.4, &FlowOptions::new(vec![1.0], 0.0)).unwrap_err();
    assert!(err.to_string().contains("tolerance 0"), "{err}");
    assert_eq!(u, vec![0.5]);
}
