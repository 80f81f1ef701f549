//! Energy minimisation: reaches minima, never saddles, where plain Newton stops at the nearest
//! equilibrium whatever its stability.

mod common;

use common::{Dense, Toy};
use manta_solvers::{minimize_energy, newton_solve, MinimizeOptions, NewtonOptions, ProblemError};

/// `Π = (x² - 1)² / 4 + y² / 2 + ε x y² `: minima near `x = ±1`, a saddle at the origin
/// (negative curvature in `x`), coupled so the path is not one-dimensional.
struct DoubleWell {
    eps: f64,
}

impl Toy for DoubleWell {
    fn n(&self) -> usize {
        2
    }
    fn eval(&self, u: &[f64], _lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (x, y) = (u[0], u[1]);
        let e = (x * x - 1.0).powi(2) / 4.0 + y * y / 2.0 + self.eps * x * y * y;
        let r = vec![
            x * (x * x - 1.0) + self.eps * y * y,
            y + 2.0 * self.eps * x * y,
        ];
        Ok((r, vec![0.0; 2], e))
    }
    fn hessian(&self, u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        let (x, y) = (u[0], u[1]);
        vec![
            vec![3.0 * x * x - 1.0, 2.0 * self.eps * y],
            vec![2.0 * self.eps * y, 1.0 + 2.0 * self.eps * x],
        ]
    }
}

#[test]
fn newton_lands_on_the_saddle_minimisation_on_the_minimum() {
    let start = [0.05, 0.3];
    let mut p = Dense::new(DoubleWell { eps: 0.2 });
    let mut u = start.to_vec();
    let mut lambda = 0.0;
    newton_solve(&mut p, &mut u, &mut lambda, None, &NewtonOptions::default()).unwrap();
    assert!(u[0].abs() < 1e-8 && u[1].abs() < 1e-8, "Newton: {u:?}");

    let mut u = start.to_vec();
    let report = minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
    assert!(
        (u[0] - 1.0).abs() < 1e-8 && u[1].abs() < 1e-8,
        "minimum: {u:?}"
    );
    assert!(report.energy.abs() < 1e-14 && report.max_relative_shift > 0.0);
    println!("minimisation: {report:?}");
}

#[test]
fn starting_at_the_saddle_is_reported_not_accepted() {
    let mut p = Dense::new(DoubleWell { eps: 0.2 });
    let mut u = vec![0.0, 0.0];
    let err = minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap_err();
    assert!(err.to_string().contains("not a minimum"), "{err}");
}

#[test]
fn from_far_away_it_descends_to_the_nearest_well() {
    let mut p = Dense::new(DoubleWell { eps: 0.0 });
    for (x0, target) in [(-3.0, -1.0), (2.5, 1.0), (-0.2, -1.0)] {
        let mut u = vec![x0, 1.5];
        minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
        assert!(
            (u[0] - target).abs() < 1e-8 && u[1].abs() < 1e-8,
            "{x0}: {u:?}"
        );
    }
}
