//! Linear response about the reference state `(u, λ) = (0, 0)`:
//! `K(0, 0) u = λ q(0, 0) - r(0, 0)`. Used for small-displacement problems and to scale arc
//! lengths. (One Newton step from `(0, λ)` instead would see the geometric stiffness of the
//! unrelaxed state `u = 0` with prescribed displacements already applied — large local strains
//! next to the prescribed nodes — and is not the linearisation.)

use crate::error::SolveError;
use crate::problem::{Problem, Tangent, TangentFailure};

/// Solves the linearised problem at load factor `lambda` from `u = 0`.
pub fn linear_response<P: Problem + ?Sized>(
    problem: &mut P,
    lambda: f64,
) -> Result<Vec<f64>, SolveError> {
    let n = problem.num_dofs();
    let zero = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    problem.residual(&zero, 0.0, &mut r, &mut q)?;
    let mut tangent = Tangent::new(problem.pattern()).map_err(SolveError::Linear)?;
    tangent.assemble(problem, &zero, 0.0).map_err(|e| match e {
        TangentFailure::Linear(e) => SolveError::Linear(e),
        TangentFailure::Problem(e) => SolveError::Problem(e),
    })?;
    for (v, qv) in r.iter_mut().zip(&q) {
        *v = lambda * qv - *v;
    }
    tangent.solve(&mut r).map_err(SolveError::Linear)?;
    Ok(r)
}
