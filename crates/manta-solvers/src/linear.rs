//! Linear response about the reference state: one Newton step from `u = 0`,
//! `K(0) u = -r(0, lambda)`. Used for small-displacement problems and to scale arc lengths.
//! With prescribed displacements the tangent is taken at `u = 0` with them already applied, so
//! it carries the geometric stiffness of that unrelaxed state (large local strains next to the
//! prescribed nodes): a scale, not the linearisation about `(0, 0)`. (Linearising about
//! `(0, 0)` instead changed the arc-length scale of the clamped-cap problems enough that the
//! lambda = 8 cap no longer reached its bifurcation within the step budget; not pursued.)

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
    problem.residual(&zero, lambda, &mut r, &mut q)?;
    let mut tangent = Tangent::new(problem.pattern()).map_err(SolveError::Linear)?;
    tangent
        .assemble(problem, &zero, lambda)
        .map_err(|e| match e {
            TangentFailure::Linear(e) => SolveError::Linear(e),
            TangentFailure::Problem(e) => SolveError::Problem(e),
        })?;
    for v in r.iter_mut() {
        *v = -*v;
    }
    tangent.solve(&mut r).map_err(SolveError::Linear)?;
    Ok(r)
}
